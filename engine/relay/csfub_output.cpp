#include "relay/csfub_output.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "coverage/coverage.h"
#include "figure/draw.h"
#include "figure/hillshade.h"
#include "relay/reach.h"
#include "terrain/attribution.h"
#include "terrain/crs.h"

namespace skyrelay {
namespace {

using figure::fixed;
using figure::kInk;
using figure::kPaper;
using figure::text;

const cv::Scalar kServed(60, 170, 40);     // green (BGR)
const cv::Scalar kUnserved(40, 40, 215);   // red
const cv::Scalar kContour(200, 90, 20);    // blue
const cv::Scalar kPStar(0, 200, 255);      // amber
const cv::Scalar kBackhaul(120, 60, 20);   // dark blue
const cv::Scalar kNoBackhaul(150, 150, 150);

void draw_star(cv::Mat& img, cv::Point c, int r, cv::Scalar fill) {
  std::vector<cv::Point> pts;
  for (int k = 0; k < 10; ++k) {
    const double a = -kPi / 2 + k * kPi / 5;
    const double rr = (k % 2 == 0) ? r : r * 0.45;
    pts.emplace_back(c.x + static_cast<int>(std::lround(rr * std::cos(a))),
                     c.y + static_cast<int>(std::lround(rr * std::sin(a))));
  }
  cv::fillPoly(img, std::vector<std::vector<cv::Point>>{pts}, fill, cv::LINE_AA);
  cv::polylines(img, std::vector<std::vector<cv::Point>>{pts}, true, kInk, 2, cv::LINE_AA);
}

void draw_triangle(cv::Mat& img, cv::Point c, int r, cv::Scalar fill) {
  std::vector<cv::Point> pts{{c.x, c.y - r}, {c.x - r, c.y + r * 3 / 4}, {c.x + r, c.y + r * 3 / 4}};
  cv::fillPoly(img, std::vector<std::vector<cv::Point>>{pts}, fill, cv::LINE_AA);
  cv::polylines(img, std::vector<std::vector<cv::Point>>{pts}, true, kInk, 2, cv::LINE_AA);
}

void dashed_polyline(cv::Mat& img, const std::vector<cv::Point>& pts, cv::Scalar colour, int thick, double dash_px) {
  if (pts.size() < 2) return;
  double phase = 0;
  bool on = true;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    cv::Point2d a = pts[i], b = pts[(i + 1) % pts.size()];
    double len = cv::norm(b - a), pos = 0;
    while (pos < len) {
      const double step = std::min(dash_px - phase, len - pos);
      const cv::Point2d p0 = a + (b - a) * (pos / len), p1 = a + (b - a) * ((pos + step) / len);
      if (on) cv::line(img, p0, p1, colour, thick, cv::LINE_AA);
      pos += step;
      phase += step;
      if (phase >= dash_px) {
        phase = 0;
        on = !on;
      }
    }
  }
}

}  // namespace

void write_csfub_csv(const CsfubEpisode& ep, const UserTrajectories& users, const std::filesystem::path& path) {
  AtomicOutput out(path);
  {
    std::ofstream f(out.temp_path());
    if (!f) throw InputError(path.string() + ": cannot write");
    f << "t,time_s,n_star,feasibility,candidate,p_e_m,p_n_m,p_agl_m,p_z_m";
    for (int u = 0; u < users.users; ++u) f << ",u" << u << "_e_m,u" << u << "_n_m,u" << u << "_served";
    f << "\n";
    char buf[256];
    for (std::size_t t = 0; t < ep.steps.size(); ++t) {
      const CsfubResult& r = ep.steps[t];
      std::snprintf(buf, sizeof buf, "%zu,%.3f,%d,%s,%lld", t, t * users.dt_s, r.n_star, feasibility_name(r.feasibility),
                    r.candidate);
      f << buf;
      if (r.candidate >= 0) {
        std::snprintf(buf, sizeof buf, ",%.2f,%.2f,%.2f,%.2f", r.p_star.e_m, r.p_star.n_m, r.p_star_agl_m, r.p_star.z_m);
        f << buf;
      } else {
        f << ",,,,";
      }
      for (int u = 0; u < users.users; ++u) {
        const Point3& p = users.at(static_cast<int>(t), u);
        std::snprintf(buf, sizeof buf, ",%.2f,%.2f,%d", p.e_m, p.n_m, static_cast<int>((r.served_mask >> u) & 1u));
        f << buf;
      }
      f << "\n";
    }
    if (!f.flush()) throw RunError(path.string() + ": write failed");
  }
  out.commit();
}

void write_csfub_geojson(const CsfubEpisode& ep, const RelayWorld& world, const UserTrajectories& users,
                         const std::filesystem::path& path) {
  const Wgs84Transform tf = Wgs84Transform::for_stack(world.terrain());
  auto ll = [&](double e, double n) {
    const Point2 p = tf.inverse(e, n);
    return nlohmann::json::array({std::round(p.e_m * 1e7) / 1e7, std::round(p.n_m * 1e7) / 1e7});
  };
  nlohmann::json features = nlohmann::json::array();
  features.push_back({{"type", "Feature"},
                      {"properties", {{"kind", "base_station"}, {"mast_m", world.scenario().bs.mast_m}}},
                      {"geometry", {{"type", "Point"}, {"coordinates", ll(world.bs().e_m, world.bs().n_m)}}}});
  const int n = static_cast<int>(ep.steps.size());
  for (int u = 0; u < users.users; ++u) {
    nlohmann::json coords = nlohmann::json::array();
    for (int t = 0; t < n; ++t) coords.push_back(ll(users.at(t, u).e_m, users.at(t, u).n_m));
    features.push_back({{"type", "Feature"},
                        {"properties", {{"kind", "user"}, {"user", u}}},
                        {"geometry", {{"type", "LineString"}, {"coordinates", coords}}}});
  }
  for (int t = 0; t < n; ++t) {
    const CsfubResult& r = ep.steps[t];
    if (r.candidate < 0) continue;
    features.push_back({{"type", "Feature"},
                        {"properties",
                         {{"kind", "p_star"},
                          {"t", t},
                          {"n_star", r.n_star},
                          {"feasibility", feasibility_name(r.feasibility)},
                          {"agl_m", r.p_star_agl_m}}},
                        {"geometry", {{"type", "Point"}, {"coordinates", ll(r.p_star.e_m, r.p_star.n_m)}}}});
  }
  const nlohmann::json doc = {{"type", "FeatureCollection"},
                              {"properties", {{"scenario", world.scenario().name}, {"exact", ep.exact}}},
                              {"features", features}};
  write_file_atomic(path, doc.dump() + "\n");
}

int default_figure_step(const CsfubEpisode& ep) {
  const int mid = static_cast<int>(ep.steps.size() / 2);
  int best = -1;
  for (int t = 0; t < static_cast<int>(ep.steps.size()); ++t)
    if (ep.steps[t].feasibility == Feasibility::kPartial && (best < 0 || std::abs(t - mid) < std::abs(best - mid)))
      best = t;
  return best < 0 ? mid : best;
}

void validate_csfub_figure_options(const CsfubFigureOptions& options, int steps) {
  if (steps <= 0) throw InputError("CS-FUB figure: the episode has no steps");
  if (options.step >= steps || options.step < -1)
    throw InputError("CS-FUB figure: step " + std::to_string(options.step) + " is outside the episode's " +
                     std::to_string(steps) + " steps (0.." + std::to_string(steps - 1) + ", or -1)");
  if (options.px_per_cell < 2 || options.px_per_cell > 64)
    throw InputError("CS-FUB figure: " + std::to_string(options.px_per_cell) +
                     " pixels per region cell: expected 2..64");
}

void write_csfub_png(const CsfubEpisode& ep, const RelayWorld& world, const UserTrajectories& users,
                     std::span<const std::uint8_t> grid_backhaul, const CsfubFigureOptions& options,
                     const std::filesystem::path& path) {
  validate_csfub_figure_options(options, static_cast<int>(ep.steps.size()));
  const int t = options.step < 0 ? default_figure_step(ep) : options.step;
  const Scenario& s = world.scenario();
  const TerrainStack& terrain = world.terrain();
  const GridSpec& rg = world.region();
  const CsfubResult& r = ep.steps[t];
  const int ppc = options.px_per_cell;

  // ---- base map: hillshaded land cover of the region, scaled up -------------------------
  const cv::Mat full = figure::land_cover_base_map_bgr(hillshade(terrain.elevation_m, terrain.grid), terrain.landcover,
                                                       terrain.grid.cols, terrain.grid.rows);
  const int col0 = static_cast<int>(std::lround((rg.west_m - terrain.grid.west_m) / rg.cell_m));
  const int row0 = static_cast<int>(std::lround((terrain.grid.north_m - rg.north_m) / rg.cell_m));
  cv::Mat map;
  cv::resize(full(cv::Rect(col0, row0, rg.cols, rg.rows)), map, cv::Size(rg.cols * ppc, rg.rows * ppc), 0, 0,
             cv::INTER_CUBIC);
  auto px = [&](double e, double n) {
    return cv::Point2d((e - rg.west_m) / rg.cell_m * ppc, (rg.north_m - n) / rg.cell_m * ppc);
  };
  auto ipx = [&](double e, double n) {
    const cv::Point2d p = px(e, n);
    return cv::Point(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
  };

  // ---- candidates: a site is filled when any of its levels has backhaul ------------------
  const CandidateGrid cg = CandidateGrid::from_scenario(s, rg);
  const cv::Scalar level_colour[4] = {kNoBackhaul, cv::Scalar(230, 190, 140), cv::Scalar(200, 130, 60), kBackhaul};
  const std::size_t levels = cg.levels_agl_m.size();
  auto colour_for = [&](std::size_t n_ok) { return level_colour[std::min<std::size_t>(3, n_ok == levels ? 3 : n_ok)]; };
  if (options.draw_candidates) {
    const int rad = std::max(1, ppc / 7);
    for (std::size_t site = 0; site < cg.sites(); ++site) {
      std::size_t n_ok = 0;
      if (grid_backhaul.size() == cg.size())
        for (std::size_t l = 0; l < levels; ++l) n_ok += grid_backhaul[cg.index(site, l)] != 0;
      const Point2 p = cg.position(site);
      if (n_ok > 0)
        cv::circle(map, ipx(p.e_m, p.n_m), rad + 1, colour_for(n_ok), cv::FILLED, cv::LINE_AA);
      else
        cv::circle(map, ipx(p.e_m, p.n_m), rad, kNoBackhaul, 1, cv::LINE_AA);
    }
  }

  // ---- tau_a access contour of p* ---------------------------------------------------------
  bool contour_drawn = false;
  if (r.candidate >= 0) {
    CoverageOptions co;
    co.tx_itm = {r.p_star.e_m, r.p_star.n_m};
    co.tx_agl_m = r.p_star_agl_m;
    co.rx_agl_m = s.users.height_m;
    co.radius_m = access_range_bound_m(s, 0.0);
    co.budget = world.access_budget();
    co.model = world.access_links().model();
    const CoverageRaster cov = compute_coverage(world.access_links(), co);
    cv::Mat rssi(rg.rows, rg.cols, CV_32F);
    for (int row = 0; row < rg.rows; ++row)
      for (int col = 0; col < rg.cols; ++col) {
        const float v = cov.rssi_dbm[terrain.grid.index(col0 + col, row0 + row)];
        rssi.at<float>(row, col) = std::isfinite(v) ? v : -300.0f;
      }
    // Upsample the RSSI (cell centres at pixel centres), threshold, trace.
    cv::Mat big;
    cv::resize(rssi, big, map.size(), 0, 0, cv::INTER_LINEAR);
    cv::Mat mask = big >= static_cast<float>(s.link.tau_access_dbm);
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(mask, contours, cv::RETR_LIST, cv::CHAIN_APPROX_SIMPLE);
    for (const auto& c : contours) {
      if (c.size() < 3) continue;
      dashed_polyline(map, c, kPaper, 5, 14.0);
      dashed_polyline(map, c, kContour, 3, 14.0);
      contour_drawn = true;
    }
  }

  // ---- users: recent track, then served/unserved markers ----------------------------------
  const int tail = std::min(t, 120);
  for (int u = 0; u < users.users; ++u) {
    std::vector<cv::Point> track;
    for (int k = t - tail; k <= t; ++k) track.push_back(ipx(users.at(k, u).e_m, users.at(k, u).n_m));
    if (track.size() >= 2) cv::polylines(map, track, false, kInk, 1, cv::LINE_AA);
  }
  const int user_r = std::max(6, ppc / 2 + 2);
  for (int u = 0; u < users.users; ++u) {
    const Point3& q = users.at(t, u);
    const bool served = (r.served_mask >> u) & 1u;
    const cv::Point c = ipx(q.e_m, q.n_m);
    cv::circle(map, c, user_r, served ? kServed : kUnserved, cv::FILLED, cv::LINE_AA);
    cv::circle(map, c, user_r, kInk, 2, cv::LINE_AA);
    text(map, std::to_string(u), {c.x - user_r / 2, c.y + user_r / 2}, 0.45 * user_r / 8.0, kPaper, 2);
  }
  draw_triangle(map, ipx(world.bs().e_m, world.bs().n_m), std::max(9, ppc), cv::Scalar(40, 40, 40));
  if (r.candidate >= 0) draw_star(map, ipx(r.p_star.e_m, r.p_star.n_m), std::max(11, ppc + 2), kPStar);

  // Scale bar in the lower-right corner, grid north in the upper-left where it fits.
  figure::draw_scale_bar_and_north_arrow(map, rg.cell_m / ppc, figure::Corner::kBottomRight, 12, 0.5, 0.6);

  // ---- legend panel ------------------------------------------------------------------------
  // The terrain's own CRS, for the coordinates and the footer.
  const std::string crs_short = terrain.epsg == 2157 ? "ITM"
                                : terrain.epsg > 0   ? "EPSG:" + std::to_string(terrain.epsg)
                                                     : "(terrain CRS)";
  const std::string crs_long = terrain.epsg == 2157 ? "ITM (EPSG:2157)"
                               : terrain.epsg > 0   ? "EPSG:" + std::to_string(terrain.epsg)
                                                    : "a CRS without an EPSG code";
  const int panel_w = 430;
  cv::Mat fig(std::max(map.rows, 640), map.cols + panel_w, CV_8UC3, kPaper);
  map.copyTo(fig(cv::Rect(0, 0, map.cols, map.rows)));
  cv::rectangle(fig, {0, 0}, {map.cols - 1, map.rows - 1}, kInk, 1);
  const int x = map.cols + 24;
  int y = 40;
  text(fig, "CS-FUB map: " + s.name, {x, y}, 0.8, kInk, 2);
  y += 34;
  text(fig, "t = " + fixed(t * users.dt_s, 0) + " s" + (ep.exact ? "  (exact mode)" : "  (cached mode)"), {x, y}, 0.6);
  y += 30;
  text(fig, "N* = " + std::to_string(r.n_star) + " of " + std::to_string(users.users) + " users (" +
                feasibility_name(r.feasibility) + ")",
       {x, y}, 0.6, kInk, 2);
  y += 28;
  if (r.candidate >= 0) {
    text(fig, "p* = (" + fixed(r.p_star.e_m, 0) + ", " + fixed(r.p_star.n_m, 0) + ") " + crs_short + ",", {x, y}, 0.5);
    y += 22;
    text(fig, "     " + fixed(r.p_star_agl_m, 0) + " m AGL", {x, y}, 0.5);
  } else {
    text(fig, "p*: none (no candidate serves a user)", {x, y}, 0.5);
  }
  y += 40;
  auto entry = [&](auto draw, const std::string& label) {
    draw(cv::Point(x + 14, y - 6));
    text(fig, label, {x + 40, y}, 0.55);
    y += 34;
  };
  entry([&](cv::Point c) { draw_star(fig, c, 12, kPStar); }, "p*: best candidate");
  entry([&](cv::Point c) {
          cv::circle(fig, c, 9, kServed, cv::FILLED, cv::LINE_AA);
          cv::circle(fig, c, 9, kInk, 2, cv::LINE_AA);
        },
        "user served");
  entry([&](cv::Point c) {
          cv::circle(fig, c, 9, kUnserved, cv::FILLED, cv::LINE_AA);
          cv::circle(fig, c, 9, kInk, 2, cv::LINE_AA);
        },
        "user not served");
  entry([&](cv::Point c) { draw_triangle(fig, c, 11, cv::Scalar(40, 40, 40)); },
        "base station (" + fixed(s.bs.mast_m, 0) + " m mast)");
  entry([&](cv::Point c) { cv::circle(fig, c, 4, colour_for(levels), cv::FILLED, cv::LINE_AA); },
        "candidate site, backhaul at every level");
  if (levels > 1)
    entry([&](cv::Point c) { cv::circle(fig, c, 4, colour_for(1), cv::FILLED, cv::LINE_AA); },
          "candidate site, backhaul at some levels");
  entry([&](cv::Point c) { cv::circle(fig, c, 3, kNoBackhaul, 1, cv::LINE_AA); }, "candidate site, no backhaul");
  entry([&](cv::Point c) {
          dashed_polyline(fig, {c + cv::Point(-14, 0), c + cv::Point(14, 0)}, kContour, 3, 8.0);
        },
        fixed(s.link.tau_access_dbm, 0) + " dBm access contour of p*" + (contour_drawn ? "" : " (none)"));
  entry([&](cv::Point c) { cv::line(fig, c + cv::Point(-14, 0), c + cv::Point(14, 0), kInk, 1, cv::LINE_AA); },
        "user track (last " + fixed(tail * users.dt_s, 0) + " s)");
  y += 6;
  text(fig, "Candidates: " + std::to_string(cg.size()) + " (" + fixed(s.candidates.spacing_m, 0) + " m grid x " +
                std::to_string(cg.levels_agl_m.size()) + " levels)",
       {x, y}, 0.5);
  y += 24;
  std::string lv = "levels AGL:";
  for (double a : cg.levels_agl_m) lv.append(" ").append(fixed(a, 0));
  text(fig, lv + " m", {x, y}, 0.5);
  y += 24;
  text(fig, "tau_a = tau_b = " + fixed(s.link.tau_access_dbm, 0) + " / " + fixed(s.link.tau_backhaul_dbm, 0) + " dBm",
       {x, y}, 0.5);
  y += 24;
  text(fig, std::string("access ") + obstruction_model_name(s.link.access_model) + ", backhaul " +
                obstruction_model_name(s.link.backhaul_model),
       {x, y}, 0.5);
  y += 24;
  text(fig, "k = " + fixed(s.link.k_factor, 3) + ", " + fixed(s.link.freq_ghz, 1) + " GHz",
       {x, y}, 0.5);
  y += 36;
  const auto b = ep.breakdown();
  const double n = static_cast<double>(ep.steps.size());
  text(fig, "Episode breakdown (" + std::to_string(ep.steps.size()) + " steps):", {x, y}, 0.55, kInk, 2);
  y += 26;
  text(fig, "full " + fixed(100 * b[2] / n, 1) + " %   partial " + fixed(100 * b[1] / n, 1) + " %   none " +
                fixed(100 * b[0] / n, 1) + " %",
       {x, y}, 0.5);
  // The page grows where the panel needs more room than the map.
  const int min_rows = fig.rows;
  auto ensure_rows = [&](int rows) {
    if (rows <= fig.rows) return;
    cv::Mat taller;
    cv::copyMakeBorder(fig, taller, 0, rows - fig.rows, 0, 0, cv::BORDER_CONSTANT, kPaper);
    fig = taller;
  };
  y += 40;
  text(fig, "Land cover (base map)", {x, y}, 0.55, kInk, 2);
  y += 12;
  ensure_rows(y + 40 * kLandClassCount);  // more than the legend's rows need; cut below
  y = figure::draw_land_class_legend(fig, {x, y}, 0.5);
  y += 24;
  text(fig, "Terrain: " + std::to_string(static_cast<int>(rg.cell_m)) + " m cells, " + crs_long, {x, y}, 0.45);
  // Data attribution below.
  y += 8;
  const std::vector<std::string> attribution = attribution_lines(terrain);
  const int attribution_w = panel_w - 48;
  const int need_rows = std::max(min_rows, y + figure::attribution_height_px(attribution, attribution_w, 0.4) + 12);
  ensure_rows(need_rows);
  fig = fig(cv::Rect(0, 0, fig.cols, need_rows)).clone();
  figure::draw_attribution(fig, attribution, {x, y}, attribution_w, 0.4);
  figure::write_png(fig, path);
}

void write_breakdown_png(const CsfubBreakdown& b, const std::string& title, const std::filesystem::path& path) {
  if (b.episodes.empty()) throw InputError("breakdown figure: no episodes");
  const double scale = 0.55;
  const int lh = figure::line_height_px(scale);
  const int bar_h = std::max(14, lh), gap = 6, left = 110, bar_w = 560, top = 3 * lh + 10;
  const int rows = static_cast<int>(b.episodes.size()) + 1;
  const int height = top + rows * (bar_h + gap) + gap + 3 * lh + 20;
  const std::string subtitle = "share of steps per feasibility class of N*(t), per episode (seed) and for all episodes";
  const char* names[3] = {"none achievable (N* = 0)", "partial (0 < N* < U)", "full (N* = U)"};
  int legend_w = left;
  for (const char* n : names) legend_w += bar_h + 12 + figure::text_width_px(n, scale);
  const int width = std::max({left + bar_w + 40, 20 + figure::text_width_px(title, scale * 1.2),
                              20 + figure::text_width_px(subtitle, scale), legend_w + 10});
  cv::Mat img(height, width, CV_8UC3, figure::kPaper);
  figure::text(img, title, {10, lh + 4}, scale * 1.2, figure::kInk, 1);
  figure::text(img, subtitle, {10, 2 * lh + 8}, scale, figure::kNoteInk);
  const cv::Scalar colours[3] = {cv::Scalar(40, 39, 214), cv::Scalar(0, 191, 255), cv::Scalar(44, 160, 44)};  // none, partial, full (BGR)
  const auto bar = [&](int row, const FeasibilityCounts& c, const std::string& label) {
    const int y = top + row * (bar_h + gap);
    const double n = static_cast<double>(c[0] + c[1] + c[2]);
    figure::text(img, label, {10, y + bar_h - 3}, scale);
    int x = left;
    for (int k : {2, 1, 0}) {  // full, partial, none from the left
      const int w = n > 0 ? static_cast<int>(std::lround(bar_w * static_cast<double>(c[k]) / n)) : 0;
      cv::rectangle(img, cv::Rect(x, y, std::min(w, left + bar_w - x), bar_h), colours[k], cv::FILLED);
      x += w;
    }
    cv::rectangle(img, cv::Rect(left, y, bar_w, bar_h), figure::kInk, 1);
  };
  for (std::size_t i = 0; i < b.episodes.size(); ++i) bar(static_cast<int>(i), b.episodes[i], "seed " + std::to_string(b.seeds[i]));
  bar(static_cast<int>(b.episodes.size()), b.total, "all");
  // Axis ticks (0, 50, 100 %) and the legend.
  const int axis_y = top + rows * (bar_h + gap) + lh;
  for (int pct : {0, 25, 50, 75, 100}) {
    const int x = left + bar_w * pct / 100;
    const std::string t = std::to_string(pct) + " %";
    figure::text(img, t, {x - figure::text_width_px(t, scale) / 2, axis_y}, scale, figure::kNoteInk);
  }
  int x = left;
  const int ly = axis_y + lh + 8;
  for (int k : {2, 1, 0}) {
    cv::rectangle(img, cv::Rect(x, ly - bar_h + 4, bar_h, bar_h - 4), colours[k], cv::FILLED);
    figure::text(img, names[k], {x + bar_h + 4, ly}, scale);
    x += bar_h + 12 + figure::text_width_px(names[k], scale);
  }
  figure::write_png(img, path);
}

}  // namespace skyrelay

