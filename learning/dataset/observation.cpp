#include "dataset/observation.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/provenance.h"
#include "core/parallel.h"
#include "core/version.h"
#include "dataset/float16.h"

namespace skyrelay::dataset {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::int16_t kNoValue = std::numeric_limits<std::int16_t>::min();
constexpr double kRssiFloor_dbm = -150.0, kRssiCeil_dbm = -30.0, kRssiScale_db = 30.0;

enum Channel { kTerrain = 0, kLandcover = 1, kAccess = 2, kBackhaul = 3, kUsers = 4 };

int channel_kind(const std::string& name) {
  for (int k = 0; k < 5; ++k)
    if (name == kMapChannelNames[k]) return k;
  return -1;
}

bool wants(const ObservationConfig& c, Channel ch) {
  return std::find(c.channels.begin(), c.channels.end(), kMapChannelNames[ch]) != c.channels.end();
}

std::int16_t to_centi_db(double v) {
  if (!std::isfinite(v)) return kNoValue;
  return static_cast<std::int16_t>(std::lround(std::clamp(v, -300.0, 300.0) * 100.0));
}
float from_centi_db(std::int16_t v) { return v == kNoValue ? std::numeric_limits<float>::quiet_NaN() : v * 0.01f; }

/// Region cell of a point, clamped into the region (the UAV may sit on the east or south edge).
std::pair<int, int> region_cell(const GridSpec& g, double e_m, double n_m) {
  const int c = std::clamp(static_cast<int>(std::floor(g.col_f(e_m))), 0, g.cols - 1);
  const int r = std::clamp(static_cast<int>(std::floor(g.row_f(n_m))), 0, g.rows - 1);
  return {c, r};
}

std::vector<double> backhaul_levels(const Scenario& s, double step_m) {
  std::vector<double> l;
  for (double a = s.uav.min_agl_m; a < s.uav.max_agl_m - 1e-9; a += step_m) l.push_back(a);
  l.push_back(s.uav.max_agl_m);
  return l;
}

int patch_cells_for(const ObservationConfig& c, const CandidateGrid& grid) {
  // The UAV's cell lies within stride / 2 + 1 cells of its nearest site's cell.
  return wants(c, kAccess) ? c.window_cells + 2 * grid.stride + 2 : 0;
}

/// Fixed-size little-endian header of an observation cache file. The payload follows:
/// levels (double each), access (int16, candidates x patch^2), backhaul (int16, levels x cells).
struct CacheHeader {
  char magic[8];
  std::uint32_t version;
  std::uint32_t header_bytes;
  std::uint64_t payload_bytes;
  std::uint32_t candidates;
  std::uint32_t patch_cells;
  std::uint32_t levels;
  std::uint32_t region_cols;
  std::uint32_t region_rows;
  std::uint32_t has_access;
  char key_hex[64];
  char payload_sha256_hex[64];
};
static_assert(sizeof(CacheHeader) == 176);
static_assert(std::endian::native == std::endian::little, "cache files are little-endian");
constexpr char kMagic[8] = {'S', 'K', 'Y', 'O', 'B', 'S', 'C', 'A'};

}  // namespace

void validate_observation_config(const ObservationConfig& c) {
  if (c.window_cells < 1 || c.window_cells > 256)
    throw InputError("observation window " + std::to_string(c.window_cells) + " cells: expected 1..256");
  if (c.channels.empty()) throw InputError("observation channels: expected at least one map channel");
  for (std::size_t i = 0; i < c.channels.size(); ++i) {
    if (channel_kind(c.channels[i]) < 0)
      throw InputError("observation channel '" + c.channels[i] +
                       "': unknown (expected terrain, landcover, access, backhaul, users)");
    for (std::size_t j = 0; j < i; ++j)
      if (c.channels[j] == c.channels[i]) throw InputError("observation channel '" + c.channels[i] + "' given twice");
  }
  if (!(std::isfinite(c.backhaul_level_step_m) && c.backhaul_level_step_m > 0))
    throw InputError("backhaul level step " + std::to_string(c.backhaul_level_step_m) + " m: expected a positive finite step");
}

float ObservationEntry::encode(double raw) const {
  if (std::isnan(raw)) return static_cast<float>(fill);
  if (clip_lo < clip_hi) raw = std::clamp(raw, clip_lo, clip_hi);
  return static_cast<float>((raw - offset) / scale);
}

ObservationLayout make_observation_layout(const ObservationConfig& c, const Scenario& s, const GridSpec& region) {
  validate_observation_config(c);
  ObservationLayout L;
  L.window_cells = c.window_cells;
  L.cell_m = region.cell_m;
  const std::size_t cells = static_cast<std::size_t>(c.window_cells) * c.window_cells;
  const double tau_a = s.link.tau_access_dbm, tau_b = s.link.tau_backhaul_dbm;
  auto rssi = [](std::string name, std::string desc, double tau) {
    return ObservationEntry{std::move(name), "dBm", std::move(desc), tau, kRssiScale_db, kRssiFloor_dbm, kRssiCeil_dbm,
                            (kRssiFloor_dbm - tau) / kRssiScale_db};
  };
  std::size_t at = 0;
  for (const std::string& name : c.channels) {
    ObservationEntry e;
    switch (channel_kind(name)) {
      case kTerrain:
        e = {name, "m", "terrain surface at the cell centre minus the UAV antenna altitude, both m AMSL", -150.0, 150.0,
             0.0, 0.0, 0.0};
        break;
      case kLandcover:
        e = {name, "dB", "land-cover loss of the cell's class at a ground terminal", 0.0, 10.0, 0.0, 0.0, 0.0};
        break;
      case kAccess:
        e = rssi(name, "access RSSI to a ground receiver at the cell centre from the grid candidate (site and level) "
                       "nearest the UAV, cached; 0 = tau_a",
                 tau_a);
        break;
      case kBackhaul:
        e = rssi(name, "backhaul RSSI from the base station to a point at the UAV's AGL altitude above the cell "
                       "centre, cached per altitude level and interpolated linearly; 0 = tau_b",
                 tau_b);
        break;
      default:
        e = {name, "users", "number of users in the cell", 0.0, 1.0, 0.0, 0.0, 0.0};
    }
    e.index = at;
    e.size = cells;
    at += cells;
    L.channels.push_back(e);
  }
  const double half_w = 0.5 * s.region.width_m, half_h = 0.5 * s.region.height_m;
  const double mid_agl = 0.5 * (s.uav.min_agl_m + s.uav.max_agl_m);
  const double half_agl = std::max(0.5 * (s.uav.max_agl_m - s.uav.min_agl_m), 1.0);
  auto feature = [&](ObservationEntry e) {
    e.index = at++;
    e.size = 1;
    L.features.push_back(std::move(e));
  };
  feature({"uav_e", "m", "UAV easting (ITM) relative to the region centre", s.region.centre_e_m, half_w, 0, 0, 0});
  feature({"uav_n", "m", "UAV northing (ITM) relative to the region centre", s.region.centre_n_m, half_h, 0, 0, 0});
  feature({"uav_agl", "m", "UAV altitude above ground, relative to the middle of its limits", mid_agl, half_agl, 0, 0, 0});
  for (const char* axis : {"de", "dn", "dz"})
    feature({std::string("last_action_") + axis, "step", "previous action's unit displacement (hover at t = 0)", 0.0,
             1.0, 0, 0, 0});
  for (int u = 0; u < s.users.count; ++u) {
    const std::string p = "user" + std::to_string(u);
    feature({p + "_de", "m", "user easting minus UAV easting", 0.0, half_w, 0, 0, 0});
    feature({p + "_dn", "m", "user northing minus UAV northing", 0.0, half_h, 0, 0, 0});
  }
  for (int u = 0; u < s.users.count; ++u)
    feature(rssi("user" + std::to_string(u) + "_access_rssi", "access RSSI from the UAV to the user (exact link); 0 = tau_a",
                 tau_a));
  feature(rssi("backhaul_rssi", "backhaul RSSI from the base station to the UAV (exact link); 0 = tau_b", tau_b));
  L.dim = at;
  return L;
}

std::string ObservationLayout::to_json() const {
  using nlohmann::ordered_json;
  auto entry = [](const ObservationEntry& e, bool map) {
    ordered_json j;
    j["name"] = e.name;
    j["index"] = e.index;
    j["size"] = e.size;
    j["raw_unit"] = e.raw_unit;
    j["offset"] = e.offset;
    j["scale"] = e.scale;
    if (e.clip_lo < e.clip_hi) j["clip"] = {e.clip_lo, e.clip_hi};
    if (map) j["fill"] = e.fill;
    j["description"] = e.description;
    return j;
  };
  ordered_json j;
  j["dim"] = dim;
  j["encoding"] = "stored = (clip(raw) - offset) / scale, float16";
  j["map"] = {{"window_cells", window_cells},
              {"cell_m", cell_m},
              {"order", "channel, row (north first), column (west first); the UAV's cell is at row and column "
                        "window_cells / 2; cells outside the region hold 'fill'"},
              {"shape", {channels.size(), window_cells, window_cells}}};
  ordered_json ch = ordered_json::array(), fe = ordered_json::array();
  for (const auto& e : channels) ch.push_back(entry(e, true));
  for (const auto& e : features) fe.push_back(entry(e, false));
  j["channels"] = ch;
  j["features"] = fe;
  return j.dump(1);
}

// ---- cache ---------------------------------------------------------------------------

std::string ObservationCache::key_for(const RelayWorld& world, const ObservationConfig& c) {
  const CandidateGrid grid = CandidateGrid::from_scenario(world.scenario(), world.region());
  Provenance stamp("skyrelay-observation-cache " + std::to_string(kObservationCacheVersion));
  stamp.add_text("scenario", csfub_cache_key_text(world.scenario()))
      .add_hash("terrain", world.terrain().content_hash())
      .add_text("observation", "access patch " + std::to_string(patch_cells_for(c, grid)) + "\nuav agl " +
                                   std::to_string(world.scenario().uav.min_agl_m) + " " +
                                   std::to_string(world.scenario().uav.max_agl_m) + " step " +
                                   std::to_string(c.backhaul_level_step_m) + "\n");
  return stamp.key();
}

std::pair<int, int> ObservationCache::patch_origin(std::size_t site) const {
  const GridSpec& sg = grid_.sites_grid;
  const Point2 p = sg.itm_from_cell(static_cast<int>(site % sg.cols), static_cast<int>(site / sg.cols));
  const int c = static_cast<int>(std::floor(region_.col_f(p.e_m) + 1e-9));
  const int r = static_cast<int>(std::floor(region_.row_f(p.n_m) + 1e-9));
  return {c - patch_ / 2, r - patch_ / 2};
}

float ObservationCache::access_dbm(std::size_t candidate, int pc, int pr) const {
  return from_centi_db(access_[candidate * patch_ * patch_ + static_cast<std::size_t>(pr) * patch_ + pc]);
}

float ObservationCache::backhaul_dbm(std::size_t cell, double agl_m) const {
  const std::size_t n = region_.size();
  const auto hi_it = std::lower_bound(levels_.begin(), levels_.end(), agl_m);
  if (hi_it == levels_.begin()) return from_centi_db(backhaul_[cell]);
  if (hi_it == levels_.end()) return from_centi_db(backhaul_[(levels_.size() - 1) * n + cell]);
  const std::size_t hi = static_cast<std::size_t>(hi_it - levels_.begin()), lo = hi - 1;
  const double w = (agl_m - levels_[lo]) / (levels_[hi] - levels_[lo]);
  const float a = from_centi_db(backhaul_[lo * n + cell]), b = from_centi_db(backhaul_[hi * n + cell]);
  return static_cast<float>((1.0 - w) * a + w * b);
}

ObservationCache ObservationCache::compute(const RelayWorld& world, const ObservationConfig& c, Progress* progress) {
  validate_observation_config(c);
  const auto t0 = std::chrono::steady_clock::now();
  const Scenario& s = world.scenario();
  ObservationCache oc;
  oc.key_ = key_for(world, c);
  oc.region_ = world.region();
  oc.grid_ = CandidateGrid::from_scenario(s, oc.region_);
  oc.patch_ = patch_cells_for(c, oc.grid_);
  oc.levels_ = backhaul_levels(s, c.backhaul_level_step_m);
  const GridSpec& g = oc.region_;
  const std::size_t cells = g.size(), P = static_cast<std::size_t>(oc.patch_);

  std::vector<Point3> rx(cells);
  for (int r = 0; r < g.rows; ++r)
    for (int col = 0; col < g.cols; ++col) {
      const Point2 p = g.itm_from_cell(col, r);
      rx[g.index(col, r)] = world.above_surface(p.e_m, p.n_m, s.users.height_m);
    }
  const std::size_t candidates = P ? oc.grid_.size() : 0;
  progress_begin(progress, "observation cache", candidates + oc.levels_.size());
  if (P) {
    oc.access_.assign(candidates * P * P, kNoValue);
    parallel::for_each_index(std::size_t{0}, candidates, [&](std::size_t i) {
      const Point2 site = oc.grid_.position(i);
      const Point3 tx = world.above_surface(site.e_m, site.n_m, oc.grid_.agl_m(i));
      const auto [c0, r0] = oc.patch_origin(oc.grid_.site_of(i));
      std::int16_t* out = oc.access_.data() + i * P * P;
      for (std::size_t pr = 0; pr < P; ++pr)
        for (std::size_t pc = 0; pc < P; ++pc) {
          const int col = c0 + static_cast<int>(pc), row = r0 + static_cast<int>(pr);
          if (g.contains(col, row)) out[pr * P + pc] = to_centi_db(world.access_rssi_dbm(tx, rx[g.index(col, row)]));
        }
      progress_advance(progress);
    });
  }
  oc.backhaul_.assign(oc.levels_.size() * cells, kNoValue);
  parallel::for_each_index(std::size_t{0}, oc.levels_.size(), [&](std::size_t l) {
    for (std::size_t k = 0; k < cells; ++k) {
      const Point3 p = world.above_surface(rx[k].e_m, rx[k].n_m, oc.levels_[l]);
      oc.backhaul_[l * cells + k] = to_centi_db(world.backhaul_rssi_dbm(p));
    }
    progress_advance(progress);
  });
  progress_end(progress);
  oc.compute_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return oc;
}

void ObservationCache::save(const std::filesystem::path& path) const {
  std::string payload;
  auto append = [&](const void* p, std::size_t n) { payload.append(static_cast<const char*>(p), n); };
  append(levels_.data(), levels_.size() * sizeof(double));
  append(access_.data(), access_.size() * sizeof(std::int16_t));
  append(backhaul_.data(), backhaul_.size() * sizeof(std::int16_t));
  CacheHeader h{};
  std::memcpy(h.magic, kMagic, 8);
  h.version = kObservationCacheVersion;
  h.header_bytes = sizeof(CacheHeader);
  h.payload_bytes = payload.size();
  h.candidates = static_cast<std::uint32_t>(grid_.size());
  h.patch_cells = static_cast<std::uint32_t>(patch_);
  h.levels = static_cast<std::uint32_t>(levels_.size());
  h.region_cols = static_cast<std::uint32_t>(region_.cols);
  h.region_rows = static_cast<std::uint32_t>(region_.rows);
  h.has_access = access_.empty() ? 0 : 1;
  std::memcpy(h.key_hex, key_.data(), 64);
  const std::string sha = sha256_hex(payload);
  std::memcpy(h.payload_sha256_hex, sha.data(), 64);
  std::string bytes(reinterpret_cast<const char*>(&h), sizeof h);
  bytes += payload;
  write_file_atomic(path, bytes);
}

ObservationCache ObservationCache::load(const std::filesystem::path& path, const RelayWorld& world,
                                        const ObservationConfig& c) {
  validate_observation_config(c);
  const std::string name = path.string();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError(name + ": is a directory, expected an observation cache file (--obs-cache)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(name + ": cannot open observation cache: " + std::strerror(errno));
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CacheHeader h{};
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kMagic, 8) != 0)
    throw InputError(name + ": not a skyrelay observation cache (bad magic)");
  if (bytes.size() < sizeof h)
    throw InputError(name + ": observation cache is truncated (" + std::to_string(bytes.size()) + " bytes, header needs " +
                     std::to_string(sizeof h) + ")");
  std::memcpy(&h, bytes.data(), sizeof h);
  if (h.version != kObservationCacheVersion)
    throw InputError(name + ": observation cache format version " + std::to_string(h.version) + ", this skyrelay reads " +
                     std::to_string(kObservationCacheVersion) + "; delete it to rebuild");
  if (h.header_bytes != sizeof h || bytes.size() != sizeof h + h.payload_bytes)
    throw InputError(name + ": observation cache is truncated or padded (" + std::to_string(bytes.size()) +
                     " bytes, header says " + std::to_string(sizeof h + h.payload_bytes) + ")");
  const std::string want = key_for(world, c), have(h.key_hex, 64);
  if (have != want) {
    // Enough digits to show where the keys part (the checksum covers the payload, not the key).
    const std::size_t shown = distinguishing_prefix(have, want);
    throw InputError(name + ": observation cache was built for another scenario, terrain, observation config or skyrelay build (key " +
                     have.substr(0, shown) + ", scenario '" + world.scenario().name + "' needs " + want.substr(0, shown) +
                     "); delete it to rebuild it (`dataset` also takes another --obs-cache)");
  }
  const std::string_view payload(bytes.data() + sizeof h, h.payload_bytes);
  if (sha256_hex(payload.data(), payload.size()) != std::string(h.payload_sha256_hex, 64))
    throw InputError(name + ": observation cache fails its checksum (corrupt); delete it to rebuild");

  ObservationCache oc;
  oc.key_ = want;
  oc.region_ = world.region();
  oc.grid_ = CandidateGrid::from_scenario(world.scenario(), oc.region_);
  oc.patch_ = patch_cells_for(c, oc.grid_);
  oc.levels_ = backhaul_levels(world.scenario(), c.backhaul_level_step_m);
  const std::size_t P = static_cast<std::size_t>(oc.patch_), acc = h.has_access ? oc.grid_.size() * P * P : 0;
  const std::size_t need = oc.levels_.size() * sizeof(double) + (acc + oc.levels_.size() * oc.region_.size()) * 2;
  if (h.patch_cells != P || h.levels != oc.levels_.size() || h.candidates != oc.grid_.size() ||
      h.region_cols != static_cast<std::uint32_t>(oc.region_.cols) || h.region_rows != static_cast<std::uint32_t>(oc.region_.rows) ||
      (h.has_access != 0) != (P != 0) || need != h.payload_bytes)
    throw InputError(name + ": observation cache dimensions do not match its key (corrupt); delete it to rebuild");
  const char* p = payload.data();
  std::memcpy(oc.levels_.data(), p, oc.levels_.size() * sizeof(double));
  p += oc.levels_.size() * sizeof(double);
  oc.access_.resize(acc);
  std::memcpy(oc.access_.data(), p, acc * 2);
  p += acc * 2;
  oc.backhaul_.resize(oc.levels_.size() * oc.region_.size());
  std::memcpy(oc.backhaul_.data(), p, oc.backhaul_.size() * 2);
  return oc;
}

ObservationCache ObservationCache::load_or_compute(const std::filesystem::path& path, const RelayWorld& world,
                                                   const ObservationConfig& c, Progress* progress, bool* reused,
                                                   std::string* rebuilt_because) {
  std::error_code ec;
  if (rebuilt_because) rebuilt_because->clear();
  if (std::filesystem::exists(path, ec)) {
    if (reused) *reused = true;
    if (!rebuilt_because) return load(path, world, c);
    try {
      return load(path, world, c);
    } catch (const InputError& e) {
      *rebuilt_because = e.what();
    }
  }
  if (reused) *reused = false;
  ObservationCache oc = compute(world, c, progress);
  oc.save(path);
  return oc;
}

// ---- builder -------------------------------------------------------------------------

ObservationBuilder::ObservationBuilder(const RelayWorld& world, const ObservationConfig& c,
                                       const ObservationCache& cache)
    : world_(world), config_(c), cache_(cache), layout_(make_observation_layout(c, world.scenario(), world.region())) {
  for (const auto& ch : layout_.channels) channel_kind_.push_back(channel_kind(ch.name));
  if (wants(c, kAccess) && !cache.has_access())
    throw InputError("observation cache holds no access rasters, but the observation has an access channel");
  const GridSpec& g = world.region();
  const TerrainStack& t = world.terrain();
  const LandcoverLossTable& loss = world.access_links().model().landcover_loss;
  surface_m_.resize(g.size());
  landcover_db_.resize(g.size());
  for (int r = 0; r < g.rows; ++r)
    for (int col = 0; col < g.cols; ++col) {
      const Point2 p = g.itm_from_cell(col, r);
      surface_m_[g.index(col, r)] = static_cast<float>(t.surface_elevation_m(p.e_m, p.n_m));
      const auto tc = t.grid.cell_from_itm(p.e_m, p.n_m);
      SKYRELAY_CHECK(tc.has_value(), "region cell inside the terrain");
      landcover_db_[g.index(col, r)] = static_cast<float>(loss.loss_for(t.landcover[t.grid.index(tc->col, tc->row)]));
    }
}

void ObservationBuilder::build_stored(const UavState& uav, std::span<const Point3> users, const LinkSnapshot& links,
                                      int last_action, std::span<float> out, std::uint16_t* half) const {
  build(uav, users, links, last_action, out);
  for (std::size_t j = 0; j < out.size(); ++j) {
    const std::uint16_t h = half_from_float(out[j]);
    if (half) half[j] = h;
    out[j] = float_from_half(h);
  }
}

void ObservationBuilder::build(const UavState& uav, std::span<const Point3> users, const LinkSnapshot& links,
                               int last_action, std::span<float> out) const {
  SKYRELAY_CHECK(out.size() == layout_.dim, "observation buffer size");
  const GridSpec& g = world_.region();
  const int W = layout_.window_cells;
  const auto [cu, ru] = region_cell(g, uav.e_m, uav.n_m);
  const int c0 = cu - W / 2, r0 = ru - W / 2;

  std::vector<std::size_t> user_cells;
  for (const Point3& u : users) {
    const auto [uc, ur] = region_cell(g, u.e_m, u.n_m);
    user_cells.push_back(g.index(uc, ur));
  }
  // Access: the nearest grid site and the nearest level (ties: the lower one).
  std::size_t cand = 0;
  int pc0 = 0, pr0 = 0;
  if (cache_.has_access()) {
    const CandidateGrid& grid = cache_.grid();
    const std::size_t site = grid.nearest_site({uav.e_m, uav.n_m});
    std::size_t level = 0;
    for (std::size_t l = 1; l < grid.levels_agl_m.size(); ++l)
      if (std::abs(grid.levels_agl_m[l] - uav.agl_m) < std::abs(grid.levels_agl_m[level] - uav.agl_m)) level = l;
    cand = grid.index(site, level);
    const auto [ox, oy] = cache_.patch_origin(site);
    pc0 = c0 - ox;
    pr0 = r0 - oy;
    SKYRELAY_CHECK(pc0 >= 0 && pr0 >= 0 && pc0 + W <= cache_.patch_cells() && pr0 + W <= cache_.patch_cells(),
                   "observation window inside the access patch of its nearest site");
  }

  for (std::size_t k = 0; k < layout_.channels.size(); ++k) {
    const ObservationEntry& e = layout_.channels[k];
    float* dst = out.data() + e.index;
    for (int i = 0; i < W; ++i)
      for (int j = 0; j < W; ++j) {
        const int col = c0 + j, row = r0 + i;
        float& v = dst[static_cast<std::size_t>(i) * W + j];
        if (!g.contains(col, row)) {
          v = static_cast<float>(e.fill);
          continue;
        }
        const std::size_t cell = g.index(col, row);
        double raw = kNaN;
        switch (channel_kind_[k]) {
          case kTerrain: raw = surface_m_[cell] - links.uav.z_m; break;
          case kLandcover: raw = landcover_db_[cell]; break;
          case kAccess: raw = cache_.access_dbm(cand, pc0 + j, pr0 + i); break;
          case kBackhaul: raw = cache_.backhaul_dbm(cell, uav.agl_m); break;
          default: raw = static_cast<double>(std::count(user_cells.begin(), user_cells.end(), cell));
        }
        v = e.encode(raw);
      }
  }
  const auto av = action_vector(last_action);
  std::size_t f = 0;
  auto put = [&](double raw) {
    const ObservationEntry& e = layout_.features[f++];
    out[e.index] = e.encode(raw);
  };
  put(uav.e_m);
  put(uav.n_m);
  put(uav.agl_m);
  for (int a : av) put(a);
  for (const Point3& u : users) {
    put(u.e_m - uav.e_m);
    put(u.n_m - uav.n_m);
  }
  for (double r : links.access_rssi_dbm) put(r);
  put(links.backhaul_rssi_dbm);
  SKYRELAY_CHECK(f == layout_.features.size(), "every feature written");
}

}  // namespace skyrelay::dataset
