// Fuzzes the CS-FUB cache reader with arbitrary file contents, against a small fixed
// relay world. The reader must accept only a valid cache of that world and throw
// InputError for everything else; crashes and other exceptions are bugs.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "core/error.h"
#include "relay/csfub.h"
#include "relay/scenario.h"
#include "relay/simulator.h"
#include "terrain/synthetic.h"

namespace {
const skyrelay::RelayWorld& world() {
  static const auto* w = [] {
    skyrelay::SyntheticTerrainOptions t;
    t.cols = t.rows = 24;
    skyrelay::TerrainStack terrain = skyrelay::make_synthetic_terrain(t);
    skyrelay::Scenario s;
    s.name = "fuzz";
    const skyrelay::Point2 c = terrain.grid.centre();
    s.region.centre_e_m = c.e_m;
    s.region.centre_n_m = c.n_m;
    s.region.width_m = s.region.height_m = 16 * terrain.grid.cell_m;
    s.bs.e_m = c.e_m + 100;
    s.bs.n_m = c.n_m + 100;
    s.candidates.altitudes_agl_m = {60.0};
    s.terrain.stack = "in-memory";
    return new skyrelay::RelayWorld(s, std::move(terrain));
  }();
  return *w;
}
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // Seed corpus entry: a valid cache of the fuzz world.
  const char* dir = std::getenv("SKYRELAY_FUZZ_WRITE_SEED");
  if (dir) {
    skyrelay::CsfubPrecomputeOptions o;
    o.out = std::filesystem::path(dir) / "valid.csfub";
    skyrelay::CsfubCache::compute(world(), o);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/skyrelay-fuzz-cache-" + std::to_string(::getpid()) + ".csfub";
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const skyrelay::CsfubCache cache = skyrelay::CsfubCache::load(path, world());
    // A cache that loads must answer queries within bounds.
    const skyrelay::CachedCsfub cs(world(), cache);
    const std::size_t cells[3] = {0, cache.receivers() / 2, cache.receivers() - 1};
    const auto r = cs.evaluate_cells(cells);
    if (r.n_star < 0 || r.n_star > 3) __builtin_trap();
  } catch (const skyrelay::InputError&) {
  }
  return 0;
}
