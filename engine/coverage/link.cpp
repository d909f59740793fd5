#include "coverage/link.h"

#include <cmath>
#include <sstream>
#include <vector>

#include "core/error.h"
#include "propagation/diffraction.h"
#include "propagation/free_space.h"
#include "propagation/link_budget.h"
#include "propagation/rma_av.h"
#include "propagation/validation.h"

namespace skyrelay {

ObstructionModel parse_obstruction_model(const std::string& name) {
  if (name == "knife-edge") return ObstructionModel::kKnifeEdge;
  if (name == "deygout") return ObstructionModel::kDeygout;
  if (name == "constant") return ObstructionModel::kConstant;
  if (name == "rma-av") return ObstructionModel::kRmaAv;
  throw InputError("obstruction model '" + name +
                   "': expected one of knife-edge, deygout, constant, rma-av");
}

const char* obstruction_model_name(ObstructionModel m) {
  switch (m) {
    case ObstructionModel::kKnifeEdge: return "knife-edge";
    case ObstructionModel::kDeygout: return "deygout";
    case ObstructionModel::kConstant: return "constant";
    case ObstructionModel::kRmaAv: return "rma-av";
  }
  return "unknown";
}

PathLossFamily path_loss_family(ObstructionModel m) {
  return m == ObstructionModel::kRmaAv ? PathLossFamily::kRmaAv : PathLossFamily::kFreeSpace;
}

void validate_link_model(const LinkModel& m) {
  std::ostringstream os;
  if (!(m.profile_step_cells >= kMinProfileStepCells && m.profile_step_cells <= kMaxProfileStepCells)) {
    os << "profile step " << m.profile_step_cells << " cells: expected a value in [" << kMinProfileStepCells
       << ", " << kMaxProfileStepCells << "] cells";
    throw InputError(os.str());
  }
  if (!std::isfinite(m.constant_nlos_db) || m.constant_nlos_db < 0.0) {
    os << "constant NLOS loss " << m.constant_nlos_db << " dB: expected a finite value >= 0 dB";
    throw InputError(os.str());
  }
  if (m.deygout_max_edges < 1 || m.deygout_max_edges > 3) {
    os << "Deygout edges " << m.deygout_max_edges << ": expected 1 to 3";
    throw InputError(os.str());
  }
  for (int c = 0; c < kLandClassCount; ++c) {
    const double l = m.landcover_loss.loss_db[static_cast<std::size_t>(c)];
    if (!std::isfinite(l) || l < 0.0) {
      os << "land-cover loss of " << kLandClassNames[static_cast<std::size_t>(c)] << " = " << l
         << " dB: expected a finite value >= 0 dB";
      throw InputError(os.str());
    }
  }
}

void validate_link_budget(const LinkBudget& b) {
  require_finite_value(b.tx_power_dbm, "transmit power (dBm)");
  require_finite_value(b.tx_gain_dbi, "transmit antenna gain (dBi)");
  require_finite_value(b.rx_gain_dbi, "receive antenna gain (dBi)");
  validate_frequency_ghz(b.freq_ghz);
}

LinkEvaluator::LinkEvaluator(const LosScene& scene, LinkModel model) : scene_(scene), model_(std::move(model)) {
  validate_link_model(model_);
}

namespace {

void require_finite_point(const Point3& p, const char* what) {
  if (!std::isfinite(p.e_m) || !std::isfinite(p.n_m) || !std::isfinite(p.z_m)) {
    std::ostringstream os;
    os << what << " (" << p.e_m << ", " << p.n_m << ", " << p.z_m << "): expected finite coordinates";
    throw InputError(os.str());
  }
}

}  // namespace

double LinkEvaluator::profile_obstruction_db(const Point3& tx, const Point3& rx, double freq_ghz) const {
  if (model_.model != ObstructionModel::kKnifeEdge && model_.model != ObstructionModel::kDeygout) return 0.0;
  const TerrainStack& terrain = scene_.terrain();
  const LosOptions& los_options = scene_.options();
  const double d_m = horizontal_distance_m(tx, rx);
  const double step_m = model_.profile_step_cells * terrain.grid.cell_m;
  const double intervals_f = std::ceil(d_m / step_m);
  if (intervals_f < 2.0) return 0.0;  // no interior sample: nothing can stand between them
  if (!(intervals_f <= static_cast<double>(kMaxProfileSamples) + 1.0)) {
    std::ostringstream os;
    os << "terrain profile of " << d_m << " m at " << step_m << " m spacing needs " << intervals_f - 1.0
       << " samples: expected at most " << kMaxProfileSamples << " (terminals too far apart)";
    throw InputError(os.str());
  }
  const long intervals = static_cast<long>(intervals_f);

  // Reused per thread: coverage rasters call this from TBB workers.
  thread_local std::vector<double> xs, hs;
  xs.resize(static_cast<std::size_t>(intervals - 1));
  hs.resize(static_cast<std::size_t>(intervals - 1));
  // Bulge s(1-s) d^2/(2kR) = s(1-s) * bulge_mid_m * 4, from one validated call.
  const double bulge_quarter_m = earth_bulge_m(0.5, d_m, los_options.k_factor, los_options.earth_radius_m) * 4.0;
  for (long i = 1; i < intervals; ++i) {
    const double s = static_cast<double>(i) / static_cast<double>(intervals);
    const double e = tx.e_m + s * (rx.e_m - tx.e_m);
    const double n = tx.n_m + s * (rx.n_m - tx.n_m);
    xs[static_cast<std::size_t>(i - 1)] = s * d_m;
    hs[static_cast<std::size_t>(i - 1)] = terrain.surface_elevation_m(e, n) + s * (1.0 - s) * bulge_quarter_m;
  }
  const DiffractionProfile profile{d_m, tx.z_m, rx.z_m, xs, hs};
  const DiffractionResult r = model_.model == ObstructionModel::kDeygout
                                  ? deygout_diffraction(profile, freq_ghz, model_.deygout_max_edges)
                                  : single_edge_diffraction(profile, freq_ghz);
  return r.loss_db;
}

LinkResult LinkEvaluator::evaluate(const Point3& tx, const Point3& rx, const LinkBudget& budget) const {
  require_finite_point(tx, "transmitter");
  require_finite_point(rx, "receiver");
  return evaluate_known_los(tx, rx, scene_.visible(tx, rx), budget);
}

LinkResult LinkEvaluator::evaluate_known_los(const Point3& tx, const Point3& rx, bool los,
                                             const LinkBudget& budget) const {
  require_finite_point(tx, "transmitter");
  require_finite_point(rx, "receiver");
  validate_link_budget(budget);
  const TerrainStack& terrain = scene_.terrain();
  LinkResult r;
  r.los = los;
  const double d3_m = distance_3d_m(tx, rx);
  if (!(d3_m > 0.0)) {
    std::ostringstream os;
    os << "link from (" << tx.e_m << ", " << tx.n_m << ", " << tx.z_m
       << ") to itself: expected two distinct terminals";
    throw InputError(os.str());
  }

  if (model_.model == ObstructionModel::kRmaAv) {
    const double tx_agl_m = tx.z_m - terrain.surface_elevation_m(tx.e_m, tx.n_m);
    const double rx_agl_m = rx.z_m - terrain.surface_elevation_m(rx.e_m, rx.n_m);
    const RmaAvGeometry g{horizontal_distance_m(tx, rx), d3_m, std::max(tx_agl_m, rx_agl_m)};
    r.path_loss_db = los ? rma_av_los_path_loss_db(g, budget.freq_ghz)
                         : rma_av_nlos_path_loss_db(g, budget.freq_ghz);
  } else {
    r.path_loss_db = free_space_loss_db(d3_m, budget.freq_ghz);
    if (!los) {
      r.obstruction_db = model_.model == ObstructionModel::kConstant
                             ? model_.constant_nlos_db
                             : profile_obstruction_db(tx, rx, budget.freq_ghz);
    }
  }

  if (model_.landcover_at_ground) {
    const auto cell = terrain.grid.cell_from_itm(rx.e_m, rx.n_m);
    if (!cell) {
      std::ostringstream os;
      os << "ground terminal (" << rx.e_m << ", " << rx.n_m << ") lies outside the terrain grid";
      throw InputError(os.str());
    }
    r.landcover_db = model_.landcover_loss.loss_for(static_cast<int>(terrain.landclass_at(cell->col, cell->row)));
  }
  r.rssi_dbm = received_power_dbm(budget.tx_power_dbm, budget.tx_gain_dbi, budget.rx_gain_dbi,
                                  r.path_loss_db + r.obstruction_db + r.landcover_db);
  return r;
}

}  // namespace skyrelay
