#include "propagation/diffraction.h"

#include <cmath>
#include <sstream>

#include "core/error.h"
#include "propagation/validation.h"

namespace skyrelay {
namespace {

constexpr double kNuThreshold = -0.78;  // P.526 eq. 31: J = 0 at and below this nu

void validate_profile(const DiffractionProfile& p) {
  require_finite_value(p.path_length_m, "diffraction profile length (m)");
  require_finite_value(p.tx_height_m, "diffraction profile tx height (m)");
  require_finite_value(p.rx_height_m, "diffraction profile rx height (m)");
  if (p.path_length_m <= 0.0) {
    std::ostringstream os;
    os << "diffraction profile length " << p.path_length_m << " m: expected > 0 m";
    throw InputError(os.str());
  }
  if (p.distance_m.size() != p.height_m.size()) {
    std::ostringstream os;
    os << "diffraction profile: " << p.distance_m.size() << " distances but " << p.height_m.size()
       << " heights";
    throw InputError(os.str());
  }
  double prev = 0.0;
  for (std::size_t i = 0; i < p.distance_m.size(); ++i) {
    const double x = p.distance_m[i];
    require_finite_value(x, "diffraction profile distance (m)");
    require_finite_value(p.height_m[i], "diffraction profile height (m)");
    if (!(x > prev) || !(x < p.path_length_m)) {
      std::ostringstream os;
      os << "diffraction profile sample " << i << " at " << x
         << " m: expected increasing distances strictly inside (0, " << p.path_length_m << ") m";
      throw InputError(os.str());
    }
    prev = x;
  }
}

/// The sample of largest nu strictly between profile indices a and b, where index -1 is
/// the tx terminal and n the rx terminal, against the chord between those two points.
/// Returns false if there is no sample in between.
bool max_nu_edge(const DiffractionProfile& p, double lambda_m, long a, long b, long& best_index,
                 DiffractionEdge& best) {
  const long n = static_cast<long>(p.distance_m.size());
  auto x_at = [&](long i) { return i < 0 ? 0.0 : i >= n ? p.path_length_m : p.distance_m[i]; };
  auto h_at = [&](long i) { return i < 0 ? p.tx_height_m : i >= n ? p.rx_height_m : p.height_m[i]; };
  const double xa = x_at(a), xb = x_at(b), ha = h_at(a), hb = h_at(b);
  const double span_m = xb - xa;
  const double slope = (hb - ha) / span_m;
  // nu = h sqrt(2/lambda (1/d1 + 1/d2)) is ranked by key = h |h| (d1 + d2) / (d1 d2),
  // which has the same order and sign; one square root is taken for the winner.
  bool found = false;
  double best_key = 0.0, best_inv = 0.0;
  for (long i = a + 1; i < b; ++i) {
    const double d1 = p.distance_m[i] - xa;
    const double d2 = xb - p.distance_m[i];
    if (d1 <= 0.0 || d2 <= 0.0) continue;
    const double h = p.height_m[i] - (ha + slope * d1);
    const double inv = (d1 + d2) / (d1 * d2);
    const double key = h * std::abs(h) * inv;
    if (!found || key > best_key) {
      found = true;
      best_key = key;
      best_inv = inv;
      best_index = i;
      best.distance_m = p.distance_m[i];
      best.clearance_m = h;
    }
  }
  if (found) {
    best.nu = best.clearance_m * std::sqrt(2.0 / lambda_m * best_inv);
    best.loss_db = knife_edge_loss_db(best.nu);
  }
  return found;
}

}  // namespace

double earth_bulge_m(double s, double path_length_m, double k_factor, double earth_radius_m) {
  require_finite_value(s, "bulge fraction s");
  require_finite_value(path_length_m, "bulge path length (m)");
  require_finite_value(earth_radius_m, "Earth radius (m)");
  if (std::isnan(k_factor) || k_factor <= 0.0 || earth_radius_m <= 0.0 || path_length_m < 0.0 ||
      s < 0.0 || s > 1.0) {
    std::ostringstream os;
    os << "Earth bulge: expected s in [0,1], d >= 0, k > 0 (or inf), R > 0; got s=" << s
       << ", d=" << path_length_m << " m, k=" << k_factor << ", R=" << earth_radius_m << " m";
    throw InputError(os.str());
  }
  if (std::isinf(k_factor)) return 0.0;
  return s * (1.0 - s) * path_length_m * path_length_m / (2.0 * k_factor * earth_radius_m);
}

double knife_edge_nu(double h_m, double d1_m, double d2_m, double freq_ghz) {
  require_finite_value(h_m, "knife-edge height (m)");
  require_finite_value(d1_m, "knife-edge distance d1 (m)");
  require_finite_value(d2_m, "knife-edge distance d2 (m)");
  if (d1_m <= 0.0 || d2_m <= 0.0) {
    std::ostringstream os;
    os << "knife edge: expected distances d1, d2 > 0 m, got d1=" << d1_m << " m, d2=" << d2_m << " m";
    throw InputError(os.str());
  }
  const double lambda_m = wavelength_m(freq_ghz);
  return h_m * std::sqrt(2.0 / lambda_m * (1.0 / d1_m + 1.0 / d2_m));
}

double knife_edge_loss_db(double nu) {
  require_finite_value(nu, "knife-edge parameter nu");
  if (nu <= kNuThreshold) return 0.0;
  const double t = nu - 0.1;
  return 6.9 + 20.0 * std::log10(std::sqrt(t * t + 1.0) + t);
}

DiffractionResult single_edge_diffraction(const DiffractionProfile& profile, double freq_ghz) {
  return deygout_diffraction(profile, freq_ghz, 1);
}

DiffractionResult deygout_diffraction(const DiffractionProfile& profile, double freq_ghz,
                                      int max_edges) {
  if (max_edges < 1 || max_edges > 3) {
    std::ostringstream os;
    os << "Deygout: expected 1 to 3 edges, got " << max_edges;
    throw InputError(os.str());
  }
  validate_profile(profile);
  const double lambda_m = wavelength_m(freq_ghz);
  DiffractionResult r;
  const long n = static_cast<long>(profile.distance_m.size());
  long p = -1;
  DiffractionEdge principal;
  if (!max_nu_edge(profile, lambda_m, -1, n, p, principal) || principal.nu <= kNuThreshold) return r;
  r.edges[0] = principal;
  r.edge_count = 1;
  r.loss_db = principal.loss_db;
  if (max_edges == 1) return r;

  long it = -1, ir = -1;
  DiffractionEdge et, er;
  const bool has_t = max_nu_edge(profile, lambda_m, -1, p, it, et) && et.nu > kNuThreshold;
  const bool has_r = max_nu_edge(profile, lambda_m, p, n, ir, er) && er.nu > kNuThreshold;
  auto add = [&](const DiffractionEdge& e) {
    r.edges[static_cast<std::size_t>(r.edge_count++)] = e;
    r.loss_db += e.loss_db;
  };
  if (max_edges == 2) {
    if (has_t && (!has_r || et.nu >= er.nu)) add(et);
    else if (has_r) add(er);
    return r;
  }
  if (has_t) add(et);
  if (has_r) add(er);
  return r;
}

}  // namespace skyrelay
