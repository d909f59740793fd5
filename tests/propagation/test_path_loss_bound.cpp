#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "core/error.h"
#include "propagation/free_space.h"
#include "propagation/path_loss_bound.h"
#include "propagation/rma_av.h"

namespace skyrelay {
namespace {

/// n distances spaced evenly in log10 from lo_m to hi_m inclusive.
std::vector<double> log_sweep(double lo_m, double hi_m, int n) {
  std::vector<double> d;
  for (int i = 0; i < n; ++i) d.push_back(lo_m * std::pow(hi_m / lo_m, static_cast<double>(i) / (n - 1)));
  return d;
}

TEST(MinimumPathLoss, FreeSpaceFamilyIsFsplItself) {
  for (double f : {0.5, 2.0, 5.9, 28.0})
    for (double d : log_sweep(1.0, 100'000.0, 101))
      EXPECT_EQ(minimum_path_loss_db(PathLossFamily::kFreeSpace, d, f), free_space_loss_db(d, f)) << d << " m " << f;
}

TEST(MinimumPathLoss, RmaAvBoundNeverExceedsLosOrNlosOverTheValidatedRange) {
  // Heights 10-300 m every metre, plus the slope knee 10^(3.9/1.8) = 146.78 m; distances
  // 10 m - 10 km; a free-space range bound fails here, this one must not.
  std::vector<double> heights;
  for (int h = 10; h <= 300; ++h) heights.push_back(h);
  heights.push_back(std::pow(10.0, 3.9 / 1.8));
  int fspl_too_high = 0;
  for (double f : {0.5, 2.0, 3.5, 7.0})
    for (double d3d : log_sweep(10.0, 10'000.0, 121)) {
      const double bound = minimum_path_loss_db(PathLossFamily::kRmaAv, d3d, f);
      EXPECT_LE(bound, free_space_loss_db(d3d, f));
      for (double h : heights) {
        const RmaAvGeometry g{0.5 * d3d, d3d, h};
        const double los = rma_av_los_path_loss_db(g, f);
        ASSERT_LE(bound, los) << "d3d " << d3d << " m, h " << h << " m, " << f << " GHz";
        ASSERT_LE(bound, rma_av_nlos_path_loss_db(g, f)) << "d3d " << d3d << " m, h " << h << " m";
        if (los < free_space_loss_db(d3d, f)) ++fspl_too_high;
      }
    }
  EXPECT_GT(fspl_too_high, 0) << "the sweep should include links where FSPL overestimates RMa-AV LoS";
}

TEST(MinimumPathLoss, RmaAvBoundHoldsOverEveryAcceptedHeightAndShortDistances) {
  // Whole accepted height range (extrapolated below 10 m and above 300 m) and distances
  // below 1 m, where the steepest slope (lowest height) gives the smallest loss.
  for (double d3d : log_sweep(0.05, 50'000.0, 97)) {
    const double bound = minimum_path_loss_db(PathLossFamily::kRmaAv, d3d, 2.0);
    for (double h : {kRmaAvMinHeightM, 2.0, 5.0, 10.0, 50.0, 146.0, 147.0, 300.0, 400.0, kRmaAvMaxHeightM}) {
      const RmaAvGeometry g{0.0, d3d, h};
      ASSERT_LE(bound, rma_av_los_path_loss_db(g, 2.0)) << d3d << " m, h " << h << " m";
      ASSERT_LE(bound, rma_av_nlos_path_loss_db(g, 2.0)) << d3d << " m, h " << h << " m";
    }
  }
}

TEST(MinimumPathLoss, RmaAvBoundIsTightForHighUavs) {
  // Above the knee the LoS loss is 20 log10 d + 20 log10(40 pi f / 3): the bound, and
  // 20 log10(3e8 / c) = 0.0060 dB below free space.
  for (double d3d : {10.0, 1234.5, 10'000.0}) {
    const double bound = minimum_path_loss_db(PathLossFamily::kRmaAv, d3d, 2.0);
    const double los = rma_av_los_path_loss_db({0.9 * d3d, d3d, 200.0}, 2.0);
    EXPECT_NEAR(bound, los, 1e-8);
    EXPECT_NEAR(free_space_loss_db(d3d, 2.0) - bound, 20.0 * std::log10(3e8 / 299'792'458.0), 1e-8);
  }
}

TEST(MinimumPathLoss, RejectsBadInput) {
  for (PathLossFamily fam : {PathLossFamily::kFreeSpace, PathLossFamily::kRmaAv}) {
    EXPECT_THROW((void)minimum_path_loss_db(fam, 0.0, 2.0), InputError);
    EXPECT_THROW((void)minimum_path_loss_db(fam, -5.0, 2.0), InputError);
    EXPECT_THROW((void)minimum_path_loss_db(fam, std::nan(""), 2.0), InputError);
    EXPECT_THROW((void)minimum_path_loss_db(fam, std::numeric_limits<double>::infinity(), 2.0), InputError);
    EXPECT_THROW((void)minimum_path_loss_db(fam, 100.0, 0.0), InputError);
    EXPECT_THROW((void)minimum_path_loss_db(fam, 100.0, 2000.0), InputError);
  }
}

}  // namespace
}  // namespace skyrelay
