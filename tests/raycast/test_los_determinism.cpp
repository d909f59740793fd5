// Results that must not depend on scheduling (thread count, work stealing), and the
// per-call Embree error state.
#include <gtest/gtest.h>

#include <embree3/rtcore.h>

#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "core/error.h"
#include "raycast/embree_check.h"
#include "raycast/los_scene.h"
#include "terrain/synthetic.h"
#include "test_terrain.h"

namespace skyrelay {
namespace {

TerrainStack synthetic_hills() {
  SyntheticTerrainOptions o;
  o.cols = 320;
  o.rows = 260;
  o.seed = 5;
  return make_synthetic_terrain(o);
}

// The raster on 1 thread equals the raster on 2 threads (and on the default pool) byte
// for byte, with curvature on (k = 4/3). Repeated, so that different work-stealing
// patterns on 2 threads get a chance to show.
TEST(LosDeterminism, RasterIdenticalOnOneAndTwoThreads) {
  const TerrainStack t = synthetic_hills();
  LosOptions o1, o2, o0;
  o1.threads = 1;
  o2.threads = 2;
  ASSERT_EQ(o1.k_factor, kStandardK);  // curvature on
  const LosScene s1(t, o1), s2(t, o2), s0(t, o0);
  const Point3 tx = test::above_cell(t, 170, 120, 90.0);
  const double radius_m = 60'000.0;
  std::vector<std::uint8_t> ref(t.grid.size()), out(t.grid.size());
  s1.visible_raster(tx, 1.5, radius_m, ref);
  long visible = 0, blocked = 0;
  for (auto v : ref) {
    visible += v == 1;
    blocked += v == 0;
  }
  EXPECT_GT(visible, 2000);  // both outcomes occur
  EXPECT_GT(blocked, 2000);
  for (int rep = 0; rep < 5; ++rep) {
    s2.visible_raster(tx, 1.5, radius_m, out);
    ASSERT_EQ(out, ref) << "2 threads, repeat " << rep;
  }
  s0.visible_raster(tx, 1.5, radius_m, out);
  EXPECT_EQ(out, ref) << "default thread count";
}

// An Embree error fails the check that follows it, and only that one: the error state
// is read and cleared per check, so later calls on the same device are not poisoned.
TEST(EmbreeErrorCheck, ErrorFailsOneCheckOnly) {
  RTCDevice device = rtcNewDevice(nullptr);
  ASSERT_NE(device, nullptr);
  raycast_detail::EmbreeErrorCheck errors;
  errors.install(device);
  EXPECT_NO_THROW(errors.check("clean start"));

  EXPECT_EQ(rtcNewGeometry(device, static_cast<RTCGeometryType>(12345)), nullptr);
  try {
    errors.check("bad geometry");
    ADD_FAILURE() << "expected RunError";
  } catch (const RunError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad geometry"), std::string::npos) << what;
    EXPECT_NE(what.find("RTC_ERROR_"), std::string::npos) << what;          // the code
    EXPECT_NE(what.find("invalid geometry type"), std::string::npos) << what;  // its message
  }
  EXPECT_NO_THROW(errors.check("after the error"));

  RTCScene scene = rtcNewScene(device);
  EXPECT_NE(scene, nullptr);
  EXPECT_NO_THROW(errors.check("rtcNewScene after an error"));
  rtcReleaseScene(scene);
  rtcReleaseDevice(device);
}

// Embree's error code is per thread: an error on one thread is reported by the check
// on that thread, not by a check on another.
TEST(EmbreeErrorCheck, ErrorsArePerThread) {
  RTCDevice device = rtcNewDevice(nullptr);
  ASSERT_NE(device, nullptr);
  raycast_detail::EmbreeErrorCheck errors;
  errors.install(device);
  bool other_threw = false, other_clean_after = false;
  std::thread worker([&] {
    (void)rtcNewGeometry(device, static_cast<RTCGeometryType>(12345));
    try {
      errors.check("worker");
    } catch (const RunError&) {
      other_threw = true;
    }
    try {
      errors.check("worker again");
      other_clean_after = true;
    } catch (const RunError&) {
    }
  });
  worker.join();
  EXPECT_TRUE(other_threw);
  EXPECT_TRUE(other_clean_after);
  EXPECT_NO_THROW(errors.check("main thread"));
  rtcReleaseDevice(device);
}

}  // namespace
}  // namespace skyrelay
