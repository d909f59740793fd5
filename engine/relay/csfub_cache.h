#pragma once
// The CS-FUB cache (docs/csfub.md, "Cache"): BackhaulOK of every grid candidate and, per
// receiver cell of the region, a bitset over grid candidates of AccessOK to a receiver at
// that cell's centre. Computed once per scenario and terrain; stored as a checksummed,
// memory-mapped file keyed by its provenance stamp; an interrupted precompute resumes
// from a sidecar of completed blocks. Evaluating the bound from it is relay/csfub.h.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/progress.h"
#include "core/provenance.h"
#include "relay/candidates.h"
#include "relay/world.h"

namespace skyrelay {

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
  /// Computes shard `shard_index` of `shard_count` of the precompute, for separate
  /// processes: the candidate blocks b with b % shard_count == shard_index, as bytes
  /// for merge_shards (tagged with key_for(world)). No file is written. Throws
  /// InputError unless 0 <= shard_index < shard_count.
  static std::string compute_shard(const RelayWorld& world, int shard_index, int shard_count,
                                   Progress* progress = nullptr);
  /// The cache assembled from the bytes of every shard (compute_shard, in any order),
  /// written to options.out when set (options.resume and max_new_blocks do not apply):
  /// byte for byte the file compute() writes. Throws RunError if a shard was computed
  /// for another world, is damaged, or a block is missing or given twice.
  static CsfubCache merge_shards(const RelayWorld& world, const std::vector<std::string>& shards,
                                 const CsfubPrecomputeOptions& options = {});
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
  /// The cache's key: provenance_for(world).key().
  [[nodiscard]] const std::string& key() const { return key_; }
  /// Seconds the compute took (0 for a loaded cache).
  [[nodiscard]] double compute_seconds() const { return compute_s_; }
  /// Candidate blocks compute() took from the .partial file of a --resume (0 otherwise),
  /// of words() in all.
  [[nodiscard]] std::size_t resumed_blocks() const { return resumed_blocks_; }

  /// The provenance stamp of a cache for `world`: the cache format version, the build's
  /// software_id(), the scenario's cache key text (csfub_cache_key_text) and the terrain's
  /// content hash.
  static Provenance provenance_for(const RelayWorld& world);
  /// The key a cache for `world` must carry: provenance_for(world).key().
  static std::string key_for(const RelayWorld& world);

 private:
  CsfubCache() = default;
  /// Grid, sizes and key of a cache for `world`, with a zeroed payload.
  static CsfubCache empty_for(const RelayWorld& world);
  /// Writes the cache file (header, payload) to `path` atomically.
  void write_file(const RelayWorld& world, const std::filesystem::path& path) const;
  struct Mapping;
  CandidateGrid grid_;
  std::size_t words_ = 0, receivers_ = 0;
  std::vector<std::uint64_t> owned_;
  std::unique_ptr<Mapping> mapping_;
  const std::uint64_t* data_ = nullptr;
  std::string key_;
  double compute_s_ = 0.0;
  std::size_t resumed_blocks_ = 0;
};

}  // namespace skyrelay
