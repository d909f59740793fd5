#include "relay/csfub.h"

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
#include "core/version.h"
#include "propagation/path_loss_bound.h"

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

/// Access range bound, m, of a ground terminal at `ground` (m AMSL): access_range_bound_m
/// for the land-cover loss of its cell, as the access link model applies it (read off a
/// probe link from straight above).
double ground_access_range_m(const RelayWorld& world, const Point3& ground) {
  const Point3 probe{ground.e_m, ground.n_m, ground.z_m + 100.0};
  const double lc_db =
      world.access_links().evaluate_known_los(probe, ground, true, world.access_budget()).landcover_db;
  return access_range_bound_m(world.scenario(), std::max(0.0, lc_db));
}

/// Cells of `g` (inclusive column/row ranges, clamped to the grid; empty when c0 > c1 or
/// r0 > r1) whose cells can hold a point within `range_m` of `p` horizontally.
struct CellWindow {
  int c0, c1, r0, r1;
};
CellWindow window_around(const GridSpec& g, const Point3& p, double range_m) {
  return {std::max(0, static_cast<int>(std::floor(g.col_f(p.e_m - range_m)))),
          std::min(g.cols - 1, static_cast<int>(std::floor(g.col_f(p.e_m + range_m)))),
          std::max(0, static_cast<int>(std::floor(g.row_f(p.n_m + range_m)))),
          std::min(g.rows - 1, static_cast<int>(std::floor(g.row_f(p.n_m - range_m))))};
}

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

/// Bit-sliced maximum: counts per candidate lane of up to 127 users, per word.
struct WordMax {
  int value = -1;
  std::size_t word = 0;
  int lane = 0;
};

}  // namespace

struct CsfubCache::Mapping {
  explicit Mapping(const std::filesystem::path& p) : file(p) {}
  MappedFile file;
};

CsfubCache::CsfubCache(CsfubCache&&) noexcept = default;
CsfubCache& CsfubCache::operator=(CsfubCache&&) noexcept = default;
CsfubCache::~CsfubCache() = default;

const char* feasibility_name(Feasibility f) {
  switch (f) {
    case Feasibility::kFull: return "full";
    case Feasibility::kPartial: return "partial";
    case Feasibility::kNone: return "none";
  }
  return "?";
}

Feasibility classify_feasibility(int n_star, int users) {
  if (n_star <= 0) return Feasibility::kNone;
  return n_star >= users ? Feasibility::kFull : Feasibility::kPartial;
}

double access_range_bound_m(const Scenario& s, double landcover_db) {
  const double budget_db = s.link.access_tx_power_dbm + s.link.uav_gain_dbi + s.link.user_gain_dbi -
                           s.link.tau_access_dbm - landcover_db;
  const PathLossFamily family = path_loss_family(scenario_obstruction_model(s));
  const double f = s.link.freq_ghz;
  // minimum_path_loss_db rises with distance: bracket the budget, then bisect. `hi`
  // always has a lower bound above the budget, so every link at or beyond it fails.
  auto reachable = [&](double d_m) { return minimum_path_loss_db(family, d_m, f) <= budget_db; };
  constexpr double kShortest_m = 1e-3;
  double hi = free_space_range_m(budget_db + 1.0, f);
  for (int k = 0; k < 64 && reachable(hi); ++k) hi *= 2.0;
  double lo = std::max(kShortest_m, free_space_range_m(budget_db - 1.0, f));
  for (int k = 0; k < 64 && lo > kShortest_m && !reachable(lo); ++k) lo = std::max(kShortest_m, lo / 2.0);
  if (!reachable(lo)) return lo;
  for (int k = 0; k < 80 && hi - lo > 1e-9 * lo; ++k) {
    const double mid = 0.5 * (lo + hi);
    (reachable(mid) ? lo : hi) = mid;
  }
  // 1 mm of slack covers rounding of the 3-D distance.
  return hi + 1e-3;
}

std::string CsfubCache::key_for(const RelayWorld& world) {
  Sha256 h;
  h.update("skyrelay-csfub-cache v" + std::to_string(kCsfubCacheVersion) + "\n");
  // The code version too: a change of the link model or the pruning must not silently
  // reuse caches computed by another build.
  h.update(std::string("skyrelay ") + kVersion + "\n");
  h.update(csfub_cache_key_text(world.scenario()));
  h.update("terrain " + world.terrain().content_hash() + "\n");
  return h.hex();
}

CsfubCache CsfubCache::compute(const RelayWorld& world, const CsfubPrecomputeOptions& options, Progress* progress) {
  const auto t0 = std::chrono::steady_clock::now();
  CsfubCache c;
  c.grid_ = CandidateGrid::from_scenario(world.scenario(), world.region());
  c.words_ = (c.grid_.size() + 63) / 64;
  c.receivers_ = world.region().size();
  c.key_ = key_for(world);
  if (c.grid_.size() > 0xffffffffu) throw InputError("too many CS-FUB candidates");
  c.owned_.assign(c.words_ * (1 + c.receivers_), 0);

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
    CacheHeader h{};
    std::memcpy(h.magic, kMagic, 8);
    h.version = kCsfubCacheVersion;
    h.header_bytes = sizeof(CacheHeader);
    h.payload_bytes = c.owned_.size() * 8;
    h.candidates = static_cast<std::uint32_t>(c.grid_.size());
    h.receivers = static_cast<std::uint32_t>(c.receivers_);
    h.words = static_cast<std::uint32_t>(c.words_);
    h.levels = static_cast<std::uint32_t>(c.grid_.levels_agl_m.size());
    h.region_cols = static_cast<std::uint32_t>(world.region().cols);
    h.region_rows = static_cast<std::uint32_t>(world.region().rows);
    std::memcpy(h.key_hex, c.key_.data(), 64);
    const std::string sum = sha256_hex(c.owned_.data(), h.payload_bytes);
    std::memcpy(h.payload_sha256_hex, sum.data(), 64);
    AtomicOutput out(options.out);
    {
      FILE* f = std::fopen(out.temp_path().c_str(), "wb");
      if (!f) throw RunError(out.temp_path().string() + ": cannot write");
      const bool ok = std::fwrite(&h, sizeof h, 1, f) == 1 &&
                      std::fwrite(c.owned_.data(), 8, c.owned_.size(), f) == c.owned_.size();
      if (std::fclose(f) != 0 || !ok) throw RunError(options.out.string() + ": write failed");
    }
    out.commit();
    partial->remove();
  }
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
  if (hex_of(h.key_hex) != expect)
    throw InputError(name + ": CS-FUB cache was built for another scenario, terrain or skyrelay version (key " +
                     hex_of(h.key_hex).substr(0, 12) + ", scenario '" + world.scenario().name + "' needs " +
                     expect.substr(0, 12) + "); rerun 'skyrelay csfub precompute'");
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

// ---- cached evaluation -----------------------------------------------------------------

CachedCsfub::CachedCsfub(const RelayWorld& world, const CsfubCache& cache) : world_(world), cache_(cache) {}

std::size_t CachedCsfub::receiver_cell(const Point3& user) const {
  const GridSpec& g = world_.region();
  const int col = std::clamp(static_cast<int>(std::floor(g.col_f(user.e_m))), 0, g.cols - 1);
  const int row = std::clamp(static_cast<int>(std::floor(g.row_f(user.n_m))), 0, g.rows - 1);
  return g.index(col, row);
}

CsfubResult CachedCsfub::evaluate(std::span<const Point3> users) const {
  std::size_t cells[64];
  const std::size_t n = std::min<std::size_t>(users.size(), 64);
  for (std::size_t u = 0; u < n; ++u) cells[u] = receiver_cell(users[u]);
  CsfubResult r = evaluate_cells({cells, n});
  if (r.n_star <= 0 || !world_.scenario().candidates.dynamic) return r;
  // Ties: prefer the per-step candidates (snapped to their grid sites), centroid first,
  // then the MEC centre, then above each user; lowest level first.
  const std::vector<Point2> dyn = dynamic_candidate_sites(users.first(n));
  const CandidateGrid& g = cache_.grid();
  const std::uint64_t* bh = cache_.backhaul_bits();
  auto try_site = [&](const Point2& p) {
    const std::size_t site = g.nearest_site(p);
    for (std::size_t lvl = 0; lvl < g.levels_agl_m.size(); ++lvl) {
      const std::size_t i = g.index(site, lvl);
      if (!((bh[i / 64] >> (i % 64)) & 1u)) continue;
      std::uint64_t mask = 0;
      for (std::size_t u = 0; u < n; ++u)
        if ((cache_.access_bits(cells[u])[i / 64] >> (i % 64)) & 1u) mask |= std::uint64_t{1} << u;
      if (std::popcount(mask) == r.n_star) {
        r.candidate = static_cast<long long>(i);
        r.served_mask = mask;
        const Point2 q = g.position(i);
        r.p_star_agl_m = g.agl_m(i);
        r.p_star = world_.above_surface(q.e_m, q.n_m, r.p_star_agl_m);
        return true;
      }
    }
    return false;
  };
  for (std::size_t k = n; k < dyn.size(); ++k)
    if (try_site(dyn[k])) return r;
  for (std::size_t k = 0; k < n; ++k)
    if (try_site(dyn[k])) return r;
  return r;
}

CsfubResult CachedCsfub::evaluate_cells(std::span<const std::size_t> cells) const {
  const std::size_t U = cells.size();
  SKYRELAY_CHECK(U >= 1 && U <= 64, "1..64 users");
  const std::uint64_t* bh = cache_.backhaul_bits();
  const std::uint64_t* a[64];
  for (std::size_t u = 0; u < U; ++u) a[u] = cache_.access_bits(cells[u]);
  const std::size_t W = cache_.words();
  const int top_plane = std::bit_width(U) - 1;  // planes 0..top_plane hold counts up to U
  WordMax best;
  for (std::size_t w = 0; w < W; ++w) {
    const std::uint64_t b = bh[w];
    if (!b) continue;
    std::uint64_t plane[7] = {0, 0, 0, 0, 0, 0, 0};
    std::uint64_t any = 0;
    for (std::size_t u = 0; u < U; ++u) {
      std::uint64_t carry = a[u][w] & b;
      any |= carry;
      for (int k = 0; carry && k <= top_plane; ++k) {
        const std::uint64_t t = plane[k] & carry;
        plane[k] ^= carry;
        carry = t;
      }
    }
    if (!any) continue;
    std::uint64_t lanes = any;
    int value = 0;
    for (int k = top_plane; k >= 0; --k) {
      const std::uint64_t m = lanes & plane[k];
      if (m) {
        lanes = m;
        value |= 1 << k;
      }
    }
    if (value > best.value) {
      best = {value, w, std::countr_zero(lanes)};
      if (static_cast<std::size_t>(value) == U) break;
    }
  }
  CsfubResult r;
  if (best.value <= 0) {
    r.feasibility = Feasibility::kNone;
    return r;
  }
  const std::size_t i = best.word * 64 + best.lane;
  r.n_star = best.value;
  r.feasibility = classify_feasibility(r.n_star, static_cast<int>(U));
  r.candidate = static_cast<long long>(i);
  const Point2 p = cache_.grid().position(i);
  r.p_star_agl_m = cache_.grid().agl_m(i);
  r.p_star = world_.above_surface(p.e_m, p.n_m, r.p_star_agl_m);
  for (std::size_t u = 0; u < U; ++u)
    if ((a[u][best.word] >> best.lane) & 1u) r.served_mask |= std::uint64_t{1} << u;
  return r;
}

// ---- exact evaluation ------------------------------------------------------------------

ExactCsfub::ExactCsfub(const RelayWorld& world)
    : world_(world), grid_(CandidateGrid::from_scenario(world.scenario(), world.region())) {
  positions_.resize(grid_.size());
  backhaul_.resize(grid_.size());
  parallel::for_each_index(std::size_t{0}, grid_.size(), [&](std::size_t i) {
    const Point2 p = grid_.position(i);
    positions_[i] = world_.above_surface(p.e_m, p.n_m, grid_.agl_m(i));
    backhaul_[i] = world_.backhaul_ok(world_.backhaul_rssi_dbm(positions_[i])) ? 1 : 0;
  });
}

std::vector<Point3> ExactCsfub::candidates(std::span<const Point3> users) const {
  std::vector<Point3> out = positions_;
  if (world_.scenario().candidates.dynamic)
    for (const Point2& site : dynamic_candidate_sites(users))
      for (double agl : grid_.levels_agl_m) out.push_back(world_.above_surface(site.e_m, site.n_m, agl));
  return out;
}

CsfubResult ExactCsfub::evaluate(std::span<const Point3> users) const {
  const std::size_t U = users.size();
  SKYRELAY_CHECK(U >= 1 && U <= 64, "1..64 users");
  const Scenario& s = world_.scenario();
  const GridSpec& sg = grid_.sites_grid;
  const std::size_t G = grid_.size();

  // Per-step candidates with fresh backhaul.
  std::vector<Point3> dyn;
  if (s.candidates.dynamic)
    for (const Point2& site : dynamic_candidate_sites(users))
      for (double agl : grid_.levels_agl_m) dyn.push_back(world_.above_surface(site.e_m, site.n_m, agl));
  std::vector<std::uint8_t> dyn_bh(dyn.size());
  for (std::size_t k = 0; k < dyn.size(); ++k) dyn_bh[k] = world_.backhaul_ok(world_.backhaul_rssi_dbm(dyn[k]));

  std::vector<std::uint64_t> mask(G + dyn.size(), 0);
  std::vector<Segment> segs;
  std::vector<std::uint32_t> seg_cand;
  std::vector<std::uint8_t> seg_user;
  for (std::size_t u = 0; u < U; ++u) {
    const Point3& q = users[u];
    const double range = ground_access_range_m(world_, q);
    const CellWindow win = window_around(sg, q, range);
    for (std::size_t lvl = 0; lvl < grid_.levels_agl_m.size(); ++lvl)
      for (int row = win.r0; row <= win.r1; ++row)
        for (int col = win.c0; col <= win.c1; ++col) {
          const std::size_t i = grid_.index(sg.index(col, row), lvl);
          if (!backhaul_[i] || distance_3d_m(positions_[i], q) > range) continue;
          segs.push_back({positions_[i], q});
          seg_cand.push_back(static_cast<std::uint32_t>(i));
          seg_user.push_back(static_cast<std::uint8_t>(u));
        }
    for (std::size_t k = 0; k < dyn.size(); ++k) {
      if (!dyn_bh[k] || distance_3d_m(dyn[k], q) > range) continue;
      segs.push_back({dyn[k], q});
      seg_cand.push_back(static_cast<std::uint32_t>(G + k));
      seg_user.push_back(static_cast<std::uint8_t>(u));
    }
  }
  std::vector<std::uint8_t> los(segs.size());
  world_.scene().visible_batch(segs, los);
  const double tau_a = s.link.tau_access_dbm;
  std::vector<std::uint8_t> ok(segs.size());
  parallel::for_range(tbb::blocked_range<std::size_t>(0, segs.size(), 256), [&](const tbb::blocked_range<std::size_t>& br) {
    for (std::size_t j = br.begin(); j != br.end(); ++j)
      ok[j] = world_.access_links()
                  .evaluate_known_los(segs[j].a, segs[j].b, los[j] != 0, world_.access_budget())
                  .rssi_dbm >= tau_a;
  });
  for (std::size_t j = 0; j < segs.size(); ++j)
    if (ok[j]) mask[seg_cand[j]] |= std::uint64_t{1} << seg_user[j];

  CsfubResult r;
  int best = 0;
  std::size_t best_i = 0;
  for (std::size_t i = 0; i < mask.size(); ++i) {
    const int n = std::popcount(mask[i]);
    if (n > best) {
      best = n;
      best_i = i;
    }
  }
  // Ties: prefer the per-step candidates, centroid first, then the MEC centre, then
  // above each user (lowest level first), as cached mode does; else the lowest index.
  if (best > 0 && !dyn.empty()) {
    const std::size_t L = grid_.levels_agl_m.size();
    std::vector<std::size_t> order;
    for (std::size_t k = U; k < U + 2; ++k) order.push_back(k);
    for (std::size_t k = 0; k < U; ++k) order.push_back(k);
    bool found = false;
    for (std::size_t site : order) {
      for (std::size_t lvl = 0; lvl < L && !found; ++lvl) {
        const std::size_t i = G + site * L + lvl;
        if (std::popcount(mask[i]) == best) {
          best_i = i;
          found = true;
        }
      }
      if (found) break;
    }
  }
  r.n_star = best;
  r.feasibility = classify_feasibility(best, static_cast<int>(U));
  if (best == 0) return r;
  r.candidate = static_cast<long long>(best_i);
  r.served_mask = mask[best_i];
  if (best_i < G) {
    r.p_star = positions_[best_i];
    r.p_star_agl_m = grid_.agl_m(best_i);
  } else {
    r.p_star = dyn[best_i - G];
    r.p_star_agl_m = grid_.levels_agl_m[(best_i - G) % grid_.levels_agl_m.size()];
  }
  return r;
}

}  // namespace skyrelay
