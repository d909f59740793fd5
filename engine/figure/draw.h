#pragma once
// What skyrelay's figures share, drawn with OpenCV: one font, text with and without a
// halo, word wrap, a scale bar, a north arrow, the land-cover colours, the shaded
// land-cover base map and its legend, the attribution block, and PNG output. Each figure
// (terrain, coverage, CS-FUB) keeps its own content in its own module.
//
// Text sizes are OpenCV font scales: 1.0 draws capitals about 22 px high. Every string is
// passed through ascii() before it is drawn.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/land_class.h"
#include "figure/hillshade.h"

namespace skyrelay::figure {

inline const cv::Scalar kInk(30, 30, 30);        ///< text and outlines (BGR)
inline const cv::Scalar kPaper(255, 255, 255);   ///< page background and text halos (BGR)
inline const cv::Scalar kNoteInk(80, 80, 80);    ///< secondary text: notes, attribution (BGR)

/// `text` made safe for OpenCV's Hershey fonts, which draw ASCII only: the copyright sign
/// becomes "(c)", en and em dashes become "-", any other non-ASCII character (a whole
/// UTF-8 sequence) becomes "?".
std::string ascii(const std::string& text);

/// `v` printed in fixed notation with `digits` decimals (figure labels); an infinite `v`
/// (k = inf) prints as "inf".
std::string fixed(double v, int digits);

/// Length for a scale bar: the largest 1, 2 or 5 times a power of ten that is at most
/// `max_m` (e.g. 3700 -> 2000, 5000 -> 5000, 0.3 -> 0.2). Throws InputError unless
/// `max_m` is finite and > 0.
double nice_length_m(double max_m);

/// A length as a scale-bar label: "2 km" from 1000 m up, else "500 m" (shortest form,
/// "%g").
std::string length_label(double length_m);

/// Baseline-to-baseline distance of lines of text at `scale`, pixels.
int line_height_px(double scale);

/// Width of `text` (after ascii()) drawn at `scale` and `thickness`, pixels.
int text_width_px(const std::string& text, double scale, int thickness = 1);

/// Draws `text` with its baseline starting at `origin`, anti-aliased, in the figures' font.
void text(cv::Mat& image, const std::string& text, cv::Point origin, double scale, const cv::Scalar& colour = kInk,
          int thickness = 1);

/// The same over a paper-coloured halo, for labels drawn over a map.
void halo_text(cv::Mat& image, const std::string& text, cv::Point origin, double scale,
               const cv::Scalar& colour = kInk, int thickness = 1);

/// Word-wraps `text` (after ascii(); words split at spaces) into lines no wider than
/// `width_px` at `scale`. A single word wider than that gets a line of its own.
std::vector<std::string> wrap(const std::string& text, double scale, int width_px);

/// Lower corner of a map that holds its scale bar.
enum class Corner { kBottomLeft, kBottomRight };

/// Draws a scale bar on a map of `m_per_px` metres per pixel: a half-filled bar of
/// nice_length_m(a fifth of the map's width) with its label above, on a paper box
/// `inset_px` from the map's edges in `corner`. `scale` is the label's text scale.
/// Returns the box. Throws InputError unless `m_per_px` is finite and > 0.
cv::Rect draw_scale_bar(cv::Mat& map, double m_per_px, Corner corner, int inset_px, double scale);

/// Draws a grid-north arrow with an "N" below it, its box's top-left corner at
/// `top_left`; `scale` is the text scale of the "N" (the arrow is about 60 px per unit of
/// scale). Returns the box.
cv::Rect draw_north_arrow(cv::Mat& map, cv::Point top_left, double scale);

/// Size of draw_north_arrow's box at `scale`.
cv::Size north_arrow_size(double scale);

/// The boxes of draw_scale_bar_and_north_arrow; `north_arrow` is empty where it was left out.
struct MapFurniture {
  cv::Rect scale_bar;
  cv::Rect north_arrow;
};

/// Draws the scale bar (draw_scale_bar, `bar_scale`) and grid north (draw_north_arrow,
/// `arrow_scale`) clear of each other, both `inset_px` from the map's edges. The bar goes in
/// `corner`, or in the other lower corner where only that one is clear of `keep_clear` (a
/// feature of the map such as a transmitter marker). The arrow goes in the top-left corner,
/// else the top-right one, else beside the bar (towards the map's middle), taking the first
/// of these that is also clear of `keep_clear` if any is; a map too small for any of these
/// places, inside it and clear of the bar, gets no arrow.
MapFurniture draw_scale_bar_and_north_arrow(cv::Mat& map, double m_per_px, Corner corner, int inset_px,
                                            double bar_scale, double arrow_scale, const cv::Rect& keep_clear = {});

/// Display colour (BGR) of a land-cover class; magenta for a code outside LandClass.
cv::Vec3b land_class_bgr(LandClass c);

/// The shaded land-cover base map, CV_8UC3, one pixel per cell: pixel (x, y) is element
/// y * cols + x of `shade` (hillshade() values) and `land_class` (LandClass codes), so
/// callers can overlay results in cell coordinates. Each class colour is scaled by
/// clamp(0.3 + 0.7 * shade / flat_hillshade(shading), 0, 1.35): flat ground keeps its
/// colour, slopes facing the light brighten, others darken; water is drawn flat.
/// `shading` must be the options that made `shade`. Throws RunError (an invariant) if
/// either array does not hold cols * rows values.
cv::Mat land_cover_base_map_bgr(std::span<const std::uint8_t> shade, std::span<const std::uint8_t> land_class,
                                int cols, int rows, const HillshadeOptions& shading = {});

/// Draws the land-cover legend (a swatch and the class name per class, with
/// "  12.3 %" after it if `share` gives each class's fraction of the cells) with its
/// top-left corner at `top_left`; `scale` is the labels' text scale. Returns the y just
/// below it. Throws RunError (an invariant) if `share` is neither empty nor one value
/// per class.
int draw_land_class_legend(cv::Mat& image, cv::Point top_left, double scale, std::span<const double> share = {});

/// Height of the block draw_attribution() draws for `lines`, pixels (0 for no lines).
int attribution_height_px(const std::vector<std::string>& lines, int width_px, double scale);

/// Draws the data attribution: a "Data" heading, then each of `lines` word-wrapped to
/// `width_px`, in the note colour, with the block's top-left corner at `top_left`;
/// `scale` is the lines' text scale. Draws nothing for no lines. Returns the block's
/// rectangle (attribution_height_px() high).
cv::Rect draw_attribution(cv::Mat& image, const std::vector<std::string>& lines, cv::Point top_left, int width_px,
                          double scale);

/// Encodes `image` as PNG and writes it to `path` atomically (core/atomic_file.h).
/// Throws RunError if the image is empty or encoding fails, InputError if the folder is
/// missing or not writable.
void write_png(const cv::Mat& image, const std::filesystem::path& path);

}  // namespace skyrelay::figure
