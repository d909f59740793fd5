#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/error.h"
#include "propagation/free_space.h"
#include "propagation/rma_av.h"
#include "propagation/validation.h"

namespace skyrelay {
namespace {

RmaAvGeometry geometry(double d2d_m, double h_ut_m, double h_bs_m = 20.0) {
  return {d2d_m, std::hypot(d2d_m, h_ut_m - h_bs_m), h_ut_m};
}

// Expected values computed by hand from TR 36.777 Table B-2 (BS at 20 m).
TEST(RmaAv, MatchesTableB2AtHandComputedPoints) {
  struct Case { double d2d, h, f, los, nlos; };
  const Case cases[] = {
      {1000.0, 100.0, 2.0, 99.390494, 99.696174},
      {5000.0, 30.0, 2.0, 117.032885, 126.968062},
      {8000.0, 250.0, 3.5, 121.388521, 121.388521},  // NLoS formula below LoS: max() keeps LoS
      {200.0, 15.0, 0.9, 81.652996, 85.723602},
  };
  for (const auto& c : cases) {
    EXPECT_NEAR(rma_av_los_path_loss_db(geometry(c.d2d, c.h), c.f), c.los, 1e-5) << c.d2d << " " << c.h;
    EXPECT_NEAR(rma_av_nlos_path_loss_db(geometry(c.d2d, c.h), c.f), c.nlos, 1e-5) << c.d2d << " " << c.h;
  }
}

TEST(RmaAv, HighUavLosIsFreeSpaceWithTheTrConstant) {
  // Above h_UT = 10^(3.9/1.8) = 146.8 m the LoS slope is 20: free space with c = 3e8 m/s.
  const auto g = geometry(3000.0, 200.0);
  EXPECT_NEAR(rma_av_los_path_loss_db(g, 2.0),
              free_space_loss_db(g.d3d_m, 2.0) + 20 * std::log10(299'792'458.0 / 3e8), 1e-9);
  EXPECT_GE(rma_av_nlos_path_loss_db(g, 2.0), rma_av_los_path_loss_db(g, 2.0));
}

TEST(RmaAv, TwoTierValidation) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW((void)rma_av_los_path_loss_db({nan, 100.0, 50.0}, 2.0), InputError);
  EXPECT_THROW((void)rma_av_los_path_loss_db({100.0, 0.0, 50.0}, 2.0), InputError);     // d3 <= 0
  EXPECT_THROW((void)rma_av_los_path_loss_db({-1.0, 100.0, 50.0}, 2.0), InputError);    // d2 < 0
  EXPECT_THROW((void)rma_av_los_path_loss_db({200.0, 100.0, 50.0}, 2.0), InputError);   // d2 > d3
  EXPECT_THROW((void)rma_av_nlos_path_loss_db(geometry(1000.0, 1.0, 0.0), 2.0), InputError);
  EXPECT_THROW((void)rma_av_nlos_path_loss_db(geometry(1000.0, 800.0), 2.0), InputError);
  EXPECT_THROW((void)rma_av_nlos_path_loss_db(geometry(60'000.0, 100.0), 2.0), InputError);
  EXPECT_THROW((void)rma_av_nlos_path_loss_db(geometry(1000.0, 100.0), 0.0), InputError);

  const auto low = propagation_warning_count(PropagationWarning::kRmaAvLowHeight);
  const auto far = propagation_warning_count(PropagationWarning::kRmaAvLongDistance);
  const auto high = propagation_warning_count(PropagationWarning::kRmaAvHighHeight);
  const auto freq = propagation_warning_count(PropagationWarning::kRmaAvFrequency);
  const auto nlos_high = propagation_warning_count(PropagationWarning::kRmaAvNlosHeight);
  EXPECT_NO_THROW((void)rma_av_los_path_loss_db(geometry(1000.0, 5.0, 0.0), 2.0));
  EXPECT_NO_THROW((void)rma_av_los_path_loss_db(geometry(20'000.0, 100.0), 2.0));
  EXPECT_NO_THROW((void)rma_av_los_path_loss_db(geometry(2000.0, 400.0), 2.0));
  EXPECT_NO_THROW((void)rma_av_los_path_loss_db(geometry(2000.0, 100.0), 28.0));
  EXPECT_EQ(propagation_warning_count(PropagationWarning::kRmaAvLowHeight), low + 1);
  EXPECT_EQ(propagation_warning_count(PropagationWarning::kRmaAvLongDistance), far + 1);
  EXPECT_EQ(propagation_warning_count(PropagationWarning::kRmaAvHighHeight), high + 1);
  EXPECT_EQ(propagation_warning_count(PropagationWarning::kRmaAvFrequency), freq + 1);
  EXPECT_EQ(propagation_warning_count(PropagationWarning::kRmaAvNlosHeight), nlos_high);  // LoS only so far

  // NLoS is defined up to 40 m only: 40 m is inside, 41 m and the LoS range's 300 m are not.
  EXPECT_NO_THROW((void)rma_av_nlos_path_loss_db(geometry(2000.0, 40.0), 2.0));
  EXPECT_EQ(propagation_warning_count(PropagationWarning::kRmaAvNlosHeight), nlos_high);
  EXPECT_NO_THROW((void)rma_av_nlos_path_loss_db(geometry(2000.0, 41.0), 2.0));
  EXPECT_NO_THROW((void)rma_av_nlos_path_loss_db(geometry(2000.0, 300.0), 2.0));
  EXPECT_EQ(propagation_warning_count(PropagationWarning::kRmaAvNlosHeight), nlos_high + 2);
  EXPECT_NO_THROW((void)rma_av_los_path_loss_db(geometry(2000.0, 300.0), 2.0));
  EXPECT_EQ(propagation_warning_count(PropagationWarning::kRmaAvNlosHeight), nlos_high + 2);
}

}  // namespace
}  // namespace skyrelay
