#pragma once
// Link evaluation over terrain: line of sight (Embree, via LosScene), a terrain profile
// for diffraction, and the link budget of engine/propagation. This is the one place
// where geometry and radio maths meet; relay and coverage rasters both call it.
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/geometry.h"
#include "propagation/diffraction.h"
#include "propagation/landcover_loss.h"
#include "propagation/path_loss_bound.h"
#include "raycast/los_scene.h"
#include "terrain/terrain_stack.h"

namespace skyrelay {

/// How the loss beyond free space is modelled on an obstructed (NLOS) path.
enum class ObstructionModel {
  kKnifeEdge,  ///< ITU-R P.526 single knife-edge J(nu) at the dominant profile edge (default)
  kDeygout,    ///< ITU-R P.526 Deygout construction, up to 3 edges
  kConstant,   ///< a constant excess loss (LinkModel::constant_nlos_db)
  kRmaAv,      ///< 3GPP TR 36.777 RMa-AV path loss, LoS/NLoS decided by terrain (not probability)
};
/// Names of the models, indexed by ObstructionModel: how configs and the CLI write them.
inline constexpr std::array<std::string_view, 4> kObstructionModelNames = {"knife-edge", "deygout", "constant",
                                                                           "rma-av"};
/// For the config reader (core/config.h): an ObstructionModel is written by its name.
constexpr std::span<const std::string_view> config_names(ObstructionModel) { return kObstructionModelNames; }
/// Parses "knife-edge" | "deygout" | "constant" | "rma-av"; throws InputError otherwise.
ObstructionModel parse_obstruction_model(const std::string& name);
const char* obstruction_model_name(ObstructionModel m);
/// The path-loss formula behind a model, for minimum_path_loss_db (path_loss_bound.h):
/// kRmaAv for kRmaAv, kFreeSpace for the others. Every LinkResult of an evaluator with
/// this model has path_loss_db + obstruction_db + landcover_db >=
/// minimum_path_loss_db(path_loss_family(model), distance_3d_m(tx, rx), freq_ghz).
PathLossFamily path_loss_family(ObstructionModel m);

/// Radio parameters of one link. Defaults are the access link (docs/propagation.md).
struct LinkBudget {
  double tx_power_dbm = 23.0;  ///< transmit power, dBm
  double tx_gain_dbi = 0.0;    ///< transmit antenna gain, dBi
  double rx_gain_dbi = 0.0;    ///< receive antenna gain, dBi
  double freq_ghz = 2.0;       ///< carrier frequency, GHz
};

/// Largest constant or land-cover excess loss a model takes, dB: far beyond any link's
/// budget, yet it keeps RSSI finite in float32 (1e300 dB gave -inf rasters).
inline constexpr double kMaxExcessLossDb = 1000.0;

/// Propagation model options shared by every link.
struct LinkModel {
  ObstructionModel model = ObstructionModel::kKnifeEdge;
  double constant_nlos_db = 20.0;     ///< excess loss of kConstant, dB
  /// Apply the land-cover loss of the ground terminal's cell (access links: yes;
  /// backhaul at the UAV: no).
  bool landcover_at_ground = true;
  /// Edges of the Deygout construction (kDeygout), 1..3: 1 is the single knife edge
  /// J(nu_p); 2 adds the larger-nu sub-path edge and 3 both, with P.526's T and C
  /// (diffraction.h, deygout_loss_db).
  int deygout_max_edges = 3;
  /// kKnifeEdge / kDeygout: apply J(nu) wherever nu > -0.78, also on line-of-sight paths
  /// whose first Fresnel zone is partly blocked (P.526 §4.1; a grazing path loses about
  /// 6 dB). false: LOS paths get no obstruction loss, as a pure ray test would say.
  bool diffraction_on_los = true;
  /// Land-cover loss per class at the ground terminal, dB. Defaults match
  /// assets/landcover_loss.csv; load_landcover_loss_table() reads another table.
  LandcoverLossTable landcover_loss;
};

/// Throws InputError unless every field of `model` is in range (constant >= 0 dB and
/// finite, Deygout edges 1..3, land-cover losses finite and >= 0).
void validate_link_model(const LinkModel& model);
/// Throws InputError unless power and gains lie in their hard ranges (kMinPowerDbm..
/// kMaxPowerDbm, kMinGainDbi..kMaxGainDbi; NaN and inf are outside) and the frequency in its.
void validate_link_budget(const LinkBudget& budget);

/// A LinkBudget validated once (validate_link_budget), with its wavelength. The per-link
/// path (LinkEvaluator::evaluate_known_los with this type) checks none of it again, so a
/// raster validates its budget once rather than once per cell.
class CheckedLinkBudget {
 public:
  /// Throws InputError as validate_link_budget.
  explicit CheckedLinkBudget(const LinkBudget& budget);
  [[nodiscard]] const LinkBudget& budget() const { return budget_; }
  [[nodiscard]] double wavelength_m() const { return wavelength_m_; }

 private:
  LinkBudget budget_;
  double wavelength_m_;
};

/// Result of one link evaluation. RSSI = P_tx + G_tx + G_rx - path_loss - obstruction - landcover.
struct LinkResult {
  double rssi_dbm = 0.0;
  double path_loss_db = 0.0;     ///< FSPL (or RMa-AV LoS/NLoS path loss)
  double obstruction_db = 0.0;   ///< diffraction / constant excess (LOS paths too, see diffraction_on_los)
  double landcover_db = 0.0;     ///< loss of the ground terminal's land-cover class
  bool los = false;
};

/// Evaluates links over one terrain. Thread-safe; holds references to the scene.
///
/// Terrain profile. The profile is the LOS mesh itself read along the ground track: in
/// the scene's curved frame (every vertex and terminal lowered by r^2/(2kR), LosScene)
/// each triangle is planar, so the surface is exactly linear between the points where the
/// track crosses a grid line (the vertex rows and columns) or a cell's NW-SE diagonal.
/// Those crossings are the profile's breakpoints, found by an incremental walk that reads
/// the two vertices of the crossed edge; the part of the track over the hull of the cell
/// centres, shrunk by LosOptions::end_epsilon_m at both ends as the LOS test is, is the
/// terrain span. linear_profile_diffraction then finds the true maximum of nu (at a
/// breakpoint, or inside a segment below the chord). Hence NLOS (LosScene) <=> max nu > 0
/// up to float32 rounding of the Embree mesh (measured on Ireland: disagreements only
/// where the crest lies within 1 mm of the chord; docs/propagation.md).
class LinkEvaluator {
 public:
  /// Validates `model` (validate_link_model) and keeps a reference to `scene`.
  LinkEvaluator(const LosScene& scene, LinkModel model);

  /// Link from `tx` to `rx` (terrain CRS, z in m AMSL). rx is the ground terminal: the
  /// loss of its cell's land-cover class applies when model.landcover_at_ground.
  /// LOS comes from LosScene::visible. kKnifeEdge / kDeygout take J(nu) at the dominant
  /// edge of the exact mesh profile (see above), or the Deygout construction, on NLOS
  /// paths and, with diffraction_on_los, on LOS paths whose largest nu > -0.78;
  /// kConstant adds constant_nlos_db in NLOS; kRmaAv replaces FSPL + obstruction by
  /// TR 36.777 RMa-AV LoS / NLoS path loss, with h_UT the larger height above ground of
  /// the two terminals. Validates `budget` (one CheckedLinkBudget per call: loops should
  /// build one and call the overload below). Throws InputError for non-finite points,
  /// coincident terminals, a ground terminal outside the terrain grid, or inputs outside
  /// a model's hard limits.
  [[nodiscard]] LinkResult evaluate(const Point3& tx, const Point3& rx, const LinkBudget& budget) const;

  /// Same, when LOS is already known (from a batched query).
  /// LOS here means the straight segment clears the terrain (LosScene's rule).
  [[nodiscard]] LinkResult evaluate_known_los(const Point3& tx, const Point3& rx, bool los,
                                              const LinkBudget& budget) const;
  /// Same with a budget validated once: nothing of the budget or model is checked again.
  [[nodiscard]] LinkResult evaluate_known_los(const Point3& tx, const Point3& rx, bool los,
                                              const CheckedLinkBudget& budget) const;

  [[nodiscard]] const LosScene& scene() const { return scene_; }
  [[nodiscard]] const LinkModel& model() const { return model_; }

  /// Diffraction over the exact mesh profile from tx to rx (whatever the model and the
  /// LOS verdict): the model's construction (deygout_max_edges edges for kDeygout, one
  /// otherwise), with max_nu the largest nu on the tx-rx chord. Exposed for tests and
  /// diagnostics. Throws InputError for non-finite points or a bad frequency.
  [[nodiscard]] DiffractionResult profile_diffraction(const Point3& tx, const Point3& rx, double freq_ghz) const;
  /// profile_diffraction(...).loss_db for kKnifeEdge and kDeygout; 0 for the other models.
  [[nodiscard]] double profile_obstruction_db(const Point3& tx, const Point3& rx, double freq_ghz) const;

 private:
  /// The mesh profile walk and the edge search, with no input checks. With `prune`, the
  /// walk skips the tiles where the whole track provably keeps nu <= -0.78 (J = 0), so
  /// max_nu is exact only when it is > -0.78; a Deygout construction whose principal
  /// edge has J > 0 is then redone over the whole profile.
  [[nodiscard]] DiffractionResult profile_unchecked(const Point3& tx, const Point3& rx, double wavelength_m,
                                                    int max_edges, bool prune) const;
  /// Curved-frame height of vertex (col, row), m: elevation - r^2/(2kR).
  [[nodiscard]] double vertex_z_m(int col, int row) const {
    return static_cast<double>(elevation_[static_cast<std::size_t>(row) * static_cast<std::size_t>(cols_) +
                                          static_cast<std::size_t>(col)]) -
           drop_col_m_[static_cast<std::size_t>(col)] - drop_row_m_[static_cast<std::size_t>(row)];
  }

  const LosScene& scene_;
  LinkModel model_;
  const float* elevation_ = nullptr;  ///< the terrain's elevation array, row-major
  int cols_ = 0, rows_ = 0;
  /// Curvature drop of the vertices, split as (x^2 + y^2)/(2kR) = drop_col + drop_row, m,
  /// x and y measured from the grid centre (any centre gives the same clearances).
  std::vector<double> drop_col_m_, drop_row_m_;
  double inv_2kr_ = 0.0;  ///< 1/(2kR), 1/m (0 for k = inf)
  double centre_e_m_ = 0.0, centre_n_m_ = 0.0;
  /// Highest curved-frame vertex of each tile of kTileCells x kTileCells vertex intervals
  /// (boundary vertices included), row-major over tiles_u_ x tiles_v_ tiles: the bound the
  /// pruned walk tests.
  static constexpr int kTileCells = 8;
  std::vector<double> tile_max_m_;
  int tiles_u_ = 0, tiles_v_ = 0;
};

}  // namespace skyrelay
