#include "mergemu/model/closed_loop.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "mergemu/model/controller.hpp"
#include "mergemu/model/sampling.hpp"
#include "test_support.hpp"

namespace mergemu::model {
namespace {

PlatoonState Make(std::initializer_list<double> x, std::initializer_list<double> v) {
  PlatoonState s;
  s.position_m = Eigen::Map<const Eigen::VectorXd>(x.begin(), static_cast<Eigen::Index>(x.size()));
  s.speed_mps = Eigen::Map<const Eigen::VectorXd>(v.begin(), static_cast<Eigen::Index>(v.size()));
  return s;
}

Eigen::VectorXd Gains(Eigen::Index n, double mu) { return Eigen::VectorXd::Constant(n, mu); }

TEST(CheckState, RejectsEmptyPlatoon) {
  const StateProblem problem = CheckState({}, PlatoonState{});
  EXPECT_EQ(problem.field, "positions");
  EXPECT_EQ(problem.expected, "at least one vehicle");
}

TEST(CheckState, RejectsLengthsThatDiffer) {
  EXPECT_EQ(CheckState({}, Make({0, -20}, {30})).field, "speeds");
}

TEST(CheckState, RejectsNonFiniteValues) {
  const StateProblem problem = CheckState({}, Make({0, NAN}, {30, 30}));
  EXPECT_EQ(problem.field, "positions");
  EXPECT_EQ(problem.index, 1);
}

TEST(CheckState, RejectsSpacingAtOrBelowL) {
  const StateProblem problem = CheckState({}, Make({0, -20, -25}, {30, 30, 30}));
  EXPECT_EQ(problem.field, "positions");
  EXPECT_EQ(problem.index, 2);
  EXPECT_NE(problem.expected.find("spacing"), std::string::npos);
}

TEST(CheckState, RejectsSpeedOutsideZeroToVmax) {
  EXPECT_EQ(CheckState({}, Make({0, -20}, {30, 35.5})).index, 1);
  EXPECT_EQ(CheckState({}, Make({0, -20}, {-0.1, 30})).index, 0);
  EXPECT_TRUE(CheckState({}, Make({0, -20}, {0.0, 35.0})).Ok());
}

TEST(SimulateClosedLoop, RejectsBadGains) {
  const PlatoonState s = Make({0, -20}, {30, 30});
  EXPECT_EQ(SimulateClosedLoop({}, {}, s, Gains(3, 0.5)).status, RunStatus::kInvalidInput);
  EXPECT_EQ(SimulateClosedLoop({}, {}, s, Gains(2, 0.0)).status, RunStatus::kInvalidInput);
  const RunResult bad_state = SimulateClosedLoop({}, {}, Make({0, -2}, {30, 30}), Gains(2, 0.5));
  EXPECT_EQ(bad_state.status, RunStatus::kInvalidInput);
  EXPECT_NE(bad_state.message.find("positions[1]"), std::string::npos);
}

TEST(SimulateClosedLoop, StaysInStateSpaceFromRandomInitialConditions) {
  // Seed eq. (7): from any state in Omega the solution stays in Omega. Spacings down to 0.3 m
  // above L and speeds over all of [0, v_max] make the potential stiff, which the step
  // splitting must absorb.
  const ControllerParams p;
  HorizonOptions h;
  h.horizon_s = 30.0;
  SplitMix64 rng(2024);
  constexpr int kTrials = 300;
  for (int trial = 0; trial < kTrials; ++trial) {
    h.integrator = trial % 2 == 0 ? IntegratorKind::kRk4Fixed : IntegratorKind::kDopri5;
    const int n = 1 + static_cast<int>(rng.Next() % 10);
    const PlatoonState s =
        testing::RandomPlatoon(rng, n, p.min_spacing_m + 0.3, 60.0, 0.0, p.max_speed_mps);
    Eigen::VectorXd mu(n);
    for (int i = 0; i < n; ++i) mu(i) = rng.Uniform(0.05, 2.0);
    const RunResult r = SimulateClosedLoop(p, h, s, mu, true);
    ASSERT_TRUE(r.Completed()) << "trial " << trial << ": " << r.message;
    EXPECT_GT(r.summary.min_spacing_m, p.min_spacing_m) << "trial " << trial;
    EXPECT_GE(r.summary.min_speed_mps, 0.0) << "trial " << trial;
    EXPECT_LE(r.summary.max_speed_mps, p.max_speed_mps) << "trial " << trial;
    const Trajectory& t = r.trajectory;
    for (Eigen::Index k = 0; k < t.position_m.rows(); ++k) {
      for (Eigen::Index i = 1; i < n; ++i) {
        ASSERT_GT(t.position_m(k, i - 1) - t.position_m(k, i), p.min_spacing_m);
      }
    }
  }
}

TEST(SimulateClosedLoop, SpeedsConvergeToDesiredSpeed) {
  const ControllerParams p;
  HorizonOptions h;
  h.horizon_s = 300.0;
  constexpr double kSpeedTolerance = 1e-3;
  SplitMix64 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const PlatoonState s = testing::RandomPlatoon(rng, 7, 16.0, 24.0, 27.0, 34.0);
    const RunResult r = SimulateClosedLoop(p, h, s, Gains(7, 0.5), true);
    ASSERT_TRUE(r.Completed());
    const Eigen::VectorXd final_speed = r.trajectory.speed_mps.bottomRows(1).transpose();
    EXPECT_LT((final_speed.array() - p.desired_speed_mps).abs().maxCoeff(), kSpeedTolerance);
  }
}

TEST(SimulateClosedLoop, SparseTrafficMatchesClosedFormCost) {
  // One speed, every spacing >= lambda: F_i = -k (v - v*) with k = mu + g(0), and
  // J = n k (v0 - v*)^2 (1 - exp(-2 k T)) / 2 (docs/model.md, reading of the seed, item 7).
  const ControllerParams p;
  HorizonOptions h;
  constexpr double kRelativeTolerance = 1e-4;
  for (const IntegratorKind kind : {IntegratorKind::kRk4Fixed, IntegratorKind::kDopri5}) {
    h.integrator = kind;
    for (double v0 : {23.0, 27.0, 33.0, 35.0}) {
      for (double mu : {0.05, 0.5, 2.0}) {
        const PlatoonState s = Make({0, -25, -50, -80, -130}, {v0, v0, v0, v0, v0});
        const RunResult r = SimulateClosedLoop(p, h, s, Gains(5, mu));
        ASSERT_TRUE(r.Completed());
        const double k = mu + GainShape(p, 0.0);
        const double dv = v0 - p.desired_speed_mps;
        const double expected = 5.0 * k * dv * dv * (1.0 - std::exp(-2.0 * k * h.horizon_s)) / 2.0;
        EXPECT_NEAR(r.summary.cost, expected, kRelativeTolerance * expected)
            << "v0 = " << v0 << ", mu = " << mu;
        EXPECT_NEAR(r.summary.min_spacing_m, 25.0, 1e-9);
      }
    }
  }
}

TEST(SimulateClosedLoop, EachVehicleRelaxesWithItsOwnGain) {
  // Far apart, vehicles do not interact: v_i(T) - v* = (v0 - v*) exp(-k_i T).
  const ControllerParams p;
  HorizonOptions h;
  h.horizon_s = 3.0;
  const PlatoonState s = Make({0, -500, -1000}, {27, 27, 27});
  Eigen::VectorXd mu(3);
  mu << 0.1, 0.5, 1.5;
  const RunResult r = SimulateClosedLoop(p, h, s, mu, true);
  ASSERT_TRUE(r.Completed());
  constexpr double kSpeedTolerance = 1e-7;
  for (int i = 0; i < 3; ++i) {
    const double k = mu(i) + GainShape(p, 0.0);
    const double expected = p.desired_speed_mps + (27.0 - 30.0) * std::exp(-k * h.horizon_s);
    EXPECT_NEAR(r.trajectory.speed_mps(r.trajectory.speed_mps.rows() - 1, i), expected,
                kSpeedTolerance);
  }
}

TEST(SimulateClosedLoop, RecordsTheGridAndEndsAtTheHorizon) {
  const ControllerParams p;
  HorizonOptions h;
  h.horizon_s = 1.005;  // Not a multiple of dt: the last step is shortened.
  const PlatoonState s = Make({0, -18, -36}, {31, 29, 33});
  const RunResult r = SimulateClosedLoop(p, h, s, Gains(3, 0.5), true);
  ASSERT_TRUE(r.Completed());
  const Trajectory& t = r.trajectory;
  ASSERT_EQ(t.time_s.size(), 102u);
  EXPECT_DOUBLE_EQ(t.time_s.front(), 0.0);
  EXPECT_DOUBLE_EQ(t.time_s.back(), 1.005);
  EXPECT_EQ(t.position_m.row(0).transpose(), s.position_m);
  // Recorded accelerations are F at the recorded states.
  for (Eigen::Index k = 0; k < t.position_m.rows(); k += 10) {
    Eigen::VectorXd a(3);
    PlatoonAccelerations(p, t.position_m.row(k).transpose(), t.speed_mps.row(k).transpose(),
                         Gains(3, 0.5), a);
    EXPECT_TRUE(a.isApprox(t.accel_mps2.row(k).transpose(), 1e-12));
  }
}

TEST(SimulateClosedLoop, TrapezoidCostIsTrapezoidOfRecordedAccelerations) {
  const ControllerParams p;
  HorizonOptions h;
  h.integrator = IntegratorKind::kRk4Fixed;
  h.cost_rule = CostRule::kTrapezoid;
  const PlatoonState s = Make({0, -18, -36, -52}, {31, 29, 33, 28});
  const RunResult r = SimulateClosedLoop(p, h, s, Gains(4, 0.7), true);
  ASSERT_TRUE(r.Completed());
  ASSERT_EQ(r.summary.extra_steps, 0);
  const Eigen::MatrixXd& a = r.trajectory.accel_mps2;
  double j = 0.0;
  for (Eigen::Index k = 0; k + 1 < a.rows(); ++k) {
    j += 0.5 * h.time_step_s * (a.row(k).squaredNorm() + a.row(k + 1).squaredNorm());
  }
  EXPECT_NEAR(r.summary.cost, j, 1e-9 * j);
  EXPECT_DOUBLE_EQ(r.summary.max_accel_mps2, a.maxCoeff());
  EXPECT_DOUBLE_EQ(r.summary.min_accel_mps2, a.minCoeff());
}

TEST(SimulateClosedLoop, Rk4CostAgreesWithTheTrapezoidReference) {
  // docs/model.md, reading of the seed, item 6: another quadrature is welcome if it agrees with the trapezoid
  // reference to well under 0.1 % in J.
  const ControllerParams p;
  HorizonOptions rk4, trapezoid;
  rk4.integrator = IntegratorKind::kRk4Fixed;
  trapezoid.integrator = IntegratorKind::kRk4Fixed;
  trapezoid.cost_rule = CostRule::kTrapezoid;
  constexpr double kAgreement = 1e-3;
  SplitMix64 rng(77);
  for (int trial = 0; trial < 50; ++trial) {
    const PlatoonState s = testing::RandomPlatoon(rng, 7, 16.0, 24.0, 27.0, 34.0);
    const Eigen::VectorXd mu = Gains(7, rng.Uniform(0.05, 2.0));
    const double a = SimulateClosedLoop(p, rk4, s, mu).summary.cost;
    const double b = SimulateClosedLoop(p, trapezoid, s, mu).summary.cost;
    EXPECT_NEAR(a, b, kAgreement * b) << "trial " << trial;
  }
}

TEST(SimulateClosedLoop, HalvingTheStepChangesCostByLessThanATenthOfAPercent) {
  // The reference numerics (dt = 0.01 s) are converged to well under 0.1 % in J.
  const ControllerParams p;
  HorizonOptions coarse, fine;
  coarse.integrator = IntegratorKind::kRk4Fixed;
  fine.integrator = IntegratorKind::kRk4Fixed;
  fine.time_step_s = coarse.time_step_s / 2.0;
  SplitMix64 rng(99);
  for (int trial = 0; trial < 20; ++trial) {
    const PlatoonState s = testing::RandomPlatoon(rng, 7, 16.0, 24.0, 27.0, 34.0);
    const double a = SimulateClosedLoop(p, coarse, s, Gains(7, 0.5)).summary.cost;
    const double b = SimulateClosedLoop(p, fine, s, Gains(7, 0.5)).summary.cost;
    EXPECT_NEAR(a, b, 1e-3 * b);
  }
}

// The loop's cut of its commands (command_cut): zones of close, slow followers, where the
// uncut law asks more than the bounds of some vehicle.
BoxDistribution CrowdedBox() { return {7, 8.0, 14.0, 5.0, 25.0}; }

TEST(SimulateClosedLoop, CutLoopKeepsEveryAccelerationWithinTheCut) {
  const ControllerParams p;
  const AccelBounds cut;
  for (const IntegratorKind kind : {IntegratorKind::kRk4Fixed, IntegratorKind::kDopri5}) {
    HorizonOptions h;
    h.integrator = kind;
    int binding = 0;
    for (std::uint64_t i = 0; i < 20; ++i) {
      const PlatoonState s = SampleBox(CrowdedBox(), 77, i);
      const RunResult uncut = SimulateClosedLoop(p, h, s, Gains(7, 0.5));
      const RunResult r = SimulateClosedLoop(p, h, s, Gains(7, 0.5), true, cut);
      if (uncut.summary.max_accel_mps2 > cut.max_mps2 || uncut.summary.min_accel_mps2 < cut.min_mps2) {
        ++binding;
      }
      if (!r.Completed()) continue;
      EXPECT_LE(r.summary.max_accel_mps2, cut.max_mps2) << "zone " << i;
      EXPECT_GE(r.summary.min_accel_mps2, cut.min_mps2) << "zone " << i;
      EXPECT_LE(r.trajectory.accel_mps2.maxCoeff(), cut.max_mps2) << "zone " << i;
      EXPECT_GE(r.trajectory.accel_mps2.minCoeff(), cut.min_mps2) << "zone " << i;
      EXPECT_GE(r.summary.min_speed_mps, 0.0);
      EXPECT_LE(r.summary.max_speed_mps, p.max_speed_mps);
      EXPECT_GT(r.summary.min_spacing_m, p.min_spacing_m);
    }
    EXPECT_GE(binding, 5) << "the box must hold zones where the cut binds";
  }
}

TEST(SimulateClosedLoop, CutThatNeverBindsChangesNothing) {
  // Sparse traffic near v*: |F| <= k |v - v*| stays far inside the bounds.
  const PlatoonState s = Make({0, -30, -60, -100}, {29, 31, 28, 32});
  for (const IntegratorKind kind : {IntegratorKind::kRk4Fixed, IntegratorKind::kDopri5}) {
    HorizonOptions h;
    h.integrator = kind;
    const RunResult uncut = SimulateClosedLoop({}, h, s, Gains(4, 0.7));
    const RunResult cut = SimulateClosedLoop({}, h, s, Gains(4, 0.7), false, AccelBounds{});
    ASSERT_TRUE(uncut.Completed());
    ASSERT_TRUE(cut.Completed());
    EXPECT_EQ(cut.summary.cost, uncut.summary.cost);
    EXPECT_EQ(cut.summary.max_accel_mps2, uncut.summary.max_accel_mps2);
  }
}

TEST(SimulateClosedLoop, CutLoopsOfBothIntegratorsAgree) {
  // The cut makes F continuous but not smooth; both integrators still resolve J. Tolerance: ten
  // times the largest difference measured on these zones (8e-6 relative).
  constexpr double kRelative = 1e-4;
  HorizonOptions rk4;
  rk4.integrator = IntegratorKind::kRk4Fixed;
  const HorizonOptions dopri5;
  int compared = 0;
  for (std::uint64_t i = 0; i < 40; ++i) {
    const PlatoonState s = SampleBox(CrowdedBox(), 78, i);
    const RunResult a = SimulateClosedLoop({}, rk4, s, Gains(7, 0.3), false, AccelBounds{});
    const RunResult b = SimulateClosedLoop({}, dopri5, s, Gains(7, 0.3), false, AccelBounds{});
    if (!a.Completed() || !b.Completed()) continue;
    ++compared;
    EXPECT_NEAR(b.summary.cost, a.summary.cost, kRelative * a.summary.cost) << "zone " << i;
  }
  EXPECT_GE(compared, 5);
}


// A carried vehicle (CarriedVehicle, the comfort bound's) outside the platoon, or moved the
// wrong way, is refused; inside it, the extremes are F's own widened by the carried vehicle's
// moved F, with both integrators, and J is untouched.
TEST(SimulateClosedLoop, CarriesOneVehiclesBoundsOntoTheExtremesOrRefusesABadOne) {
  const ControllerParams p;
  PlatoonState s;
  s.position_m.resize(3);
  s.position_m << 0.0, -30.0, -60.0;
  s.speed_mps.resize(3);
  s.speed_mps << 28.0, 33.0, 27.0;
  const Eigen::VectorXd mu = Eigen::VectorXd::Constant(3, 0.4);
  for (const CarriedVehicle bad : {CarriedVehicle{3, 1.0, -1.0}, CarriedVehicle{1, -1.0, -1.0},
                                   CarriedVehicle{1, 1.0, 1.0}}) {
    const RunResult r = SimulateClosedLoop(p, {}, s, mu, false, {}, bad);
    EXPECT_EQ(r.status, RunStatus::kInvalidInput);
    EXPECT_NE(r.message.find("carried"), std::string::npos) << r.message;
  }
  for (const IntegratorKind kind : {IntegratorKind::kRk4Fixed, IntegratorKind::kDopri5}) {
    HorizonOptions h;
    h.integrator = kind;
    const RunResult plain = SimulateClosedLoop(p, h, s, mu, /*record_trajectory=*/true);
    const CarriedVehicle c{1, 1.5, -2.0};
    const RunResult carried = SimulateClosedLoop(p, h, s, mu, false, {}, c);
    ASSERT_TRUE(plain.Completed() && carried.Completed());
    EXPECT_EQ(carried.summary.cost, plain.summary.cost);
    const auto& a = plain.trajectory.accel_mps2;
    // The trajectory holds the dt grid; the extremes every observed point (kExtremeTolerance).
    constexpr double kExtremeTolerance = 1e-6;
    EXPECT_NEAR(carried.summary.max_accel_mps2,
                std::max(plain.summary.max_accel_mps2, a.col(1).maxCoeff() + c.up_mps2),
                kExtremeTolerance);
    EXPECT_NEAR(carried.summary.min_accel_mps2,
                std::min(plain.summary.min_accel_mps2, a.col(1).minCoeff() + c.down_mps2),
                kExtremeTolerance);
  }
}

}  // namespace
}  // namespace mergemu::model
