#pragma once
// A relay scenario: operating region, base station, users, UAV, link model, candidate
// grid and terrain reference (docs/csfub.md). Every default lives in the structs below and
// nowhere else; a scenario TOML file (assets/scenarios/*.toml) overrides them.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "core/grid.h"
#include "core/progress.h"
#include "core/units.h"
#include "coverage/link.h"
#include "propagation/validation.h"
#include "terrain/terrain_stack.h"

namespace skyrelay {

/// Name of the built-in default scenario (assets/scenarios/lough-derg.toml).
inline constexpr const char* kDefaultScenarioName = "lough-derg";
/// Upper limit of an episode's length T, steps (uav.steps and every --steps option).
inline constexpr int kMaxEpisodeSteps = 1'000'000;
/// Throws InputError "--steps: expected 1..1000000 (or -1 for the scenario's T), got X"
/// unless `steps` is -1 or 1..kMaxEpisodeSteps: the check of every command's --steps.
void validate_steps_option(int steps);
/// Accepted ranges of scenario values (validate_scenario), besides the powers, gains and
/// heights of propagation/validation.h: a 1e6 m/s user walked for minutes a step.
inline constexpr double kMaxUserSpeedMps = 100.0;        ///< users.speed_mps
inline constexpr double kMaxStepSeconds = 3'600.0;       ///< uav.dt_s
/// users.pause_s: no pause outlasts the longest episode (kMaxEpisodeSteps of kMaxStepSeconds).
inline constexpr double kMaxPauseSeconds = kMaxStepSeconds * kMaxEpisodeSteps;
inline constexpr double kMinThresholdDbm = -200.0, kMaxThresholdDbm = 50.0;  ///< tau_access, tau_backhaul

/// The operating region: an axis-aligned rectangle in the terrain CRS (EPSG:2157). Its
/// edges must fall on the terrain's cell edges; users, the UAV and every candidate stay
/// inside it.
struct RegionConfig {
  /// Easting of the region centre, m (ITM). Default: the Lough Derg scenario.
  double centre_e_m = 583'200.0;
  /// Northing of the region centre, m (ITM).
  double centre_n_m = 688'800.0;
  /// East-west extent, m (a multiple of the terrain cell size).
  double width_m = 24'000.0;
  /// North-south extent, m (a multiple of the terrain cell size).
  double height_m = 24'000.0;
};

/// The ground base station that the UAV backhauls to.
struct BaseStationConfig {
  /// Easting of the mast, m (ITM). Must lie inside the region. The default stands on the
  /// western flank of the Arra Mountains above Killaloe, at the region's south-west
  /// corner: the ridge east of it shadows much of the region at low UAV altitudes, so
  /// that backhaul, not only access, limits service (docs/csfub.md, "Base-station
  /// placement").
  double e_m = 572'200.0;
  /// Northing of the mast, m (ITM).
  double n_m = 677'800.0;
  /// Antenna height above the terrain surface, m.
  double mast_m = 20.0;
  /// Transmit power, dBm.
  double tx_power_dbm = 43.0;
  /// Antenna gain, dBi (both ends of the backhaul use it as the transmit gain; the UAV's
  /// receive gain is link.uav_gain_dbi).
  double gain_dbi = 0.0;
};

/// Ground users and their mobility (random waypoint over land cells).
struct UsersConfig {
  /// Number of users U.
  int count = 3;
  /// Receiver height above the terrain surface, m.
  double height_m = 1.5;
  /// Walking/driving speed along the path, m/s.
  double speed_mps = 10.0;
  /// Pause at each waypoint, s.
  double pause_s = 0.0;
  /// Start spread, m: the users start at uniform land points within this distance of a
  /// common random land point (a crew dispatched to one area), then walk independently.
  /// 0 = every user starts on its own uniformly random land cell of the region. The
  /// default makes episodes mix feasibility classes: over seeds 1-20 of the default
  /// scenario each of full, partial and none holds >= 10 % of the steps and most episodes
  /// hold two classes or more; see docs/csfub.md, "Episodes that mix".
  double start_radius_m = 6'000.0;
  /// Optional fixed start positions (ITM E, N), one per user; empty = random (above).
  std::vector<Point2> start_itm;
};

/// UAV kinematics and episode length.
struct UavConfig {
  /// Displacement per action unit along E, m.
  double step_e_m = 25.0;
  /// Displacement per action unit along N, m.
  double step_n_m = 25.0;
  /// Displacement per action unit in altitude, m.
  double step_z_m = 5.0;
  /// Lowest altitude above the surface, m.
  double min_agl_m = 30.0;
  /// Highest altitude above the surface, m.
  double max_agl_m = 300.0;
  /// Episode length T, steps (1..kMaxEpisodeSteps).
  int steps = 600;
  /// Time step, s.
  double dt_s = 1.0;
  /// Start position (ITM E, N); unset = the region centre.
  std::optional<Point2> start_itm;
  /// Start altitude above the surface, m.
  double start_agl_m = 120.0;
};

/// Radio model and service thresholds (docs/propagation.md).
struct LinkConfig {
  /// Model of the access link (UAV to user): "knife-edge" (ITU-R P.526 at the mesh's
  /// true crest), "deygout" (P.526 construction over up to three edges) or "constant"
  /// (a fixed excess in NLOS). Not "rma-av": TR 36.777 RMa-AV describes a base station
  /// and an aerial UE, which the access link is not.
  ObstructionModel access_model = ObstructionModel::kKnifeEdge;
  /// Model of the backhaul (base station to UAV): any of the access models, or "rma-av"
  /// (3GPP TR 36.777 RMa-AV path loss, LoS/NLoS decided by terrain).
  ObstructionModel backhaul_model = ObstructionModel::kKnifeEdge;
  /// Apply the P.526 knife-edge loss J(nu) on line-of-sight paths too, whenever the
  /// first Fresnel zone is partly blocked (nu > -0.78; P.526 §4.1). Terrain models only.
  bool diffraction_on_los = LinkModel{}.diffraction_on_los;
  /// Effective Earth-radius factor k; inf means a flat Earth.
  double k_factor = kStandardK;
  /// Carrier frequency of both links, GHz.
  double freq_ghz = LinkBudget{}.freq_ghz;
  /// UAV transmit power on the access link, dBm.
  double access_tx_power_dbm = LinkBudget{}.tx_power_dbm;
  /// UAV antenna gain, dBi.
  double uav_gain_dbi = 0.0;
  /// User antenna gain, dBi.
  double user_gain_dbi = 0.0;
  /// Access threshold tau_a: a user is reachable at RSSI >= tau_a, dBm.
  double tau_access_dbm = -90.0;
  /// Backhaul threshold tau_b: the UAV is connected at RSSI >= tau_b, dBm.
  double tau_backhaul_dbm = -90.0;
  /// Excess loss of the "constant" obstruction model, dB.
  double constant_nlos_db = LinkModel{}.constant_nlos_db;
};

/// The CS-FUB candidate set P_t.
struct CandidateConfig {
  /// Horizontal grid spacing, m: a whole multiple of the terrain cell size, and the
  /// region's width and height whole multiples of it. The region is tiled into blocks of
  /// stride x stride cells (stride = spacing / cell) and a grid candidate sits at the
  /// centre of each block: a cell centre for an odd stride, a cell corner for an even one.
  double spacing_m = 400.0;
  /// Altitude levels above the surface, m, each within the UAV altitude limits.
  std::vector<double> altitudes_agl_m = {60.0, 120.0, 240.0};
  /// Add, each step, points above every user, the users' centroid and the centre of
  /// their minimum enclosing circle, at each level.
  bool dynamic = true;
};

/// Where the terrain comes from.
struct TerrainConfig {
  /// A prepared terrain stack GeoTIFF (relative paths are relative to the scenario
  /// file), or "auto" = prepare one from the data search path with the region's extent
  /// plus `margin_m`.
  std::string stack = "auto";
  /// Margin added around the region when stack = "auto", m.
  double margin_m = 4'000.0;
};

/// A complete scenario.
struct Scenario {
  /// Short name, used in outputs.
  std::string name = kDefaultScenarioName;
  RegionConfig region;
  BaseStationConfig bs;
  UsersConfig users;
  UavConfig uav;
  LinkConfig link;
  CandidateConfig candidates;
  TerrainConfig terrain;
  /// File it was read from (empty for the built-in defaults); not serialised.
  std::filesystem::path source_file;
  /// Command-line options that changed it after it was read ("--bs 0,0"), which messages
  /// name beside the file; not serialised.
  std::string overrides;
};

/// Reads a scenario TOML file over the defaults. Throws InputError naming the file and
/// the key for an unknown key, a wrong type, a non-finite or out-of-range value, or
/// inverted altitude limits.
Scenario load_scenario(const std::filesystem::path& path);
/// Parses scenario TOML text; `origin` names it in error messages.
Scenario parse_scenario(const std::string& toml_text, const std::string& origin);
/// Checks the values that need no terrain (finite, positive, ordered). Throws InputError.
void validate_scenario(const Scenario& s);
/// How error messages name the scenario: its file, or "scenario '<name>'" for one built in code.
std::string scenario_origin(const Scenario& s);
/// The resolved scenario as TOML (every field, defaults included); parse_scenario of the
/// result gives the same scenario.
std::string scenario_to_toml(const Scenario& s);
/// The terrain stack file a scenario names (terrain.stack other than "auto"): a relative
/// path is taken from the scenario file's folder.
std::filesystem::path scenario_stack_file(const Scenario& s);
/// terrain.stack as a path that names the same file from any folder: "auto" and absolute
/// paths unchanged, a relative one made absolute from the scenario file's folder with its
/// symbolic links and "..", "." resolved as the file system does.
std::string scenario_stack_anywhere(const Scenario& s);
/// The files a command reads a scenario from, as (what names it, path) pairs: its TOML file
/// ("--scenario") and the stack that terrain.stack names (none for "auto"). Commands check
/// that no output of theirs is one of them.
std::vector<std::pair<std::string, std::string>> scenario_input_files(const Scenario& s);

/// The region's cells on the terrain grid (cell size = terrain cell). Throws InputError
/// if the region does not lie on the terrain's cell edges or leaves the terrain.
GridSpec region_grid(const Scenario& s, const TerrainStack& terrain);
/// Checks the scenario against its terrain: region inside the terrain and aligned to its
/// cells, base station and UAV start inside the region, the region holds land, fixed
/// user starts on land. Throws InputError naming the scenario file.
void validate_scenario_on_terrain(const Scenario& s, const TerrainStack& terrain);

/// Text that identifies everything a CS-FUB cache depends on (region, base station,
/// user height, link model, thresholds, candidate grid), canonical and stable.
std::string csfub_cache_key_text(const Scenario& s);

/// Radio settings derived from the scenario.
LinkModel access_link_model(const Scenario& s);
LinkModel backhaul_link_model(const Scenario& s);
LinkBudget access_budget(const Scenario& s);
LinkBudget backhaul_budget(const Scenario& s);

}  // namespace skyrelay

namespace skyrelay {
/// Resolves a scenario argument: an existing file as given, else a built-in name
/// ("lough-derg" -> assets/scenarios/lough-derg.toml) searched under the working
/// directory and the source tree above the running executable. InputError listing the
/// places tried otherwise.
std::filesystem::path find_scenario_file(const std::string& name_or_path);
}  // namespace skyrelay
