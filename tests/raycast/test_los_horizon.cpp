// Analytic physics: the radio horizon over a flat sea and a knife-edge ridge.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <vector>

#include "raycast/los_scene.h"
#include "test_terrain.h"

namespace skyrelay {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Horizon distance of a terminal h_m above a smooth sphere of radius kR (m).
double horizon_m(double h_m, double k) { return std::sqrt(2.0 * k * kEarthRadius_m * h_m); }

class SeaHorizon : public ::testing::Test {
 protected:
  // 301 x 301 cells of 400 m (120 km) of sea at 0 m.
  static void SetUpTestSuite() { sea_ = new TerrainStack(test::make_flat(301, 301, 400.0, 0.0f)); }
  static void TearDownTestSuite() { delete sea_; sea_ = nullptr; }
  static TerrainStack* sea_;
};
TerrainStack* SeaHorizon::sea_ = nullptr;

// tx 100 m, rx 1.5 m, k = 4/3: the boundary lies at sqrt(2kR*100) + sqrt(2kR*1.5)
// = 46.27 km. Checked on the raster (every cell within one cell of the boundary
// may go either way; closer ones must be visible, farther ones blocked) and by bisection
// along 360 azimuths with single queries. Done from the grid centre and from a
// transmitter far off the frame centre, to show that one mesh serves every transmitter.
TEST_F(SeaHorizon, BoundaryAtAnalyticDistanceInEveryDirection) {
  const TerrainStack& t = *sea_;
  LosScene s(t);
  const double d_h = horizon_m(100.0, kStandardK) + horizon_m(1.5, kStandardK);
  ASSERT_NEAR(d_h, 46'266.0, 5.0);
  const double cell = t.grid.cell_m;
  for (const auto& [tc, tr] : {std::pair{150, 150}, std::pair{40, 60}}) {
    const Point3 tx = test::above_cell(t, tc, tr, 100.0);
    std::vector<std::uint8_t> out(t.grid.size());
    s.visible_raster(tx, 1.5, 60'000.0, out);
    int wrong = 0, n_vis = 0;
    for (int r = 0; r < t.grid.rows; ++r)
      for (int c = 0; c < t.grid.cols; ++c) {
        const Point2 p = t.grid.itm_from_cell(c, r);
        const double d = std::hypot(p.e_m - tx.e_m, p.n_m - tx.n_m);
        const auto v = out[t.grid.index(c, r)];
        if (d > 60'000.0) { wrong += v != 255; continue; }
        n_vis += v == 1;
        if (d < d_h - cell) wrong += v != 1;
        if (d > d_h + cell) wrong += v != 0;
      }
    EXPECT_EQ(wrong, 0) << "tx cell " << tc << "," << tr;
    EXPECT_GT(n_vis, 1000);
    // Bisection along azimuths that stay inside the grid for 60 km.
    double worst_m = 0.0;
    int n_az = 0;
    for (int az = 0; az < 360; ++az) {
      const double ce = std::cos(az * kPi / 180.0), sn = std::sin(az * kPi / 180.0);
      auto rx_at = [&](double d) { return Point3{tx.e_m + d * ce, tx.n_m + d * sn, 1.5}; };
      const Point3 far = rx_at(60'000.0);
      if (far.e_m < t.grid.west_m + cell || far.e_m > t.grid.east_m() - cell ||
          far.n_m < t.grid.south_m() + cell || far.n_m > t.grid.north_m - cell)
        continue;
      ++n_az;
      double lo = 1'000.0, hi = 60'000.0;
      ASSERT_TRUE(s.visible(tx, rx_at(lo)));
      ASSERT_FALSE(s.visible(tx, rx_at(hi)));
      while (hi - lo > 1.0) {
        const double mid = 0.5 * (lo + hi);
        (s.visible(tx, rx_at(mid)) ? lo : hi) = mid;
      }
      worst_m = std::max(worst_m, std::abs(lo - d_h));
      EXPECT_LT(std::abs(lo - d_h), cell) << "azimuth " << az;
    }
    EXPECT_GT(n_az, 50);
    std::printf("[ horizon ] tx cell (%d,%d): %d azimuths, worst |boundary - %.0f m| = %.1f m\n",
                tc, tr, n_az, d_h, worst_m);
  }
}

TEST_F(SeaHorizon, FlatEarthSeesEverythingWithinTheRadius) {
  const TerrainStack& t = *sea_;
  LosOptions o;
  o.k_factor = kInf;
  LosScene s(t, o);
  const Point3 tx = test::above_cell(t, 150, 150, 100.0);
  std::vector<std::uint8_t> out(t.grid.size());
  s.visible_raster(tx, 1.5, 60'000.0, out);
  int n_in = 0;
  for (int r = 0; r < t.grid.rows; ++r)
    for (int c = 0; c < t.grid.cols; ++c) {
      const Point2 p = t.grid.itm_from_cell(c, r);
      const bool in = std::hypot(p.e_m - tx.e_m, p.n_m - tx.n_m) <= 60'000.0;
      n_in += in;
      ASSERT_EQ(out[t.grid.index(c, r)], in ? 1 : 255) << c << "," << r;
    }
  EXPECT_GT(n_in, 70'000);
}

/// A single-column ridge of height H at distance n_ridge cells from the transmitter, on
/// flat ground at 0 m, with the profile along the grid line of row 1 (a line of shared
/// triangle edges). Returns per receiver column whether the raster calls it visible.
std::vector<int> ridge_profile(double cell_m, int cols, int ridge_col, float ridge_m,
                               double tx_m, double k) {
  std::vector<float> z(static_cast<std::size_t>(cols) * 3, 0.0f);
  for (int r = 0; r < 3; ++r) z[static_cast<std::size_t>(r) * cols + ridge_col] = ridge_m;
  TerrainStack t = test::make_stack(cols, 3, cell_m, z);
  LosOptions o;
  o.k_factor = k;
  LosScene s(t, o);
  std::vector<std::uint8_t> out(t.grid.size());
  s.visible_raster(test::above_cell(t, 1, 1, tx_m), 1.5, kInf, out);
  std::vector<int> vis(cols);
  for (int c = 0; c < cols; ++c) vis[c] = out[t.grid.index(c, 1)];
  return vis;
}

// Flat Earth. tx 400 m above column 1, ridge 200 m at column 21 (n_r = 20 cells away),
// receivers 1.5 m. Over the ridge the segment is at 400 - 398.5 * 20/n for a receiver n
// cells away, so it clears 200 m iff n > 20 * 398.5 / 200 = 39.85: the shadow covers
// n = 21..39 and the first visible receiver behind the ridge is n = 40 (column 41,
// clearance 0.75 m). Nothing else on the profile comes closer.
TEST(KnifeEdge, ShadowEndsWhereGeometrySaysFlatEarth) {
  const auto vis = ridge_profile(500.0, 120, 21, 200.0f, 400.0, kInf);
  const int first_visible_n = 40;  // by hand, above
  for (int c = 1; c < 120; ++c) {
    const int n = c - 1;
    const bool expect = n <= 20 || n >= first_visible_n;
    EXPECT_EQ(vis[c], expect ? 1 : 0) << "receiver column " << c;
  }
}

// Same with k = 4/3, 500 m cells. The chord bulge at the ridge, s(1-s)d^2/(2kR) with
// s = 20/n and d = 500 n m, adds 0.294302 (n - 20) m, so the clearance over the ridge is
// 200 - 7970/n - 0.294302 (n - 20): -5.89 m at n = 40, -0.57 m at n = 41, +3.77 m at
// n = 42. The shadow grows by two cells: first visible n = 42. Flat ground beyond stays
// well clear up to n = 118 (59 km, inside the 87 km radio horizon).
TEST(KnifeEdge, ShadowEndsWhereGeometrySaysWithCurvature) {
  const auto vis = ridge_profile(500.0, 120, 21, 200.0f, 400.0, kStandardK);
  const int first_visible_n = 42;  // by hand, above
  for (int c = 1; c < 120; ++c) {
    const int n = c - 1;
    const bool expect = n <= 20 || n >= first_visible_n;
    EXPECT_EQ(vis[c], expect ? 1 : 0) << "receiver column " << c;
  }
  // The closed form agrees with the constants above.
  auto clearance = [](int n) {
    const double s = 20.0 / n, d = 500.0 * n;
    return 400.0 + (1.5 - 400.0) * s - 200.0 - s * (1 - s) * d * d / (2 * kStandardK * kEarthRadius_m);
  };
  EXPECT_LT(clearance(41), -0.5);
  EXPECT_GT(clearance(42), 3.5);
}

// The transmitter below the ridge top: everything behind the ridge is in shadow, and
// the ridge's own cell (receiver on top of it) is visible.
TEST(KnifeEdge, LowTransmitterShadowsEverythingBehind) {
  const auto vis = ridge_profile(100.0, 60, 21, 50.0f, 10.0, kInf);
  for (int c = 1; c < 60; ++c) EXPECT_EQ(vis[c], c <= 21 ? 1 : 0) << c;
}

}  // namespace
}  // namespace skyrelay
