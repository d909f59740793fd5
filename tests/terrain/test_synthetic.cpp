// The seeded synthetic terrain generator.
#include <gtest/gtest.h>


#include "core/error.h"
#include "support/test_support.h"
#include "terrain/synthetic.h"

namespace skyrelay {
namespace {


TEST(SyntheticTerrain, SameSeedSameStackOtherSeedOtherStack) {
  const TerrainStack a = make_synthetic_terrain({.seed = 42});
  const TerrainStack b = make_synthetic_terrain({.seed = 42});
  const TerrainStack c = make_synthetic_terrain({.seed = 43});
  EXPECT_EQ(a.elevation_m, b.elevation_m);
  EXPECT_EQ(a.landcover, b.landcover);
  EXPECT_EQ(a.content_hash(), b.content_hash());
  EXPECT_NE(a.content_hash(), c.content_hash());
  EXPECT_NE(a.elevation_m, c.elevation_m);
}

TEST(SyntheticTerrain, HasHillsALakeAForestAndATown) {
  for (std::uint64_t seed : {1u, 2u, 7u, 1234u}) {
    SyntheticTerrainOptions o;
    o.seed = seed;
    o.cols = 120;
    o.rows = 90;
    const TerrainStack s = make_synthetic_terrain(o);
    ASSERT_EQ(s.grid.size(), 120u * 90u);
    std::array<int, kLandClassCount> count{};
    float lo = 1e9f, hi = -1e9f, lake_lo = 1e9f, lake_hi = -1e9f;
    for (std::size_t i = 0; i < s.grid.size(); ++i) {
      ++count[s.landcover[i]];
      lo = std::min(lo, s.elevation_m[i]);
      hi = std::max(hi, s.elevation_m[i]);
      if (s.landcover[i] == 0) lake_lo = std::min(lake_lo, s.elevation_m[i]), lake_hi = std::max(lake_hi, s.elevation_m[i]);
    }
    for (int c = 0; c < kLandClassCount; ++c) EXPECT_GT(count[c], 0) << "seed " << seed << " class " << c;
    EXPECT_NEAR(lo, o.base_m, 1e-3);
    EXPECT_NEAR(hi, o.base_m + o.relief_m, 1e-3);
    EXPECT_EQ(lake_lo, lake_hi) << "the lake is flat";
    for (const char* key : {"SKYRELAY_SYNTHETIC_LAKE", "SKYRELAY_SYNTHETIC_TOWN"}) {
      double e = 0, n = 0;
      ASSERT_EQ(std::sscanf(s.metadata.at(key).c_str(), "%lf,%lf", &e, &n), 2);
      const auto cell = s.grid.cell_from_itm(e, n);
      ASSERT_TRUE(cell.has_value()) << key;
      EXPECT_EQ(s.landclass_at(cell->col, cell->row),
                std::string(key).ends_with("LAKE") ? LandClass::kWater : LandClass::kBuiltUp);
    }
  }
}

TEST(SyntheticTerrain, TinyGridsWorkAndBadOptionsThrow) {
  const TerrainStack s = make_synthetic_terrain({.cols = 2, .rows = 2});
  EXPECT_EQ(s.grid.size(), 4u);
  EXPECT_THROW(make_synthetic_terrain({.cols = 1, .rows = 5}), InputError);
  EXPECT_THROW(make_synthetic_terrain({.cell_m = 0}), InputError);
}

TEST(SyntheticTerrain, CliWritesIdenticalBytesForTheSameSeed) {
  test::TempDir dir;
  for (const char* name : {"a.tif", "b.tif"}) {
    const auto r = test::run_skyrelay("-q terrain synth --seed 9 --cols 64 --rows 48 --out '" + (dir / name).string() + "'");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  const auto r = test::run_skyrelay("-q terrain synth --seed 10 --cols 64 --rows 48 --out '" + (dir / "c.tif").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(test::read_file_bytes(dir / "a.tif"), test::read_file_bytes(dir / "b.tif"));
  EXPECT_NE(test::read_file_bytes(dir / "a.tif"), test::read_file_bytes(dir / "c.tif"));
  const TerrainStack loaded = load_terrain_stack(dir / "a.tif");
  SyntheticTerrainOptions o;
  o.seed = 9;
  o.cols = 64;
  o.rows = 48;
  EXPECT_EQ(loaded.content_hash(), make_synthetic_terrain(o).content_hash());
}

}  // namespace
}  // namespace skyrelay
