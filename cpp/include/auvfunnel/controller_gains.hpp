//! \file controller_gains.hpp
//! \brief Which built-in law closes the loop (ControllerKind) and the gains of every law
//! (ControllerGains), grouped by component.
#pragma once

#include <string>

#include "auvfunnel/actor_network.hpp"
#include "auvfunnel/critic_network.hpp"
#include "auvfunnel/funnel.hpp"
#include "auvfunnel/observer.hpp"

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
  //! Factor of each of the 79 entries of x_hat (docs/spec.md §2 order, see
  //! auvfunnel.chatter.input_scale): the actor (18), critic (25), robust terms (31) and law (33)
  //! see input_scale o x_hat [-]
  NetworkInput input_scale = NetworkInput::Ones();
  //! false: tau_prev in x_hat is the commanded tau (docs/spec.md §2); true: its saturation tau_s of
  //! (3) (the applied tau) [-]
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
  //! The paper's gains for Scenario 1 or 2 (Section IV, docs/spec.md §2).
  static ControllerGains paper(int scenario);
};

}  // namespace auvfunnel
