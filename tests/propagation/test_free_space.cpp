#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/error.h"
#include "propagation/free_space.h"
#include "propagation/link_budget.h"
#include "propagation/validation.h"

namespace skyrelay {
namespace {

// P.525 eq. (4) in its textbook form, with the rounded constant 92.45.
double p525_textbook_db(double d_m, double f_ghz) {
  return 20.0 * std::log10(d_m / 1000.0) + 20.0 * std::log10(f_ghz) + 92.45;
}

TEST(FreeSpace, MatchesP525AtSeveralPoints) {
  const double points[][2] = {{10.0, 2.0}, {118.5, 2.0}, {1000.0, 2.0}, {12'345.0, 2.0},
                              {30'000.0, 2.0}, {1000.0, 0.9}, {2500.0, 3.5}, {60'000.0, 5.8}};
  for (const auto& p : points)
    EXPECT_NEAR(free_space_loss_db(p[0], p[1]), p525_textbook_db(p[0], p[1]), 0.01)
        << "d=" << p[0] << " m, f=" << p[1] << " GHz";
}

TEST(FreeSpace, KnownValue1km2GHz) {
  // 20 log10(4 pi 1000 / (c / 2e9)) = 98.4684 dB.
  EXPECT_NEAR(free_space_loss_db(1000.0, 2.0), 98.4684, 1e-4);
  // Doubling the distance adds 6.0206 dB.
  EXPECT_NEAR(free_space_loss_db(2000.0, 2.0) - free_space_loss_db(1000.0, 2.0), 20 * std::log10(2.0), 1e-9);
}

TEST(FreeSpace, RejectsBadInput) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW((void)free_space_loss_db(-1.0, 2.0), InputError);
  EXPECT_THROW((void)free_space_loss_db(0.0, 2.0), InputError);
  EXPECT_THROW((void)free_space_loss_db(nan, 2.0), InputError);
  EXPECT_THROW((void)free_space_loss_db(std::numeric_limits<double>::infinity(), 2.0), InputError);
  EXPECT_THROW((void)free_space_loss_db(100.0, nan), InputError);
  EXPECT_THROW((void)free_space_loss_db(100.0, 0.0), InputError);
  EXPECT_THROW((void)free_space_loss_db(100.0, -2.0), InputError);
  EXPECT_THROW((void)free_space_loss_db(100.0, 5000.0), InputError);
}

TEST(FreeSpace, WarnsNearItsLimitsButAnswers) {
  const auto near_before = propagation_warning_count(PropagationWarning::kFreeSpaceNearField);
  EXPECT_NO_THROW((void)free_space_loss_db(0.5, 2.0));  // 0.5 m < 10 lambda = 1.5 m
  EXPECT_EQ(propagation_warning_count(PropagationWarning::kFreeSpaceNearField), near_before + 1);
  (void)free_space_loss_db(100.0, 2.0);
  EXPECT_EQ(propagation_warning_count(PropagationWarning::kFreeSpaceNearField), near_before + 1);

  const auto f_before = propagation_warning_count(PropagationWarning::kFrequencyOutsideValidated);
  EXPECT_NO_THROW((void)free_space_loss_db(1000.0, 0.01));
  EXPECT_EQ(propagation_warning_count(PropagationWarning::kFrequencyOutsideValidated), f_before + 1);
}

TEST(Wavelength, TwoGigahertz) { EXPECT_NEAR(wavelength_m(2.0), 0.149896229, 1e-9); }

TEST(LinkBudget, SumsTermsAndRejectsNaN) {
  EXPECT_DOUBLE_EQ(received_power_dbm(23.0, 2.0, 1.0, 110.0), -84.0);
  EXPECT_DOUBLE_EQ(received_power_dbm(43.0, 0.0, 0.0, 0.0), 43.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW((void)received_power_dbm(nan, 0, 0, 100), InputError);
  EXPECT_THROW((void)received_power_dbm(23, nan, 0, 100), InputError);
  EXPECT_THROW((void)received_power_dbm(23, 0, nan, 100), InputError);
  EXPECT_THROW((void)received_power_dbm(23, 0, 0, nan), InputError);
}

}  // namespace
}  // namespace skyrelay
