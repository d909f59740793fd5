#include "figure/draw.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"

namespace skyrelay::figure {
namespace {
constexpr int kFont = cv::FONT_HERSHEY_DUPLEX;

int px(double v) { return static_cast<int>(std::lround(v)); }
}  // namespace

std::string ascii(const std::string& s) {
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

std::string fixed(double v, int digits) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(digits);
  os << v;
  return os.str();
}

double nice_length_m(double max_m) {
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

std::string length_label(double length_m) {
  char buf[64];
  if (length_m >= 1000)
    std::snprintf(buf, sizeof buf, "%g km", length_m / 1000);
  else
    std::snprintf(buf, sizeof buf, "%g m", length_m);
  return buf;
}

int line_height_px(double scale) { return px(34 * scale); }

int text_width_px(const std::string& s, double scale, int thickness) {
  int base = 0;
  return cv::getTextSize(ascii(s), kFont, scale, thickness, &base).width;
}

void text(cv::Mat& img, const std::string& s, cv::Point origin, double scale, const cv::Scalar& colour,
          int thickness) {
  cv::putText(img, ascii(s), origin, kFont, scale, colour, thickness, cv::LINE_AA);
}

namespace {
/// Stroke width of halo_text's paper halo under text of `thickness` at `scale`.
int halo_thickness(double scale, int thickness) { return thickness + std::max(2, px(5 * scale)); }
}  // namespace

void halo_text(cv::Mat& img, const std::string& s, cv::Point origin, double scale, const cv::Scalar& colour,
               int thickness) {
  const std::string a = ascii(s);
  cv::putText(img, a, origin, kFont, scale, kPaper, halo_thickness(scale, thickness), cv::LINE_AA);
  cv::putText(img, a, origin, kFont, scale, colour, thickness, cv::LINE_AA);
}

std::vector<std::string> wrap(const std::string& s, double scale, int width_px) {
  std::vector<std::string> lines;
  std::string cur, word;
  auto flush_word = [&] {
    if (word.empty()) return;
    const std::string trial = cur.empty() ? word : cur + " " + word;
    if (!cur.empty() && text_width_px(trial, scale) > width_px) {
      lines.push_back(cur);
      cur = word;
    } else {
      cur = trial;
    }
    word.clear();
  };
  for (char c : ascii(s)) {
    if (c == ' ')
      flush_word();
    else
      word += c;
  }
  flush_word();
  if (!cur.empty()) lines.push_back(cur);
  return lines;
}

namespace {
/// draw_scale_bar's layout: its box, the bar's length and its label.
struct ScaleBarLayout {
  cv::Rect box;
  int bar_px = 0, pad = 0, bar_h = 0;
  std::string label;
};
ScaleBarLayout scale_bar_layout(const cv::Mat& map, double m_per_px, Corner corner, int inset_px, double scale) {
  if (!std::isfinite(m_per_px) || m_per_px <= 0)
    throw InputError("scale bar: " + std::to_string(m_per_px) + " m per pixel, expected a finite value > 0");
  ScaleBarLayout l;
  const double bar_m = nice_length_m(map.cols * m_per_px / 5.0);
  l.bar_px = std::max(1, px(bar_m / m_per_px));
  l.label = length_label(bar_m);
  l.pad = std::max(4, px(10 * scale));
  l.bar_h = px(12 * scale) + 1;
  const int lh = line_height_px(scale);
  const int w = std::max(l.bar_px, text_width_px(l.label, scale)) + 2 * l.pad, h = l.bar_h + lh + 2 * l.pad;
  const int x = corner == Corner::kBottomLeft ? inset_px : map.cols - inset_px - w;
  l.box = cv::Rect(x, map.rows - inset_px - h, w, h);
  return l;
}
}  // namespace

cv::Rect draw_scale_bar(cv::Mat& map, double m_per_px, Corner corner, int inset_px, double scale) {
  const ScaleBarLayout l = scale_bar_layout(map, m_per_px, corner, inset_px, scale);
  const cv::Rect& box = l.box;
  cv::rectangle(map, box, kPaper, cv::FILLED);
  const int bx = box.x + l.pad, by = box.y + box.height - l.pad;  // bar's lower-left corner
  cv::rectangle(map, {bx, by - l.bar_h, l.bar_px / 2, l.bar_h}, cv::Scalar(0, 0, 0), cv::FILLED);
  cv::rectangle(map, {bx, by - l.bar_h, l.bar_px, l.bar_h}, cv::Scalar(0, 0, 0), 1);
  text(map, l.label, {bx, by - l.bar_h - px(8 * scale)}, scale);
  return box;
}

namespace {
/// Where draw_north_arrow puts its parts, relative to its box's top-left corner; the box
/// holds the arrow, its head and the "N" with their paper halos.
struct NorthArrowLayout {
  cv::Size size;
  cv::Point tip, base, n_origin;
  int thick = 0;  ///< the arrow's stroke
  int halo = 0;   ///< its paper halo's stroke
};
constexpr double kArrowTip = 0.35;  ///< arrowhead length over the arrow's
constexpr int kNorthLetterThickness = 2;
NorthArrowLayout north_arrow_layout(double scale) {
  NorthArrowLayout l;
  const int len = px(60 * scale);
  l.thick = std::max(2, px(3 * scale));
  l.halo = l.thick + 4;
  const int head = static_cast<int>(std::ceil(kArrowTip * len * std::sqrt(0.5))) + l.halo / 2 + 1;  // head half-width
  int n_base = 0;
  const cv::Size n = cv::getTextSize("N", kFont, scale, halo_thickness(scale, kNorthLetterThickness), &n_base);
  const int w = std::max(n.width + 2, 2 * head + 1);
  l.tip = {w / 2, l.halo / 2 + 1};
  l.base = {w / 2, l.tip.y + len};
  l.n_origin = {(w - n.width) / 2 + 1, std::max(l.base.y + l.halo / 2 + 1, l.base.y + px(30 * scale) - n.height / 2) + n.height};
  l.size = {w, l.n_origin.y + n_base + 1};
  return l;
}
}  // namespace

cv::Size north_arrow_size(double scale) { return north_arrow_layout(scale).size; }

cv::Rect draw_north_arrow(cv::Mat& map, cv::Point top_left, double scale) {
  const NorthArrowLayout l = north_arrow_layout(scale);
  const cv::Point tip = top_left + l.tip, base = top_left + l.base;
  cv::arrowedLine(map, base, tip, kPaper, l.halo, cv::LINE_AA, 0, kArrowTip);
  cv::arrowedLine(map, base, tip, cv::Scalar(20, 20, 20), l.thick, cv::LINE_AA, 0, kArrowTip);
  halo_text(map, "N", top_left + l.n_origin, scale, cv::Scalar(20, 20, 20), kNorthLetterThickness);
  return {top_left, l.size};
}

MapFurniture draw_scale_bar_and_north_arrow(cv::Mat& map, double m_per_px, Corner corner, int inset_px,
                                            double bar_scale, double arrow_scale, const cv::Rect& keep_clear) {
  MapFurniture out;
  const Corner other = corner == Corner::kBottomLeft ? Corner::kBottomRight : Corner::kBottomLeft;
  if (!(scale_bar_layout(map, m_per_px, corner, inset_px, bar_scale).box & keep_clear).empty() &&
      (scale_bar_layout(map, m_per_px, other, inset_px, bar_scale).box & keep_clear).empty())
    corner = other;
  out.scale_bar = draw_scale_bar(map, m_per_px, corner, inset_px, bar_scale);
  const cv::Size a = north_arrow_size(arrow_scale);
  const cv::Rect& bar = out.scale_bar;
  const cv::Point beside = corner == Corner::kBottomLeft
                               ? cv::Point(bar.x + bar.width + inset_px, bar.y + bar.height - a.height)
                               : cv::Point(bar.x - inset_px - a.width, bar.y + bar.height - a.height);
  const cv::Rect whole(0, 0, map.cols, map.rows);
  const std::array<cv::Point, 3> places{cv::Point(inset_px, inset_px), cv::Point(map.cols - inset_px - a.width, inset_px),
                                        beside};
  for (const bool avoid : {true, false})  // clear of keep_clear where any place is, else where the bar allows
    for (const cv::Point tl : places) {
      const cv::Rect box(tl, a);
      if ((box & whole) == box && (box & bar).empty() && (!avoid || (box & keep_clear).empty())) {
        out.north_arrow = draw_north_arrow(map, tl, arrow_scale);
        return out;
      }
    }
  return out;
}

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

cv::Mat land_cover_base_map_bgr(std::span<const std::uint8_t> shade, std::span<const std::uint8_t> land_class,
                                int cols, int rows, const HillshadeOptions& shading) {
  SKYRELAY_CHECK(cols > 0 && rows > 0, "base map of an empty grid");
  const std::size_t n = static_cast<std::size_t>(cols) * rows;
  SKYRELAY_CHECK(shade.size() == n && land_class.size() == n, "base map arrays do not match cols x rows");
  const double flat = std::max(flat_hillshade(shading), 1.0);
  cv::Mat img(rows, cols, CV_8UC3);
  for (int r = 0; r < rows; ++r) {
    auto* row = img.ptr<cv::Vec3b>(r);
    for (int c = 0; c < cols; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * cols + c;
      const LandClass cls = static_cast<LandClass>(std::min<int>(land_class[i], kLandClassCount));
      const cv::Vec3b base = land_class_bgr(cls);
      // Flat ground keeps its class colour; slopes facing the light brighten, others darken.
      const double k = cls == LandClass::kWater ? 1.0 : std::clamp(0.3 + 0.7 * shade[i] / flat, 0.0, 1.35);
      for (int ch = 0; ch < 3; ++ch) row[c][ch] = cv::saturate_cast<std::uint8_t>(base[ch] * k);
    }
  }
  return img;
}

int draw_land_class_legend(cv::Mat& img, cv::Point tl, double scale, std::span<const double> share) {
  SKYRELAY_CHECK(share.empty() || share.size() == static_cast<std::size_t>(kLandClassCount),
                 "legend shares: one per land-cover class");
  const int sw = px(32 * scale), step = line_height_px(1.25 * scale) + px(7 * scale);
  int y = tl.y;
  for (int c = 0; c < kLandClassCount; ++c) {
    const auto cls = static_cast<LandClass>(c);
    const cv::Vec3b col = land_class_bgr(cls);
    cv::rectangle(img, {tl.x, y, sw, sw}, cv::Scalar(col[0], col[1], col[2]), cv::FILLED);
    cv::rectangle(img, {tl.x, y, sw, sw}, cv::Scalar(60, 60, 60), 1);
    std::string label = land_class_name(cls);
    std::replace(label.begin(), label.end(), '_', ' ');
    if (!share.empty()) label += "  " + fixed(100.0 * share[c], 1) + " %";
    text(img, label, {tl.x + sw + sw / 2, y + sw - px(5 * scale)}, scale);
    y += step;
  }
  return y;
}

namespace {
/// Heading and wrapped lines of an attribution block; empty for no lines.
std::vector<std::string> attribution_text(const std::vector<std::string>& lines, int width_px, double scale) {
  std::vector<std::string> out;
  for (const auto& l : lines)
    for (auto& w : wrap(l, scale, width_px)) out.push_back(std::move(w));
  return out;
}
int attribution_step_px(double scale) { return line_height_px(1.25 * scale); }
}  // namespace

int attribution_height_px(const std::vector<std::string>& lines, int width_px, double scale) {
  const std::size_t n = attribution_text(lines, width_px, scale).size();
  if (n == 0) return 0;
  const int step = attribution_step_px(scale);
  return static_cast<int>(n + 1) * step + step / 3;
}

cv::Rect draw_attribution(cv::Mat& img, const std::vector<std::string>& lines, cv::Point tl, int width_px,
                          double scale) {
  const std::vector<std::string> wrapped = attribution_text(lines, width_px, scale);
  if (wrapped.empty()) return {tl.x, tl.y, 0, 0};
  const int step = attribution_step_px(scale);
  int y = tl.y + step;
  text(img, "Data", {tl.x, y}, 1.15 * scale, kNoteInk, std::max(1, px(2.5 * scale)));  // bold where legible
  for (const auto& l : wrapped) {
    y += step;
    text(img, l, {tl.x, y}, scale, kNoteInk);
  }
  return {tl.x, tl.y, width_px, attribution_height_px(lines, width_px, scale)};
}

void write_png(const cv::Mat& image, const std::filesystem::path& path) {
  if (image.empty()) throw RunError(path.string() + ": empty figure, nothing to encode");
  std::vector<std::uint8_t> png;
  bool ok = false;
  try {
    ok = cv::imencode(".png", image, png);
  } catch (const cv::Exception& e) {
    throw RunError(path.string() + ": PNG encoding failed: " + e.what());
  }
  if (!ok) throw RunError(path.string() + ": PNG encoding failed");
  write_file_atomic(path, png.data(), png.size());
}

}  // namespace skyrelay::figure
