#pragma once
// Tiny rasters for the terrain tests: built in GDAL's MEM driver, saved as GeoTIFF so
// that prepare_terrain() reads them like any user file.
#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "support/test_support.h"
#include "terrain/gdal_env.h"
#include "terrain/prepare.h"

namespace skyrelay::test {

struct RasterSpec {
  int epsg = 2157;  ///< 0: no CRS
  double west = 600000, north = 700000, cell = 100;
  int cols = 16, rows = 16;
  GDALDataType type = GDT_Float32;
  std::optional<double> nodata;
  bool georef = true;
  int bands = 1;
};

/// Writes a small text file.
inline void write_file_text(const std::filesystem::path& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write " + path.string());
  std::fwrite(text.data(), 1, text.size(), f);
  std::fclose(f);
}

/// Writes a raster whose pixel (c, r) holds value(c, r) (all bands alike).
inline void write_raster(const std::filesystem::path& path, const RasterSpec& s,
                         const std::function<double(int, int)>& value) {
  ensure_gdal_ready();
  GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
  GDALDataset* ds = mem->Create("", s.cols, s.rows, s.bands, s.type, nullptr);
  if (s.georef) {
    double gt[6] = {s.west, s.cell, 0, s.north, 0, -s.cell};
    ds->SetGeoTransform(gt);
    if (s.epsg > 0) {
      OGRSpatialReference srs;
      srs.importFromEPSG(s.epsg);
      ds->SetSpatialRef(&srs);
    }
  }
  std::vector<double> v(static_cast<std::size_t>(s.cols) * s.rows);
  for (int r = 0; r < s.rows; ++r)
    for (int c = 0; c < s.cols; ++c) v[static_cast<std::size_t>(r) * s.cols + c] = value(c, r);
  for (int b = 1; b <= s.bands; ++b) {
    if (s.nodata) ds->GetRasterBand(b)->SetNoDataValue(*s.nodata);
    if (ds->GetRasterBand(b)->RasterIO(GF_Write, 0, 0, s.cols, s.rows, v.data(), s.cols, s.rows, GDT_Float64, 0, 0,
                                       nullptr) != CE_None)
      throw std::runtime_error("MEM write failed");
  }
  GDALDriver* gtiff = GetGDALDriverManager()->GetDriverByName("GTiff");
  GDALDataset* out = gtiff->CreateCopy(path.c_str(), ds, FALSE, nullptr, nullptr, nullptr);
  if (!out) throw std::runtime_error("GTiff CreateCopy failed: " + path.string());
  GDALClose(out);
  GDALClose(ds);
}

/// A 1600 m x 1600 m world at E 600000-601600, N 698400-700000 (4 x 4 cells at 400 m):
/// land mask all land and land cover all pastures (231) unless a test overrides them.
struct TinyWorld {
  TempDir dir;
  PrepareOptions options;

  TinyWorld() {
    options.res_m = 400;
    options.west_m = 600000;
    options.south_m = 698400;
    options.east_m = 601600;
    options.north_m = 700000;
    options.class_table = source_dir() / "assets" / "clc_to_class.csv";
    set_landmask([](int, int) { return 1.0; });
    set_landcover([](int, int) { return 231.0; });
  }
  /// Land mask at 100 m (16 x 16 pixels), Byte.
  void set_landmask(const std::function<double(int, int)>& v) {
    RasterSpec s;
    s.type = GDT_Byte;
    write_raster(dir / "mask.tif", s, v);
    options.landmask = dir / "mask.tif";
  }
  /// Land cover at 100 m (16 x 16 pixels), UInt16, nodata 0.
  void set_landcover(const std::function<double(int, int)>& v, const std::string& name = "lc.tif") {
    RasterSpec s;
    s.type = GDT_UInt16;
    s.nodata = 0;
    write_raster(dir / name, s, v);
    options.landcover = dir / name;
  }
  /// Adds a DEM raster.
  std::filesystem::path add_dem(const std::string& name, const RasterSpec& s, const std::function<double(int, int)>& v) {
    write_raster(dir / name, s, v);
    options.dems.push_back(dir / name);
    return dir / name;
  }
};

}  // namespace skyrelay::test
