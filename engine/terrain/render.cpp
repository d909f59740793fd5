#include "terrain/render.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/units.h"
#include "terrain/hillshade.h"
#include "terrain/summary.h"

namespace skyrelay {

std::string render::ascii(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      out += static_cast<char>(c);
    } else if (s.compare(i, 2, "\xC2\xA9") == 0) {
      out += "(c)", i += 1;
    } else if (s.compare(i, 3, "\xE2\x80\x94") == 0 || s.compare(i, 3, "\xE2\x80\x93") == 0) {
      out += "-", i += 2;
    } else {
      out += '?';
      while (i + 1 < s.size() && (static_cast<unsigned char>(s[i + 1]) & 0xC0) == 0x80) ++i;
    }
  }
  return out;
}

std::string render::fixed(double v, int digits) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(digits);
  os << v;
  return os.str();
}

double render::nice_length_m(double max_m) {
  if (!std::isfinite(max_m) || max_m <= 0) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "scale bar: maximum length %g m, expected a finite length > 0", max_m);
    throw InputError(buf);
  }
  double p = std::pow(10.0, std::floor(std::log10(max_m)));
  if (p * 10 <= max_m) p *= 10;  // log10 rounding just below a power of ten
  if (p > max_m) p /= 10;        // ... or just above it
  for (double f : {5.0, 2.0})
    if (f * p <= max_m) return f * p;
  return p;
}

namespace {
constexpr int kFont = cv::FONT_HERSHEY_DUPLEX;

void text(cv::Mat& img, const std::string& s, cv::Point org, double scale, int thickness = 1,
          cv::Scalar colour = {30, 30, 30}) {
  cv::putText(img, render::ascii(s), org, kFont, scale, colour, thickness, cv::LINE_AA);
}

int line_height(double scale) { return static_cast<int>(std::lround(34 * scale)); }

/// Word-wraps `s` into lines no wider than `width_px`.
std::vector<std::string> wrap(const std::string& s, double scale, int width_px) {
  std::vector<std::string> lines;
  std::string cur, word;
  auto flush_word = [&] {
    if (word.empty()) return;
    const std::string trial = cur.empty() ? word : cur + " " + word;
    int base = 0;
    if (!cur.empty() && cv::getTextSize(trial, kFont, scale, 1, &base).width > width_px) {
      lines.push_back(cur);
      cur = word;
    } else {
      cur = trial;
    }
    word.clear();
  };
  for (char c : render::ascii(s)) {
    if (c == ' ')
      flush_word();
    else
      word += c;
  }
  flush_word();
  if (!cur.empty()) lines.push_back(cur);
  return lines;
}
}  // namespace

cv::Vec3b land_class_bgr(LandClass c) {
  switch (c) {
    case LandClass::kWater: return {196, 140, 62};             // blue
    case LandClass::kOpen: return {128, 214, 188};             // pale yellow-green
    case LandClass::kSparseVegetation: return {92, 150, 176};  // heath / bog brown
    case LandClass::kDenseVegetation: return {50, 115, 34};    // forest green
    case LandClass::kBuiltUp: return {60, 50, 215};            // red
  }
  return {255, 0, 255};
}

cv::Mat render_terrain_bgr(const TerrainStack& s, const HillshadeOptions& shading) {
  const std::vector<std::uint8_t> shade = hillshade(s, shading);
  const double flat = 255.0 * std::sin(shading.altitude_deg * kPi / 180.0);
  cv::Mat img(s.grid.rows, s.grid.cols, CV_8UC3);
  for (int r = 0; r < s.grid.rows; ++r) {
    auto* row = img.ptr<cv::Vec3b>(r);
    for (int c = 0; c < s.grid.cols; ++c) {
      const std::size_t i = s.grid.index(c, r);
      const LandClass cls = static_cast<LandClass>(std::min<int>(s.landcover[i], kLandClassCount));
      const cv::Vec3b base = land_class_bgr(cls);
      // Flat ground keeps its class colour; slopes facing the light brighten, others darken.
      const double k = cls == LandClass::kWater ? 1.0 : std::clamp(0.3 + 0.7 * shade[i] / std::max(flat, 1.0), 0.0, 1.35);
      for (int ch = 0; ch < 3; ++ch) row[c][ch] = cv::saturate_cast<std::uint8_t>(base[ch] * k);
    }
  }
  return img;
}

int draw_land_class_legend(cv::Mat& img, cv::Point tl, double fs, const TerrainStack* stack) {
  TerrainSummary sum;
  if (stack) sum = summarize_terrain(*stack);
  const int lh = line_height(fs), sw = static_cast<int>(std::lround(26 * fs));
  int y = tl.y;
  for (int c = 0; c < kLandClassCount; ++c) {
    const auto cls = static_cast<LandClass>(c);
    const cv::Vec3b col = land_class_bgr(cls);
    cv::rectangle(img, {tl.x, y, sw, sw}, cv::Scalar(col[0], col[1], col[2]), cv::FILLED);
    cv::rectangle(img, {tl.x, y, sw, sw}, cv::Scalar(60, 60, 60), 1);
    std::string label = land_class_name(cls);
    std::replace(label.begin(), label.end(), '_', ' ');
    if (stack) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "  %.1f %%", 100.0 * sum.class_cells[c] / static_cast<double>(stack->grid.size()));
      label += buf;
    }
    text(img, label, {tl.x + sw + sw / 2, y + sw - static_cast<int>(4 * fs)}, 0.8 * fs);
    y += lh + static_cast<int>(6 * fs);
  }
  return y;
}

cv::Mat terrain_figure_bgr(const TerrainStack& s, const TerrainFigureOptions& o) {
  const cv::Mat base = render_terrain_bgr(s, o.shading);
  const int long_side = std::max(s.grid.cols, s.grid.rows);
  const int k = std::max(1, static_cast<int>(std::ceil(static_cast<double>(o.min_map_long_side_px) / long_side)));
  cv::Mat map;
  cv::resize(base, map, cv::Size(base.cols * k, base.rows * k), 0, 0, k > 1 ? cv::INTER_LINEAR : cv::INTER_NEAREST);
  const int h = std::max(map.rows, 900);
  const double fs = h / 1500.0;
  const int panel_w = static_cast<int>(std::lround(620 * fs));
  const int margin = static_cast<int>(std::lround(30 * fs));
  cv::Mat fig(h, map.cols + panel_w, CV_8UC3, cv::Scalar(255, 255, 255));
  map.copyTo(fig(cv::Rect(0, 0, map.cols, map.rows)));
  const double px_m = s.grid.cell_m / k;  // metres per figure pixel

  // Scale bar: the largest 1-2-5 length up to a fifth of the map width.
  const double target_m = map.cols * px_m / 5.0;
  const double bar_m = render::nice_length_m(target_m);
  const int bar_px = static_cast<int>(std::lround(bar_m / px_m));
  const int bx = margin, by = map.rows - margin;
  const int bh = static_cast<int>(std::lround(10 * fs)) + 1;
  cv::rectangle(fig, {bx - 8, by - bh - line_height(fs) - 8, bar_px + 16, bh + line_height(fs) + 16},
                cv::Scalar(255, 255, 255), cv::FILLED);
  cv::rectangle(fig, {bx, by - bh, bar_px / 2, bh}, cv::Scalar(0, 0, 0), cv::FILLED);
  cv::rectangle(fig, {bx, by - bh, bar_px, bh}, cv::Scalar(0, 0, 0), 1);
  char buf[256];
  if (bar_m >= 1000)
    std::snprintf(buf, sizeof buf, "%g km", bar_m / 1000);
  else
    std::snprintf(buf, sizeof buf, "%g m", bar_m);
  text(fig, buf, {bx, by - bh - static_cast<int>(8 * fs)}, 0.8 * fs);

  // North arrow (grid north).
  const int ax = margin + static_cast<int>(20 * fs), ay = margin + static_cast<int>(70 * fs);
  const int al = static_cast<int>(55 * fs);
  cv::arrowedLine(fig, {ax, ay}, {ax, ay - al}, cv::Scalar(20, 20, 20), std::max(2, static_cast<int>(3 * fs)),
                  cv::LINE_AA, 0, 0.35);
  text(fig, "N", {ax - static_cast<int>(11 * fs), ay + static_cast<int>(32 * fs)}, 0.9 * fs, 2);

  // Panel.
  const int px = map.cols + margin;
  const int width = panel_w - 2 * margin;
  int y = margin + line_height(fs);
  for (const auto& l : wrap(o.title, 1.1 * fs, width)) {
    text(fig, l, {px, y}, 1.1 * fs, 2);
    y += line_height(1.1 * fs);
  }
  y += line_height(fs) / 2;
  const TerrainSummary sum = summarize_terrain(s);
  std::snprintf(buf, sizeof buf, "EPSG:%d, %g m cells, %d x %d", s.epsg, s.grid.cell_m, s.grid.cols, s.grid.rows);
  text(fig, buf, {px, y}, 0.75 * fs);
  y += line_height(fs);
  std::snprintf(buf, sizeof buf, "E %.0f-%.0f km, N %.0f-%.0f km", s.grid.west_m / 1000, s.grid.east_m() / 1000,
                s.grid.south_m() / 1000, s.grid.north_m / 1000);
  text(fig, buf, {px, y}, 0.75 * fs);
  y += line_height(fs);
  std::snprintf(buf, sizeof buf, "elevation %.0f to %.0f m AMSL", sum.min_elevation_m, sum.max_elevation_m);
  text(fig, buf, {px, y}, 0.75 * fs);
  y += 2 * line_height(fs);
  text(fig, "Land cover (share of cells)", {px, y}, 0.85 * fs, 2);
  y += line_height(fs) / 2;
  y = draw_land_class_legend(fig, {px, y}, fs, &s);
  y += line_height(fs);
  std::snprintf(buf, sizeof buf, "Hillshade: light from %.0f deg, %.0f deg high, z x%g", o.shading.azimuth_deg,
                o.shading.altitude_deg, o.shading.z_factor);
  for (const auto& l : wrap(buf, 0.65 * fs, width)) {
    text(fig, l, {px, y}, 0.65 * fs, 1, {80, 80, 80});
    y += line_height(0.8 * fs);
  }
  // Attributions, bottom-aligned.
  std::vector<std::string> lines;
  for (const auto& [key, value] : s.metadata)
    if (key.rfind("SKYRELAY_ATTRIBUTION_", 0) == 0)
      for (const auto& l : wrap(value, 0.55 * fs, width)) lines.push_back(l);
  const auto note = s.metadata.find("SKYRELAY_SYNTHETIC");
  if (note != s.metadata.end())
    for (const auto& l : wrap("Synthetic terrain: " + note->second, 0.55 * fs, width)) lines.push_back(l);
  int ay2 = h - margin - static_cast<int>(lines.size()) * line_height(0.7 * fs);
  if (!lines.empty()) {
    text(fig, "Data", {px, ay2 - line_height(0.7 * fs)}, 0.65 * fs, 2, {80, 80, 80});
    for (const auto& l : lines) {
      text(fig, l, {px, ay2 + line_height(0.7 * fs) / 2}, 0.55 * fs, 1, {80, 80, 80});
      ay2 += line_height(0.7 * fs);
    }
  }
  return fig;
}

void write_terrain_png(const TerrainStack& s, const std::filesystem::path& path, const TerrainFigureOptions& o) {
  const cv::Mat fig = terrain_figure_bgr(s, o);
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", fig, png)) throw RunError(path.string() + ": PNG encoding failed");
  write_file_atomic(path, png.data(), png.size());
}

}  // namespace skyrelay
