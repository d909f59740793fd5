// Reproducible outputs of the terrain stage: a stack reloaded from disk equals the one
// built (metadata included), outputs do not depend on where the inputs live, the cache
// distrusts sidecars left by another run, truncated files are reported as such, and the
// shared CRS helpers.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "core/error.h"
#include "raster_fixtures.h"
#include "terrain/crs.h"
#include "terrain/prepare.h"
#include "terrain/synthetic.h"

namespace skyrelay {
namespace {
namespace fs = std::filesystem;
using test::RasterSpec;
using test::TinyWorld;


void write_bytes(const fs::path& p, const std::string& bytes) { test::write_file_text(p, bytes); }

double dem_value(int c, int r) { return 5.0 + 2 * c + r; }

/// The InputError message of f(), or "" (with a test failure) if it throws none.
template <class F>
std::string input_error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an InputError";
  return "";
}

TEST(TerrainStackMetadata, BuiltAndReloadedStacksAreEqual) {
  TinyWorld w;
  w.add_dem("dem.tif", RasterSpec{}, dem_value);
  w.options.attributions = {"Survey \xC2\xA9 2024 \xE2\x80\x94 CC-BY"};
  const TerrainStack built = prepare_terrain(w.options);
  write_terrain_stack(built, w.dir / "s.tif");
  const TerrainStack loaded = load_terrain_stack(w.dir / "s.tif");
  EXPECT_EQ(loaded.metadata, built.metadata);
  EXPECT_EQ(loaded.source_names, built.source_names);
  EXPECT_EQ(loaded.metadata.count("AREA_OR_POINT"), 0u) << "GDAL's own items are not provenance";
  EXPECT_EQ(loaded.metadata.count("SKYRELAY_DEM_SOURCE_0"), 0u) << "held by source_names";

  const TerrainStack synth = make_synthetic_terrain({.cols = 20, .rows = 10, .seed = 9});
  write_terrain_stack(synth, w.dir / "synth.tif");
  const TerrainStack synth_loaded = load_terrain_stack(w.dir / "synth.tif");
  EXPECT_EQ(synth_loaded.metadata, synth.metadata);
  EXPECT_EQ(synth_loaded.source_names, synth.source_names);
}

TEST(TerrainStackMetadata, CacheMissAndCacheHitGiveTheSameStack) {
  TinyWorld w;
  w.add_dem("dem.tif", RasterSpec{}, dem_value);
  const fs::path out = w.dir / "t.tif";
  const PrepareResult miss = prepare_terrain_cached(w.options, out);
  const PrepareResult hit = prepare_terrain_cached(w.options, out);
  ASSERT_FALSE(miss.reused);
  ASSERT_TRUE(hit.reused);
  EXPECT_EQ(hit.stack.metadata, miss.stack.metadata);
  EXPECT_EQ(hit.stack.source_names, miss.stack.source_names);
  EXPECT_EQ(hit.stack.content_hash(), miss.stack.content_hash());
}

TEST(TerrainStackMetadata, SameDataAtAnotherPathGivesIdenticalBytes) {
  TinyWorld w;
  w.add_dem("dem.tif", RasterSpec{}, dem_value);
  fs::create_directories(w.dir / "a");
  prepare_terrain_cached(w.options, w.dir / "a" / "terrain.tif");

  // The same files, copied elsewhere under the same names.
  const fs::path moved = w.dir / "elsewhere" / "deeper";
  fs::create_directories(moved);
  PrepareOptions o = w.options;
  const auto copy = [&](const fs::path& p) {
    fs::copy_file(p, moved / p.filename());
    return moved / p.filename();
  };
  for (auto& d : o.dems) d = copy(d);
  o.landcover = copy(*o.landcover);
  o.landmask = copy(*o.landmask);
  o.class_table = copy(*o.class_table);
  fs::create_directories(w.dir / "b");
  const PrepareResult b = prepare_terrain_cached(o, w.dir / "b" / "terrain.tif");
  ASSERT_FALSE(b.reused);

  for (const char* ext : {".tif", ".json", ".png"}) {
    const std::string name = std::string("terrain") + ext;
    EXPECT_EQ(test::read_file_bytes(w.dir / "a" / name), test::read_file_bytes(w.dir / "b" / name)) << name;
  }
  for (const auto& [key, value] : b.stack.metadata) {
    EXPECT_EQ(value.find(w.dir.path().string()), std::string::npos) << key << " = " << value;
  }
  EXPECT_EQ(b.stack.metadata.at("SKYRELAY_DEM_0_FILE"), "dem.tif");
  EXPECT_EQ(b.stack.metadata.at("SKYRELAY_LANDCOVER_FILE"), "lc.tif");
  EXPECT_EQ(b.stack.metadata.at("SKYRELAY_LANDMASK_FILE"), "mask.tif");
  EXPECT_EQ(b.stack.metadata.at("SKYRELAY_CLASS_TABLE_FILE"), "clc_to_class.csv");
}

TEST(TerrainCache, SidecarsLeftByAnotherRunAreRewritten) {
  TinyWorld w;
  w.add_dem("dem.tif", RasterSpec{}, dem_value);
  const fs::path out = w.dir / "t.tif", png = terrain_sidecar(out, ".png"), json = terrain_sidecar(out, ".json");
  const PrepareResult a = prepare_terrain_cached(w.options, out);
  const std::string png_a = test::read_file_bytes(png), json_a = test::read_file_bytes(json), tif_a = test::read_file_bytes(out);

  // Run B (another extent) built elsewhere: its PNG and JSON differ from A's.
  PrepareOptions ob = w.options;
  ob.east_m = 601200;
  const fs::path out_b = w.dir / "b.tif";
  const PrepareResult b = prepare_terrain_cached(ob, out_b);
  ASSERT_NE(b.cache_key, a.cache_key);
  const std::string png_b = test::read_file_bytes(terrain_sidecar(out_b, ".png"));
  const std::string json_b = test::read_file_bytes(terrain_sidecar(out_b, ".json"));
  ASSERT_NE(png_b, png_a);

  // B killed after its PNG and JSON, before its GeoTIFF: A's GeoTIFF with B's sidecars.
  write_bytes(png, png_b);
  write_bytes(json, json_b);
  const PrepareResult both = prepare_terrain_cached(w.options, out);
  EXPECT_TRUE(both.reused) << "the GeoTIFF itself is A's";
  EXPECT_NE(both.reason.find("rewritten"), std::string::npos) << both.reason;
  EXPECT_EQ(test::read_file_bytes(png), png_a);
  EXPECT_EQ(test::read_file_bytes(json), json_a) << "rewritten sidecars equal those of a fresh build";
  EXPECT_EQ(test::read_file_bytes(out), tif_a);

  // B killed after its PNG only: the PNG is newer than A's JSON.
  write_bytes(png, png_b);
  fs::last_write_time(png, fs::last_write_time(json) + std::chrono::seconds(2));
  const PrepareResult png_only = prepare_terrain_cached(w.options, out);
  EXPECT_TRUE(png_only.reused);
  EXPECT_NE(png_only.reason.find("PNG is newer"), std::string::npos) << png_only.reason;
  EXPECT_EQ(test::read_file_bytes(png), png_a);

  // A consistent set is left untouched.
  const auto json_time = fs::last_write_time(json);
  const PrepareResult clean = prepare_terrain_cached(w.options, out);
  EXPECT_TRUE(clean.reused);
  EXPECT_EQ(clean.reason.find("rewritten"), std::string::npos) << clean.reason;
  EXPECT_EQ(fs::last_write_time(json), json_time);

  // A missing or unparsable JSON is rewritten too.
  write_bytes(json, "{ not json");
  EXPECT_TRUE(prepare_terrain_cached(w.options, out).reused);
  EXPECT_EQ(test::read_file_bytes(json), json_a);
}

/// Writes a synthetic stack and returns its bytes.
std::string full_stack_bytes(const fs::path& path) {
  write_terrain_stack(make_synthetic_terrain({.cols = 300, .rows = 300, .seed = 5}), path);
  return test::read_file_bytes(path);
}

TEST(TerrainTruncated, CutShortStacksAndDemsAreReportedAsTruncated) {
  test::TempDir dir;
  const std::string bytes = full_stack_bytes(dir / "full.tif");
  for (std::size_t size : {std::size_t{600}, std::size_t{5000}, bytes.size() / 2, bytes.size() - 10}) {
    const fs::path cut = dir / ("cut_" + std::to_string(size) + ".tif");
    write_bytes(cut, bytes.substr(0, size));
    const std::string m = input_error_of([&] { (void)load_terrain_stack(cut); });
    EXPECT_NE(m.find(cut.string()), std::string::npos) << m;
    EXPECT_NE(m.find("truncated or corrupt"), std::string::npos) << size << ": " << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }

  // The same as a DEM input of prepare.
  TinyWorld w;
  w.add_dem("dem.tif", RasterSpec{}, dem_value);
  const std::string dem = test::read_file_bytes(w.options.dems[0]);
  write_bytes(w.dir / "truncated.tif", dem.substr(0, 600));
  w.options.dems = {w.dir / "truncated.tif"};
  const std::string m = input_error_of([&] { (void)prepare_terrain(w.options); });
  EXPECT_NE(m.find("truncated.tif: truncated or corrupt"), std::string::npos) << m;
}

TEST(TerrainTruncated, UnreadablePixelsNameTheFile) {
  test::TempDir dir;
  std::string bytes = full_stack_bytes(dir / "full.tif");
  // Overwrite the first stored tile of band 1 with garbage: the directory is intact,
  // but its pixels no longer decode.
  std::size_t offset = 0, size = 0;
  {
    GDALDataset* ds = GDALDataset::Open((dir / "full.tif").c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY);
    ASSERT_TRUE(ds);
    const char* off = ds->GetRasterBand(1)->GetMetadataItem("BLOCK_OFFSET_0_0", "TIFF");
    const char* len = ds->GetRasterBand(1)->GetMetadataItem("BLOCK_SIZE_0_0", "TIFF");
    if (off && len) offset = std::stoull(off), size = std::stoull(len);
    GDALClose(ds);
  }
  ASSERT_GT(size, 16u);
  for (std::size_t i = 0; i < size; ++i) bytes[offset + i] = static_cast<char>(0xA5 ^ (i * 37));
  write_bytes(dir / "garbled.tif", bytes);
  const std::string m = input_error_of([&] { (void)load_terrain_stack(dir / "garbled.tif"); });
  EXPECT_NE(m.find((dir / "garbled.tif").string()), std::string::npos) << m;
  EXPECT_NE(m.find("cannot read pixels"), std::string::npos) << m;
  EXPECT_NE(m.find("truncated or corrupt"), std::string::npos) << m;
}

TEST(TerrainCrs, TransformForAStackUsesItsWktOrEpsg) {
  const TerrainStack s = make_synthetic_terrain({.cols = 4, .rows = 4});
  const Point2 itm = itm_from_wgs84(-7.5, 53.2);
  const Wgs84Transform t = Wgs84Transform::for_stack(s);
  EXPECT_NEAR(t.forward(-7.5, 53.2).e_m, itm.e_m, 1e-6);
  EXPECT_NEAR(t.forward(-7.5, 53.2).n_m, itm.n_m, 1e-6);

  TerrainStack by_code = s;
  by_code.crs_wkt.clear();
  by_code.epsg = 32629;  // UTM 29N: a different projection, so the code is really used
  Wgs84Transform u = wgs84_transform_for(by_code);
  EXPECT_NEAR(u.forward(-9.0, 53.0).e_m, 500000.0, 1e-6) << "-9 deg is the UTM 29 central meridian";
  Wgs84Transform moved = std::move(u);
  EXPECT_NEAR(moved.inverse(500000.0, 5873000.0).e_m, -9.0, 1e-9);

  TerrainStack none = s;
  none.crs_wkt.clear();
  none.epsg = 0;
  EXPECT_THROW((void)Wgs84Transform::for_stack(none), InputError);
}

}  // namespace
}  // namespace skyrelay
