#include "mergemu/coordinator/forecast.hpp"
#include "support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

namespace mergemu::coordinator {
namespace {

using testing::Road;

model::HorizonOptions Grid() {
  model::HorizonOptions h;
  h.horizon_s = 30.0;
  h.time_step_s = 0.1;
  return h;
}

// The predicted state of the road `seconds` after `now`, read off a new prediction (the loop's
// SUMO would be there if it realised the model exactly).
model::PlatoonState After(const ArrivalPrediction& p, double seconds) {
  const auto row = static_cast<Eigen::Index>(seconds / 0.1 + 0.5);
  model::PlatoonState s;
  s.position_m = p.trajectory.position_m.row(row).transpose();
  s.speed_mps = p.trajectory.speed_mps.row(row).transpose();
  return s;
}

class ForecastTest : public ::testing::Test {
 protected:
  void SetUp() override {
    prediction_ = PredictArrivals(c_, Grid(), road_, mu_, 100.0);
    ASSERT_EQ(prediction_.status, PredictionStatus::kPredicted) << prediction_.message;
    forecast_.Keep(prediction_, keys_, mu_, 100.0);
  }
  const model::ControllerParams c_;
  const model::PlatoonState road_ = Road({-40.0, -80.0, -150.0}, {24.0, 26.0, 29.0});
  const Eigen::VectorXd mu_ = Eigen::Vector3d(0.5, 0.8, 0.3);
  const std::vector<std::uint64_t> keys_{7, 9, 12};
  ArrivalPrediction prediction_;
  MainRoadForecast forecast_;
  const ForecastTolerance tolerance_;
};

// Error paths first: each change that makes the kept prediction wrong refuses the reuse.
TEST_F(ForecastTest, AnotherRoadOrGainOrTimeOrADriftIsNotReused) {
  const model::PlatoonState later = After(prediction_, 1.0);
  EXPECT_FALSE(forecast_.Follow(later, std::vector<std::uint64_t>{7, 9}, mu_, 101.0, tolerance_));
  EXPECT_FALSE(
      forecast_.Follow(later, std::vector<std::uint64_t>{7, 9, 13}, mu_, 101.0, tolerance_));
  EXPECT_FALSE(forecast_.Follow(later, keys_, Eigen::Vector3d(0.5, 0.8, 0.31), 101.0, tolerance_));
  EXPECT_FALSE(forecast_.Follow(later, keys_, mu_, 101.05, tolerance_));  // Off the grid.
  EXPECT_FALSE(forecast_.Follow(later, keys_, mu_, 99.9, tolerance_));    // Before it was made.
  EXPECT_FALSE(forecast_.Follow(later, keys_, mu_, 100.0 + 31.0, tolerance_));  // Past its end.
  model::PlatoonState drifted = later;
  drifted.position_m(1) += 1.5 * tolerance_.position_m;
  EXPECT_FALSE(forecast_.Follow(drifted, keys_, mu_, 101.0, tolerance_));
  drifted = later;
  drifted.speed_mps(2) -= 1.5 * tolerance_.speed_mps;
  EXPECT_FALSE(forecast_.Follow(drifted, keys_, mu_, 101.0, tolerance_));
  forecast_.Clear();
  EXPECT_FALSE(forecast_.Follow(later, keys_, mu_, 101.0, tolerance_));
}

TEST_F(ForecastTest, APartialPredictionIsNotKept) {
  ArrivalPrediction partial = prediction_;
  partial.status = PredictionStatus::kPartial;
  forecast_.Keep(partial, keys_, mu_, 100.0);
  EXPECT_FALSE(forecast_.Follow(road_, keys_, mu_, 100.0, tolerance_));
}

// Following the prediction, the kept arrivals are a new prediction's within the tolerance's
// effect (dx / v), and the vehicle that crossed meanwhile has none.
TEST_F(ForecastTest, ARoadOnItsPredictionReusesTheArrivalsOfThoseStillToCross) {
  const double leader_crossed_s = *prediction_.arrival_time_s[0] - 100.0 + 0.3;
  const double t = 0.1 * std::ceil(leader_crossed_s / 0.1);
  const model::PlatoonState later = After(prediction_, t);
  ASSERT_GE(later.position_m(0), 0.0);
  ASSERT_LT(later.position_m(1), 0.0);
  model::PlatoonState nudged = later;
  nudged.position_m(1) += 0.5 * tolerance_.position_m;
  const auto kept = forecast_.Follow(nudged, keys_, mu_, 100.0 + t, tolerance_);
  ASSERT_TRUE(kept);
  ASSERT_EQ(kept->size(), 2u);
  EXPECT_EQ((*kept)[0], *prediction_.arrival_time_s[1]);
  EXPECT_EQ((*kept)[1], *prediction_.arrival_time_s[2]);
  const ArrivalPrediction fresh = PredictArrivals(c_, Grid(), nudged, mu_, 100.0 + t);
  ASSERT_TRUE(fresh.arrival_time_s[1]);
  const double bound_s = 2.0 * tolerance_.position_m / nudged.speed_mps(1);
  EXPECT_NEAR((*kept)[0], *fresh.arrival_time_s[1], bound_s);
}

}  // namespace
}  // namespace mergemu::coordinator
