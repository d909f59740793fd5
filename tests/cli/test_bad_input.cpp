// The bad-input matrix: every user-facing error of ERRORS.md, run through the real binary.
// Each case asserts the exit code, the one-line message (pattern), and that no output
// file exists afterwards. Case names match the "test" column of ERRORS.md.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "fixtures.h"
#include "support/test_support.h"

namespace skyrelay::test {
namespace {
namespace fs = std::filesystem;

struct BadInput {
  std::string name;                  ///< ERRORS.md test id
  std::string args;                  ///< skyrelay arguments; {dir} = the case's folder
  int exit_code;                     ///< expected exit status
  std::string message;               ///< ECMAScript regex the error line must match
  std::vector<std::string> outputs;  ///< files (in {dir}) that must not exist afterwards
  bool needs_cache = false;          ///< start from ok.csfub and truncated.csfub (from ok.toml)
};

std::ostream& operator<<(std::ostream& os, const BadInput& c) { return os << c.name; }

std::string substitute(std::string s, const fs::path& dir) {
  for (auto pos = s.find("{dir}"); pos != std::string::npos; pos = s.find("{dir}"))
    s.replace(pos, 5, dir.string());
  return s;
}

void write_text(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

/// Inputs every case may refer to, built once per case folder.
void build_inputs(const fs::path& dir) {
  write_flat_stack(dir / "flat.tif", 40, 40, 50.0f);
  write_flat_stack(dir / "water.tif", 40, 40, 0.0f, /*landclass=*/0.0f);
  write_flat_stack(dir / "land.tif", 40, 40, 1.0f);  // a land mask: 1 everywhere
  write_flat_stack(dir / "nan.tif", 8, 8, std::nanf(""));
  write_flat_stack(dir / "oneband.tif", 8, 8, 10.0f, 1.0f, /*bands=*/1);
  write_flat_stack(dir / "degrees.tif", 8, 8, 10.0f, 1.0f, 3, /*epsg=*/4326);
  write_flat_stack(dir / "mercator.tif", 8, 8, 10.0f, 1.0f, 3, /*epsg=*/3857);
  write_text(dir / "flat_site.csv", "name,e_m,n_m,agl_m\nflat,568000,692000,30\n");
  write_flat_stack(dir / "deep.tif", 8, 8, -1e30f);  // an untagged nodata value
  write_ungeoreferenced_tif(dir / "nogeo.tif");
  write_corrupt_tif(dir / "corrupt.tif");
  write_truncated_copy(dir / "flat.tif", dir / "truncated.tif", 600);
  std::ofstream(dir / "not_a_dir") << "file";
  fs::create_directory(dir / "a_folder");
  // Scenarios on flat.tif (region 8 km square inside it).
  const std::string base = "name = \"flat\"\n[region]\ncentre_e_m = 568000.0\ncentre_n_m = 692000.0\n"
                           "width_m = 8000.0\nheight_m = 8000.0\n[bs]\ne_m = 567000.0\nn_m = 691000.0\n";
  write_text(dir / "ok.toml", base + "[terrain]\nstack = \"flat.tif\"\n");
  write_text(dir / "other.toml", base + "[candidates]\naltitudes_agl_m = [60.0]\n[terrain]\nstack = \"flat.tif\"\n");
  write_text(dir / "unknown_key.toml", base + "[uav]\nbogus_speed = 3.0\n[terrain]\nstack = \"flat.tif\"\n");
  write_text(dir / "nan.toml", base + "[uav]\nmin_agl_m = nan\n[terrain]\nstack = \"flat.tif\"\n");
  write_text(dir / "inf.toml", base + "[link]\nfreq_ghz = inf\n[terrain]\nstack = \"flat.tif\"\n");
  write_text(dir / "inverted.toml",
             base + "[uav]\nmin_agl_m = 300.0\nmax_agl_m = 30.0\n[terrain]\nstack = \"flat.tif\"\n");
  write_text(dir / "outside.toml",
             "[region]\ncentre_e_m = 400000.0\ncentre_n_m = 900000.0\nwidth_m = 8000.0\nheight_m = 8000.0\n"
             "[bs]\ne_m = 400000.0\nn_m = 900000.0\n[terrain]\nstack = \"flat.tif\"\n");
  write_text(dir / "water.toml", base + "[terrain]\nstack = \"water.tif\"\n");
  write_text(dir / "edge.toml",  // the region's west edge is the terrain's
             "[region]\ncentre_e_m = 564000.0\ncentre_n_m = 692000.0\nwidth_m = 8000.0\nheight_m = 8000.0\n"
             "[bs]\ne_m = 564000.0\nn_m = 692000.0\n[terrain]\nstack = \"flat.tif\"\n");
  write_text(dir / "auto_far.toml", "[region]\ncentre_e_m = 100000.0\ncentre_n_m = 100000.0\n"
                                    "[bs]\ne_m = 100000.0\nn_m = 100000.0\n");  // terrain.stack = "auto"
  write_text(dir / "syntax.toml", "[region\ncentre_e_m = 1\n");
  write_text(dir / "bad_class_table.csv", "code,class\n211,open\n");
  // Sites files of `coverage batch` on flat.tif.
  write_text(dir / "sites_nan.csv", "name,e_m,n_m,agl_m\na,568000,692000,abc\n");
  write_text(dir / "sites_outside.csv", "name,e_m,n_m,agl_m\na,100,100,30\n");
  write_text(dir / "sites_edge.csv", "name,e_m,n_m,agl_m\na,568000,692000,30\nb,575900,692000,30\n");
  write_text(dir / "sites_dup.csv", "name,e_m,n_m,agl_m\na,568000,692000,30\na,566000,690000,30\n");
  write_text(dir / "sites_ok.csv", "name,e_m,n_m,agl_m\na,568000,692000,30\n");
  write_text(dir / "sites_column.csv", "name,e_m,n_m,agl_m,height\na,568000,692000,30,5\n");
}

class BadInputTest : public ::testing::TestWithParam<BadInput> {};

TEST_P(BadInputTest, FailsCleanly) {
  const BadInput& c = GetParam();
  TempDir dir;
  build_inputs(dir.path());
  if (c.needs_cache) {
    // Cases about caches start from a valid cache of ok.toml.
    const auto r = run_skyrelay("-q csfub precompute --scenario " + (dir / "ok.toml").string() + " --out " +
                                (dir / "ok.csfub").string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    write_truncated_copy(dir / "ok.csfub", dir / "truncated.csfub", fs::file_size(dir / "ok.csfub") / 2);
  }
  const std::string args = substitute(c.args, dir.path());
  const auto before = list_dir(dir.path());
  std::vector<std::pair<std::string, std::string>> inputs;  // every file the case starts with, and its bytes
  for (const auto& name : before)
    if (fs::is_regular_file(dir / name)) inputs.emplace_back(name, read_file_bytes(dir / name));
  const CommandResult r = run_skyrelay("--no-progress " + args);
  EXPECT_EQ(r.exit_code, c.exit_code) << r.output;
  // Exactly one error line, and it matches the documented message.
  std::istringstream lines(r.output);
  std::string line, error_line;
  int error_lines = 0;
  while (std::getline(lines, line))
    if (line.find("[error]") != std::string::npos) {
      ++error_lines;
      if (error_line.empty()) error_line = line;
    }
  EXPECT_EQ(error_lines, 1) << r.output;
  // The error ends the output: no line of it runs on (an echoed newline, a usage hint) below it.
  const std::string tail = r.output.substr(r.output.find(error_line) + error_line.size());
  EXPECT_EQ(tail.find_first_not_of(" \n"), std::string::npos) << r.output;
  RecordProperty("exit_code", r.exit_code);
  RecordProperty("message", error_line);
  EXPECT_TRUE(std::regex_search(error_line, std::regex(c.message, std::regex::icase)))
      << "message: " << error_line << "\nexpected pattern: " << c.message;
  for (const auto& o : c.outputs) EXPECT_FALSE(fs::exists(dir / o)) << o << " was left behind";
  // Nothing new at all in the folder (no temporary files either), beyond what the
  // command was asked to read.
  const auto after = list_dir(dir.path());
  EXPECT_EQ(after.size(), before.size()) << "new files appeared";
  // ... and every file it started with, its inputs among them, is as it was.
  for (const auto& [name, bytes] : inputs) EXPECT_TRUE(read_file_bytes(dir / name) == bytes) << name << " was changed";
}

// clang-format off
const BadInput kCases[] = {
  // ---- usage (exit 1)
  {"UsageNegativeSeed", "scenario users --scenario {dir}/ok.toml --seed -1 --out {dir}/users.csv", 1, "--seed: expected a whole number 0\\.\\.18446744073709551615, got '-1'", {"users.csv"}},
  {"UsageTrajectorySeedBeyond64Bits", "csfub run --scenario {dir}/ok.toml --seed 18446744073709551616 --out {dir}/o.csv", 1, "--seed: expected a whole number 0\\.\\.18446744073709551615, got '18446744073709551616'", {"o.csv"}},
  {"UsageSeedBeyondToml", "dataset --scenario {dir}/ok.toml --seed 9223372036854775808 --transitions 10 --out {dir}/d.h5", 1, "--seed: expected a whole number 0\\.\\.9223372036854775807, got '9223372036854775808'", {"d.h5"}},
  {"UsageThreadsTooMany", "--threads 100000 coverage --terrain {dir}/flat.tif --tx 568000,692000 --out {dir}/cov.tif", 1, "--threads: expected 0 \\(one per core\\) to 1024 threads, got '100000'", {"cov.tif"}},
  {"UsageUnknownCommand", "--threads 1 bogus --out {dir}/x.tif", 1, "unknown command 'bogus'; `skyrelay --help` lists the commands", {"x.tif"}},
  {"UsageUnknownFlag", "terrain info {dir}/flat.tif --no-such-flag", 1, "The following argument was not expected: --no-such-flag; `skyrelay terrain info --help` lists the options$", {}},
  {"UsageExclusiveOptions", "csfub run --scenario {dir}/ok.toml --exact --cache {dir}/c.csfub --out {dir}/r.csv", 1, "--exact excludes --cache; `skyrelay csfub run --help` lists the options$", {"r.csv"}},
  {"UsageMissingRequired", "coverage --terrain {dir}/flat.tif --tx 568000,692000", 1, "--out is required; `skyrelay coverage --help` lists the options$", {}},
  // ---- terrain prepare / info
  {"TerrainMissingDem", "terrain prepare --dem {dir}/nope.tif --landcover {dir}/flat.tif --landmask {dir}/flat.tif --out {dir}/out.tif", 2, "nope\\.tif", {"out.tif", "out.png", "out.json"}},
  {"TerrainUngeoreferencedDem", "terrain prepare --dem {dir}/nogeo.tif --landcover {dir}/flat.tif --landmask {dir}/flat.tif --out {dir}/out.tif", 2, "nogeo\\.tif.*georef", {"out.tif", "out.png", "out.json"}},
  {"TerrainCorruptDem", "terrain prepare --dem {dir}/corrupt.tif --landcover {dir}/flat.tif --landmask {dir}/flat.tif --out {dir}/out.tif", 2, "corrupt\\.tif", {"out.tif", "out.png", "out.json"}},
  {"TerrainTruncatedDem", "terrain prepare --dem {dir}/truncated.tif --landcover {dir}/flat.tif --landmask {dir}/flat.tif --out {dir}/out.tif", 2, "truncated\\.tif", {"out.tif", "out.png", "out.json"}},
  {"TerrainResolutionZero", "terrain prepare --dem {dir}/flat.tif --res 0 --out {dir}/out.tif", 2, "--res", {"out.tif"}},
  {"TerrainResolutionNaN", "terrain prepare --dem {dir}/flat.tif --res nan --out {dir}/out.tif", 2, "(res|resolution).*(finite|positive|nan)", {"out.tif"}},
  {"TerrainExtentMalformed", "terrain prepare --dem {dir}/flat.tif --extent 1,2,3 --out {dir}/out.tif", 2, "--extent", {"out.tif"}},
  {"TerrainExtentTrailingComma", "terrain prepare --dem {dir}/flat.tif --extent 1,2,3,4, --out {dir}/out.tif", 2, "--extent: expected four numbers 'E0,N0,E1,N1', got '1,2,3,4,'", {"out.tif"}},
  {"TerrainExtentOutsideData", "terrain prepare --dem {dir}/flat.tif --landcover {dir}/flat.tif --landmask {dir}/flat.tif --extent 400000,900000,404000,904000 --out {dir}/out.tif", 2, "outside|no dem|covers no", {"out.tif"}},
  {"TerrainClassCodeMissing", "terrain prepare --dem {dir}/flat.tif --landcover {dir}/flat.tif --landmask {dir}/land.tif --class-table {dir}/bad_class_table.csv --extent 560000,684000,576000,700000 --out {dir}/out.tif", 2, "code", {"out.tif"}},
  {"TerrainPrepareOutputIsAFolder", "terrain prepare --dem {dir}/flat.tif --landcover {dir}/flat.tif --landmask {dir}/flat.tif --out {dir}/a_folder", 2, "a_folder: output path is a directory", {"a_folder.png", "a_folder.json"}},
  {"TerrainSynthTooLarge", "terrain synth --cols 100000 --rows 100000 --out {dir}/out.tif", 2, "grid 100000 x 100000 cells exceeds the limit of 400000000 cells", {"out.tif"}},
  {"TerrainSynthBadCell", "terrain synth --cell nan --out {dir}/out.tif", 2, "synthetic terrain: cell size \\(--cell\\) nan: expected a size 0\\.1\\.\\.100000 m", {"out.tif"}},
  {"TerrainOutputDirMissing", "terrain synth --out {dir}/no/such/dir/out.tif", 2, "does not exist", {}},
  {"TerrainOutputUnderAFile", "terrain synth --out {dir}/not_a_dir/out.tif", 2, "not_a_dir' is not a directory", {}},
  {"TerrainInfoMissing", "terrain info {dir}/nope.tif", 2, "nope\\.tif", {}},
  {"TerrainInfoUngeoreferenced", "terrain info {dir}/nogeo.tif", 2, "nogeo\\.tif.*georef", {}},
  {"TerrainInfoCorrupt", "terrain info {dir}/corrupt.tif", 2, "corrupt\\.tif", {}},
  {"TerrainGeographicCrs", "terrain prepare --dem {dir}/flat.tif --epsg 4326 --res 0.01 --extent -9,52,-8,53 --out {dir}/out.tif", 2, "--epsg 4326: CRS \\(WGS 84\\) is geographic \\(degrees\\); a terrain stack needs a projected CRS in metres", {"out.tif", "out.png", "out.json"}},
  {"OutputIsAnInputCoverage", "coverage --terrain {dir}/flat.tif --tx 568000,692000 --out {dir}/flat.tif", 2, "--out .*flat\\.tif: the same file as the input --terrain", {}},
  {"OutputIsAnInputBatchSite", "coverage batch --terrain {dir}/flat.tif --sites {dir}/flat_site.csv --out {dir}", 2, "site flat .*flat\\.tif: the same file as the input --terrain", {"index.csv"}},
  {"OutputIsAnInputTerrainPrepareSidecar", "terrain prepare --dem {dir}/flat.tif --landcover {dir}/flat.tif --landmask {dir}/flat.tif --class-table {dir}/stack.json --out {dir}/stack.tif", 2, "the stack's summary .*stack\\.json: the same file as the input --class-table", {"stack.tif", "stack.png"}},
  {"BenchJsonIsTheTerrain", "bench --terrain {dir}/flat.tif --sites 1 --json {dir}/flat.tif", 2, "--json .*flat\\.tif: the same file as the input --terrain", {}},
  {"OutputIsAnInputTerrainPrepare", "terrain prepare --dem {dir}/flat.tif --landcover {dir}/flat.tif --landmask {dir}/flat.tif --out {dir}/flat.tif", 2, "--out .*flat\\.tif: the same file as the input --landcover", {}},
  {"OutputIsAnInputScenarioUsers", "scenario users --scenario {dir}/ok.toml --out {dir}/ok.toml", 2, "--out .*ok\\.toml: the same file as the input --scenario", {}},
  {"OutputIsAnInputCsfubRun", "csfub run --scenario {dir}/ok.toml --cache {dir}/ok.csfub --out {dir}/u.csv --png {dir}/ok.csfub", 2, "--png .*ok\\.csfub: the same file as the input --cache", {"u.csv"}, true},
  {"OutputIsAnInputCsfubStack", "csfub precompute --scenario {dir}/ok.toml --out {dir}/flat.tif", 2, "--out .*flat\\.tif: the same file as the input terrain\\.stack", {}},
  {"OutputIsAnInputDataset", "dataset --scenario {dir}/ok.toml --transitions 40 --out {dir}/d.h5 --obs-cache {dir}/ok.toml", 2, "--obs-cache .*ok\\.toml: the same file as the input --scenario", {"d.h5"}},
  {"LaterOutputUnwritable", "csfub run --scenario {dir}/ok.toml --out {dir}/u.csv --geojson {dir}/not_a_dir/u.json", 2, "not_a_dir' is not a directory", {"u.csv"}},
  {"LaterOutputUnwritableUsers", "scenario users --scenario {dir}/ok.toml --out {dir}/u.csv --geojson {dir}/a_folder", 2, "a_folder: output path is a directory", {"u.csv"}},
  {"TerrainOutputNamedLikeItsFigure", "terrain synth --png --out {dir}/s.png", 2, "--out .*s\\.png: the stack's figure is written beside it as .*s\\.png, the same file; give the GeoTIFF a \\.tif name", {"s.png"}},
  {"TerrainDistortingCrs", "terrain prepare --dem {dir}/flat.tif --landcover {dir}/flat.tif --landmask {dir}/flat.tif --epsg 3857 --res 400 --extent -930000,6950000,-920000,6960000 --out {dir}/out.tif", 2, "--epsg 3857: CRS \\(WGS 84 / Pseudo-Mercator\\) scales distance by 1\\.6[0-9]* at lon -8\\.[0-9]+, lat 52\\.[0-9]+, more than 1 % from true", {"out.tif", "out.png", "out.json"}},
  {"TerrainInfoDistortingStack", "terrain info {dir}/mercator.tif", 2, "mercator\\.tif: CRS \\(WGS 84 / Pseudo-Mercator\\) scales distance by 1\\.6", {}},
  {"TerrainSynthNoCrs", "terrain synth --epsg 0 --out {dir}/out.tif --png", 2, "--epsg 0: expected the EPSG code of a projected CRS in metres", {"out.tif", "out.png"}},
  {"TerrainSynthDistortingCrs", "terrain synth --epsg 3857 --origin -913000,6980000 --cols 16 --rows 16 --out {dir}/out.tif --png", 2, "--epsg 3857: CRS \\(WGS 84 / Pseudo-Mercator\\) scales distance by 1\\.6", {"out.tif", "out.png"}},
  {"TerrainInfoGeographicStack", "terrain info {dir}/degrees.tif", 2, "degrees\\.tif: CRS \\(WGS 84\\) is geographic \\(degrees\\)", {}},
  {"CoverageGeographicStack", "coverage --terrain {dir}/degrees.tif --tx-lonlat -8.19,52.99 --out {dir}/cov.tif", 2, "degrees\\.tif: CRS \\(WGS 84\\) is geographic", {"cov.tif"}},
  {"TerrainInfoElevationOutOfRange", "terrain info {dir}/deep.tif", 2, "deep\\.tif: elevation -1e\\+30 m at col 0, row 0 is outside -12000\\.\\.9000 m", {}},
  {"TerrainInfoTooFewBands", "terrain info {dir}/oneband.tif", 2, "oneband\\.tif.*band", {}},
  {"TerrainInfoNodataVoid", "terrain info {dir}/nan.tif", 2, "nan\\.tif.*(nan|nodata|void)", {}},
  // ---- coverage
  {"CoverageTerrainMissing", "coverage --terrain {dir}/nope.tif --tx 568000,692000 --out {dir}/cov.tif", 2, "nope\\.tif", {"cov.tif"}},
  {"CoverageTxOffTheMesh", "coverage --terrain {dir}/flat.tif --tx 560100,692000 --out {dir}/cov.tif", 2, "transmitter \\(560100, 692000\\) lies within half a cell of the terrain's edge, outside the LOS mesh, which joins the cell centres \\(E 560200-575800, N 684200-699800\\)", {"cov.tif"}},
  {"CoverageTxOutsideTerrain", "coverage --terrain {dir}/flat.tif --tx 100,100 --out {dir}/cov.tif --png {dir}/cov.png", 2, "outside", {"cov.tif", "cov.png"}},
  {"CoverageTxLonLatSwapped", "coverage --terrain {dir}/flat.tif --tx-lonlat 52.98,-8.48 --out {dir}/cov.tif", 2, "--tx-lonlat 52\\.98,-8\\.48 \\(lon, lat\\) lies outside the terrain .*flat\\.tif \\(is it LON,LAT, not LAT,LON\\?\\)$", {"cov.tif"}},
  {"CoverageTxLonLatOutside", "coverage --terrain {dir}/flat.tif --tx-lonlat -6.26,53.35 --out {dir}/cov.tif", 2, "--tx-lonlat -6\\.26,53\\.35 \\(lon, lat\\) lies outside the terrain .*flat\\.tif$", {"cov.tif"}},
  {"CoverageTxHeightNaN", "coverage --terrain {dir}/flat.tif --tx 568000,692000 --tx-agl nan --out {dir}/cov.tif", 2, "nan|finite", {"cov.tif"}},
  {"CoverageTxInsideGround", "coverage --terrain {dir}/flat.tif --tx 568000,692000 --tx-agl -10 --out {dir}/cov.tif", 2, "ground|agl|>= 0", {"cov.tif"}},
  {"CoverageTxTooHigh", "coverage --terrain {dir}/flat.tif --tx 568000,692000 --tx-agl 1e12 --out {dir}/cov.tif", 2, "transmitter height 1e\\+12 m AGL: expected a finite height in 0\\.\\.10000 m", {"cov.tif"}},
  {"CoveragePowerOutOfRange", "coverage --terrain {dir}/flat.tif --tx 568000,692000 --tx-power-dbm 1e39 --out {dir}/cov.tif", 2, "transmit power 1e\\+39 dBm: expected a finite value in -50\\.\\.90 dBm", {"cov.tif"}},
  {"CoverageSameOutputTwice", "coverage --terrain {dir}/flat.tif --tx 568000,692000 --out {dir}/cov.tif --png {dir}/./cov.tif", 2, "--png .*cov\\.tif: the same file as --out", {"cov.tif"}},
  {"CoverageNegativeRadius", "coverage --terrain {dir}/flat.tif --tx 568000,692000 --radius-m -5 --out {dir}/cov.tif", 2, "radius", {"cov.tif"}},
  {"CoverageTxNotANumber", "coverage --terrain {dir}/flat.tif --tx 568000,abc --out {dir}/cov.tif", 2, "--tx", {"cov.tif"}},
  {"CoverageBadK", "coverage --terrain {dir}/flat.tif --tx 568000,692000 --k -1 --out {dir}/cov.tif", 2, "--k", {"cov.tif"}},
  {"CoverageTinyK", "coverage --terrain {dir}/flat.tif --tx 568000,692000 --k 1e-300 --out {dir}/cov.tif", 2, "--k: expected an effective Earth-radius factor >= 0\\.1 or 'inf', got '1e-300'", {"cov.tif"}},
  {"CoverageHugeConstantLoss", "coverage --terrain {dir}/flat.tif --tx 568000,692000 --model constant --constant-nlos-db 1e300 --out {dir}/cov.tif", 2, "constant NLOS loss 1e\\+300 dB: expected 0\\.\\.1000 dB", {"cov.tif"}},
  {"CoverageUnknownModel", "coverage --terrain {dir}/flat.tif --tx 568000,692000 --model foo --out {dir}/cov.tif", 1, "foo", {"cov.tif"}},
  {"CoverageFrequencyOutOfRange", "coverage --terrain {dir}/flat.tif --tx 568000,692000 --freq-ghz 0 --out {dir}/cov.tif", 2, "frequency 0 GHz", {"cov.tif"}},
  {"CoverageUngeoreferencedTerrain", "coverage --terrain {dir}/nogeo.tif --tx 568000,692000 --out {dir}/cov.tif", 2, "nogeo\\.tif", {"cov.tif"}},
  // ---- coverage batch
  {"BatchSitesNotANumber", "coverage batch --terrain {dir}/flat.tif --sites {dir}/sites_nan.csv --out {dir}/batch", 2, "sites_nan\\.csv:2: column 4 'agl_m': expected a decimal number, got 'abc'", {"batch"}},
  {"BatchSiteOffTheMesh", "coverage batch --terrain {dir}/flat.tif --sites {dir}/sites_edge.csv --out {dir}/batch", 2, "sites_edge\\.csv:3: column 2 'e_m': site at \\(575900, 692000\\) lies within half a cell of the terrain's edge, outside the LOS mesh, which joins the cell centres \\(E 560200-575800, N 684200-699800\\)", {"batch"}},
  {"BatchSiteOutsideTerrain", "coverage batch --terrain {dir}/flat.tif --sites {dir}/sites_outside.csv --out {dir}/batch", 2, "sites_outside\\.csv:2: column 2 'e_m': site at \\(100, 100\\) lies outside the terrain", {"batch"}},
  {"BatchSitesDuplicateName", "coverage batch --terrain {dir}/flat.tif --sites {dir}/sites_dup.csv --out {dir}/batch", 2, "sites_dup\\.csv:3: column 1 'name': site name 'a' given twice", {"batch"}},
  {"BatchSitesUnknownColumn", "coverage batch --terrain {dir}/flat.tif --sites {dir}/sites_column.csv --out {dir}/batch", 2, "sites_column\\.csv:1: column 5 'height': unknown column", {"batch"}},
  {"ErrorEchoesControlCharactersEscaped", "coverage --terrain \"{dir}/two$(printf 'a\\n\\033')lines.tif\" --tx 568000,692000 --out {dir}/cov.tif", 2, "twoa\\\\x0a\\\\x1blines\\.tif: file not found$", {"cov.tif"}},
  {"BatchSitesMissing", "coverage batch --terrain {dir}/flat.tif --sites {dir}/nope.csv --out {dir}/batch", 2, "nope\\.csv: file not found", {"batch"}},
  {"ScenarioIsAFolder", "scenario users --scenario {dir}/a_folder --out {dir}/u.csv", 2, "a_folder: is a directory, expected a scenario TOML file", {"u.csv"}},
  {"BatchSitesIsAFolder", "coverage batch --terrain {dir}/flat.tif --sites {dir}/a_folder --out {dir}/batch", 2, "a_folder: is a directory, expected a sites CSV file", {"batch"}},
  {"CoverageLossTableIsBinary", "coverage --terrain {dir}/flat.tif --tx 568000,692000 --landcover-loss {dir}/flat.tif --out {dir}/cov.tif", 2, "flat\\.tif: holds NUL bytes, so it is not a text file: expected a land-cover loss table \\(CSV\\)$", {"cov.tif"}},
  {"BatchSharedOptionBad", "coverage batch --terrain {dir}/flat.tif --sites {dir}/sites_ok.csv --rx-agl -1 --out {dir}/batch", 2, "^[^']*coverage batch: receiver height -1 m AGL: expected a finite height in 0\\.\\.10000 m", {"batch"}},
  {"BatchSitesIsBinary", "coverage batch --terrain {dir}/flat.tif --sites {dir}/flat.tif --out {dir}/batch", 2, "flat\\.tif: holds NUL bytes, so it is not a text file: expected a sites CSV file$", {"batch"}},
  {"CoverageLossTableIsAFolder", "coverage --terrain {dir}/flat.tif --tx 568000,692000 --landcover-loss {dir}/a_folder --out {dir}/cov.tif", 2, "a_folder: is a directory, expected a land-cover loss table \\(CSV\\)", {"cov.tif"}},
  // ---- bench
  {"BenchNoSites", "bench --terrain {dir}/flat.tif --sites 0 --json {dir}/bench.json", 2, "--sites 0: expected at least 1 site", {"bench.json"}},
  {"DemoUavAglOutOfRange", "demo --synthetic --uav-agl 20000 --out-dir {dir}/demo", 2, "--uav-agl 20000: expected a height above ground in \\(0, 10000\\] m", {"demo"}},
  {"BenchNegativeTxHeight", "bench --terrain {dir}/flat.tif --tx-agl -5 --json {dir}/bench.json", 2, "transmitter height -5 m AGL: expected a finite height in 0\\.\\.10000 m", {"bench.json"}},
  // ---- scenarios
  {"ScenarioMissing", "scenario show {dir}/nope.toml", 2, "nope", {}},
  {"ScenarioSyntaxError", "scenario show {dir}/syntax.toml", 2, "syntax\\.toml", {}},
  {"ScenarioUnknownKey", "scenario show {dir}/unknown_key.toml", 2, "bogus_speed.*unknown_key\\.toml|unknown_key\\.toml.*bogus_speed", {}},
  {"ScenarioNaN", "scenario show {dir}/nan.toml", 2, "min_agl_m", {}},
  {"ScenarioInfinity", "scenario show {dir}/inf.toml", 2, "freq_ghz", {}},
  {"ScenarioAltitudesInverted", "scenario show {dir}/inverted.toml", 2, "agl", {}},
  {"ScenarioRegionAtTheTerrainEdge", "scenario users --scenario {dir}/edge.toml --out {dir}/users.csv", 2, "edge\\.toml: region E 560000\\.0-568000\\.0, N 688000\\.0-696000\\.0 reaches the terrain's outermost cells; the LOS mesh joins the cell centres, so keep the region one cell inside the terrain \\(E 560400\\.0-575600\\.0, N 684400\\.0-699600\\.0\\)", {"users.csv"}},
  {"ScenarioRegionOutsideTerrain", "scenario users --scenario {dir}/outside.toml --out {dir}/users.csv", 2, "outside|region", {"users.csv"}},
  {"ScenarioAutoTerrainOutsideData", "scenario users --scenario {dir}/auto_far.toml --out {dir}/users.csv", 2, "auto_far\\.toml: terrain\\.stack = \"auto\" \\(the region and terrain\\.margin_m\\): extent .* lies outside all DEM data", {"users.csv"}},
  {"ScenarioUsersSameOutputTwice", "scenario users --scenario {dir}/ok.toml --steps 3 --out {dir}/users.csv --geojson {dir}/users.csv", 2, "--geojson .*users\\.csv: the same file as --out", {"users.csv"}},
  {"ScenarioUsersOnWater", "scenario users --scenario {dir}/water.toml --out {dir}/users.csv", 2, "land|water", {"users.csv"}},
  // ---- CS-FUB caches
  {"CsfubCacheMissing", "csfub run --scenario {dir}/ok.toml --cache {dir}/nope.csfub --steps 5 --out {dir}/run.csv", 2, "nope\\.csfub", {"run.csv"}},
  {"CsfubCacheTruncated", "csfub run --scenario {dir}/ok.toml --cache {dir}/truncated.csfub --steps 5 --out {dir}/run.csv", 2, "truncated\\.csfub", {"run.csv"}, true},
  {"CsfubCacheIsAFolder", "csfub run --scenario {dir}/ok.toml --cache {dir}/a_folder --steps 5 --out {dir}/run.csv", 2, "a_folder: is a folder, expected a CS-FUB cache file", {"run.csv"}},
  {"CsfubCacheNotACache", "csfub run --scenario {dir}/ok.toml --cache {dir}/flat.tif --steps 5 --out {dir}/run.csv", 2, "flat\\.tif", {"run.csv"}},
  {"CsfubCacheForeignScenario", "csfub run --scenario {dir}/other.toml --cache {dir}/ok.csfub --steps 5 --out {dir}/run.csv", 2, "ok\\.csfub.*(scenario|match)", {"run.csv"}, true},
  {"CsfubRunFigureStepBeyond", "csfub run --scenario {dir}/ok.toml --steps 5 --png {dir}/run.png --png-step 7 --out {dir}/run.csv --geojson {dir}/run.geojson", 2, "CS-FUB figure: step 7 is outside the episode's 5 steps", {"run.csv", "run.png", "run.geojson"}},
  {"CsfubRunFigureStepNegative", "csfub run --scenario {dir}/ok.toml --steps 5 --png {dir}/run.png --png-step -5 --out {dir}/run.csv", 2, "CS-FUB figure: step -5 is outside the episode's 5 steps \\(0\\.\\.4, or -1\\)", {"run.png", "run.csv"}},
  {"CsfubBreakdownOverrideOutOfRange", "csfub breakdown --scenario {dir}/ok.toml --start-radius 1e9", 2, "ok\\.toml with --start-radius 1000000000\\.0: key 'users\\.start_radius_m': expected 0\\.\\.", {}},
  {"CsfubTightnessStepsBeyondEpisode", "csfub tightness --scenario {dir}/ok.toml --steps 100000 --out {dir}/t.csv", 2, "--steps 100000 exceeds the scenario's T = ", {"t.csv"}},
  {"CsfubTightnessStepsZero", "csfub tightness --scenario {dir}/ok.toml --steps 0", 2, "--steps: expected 1\\.\\.1000000 \\(or -1 for the scenario's T\\), got 0", {}},
  {"CsfubRunFigureScale", "csfub run --scenario {dir}/ok.toml --steps 5 --png {dir}/run.png --png-scale 1 --out {dir}/run.csv", 2, "CS-FUB figure: 1 pixels per region cell: expected 2\\.\\.64", {"run.csv", "run.png"}},
  {"CsfubRunSameOutputTwice", "csfub run --scenario {dir}/ok.toml --steps 5 --png {dir}/run.csv --out {dir}/run.csv", 2, "--png .*run\\.csv: the same file as --out", {"run.csv"}},
  {"CsfubStepsBeyondEpisode", "csfub run --scenario {dir}/ok.toml --steps 100000 --out {dir}/run.csv", 2, "steps", {"run.csv"}},
  {"TightnessBadBudget", "csfub tightness --scenario {dir}/ok.toml --refine-budget -1 --out {dir}/t.csv", 2, "refinement budget", {"t.csv"}},
  {"TightnessTooManyAltitudes", "csfub tightness --scenario {dir}/ok.toml --agl-step 5 --out {dir}/t.csv", 2, "at most 32 dense altitudes", {"t.csv"}},
};
// clang-format on

// A disk that fills mid-write: the file-size limit (ulimit -f, with SIGXFSZ ignored so
// write() fails with EFBIG) stands in for a full disk. The run must fail with exit 3,
// one error line naming the file, and leave neither the output nor a temporary file.
void expect_disk_full_failure(const std::string& args, int limit_blocks, const std::string& pattern) {
  TempDir dir;
  const std::string cmd = "sh -c 'trap \"\" XFSZ; ulimit -f " + std::to_string(limit_blocks) + "; exec \"" +
                          std::string(SKYRELAY_BINARY_PATH) + "\" --no-progress " + substitute(args, dir.path()) +
                          "' 2>&1";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) output.append(buf, n);
  const int status = ::pclose(pipe);
  ASSERT_TRUE(WIFEXITED(status)) << output;
  EXPECT_EQ(WEXITSTATUS(status), 3) << output;
  EXPECT_TRUE(std::regex_search(output, std::regex(pattern, std::regex::icase))) << output;
  EXPECT_TRUE(list_dir(dir.path()).empty()) << "left behind: " << output;
}

TEST(DiskFull, GeoTiffWriteFailsCleanly) {
  expect_disk_full_failure("terrain synth --cols 512 --rows 512 --out {dir}/big.tif", 16,
                           "big\\.tif: write failed");
}

TEST(DiskFull, PngWriteFailsCleanly) {
  expect_disk_full_failure("terrain synth --cols 512 --rows 512 --png --out {dir}/big.tif", 64,
                           "big\\.png: write failed");
}

INSTANTIATE_TEST_SUITE_P(Matrix, BadInputTest, ::testing::ValuesIn(kCases),
                         [](const auto& case_info) { return case_info.param.name; });

}  // namespace
}  // namespace skyrelay::test
