#include "terrain/gdal_raii.h"

#include <cpl_error.h>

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

DatasetPtr open_raster(const fs::path& path, bool require_georef) {
  ensure_gdal_ready();
  std::error_code ec;
  const bool vsi = path.string().rfind("/vsi", 0) == 0;
  if (!vsi && !fs::exists(path, ec)) throw InputError(path.string() + ": file not found");
  if (!vsi && fs::is_directory(path, ec))
    throw InputError(path.string() + ": is a directory, expected a raster file");
  CPLErrorReset();
  GDALDatasetH h = GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr, nullptr);
  if (!h) throw InputError(path.string() + ": not a readable raster (" + last_error_line() + ")");
  DatasetPtr ds(GDALDataset::FromHandle(h));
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
    throw InputError(what + ": cannot read band " + std::to_string(band) + " (" + last_error_line() + ")");
  return v;
}

}  // namespace skyrelay::gdal
