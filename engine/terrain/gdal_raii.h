#pragma once
// Internal to the terrain module: RAII owners for GDAL handles and helpers that turn
// GDAL failures into one-line typed errors. Includes GDAL, so only terrain .cpp files
// include it.
#include <gdal.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <cstdint>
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

/// While it lives, takes the warnings and errors GDAL raises on this thread (a handler on
/// GDAL's thread-local stack, so they are not printed) and keeps the first that reports an
/// I/O failure: a short read, or a write that failed (a full disk's "File too large"),
/// which says more than the errors that follow it.
class ErrorCollector {
 public:
  ErrorCollector();
  ~ErrorCollector();
  ErrorCollector(const ErrorCollector&) = delete;
  ErrorCollector& operator=(const ErrorCollector&) = delete;
  /// The first message that reports an I/O failure, or "".
  [[nodiscard]] const std::string& io_error() const { return io_error_; }
  /// Why an operation failed: io_error(), else last_error_line().
  [[nodiscard]] std::string failure() const { return io_error_.empty() ? last_error_line() : io_error_; }

 private:
  static void CPL_STDCALL handle(CPLErr cls, CPLErrorNum num, const char* msg);
  std::string io_error_;
};

/// Opens a raster read-only. Throws InputError "<file>: <why>" if the file is missing,
/// not a readable raster, truncated or corrupt (GDAL hit a short read while opening it,
/// or a GeoTIFF block lies past the end of the file), or (when require_georef) lacks a
/// geotransform or CRS.
DatasetPtr open_raster(const std::filesystem::path& path, bool require_georef);

/// Creates an in-memory (MEM driver) dataset.
DatasetPtr create_mem(int cols, int rows, int bands, GDALDataType type);

/// For a GeoTIFF: "" if every stored block of every band lies inside a file of
/// `file_size` bytes, else a one-line account of the first block past its end.
std::string truncated_block_extent(GDALDataset& ds, std::uintmax_t file_size);

/// Whether a GDAL message reports a failed or short read (I/O error, TIFF read failure).
bool looks_like_short_read(const std::string& gdal_message);

/// Reads one whole band as float32; throws InputError "<what>: cannot read pixels of
/// band N (truncated or corrupt?): <GDAL message>" on failure (`what` names the file).
std::vector<float> read_band_f32(GDALDataset& ds, int band, const std::string& what);

/// One line of text: newlines and tabs become spaces.
std::string one_line(std::string s);

}  // namespace skyrelay::gdal
