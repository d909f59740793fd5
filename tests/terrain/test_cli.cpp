// `skyrelay terrain` through the CLI: bad inputs (exit 2, one line, nothing written),
// help texts, info, and the prepare cache.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <thread>

#include "raster_fixtures.h"
#include "terrain/prepare.h"

namespace skyrelay {
namespace {
namespace fs = std::filesystem;
using test::RasterSpec;
using test::TinyWorld;

std::string q(const fs::path& p) { return std::string("'").append(p.string()).append("'"); }

/// CLI arguments for the inputs of a tiny world.
std::string input_args(const TinyWorld& w) {
  std::string a;
  for (const auto& d : w.options.dems) a += " --dem " + q(d);
  a += " --landcover " + q(*w.options.landcover) + " --landmask " + q(*w.options.landmask);
  a += " --class-table " + q(*w.options.class_table);
  a += " --extent 600000,698400,601600,700000";
  return a;
}

struct BadCase {
  test::CommandResult r;
  std::vector<std::string> left;
};

BadCase run_bad(const std::string& args, const fs::path& out_dir) {
  fs::create_directories(out_dir);
  BadCase b;
  b.r = test::run_skyrelay("-q terrain prepare" + args + " --out " + q(out_dir / "terrain.tif"));
  b.left = test::list_dir(out_dir);
  return b;
}

void expect_bad(const BadCase& b, const std::string& must_name) {
  EXPECT_EQ(b.r.exit_code, 2) << b.r.output;
  EXPECT_EQ(std::count(b.r.output.begin(), b.r.output.end(), '\n'), 1) << b.r.output;
  EXPECT_NE(b.r.output.find(must_name), std::string::npos) << b.r.output;
  EXPECT_TRUE(b.left.empty()) << "left behind: " << (b.left.empty() ? "" : b.left.front());
}

class TerrainCliBadInput : public ::testing::Test {
 protected:
  TerrainCliBadInput() { w.add_dem("dem.tif", RasterSpec{}, [](int c, int r) { return 10.0 + c + r; }); }
  TinyWorld w;
  fs::path out() const { return w.dir / "out"; }
};

TEST_F(TerrainCliBadInput, MissingFile) {
  w.options.dems = {w.dir / "no_such_dem.tif"};
  expect_bad(run_bad(input_args(w), out()), "no_such_dem.tif");
}

TEST_F(TerrainCliBadInput, RasterWithoutGeoreferencing) {
  RasterSpec s;
  s.georef = false;
  w.options.dems.clear();
  w.add_dem("plain.tif", s, [](int, int) { return 5.0; });
  const BadCase b = run_bad(input_args(w), out());
  expect_bad(b, "plain.tif");
  EXPECT_NE(b.r.output.find("georeferencing"), std::string::npos) << b.r.output;
}

TEST_F(TerrainCliBadInput, CorruptTiff) {
  test::write_file_text(w.dir / "corrupt.tif", std::string("II*\0\x08\0\0\0", 8) + std::string(100, '\x55'));
  w.options.landcover = w.dir / "corrupt.tif";
  expect_bad(run_bad(input_args(w), out()), "corrupt.tif");
}

TEST_F(TerrainCliBadInput, LandCoverCodeMissingFromTable) {
  w.set_landcover([](int c, int) { return c == 0 ? 231.0 : 888.0; }, "strange_lc.tif");
  const BadCase b = run_bad(input_args(w), out());
  expect_bad(b, "strange_lc.tif");
  EXPECT_NE(b.r.output.find("888"), std::string::npos) << b.r.output;
}

TEST_F(TerrainCliBadInput, ExtentOutsideAllData) {
  const BadCase b = run_bad(input_args(w) + " --extent 700000,798400,701600,800000", out());
  expect_bad(b, "outside all DEM data");
  EXPECT_NE(b.r.output.find("dem.tif"), std::string::npos) << b.r.output;
}

TEST_F(TerrainCliBadInput, NonPositiveResolution) {
  expect_bad(run_bad(input_args(w) + " --res 0", out()), "--res");
  expect_bad(run_bad(input_args(w) + " --res -400", out()), "--res");
}

TEST_F(TerrainCliBadInput, MalformedExtentAndMissingDataFolder) {
  expect_bad(run_bad(input_args(w) + " --extent 1,2,3", out()), "--extent");
  expect_bad(run_bad(" --data " + q(w.dir / "nowhere"), out()), "nowhere");
}

TEST_F(TerrainCliBadInput, InfoOnBadFiles) {
  test::write_file_text(w.dir / "junk.tif", "junk");
  for (const fs::path& p : {w.dir / "absent.tif", w.dir / "junk.tif"}) {
    const auto r = test::run_skyrelay("-q terrain info " + q(p));
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    EXPECT_NE(r.output.find(p.filename().string()), std::string::npos) << r.output;
  }
}

TEST(TerrainCli, HelpAtEveryLevelExplainsFlagsAndDefaults) {
  const auto t = test::run_skyrelay("terrain --help");
  EXPECT_EQ(t.exit_code, 0);
  for (const char* s : {"prepare", "info", "synth"}) EXPECT_NE(t.output.find(s), std::string::npos) << s;
  const auto p = test::run_skyrelay("terrain prepare --help");
  EXPECT_EQ(p.exit_code, 0);
  for (const char* s : {"--data", "--dem", "--landcover", "--landmask", "--class-table", "--res", "--extent", "--epsg",
                        "--out", "400000,500000,780000,980000", "2157", "FLOAT=400"})
    EXPECT_NE(p.output.find(s), std::string::npos) << s << "\n" << p.output;
  const auto s = test::run_skyrelay("terrain synth --help");
  EXPECT_EQ(s.exit_code, 0);
  for (const char* f : {"--seed", "--cols", "--rows", "--cell", "--origin", "INT=256"})
    EXPECT_NE(s.output.find(f), std::string::npos) << f << "\n" << s.output;
  EXPECT_EQ(test::run_skyrelay("terrain info --help").exit_code, 0);
}

TEST(TerrainCli, PrepareReusesItsCacheAndRebuildsWhenAnInputChanges) {
  TinyWorld w;
  RasterSpec spec;
  const auto dem = w.add_dem("dem.tif", spec, [](int c, int r) { return 10.0 + c + r; });
  fs::create_directory(w.dir / "out");
  const fs::path out = w.dir / "out" / "terrain.tif";
  const std::string cmd = "--no-progress terrain prepare" + input_args(w) + " --out " + q(out);

  const auto first = test::run_skyrelay(cmd);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_NE(first.output.find("rebuilt"), std::string::npos) << first.output;
  auto files = test::list_dir(w.dir / "out");
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files, (std::vector<std::string>{"terrain.json", "terrain.png", "terrain.tif"}));
  const std::string key = load_terrain_stack(out).metadata.at("SKYRELAY_CACHE_KEY");

  const auto second = test::run_skyrelay(cmd);
  ASSERT_EQ(second.exit_code, 0) << second.output;
  EXPECT_NE(second.output.find("reused"), std::string::npos) << second.output;

  // Touching without changing bytes keeps the content-addressed key.
  fs::last_write_time(dem, fs::last_write_time(dem) + std::chrono::seconds(5));
  const auto touched = test::run_skyrelay(cmd);
  EXPECT_NE(touched.output.find("reused"), std::string::npos) << touched.output;

  test::write_raster(dem, spec, [](int c, int r) { return 20.0 + c + r; });  // changed content
  const auto third = test::run_skyrelay(cmd);
  ASSERT_EQ(third.exit_code, 0) << third.output;
  EXPECT_NE(third.output.find("rebuilt"), std::string::npos) << third.output;
  EXPECT_NE(third.output.find("differs"), std::string::npos) << third.output;
  const TerrainStack rebuilt = load_terrain_stack(out);
  EXPECT_NE(rebuilt.metadata.at("SKYRELAY_CACHE_KEY"), key);
  EXPECT_NEAR(rebuilt.elevation_at(0, 0), 20.0 + 1.5 + 1.5, 1e-4);

  const auto other_res = test::run_skyrelay(cmd + " --res 200");
  EXPECT_NE(other_res.output.find("rebuilt"), std::string::npos) << other_res.output;
  EXPECT_EQ(load_terrain_stack(out).grid.cols, 8);

  const auto info = test::run_skyrelay("terrain info " + q(out));
  ASSERT_EQ(info.exit_code, 0) << info.output;
  for (const char* s : {"8 x 8 cells of 200 m", "EPSG:2157", "open", "100.00 %", "elevation min", "dem.tif"})
    EXPECT_NE(info.output.find(s), std::string::npos) << s << "\n" << info.output;
}

TEST(TerrainCache, LibraryReportsReuseAndRebuildsOnOptionChange) {
  TinyWorld w;
  w.add_dem("dem.tif", RasterSpec{}, [](int c, int) { return 1.0 * c; });
  const fs::path out = w.dir / "t.tif";
  const PrepareResult a = prepare_terrain_cached(w.options, out);
  EXPECT_FALSE(a.reused);
  const PrepareResult b = prepare_terrain_cached(w.options, out);
  EXPECT_TRUE(b.reused);
  EXPECT_EQ(a.stack.content_hash(), b.stack.content_hash());
  w.options.attributions = {"extra"};
  const PrepareResult c = prepare_terrain_cached(w.options, out);
  EXPECT_FALSE(c.reused);
  EXPECT_NE(c.cache_key, a.cache_key);
  fs::remove(terrain_sidecar(out, ".png"));
  const PrepareResult d = prepare_terrain_cached(w.options, out);
  EXPECT_TRUE(d.reused) << "the GeoTIFF is reused";
  EXPECT_TRUE(fs::exists(terrain_sidecar(out, ".png"))) << "a missing PNG is rewritten: " << d.reason;
}

TEST(TerrainCache, AnOutputWhoseBandsWereEditedIsRebuilt) {
  // A stack edited in a GIS keeps its metadata, cache key included; its content hash no
  // longer matches, so it is rebuilt rather than reused.
  TinyWorld w;
  w.add_dem("dem.tif", RasterSpec{}, [](int c, int) { return 1.0 * c; });
  const fs::path out = w.dir / "t.tif";
  const PrepareResult built = prepare_terrain_cached(w.options, out);
  {
    GDALDataset* ds = GDALDataset::FromHandle(GDALOpen(out.c_str(), GA_Update));
    ASSERT_NE(ds, nullptr);
    float raised = 500.0f;
    ASSERT_EQ(ds->GetRasterBand(1)->RasterIO(GF_Write, 1, 1, 1, 1, &raised, 1, 1, GDT_Float32, 0, 0, nullptr), CE_None);
    GDALClose(ds);
  }
  const PrepareResult again = prepare_terrain_cached(w.options, out);
  EXPECT_FALSE(again.reused);
  EXPECT_NE(again.reason.find("its bands were changed after it was written"), std::string::npos) << again.reason;
  EXPECT_EQ(load_terrain_stack(out).content_hash(), built.stack.content_hash());
  EXPECT_TRUE(prepare_terrain_cached(w.options, out).reused) << "the rebuilt output is reused";
}

}  // namespace
}  // namespace skyrelay
