//! \file controller.hpp
//! \brief The NFRLC control law (29)-(35) and its baselines (SPEC 4): PPC-MNN (the NFRLC with
//! the critic removed, standing for the paper's [6]), NPPOFC (PPC-MNN without the performance
//! transformation) and a saturated PD on the observer's rate estimate. One class, one set of
//! shared equations: the baselines switch terms off, they do not copy the law.
#pragma once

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

//! Offsets of the blocks of the closed-loop state s (SPEC 3).
namespace layout {
constexpr int q = 0, nu = 6, l1 = 12, l2 = 18, W = 24, V = W + (kHidden + 1) * kAxes,
              F = V + kInputs * kHidden, p_hat = F + 2 * kRules * kAxes, size = p_hat + 6;
static_assert(size == 618, "SPEC 3: the closed-loop state has 618 numbers");
}  // namespace layout
using StateVector = Eigen::Matrix<double, layout::size, 1>;

//! Every quantity of one evaluation of the controller at one RK4 stage.
struct StageSignals {
  double t = 0.0;
  DesiredState desired;        //!< q_d, q_d_dot, q_d_ddot
  FunnelState funnel;          //!< eta, eta_l, eta_u and derivatives
  Vector6 q_measured;          //!< q seen by the controller (with measurement noise)
  Vector6 e;                   //!< e = q - q_d
  TransformState transform;    //!< z, epsilon, T, Psi of (8)-(12) (identity for nppofc/pd)
  int breach_axis = -1;        //!< first axis with |z| >= pi/2, or -1
  Vector6 kappa;               //!< varkappa = Psi - T o q_d_dot, Eq. (12)
  Vector6 epsilon_dot_hat;     //!< l2 / k_o
  Vector6 filtered_error_hat;  //!< eps_f_hat = l2/k_o + Lambda eps / sqrt(1 + |eps|^2)
  Vector6 nu_hat;              //!< D^{-1}(l2/k_o - varkappa)
  NetworkInput x_hat;          //!< the 79 inputs of SPEC 2
  ActorState actor;            //!< xi, sigma, sigma', W^T sigma
  CriticState critic;          //!< sigma_f, 0.5 F^T sigma_f
  Vector6 reinforcement;       //!< S_x, Eq. (29)
  Vector4 rho;                 //!< rho_1..rho_4, Eq. (31)
  Vector6 H;                   //!< diag of H = tanh(eps_f_hat / c_r)
  Vector6 hbar;                //!< hbar of (30)
  Vector6 tau;                 //!< commanded tau of (30)
  Vector6 tau_applied;         //!< tau_s, Eq. (3)
  Vector6 disturbance;         //!< delta(t)
  Vector6 epsilon_dot_true;    //!< D nu + varkappa from the true velocity
  Vector6 observer_error;      //!< l2/k_o - epsilon_dot_true
};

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

//! One controller of the closed loop: constant parameters, no allocation in evaluate().
class Controller {
 public:
  Controller(const ControllerGains& gains, ControllerKind kind);

  ControllerKind kind() const { return kind_; }
  const ControllerGains& gains() const { return gains_; }
  const Funnel& funnel() const { return funnel_; }
  const HighGainObserver& observer() const { return observer_; }
  const ActorNetwork& actor() const { return actor_; }
  const CriticNetwork& critic() const { return critic_; }
  //! True when the funnel is enforced (a breach stops the run): nfrlc and ppc_mnn.
  bool enforces_funnel() const {
    return kind_ == ControllerKind::nfrlc || kind_ == ControllerKind::ppc_mnn;
  }

  //! Writes the controller block (l1, l2, W, V, F, p_hat) of the initial state for the
  //! initial error e0 (l1 = eps(0) or e(0), l2 = 0, W = V = F = 0, p_hat = p0).
  void initial_state(const Vector6& e0, const FunnelState& funnel0, StateVector& s) const;

  //! Evaluates the control law at state s, with the signals already in `out` (t, desired,
  //! funnel, q_measured, disturbance) and the kinematics of q_measured. Writes every other
  //! field of `out` and the controller block of ds (observer, adaptive laws). Returns false when
  //! the enforced funnel is breached (out.breach_axis >= 0; ds is then not written).
  //! With `stage_weights`, V_hat is taken from it instead of s, the V block of ds is not
  //! written, and `input_signal` receives h with V_dot = x_hat h^T - input_weight_leak() V.
  bool evaluate(const StateVector& s, const Kinematics& kinematics, const Vector6& tau_prev,
                const Vehicle& vehicle, StageSignals& out, StateVector& ds,
                const InputWeightsStage* stage_weights = nullptr,
                Vector6* input_signal = nullptr) const;
  //! The leakage rate lambda of V_dot = x h^T - lambda V (delta_v gamma_v; 0 for pd).
  double input_weight_leak() const {
    return kind_ == ControllerKind::pd ? 0.0 : actor_.input_weight_leak();
  }

 private:
  ControllerGains gains_;
  ControllerKind kind_;
  Funnel funnel_;
  HighGainObserver observer_;
  ActorNetwork actor_;
  CriticNetwork critic_;
};

}  // namespace auvfunnel
