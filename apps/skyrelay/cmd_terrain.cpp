// `skyrelay terrain ...`: build the terrain stack from source rasters (prepare), report
// on one (info), or write a seeded synthetic one (synth).
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <sstream>

#include "cli.h"
#include "core/atomic_file.h"
#include "core/parse_text.h"
#include "terrain/crs.h"
#include "terrain/prepare.h"
#include "terrain/render.h"
#include "terrain/summary.h"
#include "terrain/synthetic.h"

namespace skyrelay::cli {
namespace {

/// Throws InputError if --out ends in the extension of a file written beside it (the
/// figure's .png, the summary's .json), which would then be written over the stack.
void require_sidecars_apart(const std::string& out, std::initializer_list<const char*> extensions) {
  const std::string ext = std::filesystem::path(out).extension().string();
  for (const char* e : extensions)
    if (ext == e)
      throw InputError("--out " + out + ": the stack's " + (ext == ".png" ? "figure" : "summary") + " is written beside it as " +
                       terrain_sidecar(out, e).string() + ", the same file; give the GeoTIFF a .tif name");
}
namespace fs = std::filesystem;

std::string format_extent(const PrepareOptions& o) {
  std::ostringstream os;
  os.precision(15);
  os << o.west_m << "," << o.south_m << "," << o.east_m << "," << o.north_m;
  return os.str();
}

/// Parses "E0,N0,E1,N1" into the options' extent.
void parse_extent(const std::string& text, PrepareOptions& o) {
  std::vector<double> v;
  for (const std::string_view field : split_fields(text, ',')) {  // "1,2,3,4," holds an empty fifth
    const std::optional<double> x = parse_decimal(field);
    if (!x) throw InputError("--extent: expected four numbers 'E0,N0,E1,N1', got '" + text + "'");
    v.push_back(*x);
  }
  if (v.size() != 4) throw InputError("--extent: expected four numbers 'E0,N0,E1,N1', got '" + text + "'");
  for (double x : v) require_finite(x, "--extent");
  o.west_m = v[0], o.south_m = v[1], o.east_m = v[2], o.north_m = v[3];
}


void add_prepare(CLI::App& terrain) {
  struct State {
    PrepareOptions options;
    std::string data, landcover, landmask, class_table, extent, out;
    std::vector<std::string> dems;
    bool keep_negative_land = false, force = false;
  };
  auto st = std::make_shared<State>();
  st->extent = format_extent(st->options);
  CLI::App* cmd = terrain.add_subcommand(
      "prepare",
      "Build the terrain stack: fuse DEMs (finest native cell wins; finer-than-grid DEMs averaged, coarser "
      "ones cubic), clamp ocean to 0 m, take the modal land-cover class per cell, and write OUT (3-band "
      "float32 GeoTIFF: elevation_m, landcover_class, dem_source) with OUT's .png (hillshade by land cover) "
      "and .json (summary) beside it. An existing OUT whose cache key matches the inputs and options is reused.");
  cmd->add_option("--data", st->data,
                  std::string("Data folder holding the default inputs (default: $SKYRELAY_DATA, then ") +
                      kShippedDataDir + " under the working directory, then under the checkout)");
  cmd->add_option("--dem", st->dems,
                  std::string("DEM raster, or directory of DEM tiles sharing one CRS and pixel size; any GDAL "
                              "format and CRS; repeat for several (where several have data, the finest wins) "
                              "(default: the data folder's ") +
                      kDefaultShannonDem + " and " + kDefaultGebcoDem + ")");
  cmd->add_option("--landcover", st->landcover,
                  std::string("Categorical land-cover raster (default: the data folder's ") + kDefaultLandcover + ")");
  cmd->add_option("--landmask", st->landmask,
                  std::string("Land mask raster, 0 ocean / 1 land / 2 inland water (default: the data folder's ") +
                      kDefaultLandmask + ")");
  cmd->add_option("--class-table", st->class_table,
                  std::string("CSV 'code,class,...' mapping land-cover codes to classes (default: ") +
                      kDefaultClassTable + " in the source tree)");
  cmd->add_option("--res", st->options.res_m, "Cell size of the output grid, m (> 0)")
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  cmd->add_option("--extent", st->extent,
                  "Output extent E0,N0,E1,N1 in the target CRS, m; snapped outwards to multiples of --res")
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  cmd->add_option("--epsg", st->options.epsg, "EPSG code of the target CRS: projected, in metres (a geographic CRS is refused)");
  cmd->add_flag("--keep-negative-land", st->keep_negative_land,
                "Keep fused heights below 0 m on land cells (default: raise them to 0 m; ocean is always 0 m)");
  cmd->add_option("--attribution", st->options.attributions,
                  "Attribution line for user-supplied data, written into the outputs' metadata; repeatable");
  cmd->add_flag("--force", st->force, "Rebuild even if OUT's cache key matches");
  cmd->add_option("--out", st->out, "Output GeoTIFF (its .png and .json go beside it)")->required();
  cmd->callback([st] {
    PrepareOptions o = st->options;
    if (!st->data.empty()) o.data_dir = st->data;
    for (const auto& d : st->dems) o.dems.emplace_back(d);
    if (!st->landcover.empty()) o.landcover = st->landcover;
    if (!st->landmask.empty()) o.landmask = st->landmask;
    if (!st->class_table.empty()) o.class_table = st->class_table;
    require_finite(o.res_m, "--res");
    if (o.res_m <= 0) throw InputError("--res " + std::to_string(o.res_m) + ": expected a positive cell size in m");
    parse_extent(st->extent, o);
    o.floor_land_at_sea_level = !st->keep_negative_land;
    const fs::path out = st->out;
    std::vector<FileFlag> inputs{{"--landcover", st->landcover}, {"--landmask", st->landmask},
                                 {"--class-table", st->class_table}};
    for (const auto& d : st->dems) inputs.emplace_back("--dem", d);
    require_sidecars_apart(st->out, {".png", ".json"});
    require_distinct_outputs({{"--out", st->out},
                              {"the stack's figure", terrain_sidecar(st->out, ".png").string()},
                              {"the stack's summary", terrain_sidecar(st->out, ".json").string()}},
                             inputs);
    const auto t0 = std::chrono::steady_clock::now();
    bool reused = false;
    if (st->force) {
      const TerrainStack s = prepare_terrain(o, progress());
      write_terrain_products(s, out);
      spdlog::info("terrain: rebuilt (--force)");
    } else {
      const PrepareResult r = prepare_terrain_cached(o, out, progress());
      reused = r.reused;
      spdlog::info("terrain: {} ({})", r.reused ? "cache hit, reused existing output" : "rebuilt", r.reason);
    }
    spdlog::info("terrain: {} {}, {}, {} in {:.2f} s", reused ? "checked" : "wrote", out.string(),
                 terrain_sidecar(out, ".png").string(), terrain_sidecar(out, ".json").string(), seconds_since(t0));
  });
}

void add_terrain_info(CLI::App& terrain) {
  struct State {
    std::string file;
    bool json = false;
  };
  auto st = std::make_shared<State>();
  CLI::App* cmd = terrain.add_subcommand("info", "Print a terrain stack's grid, extent, class shares and elevation stats");
  cmd->add_option("file", st->file, "Terrain stack GeoTIFF")->required();
  cmd->add_flag("--json", st->json, "Print the summary as JSON instead of text");
  cmd->callback([st] {
    const TerrainStack s = load_terrain_stack(st->file);
    const TerrainSummary sum = summarize_terrain(s);
    // With --json, stdout is the JSON document alone, so that it pipes into a parser.
    if (!st->json) std::fputs(("file      " + st->file + "\n").c_str(), stdout);
    std::fputs((st->json ? terrain_summary_json(s, sum) : format_terrain_summary(s, sum)).c_str(), stdout);
  });
}

void add_synth(CLI::App& terrain) {
  struct State {
    SyntheticTerrainOptions options;
    std::string origin, out;
    bool png = false;
  };
  auto st = std::make_shared<State>();
  {
    std::ostringstream os;
    os.precision(15);
    os << st->options.west_m << "," << st->options.north_m;
    st->origin = os.str();
  }
  CLI::App* cmd = terrain.add_subcommand(
      "synth", "Write a seeded synthetic terrain stack (fractal hills, a lake, a forest, a town); same seed, same bytes");
  cmd->add_option("--seed", st->options.seed, "Random seed")->check(non_negative_integer());
  cmd->add_option("--cols", st->options.cols, "Grid width, cells (>= 2)");
  cmd->add_option("--rows", st->options.rows, "Grid height, cells (>= 2)");
  cmd->add_option("--cell", st->options.cell_m, "Cell size, m");
  cmd->add_option("--origin", st->origin, "North-west corner E,N of the grid, m");
  cmd->add_option("--epsg", st->options.epsg, "EPSG code recorded as the stack's CRS: projected, in metres, true to scale over the grid");
  cmd->add_option("--base", st->options.base_m, "Height of the lowest ground, m AMSL");
  cmd->add_option("--relief", st->options.relief_m, "Height range of the hills, m");
  cmd->add_flag("--png", st->png, "Also write the hillshade figure beside OUT (.png)");
  cmd->add_option("--out", st->out, "Output GeoTIFF")->required();
  cmd->callback([st] {
    SyntheticTerrainOptions o = st->options;
    const auto [e, n] = parse_pair(st->origin, "--origin");
    o.west_m = e, o.north_m = n;
    const std::string epsg = "--epsg " + std::to_string(o.epsg);
    if (o.epsg <= 0) throw InputError(epsg + ": expected the EPSG code of a projected CRS in metres, such as 2157");
    if (st->png) require_sidecars_apart(st->out, {".png"});
    { AtomicOutput probe(st->out); }  // before the PNG, so that an unusable --out leaves nothing
    const TerrainStack s = make_synthetic_terrain(o);
    // The checks every reader of a stack makes, so that none is written that they refuse.
    require_metric_projected_crs(s.crs_wkt, epsg);
    require_true_scale_crs(s.crs_wkt, s.grid, epsg);
    if (st->png) write_terrain_png(s, terrain_sidecar(st->out, ".png"));
    write_terrain_stack(s, st->out);
    spdlog::info("terrain: wrote synthetic stack {} ({} x {} cells, seed {})", st->out, o.cols, o.rows, o.seed);
  });
}

}  // namespace

void add_terrain_commands(CLI::App& root) {
  CLI::App* terrain = add_family(root, "terrain");
  terrain->require_subcommand(1);
  add_prepare(*terrain);
  add_terrain_info(*terrain);
  add_synth(*terrain);
}

}  // namespace skyrelay::cli
