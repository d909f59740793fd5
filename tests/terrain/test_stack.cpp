// Terrain stack I/O, the triangulated surface, hashing, class names and tables,
// terrain.png and the attribution lines, CRS transforms and the data-folder search.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <numbers>

#include <cpl_string.h>
#include <gdal.h>
#include <ogr_srs_api.h>

#include "core/error.h"
#include "terrain/gdal_env.h"
#include "core/units.h"
#include "raster_fixtures.h"
#include "terrain/class_table.h"
#include "terrain/crs.h"
#include "terrain/attribution.h"
#include "terrain/prepare.h"
#include "terrain/render.h"
#include "terrain/synthetic.h"

namespace skyrelay {
namespace {
namespace fs = std::filesystem;
using test::RasterSpec;

TerrainStack grid_stack(int cols, int rows, const std::function<float(int, int)>& z) {
  TerrainStack s;
  s.grid = GridSpec{1000, 2000, 100, cols, rows};
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) s.elevation_m.push_back(z(c, r));
  s.landcover.assign(s.grid.size(), 1);
  s.source.assign(s.grid.size(), 0);
  s.source_names = {"test"};
  return s;
}

void expect_one_line_naming(const InputError& e, const fs::path& file) {
  const std::string m = e.what();
  EXPECT_NE(m.find(file.string()), std::string::npos) << m;
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
}

template <class F>
void expect_input_error_naming(F&& f, const fs::path& file) {
  try {
    f();
    ADD_FAILURE() << "expected InputError for " << file;
  } catch (const InputError& e) {
    expect_one_line_naming(e, file);
  }
}

TEST(TerrainStackSurface, VerticesAreCellCentresAndQuadsSplitAlongNwSe) {
  // 2 x 2 cells: NW=10, NE=20, SW=30, SE=60.
  const TerrainStack s = grid_stack(2, 2, [](int c, int r) { return static_cast<float>((r ? 30 : 10) * (c ? 2 : 1)); });
  const Point2 nw = s.grid.itm_from_cell(0, 0), se = s.grid.itm_from_cell(1, 1);
  EXPECT_DOUBLE_EQ(s.surface_elevation_m(nw.e_m, nw.n_m), 10);
  EXPECT_DOUBLE_EQ(s.surface_elevation_m(se.e_m, se.n_m), 60);
  const double me = 0.5 * (nw.e_m + se.e_m), mn = 0.5 * (nw.n_m + se.n_m);
  EXPECT_DOUBLE_EQ(s.surface_elevation_m(me, mn), 35) << "centre lies on the NW-SE diagonal";
  // A point in the NE triangle (fu=0.75, fv=0.25): NW + fu (NE-NW) + fv (SE-NE) = 10+7.5+10.
  EXPECT_DOUBLE_EQ(s.surface_elevation_m(nw.e_m + 75, nw.n_m - 25), 27.5);
  // SW triangle (fu=0.25, fv=0.75): NW + fv (SW-NW) + fu (SE-SW) = 10+15+7.5.
  EXPECT_DOUBLE_EQ(s.surface_elevation_m(nw.e_m + 25, nw.n_m - 75), 32.5);
  // Outside the centre hull: clamped to the nearest edge.
  EXPECT_DOUBLE_EQ(s.surface_elevation_m(nw.e_m - 500, nw.n_m + 500), 10);
  EXPECT_DOUBLE_EQ(s.surface_elevation_m(se.e_m + 30, se.n_m - 30), 60);
}

TEST(TerrainStackSurface, ReproducesAPlaneEverywhere) {
  const TerrainStack s = grid_stack(5, 4, [](int c, int r) { return static_cast<float>(3 * c - 2 * r + 7); });
  for (double u = 0.5; u <= 4.5; u += 0.37)
    for (double v = 0.5; v <= 3.5; v += 0.29) {
      const double e = s.grid.west_m + u * 100, n = s.grid.north_m - v * 100;
      EXPECT_NEAR(s.surface_elevation_m(e, n), 3 * (u - 0.5) - 2 * (v - 0.5) + 7, 1e-9);
    }
}

TEST(TerrainStackHash, ChangesWithAnyCellAndSurvivesARoundTrip) {
  test::TempDir dir;
  TerrainStack s = make_synthetic_terrain({.cols = 40, .rows = 30, .seed = 3});
  const std::string h = s.content_hash();
  write_terrain_stack(s, dir / "s.tif");
  const TerrainStack t = load_terrain_stack(dir / "s.tif");
  EXPECT_EQ(t.content_hash(), h);
  EXPECT_EQ(t.grid, s.grid);
  EXPECT_EQ(t.epsg, 2157);
  EXPECT_EQ(t.source_names, s.source_names);
  EXPECT_EQ(t.metadata.at("SKYRELAY_SYNTHETIC"), s.metadata.at("SKYRELAY_SYNTHETIC"));
  EXPECT_EQ(t.landcover, s.landcover);
  s.elevation_m[17] += 0.5f;
  EXPECT_NE(s.content_hash(), h);
  EXPECT_EQ(test::list_dir(dir.path()).size(), 1u) << "no temporary file left";
}

TEST(TerrainStackLoad, RefusesRastersLargerThanTheLimitBeforeAllocating) {
  test::TempDir dir;
  const fs::path path = dir / "huge.tif";
  {
    // A sparse GeoTIFF: a valid header declaring 30000 x 20000 cells, almost no bytes.
    ensure_gdal_ready();
    char** opts = nullptr;
    opts = CSLSetNameValue(opts, "SPARSE_OK", "TRUE");
    opts = CSLSetNameValue(opts, "TILED", "YES");
    GDALDatasetH ds = GDALCreate(GDALGetDriverByName("GTiff"), path.c_str(), 30000, 20000, 3, GDT_Float32, opts);
    CSLDestroy(opts);
    ASSERT_NE(ds, nullptr);
    double gt[6] = {400000.0, 400.0, 0.0, 980000.0, 0.0, -400.0};
    GDALSetGeoTransform(ds, gt);
    OGRSpatialReferenceH srs = OSRNewSpatialReference(nullptr);
    OSRImportFromEPSG(srs, 2157);
    GDALSetSpatialRef(ds, srs);
    OSRDestroySpatialReference(srs);
    GDALClose(ds);
  }
  ASSERT_LT(fs::file_size(path), 10'000'000u);
  try {
    (void)load_terrain_stack(path);
    FAIL() << "a 6e8-cell raster was loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("exceeds the limit"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("huge.tif"), std::string::npos) << e.what();
  }
}

TEST(TerrainStack, LoadRefusesImpossibleGeometry) {
  test::TempDir dir;
  auto message = [&](const std::string& file, RasterSpec spec) {
    spec.bands = 3;
    test::write_raster(dir / file, spec, [](int, int) { return 1.0; });
    try {
      (void)load_terrain_stack(dir / file);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::string d = dir.path().string() + "/";
  RasterSpec s;
  s.west = std::nan("");
  EXPECT_EQ(message("nan.tif", s), d + "nan.tif: grid origin nan, 700000 m: expected finite coordinates within 1e+08 m of the CRS's origin");
  s = {};
  s.north = 1e300;
  EXPECT_EQ(message("far.tif", s), d + "far.tif: grid origin 600000, 1e+300 m: expected finite coordinates within 1e+08 m of the CRS's origin");
  s = {};
  s.cell = 1e-6;
  EXPECT_EQ(message("tiny.tif", s), d + "tiny.tif: cell size 1e-06 m: expected 0.1..100000 m");
  s = {};
  s.cell = 1e7;
  EXPECT_EQ(message("huge.tif", s), d + "huge.tif: cell size 1e+07 m: expected 0.1..100000 m");
  s = {};
  s.cols = 40;
  s.rows = 1;
  EXPECT_EQ(message("strip.tif", s), d + "strip.tif: grid of 40 x 1 cells, expected at least 2 x 2");
  s = {};
  s.cols = s.rows = 2;
  EXPECT_EQ(message("ok.tif", s), "accepted");
}

TEST(TerrainStackLoad, RejectsBadFilesWithOneLineNamingTheFile) {
  test::TempDir dir;
  expect_input_error_naming([&] { (void)load_terrain_stack(dir / "missing.tif"); }, dir / "missing.tif");
  test::write_file_text(dir / "text.tif", "this is not a tiff\n");
  expect_input_error_naming([&] { (void)load_terrain_stack(dir / "text.tif"); }, dir / "text.tif");
  test::write_file_text(dir / "corrupt.tif", std::string("II*\0\x08\0\0\0", 8) + std::string(64, '\x7f'));
  expect_input_error_naming([&] { (void)load_terrain_stack(dir / "corrupt.tif"); }, dir / "corrupt.tif");

  RasterSpec three;
  three.bands = 3;
  three.georef = false;
  test::write_raster(dir / "nogeo.tif", three, [](int, int) { return 1.0; });
  expect_input_error_naming([&] { (void)load_terrain_stack(dir / "nogeo.tif"); }, dir / "nogeo.tif");

  RasterSpec two;
  two.bands = 2;
  test::write_raster(dir / "two.tif", two, [](int, int) { return 1.0; });
  expect_input_error_naming([&] { (void)load_terrain_stack(dir / "two.tif"); }, dir / "two.tif");

  RasterSpec nan3;
  nan3.bands = 3;
  test::write_raster(dir / "nan.tif", nan3, [](int c, int) { return c == 3 ? std::nan("") : 1.0; });
  expect_input_error_naming([&] { (void)load_terrain_stack(dir / "nan.tif"); }, dir / "nan.tif");

  RasterSpec nodata3 = nan3;
  nodata3.nodata = -9999;
  test::write_raster(dir / "nodata.tif", nodata3, [](int c, int) { return c == 3 ? -9999.0 : 1.0; });
  expect_input_error_naming([&] { (void)load_terrain_stack(dir / "nodata.tif"); }, dir / "nodata.tif");

  // A truncated stack: valid header, missing tiles.
  write_terrain_stack(make_synthetic_terrain({.cols = 300, .rows = 300, .seed = 5}), dir / "full.tif");
  {
    const std::string bytes = test::read_file_bytes(dir / "full.tif");
    test::write_file_text(dir / "truncated.tif", bytes.substr(0, bytes.size() / 2));
  }
  expect_input_error_naming([&] { (void)load_terrain_stack(dir / "truncated.tif"); }, dir / "truncated.tif");

  // A raster GDAL reads, but not a GeoTIFF.
  {
    GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("ENVI");
    GDALDataset* ds = drv->Create((dir / "envi.img").c_str(), 4, 4, 3, GDT_Float32, nullptr);
    double gt[6] = {0, 1, 0, 4, 0, -1};
    ds->SetGeoTransform(gt);
    OGRSpatialReference srs;
    srs.importFromEPSG(2157);
    ds->SetSpatialRef(&srs);
    GDALClose(ds);
  }
  expect_input_error_naming([&] { (void)load_terrain_stack(dir / "envi.img"); }, dir / "envi.img");
}

TEST(TerrainLandClass, NamesAndTheShippedClcTable) {
  EXPECT_STREQ(land_class_name(LandClass::kWater), "water");
  EXPECT_STREQ(land_class_name(LandClass::kBuiltUp), "built_up");
  for (int c = 0; c < kLandClassCount; ++c)
    EXPECT_EQ(parse_land_class(land_class_name(static_cast<LandClass>(c))), static_cast<LandClass>(c));
  EXPECT_THROW(parse_land_class("forest"), InputError);

  const LandClassTable t = load_land_class_table(test::source_dir() / kDefaultClassTable);
  const int all_clc[] = {111, 112, 121, 122, 123, 124, 131, 132, 133, 141, 142, 211, 212, 213, 221,
                         222, 223, 231, 241, 242, 243, 244, 311, 312, 313, 321, 322, 323, 324, 331,
                         332, 333, 334, 335, 411, 412, 421, 422, 423, 511, 512, 521, 522, 523};
  for (int code : all_clc) EXPECT_TRUE(t.lookup(code).has_value()) << code;
  for (int code : {511, 512, 521, 522, 523, 423}) EXPECT_EQ(t.lookup(code), LandClass::kWater) << code;
  for (int code : {211, 231, 244, 321, 331, 335, 141, 142}) EXPECT_EQ(t.lookup(code), LandClass::kOpen) << code;
  for (int code : {322, 324, 411, 412, 421}) EXPECT_EQ(t.lookup(code), LandClass::kSparseVegetation) << code;
  for (int code : {311, 312, 313}) EXPECT_EQ(t.lookup(code), LandClass::kDenseVegetation) << code;
  for (int code : {111, 112, 121, 124, 133}) EXPECT_EQ(t.lookup(code), LandClass::kBuiltUp) << code;
  EXPECT_FALSE(t.lookup(777).has_value());
}

TEST(TerrainLandClass, TableWithAByteOrderMarkReadsAsWithout) {
  test::TempDir dir;
  const std::string body = "code,class\n111,built_up\n211,open\n";
  test::write_file_text(dir / "plain.csv", body);
  test::write_file_text(dir / "bom.csv", "\xEF\xBB\xBF" + body);
  const LandClassTable plain = load_land_class_table(dir / "plain.csv"), bom = load_land_class_table(dir / "bom.csv");
  EXPECT_EQ(bom.lookup(111), plain.lookup(111));
  EXPECT_EQ(bom.lookup(211), std::optional<LandClass>(LandClass::kOpen));
}

TEST(TerrainLandClass, TableErrorsNameFileAndLine) {
  test::TempDir dir;
  test::write_file_text(dir / "bad.csv", "code,class\n111,built_up\n112,jungle\n");
  try {
    (void)load_land_class_table(dir / "bad.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:3"), std::string::npos) << e.what();
  }
  test::write_file_text(dir / "dup.csv", "code,class\n111,built_up\n111,open\n");
  EXPECT_THROW(load_land_class_table(dir / "dup.csv"), InputError);
  test::write_file_text(dir / "hdr.csv", "id,name\n111,built_up\n");
  EXPECT_THROW(load_land_class_table(dir / "hdr.csv"), InputError);
  EXPECT_THROW(load_land_class_table(dir / "none.csv"), InputError);
}

TEST(TerrainRender, FigureIsAMapPlusLegendPanel) {
  test::TempDir dir;
  write_terrain_png(make_synthetic_terrain({.cols = 64, .rows = 48}), dir / "t.png");
  EXPECT_EQ(test::list_dir(dir.path()), std::vector<std::string>{"t.png"});
  ensure_gdal_ready();
  const GDALDatasetH ds = GDALOpenEx((dir / "t.png").c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr,
                                     nullptr);
  ASSERT_NE(ds, nullptr);
  EXPECT_EQ(GDALGetRasterCount(ds), 3);
  EXPECT_GE(GDALGetRasterYSize(ds), 48 * 28);
  EXPECT_GT(GDALGetRasterXSize(ds), GDALGetRasterYSize(ds));  // map plus legend panel
  GDALClose(ds);
  EXPECT_THROW(write_terrain_png(make_synthetic_terrain({.cols = 8, .rows = 8}), dir / "missing" / "t.png"),
               InputError);
}

TEST(TerrainAttribution, NumberedLinesInOrderThenTheSyntheticNote) {
  TerrainStack s = grid_stack(2, 2, [](int, int) { return 0.0f; });
  EXPECT_TRUE(attribution_lines(s).empty());
  s.metadata["SKYRELAY_ATTRIBUTION_10"] = "eleventh";
  s.metadata["SKYRELAY_ATTRIBUTION_2"] = "third";
  s.metadata["SKYRELAY_ATTRIBUTION_0"] = "\xC2\xA9 first";
  s.metadata["SKYRELAY_SOURCE"] = "not an attribution";
  EXPECT_EQ(attribution_lines(s), (std::vector<std::string>{"\xC2\xA9 first", "third", "eleventh"}));
  s.metadata["SKYRELAY_SYNTHETIC"] = "seed 1";
  EXPECT_EQ(attribution_lines(s).back(), "Synthetic terrain: seed 1");
  const auto synth = attribution_lines(make_synthetic_terrain({.cols = 4, .rows = 4}));
  ASSERT_EQ(synth.size(), 1u);
  EXPECT_EQ(synth[0].rfind("Synthetic terrain: seed ", 0), 0u) << synth[0];
}

TEST(TerrainCrs, Wgs84ToItmMatchesPublishedControlPoint) {
  // ITM false origin: lon -8, lat 53.5 maps to E 600000, N 750000 (OSi/OSNI definition).
  const Point2 p = itm_from_wgs84(-8.0, 53.5);
  EXPECT_NEAR(p.e_m, 600000.0, 0.01);
  EXPECT_NEAR(p.n_m, 750000.0, 0.01);
  const TerrainStack s = make_synthetic_terrain({.cols = 4, .rows = 4});
  const Point2 q = stack_from_wgs84(s, -6.26, 53.345);
  const Point2 r = itm_from_wgs84(-6.26, 53.345);
  EXPECT_NEAR(q.e_m, r.e_m, 1e-6);
  const Wgs84Transform t(2157);
  const Point2 back = t.inverse(r.e_m, r.n_m);
  EXPECT_NEAR(back.e_m, -6.26, 1e-9);
  EXPECT_NEAR(back.n_m, 53.345, 1e-9);
  EXPECT_THROW(itm_from_wgs84(std::nan(""), 53), InputError);
  EXPECT_THROW(itm_from_wgs84(-8, 95), InputError);
  EXPECT_THROW(Wgs84Transform(999999), InputError);
}

TEST(TerrainCrs, ScaleFactorsAreThoseOfTheProjection) {
  auto grid_at = [](const std::string& crs, double lon, double lat, double size_m) {
    const Point2 c = Wgs84Transform(crs).forward(lon, lat);
    return GridSpec{c.e_m - size_m / 2, c.n_m + size_m / 2, size_m / 4, 4, 4};
  };
  // ITM is conformal with scale 0.99982 on its central meridian (-8 E); about 1 m of grid
  // at the false origin is 1 m of ground to 2e-5 (Tissot's indicatrix a circle).
  CrsScale s = worst_crs_scale("EPSG:2157", grid_at("EPSG:2157", -8.0, 53.5, 100.0), "itm");
  EXPECT_NEAR(s.factor, 0.99982, 1e-6);
  // The whole island: within 0.05 % of true, accepted.
  const TerrainStack ireland = make_synthetic_terrain({.cols = 950, .rows = 1200, .cell_m = 400.0, .west_m = 410000.0,
                                                        .north_m = 970000.0});
  s = worst_crs_scale(ireland.crs_wkt, ireland.grid, "ireland");
  EXPECT_LT(std::abs(s.factor - 1.0), 5e-4);
  EXPECT_NO_THROW(require_true_scale_crs(ireland.crs_wkt, ireland.grid, "ireland"));
  // Web Mercator is spherical Mercator applied to WGS 84 coordinates; its projection's scale
  // is sec(lat): 1.6616 at 53 N, refused; 1 on the equator, accepted.
  const double lat = 53.0 * std::numbers::pi / 180.0;
  s = worst_crs_scale("EPSG:3857", grid_at("EPSG:3857", -8.0, 53.0, 10.0), "merc");
  EXPECT_NEAR(s.factor, 1.0 / std::cos(lat), 1e-4);
  try {
    require_true_scale_crs("EPSG:3857", grid_at("EPSG:3857", -8.0, 53.0, 10'000.0), "merc.tif");
    ADD_FAILURE() << "Web Mercator at 53 N was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("merc.tif: CRS (WGS 84 / Pseudo-Mercator) scales distance by 1.66"),
              std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(require_true_scale_crs("EPSG:3857", grid_at("EPSG:3857", 0.0, 0.0, 10'000.0), "merc"));
  // UTM 29N (central meridian -9 E) 18 degrees off its meridian at 53 N: k0 (1 + A^2 / 2 + ...),
  // A = 18 deg x cos 53 = 0.189 rad, about 1.018: refused, though the CRS itself is fine nearer.
  s = worst_crs_scale("EPSG:32629", grid_at("EPSG:32629", 9.0, 53.0, 1'000.0), "utm");
  EXPECT_NEAR(s.factor, 0.9996 * (1.0 + 0.5 * std::pow(18.0 * std::numbers::pi / 180.0 * std::cos(lat), 2)), 2e-3);
  EXPECT_THROW(require_true_scale_crs("EPSG:32629", grid_at("EPSG:32629", 9.0, 53.0, 1'000.0), "utm"), InputError);
  EXPECT_NO_THROW(require_true_scale_crs("EPSG:32629", grid_at("EPSG:32629", -8.0, 53.0, 100'000.0), "utm"));
}

TEST(TerrainDataDir, SearchOrderAndErrors) {
  test::TempDir dir;
  EXPECT_EQ(find_data_dir(dir.path()), dir.path()) << "an explicit folder is taken as is";
  try {
    (void)find_data_dir(dir / "nope");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nope"), std::string::npos);
  }
  const auto path = data_search_path(dir.path());
  ASSERT_GE(path.size(), 3u);
  EXPECT_EQ(path.front(), fs::absolute(dir.path()).lexically_normal());
  bool has_shipped = false, has_outside = false;
  for (const auto& p : path) {
    has_shipped |= p.string().ends_with(kShippedDataDir);
    has_outside |= p.string().find("shared") != std::string::npos;
  }
  EXPECT_TRUE(has_shipped) << "the shipped data folder is searched";
  EXPECT_FALSE(has_outside) << "nothing outside the checkout is searched";
  // The shipped folder holds every default input, so a clone finds real data by itself.
  const fs::path shipped = find_data_dir(std::nullopt);
  for (const char* f : {kDefaultGebcoDem, kDefaultShannonDem, kDefaultLandcover, kDefaultLandmask})
    EXPECT_TRUE(fs::is_regular_file(shipped / f)) << shipped / f;

  const char* old = std::getenv("SKYRELAY_DATA");
  const std::string saved = old ? old : "";
  test::write_file_text(dir / kDefaultLandmask, "x");
  ::setenv("SKYRELAY_DATA", dir.path().c_str(), 1);
  EXPECT_EQ(find_data_dir(std::nullopt), fs::absolute(dir.path()).lexically_normal());
  if (old)
    ::setenv("SKYRELAY_DATA", saved.c_str(), 1);
  else
    ::unsetenv("SKYRELAY_DATA");
}

}  // namespace
}  // namespace skyrelay
