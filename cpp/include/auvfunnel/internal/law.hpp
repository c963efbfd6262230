//! \file internal/law.hpp
//! \brief The built-in laws' constants and switches in the form of the generic (double or
//! batched) evaluation, and the stage form of V_hat used by the continuous RK4 step. Not part
//! of the API.
#pragma once

#include "auvfunnel/controller_gains.hpp"

namespace auvfunnel::internal {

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

//! V_hat of one RK4 stage without forming it: V_i = alpha V + sum_k x_k g_k^T, where V is
//! V_hat at the step's start. Linear adaptive law (33) makes every stage of that form, so the
//! stepper advances V_hat once per step instead of through every stage (same RK4, fewer passes
//! over its 474 entries). Generic over the scalar type (double, or RealN lanes).
template <typename T>
struct StageWeightsT {
  const T* V = nullptr;  //!< V_hat at the step's start (column-major 79x6)
  T alpha = T(1.0);
  int terms = 0;  //!< number of rank-one terms (0..3)
  const T* x[3] = {nullptr, nullptr, nullptr};
  const T* g[3] = {nullptr, nullptr, nullptr};
};
using StageWeights = StageWeightsT<double>;

//! The stage form of one evaluation of a built-in law by the continuous RK4 step
//! (BuiltinController::evaluate): V_hat from `weights` instead of the state, the V block of ds
//! not written, h of V_dot = x_hat h^T - input_weight_leak() V into `input_signal`, x_hat into
//! `x_out` (nullptr: StageSignals::x_hat).
struct StageForm {
  const StageWeights* weights = nullptr;
  Vector6* input_signal = nullptr;
  NetworkInput* x_out = nullptr;
};

}  // namespace auvfunnel::internal
