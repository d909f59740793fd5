#pragma once
// Link evaluation over terrain: line of sight (Embree, via LosScene), a terrain profile
// for diffraction, and the link budget of engine/propagation. This is the one place
// where geometry and radio maths meet; relay and coverage rasters both call it.
#include <cstdint>
#include <span>
#include <string>

#include "core/geometry.h"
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

/// Accepted range of LinkModel::profile_step_cells, cells: the upper bound keeps at least
/// two samples per cell (the design rule: "<= half a cell"); the lower bound keeps the sample
/// count of a profile proportionate (at 0.01 a 100 km path over 400 m cells has 25 000).
inline constexpr double kMinProfileStepCells = 0.01;
inline constexpr double kMaxProfileStepCells = 0.5;
/// Most interior samples of one terrain profile; a longer profile is an InputError.
inline constexpr long kMaxProfileSamples = 1'000'000;

/// Propagation model options shared by every link.
struct LinkModel {
  ObstructionModel model = ObstructionModel::kKnifeEdge;
  double constant_nlos_db = 20.0;     ///< excess loss of kConstant, dB
  double profile_step_cells = 0.5;    ///< terrain profile spacing, in cells (0.01-0.5)
  /// Apply the land-cover loss of the ground terminal's cell (access links: yes;
  /// backhaul at the UAV: no).
  bool landcover_at_ground = true;
  /// Edges of the Deygout construction (kDeygout), 1..3.
  int deygout_max_edges = 3;
  /// Land-cover loss per class at the ground terminal, dB. Defaults match
  /// assets/landcover_loss.csv; load_landcover_loss_table() reads another table.
  LandcoverLossTable landcover_loss;
};

/// Throws InputError unless every field of `model` is in range (profile step in
/// [kMinProfileStepCells, kMaxProfileStepCells] cells, constant >= 0 dB and finite,
/// Deygout edges 1..3).
void validate_link_model(const LinkModel& model);
/// Throws InputError unless power and gains are finite and the frequency is in range.
void validate_link_budget(const LinkBudget& budget);

/// Result of one link evaluation. RSSI = P_tx + G_tx + G_rx - path_loss - obstruction - landcover.
struct LinkResult {
  double rssi_dbm = 0.0;
  double path_loss_db = 0.0;     ///< FSPL (or RMa-AV LoS/NLoS path loss)
  double obstruction_db = 0.0;   ///< diffraction / constant excess; 0 in LOS
  double landcover_db = 0.0;     ///< loss of the ground terminal's land-cover class
  bool los = false;
};

/// Evaluates links over one terrain. Thread-safe; holds references to the scene.
class LinkEvaluator {
 public:
  /// Validates `model` (validate_link_model) and keeps a reference to `scene`.
  LinkEvaluator(const LosScene& scene, LinkModel model);

  /// Link from `tx` to `rx` (terrain CRS, z in m AMSL). rx is the ground terminal: the
  /// loss of its cell's land-cover class applies when model.landcover_at_ground.
  /// LOS comes from LosScene::visible. In NLOS, kKnifeEdge / kDeygout sample the terrain
  /// surface every profile_step_cells cells along the path (interior points only), add
  /// the Earth bulge s(1-s)d^2/(2kR) with k and R of the scene (none for k = inf), and
  /// take J(nu) at the dominant edge, or the Deygout sum (InputError if the profile
  /// would need more than kMaxProfileSamples samples); kConstant adds
  /// constant_nlos_db; kRmaAv replaces FSPL + obstruction by TR 36.777 RMa-AV LoS / NLoS
  /// path loss, with h_UT the larger height above ground of the two terminals.
  /// Throws InputError for non-finite points, coincident terminals, a ground terminal
  /// outside the terrain grid, or inputs outside a model's hard limits.
  [[nodiscard]] LinkResult evaluate(const Point3& tx, const Point3& rx, const LinkBudget& budget) const;

  /// Same, when LOS is already known (from a batched query).
  /// LOS here means the straight segment clears the terrain (LosScene's rule).
  [[nodiscard]] LinkResult evaluate_known_los(const Point3& tx, const Point3& rx, bool los,
                                              const LinkBudget& budget) const;

  [[nodiscard]] const LosScene& scene() const { return scene_; }
  [[nodiscard]] const LinkModel& model() const { return model_; }

  /// Obstruction loss, dB, of an NLOS path from the terrain profile (kKnifeEdge or
  /// kDeygout; 0 for the other models). Exposed for tests and diagnostics.
  [[nodiscard]] double profile_obstruction_db(const Point3& tx, const Point3& rx, double freq_ghz) const;

 private:
  const LosScene& scene_;
  LinkModel model_;
};

}  // namespace skyrelay
