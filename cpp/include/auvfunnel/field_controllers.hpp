//! \file field_controllers.hpp
//! \brief The field's own controllers beside the NFRLC (docs/controllers.md): low-complexity
//! prescribed-performance control (LcPpcController), the derivative-feedback funnel controller
//! (FunnelDerivativeController) and nonlinear backstepping on the nominal vehicle model
//! (BacksteppingController). Each is a Controller of the digital loop (docs/spec.md §8): updated
//! every T_c, or every h where T_c = 0, its tau held in between and saturated by (3).
//!
//! All three act on the pose error e = q - q_d in the earth frame, per axis, and map an
//! earth-frame force u to the body frame by tau = J(q)^T u (backstepping writes tau directly).
//! The error rate e_dot = J(q) nu - q_d_dot comes from the measured body velocity or from the
//! high-gain observer (21)-(22) fed with e (VelocitySource).
#pragma once

#include <string>

#include "auvfunnel/controller.hpp"
#include "auvfunnel/observer.hpp"
#include "auvfunnel/vehicle.hpp"

namespace auvfunnel {

//! Where a field law takes the error rate e_dot from.
enum class VelocitySource {
  automatic,  //!< measured where the scenario measures nu (Scenario::measure_velocity), else
              //!< observer
  measured,   //!< e_dot = J(q) nu - q_d_dot from the measured nu (refused where it is not measured)
  observer    //!< e_dot ~ l2/k_o of the high-gain observer (21)-(22) fed with e (l1(0) = e(0))
};

//! "automatic", "measured", "observer".
const char* velocity_source_name(VelocitySource source);

//! The error-rate estimate shared by the field laws: the measurement, or the high-gain observer
//! k_o l1_dot = l2, k_o l2_dot = -lambda_1 l2 - l1 + e (Eq. (21)-(22) with e in place of epsilon),
//! advanced by one classical RK4 step of the period per update with e held (as the built-in laws
//! advance theirs, docs/spec.md §8), l1(0) = e(t_0), l2(0) = 0.
class ErrorRate {
 public:
  //! Chooses the source for the scenario (std::invalid_argument where `measured` is asked of a
  //! scenario that does not measure nu) and clears the observer.
  void reset(VelocitySource source, const ObserverParameters& observer, bool velocity_measured,
             const std::string& law);
  //! e_dot at the sample (the observer's estimate before it advances), then the observer
  //! advanced over measurement.period.
  Vector6 update(const Measurement& measurement, const Kinematics& kinematics, const Vector6& e);
  //! True when the estimate comes from the observer.
  bool uses_observer() const { return use_observer_; }
  //! The observer's states (zeros before the first update or with a measured velocity).
  const Vector6& l1() const { return l1_; }
  const Vector6& l2() const { return l2_; }

 private:
  HighGainObserver observer_;
  bool use_observer_ = false, started_ = false;
  Vector6 l1_ = Vector6::Zero(), l2_ = Vector6::Zero();
};

//! Gains of the low-complexity prescribed-performance controller (Bechlioulis & Rovithakis,
//! Automatica 50 (2014) 1217-1226, the Euler-Lagrange form of its Section 4): the scenario's
//! position funnel, a virtual velocity, and an exponential funnel on the velocity error.
struct LcPpcParameters {
  //! k_1 > 0 of the virtual velocity alpha = -k_1 o T(xi_1) [m/s, rad/s].
  Vector6 k_position = vector6(0.5, 0.5, 0.5, 0.5, 0.5, 0.5);
  //! k_2 > 0 of u = -k_2 o T(xi_2) [N, N m].
  Vector6 k_velocity = vector6(60.0, 60.0, 60.0, 20.0, 20.0, 20.0);
  //! rho_v(0) > rho_v(inf) of the velocity-error funnel; must exceed |e_v(0)| [m/s, rad/s].
  Vector6 velocity_funnel_initial = vector6(20.0, 20.0, 20.0, 10.0, 10.0, 10.0);
  //! rho_v(inf) > 0 [m/s, rad/s].
  Vector6 velocity_funnel_final = vector6(0.5, 0.5, 0.5, 0.5, 0.5, 0.5);
  //! l > 0, decay rate of rho_v(t) = (rho_v(0) - rho_v(inf)) exp(-l t) + rho_v(inf) [1/s].
  Vector6 velocity_funnel_rate = vector6(0.5, 0.5, 0.5, 0.5, 0.5, 0.5);
  //! Where e_dot comes from.
  VelocitySource velocity_source = VelocitySource::automatic;
  //! The observer of an estimated e_dot (k_o = 0.05 s, lambda_1 = 2: a double pole at -20 rad/s).
  ObserverParameters observer{0.05, 2.0};
  //! Throws std::invalid_argument naming the first invalid field and its value.
  void validate() const;
};

//! Low-complexity prescribed-performance control (Bechlioulis & Rovithakis 2014), per axis i:
//!   xi_1 = (e - c)/w with c = (eta_u + eta_l)/2, w = (eta_u - eta_l)/2 (the scenario's funnel
//!   eta_l < e < eta_u mapped onto (-1, 1)); T(xi) = ln((1 + xi)/(1 - xi));
//!   alpha = -k_1 T(xi_1) (the virtual error rate); e_v = e_dot - alpha;
//!   xi_2 = e_v / rho_v(t); u = -k_2 T(xi_2); tau = J(q)^T u.
//! No model, no approximator. The position funnel is enforced (a breach ends the run with
//! Status::funnel_breach); an e_v outside its funnel ends it with Status::controller_error.
class LcPpcController : public Controller {
 public:
  explicit LcPpcController(const LcPpcParameters& parameters = LcPpcParameters{});
  std::string name() const override { return "lc_ppc"; }
  bool enforces_funnel() const override { return true; }
  const LcPpcParameters& parameters() const { return parameters_; }
  void reset(const Scenario& scenario) override;
  Vector6 update(double t, const Measurement& measurement) override;
  //! The error rate in use (measured or observed).
  const ErrorRate& error_rate() const { return rate_; }

 private:
  LcPpcParameters parameters_;
  ErrorRate rate_;
};

//! Gains of the derivative-feedback funnel controller (Hackl, Hopfe, Ilchmann, Mueller, Trenn,
//! SIAM J. Control Optim. 51 (2013) 965-995): the scenario's position funnel and an exponential
//! funnel psi_1(t) on the rate of the centred error.
struct FunnelControlParameters {
  //! g_0 > 0, scaling of the proportional term g_0 k_0^2 e~ (1: the paper's law) [N/m, N m/rad].
  Vector6 gain_position = vector6(20.0, 20.0, 20.0, 20.0, 20.0, 20.0);
  //! g_1 > 0, scaling of the derivative term g_1 k_1 e~_dot (1: the paper's law) [N s/m, N m
  //! s/rad].
  Vector6 gain_rate = vector6(100.0, 100.0, 100.0, 20.0, 20.0, 20.0);
  //! psi_1(0) > psi_1(inf) of the derivative funnel; must exceed |e~_dot(0)| [m/s, rad/s].
  Vector6 rate_funnel_initial = vector6(20.0, 20.0, 20.0, 10.0, 10.0, 10.0);
  //! psi_1(inf) > 0 [m/s, rad/s].
  Vector6 rate_funnel_final = vector6(1.0, 1.0, 1.0, 1.0, 1.0, 1.0);
  //! Decay rate of psi_1(t) = (psi_1(0) - psi_1(inf)) exp(-r t) + psi_1(inf) [1/s].
  Vector6 rate_funnel_rate = vector6(0.5, 0.5, 0.5, 0.5, 0.5, 0.5);
  //! Where e_dot comes from.
  VelocitySource velocity_source = VelocitySource::automatic;
  //! The observer of an estimated e_dot.
  ObserverParameters observer{0.05, 2.0};
  //! Throws std::invalid_argument naming the first invalid field and its value.
  void validate() const;
};

//! The funnel controller for relative degree two (Hackl et al. 2013, u = -k_0^2 e - k_1 e_dot),
//! per axis i, on the error centred in the scenario's (possibly asymmetric) funnel:
//!   e~ = e - c, c = (eta_u + eta_l)/2, w = (eta_u - eta_l)/2, e~_dot = e_dot - c_dot;
//!   k_0 = 1/(1 - |e~|/w), k_1 = 1/(1 - |e~_dot|/psi_1(t));
//!   u = -g_0 k_0^2 e~ - g_1 k_1 e~_dot; tau = J(q)^T u.
//! The position funnel is enforced (Status::funnel_breach); e~_dot outside psi_1 ends the run
//! with Status::controller_error. The recorded gains k_0, k_1 are those of the last update.
class FunnelDerivativeController : public Controller {
 public:
  explicit FunnelDerivativeController(
      const FunnelControlParameters& parameters = FunnelControlParameters{});
  std::string name() const override { return "funnel"; }
  bool enforces_funnel() const override { return true; }
  const FunnelControlParameters& parameters() const { return parameters_; }
  void reset(const Scenario& scenario) override;
  Vector6 update(double t, const Measurement& measurement) override;
  //! k_0 and k_1 of the last update (ones before the first).
  const Vector6& k0() const { return k0_; }
  const Vector6& k1() const { return k1_; }
  const ErrorRate& error_rate() const { return rate_; }

 private:
  FunnelControlParameters parameters_;
  ErrorRate rate_;
  Vector6 k0_ = Vector6::Ones(), k1_ = Vector6::Ones();
};

//! Gains of nonlinear backstepping on the nominal model (Fossen, Handbook of Marine Craft
//! Hydrodynamics and Motion Control, 2011, Ch. 13.3, the MIMO backstepping design in the body
//! frame).
struct BacksteppingParameters {
  //! diag(Lambda) > 0 of the virtual rate q_r_dot = q_d_dot - Lambda e [1/s].
  Vector6 lambda_error = vector6(2.0, 2.0, 2.0, 3.0, 3.0, 3.0);
  //! diag(K_p) >= 0, the z_1 term -J^T K_p z_1 [N/m, N m/rad].
  Vector6 k_p = vector6(100.0, 100.0, 100.0, 50.0, 50.0, 50.0);
  //! diag(K_d) > 0, the z_2 term -K_d z_2 [N s/m, N m s/rad].
  Vector6 k_d = vector6(800.0, 800.0, 800.0, 200.0, 200.0, 200.0);
  //! Where e_dot (hence nu) comes from; with the observer nu = J(q)^{-1}(q_d_dot + e_dot_hat).
  VelocitySource velocity_source = VelocitySource::automatic;
  //! The observer of an estimated e_dot.
  ObserverParameters observer{0.05, 2.0};
  //! true: the model is the scenario's vehicle (Scenario::vehicle at reset()); false: `model`
  //! (e.g. the nominal vehicle of an uncertainty sweep whose scenarios are perturbed).
  bool model_from_scenario = true;
  //! The nominal model when model_from_scenario is false.
  VehicleParameters model;
  //! Throws std::invalid_argument naming the first invalid field and its value.
  void validate() const;
};

//! Nonlinear backstepping (Fossen 2011, Ch. 13.3), with the model's M, C(nu), D and g(q) and
//! without its unmodelled drag and the current:
//!   z_1 = e; q_r_dot = q_d_dot - Lambda z_1; nu_r = J^{-1} q_r_dot; z_2 = nu - nu_r;
//!   nu_r_dot = J^{-1}(q_d_ddot - Lambda e_dot - J_dot nu_r);
//!   tau = M nu_r_dot + C(nu) nu_r + D nu_r + g(q) - J^T K_p z_1 - K_d z_2,
//! J_dot = blkdiag(J_1 S(omega), dJ_2/dphi phi_dot + dJ_2/dtheta theta_dot). The funnel is
//! monitored, not enforced (the law knows no funnel).
class BacksteppingController : public Controller {
 public:
  explicit BacksteppingController(
      const BacksteppingParameters& parameters = BacksteppingParameters{});
  std::string name() const override { return "backstepping"; }
  const BacksteppingParameters& parameters() const { return parameters_; }
  void reset(const Scenario& scenario) override;
  Vector6 update(double t, const Measurement& measurement) override;
  const ErrorRate& error_rate() const { return rate_; }

 private:
  BacksteppingParameters parameters_;
  Vehicle model_;
  ErrorRate rate_;
};

//! J_dot(q, nu) nu_r: the time derivative of J(q) = blkdiag(J_1, J_2) along the motion with body
//! velocity nu, applied to nu_r (BacksteppingController), from the trig values and the
//! kinematics of q already computed for the update.
Vector6 kinematics_derivative_times(const Attitude& attitude, const Kinematics& kinematics,
                                    const Vector6& nu, const Vector6& nu_r);

}  // namespace auvfunnel
