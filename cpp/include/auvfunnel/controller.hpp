//! \file controller.hpp
//! \brief The NFRLC control law (29)-(35) and its baselines (SPEC 4): PPC-MNN (the NFRLC with
//! the critic removed, standing for the paper's [6]), NPPOFC (PPC-MNN without the performance
//! transformation) and a saturated PD on the observer's rate estimate. One class, one set of
//! shared equations: the baselines switch terms off, they do not copy the law.
#pragma once

#include <memory>
#include <string>

#include "auvfunnel/actor_network.hpp"
#include "auvfunnel/critic_network.hpp"
#include "auvfunnel/funnel.hpp"
#include "auvfunnel/observer.hpp"
#include "auvfunnel/trajectory.hpp"
#include "auvfunnel/vehicle.hpp"

namespace auvfunnel {

//! Which controller closes the loop.
enum class ControllerKind {
  nfrlc,    //!< the paper's neuro-fuzzy actor-critic controller, Eq. (30)-(35)
  ppc_mnn,  //!< NFRLC without critic: F_hat = 0, S_x = eps_f_hat, rho_1..3 = 0 (paper's [6])
  nppofc,   //!< PPC-MNN with epsilon := e (T = 1, Psi = 0): funnels recorded, not enforced
  pd        //!< tau = J^T(-K_P e - K_D l2/k_o), no adaptation: a classical floor
};

//! Name used in Python and files ("nfrlc", "ppc_mnn", "nppofc", "pd").
const char* controller_name(ControllerKind kind);
//! Inverse of controller_name; throws std::invalid_argument listing the valid names.
ControllerKind controller_from_name(const std::string& name);

//! Gains of the control law (30)-(31) and of the robust bound (35). Diagonal matrices are given
//! by their diagonals. Defaults: the paper's Scenario 1.
struct NfrlcParameters {
  Vector6 lambda_epsilon = Vector6::Ones();  //!< diag(Lambda) > 0 of (15) [-]
  Vector6 k_p = 8.0 * Vector6::Ones();       //!< diag(K_p) > 0 of (30) [-]
  Vector4 k_robust = 1.5 * Vector4::Ones();  //!< k_1..k_4 >= 0 of (30) [-]
  Vector6 c_r = 0.5 * Vector6::Ones();       //!< c_ir > 0 of H = diag(tanh(eps_f/c_r)) [-]
  Vector6 q_gain = vector6(0.2, 0.2, 0.2, 2.0, 2.0, 2.0);  //!< diag(Q) > 0 of (35) [-]
  Vector6 theta = vector6(0.3, 0.15, 1.0, 0.1, 0.1, 0.1);  //!< diag(Theta) >= 0 of (35) [-]
  Vector6 p0 = 1.7 * Vector6::Ones();                      //!< p^0 = p_hat(0) of (35) [-]
  // Ablation switches (docs/chatter.md); every default is the paper's law.
  //! true: S_x = eps_f_hat + 0.5 ||eps_f_hat|| F_hat^T sigma_f of (29) drives the adaptive laws
  //! (32)-(33); false: S_x = eps_f_hat there (the critic leaves the actor's laws, as in PPC-MNN;
  //! F_hat still adapts by (34)) [-]
  bool critic_in_reinforcement = true;
  //! true: hbar of (30) has k_1 rho_1 + k_2 rho_2 + k_3 rho_3 of (31) (the critic's terms);
  //! false: only k_4 rho_4 (rho_1..3 still computed and recorded) [-]
  bool critic_in_control = true;
  //! true: hbar of (30) has -H p_hat; false: that term is dropped (p_hat still adapts by (35)) [-]
  bool h_term = true;
  //! Factor of each of the 79 entries of x_hat (SPEC 2 order, see auvfunnel.chatter.input_scale):
  //! the actor (18), critic (25), robust terms (31) and law (33) see input_scale o x_hat [-]
  NetworkInput input_scale = NetworkInput::Ones();
  //! false: tau_prev in x_hat is the commanded tau (SPEC 2); true: its saturation tau_s of (3)
  //! (the applied tau) [-]
  bool tau_prev_applied = false;
  //! Throws std::invalid_argument naming the first invalid field and its value.
  void validate() const;
};

//! Gains of the PD floor: tau = J^T(-pd_kp o e - pd_kd o l2/k_o).
struct PdParameters {
  Vector6 pd_kp = vector6(100.0, 100.0, 100.0, 50.0, 50.0, 50.0);  //!< [N/m, N m/rad]
  Vector6 pd_kd = vector6(300.0, 300.0, 300.0, 60.0, 60.0, 60.0);  //!< [N s/m, N m s/rad]
  void validate() const;
};

//! Every gain of every controller, grouped by component.
struct ControllerGains {
  FunnelParameters funnel;
  ObserverParameters observer;
  ActorParameters actor;
  CriticParameters critic;
  NfrlcParameters nfrlc;
  PdParameters pd;
  //! Throws std::invalid_argument naming the first invalid field and its value.
  void validate() const;
  //! The paper's gains for Scenario 1 or 2 (Section IV, SPEC 2).
  static ControllerGains paper(int scenario);
};

//! The constants of the built-in laws in the form the generic (double or batched) evaluation
//! uses: the gains of ControllerGains and the derived constants of the components.
template <typename T>
struct LawConstantsT {
  Vector6T<T> lambda_epsilon, k_p, c_r, q_gain, theta, p0;                 //!< NfrlcParameters
  Vector4T<T> k_robust;                                                    //!< k_1..k_4
  NetworkInputT<T> input_scale;                                            //!< factors of x_hat
  T k_o = T(1.0), inverse_k_o = T(1.0), lambda_1 = T(1.0);                 //!< observer (21)-(22)
  T gamma_w = T(0.0), w_leak = T(0.0), gamma_v = T(0.0), v_leak = T(0.0);  //!< (32)-(33)
  //! Critic (25), (34): logits c_j + sum * m_j / sigma^2 of the lower and upper memberships.
  Vector6T<T> linear_lower, linear_upper, constant_lower, constant_upper;
  T gamma_f = T(0.0), f_leak = T(0.0);
  Vector6T<T> pd_kp, pd_kd;  //!< PdParameters
};

//! The switches of the built-in laws (the same for every case of a batch).
struct LawFlags {
  ControllerKind kind = ControllerKind::nfrlc;
  bool critic_in_reinforcement = true, critic_in_control = true, h_term = true,
       tau_prev_applied = false, firing_error_only = false, input_scaled = false;
  bool operator==(const LawFlags& o) const {
    return kind == o.kind && critic_in_reinforcement == o.critic_in_reinforcement &&
           critic_in_control == o.critic_in_control && h_term == o.h_term &&
           tau_prev_applied == o.tau_prev_applied && firing_error_only == o.firing_error_only &&
           input_scaled == o.input_scaled;
  }
};

//! The law constants and switches of gains for a controller kind.
void law_constants(ControllerKind kind, const ControllerGains& gains, LawConstantsT<double>& c,
                   LawFlags& flags);

//! Offsets of the blocks of the closed-loop state s (SPEC 3).
namespace layout {
constexpr int q = 0, nu = 6, l1 = 12, l2 = 18, W = 24, V = W + (kHidden + 1) * kAxes,
              F = V + kInputs * kHidden, p_hat = F + 2 * kRules * kAxes, size = p_hat + 6;
static_assert(size == 618, "SPEC 3: the closed-loop state has 618 numbers");
}  // namespace layout
using StateVector = Eigen::Matrix<double, layout::size, 1>;

//! Every quantity of one evaluation of the controller at one RK4 stage.
template <typename T>
struct StageSignalsT {
  T t = T(0.0);
  DesiredStateT<T> desired;        //!< q_d, q_d_dot, q_d_ddot
  FunnelStateT<T> funnel;          //!< eta, eta_l, eta_u and derivatives
  Vector6T<T> q_measured;          //!< q seen by the controller (with measurement noise)
  Vector6T<T> e;                   //!< e = q - q_d
  TransformStateT<T> transform;    //!< z, epsilon, T, Psi of (8)-(12) (identity for nppofc/pd)
  int breach_axis = -1;            //!< first axis with |z| >= pi/2, or -1
  Vector6T<T> kappa;               //!< varkappa = Psi - T o q_d_dot, Eq. (12)
  Vector6T<T> epsilon_dot_hat;     //!< l2 / k_o
  Vector6T<T> filtered_error_hat;  //!< eps_f_hat = l2/k_o + Lambda eps / sqrt(1 + |eps|^2)
  Vector6T<T> nu_hat;              //!< D^{-1}(l2/k_o - varkappa)
  NetworkInputT<T> x_hat;          //!< the 79 inputs of SPEC 2
  ActorStateT<T> actor;            //!< xi, sigma, sigma', W^T sigma
  CriticStateT<T> critic;          //!< sigma_f, 0.5 F^T sigma_f
  Vector6T<T> reinforcement;       //!< S_x, Eq. (29)
  Vector4T<T> rho;                 //!< rho_1..rho_4, Eq. (31)
  Vector6T<T> H;                   //!< diag of H = tanh(eps_f_hat / c_r)
  Vector6T<T> hbar;                //!< hbar of (30)
  Vector6T<T> tau;                 //!< commanded tau of (30)
  Vector6T<T> tau_applied;         //!< tau_s, Eq. (3)
  Vector6T<T> disturbance;         //!< delta(t)
  Vector6T<T> epsilon_dot_true;    //!< D nu + varkappa from the true velocity
  Vector6T<T> observer_error;      //!< l2/k_o - epsilon_dot_true
  T critic_sum = T(0.0);           //!< sum of the critic inputs: it alone sets sigma_f (25)
};
using StageSignals = StageSignalsT<double>;

//! V_hat of one RK4 stage without forming it: V_i = alpha V + sum_j x_j g_j^T, where V is
//! V_hat at the step's start. Linear adaptive law (33) makes every stage of that form, so the
//! stepper advances V_hat once per step instead of through every stage (same RK4, fewer passes
//! over its 474 entries).
struct InputWeightsStage {
  const double* V = nullptr;  //!< V_hat at the step's start (column-major 79x6)
  double alpha = 1.0;
  int terms = 0;  //!< number of rank-one terms (0..3)
  const NetworkInput* x[3] = {nullptr, nullptr, nullptr};
  Vector6 g[3];
  NetworkInput* x_out = nullptr;  //!< where evaluate() writes x_hat (nullptr: StageSignals::x_hat)
};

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
//! that the continuous mode (SPEC 3) integrates them with the plant in one ODE, evaluating the
//! law at every RK4 stage. In the digital mode (Scenario::control_period > 0) the same law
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
  const LawConstantsT<double>& law_constants() const { return law_; }
  const LawFlags& law_flags() const { return flags_; }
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
  //! With `stage_weights`, V_hat is taken from it instead of s, the V block of ds is not
  //! written, and `input_signal` receives h with V_dot = x_hat h^T - input_weight_leak() V.
  virtual bool evaluate(const StateVector& s, const Kinematics& kinematics, const Vector6& tau_prev,
                        const Vehicle& vehicle, StageSignals& out, StateVector& ds,
                        const InputWeightsStage* stage_weights = nullptr,
                        Vector6* input_signal = nullptr) const = 0;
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
  //! The part every built-in law shares: e = q_measured - q_d, the transformation (8)-(12)
  //! (identity where the funnel is only monitored: epsilon := e, T = 1, Psi = 0), varkappa,
  //! the observer (21)-(22) (ds's l1, l2 blocks), l2/k_o, eps_f_hat, nu_hat and the
  //! diagnostic observer error; with `with_h` also H = tanh(eps_f_hat / c_r) of (30).
  //! False on a breach of an enforced (transformed) funnel.
  bool estimate(const HighGainObserver& observer, bool transformed, bool with_h,
                const StateVector& s, const Kinematics& kinematics, StageSignals& out,
                StateVector& ds) const;
  //! l1 (given), l2 = 0, W = V = F = 0, p_hat = p0: the initial controller blocks (SPEC 2).
  void write_initial_blocks(const Vector6& l1, StateVector& s) const;
  ControllerGains gains_;
  ControllerKind kind_;
  LawConstantsT<double> law_;  //!< gains_ in the generic evaluation's form
  LawFlags flags_;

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
  const HighGainObserver& observer() const { return observer_; }
  const ActorNetwork& actor() const { return actor_; }
  const CriticNetwork& critic() const { return critic_; }
  //! True when the funnel is enforced (a breach stops the run): nfrlc and ppc_mnn.
  bool enforces_funnel() const override {
    return kind_ == ControllerKind::nfrlc || kind_ == ControllerKind::ppc_mnn;
  }
  void configure(const ControllerGains& gains) override;
  void initial_state(const Vector6& e0, const FunnelState& funnel0, StateVector& s) const override;
  bool evaluate(const StateVector& s, const Kinematics& kinematics, const Vector6& tau_prev,
                const Vehicle& vehicle, StageSignals& out, StateVector& ds,
                const InputWeightsStage* stage_weights = nullptr,
                Vector6* input_signal = nullptr) const override;
  double input_weight_leak() const override { return actor_.input_weight_leak(); }

 private:
  HighGainObserver observer_;
  ActorNetwork actor_;
  CriticNetwork critic_;
};

//! The paper's NFRLC, Eq. (30)-(35).
class NfrlcController : public FunnelController {
 public:
  NfrlcController() : FunnelController(ControllerKind::nfrlc) {}
};
//! PPC-MNN (SPEC 4, the paper's [6]): the NFRLC without critic.
class PpcMnnController : public FunnelController {
 public:
  PpcMnnController() : FunnelController(ControllerKind::ppc_mnn) {}
};
//! NPPOFC (SPEC 4): PPC-MNN with epsilon := e; funnels monitored, not enforced.
class NppofcController : public FunnelController {
 public:
  NppofcController() : FunnelController(ControllerKind::nppofc) {}
};

//! The saturated PD floor on the observer's rate estimate: tau = J^T(-K_P e - K_D l2/k_o),
//! the HGO (21)-(22) fed with e; no adaptation (its W, V, F, p_hat blocks stay at 0, p0).
class PdController : public BuiltinController {
 public:
  PdController();
  void configure(const ControllerGains& gains) override;
  void initial_state(const Vector6& e0, const FunnelState& funnel0, StateVector& s) const override;
  bool evaluate(const StateVector& s, const Kinematics& kinematics, const Vector6& tau_prev,
                const Vehicle& vehicle, StageSignals& out, StateVector& ds,
                const InputWeightsStage* stage_weights = nullptr,
                Vector6* input_signal = nullptr) const override;
  double input_weight_leak() const override { return 0.0; }

 private:
  HighGainObserver observer_;
};

//! A new built-in controller of that kind (Scenario 1 gains until reset()).
std::shared_ptr<BuiltinController> make_controller(ControllerKind kind);

}  // namespace auvfunnel
