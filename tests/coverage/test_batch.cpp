// Coverage batches: the sites CSV, resume by key, shards, and equality with single rasters.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "core/error.h"
#include "coverage/batch.h"
#include "raycast/los_scene.h"
#include "support/test_support.h"
#include "terrain/synthetic.h"

namespace skyrelay {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::MatchesRegex;

TerrainStack small_terrain() {
  SyntheticTerrainOptions o;
  o.cols = 48;
  o.rows = 40;
  return make_synthetic_terrain(o);  // west 500000, north 800000, 400 m cells
}

void write_text(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }


/// index.csv without its seconds column (the only column that is a timing).
std::string index_without_seconds(const fs::path& p) {
  std::istringstream in(test::read_file_bytes(p));
  std::string line, out;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
    cells.erase(cells.begin() + 5);
    for (std::size_t i = 0; i < cells.size(); ++i) out += (i ? "," : "") + cells[i];
    out += "\n";
  }
  return out;
}

const char* kSites =
    "name,e_m,n_m,agl_m,tx_power_dbm,model\n"
    "# a comment line\n"
    "hill,505000,795000,60,,\n"
    "\n"
    "valley,510000,790000,120,30,deygout\n"
    "edge,518900,784500,30,,constant\n";

CoverageBatchOptions small_options() {
  CoverageBatchOptions o;
  o.site_defaults.radius_m = 6'000.0;
  return o;
}

TEST(BatchSites, ReadsItmRowsWithOptionalColumns) {
  test::TempDir dir;
  const TerrainStack t = small_terrain();
  write_text(dir / "sites.csv", kSites);
  const auto sites = read_coverage_sites(dir / "sites.csv", t);
  ASSERT_EQ(sites.size(), 3u);
  EXPECT_EQ(sites[0].name, "hill");
  EXPECT_DOUBLE_EQ(sites[0].tx_itm.e_m, 505000.0);
  EXPECT_DOUBLE_EQ(sites[0].tx_agl_m, 60.0);
  EXPECT_FALSE(sites[0].tx_power_dbm);
  EXPECT_FALSE(sites[0].model);
  EXPECT_EQ(sites[0].line, 3);
  EXPECT_EQ(sites[1].line, 5);
  EXPECT_DOUBLE_EQ(*sites[1].tx_power_dbm, 30.0);
  EXPECT_EQ(*sites[1].model, ObstructionModel::kDeygout);
  const CoverageOptions o = batch_site_options(sites[1], small_options());
  EXPECT_DOUBLE_EQ(o.budget.tx_power_dbm, 30.0);
  EXPECT_EQ(o.model.model, ObstructionModel::kDeygout);
  EXPECT_DOUBLE_EQ(o.radius_m, 6'000.0);
  EXPECT_DOUBLE_EQ(o.tx_agl_m, 120.0);
}

TEST(BatchSites, ReadsLonLatInTheTerrainCrsAfterAByteOrderMark) {
  test::TempDir dir;
  const TerrainStack t = small_terrain();
  // 9.35 W, 53.88 N is ITM (511236.78, 793130.87) (PROJ, EPSG:4326 -> EPSG:2157). The file
  // starts with a UTF-8 byte order mark, as spreadsheets write "CSV UTF-8".
  write_text(dir / "sites.csv", "\xEF\xBB\xBFlon,lat,name,agl_m\n-9.35,53.88,a,50\n");
  const auto sites = read_coverage_sites(dir / "sites.csv", t);
  ASSERT_EQ(sites.size(), 1u);
  EXPECT_EQ(sites[0].name, "a");
  EXPECT_NEAR(sites[0].tx_itm.e_m, 511'236.78, 0.05);
  EXPECT_NEAR(sites[0].tx_itm.n_m, 793'130.87, 0.05);
}

struct BadSites {
  std::string text;
  std::string pattern;  ///< regex of the message after "<file>:"
};

class BatchSitesBad : public ::testing::TestWithParam<BadSites> {};

TEST_P(BatchSitesBad, OneLineNamingLineAndColumn) {
  test::TempDir dir;
  const TerrainStack t = small_terrain();
  write_text(dir / "sites.csv", GetParam().text);
  try {
    (void)read_coverage_sites(dir / "sites.csv", t);
    FAIL() << "no error for:\n" << GetParam().text;
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    EXPECT_THAT(m, HasSubstr("sites.csv:"));
    EXPECT_THAT(m, MatchesRegex(".*" + GetParam().pattern + ".*")) << m;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Rows, BatchSitesBad,
    ::testing::Values(
        BadSites{"name,e_m,n_m,agl_m\na,505000,795000,abc\n", "sites.csv:2: column 4 'agl_m': expected a decimal number, got 'abc'"},
        BadSites{"name,e_m,n_m,agl_m\na,505000,795000,0x1e\n", ":2: column 4 'agl_m': expected a decimal number, got '0x1e'"},
        BadSites{"name,e_m,n_m,agl_m\na,505000,795000,nan\n", ":2: column 4 'agl_m': expected a finite number"},
        BadSites{"name,e_m,n_m,agl_m\na,505000,795000,-3\n", ":2: column 4 'agl_m': expected a height >= 0 m"},
        BadSites{"name,e_m,n_m,agl_m\na,1,2,30\n", ":2: column 2 'e_m': site at \\(1, 2\\) lies outside the terrain"},
        BadSites{"name,lon,lat,agl_m\na,53.87,-9.37,30\n", ":2: column 2 'lon': site at lon, lat \\(53.87, -9.37\\), \\(.*\\) lies outside the terrain .* \\(are lon and lat swapped\\?\\)"},
        // Outside, but not swapped: no hint.
        BadSites{"name,lon,lat,agl_m\na,-6.26,53.35,30\n", ":2: column 2 'lon': site at lon, lat \\(-6.26, 53.35\\), \\(.*\\) lies outside the terrain \\(E 500000-519200, N 784000-800000\\)$"},
        // In the grid, but in its outermost half-cell, off the LOS mesh.
        BadSites{"name,e_m,n_m,agl_m\na,519100,792000,30\n", ":2: column 2 'e_m': site at \\(519100, 792000\\) lies within half a cell of the terrain's edge, outside the LOS mesh"},
        BadSites{"name,lon,lat,agl_m\na,-8,93.5,30\n", ":2: column 3 'lat': expected degrees in -90..90, got '93.5'"},
        BadSites{"name,lon,lat,agl_m\na,-188,53,30\n", ":2: column 2 'lon': expected degrees in -180..180, got '-188'"},
        BadSites{"name,e_m,n_m,agl_m\na,505000,795000,30\na,506000,795000,30\n", ":3: column 1 'name': site name 'a' given twice"},
        BadSites{"name,e_m,n_m,agl_m\na/b,505000,795000,30\n", ":2: column 1 'name': expected a file-name-safe"},
        BadSites{"name,e_m,n_m,agl_m\nindex,505000,795000,30\n", ":2: column 1 'name': 'index' is reserved for the batch's index.csv"},
        BadSites{"name,e_m,n_m,agl_m\n..,505000,795000,30\n", ":2: column 1 'name': '..' names a folder, not a file"},
        // "<name>.tif" fits a file name, "<name>.tif.tmp-<pid>" would not.
        BadSites{"name,e_m,n_m,agl_m\n" + std::string(245, 'n') + ",505000,795000,30\n",
                 ":2: column 1 'name': a name of 245 characters: expected at most 235 \\(the file name limit\\)"},
        BadSites{"name,e_m,n_m,agl_m,height\n", ":1: column 5 'height': unknown column"},
        BadSites{"name,e_m,agl_m\n", ":1: header lacks column 'n_m'"},
        BadSites{"name,e_m,n_m,lon,lat,agl_m\n", ":1: header gives both"},
        BadSites{"name,e_m,n_m,agl_m\na,505000,795000\n", ":2: 3 columns, the header \\(line 1\\) has 4"},
        BadSites{"name,e_m,n_m,agl_m,model\na,505000,795000,30,foo\n", ":2: column 5 'model': expected knife-edge"},
        BadSites{"name,e_m,n_m,agl_m\n", "holds no site"}));

TEST(BatchSites, MissingFileIsAnInputError) {
  const TerrainStack t = small_terrain();
  EXPECT_THROW((void)read_coverage_sites("/nonexistent/sites.csv", t), InputError);
}

TEST(Batch, EachSiteEqualsItsSingleRasterAndTheIndexCountsCells) {
  test::TempDir dir;
  const TerrainStack t = small_terrain();
  write_text(dir / "sites.csv", kSites);
  const auto sites = read_coverage_sites(dir / "sites.csv", t);
  const LosScene scene(t);
  const CoverageBatchOptions o = small_options();
  const auto results = run_coverage_batch(scene, sites, o, dir / "out");
  ASSERT_EQ(results.size(), 3u);
  for (std::size_t i = 0; i < sites.size(); ++i) {
    EXPECT_FALSE(results[i].reused);
    const CoverageOptions so = batch_site_options(sites[i], o);
    const LinkEvaluator links(scene, so.model);
    const CoverageRaster single = compute_coverage(links, so);
    const auto back = read_coverage_geotiff(dir / "out" / results[i].file, t.grid, "SKYRELAY_SITE");
    ASSERT_TRUE(back) << results[i].file;
    EXPECT_EQ(back->metadata_value, sites[i].name);
    long in_radius = 0, above = 0;
    for (std::size_t k = 0; k < single.rssi_dbm.size(); ++k) {
      if (std::isnan(single.rssi_dbm[k])) {
        EXPECT_TRUE(std::isnan(back->rssi_dbm[k]));
      } else {
        EXPECT_EQ(single.rssi_dbm[k], back->rssi_dbm[k]);
      }
      EXPECT_EQ(static_cast<float>(single.los[k]), back->los[k]);
      if (single.los[k] != 255) {
        ++in_radius;
        above += single.rssi_dbm[k] >= o.threshold_dbm;
      }
    }
    EXPECT_EQ(results[i].cells_in_radius, in_radius);
    EXPECT_EQ(results[i].cells_at_or_above, above);
    EXPECT_GT(in_radius, 0);
  }
}

TEST(Batch, RmaAvLimitsAndOtherBadSitesStopTheBatchBeforeAnySite) {
  // Every raster checks its options (RMa-AV's hard limits among them) before its first
  // cell; a batch checks every site before its first raster, so nothing is written.
  const TerrainStack t = small_terrain();
  const LosScene scene(t);
  const std::string head = "name,e_m,n_m,agl_m,tx_power_dbm,model\na,505000,795000,60,,\n";
  // (510200, 790200) is a cell centre: a site there at the receivers' height (2 m here)
  // stands on its own cell's receiver.
  CoverageBatchOptions batch = small_options();
  batch.site_defaults.rx_agl_m = 2.0;
  for (const auto& [row, message] : std::vector<std::pair<std::string, std::string>>{
           {"b,510000,790000,600,,rma-av\n", "site 'b' (line 3): RMa-AV: aerial terminal height 600 m AGL (the higher "
                                             "of transmitter and receiver) is outside 1.5-500 m"},
           {"b,510200,790200,2,,\n",
            "site 'b' (line 3): transmitter coincides with the receiver of cell (25, 24)"},
           {"b,510000,790000,60,1e39,\n", "site 'b' (line 3): transmit power 1e+39 dBm: expected a finite value in "
                                          "-50..90 dBm"},
           {"b,510000,790000,1e12,,\n", "site 'b' (line 3): transmitter height 1e+12 m AGL: expected a finite "
                                        "height in 0..10000 m"}}) {
    test::TempDir dir;
    write_text(dir / "sites.csv", head + row);
    try {
      (void)run_coverage_batch(scene, read_coverage_sites(dir / "sites.csv", t), batch, dir / "out");
      ADD_FAILURE() << "expected InputError for " << row;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(message));
    }
    EXPECT_FALSE(fs::exists(dir / "out")) << row;
  }
  // d_2D beyond 50 km: a 64 km square grid, the transmitter in a corner (159 cells of 400 m
  // from the far corner on both axes: 89,944 m).
  SyntheticTerrainOptions big;
  big.cols = big.rows = 160;
  const TerrainStack wide = make_synthetic_terrain(big);
  CoverageOptions o;
  o.tx_itm = wide.grid.itm_from_cell(0, 0);
  o.tx_agl_m = 100.0;
  o.model.model = ObstructionModel::kRmaAv;
  o.radius_m = std::numeric_limits<double>::infinity();
  try {
    validate_coverage_options(o, wide);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("RMa-AV: the raster reaches cells 89944 m from the transmitter, beyond the "
                                    "model's 50 km; pass a radius of at most 50000 m"));
  }
  o.radius_m = 50'000.0;
  EXPECT_NO_THROW(validate_coverage_options(o, wide));
}

TEST(Batch, ASiteWhoseOutputIsAFolderStopsTheBatchBeforeAnySite) {
  test::TempDir dir;
  const TerrainStack t = small_terrain();
  write_text(dir / "sites.csv", kSites);
  const LosScene scene(t);
  fs::create_directories(dir / "out" / "valley.tif");
  try {
    (void)run_coverage_batch(scene, read_coverage_sites(dir / "sites.csv", t), small_options(), dir / "out");
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("site 'valley' (line 5): "));
    EXPECT_THAT(e.what(), HasSubstr("valley.tif: output path is a directory"));
  }
  EXPECT_FALSE(fs::exists(dir / "out" / "hill.tif"));  // the site before it was not computed
}

TEST(Batch, ResumeKeepsValidSitesAndRecomputesChangedOrDamagedOnes) {
  test::TempDir dir;
  const TerrainStack t = small_terrain();
  write_text(dir / "sites.csv", kSites);
  auto sites = read_coverage_sites(dir / "sites.csv", t);
  const LosScene scene(t);
  CoverageBatchOptions o = small_options();
  const auto first = run_coverage_batch(scene, sites, o, dir / "out");
  const std::string hill = test::read_file_bytes(dir / "out" / "hill.tif");

  // A temporary file of a killed run that was rewriting a site: a rerun that keeps the
  // site removes it (the pid is above Linux's pid_max, so no process holds it).
  write_text(dir / "out" / "hill.tif.tmp-99999999", "half a tiff");
  auto again = run_coverage_batch(scene, sites, o, dir / "out");
  for (const auto& r : again) EXPECT_TRUE(r.reused) << r.name;
  EXPECT_FALSE(fs::exists(dir / "out" / "hill.tif.tmp-99999999"));
  for (std::size_t i = 0; i < again.size(); ++i) {
    EXPECT_EQ(again[i].cells_at_or_above, first[i].cells_at_or_above);
    EXPECT_EQ(again[i].cells_in_radius, first[i].cells_in_radius);
  }
  EXPECT_EQ(test::read_file_bytes(dir / "out" / "hill.tif"), hill);

  // A changed site parameter, a damaged file, and --force each recompute.
  sites[1].tx_agl_m = 90.0;
  write_text(dir / "out" / "edge.tif", "not a tiff");
  again = run_coverage_batch(scene, sites, o, dir / "out");
  EXPECT_TRUE(again[0].reused);
  EXPECT_FALSE(again[1].reused);
  EXPECT_FALSE(again[2].reused);
  EXPECT_EQ(again[2].cells_at_or_above, first[2].cells_at_or_above);
  o.force = true;
  again = run_coverage_batch(scene, sites, o, dir / "out");
  for (const auto& r : again) EXPECT_FALSE(r.reused) << r.name;
  EXPECT_EQ(test::read_file_bytes(dir / "out" / "hill.tif"), hill);
}

TEST(Batch, KeyChangesWithEveryParameter) {
  const TerrainStack t = small_terrain();
  const LosScene scene(t);
  LosOptions flat;
  flat.k_factor = std::numeric_limits<double>::infinity();
  const LosScene flat_scene(t, flat);
  CoverageOptions o;
  o.tx_itm = t.grid.centre();
  const std::string h = t.content_hash();
  const std::string k0 = batch_site_key(o, scene, h);
  EXPECT_EQ(k0, batch_site_key(o, scene, h));
  EXPECT_NE(k0, batch_site_key(o, flat_scene, h));
  EXPECT_NE(k0, batch_site_key(o, scene, h + "x"));
  auto changed = [&](auto edit) {
    CoverageOptions c = o;
    edit(c);
    return batch_site_key(c, scene, h);
  };
  EXPECT_NE(k0, changed([](CoverageOptions& c) { c.tx_itm.e_m += 1; }));
  EXPECT_NE(k0, changed([](CoverageOptions& c) { c.tx_agl_m += 1; }));
  EXPECT_NE(k0, changed([](CoverageOptions& c) { c.rx_agl_m += 1; }));
  EXPECT_NE(k0, changed([](CoverageOptions& c) { c.radius_m += 1; }));
  EXPECT_NE(k0, changed([](CoverageOptions& c) { c.budget.tx_power_dbm += 1; }));
  EXPECT_NE(k0, changed([](CoverageOptions& c) { c.budget.freq_ghz += 0.1; }));
  EXPECT_NE(k0, changed([](CoverageOptions& c) { c.model.model = ObstructionModel::kConstant; }));
  EXPECT_NE(k0, changed([](CoverageOptions& c) { c.model.landcover_at_ground = false; }));
  EXPECT_NE(k0, changed([](CoverageOptions& c) { c.model.landcover_loss.loss_db[2] += 1; }));
}

TEST(Batch, ShardsTogetherGiveTheSameFilesAndIndex) {
  test::TempDir dir;
  const TerrainStack t = small_terrain();
  write_text(dir / "sites.csv", kSites);
  const auto sites = read_coverage_sites(dir / "sites.csv", t);
  const LosScene scene(t);
  CoverageBatchOptions o = small_options();
  write_batch_index(run_coverage_batch(scene, sites, o, dir / "one"), o.threshold_dbm, dir / "one" / "index.csv");

  std::string bytes;
  o.shard_count = 2;
  for (int k : {1, 0}) {  // any order
    o.shard_index = k;
    const auto part = run_coverage_batch(scene, sites, o, dir / "two");
    EXPECT_EQ(part.size(), k == 0 ? 2u : 1u);
    bytes += encode_batch_results(part);
  }
  write_batch_index(decode_batch_results(bytes), o.threshold_dbm, dir / "two" / "index.csv");
  for (const char* f : {"hill.tif", "valley.tif", "edge.tif"})
    EXPECT_EQ(test::read_file_bytes(dir / "one" / f), test::read_file_bytes(dir / "two" / f)) << f;
  EXPECT_EQ(index_without_seconds(dir / "one" / "index.csv"), index_without_seconds(dir / "two" / "index.csv"));
  EXPECT_THAT(test::read_file_bytes(dir / "one" / "index.csv"),
              HasSubstr("site,file,threshold_dbm,cells_in_radius,cells_at_or_above,seconds,status\nhill,hill.tif,-90,"));
  o.shard_index = 2;
  EXPECT_THROW((void)run_coverage_batch(scene, sites, o, dir / "bad"), InputError);
}

TEST(Batch, ResultsRoundTripThroughBytes) {
  std::vector<BatchSiteResult> r(2);
  r[0] = {4, "a-1", "a-1.tif", 100, 42, 0.125, false};
  r[1] = {0, "b.x", "b.x.tif", 7, 0, 3.5e-5, true};
  const auto back = decode_batch_results(encode_batch_results(r));
  ASSERT_EQ(back.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(back[i].site, r[i].site);
    EXPECT_EQ(back[i].name, r[i].name);
    EXPECT_EQ(back[i].file, r[i].file);
    EXPECT_EQ(back[i].cells_in_radius, r[i].cells_in_radius);
    EXPECT_EQ(back[i].cells_at_or_above, r[i].cells_at_or_above);
    EXPECT_EQ(back[i].seconds, r[i].seconds);
    EXPECT_EQ(back[i].reused, r[i].reused);
  }
  EXPECT_THROW((void)decode_batch_results("garbage\n"), RunError);
}

}  // namespace
}  // namespace skyrelay
