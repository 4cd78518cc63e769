#include "dopri5.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "mergemu/model/force_terms.hpp"
#include "mergemu/model/settled.hpp"

namespace mergemu::model::detail {
namespace {

// Dormand & Prince (1980), RK5(4)7M; the 7th stage is the derivative at the new point (FSAL).
constexpr double kA21 = 1.0 / 5;
constexpr double kA31 = 3.0 / 40, kA32 = 9.0 / 40;
constexpr double kA41 = 44.0 / 45, kA42 = -56.0 / 15, kA43 = 32.0 / 9;
constexpr double kA51 = 19372.0 / 6561, kA52 = -25360.0 / 2187, kA53 = 64448.0 / 6561,
                 kA54 = -212.0 / 729;
constexpr double kA61 = 9017.0 / 3168, kA62 = -355.0 / 33, kA63 = 46732.0 / 5247, kA64 = 49.0 / 176,
                 kA65 = -5103.0 / 18656;
constexpr double kB1 = 35.0 / 384, kB3 = 500.0 / 1113, kB4 = 125.0 / 192, kB5 = -2187.0 / 6784,
                 kB6 = 11.0 / 84;
// Fifth- minus fourth-order weights: the local error estimate.
constexpr double kE1 = kB1 - 5179.0 / 57600, kE3 = kB3 - 7571.0 / 16695, kE4 = kB4 - 393.0 / 640,
                 kE5 = kB5 + 92097.0 / 339200, kE6 = kB6 - 187.0 / 2100, kE7 = -1.0 / 40;

// Step-size control (Hairer, Norsett, Wanner, II.4): safety factor and growth limits.
constexpr double kSafety = 0.9, kShrinkLimit = 0.2, kGrowLimit = 5.0;

// Interior samples per step where a bound check looks between the step's ends.
constexpr int kPeakSamples = 8;
// How close to the extremes so far a sampled value must come to be looked at more closely.
constexpr double kPeakMargin_mps2 = 1e-2;

// Weights w_j(theta) of the continuous extension y(t0 + theta h) = y0 + h sum_j w_j k_j
// (Hairer et al. II.6; the same polynomials as Boost.Odeint's dopri5 calc_state).
struct DenseWeights {
  double w1, w3, w4, w5, w6, w7;
};

DenseWeights DenseAt(double theta) {
  const double x1 = 5.0 * (2558722523.0 - 31403016.0 * theta) / 11282082432.0;
  const double x3 = 100.0 * (882725551.0 - 15701508.0 * theta) / 32700410799.0;
  const double x4 = 25.0 * (443332067.0 - 31403016.0 * theta) / 1880347072.0;
  const double x5 = 32805.0 * (23143187.0 - 3489224.0 * theta) / 199316789632.0;
  const double x6 = 55.0 * (29972135.0 - 7076736.0 * theta) / 822651844.0;
  const double x7 = 10.0 * (7414447.0 - 829305.0 * theta) / 29380423.0;
  const double tm1 = theta - 1.0;
  const double t2 = theta * theta;
  const double a = t2 * (3.0 - 2.0 * theta);
  const double b = t2 * tm1;
  const double c = t2 * tm1 * tm1;
  const double d = theta * tm1 * tm1;
  return {a * kB1 - c * x1 + d, a * kB3 + c * x3, a * kB4 - c * x4,
          a * kB5 + c * x5,     a * kB6 - c * x6, b + c * x7};
}

class Dopri5 {
 public:
  Dopri5(const ControllerParams& p, const HorizonOptions& horizon, const PlatoonState& initial,
         const Eigen::VectorXd& mu, bool record, RunResult& result,
         const Dopri5Tolerance& tolerance, const Dopri5Cutoff& cutoff,
         const std::optional<AccelBounds>& cut, const CarriedVehicle& carried)
      : p_(p),
        terms_(p),
        cut_(cut),
        carried_(carried),
        horizon_(horizon),
        mu_(mu),
        record_(record),
        result_(result),
        per_position_(1.0 / tolerance.position_m),
        per_speed_(1.0 / tolerance.speed_mps),
        cutoff_(cutoff) {
    if (cut_) terms_.SetCut(cut_->min_mps2, cut_->max_mps2);
    n_ = static_cast<int>(initial.position_m.size());
    m_ = 2 * n_;
    buffer_.assign(static_cast<std::size_t>(m_) * 11 + static_cast<std::size_t>(n_) * 2, 0.0);
    double* next = buffer_.data();
    auto take = [&next, this] {
      double* b = next;
      next += m_;
      return b;
    };
    y_ = take();
    ynew_ = take();
    ytmp_ = take();
    dense_ = take();
    for (double*& k : k_) k = take();
    peak_a_ = next;
    std::copy_n(initial.position_m.data(), n_, y_);
    std::copy_n(initial.speed_mps.data(), n_, y_ + n_);
    j_[0] = Deriv(y_, k_[0]);
    Observe(y_);
    ObserveAccel(k_[0] + n_);  // t = 0 is a grid point.
    grid_steps_ =
        std::max(1L, static_cast<long>(std::ceil(horizon.horizon_s / horizon.time_step_s - 1e-9)));
  }

  void Run();

 private:
  // k = (v, F) at y = (x, v); returns sum_i F_i^2.
  double Deriv(const double* y, double* k) const {
    std::copy_n(y + n_, n_, k);
    return terms_.Accelerations(n_, y, y + n_, mu_.data(), k + n_);
  }
  template <int N>
  bool TryStepSized(double h);
  bool TryStep(double h);
  [[nodiscard]] double ErrorNorm(double h) const;
  [[nodiscard]] bool InOmega(const double* y) const;
  void Accept(double t0, double h);
  void Observe(const double* y);
  void ObserveAccel(const double* a);
  void DenseState(double h, double theta, double* out) const;
  void ForceAt(double h, double theta);
  void CheckInteriorPeaks(double t0, double h);
  [[nodiscard]] bool NearExtremes() const;
  [[nodiscard]] double PeakTheta(const double* f, double sign) const;
  [[nodiscard]] long LastGridIndexAtOrBefore(double t) const;
  [[nodiscard]] double GridTime(long g) const;
  void ForceAtGrid(double t0, double h, long g);
  void RecordUpTo(double t0, double h);
  void RecordRow(double time_s, const double* y, const double* a);
  bool TrySettle(double t);
  [[nodiscard]] bool PastCutoff() const;
  // F_i as the extremes count it: moved for the carried vehicle (CarriedVehicle).
  [[nodiscard]] double Up(int i, double f) const {
    return i == carried_.index ? f + carried_.up_mps2 : f;
  }
  [[nodiscard]] double Down(int i, double f) const {
    return i == carried_.index ? f + carried_.down_mps2 : f;
  }
  void Finish(double t);

  const ControllerParams& p_;
  ForceTerms terms_;
  std::optional<AccelBounds> cut_;
  CarriedVehicle carried_;
  const HorizonOptions& horizon_;
  const Eigen::VectorXd& mu_;
  bool record_;
  RunResult& result_;
  double per_position_, per_speed_;  // 1 / tolerance.
  Dopri5Cutoff cutoff_;
  int n_{0}, m_{0};
  std::vector<double> buffer_;
  double *y_{}, *ynew_{}, *ytmp_{}, *dense_{}, *peak_a_{};
  std::array<double*, 7> k_{};
  std::array<double, 7> j_{};  // sum_i F_i^2 at each stage.
  double cost_{0.0};
  double max_a_{-std::numeric_limits<double>::infinity()};
  double min_a_{std::numeric_limits<double>::infinity()};
  double max_v_{-std::numeric_limits<double>::infinity()};
  double min_v_{std::numeric_limits<double>::infinity()};
  double min_s_{std::numeric_limits<double>::infinity()};
  long accepted_{0}, rejected_{0};
  double settled_at_{-1.0};  // Time the closed form took over; < 0 while integrating.
  long row_{0};              // Next trajectory row to fill.
  long grid_steps_{0};       // Intervals of the time_step_s grid over [0, T].
  long next_grid_{1};        // First grid point not yet behind the integration.
  std::vector<double> samples_;
};

// N > 0: the platoon size known at compile time (the loops unroll and vectorise); 0: n_.
template <int N>
bool Dopri5::TryStepSized(double h) {
  const int n = N > 0 ? N : n_;
  const int m = 2 * n;
  const double* __restrict y = y_;
  double* __restrict s = ytmp_;
  double* __restrict out = ynew_;
  const double* __restrict k1 = k_[0];
  double* __restrict k2 = k_[1];
  double* __restrict k3 = k_[2];
  double* __restrict k4 = k_[3];
  double* __restrict k5 = k_[4];
  double* __restrict k6 = k_[5];
  const double* mu = mu_.data();
  // k = (v, F) at the stage state s; returns sum_i F_i^2.
  auto deriv = [&](const double* __restrict state, double* __restrict k) {
    for (int i = 0; i < n; ++i) k[i] = state[n + i];
    return terms_.Accelerations(n, state, state + n, mu, k + n);
  };
  for (int c = 0; c < m; ++c) s[c] = y[c] + h * kA21 * k1[c];
  j_[1] = deriv(s, k2);
  for (int c = 0; c < m; ++c) s[c] = y[c] + h * (kA31 * k1[c] + kA32 * k2[c]);
  j_[2] = deriv(s, k3);
  for (int c = 0; c < m; ++c) s[c] = y[c] + h * (kA41 * k1[c] + kA42 * k2[c] + kA43 * k3[c]);
  j_[3] = deriv(s, k4);
  for (int c = 0; c < m; ++c) {
    s[c] = y[c] + h * (kA51 * k1[c] + kA52 * k2[c] + kA53 * k3[c] + kA54 * k4[c]);
  }
  j_[4] = deriv(s, k5);
  for (int c = 0; c < m; ++c) {
    s[c] = y[c] + h * (kA61 * k1[c] + kA62 * k2[c] + kA63 * k3[c] + kA64 * k4[c] + kA65 * k5[c]);
  }
  j_[5] = deriv(s, k6);
  for (int c = 0; c < m; ++c) {
    out[c] = y[c] + h * (kB1 * k1[c] + kB3 * k3[c] + kB4 * k4[c] + kB5 * k5[c] + kB6 * k6[c]);
  }
  // A stage that crossed s <= L gave a non-finite force; it shows in the stage sums.
  if (!std::isfinite(j_[1] + j_[2] + j_[3] + j_[4] + j_[5])) return false;
  if (!InOmega(out)) return false;
  j_[6] = deriv(out, k_[6]);
  return std::isfinite(j_[6]);
}

bool Dopri5::TryStep(double h) { return n_ == 7 ? TryStepSized<7>(h) : TryStepSized<0>(h); }

bool Dopri5::InOmega(const double* y) const {
  for (int c = 0; c < m_; ++c) {
    if (!std::isfinite(y[c])) return false;
  }
  for (int i = 0; i < n_; ++i) {
    if (y[n_ + i] < 0.0 || y[n_ + i] > p_.max_speed_mps) return false;
  }
  for (int i = 1; i < n_; ++i) {
    if (!(y[i - 1] - y[i] > p_.min_spacing_m)) return false;
  }
  return true;
}

double Dopri5::ErrorNorm(double h) const {
  const auto& k = k_;
  double worst_x = 0.0, worst_v = 0.0;
  for (int c = 0; c < n_; ++c) {
    worst_x = std::max(worst_x, std::abs(kE1 * k[0][c] + kE3 * k[2][c] + kE4 * k[3][c] +
                                         kE5 * k[4][c] + kE6 * k[5][c] + kE7 * k[6][c]));
  }
  for (int c = n_; c < m_; ++c) {
    worst_v = std::max(worst_v, std::abs(kE1 * k[0][c] + kE3 * k[2][c] + kE4 * k[3][c] +
                                         kE5 * k[4][c] + kE6 * k[5][c] + kE7 * k[6][c]));
  }
  return h * std::max(worst_x * per_position_, worst_v * per_speed_);
}

void Dopri5::Observe(const double* y) {
  for (int i = 0; i < n_; ++i) {
    max_v_ = std::max(max_v_, y[n_ + i]);
    min_v_ = std::min(min_v_, y[n_ + i]);
  }
  for (int i = 1; i < n_; ++i) min_s_ = std::min(min_s_, y[i - 1] - y[i]);
}

void Dopri5::ObserveAccel(const double* a) {
  for (int i = 0; i < n_; ++i) {
    max_a_ = std::max(max_a_, Up(i, a[i]));
    min_a_ = std::min(min_a_, Down(i, a[i]));
  }
}

void Dopri5::DenseState(double h, double theta, double* out) const {
  const DenseWeights w = DenseAt(theta);
  const auto& k = k_;
  for (int c = 0; c < m_; ++c) {
    out[c] = y_[c] + h * (w.w1 * k[0][c] + w.w3 * k[2][c] + w.w4 * k[3][c] + w.w5 * k[4][c] +
                          w.w6 * k[5][c] + w.w7 * k[6][c]);
  }
}

// F at the continuous extension's state into peak_a_: the controller's own value at a state on
// the trajectory (to the integration tolerance), not an extrapolation of the stages.
void Dopri5::ForceAt(double h, double theta) {
  DenseState(h, theta, dense_);
  terms_.Accelerations(n_, dense_, dense_ + n_, mu_.data(), peak_a_);
}

void Dopri5::Run() {
  const double T = horizon_.horizon_s;
  const double h_min = std::ldexp(horizon_.time_step_s, -horizon_.max_step_halvings);
  if (record_) {
    Trajectory& tr = result_.trajectory;
    tr.time_s.resize(static_cast<std::size_t>(grid_steps_ + 1));
    tr.position_m.resize(grid_steps_ + 1, n_);
    tr.speed_mps.resize(grid_steps_ + 1, n_);
    tr.accel_mps2.resize(grid_steps_ + 1, n_);
    RecordRow(0.0, y_, k_[0] + n_);
  }
  result_.status = RunStatus::kCompleted;
  double t = 0.0;
  double h = std::min(horizon_.time_step_s, T);
  double grow = kGrowLimit;
  while (!PastCutoff() && !TrySettle(t)) {
    // A step that would leave less than 1 % of itself before T is stretched to end there.
    const bool last = t + 1.01 * h >= T;
    const double step = last ? T - t : h;
    if (!TryStep(step)) {
      h = 0.5 * step;
      grow = 1.0;
    } else if (const double err = ErrorNorm(step); err > 1.0) {
      h = step * std::max(kShrinkLimit, kSafety * std::pow(err, -0.2));
      grow = 1.0;
    } else {
      Accept(t, step);
      t = last ? T : t + step;
      if (last) break;
      const double factor = err > 0.0 ? kSafety * std::pow(err, -0.2) : grow;
      h = step * std::clamp(factor, kShrinkLimit, grow);
      grow = kGrowLimit;
      continue;
    }
    ++rejected_;
    if (h < h_min) {
      result_.status = RunStatus::kLeftStateSpace;
      std::ostringstream out;
      out << "the step from t = " << t << " s could not be kept inside the state space "
          << "(spacings > L, speeds in [0, v_max]) with steps down to " << h_min << " s";
      result_.message = out.str();
      break;
    }
  }
  Finish(t);
}

void Dopri5::Accept(double t0, double h) {
  cost_ += h * (kB1 * j_[0] + kB3 * j_[2] + kB4 * j_[3] + kB5 * j_[4] + kB6 * j_[5]);
  if (record_) {
    RecordUpTo(t0, h);
  } else {
    CheckInteriorPeaks(t0, h);
  }
  std::swap(y_, ynew_);
  std::swap(k_[0], k_[6]);
  j_[0] = j_[6];
  Observe(y_);
  ++accepted_;
}

// The bounds concern the global extremes of F on the time_step_s grid, as the reference checks
// them (between two grid points a sharp peak can exceed both; the reference does not see that
// either). Between the step's ends F is sampled by the stages (at 0, 1/5, 3/10, 4/5, 8/9, 1 of
// the step); only where a vehicle's stage values come within their own spread (plus 0.01 m/s^2)
// of the extremes seen so far can a grid point in this step hold a new extreme. Then F is
// evaluated at the step's grid points along the continuous extension: all of them when there
// are few, else the ones around each peak located by kPeakSamples samples and a parabola.
void Dopri5::CheckInteriorPeaks(double t0, double h) {
  const long first = next_grid_;
  const long last = LastGridIndexAtOrBefore(t0 + h);
  next_grid_ = last + 1;
  if (last < first || !NearExtremes()) return;
  if (last - first < 12) {
    for (long g = first; g <= last; ++g) ForceAtGrid(t0, h, g);
    return;
  }
  // samples[j * n + i]: F_i at theta = j / kPeakSamples.
  std::vector<double>& samples = samples_;
  samples.resize(static_cast<std::size_t>((kPeakSamples + 1) * n_));
  std::copy_n(k_[0] + n_, n_, samples.data());
  std::copy_n(k_[6] + n_, n_, samples.data() + kPeakSamples * n_);
  for (int j = 1; j < kPeakSamples; ++j) {
    ForceAt(h, static_cast<double>(j) / kPeakSamples);
    std::copy_n(peak_a_, n_, samples.data() + j * n_);
  }
  // The grid points around each sampled peak that could beat the extremes so far, once each.
  const double dt = horizon_.time_step_s;
  std::array<long, 8> done{};
  std::size_t done_count = 0;
  auto visit = [&](long g) {
    if (g < first || g > last) return;
    for (std::size_t q = 0; q < done_count; ++q) {
      if (done[q] == g) return;
    }
    if (done_count < done.size()) done[done_count++] = g;
    ForceAtGrid(t0, h, g);
  };
  for (int i = 0; i < n_; ++i) {
    for (const double sign : {1.0, -1.0}) {
      const double extreme = sign > 0.0 ? max_a_ : min_a_;
      double best = -std::numeric_limits<double>::infinity();
      for (int j = 0; j <= kPeakSamples; ++j) best = std::max(best, sign * samples[j * n_ + i]);
      // The carried vehicle's samples, moved as its extremes are (CarriedVehicle).
      best += sign * (sign > 0.0 ? Up(i, 0.0) : Down(i, 0.0));
      if (best < sign * extreme - kPeakMargin_mps2) continue;
      const double theta = PeakTheta(samples.data() + i, sign);
      const auto centre = static_cast<long>(std::floor((t0 + theta * h) / dt));
      for (long g = centre - 1; g <= centre + 2; ++g) visit(g);
    }
  }
}

bool Dopri5::NearExtremes() const {
  for (int i = 0; i < n_; ++i) {
    double hi = -std::numeric_limits<double>::infinity();
    double lo = std::numeric_limits<double>::infinity();
    for (const double* k : k_) {
      hi = std::max(hi, k[n_ + i]);
      lo = std::min(lo, k[n_ + i]);
    }
    const double margin = kPeakMargin_mps2 + (hi - lo);
    if (Up(i, hi) > max_a_ - margin || Down(i, lo) < min_a_ + margin) return true;
  }
  return false;
}

// Where sign * F_i peaks in the step, from its samples (stride n): the best sample, moved to the
// vertex of the parabola through it and its neighbours when it is interior.
double Dopri5::PeakTheta(const double* f, double sign) const {
  int best = 0;
  for (int j = 1; j <= kPeakSamples; ++j) {
    if (sign * f[j * n_] > sign * f[best * n_]) best = j;
  }
  double shift = 0.0;
  if (best > 0 && best < kPeakSamples) {
    const double fl = f[(best - 1) * n_], fc = f[best * n_], fr = f[(best + 1) * n_];
    const double curvature = fl - 2.0 * fc + fr;
    if (curvature != 0.0) shift = std::clamp(0.5 * (fl - fr) / curvature, -1.0, 1.0);
  }
  return (best + shift) / kPeakSamples;
}

long Dopri5::LastGridIndexAtOrBefore(double t) const {
  if (t >= horizon_.horizon_s) return grid_steps_;
  return std::min(grid_steps_, static_cast<long>(std::floor(t / horizon_.time_step_s + 1e-9)));
}

double Dopri5::GridTime(long g) const {
  return g >= grid_steps_ ? horizon_.horizon_s : static_cast<double>(g) * horizon_.time_step_s;
}

void Dopri5::ForceAtGrid(double t0, double h, long g) {
  ForceAt(h, std::clamp((GridTime(g) - t0) / h, 0.0, 1.0));
  ObserveAccel(peak_a_);
}

void Dopri5::RecordRow(double time_s, const double* y, const double* a) {
  Trajectory& tr = result_.trajectory;
  tr.time_s[static_cast<std::size_t>(row_)] = time_s;
  for (int i = 0; i < n_; ++i) {
    tr.position_m(row_, i) = y[i];
    tr.speed_mps(row_, i) = y[n_ + i];
    tr.accel_mps2(row_, i) = a[i];
  }
  ObserveAccel(a);
  ++row_;
}

// The trajectory rows on the time_step_s grid that fall in (t0, t0 + h], from the continuous
// extension (the step's own end point where a grid time meets it).
void Dopri5::RecordUpTo(double t0, double h) {
  const long last = LastGridIndexAtOrBefore(t0 + h);
  for (; row_ <= last; ++next_grid_) {
    const double theta = (GridTime(row_) - t0) / h;
    if (theta >= 1.0 - 1e-12) {
      RecordRow(GridTime(row_), ynew_, k_[6] + n_);
    } else {
      DenseState(h, theta, dense_);
      terms_.Accelerations(n_, dense_, dense_ + n_, mu_.data(), peak_a_);
      RecordRow(GridTime(row_), dense_, peak_a_);
    }
  }
}

// Once every spacing stays >= lambda until T, the rest follows in closed form (settled.hpp).
// Each |F_i| then decays monotonically, so the grid's extremes over the rest lie at its first
// grid point and at T.
bool Dopri5::TrySettle(double t) {
  const double T = horizon_.horizon_s;
  if (t >= T) return false;
  for (int i = 1; i < n_; ++i) {
    if (!(y_[i - 1] - y_[i] >= terms_.interaction_range_m())) return false;
  }
  // The closed form is the uncut law's; as each |F_i| only decays from here, it is the cut
  // loop's too once every F_i lies strictly inside the cut.
  if (cut_) {
    for (int i = 0; i < n_; ++i) {
      const double f = k_[0][n_ + i];
      if (!(f > cut_->min_mps2 && f < cut_->max_mps2)) return false;
    }
  }
  const Eigen::Map<const Eigen::VectorXd> x(y_, n_), v(y_ + n_, n_);
  const SettledTail tail = SettledTailFrom(p_, x, v, mu_, T - t);
  if (!tail.applies) return false;
  cost_ += tail.cost;
  max_v_ = std::max(max_v_, tail.max_speed_mps);
  min_v_ = std::min(min_v_, tail.min_speed_mps);
  min_s_ = std::min(min_s_, tail.min_spacing_m);
  Eigen::VectorXd xs(n_), vs(n_), as(n_), y(m_);
  if (record_) {
    const double dt = horizon_.time_step_s;
    SettledGrid grid(p_, x, v, mu_, static_cast<double>(row_) * dt - t, dt);
    for (; row_ <= grid_steps_; ++next_grid_) {
      if (row_ < grid_steps_) {
        grid.Next(xs, vs, as);
      } else {  // T itself, which need not lie on the grid.
        SettledStateAt(p_, x, v, mu_, GridTime(row_) - t, xs, vs, as);
      }
      y << xs, vs;
      RecordRow(GridTime(row_), y.data(), as.data());
    }
  } else if (next_grid_ <= grid_steps_) {
    for (const long g : {next_grid_, grid_steps_}) {
      SettledStateAt(p_, x, v, mu_, GridTime(g) - t, xs, vs, as);
      ObserveAccel(as.data());
    }
  }
  settled_at_ = t;
  return true;
}

bool Dopri5::PastCutoff() const {
  if (cost_ > cutoff_.cost) return true;  // J only grows: the run cannot come back under it.
  if (!(cutoff_.violation_mps2 < std::numeric_limits<double>::infinity())) return false;
  const double violation =
      std::max(0.0, max_a_ - cutoff_.max_mps2) + std::max(0.0, cutoff_.min_mps2 - min_a_);
  return violation > cutoff_.violation_mps2;
}

void Dopri5::Finish(double t) {
  RunSummary& s = result_.summary;
  const bool settled = settled_at_ >= 0.0;
  s.cost = cost_;
  s.max_accel_mps2 = max_a_;
  s.min_accel_mps2 = min_a_;
  s.min_spacing_m = min_s_;
  s.min_speed_mps = min_v_;
  s.max_speed_mps = max_v_;
  s.steps = accepted_;
  s.extra_steps = rejected_;
  s.reached_time_s = settled ? horizon_.horizon_s : t;
  if (record_ && row_ < grid_steps_ + 1) {
    Trajectory& tr = result_.trajectory;
    tr.time_s.resize(static_cast<std::size_t>(row_));
    tr.position_m.conservativeResize(row_, n_);
    tr.speed_mps.conservativeResize(row_, n_);
    tr.accel_mps2.conservativeResize(row_, n_);
  }
}

}  // namespace

void SimulateDopri5(const ControllerParams& p, const HorizonOptions& horizon,
                    const PlatoonState& initial, const Eigen::VectorXd& mu, bool record_trajectory,
                    RunResult& result, const Dopri5Tolerance& tolerance,
                    const Dopri5Cutoff& cutoff, const std::optional<AccelBounds>& command_cut,
                    const CarriedVehicle& carried) {
  Dopri5 run(p, horizon, initial, mu, record_trajectory, result, tolerance, cutoff, command_cut,
             carried);
  run.Run();
}

}  // namespace mergemu::model::detail
