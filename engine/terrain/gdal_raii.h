#pragma once
// Internal to the terrain module: RAII owners for GDAL handles and helpers that turn
// GDAL failures into one-line typed errors. Includes GDAL, so only terrain .cpp files
// include it.
#include <gdal.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace skyrelay::gdal {

/// Closes a GDAL dataset when it goes out of scope.
struct DatasetCloser {
  void operator()(GDALDataset* ds) const noexcept {
    if (ds) GDALClose(GDALDataset::ToHandle(ds));
  }
};
using DatasetPtr = std::unique_ptr<GDALDataset, DatasetCloser>;

/// Owns a NULL-terminated string list built with CSLAddString.
class StringList {
 public:
  StringList() = default;
  ~StringList() { CSLDestroy(list_); }
  StringList(const StringList&) = delete;
  StringList& operator=(const StringList&) = delete;
  StringList& add(const std::string& s) {
    list_ = CSLAddString(list_, s.c_str());
    return *this;
  }
  [[nodiscard]] char** get() const { return list_; }

 private:
  char** list_ = nullptr;
};

/// The last GDAL error on one line (newlines replaced), or "unknown GDAL error".
std::string last_error_line();

/// Opens a raster read-only. Throws InputError "<file>: <why>" if the file is missing,
/// not a readable raster, or (when require_georef) lacks a geotransform or CRS.
DatasetPtr open_raster(const std::filesystem::path& path, bool require_georef);

/// Creates an in-memory (MEM driver) dataset.
DatasetPtr create_mem(int cols, int rows, int bands, GDALDataType type);

/// Reads one whole band as float32; throws InputError naming `what` on failure.
std::vector<float> read_band_f32(GDALDataset& ds, int band, const std::string& what);

/// One line of text: newlines and tabs become spaces.
std::string one_line(std::string s);

}  // namespace skyrelay::gdal
