// The field's controllers (docs/controllers.md; field_controllers.hpp gives each law).
#include "auvfunnel/field_controllers.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>
#include <string>

#include "auvfunnel/closed_loop.hpp"

namespace auvfunnel {

namespace {

// ln((1 + xi)/(1 - xi)), |xi| < 1: the transformation of prescribed-performance control.
double transform(double xi) { return std::log((1.0 + xi) / (1.0 - xi)); }

// rho(t) = (rho_0 - rho_inf) exp(-l t) + rho_inf and its derivative.
double exponential_funnel(double initial, double final_value, double rate, double t) {
  return (initial - final_value) * std::exp(-rate * t) + final_value;
}

const char* kAxes[6] = {"x", "y", "z", "phi", "theta", "psi"};

[[noreturn]] void left_funnel(const std::string& law, const char* what, int axis, double t,
                              double value, double bound, const char* parameter) {
  throw std::runtime_error(law + ": " + what + " of axis " + kAxes[axis] + " (" +
                           detail::format_number(value) + ") left its funnel (+-" +
                           detail::format_number(bound) + ") at t = " + detail::format_number(t) +
                           " s; widen " + parameter + " or raise the gains");
}

void require_funnel(const std::string& prefix, const Vector6& initial, const Vector6& final_value,
                    const Vector6& rate) {
  detail::require_positive(prefix + "_final", final_value);
  detail::require_positive(prefix + "_rate", rate);
  detail::require_finite(prefix + "_initial", initial);
  for (int i = 0; i < 6; ++i)
    if (!(initial(i) >= final_value(i)))
      detail::fail(detail::element(prefix + "_initial", i),
                   "must be >= " + prefix + "_final[" + std::to_string(i) + "] (" +
                       detail::format_number(final_value(i)) + ")",
                   initial(i));
}

void require_source(const std::string& field, VelocitySource source) {
  if (int(source) < int(VelocitySource::automatic) || int(source) > int(VelocitySource::observer))
    detail::fail(field, "must be a VelocitySource (automatic, measured or observer)", int(source));
}

// The attitude and kinematics of the measured pose, computed once per update (the trig values
// serve J, J^{-1} and, for backstepping, J_dot); a singular attitude ends the run
// (controller_error).
struct MeasuredKinematics {
  Attitude attitude;
  Kinematics kinematics;
};
MeasuredKinematics measured_kinematics(const std::string& law, const Measurement& m) {
  MeasuredKinematics out;
  out.attitude.set(m.q);
  if (out.attitude.singular())
    throw std::runtime_error(law +
                             ": the measured attitude is singular (|cos theta| < 1e-6) at t = " +
                             detail::format_number(m.t) + " s");
  out.kinematics.set(out.attitude);
  return out;
}

}  // namespace

const char* velocity_source_name(VelocitySource source) {
  switch (source) {
    case VelocitySource::automatic:
      return "automatic";
    case VelocitySource::measured:
      return "measured";
    case VelocitySource::observer:
      return "observer";
  }
  return "automatic";
}

// ---------------------------------------------------------------------------------------------
// ErrorRate

void ErrorRate::reset(VelocitySource source, const ObserverParameters& observer,
                      bool velocity_measured, const std::string& law) {
  observer.validate();
  if (source == VelocitySource::measured && !velocity_measured)
    throw std::invalid_argument(law +
                                ": velocity_source is 'measured' but the scenario does not measure "
                                "the velocity; set Scenario.measure_velocity = True or use "
                                "velocity_source 'observer' (or 'automatic')");
  observer_ = HighGainObserver(observer);
  use_observer_ = source == VelocitySource::observer ||
                  (source == VelocitySource::automatic && !velocity_measured);
  started_ = false;
  l1_.setZero();
  l2_.setZero();
}

Vector6 ErrorRate::update(const Measurement& m, const Kinematics& kinematics, const Vector6& e) {
  if (!use_observer_) {
    if (!m.has_velocity)
      throw std::runtime_error("the measurement carries no velocity (Scenario.measure_velocity)");
    return kinematics.apply(m.nu) - m.desired.velocity;
  }
  if (!started_) {
    l1_ = e;
    l2_.setZero();
    started_ = true;
  }
  const Vector6 rate = observer_.rate_estimate(l2_);
  // one classical RK4 step of the period with e held (docs/spec.md §8)
  const double h = m.period;
  Vector6 a1, b1, a2, b2, a3, b3, a4, b4;
  observer_.derivative(l1_, l2_, e, a1, b1);
  observer_.derivative(l1_ + 0.5 * h * a1, l2_ + 0.5 * h * b1, e, a2, b2);
  observer_.derivative(l1_ + 0.5 * h * a2, l2_ + 0.5 * h * b2, e, a3, b3);
  observer_.derivative(l1_ + h * a3, l2_ + h * b3, e, a4, b4);
  l1_ += (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
  l2_ += (h / 6.0) * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
  return rate;
}

// ---------------------------------------------------------------------------------------------
// Low-complexity prescribed-performance control

void LcPpcParameters::validate() const {
  detail::require_positive("k_position", k_position);
  detail::require_positive("k_velocity", k_velocity);
  require_funnel("velocity_funnel", velocity_funnel_initial, velocity_funnel_final,
                 velocity_funnel_rate);
  require_source("velocity_source", velocity_source);
  observer.validate();
}

LcPpcController::LcPpcController(const LcPpcParameters& parameters) : parameters_(parameters) {
  parameters_.validate();
}

void LcPpcController::reset(const Scenario& scenario) {
  parameters_.validate();
  rate_.reset(parameters_.velocity_source, parameters_.observer, scenario.measure_velocity,
              "lc_ppc");
}

Vector6 LcPpcController::update(double t, const Measurement& m) {
  const Kinematics kinematics = measured_kinematics("lc_ppc", m).kinematics;
  const Vector6 e = m.q - m.desired.pose;
  const Vector6 e_dot = rate_.update(m, kinematics, e);
  const LcPpcParameters& p = parameters_;
  Vector6 u;
  for (int i = 0; i < 6; ++i) {
    const double centre = 0.5 * (m.funnel.upper(i) + m.funnel.lower(i));
    const double width = 0.5 * (m.funnel.upper(i) - m.funnel.lower(i));
    const double xi_1 = (e(i) - centre) / width;
    if (!(std::abs(xi_1) < 1.0))
      left_funnel("lc_ppc", "the error", i, t, e(i) - centre, width, "the scenario's funnel");
    const double alpha = -p.k_position(i) * transform(xi_1);
    const double rho = exponential_funnel(p.velocity_funnel_initial(i), p.velocity_funnel_final(i),
                                          p.velocity_funnel_rate(i), m.t);
    const double xi_2 = (e_dot(i) - alpha) / rho;
    if (!(std::abs(xi_2) < 1.0))
      left_funnel("lc_ppc", "the velocity error e_dot - alpha", i, t, e_dot(i) - alpha, rho,
                  "velocity_funnel_initial/final");
    u(i) = -p.k_velocity(i) * transform(xi_2);
  }
  return kinematics.apply_transpose(u);
}

// ---------------------------------------------------------------------------------------------
// Funnel control with derivative feedback

void FunnelControlParameters::validate() const {
  detail::require_positive("gain_position", gain_position);
  detail::require_positive("gain_rate", gain_rate);
  require_funnel("rate_funnel", rate_funnel_initial, rate_funnel_final, rate_funnel_rate);
  require_source("velocity_source", velocity_source);
  observer.validate();
}

FunnelDerivativeController::FunnelDerivativeController(const FunnelControlParameters& parameters)
    : parameters_(parameters) {
  parameters_.validate();
}

void FunnelDerivativeController::reset(const Scenario& scenario) {
  parameters_.validate();
  rate_.reset(parameters_.velocity_source, parameters_.observer, scenario.measure_velocity,
              "funnel");
  k0_.setOnes();
  k1_.setOnes();
}

Vector6 FunnelDerivativeController::update(double t, const Measurement& m) {
  const Kinematics kinematics = measured_kinematics("funnel", m).kinematics;
  const Vector6 e = m.q - m.desired.pose;
  const Vector6 e_dot = rate_.update(m, kinematics, e);
  const FunnelControlParameters& p = parameters_;
  Vector6 u;
  for (int i = 0; i < 6; ++i) {
    const double centre = 0.5 * (m.funnel.upper(i) + m.funnel.lower(i));
    const double centre_dot = 0.5 * (m.funnel.upper_dot(i) + m.funnel.lower_dot(i));
    const double width = 0.5 * (m.funnel.upper(i) - m.funnel.lower(i));
    const double centred = e(i) - centre, centred_dot = e_dot(i) - centre_dot;
    if (!(std::abs(centred) < width))
      left_funnel("funnel", "the error", i, t, centred, width, "the scenario's funnel");
    const double psi = exponential_funnel(p.rate_funnel_initial(i), p.rate_funnel_final(i),
                                          p.rate_funnel_rate(i), m.t);
    if (!(std::abs(centred_dot) < psi))
      left_funnel("funnel", "the error rate", i, t, centred_dot, psi, "rate_funnel_initial/final");
    k0_(i) = 1.0 / (1.0 - std::abs(centred) / width);
    k1_(i) = 1.0 / (1.0 - std::abs(centred_dot) / psi);
    u(i) = -p.gain_position(i) * k0_(i) * k0_(i) * centred - p.gain_rate(i) * k1_(i) * centred_dot;
  }
  return kinematics.apply_transpose(u);
}

// ---------------------------------------------------------------------------------------------
// Backstepping on the nominal model

void BacksteppingParameters::validate() const {
  detail::require_positive("lambda_error", lambda_error);
  detail::require_nonnegative("k_p", k_p);
  detail::require_positive("k_d", k_d);
  require_source("velocity_source", velocity_source);
  observer.validate();
  if (!model_from_scenario) model.validate();
}

BacksteppingController::BacksteppingController(const BacksteppingParameters& parameters)
    : parameters_(parameters) {
  parameters_.validate();
}

void BacksteppingController::reset(const Scenario& scenario) {
  parameters_.validate();
  model_ = Vehicle(parameters_.model_from_scenario ? scenario.vehicle : parameters_.model);
  rate_.reset(parameters_.velocity_source, parameters_.observer, scenario.measure_velocity,
              "backstepping");
}

Vector6 kinematics_derivative_times(const Attitude& a, const Kinematics& k, const Vector6& nu,
                                    const Vector6& nu_r) {
  // J_1_dot = J_1 S(omega), omega the body rates nu(3..5)
  const Vector3 omega = nu.tail<3>();
  const Vector3 v_r = nu_r.head<3>(), omega_r = nu_r.tail<3>();
  Vector6 out;
  out.head<3>() = k.rotation * omega.cross(v_r);
  // J_2_dot = dJ_2/dphi phi_dot + dJ_2/dtheta theta_dot, (phi_dot, theta_dot, psi_dot) = J_2 omega
  const double sp = a.sin_phi, cp = a.cos_phi, st = a.sin_theta, ct = a.cos_theta;
  const Vector3 euler_dot = k.euler_rate * omega;
  const double tt = st / ct, sec2 = 1.0 / (ct * ct);
  Matrix3 d_phi, d_theta;
  d_phi << 0.0, cp * tt, -sp * tt, 0.0, -sp, -cp, 0.0, cp / ct, -sp / ct;
  d_theta << 0.0, sp * sec2, cp * sec2, 0.0, 0.0, 0.0, 0.0, sp * st * sec2, cp * st * sec2;
  out.tail<3>() = (euler_dot(0) * d_phi + euler_dot(1) * d_theta) * omega_r;
  return out;
}

Vector6 BacksteppingController::update(double, const Measurement& m) {
  const MeasuredKinematics measured = measured_kinematics("backstepping", m);
  const Kinematics& kinematics = measured.kinematics;
  const Vector6 e = m.q - m.desired.pose;
  const Vector6 e_dot = rate_.update(m, kinematics, e);
  const BacksteppingParameters& p = parameters_;
  // nu: measured, or from the estimated error rate
  const Vector6 nu =
      rate_.uses_observer() ? kinematics.apply_inverse(m.desired.velocity + e_dot) : Vector6(m.nu);
  const Vector6 nu_r =
      kinematics.apply_inverse(m.desired.velocity - p.lambda_error.cwiseProduct(e));
  const Vector6 q_r_ddot = m.desired.acceleration - p.lambda_error.cwiseProduct(e_dot);
  const Vector6 nu_r_dot = kinematics.apply_inverse(
      q_r_ddot - kinematics_derivative_times(measured.attitude, kinematics, nu, nu_r));
  const Vector6 z_2 = nu - nu_r;
  const Matrix6& inertia = model_.parameters().inertia;
  return inertia * nu_r_dot + coriolis_matrix(inertia, nu) * nu_r +
         model_.parameters().linear_damping * nu_r + model_.restoring(m.q) -
         kinematics.apply_transpose(p.k_p.cwiseProduct(e)) - p.k_d.cwiseProduct(z_2);
}

}  // namespace auvfunnel
