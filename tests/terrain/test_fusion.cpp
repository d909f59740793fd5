// Exact small cases of the terrain fusion on hand-built rasters: resampling rules,
// priority, ocean clamping, class mapping, nodata, extents at and beyond the data edge.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "core/error.h"
#include "core/hash.h"
#include "raster_fixtures.h"
#include "terrain/crs.h"
#include "terrain/prepare.h"

namespace skyrelay {
namespace {
using test::RasterSpec;
using test::TinyWorld;

/// Keys' cubic convolution kernel with a = -0.5 (the kernel of GDAL's "cubic").
double keys(double s) {
  s = std::abs(s);
  if (s <= 1) return 1.5 * s * s * s - 2.5 * s * s + 1;
  if (s < 2) return -0.5 * s * s * s + 2.5 * s * s - 4 * s + 2;
  return 0;
}

double value_1(int c, int r) { return c * c + 10.0 * r + (c * r) % 7; }

TEST(TerrainFusion, FinerDemIsAveragedOverEachCell) {
  TinyWorld w;
  w.add_dem("fine.tif", RasterSpec{}, value_1);  // 100 m cells, 16 x 16
  const TerrainStack s = prepare_terrain(w.options);
  ASSERT_EQ(s.grid.cols, 4);
  ASSERT_EQ(s.grid.rows, 4);
  EXPECT_EQ(s.metadata.at("SKYRELAY_DEM_0_RESAMPLING"), "average");
  for (int br = 0; br < 4; ++br)
    for (int bc = 0; bc < 4; ++bc) {
      double sum = 0;
      for (int r = 4 * br; r < 4 * br + 4; ++r)
        for (int c = 4 * bc; c < 4 * bc + 4; ++c) sum += value_1(c, r);
      EXPECT_NEAR(s.elevation_at(bc, br), sum / 16, 1e-4) << bc << "," << br;
      EXPECT_EQ(s.source[s.grid.index(bc, br)], 0);
    }
}

TEST(TerrainFusion, CoarserDemIsCubicInterpolated) {
  // 800 m source cells, 400 m target: Keys' cubic reproduces a quadratic exactly
  // wherever its 4 x 4 support lies inside the source.
  TinyWorld w;
  w.options.east_m = 606400;
  w.options.south_m = 693600;
  RasterSpec coarse;
  coarse.cell = 800;
  coarse.cols = coarse.rows = 8;
  w.add_dem("coarse.tif", coarse, [](int c, int r) { return (c + 0.5) * (c + 0.5) + 2 * (r + 0.5) * (r + 0.5); });
  const TerrainStack s = prepare_terrain(w.options);
  ASSERT_EQ(s.grid.cols, 16);
  EXPECT_EQ(s.metadata.at("SKYRELAY_DEM_0_RESAMPLING"), "cubic");
  for (int tr = 3; tr <= 12; ++tr)
    for (int tc = 3; tc <= 12; ++tc) {
      const double x = (tc + 0.5) / 2, y = (tr + 0.5) / 2;  // in source pixels
      EXPECT_NEAR(s.elevation_at(tc, tr), x * x + 2 * y * y, 2e-3) << tc << "," << tr;
    }
}

TEST(TerrainFusion, CubicKernelMatchesKeysWeightsOnASpike) {
  TinyWorld w;
  w.options.east_m = 606400;
  w.options.south_m = 693600;
  RasterSpec coarse;
  coarse.cell = 800;
  coarse.cols = coarse.rows = 8;
  w.add_dem("spike.tif", coarse, [](int c, int r) { return c == 3 && r == 4 ? 100.0 : 0.0; });
  w.options.floor_land_at_sea_level = false;  // keep the kernel's negative lobes
  const TerrainStack s = prepare_terrain(w.options);
  for (int tr = 3; tr <= 12; ++tr)
    for (int tc = 3; tc <= 12; ++tc) {
      const double dx = (tc + 0.5) / 2 - 3.5, dy = (tr + 0.5) / 2 - 4.5;
      EXPECT_NEAR(s.elevation_at(tc, tr), 100 * keys(dx) * keys(dy), 1e-3) << tc << "," << tr;
    }
}

RasterSpec coarse_cover() {  // 800 m cells covering the tiny world with 2 pixels to spare
  RasterSpec c;
  c.west = 598400;
  c.north = 701600;
  c.cell = 800;
  c.cols = c.rows = 8;
  return c;
}

TEST(TerrainFusion, FinestNativeCellWinsWhereValidWhateverTheOrder) {
  TinyWorld w;
  w.add_dem("coarse.tif", coarse_cover(), [](int, int) { return 10.0; });
  RasterSpec fine;
  fine.nodata = -9999;
  w.add_dem("fine.tif", fine, [](int c, int) { return c < 8 ? 50.0 + c : -9999.0; });
  const TerrainStack s = prepare_terrain(w.options);
  ASSERT_EQ(s.source_names.size(), 2u);
  EXPECT_EQ(s.source_names[0], "fine.tif");
  EXPECT_EQ(s.source_names[1], "coarse.tif");
  for (int r = 0; r < 4; ++r) {
    EXPECT_NEAR(s.elevation_at(0, r), 51.5, 1e-4);
    EXPECT_NEAR(s.elevation_at(1, r), 55.5, 1e-4);
    EXPECT_NEAR(s.elevation_at(2, r), 10.0, 1e-4);
    EXPECT_NEAR(s.elevation_at(3, r), 10.0, 1e-4);
    EXPECT_EQ(s.source[s.grid.index(1, r)], 0);
    EXPECT_EQ(s.source[s.grid.index(2, r)], 1);
  }
}

TEST(TerrainFusion, AverageSkipsNodataAndAnEmptyCellFallsToTheNextDem) {
  TinyWorld w;
  w.add_dem("coarse.tif", coarse_cover(), [](int, int) { return 7.0; });
  RasterSpec fine;
  fine.nodata = -9999;
  const auto v = [](int c, int r) { return (c >= 12 && r >= 12) || (c + r) % 5 == 0 ? -9999.0 : value_1(c, r); };
  w.add_dem("fine.tif", fine, v);
  const TerrainStack s = prepare_terrain(w.options);
  for (int br = 0; br < 4; ++br)
    for (int bc = 0; bc < 4; ++bc) {
      if (bc == 3 && br == 3) {
        EXPECT_NEAR(s.elevation_at(bc, br), 7.0, 1e-4);
        EXPECT_EQ(s.source[s.grid.index(bc, br)], 1);
        continue;
      }
      double sum = 0;
      int n = 0;
      for (int r = 4 * br; r < 4 * br + 4; ++r)
        for (int c = 4 * bc; c < 4 * bc + 4; ++c)
          if (v(c, r) != -9999.0) sum += v(c, r), ++n;
      EXPECT_NEAR(s.elevation_at(bc, br), sum / n, 1e-4) << bc << "," << br;
      EXPECT_EQ(s.source[s.grid.index(bc, br)], 0);
    }
}

TEST(TerrainFusion, NanPixelsOfAnUntaggedDemAreNodata) {
  // A float DEM with NaN holes and no nodata tag: each 400 m cell is the mean of its
  // finite pixels (GDAL's average took the NaN in, and the cell became a void).
  TinyWorld w;
  const auto v = [](int c, int r) { return (c + 2 * r) % 7 == 0 ? std::nan("") : value_1(c, r); };
  w.add_dem("fine.tif", RasterSpec{}, v);
  const TerrainStack s = prepare_terrain(w.options);
  for (int br = 0; br < 4; ++br)
    for (int bc = 0; bc < 4; ++bc) {
      double sum = 0;
      int n = 0;
      for (int r = 4 * br; r < 4 * br + 4; ++r)
        for (int c = 4 * bc; c < 4 * bc + 4; ++c)
          if (!std::isnan(v(c, r))) sum += v(c, r), ++n;
      ASSERT_GT(n, 0);
      EXPECT_NEAR(s.elevation_at(bc, br), sum / n, 1e-4) << bc << "," << br;
    }
}

TEST(TerrainFusion, OceanIsClampedToZeroAndBecomesWater) {
  TinyWorld w;
  w.set_landmask([](int c, int) { return c < 8 ? 0.0 : 1.0; });
  w.add_dem("dem.tif", RasterSpec{}, [](int, int r) { return r < 8 ? -20.0 : 5.0; });
  const TerrainStack s = prepare_terrain(w.options);
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 2; ++c) {
      EXPECT_EQ(s.elevation_at(c, r), 0.0f);
      EXPECT_EQ(s.landclass_at(c, r), LandClass::kWater);
    }
    for (int c = 2; c < 4; ++c) {
      EXPECT_EQ(s.elevation_at(c, r), r < 2 ? 0.0f : 5.0f) << "land below 0 m is raised to 0 m";
      EXPECT_EQ(s.landclass_at(c, r), LandClass::kOpen);
    }
  }
  w.options.floor_land_at_sea_level = false;
  const TerrainStack k = prepare_terrain(w.options);
  EXPECT_EQ(k.elevation_at(2, 0), -20.0f);
  EXPECT_EQ(k.elevation_at(0, 0), 0.0f);
}

TEST(TerrainFusion, LandCoverTakesTheModalCodeMappedByTheTable) {
  TinyWorld w;
  const int codes[2][4] = {{111, 312, 412, 231}, {512, 0, 231, -1}};
  w.set_landcover([&](int c, int r) {
    const int bc = c / 4, br = r / 4;
    if (br >= 2) return 231.0;
    const int code = codes[br][bc];
    if (code == -1) return (c % 4 == 0) ? 231.0 : 312.0;  // 12 of 16 pixels are 312
    return static_cast<double>(code);
  });
  w.set_landmask([](int c, int r) { return c / 4 == 2 && r / 4 == 1 ? 2.0 : 1.0; });
  w.add_dem("dem.tif", RasterSpec{}, [](int, int) { return 30.0; });
  const TerrainStack s = prepare_terrain(w.options);
  const LandClass want[2][4] = {
      {LandClass::kBuiltUp, LandClass::kDenseVegetation, LandClass::kSparseVegetation, LandClass::kOpen},
      {LandClass::kWater, LandClass::kWater, LandClass::kWater, LandClass::kDenseVegetation}};
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 4; ++c) EXPECT_EQ(s.landclass_at(c, r), want[r][c]) << c << "," << r;
  for (int c = 0; c < 4; ++c) EXPECT_EQ(s.landclass_at(c, 3), LandClass::kOpen);
  EXPECT_EQ(s.elevation_at(1, 1), 30.0f) << "land-cover nodata does not touch the height";
}

TEST(TerrainFusion, UnknownLandCoverCodeIsABadInputNamingCodeAndFile) {
  TinyWorld w;
  w.set_landcover([](int c, int) { return c < 4 ? 777.0 : 231.0; }, "odd_codes.tif");
  w.add_dem("dem.tif", RasterSpec{}, [](int, int) { return 30.0; });
  try {
    (void)prepare_terrain(w.options);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("777"), std::string::npos) << m;
    EXPECT_NE(m.find("odd_codes.tif"), std::string::npos) << m;
    EXPECT_NE(m.find("clc_to_class.csv"), std::string::npos) << m;
  }
}

TEST(TerrainFusion, LandMaskOrLandCoverThatCannotBeRightIsABadInput) {
  auto message = [](TinyWorld& w) {
    w.add_dem("dem.tif", RasterSpec{}, [](int, int) { return 30.0; });
    try {
      (void)prepare_terrain(w.options);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  {  // a land mask value other than 0, 1, 2
    TinyWorld w;
    w.set_landmask([](int c, int) { return c < 8 ? 7.0 : 1.0; });
    const std::string m = message(w);
    EXPECT_NE(m.find("mask.tif: 8 cells hold a value other than 0 (ocean), 1 (land) or 2 (inland water), the first at E "),
              std::string::npos) << m;
  }
  {  // a land mask with no value anywhere on the extent (all nodata, or its data elsewhere):
     // it used to make every cell land, the sea too
    TinyWorld w;
    RasterSpec spec;
    spec.type = GDT_Byte;
    spec.nodata = 255;
    write_raster(w.dir / "void_mask.tif", spec, [](int, int) { return 255.0; });
    w.options.landmask = w.dir / "void_mask.tif";
    const std::string m = message(w);
    EXPECT_NE(m.find("void_mask.tif: no land-mask value on any of the extent's "), std::string::npos) << m;
    EXPECT_NE(m.find("cells (its data lie outside the extent, or are all nodata); every cell would count as land"),
              std::string::npos) << m;
  }
  {  // land cover with no value on the extent's land (all nodata, or its data elsewhere)
    TinyWorld w;
    w.set_landcover([](int, int) { return 0.0; }, "empty_lc.tif");
    const std::string m = message(w);
    EXPECT_NE(m.find("empty_lc.tif: no land-cover value on any of the extent's 16 land cells"), std::string::npos) << m;
  }
  {  // a few land cells without cover are classed as water, as on a coastline
    TinyWorld w;
    w.set_landcover([](int c, int r) { return c < 4 && r < 4 ? 0.0 : 231.0; });
    EXPECT_EQ(message(w), "accepted");
  }
}

TEST(TerrainFusion, ExtentCrossingTheDataEdgeFillsUncoveredOceanWithZero) {
  TinyWorld w;
  RasterSpec half;
  half.cols = 8;  // covers target columns 0 and 1 only
  w.add_dem("west.tif", half, value_1);
  w.set_landmask([](int c, int) { return c < 8 ? 1.0 : 0.0; });  // the sea beyond the DEM's edge
  const TerrainStack s = prepare_terrain(w.options);
  for (int r = 0; r < 4; ++r) {
    EXPECT_EQ(s.source[s.grid.index(1, r)], 0);
    EXPECT_EQ(s.source[s.grid.index(2, r)], kNoDemSource);
    EXPECT_EQ(s.source[s.grid.index(3, r)], kNoDemSource);
    EXPECT_EQ(s.elevation_at(3, r), 0.0f);
  }
  EXPECT_EQ(s.metadata.at("SKYRELAY_CELLS_WITHOUT_DEM"), "8");
}

TEST(TerrainFusion, LandWithoutADemValueIsABadInputNamingTheFirstCell) {
  // Beyond the DEM's edge on land, and a nodata void inside it: 0 m there would be a pit.
  TinyWorld edge;
  RasterSpec half;
  half.cols = 8;
  edge.add_dem("west.tif", half, value_1);
  TinyWorld hole;
  RasterSpec voids;
  voids.nodata = -9999;
  hole.add_dem("void.tif", voids, [](int c, int r) { return c >= 4 && c < 8 && r >= 8 && r < 12 ? -9999.0 : 5.0; });
  struct Case {
    TinyWorld* w;
    const char* file;
    const char* count;
    const char* first;
  };
  for (const Case& c : {Case{&edge, "west.tif", ": 8 cells", "the first at E 601000, N 699800"},
                        Case{&hole, "void.tif", ": 1 cells", "the first at E 600600, N 699000"}}) {
    try {
      (void)prepare_terrain(c.w->options);
      ADD_FAILURE() << c.file << ": expected InputError";
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(c.file), std::string::npos) << m;
      EXPECT_NE(m.find(std::string(c.count) + " that the land mask does not mark as ocean have no DEM value"),
                std::string::npos) << m;
      EXPECT_NE(m.find(c.first), std::string::npos) << m;
    }
  }
  // A coarser DEM behind the void fills it.
  hole.add_dem("coarse.tif", coarse_cover(), [](int, int) { return 7.0; });
  const TerrainStack s = prepare_terrain(hole.options);
  EXPECT_NEAR(s.elevation_at(1, 2), 7.0, 1e-4);
  EXPECT_EQ(s.source[s.grid.index(1, 2)], 1);
}

TEST(TerrainFusion, ExtentOutsideAllDataIsABadInput) {
  TinyWorld w;
  w.add_dem("dem.tif", RasterSpec{}, value_1);
  w.options.west_m += 100000;
  w.options.east_m += 100000;
  try {
    (void)prepare_terrain(w.options);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("outside all DEM data"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("dem.tif"), std::string::npos) << e.what();
  }
}

TEST(TerrainFusion, ExtentIsSnappedOutwardsToMultiplesOfTheResolution) {
  PrepareOptions o;
  o.west_m = 600123;
  o.east_m = 601001;
  o.south_m = 698399;
  o.north_m = 699999;
  const GridSpec g = terrain_grid(o);
  EXPECT_EQ(g.west_m, 600000);
  EXPECT_EQ(g.east_m(), 601200);
  EXPECT_EQ(g.north_m, 700000);
  EXPECT_EQ(g.south_m(), 698000);
  const GridSpec d = terrain_grid(PrepareOptions{});
  EXPECT_EQ(d.cols, 950);
  EXPECT_EQ(d.rows, 1200);
  o.res_m = 0;
  EXPECT_THROW(terrain_grid(o), InputError);
  o.res_m = -400;
  EXPECT_THROW(terrain_grid(o), InputError);
  o.res_m = 400;
  o.east_m = o.west_m;
  EXPECT_THROW(terrain_grid(o), InputError);
}

TEST(TerrainFusion, DemInAGeographicCrsIsWarpedToTheGrid) {
  TinyWorld w;
  const Wgs84Transform t(2157);
  const Point2 ll = t.inverse(600800, 699200);  // centre of the tiny world
  RasterSpec geo;
  geo.epsg = 4326;
  geo.cell = 0.01;
  geo.cols = geo.rows = 20;
  geo.west = ll.e_m - 0.1;
  geo.north = ll.n_m + 0.1;
  w.add_dem("geo.tif", geo, [](int, int) { return 123.0; });
  const TerrainStack s = prepare_terrain(w.options);
  EXPECT_EQ(s.metadata.at("SKYRELAY_DEM_0_RESAMPLING"), "cubic");  // 0.01 deg is coarser than 400 m
  for (float z : s.elevation_m) EXPECT_NEAR(z, 123.0, 1e-3);
}

TEST(TerrainFusion, DirectoryOfTilesGivesTheSameStackAsOneFile) {
  TinyWorld single;
  single.add_dem("dem.tif", RasterSpec{}, value_1);
  const TerrainStack a = prepare_terrain(single.options);

  TinyWorld tiled;
  std::filesystem::create_directory(tiled.dir / "tiles");
  RasterSpec west, east;
  west.cols = east.cols = 8;
  east.west = 600800;
  test::write_raster(tiled.dir / "tiles" / "w.tif", west, value_1);
  test::write_raster(tiled.dir / "tiles" / "e.tif", east, [](int c, int r) { return value_1(c + 8, r); });
  test::write_file_text(tiled.dir / "tiles" / "README.txt", "not a raster\n");
  tiled.options.dems = {tiled.dir / "tiles"};
  const TerrainStack b = prepare_terrain(tiled.options);
  ASSERT_EQ(a.elevation_m.size(), b.elevation_m.size());
  for (std::size_t i = 0; i < a.elevation_m.size(); ++i) EXPECT_NEAR(a.elevation_m[i], b.elevation_m[i], 1e-4);
  EXPECT_EQ(b.source_names[0], "tiles");
}

TEST(TerrainFusion, TileFolderMixingCrsOrPixelSizesIsABadInput) {
  // GDALBuildVRT would skip the tile in another CRS, and resample both tiles to their
  // average pixel size with nearest neighbour.
  for (const bool other_crs : {false, true}) {
    TinyWorld w;
    std::filesystem::create_directory(w.dir / "tiles");
    RasterSpec west, east;
    west.cols = 8;
    east.west = 600800;
    if (other_crs) {
      east.epsg = 3035;
    } else {
      east.cell = 50;
      east.cols = east.rows = 32;
    }
    test::write_raster(w.dir / "tiles" / "a.tif", west, value_1);
    test::write_raster(w.dir / "tiles" / "b.tif", east, value_1);
    w.options.dems = {w.dir / "tiles"};
    try {
      (void)prepare_terrain(w.options);
      ADD_FAILURE() << "expected InputError";
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("b.tif: " + std::string(other_crs ? "its CRS differs from that of a.tif"
                                                             : "pixel size 50 x 50, a.tif in the same tile folder has 100 x 100")),
                std::string::npos) << m;
      EXPECT_NE(m.find("pass other tiles as their own --dem"), std::string::npos) << m;
    }
  }
}

TEST(TerrainFusion, GeoreferencingInAnAuxXmlSidecarIsRead) {
  // A PNG holds no georeferencing of its own: GDAL keeps it in PNG.aux.xml, as gdal_translate
  // writes it, and GDAL's readers (QGIS among them) take it from there.
  TinyWorld w;
  RasterSpec ints;
  ints.type = GDT_UInt16;  // a type PNG holds
  const auto src = w.add_dem("dem.tif", ints, [](int c, int r) { return 3.0 * c + r; });
  const TerrainStack a = prepare_terrain(w.options);
  {
    GDALDataset* in = GDALDataset::Open(src.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY);
    ASSERT_NE(in, nullptr);
    GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("PNG");
    const char* opts[] = {"WORLDFILE=NO", nullptr};
    GDALDataset* out =
        drv->CreateCopy((w.dir / "dem.png").c_str(), in, TRUE, const_cast<char**>(opts), nullptr, nullptr);
    ASSERT_NE(out, nullptr);
    GDALClose(out);
    GDALClose(in);
  }
  ASSERT_TRUE(std::filesystem::exists(w.dir / "dem.png.aux.xml"));
  w.options.dems = {w.dir / "dem.png"};
  const TerrainStack b = prepare_terrain(w.options);
  ASSERT_EQ(a.elevation_m.size(), b.elevation_m.size());
  for (std::size_t i = 0; i < a.elevation_m.size(); ++i) EXPECT_NEAR(a.elevation_m[i], b.elevation_m[i], 1e-4);
}

TEST(TerrainFusion, MetadataRecordsSourcesHashesAndAttributions) {
  TinyWorld w;
  const auto dem = w.add_dem("dem.tif", RasterSpec{}, value_1);
  w.options.attributions = {"My survey (CC-BY 4.0)"};
  const TerrainStack s = prepare_terrain(w.options);
  EXPECT_EQ(s.metadata.at("SKYRELAY_DEM_0_SHA256"), sha256_file_hex(dem));
  EXPECT_EQ(s.metadata.at("SKYRELAY_ATTRIBUTION_0"), "My survey (CC-BY 4.0)");
  EXPECT_EQ(s.metadata.at("SKYRELAY_FORMAT"), kTerrainFormatVersion);
  EXPECT_EQ(s.metadata.at("SKYRELAY_CACHE_KEY").size(), 64u);
  EXPECT_EQ(s.epsg, 2157);
}

TEST(TerrainFusion, ShippedFilesAreCreditedByContentNotByName) {
  TinyWorld w;
  w.add_dem("dem.tif", RasterSpec{}, value_1);
  // The shipped land mask under another name keeps its credit; a file of this test under
  // the shipped land-cover name gets none.
  std::filesystem::copy_file(test::ireland_data_dir() / kDefaultLandmask, w.dir / "my_mask.tif");
  w.options.landmask = w.dir / "my_mask.tif";
  w.set_landcover([](int, int) { return 231.0; }, kDefaultLandcover);
  w.options.attributions = {"My survey", "My survey"};  // one line per source
  const TerrainStack s = prepare_terrain(w.options);
  std::string all;
  for (const auto& [k, v] : s.metadata)
    if (k.rfind("SKYRELAY_ATTRIBUTION_", 0) == 0) all += v + "\n";
  EXPECT_NE(all.find("GSHHG 2.3.7"), std::string::npos) << all;
  EXPECT_EQ(all.find("Copernicus"), std::string::npos) << all;
  EXPECT_EQ(all, "GSHHG 2.3.7 full resolution (Wessel & Smith; Debian gmt-gshhg-full), LGPL-3+\nMy survey\n");

  // A shipped DEM as a tile of a --dem folder is credited too.
  std::filesystem::create_directory(w.dir / "tiles");
  std::filesystem::copy_file(test::ireland_data_dir() / kDefaultGebcoDem, w.dir / "tiles" / "t1.tif");
  w.options.dems = {w.dir / "tiles"};
  w.options.attributions.clear();
  const TerrainStack tiled = prepare_terrain(w.options);
  EXPECT_EQ(tiled.metadata.at("SKYRELAY_ATTRIBUTION_0"), "GEBCO_2014 Grid, version 20150318, www.gebco.net");
}

}  // namespace
}  // namespace skyrelay
