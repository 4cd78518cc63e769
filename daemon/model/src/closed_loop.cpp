#include "mergemu/model/closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "dopri5.hpp"
#include "mergemu/model/controller.hpp"

namespace mergemu::model {

StateProblem CheckState(const ControllerParams& p, const PlatoonState& state) {
  const Eigen::Index n = state.position_m.size();
  if (n == 0) return {"positions", -1, 0.0, "at least one vehicle"};
  if (state.speed_mps.size() != n) {
    return {"speeds", -1, static_cast<double>(state.speed_mps.size()),
            "as many speeds as positions (" + std::to_string(n) + ")"};
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!std::isfinite(state.position_m(i))) {
      return {"positions", static_cast<int>(i), state.position_m(i), "a finite number"};
    }
    if (!std::isfinite(state.speed_mps(i))) {
      return {"speeds", static_cast<int>(i), state.speed_mps(i), "a finite number"};
    }
  }
  for (Eigen::Index i = 1; i < n; ++i) {
    const double s = state.position_m(i - 1) - state.position_m(i);
    if (!(s > p.min_spacing_m)) {
      std::ostringstream out;
      out.precision(10);
      out << "a spacing to the vehicle ahead > L = " << p.min_spacing_m
          << " m (leader first, positions decreasing); the spacing is " << s << " m";
      return {"positions", static_cast<int>(i), state.position_m(i), out.str()};
    }
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    const double v = state.speed_mps(i);
    if (v < 0.0 || v > p.max_speed_mps) {
      std::ostringstream out;
      out.precision(10);
      out << "a speed in [0, v_max = " << p.max_speed_mps << "] m/s";
      return {"speeds", static_cast<int>(i), v, out.str()};
    }
  }
  return {};
}

namespace {

// RK4 on y = (x, v), y' = (v, F(x, v)), with the workspace allocated once per run so the
// inner loop does not allocate.
class Integrator {
 public:
  Integrator(const ControllerParams& p, const Eigen::VectorXd& mu, int max_halvings,
             CostRule cost_rule, const PlatoonState& initial,
             const std::optional<AccelBounds>& cut, const CarriedVehicle& carried)
      : p_(p),
        mu_(mu),
        cut_(cut),
        carried_(carried),
        max_halvings_(max_halvings),
        cost_rule_(cost_rule),
        x_(initial.position_m),
        v_(initial.speed_mps) {
    const Eigen::Index n = x_.size();
    for (Eigen::VectorXd* w :
         {&a_, &x2_, &v2_, &a2_, &x3_, &v3_, &a3_, &x4_, &v4_, &a4_, &xn_, &vn_, &an_}) {
      w->resize(n);
    }
    Forces(x_, v_, a_);
    Observe(x_, v_, a_);
  }

  // Advances by h, splitting the step while its result would leave Omega.
  bool Advance(double h, int depth) {
    if (TryStep(h)) {
      Accept(h);
      return true;
    }
    if (depth >= max_halvings_) return false;
    ++extra_steps_;
    return Advance(0.5 * h, depth + 1) && Advance(0.5 * h, depth + 1);
  }

  const Eigen::VectorXd& position() const { return x_; }
  const Eigen::VectorXd& speed() const { return v_; }
  const Eigen::VectorXd& accel() const { return a_; }

  void Fill(RunSummary& s) const {
    s.cost = cost_;
    s.max_accel_mps2 = max_a_;
    s.min_accel_mps2 = min_a_;
    s.min_spacing_m = min_s_;
    s.min_speed_mps = min_v_;
    s.max_speed_mps = max_v_;
    s.extra_steps = extra_steps_;
  }

 private:
  // F, cut where the loop cuts it; a non-finite F (a gap at or below L) is kept, so the step
  // that produced it is still refused.
  void Forces(const Eigen::VectorXd& x, const Eigen::VectorXd& v, Eigen::VectorXd& a) const {
    PlatoonAccelerations(p_, x, v, mu_, a);
    if (!cut_) return;
    for (Eigen::Index i = 0; i < a.size(); ++i) {
      if (std::isfinite(a(i))) a(i) = std::clamp(a(i), cut_->min_mps2, cut_->max_mps2);
    }
  }

  bool TryStep(double h) {
    const double hh = 0.5 * h;
    x2_ = x_ + hh * v_;
    v2_ = v_ + hh * a_;
    Forces(x2_, v2_, a2_);
    x3_ = x_ + hh * v2_;
    v3_ = v_ + hh * a2_;
    Forces(x3_, v3_, a3_);
    x4_ = x_ + h * v3_;
    v4_ = v_ + h * a3_;
    Forces(x4_, v4_, a4_);
    const double h6 = h / 6.0;
    xn_ = x_ + h6 * (v_ + 2.0 * v2_ + 2.0 * v3_ + v4_);
    vn_ = v_ + h6 * (a_ + 2.0 * a2_ + 2.0 * a3_ + a4_);
    // A stage that crossed s <= L produced a non-finite force, which propagates to vn_.
    if (!xn_.allFinite() || !vn_.allFinite()) return false;
    if (vn_.minCoeff() < 0.0 || vn_.maxCoeff() > p_.max_speed_mps) return false;
    const Eigen::Index n = xn_.size();
    for (Eigen::Index i = 1; i < n; ++i) {
      if (!(xn_(i - 1) - xn_(i) > p_.min_spacing_m)) return false;
    }
    Forces(xn_, vn_, an_);
    return an_.allFinite();
  }

  void Accept(double h) {
    if (cost_rule_ == CostRule::kRk4) {
      cost_ += h / 6.0 *
               (a_.squaredNorm() + 2.0 * a2_.squaredNorm() + 2.0 * a3_.squaredNorm() +
                a4_.squaredNorm());
    } else {
      cost_ += 0.5 * h * (a_.squaredNorm() + an_.squaredNorm());
    }
    x_.swap(xn_);
    v_.swap(vn_);
    a_.swap(an_);
    Observe(x_, v_, a_);
  }

  void Observe(const Eigen::VectorXd& x, const Eigen::VectorXd& v, const Eigen::VectorXd& a) {
    max_a_ = std::max(max_a_, a.maxCoeff());
    min_a_ = std::min(min_a_, a.minCoeff());
    if (carried_.index >= 0) {  // up >= 0 >= down: the carried value is the one that can win.
      max_a_ = std::max(max_a_, a(carried_.index) + carried_.up_mps2);
      min_a_ = std::min(min_a_, a(carried_.index) + carried_.down_mps2);
    }
    max_v_ = std::max(max_v_, v.maxCoeff());
    min_v_ = std::min(min_v_, v.minCoeff());
    for (Eigen::Index i = 1; i < x.size(); ++i) min_s_ = std::min(min_s_, x(i - 1) - x(i));
  }

  const ControllerParams& p_;
  const Eigen::VectorXd& mu_;
  std::optional<AccelBounds> cut_;
  CarriedVehicle carried_;
  int max_halvings_;
  CostRule cost_rule_;
  Eigen::VectorXd x_, v_, a_;
  Eigen::VectorXd x2_, v2_, a2_, x3_, v3_, a3_, x4_, v4_, a4_, xn_, vn_, an_;
  double cost_{0.0};
  double max_a_{-std::numeric_limits<double>::infinity()};
  double min_a_{std::numeric_limits<double>::infinity()};
  double max_v_{-std::numeric_limits<double>::infinity()};
  double min_v_{std::numeric_limits<double>::infinity()};
  double min_s_{std::numeric_limits<double>::infinity()};
  long extra_steps_{0};
};

void Record(Trajectory& t, long row, double time_s, const Integrator& in) {
  t.time_s[static_cast<std::size_t>(row)] = time_s;
  t.position_m.row(row) = in.position().transpose();
  t.speed_mps.row(row) = in.speed().transpose();
  t.accel_mps2.row(row) = in.accel().transpose();
}

}  // namespace

CarriedVehicle CarriedOf(const AccelBounds& bounds) {
  if (!bounds.HasComfort()) return {};
  const long c = bounds.comfort_vehicle;
  return {bounds.comfort_vehicle, bounds.max_mps2 - bounds.MaxFor(c),
          bounds.min_mps2 - bounds.MinFor(c)};
}

RunResult SimulateClosedLoop(const ControllerParams& p, const HorizonOptions& horizon,
                             const PlatoonState& initial, const Eigen::VectorXd& mu,
                             bool record_trajectory,
                             const std::optional<AccelBounds>& command_cut,
                             const CarriedVehicle& carried) {
  RunResult result;
  if (const StateProblem problem = CheckState(p, initial); !problem.Ok()) {
    std::ostringstream out;
    out << problem.field;
    if (problem.index >= 0) out << "[" << problem.index << "]";
    out << " = " << problem.value << ": expected " << problem.expected;
    result.message = out.str();
    return result;
  }
  const Eigen::Index n = initial.position_m.size();
  if (mu.size() != n || !mu.allFinite() || mu.minCoeff() <= 0.0) {
    result.message = "mu: expected " + std::to_string(n) + " finite gains > 0";
    return result;
  }
  if (carried.index >= n || carried.index < -1 || !(carried.up_mps2 >= 0.0) ||
      !(carried.down_mps2 <= 0.0)) {
    result.message = "carried: expected a vehicle index below " + std::to_string(n) +
                     " (or -1) with up_mps2 >= 0 >= down_mps2";
    return result;
  }

  if (horizon.integrator == IntegratorKind::kDopri5) {
    detail::SimulateDopri5(p, horizon, initial, mu, record_trajectory, result, {}, {},
                           command_cut, carried);
    return result;
  }
  // The last step is shortened when T is not a multiple of dt, so the run ends at T exactly.
  const double dt = horizon.time_step_s;
  const long steps = std::max(1L, static_cast<long>(std::ceil(horizon.horizon_s / dt - 1e-9)));
  Integrator integrator(p, mu, horizon.max_step_halvings, horizon.cost_rule, initial,
                        command_cut, carried);
  if (record_trajectory) {
    Trajectory& t = result.trajectory;
    t.time_s.resize(static_cast<std::size_t>(steps + 1));
    t.position_m.resize(steps + 1, n);
    t.speed_mps.resize(steps + 1, n);
    t.accel_mps2.resize(steps + 1, n);
    Record(t, 0, 0.0, integrator);
  }

  result.status = RunStatus::kCompleted;
  double time_s = 0.0;
  for (long k = 1; k <= steps; ++k) {
    const double t_next = (k == steps) ? horizon.horizon_s : static_cast<double>(k) * dt;
    if (!integrator.Advance(t_next - time_s, 0)) {
      result.status = RunStatus::kLeftStateSpace;
      std::ostringstream out;
      out << "the step from t = " << time_s << " s could not be kept inside the state space "
          << "(spacings > L, speeds in [0, v_max]) with " << horizon.max_step_halvings
          << " halvings";
      result.message = out.str();
      if (record_trajectory) {
        Trajectory& t = result.trajectory;
        t.time_s.resize(static_cast<std::size_t>(k));
        t.position_m.conservativeResize(k, n);
        t.speed_mps.conservativeResize(k, n);
        t.accel_mps2.conservativeResize(k, n);
      }
      break;
    }
    time_s = t_next;
    result.summary.steps = k;
    if (record_trajectory) Record(result.trajectory, k, time_s, integrator);
  }
  integrator.Fill(result.summary);
  result.summary.reached_time_s = time_s;
  return result;
}

}  // namespace mergemu::model
