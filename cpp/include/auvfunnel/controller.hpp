//! \file controller.hpp
//! \brief The NFRLC control law (29)-(35) and its baselines (docs/spec.md §4): PPC-MNN (the NFRLC
//! with the critic removed, standing for the paper's [6]), NPPOFC (PPC-MNN without the performance
//! transformation) and a saturated PD on the observer's rate estimate. One class, one set of
//! shared equations: the baselines switch terms off, they do not copy the law.
#pragma once

#include <memory>
#include <string>

#include "auvfunnel/controller_gains.hpp"
#include "auvfunnel/internal/law.hpp"
#include "auvfunnel/internal/stage_signals.hpp"
#include "auvfunnel/state_layout.hpp"
#include "auvfunnel/trajectory.hpp"
#include "auvfunnel/vehicle.hpp"

namespace auvfunnel {

//! Every quantity of one evaluation of a built-in law (at one RK4 stage, or one control update).
using StageSignals = internal::StageSignalsT<double>;

// Deprecated spellings of what moved to namespace internal (not part of the API); they go in
// the next release.
template <typename T>
using LawConstantsT [[deprecated("not part of the API: auvfunnel::internal::LawConstantsT")]] =
    internal::LawConstantsT<T>;
using LawFlags [[deprecated("not part of the API: auvfunnel::internal::LawFlags")]] =
    internal::LawFlags;
template <typename T>
using StageSignalsT [[deprecated("use auvfunnel::StageSignals")]] = internal::StageSignalsT<T>;

struct Scenario;  // closed_loop.hpp

//! What a controller sees at one sample time t_k of the digital loop (and what a user
//! controller is given at every call): the measured pose, the reference and the funnel.
struct Measurement {
  double t = 0.0;       //!< sample time t_k [s]
  double period = 0.0;  //!< control period T_c of the loop (dt where the scenario has 0) [s]
  //! The measured pose: the plant's pose at t_k - measurement_delay (the pose at t = 0 before
  //! that), with the scenario's measurement noise [m, rad].
  Vector6 q = Vector6::Zero();
  //! True when the scenario measures the body velocity (Scenario::measure_velocity).
  bool has_velocity = false;
  //! The measured body velocity nu at t_k - measurement_delay; zeros unless has_velocity
  //! [m/s, rad/s].
  Vector6 nu = Vector6::Zero();
  DesiredState desired;  //!< q_d, q_d_dot, q_d_ddot at t_k
  FunnelState funnel;    //!< eta_lower, eta_upper and their derivatives at t_k
  //! tau_s applied over the previous period (zeros at the first sample) [N, N m].
  Vector6 tau_applied_previous = Vector6::Zero();
};

//! One control law behind one interface: reset from the scenario, then tau (6 generalized
//! forces in the body frame [N, N m], before the actuator saturation (3)) from a measurement,
//! with the controller's own internal states. Built-in laws derive from BuiltinController;
//! users derive from Controller (in C++ or, through the bindings, in Python).
class Controller {
 public:
  virtual ~Controller() = default;
  //! A name for results and tables.
  virtual std::string name() const { return "custom"; }
  //! Called once before a run (ClosedLoop construction): set the internal states for it.
  virtual void reset(const Scenario& scenario) = 0;
  //! tau_k at the sample time t = measurement.t; held (zero-order hold) until the next sample.
  //! Throw (any std::exception) to end the run with Status::controller_error.
  virtual Vector6 update(double t, const Measurement& measurement) = 0;
  //! True when a funnel breach must stop the run (Status::funnel_breach); false: a breach is
  //! reported in the metrics and the run goes on (as for NPPOFC).
  virtual bool enforces_funnel() const { return false; }
};

//! The controller of a loop driven from outside, e.g. by a learning agent through
//! ClosedLoop::start_external() and apply(): its update() is never called by such a loop.
class ExternalController : public Controller {
 public:
  explicit ExternalController(std::string name = "external") : name_(std::move(name)) {}
  std::string name() const override { return name_; }
  void reset(const Scenario&) override {}
  Vector6 update(double, const Measurement&) override {
    throw std::logic_error("ExternalController: the loop is driven by ClosedLoop::apply()");
  }

 private:
  std::string name_;
};

//! A built-in law: its states (l1, l2, W, V, F, p_hat) are blocks of the closed-loop state, so
//! that the continuous mode (docs/spec.md §3) integrates them with the plant in one ODE, evaluating
//! the law at every RK4 stage. In the digital mode (Scenario::control_period > 0) the same law
//! advances its own copy of those blocks once per period: one classical RK4 step of T_c of the
//! controller's ODE with the measurement (pose, reference, funnel, tau_prev) held, tau_k taken
//! from its first stage.
class BuiltinController : public Controller {
 public:
  ControllerKind kind() const { return kind_; }
  std::string name() const override { return controller_name(kind_); }
  //! The gains in use (those of the scenario given to reset(); Scenario 1 before that).
  const ControllerGains& gains() const { return gains_; }
  //! The gains in the form of the generic evaluation (and the switches of the law).
  const internal::LawConstantsT<double>& law_constants() const { return law_; }
  const internal::LawFlags& law_flags() const { return flags_; }
  //! Sets the gains from scenario.gains and the digital-mode state from its initial error.
  void reset(const Scenario& scenario) override;
  //! Digital mode: tau_k, advancing the controller states by one RK4 step of measurement.period.
  //! Throws std::runtime_error on a breach of an enforced funnel or a singular measured pose.
  Vector6 update(double t, const Measurement& measurement) override;

  //! Sets the gains (validated) and rebuilds the components.
  virtual void configure(const ControllerGains& gains);
  //! Writes the controller block (l1, l2, W, V, F, p_hat) of the initial state for the
  //! initial error e0 (l1 = eps(0) or e(0), l2 = 0, W = V = F = 0, p_hat = p0).
  virtual void initial_state(const Vector6& e0, const FunnelState& funnel0,
                             StateVector& s) const = 0;
  //! Evaluates the control law at state s, with the signals already in `out` (t, desired,
  //! funnel, q_measured, disturbance) and the kinematics of q_measured. Writes every other
  //! field of `out` and the controller block of ds (observer, adaptive laws). Returns false when
  //! the enforced funnel is breached (out.breach_axis >= 0; ds is then not written).
  //! With a stage form (the continuous RK4 step, internal), V_hat is taken from its weights
  //! instead of s, the V block of ds is not written, and its input_signal receives h with
  //! V_dot = x_hat h^T - input_weight_leak() V.
  virtual bool evaluate(const StateVector& s, const Kinematics& kinematics, const Vector6& tau_prev,
                        const Vehicle& vehicle, StageSignals& out, StateVector& ds,
                        const internal::StageForm* stage_form = nullptr) const = 0;
  //! The leakage rate lambda of V_dot = x h^T - lambda V (delta_v gamma_v; 0 for pd).
  virtual double input_weight_leak() const = 0;

  //! Digital mode, one period: tau_k into out.tau (and every stage-1 signal into `out`) from
  //! the measurement held over the period, then the controller states advanced by one RK4 step
  //! of measurement.period. nu_true only feeds the diagnostic observer_error. False on a breach
  //! of an enforced funnel (nothing advanced). The measured attitude must not be singular.
  bool advance(const Measurement& measurement, const Vector6& nu_true, StageSignals& out);
  //! The digital-mode controller states (the blocks after layout::nu of a StateVector).
  const StateVector& controller_state() const { return state_; }

 protected:
  explicit BuiltinController(ControllerKind kind);
  //! l1 (given), l2 = 0, W = V = F = 0, p_hat = p0: the initial controller blocks (docs/spec.md
  //! §2).
  void write_initial_blocks(const Vector6& l1, StateVector& s) const;
  ControllerGains gains_;
  ControllerKind kind_;
  internal::LawConstantsT<double> law_;  //!< gains_ in the generic evaluation's form
  internal::LawFlags flags_;

 private:
  Vehicle vehicle_;
  StateVector state_, k1_, k2_, k3_, k4_, tmp_;
  StageSignals scratch_, scratch_out_;
  Vector6 tau_prev_ = Vector6::Zero();
};

//! The NFRLC family, one set of shared equations (funnel and transform (8)-(12), observer
//! (21)-(22), actor (18), critic (25)-(29), control law (30)-(31), adaptive laws (32)-(35)):
//! the baselines switch terms off, they do not copy the law.
class FunnelController : public BuiltinController {
 public:
  //! kind: nfrlc, ppc_mnn or nppofc (std::invalid_argument otherwise).
  explicit FunnelController(ControllerKind kind);
  //! True when the funnel is enforced (a breach stops the run): nfrlc and ppc_mnn.
  bool enforces_funnel() const override {
    return kind_ == ControllerKind::nfrlc || kind_ == ControllerKind::ppc_mnn;
  }
  void initial_state(const Vector6& e0, const FunnelState& funnel0, StateVector& s) const override;
  bool evaluate(const StateVector& s, const Kinematics& kinematics, const Vector6& tau_prev,
                const Vehicle& vehicle, StageSignals& out, StateVector& ds,
                const internal::StageForm* stage_form = nullptr) const override;
  double input_weight_leak() const override { return law_.v_leak; }
};

//! The paper's NFRLC, Eq. (30)-(35).
class NfrlcController : public FunnelController {
 public:
  NfrlcController() : FunnelController(ControllerKind::nfrlc) {}
};
//! PPC-MNN (docs/spec.md §4, the paper's [6]): the NFRLC without critic.
class PpcMnnController : public FunnelController {
 public:
  PpcMnnController() : FunnelController(ControllerKind::ppc_mnn) {}
};
//! NPPOFC (docs/spec.md §4): PPC-MNN with epsilon := e; funnels monitored, not enforced.
class NppofcController : public FunnelController {
 public:
  NppofcController() : FunnelController(ControllerKind::nppofc) {}
};

//! The saturated PD floor on the observer's rate estimate: tau = J^T(-K_P e - K_D l2/k_o),
//! the HGO (21)-(22) fed with e; no adaptation (its W, V, F, p_hat blocks stay at 0, p0).
class PdController : public BuiltinController {
 public:
  PdController();
  void initial_state(const Vector6& e0, const FunnelState& funnel0, StateVector& s) const override;
  bool evaluate(const StateVector& s, const Kinematics& kinematics, const Vector6& tau_prev,
                const Vehicle& vehicle, StageSignals& out, StateVector& ds,
                const internal::StageForm* stage_form = nullptr) const override;
  double input_weight_leak() const override { return 0.0; }
};

//! A new built-in controller of that kind (Scenario 1 gains until reset()).
std::shared_ptr<BuiltinController> make_controller(ControllerKind kind);

}  // namespace auvfunnel
