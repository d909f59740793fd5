// Fuzzes the terrain stack loader with mutated GeoTIFF bytes. The loader must either
// return a valid stack or throw InputError; any crash, hang or other exception is a bug.
#include <cpl_vsi.h>
#include <gdal.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "core/error.h"
#include "terrain/gdal_env.h"
#include "terrain/terrain_stack.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  skyrelay::ensure_gdal_ready();
  static const std::string kPath = "/vsimem/fuzz_terrain.tif";
  VSILFILE* f = VSIFileFromMemBuffer(kPath.c_str(), const_cast<GByte*>(data), size, FALSE);
  if (!f) return 0;
  VSIFCloseL(f);
  // Inputs that declare rasters larger than the fuzzer's memory limit allows are skipped:
  // the loader's size limit is tested by the terrain suite; here they would only report
  // an out-of-memory of the fuzzing process.
  if (GDALDatasetH h = GDALOpen(kPath.c_str(), GA_ReadOnly)) {
    const double cells = static_cast<double>(GDALGetRasterXSize(h)) * GDALGetRasterYSize(h);
    GDALClose(h);
    if (cells > 4e6) {
      VSIUnlink(kPath.c_str());
      return 0;
    }
  }
  try {
    const skyrelay::TerrainStack stack = skyrelay::load_terrain_stack(kPath);
    // A stack that loads must be internally consistent.
    if (stack.elevation_m.size() != stack.grid.size() || stack.landcover.size() != stack.grid.size())
      std::abort();
  } catch (const skyrelay::InputError&) {
    // expected for malformed input
  }
  VSIUnlink(kPath.c_str());
  return 0;
}
