#pragma once
// The dataset's observation (DESIGN.md section 5, docs/dataset.md): map channels over a
// window of region cells centred on the UAV, then a short feature vector. Coverage
// channels come from an ObservationCache built once per scenario and terrain, never
// from fresh rays per step.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "core/progress.h"
#include "relay/candidates.h"
#include "relay/simulator.h"

namespace skyrelay::dataset {

/// Names of the map channels an observation may hold, in their default order.
inline constexpr const char* kMapChannelNames[] = {"terrain", "landcover", "access", "backhaul", "users"};

/// Most cached backhaul altitude levels an observation cache holds (one region raster each).
inline constexpr int kMaxBackhaulLevels = 1000;

/// What the observation holds.
struct ObservationConfig {
  /// Side of the square window, region cells (1..256); the UAV's cell is at column and
  /// row window_cells / 2 of it.
  int window_cells = 32;
  /// Map channels, in order, each at most once: terrain (surface minus UAV altitude),
  /// landcover (land-cover loss), access (RSSI from the UAV to a ground receiver at each
  /// cell), backhaul (RSSI from the base station to the UAV's AGL altitude above each
  /// cell), users (users per cell).
  std::vector<std::string> channels = {"terrain", "landcover", "access", "backhaul", "users"};
  /// Altitude spacing of the cached backhaul rasters, m: levels from uav.min_agl_m up in
  /// these steps, plus uav.max_agl_m; the channel interpolates linearly between levels.
  double backhaul_level_step_m = 10.0;  // at most kMaxBackhaulLevels levels
};

/// Throws InputError unless the config is usable (window 1..256, known channels, no
/// repeats, a positive finite backhaul step).
void validate_observation_config(const ObservationConfig& c);

/// One entry of the observation: stored value = (raw - offset) / scale, with raw clipped
/// to [clip_lo, clip_hi] first (NaN bounds: no clipping).
struct ObservationEntry {
  std::string name;
  std::string raw_unit;
  std::string description;
  double offset = 0.0;
  double scale = 1.0;
  double clip_lo = 0.0, clip_hi = 0.0;  ///< raw clip range (equal: none)
  double fill = 0.0;                    ///< stored value of a cell outside the region (map channels)
  std::size_t index = 0;                ///< first element in the observation vector
  std::size_t size = 1;                 ///< elements (window_cells^2 for a map channel, 1 for a feature)

  [[nodiscard]] float encode(double raw) const;
};

/// Where everything sits in the observation vector.
struct ObservationLayout {
  int window_cells = 0;
  double cell_m = 0.0;
  std::vector<ObservationEntry> channels;  ///< map channels: channel-major, then row (north first), column
  std::vector<ObservationEntry> features;  ///< after the map channels, in order
  std::size_t dim = 0;

  /// The layout as JSON text (docs/dataset.md describes the fields).
  [[nodiscard]] std::string to_json() const;
};

/// The layout for a scenario (feature offsets follow the region and altitude limits).
ObservationLayout make_observation_layout(const ObservationConfig& c, const Scenario& s, const GridSpec& region);

/// Observation cache file format version.
inline constexpr std::uint32_t kObservationCacheVersion = 1;

/// Cached coverage rasters for the map channels:
/// - access: per CS-FUB grid candidate (site and level), the access RSSI to a ground
///   receiver (users.height_m) at each cell of a square patch of region cells centred on
///   the candidate's site, wide enough for any window whose UAV snaps to that site;
/// - backhaul: per altitude level, the backhaul RSSI from the base station to a point at
///   that AGL altitude above each region cell centre.
/// Values are stored as int16 centi-dB (clamped to +-300 dBm); cells outside the region
/// hold a no-value mark.
class ObservationCache {
 public:
  /// Computes every raster (parallel over candidates and levels).
  static ObservationCache compute(const RelayWorld& world, const ObservationConfig& c, Progress* progress = nullptr);
  /// Reads a cache file: InputError naming the file if it is not an observation cache,
  /// has another format version, is truncated or padded, fails its checksum, or was
  /// built for another scenario, terrain, observation config or skyrelay version.
  static ObservationCache load(const std::filesystem::path& path, const RelayWorld& world, const ObservationConfig& c);
  /// Loads `path` when it exists (errors as load), else computes it and writes it there
  /// atomically. `reused` (optional) tells which happened. With `rebuilt_because` (a cache
  /// at a default path, which skyrelay manages: no user named it), a file that load refuses,
  /// such as one of an earlier build, is computed and written again instead, and
  /// *rebuilt_because gets load's reason (else it is cleared).
  static ObservationCache load_or_compute(const std::filesystem::path& path, const RelayWorld& world,
                                          const ObservationConfig& c, Progress* progress = nullptr,
                                          bool* reused = nullptr, std::string* rebuilt_because = nullptr);
  /// Writes the cache atomically (temp file + rename).
  void save(const std::filesystem::path& path) const;
  /// Hex SHA-256 of the format version, software_id(), the scenario's CS-FUB cache key text,
  /// the terrain hash and the observation parameters the rasters depend on.
  static std::string key_for(const RelayWorld& world, const ObservationConfig& c);

  [[nodiscard]] const std::string& key() const { return key_; }
  [[nodiscard]] const CandidateGrid& grid() const { return grid_; }
  /// Side of an access patch, cells.
  [[nodiscard]] int patch_cells() const { return patch_; }
  [[nodiscard]] bool has_access() const { return !access_.empty(); }
  [[nodiscard]] const std::vector<double>& backhaul_levels_agl_m() const { return levels_; }
  /// Region column and row of patch cell (0, 0) of a site.
  [[nodiscard]] std::pair<int, int> patch_origin(std::size_t site) const;
  /// Access RSSI, dBm (NaN outside the region), of candidate `candidate` at patch cell (pc, pr).
  [[nodiscard]] float access_dbm(std::size_t candidate, int pc, int pr) const;
  /// Backhaul RSSI, dBm, at region cell `cell` for a UAV `agl_m` above it: linear in
  /// altitude between the two nearest levels (clamped to the level range).
  [[nodiscard]] float backhaul_dbm(std::size_t cell, double agl_m) const;
  /// Seconds the compute took (0 for a loaded cache).
  [[nodiscard]] double compute_seconds() const { return compute_s_; }

 private:
  ObservationCache() = default;
  std::string key_;
  CandidateGrid grid_;
  GridSpec region_;
  int patch_ = 0;
  std::vector<double> levels_;
  std::vector<std::int16_t> access_;    ///< candidate-major, patch row-major
  std::vector<std::int16_t> backhaul_;  ///< level-major, region row-major
  double compute_s_ = 0.0;
};

/// Builds observations from the state, the links of that state and the cache.
/// Thread-safe (const); holds references.
class ObservationBuilder {
 public:
  ObservationBuilder(const RelayWorld& world, const ObservationConfig& c, const ObservationCache& cache);
  [[nodiscard]] const ObservationLayout& layout() const { return layout_; }
  /// Writes the observation (layout().dim values) of a UAV at `uav` with links `links`
  /// (evaluate_links of the same state), users at `users` (m AMSL) and the previous
  /// action `last_action` (kHoverAction at t = 0).
  void build(const UavState& uav, std::span<const Point3> users, const LinkSnapshot& links, int last_action,
             std::span<float> out) const;
  /// build(), then every value rounded to float16 as the dataset stores it: what a policy
  /// sees, when the dataset is made and when a policy is evaluated. The float16 bits also
  /// go to `half` (layout().dim values) when it is not null.
  void build_stored(const UavState& uav, std::span<const Point3> users, const LinkSnapshot& links, int last_action,
                    std::span<float> out, std::uint16_t* half = nullptr) const;

 private:
  const RelayWorld& world_;
  ObservationConfig config_;
  const ObservationCache& cache_;
  ObservationLayout layout_;
  std::vector<int> channel_kind_;      ///< index into kMapChannelNames per layout channel
  std::vector<float> surface_m_;       ///< region cell centre, m AMSL
  std::vector<float> landcover_db_;    ///< region cell land-cover loss, dB
};

}  // namespace skyrelay::dataset
