// `skyrelay demo`: the main job on the default data, end to end.
//   1. the terrain stack of Ireland (cached), with its picture and summary;
//   2. a coverage raster and picture for a UAV at 120 m over the default scenario's region;
//   3. the CS-FUB cache of the default scenario (reused when valid), one seeded episode of
//      N*(t) with its CSV, GeoJSON and map figure, and the feasibility breakdown.
// It logs the data folder it used (the shipped Ireland data unless --data or
// $SKYRELAY_DATA says otherwise); --synthetic runs it on a seeded synthetic terrain.
#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "cli.h"
#include "coverage/coverage.h"
#include "propagation/validation.h"
#include "relay/csfub_output.h"
#include "relay/episode.h"
#include "relay/scenario.h"
#include "relay/world.h"
#include "terrain/prepare.h"
#include "terrain/synthetic.h"

namespace skyrelay::cli {
namespace {
namespace fs = std::filesystem;

/// Options of `demo`.
struct DemoOptions {
  std::string out_dir = "skyrelay-demo";  ///< folder for every output
  std::string scenario = kDefaultScenarioName;  ///< scenario file or built-in name
  std::optional<std::string> data_dir;    ///< data folder (default: the search path)
  /// User trajectory seed of the episode drawn in the figure. Episodes of the default
  /// scenario are often all-full or all-none; seed 6 shows all three classes.
  std::uint64_t seed = 6;
  int breakdown_episodes = 20;            ///< seeded episodes (1..N) of the reported breakdown
  double uav_agl_m = CoverageOptions{}.tx_agl_m;  ///< UAV height of the coverage raster, m above ground
  bool synthetic = false;                 ///< force the synthetic terrain
};

/// The real terrain stack of the data folder (cached beside the outputs).
TerrainStack real_terrain(const DemoOptions& o, const fs::path& tif) {
  PrepareOptions p;
  p.data_dir = find_data_dir(o.data_dir ? std::optional<fs::path>(*o.data_dir) : std::nullopt);
  spdlog::info("demo: data folder {}", fs::absolute(*p.data_dir).lexically_normal().string());
  PrepareResult r = prepare_terrain_cached(p, tif, progress());
  spdlog::info("demo: terrain stack {} ({}) -> {}", r.reused ? "reused" : "built", r.reason, tif.string());
  return std::move(r.stack);
}

/// A scenario on the synthetic terrain: the given scenario's parameters, its region's size
/// included (cut to 3/4 of the grid, in whole cell pairs, where the grid is smaller), with
/// the region centred on the grid and the base station 0.3 of the region's size south-west
/// of its centre.
Scenario synthetic_scenario(Scenario s, const TerrainStack& t) {
  const Point2 c = t.grid.centre();
  const double pair_m = 2 * t.grid.cell_m;
  const double fit_m = std::floor(0.75 * std::min(t.grid.cols, t.grid.rows) * t.grid.cell_m / pair_m) * pair_m;
  s.name = "synthetic";
  s.region.centre_e_m = c.e_m;
  s.region.centre_n_m = c.n_m;
  s.region.width_m = std::min(s.region.width_m, fit_m);
  s.region.height_m = std::min(s.region.height_m, fit_m);
  s.bs.e_m = c.e_m - 0.3 * s.region.width_m;
  s.bs.n_m = c.n_m - 0.3 * s.region.height_m;
  s.users.start_itm.clear();
  s.uav.start_itm.reset();
  return s;
}

void run_demo(const DemoOptions& o) {
  const auto t_all = std::chrono::steady_clock::now();
  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (ec) throw InputError(o.out_dir + ": cannot create the output folder: " + ec.message());
  const fs::path out(o.out_dir);

  // 1. Terrain.
  Scenario scenario = load_scenario(find_scenario_file(o.scenario));
  std::optional<TerrainStack> terrain;
  if (o.synthetic) {
    spdlog::warn("demo: results below are for a SYNTHETIC terrain, not Ireland (--synthetic)");
    terrain = make_synthetic_terrain({.cols = 160, .rows = 160});
    write_terrain_products(*terrain, out / "terrain_synthetic.tif");
    scenario = synthetic_scenario(scenario, *terrain);
    spdlog::info("demo: synthetic terrain -> {}", (out / "terrain_synthetic.tif").string());
  } else {
    terrain = real_terrain(o, out / "terrain.tif");
  }

  // 2. Relay world and a coverage raster from a UAV over the region centre.
  auto t0 = std::chrono::steady_clock::now();
  RelayWorld world(scenario, std::move(*terrain));
  spdlog::info("demo: LOS scene of {} x {} cells built in {:.2f} s", world.terrain().grid.cols,
               world.terrain().grid.rows, world.scene().build_seconds());
  CoverageOptions cov;
  cov.tx_itm = world.region().centre();
  cov.tx_agl_m = o.uav_agl_m;
  cov.rx_agl_m = scenario.users.height_m;
  cov.budget = world.access_budget();
  cov.model = world.access_links().model();
  t0 = std::chrono::steady_clock::now();
  const CoverageRaster raster = compute_coverage(world.access_links(), cov, progress());
  const double cov_s = seconds_since(t0);
  const std::string cov_stem = "coverage_uav" + std::to_string(static_cast<int>(o.uav_agl_m)) + "m";
  write_coverage_geotiff(raster, world.terrain(), out / (cov_stem + ".tif"));
  write_coverage_png(raster, world.terrain(), scenario.link.tau_access_dbm, out / (cov_stem + ".png"));
  std::size_t in_radius = 0, covered = 0;
  for (std::size_t i = 0; i < raster.rssi_dbm.size(); ++i) {
    if (raster.los[i] == 255) continue;
    ++in_radius;
    covered += raster.rssi_dbm[i] >= scenario.link.tau_access_dbm;
  }
  spdlog::info("demo: coverage from ({:.0f}, {:.0f}) at {:.0f} m AGL: {} of {} cells >= {:.0f} dBm ({:.3f} s) -> {}",
               cov.tx_itm.e_m, cov.tx_itm.n_m, o.uav_agl_m, covered, in_radius, scenario.link.tau_access_dbm, cov_s,
               (out / (cov_stem + ".tif")).string());

  // 3. CS-FUB: cache (reused when it matches), one episode, figure.
  const fs::path cache_path = out / (scenario.name + ".csfub");
  t0 = std::chrono::steady_clock::now();
  CacheOrigin origin;
  const CsfubCache cache = open_csfub_cache(world, cache_path, progress(), &origin);
  if (origin.reused)
    spdlog::info("demo: CS-FUB cache reused: {}", cache_path.string());
  else
    spdlog::info("demo: CS-FUB cache of {} candidates computed in {:.2f} s ({}) -> {}", cache.grid().size(),
                 seconds_since(t0), origin.reason, cache_path.string());
  const UserTrajectories users = generate_user_trajectories(scenario, world.terrain(), o.seed);
  write_users_csv(users, world.terrain(), out / "users.csv");
  const CachedCsfub cached(world, cache);
  t0 = std::chrono::steady_clock::now();
  const CsfubEpisode ep = run_csfub_cached(cached, users, -1, nullptr);
  const double ep_s = seconds_since(t0);
  std::vector<std::uint8_t> backhaul(cache.grid().size());
  for (std::size_t i = 0; i < backhaul.size(); ++i) backhaul[i] = cache.backhaul_ok(i);
  write_csfub_csv(ep, users, out / "csfub.csv");
  write_csfub_geojson(ep, world, users, out / "csfub.geojson");
  write_csfub_png(ep, world, users, backhaul, {}, out / "csfub.png");
  const auto b = ep.breakdown();
  const double n = static_cast<double>(ep.steps.size());
  spdlog::info("demo: CS-FUB over {} steps (seed {}): full {:.1f} %, partial {:.1f} %, none {:.1f} % "
               "({:.2f} us/step) -> {}",
               ep.steps.size(), o.seed, 100 * b[2] / n, 100 * b[1] / n, 100 * b[0] / n, 1e6 * ep_s / n,
               (out / "csfub.csv").string());
  // The feasibility breakdown over many episodes (seeds 1..N), as `csfub breakdown` gives it.
  if (o.breakdown_episodes > 0)
    spdlog::info("demo: CS-FUB breakdown over {} episodes (seeds 1-{}): {}", o.breakdown_episodes,
                 o.breakdown_episodes, breakdown_text(csfub_breakdown(world, cached, 1, o.breakdown_episodes).total));
  spdlog::info("demo: done in {:.1f} s; outputs in {}/", seconds_since(t_all), o.out_dir);
  spdlog::info("demo: to measure this machine against bare Embree and gdal_viewshed, run `skyrelay bench`");
}

}  // namespace

void add_demo_commands(CLI::App& root) {
  auto o = std::make_shared<DemoOptions>();
  CLI::App* cmd = add_family(root, "demo");
  cmd->footer("Outputs go to --out-dir; a second run reuses the terrain stack and the CS-FUB cache.");
  cmd->add_option("--out-dir", o->out_dir, "Folder for every output (created if missing)");
  cmd->add_option("--scenario", o->scenario, "Scenario TOML file, or a built-in name");
  cmd->add_option("--data", o->data_dir, "Data folder (default: the data search path, see docs/terrain.md)");
  cmd->add_option("--seed", o->seed, "User trajectory seed of the CS-FUB episode and figure")->check(trajectory_seed());
  cmd->add_option("--episodes", o->breakdown_episodes, "Seeded episodes (1..N) of the reported breakdown (0: none)")
      ->check(non_negative_integer());
  cmd->add_option("--uav-agl", o->uav_agl_m, "UAV height above ground for the coverage raster, m");
  cmd->add_flag("--synthetic", o->synthetic, "Use the seeded synthetic terrain instead of real data");
  cmd->callback([o] {
    require_finite(o->uav_agl_m, "--uav-agl");
    // Checked here, before the terrain is prepared, not first by the coverage step.
    if (o->uav_agl_m <= 0 || o->uav_agl_m > kMaxTerminalHeightM)
      throw InputError(fmt::format("--uav-agl {:g}: expected a height above ground in (0, {:g}] m", o->uav_agl_m,
                                   kMaxTerminalHeightM));
    run_demo(*o);
  });
}

}  // namespace skyrelay::cli
