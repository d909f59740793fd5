// Conservative horizon sweep (docs/los.md has the argument; this file the mechanics).
//
// Each cell P gets two bounds on H(P), the steepest slope from the observer O to any point
// of the surface along P's exact ground track, slopes measured against the distance
// along the sweep axis (for one track that is a fixed multiple of the true distance, so
// the comparison with the receiver's slope is unchanged). Sweep direction D maps the
// grid to (a, b): a along the axis away from O, b across; the four directions share one
// code path because each mapping keeps the mesh's diagonal on a - b = const.
//
// Slopes are taken of the surface raised by the margin (upper bound U) or lowered by it
// (lower bound L), so that "receiver slope > U" means the segment clears every surface
// point by more than the margin, and "< L" means it passes more than the margin below
// one. Along any mesh edge that slope is monotone between its two end vertices' slopes
// (height and axis distance are both linear along the edge), which gives U from the
// vertices of the quads a track crosses; L comes from actual crossing points.
//
// Beams: the half-plane of directions |u| <= 1 (u = db/da) is split into beams narrow
// enough that a beam is at most kBeamWidthCells wide at the current line; every beam
// carries, for all tracks inside it, an upper bound (max over the vertices of every quad
// any of its tracks crosses) and a lower bound (the least crossing value over its
// tracks on each vertical grid line, maximised over the lines) of the horizon so far.
// Beams split in two as the sweep moves out (a child inherits its parent's bounds,
// which hold for the child's smaller set of tracks). A cell combines its beam's bounds
// up to kExactStrips lines before it with the exact crossings of its own track after
// that, plus the first partial strip next to O.
#include "raycast/horizon_sweep.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "core/parallel.h"

namespace skyrelay::raycast_detail {
namespace {

/// Largest lateral width of a beam at the line where it is used, cells.
constexpr double kBeamWidthCells = 1.0;
/// Grid lines before a cell from which its own track is evaluated exactly.
constexpr int kExactStrips = 1;
/// Widening of every beam's lateral range, cells, so that rounding of b = bO + u a
/// can only add vertices to a bound, never drop one.
constexpr double kTol = 1e-6;
constexpr double kNegInf = -std::numeric_limits<double>::infinity();

/// floor(x) and ceil(x) as an int, for finite |x| < 2^31, without a rounding call: the x86-64
/// baseline has no rounding instruction, and the sweep takes several per beam and per cell.
inline int floor_int(double x) {
  const int i = static_cast<int>(x);
  return i - (x < i);
}
inline int ceil_int(double x) {
  const int i = static_cast<int>(x);
  return i + (x > i);
}

/// Grid (col, row) of mapped vertex (a, b) for direction D: 0 east (a, b), 1 west
/// (-a, -b), 2 south (b, a), 3 north (-b, -a). In every one the mesh's NW-SE diagonal
/// (col - row = const) is a - b = const.
template <int D>
inline int col_of(int a, int b) {
  if constexpr (D == 0) return a;
  else if constexpr (D == 1) return -a;
  else if constexpr (D == 2) return b;
  else return -b;
}
template <int D>
inline int row_of(int a, int b) {
  if constexpr (D == 0) return b;
  else if constexpr (D == 1) return -b;
  else if constexpr (D == 2) return a;
  else return -a;
}

template <int D>
class DirectionSweep {
 public:
  explicit DirectionSweep(const SweepInput& in) : in_(in), g_(in.terrain->grid), vz_(in.vertex_z.data()) {
    const int cols = g_.cols, rows = g_.rows;
    const double u = in.tx_u, v = in.tx_v;
    if constexpr (D == 0) { ao_ = u; bo_ = v; amin_ = 0; amax_ = cols - 1; bmin_ = 0; bmax_ = rows - 1; }
    else if constexpr (D == 1) { ao_ = -u; bo_ = -v; amin_ = 1 - cols; amax_ = 0; bmin_ = 1 - rows; bmax_ = 0; }
    else if constexpr (D == 2) { ao_ = v; bo_ = u; amin_ = 0; amax_ = rows - 1; bmin_ = 0; bmax_ = cols - 1; }
    else { ao_ = -v; bo_ = -u; amin_ = 1 - rows; amax_ = 0; bmin_ = 1 - cols; bmax_ = 0; }
    az_ = in.tx_z_m;
    delta_ = in.margin_m;
  }

  void run(std::span<std::uint8_t> out, std::vector<std::uint32_t>& undecided) {
    const double rad_cells = in_.radius_m / g_.cell_m;
    a1_line_ = floor_int(ao_) + 1;
    const int a_last = ao_ + rad_cells >= amax_ ? amax_ : floor_int(ao_ + rad_cells);
    n_ = a_last - a1_line_ + 1;
    if (n_ <= 0) return;
    build_lines();
    first_strip_bound();

    for (int t = 1; t <= std::min(kExactStrips, n_); ++t) targets(t, out, undecided, false);
    // Beam counts n0 * 2^l, n0 in [4, 8) picked so the last level is just wide enough.
    int n_beams = 4;
    {
      const double need = 2.0 * a_[n_] / kBeamWidthCells;
      int best = 0;
      for (int n0 = 4; n0 < 8; ++n0) {
        int m = n0;
        while (m < need) m *= 2;
        if (best == 0 || m < best) { best = m; n_beams = n0; }
      }
    }
    ub_.assign(n_beams, kNegInf);
    lb_.assign(n_beams, kNegInf);
    for (int i = 1; i <= n_; ++i) {
      while (n_beams * kBeamWidthCells < 2.0 * a_[i]) {  // split: children inherit the bounds
        std::vector<double> ub2(2 * n_beams), lb2(2 * n_beams);
        for (int j = 0; j < n_beams; ++j) {
          ub2[2 * j] = ub2[2 * j + 1] = ub_[j];
          lb2[2 * j] = lb2[2 * j + 1] = lb_[j];
        }
        ub_.swap(ub2);
        lb_.swap(lb2);
        n_beams *= 2;
      }
      update_beams(i, n_beams);
      if (i + kExactStrips <= n_) targets(i + kExactStrips, out, undecided, true);
    }
  }

 private:
  [[nodiscard]] double zv(int a, int b) const {
    return vz_[g_.index(col_of<D>(a, b), row_of<D>(a, b))];
  }
  [[nodiscard]] float sig(int i, int b) const { return sig_[off_[i] + (b - blo_[i])]; }

  /// Per line i = 1..n (a = A_i = a1_line_ + i - 1): its distance from O and the raised
  /// slope of every vertex in its cone (|b - bO| <= a_i, plus 3 cells).
  void build_lines() {
    a_.assign(n_ + 1, 0.0);
    inv_a_.assign(n_ + 1, 0.0);
    blo_.assign(n_ + 1, 0);
    bhi_.assign(n_ + 1, -1);
    off_.assign(n_ + 1, 0);
    std::size_t total = 0;
    for (int i = 1; i <= n_; ++i) {
      a_[i] = (a1_line_ + i - 1) - ao_;
      inv_a_[i] = 1.0 / a_[i];
      blo_[i] = std::max(bmin_, floor_int(bo_ - a_[i]) - 3);
      bhi_[i] = std::min(bmax_, ceil_int(bo_ + a_[i]) + 3);
      off_[i] = total;
      total += static_cast<std::size_t>(std::max(0, bhi_[i] - blo_[i] + 1));
    }
    sig_.resize(total);
    for (int i = 1; i <= n_; ++i) {
      const int a = a1_line_ + i - 1;
      const double lift = delta_ - az_, inv = inv_a_[i];
      float* s = sig_.data() + off_[i];
      for (int b = blo_[i]; b <= bhi_[i]; ++b) *s++ = static_cast<float>((zv(a, b) + lift) * inv);
    }
  }

  /// The strip between O and the first line: every track there crosses only the quads of
  /// the column of quads holding O, so if all their vertices lie more than the margin
  /// below O, any point there has a raised slope below (zmax + margin - zO) / a_1.
  void first_strip_bound() {
    const double a1 = a_[1];
    const int lo = std::max(bmin_, floor_int(bo_ - a1 - kTol));
    const int hi = std::min(bmax_, ceil_int(bo_ + a1 + kTol));
    double zmax = kNegInf;
    for (int a = a1_line_ - 1; a <= a1_line_; ++a)
      for (int b = lo; b <= hi; ++b) zmax = std::max(zmax, zv(a, b));
    const double rise = zmax + delta_ - az_;
    first_ok_ = rise < 0.0;
    first_u_ = rise / a1;
  }

  /// Maxima over two consecutive rows of the raised slopes of strip (i-1, i) (both
  /// lines' vertices): pair_[x] covers rows tlo_ + x and tlo_ + x + 1, padded with -inf.
  void build_strip_table(int i) {
    tlo_ = blo_[i] - 2;
    const int len = bhi_[i] - blo_[i] + 1 + 4;
    row_.assign(static_cast<std::size_t>(len + 1), static_cast<float>(kNegInf));
    pair_.resize(static_cast<std::size_t>(len));
    for (int b = blo_[i]; b <= bhi_[i]; ++b) {
      float v = sig(i, b);
      if (i > 1 && b >= blo_[i - 1] && b <= bhi_[i - 1]) v = std::max(v, sig(i - 1, b));
      row_[b - tlo_] = v;
    }
    for (int x = 0; x < len; ++x) pair_[x] = std::max(row_[x], row_[x + 1]);
  }
  /// Maximum over rows lo..hi, hi - lo <= 3 (a superset when hi == lo).
  [[nodiscard]] double strip_max(int lo, int hi) const {
    if (hi - lo > 3) [[unlikely]] return strip_max_wide(lo, hi);
    return pair_max(lo, hi);
  }
  [[nodiscard]] double pair_max(int lo, int hi) const {
    const int n = static_cast<int>(pair_.size());
    const int x0 = std::clamp(lo - tlo_, 0, n - 1), x1 = std::clamp(hi - 1 - tlo_, 0, n - 1);
    return std::max(pair_[x0], pair_[x1]);
  }
  /// Not reached by beams of one cell (see update_beams); kept for safety.
  [[nodiscard]] double strip_max_wide(int lo, int hi) const {
    double m = kNegInf;
    for (int b = lo; b + 1 <= hi; b += 2) m = std::max(m, pair_max(b, b + 1));
    return std::max(m, pair_max(hi - 1, hi));
  }

  void update_beams(int i, int n_beams) {
    build_strip_table(i);
    const double w = 2.0 / n_beams;
    const double ai = a_[i], ap = i > 1 ? a_[i - 1] : 0.0;
    const double lower_shift = 2.0 * delta_ * inv_a_[i];
    const bool lower_ok = ai >= 0.5;
    // Only beams that a later cell can fall in: the disc and the grid narrow the range of
    // u for cells at line i + kExactStrips and beyond (stale beams are never read).
    const int t_next = std::min(i + kExactStrips, n_);
    const double at = a_[t_next];
    const double rad_cells = in_.radius_m / g_.cell_m;
    const double u_disc = rad_cells >= at * 1.5 ? 1.0 : std::sqrt(std::max(0.0, (rad_cells * rad_cells) / (at * at) - 1.0));
    const double u_lo = std::max(-std::min(1.0, u_disc), (bmin_ - bo_) / at - kTol);
    const double u_hi = std::min(std::min(1.0, u_disc), (bmax_ - bo_) / at + kTol);
    const int j_lo = std::max(0, floor_int((u_lo + 1.0) / w) - 1);
    const int j_hi = std::min(n_beams - 1, floor_int((u_hi + 1.0) / w) + 1);
    for (int j = j_lo; j <= j_hi; ++j) {
      const double u0 = -1.0 + j * w, u1 = u0 + w;
      double bmn, bmx;
      if (i == 1) {
        bmn = bo_ + u0 * ai;
        bmx = bo_ + u1 * ai;
      } else {  // every quad of strip (i-1, i) that a track of the beam crosses
        bmn = bo_ + u0 * (u0 < 0.0 ? ai : ap);
        bmx = bo_ + u1 * (u1 > 0.0 ? ai : ap);
      }
      const double hi_val =
          strip_max(floor_int(bmn - kTol), ceil_int(bmx + kTol));
      ub_[j] = std::max(ub_[j], hi_val);
      if (!lower_ok) continue;
      // Least crossing value on line i over the beam's tracks: the crossing's lowered
      // slope is piecewise linear in b, so its minimum is at an end or an interior vertex.
      const double bl = bo_ + u0 * ai - kTol, bh = bo_ + u1 * ai + kTol;
      const int ml = floor_int(bl), mh = ceil_int(bh);
      if (ml < bmin_ || mh > bmax_ || ml < blo_[i] || mh > bhi_[i]) continue;
      auto lerp_at = [&](double b) {
        const int m = std::min(floor_int(b), mh - 1);
        const double f = b - m;
        const double s0 = sig(i, m), s1 = sig(i, m + 1);
        return s0 + f * (s1 - s0);
      };
      double mn = std::min(lerp_at(bl), lerp_at(bh));
      for (int m = ml + 1; m < mh; ++m) mn = std::min<double>(mn, sig(i, m));
      lb_[j] = std::max(lb_[j], mn - lower_shift);
    }
  }

  // Surface heights at crossings of a track with the three edge families, in double from
  // the mesh's float32 vertices. Indices are clamped against rounding at the hull's edge.
  [[nodiscard]] double z_on_line(int a, double b) const {  // line a = const
    int m = floor_int(b);
    m = std::clamp(m, bmin_, bmax_ - 1);
    const double f = std::clamp(b - m, 0.0, 1.0);
    const double z0 = zv(a, m);
    return f == 0.0 ? z0 : z0 + f * (zv(a, m + 1) - z0);
  }
  [[nodiscard]] double z_on_row(double a, int b) const {  // row b = const
    int k = floor_int(a);
    k = std::clamp(k, amin_, amax_ - 1);
    const double f = std::clamp(a - k, 0.0, 1.0);
    const double z0 = zv(k, b);
    return f == 0.0 ? z0 : z0 + f * (zv(k + 1, b) - z0);
  }
  [[nodiscard]] double z_on_diagonal(double a, int n) const {  // a - b = n
    int k = floor_int(a);
    k = std::clamp(k, std::max(amin_, bmin_ + n), std::min(amax_, bmax_ + n) - 1);
    const double f = std::clamp(a - k, 0.0, 1.0);
    const double z0 = zv(k, k - n);
    return f == 0.0 ? z0 : z0 + f * (zv(k + 1, k + 1 - n) - z0);
  }

  /// Exact raised (hi) and lowered (lo) slope maxima over the crossings of the track of
  /// slope u with every mesh edge for a in [a_lo, a_hi): the lines a = A for A in
  /// [line_from, a_hi - 1], and the rows and diagonals strictly inside (a_lo, a_hi).
  /// The lowered maximum counts only points at least half a cell from O and a quarter
  /// cell before the target line a_t (well inside the shrunk segment).
  void exact(double a_lo, int line_from, int a_hi, double u, int a_t, double& hi, double& lo) const {
    auto add = [&](double a, double z) {
      const double da = a - ao_, inv = 1.0 / da;
      hi = std::max(hi, (z + delta_ - az_) * inv);
      if (da >= 0.5 && a_t - a >= 0.25) lo = std::max(lo, (z - delta_ - az_) * inv);
    };
    for (int a = line_from; a < a_hi; ++a) add(a, z_on_line(a, bo_ + u * (a - ao_)));
    if (u != 0.0) {
      const double b0 = bo_ + u * (a_lo - ao_), b1 = bo_ + u * (a_hi - ao_);
      const int n0 = floor_int(std::min(b0, b1)) + 1;
      const int n1 = ceil_int(std::max(b0, b1)) - 1;
      for (int n = n0; n <= n1; ++n) {
        const double a = ao_ + (n - bo_) / u;
        if (a > a_lo && a < a_hi) add(a, z_on_row(a, n));
      }
    }
    if (u != 1.0) {
      const double d0 = a_lo - (bo_ + u * (a_lo - ao_)), d1 = a_hi - (bo_ + u * (a_hi - ao_));
      const int n0 = floor_int(std::min(d0, d1)) + 1;
      const int n1 = ceil_int(std::max(d0, d1)) - 1;
      for (int n = n0; n <= n1; ++n) {
        const double a = (n + bo_ - u * ao_) / (1.0 - u);
        if (a > a_lo && a < a_hi) add(a, z_on_diagonal(a, n));
      }
    }
  }

  /// exact() for the last strip before a cell (a_line - 1, a_line) at row b, worked out:
  /// with |u| <= 1 the track crosses the line a_line - 1, no row, and (for u < 0 only)
  /// the diagonal a - b = a_line - b - 1, 1 / (1 - u) before the cell.
  void last_strip(int t, int a_line, int b, double u, double& hi, double& lo) const {
    const double inv = inv_a_[t - 1];
    const double z = z_on_line(a_line - 1, b - u);
    hi = std::max(hi, (z + delta_ - az_) * inv);
    if (a_[t - 1] >= 0.5) lo = std::max(lo, (z - delta_ - az_) * inv);
    if (u < 0.0) {
      const double back = 1.0 / (1.0 - u);  // in (0.5, 1)
      const double z0 = zv(a_line - 1, b), z1 = zv(a_line, b + 1);
      const double zd = z0 + (1.0 - back) * (z1 - z0);
      const double da = a_[t] - back, inv_d = 1.0 / da;
      hi = std::max(hi, (zd + delta_ - az_) * inv_d);
      if (da >= 0.5) lo = std::max(lo, (zd - delta_ - az_) * inv_d);
    }
  }

  /// Decides the cells on line t (those of this direction: |b - bO| <= a_t, strictly for
  /// the north and south directions, within the radius).
  void targets(int t, std::span<std::uint8_t> out, std::vector<std::uint32_t>& undecided, bool use_beams) {
    const double ap = a_[t];
    const int a_line = a1_line_ + t - 1;
    int lo, hi;
    if constexpr (D <= 1) {
      lo = ceil_int(bo_ - ap);
      hi = floor_int(bo_ + ap);
    } else {
      lo = floor_int(bo_ - ap) + 1;
      hi = ceil_int(bo_ + ap) - 1;
    }
    lo = std::max(lo, bmin_);
    hi = std::min(hi, bmax_);
    const double radius2 = in_.radius_m * in_.radius_m;
    const TerrainStack& t_stack = *in_.terrain;
    const int n_beams = static_cast<int>(ub_.size());
    const double w = use_beams ? 2.0 / n_beams : 0.0;
    const int line_exact = a_line - kExactStrips;  // first line evaluated per cell
    for (int b = lo; b <= hi; ++b) {
      const int c = col_of<D>(a_line, b), r = row_of<D>(a_line, b);
      const Point2 p = g_.itm_from_cell(c, r);
      const double de = p.e_m - in_.tx.e_m, dn = p.n_m - in_.tx.n_m;
      if (de * de + dn * dn > radius2) continue;
      const std::size_t idx = g_.index(c, r);
      ++cells_;
      if (ap <= 1.0) {  // next to O: ray-cast
        undecided.push_back(static_cast<std::uint32_t>(idx));
        continue;
      }
      const double u = (b - bo_) / ap;
      const double bx = p.e_m - in_.e0_m, by = p.n_m - in_.n0_m;
      const double z_rx = t_stack.elevation_m[idx] + in_.rx_agl_m - (bx * bx + by * by) * in_.inv_2kr;
      const double s_rx = (z_rx - az_) / ap;
      double hi_s = kNegInf, lo_s = kNegInf;
      if (use_beams) {
        const int j = std::clamp(static_cast<int>((u + 1.0) / w), 0, n_beams - 1);
        hi_s = ub_[j];
        lo_s = lb_[j];
        if (s_rx < lo_s) {  // below a point of the track already: the rest cannot help it
          out[idx] = 0;
          continue;
        }
        if (first_ok_) hi_s = std::max(hi_s, first_u_);
        else exact(ao_, a1_line_, a1_line_, u, a_line, hi_s, lo_s);
        if constexpr (kExactStrips == 1) last_strip(t, a_line, b, u, hi_s, lo_s);
        else exact(line_exact, line_exact, a_line, u, a_line, hi_s, lo_s);
      } else {
        exact(ao_, a1_line_, a_line, u, a_line, hi_s, lo_s);
      }
      if (s_rx > hi_s) out[idx] = 1;
      else if (s_rx < lo_s) out[idx] = 0;
      else undecided.push_back(static_cast<std::uint32_t>(idx));
    }
  }

  const SweepInput& in_;
  const GridSpec& g_;
  const float* vz_;
  double ao_ = 0, bo_ = 0, az_ = 0, delta_ = 0;
  int amin_ = 0, amax_ = 0, bmin_ = 0, bmax_ = 0;
  int a1_line_ = 0, n_ = 0;

 public:
  long cells_ = 0;  ///< cells of this direction within the radius

 private:
  bool first_ok_ = false;
  double first_u_ = 0.0;
  std::vector<double> a_, inv_a_;
  std::vector<int> blo_, bhi_;
  std::vector<std::size_t> off_;
  /// Raised vertex slopes of every line, jagged (off_, blo_). Reused across calls on the
  /// same thread: it is large enough to be mmap'ed, and fresh pages cost a fault each.
  std::vector<float>& sig_ = scratch();
  static std::vector<float>& scratch() {
    thread_local std::vector<float> buffer;
    return buffer;
  }
  std::vector<double> ub_, lb_;
  std::vector<float> row_, pair_;  ///< build_strip_table's rows and row pairs
  int tlo_ = 0;                    ///< row of row_[0] and pair_[0]
};

}  // namespace

long horizon_sweep(const SweepInput& in, std::span<std::uint8_t> out, std::vector<std::uint32_t>& undecided) {
  long cells = 0;
  // A cell under O itself (O exactly on its vertex) belongs to no direction: ray-cast it.
  const GridSpec& g = in.terrain->grid;
  const double cu = std::round(in.tx_u), cv = std::round(in.tx_v);
  if (cu == in.tx_u && cv == in.tx_v && g.contains(static_cast<int>(cu), static_cast<int>(cv))) {
    const Point2 p = g.itm_from_cell(static_cast<int>(cu), static_cast<int>(cv));
    const double de = p.e_m - in.tx.e_m, dn = p.n_m - in.tx.n_m;
    if (de * de + dn * dn <= in.radius_m * in.radius_m) {
      ++cells;
      undecided.push_back(static_cast<std::uint32_t>(g.index(static_cast<int>(cu), static_cast<int>(cv))));
    }
  }
  std::array<std::vector<std::uint32_t>, 4> lists;
  std::array<long, 4> counts{};
  auto one = [&](auto sweep, int d) {
    sweep.run(out, lists[d]);
    counts[d] = sweep.cells_;
  };
  parallel::for_each_index(0, 4, [&](int d) {
    switch (d) {
      case 0: one(DirectionSweep<0>(in), 0); break;
      case 1: one(DirectionSweep<1>(in), 1); break;
      case 2: one(DirectionSweep<2>(in), 2); break;
      default: one(DirectionSweep<3>(in), 3); break;
    }
  });
  for (int d = 0; d < 4; ++d) {
    undecided.insert(undecided.end(), lists[d].begin(), lists[d].end());
    cells += counts[d];
  }
  return cells;
}

}  // namespace skyrelay::raycast_detail
