#include "terrain/summary.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <limits>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"

namespace skyrelay {

TerrainSummary summarize_terrain(const TerrainStack& s) {
  const std::size_t n = s.grid.size();
  SKYRELAY_CHECK(n > 0 && s.elevation_m.size() == n && s.landcover.size() == n && s.source.size() == n,
                 "terrain stack arrays do not match its grid");
  TerrainSummary t;
  t.source_cells.assign(s.source_names.size(), 0);
  double sum = 0, land_sum = 0;
  std::size_t land = 0, highest = 0;
  t.min_elevation_m = std::numeric_limits<double>::infinity();
  t.max_elevation_m = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const double z = s.elevation_m[i];
    sum += z;
    t.min_elevation_m = std::min(t.min_elevation_m, z);
    if (z > t.max_elevation_m) t.max_elevation_m = z, highest = i;
    const std::uint8_t c = s.landcover[i];
    if (c < kLandClassCount) ++t.class_cells[c];
    if (c != static_cast<std::uint8_t>(LandClass::kWater)) land_sum += z, ++land;
    if (s.source[i] < t.source_cells.size())
      ++t.source_cells[s.source[i]];
    else
      ++t.cells_without_dem;
  }
  t.mean_elevation_m = sum / static_cast<double>(n);
  t.mean_land_elevation_m = land ? land_sum / static_cast<double>(land) : 0.0;
  t.highest_itm = s.grid.itm_from_cell(static_cast<int>(highest % s.grid.cols), static_cast<int>(highest / s.grid.cols));
  return t;
}

std::string format_terrain_summary(const TerrainStack& s, const TerrainSummary& t) {
  const double n = static_cast<double>(s.grid.size());
  char buf[512];
  std::ostringstream os;
  std::snprintf(buf, sizeof buf, "grid      %d x %d cells of %g m, EPSG:%d\n", s.grid.cols, s.grid.rows, s.grid.cell_m,
                s.epsg);
  os << buf;
  std::snprintf(buf, sizeof buf, "extent    E %.0f - %.0f m, N %.0f - %.0f m\n", s.grid.west_m, s.grid.east_m(),
                s.grid.south_m(), s.grid.north_m);
  os << buf;
  os << "classes\n";
  for (int c = 0; c < kLandClassCount; ++c) {
    std::snprintf(buf, sizeof buf, "  %-18s %9zu cells %6.2f %%\n", land_class_name(static_cast<LandClass>(c)),
                  t.class_cells[c], 100.0 * t.class_cells[c] / n);
    os << buf;
  }
  std::snprintf(buf, sizeof buf, "elevation min %.1f m, max %.1f m (at E %.0f, N %.0f), mean %.1f m, land mean %.1f m\n",
                t.min_elevation_m, t.max_elevation_m, t.highest_itm.e_m, t.highest_itm.n_m, t.mean_elevation_m,
                t.mean_land_elevation_m);
  os << buf;
  os << "sources\n";
  for (std::size_t k = 0; k < s.source_names.size(); ++k) {
    std::snprintf(buf, sizeof buf, "  %zu %-36s %9zu cells %6.2f %%\n", k, s.source_names[k].c_str(), t.source_cells[k],
                  100.0 * t.source_cells[k] / n);
    os << buf;
  }
  if (t.cells_without_dem > 0) {
    std::snprintf(buf, sizeof buf, "  - %-36s %9zu cells %6.2f %%\n", "(no DEM, 0 m)", t.cells_without_dem,
                  100.0 * t.cells_without_dem / n);
    os << buf;
  }
  return os.str();
}

std::string terrain_summary_json(const TerrainStack& s, const TerrainSummary& t) {
  using nlohmann::ordered_json;
  const double n = static_cast<double>(s.grid.size());
  ordered_json j;
  j["grid"] = {{"epsg", s.epsg}, {"cell_m", s.grid.cell_m}, {"cols", s.grid.cols}, {"rows", s.grid.rows},
               {"west_m", s.grid.west_m}, {"north_m", s.grid.north_m}};
  j["extent"] = {{"west_m", s.grid.west_m}, {"south_m", s.grid.south_m()}, {"east_m", s.grid.east_m()},
                 {"north_m", s.grid.north_m}};
  ordered_json classes = ordered_json::object();
  for (int c = 0; c < kLandClassCount; ++c)
    classes[land_class_name(static_cast<LandClass>(c))] = {{"code", c}, {"cells", t.class_cells[c]},
                                                           {"share", t.class_cells[c] / n}};
  j["classes"] = classes;
  j["elevation_m"] = {{"min", t.min_elevation_m},
                      {"max", t.max_elevation_m},
                      {"mean", t.mean_elevation_m},
                      {"land_mean", t.mean_land_elevation_m},
                      {"highest_e_m", t.highest_itm.e_m},
                      {"highest_n_m", t.highest_itm.n_m}};
  ordered_json sources = ordered_json::array();
  for (std::size_t k = 0; k < s.source_names.size(); ++k)
    sources.push_back({{"index", k}, {"name", s.source_names[k]}, {"cells", t.source_cells[k]}});
  j["dem_sources"] = sources;
  j["cells_without_dem"] = t.cells_without_dem;
  j["content_hash"] = s.content_hash();
  ordered_json md = ordered_json::object();
  for (const auto& [k, v] : s.metadata) md[k] = v;
  j["metadata"] = md;
  return j.dump(2) + "\n";
}

void write_terrain_json(const TerrainStack& stack, const std::filesystem::path& path) {
  write_file_atomic(path, terrain_summary_json(stack, summarize_terrain(stack)));
}

}  // namespace skyrelay
