#include "coverage/batch.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/read_file.h"
#include "core/hash.h"
#include "core/parse_text.h"
#include "core/provenance.h"
#include "core/version.h"
#include "propagation/validation.h"
#include "terrain/crs.h"

namespace skyrelay {
namespace {

constexpr const char* kBatchKeyItem = "SKYRELAY_BATCH_KEY";
constexpr const char* kSiteItem = "SKYRELAY_SITE";

std::string trim(std::string_view s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string_view::npos) return {};
  const auto b = s.find_last_not_of(" \t\r");
  return std::string(s.substr(a, b - a + 1));
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  for (const std::string_view field : split_fields(line, ',')) out.push_back(trim(field));
  return out;
}

/// Text of a double that reads back to the same value.
std::string exact(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

/// "<file>:<line>: column <n> '<name>': <what>".
[[noreturn]] void bad_cell(const std::filesystem::path& csv, int line, std::size_t col, const std::string& name,
                           const std::string& what) {
  throw InputError(csv.string() + ":" + std::to_string(line) + ": column " + std::to_string(col + 1) + " '" + name +
                   "': " + what);
}

double parse_number(const std::string& text, const std::filesystem::path& csv, int line, std::size_t col,
                    const std::string& name) {
  const std::optional<double> v = parse_decimal(text);
  if (!v) bad_cell(csv, line, col, name, "expected a decimal number, got '" + text + "'");
  if (!std::isfinite(*v)) bad_cell(csv, line, col, name, "expected a finite number, got '" + text + "'");
  return *v;
}

/// Why `name` cannot name a site's files ("<name>.tif" beside index.csv), or "".
std::string bad_name_reason(const std::string& name) {
  if (name == "." || name == "..") return "'" + name + "' names a folder, not a file";
  if (name == "index") return "'index' is reserved for the batch's index.csv";
  if (!is_file_name_safe(name))
    return "expected a file-name-safe site name (letters, digits, '.', '_', '-'), got '" + name + "'";
  if (name.size() + 4 > kMaxAtomicFileNameBytes)  // "<name>.tif"
    return "a name of " + std::to_string(name.size()) + " characters: expected at most " +
           std::to_string(kMaxAtomicFileNameBytes - 4) + " (the file name limit)";
  return "";
}

}  // namespace

std::vector<CoverageSite> read_coverage_sites(const std::filesystem::path& csv, const TerrainStack& terrain) {
  const std::string file_text = read_text_input_file(csv, "a sites CSV file");
  std::istringstream in{std::string(without_utf8_bom(file_text))};
  const std::vector<std::string> known = {"name", "e_m", "n_m", "lon", "lat", "agl_m", "tx_power_dbm", "model"};
  std::map<std::string, std::size_t> col;  // column name -> index
  std::vector<std::string> header;
  std::vector<CoverageSite> sites;
  std::set<std::string> names;
  std::unique_ptr<Wgs84Transform> wgs84;
  std::string text;
  int line = 0, header_line = 0;
  while (std::getline(in, text)) {
    ++line;
    const std::string t = trim(text);
    if (t.empty() || t[0] == '#') continue;
    std::vector<std::string> cells = split_csv(t);
    if (header.empty()) {
      header = cells;
      header_line = line;
      for (std::size_t i = 0; i < header.size(); ++i) {
        if (std::find(known.begin(), known.end(), header[i]) == known.end())
          bad_cell(csv, line, i, header[i],
                   "unknown column (expected name, e_m, n_m or lon, lat, agl_m, tx_power_dbm, model)");
        if (!col.emplace(header[i], i).second) bad_cell(csv, line, i, header[i], "column given twice");
      }
      const bool itm = col.count("e_m") || col.count("n_m"), geo = col.count("lon") || col.count("lat");
      auto need = [&](const char* name, const std::string& why) {
        if (!col.count(name))
          throw InputError(csv.string() + ":" + std::to_string(line) + ": header lacks column '" + name + "' (" +
                           why + ")");
      };
      need("name", "every site needs a name");
      need("agl_m", "every site needs a height above ground, m");
      if (itm && geo)
        throw InputError(csv.string() + ":" + std::to_string(line) +
                         ": header gives both e_m,n_m and lon,lat; give one position pair");
      if (geo) {
        need("lon", "with lat");
        need("lat", "with lon");
        wgs84 = std::make_unique<Wgs84Transform>(Wgs84Transform::for_stack(terrain));
      } else {
        need("e_m", "or give lon,lat");
        need("n_m", "with e_m");
      }
      continue;
    }
    if (cells.size() != header.size())
      throw InputError(csv.string() + ":" + std::to_string(line) + ": " + std::to_string(cells.size()) +
                       " columns, the header (line " + std::to_string(header_line) + ") has " +
                       std::to_string(header.size()));
    CoverageSite s;
    s.line = line;
    const std::size_t ci = col.at("name");
    s.name = cells[ci];
    if (const std::string why = bad_name_reason(s.name); !why.empty()) bad_cell(csv, line, ci, "name", why);
    if (!names.insert(s.name).second) bad_cell(csv, line, ci, "name", "site name '" + s.name + "' given twice");
    double lon = 0.0, lat = 0.0;
    if (wgs84) {
      lon = parse_number(cells[col.at("lon")], csv, line, col.at("lon"), "lon");
      lat = parse_number(cells[col.at("lat")], csv, line, col.at("lat"), "lat");
      if (lon < -180 || lon > 180)
        bad_cell(csv, line, col.at("lon"), "lon", "expected degrees in -180..180, got '" + cells[col.at("lon")] + "'");
      if (lat < -90 || lat > 90)
        bad_cell(csv, line, col.at("lat"), "lat", "expected degrees in -90..90, got '" + cells[col.at("lat")] + "'");
      s.tx_itm = wgs84->forward(lon, lat);
    } else {
      s.tx_itm = {parse_number(cells[col.at("e_m")], csv, line, col.at("e_m"), "e_m"),
                  parse_number(cells[col.at("n_m")], csv, line, col.at("n_m"), "n_m")};
    }
    if (!terrain.grid.cell_from_itm(s.tx_itm.e_m, s.tx_itm.n_m)) {
      const std::size_t pc = wgs84 ? col.at("lon") : col.at("e_m");
      std::ostringstream os;
      os.precision(10);
      os << "site at ";
      if (wgs84) os << "lon, lat (" << cells[col.at("lon")] << ", " << cells[col.at("lat")] << "), ";
      os << "(" << s.tx_itm.e_m << ", " << s.tx_itm.n_m << ") lies outside the terrain (E "
         << terrain.grid.west_m << "-" << terrain.grid.east_m() << ", N " << terrain.grid.south_m() << "-"
         << terrain.grid.north_m << ")";
      if (wgs84 && lands_on_grid_swapped(*wgs84, terrain.grid, lon, lat)) os << " (are lon and lat swapped?)";
      bad_cell(csv, line, pc, header[pc], os.str());
    }
    if (!terrain.grid.within_centres(s.tx_itm.e_m, s.tx_itm.n_m)) {
      const std::size_t pc = wgs84 ? col.at("lon") : col.at("e_m");
      std::ostringstream os;
      os.precision(10);
      os << "site at (" << s.tx_itm.e_m << ", " << s.tx_itm.n_m << ") " << outside_centres_text(terrain.grid);
      bad_cell(csv, line, pc, header[pc], os.str());
    }
    const std::size_t ca = col.at("agl_m");
    s.tx_agl_m = parse_number(cells[ca], csv, line, ca, "agl_m");
    if (s.tx_agl_m < 0) bad_cell(csv, line, ca, "agl_m", "expected a height >= 0 m (below 0 is inside the ground)");
    if (col.count("tx_power_dbm") && !cells[col.at("tx_power_dbm")].empty())
      s.tx_power_dbm = parse_number(cells[col.at("tx_power_dbm")], csv, line, col.at("tx_power_dbm"), "tx_power_dbm");
    if (col.count("model") && !cells[col.at("model")].empty()) {
      try {
        s.model = parse_obstruction_model(cells[col.at("model")]);
      } catch (const InputError&) {
        bad_cell(csv, line, col.at("model"), "model",
                 "expected knife-edge, deygout, constant or rma-av, got '" + cells[col.at("model")] + "'");
      }
    }
    sites.push_back(std::move(s));
  }
  if (header.empty() || sites.empty())
    throw InputError(csv.string() + ": holds no site (expected a header line and one line per site)");
  return sites;
}

CoverageOptions batch_site_options(const CoverageSite& site, const CoverageBatchOptions& options) {
  CoverageOptions o = options.site_defaults;
  o.tx_itm = site.tx_itm;
  o.tx_agl_m = site.tx_agl_m;
  if (site.tx_power_dbm) o.budget.tx_power_dbm = *site.tx_power_dbm;
  if (site.model) o.model.model = *site.model;
  return o;
}

std::string batch_site_key(const CoverageOptions& o, const LosScene& scene, const std::string& terrain_hash) {
  std::ostringstream os;
  const LosOptions& los = scene.options();
  os << "k=" << (std::isinf(los.k_factor) ? std::string("inf") : exact(los.k_factor))
     << "\nearth_radius_m=" << exact(los.earth_radius_m) << "\nend_epsilon_m=" << exact(los.end_epsilon_m)
     << "\ntx_e_m=" << exact(o.tx_itm.e_m) << "\ntx_n_m=" << exact(o.tx_itm.n_m)
     << "\ntx_agl_m=" << exact(o.tx_agl_m) << "\nrx_agl_m=" << exact(o.rx_agl_m)
     << "\nradius_m=" << exact(o.radius_m) << "\nfreq_ghz=" << exact(o.budget.freq_ghz)
     << "\ntx_power_dbm=" << exact(o.budget.tx_power_dbm) << "\ntx_gain_dbi=" << exact(o.budget.tx_gain_dbi)
     << "\nrx_gain_dbi=" << exact(o.budget.rx_gain_dbi) << "\nmodel=" << obstruction_model_name(o.model.model)
     << "\nconstant_nlos_db=" << exact(o.model.constant_nlos_db)
     << "\ndeygout_max_edges=" << o.model.deygout_max_edges
     << "\ndiffraction_on_los=" << o.model.diffraction_on_los
     << "\nlandcover_at_ground=" << o.model.landcover_at_ground << "\nlandcover_loss_db=";
  for (double l : o.model.landcover_loss.loss_db) os << exact(l) << ",";
  Provenance stamp("skyrelay-coverage-batch 2");
  stamp.add_hash("terrain", terrain_hash).add_text("site", os.str());
  return stamp.key();
}

void validate_coverage_batch(const std::vector<CoverageSite>& sites, const CoverageBatchOptions& options,
                             const TerrainStack& terrain) {
  if (options.shard_count < 1 || options.shard_index < 0 || options.shard_index >= options.shard_count)
    throw InputError("coverage batch: shard " + std::to_string(options.shard_index) + " of " +
                     std::to_string(options.shard_count) + ": expected 0 <= shard < count");
  if (!std::isfinite(options.threshold_dbm))
    throw InputError("coverage batch: threshold " + exact(options.threshold_dbm) + " dBm: expected a finite number");
  // The shared options, on their own: a transmitter at the mesh vertex nearest the grid's
  // centre, 30 m from the receivers' height (so that it stands on none). The model's own limits
  // (RMa-AV's heights and reach) are left to the sites, which may each name another model.
  CoverageOptions shared = options.site_defaults;
  shared.model.model = ObstructionModel::kKnifeEdge;
  const GridSpec& g = terrain.grid;
  shared.tx_itm = g.itm_from_cell(g.cols / 2, g.rows / 2);
  const double rx_m = shared.rx_agl_m;
  shared.tx_agl_m = 30.0;  // a bad receiver height is reported as such
  if (rx_m >= 0 && rx_m <= kMaxTerminalHeightM) shared.tx_agl_m = rx_m + 30.0 <= kMaxTerminalHeightM ? rx_m + 30.0 : rx_m - 30.0;
  try {
    validate_coverage_options(shared, terrain);
  } catch (const InputError& e) {
    throw InputError(std::string("coverage batch: ") + e.what());
  }
  for (const CoverageSite& s : sites) {
    try {
      validate_coverage_options(batch_site_options(s, options), terrain);
    } catch (const InputError& e) {
      throw InputError("site '" + s.name + "' (line " + std::to_string(s.line) + "): " + e.what());
    }
  }
}

std::vector<BatchSiteResult> run_coverage_batch(
    const LosScene& scene, const std::vector<CoverageSite>& sites, const CoverageBatchOptions& options,
    const std::filesystem::path& out_dir,
    const std::function<void(const BatchSiteResult&, std::size_t, std::size_t)>& on_site, Progress* progress) {
  const TerrainStack& terrain = scene.terrain();
  validate_coverage_batch(sites, options, terrain);  // every site, before any work starts
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec && !std::filesystem::is_directory(out_dir))
    throw InputError(out_dir.string() + ": cannot create the output folder: " + ec.message());
  { AtomicOutput probe(out_dir / "index.csv"); }  // writable, before any work
  for (const CoverageSite& s : sites)
    if (std::filesystem::is_directory(out_dir / (s.name + ".tif"), ec))
      throw InputError("site '" + s.name + "' (line " + std::to_string(s.line) + "): " +
                       (out_dir / (s.name + ".tif")).string() + ": output path is a directory");

  std::vector<std::size_t> mine;
  for (std::size_t i = 0; i < sites.size(); ++i)
    if (static_cast<int>(i % static_cast<std::size_t>(options.shard_count)) == options.shard_index) mine.push_back(i);

  const std::string terrain_hash = terrain.content_hash();
  // One link evaluator per obstruction model in use (sites may override the model).
  std::map<ObstructionModel, std::unique_ptr<LinkEvaluator>> evaluators;
  std::vector<BatchSiteResult> results;
  progress_begin(progress, "coverage batch", mine.size());
  for (std::size_t j = 0; j < mine.size(); ++j) {
    const auto t0 = std::chrono::steady_clock::now();
    const CoverageSite& site = sites[mine[j]];
    const CoverageOptions o = batch_site_options(site, options);
    const std::string key = batch_site_key(o, scene, terrain_hash);
    BatchSiteResult r;
    r.site = mine[j];
    r.name = site.name;
    r.file = site.name + ".tif";
    const std::filesystem::path path = out_dir / r.file;
    std::optional<CoverageGeotiffContents> old;
    if (!options.force) old = read_coverage_geotiff(path, terrain.grid, kBatchKeyItem);
    if (old && old->metadata_value == key) {
      r.reused = true;
      remove_stale_temporaries(path);  // of a killed run that was rewriting it
      for (std::size_t i = 0; i < old->los.size(); ++i) {
        if (old->los[i] == 255.0f) continue;
        ++r.cells_in_radius;
        r.cells_at_or_above += old->rssi_dbm[i] >= options.threshold_dbm;
      }
    } else {
      auto& links = evaluators[o.model.model];
      if (!links) links = std::make_unique<LinkEvaluator>(scene, o.model);
      const CoverageRaster cov = compute_coverage(*links, o, nullptr);
      write_coverage_geotiff(cov, terrain, path, {{kBatchKeyItem, key}, {kSiteItem, site.name}});
      for (std::size_t i = 0; i < cov.los.size(); ++i) {
        if (cov.los[i] == 255) continue;
        ++r.cells_in_radius;
        r.cells_at_or_above += cov.rssi_dbm[i] >= options.threshold_dbm;
      }
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    results.push_back(r);
    progress_advance(progress, 1);
    if (on_site) on_site(r, j + 1, mine.size());
  }
  progress_end(progress);
  return results;
}

std::string encode_batch_results(const std::vector<BatchSiteResult>& results) {
  std::ostringstream os;
  for (const BatchSiteResult& r : results)
    os << r.site << '\t' << r.name << '\t' << r.file << '\t' << r.cells_in_radius << '\t' << r.cells_at_or_above
       << '\t' << exact(r.seconds) << '\t' << (r.reused ? 1 : 0) << '\n';
  return os.str();
}

std::vector<BatchSiteResult> decode_batch_results(std::string_view bytes) {
  std::vector<BatchSiteResult> out;
  std::istringstream in{std::string(bytes)};
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream f(line);
    BatchSiteResult r;
    int reused = 0;
    std::string seconds;
    if (!(std::getline(f >> r.site >> std::ws, r.name, '\t') && std::getline(f, r.file, '\t') &&
          f >> r.cells_in_radius >> r.cells_at_or_above >> seconds >> reused))
      throw RunError("coverage batch: malformed result record '" + line + "'");
    r.seconds = std::stod(seconds);
    r.reused = reused != 0;
    out.push_back(std::move(r));
  }
  return out;
}

void write_batch_index(std::vector<BatchSiteResult> results, double threshold_dbm, const std::filesystem::path& path) {
  std::sort(results.begin(), results.end(),
            [](const BatchSiteResult& a, const BatchSiteResult& b) { return a.site < b.site; });
  std::ostringstream os;
  os << "site,file,threshold_dbm,cells_in_radius,cells_at_or_above,seconds,status\n";
  for (const BatchSiteResult& r : results) {
    char sec[32];
    std::snprintf(sec, sizeof sec, "%.4f", r.seconds);
    os << r.name << ',' << r.file << ',' << exact(threshold_dbm) << ',' << r.cells_in_radius << ','
       << r.cells_at_or_above << ',' << sec << ',' << (r.reused ? "reused" : "computed") << '\n';
  }
  write_file_atomic(path, os.str());
}

}  // namespace skyrelay
