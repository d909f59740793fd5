// Resolving a scenario's terrain reference (a prepared stack, or "auto").
#include <cmath>

#include "core/error.h"
#include "relay/scenario.h"
#include "terrain/prepare.h"

namespace skyrelay {

TerrainStack resolve_scenario_terrain(const Scenario& s, Progress* progress) {
  validate_scenario(s);
  TerrainStack stack;
  if (s.terrain.stack == "auto") {
    PrepareOptions p;
    const double half_w = 0.5 * s.region.width_m + s.terrain.margin_m;
    const double half_h = 0.5 * s.region.height_m + s.terrain.margin_m;
    p.west_m = s.region.centre_e_m - half_w;
    p.east_m = s.region.centre_e_m + half_w;
    p.south_m = s.region.centre_n_m - half_h;
    p.north_m = s.region.centre_n_m + half_h;
    stack = prepare_terrain(p, progress);
  } else {
    std::filesystem::path path = s.terrain.stack;
    if (path.is_relative() && !s.source_file.empty()) path = s.source_file.parent_path() / path;
    stack = load_terrain_stack(path);
  }
  validate_scenario_on_terrain(s, stack);
  return stack;
}

}  // namespace skyrelay
