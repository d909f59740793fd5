#pragma once
// Hand-built terrains and scenarios shared by the relay tests.
#include <cmath>
#include <memory>
#include <optional>
#include <string>

#include "relay/csfub.h"
#include "relay/scenario.h"
#include "relay/simulator.h"
#include "support/test_support.h"
#include "terrain/prepare.h"
#include "terrain/synthetic.h"
#include "terrain/terrain_stack.h"

namespace skyrelay::test {

/// A flat stack of `cols` x `rows` 400 m cells at `elev_m`, one land class, ITM-placed.
inline TerrainStack flat_terrain(int cols, int rows, double elev_m = 50.0, LandClass cls = LandClass::kOpen) {
  TerrainStack t;
  t.grid.west_m = 600'000.0;
  t.grid.north_m = 700'000.0;
  t.grid.cell_m = 400.0;
  t.grid.cols = cols;
  t.grid.rows = rows;
  t.epsg = 2157;
  t.elevation_m.assign(t.grid.size(), static_cast<float>(elev_m));
  t.landcover.assign(t.grid.size(), static_cast<std::uint8_t>(cls));
  t.source.assign(t.grid.size(), 0);
  t.source_names = {"synthetic"};
  return t;
}

/// A scenario whose region is the whole of `t` less `margin` cells on each side, with
/// the base station at the region centre unless given.
inline Scenario scenario_on(const TerrainStack& t, int margin = 1) {
  Scenario s;
  s.name = "test";
  const GridSpec& g = t.grid;
  s.region.width_m = (g.cols - 2 * margin) * g.cell_m;
  s.region.height_m = (g.rows - 2 * margin) * g.cell_m;
  s.region.centre_e_m = g.west_m + 0.5 * g.cols * g.cell_m;
  s.region.centre_n_m = g.north_m - 0.5 * g.rows * g.cell_m;
  s.bs.e_m = s.region.centre_e_m + 100.0;
  s.bs.n_m = s.region.centre_n_m + 100.0;
  s.terrain.stack = "in-memory";
  return s;
}

/// Synthetic hills (500 m relief), a lake, forest and a town, `cells` x `cells` 400 m cells.
inline TerrainStack hill_terrain(int cells, std::uint64_t seed) {
  SyntheticTerrainOptions o;
  o.cols = cells;
  o.rows = cells;
  o.seed = seed;
  o.relief_m = 500;
  return make_synthetic_terrain(o);
}

/// A scenario on hill_terrain: the region is the terrain less 2 cells on each side, 40-step
/// episodes, users fast (60 m/s) and starting independently, so that the bound binds.
inline Scenario hill_scenario(const TerrainStack& t) {
  Scenario s = scenario_on(t, 2);
  s.uav.steps = 40;
  s.users.speed_mps = 60;
  s.users.start_radius_m = 0;
  return s;
}

/// The default scenario on the real terrain, prepared once per test binary; nullptr
/// when the Ireland data is not reachable.
struct RealData {
  std::unique_ptr<RelayWorld> world;
  std::optional<CsfubCache> cache;
};
inline RealData* real_data() {
  static RealData* data = [] {
    auto* d = new RealData;
    const Scenario s = load_scenario(source_dir() / "assets" / "scenarios" / "lough-derg.toml");
    d->world = std::make_unique<RelayWorld>(s, resolve_scenario_terrain(s));
    d->cache.emplace(CsfubCache::compute(*d->world));
    return d;
  }();
  return data;
}

}  // namespace skyrelay::test
