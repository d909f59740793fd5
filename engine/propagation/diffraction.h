#pragma once
// Knife-edge diffraction over a terrain profile: ITU-R P.526-15 §4.1 (single edge,
// eq. 26 and the J(nu) approximation eq. 31) and the Deygout construction for up to
// three edges (P.526 §4.5.1 style: principal edge, then one edge in each sub-path).
// Pure maths: the caller samples the terrain and folds Earth curvature into the
// obstacle heights (earth_bulge_m).
#include <array>
#include <span>

namespace skyrelay {

/// Earth bulge, m, at fraction s in [0, 1] of a path of horizontal length path_length_m:
///   s (1 - s) d^2 / (2 k R)   (ITU-R P.526 §4.5, effective Earth radius k R).
/// k_factor = +inf gives 0 (flat Earth). InputError if s is outside [0, 1], the length is
/// negative, k <= 0 or R <= 0, or any input is NaN.
double earth_bulge_m(double s, double path_length_m, double k_factor, double earth_radius_m);

/// Fresnel-Kirchhoff diffraction parameter nu of an edge (P.526 eq. 26):
///   nu = h sqrt( (2 / lambda) (1/d1 + 1/d2) ),
/// h_m: height of the edge above the straight line joining the terminals, m (negative
/// when the edge is below it); d1_m, d2_m: distances from each terminal to the edge, m,
/// > 0; freq_ghz: carrier, GHz. InputError on NaN, d1 or d2 <= 0, or a bad frequency.
double knife_edge_nu(double h_m, double d1_m, double d2_m, double freq_ghz);

/// Knife-edge loss J(nu), dB (P.526 eq. 31):
///   J(nu) = 6.9 + 20 log10( sqrt((nu - 0.1)^2 + 1) + nu - 0.1 )  for nu > -0.78, else 0.
/// It follows the exact Fresnel-integral curve to within about 0.1 dB for
/// -0.78 < nu < 2.4 (up to 0.2 dB at large nu). InputError if nu is NaN.
double knife_edge_loss_db(double nu);

/// A terrain profile between two terminals, in a flat frame: Earth curvature is already
/// added to the obstacle heights (terrain + earth_bulge_m). Distances are horizontal.
struct DiffractionProfile {
  double path_length_m = 0.0;  ///< horizontal distance between the terminals, m (> 0)
  double tx_height_m = 0.0;    ///< terminal at distance 0, m AMSL
  double rx_height_m = 0.0;    ///< terminal at path_length_m, m AMSL
  std::span<const double> distance_m;  ///< interior samples, increasing, in (0, path_length_m), m
  std::span<const double> height_m;    ///< effective obstacle height at each sample, m AMSL
};

/// One diffracting edge of a construction.
struct DiffractionEdge {
  double distance_m = 0.0;   ///< distance from the tx end of the profile, m
  double clearance_m = 0.0;  ///< height above the chord of its (sub-)path, m (> 0: obstructs)
  double nu = 0.0;           ///< Fresnel-Kirchhoff parameter within its (sub-)path
  double loss_db = 0.0;      ///< J(nu), dB
};

/// Result of a diffraction construction: total loss and the edges that contributed.
struct DiffractionResult {
  double loss_db = 0.0;             ///< total diffraction loss, dB (>= 0)
  int edge_count = 0;               ///< edges with J(nu) > 0 (0..3)
  std::array<DiffractionEdge, 3> edges{};  ///< edges[0] is the principal edge
};

/// Single knife edge at the dominant edge of the profile (largest nu against the
/// tx-rx chord): loss = J(nu_max). A profile without samples, or whose largest nu is
/// <= -0.78, gives 0 dB. Validates the profile (sizes match, distances increasing
/// inside the path, all finite) and throws InputError otherwise. Identical to
/// deygout_diffraction(profile, freq_ghz, 1).
DiffractionResult single_edge_diffraction(const DiffractionProfile& profile, double freq_ghz);

/// Deygout construction with up to max_edges (1..3) edges: the principal edge p
/// (largest nu on tx-rx), then the largest-nu edge of each sub-path tx-p and p-rx, each
/// measured against its own sub-path chord; loss = J(nu_p) + J(nu_t) + J(nu_r).
/// With max_edges = 2 only the larger of the two sub-path edges is kept. No empirical
/// correction is applied, so for two closely spaced edges of similar height the
/// method over-estimates the loss (the known Deygout bias). Always >= the single-edge
/// loss of the same profile.
DiffractionResult deygout_diffraction(const DiffractionProfile& profile, double freq_ghz,
                                      int max_edges = 3);

}  // namespace skyrelay
