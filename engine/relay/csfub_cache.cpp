// The CS-FUB cache: its precompute, its file format (header, payload checksum, memory-
// mapped reader) and the resume sidecar of an interrupted precompute (docs/csfub.md, "Cache").
#include "relay/csfub_cache.h"


#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <oneapi/tbb/blocked_range.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>

#include "core/atomic_file.h"
#include "core/parallel.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/provenance.h"

#include "relay/reach.h"

namespace skyrelay {
namespace {

constexpr char kMagic[8] = {'S', 'K', 'Y', 'C', 'S', 'F', 'U', 'B'};
constexpr char kPartialMagic[8] = {'S', 'K', 'Y', 'C', 'S', 'P', 'R', 'T'};

/// Fixed-size little-endian header of a cache file; the payload follows it:
/// backhaul bitset (words), then one access bitset (words) per receiver cell.
struct CacheHeader {
  char magic[8];
  std::uint32_t version;
  std::uint32_t header_bytes;
  std::uint64_t payload_bytes;
  std::uint32_t candidates;
  std::uint32_t receivers;
  std::uint32_t words;
  std::uint32_t levels;
  std::uint32_t region_cols;
  std::uint32_t region_rows;
  char key_hex[64];             ///< CsfubCache::key_for(world)
  char payload_sha256_hex[64];  ///< SHA-256 of the payload bytes
};
static_assert(sizeof(CacheHeader) == 176);
static_assert(std::endian::native == std::endian::little, "cache files are little-endian");

/// Header of the "<out>.partial" sidecar; then records of kRecordWords words each.
struct PartialHeader {
  char magic[8];
  std::uint32_t version;
  std::uint32_t receivers;
  std::uint32_t words;
  std::uint32_t reserved;
  char key_hex[64];
};
static_assert(sizeof(PartialHeader) == 88);

std::string hex_of(const char (&field)[64]) { return std::string(field, 64); }

/// Per-receiver inputs of the precompute.
struct Receivers {
  std::vector<Point3> pos;            ///< m AMSL
  std::vector<double> range_m;        ///< access_range_bound_m for its land-cover loss
};


Receivers make_receivers(const RelayWorld& world) {
  const GridSpec& g = world.region();
  const Scenario& s = world.scenario();
  Receivers r;
  r.pos.resize(g.size());
  r.range_m.resize(g.size());
  for (int row = 0; row < g.rows; ++row)
    for (int col = 0; col < g.cols; ++col) {
      const std::size_t k = g.index(col, row);
      const Point2 c = g.itm_from_cell(col, row);
      r.pos[k] = world.above_surface(c.e_m, c.n_m, s.users.height_m);
      r.range_m[k] = ground_access_range_m(world, r.pos[k]);
    }
  return r;
}

/// Computes one block of 64 grid candidates: the backhaul word and word `block` of every
/// receiver's access bitset (written into `rx_words`, receivers x 1).
std::uint64_t compute_block(const RelayWorld& world, const CandidateGrid& grid, const Receivers& rx,
                            std::size_t block, std::vector<std::uint64_t>& rx_words) {
  const GridSpec& g = world.region();
  const double tau_a = world.scenario().link.tau_access_dbm;
  const std::size_t first = block * 64, last = std::min(grid.size(), first + 64);
  double max_range = 0;
  for (double r : rx.range_m) max_range = std::max(max_range, r);
  rx_words.assign(rx.pos.size(), 0);

  std::uint64_t bh = 0;
  std::vector<Segment> segs;
  std::vector<std::uint32_t> seg_rx;
  std::vector<std::uint8_t> seg_bit;
  std::vector<Point3> cand(last - first);
  for (std::size_t i = first; i < last; ++i) {
    const Point2 p = grid.position(i);
    const Point3 P = world.above_surface(p.e_m, p.n_m, grid.agl_m(i));
    cand[i - first] = P;
    if (world.backhaul_ok(world.backhaul_rssi_dbm(P))) bh |= std::uint64_t{1} << (i - first);
    // Receivers that the range bound does not rule out.
    const CellWindow win = window_around(g, P, max_range);
    for (int row = win.r0; row <= win.r1; ++row)
      for (int col = win.c0; col <= win.c1; ++col) {
        const std::size_t k = g.index(col, row);
        if (distance_3d_m(P, rx.pos[k]) > rx.range_m[k]) continue;
        segs.push_back({P, rx.pos[k]});
        seg_rx.push_back(static_cast<std::uint32_t>(k));
        seg_bit.push_back(static_cast<std::uint8_t>(i - first));
      }
  }
  std::vector<std::uint8_t> los(segs.size());
  world.scene().visible_batch(segs, los);
  const LinkEvaluator& links = world.access_links();
  for (std::size_t j = 0; j < segs.size(); ++j) {
    const double rssi = links.evaluate_known_los(segs[j].a, segs[j].b, los[j] != 0, world.access_budget()).rssi_dbm;
    if (rssi >= tau_a) rx_words[seg_rx[j]] |= std::uint64_t{1} << seg_bit[j];
  }
  return bh;
}

/// Appends completed blocks to the sidecar; reads back valid ones on resume. Each record
/// is [block index, backhaul word, receivers words, 4 words of SHA-256 prefix check].
class PartialFile {
 public:
  PartialFile(std::filesystem::path path, const std::string& key, std::size_t receivers, std::size_t words)
      : path_(std::move(path)), key_(key), receivers_(receivers), words_(words) {}
  ~PartialFile() {
    if (f_) std::fclose(f_);
  }
  PartialFile(const PartialFile&) = delete;
  PartialFile& operator=(const PartialFile&) = delete;

  [[nodiscard]] std::size_t record_words() const { return 2 + receivers_ + 4; }

  /// Loads valid records (stops at the first damaged one); empty if none or mismatched.
  std::vector<std::vector<std::uint64_t>> read_valid() const {
    std::vector<std::vector<std::uint64_t>> out;
    FILE* f = std::fopen(path_.c_str(), "rb");
    if (!f) return out;
    PartialHeader h{};
    if (std::fread(&h, sizeof h, 1, f) == 1 && std::memcmp(h.magic, kPartialMagic, 8) == 0 &&
        h.version == kCsfubCacheVersion && h.receivers == receivers_ && h.words == words_ &&
        hex_of(h.key_hex) == key_) {
      std::vector<std::uint64_t> rec(record_words());
      while (std::fread(rec.data(), 8, rec.size(), f) == rec.size()) {
        if (!check(rec) || rec[0] >= words_) break;
        out.push_back(rec);
      }
    }
    std::fclose(f);
    return out;
  }

  /// Starts the sidecar afresh (header plus `keep` records).
  void start(const std::vector<std::vector<std::uint64_t>>& keep) {
    f_ = std::fopen(path_.c_str(), "wb");
    if (!f_) throw InputError(path_.string() + ": cannot write the resume file");
    PartialHeader h{};
    std::memcpy(h.magic, kPartialMagic, 8);
    h.version = kCsfubCacheVersion;
    h.receivers = static_cast<std::uint32_t>(receivers_);
    h.words = static_cast<std::uint32_t>(words_);
    std::memcpy(h.key_hex, key_.data(), 64);
    std::fwrite(&h, sizeof h, 1, f_);
    for (const auto& r : keep) std::fwrite(r.data(), 8, r.size(), f_);
    std::fflush(f_);
  }

  void append(std::size_t block, std::uint64_t bh, const std::vector<std::uint64_t>& words) {
    std::vector<std::uint64_t> rec(record_words());
    rec[0] = block;
    rec[1] = bh;
    std::copy(words.begin(), words.end(), rec.begin() + 2);
    seal(rec);
    std::lock_guard lock(mutex_);
    if (std::fwrite(rec.data(), 8, rec.size(), f_) != rec.size() || std::fflush(f_) != 0)
      throw RunError(path_.string() + ": write failed");
  }

  void remove() {
    if (f_) std::fclose(f_);
    f_ = nullptr;
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }

 private:
  void digest(const std::vector<std::uint64_t>& rec, std::uint64_t out[4]) const {
    const std::string hex = sha256_hex(rec.data(), (rec.size() - 4) * 8);
    for (int i = 0; i < 4; ++i) out[i] = std::stoull(hex.substr(16 * i, 16), nullptr, 16);
  }
  void seal(std::vector<std::uint64_t>& rec) const {
    std::uint64_t d[4];
    digest(rec, d);
    std::copy(d, d + 4, rec.end() - 4);
  }
  [[nodiscard]] bool check(const std::vector<std::uint64_t>& rec) const {
    std::uint64_t d[4];
    digest(rec, d);
    return std::equal(d, d + 4, rec.end() - 4);
  }

  std::filesystem::path path_;
  std::string key_;
  std::size_t receivers_, words_;
  FILE* f_ = nullptr;
  std::mutex mutex_;
};

/// Read-only memory map of a whole file.
class MappedFile {
 public:
  explicit MappedFile(const std::filesystem::path& path) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec))
      throw InputError(path.string() + ": is a folder, expected a CS-FUB cache file");
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) throw InputError(path.string() + ": cannot open CS-FUB cache: " + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd_, &st) != 0) {
      ::close(fd_);
      throw InputError(path.string() + ": cannot stat CS-FUB cache");
    }
    size_ = static_cast<std::size_t>(st.st_size);
    if (size_ > 0) {
      void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd_, 0);
      if (p == MAP_FAILED) {
        ::close(fd_);
        throw InputError(path.string() + ": cannot map CS-FUB cache: " + std::strerror(errno));
      }
      data_ = static_cast<const unsigned char*>(p);
    }
  }
  ~MappedFile() {
    if (data_) ::munmap(const_cast<unsigned char*>(data_), size_);
    if (fd_ >= 0) ::close(fd_);
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  [[nodiscard]] const unsigned char* data() const { return data_; }
  [[nodiscard]] std::size_t size() const { return size_; }

 private:
  int fd_ = -1;
  const unsigned char* data_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace

struct CsfubCache::Mapping {
  explicit Mapping(const std::filesystem::path& p) : file(p) {}
  MappedFile file;
};

CsfubCache::CsfubCache(CsfubCache&&) noexcept = default;
CsfubCache& CsfubCache::operator=(CsfubCache&&) noexcept = default;
CsfubCache::~CsfubCache() = default;

Provenance CsfubCache::provenance_for(const RelayWorld& world) {
  // The skyrelay version is part of the stamp: a change of the link model or the pruning
  // must not silently reuse caches computed by another build.
  Provenance p("skyrelay-csfub-cache " + std::to_string(kCsfubCacheVersion));
  p.add_text("scenario", csfub_cache_key_text(world.scenario()));
  p.add_hash("terrain", world.terrain().content_hash());
  return p;
}

std::string CsfubCache::key_for(const RelayWorld& world) { return provenance_for(world).key(); }

CsfubCache CsfubCache::empty_for(const RelayWorld& world) {
  CsfubCache c;
  c.grid_ = CandidateGrid::from_scenario(world.scenario(), world.region());
  c.words_ = (c.grid_.size() + 63) / 64;
  c.receivers_ = world.region().size();
  c.key_ = key_for(world);
  if (c.grid_.size() > 0xffffffffu) throw InputError("too many CS-FUB candidates");
  c.owned_.assign(c.words_ * (1 + c.receivers_), 0);
  return c;
}

CsfubCache CsfubCache::compute(const RelayWorld& world, const CsfubPrecomputeOptions& options, Progress* progress) {
  const auto t0 = std::chrono::steady_clock::now();
  CsfubCache c = empty_for(world);

  const Receivers rx = make_receivers(world);
  std::vector<char> done(c.words_, 0);
  auto store = [&](std::size_t block, std::uint64_t bh, const std::uint64_t* words) {
    c.owned_[block] = bh;
    for (std::size_t k = 0; k < c.receivers_; ++k) c.owned_[c.words_ * (1 + k) + block] = words[k];
    done[block] = 1;
  };

  std::unique_ptr<PartialFile> partial;
  if (!options.out.empty()) {
    AtomicOutput probe(options.out);  // checks the directory early (InputError)
    std::filesystem::path ppath = options.out;
    ppath += ".partial";
    partial = std::make_unique<PartialFile>(ppath, c.key_, c.receivers_, c.words_);
    std::vector<std::vector<std::uint64_t>> keep;
    if (options.resume) keep = partial->read_valid();
    for (const auto& r : keep) store(r[0], r[1], r.data() + 2);
    c.resumed_blocks_ = keep.size();
    partial->start(keep);
  }

  std::vector<std::size_t> todo;
  for (std::size_t b = 0; b < c.words_; ++b)
    if (!done[b]) todo.push_back(b);
  if (options.max_new_blocks > 0 && todo.size() > options.max_new_blocks) todo.resize(options.max_new_blocks);
  const bool complete = todo.size() == static_cast<std::size_t>(std::count(done.begin(), done.end(), 0));

  progress_begin(progress, "CS-FUB precompute", todo.size());
  std::mutex store_mutex;
  parallel::for_each_index(std::size_t{0}, todo.size(), [&](std::size_t j) {
    std::vector<std::uint64_t> words;
    const std::uint64_t bh = compute_block(world, c.grid_, rx, todo[j], words);
    if (partial) partial->append(todo[j], bh, words);
    {
      std::lock_guard lock(store_mutex);
      store(todo[j], bh, words.data());
    }
    progress_advance(progress);
  });
  progress_end(progress);
  if (!complete)
    throw RunError("CS-FUB precompute stopped after " + std::to_string(todo.size()) +
                   " blocks; rerun with --resume to finish");

  c.data_ = c.owned_.data();
  if (!options.out.empty()) {
    c.write_file(world, options.out);
    partial->remove();
  }
  c.compute_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return c;
}

void CsfubCache::write_file(const RelayWorld& world, const std::filesystem::path& path) const {
  CacheHeader h{};
  std::memcpy(h.magic, kMagic, 8);
  h.version = kCsfubCacheVersion;
  h.header_bytes = sizeof(CacheHeader);
  h.payload_bytes = owned_.size() * 8;
  h.candidates = static_cast<std::uint32_t>(grid_.size());
  h.receivers = static_cast<std::uint32_t>(receivers_);
  h.words = static_cast<std::uint32_t>(words_);
  h.levels = static_cast<std::uint32_t>(grid_.levels_agl_m.size());
  h.region_cols = static_cast<std::uint32_t>(world.region().cols);
  h.region_rows = static_cast<std::uint32_t>(world.region().rows);
  std::memcpy(h.key_hex, key_.data(), 64);
  const std::string sum = sha256_hex(owned_.data(), h.payload_bytes);
  std::memcpy(h.payload_sha256_hex, sum.data(), 64);
  AtomicOutput out(path);
  {
    FILE* f = std::fopen(out.temp_path().c_str(), "wb");
    if (!f) throw RunError(out.temp_path().string() + ": cannot write");
    const bool ok = std::fwrite(&h, sizeof h, 1, f) == 1 &&
                    std::fwrite(owned_.data(), 8, owned_.size(), f) == owned_.size();
    if (std::fclose(f) != 0 || !ok) throw RunError(path.string() + ": write failed");
  }
  out.commit();
}

std::string CsfubCache::compute_shard(const RelayWorld& world, int shard_index, int shard_count, Progress* progress) {
  if (shard_count < 1 || shard_index < 0 || shard_index >= shard_count)
    throw InputError("CS-FUB precompute shard " + std::to_string(shard_index) + " of " + std::to_string(shard_count) +
                     ": expected 0 <= shard < count");
  const CsfubCache c = empty_for(world);
  const Receivers rx = make_receivers(world);
  std::vector<std::size_t> todo;
  for (std::size_t b = static_cast<std::size_t>(shard_index); b < c.words_; b += static_cast<std::size_t>(shard_count))
    todo.push_back(b);
  // Shard bytes: [magic, key, receivers, words], then per block [block, backhaul word,
  // one word per receiver] in block order.
  const std::size_t record = 2 + c.receivers_;
  std::vector<std::uint64_t> records(todo.size() * record);
  progress_begin(progress, "CS-FUB precompute (shard)", todo.size());
  parallel::for_each_index(std::size_t{0}, todo.size(), [&](std::size_t j) {
    std::vector<std::uint64_t> words;
    const std::uint64_t bh = compute_block(world, c.grid_, rx, todo[j], words);
    std::uint64_t* rec = records.data() + j * record;
    rec[0] = todo[j];
    rec[1] = bh;
    std::copy(words.begin(), words.end(), rec + 2);
    progress_advance(progress);
  });
  progress_end(progress);
  PartialHeader h{};
  std::memcpy(h.magic, kPartialMagic, 8);
  h.version = kCsfubCacheVersion;
  h.receivers = static_cast<std::uint32_t>(c.receivers_);
  h.words = static_cast<std::uint32_t>(c.words_);
  std::memcpy(h.key_hex, c.key_.data(), 64);
  std::string out(sizeof h + records.size() * 8, '\0');
  std::memcpy(out.data(), &h, sizeof h);
  std::memcpy(out.data() + sizeof h, records.data(), records.size() * 8);
  return out;
}

CsfubCache CsfubCache::merge_shards(const RelayWorld& world, const std::vector<std::string>& shards,
                                    const CsfubPrecomputeOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!options.out.empty()) AtomicOutput probe(options.out);  // checks the directory early (InputError)
  CsfubCache c = empty_for(world);
  const std::size_t record_bytes = 8 * (2 + c.receivers_);
  std::vector<char> done(c.words_, 0);
  for (std::size_t s = 0; s < shards.size(); ++s) {
    const std::string& b = shards[s];
    PartialHeader h{};
    if (b.size() < sizeof h) throw RunError("CS-FUB shard " + std::to_string(s) + " is truncated");
    std::memcpy(&h, b.data(), sizeof h);
    if (std::memcmp(h.magic, kPartialMagic, 8) != 0 || h.version != kCsfubCacheVersion || hex_of(h.key_hex) != c.key_ ||
        h.receivers != c.receivers_ || h.words != c.words_ || (b.size() - sizeof h) % record_bytes != 0)
      throw RunError("CS-FUB shard " + std::to_string(s) + " was computed for another scenario or is damaged");
    for (std::size_t off = sizeof h; off < b.size(); off += record_bytes) {
      std::uint64_t block = 0, bh = 0;
      std::memcpy(&block, b.data() + off, 8);
      std::memcpy(&bh, b.data() + off + 8, 8);
      if (block >= c.words_ || done[block])
        throw RunError("CS-FUB shard " + std::to_string(s) + ": block " + std::to_string(block) +
                       " is out of range or given twice");
      done[block] = 1;
      c.owned_[block] = bh;
      for (std::size_t k = 0; k < c.receivers_; ++k)
        std::memcpy(&c.owned_[c.words_ * (1 + k) + block], b.data() + off + 16 + 8 * k, 8);
    }
  }
  const auto missing = std::count(done.begin(), done.end(), 0);
  if (missing > 0)
    throw RunError("CS-FUB shards lack " + std::to_string(missing) + " of " + std::to_string(c.words_) + " blocks");
  c.data_ = c.owned_.data();
  if (!options.out.empty()) c.write_file(world, options.out);
  c.compute_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return c;
}

CsfubCache CsfubCache::load(const std::filesystem::path& path, const RelayWorld& world) {
  CsfubCache c;
  c.mapping_ = std::make_unique<Mapping>(path);
  const MappedFile& f = c.mapping_->file;
  const std::string name = path.string();
  if (f.size() < sizeof(CacheHeader)) {
    if (f.size() >= 8 && std::memcmp(f.data(), kMagic, 8) != 0)
      throw InputError(name + ": not a skyrelay CS-FUB cache (bad magic)");
    throw InputError(name + ": CS-FUB cache is truncated (" + std::to_string(f.size()) + " bytes, header alone is " +
                     std::to_string(sizeof(CacheHeader)) + ")");
  }
  CacheHeader h;
  std::memcpy(&h, f.data(), sizeof h);
  if (std::memcmp(h.magic, kMagic, 8) != 0) throw InputError(name + ": not a skyrelay CS-FUB cache (bad magic)");
  if (h.version != kCsfubCacheVersion)
    throw InputError(name + ": CS-FUB cache format version " + std::to_string(h.version) + ", expected " +
                     std::to_string(kCsfubCacheVersion) + "; rerun 'skyrelay csfub precompute'");
  if (h.header_bytes != sizeof(CacheHeader) || f.size() != h.header_bytes + h.payload_bytes)
    throw InputError(name + ": CS-FUB cache is truncated or padded (" + std::to_string(f.size()) +
                     " bytes, header says " + std::to_string(std::uint64_t{h.header_bytes} + h.payload_bytes) + ")");
  const std::string expect = key_for(world);
  if (const std::string have = hex_of(h.key_hex); have != expect) {
    const std::size_t shown = distinguishing_prefix(have, expect);  // where the keys part
    throw InputError(name + ": CS-FUB cache was built for another scenario, terrain or skyrelay build (key " +
                     have.substr(0, shown) + ", scenario '" + world.scenario().name + "' needs " +
                     expect.substr(0, shown) + "); rerun 'skyrelay csfub precompute'");
  }
  c.grid_ = CandidateGrid::from_scenario(world.scenario(), world.region());
  c.words_ = (c.grid_.size() + 63) / 64;
  c.receivers_ = world.region().size();
  if (h.candidates != c.grid_.size() || h.receivers != c.receivers_ || h.words != c.words_ ||
      h.payload_bytes != 8 * c.words_ * (1 + c.receivers_))
    throw InputError(name + ": CS-FUB cache dimensions do not match the scenario");
  const unsigned char* payload = f.data() + h.header_bytes;
  if (sha256_hex(payload, h.payload_bytes) != hex_of(h.payload_sha256_hex))
    throw InputError(name + ": CS-FUB cache is corrupt (payload checksum mismatch)");
  c.data_ = reinterpret_cast<const std::uint64_t*>(payload);
  c.key_ = expect;
  return c;
}

}  // namespace skyrelay
