#include "coverage/link.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "core/error.h"
#include "core/units.h"
#include "propagation/diffraction.h"
#include "propagation/free_space.h"
#include "propagation/rma_av.h"
#include "propagation/validation.h"

namespace skyrelay {

ObstructionModel parse_obstruction_model(const std::string& name) {
  for (std::size_t i = 0; i < kObstructionModelNames.size(); ++i)
    if (kObstructionModelNames[i] == name) return static_cast<ObstructionModel>(i);
  throw InputError("obstruction model '" + name + "': expected one of knife-edge, deygout, constant, rma-av");
}

const char* obstruction_model_name(ObstructionModel m) {
  return kObstructionModelNames[static_cast<std::size_t>(m)].data();  // each name is a literal
}

PathLossFamily path_loss_family(ObstructionModel m) {
  return m == ObstructionModel::kRmaAv ? PathLossFamily::kRmaAv : PathLossFamily::kFreeSpace;
}

void validate_link_model(const LinkModel& m) {
  std::ostringstream os;
  if (!(m.constant_nlos_db >= 0.0 && m.constant_nlos_db <= kMaxExcessLossDb)) {
    os << "constant NLOS loss " << m.constant_nlos_db << " dB: expected 0.." << kMaxExcessLossDb << " dB";
    throw InputError(os.str());
  }
  if (m.deygout_max_edges < 1 || m.deygout_max_edges > 3) {
    os << "Deygout edges " << m.deygout_max_edges << ": expected 1 to 3";
    throw InputError(os.str());
  }
  for (int c = 0; c < kLandClassCount; ++c) {
    const double l = m.landcover_loss.loss_db[static_cast<std::size_t>(c)];
    if (!(l >= 0.0 && l <= kMaxExcessLossDb)) {
      os << "land-cover loss of " << kLandClassNames[static_cast<std::size_t>(c)] << " = " << l
         << " dB: expected 0.." << kMaxExcessLossDb << " dB";
      throw InputError(os.str());
    }
  }
}

void validate_link_budget(const LinkBudget& b) {
  auto in_range = [](double v, double lo, double hi, const char* what, const char* unit) {
    if (std::isfinite(v) && v >= lo && v <= hi) return;
    std::ostringstream os;
    os << what << " " << v << " " << unit << ": expected a finite value in " << lo << ".." << hi << " " << unit;
    throw InputError(os.str());
  };
  in_range(b.tx_power_dbm, kMinPowerDbm, kMaxPowerDbm, "transmit power", "dBm");
  in_range(b.tx_gain_dbi, kMinGainDbi, kMaxGainDbi, "transmit antenna gain", "dBi");
  in_range(b.rx_gain_dbi, kMinGainDbi, kMaxGainDbi, "receive antenna gain", "dBi");
  validate_frequency_ghz(b.freq_ghz);
}

CheckedLinkBudget::CheckedLinkBudget(const LinkBudget& budget) : budget_(budget), wavelength_m_(0.0) {
  validate_link_budget(budget_);
  wavelength_m_ = kSpeedOfLight_mps / (budget_.freq_ghz * 1e9);
}

LinkEvaluator::LinkEvaluator(const LosScene& scene, LinkModel model) : scene_(scene), model_(std::move(model)) {
  validate_link_model(model_);
  const TerrainStack& t = scene_.terrain();
  const LosOptions& o = scene_.options();
  inv_2kr_ = std::isinf(o.k_factor) ? 0.0 : 1.0 / (2.0 * o.k_factor * o.earth_radius_m);
  const Point2 c = t.grid.centre();
  centre_e_m_ = c.e_m;
  centre_n_m_ = c.n_m;
  drop_col_m_.resize(static_cast<std::size_t>(t.grid.cols));
  drop_row_m_.resize(static_cast<std::size_t>(t.grid.rows));
  for (int i = 0; i < t.grid.cols; ++i) {
    const double x = t.grid.itm_from_cell(i, 0).e_m - centre_e_m_;
    drop_col_m_[static_cast<std::size_t>(i)] = x * x * inv_2kr_;
  }
  for (int j = 0; j < t.grid.rows; ++j) {
    const double y = t.grid.itm_from_cell(0, j).n_m - centre_n_m_;
    drop_row_m_[static_cast<std::size_t>(j)] = y * y * inv_2kr_;
  }
  elevation_ = t.elevation_m.data();
  cols_ = t.grid.cols;
  rows_ = t.grid.rows;
  tiles_u_ = std::max(1, (cols_ - 1 + kTileCells - 1) / kTileCells);
  tiles_v_ = std::max(1, (rows_ - 1 + kTileCells - 1) / kTileCells);
  tile_max_m_.assign(static_cast<std::size_t>(tiles_u_) * static_cast<std::size_t>(tiles_v_),
                     -std::numeric_limits<double>::infinity());
  for (int j = 0; j < rows_; ++j)
    for (int i = 0; i < cols_; ++i) {
      const double z = vertex_z_m(i, j);
      // A vertex on a tile boundary belongs to the tiles on both sides.
      for (int tj = std::max(0, (j - 1) / kTileCells); tj <= std::min(tiles_v_ - 1, j / kTileCells); ++tj)
        for (int ti = std::max(0, (i - 1) / kTileCells); ti <= std::min(tiles_u_ - 1, i / kTileCells); ++ti) {
          double& m = tile_max_m_[static_cast<std::size_t>(tj) * static_cast<std::size_t>(tiles_u_) +
                                  static_cast<std::size_t>(ti)];
          m = std::max(m, z);
        }
    }
}

namespace {

void require_finite_point(const Point3& p, const char* what) {
  if (!std::isfinite(p.e_m) || !std::isfinite(p.n_m) || !std::isfinite(p.z_m)) {
    std::ostringstream os;
    os << what << " (" << p.e_m << ", " << p.n_m << ", " << p.z_m << "): expected finite coordinates";
    throw InputError(os.str());
  }
}

/// The next crossing of one family of triangle edges (p0 + t dp = integer) along the track.
struct CrossingFamily {
  double k = 0.0;      ///< integer value of the next line crossed
  double step = 0.0;   ///< +1 or -1
  double p0 = 0.0;     ///< coordinate at t = 0
  double inv_dp = 0.0; ///< 1 / dp
  double t = std::numeric_limits<double>::infinity();  ///< where it is crossed (inf: never)

  CrossingFamily(double start, double slope, double t_from) : p0(start) {
    if (slope == 0.0) return;
    const double p_from = start + t_from * slope;
    step = slope > 0.0 ? 1.0 : -1.0;
    k = slope > 0.0 ? std::floor(p_from) + 1.0 : std::ceil(p_from) - 1.0;
    inv_dp = 1.0 / slope;
    t = (k - p0) * inv_dp;
  }
  void advance() {
    k += step;
    t = (k - p0) * inv_dp;
  }
};

}  // namespace

DiffractionResult LinkEvaluator::profile_unchecked(const Point3& tx, const Point3& rx, double wavelength_m,
                                                   int max_edges, bool prune) const {
  const GridSpec& g = scene_.terrain().grid;
  const double de = rx.e_m - tx.e_m, dn = rx.n_m - tx.n_m, dz = rx.z_m - tx.z_m;
  const double d_m = std::sqrt(de * de + dn * dn);
  const double len_m = std::sqrt(de * de + dn * dn + dz * dz);
  const double eps_m = scene_.options().end_epsilon_m;
  if (!(d_m > 0.0) || !(len_m > 2.0 * eps_m)) return {};

  // Track in vertex coordinates (u, v) = (col_f - 0.5, row_f - 0.5); t in [0, 1] from tx.
  const double u0 = g.col_f(tx.e_m) - 0.5, v0 = g.row_f(tx.n_m) - 0.5;
  const double du = (rx.e_m - tx.e_m) / g.cell_m, dv = (tx.n_m - rx.n_m) / g.cell_m;
  const double u_max = cols_ - 1.0, v_max = rows_ - 1.0;
  // The LOS test's span: the segment shrunk by eps at both ends, over the hull of the centres.
  double t_lo = eps_m / len_m, t_hi = 1.0 - eps_m / len_m;
  auto clip = [&](double p0, double dp, double hi) {
    if (dp == 0.0) {
      if (!(p0 >= 0.0 && p0 <= hi)) t_hi = -1.0;
      return;
    }
    double ta = (0.0 - p0) / dp, tb = (hi - p0) / dp;
    if (ta > tb) std::swap(ta, tb);
    t_lo = std::max(t_lo, ta);
    t_hi = std::min(t_hi, tb);
  };
  clip(u0, du, u_max);
  clip(v0, dv, v_max);
  if (!(t_lo < t_hi)) return {};

  auto drop_m = [&](const Point3& p) {
    const double x = p.e_m - centre_e_m_, y = p.n_m - centre_n_m_;
    return (x * x + y * y) * inv_2kr_;
  };
  const double za = tx.z_m - drop_m(tx), zb = rx.z_m - drop_m(rx);

  // Curved-frame surface at any point of the hull (the mesh's own triangles).
  auto surface_at = [&](double u, double v) {
    u = std::clamp(u, 0.0, u_max);
    v = std::clamp(v, 0.0, v_max);
    const int i = std::min(static_cast<int>(u), cols_ - 2), j = std::min(static_cast<int>(v), rows_ - 2);
    const double fu = u - i, fv = v - j;
    const double z00 = vertex_z_m(i, j), z11 = vertex_z_m(i + 1, j + 1);
    if (fu >= fv) {
      const double z10 = vertex_z_m(i + 1, j);
      return z00 + fu * (z10 - z00) + fv * (z11 - z10);
    }
    const double z01 = vertex_z_m(i, j + 1);
    return z00 + fv * (z01 - z00) + fu * (z11 - z01);
  };

  // Reused per thread (coverage rasters call this from TBB workers): no allocation per link.
  struct Scratch {
    std::vector<double> s, z;
    std::vector<std::size_t> runs;
  };
  thread_local Scratch scratch;
  std::vector<double>& s = scratch.s;
  std::vector<double>& z = scratch.z;
  std::vector<std::size_t>& runs = scratch.runs;
  s.clear();
  z.clear();
  runs.clear();

  // Breakpoints of [ra, rb]: both ends and every crossing of a column line u = i, a row
  // line v = j or a diagonal u - v = m in between, each read from its edge's two vertices.
  auto walk = [&](double ra, double rb) {
    s.push_back(ra);
    z.push_back(surface_at(u0 + ra * du, v0 + ra * dv));
    CrossingFamily fu(u0, du, ra), fv(v0, dv, ra), fw(u0 - v0, du - dv, ra);
    for (;;) {
      CrossingFamily* f = &fu;
      if (fv.t < f->t) f = &fv;
      if (fw.t < f->t) f = &fw;
      if (!(f->t < rb)) break;
      const double t = std::max(f->t, s.back());
      double h;
      if (f == &fu) {  // column line u = i: the edge between vertices (i, j) and (i, j + 1)
        const int i = std::clamp(static_cast<int>(f->k), 0, cols_ - 1);
        const double v = std::clamp(v0 + t * dv, 0.0, v_max);
        const int j = std::min(static_cast<int>(v), rows_ - 2);
        const double zj = vertex_z_m(i, j);
        h = zj + (v - j) * (vertex_z_m(i, j + 1) - zj);
      } else if (f == &fv) {  // row line v = j: the edge between (i, j) and (i + 1, j)
        const int j = std::clamp(static_cast<int>(f->k), 0, rows_ - 1);
        const double u = std::clamp(u0 + t * du, 0.0, u_max);
        const int i = std::min(static_cast<int>(u), cols_ - 2);
        const double zi = vertex_z_m(i, j);
        h = zi + (u - i) * (vertex_z_m(i + 1, j) - zi);
      } else {  // diagonal u - v = m of cell (i, i - m): the edge between (i, j) and (i + 1, j + 1)
        const double u = std::clamp(u0 + t * du, 0.0, u_max);
        const int i = std::min(static_cast<int>(u), cols_ - 2);
        const int j = i - static_cast<int>(f->k);
        if (j >= 0 && j <= rows_ - 2) {
          const double zi = vertex_z_m(i, j);
          h = zi + (u - i) * (vertex_z_m(i + 1, j + 1) - zi);
        } else {  // a hull corner, reached by rounding
          h = surface_at(u, v0 + t * dv);
        }
      }
      s.push_back(t);
      z.push_back(h);
      f->advance();
    }
    s.push_back(std::max(rb, s.back()));
    z.push_back(surface_at(u0 + rb * du, v0 + rb * dv));
    runs.push_back(s.size());
  };

  const bool pruned = prune;
  if (!pruned) {
    walk(t_lo, t_hi);
  } else {
    // Tile by tile along the track: where the tile's highest vertex stays below
    // chord(t) - R(t) over the track's stay in it, R(t) = 0.78 sqrt(lambda d t (1 - t) / 2)
    // being the clearance at which nu = -0.78, every point of the tile has J = 0 and the
    // tile is skipped; the other tiles are walked exactly, in runs.
    const double r_scale = 0.78 * std::sqrt(wavelength_m * d_m / 2.0);
    const double cells = kTileCells;
    auto tile_of = [&](double p, double dp, int n_tiles) {
      double f = std::floor(p / cells);
      if (dp < 0.0 && f * cells == p) f -= 1.0;  // on a boundary, moving down: the tile below
      return std::clamp(static_cast<int>(f), 0, n_tiles - 1);
    };
    int ti = tile_of(u0 + t_lo * du, du, tiles_u_), tj = tile_of(v0 + t_lo * dv, dv, tiles_v_);
    auto boundary_t = [&](int tile, double p0, double dp) {
      if (dp == 0.0) return std::numeric_limits<double>::infinity();
      return ((dp > 0.0 ? tile + 1 : tile) * cells - p0) / dp;
    };
    double tu = boundary_t(ti, u0, du), tv = boundary_t(tj, v0, dv);
    double ta = t_lo, run_a = -1.0, run_b = -1.0;
    for (;;) {
      const double tb = std::min({tu, tv, t_hi});
      const double q = (ta <= 0.5 && tb >= 0.5) ? 0.25 : std::max(ta * (1.0 - ta), tb * (1.0 - tb));
      const double floor_m = std::min(za + ta * (zb - za), za + tb * (zb - za)) - r_scale * std::sqrt(q);
      const bool needed = tile_max_m_[static_cast<std::size_t>(tj) * static_cast<std::size_t>(tiles_u_) +
                                      static_cast<std::size_t>(ti)] > floor_m;
      if (needed) {
        if (run_a < 0.0) run_a = ta;
        run_b = tb;
      } else if (run_a >= 0.0) {
        walk(run_a, run_b);
        run_a = -1.0;
      }
      if (!(tb < t_hi)) break;
      if (tu <= tb) ti = std::clamp(ti + (du > 0.0 ? 1 : -1), 0, tiles_u_ - 1), tu = boundary_t(ti, u0, du);
      if (tv <= tb) tj = std::clamp(tj + (dv > 0.0 ? 1 : -1), 0, tiles_v_ - 1), tv = boundary_t(tj, v0, dv);
      ta = tb;
    }
    if (run_a >= 0.0) walk(run_a, run_b);
    if (s.empty()) return {};  // every tile skipped: J = 0 everywhere
  }

  LinearProfile profile{d_m, za, zb, s, z};
  if (pruned) profile.run_end = runs;
  const DiffractionResult r = pruned ? linear_profile_diffraction_unchecked(profile, wavelength_m, 1, -0.78)
                                     : linear_profile_diffraction_unchecked(profile, wavelength_m, max_edges);
  if (pruned && max_edges > 1 && r.max_nu > -0.78) return profile_unchecked(tx, rx, wavelength_m, max_edges, false);
  return r;
}

DiffractionResult LinkEvaluator::profile_diffraction(const Point3& tx, const Point3& rx, double freq_ghz) const {
  require_finite_point(tx, "transmitter");
  require_finite_point(rx, "receiver");
  const double lambda_m = wavelength_m(freq_ghz);
  return profile_unchecked(tx, rx, lambda_m, model_.model == ObstructionModel::kDeygout ? model_.deygout_max_edges : 1,
                           false);
}

double LinkEvaluator::profile_obstruction_db(const Point3& tx, const Point3& rx, double freq_ghz) const {
  if (model_.model != ObstructionModel::kKnifeEdge && model_.model != ObstructionModel::kDeygout) return 0.0;
  return profile_diffraction(tx, rx, freq_ghz).loss_db;
}

LinkResult LinkEvaluator::evaluate(const Point3& tx, const Point3& rx, const LinkBudget& budget) const {
  require_finite_point(tx, "transmitter");
  require_finite_point(rx, "receiver");
  const CheckedLinkBudget checked(budget);
  return evaluate_known_los(tx, rx, scene_.visible(tx, rx), checked);
}

LinkResult LinkEvaluator::evaluate_known_los(const Point3& tx, const Point3& rx, bool los,
                                             const LinkBudget& budget) const {
  return evaluate_known_los(tx, rx, los, CheckedLinkBudget(budget));
}

LinkResult LinkEvaluator::evaluate_known_los(const Point3& tx, const Point3& rx, bool los,
                                             const CheckedLinkBudget& checked) const {
  require_finite_point(tx, "transmitter");
  require_finite_point(rx, "receiver");
  const LinkBudget& budget = checked.budget();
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
    warn_if_free_space_near_field(d3_m, checked.wavelength_m());
    r.path_loss_db = free_space_loss_unchecked_db(d3_m, checked.wavelength_m());
    if (model_.model == ObstructionModel::kConstant) {
      if (!los) r.obstruction_db = model_.constant_nlos_db;
    } else if (!los || model_.diffraction_on_los) {
      const int edges = model_.model == ObstructionModel::kDeygout ? model_.deygout_max_edges : 1;
      r.obstruction_db = profile_unchecked(tx, rx, checked.wavelength_m(), edges, true).loss_db;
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
  // The budget's terms were checked once (CheckedLinkBudget) and every loss is finite.
  r.rssi_dbm = budget.tx_power_dbm + budget.tx_gain_dbi + budget.rx_gain_dbi -
               (r.path_loss_db + r.obstruction_db + r.landcover_db);
  return r;
}

}  // namespace skyrelay
