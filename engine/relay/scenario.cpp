#include "relay/scenario.h"

#include <toml++/toml.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "core/error.h"

namespace skyrelay {
namespace {

// ---- reading ---------------------------------------------------------------------------

/// Reads keys of one TOML table into fields, remembering which keys were consumed, so
/// that any key left over can be reported as unknown.
class TableReader {
 public:
  TableReader(const toml::table& table, std::string prefix, const std::string& origin)
      : table_(table), prefix_(std::move(prefix)), origin_(origin) {}

  [[nodiscard]] std::string where(const std::string& key) const {
    return origin_ + ": key '" + prefix_ + key + "'";
  }

  void number(const std::string& key, double& out, bool allow_inf = false) {
    const toml::node* n = take(key);
    if (!n) return;
    if (auto v = n->value<double>(); v && (n->is_floating_point() || n->is_integer())) {
      if (std::isnan(*v) || (!allow_inf && std::isinf(*v)))
        throw InputError(where(key) + ": expected a finite number, got " + to_text(*v));
      out = *v;
      return;
    }
    throw InputError(where(key) + ": expected a number");
  }
  void integer(const std::string& key, int& out) {
    const toml::node* n = take(key);
    if (!n) return;
    if (!n->is_integer()) throw InputError(where(key) + ": expected an integer");
    const auto v = n->as_integer()->get();
    if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
      throw InputError(where(key) + ": integer out of range");
    out = static_cast<int>(v);
  }
  void boolean(const std::string& key, bool& out) {
    const toml::node* n = take(key);
    if (!n) return;
    if (!n->is_boolean()) throw InputError(where(key) + ": expected true or false");
    out = n->as_boolean()->get();
  }
  void string(const std::string& key, std::string& out) {
    const toml::node* n = take(key);
    if (!n) return;
    if (!n->is_string()) throw InputError(where(key) + ": expected a string");
    out = n->as_string()->get();
  }
  void numbers(const std::string& key, std::vector<double>& out) {
    const toml::node* n = take(key);
    if (!n) return;
    const toml::array* arr = n->as_array();
    if (!arr) throw InputError(where(key) + ": expected an array of numbers");
    out.clear();
    for (const auto& e : *arr) out.push_back(element_number(e, key));
  }
  void point(const std::string& key, std::optional<Point2>& out) {
    const toml::node* n = take(key);
    if (!n) return;
    out = to_point(*n, key);
  }
  void points(const std::string& key, std::vector<Point2>& out) {
    const toml::node* n = take(key);
    if (!n) return;
    const toml::array* arr = n->as_array();
    if (!arr) throw InputError(where(key) + ": expected an array of [E, N] pairs");
    out.clear();
    for (const auto& e : *arr) out.push_back(to_point(e, key));
  }
  /// A sub-table; nullptr when absent.
  const toml::table* table(const std::string& key) {
    const toml::node* n = take(key);
    if (!n) return nullptr;
    if (!n->is_table()) throw InputError(where(key) + ": expected a table [" + prefix_ + key + "]");
    return n->as_table();
  }
  /// Throws InputError naming the first key that no field consumed.
  void reject_unknown() const {
    for (const auto& [k, v] : table_) {
      const std::string key(k.str());
      if (!seen_.count(key))
        throw InputError(origin_ + ": unknown key '" + prefix_ + key + "'");
    }
  }

 private:
  const toml::node* take(const std::string& key) {
    seen_.insert(key);
    return table_.get(key);
  }
  double element_number(const toml::node& e, const std::string& key) const {
    if (!(e.is_floating_point() || e.is_integer()))
      throw InputError(where(key) + ": expected numbers");
    const double v = *e.value<double>();
    if (!std::isfinite(v)) throw InputError(where(key) + ": expected finite numbers, got " + to_text(v));
    return v;
  }
  Point2 to_point(const toml::node& n, const std::string& key) const {
    const toml::array* arr = n.as_array();
    if (!arr || arr->size() != 2) throw InputError(where(key) + ": expected [E, N] in metres");
    return {element_number(*arr->get(0), key), element_number(*arr->get(1), key)};
  }
  static std::string to_text(double v) {
    std::ostringstream os;
    os << v;
    return os.str();
  }

  const toml::table& table_;
  std::string prefix_;
  const std::string& origin_;
  std::set<std::string> seen_;
};

// ---- writing ---------------------------------------------------------------------------

std::string num(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (std::isnan(v)) return "nan";
  char buf[64];
  auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, p);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}
std::string pair_text(const Point2& p) {
  std::string s(1, '[');
  s.append(num(p.e_m)).append(", ").append(num(p.n_m)).append("]");
  return s;
}

void require(bool ok, const Scenario& s, const std::string& key, const std::string& expect) {
  if (!ok) {
    const std::string origin = s.source_file.empty() ? std::string("scenario") : s.source_file.string();
    throw InputError(origin + ": key '" + key + "': " + expect);
  }
}

std::string origin_of(const Scenario& s) {
  return s.source_file.empty() ? std::string("scenario '" + s.name + "'") : s.source_file.string();
}

}  // namespace

Scenario parse_scenario(const std::string& toml_text, const std::string& origin) {
  toml::table root;
  try {
    root = toml::parse(toml_text, origin);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << origin << ":" << e.source().begin.line << ":" << e.source().begin.column << ": "
       << e.description();
    throw InputError(os.str());
  }
  Scenario s;
  TableReader top(root, "", origin);
  top.string("name", s.name);
  if (const auto* t = top.table("region")) {
    TableReader r(*t, "region.", origin);
    r.number("centre_e_m", s.region.centre_e_m);
    r.number("centre_n_m", s.region.centre_n_m);
    r.number("width_m", s.region.width_m);
    r.number("height_m", s.region.height_m);
    r.reject_unknown();
  }
  if (const auto* t = top.table("bs")) {
    TableReader r(*t, "bs.", origin);
    r.number("e_m", s.bs.e_m);
    r.number("n_m", s.bs.n_m);
    r.number("mast_m", s.bs.mast_m);
    r.number("tx_power_dbm", s.bs.tx_power_dbm);
    r.number("gain_dbi", s.bs.gain_dbi);
    r.reject_unknown();
  }
  if (const auto* t = top.table("users")) {
    TableReader r(*t, "users.", origin);
    r.integer("count", s.users.count);
    r.number("height_m", s.users.height_m);
    r.number("speed_mps", s.users.speed_mps);
    r.number("pause_s", s.users.pause_s);
    r.number("start_radius_m", s.users.start_radius_m);
    r.points("start_itm", s.users.start_itm);
    r.reject_unknown();
  }
  if (const auto* t = top.table("uav")) {
    TableReader r(*t, "uav.", origin);
    r.number("step_e_m", s.uav.step_e_m);
    r.number("step_n_m", s.uav.step_n_m);
    r.number("step_z_m", s.uav.step_z_m);
    r.number("min_agl_m", s.uav.min_agl_m);
    r.number("max_agl_m", s.uav.max_agl_m);
    r.integer("steps", s.uav.steps);
    r.number("dt_s", s.uav.dt_s);
    r.point("start_itm", s.uav.start_itm);
    r.number("start_agl_m", s.uav.start_agl_m);
    r.reject_unknown();
  }
  if (const auto* t = top.table("link")) {
    TableReader r(*t, "link.", origin);
    r.string("model", s.link.model);
    r.number("k_factor", s.link.k_factor, /*allow_inf=*/true);
    r.number("freq_ghz", s.link.freq_ghz);
    r.number("access_tx_power_dbm", s.link.access_tx_power_dbm);
    r.number("uav_gain_dbi", s.link.uav_gain_dbi);
    r.number("user_gain_dbi", s.link.user_gain_dbi);
    r.number("tau_access_dbm", s.link.tau_access_dbm);
    r.number("tau_backhaul_dbm", s.link.tau_backhaul_dbm);
    r.number("constant_nlos_db", s.link.constant_nlos_db);
    r.number("profile_step_cells", s.link.profile_step_cells);
    r.reject_unknown();
  }
  if (const auto* t = top.table("candidates")) {
    TableReader r(*t, "candidates.", origin);
    r.number("spacing_m", s.candidates.spacing_m);
    r.numbers("altitudes_agl_m", s.candidates.altitudes_agl_m);
    r.boolean("dynamic", s.candidates.dynamic);
    r.reject_unknown();
  }
  if (const auto* t = top.table("terrain")) {
    TableReader r(*t, "terrain.", origin);
    r.string("stack", s.terrain.stack);
    r.number("margin_m", s.terrain.margin_m);
    r.reject_unknown();
  }
  top.reject_unknown();
  s.source_file = origin;
  validate_scenario(s);
  return s;
}

Scenario load_scenario(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open scenario file");
  std::ostringstream os;
  os << in.rdbuf();
  Scenario s = parse_scenario(os.str(), path.string());
  s.source_file = path;
  return s;
}

void validate_scenario(const Scenario& s) {
  require(!s.name.empty(), s, "name", "expected a non-empty name");
  require(s.region.width_m > 0 && s.region.height_m > 0, s, "region.width_m/height_m", "expected > 0");
  require(s.bs.mast_m >= 0, s, "bs.mast_m", "expected >= 0");
  require(s.users.count >= 1 && s.users.count <= 64, s, "users.count", "expected 1..64 users");
  require(s.users.height_m >= 0, s, "users.height_m", "expected >= 0");
  require(s.users.speed_mps > 0, s, "users.speed_mps", "expected > 0");
  require(s.users.pause_s >= 0, s, "users.pause_s", "expected >= 0");
  require(s.users.start_radius_m >= 0, s, "users.start_radius_m", "expected >= 0");
  require(s.users.start_itm.empty() || static_cast<int>(s.users.start_itm.size()) == s.users.count, s,
          "users.start_itm", "expected one [E, N] per user (users.count = " + std::to_string(s.users.count) + ")");
  require(s.uav.step_e_m > 0 && s.uav.step_n_m > 0 && s.uav.step_z_m > 0, s, "uav.step_*_m", "expected > 0");
  require(s.uav.min_agl_m > 0, s, "uav.min_agl_m", "expected > 0");
  require(s.uav.min_agl_m <= s.uav.max_agl_m, s, "uav.min_agl_m",
          "altitude limits inverted: min_agl_m " + num(s.uav.min_agl_m) + " > max_agl_m " + num(s.uav.max_agl_m));
  require(s.uav.start_agl_m >= s.uav.min_agl_m && s.uav.start_agl_m <= s.uav.max_agl_m, s, "uav.start_agl_m",
          "expected within [min_agl_m, max_agl_m]");
  require(s.uav.steps >= 1 && s.uav.steps <= kMaxEpisodeSteps, s, "uav.steps",
          "expected 1.." + std::to_string(kMaxEpisodeSteps) + ", got " + std::to_string(s.uav.steps));
  require(s.uav.dt_s > 0, s, "uav.dt_s", "expected > 0");
  try {
    (void)parse_obstruction_model(s.link.model);
  } catch (const InputError& e) {
    require(false, s, "link.model", e.what());
  }
  require(s.link.k_factor > 0, s, "link.k_factor", "expected > 0 (inf = flat Earth)");
  require(s.link.freq_ghz > 0, s, "link.freq_ghz", "expected > 0");
  require(s.link.constant_nlos_db >= 0, s, "link.constant_nlos_db", "expected >= 0");
  require(s.link.profile_step_cells > 0 && s.link.profile_step_cells <= 0.5, s, "link.profile_step_cells",
          "expected in (0, 0.5]");
  require(s.candidates.spacing_m > 0, s, "candidates.spacing_m", "expected > 0");
  require(!s.candidates.altitudes_agl_m.empty(), s, "candidates.altitudes_agl_m", "expected at least one level");
  for (double a : s.candidates.altitudes_agl_m)
    require(a >= s.uav.min_agl_m && a <= s.uav.max_agl_m, s, "candidates.altitudes_agl_m",
            "level " + num(a) + " m is outside the UAV altitude limits");
  require(!s.terrain.stack.empty(), s, "terrain.stack", "expected a path or \"auto\"");
  require(s.terrain.margin_m >= 0, s, "terrain.margin_m", "expected >= 0");
}

std::string scenario_to_toml(const Scenario& s) {
  std::ostringstream o;
  o << "# skyrelay scenario (resolved: every field, defaults included)\n";
  o << "name = " << quoted(s.name) << "\n\n";
  o << "[region]\n"
    << "centre_e_m = " << num(s.region.centre_e_m) << "\n"
    << "centre_n_m = " << num(s.region.centre_n_m) << "\n"
    << "width_m = " << num(s.region.width_m) << "\n"
    << "height_m = " << num(s.region.height_m) << "\n\n";
  o << "[bs]\n"
    << "e_m = " << num(s.bs.e_m) << "\n"
    << "n_m = " << num(s.bs.n_m) << "\n"
    << "mast_m = " << num(s.bs.mast_m) << "\n"
    << "tx_power_dbm = " << num(s.bs.tx_power_dbm) << "\n"
    << "gain_dbi = " << num(s.bs.gain_dbi) << "\n\n";
  o << "[users]\n"
    << "count = " << s.users.count << "\n"
    << "height_m = " << num(s.users.height_m) << "\n"
    << "speed_mps = " << num(s.users.speed_mps) << "\n"
    << "pause_s = " << num(s.users.pause_s) << "\n"
    << "start_radius_m = " << num(s.users.start_radius_m) << "\n";
  if (!s.users.start_itm.empty()) {
    o << "start_itm = [";
    for (std::size_t i = 0; i < s.users.start_itm.size(); ++i)
      o << (i ? ", " : "") << pair_text(s.users.start_itm[i]);
    o << "]\n";
  }
  o << "\n[uav]\n"
    << "step_e_m = " << num(s.uav.step_e_m) << "\n"
    << "step_n_m = " << num(s.uav.step_n_m) << "\n"
    << "step_z_m = " << num(s.uav.step_z_m) << "\n"
    << "min_agl_m = " << num(s.uav.min_agl_m) << "\n"
    << "max_agl_m = " << num(s.uav.max_agl_m) << "\n"
    << "steps = " << s.uav.steps << "\n"
    << "dt_s = " << num(s.uav.dt_s) << "\n";
  if (s.uav.start_itm) o << "start_itm = " << pair_text(*s.uav.start_itm) << "\n";
  o << "start_agl_m = " << num(s.uav.start_agl_m) << "\n\n";
  o << "[link]\n"
    << "model = " << quoted(s.link.model) << "\n"
    << "k_factor = " << num(s.link.k_factor) << "\n"
    << "freq_ghz = " << num(s.link.freq_ghz) << "\n"
    << "access_tx_power_dbm = " << num(s.link.access_tx_power_dbm) << "\n"
    << "uav_gain_dbi = " << num(s.link.uav_gain_dbi) << "\n"
    << "user_gain_dbi = " << num(s.link.user_gain_dbi) << "\n"
    << "tau_access_dbm = " << num(s.link.tau_access_dbm) << "\n"
    << "tau_backhaul_dbm = " << num(s.link.tau_backhaul_dbm) << "\n"
    << "constant_nlos_db = " << num(s.link.constant_nlos_db) << "\n"
    << "profile_step_cells = " << num(s.link.profile_step_cells) << "\n\n";
  o << "[candidates]\n"
    << "spacing_m = " << num(s.candidates.spacing_m) << "\n"
    << "altitudes_agl_m = [";
  for (std::size_t i = 0; i < s.candidates.altitudes_agl_m.size(); ++i)
    o << (i ? ", " : "") << num(s.candidates.altitudes_agl_m[i]);
  o << "]\n"
    << "dynamic = " << (s.candidates.dynamic ? "true" : "false") << "\n\n";
  o << "[terrain]\n"
    << "stack = " << quoted(s.terrain.stack) << "\n"
    << "margin_m = " << num(s.terrain.margin_m) << "\n";
  return o.str();
}

std::string csfub_cache_key_text(const Scenario& s) {
  std::ostringstream o;
  o << "csfub-key-v1\n"

    << "region " << num(s.region.centre_e_m) << " " << num(s.region.centre_n_m) << " " << num(s.region.width_m)
    << " " << num(s.region.height_m) << "\n"
    << "bs " << num(s.bs.e_m) << " " << num(s.bs.n_m) << " " << num(s.bs.mast_m) << " " << num(s.bs.tx_power_dbm)
    << " " << num(s.bs.gain_dbi) << "\n"
    << "user_height " << num(s.users.height_m) << "\n"
    << "link " << s.link.model << " " << num(s.link.k_factor) << " " << num(s.link.freq_ghz) << " "
    << num(s.link.access_tx_power_dbm) << " " << num(s.link.uav_gain_dbi) << " " << num(s.link.user_gain_dbi)
    << " " << num(s.link.tau_access_dbm) << " " << num(s.link.tau_backhaul_dbm) << " "
    << num(s.link.constant_nlos_db) << " " << num(s.link.profile_step_cells) << "\n"
    << "candidates " << num(s.candidates.spacing_m);
  for (double a : s.candidates.altitudes_agl_m) o << " " << num(a);
  o << "\n";
  return o.str();
}

GridSpec region_grid(const Scenario& s, const TerrainStack& terrain) {
  const GridSpec& tg = terrain.grid;
  const std::string origin = origin_of(s);
  const double west = s.region.centre_e_m - 0.5 * s.region.width_m;
  const double north = s.region.centre_n_m + 0.5 * s.region.height_m;
  const double c0 = (west - tg.west_m) / tg.cell_m, r0 = (tg.north_m - north) / tg.cell_m;
  const double nc = s.region.width_m / tg.cell_m, nr = s.region.height_m / tg.cell_m;
  auto whole = [](double v) { return std::abs(v - std::round(v)) < 1e-6; };
  if (!whole(c0) || !whole(r0) || !whole(nc) || !whole(nr))
    throw InputError(origin + ": region (centre " + num(s.region.centre_e_m) + ", " + num(s.region.centre_n_m) +
                     ", " + num(s.region.width_m) + " x " + num(s.region.height_m) +
                     " m) does not fall on the terrain's " + num(tg.cell_m) + " m cell edges");
  // The extent check runs in double, before any cast to int: a huge region must give
  // InputError, not an overflowed cell count.
  const double fc0 = std::round(c0), fr0 = std::round(r0), fnc = std::round(nc), fnr = std::round(nr);
  if (fc0 < 0 || fr0 < 0 || fc0 + fnc > tg.cols || fr0 + fnr > tg.rows)
    throw InputError(origin + ": region E " + num(west) + "-" + num(west + s.region.width_m) + ", N " +
                     num(north - s.region.height_m) + "-" + num(north) + " lies outside the terrain (E " +
                     num(tg.west_m) + "-" + num(tg.east_m()) + ", N " + num(tg.south_m()) + "-" +
                     num(tg.north_m) + ")");
  GridSpec g;
  g.cell_m = tg.cell_m;
  g.west_m = tg.west_m + fc0 * tg.cell_m;
  g.north_m = tg.north_m - fr0 * tg.cell_m;
  g.cols = static_cast<int>(fnc);
  g.rows = static_cast<int>(fnr);
  return g;
}

void validate_scenario_on_terrain(const Scenario& s, const TerrainStack& terrain) {
  const std::string origin = origin_of(s);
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

ObstructionModel scenario_obstruction_model(const Scenario& s) { return parse_obstruction_model(s.link.model); }

LinkModel access_link_model(const Scenario& s) {
  LinkModel m;
  m.model = scenario_obstruction_model(s);
  m.constant_nlos_db = s.link.constant_nlos_db;
  m.profile_step_cells = s.link.profile_step_cells;
  m.landcover_at_ground = true;
  return m;
}

LinkModel backhaul_link_model(const Scenario& s) {
  LinkModel m = access_link_model(s);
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

double free_space_range_m(double budget_db, double freq_ghz) {
  // FSPL(d, f) = 20 log10(4 pi d f / c)  =>  d = c / (4 pi f) * 10^(budget / 20).
  const double f_hz = freq_ghz * 1e9;
  return kSpeedOfLight_mps / (4.0 * kPi * f_hz) * std::pow(10.0, budget_db / 20.0);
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
  std::string msg = "scenario '" + name_or_path + "' not found; tried:";
  for (std::size_t i = 0; i < tried.size() && i < 6; ++i) msg.append(" ").append(tried[i].string());
  throw InputError(msg);
}
}  // namespace skyrelay
