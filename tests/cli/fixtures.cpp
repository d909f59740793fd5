#include "fixtures.h"

#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <algorithm>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "terrain/gdal_env.h"

namespace skyrelay::test {

void write_flat_stack(const std::filesystem::path& path, int cols, int rows, float height_m, float landclass,
                      int bands, int epsg) {
  ensure_gdal_ready();
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  GDALDataset* ds = drv->Create(path.c_str(), cols, rows, bands, GDT_Float32, nullptr);
  if (!ds) throw std::runtime_error("cannot create " + path.string());
  double gt[6] = {560000.0, 400.0, 0.0, 700000.0, 0.0, -400.0};
  if (epsg == 4326) {  // degrees: about the same place
    const double deg[6] = {-8.2, 0.004, 0.0, 53.0, 0.0, -0.004};
    std::copy(deg, deg + 6, gt);
  } else if (epsg == 3857) {  // Web Mercator metres: about the same place
    const double merc[6] = {-913000.0, 400.0, 0.0, 6980000.0, 0.0, -400.0};
    std::copy(merc, merc + 6, gt);
  }
  ds->SetGeoTransform(gt);
  OGRSpatialReference srs;
  srs.importFromEPSG(epsg);
  ds->SetSpatialRef(&srs);
  const float values[3] = {height_m, landclass, 0.0f};
  const char* names[3] = {"elevation_m", "landcover_class", "dem_source"};
  std::vector<float> buf(static_cast<std::size_t>(cols) * rows);
  for (int b = 0; b < bands; ++b) {
    std::fill(buf.begin(), buf.end(), values[b]);
    GDALRasterBand* band = ds->GetRasterBand(b + 1);
    band->SetDescription(names[b]);
    if (band->RasterIO(GF_Write, 0, 0, cols, rows, buf.data(), cols, rows, GDT_Float32, 0, 0) != CE_None)
      throw std::runtime_error("cannot write " + path.string());
  }
  ds->SetMetadataItem("SKYRELAY_SOURCES", "synthetic");
  GDALClose(ds);
}

void write_ungeoreferenced_tif(const std::filesystem::path& path) {
  ensure_gdal_ready();
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  GDALDataset* ds = drv->Create(path.c_str(), 8, 8, 1, GDT_Int16, nullptr);
  if (!ds) throw std::runtime_error("cannot create " + path.string());
  std::vector<short> buf(64, 100);
  if (ds->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, 8, 8, buf.data(), 8, 8, GDT_Int16, 0, 0) != CE_None)
    throw std::runtime_error("cannot write " + path.string());
  GDALClose(ds);
}

void write_corrupt_tif(const std::filesystem::path& path) {
  std::ofstream out(path, std::ios::binary);
  const char header[] = {'I', 'I', 42, 0, 8, 0, 0, 0};
  out.write(header, sizeof header);
  for (int i = 0; i < 500; ++i) out.put(static_cast<char>((i * 37) & 0xff));
}

void write_truncated_copy(const std::filesystem::path& src, const std::filesystem::path& dst,
                          std::size_t keep_bytes) {
  std::ifstream in(src, std::ios::binary);
  std::vector<char> buf(keep_bytes);
  in.read(buf.data(), static_cast<std::streamsize>(keep_bytes));
  std::ofstream out(dst, std::ios::binary);
  out.write(buf.data(), in.gcount());
}

}  // namespace skyrelay::test
