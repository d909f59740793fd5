#pragma once
// Guaranteed lower bounds of a path-loss model at a 3-D distance, for pruning: a
// receiver whose bound already exceeds the allowed loss can be dropped without
// evaluating the link.

namespace skyrelay {

/// The basic path-loss formula a link model uses (the obstruction and land-cover terms
/// that some models add on top are >= 0 dB and do not change the bound).
enum class PathLossFamily {
  kFreeSpace,  ///< ITU-R P.525 free space (knife-edge, Deygout and constant models)
  kRmaAv,      ///< 3GPP TR 36.777 RMa-AV LoS / NLoS (rma_av.h)
};

/// A lower bound, dB, of the path loss of `family` at 3-D distance d3d_m (m, > 0) and
/// carrier freq_ghz (GHz), valid for every geometry the model accepts at that distance:
///  * kFreeSpace: the free-space loss itself, 20 log10(4 pi d / lambda), bit-identical to
///    free_space_loss_db (without its near-field warning).
///  * kRmaAv: min(FSPL, min over h_UT of PL_LoS). PL_LoS = s(h) log10(d) + 20 log10(40 pi f / 3)
///    with s(h) = max(23.9 - 1.8 log10 h, 20) in [20, s(kRmaAvMinHeightM)] over the
///    accepted heights, so the minimum is 20 log10(d) + C for d >= 1 m (reached for
///    h >= 146.8 m) and s(1.5 m) log10(d) + C below 1 m; PL_NLoS >= PL_LoS. For d >= 1 m
///    this is about 0.006 dB below FSPL (C = 32.442 dB against FSPL's 32.448 dB), so a
///    free-space range bound is not conservative for RMa-AV but this one is. It is
///    returned 1e-9 dB low, so rounding can never lift it above the actual loss; at
///    h_UT >= 146.8 m it is that tight.
/// Pure: no warnings. InputError if d3d_m is not finite or <= 0, or the frequency is
/// outside 0.001-1000 GHz (validate_frequency_ghz, which warns outside 0.03-100 GHz).
double minimum_path_loss_db(PathLossFamily family, double d3d_m, double freq_ghz);

}  // namespace skyrelay
