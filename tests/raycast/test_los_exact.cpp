// Exact answers on tiny hand-built grids, edge cases and bad input.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "core/error.h"
#include "raycast/los_scene.h"
#include "reference_los.h"
#include "test_terrain.h"

namespace skyrelay {
namespace {

using test::above_cell;
using test::make_flat;
using test::make_stack;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

LosOptions flat_earth() {
  LosOptions o;
  o.k_factor = kInf;
  return o;
}

/// Point at vertex coordinates (u, v) = (col_f - 0.5, row_f - 0.5) of the grid.
Point3 at_uv(const TerrainStack& t, double u, double v, double z_m) {
  return {t.grid.west_m + (u + 0.5) * t.grid.cell_m, t.grid.north_m - (v + 0.5) * t.grid.cell_m, z_m};
}

std::vector<std::uint8_t> raster(const LosScene& s, const Point3& tx, double rx_agl_m, double radius_m) {
  std::vector<std::uint8_t> out(s.terrain().grid.size());
  s.visible_raster(tx, rx_agl_m, radius_m, out);
  return out;
}

// 3x3, a 100 m peak on the centre vertex, 0 m elsewhere; tx 10 m above the NW corner,
// receivers 1 m above each vertex. Worked by hand (see the header of reference_los.h for
// the surface): the paths to (2,1) and (1,2) cross the peak's flanks at 50 m where the
// segment is at 5.5 m; the path to (2,2) crosses the peak itself.
TEST(LosExact, CentralPeak3x3) {
  TerrainStack t = make_stack(3, 3, 100.0, {0, 0, 0, 0, 100, 0, 0, 0, 0});
  LosScene s(t, flat_earth());
  const std::vector<std::uint8_t> expected = {1, 1, 1,
                                              1, 1, 0,
                                              1, 0, 0};
  EXPECT_EQ(raster(s, above_cell(t, 0, 0, 10.0), 1.0, 1e9), expected);
  // High enough above the peak, everything is visible.
  EXPECT_EQ(raster(s, above_cell(t, 0, 0, 1000.0), 1.0, 1e9), std::vector<std::uint8_t>(9, 1));
}

// The quad is split along its NW-SE diagonal: with only the SE vertex raised to 100 m the
// surface at the quad centre is 50 m, so a segment at 40 m along the other diagonal
// (NE to SW) is blocked, and one at 60 m is clear. With the other split it would be clear.
TEST(LosExact, QuadSplitAlongNorthWestSouthEastDiagonal) {
  TerrainStack t = make_stack(2, 2, 100.0, {0, 0, 0, 100});
  LosScene s(t, flat_earth());
  EXPECT_FALSE(s.visible(at_uv(t, 1, 0, 40), at_uv(t, 0, 1, 40)));
  EXPECT_TRUE(s.visible(at_uv(t, 1, 0, 60), at_uv(t, 0, 1, 60)));
  // Raising the NE vertex instead leaves the NW-SE diagonal at 0 m, so a segment 1 m
  // above it is clear (with the other split it would cross a 50 m ridge there).
  TerrainStack t2 = make_stack(2, 2, 100.0, {0, 100, 0, 0});
  LosScene s2(t2, flat_earth());
  EXPECT_TRUE(s2.visible(at_uv(t2, 0, 0, 1), at_uv(t2, 1, 1, 1)));
}

// 5x5, a 50 m wall along the middle column: the wall's top is seen from the west, the
// two columns behind it are not (the segment is at <= 5.5 m where it crosses the wall).
TEST(LosExact, Wall5x5) {
  std::vector<float> z(25, 0.0f);
  for (int r = 0; r < 5; ++r) z[r * 5 + 2] = 50.0f;
  TerrainStack t = make_stack(5, 5, 100.0, z);
  LosScene s(t, flat_earth());
  std::vector<std::uint8_t> expected;
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 5; ++c) expected.push_back(c <= 2 ? 1 : 0);
  EXPECT_EQ(raster(s, above_cell(t, 0, 2, 10.0), 1.0, 1e9), expected);
}

TEST(LosExact, RasterRadiusAndOutsideValue) {
  TerrainStack t = make_flat(9, 9, 100.0, 0.0f);
  LosScene s(t, flat_earth());
  const Point3 tx = above_cell(t, 4, 4, 10.0);
  // Radius 0: only the transmitter's own cell (a vertical segment) is computed.
  auto r0 = raster(s, tx, 1.5, 0.0);
  for (std::size_t i = 0; i < r0.size(); ++i) EXPECT_EQ(r0[i], i == t.grid.index(4, 4) ? 1 : 255);
  // Radius 150 m: the 3x3 block around it plus nothing at sqrt(2)*100 > ... check by distance.
  auto r1 = raster(s, tx, 1.5, 150.0);
  for (int r = 0; r < 9; ++r)
    for (int c = 0; c < 9; ++c) {
      const double d = std::hypot((c - 4) * 100.0, (r - 4) * 100.0);
      EXPECT_EQ(r1[t.grid.index(c, r)], d <= 150.0 ? 1 : 255) << c << "," << r;
    }
  // A transmitter whose disc misses the grid entirely: all 255.
  auto r2 = raster(s, {tx.e_m + 1e5, tx.n_m, 10.0}, 1.5, 1000.0);
  EXPECT_EQ(r2, std::vector<std::uint8_t>(81, 255));
}

// Segments that cross the surface exactly through a vertex or the middle of a shared
// edge (the cases a non-robust traversal can leak through), on a flat 5x5 at 0 m.
TEST(LosExact, CrossingsThroughSharedVerticesAndEdges) {
  TerrainStack t = make_flat(5, 5, 100.0, 0.0f);
  LosScene s(t, flat_earth());
  struct Case { double u0, v0, z0, u1, v1, z1; };
  const std::array<Case, 7> blocked = {{
      {1, 1, 1, 3, 3, -1},      // through vertex (2,2) along the diagonal
      {1, 2, 1, 3, 2, -1},      // through vertex (2,2) along a grid line
      {1, 2, 1, 2, 2, -1},      // mid-edge of a horizontal edge
      {2, 1, 1, 2, 2, -1},      // mid-edge of a vertical edge
      {1, 1, 1, 2, 2, -1},      // mid-point of a diagonal edge
      {2, 2, 1, 2, 2, -1},      // vertical, straight through a vertex
      {1.5, 1.5, 1, 1.5, 1.5, -1},  // vertical, through a diagonal edge
  }};
  for (const Case& c : blocked) {
    EXPECT_FALSE(s.visible(at_uv(t, c.u0, c.v0, c.z0), at_uv(t, c.u1, c.v1, c.z1)))
        << c.u0 << "," << c.v0 << " -> " << c.u1 << "," << c.v1;
    EXPECT_FALSE(s.visible(at_uv(t, c.u1, c.v1, c.z1), at_uv(t, c.u0, c.v0, c.z0)));
  }
  // Just above shared edges and the diagonal: clear.
  EXPECT_TRUE(s.visible(at_uv(t, 0, 2, 0.5), at_uv(t, 4, 2, 0.5)));
  EXPECT_TRUE(s.visible(at_uv(t, 0, 0, 0.5), at_uv(t, 4, 4, 0.5)));
  EXPECT_TRUE(s.visible(at_uv(t, 2, 0, 0.5), at_uv(t, 2, 4, 0.5)));
}

// A terminal standing exactly on a vertex (0 m AGL) sees a raised one: the end epsilon
// keeps it from hitting its own ground triangles.
TEST(LosExact, TerminalExactlyOnVertex) {
  TerrainStack t = make_flat(5, 5, 100.0, 20.0f);
  LosScene s(t, flat_earth());
  const Point3 ground = above_cell(t, 2, 2, 0.0);
  for (int c = 0; c < 5; ++c)
    for (int r = 0; r < 5; ++r) {
      if (c == 2 && r == 2) continue;
      const Point3 up = above_cell(t, c, r, 5.0);
      EXPECT_TRUE(s.visible(ground, up)) << c << "," << r;
      EXPECT_TRUE(s.visible(up, ground)) << c << "," << r;
    }
  // With curvature as well (its drop applies to the terminal and the vertex alike).
  LosScene sc(t);
  EXPECT_TRUE(sc.visible(ground, above_cell(t, 4, 4, 5.0)));
}

TEST(LosExact, ZeroLengthSegmentIsVisible) {
  TerrainStack t = make_flat(5, 5, 100.0, 0.0f);
  LosScene s(t);
  const Point3 p = above_cell(t, 2, 2, 1.0);
  EXPECT_TRUE(s.visible(p, p));
  const Point3 under = above_cell(t, 2, 2, -10.0);
  EXPECT_TRUE(s.visible(under, under));  // nothing is left once shrunk by eps at both ends
  // In a batch, mixed with a blocked one.
  std::vector<Segment> segs = {{p, p}, {at_uv(t, 1, 1, 1), at_uv(t, 3, 3, -1)}, {p, p}};
  std::vector<std::uint8_t> out(3, 7);
  s.visible_batch(segs, out);
  EXPECT_EQ(out, (std::vector<std::uint8_t>{1, 0, 1}));
}

// Points outside the grid are allowed: the mesh covers the hull of the cell centres
// and a segment meets terrain only where it passes over that hull.
TEST(LosExact, PointsOutsideTheGrid) {
  std::vector<float> z(25, 0.0f);
  z[12] = 100.0f;  // peak at the centre vertex
  TerrainStack t = make_stack(5, 5, 100.0, z);
  LosScene s(t, flat_earth());
  // Both outside, segment crossing the peak: blocked.
  EXPECT_FALSE(s.visible(at_uv(t, -10, 2, 10), at_uv(t, 14, 2, 10)));
  // Both outside, passing over the peak: clear.
  EXPECT_TRUE(s.visible(at_uv(t, -10, 2, 150), at_uv(t, 14, 2, 150)));
  // Both outside, segment not over the grid at all, even below sea level.
  EXPECT_TRUE(s.visible(at_uv(t, -10, -10, -50), at_uv(t, -10, 14, -50)));
  // One inside, one outside, through the peak.
  EXPECT_FALSE(s.visible(above_cell(t, 0, 2, 10), at_uv(t, 20, 2, 10)));
  // Between the last vertex and the grid edge there is no surface (beyond the hull).
  EXPECT_TRUE(s.visible(at_uv(t, 4.3, -1, -5), at_uv(t, 4.3, 5, -5)));
}

TEST(LosExact, BatchMatchesSingleQueriesAndThreadCounts) {
  TerrainStack t = test::make_hills(7, 120, 100);
  LosScene s(t);
  LosOptions one;
  one.threads = 1;
  LosScene s1(t, one);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ue(t.grid.west_m, t.grid.east_m());
  std::uniform_real_distribution<double> un(t.grid.south_m(), t.grid.north_m);
  std::uniform_real_distribution<double> uz(0.0, 400.0);
  std::vector<Segment> segs(3000);
  for (auto& sg : segs) sg = {{ue(rng), un(rng), uz(rng)}, {ue(rng), un(rng), uz(rng)}};
  std::vector<std::uint8_t> out(segs.size()), out1(segs.size());
  s.visible_batch(segs, out);
  s1.visible_batch(segs, out1);
  int n_visible = 0;
  for (std::size_t i = 0; i < segs.size(); ++i) {
    ASSERT_EQ(out[i], s.visible(segs[i].a, segs[i].b) ? 1 : 0) << i;
    n_visible += out[i];
  }
  EXPECT_EQ(out, out1);
  EXPECT_GT(n_visible, 300);  // the mix holds both outcomes
  EXPECT_LT(n_visible, 2700);
}

TEST(LosExact, RasterMatchesSingleQueries) {
  TerrainStack t = test::make_hills(3, 90, 70);
  LosScene s(t);
  const Point3 tx = above_cell(t, 50, 30, 40.0);
  auto out = raster(s, tx, 1.5, 12'000.0);
  int inside = 0;
  for (int r = 0; r < t.grid.rows; ++r)
    for (int c = 0; c < t.grid.cols; ++c) {
      const auto v = out[t.grid.index(c, r)];
      const Point3 rx = above_cell(t, c, r, 1.5);
      if (horizontal_distance_m(tx, rx) > 12'000.0) {
        ASSERT_EQ(v, 255);
        continue;
      }
      ++inside;
      ASSERT_EQ(v, s.visible(tx, rx) ? 1 : 0) << c << "," << r;
    }
  EXPECT_GT(inside, 2000);
}

TEST(LosExact, CurvedHeightUsesLocalFrame) {
  TerrainStack t = make_flat(101, 101, 400.0, 0.0f);
  LosScene s(t);
  const Point2 c = t.grid.itm_from_cell(50, 50);  // frame centre: the centre vertex
  EXPECT_DOUBLE_EQ(s.curved_z_m({c.e_m, c.n_m, 12.0}), 12.0);
  const double r = 10'000.0;
  EXPECT_NEAR(s.curved_z_m({c.e_m + r, c.n_m, 12.0}), 12.0 - r * r / (2 * kStandardK * kEarthRadius_m), 1e-9);
  LosScene flat(t, flat_earth());
  EXPECT_DOUBLE_EQ(flat.curved_z_m({c.e_m + r, c.n_m - r, 12.0}), 12.0);
  EXPECT_GE(s.build_seconds(), 0.0);
  EXPECT_TRUE(std::isinf(flat.options().k_factor));
  EXPECT_EQ(&s.terrain(), &t);
}

TEST(LosExact, MoveKeepsTheScene) {
  TerrainStack t = make_stack(3, 3, 100.0, {0, 0, 0, 0, 100, 0, 0, 0, 0});
  LosScene a(t, flat_earth());
  LosScene b(std::move(a));
  EXPECT_FALSE(b.visible(above_cell(t, 0, 0, 10), above_cell(t, 2, 2, 10)));
  TerrainStack t2 = make_flat(2, 2, 1.0, 0.0f);
  LosScene c(t2, flat_earth());
  c = std::move(b);
  EXPECT_EQ(&c.terrain(), &t);
  EXPECT_TRUE(c.visible(above_cell(t, 0, 0, 10), above_cell(t, 2, 0, 10)));
}

TEST(LosBadInput, NonFiniteCoordinatesThrowInputError) {
  TerrainStack t = make_flat(5, 5, 100.0, 0.0f);
  LosScene s(t);
  const Point3 ok = above_cell(t, 1, 1, 2.0);
  EXPECT_THROW((void)s.visible({kNaN, ok.n_m, 2.0}, ok), InputError);
  EXPECT_THROW((void)s.visible(ok, {ok.e_m, ok.n_m, kInf}), InputError);
  std::vector<Segment> segs = {{ok, ok}, {ok, {ok.e_m, kNaN, 1.0}}};
  std::vector<std::uint8_t> out(2);
  EXPECT_THROW(s.visible_batch(segs, out), InputError);
  std::vector<std::uint8_t> wrong(1);
  EXPECT_THROW(s.visible_batch(segs, wrong), InputError);
  std::vector<std::uint8_t> r(t.grid.size());
  EXPECT_THROW(s.visible_raster({kNaN, 0, 0}, 1.5, 100.0, r), InputError);
  EXPECT_THROW(s.visible_raster(ok, kNaN, 100.0, r), InputError);
  EXPECT_THROW(s.visible_raster(ok, 1.5, -1.0, r), InputError);
  EXPECT_THROW(s.visible_raster(ok, 1.5, kNaN, r), InputError);
  std::vector<std::uint8_t> small(3);
  EXPECT_THROW(s.visible_raster(ok, 1.5, 100.0, small), InputError);
}

TEST(LosBadInput, BadTerrainOrOptionsThrowInputError) {
  const TerrainStack thin = make_flat(1, 5, 100.0, 0.0f);
  EXPECT_THROW(LosScene{thin}, InputError);
  TerrainStack bad = make_flat(4, 4, 100.0, 0.0f);
  bad.elevation_m[5] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(LosScene{bad}, InputError);
  TerrainStack short_arr = make_flat(4, 4, 100.0, 0.0f);
  short_arr.elevation_m.pop_back();
  EXPECT_THROW(LosScene{short_arr}, InputError);
  TerrainStack ok = make_flat(4, 4, 100.0, 0.0f);
  LosOptions o;
  o.k_factor = 0.0;
  EXPECT_THROW(LosScene(ok, o), InputError);
  o.k_factor = kNaN;
  EXPECT_THROW(LosScene(ok, o), InputError);
  o = {};
  o.end_epsilon_m = -1.0;
  EXPECT_THROW(LosScene(ok, o), InputError);
  o = {};
  o.threads = -2;
  EXPECT_THROW(LosScene(ok, o), InputError);
}

}  // namespace
}  // namespace skyrelay
