// PNG figure of a coverage raster: hillshade, RSSI colour map and colour bar, the
// threshold contour, the transmitter, a scale bar, a north arrow and the data
// attribution, written atomically. The shared parts come from engine/figure.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "coverage/coverage.h"
#include "figure/draw.h"
#include "figure/hillshade.h"
#include "terrain/attribution.h"

namespace skyrelay {
namespace {

using figure::fixed;
using figure::halo_text;
using figure::kInk;
using figure::kPaper;
using figure::text;

/// Colour (BGR) of one 0..255 level of the colour map.
cv::Vec3b colour_of(const cv::Mat& lut, int level) { return lut.at<cv::Vec3b>(0, std::clamp(level, 0, 255)); }

}  // namespace

ColourScaleClipping colour_scale_clipping(const CoverageRaster& raster, const CoverageFigureOptions& options) {
  ColourScaleClipping c;
  for (const float v : raster.rssi_dbm) {
    if (!std::isfinite(v)) continue;
    c.below |= v < options.rssi_min_dbm;
    c.above |= v > options.rssi_max_dbm;
  }
  return c;
}

void write_coverage_png(const CoverageRaster& raster, const TerrainStack& terrain, double contour_dbm,
                        const std::filesystem::path& path) {
  CoverageFigureOptions options;
  options.contour_dbm = contour_dbm;
  write_coverage_png(raster, terrain, options, path);
}

void write_coverage_png(const CoverageRaster& raster, const TerrainStack& terrain,
                        const CoverageFigureOptions& options, const std::filesystem::path& path) {
  const GridSpec& g = raster.grid;
  SKYRELAY_CHECK(raster.rssi_dbm.size() == g.size() && raster.los.size() == g.size(),
                 "coverage raster arrays do not match its grid");
  SKYRELAY_CHECK(g == terrain.grid, "coverage raster and terrain grids differ");
  if (!std::isfinite(options.contour_dbm) || !std::isfinite(options.rssi_min_dbm) ||
      !std::isfinite(options.rssi_max_dbm) || options.rssi_max_dbm <= options.rssi_min_dbm ||
      options.map_size_px < 64 || options.map_size_px > 8000 || !(options.crop_margin >= 1.0) ||
      !std::isfinite(options.shading.z_factor) || options.shading.z_factor <= 0.0)
    throw InputError("coverage figure: expected finite contour, min < max RSSI, map size 64-8000 px, margin >= 1");

  // ---- crop window: covered cells, grown by the margin -------------------------------
  int c0 = g.cols, c1 = -1, r0 = g.rows, r1 = -1;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c)
      if (raster.los[g.index(c, r)] != 255) {
        c0 = std::min(c0, c), c1 = std::max(c1, c), r0 = std::min(r0, r), r1 = std::max(r1, r);
      }
  if (c1 < 0) c0 = 0, c1 = g.cols - 1, r0 = 0, r1 = g.rows - 1;  // nothing covered: whole grid
  {
    const double cc = 0.5 * (c0 + c1), rc = 0.5 * (r0 + r1);
    const double hw = 0.5 * (c1 - c0 + 1) * options.crop_margin, hh = 0.5 * (r1 - r0 + 1) * options.crop_margin;
    c0 = std::max(0, static_cast<int>(std::floor(cc - hw)));
    c1 = std::min(g.cols - 1, static_cast<int>(std::ceil(cc + hw)));
    r0 = std::max(0, static_cast<int>(std::floor(rc - hh)));
    r1 = std::min(g.rows - 1, static_cast<int>(std::ceil(rc + hh)));
  }
  const int w = c1 - c0 + 1, h = r1 - r0 + 1;
  const int s = std::max(1, options.map_size_px / std::max(w, h));  // integer upscale: cells stay square
  const cv::Rect crop(c0, r0, w, h);

  // ---- layers at cell resolution ------------------------------------------------------
  const std::vector<std::uint8_t> shade_all = hillshade(terrain.elevation_m, terrain.grid, options.shading);
  const cv::Mat shade_full(g.rows, g.cols, CV_8UC1, const_cast<std::uint8_t*>(shade_all.data()));
  const cv::Mat rssi_full(g.rows, g.cols, CV_32FC1, const_cast<float*>(raster.rssi_dbm.data()));
  const cv::Mat lc_full(g.rows, g.cols, CV_8UC1, const_cast<std::uint8_t*>(terrain.landcover.data()));

  cv::Mat lut(1, 256, CV_8UC3), ramp(1, 256, CV_8UC1);
  for (int i = 0; i < 256; ++i) ramp.at<std::uint8_t>(0, i) = static_cast<std::uint8_t>(i);
  cv::applyColorMap(ramp, lut, cv::COLORMAP_TURBO);

  cv::Mat shade, rssi, lc;
  cv::resize(shade_full(crop), shade, cv::Size(w * s, h * s), 0, 0, s > 1 ? cv::INTER_CUBIC : cv::INTER_NEAREST);
  cv::resize(rssi_full(crop), rssi, cv::Size(w * s, h * s), 0, 0, cv::INTER_NEAREST);
  cv::resize(lc_full(crop), lc, cv::Size(w * s, h * s), 0, 0, cv::INTER_NEAREST);

  cv::Mat map(h * s, w * s, CV_8UC3);
  cv::Mat above(h * s, w * s, CV_8UC1, cv::Scalar(0));
  const double span = options.rssi_max_dbm - options.rssi_min_dbm;
  for (int y = 0; y < map.rows; ++y)
    for (int x = 0; x < map.cols; ++x) {
      const double sh = shade.at<std::uint8_t>(y, x) / 255.0;
      const float v = rssi.at<float>(y, x);
      cv::Vec3b px;
      if (std::isfinite(v)) {
        const int level = static_cast<int>(std::lround(255.0 * (v - options.rssi_min_dbm) / span));
        const cv::Vec3b c = colour_of(lut, level);
        const double k = 0.55 + 0.45 * sh;  // relief shows through the colour
        for (int ch = 0; ch < 3; ++ch) px[ch] = cv::saturate_cast<std::uint8_t>(c[ch] * k);
        if (v >= options.contour_dbm) above.at<std::uint8_t>(y, x) = 255;
      } else if (lc.at<std::uint8_t>(y, x) == static_cast<std::uint8_t>(LandClass::kWater)) {
        px = cv::Vec3b(cv::saturate_cast<std::uint8_t>(200 + 40 * sh), cv::saturate_cast<std::uint8_t>(170 + 40 * sh),
                       cv::saturate_cast<std::uint8_t>(130 + 40 * sh));
      } else {
        const auto grey = cv::saturate_cast<std::uint8_t>(90 + 140 * sh);
        px = cv::Vec3b(grey, grey, grey);
      }
      map.at<cv::Vec3b>(y, x) = px;
    }

  // ---- threshold contour ---------------------------------------------------------------
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(above, contours, cv::RETR_LIST, cv::CHAIN_APPROX_SIMPLE);
  cv::drawContours(map, contours, -1, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::drawContours(map, contours, -1, kPaper, 1, cv::LINE_AA);

  // ---- transmitter ---------------------------------------------------------------------
  const cv::Point tx_px(static_cast<int>(std::lround((g.col_f(raster.tx.e_m) - c0) * s)),
                        static_cast<int>(std::lround((g.row_f(raster.tx.n_m) - r0) * s)));
  constexpr double kTxLabelScale = 0.55;
  // The label sits above right of the marker, below it or left of it near the map's top or right edge.
  const int label_w = figure::text_width_px("TX", kTxLabelScale), label_h = figure::line_height_px(kTxLabelScale);
  const cv::Point tx_label(tx_px.x + 14 + label_w + 4 > map.cols ? tx_px.x - 14 - label_w : tx_px.x + 14,
                           tx_px.y - 10 - label_h < 0 ? tx_px.y + 10 + label_h : tx_px.y - 10);
  // The marker (22 px, stroke 5) and its label, which the scale bar and north arrow keep clear of.
  const cv::Rect tx_box = cv::Rect(tx_px - cv::Point(15, 15), cv::Size(30, 30)) |
                          cv::Rect(tx_label.x - 3, tx_label.y - label_h, label_w + 6, label_h + 6);

  // ---- scale bar and grid north ---------------------------------------------------------
  figure::draw_scale_bar_and_north_arrow(map, g.cell_m / s, figure::Corner::kBottomLeft, 10, 0.5, 0.6, tx_box);
  // The transmitter goes on top of them where the map is too small to keep them apart.
  cv::drawMarker(map, tx_px, cv::Scalar(0, 0, 0), cv::MARKER_TRIANGLE_UP, 22, 5, cv::LINE_AA);
  cv::drawMarker(map, tx_px, cv::Scalar(255, 0, 255), cv::MARKER_TRIANGLE_UP, 22, 2, cv::LINE_AA);
  halo_text(map, "TX", tx_label, kTxLabelScale);

  // ---- page: title, map, colour bar, legend ----------------------------------------------
  const int title_h = 74, legend_h = 34, bar_w = 150, pad = 12;
  const int page_w = map.cols + bar_w + 2 * pad;
  const double attribution_scale = 0.4;
  const std::vector<std::string> attribution = attribution_lines(terrain);
  const int attribution_h = figure::attribution_height_px(attribution, page_w - 2 * pad, attribution_scale);
  // Colour bar beside the map, at least 120 px tall, with a pointed cap on each end where
  // the raster's values go beyond the scale (drawn in its end colours).
  const ColourScaleClipping clip = colour_scale_clipping(raster, options);
  const int cap_h = 14;
  const int bx = pad + map.cols + 28, by = title_h + 24 + (clip.above ? cap_h : 0);
  const int bh = std::max(120, map.rows - 60 - (clip.above ? cap_h : 0) - (clip.below ? cap_h : 0)), bw = 24;
  // The map area holds the bar where the map is shorter than it (a long, thin raster).
  const int map_area_h = std::max(map.rows, by + bh + (clip.below ? cap_h : 0) + 8 - title_h);
  const int ly = title_h + map_area_h + 24;  // legend line
  cv::Mat page(title_h + map_area_h + legend_h + attribution_h + pad, page_w, CV_8UC3, kPaper);
  map.copyTo(page(cv::Rect(pad, title_h, map.cols, map.rows)));
  cv::rectangle(page, cv::Rect(pad - 1, title_h - 1, map.cols + 2, map.rows + 2), kInk, 1);

  text(page, "Coverage: RSSI at the receiver (dBm)", cv::Point(pad, 24), 0.7, kInk, 2);
  std::ostringstream sub;
  sub << "TX E " << fixed(raster.tx.e_m, 0) << " N " << fixed(raster.tx.n_m, 0) << ", "
      << fixed(raster.tx.z_m, 1) << " m AMSL;  k = " << fixed(raster.k_factor, 4)
      << ";  " << fixed(g.cell_m, 0) << " m cells;  hillshade x" << fixed(options.shading.z_factor, 0);
  text(page, sub.str(), cv::Point(pad, 46), 0.45, kInk, 1);
  const CoverageOptions& co = raster.options;
  std::ostringstream link;
  link << fixed(co.budget.freq_ghz, 3) << " GHz, " << fixed(co.budget.tx_power_dbm, 1) << " dBm, gains "
       << fixed(co.budget.tx_gain_dbi, 1) << " / " << fixed(co.budget.rx_gain_dbi, 1) << " dBi;  TX "
       << fixed(co.tx_agl_m, 1) << " m, RX " << fixed(co.rx_agl_m, 1) << " m above ground;  model "
       << obstruction_model_name(co.model.model) << ";  "
     << (std::isinf(co.radius_m) ? std::string("whole grid") : "radius " + fixed(co.radius_m / 1e3, 1) + " km");
  text(page, link.str(), cv::Point(pad, 64), 0.45, kInk, 1);

  // Colour bar, top = rssi_max.
  for (int y = 0; y < bh; ++y) {
    const int level = static_cast<int>(std::lround(255.0 * (1.0 - static_cast<double>(y) / (bh - 1))));
    cv::line(page, cv::Point(bx, by + y), cv::Point(bx + bw - 1, by + y), cv::Scalar(colour_of(lut, level)), 1);
  }
  cv::rectangle(page, cv::Rect(bx - 1, by - 1, bw + 2, bh + 2), kInk, 1);
  auto cap = [&](int base_y, int tip_y, int level) {
    const std::vector<cv::Point> tri{{bx - 1, base_y}, {bx + bw, base_y}, {bx + bw / 2, tip_y}};
    cv::fillConvexPoly(page, tri, cv::Scalar(colour_of(lut, level)), cv::LINE_AA);
    cv::polylines(page, tri, true, kInk, 1, cv::LINE_AA);
  };
  if (clip.above) cap(by - 1, by - 1 - cap_h, 255);
  if (clip.below) cap(by + bh, by + bh + cap_h, 0);
  text(page, "dBm", cv::Point(bx, by - 8 - (clip.above ? cap_h : 0)), 0.5, kInk, 1);
  const double step = span > 60 ? 10.0 : 5.0;
  for (double v = std::ceil(options.rssi_min_dbm / step) * step; v <= options.rssi_max_dbm + 1e-9; v += step) {
    const int y = by + static_cast<int>(std::lround((options.rssi_max_dbm - v) / span * (bh - 1)));
    cv::line(page, cv::Point(bx + bw, y), cv::Point(bx + bw + 5, y), kInk, 1);
    text(page, fixed(v, 0), cv::Point(bx + bw + 8, y + 5), 0.45, kInk, 1);
  }
  if (options.contour_dbm >= options.rssi_min_dbm && options.contour_dbm <= options.rssi_max_dbm) {
    const int y = by + static_cast<int>(std::lround((options.rssi_max_dbm - options.contour_dbm) / span * (bh - 1)));
    cv::line(page, cv::Point(bx - 6, y), cv::Point(bx + bw + 2, y), cv::Scalar(0, 0, 0), 3);
    cv::line(page, cv::Point(bx - 6, y), cv::Point(bx + bw + 2, y), kPaper, 1);
  }

  cv::line(page, cv::Point(pad, ly - 5), cv::Point(pad + 30, ly - 5), cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::line(page, cv::Point(pad, ly - 5), cv::Point(pad + 30, ly - 5), kPaper, 1, cv::LINE_AA);
  int lx = pad + 38;
  const std::string contour_label = fixed(options.contour_dbm, 0) + " dBm contour";
  text(page, contour_label, cv::Point(lx, ly), 0.5);
  lx += figure::text_width_px(contour_label, 0.5) + 28;
  cv::drawMarker(page, cv::Point(lx + 6, ly - 6), cv::Scalar(255, 0, 255), cv::MARKER_TRIANGLE_UP, 16, 2, cv::LINE_AA);
  text(page, "transmitter", cv::Point(lx + 20, ly), 0.5);
  lx += 20 + figure::text_width_px("transmitter", 0.5) + 28;
  text(page, "outside the radius: grey land, blue water", cv::Point(lx, ly), 0.5);

  figure::draw_attribution(page, attribution, cv::Point(pad, title_h + map_area_h + legend_h), page_w - 2 * pad,
                           attribution_scale);
  figure::write_png(page, path);
}

}  // namespace skyrelay
