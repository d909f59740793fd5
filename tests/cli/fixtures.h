#pragma once
// Small bad and good input files for the end-to-end tests, built on the fly with GDAL.
#include <filesystem>

namespace skyrelay::test {

/// A terrain stack GeoTIFF (EPSG:2157, 400 m, cols x rows, north-west corner at ITM
/// (560000, 700000)), flat at height_m, one land class; `bands` < 3 makes a bad one.
void write_flat_stack(const std::filesystem::path& path, int cols, int rows, float height_m,
                      float landclass = 1.0f, int bands = 3, int epsg = 2157);
/// A single-band GeoTIFF with no geotransform and no CRS.
void write_ungeoreferenced_tif(const std::filesystem::path& path);
/// A file that starts like a TIFF and then holds garbage.
void write_corrupt_tif(const std::filesystem::path& path);
/// The first `keep_bytes` of `src` copied to `dst`.
void write_truncated_copy(const std::filesystem::path& src, const std::filesystem::path& dst,
                          std::size_t keep_bytes);

}  // namespace skyrelay::test
