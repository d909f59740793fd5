// `skyrelay bench`: how fast skyrelay runs on this machine, against its peers, in one
// run: LOS rays/s against bare Embree on the same rays (raycast/peer.h), LOS raster
// cells/s against gdal_viewshed on the same DEM with the mismatch count
// (terrain/viewshed_peer.h), the RSSI raster time per model, and the CS-FUB precompute
// and per-step times of the default scenario. One table on stdout, --json for a file.
// The Google Benchmark programs of benchmarks/ measure the same things in more detail.
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "cli.h"
#include "core/atomic_file.h"
#include "core/version.h"
#include "coverage/coverage.h"
#include "raycast/los_scene.h"
#include "raycast/peer.h"
#include "relay/episode.h"
#include "relay/scenario.h"
#include "relay/world.h"
#include "terrain/prepare.h"
#include "terrain/terrain_stack.h"
#include "terrain/viewshed_peer.h"

#ifndef SKYRELAY_BUILD_TYPE
#define SKYRELAY_BUILD_TYPE "unknown"
#endif

namespace skyrelay::cli {
namespace {
namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

/// Options of `bench`.
struct BenchOptions {
  /// Terrain stack GeoTIFF; empty = the Ireland stack that `terrain prepare` builds from
  /// the shipped data (default extent, 400 m), cached in cache_dir.
  std::string terrain;
  /// Folder caching the default stack between runs (shared with benchmarks/).
  std::string cache_dir = (fs::temp_directory_path() / "skyrelay-bench-cache").string();
  /// Transmitter sites, spread over a spiral around the grid centre (or the default
  /// scenario's centre when it lies in the grid).
  int sites = 4;
  /// Raster radius around each site, m.
  double radius_m = 30'000.0;
  /// Transmitter height above ground, m.
  double tx_agl_m = CoverageOptions{}.tx_agl_m;
  /// Timed repeats of each LOS measurement (the median counts).
  int repeats = 3;
  /// Also write every figure as JSON here.
  std::string json;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

/// Median wall time of `repeats` calls of f, s.
double time_median_s(int repeats, const std::function<void()>& f) {
  std::vector<double> s;
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    s.push_back(seconds_since(t0));
  }
  return median(s);
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(" \t", colon + 1));
    }
  return "unknown";
}

/// Sites on a golden-angle spiral around `centre`, within `spread_m`, snapped to cell
/// centres inside the grid.
std::vector<Point2> spread_sites(const GridSpec& g, Point2 centre, double spread_m, int n) {
  std::vector<Point2> out;
  for (int i = 0; i < n; ++i) {
    const double r = n > 1 ? spread_m * std::sqrt((i + 0.5) / n) : 0.0;
    const double a = i * 2.399963229728653;
    const double e = std::clamp(centre.e_m + r * std::cos(a), g.west_m + 1.0, g.east_m() - 1.0);
    const double nn = std::clamp(centre.n_m + r * std::sin(a), g.south_m() + 1.0, g.north_m - 1.0);
    const auto cell = g.cell_from_itm(e, nn);
    out.push_back(cell ? g.itm_from_cell(cell->col, cell->row) : g.centre());
  }
  return out;
}

struct Row {
  std::string what, ours, peer, ratio, note;
};

std::string fmt_rate(double per_s, const char* unit) {
  char b[64];
  if (per_s >= 1e6)
    std::snprintf(b, sizeof b, "%.1f M%s/s", per_s / 1e6, unit);
  else
    std::snprintf(b, sizeof b, "%.1f k%s/s", per_s / 1e3, unit);
  return b;
}
std::string fmt_ms(double s) {
  char b[64];
  std::snprintf(b, sizeof b, s < 0.01 ? "%.3f ms" : "%.1f ms", 1e3 * s);
  return b;
}
std::string fmt_us(double s) {
  char b[64];
  std::snprintf(b, sizeof b, "%.2f us", 1e6 * s);
  return b;
}
std::string fmt_x(double x) {
  char b[64];
  std::snprintf(b, sizeof b, "%.2fx", x);
  return b;
}

void run_bench(const BenchOptions& o) {
  const auto t_all = std::chrono::steady_clock::now();
  if (o.sites < 1) throw InputError("--sites " + std::to_string(o.sites) + ": expected at least 1 site");
  if (o.repeats < 1) throw InputError("--repeats " + std::to_string(o.repeats) + ": expected at least 1");
  require_finite(o.radius_m, "--radius-m");
  if (o.radius_m <= 0) throw InputError("--radius-m: expected a radius > 0 m");
  const double rx_agl_m = CoverageOptions{}.rx_agl_m;
  validate_terminal_heights(o.tx_agl_m, rx_agl_m);
  require_usable_outputs({{"--json", o.json}}, {{"--terrain", o.terrain}});

  // ---- terrain -----------------------------------------------------------------------------
  TerrainStack terrain;
  std::string terrain_name;
  const bool default_terrain = o.terrain.empty();
  if (default_terrain) {
    PrepareOptions p;
    p.data_dir = find_data_dir(std::nullopt);
    std::error_code ec;
    fs::create_directories(o.cache_dir, ec);
    if (ec) throw InputError(o.cache_dir + ": cannot create the cache folder: " + ec.message());
    PrepareResult r = prepare_terrain_cached(p, fs::path(o.cache_dir) / "ireland_400m.tif", progress());
    terrain = std::move(r.stack);
    terrain_name = "Ireland stack (shipped data, " + std::string(r.reused ? "cached" : "prepared") + ")";
  } else {
    terrain = load_terrain_stack(o.terrain);
    terrain_name = o.terrain;
  }
  const GridSpec& g = terrain.grid;
  const int threads = static_cast<int>(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
  const Scenario scenario = default_terrain ? load_scenario(find_scenario_file(kDefaultScenarioName)) : Scenario{};
  const Point2 scenario_centre{scenario.region.centre_e_m, scenario.region.centre_n_m};
  const Point2 centre = g.cell_from_itm(scenario_centre.e_m, scenario_centre.n_m) ? scenario_centre : g.centre();
  const double spread_m = std::min(20'000.0, 0.25 * std::min(g.cols, g.rows) * g.cell_m);
  const std::vector<Point2> sites = spread_sites(g, centre, spread_m, o.sites);

  const LosOptions los;  // the project's defaults (k = 4/3)
  const auto t_build = std::chrono::steady_clock::now();
  const LosScene scene(terrain, los);
  const double build_s = seconds_since(t_build);
  const GdalViewshedPeer gdal(terrain);

  // ---- LOS -----------------------------------------------------------------------------------
  long rays = 0, cells = 0, swept_rays = 0, bare_mismatch = 0, sweep_mismatch = 0, gdal_disagree = 0,
       gdal_cells = 0;
  double raycast_s = 0, bare_s = 0, sweep_s = 0, gdal_s = 0;
  std::vector<std::uint8_t> plain(g.size()), bare_out(g.size()), fast(g.size()), theirs(g.size());
  progress_begin(progress(), "bench: LOS", sites.size());
  for (const Point2& p : sites) {
    const Point3 tx{p.e_m, p.n_m, terrain.surface_elevation_m(p.e_m, p.n_m) + o.tx_agl_m};
    const BareEmbreeRaster bare(terrain, tx, rx_agl_m, o.radius_m, los);
    raycast_s += time_median_s(o.repeats, [&] { scene.visible_raster_raycast(tx, rx_agl_m, o.radius_m, plain); });
    std::fill(bare_out.begin(), bare_out.end(), std::uint8_t{255});
    bare_s += time_median_s(o.repeats, [&] { bare.trace(threads, bare_out); });
    RasterStats stats;
    sweep_s += time_median_s(o.repeats, [&] { scene.visible_raster(tx, rx_agl_m, o.radius_m, fast, &stats); });
    gdal_s += time_median_s(o.repeats, [&] { gdal.run(p, o.tx_agl_m, rx_agl_m, los.k_factor, los.earth_radius_m,
                                                       o.radius_m, theirs); });
    rays += static_cast<long>(bare.rays());
    cells += stats.cells;
    swept_rays += stats.rays;
    for (std::size_t i = 0; i < g.size(); ++i) {
      bare_mismatch += plain[i] != bare_out[i];
      sweep_mismatch += plain[i] != fast[i];
      if (fast[i] == 255 || theirs[i] == 255) continue;
      ++gdal_cells;
      gdal_disagree += fast[i] != theirs[i];
    }
    progress_advance(progress(), 1);
  }
  progress_end(progress());

  // ---- RSSI per model ------------------------------------------------------------------------
  struct ModelTime {
    ObstructionModel model;
    double seconds = 0;
  };
  std::vector<ModelTime> models = {{ObstructionModel::kKnifeEdge}, {ObstructionModel::kDeygout},
                                   {ObstructionModel::kConstant}, {ObstructionModel::kRmaAv}};
  progress_begin(progress(), "bench: RSSI rasters", models.size() * sites.size());
  for (ModelTime& m : models) {
    LinkModel lm;
    lm.model = m.model;
    const LinkEvaluator links(scene, lm);
    for (const Point2& p : sites) {
      CoverageOptions co;
      co.tx_itm = p;
      co.tx_agl_m = o.tx_agl_m;
      co.rx_agl_m = rx_agl_m;
      co.radius_m = o.radius_m;
      const auto t0 = std::chrono::steady_clock::now();
      const CoverageRaster r = compute_coverage(links, co, nullptr);
      m.seconds += seconds_since(t0);
      progress_advance(progress(), 1);
    }
  }
  progress_end(progress());

  // ---- CS-FUB --------------------------------------------------------------------------------
  std::optional<double> pre_s, cached_step_s, exact_step_s;
  std::size_t candidates = 0;
  int cached_steps = 0, exact_steps = 0;
  std::string csfub_note;
  if (default_terrain) {
    const auto world = open_relay_world(scenario, nullptr);
    const auto t0 = std::chrono::steady_clock::now();
    const CsfubCache cache = CsfubCache::compute(*world, {}, progress());
    pre_s = seconds_since(t0);
    candidates = cache.grid().size();
    const UserTrajectories users = generate_user_trajectories(scenario, world->terrain(), 1);
    const CachedCsfub cached(*world, cache);
    cached_steps = users.steps;
    auto t1 = std::chrono::steady_clock::now();
    (void)run_csfub_cached(cached, users, cached_steps, nullptr);
    cached_step_s = seconds_since(t1) / cached_steps;
    const ExactCsfub exact(*world);
    exact_steps = std::min(100, users.steps);
    t1 = std::chrono::steady_clock::now();
    (void)run_csfub_exact(exact, users, exact_steps, nullptr);
    exact_step_s = seconds_since(t1) / exact_steps;
    csfub_note = "scenario '" + scenario.name + "' on its own terrain (region + margin, same data)";
  } else {
    csfub_note = "skipped: --terrain is not the default scenario's terrain";
  }

  // ---- report --------------------------------------------------------------------------------
  const std::string cpu = cpu_model();
  const unsigned cores = std::thread::hardware_concurrency();
  char site_note[160];
  std::snprintf(site_note, sizeof site_note, "%zu sites, %.0f km radius, tx %.0f m AGL, rx %.1f m", sites.size(),
                o.radius_m / 1e3, o.tx_agl_m, rx_agl_m);
  std::vector<Row> rows;
  rows.push_back({"LOS rays (one ray per cell)", fmt_rate(rays / raycast_s, "ray"), fmt_rate(rays / bare_s, "ray"),
                  fmt_x(bare_s / raycast_s),
                  "peer: bare Embree rtcOccluded1M, same rays; mismatch " + std::to_string(bare_mismatch)});
  char sweep_note[200];
  std::snprintf(sweep_note, sizeof sweep_note,
                "peer: gdal_viewshed (1 thread); %.1f %% of cells ray-cast; gdal differs on %ld of %ld (%.2f %%); "
                "sweep vs rays mismatch %ld",
                100.0 * swept_rays / std::max(1L, cells), gdal_disagree, gdal_cells,
                100.0 * gdal_disagree / std::max(1L, gdal_cells), sweep_mismatch);
  rows.push_back({"LOS raster (horizon sweep)", fmt_rate(cells / sweep_s, "cell"), fmt_rate(gdal_cells / gdal_s, "cell"),
                  fmt_x((cells / sweep_s) / (gdal_cells / gdal_s)), sweep_note});
  for (const ModelTime& m : models)
    rows.push_back({std::string("RSSI raster, ") + obstruction_model_name(m.model), fmt_ms(m.seconds / sites.size()),
                    fmt_ms(sweep_s / sites.size()), fmt_x(m.seconds / sweep_s),
                    "per raster; peer: its LOS raster; ratio = RSSI time / LOS time"});
  if (pre_s) {
    rows.push_back({"CS-FUB precompute", fmt_ms(*pre_s), "", "",
                    std::to_string(candidates) + " candidates; " + csfub_note});
    rows.push_back({"CS-FUB step, cached", fmt_us(*cached_step_s), fmt_us(*exact_step_s),
                    fmt_x(*exact_step_s / *cached_step_s),
                    "peer: exact step; ratio = exact / cached; " + std::to_string(cached_steps) + " / " +
                        std::to_string(exact_steps) + " steps"});
  } else {
    rows.push_back({"CS-FUB", "-", "-", "-", csfub_note});
  }

  std::printf("skyrelay %s bench: %s build, %s, %u cores, %d threads\n", kVersion, SKYRELAY_BUILD_TYPE, cpu.c_str(),
              cores, threads);
  std::printf("terrain: %s, %d x %d cells of %.0f m; BVH built in %.2f s; %s\n", terrain_name.c_str(), g.cols, g.rows,
              g.cell_m, build_s, site_note);
  std::printf("%-30s %16s %16s %8s  %s\n", "measure", "skyrelay", "peer", "ratio", "note");
  for (const Row& r : rows)
    std::printf("%-30s %16s %16s %8s  %s\n", r.what.c_str(), r.ours.c_str(), r.peer.c_str(), r.ratio.c_str(),
                r.note.c_str());
  std::printf("ratio: skyrelay speed over the peer's (> 1: skyrelay is faster) unless the note says otherwise; "
              "%.1f s in all\n",
              seconds_since(t_all));
  std::fflush(stdout);

  if (!o.json.empty()) {
    json j;
    j["software"] = std::string("skyrelay ") + kVersion;
    j["machine"] = {{"cpu", cpu}, {"cores", cores}, {"threads", threads}, {"build_type", SKYRELAY_BUILD_TYPE}};
    j["terrain"] = {{"name", terrain_name}, {"cols", g.cols}, {"rows", g.rows}, {"cell_m", g.cell_m},
                    {"bvh_build_s", build_s}};
    j["sites"] = {{"count", sites.size()}, {"radius_m", o.radius_m}, {"tx_agl_m", o.tx_agl_m},
                  {"rx_agl_m", rx_agl_m}, {"repeats", o.repeats}};
    j["los_rays"] = {{"rays", rays}, {"skyrelay_s", raycast_s}, {"bare_embree_s", bare_s},
                     {"skyrelay_rays_per_s", rays / raycast_s}, {"bare_embree_rays_per_s", rays / bare_s},
                     {"speed_ratio", bare_s / raycast_s}, {"mismatch", bare_mismatch}};
    j["los_raster"] = {{"cells", cells}, {"skyrelay_s", sweep_s}, {"gdal_viewshed_s", gdal_s},
                       {"skyrelay_cells_per_s", cells / sweep_s}, {"gdal_cells_per_s", gdal_cells / gdal_s},
                       {"speed_ratio", (cells / sweep_s) / (gdal_cells / gdal_s)},
                       {"ray_cast_share", static_cast<double>(swept_rays) / std::max(1L, cells)},
                       {"sweep_vs_rays_mismatch", sweep_mismatch}, {"gdal_cells", gdal_cells},
                       {"gdal_disagree", gdal_disagree}};
    json rssi = json::object();
    for (const ModelTime& m : models)
      rssi[obstruction_model_name(m.model)] = {{"seconds_per_raster", m.seconds / sites.size()},
                                               {"over_los_raster", m.seconds / sweep_s}};
    j["rssi_raster"] = rssi;
    if (pre_s)
      j["csfub"] = {{"scenario", scenario.name}, {"candidates", candidates}, {"precompute_s", *pre_s},
                    {"cached_step_s", *cached_step_s}, {"exact_step_s", *exact_step_s},
                    {"cached_steps", cached_steps}, {"exact_steps", exact_steps}, {"note", csfub_note}};
    else
      j["csfub"] = {{"skipped", true}, {"note", csfub_note}};
    write_file_atomic(o.json, j.dump(2) + "\n");
  }
}

}  // namespace

void add_bench_commands(CLI::App& root) {
  auto o = std::make_shared<BenchOptions>();
  CLI::App* cmd = add_family(root, "bench");
  cmd->footer(
      "Threads: the global --threads (0: one per core). gdal_viewshed runs on one thread. Speed only: the "
      "answers are tested in the test suite.");
  cmd->add_option("--terrain", o->terrain,
                  "Terrain stack GeoTIFF (default: the Ireland stack from the shipped data, as `terrain prepare` "
                  "builds it; the CS-FUB figures need it)");
  cmd->add_option("--cache-dir", o->cache_dir, "Folder caching the default terrain stack between runs");
  cmd->add_option("--sites", o->sites, "Transmitter sites (a spiral around the scenario or grid centre)");
  cmd->add_option("--radius-m", o->radius_m, "Raster radius around each site, m");
  cmd->add_option("--tx-agl", o->tx_agl_m, "Transmitter height above ground, m");
  cmd->add_option("--repeats", o->repeats, "Timed repeats of each LOS measurement (medians)");
  cmd->add_option("--json", o->json, "Also write the figures as JSON here");
  cmd->callback([o] { run_bench(*o); });
}

}  // namespace skyrelay::cli
