// The shared figure helpers: text, wrap, scale-bar lengths, the land-cover base map,
// the attribution block and atomic PNG output.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <limits>
#include <sstream>

#include "core/error.h"
#include "figure/draw.h"
#include "support/test_support.h"

namespace skyrelay::figure {
namespace {

/// Pixels of `image` inside `r` that are not white.
int inked_pixels(const cv::Mat& image, const cv::Rect& r) {
  int n = 0;
  const cv::Mat roi = image(r & cv::Rect(0, 0, image.cols, image.rows));
  for (int y = 0; y < roi.rows; ++y)
    for (int x = 0; x < roi.cols; ++x) n += roi.at<cv::Vec3b>(y, x) != cv::Vec3b(255, 255, 255);
  return n;
}

/// Pixels of `image` inside `r` that differ from `background`.
int changed_pixels(const cv::Mat& image, const cv::Vec3b& background, const cv::Rect& r) {
  int n = 0;
  const cv::Mat roi = image(r & cv::Rect(0, 0, image.cols, image.rows));
  for (int y = 0; y < roi.rows; ++y)
    for (int x = 0; x < roi.cols; ++x) n += roi.at<cv::Vec3b>(y, x) != background;
  return n;
}

std::vector<std::string> words_of(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

TEST(FigureText, AsciiAndScaleBarHelpers) {
  EXPECT_EQ(ascii("plain text 123"), "plain text 123");
  EXPECT_EQ(ascii("\xC2\xA9 EU \xE2\x80\x94 EEA \xE2\x80\x93 x"), "(c) EU - EEA - x");
  EXPECT_EQ(ascii("30\xE2\x80\xB3 caf\xC3\xA9"), "30? caf?");
  EXPECT_EQ(nice_length_m(3700), 2000);
  EXPECT_EQ(nice_length_m(5000), 5000);
  EXPECT_EQ(nice_length_m(1000), 1000);
  EXPECT_EQ(nice_length_m(999.9), 500);
  EXPECT_EQ(nice_length_m(19999), 10000);
  EXPECT_EQ(nice_length_m(76000), 50000);
  EXPECT_DOUBLE_EQ(nice_length_m(0.3), 0.2);
  for (double bad : {0.0, -5.0, std::nan(""), HUGE_VAL}) EXPECT_THROW(nice_length_m(bad), InputError) << bad;
  EXPECT_EQ(length_label(5000), "5 km");
  EXPECT_EQ(length_label(200), "200 m");
  EXPECT_EQ(length_label(1000), "1 km");
}

TEST(FigureText, FixedRoundsToTheDigitsAsked) {
  EXPECT_EQ(fixed(3.14159, 2), "3.14");
  EXPECT_EQ(fixed(-90.0, 0), "-90");
  EXPECT_EQ(fixed(2.5, 0), "2");  // round half to even, as printf does
  EXPECT_EQ(fixed(0.05, 1), "0.1");
  EXPECT_EQ(fixed(1234567.0, 1), "1234567.0");
  EXPECT_EQ(fixed(std::numeric_limits<double>::infinity(), 3), "inf");  // k = inf in the figures' legends
}

TEST(FigureText, WrapKeepsEveryWordAndTheWidth) {
  const std::string s = "Contains Copernicus data (c) European Union, Copernicus Land Monitoring Service "
                        "2018, European Environment Agency (EEA) \xE2\x80\x94 and OpenStreetMap contributors";
  for (int width : {120, 250, 600, 5000}) {
    const auto lines = wrap(s, 0.6, width);
    ASSERT_FALSE(lines.empty());
    std::string joined;
    for (const auto& l : lines) {
      EXPECT_TRUE(text_width_px(l, 0.6) <= width || words_of(l).size() == 1) << width << ": " << l;
      joined += (joined.empty() ? "" : " ") + l;
    }
    EXPECT_EQ(words_of(joined), words_of(ascii(s))) << width;
    if (width == 5000) {
      EXPECT_EQ(lines.size(), 1u);
    }
    if (width == 120) {
      EXPECT_GT(lines.size(), 5u);
    }
  }
  EXPECT_EQ(wrap("  ", 1.0, 100).size(), 0u);
  EXPECT_EQ(wrap("unbreakable", 1.0, 5), std::vector<std::string>{"unbreakable"});
}

TEST(FigureBaseMap, OnePixelPerCellFlatKeepsItsColourWaterStaysFlat) {
  // 3 x 2 cells; row-major shade and classes.
  const double flat = flat_hillshade({});
  const std::vector<std::uint8_t> shade{static_cast<std::uint8_t>(std::lround(flat)), 0, 255, 0, 255, 60};
  const std::vector<std::uint8_t> cls{1, 1, 1, 0, 0, 9};
  const cv::Mat img = land_cover_base_map_bgr(shade, cls, 3, 2);
  ASSERT_EQ(img.cols, 3);
  ASSERT_EQ(img.rows, 2);
  ASSERT_EQ(img.type(), CV_8UC3);
  const cv::Vec3b open = land_class_bgr(LandClass::kOpen);
  for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(img.at<cv::Vec3b>(0, 0)[ch], open[ch], 1);  // flat: its colour
  for (int ch = 0; ch < 3; ++ch) {
    EXPECT_EQ(img.at<cv::Vec3b>(0, 1)[ch], std::lround(open[ch] * 0.3));                          // in shadow
    const double lit = 0.3 + 0.7 * 255 / flat;  // 1.29: below the 1.35 cap
    EXPECT_EQ(img.at<cv::Vec3b>(0, 2)[ch], std::min<long>(255, std::lround(open[ch] * lit)));  // lit, saturated
  }
  EXPECT_EQ(img.at<cv::Vec3b>(1, 0), land_class_bgr(LandClass::kWater));  // water drawn flat, shade 0
  EXPECT_EQ(img.at<cv::Vec3b>(1, 1), land_class_bgr(LandClass::kWater));  // ... or 255
  const double k = 0.3 + 0.7 * 60 / flat;  // unknown code: magenta, shaded
  EXPECT_EQ(img.at<cv::Vec3b>(1, 2), cv::Vec3b(static_cast<std::uint8_t>(std::lround(255 * k)), 0, static_cast<std::uint8_t>(std::lround(255 * k))));
  EXPECT_THROW(land_cover_base_map_bgr(shade, cls, 2, 2), RunError);
}

TEST(FigureBaseMap, ClassColoursAreDistinct) {
  for (int a = 0; a < kLandClassCount; ++a)
    for (int b = a + 1; b < kLandClassCount; ++b)
      EXPECT_NE(land_class_bgr(static_cast<LandClass>(a)), land_class_bgr(static_cast<LandClass>(b))) << a << b;
}

TEST(FigureBlocks, AttributionIsDrawnInsideItsRectangle) {
  cv::Mat img(400, 500, CV_8UC3, kPaper);
  const std::vector<std::string> lines{"\xC2\xA9 Data provider one, a long attribution that has to wrap", "Two"};
  const cv::Rect r = draw_attribution(img, lines, {20, 150}, 300, 0.5);
  EXPECT_EQ(r.height, attribution_height_px(lines, 300, 0.5));
  EXPECT_GE(r.height, 4 * line_height_px(0.5));  // heading + at least three lines
  EXPECT_GT(inked_pixels(img, r), 200);
  // Nothing outside the block.
  EXPECT_EQ(inked_pixels(img, {0, 0, img.cols, r.y}), 0);
  EXPECT_EQ(inked_pixels(img, {0, r.y + r.height, img.cols, img.rows}), 0);
  EXPECT_EQ(inked_pixels(img, {r.x + r.width + 1, 0, img.cols, img.rows}), 0);
  // No lines: nothing drawn.
  cv::Mat blank(100, 100, CV_8UC3, kPaper);
  EXPECT_EQ(draw_attribution(blank, {}, {0, 0}, 100, 0.5).height, 0);
  EXPECT_EQ(attribution_height_px({}, 100, 0.5), 0);
  EXPECT_EQ(inked_pixels(blank, {0, 0, 100, 100}), 0);
}

TEST(FigureBlocks, ScaleBarNorthArrowAndLegendStayInTheirBoxes) {
  cv::Mat img(600, 800, CV_8UC3, cv::Scalar(0, 120, 0));
  const cv::Rect bar = draw_scale_bar(img, 25.0, Corner::kBottomLeft, 10, 0.6);  // 20 km map: 2 km bar, 80 px
  EXPECT_EQ(bar.x, 10);
  EXPECT_EQ(bar.y + bar.height, 590);
  EXPECT_GE(bar.width, 80);
  EXPECT_LT(bar.width, 120);
  EXPECT_EQ(img.at<cv::Vec3b>(bar.y + 1, bar.x + 1), cv::Vec3b(255, 255, 255));  // paper box
  EXPECT_EQ(img.at<cv::Vec3b>(bar.y - 1, bar.x + 1), cv::Vec3b(0, 120, 0));      // map untouched above it
  const cv::Rect right = draw_scale_bar(img, 25.0, Corner::kBottomRight, 10, 0.6);
  EXPECT_EQ(right.x + right.width, 790);
  EXPECT_EQ(right.size(), bar.size());
  EXPECT_THROW(draw_scale_bar(img, 0.0, Corner::kBottomLeft, 10, 0.6), InputError);

  cv::Mat white(300, 300, CV_8UC3, kPaper);
  const cv::Rect arrow = draw_north_arrow(white, {20, 20}, 0.8);
  EXPECT_GT(inked_pixels(white, arrow), 50);
  EXPECT_EQ(inked_pixels(white, {0, arrow.y + arrow.height + 4, 300, 300 - arrow.y - arrow.height - 4}), 0);

  cv::Mat page(400, 400, CV_8UC3, kPaper);
  const std::vector<double> share{0.1, 0.5, 0.2, 0.15, 0.05};
  const int below = draw_land_class_legend(page, {10, 10}, 0.6, share);
  EXPECT_GT(below, 10 + kLandClassCount * line_height_px(0.6));
  EXPECT_EQ(page.at<cv::Vec3b>(15, 15), land_class_bgr(LandClass::kWater));  // first swatch
  EXPECT_EQ(inked_pixels(page, {0, below, 400, 400 - below}), 0);
  EXPECT_THROW(draw_land_class_legend(page, {10, 10}, 0.6, std::vector<double>{1.0}), RunError);
}

TEST(FigureBlocks, ScaleBarAndNorthArrowKeepClearOfAMarkedFeature) {
  cv::Mat map(400, 400, CV_8UC3, cv::Scalar(0, 120, 0));
  const MapFurniture plain = draw_scale_bar_and_north_arrow(map, 25.0, Corner::kBottomLeft, 10, 0.5, 0.6);
  // A transmitter in the top-left corner: the arrow takes the top-right one.
  const cv::Rect top_left_tx(5, 5, 30, 30);
  MapFurniture f = draw_scale_bar_and_north_arrow(map, 25.0, Corner::kBottomLeft, 10, 0.5, 0.6, top_left_tx);
  EXPECT_EQ(f.north_arrow.tl(), cv::Point(400 - 10 - north_arrow_size(0.6).width, 10));
  EXPECT_EQ(f.scale_bar, plain.scale_bar);
  // One in the bottom-left corner: the bar takes the bottom-right one, the arrow stays.
  const cv::Rect bottom_left_tx(5, 365, 30, 30);
  f = draw_scale_bar_and_north_arrow(map, 25.0, Corner::kBottomLeft, 10, 0.5, 0.6, bottom_left_tx);
  EXPECT_TRUE((f.scale_bar & bottom_left_tx).empty());
  EXPECT_EQ(f.scale_bar.x + f.scale_bar.width, 390);
  EXPECT_EQ(f.north_arrow, plain.north_arrow);
  // Nowhere clear of it (it covers the map): the places of a map without it.
  f = draw_scale_bar_and_north_arrow(map, 25.0, Corner::kBottomLeft, 10, 0.5, 0.6, cv::Rect(0, 0, 400, 400));
  EXPECT_EQ(f.scale_bar, plain.scale_bar);
  EXPECT_EQ(f.north_arrow, plain.north_arrow);
}

TEST(FigureBlocks, NorthArrowStaysClearOfTheScaleBarOnThinMaps) {
  // Tall enough: the arrow keeps the top-left corner.
  cv::Mat tall(400, 400, CV_8UC3, cv::Scalar(0, 120, 0));
  MapFurniture f = draw_scale_bar_and_north_arrow(tall, 25.0, Corner::kBottomLeft, 10, 0.5, 0.6);
  EXPECT_EQ(f.north_arrow.tl(), cv::Point(10, 10));
  EXPECT_EQ(f.north_arrow.size(), north_arrow_size(0.6));
  // A thin strip (about 60 px tall): the arrow moves beside the bar, inside the map.
  const cv::Size a = north_arrow_size(0.6);
  const cv::Vec3b grey(128, 128, 128);  // neither ink nor paper: the halos count as drawn
  for (const Corner c : {Corner::kBottomLeft, Corner::kBottomRight}) {
    cv::Mat thin(a.height + 24, 900, CV_8UC3, grey);
    f = draw_scale_bar_and_north_arrow(thin, 25.0, c, 10, 0.5, 0.6);
    ASSERT_FALSE(f.north_arrow.empty());
    EXPECT_TRUE((f.north_arrow & f.scale_bar).empty());
    EXPECT_EQ(f.north_arrow & cv::Rect(0, 0, thin.cols, thin.rows), f.north_arrow);
    const int arrow_px = changed_pixels(thin, grey, f.north_arrow), bar_px = changed_pixels(thin, grey, f.scale_bar);
    const cv::Mat arrow = thin(f.north_arrow);
    int dark = 0;
    for (auto it = arrow.begin<cv::Vec3b>(); it != arrow.end<cv::Vec3b>(); ++it) dark += (*it)[0] < 60;
    EXPECT_GT(dark, 30) << "the arrow and its N are drawn";
    EXPECT_EQ(changed_pixels(thin, grey, {0, 0, thin.cols, thin.rows}), arrow_px + bar_px);  // each within its box
  }
  for (const double scale : {0.3, 0.6, 0.9, 1.5}) {  // the box holds every pixel the arrow changes
    cv::Mat m(400, 400, CV_8UC3, grey);
    const cv::Rect box = draw_north_arrow(m, {50, 50}, scale);
    EXPECT_EQ(changed_pixels(m, grey, box), changed_pixels(m, grey, {0, 0, 400, 400})) << scale;
  }
  // Too small for both: the bar alone.
  cv::Mat tiny(a.height, 3 * a.width, CV_8UC3, cv::Scalar(0, 120, 0));
  f = draw_scale_bar_and_north_arrow(tiny, 25.0, Corner::kBottomLeft, 2, 0.5, 0.6);
  EXPECT_TRUE(f.north_arrow.empty());
  EXPECT_FALSE(f.scale_bar.empty());
}

TEST(FigurePng, WritesAtomicallyAndLeavesNothingInABadFolder) {
  test::TempDir dir;
  cv::Mat img(20, 30, CV_8UC3, kPaper);
  text(img, "x", {5, 15}, 0.4);
  write_png(img, dir / "a.png");
  EXPECT_EQ(test::list_dir(dir.path()), std::vector<std::string>{"a.png"});
  const cv::Mat back = cv::imread((dir / "a.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(back.empty());
  EXPECT_EQ(cv::norm(back, img, cv::NORM_INF), 0.0);  // PNG is lossless

  EXPECT_THROW(write_png(img, dir / "missing" / "b.png"), InputError);
  EXPECT_THROW(write_png(cv::Mat(), dir / "c.png"), RunError);
  EXPECT_EQ(test::list_dir(dir.path()), std::vector<std::string>{"a.png"});
}

}  // namespace
}  // namespace skyrelay::figure
