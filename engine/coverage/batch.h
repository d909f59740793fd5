#pragma once
// Coverage rasters for many sites in one run (`skyrelay coverage batch`): one LOS scene
// serves every site, each site's raster is written as its own GeoTIFF (the writer of
// `skyrelay coverage`), and an index lists them. A site whose GeoTIFF already exists and
// carries this run's key (metadata SKYRELAY_BATCH_KEY) is not computed again, so an
// interrupted batch resumes where it stopped. The sites can be split into shards
// ("shard k of n": sites i with i % n == k) that separate processes run; the index is
// then assembled from every shard's results (encode/decode below).
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "coverage/coverage.h"
#include "raycast/los_scene.h"

namespace skyrelay {

/// One transmitter site of a batch, as read from the sites CSV (read_coverage_sites).
struct CoverageSite {
  std::string name;                           ///< unique; also the GeoTIFF's stem (<name>.tif)
  Point2 tx_itm;                              ///< position in the terrain CRS, m
  double tx_agl_m = 0.0;                      ///< transmitter height above the surface, m
  std::optional<double> tx_power_dbm;         ///< overrides the batch's transmit power, dBm
  std::optional<ObstructionModel> model;      ///< overrides the batch's obstruction model
  int line = 0;                               ///< line of the CSV it came from (1 = header)
};

/// Reads a sites CSV. The first line is a header naming the columns, in any order:
///   name                      required; letters, digits, '.', '_' and '-' only, unique
///   e_m,n_m  or  lon,lat      required, one pair: ITM (terrain CRS) metres, or WGS 84 degrees
///   agl_m                     required; transmitter height above ground, m (>= 0)
///   tx_power_dbm              optional; empty cell = the batch's power
///   model                     optional; knife-edge, deygout, constant or rma-av; empty = the batch's
/// Blank lines and lines starting with '#' are skipped. Throws InputError with one line
/// "<file>:<line>: column <n> '<name>': <what was expected>" for a bad cell, an unknown
/// or missing column, a duplicate name, or a site off the terrain; InputError if the
/// file cannot be read or holds no site.
std::vector<CoverageSite> read_coverage_sites(const std::filesystem::path& csv, const TerrainStack& terrain);

/// Options of one batch. The per-site values (position, height, and power and model
/// where the CSV gives them) replace those of `site_defaults`.
struct CoverageBatchOptions {
  /// Every site's coverage options but its position and height: receiver height,
  /// radius, budget, model (the defaults of `skyrelay coverage`).
  CoverageOptions site_defaults;
  /// Cells with RSSI at or above this are counted in the index (tau_a), dBm.
  double threshold_dbm = -90.0;
  /// Recompute every site, even those whose GeoTIFF is valid for this run.
  bool force = false;
  /// This process runs the sites i with i % shard_count == shard_index.
  int shard_index = 0;
  /// Number of shards the batch is split into (processes running it), >= 1.
  int shard_count = 1;
};

/// One site's entry in the index.
struct BatchSiteResult {
  std::size_t site = 0;          ///< position in the sites CSV (0-based)
  std::string name;              ///< site name
  std::string file;              ///< GeoTIFF file name, relative to the output folder
  long cells_in_radius = 0;      ///< cells within the radius
  long cells_at_or_above = 0;    ///< cells with RSSI >= threshold_dbm
  double seconds = 0.0;          ///< wall time spent on the site in this run, s
  bool reused = false;           ///< its GeoTIFF was already valid and was kept
};

/// The coverage options of `site` in a batch with `options`.
CoverageOptions batch_site_options(const CoverageSite& site, const CoverageBatchOptions& options);

/// The key written into a site's GeoTIFF (SKYRELAY_BATCH_KEY): SHA-256 of the software
/// version, the terrain's content hash, the LOS scene's options (k, R, epsilon) and
/// every coverage option of the site. Any change of these gives another key.
std::string batch_site_key(const CoverageOptions& site_options, const LosScene& scene,
                           const std::string& terrain_hash);

/// Checks a batch before any work: the shard, the threshold, the options the sites share
/// (radius, receiver height, frequency, model...; "coverage batch: <why>"), then every
/// site's own ("site '<name>' (line <n>): <why>"). Throws InputError. run_coverage_batch
/// calls it; a caller may call it before it builds the scene.
void validate_coverage_batch(const std::vector<CoverageSite>& sites, const CoverageBatchOptions& options,
                             const TerrainStack& terrain);

/// Runs this shard's sites of `sites` on `scene`, in CSV order, into `out_dir` (created
/// if missing): <name>.tif per site, written atomically by write_coverage_geotiff with
/// SKYRELAY_BATCH_KEY and SKYRELAY_SITE in its metadata. A site whose file exists with
/// this run's key is read back for the index instead (unless options.force).
/// `on_site` (may be empty) is called after each site with its result and the number
/// of this shard's sites done and in all. Progress: one unit per site. Throws
/// InputError for options out of range, RunError if a file cannot be written.
std::vector<BatchSiteResult> run_coverage_batch(
    const LosScene& scene, const std::vector<CoverageSite>& sites, const CoverageBatchOptions& options,
    const std::filesystem::path& out_dir,
    const std::function<void(const BatchSiteResult&, std::size_t done, std::size_t total)>& on_site = {},
    Progress* progress = nullptr);

/// Results as bytes (one tab-separated line each), to hand from a shard to the process
/// that writes the index; decode_batch_results reads them back exactly.
std::string encode_batch_results(const std::vector<BatchSiteResult>& results);
/// Inverse of encode_batch_results. Throws RunError for bytes it did not write.
std::vector<BatchSiteResult> decode_batch_results(std::string_view bytes);

/// Writes index.csv: "site,file,threshold_dbm,cells_in_radius,cells_at_or_above,seconds,status"
/// (status computed or reused), one row per result, sorted by position in the sites
/// CSV, atomically. Every column but `seconds` (and `status`, on a resumed run) depends
/// only on the inputs.
void write_batch_index(std::vector<BatchSiteResult> results, double threshold_dbm,
                       const std::filesystem::path& path);

}  // namespace skyrelay
