#include "terrain/render.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "figure/draw.h"
#include "terrain/attribution.h"
#include "terrain/summary.h"

namespace skyrelay {
namespace {

cv::Mat terrain_figure_bgr(const TerrainStack& s, const TerrainFigureOptions& o) {
  const cv::Mat base = figure::land_cover_base_map_bgr(hillshade(s.elevation_m, s.grid, o.shading), s.landcover,
                                                       s.grid.cols, s.grid.rows, o.shading);
  const int long_side = std::max(s.grid.cols, s.grid.rows);
  const int k = std::max(1, static_cast<int>(std::ceil(static_cast<double>(o.min_map_long_side_px) / long_side)));
  cv::Mat map;
  cv::resize(base, map, cv::Size(base.cols * k, base.rows * k), 0, 0, k > 1 ? cv::INTER_LINEAR : cv::INTER_NEAREST);
  const int h = std::max(map.rows, 900);
  const double fs = h / 1500.0;  // text scale of the panel's body
  const int panel_w = static_cast<int>(std::lround(620 * fs));
  const int margin = static_cast<int>(std::lround(30 * fs));
  cv::Mat fig(h, map.cols + panel_w, CV_8UC3, figure::kPaper);
  map.copyTo(fig(cv::Rect(0, 0, map.cols, map.rows)));

  // On the map: scale bar (metres per figure pixel) and grid north.
  cv::Mat on_map = fig(cv::Rect(0, 0, map.cols, map.rows));
  figure::draw_scale_bar_and_north_arrow(on_map, s.grid.cell_m / k, figure::Corner::kBottomLeft, margin, 0.8 * fs,
                                         0.9 * fs);

  // Panel.
  const int px = map.cols + margin;
  const int width = panel_w - 2 * margin;
  const int lh = figure::line_height_px(fs);
  int y = margin + lh;
  for (const auto& l : figure::wrap(o.title, 1.1 * fs, width)) {
    figure::text(fig, l, {px, y}, 1.1 * fs, figure::kInk, 2);
    y += figure::line_height_px(1.1 * fs);
  }
  y += lh / 2;
  const TerrainSummary sum = summarize_terrain(s);
  char buf[256];
  std::snprintf(buf, sizeof buf, "EPSG:%d, %g m cells, %d x %d", s.epsg, s.grid.cell_m, s.grid.cols, s.grid.rows);
  figure::text(fig, buf, {px, y}, 0.75 * fs);
  y += lh;
  std::snprintf(buf, sizeof buf, "E %.0f-%.0f km, N %.0f-%.0f km", s.grid.west_m / 1000, s.grid.east_m() / 1000,
                s.grid.south_m() / 1000, s.grid.north_m / 1000);
  figure::text(fig, buf, {px, y}, 0.75 * fs);
  y += lh;
  std::snprintf(buf, sizeof buf, "elevation %.0f to %.0f m AMSL", sum.min_elevation_m, sum.max_elevation_m);
  figure::text(fig, buf, {px, y}, 0.75 * fs);
  y += 2 * lh;
  figure::text(fig, "Land cover (share of cells)", {px, y}, 0.85 * fs, figure::kInk, 2);
  y += lh / 2;
  std::array<double, kLandClassCount> share{};
  for (int c = 0; c < kLandClassCount; ++c)
    share[c] = static_cast<double>(sum.class_cells[c]) / static_cast<double>(s.grid.size());
  y = figure::draw_land_class_legend(fig, {px, y}, 0.8 * fs, share);
  y += lh;
  std::snprintf(buf, sizeof buf, "Hillshade: light from %.0f deg, %.0f deg high, z x%g", o.shading.azimuth_deg,
                o.shading.altitude_deg, o.shading.z_factor);
  for (const auto& l : figure::wrap(buf, 0.65 * fs, width)) {
    figure::text(fig, l, {px, y}, 0.65 * fs, figure::kNoteInk);
    y += figure::line_height_px(0.8 * fs);
  }
  // Attribution, bottom-aligned in the panel.
  const std::vector<std::string> lines = attribution_lines(s);
  const int ah = figure::attribution_height_px(lines, width, 0.55 * fs);
  figure::draw_attribution(fig, lines, {px, std::max(y, h - margin - ah)}, width, 0.55 * fs);
  return fig;
}

}  // namespace

void write_terrain_png(const TerrainStack& s, const std::filesystem::path& path, const TerrainFigureOptions& o) {
  figure::write_png(terrain_figure_bgr(s, o), path);
}

}  // namespace skyrelay
