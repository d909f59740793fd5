#include "terrain/gdal_raii.h"

#include <cpl_error.h>

#include <cstdlib>
#include <system_error>

#include "core/error.h"
#include "terrain/gdal_env.h"

namespace skyrelay::gdal {
namespace fs = std::filesystem;

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

std::string last_error_line() {
  std::string msg = one_line(last_gdal_error());
  return msg.empty() ? std::string("unknown GDAL error") : msg;
}

namespace {

/// Collects the warnings and errors GDAL raises while a scope is active (thread-local
/// handler stack), so that open_raster() can tell a truncated file from a plain one.
/// Messages that only a failed read produces (libtiff's "IO error during reading of
/// <tag>", "Read error on strip", ...); benign open-time warnings never match.
bool reports_io_failure(const std::string& m) {
  for (const char* s : {"IO error", "I/O error", "Read error", "read error", "truncated", "Truncated", "short read"})
    if (m.find(s) != std::string::npos) return true;
  return false;
}

}  // namespace

ErrorCollector::ErrorCollector() { CPLPushErrorHandlerEx(&ErrorCollector::handle, this); }
ErrorCollector::~ErrorCollector() { CPLPopErrorHandler(); }

void CPL_STDCALL ErrorCollector::handle(CPLErr cls, CPLErrorNum num, const char* msg) {
  auto* self = static_cast<ErrorCollector*>(CPLGetErrorHandlerUserData());
  if (!self || !msg || cls == CE_None || cls == CE_Debug) return;
  const std::string m = one_line(msg);
  if (self->io_error_.empty() && (num == CPLE_FileIO || reports_io_failure(m))) self->io_error_ = m;
}

bool looks_like_short_read(const std::string& gdal_message) {
  if (reports_io_failure(gdal_message)) return true;
  for (const char* s : {"IReadBlock failed", "TIFFReadEncoded", "TIFFReadRaw", "Cannot read", "end of file"})
    if (gdal_message.find(s) != std::string::npos) return true;
  return false;
}

std::string truncated_block_extent(GDALDataset& ds, std::uintmax_t file_size) {
  constexpr long long kMaxBlocksChecked = 1'000'000;
  long long checked = 0;
  for (int b = 1; b <= ds.GetRasterCount(); ++b) {
    GDALRasterBand* band = ds.GetRasterBand(b);
    int bx = 0, by = 0;
    band->GetBlockSize(&bx, &by);
    if (bx <= 0 || by <= 0) return "";
    const int nx = (ds.GetRasterXSize() + bx - 1) / bx, ny = (ds.GetRasterYSize() + by - 1) / by;
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        if (++checked > kMaxBlocksChecked) return "";
        const std::string suffix = std::to_string(x) + "_" + std::to_string(y);
        const char* off = band->GetMetadataItem(("BLOCK_OFFSET_" + suffix).c_str(), "TIFF");
        const char* len = band->GetMetadataItem(("BLOCK_SIZE_" + suffix).c_str(), "TIFF");
        if (!off || !len) continue;  // sparse block (no data stored) or not a TIFF
        const unsigned long long end = std::strtoull(off, nullptr, 10) + std::strtoull(len, nullptr, 10);
        if (std::strtoull(off, nullptr, 10) > 0 && end > file_size)
          return "file is " + std::to_string(file_size) + " bytes, but block " + std::to_string(x) + "," +
                 std::to_string(y) + " of band " +
                 std::to_string(b) + " ends at byte " + std::to_string(end);
      }
  }
  return "";
}

DatasetPtr open_raster(const fs::path& path, bool require_georef) {
  ensure_gdal_ready();
  std::error_code ec;
  const bool vsi = path.string().rfind("/vsi", 0) == 0;
  if (!vsi && !fs::exists(path, ec)) throw InputError(path.string() + ": file not found");
  if (!vsi && fs::is_directory(path, ec))
    throw InputError(path.string() + ": is a directory, expected a raster file");
  CPLErrorReset();
  GDALDatasetH h = nullptr;
  std::string io_error;
  {
    ErrorCollector errors;
    h = GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr, nullptr);
    io_error = errors.io_error();
  }
  if (!h) {
    if (!io_error.empty()) throw InputError(path.string() + ": truncated or corrupt raster (" + io_error + ")");
    throw InputError(path.string() + ": not a readable raster (" + last_error_line() + ")");
  }
  DatasetPtr ds(GDALDataset::FromHandle(h));
  // A file cut short opens with its tags (geotransform, CRS, metadata) silently dropped:
  // report that, not the missing georeferencing it leads to.
  if (!io_error.empty()) throw InputError(path.string() + ": truncated or corrupt raster (" + io_error + ")");
  if (!vsi && ds->GetDriver() && std::string(ds->GetDriver()->GetDescription()) == "GTiff") {
    const std::uintmax_t size = fs::file_size(path, ec);
    if (!ec) {
      if (const std::string why = truncated_block_extent(*ds, size); !why.empty())
        throw InputError(path.string() + ": truncated or corrupt raster (" + why + ")");
    }
  }
  if (ds->GetRasterCount() < 1) throw InputError(path.string() + ": has no raster bands");
  if (require_georef) {
    double gt[6];
    const bool has_gt = ds->GetGeoTransform(gt) == CE_None &&
                        !(gt[0] == 0 && gt[1] == 1 && gt[2] == 0 && gt[3] == 0 && gt[4] == 0 && gt[5] == 1);
    if (!has_gt) throw InputError(path.string() + ": raster has no georeferencing (no geotransform)");
    if (ds->GetSpatialRef() == nullptr || ds->GetSpatialRef()->IsEmpty())
      throw InputError(path.string() + ": raster has no georeferencing (no coordinate reference system)");
  }
  return ds;
}

DatasetPtr create_mem(int cols, int rows, int bands, GDALDataType type) {
  ensure_gdal_ready();
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("MEM");
  if (!drv) throw RunError("GDAL MEM driver is not available");
  GDALDataset* ds = drv->Create("", cols, rows, bands, type, nullptr);
  if (!ds) throw RunError("cannot create an in-memory raster: " + last_error_line());
  return DatasetPtr(ds);
}

std::vector<float> read_band_f32(GDALDataset& ds, int band, const std::string& what) {
  const int cols = ds.GetRasterXSize(), rows = ds.GetRasterYSize();
  std::vector<float> v(static_cast<std::size_t>(cols) * rows);
  CPLErrorReset();
  const CPLErr err = ds.GetRasterBand(band)->RasterIO(GF_Read, 0, 0, cols, rows, v.data(), cols, rows,
                                                      GDT_Float32, 0, 0, nullptr);
  if (err != CE_None)
    throw InputError(what + ": cannot read pixels of band " + std::to_string(band) + " (truncated or corrupt?): " +
                     last_error_line());
  return v;
}

}  // namespace skyrelay::gdal
