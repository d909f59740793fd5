#pragma once
// Raster rendering of a terrain stack with OpenCV: land-cover colours shaded by the
// hillshade, one pixel per cell (for other modules to draw on), and a slide figure with
// legend, scale bar and attribution (terrain.png).
#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

#include "terrain/hillshade.h"
#include "terrain/terrain_stack.h"

namespace skyrelay {

/// Layout of terrain_figure_bgr().
struct TerrainFigureOptions {
  HillshadeOptions shading;        ///< hillshade of the map
  int min_map_long_side_px = 1800; ///< map scaled up by a whole factor to at least this
  std::string title = "skyrelay terrain stack";  ///< heading of the legend panel
};

/// Helpers for drawing figures with OpenCV, shared by every module that renders one.
/// (A namespace of their own keeps them apart from file-local helpers of the same name.)
namespace render {

/// `text` made safe for OpenCV's Hershey fonts, which draw ASCII only: the copyright sign becomes
/// "(c)", en and em dashes become "-", any other non-ASCII character (a whole UTF-8
/// sequence) becomes "?".
std::string ascii(const std::string& text);

/// Length for a scale bar: the largest 1, 2 or 5 times a power of ten that is at most
/// `max_m` (e.g. 3700 -> 2000, 5000 -> 5000, 0.3 -> 0.2). Throws InputError unless
/// `max_m` is finite and > 0.
double nice_length_m(double max_m);

/// `v` printed in fixed notation with `digits` decimals (figure labels).
std::string fixed(double v, int digits);

}  // namespace render

/// Display colour (BGR) of a land-cover class.
cv::Vec3b land_class_bgr(LandClass c);

/// Land-cover colours modulated by the hillshade (water drawn flat), CV_8UC3, one pixel
/// per cell: pixel (x, y) is cell (col x, row y), so callers can overlay results in cell
/// coordinates.
cv::Mat render_terrain_bgr(const TerrainStack& stack, const HillshadeOptions& shading = {});

/// Draws a land-cover legend (swatch + class name, with each class's share of the
/// stack's cells if `stack` is given) with its top-left corner at `top_left`; returns the
/// y just below it. `font_scale` 1.0 suits a 1000-px-high image.
int draw_land_class_legend(cv::Mat& image, cv::Point top_left, double font_scale, const TerrainStack* stack = nullptr);

/// Slide-quality figure: the rendered map scaled up, a north arrow and scale bar on it,
/// and a panel with title, grid, legend, elevation range and attributions.
cv::Mat terrain_figure_bgr(const TerrainStack& stack, const TerrainFigureOptions& options = {});

/// Writes terrain_figure_bgr() as a PNG, atomically. Throws RunError if encoding fails.
void write_terrain_png(const TerrainStack& stack, const std::filesystem::path& path,
                       const TerrainFigureOptions& options = {});

}  // namespace skyrelay
