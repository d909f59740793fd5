// `skyrelay coverage`: RSSI raster from one transmitter to a receiver above every cell
// of a terrain stack, written as a GeoTIFF (and optionally a PNG figure); `coverage batch`:
// the same for every site of a CSV, in one run (and split over the ranks under mpirun).
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>

#include "cli.h"
#include "mpi_world.h"
#include "coverage/batch.h"
#include "core/atomic_file.h"
#include "core/parse_text.h"
#include "coverage/coverage.h"
#include "propagation/landcover_loss.h"
#include "raycast/los_scene.h"
#include "terrain/crs.h"
#include "terrain/terrain_stack.h"

namespace skyrelay::cli {
namespace {

std::string format_k(double k) {
  if (std::isinf(k)) return "inf";
  std::ostringstream os;
  os.precision(10);
  os << k;
  return os.str();
}

/// Parses --k: a number > 0 or "inf" (flat Earth).
double parse_k(const std::string& text) {
  if (text == "inf" || text == "infinity" || text == "Inf") return std::numeric_limits<double>::infinity();
  const std::optional<double> k = parse_decimal(text);
  if (k && std::isfinite(*k) && *k >= kMinKFactor) return *k;
  std::ostringstream os;
  os << "--k: expected an effective Earth-radius factor >= " << kMinKFactor << " or 'inf', got '" << text << "'";
  throw InputError(os.str());
}

struct CoverageState {
  CoverageOptions options;
  LosOptions los;
  CoverageFigureOptions figure;
  std::string terrain, tx, tx_lonlat, k, model, landcover_loss, out, png;
  bool no_landcover = false;
};

/// `coverage batch`: the link options of `coverage` (in `link`), the sites and the folder.
struct BatchState {
  CoverageState link;
  CoverageBatchOptions batch;
  std::string sites;
};

/// The options `coverage` and `coverage batch` share: how a raster is computed from a
/// transmitter, everything but the transmitter and the outputs.
void resolve_link_options(const CoverageState& st, CoverageOptions& options, LosOptions& los) {
  los.k_factor = parse_k(st.k);
  options.model.model = parse_obstruction_model(st.model);
  options.model.landcover_at_ground = !st.no_landcover;
  if (!st.landcover_loss.empty()) options.model.landcover_loss = load_landcover_loss_table(st.landcover_loss);
  require_finite(options.rx_agl_m, "--rx-agl");
  require_finite(options.budget.tx_power_dbm, "--tx-power-dbm");
  require_finite(options.budget.freq_ghz, "--freq-ghz");
  validate_link_model(options.model);
  validate_link_budget(options.budget);
}

void run_coverage(const CoverageState& st) {
  const auto t0 = std::chrono::steady_clock::now();
  // ---- validate what needs no file ------------------------------------------------------
  if (st.tx.empty() == st.tx_lonlat.empty())
    throw CLI::ValidationError("coverage", "give exactly one of --tx E,N and --tx-lonlat LON,LAT");
  CoverageOptions options = st.options;
  LosOptions los = st.los;
  require_finite(options.tx_agl_m, "--tx-agl");
  resolve_link_options(st, options, los);
  require_finite(st.figure.contour_dbm, "--contour-dbm");
  // Output folders must exist and be writable before any work is done.
  { AtomicOutput probe(st.out); }
  if (!st.png.empty()) { AtomicOutput probe(st.png); }

  // ---- open --------------------------------------------------------------------------------
  const TerrainStack terrain = load_terrain_stack(st.terrain);
  if (!st.tx.empty()) {
    const auto [e, n] = parse_pair(st.tx, "--tx");
    options.tx_itm = {e, n};
  } else {
    const auto [lon, lat] = parse_pair(st.tx_lonlat, "--tx-lonlat");
    const Wgs84Transform to_stack = Wgs84Transform::for_stack(terrain);
    options.tx_itm = to_stack.forward(lon, lat);
    if (!terrain.grid.cell_from_itm(options.tx_itm.e_m, options.tx_itm.n_m))
      throw InputError("--tx-lonlat " + st.tx_lonlat + " (lon, lat) lies outside the terrain " + st.terrain +
                       (lands_on_grid_swapped(to_stack, terrain.grid, lon, lat) ? " (is it LON,LAT, not LAT,LON?)"
                                                                                : ""));
  }
  validate_coverage_options(options, terrain);

  // ---- run -----------------------------------------------------------------------------------
  const LosScene scene(terrain, los);
  const LinkEvaluator links(scene, options.model);
  const CoverageRaster cov = compute_coverage(links, options, progress());
  write_coverage_geotiff(cov, terrain, st.out);
  if (!st.png.empty()) write_coverage_png(cov, terrain, st.figure, st.png);

  std::size_t cells = 0, visible = 0, above = 0;
  for (std::size_t i = 0; i < cov.los.size(); ++i) {
    if (cov.los[i] == 255) continue;
    ++cells;
    visible += cov.los[i] == 1;
    above += cov.rssi_dbm[i] >= st.figure.contour_dbm;
  }
  const double pct = cells ? 100.0 / static_cast<double>(cells) : 0.0;
  spdlog::info("coverage: tx ({:.1f}, {:.1f}) at {:.1f} m AMSL, model {}, k {}: {} cells, {:.1f} % LOS, "
               "{:.1f} % >= {} dBm; {} in {:.2f} s",
               cov.tx.e_m, cov.tx.n_m, cov.tx.z_m, obstruction_model_name(options.model.model), format_k(los.k_factor),
               cells, visible * pct, above * pct, st.figure.contour_dbm, st.out,
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
}

void run_batch(const BatchState& st) {
  const auto t0 = std::chrono::steady_clock::now();
  MpiWorld& mpi = MpiWorld::get();
  CoverageBatchOptions batch = st.batch;
  LosOptions los = st.link.los;
  batch.site_defaults = st.link.options;
  resolve_link_options(st.link, batch.site_defaults, los);
  require_finite(batch.threshold_dbm, "--threshold-dbm");
  batch.shard_index = mpi.rank();
  batch.shard_count = mpi.size();
  const std::filesystem::path out_dir(st.link.out);

  // Every rank loads the terrain and builds its own scene; ranks share nothing but the index rows.
  const TerrainStack terrain = load_terrain_stack(st.link.terrain);
  const std::vector<CoverageSite> sites = read_coverage_sites(st.sites, terrain);
  {  // no site's raster, nor the index, may land on an input
    std::vector<FileFlag> outputs{{"index.csv", (out_dir / "index.csv").string()}};
    for (const CoverageSite& site : sites) outputs.emplace_back("site " + site.name, (out_dir / (site.name + ".tif")).string());
    require_distinct_outputs(outputs, {{"--terrain", st.link.terrain}, {"--sites", st.sites},
                                       {"--landcover-loss", st.link.landcover_loss}});
  }
  validate_coverage_batch(sites, batch, terrain);  // before the scene is built
  const LosScene scene(terrain, los);
  if (mpi.rank() == 0)
    spdlog::info("coverage batch: {} sites, {} rank(s); scene built in {:.2f} s", sites.size(), mpi.size(),
                 scene.build_seconds());
  const auto t_sites = std::chrono::steady_clock::now();
  auto log_site = [&](const BatchSiteResult& r, std::size_t done, std::size_t total) {
    const double elapsed_s = seconds_since(t_sites);
    const double eta_s = elapsed_s / static_cast<double>(done) * static_cast<double>(total - done);
    const std::string who = mpi.parallel() ? fmt::format("rank {}: ", mpi.rank()) : std::string();
    spdlog::info("{}[{}/{}] {}: {} ({} of {} cells >= {} dBm, {:.3f} s); ETA {:.1f} s", who, done, total, r.name,
                 r.reused ? "reused" : "computed", r.cells_at_or_above, r.cells_in_radius, batch.threshold_dbm,
                 r.seconds, eta_s);
  };
  const std::vector<BatchSiteResult> mine = run_coverage_batch(scene, sites, batch, out_dir, log_site,
                                                               mpi.rank() == 0 ? progress() : nullptr);
  const std::vector<std::string> shards = mpi.gather(encode_batch_results(mine));
  if (mpi.rank() != 0) return;
  std::vector<BatchSiteResult> all;
  for (const std::string& b : shards) {
    std::vector<BatchSiteResult> part = decode_batch_results(b);
    all.insert(all.end(), part.begin(), part.end());
  }
  write_batch_index(all, batch.threshold_dbm, out_dir / "index.csv");
  const double run_s = seconds_since(t0), sites_s = seconds_since(t_sites);
  std::size_t reused = 0;
  for (const auto& r : all) reused += r.reused;
  spdlog::info("coverage batch: {} sites ({} computed, {} kept) in {:.2f} s ({:.2f} s after set-up, {:.1f} sites/s) "
               "-> {}",
               all.size(), all.size() - reused, reused, run_s, sites_s,
               sites_s > 0 ? static_cast<double>(all.size()) / sites_s : 0.0, (out_dir / "index.csv").string());
}

/// Registers the options shared by `coverage` and `coverage batch` (see resolve_link_options).
void add_link_options(CLI::App* cmd, CoverageState& st) {
  cmd->add_option("--rx-agl", st.options.rx_agl_m, "Receiver height above the surface at each cell centre, m (>= 0)");
  cmd->add_option("--radius-m", st.options.radius_m, "Cells farther than this (horizontally) are left out (NaN), m");
  cmd->add_option("--tx-power-dbm", st.options.budget.tx_power_dbm, "Transmit power, dBm");
  cmd->add_option("--tx-gain-dbi", st.options.budget.tx_gain_dbi, "Transmit antenna gain, dBi");
  cmd->add_option("--rx-gain-dbi", st.options.budget.rx_gain_dbi, "Receive antenna gain, dBi");
  cmd->add_option("--freq-ghz", st.options.budget.freq_ghz, "Carrier frequency, GHz");
  cmd->add_option("--k", st.k, "Effective Earth-radius factor k (>= " + format_k(kMinKFactor) + "), or 'inf' for a flat Earth");
  cmd->add_option("--model", st.model,
                  "NLOS model: knife-edge (P.526 J(nu) at the dominant edge), deygout (up to --deygout-edges), "
                  "constant (+ --constant-nlos-db), rma-av (TR 36.777 LoS/NLoS path loss, a base station to an aerial UE)")
      ->check(CLI::IsMember({"knife-edge", "deygout", "constant", "rma-av"}));
  cmd->add_option("--constant-nlos-db", st.options.model.constant_nlos_db, "Excess loss of the constant model, dB");
  cmd->add_option("--deygout-edges", st.options.model.deygout_max_edges, "Edges of the Deygout construction (1-3)");
  cmd->add_option("--diffraction-on-los", st.options.model.diffraction_on_los,
                  "Apply the P.526 knife-edge loss on line-of-sight paths whose first Fresnel zone is partly "
                  "blocked (true/false)");
  cmd->add_option("--landcover-loss", st.landcover_loss,
                  "CSV table 'class_code,class_name,loss_db' (default: the built-in table, equal to "
                  "assets/landcover_loss.csv)");
  cmd->add_flag("--no-landcover", st.no_landcover, "Do not apply the receiver cell's land-cover loss");
}

void add_batch(CLI::App& coverage) {
  auto st = std::make_shared<BatchState>();
  st->link.k = format_k(st->link.los.k_factor);
  st->link.model = obstruction_model_name(st->link.options.model.model);
  CLI::App* cmd = coverage.add_subcommand(
      "batch", "Coverage rasters for every site of a CSV with one terrain load and one LOS scene: DIR/<site>.tif "
               "per site (the GeoTIFF of `skyrelay coverage`) and DIR/index.csv. Sites whose GeoTIFF is already "
               "valid for these options are kept (resume). Under mpirun the sites are split over the ranks");
  cmd->footer(
      "SITES: a CSV with a header line naming its columns: name, e_m,n_m (terrain CRS, m) or lon,lat (WGS 84), "
      "agl_m (transmitter height above ground, m), and optionally tx_power_dbm and model (empty cell: the option "
      "given here). Lines starting with '#' are skipped. See README.md, 'coverage batch'.");
  cmd->add_option("--terrain", st->link.terrain, "Terrain stack GeoTIFF (from `skyrelay terrain prepare` or `synth`)")
      ->required();
  cmd->add_option("--sites", st->sites, "Sites CSV (see below)")->required();
  cmd->add_option("--out", st->link.out, "Output folder (created if missing): <site>.tif per site and index.csv")
      ->required();
  add_link_options(cmd, st->link);
  cmd->add_option("--threshold-dbm", st->batch.threshold_dbm, "Cells with RSSI at or above this are counted in index.csv, dBm");
  cmd->add_flag("--force", st->batch.force, "Recompute every site, even those whose GeoTIFF is valid for this run");
  cmd->callback([st] { MpiWorld::get().run([&] { run_batch(*st); }); });
}

}  // namespace

void add_coverage_commands(CLI::App& root) {
  auto st = std::make_shared<CoverageState>();
  st->k = format_k(st->los.k_factor);
  st->model = obstruction_model_name(st->options.model.model);
  CLI::App* cmd = add_family(root, "coverage");
  cmd->footer(
      "RSSI = P_tx + G_tx + G_rx - FSPL - obstruction - land-cover loss (ITU-R P.525/P.526; or 3GPP TR 36.777 "
      "RMa-AV). Writes OUT as a 2-band float32 GeoTIFF (rssi_dbm, los 1/0; NaN, the nodata, outside the radius) and, with --png, a figure.");
  // --terrain and --out are required when no subcommand is given (checked in the
  // callback): `coverage batch` has its own.
  cmd->add_option("--terrain", st->terrain,
                  "Terrain stack GeoTIFF (from `skyrelay terrain prepare` or `synth`); required");
  cmd->add_option("--tx", st->tx, "Transmitter position 'E,N' in the stack's CRS (EPSG:2157 metres by default)");
  cmd->add_option("--tx-lonlat", st->tx_lonlat, "Transmitter position 'LON,LAT' in WGS 84 degrees")->excludes("--tx");
  cmd->add_option("--tx-agl", st->options.tx_agl_m, "Transmitter height above the terrain surface, m (>= 0)");
  add_link_options(cmd, *st);
  cmd->add_option("--contour-dbm", st->figure.contour_dbm, "RSSI contour drawn on the PNG and reported, dBm");
  cmd->add_option("--out", st->out, "Output GeoTIFF; required");
  cmd->add_option("--png", st->png, "Also write a PNG figure here");
  add_batch(*cmd);
  cmd->callback([st, cmd] {
    if (cmd->got_subcommand("batch")) return;
    if (st->terrain.empty()) throw CLI::RequiredError("--terrain");
    if (st->out.empty()) throw CLI::RequiredError("--out");
    require_distinct_outputs({{"--out", st->out}, {"--png", st->png}},
                             {{"--terrain", st->terrain}, {"--landcover-loss", st->landcover_loss}});
    run_coverage(*st);
  });
}

}  // namespace skyrelay::cli
