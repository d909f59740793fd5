#include "coverage/coverage.h"

#include <oneapi/tbb/blocked_range.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include "core/error.h"
#include "core/parallel.h"
#include "propagation/rma_av.h"
#include "propagation/validation.h"

namespace skyrelay {

void validate_terminal_heights(double tx_agl_m, double rx_agl_m) {
  for (const auto& [height_m, who] : {std::pair{tx_agl_m, "transmitter"}, std::pair{rx_agl_m, "receiver"}})
    if (!std::isfinite(height_m) || height_m < 0.0 || height_m > kMaxTerminalHeightM) {
      std::ostringstream os;
      os << who << " height " << height_m << " m AGL: expected a finite height in 0.." << kMaxTerminalHeightM
         << " m (below 0 is inside the ground)";
      throw InputError(os.str());
    }
}

void validate_coverage_options(const CoverageOptions& o, const TerrainStack& terrain) {
  std::ostringstream os;
  if (!std::isfinite(o.tx_itm.e_m) || !std::isfinite(o.tx_itm.n_m)) {
    os << "transmitter position (" << o.tx_itm.e_m << ", " << o.tx_itm.n_m << "): expected finite coordinates";
    throw InputError(os.str());
  }
  const auto tx_cell = terrain.grid.cell_from_itm(o.tx_itm.e_m, o.tx_itm.n_m);
  if (!tx_cell) {
    os.precision(10);
    os << "transmitter (" << o.tx_itm.e_m << ", " << o.tx_itm.n_m << ") lies outside the terrain (E "
       << terrain.grid.west_m << "-" << terrain.grid.east_m() << ", N " << terrain.grid.south_m() << "-"
       << terrain.grid.north_m << ")";
    throw InputError(os.str());
  }
  if (!terrain.grid.within_centres(o.tx_itm.e_m, o.tx_itm.n_m)) {
    os.precision(10);
    os << "transmitter (" << o.tx_itm.e_m << ", " << o.tx_itm.n_m << ") " << outside_centres_text(terrain.grid);
    throw InputError(os.str());
  }
  validate_terminal_heights(o.tx_agl_m, o.rx_agl_m);
  if (std::isnan(o.radius_m) || o.radius_m < 0.0) {
    os << "coverage radius " << o.radius_m << " m: expected a radius >= 0 m (inf: the whole grid)";
    throw InputError(os.str());
  }
  // The one receiver that can coincide with the transmitter: the one of the cell whose
  // centre the transmitter stands on (every raster holds it, as radius >= 0).
  {
    const auto [c, r] = *tx_cell;
    const Point2 p = terrain.grid.itm_from_cell(c, r);
    const double z_m = terrain.surface_elevation_m(p.e_m, p.n_m);
    if (p.e_m == o.tx_itm.e_m && p.n_m == o.tx_itm.n_m && z_m + o.tx_agl_m == z_m + o.rx_agl_m) {
      os << "transmitter coincides with the receiver of cell (" << c << ", " << r
         << "): give tx and rx different heights";
      throw InputError(os.str());
    }
  }
  validate_link_budget(o.budget);
  validate_link_model(o.model);
  if (o.model.model == ObstructionModel::kRmaAv) {
    // RMa-AV's hard limits, checked before any cell (they would stop the raster part-way).
    const double h_m = std::max(o.tx_agl_m, o.rx_agl_m);  // the aerial terminal, as LinkEvaluator takes it
    if (!(h_m >= kRmaAvMinHeightM && h_m <= kRmaAvMaxHeightM)) {
      os << "RMa-AV: aerial terminal height " << h_m << " m AGL (the higher of transmitter and receiver) is outside "
         << kRmaAvMinHeightM << "-" << kRmaAvMaxHeightM << " m";
      throw InputError(os.str());
    }
    // The farthest cell centre the raster reaches.
    const GridSpec& g = terrain.grid;
    double far2_m2 = 0.0;
    for (const int c : {0, g.cols - 1})
      for (const int r : {0, g.rows - 1}) {
        const Point2 p = g.itm_from_cell(c, r);
        far2_m2 = std::max(far2_m2, std::pow(p.e_m - o.tx_itm.e_m, 2) + std::pow(p.n_m - o.tx_itm.n_m, 2));
      }
    const double reach_m = std::min(o.radius_m, std::sqrt(far2_m2));
    if (reach_m > kRmaAvMaxDistance2dM) {
      os << "RMa-AV: the raster reaches cells " << std::lround(reach_m) << " m from the transmitter, beyond the model's "
         << kRmaAvMaxDistance2dM / 1e3 << " km; pass a radius of at most " << kRmaAvMaxDistance2dM << " m";
      throw InputError(os.str());
    }
  }
}

CoverageRaster compute_coverage(const LinkEvaluator& links, const CoverageOptions& options, Progress* progress) {
  const TerrainStack& terrain = links.scene().terrain();
  validate_coverage_options(options, terrain);
  const CheckedLinkBudget budget(options.budget);  // validated here once, not per cell
  const GridSpec& grid = terrain.grid;

  CoverageRaster out;
  out.grid = grid;
  out.k_factor = links.scene().options().k_factor;
  out.earth_radius_m = links.scene().options().earth_radius_m;
  out.options = options;
  out.tx = {options.tx_itm.e_m, options.tx_itm.n_m,
            terrain.surface_elevation_m(options.tx_itm.e_m, options.tx_itm.n_m) + options.tx_agl_m};
  out.los.assign(grid.size(), 255);
  out.rssi_dbm.assign(grid.size(), std::numeric_limits<float>::quiet_NaN());

  progress_begin(progress, "coverage LOS", 1);
  links.scene().visible_raster(out.tx, options.rx_agl_m, options.radius_m, out.los);
  progress_end(progress);

  progress_begin(progress, "coverage RSSI", static_cast<std::size_t>(grid.rows));
  // Rows are independent; small grains keep both cores busy near the transmitter, where
  // NLOS profiles are short, and far from it, where they are long.
  parallel::for_range(tbb::blocked_range<int>(0, grid.rows, 4), [&](const tbb::blocked_range<int>& rows) {
    for (int r = rows.begin(); r < rows.end(); ++r) {
      for (int c = 0; c < grid.cols; ++c) {
        const std::size_t i = grid.index(c, r);
        const std::uint8_t los = out.los[i];
        if (los == 255) continue;
        const Point2 p = grid.itm_from_cell(c, r);
        const Point3 rx{p.e_m, p.n_m, terrain.surface_elevation_m(p.e_m, p.n_m) + options.rx_agl_m};
        out.rssi_dbm[i] = static_cast<float>(
            links.evaluate_known_los(out.tx, rx, los == 1, budget).rssi_dbm);
      }
      progress_advance(progress, 1);
    }
  });
  progress_end(progress);
  return out;
}

}  // namespace skyrelay
