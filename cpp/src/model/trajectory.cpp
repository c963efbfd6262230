#include "auvfunnel/trajectory.hpp"

#include <algorithm>

namespace auvfunnel {

void HelixTrajectory::validate() const {
  using namespace detail;
  require_finite("radius", radius);
  require_finite("angular_rate", angular_rate);
  require_finite("center", center);
  require_finite("climb_rate", climb_rate);
  require_finite("yaw_rate", yaw_rate);
  require_finite("yaw_0", yaw_0);
  require_finite("roll", roll);
  require_finite("pitch", pitch);
  if (std::cos(pitch) * std::cos(pitch) < 1e-12)
    fail("pitch", "must keep |cos(pitch)| >= 1e-6 (J2 is singular at +-90 deg)", pitch);
}

void HelixTrajectory::evaluate(double t, DesiredState& out) const {
  double s, c;
  sin_cos(angular_rate * t, s, c);
  const double w = angular_rate;
  out.pose << center.x() + radius * c, center.y() + radius * s, center.z() + climb_rate * t, roll,
      pitch, yaw_0 + yaw_rate * t;
  out.velocity << -radius * w * s, radius * w * c, climb_rate, 0.0, 0.0, yaw_rate;
  out.acceleration << -radius * w * w * c, -radius * w * w * s, 0.0, 0.0, 0.0, 0.0;
}

void ConstantTrajectory::validate() const { detail::require_finite("pose", pose); }

void ConstantTrajectory::evaluate(double, DesiredState& out) const {
  out.pose = pose;
  out.velocity.setZero();
  out.acceleration.setZero();
}

void SinusoidTrajectory::validate() const {
  using namespace detail;
  require_finite("offset", offset);
  require_finite("amplitude", amplitude);
  require_finite("frequency", frequency);
  require_finite("phase", phase);
}

void SinusoidTrajectory::evaluate(double t, DesiredState& out) const {
  for (int i = 0; i < 6; ++i) {
    const double arg = frequency(i) * t + phase(i);
    const double s = std::sin(arg), c = std::cos(arg);
    out.pose(i) = offset(i) + amplitude(i) * s;
    out.velocity(i) = amplitude(i) * frequency(i) * c;
    out.acceleration(i) = -amplitude(i) * frequency(i) * frequency(i) * s;
  }
}

TableTrajectory::TableTrajectory(std::vector<double> times, std::vector<Vector6> poses)
    : times_(std::move(times)), poses_(std::move(poses)) {
  validate();
  // Natural cubic spline moments: tridiagonal system solved by the Thomas algorithm.
  const std::size_t n = times_.size();
  second_derivatives_.assign(n, Vector6::Zero());
  if (n < 3) return;
  std::vector<double> diag(n, 0.0), upper(n, 0.0);
  std::vector<Vector6> rhs(n, Vector6::Zero());
  for (std::size_t k = 1; k + 1 < n; ++k) {
    const double h0 = times_[k] - times_[k - 1], h1 = times_[k + 1] - times_[k];
    const double lower = h0 / 6.0;
    double d = (h0 + h1) / 3.0;
    Vector6 r = (poses_[k + 1] - poses_[k]) / h1 - (poses_[k] - poses_[k - 1]) / h0;
    if (k > 1) {
      const double factor = lower / diag[k - 1];
      d -= factor * upper[k - 1];
      r -= factor * rhs[k - 1];
    }
    diag[k] = d;
    upper[k] = h1 / 6.0;
    rhs[k] = r;
  }
  for (std::size_t k = n - 2; k >= 1; --k) {
    Vector6 value = rhs[k];
    if (k + 2 < n) value -= upper[k] * second_derivatives_[k + 1];
    second_derivatives_[k] = value / diag[k];
    if (k == 1) break;
  }
}

void TableTrajectory::validate() const {
  using namespace detail;
  if (times_.size() < 2)
    fail("times", "must hold at least 2 samples (number of samples shown)", double(times_.size()));
  if (poses_.size() != times_.size())
    fail("poses",
         "must have one row per entry of times (" + std::to_string(times_.size()) +
             "; number of rows shown)",
         double(poses_.size()));
  for (std::size_t k = 0; k < times_.size(); ++k) {
    require_finite(element("times", int(k)), times_[k]);
    require_finite("poses[" + std::to_string(k) + "]", poses_[k]);
    if (k > 0 && !(times_[k] > times_[k - 1]))
      fail(element("times", int(k)),
           "must be strictly increasing (> " + format_number(times_[k - 1]) + ")", times_[k]);
  }
}

void TableTrajectory::evaluate(double t, DesiredState& out) const {
  const std::size_t n = times_.size();
  if (t <= times_.front() || t >= times_.back()) {
    // Linear extrapolation with the end slope of the spline (q_d'' = 0 there, C^2).
    const bool front = t <= times_.front();
    const std::size_t k = front ? 0 : n - 2;
    const double h = times_[k + 1] - times_[k];
    const Vector6 slope =
        (poses_[k + 1] - poses_[k]) / h -
        h / 6.0 * (2.0 * second_derivatives_[k] + second_derivatives_[k + 1]) +
        (front ? Vector6::Zero()
               : Vector6(h / 2.0 * (second_derivatives_[k] + second_derivatives_[k + 1])));
    const std::size_t anchor = front ? 0 : n - 1;
    out.pose = poses_[anchor] + slope * (t - times_[anchor]);
    out.velocity = slope;
    out.acceleration.setZero();
    return;
  }
  const std::size_t k =
      std::size_t(std::upper_bound(times_.begin(), times_.end(), t) - times_.begin()) - 1;
  const double h = times_[k + 1] - times_[k];
  const double a = (times_[k + 1] - t) / h, b = (t - times_[k]) / h;
  const Vector6& m0 = second_derivatives_[k];
  const Vector6& m1 = second_derivatives_[k + 1];
  const Vector6& y0 = poses_[k];
  const Vector6& y1 = poses_[k + 1];
  out.pose = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * (h * h / 6.0);
  out.velocity = (y1 - y0) / h + ((1.0 - 3.0 * a * a) * m0 + (3.0 * b * b - 1.0) * m1) * (h / 6.0);
  out.acceleration = a * m0 + b * m1;
}

void evaluate_trajectory(const TrajectoryVariant& trajectory, double t, DesiredState& out) {
  std::visit([&](const auto& tr) { tr.evaluate(t, out); }, trajectory);
}

void validate_trajectory(const TrajectoryVariant& trajectory) {
  std::visit([](const auto& tr) { tr.validate(); }, trajectory);
}

}  // namespace auvfunnel
