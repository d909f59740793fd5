#include "relay/world.h"

#include <algorithm>
#include <string>

#include "core/error.h"
#include "core/parallel.h"
#include "terrain/prepare.h"

namespace skyrelay {

std::array<int, 3> action_vector(int action) {
  if (action < 0 || action >= kActionCount)
    throw InputError("action index " + std::to_string(action) + " is outside 0..26");
  return {action / 9 - 1, (action / 3) % 3 - 1, action % 3 - 1};
}

int action_index(int d_e, int d_n, int d_z) {
  auto ok = [](int v) { return v >= -1 && v <= 1; };
  if (!ok(d_e) || !ok(d_n) || !ok(d_z))
    throw InputError("action (" + std::to_string(d_e) + ", " + std::to_string(d_n) + ", " + std::to_string(d_z) +
                     "): each component must be -1, 0 or 1");
  return 9 * (d_e + 1) + 3 * (d_n + 1) + (d_z + 1);
}

RelayWorld::RelayWorld(Scenario scenario, TerrainStack terrain)
    : scenario_(std::move(scenario)), terrain_(std::move(terrain)) {
  validate_scenario(scenario_);
  validate_scenario_on_terrain(scenario_, terrain_);
  region_ = region_grid(scenario_, terrain_);
  LosOptions los;
  los.k_factor = scenario_.link.k_factor;
  scene_ = std::make_unique<LosScene>(terrain_, los);
  access_ = std::make_unique<LinkEvaluator>(*scene_, access_link_model(scenario_));
  backhaul_ = std::make_unique<LinkEvaluator>(*scene_, backhaul_link_model(scenario_));
  access_budget_ = skyrelay::access_budget(scenario_);
  backhaul_budget_ = skyrelay::backhaul_budget(scenario_);
  bs_ = above_surface(scenario_.bs.e_m, scenario_.bs.n_m, scenario_.bs.mast_m);
}

Point3 RelayWorld::above_surface(double e_m, double n_m, double agl_m) const {
  return {e_m, n_m, terrain_.surface_elevation_m(e_m, n_m) + agl_m};
}

UavState RelayWorld::uav_start() const {
  const Point2 p = scenario_.uav.start_itm.value_or(region_.centre());
  return {p.e_m, p.n_m, scenario_.uav.start_agl_m};
}

UavState RelayWorld::apply_action(const UavState& s, int action) const {
  const auto d = action_vector(action);
  const UavConfig& u = scenario_.uav;
  // Clamp to the closed region extent, kept a millimetre inside so that the position
  // always maps to a region cell.
  constexpr double kInside_m = 1e-3;
  UavState n;
  n.e_m = std::clamp(s.e_m + d[0] * u.step_e_m, region_.west_m + kInside_m, region_.east_m() - kInside_m);
  n.n_m = std::clamp(s.n_m + d[1] * u.step_n_m, region_.south_m() + kInside_m, region_.north_m - kInside_m);
  n.agl_m = std::clamp(s.agl_m + d[2] * u.step_z_m, u.min_agl_m, u.max_agl_m);
  return n;
}

double RelayWorld::access_rssi_dbm(const Point3& uav, const Point3& user) const {
  return access_->evaluate(uav, user, access_budget_).rssi_dbm;
}

void RelayWorld::access_ok_batch(std::span<const Segment> segs, std::span<std::uint8_t> ok) const {
  SKYRELAY_CHECK(ok.size() == segs.size(), "one result per link");
  std::vector<std::uint8_t> los(segs.size());
  scene_->visible_batch(segs, los);
  parallel::for_range(tbb::blocked_range<std::size_t>(0, segs.size(), 256), [&](const tbb::blocked_range<std::size_t>& br) {
    for (std::size_t k = br.begin(); k != br.end(); ++k)
      ok[k] = access_ok(access_->evaluate_known_los(segs[k].a, segs[k].b, los[k] != 0, access_budget_).rssi_dbm);
  });
}

double RelayWorld::backhaul_rssi_dbm(const Point3& uav) const {
  return backhaul_->evaluate(bs_, uav, backhaul_budget_).rssi_dbm;
}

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
    try {
      stack = prepare_terrain(p, progress);
    } catch (const InputError& e) {
      throw InputError(scenario_origin(s) + ": terrain.stack = \"auto\" (the region and terrain.margin_m): " +
                       e.what());
    }
  } else {
    stack = load_terrain_stack(scenario_stack_file(s));
  }
  validate_scenario_on_terrain(s, stack);
  return stack;
}


std::unique_ptr<RelayWorld> open_relay_world(const Scenario& s, Progress* progress) {
  TerrainStack t = resolve_scenario_terrain(s, progress);
  return std::make_unique<RelayWorld>(s, std::move(t));
}

}  // namespace skyrelay
