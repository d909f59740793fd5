#pragma once
// Outputs of a CS-FUB episode: per-step CSV, GeoJSON and the map figure (the paper's
// Fig. 1: candidates, p*, served/unserved users, the access contour of p*).
#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "core/progress.h"
#include "relay/episode.h"
#include "relay/mobility.h"
#include "relay/simulator.h"

namespace skyrelay {

/// CSV, one row per step: t, time_s, n_star, feasibility, candidate, p_e_m, p_n_m,
/// p_agl_m, p_z_m (empty when N* = 0), then per user u{k}_e_m, u{k}_n_m, u{k}_served. Atomic.
void write_csfub_csv(const CsfubEpisode& ep, const UserTrajectories& users, const std::filesystem::path& path);
/// GeoJSON (WGS 84): the base station, one LineString per user, and p*(t) points with
/// their t and N*. Atomic.
void write_csfub_geojson(const CsfubEpisode& ep, const RelayWorld& world, const UserTrajectories& users,
                         const std::filesystem::path& path);

/// Options of the CS-FUB map figure.
struct CsfubFigureOptions {
  /// Step to draw; < 0 = default_figure_step: the partially feasible step nearest the
  /// middle of the episode, else the middle step.
  int step = -1;
  /// Pixels per region cell.
  int px_per_cell = 14;
  /// Draw every grid candidate site (coloured by its best level's backhaul).
  bool draw_candidates = true;
};

/// Throws InputError unless `options` can draw an episode of `steps` steps: a step below
/// it (or negative, for the default) and 2..64 pixels per cell. write_csfub_png checks it;
/// commands call it before the episode runs.
void validate_csfub_figure_options(const CsfubFigureOptions& options, int steps);

/// Step that CsfubFigureOptions::step < 0 selects: of the partially feasible steps, the
/// one nearest step size/2 (the earlier on a tie); with none, step size/2.
int default_figure_step(const CsfubEpisode& ep);

/// Draws the figure for one step: hillshaded terrain of the region, grid candidate sites
/// (filled where some level has backhaul), the base station, p*, users served (green) and
/// unserved (red), and the tau_a access contour of p* (compute_coverage from p*, traced
/// with OpenCV), with a legend panel. Writes a PNG atomically.
/// `grid_backhaul` holds BackhaulOK per grid candidate (1 = OK), or is empty.
void write_csfub_png(const CsfubEpisode& ep, const RelayWorld& world, const UserTrajectories& users,
                     std::span<const std::uint8_t> grid_backhaul, const CsfubFigureOptions& options,
                     const std::filesystem::path& path);

/// The feasibility breakdown as a figure: one horizontal bar per episode (its seed on the
/// left), split into the shares of steps with N* = U (full), 0 < N* < U (partial) and
/// N* = 0 (none), and a bar for all episodes together, with a legend and `title`.
/// Writes a PNG atomically.
void write_breakdown_png(const CsfubBreakdown& b, const std::string& title, const std::filesystem::path& path);

}  // namespace skyrelay
