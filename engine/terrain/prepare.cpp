#include "terrain/prepare.h"

#include <gdal_utils.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <set>
#include <fstream>
#include <sstream>
#include <system_error>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/provenance.h"
#include "core/version.h"
#include "terrain/class_table.h"
#include "terrain/crs.h"
#include "terrain/gdal_env.h"
#include "terrain/gdal_raii.h"
#include "terrain/render.h"
#include "terrain/summary.h"

namespace skyrelay {
namespace fs = std::filesystem;

namespace {

constexpr const char* kCacheKeyItem = "SKYRELAY_CACHE_KEY";
/// The stack's content hash (grid and bands, TerrainStack::content_hash) as built: an
/// output whose key matches is reused only if it still hashes to it (a stack edited in a
/// GIS keeps its metadata).
constexpr const char* kContentHashItem = "SKYRELAY_CONTENT_SHA256";
/// Attribution of the files of the Ireland data folder, recognised by content (their
/// SHA-256, as in its PROVENANCE.md), so that a renamed copy keeps its credit and another
/// file under a shipped name gets none.
struct KnownSource {
  const char* file;  ///< its name in the data folder
  const char* sha256;
  const char* attribution;
};
constexpr KnownSource kKnownSources[] = {
    {kDefaultGebcoDem, "5abe823f2e99b09bdcc7058f49e9266cee3c4e8a1e0119f76b6be1e909e89b94",
     "GEBCO_2014 Grid, version 20150318, www.gebco.net"},
    {kDefaultShannonDem, "0052c9686607bd7dcf5f0bcba7ea70432b0aac54ba1005488e1788c0ea8512c3",
     "Terrain Tiles (Mapzen/Tilezen, AWS Open Data) \xE2\x80\x94 SRTM courtesy of NASA/USGS"},
    {kDefaultLandcover, "b4cf5226f7cb2334301ba1256dac8f6dae2d233f3faf57144ebcd885e4d972ab",
     "\xC2\xA9 European Union, Copernicus Land Monitoring Service 2018, European Environment Agency (EEA)"},
    {kDefaultLandmask, "d203ae2dff17b623408d82e115aa9f17d875178c1f3da3bed8d2e1537b3c8743",
     "GSHHG 2.3.7 full resolution (Wessel & Smith; Debian gmt-gshhg-full), LGPL-3+"},
};

/// Owners of the option blocks of GDAL's utility functions (freed on every path).
struct WarpOptionsFree {
  void operator()(GDALWarpAppOptions* o) const noexcept { GDALWarpAppOptionsFree(o); }
};
struct TranslateOptionsFree {
  void operator()(GDALTranslateOptions* o) const noexcept { GDALTranslateOptionsFree(o); }
};
struct VrtOptionsFree {
  void operator()(GDALBuildVRTOptions* o) const noexcept { GDALBuildVRTOptionsFree(o); }
};
using WarpOptionsPtr = std::unique_ptr<GDALWarpAppOptions, WarpOptionsFree>;
using TranslateOptionsPtr = std::unique_ptr<GDALTranslateOptions, TranslateOptionsFree>;
using VrtOptionsPtr = std::unique_ptr<GDALBuildVRTOptions, VrtOptionsFree>;

std::string fmt_num(double v) {
  std::ostringstream os;
  os.precision(15);
  os << v;
  return os.str();
}

void add_unique(std::vector<fs::path>& v, const fs::path& p) {
  const fs::path n = fs::absolute(p).lexically_normal();
  if (std::find(v.begin(), v.end(), n) == v.end()) v.push_back(n);
}

/// Checkouts holding the running executable (found by walking up from /proc/self/exe),
/// then the source tree this library was built from.
std::vector<fs::path> source_roots() {
  std::vector<fs::path> roots;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    for (fs::path d = exe.parent_path(); !d.empty() && d != d.root_path(); d = d.parent_path()) {
      if (fs::exists(d / "CMakeLists.txt", ec) && fs::is_directory(d / "engine" / "terrain", ec)) {
        add_unique(roots, d);
        break;
      }
    }
  }
#ifdef SKYRELAY_SOURCE_DIR
  if (fs::is_directory(SKYRELAY_SOURCE_DIR, ec)) add_unique(roots, SKYRELAY_SOURCE_DIR);
#endif
  return roots;
}

bool is_raster_file(const fs::path& p) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) return false;
  return GDALIdentifyDriverEx(p.c_str(), GDAL_OF_RASTER, nullptr, nullptr) != nullptr;
}

/// Raster files of a tile directory, sorted by name.
std::vector<fs::path> tile_files(const fs::path& dir) {
  ensure_gdal_ready();
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (is_raster_file(e.path())) files.push_back(e.path());
  if (ec) throw InputError(dir.string() + ": cannot list directory (" + ec.message() + ")");
  std::sort(files.begin(), files.end());
  if (files.empty()) throw InputError(dir.string() + ": directory holds no GDAL-readable raster tiles");
  return files;
}

TerrainInput resolve_input(const std::string& role, const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path.string() + ": file not found (" + role + ")");
  TerrainInput in{role, path, ""};
  if (fs::is_directory(path, ec)) {
    if (role != "dem") throw InputError(path.string() + ": is a directory, expected a " + role + " file");
    Sha256 h;
    for (const auto& f : tile_files(path)) {
      in.tile_sha256.push_back(sha256_file_hex(f));
      h.update(f.filename().string()).update(std::string_view("\0", 1));
      h.update(in.tile_sha256.back()).update("\n");
    }
    in.sha256 = h.hex();
  } else {
    in.sha256 = sha256_file_hex(path);
  }
  return in;
}

/// Opens a DEM: a raster file, or a directory of tiles as an in-memory VRT mosaic.
gdal::DatasetPtr open_dem(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_directory(path, ec)) return gdal::open_raster(path, true);
  const auto files = tile_files(path);
  // GDALBuildVRT skips a tile in another CRS, and resamples tiles of several pixel sizes
  // to their average one with nearest neighbour: a folder's tiles must share both.
  double gt0[6] = {};
  std::unique_ptr<OGRSpatialReference> srs0;
  for (const auto& f : files) {
    gdal::DatasetPtr ds = gdal::open_raster(f, true);  // one-line error for a bad tile
    double gt[6];
    ds->GetGeoTransform(gt);
    const OGRSpatialReference* srs = ds->GetSpatialRef();
    if (!srs0) {
      srs0 = std::make_unique<OGRSpatialReference>(*srs);
      std::copy(gt, gt + 6, gt0);
      continue;
    }
    const std::string tail = "; a folder's tiles must share their CRS and pixel size (pass other tiles as their own --dem)";
    if (!srs->IsSame(srs0.get()))
      throw InputError(f.string() + ": its CRS differs from that of " + files.front().filename().string() +
                       " in the same tile folder" + tail);
    auto differs = [](double a, double b) { return std::abs(a - b) > 1e-9 * std::max(std::abs(a), std::abs(b)); };
    if (differs(gt[1], gt0[1]) || differs(gt[5], gt0[5]) || gt[2] != 0.0 || gt[4] != 0.0 || gt0[2] != 0.0 ||
        gt0[4] != 0.0)
      throw InputError(f.string() + ": pixel size " + fmt_num(gt[1]) + " x " + fmt_num(-gt[5]) + ", " +
                       files.front().filename().string() + " in the same tile folder has " + fmt_num(gt0[1]) + " x " +
                       fmt_num(-gt0[5]) + tail);
  }
  std::vector<std::string> names;
  for (const auto& f : files) names.push_back(f.string());
  std::vector<const char*> cnames;
  for (const auto& n : names) cnames.push_back(n.c_str());
  const VrtOptionsPtr opts(GDALBuildVRTOptionsNew(nullptr, nullptr));
  if (!opts) throw RunError("GDALBuildVRT options rejected: " + gdal::last_error_line());
  int usage_error = 0;
  CPLErrorReset();
  GDALDatasetH vrt =
      GDALBuildVRT("", static_cast<int>(cnames.size()), nullptr, cnames.data(), opts.get(), &usage_error);
  if (!vrt) throw InputError(path.string() + ": cannot mosaic the tiles (" + gdal::last_error_line() + ")");
  return gdal::DatasetPtr(GDALDataset::FromHandle(vrt));
}

/// Ground size (m, in the target CRS) of one native pixel of `src`, measured at the
/// target grid's centre if the source covers it, else at the source's centre.
struct NativeCell {
  double dx_m = 0, dy_m = 0;
  [[nodiscard]] double cell_m() const { return std::sqrt(dx_m * dy_m); }
};

NativeCell native_cell(GDALDataset& src, const std::string& name, const OGRSpatialReference& target,
                       const GridSpec& grid) {
  OGRSpatialReference src_srs(*src.GetSpatialRef());
  src_srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  OGRSpatialReference dst_srs(target);
  dst_srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  std::unique_ptr<OGRCoordinateTransformation> fwd(OGRCreateCoordinateTransformation(&src_srs, &dst_srs));
  std::unique_ptr<OGRCoordinateTransformation> inv(OGRCreateCoordinateTransformation(&dst_srs, &src_srs));
  if (!fwd || !inv)
    throw InputError(name + ": cannot transform its CRS to the target CRS (" + gdal::last_error_line() + ")");
  double gt[6], igt[6];
  src.GetGeoTransform(gt);
  if (!GDALInvGeoTransform(gt, igt)) throw InputError(name + ": geotransform is not invertible");
  const double cols = src.GetRasterXSize(), rows = src.GetRasterYSize();
  double px = cols / 2, py = rows / 2;
  const Point2 c = grid.centre();
  double x = c.e_m, y = c.n_m;
  if (inv->Transform(1, &x, &y)) {
    const double qx = igt[0] + igt[1] * x + igt[2] * y, qy = igt[3] + igt[4] * x + igt[5] * y;
    if (qx >= 0 && qy >= 0 && qx + 1 <= cols && qy + 1 <= rows) px = std::floor(qx), py = std::floor(qy);
  }
  double xs[3], ys[3];
  const double pxs[3] = {px, px + 1, px}, pys[3] = {py, py, py + 1};
  for (int k = 0; k < 3; ++k) {
    xs[k] = gt[0] + gt[1] * pxs[k] + gt[2] * pys[k];
    ys[k] = gt[3] + gt[4] * pxs[k] + gt[5] * pys[k];
  }
  if (!fwd->Transform(3, xs, ys) || !std::isfinite(xs[0]) || !std::isfinite(xs[1]) || !std::isfinite(xs[2]))
    throw InputError(name + ": cannot transform its pixels to the target CRS");
  NativeCell nc;
  nc.dx_m = std::hypot(xs[1] - xs[0], ys[1] - ys[0]);
  nc.dy_m = std::hypot(xs[2] - xs[0], ys[2] - ys[0]);
  return nc;
}

/// Warps band 1 of `src` onto `grid` (float32, NaN where no valid source pixel).
std::vector<float> warp_to_grid(GDALDataset& src, const std::string& name, const GridSpec& grid,
                                const std::string& wkt, const char* method) {
  gdal::DatasetPtr dst = gdal::create_mem(grid.cols, grid.rows, 1, GDT_Float32);
  double gt[6];
  grid.geotransform(gt);
  dst->SetGeoTransform(gt);
  dst->SetProjection(wkt.c_str());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  dst->GetRasterBand(1)->SetNoDataValue(nan);
  dst->GetRasterBand(1)->Fill(nan);
  gdal::StringList args;
  args.add("-r").add(method).add("-et").add("0").add("-dstnodata").add("nan").add("-wo").add("INIT_DEST=NO_DATA")
      .add("-wo").add("NUM_THREADS=2").add("-wm").add("256");
  GDALDatasetH src_h = GDALDataset::ToHandle(&src);
  gdal::DatasetPtr band1;  // a one-band VRT view of a multi-band source
  if (src.GetRasterCount() > 1) {
    gdal::StringList targs;
    targs.add("-of").add("VRT").add("-b").add("1");
    const TranslateOptionsPtr topts(GDALTranslateOptionsNew(targs.get(), nullptr));
    if (!topts) throw RunError("GDALTranslate options rejected: " + gdal::last_error_line());
    band1.reset(GDALDataset::FromHandle(GDALTranslate("", src_h, topts.get(), nullptr)));
    if (!band1) throw InputError(name + ": cannot select band 1 (" + gdal::last_error_line() + ")");
    src_h = GDALDataset::ToHandle(band1.get());
  }
  // A float raster with NaN pixels but no nodata tag: NaN is its nodata (GDAL would
  // otherwise average the NaN into every target cell).
  GDALRasterBandH band = GDALGetRasterBand(src_h, 1);
  int has_nodata = 0;
  GDALGetRasterNoDataValue(band, &has_nodata);
  if (!has_nodata && GDALDataTypeIsFloating(GDALGetRasterDataType(band))) args.add("-srcnodata").add("nan");
  const WarpOptionsPtr opts(GDALWarpAppOptionsNew(args.get(), nullptr));
  if (!opts) throw RunError("GDALWarp options rejected: " + gdal::last_error_line());
  int usage_error = 0;
  CPLErrorReset();
  GDALDatasetH out = GDALWarp(nullptr, GDALDataset::ToHandle(dst.get()), 1, &src_h, opts.get(), &usage_error);
  if (!out) {
    const std::string why = gdal::last_error_line();
    if (gdal::looks_like_short_read(why))
      throw InputError(name + ": cannot read pixels (truncated or corrupt?): " + why);
    throw InputError(name + ": cannot warp onto the target grid (" + why + ")");
  }
  return gdal::read_band_f32(*dst, 1, name);
}

/// The attribution of a shipped file the input is, or holds as a tile ("" if none).
std::string attribution_of(const TerrainInput& in) {
  for (const auto& k : kKnownSources)
    if (in.sha256 == k.sha256 || std::find(in.tile_sha256.begin(), in.tile_sha256.end(), k.sha256) != in.tile_sha256.end())
      return k.attribution;
  for (const auto& k : kKnownSources)
    if (in.path.filename() == k.file)
      spdlog::warn("terrain: {} has a shipped file's name but other content, so its source is not known; credit it "
                   "with --attribution TEXT",
                   in.path.string());
  return "";
}

fs::path find_class_table(const PrepareOptions& o) {
  if (o.class_table) return *o.class_table;
  std::vector<fs::path> looked;
  std::vector<fs::path> roots = source_roots();
  add_unique(roots, fs::current_path());
  for (const auto& r : roots) {
    const fs::path p = r / kDefaultClassTable;
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) return p;
    looked.push_back(p);
  }
  std::string msg = "land-cover class table not found; looked for";
  for (const auto& p : looked) msg.append(" ").append(p.string());
  throw InputError(msg + " (pass --class-table)");
}

}  // namespace

GridSpec terrain_grid(const PrepareOptions& o) {
  if (!std::isfinite(o.res_m) || o.res_m <= 0)
    throw InputError("resolution " + fmt_num(o.res_m) + " m: expected a positive cell size");
  for (double v : {o.west_m, o.south_m, o.east_m, o.north_m})
    if (!std::isfinite(v)) throw InputError("extent: expected finite numbers, got " + fmt_num(v));
  if (!(o.east_m > o.west_m) || !(o.north_m > o.south_m))
    throw InputError("extent " + fmt_num(o.west_m) + "," + fmt_num(o.south_m) + "," + fmt_num(o.east_m) + "," +
                     fmt_num(o.north_m) + ": expected E0 < E1 and N0 < N1");
  GridSpec g;
  g.cell_m = o.res_m;
  g.west_m = std::floor(o.west_m / o.res_m) * o.res_m;
  g.north_m = std::ceil(o.north_m / o.res_m) * o.res_m;
  const double east = std::ceil(o.east_m / o.res_m) * o.res_m;
  const double south = std::floor(o.south_m / o.res_m) * o.res_m;
  const double cols = std::round((east - g.west_m) / o.res_m), rows = std::round((g.north_m - south) / o.res_m);
  if (cols * rows > 4.0e8)
    throw InputError("extent and resolution give " + fmt_num(cols) + " x " + fmt_num(rows) +
                     " cells; expected at most 4e8");
  g.cols = static_cast<int>(cols);
  g.rows = static_cast<int>(rows);
  return g;
}

std::vector<fs::path> data_search_path(const std::optional<fs::path>& explicit_dir) {
  std::vector<fs::path> c;
  if (explicit_dir) add_unique(c, *explicit_dir);
  if (const char* env = std::getenv("SKYRELAY_DATA"); env && *env) add_unique(c, env);
  const auto roots = source_roots();
  std::error_code ec;
  const fs::path cwd = fs::current_path(ec);
  if (!ec) add_unique(c, cwd / kShippedDataDir);
  for (const auto& r : roots) add_unique(c, r / kShippedDataDir);
  return c;
}

fs::path find_data_dir(const std::optional<fs::path>& explicit_dir) {
  std::error_code ec;
  if (explicit_dir) {
    if (fs::is_directory(*explicit_dir, ec)) return *explicit_dir;
    throw InputError(explicit_dir->string() + ": data folder (--data) is not a directory");
  }
  const auto dirs = data_search_path(std::nullopt);
  for (const auto& d : dirs)
    for (const char* f : {kDefaultGebcoDem, kDefaultShannonDem, kDefaultLandcover, kDefaultLandmask})
      if (fs::is_regular_file(d / f, ec)) return d;
  std::string msg = "no data folder found; looked in";
  for (const auto& d : dirs) msg.append(" ").append(d.string());
  throw InputError(msg + " (pass --data DIR or set SKYRELAY_DATA)");
}

fs::path terrain_sidecar(const fs::path& tif_path, const char* extension) {
  fs::path p = tif_path;
  p.replace_extension(extension);
  return p;
}

TerrainPlan plan_terrain(const PrepareOptions& o) {
  TerrainPlan plan;
  plan.options = o;
  plan.grid = terrain_grid(o);
  require_metric_projected_crs("EPSG:" + std::to_string(o.epsg), "--epsg " + std::to_string(o.epsg));
  require_true_scale_crs("EPSG:" + std::to_string(o.epsg), plan.grid, "--epsg " + std::to_string(o.epsg));
  const bool need_data = o.dems.empty() || !o.landcover || !o.landmask;
  const fs::path data = need_data ? find_data_dir(o.data_dir) : fs::path();
  std::vector<fs::path> dems = o.dems;
  if (dems.empty()) dems = {data / kDefaultShannonDem, data / kDefaultGebcoDem};
  for (const auto& d : dems) plan.inputs.push_back(resolve_input("dem", d));
  plan.inputs.push_back(resolve_input("landcover", o.landcover.value_or(data / kDefaultLandcover)));
  plan.inputs.push_back(resolve_input("landmask", o.landmask.value_or(data / kDefaultLandmask)));
  plan.inputs.push_back(resolve_input("class_table", find_class_table(o)));

  Sha256 key;
  key.update(kTerrainFormatVersion).update("\n").update(software_id()).update("\n");
  for (const auto& in : plan.inputs)
    key.update(in.role + " " + in.path.filename().string() + " " + in.sha256 + "\n");
  key.update("res_m=" + fmt_num(o.res_m) + " extent=" + fmt_num(plan.grid.west_m) + "," +
             fmt_num(plan.grid.north_m) + "," + std::to_string(plan.grid.cols) + "x" +
             std::to_string(plan.grid.rows) + " epsg=" + std::to_string(o.epsg) +
             " floor_land=" + std::to_string(o.floor_land_at_sea_level) + "\n");
  for (const auto& a : o.attributions) key.update("attribution " + a + "\n");
  plan.cache_key = key.hex();
  return plan;
}

TerrainStack prepare_terrain(const PrepareOptions& options, Progress* progress) {
  return prepare_terrain(plan_terrain(options), progress);
}

TerrainStack prepare_terrain(const TerrainPlan& plan, Progress* progress) {
  ensure_gdal_ready();
  const PrepareOptions& o = plan.options;
  const GridSpec& grid = plan.grid;
  OGRSpatialReference target;
  if (target.importFromEPSG(o.epsg) != OGRERR_NONE) throw InputError("unknown target CRS EPSG:" + std::to_string(o.epsg));
  char* wkt_c = nullptr;
  target.exportToWkt(&wkt_c);
  const std::string wkt = wkt_c ? wkt_c : "";
  CPLFree(wkt_c);

  std::vector<const TerrainInput*> dem_inputs;
  const TerrainInput *lc_input = nullptr, *mask_input = nullptr, *table_input = nullptr;
  for (const auto& in : plan.inputs) {
    if (in.role == "dem") dem_inputs.push_back(&in);
    if (in.role == "landcover") lc_input = &in;
    if (in.role == "landmask") mask_input = &in;
    if (in.role == "class_table") table_input = &in;
  }
  SKYRELAY_CHECK(!dem_inputs.empty() && lc_input && mask_input && table_input, "incomplete terrain plan");
  const LandClassTable table = load_land_class_table(table_input->path);
  // Every input opens, with its georeferencing, before the first (slow) warp.
  std::vector<gdal::DatasetPtr> dem_datasets;
  for (const TerrainInput* in : dem_inputs) dem_datasets.push_back(open_dem(in->path));
  gdal::DatasetPtr mask_ds = gdal::open_raster(mask_input->path, true);
  gdal::DatasetPtr lc_ds = gdal::open_raster(lc_input->path, true);

  progress_begin(progress, "terrain: warping inputs", dem_inputs.size() + 2);
  struct Dem {
    const TerrainInput* input;
    NativeCell native;
    const char* method;
    std::vector<float> values;
  };
  std::vector<Dem> dems;
  for (std::size_t k = 0; k < dem_inputs.size(); ++k) {
    const TerrainInput* in = dem_inputs[k];
    GDALDataset& ds = *dem_datasets[k];
    Dem d{in, native_cell(ds, in->path.string(), target, grid), nullptr, {}};
    d.method = d.native.cell_m() <= grid.cell_m ? "average" : "cubic";
    d.values = warp_to_grid(ds, in->path.string(), grid, wkt, d.method);
    spdlog::debug("terrain: {} native cell {:.1f} x {:.1f} m -> {} resampling", in->path.string(), d.native.dx_m,
                  d.native.dy_m, d.method);
    dems.push_back(std::move(d));
    progress_advance(progress);
  }
  std::stable_sort(dems.begin(), dems.end(),
                   [](const Dem& a, const Dem& b) { return a.native.cell_m() < b.native.cell_m(); });
  if (dems.size() >= kNoDemSource) throw InputError("too many DEM sources (at most 254)");

  dem_datasets.clear();
  const std::vector<float> mask = warp_to_grid(*mask_ds, mask_input->path.string(), grid, wkt, "mode");
  progress_advance(progress);
  const std::vector<float> codes = warp_to_grid(*lc_ds, lc_input->path.string(), grid, wkt, "mode");
  progress_advance(progress);
  mask_ds.reset();
  lc_ds.reset();
  progress_end(progress);

  TerrainStack s;
  s.grid = grid;
  s.crs_wkt = wkt;
  s.epsg = o.epsg;
  const std::size_t n = grid.size();
  s.elevation_m.assign(n, 0.0f);
  s.landcover.assign(n, static_cast<std::uint8_t>(LandClass::kWater));
  s.source.assign(n, kNoDemSource);
  for (const auto& d : dems) s.source_names.push_back(d.input->path.filename().string());

  std::size_t no_dem = 0, ocean = 0, land_void = 0, first_void = 0, land = 0, land_uncovered = 0;
  std::size_t bad_mask = 0, first_bad_mask = 0, mask_missing = 0;
  std::set<long> missing_codes;
  for (std::size_t i = 0; i < n; ++i) {
    float z = 0.0f;
    for (std::size_t k = 0; k < dems.size(); ++k) {
      const float v = dems[k].values[i];
      if (std::isfinite(v)) {
        z = v;
        s.source[i] = static_cast<std::uint8_t>(k);
        break;
      }
    }
    mask_missing += !std::isfinite(mask[i]);
    const long mask_code = std::isfinite(mask[i]) ? std::lround(mask[i]) : 1;  // no mask value: land
    if ((mask_code < 0 || mask_code > 2) && bad_mask++ == 0) first_bad_mask = i;
    const bool is_ocean = mask_code == 0, is_inland_water = mask_code == 2;
    if (s.source[i] == kNoDemSource) {
      ++no_dem;
      if (!is_ocean && land_void++ == 0) first_void = i;
    }
    if (is_ocean) {
      z = 0.0f;
      ++ocean;
    } else if (o.floor_land_at_sea_level && z < 0.0f) {
      z = 0.0f;
    }
    s.elevation_m[i] = z;
    LandClass cls = LandClass::kWater;
    const float c = codes[i];
    if (!is_ocean && !is_inland_water) {
      ++land;
      if (!std::isfinite(c)) {
        ++land_uncovered;
      } else {
        const long code = std::lround(c);
        if (const auto found = table.lookup(static_cast<int>(code)))
          cls = *found;
        else
          missing_codes.insert(code);
      }
    }
    s.landcover[i] = static_cast<std::uint8_t>(cls);
  }
  auto at = [&](std::size_t i) {  // "E .., N .." of cell i's centre
    const Point2 p = grid.itm_from_cell(static_cast<int>(i % static_cast<std::size_t>(grid.cols)),
                                        static_cast<int>(i / static_cast<std::size_t>(grid.cols)));
    return "E " + fmt_num(p.e_m) + ", N " + fmt_num(p.n_m);
  };
  if (bad_mask > 0)
    throw InputError(mask_input->path.string() + ": " + std::to_string(bad_mask) + " cells hold a value other than " +
                     "0 (ocean), 1 (land) or 2 (inland water), the first at " + at(first_bad_mask));
  if (!missing_codes.empty()) {
    std::string list;
    int shown = 0;
    for (long c : missing_codes) {
      if (shown++ == 8) {
        list += ", ...";
        break;
      }
      list += (list.empty() ? "" : ", ") + std::to_string(c);
    }
    throw InputError(lc_input->path.string() + ": land-cover code" + (missing_codes.size() > 1 ? "s " : " ") + list +
                     " not in class table " + table_input->path.string());
  }
  std::string dem_names;  // for the two errors below
  for (const auto* in : dem_inputs) dem_names += (dem_names.empty() ? "" : ", ") + in->path.string();
  if (no_dem == n) {
    throw InputError("extent E " + fmt_num(grid.west_m) + "-" + fmt_num(grid.east_m()) + ", N " +
                     fmt_num(grid.south_m()) + "-" + fmt_num(grid.north_m) + " (EPSG:" + std::to_string(o.epsg) +
                     ") lies outside all DEM data (" + dem_names + ")");
  }
  if (mask_missing == n)
    throw InputError(mask_input->path.string() + ": no land-mask value on any of the extent's " + std::to_string(n) +
                     " cells (its data lie outside the extent, or are all nodata); every cell would count as land");
  if (mask_missing > 0)  // cells the mask leaves out are land; many of them is worth a warning
    spdlog::log(mask_missing > n / 20 ? spdlog::level::warn : spdlog::level::info,
                "terrain: {} of {} cells have no land-mask value in {}; they are taken as land", mask_missing, n,
                mask_input->path.string());
  if (land_void > 0) {
    // A DEM's nodata void (or the edge of its data) on land: 0 m there would be a pit.
    throw InputError(dem_names + ": " + std::to_string(land_void) + " cells that the land mask does not mark as ocean " +
                     "have no DEM value (nodata voids, or outside every DEM), the first at " + at(first_void) +
                     "; add a DEM that covers them (a coarser --dem fills a finer one's voids)");
  }
  if (land > 0 && land_uncovered == land)
    throw InputError(lc_input->path.string() + ": no land-cover value on any of the extent's " + std::to_string(land) +
                     " land cells (its data lie outside the extent, or are all nodata)");
  if (land_uncovered > 0)  // a coastline's few cells are expected (0.5 % of Ireland's); more is worth a warning
    spdlog::log(land_uncovered > land / 20 ? spdlog::level::warn : spdlog::level::info,
                "terrain: {} of {} land cells have no land-cover value in {}; they are classed as water",
                land_uncovered, land, lc_input->path.string());
  if (no_dem > 0)
    spdlog::info("terrain: {} ocean cells lie outside every DEM; set to 0 m with source {}", no_dem,
                 static_cast<int>(kNoDemSource));

  // Provenance metadata.
  auto& md = s.metadata;
  md["SKYRELAY_FORMAT"] = kTerrainFormatVersion;
  md["SKYRELAY_VERSION"] = kVersion;
  md[kCacheKeyItem] = plan.cache_key;
  md["SKYRELAY_GRID"] = "EPSG:" + std::to_string(o.epsg) + " " + fmt_num(grid.cell_m) + " m cells, " +
                        std::to_string(grid.cols) + " x " + std::to_string(grid.rows) + ", E " +
                        fmt_num(grid.west_m) + "-" + fmt_num(grid.east_m()) + ", N " + fmt_num(grid.south_m()) + "-" +
                        fmt_num(grid.north_m);
  md["SKYRELAY_BANDS"] = "1 elevation_m (m AMSL, ocean clamped to 0); 2 landcover_class (" + landcover_band_values() +
                         "); 3 dem_source (index of SKYRELAY_DEM_SOURCE_<i>, 255 = no DEM, ocean, 0 m)";
  md["SKYRELAY_FUSION"] = "DEMs by priority, finest native cell first; the first valid value wins. Finer-than-grid "
                          "DEMs average-resampled, coarser ones cubic (GDALWarp). Ocean (land mask 0) set to 0 m.";
  md["SKYRELAY_LANDCOVER_RULE"] = "modal land-cover code per cell (GDALWarp mode) mapped by the class table; ocean, "
                                  "inland water (land mask 2) and land-cover nodata are water";
  md["SKYRELAY_CELLS_WITHOUT_DEM"] = std::to_string(no_dem);
  std::string resolution_note;
  for (std::size_t k = 0; k < dems.size(); ++k) {
    const auto& d = dems[k];
    const std::string p = "SKYRELAY_DEM_" + std::to_string(k) + "_";
    md[p + "FILE"] = d.input->path.filename().string();
    md[p + "SHA256"] = d.input->sha256;
    md[p + "RESAMPLING"] = d.method;
    md[p + "NATIVE_CELL_M"] = fmt_num(std::round(d.native.dx_m)) + " x " + fmt_num(std::round(d.native.dy_m));
    if (d.native.cell_m() > grid.cell_m) {
      resolution_note += (resolution_note.empty() ? "" : " ");
      resolution_note += "The " + fmt_num(grid.cell_m) + " m grid is finer than the native cells of " +
                         d.input->path.filename().string() + " (about " + fmt_num(std::round(d.native.dx_m)) +
                         " m E-W x " + fmt_num(std::round(d.native.dy_m)) +
                         " m N-S" +
                         (d.input->path.filename() == kDefaultGebcoDem
                              ? std::string("; GEBCO's 30 arc-second cells are about 926 m N-S x 550 m E-W")
                              : std::string()) +
                         "): its heights are cubic-interpolated and hold no detail finer than the native cell.";
    }
  }
  if (!resolution_note.empty()) md["SKYRELAY_RESOLUTION_NOTE"] = resolution_note;
  // File names only (with content hashes): the cache key ignores where the inputs live,
  // so the metadata must too, or the same data at another path would give other bytes.
  md["SKYRELAY_LANDCOVER_FILE"] = lc_input->path.filename().string();
  md["SKYRELAY_LANDCOVER_SHA256"] = lc_input->sha256;
  md["SKYRELAY_LANDMASK_FILE"] = mask_input->path.filename().string();
  md["SKYRELAY_LANDMASK_SHA256"] = mask_input->sha256;
  md["SKYRELAY_CLASS_TABLE_FILE"] = table_input->path.filename().string();
  md["SKYRELAY_CLASS_TABLE_SHA256"] = table_input->sha256;
  // One line per source, however many of its files the stack reads, in first-seen order.
  std::vector<std::string> attributions;
  auto credit = [&](const std::string& a) {
    if (!a.empty() && std::find(attributions.begin(), attributions.end(), a) == attributions.end())
      attributions.push_back(a);
  };
  for (const auto& in : plan.inputs) credit(attribution_of(in));
  for (const auto& a : o.attributions) credit(a);
  for (std::size_t k = 0; k < attributions.size(); ++k)
    md["SKYRELAY_ATTRIBUTION_" + std::to_string(k)] = attributions[k];
  md["SKYRELAY_LAND_FLOORED_AT_0_M"] = o.floor_land_at_sea_level ? "yes" : "no (--keep-negative-land)";
  spdlog::debug("terrain: {} ocean cells, {} cells without DEM", ocean, no_dem);
  validate_elevation_range(s, "terrain prepare: the fused DEM");
  md[kContentHashItem] = s.content_hash();
  return s;
}

void write_terrain_products(const TerrainStack& stack, const fs::path& tif_path) {
  write_terrain_png(stack, terrain_sidecar(tif_path, ".png"));
  write_terrain_json(stack, terrain_sidecar(tif_path, ".json"));
  write_terrain_stack(stack, tif_path);
}

namespace {

/// The SKYRELAY_CACHE_KEY recorded in a terrain JSON summary, or "" if the file is
/// missing, unreadable or not such a summary.
std::string json_cache_key(const fs::path& json_path) {
  std::ifstream in(json_path, std::ios::binary);
  if (!in) return "";
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains("metadata") || !j["metadata"].is_object()) return "";
  const auto& md = j["metadata"];
  const auto it = md.find(kCacheKeyItem);
  return it != md.end() && it->is_string() ? it->get<std::string>() : "";
}

/// Why the PNG and JSON beside a terrain GeoTIFF whose key is `key` cannot be trusted,
/// or "" if they belong to it. write_terrain_products() writes the PNG, then the JSON,
/// then the GeoTIFF, so a run killed part-way leaves either a JSON with its own key or a
/// PNG newer than the JSON.
std::string sidecar_problem(const fs::path& tif_path, const std::string& key) {
  const fs::path png = terrain_sidecar(tif_path, ".png"), json = terrain_sidecar(tif_path, ".json");
  std::error_code ec;
  if (!fs::is_regular_file(png, ec)) return "its PNG is missing";
  if (!fs::is_regular_file(json, ec)) return "its JSON is missing";
  const std::string json_key = json_cache_key(json);
  if (json_key.empty()) return "its JSON has no cache key";
  if (json_key != key) return "its JSON is from another run";
  const auto png_time = fs::last_write_time(png, ec);
  if (ec) return "its PNG is unreadable";
  const auto json_time = fs::last_write_time(json, ec);
  if (ec) return "its JSON is unreadable";
  if (png_time > json_time) return "its PNG is newer than its JSON (left by another run)";
  return "";
}

}  // namespace

PrepareResult prepare_terrain_cached(const PrepareOptions& options, const fs::path& tif_path, Progress* progress) {
  const TerrainPlan plan = plan_terrain(options);
  // Every output path is checked before any work (a folder in its place, a missing or
  // read-only directory), so no such error can come after the PNG and JSON have landed.
  for (const fs::path& p : {tif_path, terrain_sidecar(tif_path, ".png"), terrain_sidecar(tif_path, ".json")})
    AtomicOutput probe(p);
  PrepareResult r;
  r.cache_key = plan.cache_key;
  std::error_code ec;
  if (!fs::exists(tif_path, ec)) {
    r.reason = "no existing output at " + tif_path.string();
  } else {
    try {
      std::string stored;
      {
        gdal::DatasetPtr ds = gdal::open_raster(tif_path, false);
        const char* v = ds->GetMetadataItem(kCacheKeyItem);
        stored = v ? v : "";
      }
      if (stored != plan.cache_key) {
        r.reason = stored.empty() ? tif_path.string() + " has no cache key"
                                  : "cache key of " + tif_path.string() + " differs (an input or option changed)";
      } else if (TerrainStack existing = load_terrain_stack(tif_path);
                 existing.metadata.count(kContentHashItem) == 0 ||
                 existing.metadata.at(kContentHashItem) != existing.content_hash()) {
        r.reason = tif_path.string() + " has this run's cache key, but its bands were changed after it was written";
      } else {
        r.stack = std::move(existing);
        r.reused = true;
        r.reason = "reusing " + tif_path.string() + ": its cache key matches this run's inputs and options";
        if (const std::string problem = sidecar_problem(tif_path, plan.cache_key); !problem.empty()) {
          // The loaded stack equals the built one (metadata included), so these are the
          // bytes a rebuild would write. JSON last: it vouches for the PNG before it.
          write_terrain_png(r.stack, terrain_sidecar(tif_path, ".png"));
          write_terrain_json(r.stack, terrain_sidecar(tif_path, ".json"));
          r.reason += "; " + problem + ", so its PNG and JSON were rewritten";
        }
        return r;
      }
    } catch (const InputError& e) {
      r.reason = "existing output unreadable (" + std::string(e.what()) + ")";
    }
  }
  r.stack = prepare_terrain(plan, progress);
  write_terrain_products(r.stack, tif_path);
  return r;
}

}  // namespace skyrelay
