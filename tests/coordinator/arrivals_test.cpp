#include "mergemu/coordinator/arrivals.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "mergemu/model/sampling.hpp"
#include "support.hpp"

namespace mergemu::coordinator {
namespace {

constexpr double kTimeTolerance = 1e-6;

using testing::Road;

model::HorizonOptions Horizon(double seconds) {
  model::HorizonOptions h;
  h.horizon_s = seconds;
  h.time_step_s = 0.02;
  return h;
}

TEST(PredictArrivals, RejectsAStateOutsideTheStateSpace) {
  const model::ControllerParams c;
  const auto road = Road({-10.0, -12.0}, {30.0, 30.0});  // Spacing 2 m < L.
  const ArrivalPrediction p = PredictArrivals(c, Horizon(10), road, Eigen::Vector2d(0.5, 0.5), 0);
  EXPECT_EQ(p.status, PredictionStatus::kInvalidInput);
  EXPECT_FALSE(p.message.empty());
  EXPECT_TRUE(p.arrival_time_s.empty());
}

TEST(PredictArrivals, CruisingPlatoonArrivesAtDistanceOverSpeed) {
  // At v* with spacings >= lambda nobody accelerates (F_i = 0): arrivals are -x / v* exactly.
  const model::ControllerParams c;
  const auto road = Road({-30.0, -90.0, -150.0, -400.0}, {30.0, 30.0, 30.0, 30.0});
  const ArrivalPrediction p =
      PredictArrivals(c, Horizon(10.0), road, Eigen::Vector4d::Constant(0.5), 100.0);
  ASSERT_EQ(p.status, PredictionStatus::kPredicted) << p.message;
  ASSERT_EQ(p.arrival_time_s.size(), 4u);
  EXPECT_NEAR(*p.arrival_time_s[0], 101.0, kTimeTolerance);
  EXPECT_NEAR(*p.arrival_time_s[1], 103.0, kTimeTolerance);
  EXPECT_NEAR(*p.arrival_time_s[2], 105.0, kTimeTolerance);
  EXPECT_FALSE(p.arrival_time_s[3].has_value());  // 400 m needs 13.3 s > 10 s.
  EXPECT_EQ(p.KnownTimes(), (std::vector<double>{*p.arrival_time_s[0], *p.arrival_time_s[1],
                                                 *p.arrival_time_s[2]}));
}

TEST(PredictArrivals, VehiclesPastTheMergePointHaveNoArrival) {
  const model::ControllerParams c;
  const auto road = Road({20.0, 0.0, -60.0}, {30.0, 30.0, 30.0});
  const ArrivalPrediction p =
      PredictArrivals(c, Horizon(10.0), road, Eigen::Vector3d::Constant(0.5), 0.0);
  EXPECT_FALSE(p.arrival_time_s[0].has_value());
  EXPECT_FALSE(p.arrival_time_s[1].has_value());
  EXPECT_NEAR(*p.arrival_time_s[2], 2.0, kTimeTolerance);
}

TEST(PredictArrivals, FollowsTheClosedLoopWithEachVehiclesOwnGain) {
  // A slow vehicle accelerates towards v*: it arrives later than at constant speed and earlier
  // than at its initial speed; a larger own mu converges faster and arrives earlier.
  const model::ControllerParams c;
  const auto road = Road({-100.0, -300.0}, {22.0, 22.0});
  const ArrivalPrediction slow_gain =
      PredictArrivals(c, Horizon(30.0), road, Eigen::Vector2d(0.2, 0.2), 0.0);
  const ArrivalPrediction fast_gain =
      PredictArrivals(c, Horizon(30.0), road, Eigen::Vector2d(0.2, 1.5), 0.0);
  ASSERT_TRUE(slow_gain.arrival_time_s[1] && fast_gain.arrival_time_s[1]);
  EXPECT_LT(*slow_gain.arrival_time_s[1], 300.0 / 22.0);
  EXPECT_GT(*slow_gain.arrival_time_s[1], 300.0 / 30.0);
  EXPECT_LT(*fast_gain.arrival_time_s[1], *slow_gain.arrival_time_s[1]);
  // The leader's own gain is unchanged, and it is beyond the follower's interaction range.
  EXPECT_NEAR(*fast_gain.arrival_time_s[0], *slow_gain.arrival_time_s[0], kTimeTolerance);
  // The interpolated crossing agrees with a finer grid to well under a millisecond.
  model::HorizonOptions fine = Horizon(30.0);
  fine.time_step_s = 0.001;
  const ArrivalPrediction reference = PredictArrivals(c, fine, road, Eigen::Vector2d(0.2, 1.5), 0);
  EXPECT_NEAR(*fast_gain.arrival_time_s[1], *reference.arrival_time_s[1], 1e-4);
}

TEST(HermiteCrossing, IsExactOnCubicsAndStaysInTheInterval) {
  // p(s) = s^3 - 0.125 (values -0.125, 0.875; slopes 0, 3): the root is s = 0.5.
  EXPECT_NEAR(HermiteCrossing(-0.125, 0.0, 0.875, 3.0), 0.5, 1e-12);
  // A straight line: the chord's root.
  EXPECT_NEAR(HermiteCrossing(-1.0, 4.0, 3.0, 4.0), 0.25, 1e-12);
  // A vehicle standing at the start of the interval (zero slope, zero value slope at s = 0).
  const double s = HermiteCrossing(-1e-9, 0.0, 1.0, 2.0);
  EXPECT_GE(s, 0.0);
  EXPECT_LE(s, 1.0);
  EXPECT_EQ(HermiteCrossing(-1.0, 1.0, 0.0, 1.0), 1.0);
}

// The default 0.1 s grid (the loop's step) against a 1 ms grid on random roads: every arrival
// within kGridArrivalS (the linear crossing of the former 0.02 s grid was good to about 2e-6 s).
TEST(PredictArrivals, CoarseGridArrivalsMatchAFineGrid) {
  constexpr double kGridArrivalS = 1e-5;  // Measured worst 4.7e-6 s on these scenes.
  const model::ControllerParams c;
  model::HorizonOptions coarse = Horizon(40.0);
  coarse.time_step_s = 0.1;
  model::HorizonOptions fine = Horizon(40.0);
  fine.time_step_s = 0.001;
  model::SplitMix64 rng = model::StreamFor(2027, 0);
  int compared = 0;
  for (int scene = 0; scene < 60; ++scene) {
    const int n = 1 + static_cast<int>(rng.Uniform(0.0, 8.0));
    std::vector<double> x, v;
    double front = rng.Uniform(-100.0, 50.0);
    for (int i = 0; i < n; ++i) {
      x.push_back(front);
      v.push_back(rng.Uniform(5.0, 35.0));
      front -= rng.Uniform(c.min_spacing_m + 1.0, 80.0);
    }
    Eigen::VectorXd mu(n);
    for (int i = 0; i < n; ++i) mu(i) = rng.Uniform(0.05, 2.0);
    const ArrivalPrediction a = PredictArrivals(c, coarse, Road(x, v), mu, 0.0);
    const ArrivalPrediction b = PredictArrivals(c, fine, Road(x, v), mu, 0.0);
    if (a.status != PredictionStatus::kPredicted || b.status != PredictionStatus::kPredicted) {
      continue;
    }
    for (std::size_t i = 0; i < a.arrival_time_s.size(); ++i) {
      ASSERT_EQ(a.arrival_time_s[i].has_value(), b.arrival_time_s[i].has_value()) << scene;
      if (!a.arrival_time_s[i]) continue;
      EXPECT_NEAR(*a.arrival_time_s[i], *b.arrival_time_s[i], kGridArrivalS)
          << "scene " << scene << " vehicle " << i;
      ++compared;
    }
  }
  EXPECT_GT(compared, 100);
}

// The early stop changes nothing that matters: on random roads (positions up to 900 m before the
// merge point, some past it, speeds 0-35 m/s, gains 0.05-2) every arrival equals the whole
// horizon's within kSameArrivalS, and so does the status whenever the run stays in the state
// space. The step sequence is the same up to the shorter run's last step, which is stretched or
// cut to end at its horizon: a crossing inside that step comes from a different continuous
// extension, equal to the integrator's accuracy; every other crossing is the same bit for bit.
constexpr double kSameArrivalS = 1e-6;  // Half the linear-interpolation bound in arrivals.hpp;
                                        // measured at most 5.1e-10 s on these scenes.

TEST(PredictArrivals, StoppingOnceEveryoneArrivedGivesTheWholeHorizonsArrivals) {
  const model::ControllerParams c;
  const model::HorizonOptions h = Horizon(60.0);
  model::SplitMix64 rng = model::StreamFor(2026, 0);
  int shortened = 0;
  for (int scene = 0; scene < 200; ++scene) {
    const int n = 1 + static_cast<int>(rng.Uniform(0.0, 8.0));
    std::vector<double> x, v;
    double front = rng.Uniform(-200.0, 300.0);
    for (int i = 0; i < n; ++i) {
      x.push_back(front);
      v.push_back(rng.Uniform(0.0, 35.0));
      front -= rng.Uniform(c.min_spacing_m + 1.0, 150.0);
    }
    const auto road = Road(x, v);
    Eigen::VectorXd mu(n);
    for (int i = 0; i < n; ++i) mu(i) = rng.Uniform(0.05, 2.0);
    const ArrivalPrediction fast = PredictArrivals(c, h, road, mu, 50.0);
    const ArrivalPrediction full = PredictArrivalsOverHorizon(c, h, road, mu, 50.0);
    ASSERT_EQ(fast.arrival_time_s.size(), full.arrival_time_s.size()) << scene;
    for (std::size_t i = 0; i < full.arrival_time_s.size(); ++i) {
      ASSERT_EQ(fast.arrival_time_s[i].has_value(), full.arrival_time_s[i].has_value()) << scene;
      if (full.arrival_time_s[i]) {
        ASSERT_NEAR(*fast.arrival_time_s[i], *full.arrival_time_s[i], kSameArrivalS)
            << scene << " vehicle " << i;
      }
    }
    if (full.status != PredictionStatus::kPartial) {
      EXPECT_EQ(fast.status, full.status) << scene;
    }
    shortened += CoveringHorizonS(h, road) < h.horizon_s ? 1 : 0;
  }
  EXPECT_GT(shortened, 100);  // The early stop was exercised, not only the fallback.
}

TEST(CoveringHorizonS, IsWholeGridStepsAndAtMostTheHorizon) {
  const model::HorizonOptions h = Horizon(60.0);
  // 300 m at 30 m/s: 1.25 * 10 + 2 = 14.5 s.
  EXPECT_NEAR(CoveringHorizonS(h, Road({-300.0}, {30.0})), 14.5, 1e-9);
  // Slow vehicles count at 5 m/s: 1.25 * 100 / 5 + 2 = 27 s.
  EXPECT_NEAR(CoveringHorizonS(h, Road({-100.0}, {1.0})), 27.0, 1e-9);
  EXPECT_EQ(CoveringHorizonS(h, Road({-900.0}, {2.0})), 60.0);
  const double t = CoveringHorizonS(h, Road({-123.4}, {27.3}));
  EXPECT_NEAR(t / h.time_step_s, std::round(t / h.time_step_s), 1e-9);
}

}  // namespace
}  // namespace mergemu::coordinator
