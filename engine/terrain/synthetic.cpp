#include "terrain/synthetic.h"

#include <ogr_spatialref.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/error.h"
#include "core/version.h"
#include "terrain/gdal_env.h"
#include "terrain/prepare.h"

namespace skyrelay {

namespace {

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// Uniform [0, 1) from a hash of (seed, a, b, c).
double unit(std::uint64_t seed, std::int64_t a, std::int64_t b, std::int64_t c) {
  std::uint64_t h = splitmix64(seed);
  h = splitmix64(h ^ static_cast<std::uint64_t>(a));
  h = splitmix64(h ^ (static_cast<std::uint64_t>(b) << 1));
  h = splitmix64(h ^ (static_cast<std::uint64_t>(c) << 2));
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

double smooth(double t) { return t * t * (3.0 - 2.0 * t); }

/// Value noise in [0, 1) at continuous lattice coordinates (x, y) of one octave.
double value_noise(std::uint64_t seed, int octave, double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  const double tx = smooth(x - fx), ty = smooth(y - fy);
  const double v00 = unit(seed, octave, ix, iy), v10 = unit(seed, octave, ix + 1, iy);
  const double v01 = unit(seed, octave, ix, iy + 1), v11 = unit(seed, octave, ix + 1, iy + 1);
  return (v00 * (1 - tx) + v10 * tx) * (1 - ty) + (v01 * (1 - tx) + v11 * tx) * ty;
}

std::string crs_wkt_of(int epsg) {
  if (epsg <= 0) return "";
  ensure_gdal_ready();
  OGRSpatialReference srs;
  if (srs.importFromEPSG(epsg) != OGRERR_NONE) throw InputError("unknown CRS EPSG:" + std::to_string(epsg));
  char* wkt = nullptr;
  srs.exportToWkt(&wkt);
  std::string s = wkt ? wkt : "";
  CPLFree(wkt);
  return s;
}

}  // namespace

TerrainStack make_synthetic_terrain(const SyntheticTerrainOptions& o) {
  if (o.cols < 2 || o.rows < 2)
    throw InputError("synthetic terrain: grid " + std::to_string(o.cols) + " x " + std::to_string(o.rows) +
                     " cells, expected at least 2 x 2");
  if (static_cast<double>(o.cols) * o.rows > static_cast<double>(kMaxStackCells))
    throw InputError("synthetic terrain: grid " + std::to_string(o.cols) + " x " + std::to_string(o.rows) +
                     " cells exceeds the limit of " + std::to_string(kMaxStackCells) + " cells");
  auto bad = [](const char* what, double v, const char* expected) {
    std::ostringstream os;
    os << "synthetic terrain: " << what << " " << v << ": expected " << expected;
    throw InputError(os.str());
  };
  if (!(o.cell_m >= kMinStackCellM && o.cell_m <= kMaxStackCellM)) {
    std::ostringstream range;
    range << "a size " << kMinStackCellM << ".." << kMaxStackCellM << " m";
    bad("cell size (--cell)", o.cell_m, range.str().c_str());
  }
  for (const double v : {o.west_m, o.north_m})
    if (!(std::abs(v) <= kMaxStackCoordinateM)) {
      std::ostringstream range;
      range << "finite coordinates within " << kMaxStackCoordinateM << " m of the CRS's origin";
      bad("origin (--origin) coordinate", v, range.str().c_str());
    }
  if (!std::isfinite(o.base_m)) bad("base height (--base)", o.base_m, "a finite height");
  if (!std::isfinite(o.relief_m) || o.relief_m < 0) bad("relief (--relief)", o.relief_m, "a finite height >= 0 m");
  if (o.base_m < kMinElevationM || o.base_m + o.relief_m > kMaxElevationM) {
    std::ostringstream range;
    range << "base and base + relief within " << kMinElevationM << ".." << kMaxElevationM << " m";
    if (o.base_m < kMinElevationM || o.base_m > kMaxElevationM) bad("base height (--base)", o.base_m, range.str().c_str());
    bad("relief (--relief)", o.relief_m, range.str().c_str());
  }
  TerrainStack s;
  s.grid = GridSpec{o.west_m, o.north_m, o.cell_m, o.cols, o.rows};
  s.epsg = o.epsg;
  s.crs_wkt = crs_wkt_of(o.epsg);
  const std::size_t n = s.grid.size();
  const int cols = o.cols, rows = o.rows;

  // Fractal hills.
  constexpr int kOctaves = 5;
  const double wavelength0 = std::max(cols, rows) / 3.0;
  std::vector<double> h(n);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      double v = 0, amp = 1, wl = wavelength0, norm = 0;
      for (int k = 0; k < kOctaves; ++k) {
        v += amp * value_noise(o.seed, k, c / wl, r / wl);
        norm += amp;
        amp *= 0.5;
        wl = std::max(wl * 0.5, 1.0);
      }
      h[s.grid.index(c, r)] = v / norm;
    }
  const auto [lo, hi] = std::minmax_element(h.begin(), h.end());
  const double lo_v = *lo, span = std::max(*hi - *lo, 1e-12);
  for (double& v : h) v = std::pow((v - lo_v) / span, 1.6);

  s.elevation_m.resize(n);
  s.landcover.assign(n, static_cast<std::uint8_t>(LandClass::kOpen));
  s.source.assign(n, 0);
  s.source_names = {"synthetic"};
  for (std::size_t i = 0; i < n; ++i) {
    s.elevation_m[i] = static_cast<float>(o.base_m + o.relief_m * h[i]);
    if (h[i] > 0.55) s.landcover[i] = static_cast<std::uint8_t>(LandClass::kSparseVegetation);
  }

  // Features in three of the four quadrants, in a seed-dependent order.
  std::array<int, 4> quad{0, 1, 2, 3};
  for (int k = 3; k > 0; --k)
    std::swap(quad[k], quad[static_cast<int>(unit(o.seed, 100, k, 0) * (k + 1))]);
  const auto centre = [&](int feature) {
    const int q = quad[feature];
    const double cx = (q % 2 == 0 ? 0.28 : 0.72) + 0.12 * (unit(o.seed, 200, feature, 0) - 0.5);
    const double cy = (q / 2 == 0 ? 0.28 : 0.72) + 0.12 * (unit(o.seed, 200, feature, 1) - 0.5);
    return std::array<double, 2>{cx * cols, cy * rows};  // continuous cell coordinates
  };
  const auto in_ellipse = [](double c, double r, const std::array<double, 2>& ctr, double a, double b) {
    const double dx = (c + 0.5 - ctr[0]) / a, dy = (r + 0.5 - ctr[1]) / b;
    return dx * dx + dy * dy <= 1.0;
  };
  const double small = std::min(cols, rows);
  auto& md = s.metadata;
  md["SKYRELAY_BANDS"] = "1 elevation_m (m AMSL); 2 landcover_class (" + landcover_band_values() +
                         "); 3 dem_source (index of SKYRELAY_DEM_SOURCE_<i>: 0 synthetic)";
  const auto record = [&](const char* key, const std::array<double, 2>& ctr) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%.1f,%.1f", o.west_m + ctr[0] * o.cell_m, o.north_m - ctr[1] * o.cell_m);
    md[key] = buf;
  };

  // Lake: flat water at the lowest ground of its ellipse.
  const auto lake = centre(0);
  const double la = std::max(0.09 * small, 1.2), lb = std::max(0.06 * small, 1.0);
  float level = 1e30f;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      if (in_ellipse(c, r, lake, la, lb)) level = std::min(level, s.elevation_m[s.grid.index(c, r)]);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      if (in_ellipse(c, r, lake, la, lb)) {
        s.elevation_m[s.grid.index(c, r)] = level;
        s.landcover[s.grid.index(c, r)] = static_cast<std::uint8_t>(LandClass::kWater);
      }
  record("SKYRELAY_SYNTHETIC_LAKE", lake);

  // Forest: an ellipse with a noisy edge.
  const auto forest = centre(1);
  const double fa = std::max(0.11 * small, 1.5), fb = std::max(0.08 * small, 1.2);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const double wobble = 0.8 + 0.4 * value_noise(o.seed ^ 0xF0F0u, 7, c / 3.0, r / 3.0);
      if (in_ellipse(c, r, forest, fa * wobble, fb * wobble) &&
          s.landcover[s.grid.index(c, r)] != static_cast<std::uint8_t>(LandClass::kWater))
        s.landcover[s.grid.index(c, r)] = static_cast<std::uint8_t>(LandClass::kDenseVegetation);
    }
  record("SKYRELAY_SYNTHETIC_FOREST", forest);

  // Town: a square of built-up cells.
  const auto town = centre(2);
  const double half = std::max(0.04 * small, 1.0);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      if (std::abs(c + 0.5 - town[0]) <= half && std::abs(r + 0.5 - town[1]) <= half &&
          s.landcover[s.grid.index(c, r)] != static_cast<std::uint8_t>(LandClass::kWater))
        s.landcover[s.grid.index(c, r)] = static_cast<std::uint8_t>(LandClass::kBuiltUp);
  record("SKYRELAY_SYNTHETIC_TOWN", town);

  md["SKYRELAY_FORMAT"] = kTerrainFormatVersion;
  md["SKYRELAY_VERSION"] = kVersion;
  char buf[256];
  std::snprintf(buf, sizeof buf, "seed %llu, %d x %d cells of %g m, fractal hills, lake, forest, town",
                static_cast<unsigned long long>(o.seed), cols, rows, o.cell_m);
  md["SKYRELAY_SYNTHETIC"] = buf;
  return s;
}

}  // namespace skyrelay
