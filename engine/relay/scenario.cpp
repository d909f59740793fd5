#include "relay/scenario.h"

#include <concepts>
#include <type_traits>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "core/atomic_file.h"
#include "raycast/los_scene.h"
#include "core/config.h"
#include "core/error.h"
#include "core/read_file.h"
#include "propagation/validation.h"

namespace skyrelay {
namespace {

using config::FieldUse;
using config::kKeyed;
using config::kPlain;
std::string num(double v) { return config::number_text(v); }

}  // namespace

// ---- the field table ---------------------------------------------------------------

/// Every scenario field, once: its table, its key, the member it binds and how it is
/// used. Parsing, printing and the cache key are visitors over this one list, so a new
/// field is added here and nowhere else (besides its struct, default and doc comment).
/// Top-level keys come first: every field after a `table()` call belongs to that table.
/// `S` is Scenario or const Scenario. Outside the anonymous namespace, so that the
/// config reader (core/config.h) finds it by argument-dependent lookup.
template <class S, class Visitor>
  requires std::same_as<std::remove_const_t<S>, Scenario>
void for_each_field(S& s, Visitor& v) {
  v.field("name", s.name, kPlain);
  v.table("region");
  v.field("centre_e_m", s.region.centre_e_m, kKeyed);
  v.field("centre_n_m", s.region.centre_n_m, kKeyed);
  v.field("width_m", s.region.width_m, kKeyed);
  v.field("height_m", s.region.height_m, kKeyed);
  v.table("bs");
  v.field("e_m", s.bs.e_m, kKeyed);
  v.field("n_m", s.bs.n_m, kKeyed);
  v.field("mast_m", s.bs.mast_m, kKeyed);
  v.field("tx_power_dbm", s.bs.tx_power_dbm, kKeyed);
  v.field("gain_dbi", s.bs.gain_dbi, kKeyed);
  v.table("users");
  v.field("count", s.users.count, kPlain);
  v.field("height_m", s.users.height_m, kKeyed);
  v.field("speed_mps", s.users.speed_mps, kPlain);
  v.field("pause_s", s.users.pause_s, kPlain);
  v.field("start_radius_m", s.users.start_radius_m, kPlain);
  v.field("start_itm", s.users.start_itm, kPlain);
  v.table("uav");
  v.field("step_e_m", s.uav.step_e_m, kPlain);
  v.field("step_n_m", s.uav.step_n_m, kPlain);
  v.field("step_z_m", s.uav.step_z_m, kPlain);
  v.field("min_agl_m", s.uav.min_agl_m, kPlain);
  v.field("max_agl_m", s.uav.max_agl_m, kPlain);
  v.field("steps", s.uav.steps, kPlain);
  v.field("dt_s", s.uav.dt_s, kPlain);
  v.field("start_itm", s.uav.start_itm, kPlain);
  v.field("start_agl_m", s.uav.start_agl_m, kPlain);
  v.table("link");
  v.field("access_model", s.link.access_model, kKeyed);
  v.field("backhaul_model", s.link.backhaul_model, kKeyed);
  v.field("diffraction_on_los", s.link.diffraction_on_los, kKeyed);
  v.field("k_factor", s.link.k_factor, FieldUse{.cache_key = true, .allow_inf = true});
  v.field("freq_ghz", s.link.freq_ghz, kKeyed);
  v.field("access_tx_power_dbm", s.link.access_tx_power_dbm, kKeyed);
  v.field("uav_gain_dbi", s.link.uav_gain_dbi, kKeyed);
  v.field("user_gain_dbi", s.link.user_gain_dbi, kKeyed);
  v.field("tau_access_dbm", s.link.tau_access_dbm, kKeyed);
  v.field("tau_backhaul_dbm", s.link.tau_backhaul_dbm, kKeyed);
  v.field("constant_nlos_db", s.link.constant_nlos_db, kKeyed);
  v.table("candidates");
  v.field("spacing_m", s.candidates.spacing_m, kKeyed);
  v.field("altitudes_agl_m", s.candidates.altitudes_agl_m, kKeyed);
  v.field("dynamic", s.candidates.dynamic, kPlain);  // per-step candidates are never cached
  v.table("terrain");  // the terrain enters the cache key through its content hash
  v.field("stack", s.terrain.stack, kPlain);
  v.field("margin_m", s.terrain.margin_m, kPlain);
  v.end();
}

namespace {

void require(bool ok, const Scenario& s, const std::string& key, const std::string& expect) {
  if (!ok) throw InputError(scenario_origin(s) + ": key '" + key + "': " + expect);
}

}  // namespace

Scenario parse_scenario(const std::string& toml_text, const std::string& origin) {
  Scenario s;
  config::parse_toml(s, toml_text, origin);
  s.source_file = origin;
  validate_scenario(s);
  return s;
}

Scenario load_scenario(const std::filesystem::path& path) {
  Scenario s = parse_scenario(read_text_input_file(path, "a scenario TOML file"), path.string());
  s.source_file = path;
  return s;
}

std::string scenario_origin(const Scenario& s) {
  const std::string file = s.source_file.empty() ? std::string("scenario '" + s.name + "'") : s.source_file.string();
  return s.overrides.empty() ? file : file + " with " + s.overrides;
}

void validate_steps_option(int steps) {
  if (steps < -1 || steps == 0 || steps > kMaxEpisodeSteps)
    throw InputError("--steps: expected 1.." + std::to_string(kMaxEpisodeSteps) +
                     " (or -1 for the scenario's T), got " + std::to_string(steps));
}

void validate_scenario(const Scenario& s) {
  require(is_file_name_safe(s.name), s, "name",
          "expected a file-name-safe name (letters, digits, '.', '_', '-'; it names the scenario's cache files), "
          "got '" + s.name + "'");
  require(s.region.width_m > 0, s, "region.width_m", "expected > 0");
  require(s.region.height_m > 0, s, "region.height_m", "expected > 0");
  auto in_range = [&](double v, double lo, double hi, const char* key, const char* unit) {
    if (v >= lo && v <= hi) return;
    std::ostringstream os;
    os << "expected " << lo << ".." << hi << " " << unit << ", got " << v;
    require(false, s, key, os.str());
  };
  in_range(s.bs.mast_m, 0.0, kMaxTerminalHeightM, "bs.mast_m", "m");
  in_range(s.bs.tx_power_dbm, kMinPowerDbm, kMaxPowerDbm, "bs.tx_power_dbm", "dBm");
  in_range(s.bs.gain_dbi, kMinGainDbi, kMaxGainDbi, "bs.gain_dbi", "dBi");
  require(s.users.count >= 1 && s.users.count <= 64, s, "users.count", "expected 1..64 users");
  in_range(s.users.height_m, 0.0, kMaxTerminalHeightM, "users.height_m", "m");
  require(s.users.speed_mps > 0, s, "users.speed_mps", "expected > 0");
  in_range(s.users.speed_mps, 0.0, kMaxUserSpeedMps, "users.speed_mps", "m/s");
  in_range(s.users.pause_s, 0.0, kMaxPauseSeconds, "users.pause_s", "s");
  // The users' common point lies in the region, so a wider disc only wastes draws.
  const double diagonal_m = std::hypot(s.region.width_m, s.region.height_m);
  in_range(s.users.start_radius_m, 0.0, diagonal_m, "users.start_radius_m", "m (0 to the region's diagonal)");
  require(s.users.start_itm.empty() || static_cast<int>(s.users.start_itm.size()) == s.users.count, s,
          "users.start_itm", "expected one [E, N] per user (users.count = " + std::to_string(s.users.count) + ")");
  // A step is at most the region's extent on its axis: a longer one leaves the region in one move.
  require(s.uav.step_e_m > 0, s, "uav.step_e_m", "expected > 0");
  in_range(s.uav.step_e_m, 0.0, s.region.width_m, "uav.step_e_m", "m (up to region.width_m)");
  require(s.uav.step_n_m > 0, s, "uav.step_n_m", "expected > 0");
  in_range(s.uav.step_n_m, 0.0, s.region.height_m, "uav.step_n_m", "m (up to region.height_m)");
  require(s.uav.step_z_m > 0, s, "uav.step_z_m", "expected > 0");
  in_range(s.uav.step_z_m, 0.0, kMaxTerminalHeightM, "uav.step_z_m", "m");
  require(s.uav.min_agl_m > 0, s, "uav.min_agl_m", "expected > 0");
  in_range(s.uav.max_agl_m, 0.0, kMaxTerminalHeightM, "uav.max_agl_m", "m");
  require(s.uav.min_agl_m <= s.uav.max_agl_m, s, "uav.min_agl_m",
          "altitude limits inverted: min_agl_m " + num(s.uav.min_agl_m) + " > max_agl_m " + num(s.uav.max_agl_m));
  require(s.uav.start_agl_m >= s.uav.min_agl_m && s.uav.start_agl_m <= s.uav.max_agl_m, s, "uav.start_agl_m",
          "expected within [min_agl_m, max_agl_m]");
  require(s.uav.steps >= 1 && s.uav.steps <= kMaxEpisodeSteps, s, "uav.steps",
          "expected 1.." + std::to_string(kMaxEpisodeSteps) + ", got " + std::to_string(s.uav.steps));
  require(s.uav.dt_s > 0, s, "uav.dt_s", "expected > 0");
  in_range(s.uav.dt_s, 0.0, kMaxStepSeconds, "uav.dt_s", "s");
  require(s.link.access_model != ObstructionModel::kRmaAv, s, "link.access_model",
          "rma-av (3GPP TR 36.777) models a base station and an aerial UE, so it applies to link.backhaul_model "
          "only; expected knife-edge, deygout or constant");
  require(s.link.k_factor >= kMinKFactor, s, "link.k_factor",
          "expected >= " + config::number_text(kMinKFactor) + " (inf = flat Earth)");
  in_range(s.link.freq_ghz, kMinFreqGhz, kMaxFreqGhz, "link.freq_ghz", "GHz");
  in_range(s.link.access_tx_power_dbm, kMinPowerDbm, kMaxPowerDbm, "link.access_tx_power_dbm", "dBm");
  in_range(s.link.uav_gain_dbi, kMinGainDbi, kMaxGainDbi, "link.uav_gain_dbi", "dBi");
  in_range(s.link.user_gain_dbi, kMinGainDbi, kMaxGainDbi, "link.user_gain_dbi", "dBi");
  in_range(s.link.tau_access_dbm, kMinThresholdDbm, kMaxThresholdDbm, "link.tau_access_dbm", "dBm");
  in_range(s.link.tau_backhaul_dbm, kMinThresholdDbm, kMaxThresholdDbm, "link.tau_backhaul_dbm", "dBm");
  require(s.link.constant_nlos_db >= 0, s, "link.constant_nlos_db", "expected >= 0");
  require(s.candidates.spacing_m > 0, s, "candidates.spacing_m", "expected > 0");
  require(!s.candidates.altitudes_agl_m.empty(), s, "candidates.altitudes_agl_m", "expected at least one level");
  for (std::size_t i = 0; i < s.candidates.altitudes_agl_m.size(); ++i) {
    const double a = s.candidates.altitudes_agl_m[i];
    require(a >= s.uav.min_agl_m && a <= s.uav.max_agl_m, s, "candidates.altitudes_agl_m",
            "level " + num(a) + " m is outside the UAV altitude limits");
    for (std::size_t j = 0; j < i; ++j)
      require(s.candidates.altitudes_agl_m[j] != a, s, "candidates.altitudes_agl_m",
              "level " + num(a) + " m is given twice (every level adds a copy of the grid)");
  }
  require(!s.terrain.stack.empty(), s, "terrain.stack", "expected a path or \"auto\"");
  require(s.terrain.margin_m >= 0, s, "terrain.margin_m", "expected >= 0");
}

std::string scenario_to_toml(const Scenario& s) {
  return config::to_toml(s, "skyrelay scenario (resolved: every field, defaults included)");
}

std::filesystem::path scenario_stack_file(const Scenario& s) {
  std::filesystem::path path = s.terrain.stack;
  if (path.is_relative() && !s.source_file.empty()) path = s.source_file.parent_path() / path;
  return path;
}

std::string scenario_stack_anywhere(const Scenario& s) {
  if (s.terrain.stack == "auto" || std::filesystem::path(s.terrain.stack).is_absolute()) return s.terrain.stack;
  const std::filesystem::path p = std::filesystem::absolute(scenario_stack_file(s));
  std::error_code ec;
  const std::filesystem::path resolved = std::filesystem::weakly_canonical(p, ec);
  return (ec ? p : resolved).string();
}

std::vector<std::pair<std::string, std::string>> scenario_input_files(const Scenario& s) {
  std::vector<std::pair<std::string, std::string>> files;
  if (!s.source_file.empty()) files.emplace_back("--scenario", s.source_file.string());
  if (s.terrain.stack != "auto") files.emplace_back("terrain.stack", scenario_stack_anywhere(s));
  return files;
}

std::string csfub_cache_key_text(const Scenario& s) { return config::key_text(s, "csfub-key-v3"); }

GridSpec region_grid(const Scenario& s, const TerrainStack& terrain) {
  const GridSpec& tg = terrain.grid;
  const std::string origin = scenario_origin(s);
  const double west = s.region.centre_e_m - 0.5 * s.region.width_m;
  const double north = s.region.centre_n_m + 0.5 * s.region.height_m;
  const double c0 = (west - tg.west_m) / tg.cell_m, r0 = (tg.north_m - north) / tg.cell_m;
  const double nc = s.region.width_m / tg.cell_m, nr = s.region.height_m / tg.cell_m;
  const std::string extent = num(s.region.width_m) + " x " + num(s.region.height_m) + " m";
  if (std::round(nc) < 1 || std::round(nr) < 1)
    throw InputError(origin + ": region (" + extent + ") is smaller than one " + num(tg.cell_m) +
                     " m terrain cell across");
  auto whole = [](double v) { return std::abs(v - std::round(v)) < 1e-6; };
  if (!whole(c0) || !whole(r0) || !whole(nc) || !whole(nr))
    throw InputError(origin + ": region (centre " + num(s.region.centre_e_m) + ", " + num(s.region.centre_n_m) +
                     ", " + extent + ") does not fall on the terrain's " + num(tg.cell_m) + " m cell edges");
  // The extent check runs in double, before any cast to int: a huge region must give
  // InputError, not an overflowed cell count.
  const double fc0 = std::round(c0), fr0 = std::round(r0), fnc = std::round(nc), fnr = std::round(nr);
  if (fc0 < 0 || fr0 < 0 || fc0 + fnc > tg.cols || fr0 + fnr > tg.rows)
    throw InputError(origin + ": region E " + num(west) + "-" + num(west + s.region.width_m) + ", N " +
                     num(north - s.region.height_m) + "-" + num(north) + " lies outside the terrain (E " +
                     num(tg.west_m) + "-" + num(tg.east_m()) + ", N " + num(tg.south_m()) + "-" +
                     num(tg.north_m) + ")");
  // The LOS mesh joins the cell centres, so positions in the terrain's outermost half-cell
  // lie off it; a region on cell edges keeps clear of them one cell in.
  if (fc0 < 1 || fr0 < 1 || fc0 + fnc > tg.cols - 1 || fr0 + fnr > tg.rows - 1)
    throw InputError(origin + ": region E " + num(west) + "-" + num(west + s.region.width_m) + ", N " +
                     num(north - s.region.height_m) + "-" + num(north) + " reaches the terrain's outermost cells; " +
                     "the LOS mesh joins the cell centres, so keep the region one cell inside the terrain (E " +
                     num(tg.west_m + tg.cell_m) + "-" + num(tg.east_m() - tg.cell_m) + ", N " +
                     num(tg.south_m() + tg.cell_m) + "-" + num(tg.north_m - tg.cell_m) + ")");
  GridSpec g;
  g.cell_m = tg.cell_m;
  g.west_m = tg.west_m + fc0 * tg.cell_m;
  g.north_m = tg.north_m - fr0 * tg.cell_m;
  g.cols = static_cast<int>(fnc);
  g.rows = static_cast<int>(fnr);
  return g;
}

void validate_scenario_on_terrain(const Scenario& s, const TerrainStack& terrain) {
  const std::string origin = scenario_origin(s);
  const GridSpec g = region_grid(s, terrain);
  const double cell_ratio = s.candidates.spacing_m / g.cell_m;
  if (std::abs(cell_ratio - std::round(cell_ratio)) > 1e-9 || std::round(cell_ratio) < 1)
    throw InputError(origin + ": key 'candidates.spacing_m': " + num(s.candidates.spacing_m) +
                     " m is not a whole multiple of the terrain cell (" + num(g.cell_m) + " m)");
  // The candidate blocks must tile the region exactly, with at least one site.
  const double stride = std::round(cell_ratio);
  if (stride > g.cols || stride > g.rows || std::fmod(g.cols, stride) != 0 || std::fmod(g.rows, stride) != 0)
    throw InputError(origin + ": key 'candidates.spacing_m': the region (" + num(s.region.width_m) + " x " +
                     num(s.region.height_m) + " m) is not a whole, non-zero multiple of the candidate spacing (" +
                     num(s.candidates.spacing_m) + " m) in both directions");
  auto inside = [&](const Point2& p) {
    return p.e_m >= g.west_m && p.e_m < g.east_m() && p.n_m > g.south_m() && p.n_m <= g.north_m;
  };
  auto land_at = [&](const Point2& p) {
    const auto c = terrain.grid.cell_from_itm(p.e_m, p.n_m);
    return c && terrain.landclass_at(c->col, c->row) != LandClass::kWater;
  };
  if (!inside({s.bs.e_m, s.bs.n_m}))
    throw InputError(origin + ": key 'bs': base station (" + num(s.bs.e_m) + ", " + num(s.bs.n_m) +
                     ") lies outside the region");
  if (s.uav.start_itm && !inside(*s.uav.start_itm))
    throw InputError(origin + ": key 'uav.start_itm': (" + num(s.uav.start_itm->e_m) + ", " +
                     num(s.uav.start_itm->n_m) + ") lies outside the region");
  for (std::size_t u = 0; u < s.users.start_itm.size(); ++u) {
    const Point2& p = s.users.start_itm[u];
    if (!inside(p))
      throw InputError(origin + ": key 'users.start_itm': user " + std::to_string(u) + " start (" + num(p.e_m) +
                       ", " + num(p.n_m) + ") lies outside the region");
    if (!land_at(p))
      throw InputError(origin + ": key 'users.start_itm': user " + std::to_string(u) + " start (" + num(p.e_m) +
                       ", " + num(p.n_m) + ") is on water; users move over land only");
  }
  std::size_t land = 0;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c)
      land += land_at(g.itm_from_cell(c, r)) ? 1 : 0;
  if (land == 0) throw InputError(origin + ": the region holds no land cell; users move over land only");
}

LinkModel access_link_model(const Scenario& s) {
  LinkModel m;
  m.model = s.link.access_model;
  m.constant_nlos_db = s.link.constant_nlos_db;
  m.diffraction_on_los = s.link.diffraction_on_los;
  m.landcover_at_ground = true;
  return m;
}

LinkModel backhaul_link_model(const Scenario& s) {
  LinkModel m = access_link_model(s);
  m.model = s.link.backhaul_model;
  m.landcover_at_ground = false;
  return m;
}

LinkBudget access_budget(const Scenario& s) {
  LinkBudget b;
  b.tx_power_dbm = s.link.access_tx_power_dbm;
  b.tx_gain_dbi = s.link.uav_gain_dbi;
  b.rx_gain_dbi = s.link.user_gain_dbi;
  b.freq_ghz = s.link.freq_ghz;
  return b;
}

LinkBudget backhaul_budget(const Scenario& s) {
  LinkBudget b;
  b.tx_power_dbm = s.bs.tx_power_dbm;
  b.tx_gain_dbi = s.bs.gain_dbi;
  b.rx_gain_dbi = s.link.uav_gain_dbi;
  b.freq_ghz = s.link.freq_ghz;
  return b;
}

}  // namespace skyrelay

namespace skyrelay {
std::filesystem::path find_scenario_file(const std::string& name_or_path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_regular_file(name_or_path, ec)) return name_or_path;
  std::vector<fs::path> tried{name_or_path};
  if (name_or_path.find('/') == std::string::npos) {
    std::string file = name_or_path;
    if (!file.ends_with(".toml")) file.append(".toml");
    std::vector<fs::path> roots{fs::current_path(ec)};
    for (fs::path p = fs::read_symlink("/proc/self/exe", ec).parent_path(); !p.empty() && p != p.root_path();
         p = p.parent_path())
      roots.push_back(p);
    for (const fs::path& r : roots) {
      const fs::path c = r / "assets" / "scenarios" / file;
      tried.push_back(c);
      if (fs::is_regular_file(c, ec)) return c;
    }
  }
  if (fs::is_directory(name_or_path, ec)) throw InputError(name_or_path + ": is a directory, expected a scenario TOML file");
  std::string msg = "scenario '" + name_or_path + "' not found; tried:";
  for (std::size_t i = 0; i < tried.size() && i < 6; ++i) msg.append(" ").append(tried[i].string());
  throw InputError(msg);
}
}  // namespace skyrelay
