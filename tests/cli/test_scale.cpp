// `skyrelay coverage batch` and `skyrelay bench` through the real binary, on small
// synthetic terrain. No timing is asserted: only that the figures are there and the
// answers agree (mismatch counts 0).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "support/test_support.h"

namespace skyrelay::test {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;


/// terrain synth --cols 64 --rows 56: E 500000-525600, N 777600-800000.
fs::path small_terrain(const TempDir& dir) {
  const auto r = run_skyrelay("-q terrain synth --cols 64 --rows 56 --out " + (dir / "t.tif").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return dir / "t.tif";
}

TEST(BatchCli, WritesOneGeoTiffPerSiteAndAnIndexAndResumes) {
  TempDir dir;
  const fs::path t = small_terrain(dir);
  std::ofstream(dir / "sites.csv") << "name,e_m,n_m,agl_m,model\nn1,505000,795000,60,\nn2,515000,785000,100,constant\n";
  const std::string args = "--no-progress coverage batch --terrain " + t.string() + " --sites " +
                           (dir / "sites.csv").string() + " --radius-m 5000 --out " + (dir / "out").string();
  auto r = run_skyrelay(args);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("ETA"));
  EXPECT_THAT(r.output, HasSubstr("2 sites (2 computed, 0 kept)"));
  EXPECT_TRUE(fs::exists(dir / "out" / "n1.tif"));
  const std::string n2 = read_file_bytes(dir / "out" / "n2.tif");
  const std::string index = read_file_bytes(dir / "out" / "index.csv");
  EXPECT_THAT(index, HasSubstr("site,file,threshold_dbm,cells_in_radius,cells_at_or_above,seconds,status\nn1,n1.tif,"));
  EXPECT_THAT(index, HasSubstr("computed\nn2,n2.tif,"));

  // The same raster as `skyrelay coverage` for the same site.
  r = run_skyrelay("-q coverage --terrain " + t.string() + " --tx 515000,785000 --tx-agl 100 --model constant "
                   "--radius-m 5000 --out " + (dir / "single.tif").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto gdal = run_command("gdalinfo -stats -nomd " + (dir / "single.tif").string() + " | grep -i mean; " +
                                "gdalinfo -stats -nomd " + (dir / "out" / "n2.tif").string() + " | grep -i mean");
  std::istringstream lines(gdal.output);
  std::string a1, a2, b1, b2;
  std::getline(lines, a1), std::getline(lines, a2), std::getline(lines, b1), std::getline(lines, b2);
  EXPECT_FALSE(a1.empty()) << gdal.output;
  EXPECT_EQ(a1, b1);
  EXPECT_EQ(a2, b2);

  // Second run: both sites are kept, nothing is rewritten.
  r = run_skyrelay(args);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("2 sites (0 computed, 2 kept)"));
  EXPECT_EQ(read_file_bytes(dir / "out" / "n2.tif"), n2);
  // Another power changes the run's key: both are computed again.
  r = run_skyrelay(args + " --tx-power-dbm 30");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("2 sites (2 computed, 0 kept)"));
}

TEST(BatchCli, CoverageWithoutSubcommandStillNeedsItsOptions) {
  const auto r = run_skyrelay("--no-progress coverage --tx 1,2 --out /tmp/x.tif");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--terrain is required"));
}

TEST(BenchCli, PrintsOneTableAndTheSameFiguresAsJson) {
  TempDir dir;
  const fs::path t = small_terrain(dir);
  const auto r = run_skyrelay("--no-progress bench --terrain " + t.string() +
                              " --sites 2 --radius-m 6000 --repeats 1 --json " + (dir / "b.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* s : {"build,", "cores", "LOS rays (one ray per cell)", "LOS raster (horizon sweep)",
                        "RSSI raster, knife-edge", "RSSI raster, deygout", "RSSI raster, constant",
                        "RSSI raster, rma-av", "CS-FUB", "skipped"})
    EXPECT_THAT(r.output, HasSubstr(s));
  const auto j = nlohmann::json::parse(read_file_bytes(dir / "b.json"));
  EXPECT_GT(j["los_rays"]["rays"].get<long>(), 0);
  EXPECT_EQ(j["los_rays"]["mismatch"].get<long>(), 0);
  EXPECT_EQ(j["los_raster"]["sweep_vs_rays_mismatch"].get<long>(), 0);
  EXPECT_GT(j["los_raster"]["gdal_cells"].get<long>(), 0);
  EXPECT_EQ(j["rssi_raster"].size(), 4u);
  EXPECT_TRUE(j["csfub"]["skipped"].get<bool>());
  EXPECT_FALSE(j["machine"]["cpu"].get<std::string>().empty());
}

}  // namespace
}  // namespace skyrelay::test
