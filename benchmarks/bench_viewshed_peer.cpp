// skyrelay's LOS raster against its speed peer gdal_viewshed (GDALViewshedGenerate),
// in one process, on the same DEM, observer and radius: medians of several repeats,
// cells/s, the ratio, and the share of cells where the two disagree.
// Usage: bench_viewshed_peer [repeats=9] [radius_m=60000] [observer_agl_m=50]
#include <gdal.h>
#include <gdal_alg.h>
#include <ogr_srs_api.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <vector>

#include "raycast/los_scene.h"
#include "terrain/gdal_env.h"
#include "terrain/prepare.h"
#include "terrain/synthetic.h"
#include "bench_terrain.h"

using namespace skyrelay;

namespace {

double median_ms(int repeats, const std::function<void()>& f) {
  std::vector<double> ms;
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  return ms[ms.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 9;
  const double radius_m = argc > 2 ? std::atof(argv[2]) : 60'000.0;
  const double obs_agl_m = argc > 3 ? std::atof(argv[3]) : 50.0;
  const double rx_agl_m = 1.5;
  const double k = kStandardK;
  const TerrainStack& t = bench::bench_terrain();
  const GridSpec& g = t.grid;
  const auto cell = g.cell_from_itm(583'200.0, 688'800.0).value_or(CellIndex{g.cols / 2, g.rows / 2});
  const Point2 o = g.itm_from_cell(cell.col, cell.row);
  const Point3 tx{o.e_m, o.n_m, t.elevation_at(cell.col, cell.row) + obs_agl_m};

  // GDAL: MEM copy of the elevation band with the grid's CRS (curvature needs it).
  ensure_gdal_ready();
  GDALDatasetH ds = GDALCreate(GDALGetDriverByName("MEM"), "", g.cols, g.rows, 1, GDT_Float32, nullptr);
  double gt[6];
  g.geotransform(gt);
  GDALSetGeoTransform(ds, gt);
  OGRSpatialReferenceH srs = OSRNewSpatialReference(nullptr);
  OSRImportFromEPSG(srs, t.epsg > 0 ? t.epsg : 2157);
  GDALSetSpatialRef(ds, srs);
  std::vector<float> z(t.elevation_m);
  if (GDALRasterIO(GDALGetRasterBand(ds, 1), GF_Write, 0, 0, g.cols, g.rows, z.data(), g.cols, g.rows,
                   GDT_Float32, 0, 0) != CE_None)
    return 3;
  // GDAL lowers cells by cc d^2/(2a), skyrelay by d^2/(2kR): cc = a/(kR).
  const double cc = OSRGetSemiMajor(srs, nullptr) / (k * kEarthRadius_m);
  OSRDestroySpatialReference(srs);
  std::vector<std::uint8_t> gdal_full(g.size(), 255);
  auto run_gdal = [&] {
    GDALDatasetH out = GDALViewshedGenerate(GDALGetRasterBand(ds, 1), "MEM", "", nullptr, o.e_m, o.n_m, obs_agl_m,
                                            rx_agl_m, 1, 0, 255, -1, cc, GVM_Edge, radius_m, nullptr, nullptr,
                                            GVOT_NORMAL, nullptr);
    double ogt[6];
    GDALGetGeoTransform(out, ogt);
    const int x0 = static_cast<int>(std::lround((ogt[0] - g.west_m) / g.cell_m));
    const int y0 = static_cast<int>(std::lround((g.north_m - ogt[3]) / g.cell_m));
    const int w = GDALGetRasterXSize(out), h = GDALGetRasterYSize(out);
    std::vector<std::uint8_t> win(static_cast<std::size_t>(w) * h);
    if (GDALRasterIO(GDALGetRasterBand(out, 1), GF_Read, 0, 0, w, h, win.data(), w, h, GDT_Byte, 0, 0) != CE_None)
      std::exit(3);
    GDALClose(out);
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c)
        if (g.contains(x0 + c, y0 + r)) gdal_full[g.index(x0 + c, y0 + r)] = win[static_cast<std::size_t>(r) * w + c];
  };

  LosOptions o1;
  o1.threads = 1;
  const LosScene s1(t, o1);
  LosOptions o2;
  o2.threads = 2;
  const LosScene s2(t, o2);
  std::vector<std::uint8_t> ours(g.size());

  const double gdal_ms = median_ms(repeats, run_gdal);
  const double sky1_ms = median_ms(repeats, [&] { s1.visible_raster(tx, rx_agl_m, radius_m, ours); });
  const double sky2_ms = median_ms(repeats, [&] { s2.visible_raster(tx, rx_agl_m, radius_m, ours); });

  long cells = 0, disagree = 0, range_differs = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    if ((ours[i] == 255) != (gdal_full[i] == 255)) { ++range_differs; continue; }
    if (ours[i] == 255) continue;
    ++cells;
    disagree += ours[i] != gdal_full[i];
  }
  std::printf("observer cell (%d,%d) %.0f m AGL, receivers %.1f m AGL, radius %.0f m, k = 4/3 (gdal cc = %.5f), "
              "%d repeats, %ld cells in range\n",
              cell.col, cell.row, obs_agl_m, rx_agl_m, radius_m, cc, repeats, cells);
  std::printf("gdal_viewshed (1 thread):     %8.3f ms  %7.1f M cells/s\n", gdal_ms, cells / gdal_ms / 1e3);
  std::printf("skyrelay LOS raster 1 thread: %8.3f ms  %7.1f M cells/s  (%.2fx gdal time)\n", sky1_ms,
              cells / sky1_ms / 1e3, sky1_ms / gdal_ms);
  std::printf("skyrelay LOS raster 2 threads:%8.3f ms  %7.1f M cells/s  (%.2fx gdal time)\n", sky2_ms,
              cells / sky2_ms / 1e3, sky2_ms / gdal_ms);
  std::printf("disagreement: %ld of %ld cells (%.3f %%); in range for one only: %ld\n", disagree, cells,
              100.0 * disagree / std::max(1L, cells), range_differs);
  GDALClose(ds);
  return 0;
}
