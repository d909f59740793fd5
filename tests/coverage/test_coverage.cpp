#include <gtest/gtest.h>

#include <gdal_priv.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "core/error.h"
#include "core/provenance.h"
#include "coverage/coverage.h"
#include "fixtures.h"
#include "propagation/free_space.h"
#include "support/test_support.h"
#include "terrain/gdal_env.h"

namespace skyrelay {
namespace {

using test::add_ridge;
using test::flat_stack;
using test::kInf;

// 8 x 8 flat cells at 50 m, one built-up cell; tx 120 m over the centre of cell (2, 2).
struct FlatCase {
  TerrainStack terrain = [] {
    TerrainStack t = flat_stack(8, 8, 50.0F);
    t.landcover[t.grid.index(5, 6)] = static_cast<std::uint8_t>(LandClass::kBuiltUp);
    return t;
  }();
  CoverageOptions options = [this] {
    CoverageOptions o;
    o.tx_itm = terrain.grid.itm_from_cell(2, 2);
    o.tx_agl_m = 120.0;
    o.radius_m = kInf;
    return o;
  }();
  double analytic_rssi_dbm(int c, int r) const {
    const Point2 p = terrain.grid.itm_from_cell(c, r);
    const Point3 tx{options.tx_itm.e_m, options.tx_itm.n_m, 50.0 + options.tx_agl_m};
    const Point3 rx{p.e_m, p.n_m, 50.0 + options.rx_agl_m};
    const double lc = terrain.landclass_at(c, r) == LandClass::kBuiltUp ? 10.0 : 0.0;
    return options.budget.tx_power_dbm - free_space_loss_db(distance_3d_m(tx, rx), options.budget.freq_ghz) - lc;
  }
};

TEST(Coverage, FlatGridEqualsAnalyticRssiEverywhere) {
  for (double k : {kInf, kStandardK}) {
    FlatCase fc;
    LosScene scene(fc.terrain, LosOptions{.k_factor = k});
    LinkEvaluator links(scene, LinkModel{});
    const CoverageRaster cov = compute_coverage(links, fc.options);
    ASSERT_EQ(cov.grid, fc.terrain.grid);
    EXPECT_EQ(cov.k_factor, k);
    EXPECT_DOUBLE_EQ(cov.tx.z_m, 170.0);
    for (int r = 0; r < 8; ++r)
      for (int c = 0; c < 8; ++c) {
        const std::size_t i = fc.terrain.grid.index(c, r);
        EXPECT_EQ(cov.los[i], 1) << c << "," << r;
        EXPECT_NEAR(cov.rssi_dbm[i], fc.analytic_rssi_dbm(c, r), 1e-4) << c << "," << r << " k=" << k;
      }
    // The built-up cell is exactly 10 dB below its open neighbour at the same distance
    // from the transmitter... (5, 6) and (6, 5) are symmetric about the tx diagonal.
    EXPECT_NEAR(cov.rssi_dbm[fc.terrain.grid.index(6, 5)] - cov.rssi_dbm[fc.terrain.grid.index(5, 6)], 10.0, 1e-4);
  }
}

TEST(Coverage, NanOutsideRadius) {
  FlatCase fc;
  fc.options.radius_m = 1000.0;  // 2.5 cells
  LosScene scene(fc.terrain, LosOptions{.k_factor = kInf});
  const CoverageRaster cov = compute_coverage(LinkEvaluator(scene, {}), fc.options);
  int inside = 0;
  for (int r = 0; r < 8; ++r)
    for (int c = 0; c < 8; ++c) {
      const std::size_t i = fc.terrain.grid.index(c, r);
      const double d = std::hypot(c - 2.0, r - 2.0) * 400.0;
      if (d <= 1000.0) {
        ++inside;
        EXPECT_EQ(cov.los[i], 1);
        EXPECT_NEAR(cov.rssi_dbm[i], fc.analytic_rssi_dbm(c, r), 1e-4);
      } else {
        EXPECT_EQ(cov.los[i], 255) << c << "," << r;
        EXPECT_TRUE(std::isnan(cov.rssi_dbm[i])) << c << "," << r;
      }
    }
  EXPECT_EQ(inside, 21);  // cells within 2.5 cells of a centre: 1 + 4 + 4 + 4 + 8
}

TEST(Coverage, ShadowedCellsMatchSingleLinkEvaluation) {
  TerrainStack t = flat_stack(24, 5, 0.0F);
  add_ridge(t, 8, 120.0F);
  LosScene scene(t, LosOptions{.k_factor = kStandardK});
  for (auto model : {ObstructionModel::kKnifeEdge, ObstructionModel::kDeygout, ObstructionModel::kConstant}) {
    const LinkEvaluator links(scene, LinkModel{.model = model});
    CoverageOptions o;
    o.tx_itm = t.grid.itm_from_cell(3, 2);
    o.tx_agl_m = 60.0;
    o.radius_m = kInf;
    const CoverageRaster cov = compute_coverage(links, o);
    int blocked = 0;
    for (int r = 0; r < t.grid.rows; ++r)
      for (int c = 0; c < t.grid.cols; ++c) {
        const std::size_t i = t.grid.index(c, r);
        const Point2 p = t.grid.itm_from_cell(c, r);
        const LinkResult one = links.evaluate(cov.tx, {p.e_m, p.n_m, t.elevation_at(c, r) + o.rx_agl_m}, o.budget);
        EXPECT_EQ(cov.los[i], one.los ? 1 : 0) << c << "," << r;
        EXPECT_NEAR(cov.rssi_dbm[i], one.rssi_dbm, 1e-4) << c << "," << r;
        blocked += cov.los[i] == 0;
        if (c > 10 && model == ObstructionModel::kConstant) {
          EXPECT_EQ(one.obstruction_db, 20.0);
        }
      }
    EXPECT_GT(blocked, 40);
  }
}

TEST(Coverage, RejectsBadInput) {
  FlatCase fc;
  LosScene scene(fc.terrain, LosOptions{.k_factor = kInf});
  const LinkEvaluator links(scene, {});
  auto bad = [&](auto mutate) {
    CoverageOptions o = fc.options;
    mutate(o);
    EXPECT_THROW((void)compute_coverage(links, o), InputError);
  };
  bad([&](CoverageOptions& o) { o.tx_itm.e_m = fc.terrain.grid.east_m() + 1.0; });  // outside
  bad([&](CoverageOptions& o) { o.tx_itm.n_m = fc.terrain.grid.north_m + 0.5; });
  bad([](CoverageOptions& o) { o.tx_itm.e_m = std::nan(""); });
  bad([](CoverageOptions& o) { o.tx_agl_m = -0.5; });                                   // in the ground
  bad([](CoverageOptions& o) { o.tx_agl_m = std::nan(""); });
  bad([](CoverageOptions& o) { o.rx_agl_m = -1.0; });
  bad([](CoverageOptions& o) { o.radius_m = -5.0; });
  bad([](CoverageOptions& o) { o.radius_m = std::nan(""); });
  bad([](CoverageOptions& o) { o.budget.freq_ghz = 0.0; });
  bad([](CoverageOptions& o) { o.budget.tx_power_dbm = std::nan(""); });
  bad([](CoverageOptions& o) { o.budget.tx_power_dbm = 1e39; });  // finite, but every RSSI would be +inf
  bad([](CoverageOptions& o) { o.budget.tx_gain_dbi = 1e39; });
  bad([](CoverageOptions& o) { o.budget.rx_gain_dbi = -1e39; });
  bad([](CoverageOptions& o) { o.tx_agl_m = 1e12; });
  bad([](CoverageOptions& o) { o.tx_agl_m = o.rx_agl_m; });  // tx coincides with its own cell's receiver
  CoverageOptions zero = fc.options;
  zero.radius_m = 0.0;  // only the tx cell's centre (the tx stands on it)
  const CoverageRaster cov = compute_coverage(links, zero);
  EXPECT_EQ(cov.los[fc.terrain.grid.index(2, 2)], 1);
  EXPECT_EQ(cov.los[fc.terrain.grid.index(3, 2)], 255);
}

// ---- outputs --------------------------------------------------------------------------

struct GdalCloser {
  void operator()(GDALDataset* d) const { GDALClose(GDALDataset::ToHandle(d)); }
};

TEST(CoverageGeoTiff, RoundTripsBandsAndMetadata) {
  FlatCase fc;
  fc.options.radius_m = 1500.0;
  fc.terrain.crs_wkt = "";  // the writer must cope without a CRS
  LosScene scene(fc.terrain, LosOptions{.k_factor = kStandardK});
  const CoverageRaster cov = compute_coverage(LinkEvaluator(scene, {}), fc.options);
  test::TempDir dir;
  const auto path = dir / "cov.tif";
  write_coverage_geotiff(cov, fc.terrain, path);
  EXPECT_EQ(test::list_dir(dir.path()), std::vector<std::string>{"cov.tif"});

  ensure_gdal_ready();
  std::unique_ptr<GDALDataset, GdalCloser> ds(GDALDataset::Open(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
  ASSERT_TRUE(ds);
  EXPECT_STREQ(ds->GetDriver()->GetDescription(), "GTiff");
  ASSERT_EQ(ds->GetRasterCount(), 2);
  EXPECT_EQ(ds->GetRasterXSize(), 8);
  double gt[6];
  ds->GetGeoTransform(gt);
  EXPECT_DOUBLE_EQ(gt[0], fc.terrain.grid.west_m);
  EXPECT_DOUBLE_EQ(gt[5], -400.0);
  std::vector<float> rssi(64), los(64);
  ASSERT_EQ(ds->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, 8, 8, rssi.data(), 8, 8, GDT_Float32, 0, 0), CE_None);
  ASSERT_EQ(ds->GetRasterBand(2)->RasterIO(GF_Read, 0, 0, 8, 8, los.data(), 8, 8, GDT_Float32, 0, 0), CE_None);
  for (std::size_t i = 0; i < 64; ++i) {
    if (cov.los[i] == 255) {  // outside the radius: nodata in both bands
      EXPECT_TRUE(std::isnan(los[i])) << i;
    } else {
      EXPECT_EQ(los[i], static_cast<float>(cov.los[i]));
    }
    if (std::isnan(cov.rssi_dbm[i])) {
      EXPECT_TRUE(std::isnan(rssi[i]));
    } else {
      EXPECT_EQ(rssi[i], cov.rssi_dbm[i]);
    }
  }
  EXPECT_EQ(ds->GetRasterBand(1)->GetRasterDataType(), GDT_Float32);
  EXPECT_EQ(ds->GetRasterBand(2)->GetRasterDataType(), GDT_Float32);
  int has = 0;
  EXPECT_TRUE(std::isnan(ds->GetRasterBand(1)->GetNoDataValue(&has)));
  EXPECT_TRUE(has);
  EXPECT_TRUE(std::isnan(ds->GetRasterBand(2)->GetNoDataValue(&has)));  // one nodata tag per GeoTIFF
  // GDAL's statistics of the LOS band skip the cells outside the radius: its mean is the
  // share of visible cells among those inside.
  double lo = 0, hi = 0, mean = 0, sd = 0;
  ASSERT_EQ(ds->GetRasterBand(2)->ComputeStatistics(FALSE, &lo, &hi, &mean, &sd, nullptr, nullptr), CE_None);
  const auto inside = std::count_if(cov.los.begin(), cov.los.end(), [](std::uint8_t v) { return v != 255; });
  const auto seen = std::count(cov.los.begin(), cov.los.end(), std::uint8_t{1});
  ASSERT_LT(inside, 64);
  EXPECT_LE(hi, 1.0);
  EXPECT_DOUBLE_EQ(mean, static_cast<double>(seen) / static_cast<double>(inside));
  const auto back = read_coverage_geotiff(path, fc.terrain.grid, "product");
  ASSERT_TRUE(back);
  for (std::size_t i = 0; i < 64; ++i) EXPECT_EQ(back->los[i], static_cast<float>(cov.los[i])) << i;
  EXPECT_EQ(std::string(ds->GetMetadataItem("los_values")).substr(0, 11), "1 visible, ");
  EXPECT_STREQ(ds->GetRasterBand(1)->GetDescription(), "rssi_dbm");
  EXPECT_STREQ(ds->GetRasterBand(1)->GetUnitType(), "dBm");
  EXPECT_NE(std::string(ds->GetRasterBand(2)->GetDescription()).find("los"), std::string::npos);
  EXPECT_STREQ(ds->GetMetadataItem("COMPRESSION", "IMAGE_STRUCTURE"), "DEFLATE");
  int bx = 0, by = 0;
  ds->GetRasterBand(1)->GetBlockSize(&bx, &by);
  EXPECT_EQ(bx, 256);
  EXPECT_EQ(by, 256);
  auto meta = [&](const char* k) { const char* v = ds->GetMetadataItem(k); return std::string(v ? v : "<missing>"); };
  EXPECT_EQ(meta("model"), "knife-edge");
  EXPECT_EQ(meta("tx_agl_m"), "120");
  EXPECT_EQ(meta("rx_agl_m"), "1.5");
  EXPECT_EQ(meta("freq_ghz"), "2");
  EXPECT_EQ(meta("tx_power_dbm"), "23");
  EXPECT_NEAR(std::stod(meta("k_factor")), kStandardK, 1e-9);
  EXPECT_EQ(meta("software"), software_id());
  EXPECT_EQ(meta("terrain_source"), "hand-built test stack");
  EXPECT_EQ(meta("terrain_hash"), fc.terrain.content_hash());
  EXPECT_NE(meta("landcover_loss_db").find("built_up=10"), std::string::npos);
}

TEST(CoverageGeoTiff, BadOutputDirectoryLeavesNothing) {
  FlatCase fc;
  LosScene scene(fc.terrain, LosOptions{.k_factor = kInf});
  const CoverageRaster cov = compute_coverage(LinkEvaluator(scene, {}), fc.options);
  test::TempDir dir;
  EXPECT_THROW(write_coverage_geotiff(cov, fc.terrain, dir / "missing" / "cov.tif"), InputError);
  EXPECT_THROW(write_coverage_png(cov, fc.terrain, -90.0, dir / "missing" / "cov.png"), InputError);
  EXPECT_TRUE(test::list_dir(dir.path()).empty());
}

TEST(CoveragePng, WritesADecodablePicture) {
  TerrainStack t = flat_stack(40, 30, 20.0F);
  add_ridge(t, 20, 200.0F);
  for (int r = 0; r < 30; ++r) t.landcover[t.grid.index(0, r)] = static_cast<std::uint8_t>(LandClass::kWater);
  LosScene scene(t, LosOptions{.k_factor = kStandardK});
  CoverageOptions o;
  o.tx_itm = t.grid.itm_from_cell(10, 15);
  o.tx_agl_m = 80.0;
  o.radius_m = 6000.0;
  const CoverageRaster cov = compute_coverage(LinkEvaluator(scene, {}), o);
  test::TempDir dir;
  const auto path = dir / "cov.png";
  write_coverage_png(cov, t, CoverageFigureOptions{}, path);
  EXPECT_EQ(test::list_dir(dir.path()), std::vector<std::string>{"cov.png"});
  ensure_gdal_ready();
  std::unique_ptr<GDALDataset, GdalCloser> ds(GDALDataset::Open(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
  ASSERT_TRUE(ds);
  EXPECT_STREQ(ds->GetDriver()->GetDescription(), "PNG");
  EXPECT_EQ(ds->GetRasterCount(), 3);
  // 31 x 31 covered cells (+8 % margin) upscaled by an integer factor to about 900 px.
  EXPECT_GE(ds->GetRasterXSize(), 800);
  EXPECT_LE(ds->GetRasterXSize(), 1300);
  // The colour bar gets a cap on each side where the raster goes beyond the scale.
  const auto lo = std::min_element(cov.rssi_dbm.begin(), cov.rssi_dbm.end(), [](float a, float b) {
    return (std::isfinite(a) ? a : 1e30F) < (std::isfinite(b) ? b : 1e30F);
  });
  CoverageFigureOptions inside;
  inside.rssi_min_dbm = *lo - 1.0;
  inside.rssi_max_dbm = *lo + 200.0;
  EXPECT_FALSE(colour_scale_clipping(cov, inside).below);
  EXPECT_FALSE(colour_scale_clipping(cov, inside).above);
  CoverageFigureOptions narrow;
  narrow.rssi_min_dbm = *lo + 1.0;
  narrow.rssi_max_dbm = *lo + 2.0;
  EXPECT_TRUE(colour_scale_clipping(cov, narrow).below);
  EXPECT_TRUE(colour_scale_clipping(cov, narrow).above);
  write_coverage_png(cov, t, narrow, dir / "narrow.png");
  EXPECT_TRUE(std::filesystem::exists(dir / "narrow.png"));
  // A long, thin raster: the page grows to hold the colour bar (120 px and more) beside
  // its short map.
  {
    TerrainStack thin = flat_stack(200, 10, 20.0F);
    LosScene thin_scene(thin, LosOptions{.k_factor = kStandardK});
    CoverageOptions to;
    to.tx_itm = thin.grid.itm_from_cell(100, 5);
    to.radius_m = 50'000.0;
    const CoverageRaster thin_cov = compute_coverage(LinkEvaluator(thin_scene, {}), to);
    write_coverage_png(thin_cov, thin, narrow, dir / "thin.png");
    std::unique_ptr<GDALDataset, GdalCloser> td(
        GDALDataset::Open((dir / "thin.png").c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
    ASSERT_TRUE(td);
    EXPECT_LT(td->GetRasterXSize() / 200 * 10, 120);  // the map alone is shorter than the bar
    EXPECT_GE(td->GetRasterYSize(), 74 + 24 + 14 + 120 + 14 + 34);
  }
  CoverageFigureOptions bad;
  bad.rssi_min_dbm = -40.0;
  bad.rssi_max_dbm = -120.0;
  EXPECT_THROW(write_coverage_png(cov, t, bad, dir / "bad.png"), InputError);
}

}  // namespace
}  // namespace skyrelay
