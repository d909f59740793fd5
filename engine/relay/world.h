#pragma once
// The relay world of one scenario: its terrain, the LOS scene built once over it, one
// link evaluator per link type (access, backhaul) with its budget, the base station, and
// the UAV's kinematics (27 discrete actions). Everything that evaluates a link in the
// relay (simulator, CS-FUB, datasets) goes through one RelayWorld.
#include <array>
#include <memory>
#include <span>

#include "core/geometry.h"
#include "core/grid.h"
#include "core/progress.h"
#include "coverage/link.h"
#include "raycast/los_scene.h"
#include "relay/scenario.h"
#include "terrain/terrain_stack.h"

namespace skyrelay {

/// Number of discrete UAV actions, {-1, 0, 1}^3.
inline constexpr int kActionCount = 27;
/// Index of the hover action (0, 0, 0).
inline constexpr int kHoverAction = 13;

/// Action index -> unit displacement (dE, dN, dZ), each in {-1, 0, 1}:
/// a = 9 (dE + 1) + 3 (dN + 1) + (dZ + 1), so 0 = (-1,-1,-1), 13 = hover, 26 = (1,1,1).
/// Throws InputError for a outside 0..26.
std::array<int, 3> action_vector(int action);
/// Inverse of action_vector. Throws InputError unless every component is in {-1, 0, 1}.
int action_index(int d_e, int d_n, int d_z);

/// UAV state: horizontal position in the terrain CRS and altitude above the surface.
struct UavState {
  double e_m = 0.0;
  double n_m = 0.0;
  double agl_m = 0.0;
};

/// Everything the relay needs to evaluate links in one scenario. Owns the terrain, the
/// LOS scene (built once, with the scenario's k) and one LinkEvaluator per link type.
/// Thread-safe for concurrent evaluation. Not movable (the evaluators hold references).
class RelayWorld {
 public:
  /// Validates the scenario on the terrain (InputError) and builds the LOS scene.
  RelayWorld(Scenario scenario, TerrainStack terrain);
  RelayWorld(const RelayWorld&) = delete;
  RelayWorld& operator=(const RelayWorld&) = delete;

  [[nodiscard]] const Scenario& scenario() const { return scenario_; }
  [[nodiscard]] const TerrainStack& terrain() const { return terrain_; }
  [[nodiscard]] const LosScene& scene() const { return *scene_; }
  /// Region cells (terrain cell size); also the CS-FUB receiver grid.
  [[nodiscard]] const GridSpec& region() const { return region_; }
  [[nodiscard]] const LinkEvaluator& access_links() const { return *access_; }
  [[nodiscard]] const LinkEvaluator& backhaul_links() const { return *backhaul_; }
  [[nodiscard]] const LinkBudget& access_budget() const { return access_budget_; }
  [[nodiscard]] const LinkBudget& backhaul_budget() const { return backhaul_budget_; }
  /// Base-station antenna, m AMSL (surface + mast).
  [[nodiscard]] const Point3& bs() const { return bs_; }
  /// Point `agl_m` above the terrain surface at (e, n), z in m AMSL.
  [[nodiscard]] Point3 above_surface(double e_m, double n_m, double agl_m) const;
  /// UAV state -> antenna position, m AMSL.
  [[nodiscard]] Point3 uav_position(const UavState& s) const { return above_surface(s.e_m, s.n_m, s.agl_m); }
  /// The scenario's UAV start state (region centre unless uav.start_itm is set).
  [[nodiscard]] UavState uav_start() const;

  /// Applies action `a` (see action_vector) for one step: moves by the step sizes,
  /// clamps E/N to the region's extent and the altitude to [min_agl_m, max_agl_m].
  /// The UAV keeps its AGL altitude over changing ground.
  [[nodiscard]] UavState apply_action(const UavState& s, int action) const;

  /// Access RSSI, dBm, from a UAV at `uav` to a user at `user` (both m AMSL).
  [[nodiscard]] double access_rssi_dbm(const Point3& uav, const Point3& user) const;
  /// AccessOK of many links at once, UAV at segs[k].a, user at segs[k].b (m AMSL):
  /// ok[k] = 1 iff access_rssi_dbm(a, b) meets tau_a. LOS is cast as one batch, the links
  /// are evaluated in parallel; the result does not depend on the thread count.
  void access_ok_batch(std::span<const Segment> segs, std::span<std::uint8_t> ok) const;
  /// Backhaul RSSI, dBm, from the base station to a UAV at `uav`.
  [[nodiscard]] double backhaul_rssi_dbm(const Point3& uav) const;
  [[nodiscard]] bool access_ok(double rssi_dbm) const { return rssi_dbm >= scenario_.link.tau_access_dbm; }
  [[nodiscard]] bool backhaul_ok(double rssi_dbm) const { return rssi_dbm >= scenario_.link.tau_backhaul_dbm; }

 private:
  Scenario scenario_;
  TerrainStack terrain_;
  GridSpec region_;
  std::unique_ptr<LosScene> scene_;
  std::unique_ptr<LinkEvaluator> access_, backhaul_;
  LinkBudget access_budget_, backhaul_budget_;
  Point3 bs_;
};

/// Loads or prepares the scenario's terrain (see TerrainConfig) and validates the
/// scenario on it. Throws InputError.
TerrainStack resolve_scenario_terrain(const Scenario& s, Progress* progress = nullptr);

/// The scenario's world: resolve_scenario_terrain, then the LOS scene and link evaluators.
std::unique_ptr<RelayWorld> open_relay_world(const Scenario& s, Progress* progress = nullptr);

}  // namespace skyrelay
