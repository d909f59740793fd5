#include "gdal_viewshed_peer.h"

#include <gdal.h>
#include <gdal_alg.h>
#include <ogr_srs_api.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "terrain/gdal_env.h"

namespace skyrelay::test {

double gdal_curvature_coeff(double k_factor, double earth_radius_m) {
  if (std::isinf(k_factor)) return 0.0;
  return kGrs80SemiMajor_m / (k_factor * earth_radius_m);
}

MemDem::MemDem(const TerrainStack& t) : t_(t) {
  ensure_gdal_ready();
  GDALDriverH mem = GDALGetDriverByName("MEM");
  if (!mem) throw std::runtime_error("GDAL MEM driver missing");
  GDALDatasetH ds = GDALCreate(mem, "", t.grid.cols, t.grid.rows, 1, GDT_Float32, nullptr);
  if (!ds) throw std::runtime_error("GDALCreate(MEM) failed");
  ds_ = ds;
  double gt[6];
  t.grid.geotransform(gt);
  GDALSetGeoTransform(ds, gt);
  OGRSpatialReferenceH srs = OSRNewSpatialReference(nullptr);
  if (OSRImportFromEPSG(srs, t.epsg > 0 ? t.epsg : 2157) != OGRERR_NONE)
    throw std::runtime_error("OSRImportFromEPSG failed");
  GDALSetSpatialRef(ds, srs);
  OSRDestroySpatialReference(srs);
  std::vector<float> z(t.elevation_m);
  if (GDALRasterIO(GDALGetRasterBand(ds, 1), GF_Write, 0, 0, t.grid.cols, t.grid.rows, z.data(),
                   t.grid.cols, t.grid.rows, GDT_Float32, 0, 0) != CE_None)
    throw std::runtime_error("GDALRasterIO write failed");
}

MemDem::~MemDem() {
  if (ds_) GDALClose(static_cast<GDALDatasetH>(ds_));
}

std::vector<std::uint8_t> MemDem::viewshed(int col, int row, double obs_agl_m, double tgt_agl_m,
                                           double radius_m, double curv_coeff, int gdal_mode) const {
  const Point2 o = t_.grid.itm_from_cell(col, row);
  GDALDatasetH out = GDALViewshedGenerate(
      GDALGetRasterBand(static_cast<GDALDatasetH>(ds_), 1), "MEM", "", nullptr, o.e_m, o.n_m,
      obs_agl_m, tgt_agl_m, /*visible*/ 1, /*invisible*/ 0, /*out of range*/ 255,
      /*nodata: none*/ -1, curv_coeff, static_cast<GDALViewshedMode>(gdal_mode), radius_m, nullptr, nullptr, GVOT_NORMAL, nullptr);
  if (!out) throw std::runtime_error(std::string("GDALViewshedGenerate failed: ") + last_gdal_error());
  double gt[6];
  GDALGetGeoTransform(out, gt);
  const int x0 = static_cast<int>(std::lround((gt[0] - t_.grid.west_m) / t_.grid.cell_m));
  const int y0 = static_cast<int>(std::lround((t_.grid.north_m - gt[3]) / t_.grid.cell_m));
  const int w = GDALGetRasterXSize(out), h = GDALGetRasterYSize(out);
  std::vector<std::uint8_t> win(static_cast<std::size_t>(w) * h);
  const CPLErr err = GDALRasterIO(GDALGetRasterBand(out, 1), GF_Read, 0, 0, w, h, win.data(), w, h,
                                  GDT_Byte, 0, 0);
  GDALClose(out);
  if (err != CE_None) throw std::runtime_error("reading the viewshed failed");
  std::vector<std::uint8_t> full(t_.grid.size(), 255);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c)
      if (t_.grid.contains(x0 + c, y0 + r)) full[t_.grid.index(x0 + c, y0 + r)] = win[static_cast<std::size_t>(r) * w + c];
  return full;
}

}  // namespace skyrelay::test
