#pragma once
// The candidate-set feasibility upper bound (CS-FUB, docs/csfub.md):
//   N_srv(p, t) = sum_u 1[AccessOK(u, p, t) and BackhaulOK(p)],  N*(t) = max_{p in P_t} N_srv(p, t).
//
// Two evaluators share one definition:
// - CachedCsfub reads a precomputed cache (CsfubCache): BackhaulOK of every grid candidate
//   and, per receiver cell of the region, a bitset over grid candidates of AccessOK to a
//   receiver at that cell's centre. A step ANDs the users' cell bitsets with the backhaul
//   bitset: a few hundred 64-bit operations. Users snap to their cell's centre, and the
//   per-step candidates (above users, centroid, MEC centre) snap to their grid site, which
//   is already in the grid, so cached mode evaluates the grid set only.
// - ExactCsfub casts fresh rays and evaluates links from every candidate (grid and the
//   exact per-step ones) to the users' exact positions.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "core/progress.h"
#include "relay/candidates.h"
#include "relay/simulator.h"

namespace skyrelay {

/// Feasibility class of a step: full (N* = U), partial (0 < N* < U), none (N* = 0).
enum class Feasibility : std::uint8_t { kNone = 0, kPartial = 1, kFull = 2 };
const char* feasibility_name(Feasibility f);
Feasibility classify_feasibility(int n_star, int users);

/// Result of one step.
struct CsfubResult {
  int n_star = 0;                 ///< N*(t)
  Feasibility feasibility = Feasibility::kNone;
  /// Index of p*: a grid candidate (< grid size), or grid size + k for the k-th per-step
  /// candidate (exact mode only); -1 when N* = 0 (no candidate serves anyone).
  long long candidate = -1;
  Point3 p_star;                  ///< p*, m AMSL (unset when candidate = -1)
  double p_star_agl_m = 0.0;
  std::uint64_t served_mask = 0;  ///< bit u: user u is served from p*
};

/// Options of the precompute.
struct CsfubPrecomputeOptions {
  /// Cache file to write (atomically); empty = keep the cache in memory only.
  std::filesystem::path out;
  /// Reuse the completed candidate blocks of an interrupted run (from "<out>.partial").
  bool resume = false;
  /// Stop after this many new blocks (0 = no limit): simulates an interruption, for tests.
  std::size_t max_new_blocks = 0;
};

/// Cache file format version.
inline constexpr std::uint32_t kCsfubCacheVersion = 1;

/// Precomputed CS-FUB bitsets (see file comment). Either owned in memory or a read-only
/// memory map of a cache file.
class CsfubCache {
 public:
  /// Computes the cache for `world` (TBB-parallel over blocks of 64 candidates). Writes
  /// options.out when set, with a "<out>.partial" sidecar of completed blocks while it
  /// runs (removed on success). Throws RunError if stopped by max_new_blocks.
  static CsfubCache compute(const RelayWorld& world, const CsfubPrecomputeOptions& options = {},
                            Progress* progress = nullptr);
  /// Memory-maps and validates a cache file: InputError (naming the file) if it is not a
  /// CS-FUB cache, has another format version, is truncated, fails its checksum, or was
  /// built for another scenario, terrain or skyrelay version.
  static CsfubCache load(const std::filesystem::path& path, const RelayWorld& world);

  CsfubCache(CsfubCache&&) noexcept;
  CsfubCache& operator=(CsfubCache&&) noexcept;
  ~CsfubCache();

  [[nodiscard]] const CandidateGrid& grid() const { return grid_; }
  /// 64-bit words per bitset: ceil(candidates / 64).
  [[nodiscard]] std::size_t words() const { return words_; }
  [[nodiscard]] std::size_t receivers() const { return receivers_; }
  /// BackhaulOK bitset over grid candidates.
  [[nodiscard]] const std::uint64_t* backhaul_bits() const { return data_; }
  /// AccessOK bitset over grid candidates for receiver cell `cell` (region row-major).
  [[nodiscard]] const std::uint64_t* access_bits(std::size_t cell) const { return data_ + words_ * (1 + cell); }
  [[nodiscard]] bool backhaul_ok(std::size_t candidate) const {
    return (data_[candidate / 64] >> (candidate % 64)) & 1u;
  }
  /// Hex SHA-256 of the format version, the skyrelay version (kVersion), the scenario's
  /// cache key text and the terrain hash.
  [[nodiscard]] const std::string& key() const { return key_; }
  /// Seconds the compute took (0 for a loaded cache).
  [[nodiscard]] double compute_seconds() const { return compute_s_; }

  /// The key a cache for `world` must carry.
  static std::string key_for(const RelayWorld& world);

 private:
  CsfubCache() = default;
  struct Mapping;
  CandidateGrid grid_;
  std::size_t words_ = 0, receivers_ = 0;
  std::vector<std::uint64_t> owned_;
  std::unique_ptr<Mapping> mapping_;
  const std::uint64_t* data_ = nullptr;
  std::string key_;
  double compute_s_ = 0.0;
};

/// CS-FUB from the cache. Cheap to copy; holds references.
class CachedCsfub {
 public:
  CachedCsfub(const RelayWorld& world, const CsfubCache& cache);
  /// N*(t) for users at these positions (each snaps to its region cell's receiver).
  [[nodiscard]] CsfubResult evaluate(std::span<const Point3> users) const;
  /// Same, from the users' receiver cells (region row-major indices).
  [[nodiscard]] CsfubResult evaluate_cells(std::span<const std::size_t> cells) const;
  /// Receiver cell of a user position (clamped into the region).
  [[nodiscard]] std::size_t receiver_cell(const Point3& user) const;

 private:
  const RelayWorld& world_;
  const CsfubCache& cache_;
};

/// CS-FUB with fresh rays to the users' exact positions over the full P_t (grid plus
/// per-step candidates). BackhaulOK of the grid candidates is evaluated once at
/// construction (it does not depend on t); per-step candidates get fresh backhaul links.
class ExactCsfub {
 public:
  explicit ExactCsfub(const RelayWorld& world);
  [[nodiscard]] CsfubResult evaluate(std::span<const Point3> users) const;
  /// Every candidate of P_t for these users, m AMSL: the grid (in index order), then the
  /// per-step ones (dynamic_candidate_sites x levels, site-major).
  [[nodiscard]] std::vector<Point3> candidates(std::span<const Point3> users) const;
  [[nodiscard]] const CandidateGrid& grid() const { return grid_; }
  [[nodiscard]] bool grid_backhaul_ok(std::size_t i) const { return backhaul_[i] != 0; }

 private:
  const RelayWorld& world_;
  CandidateGrid grid_;
  std::vector<Point3> positions_;       ///< grid candidates, m AMSL
  std::vector<std::uint8_t> backhaul_;  ///< 1 = BackhaulOK
};

/// Access range bound, m (3-D): no access link longer than this can reach tau_a with a
/// ground terminal whose land-cover loss is `landcover_db`. It inverts the model's
/// path-loss lower bound (minimum_path_loss_db of path_loss_family(link model)), which
/// every link's total loss meets: FSPL for the knife-edge, Deygout and constant models,
/// and for rma-av a bound ~0.006 dB below FSPL (RMa-AV LoS at h_UT >= 146.8 m), which
/// makes the range ~0.07 % longer than free space alone. Accurate to 1e-9 relative, plus
/// 1 mm of slack, always on the long (safe) side.
double access_range_bound_m(const Scenario& s, double landcover_db);

}  // namespace skyrelay
