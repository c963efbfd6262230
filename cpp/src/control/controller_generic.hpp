// The built-in laws written once over the scalar type (scalar.hpp) and the kernel target:
// the shared estimate (transformation (8)-(12), observer (21)-(22), eps_f_hat, nu_hat), the
// NFRLC family (actor (18), critic (25)-(29), control law (30)-(31), adaptive laws (32)-(35))
// and the PD floor. FunnelController/PdController::evaluate call them with double; the batched
// loop with RealN, four or eight cases per call.
//
// Reductions follow the orders of the Eigen expressions they replaced (scalar.hpp), so the
// paper runs keep their bits.
#pragma once

#include "auvfunnel/actor_network.hpp"
#include "auvfunnel/controller.hpp"
#include "auvfunnel/critic_network.hpp"
#include "control/funnel_generic.hpp"
#include "control/networks_generic.hpp"
#include "control/observer_generic.hpp"
#include "model/vehicle_generic.hpp"
#include "numerics/input_layer.hpp"
#include "numerics/lane_kernels.hpp"
#include "numerics/scalar.hpp"
#include "numerics/vector_math.hpp"

namespace auvfunnel::generic {

//! sqrt of the sum of squares of a 6- or 7-vector (Eigen's norm()).
template <typename T, typename V>
AUVFUNNEL_ALWAYS_INLINE T squared_norm6(const V& v) {
  const T a[6] = {v(0) * v(0), v(1) * v(1), v(2) * v(2), v(3) * v(3), v(4) * v(4), v(5) * v(5)};
  return sum_packet6<T>(a);
}
template <typename T, typename V>
AUVFUNNEL_ALWAYS_INLINE T squared_norm7(const V& v) {
  T a[7];
  for (int i = 0; i < 7; ++i) a[i] = v(i) * v(i);
  return sum_packet7<T>(a);
}
template <typename T, typename V>
AUVFUNNEL_ALWAYS_INLINE T squared_norm12(const V& v) {
  T a[12];
  for (int i = 0; i < 12; ++i) a[i] = v(i) * v(i);
  return sum_packet12<T>(a);
}

// Dispatch of the four-lane kernels: double through the run-time chosen kernels (one call per
// target, as before), lanes inline in the caller's target.
template <typename T, int Target>
AUVFUNNEL_ALWAYS_INLINE void stage_product(const T* V, const T& alpha, int terms,
                                           const T* const* x_terms, const T* const* g_terms,
                                           const T* x, T* xi, T* moments) {
  if constexpr (std::is_same_v<T, double>)
    input_layer::stage_product(V, alpha, terms, x_terms, g_terms, x, xi, moments);
  else
    kernels::stage_product<T, Target>(V, alpha, terms, x_terms, g_terms, x, xi, moments);
}
// The internal types of the laws (internal/law.hpp, internal/stage_signals.hpp).
using internal::LawConstantsT;
using internal::LawFlags;
using internal::StageSignalsT;
using internal::StageWeightsT;

//! The shared part of every built-in law (every law calls it): e, the transformation
//! (identity where the funnel is only monitored), varkappa, the observer (ds's l1, l2), l2/k_o,
//! eps_f_hat, nu_hat, the diagnostic observer error and, with_h, H = tanh(eps_f_hat / c_r).
//! inside[i]: the axis is inside its funnel. With `stop_on_breach` (double only) returns false
//! at a breach of a transformed funnel before anything else is computed.
template <typename T>
AUVFUNNEL_ALWAYS_INLINE bool estimate(const LawConstantsT<T>& c, bool transformed, bool with_h,
                                      const T* s, const KinematicsT<T>& kin, StageSignalsT<T>& out,
                                      T* ds, Mask<T>* inside) {
  const T* l1 = s + layout::l1;
  const T* l2 = s + layout::l2;
  const T* nu = s + layout::nu;
  for (int i = 0; i < 6; ++i) out.e(i) = out.q_measured(i) - out.desired.pose(i);
  transform_error(out.e, out.funnel, out.transform, inside);
  if (transformed) {
    if constexpr (std::is_same_v<T, double>) {
      for (int i = 0; i < 6; ++i)
        if (!inside[i]) return false;
    }
  } else {
    // NPPOFC / PD: epsilon := e, T = 1, Psi = 0 (the funnel is only monitored).
    for (int i = 0; i < 6; ++i) {
      out.transform.epsilon(i) = out.e(i);
      out.transform.T(i) = T(1.0);
      out.transform.Psi(i) = T(0.0);
    }
  }
  const TransformStateT<T>& tr = out.transform;
  for (int i = 0; i < 6; ++i) out.kappa(i) = tr.Psi(i) - tr.T(i) * out.desired.velocity(i);

  // Observer (21)-(22) and the estimates built on it.
  observer_derivative(c.inverse_k_o, c.lambda_1, l1, l2, tr.epsilon.data(), ds + layout::l1,
                      ds + layout::l2);
  for (int i = 0; i < 6; ++i) out.epsilon_dot_hat(i) = l2[i] / c.k_o;
  const T saturation = 1.0 / vsqrt(T(1.0 + squared_norm6<T>(tr.epsilon)));
  for (int i = 0; i < 6; ++i)
    out.filtered_error_hat(i) =
        out.epsilon_dot_hat(i) + c.lambda_epsilon(i) * tr.epsilon(i) * saturation;
  // H of the control law (30), early: its tanh then overlaps the network evaluations.
  if (with_h) {
    T scaled[6];
    for (int i = 0; i < 6; ++i) scaled[i] = out.filtered_error_hat(i) / c.c_r(i);
    vmath::map<vmath::Function::tanh, 6>(scaled, out.H.data());
  }
  // nu_hat = D^{-1}(l2/k_o - varkappa), D = diag(T) J.
  Vector6T<T> rate;
  for (int i = 0; i < 6; ++i) rate(i) = (out.epsilon_dot_hat(i) - out.kappa(i)) / tr.T(i);
  kinematics_apply_inverse(kin, rate, out.nu_hat);
  Vector6T<T> body;
  struct View {
    const T* p;
    AUVFUNNEL_ALWAYS_INLINE const T& operator()(int i) const { return p[i]; }
  };
  kinematics_apply(kin, View{nu}, body);
  for (int i = 0; i < 6; ++i) {
    out.epsilon_dot_true(i) = tr.T(i) * body(i) + out.kappa(i);
    out.observer_error(i) = out.epsilon_dot_hat(i) - out.epsilon_dot_true(i);
  }
  return true;
}

//! The NFRLC family at one stage (FunnelController::evaluate): with `stage_weights`, V_hat is
//! taken from it, the V block of ds is not written and input_signal receives h of
//! V_dot = x h^T - v_leak V; without, V is s's block and V_dot is written. x is where x_hat goes.
//! Returns false (double only) at a breach of the enforced funnel.
template <typename T, int Target>
AUVFUNNEL_ALWAYS_INLINE bool evaluate_funnel_law(
    const LawConstantsT<T>& c, const LawFlags& f, const T* s, const KinematicsT<T>& kin,
    const Vector6T<T>& tau_prev, const PlantConstantsT<T>& plant, StageSignalsT<T>& out, T* ds,
    const StageWeightsT<T>* stage_weights, T* input_signal, T* x, Mask<T>* inside) {
  const bool enforced = f.kind == ControllerKind::nfrlc || f.kind == ControllerKind::ppc_mnn;
  const bool critic_on = f.kind == ControllerKind::nfrlc;
  const T* W = s + layout::W;  // 7x6 column-major
  const T* V = stage_weights ? stage_weights->V : s + layout::V;
  const T* F = s + layout::F;  // 12x6 column-major
  const T* p_hat = s + layout::p_hat;
  if (!estimate(c, enforced, true, s, kin, out, ds, inside)) return false;
  const TransformStateT<T>& tr = out.transform;

  // Network input x_hat (docs/spec.md §2).
  x[input_layout::bias] = T(1.0);
  Vector6T<T> tau_in;
  if (f.tau_prev_applied) saturate(plant, tau_prev, tau_in);
  for (int i = 0; i < 6; ++i) {
    x[input_layout::epsilon + i] = tr.epsilon(i);
    x[input_layout::epsilon_dot_hat + i] = out.epsilon_dot_hat(i);
    x[input_layout::nu_hat + i] = out.nu_hat(i);
    x[input_layout::tau_prev + i] = f.tau_prev_applied ? tau_in(i) : tau_prev(i);
    x[input_layout::eta_lower + i] = out.funnel.lower(i);
    x[input_layout::eta_lower_dot + i] = out.funnel.lower_dot(i);
    x[input_layout::eta_lower_ddot + i] = out.funnel.lower_ddot(i);
    x[input_layout::eta_upper + i] = out.funnel.upper(i);
    x[input_layout::eta_upper_dot + i] = out.funnel.upper_dot(i);
    x[input_layout::eta_upper_ddot + i] = out.funnel.upper_ddot(i);
    x[input_layout::q + i] = out.q_measured(i);
    x[input_layout::q_desired_dot + i] = out.desired.velocity(i);
    x[input_layout::q_desired_ddot + i] = out.desired.acceleration(i);
  }
  if (f.input_scaled)
    for (int i = 0; i < kInputs; ++i) x[i] = x[i] * c.input_scale(i);

  // Actor (18): V^T x (stage form), sum x and |x|^2 in one pass.
  T moments[2];
  {
    const int terms = stage_weights ? stage_weights->terms : 0;
    const T* x_terms[3] = {nullptr, nullptr, nullptr};
    const T* g_terms[3] = {nullptr, nullptr, nullptr};
    for (int k = 0; k < terms; ++k) {
      x_terms[k] = stage_weights->x[k];
      g_terms[k] = stage_weights->g[k];
    }
    stage_product<T, Target>(V, stage_weights ? stage_weights->alpha : T(1.0), terms, x_terms,
                             g_terms, x, out.actor.xi.data(), moments);
  }
  ActorStateT<T>& actor = out.actor;
  actor_hidden(W, actor);
  // Critic (25)-(26): its firing strengths depend on the sum of its inputs only.
  if (f.firing_error_only)
    out.critic_sum = sum_packet6<T>(x + 1);
  else
    out.critic_sum = moments[0];
  critic_firing(c.constant_lower, c.linear_lower, c.constant_upper, c.linear_upper, out.critic_sum,
                out.critic.sigma_f.data());
  transpose_times12<T, Target>(F, out.critic.sigma_f.data(), T(0.5), out.critic.output.data());
  const T filtered_norm = vsqrt(squared_norm6<T>(out.filtered_error_hat));
  // Reinforcement signal (29).
  for (int i = 0; i < 6; ++i)
    out.reinforcement(i) = critic_on && f.critic_in_reinforcement
                               ? T(out.filtered_error_hat(i) + filtered_norm * out.critic.output(i))
                               : out.filtered_error_hat(i);

  // Robust terms (31).
  const T a = vsqrt(squared_norm7<T>(actor.sigma_prime_xi)) + vsqrt(squared_norm7<T>(actor.sigma));
  const T x_norm2 = moments[1];
  // ||W^T sigma'||_F^2 = sum_j sigma'_j^2 ||W(j+1, :)||^2
  T weighted[6];
  for (int i = 0; i < 6; ++i) {
    T row[6];
    for (int j = 0; j < 6; ++j) row[j] = W[j * 7 + i + 1] * W[j * 7 + i + 1];
    const T row_norm2 = sum_tree6<T>(row);
    weighted[i] = actor.sigma_prime_diagonal(i) * actor.sigma_prime_diagonal(i) * row_norm2;
  }
  const T w_sigma_prime2 = sum_packet6<T>(weighted);
  out.rho(3) = a * a + x_norm2 * w_sigma_prime2;
  if (critic_on) {
    Vector6T<T> f_sigma;  // F^T sigma_f
    for (int i = 0; i < 6; ++i) f_sigma(i) = 2.0 * out.critic.output(i);
    out.rho(0) = a * a * squared_norm6<T>(f_sigma);
    Vector6T<T> chain;
    for (int i = 0; i < 6; ++i) {
      T sum = W[i + 1] * f_sigma(0);
      for (int j = 1; j < 6; ++j) sum = sum + W[j * 7 + i + 1] * f_sigma(j);
      chain(i) = actor.sigma_prime_diagonal(i) * sum;
    }
    out.rho(1) = x_norm2 * squared_norm6<T>(chain);
    out.rho(2) = squared_norm12<T>(out.critic.sigma_f) * squared_norm6<T>(actor.output);
  } else {
    out.rho(0) = T(0.0);
    out.rho(1) = T(0.0);
    out.rho(2) = T(0.0);
  }

  // Control law (30).
  T robust_gain;
  if (f.critic_in_control) {
    const T terms[4] = {c.k_robust(0) * out.rho(0), c.k_robust(1) * out.rho(1),
                        c.k_robust(2) * out.rho(2), c.k_robust(3) * out.rho(3)};
    robust_gain = sum_packet4<T>(terms);
  } else {
    robust_gain = c.k_robust(3) * out.rho(3);
  }
  Vector6T<T> inner;
  for (int i = 0; i < 6; ++i) {
    out.hbar(i) = f.h_term ? T(-robust_gain * out.filtered_error_hat(i) - out.H(i) * p_hat[i])
                           : T(-robust_gain * out.filtered_error_hat(i));
    inner(i) = tr.T(i) * (-(c.k_p(i) * out.filtered_error_hat(i)) - actor.output(i) + out.hbar(i));
  }
  kinematics_apply_transpose(kin, inner, out.tau);  // D^T inner = J^T (T o inner)
  saturate(plant, out.tau, out.tau_applied);

  // Adaptive laws (32)-(35).
  {
    actor_output_weight_derivative<T, Target>(c.gamma_w, c.w_leak, actor, out.reinforcement.data(),
                                              W, ds + layout::W);
    T hidden_signal[6];
    actor_input_signal(c.gamma_v, actor, out.reinforcement, W, hidden_signal);
    if (stage_weights) {
      for (int i = 0; i < 6; ++i) input_signal[i] = hidden_signal[i];
    } else {
      for (int j = 0; j < kHidden; ++j)
        for (int i = 0; i < kInputs; ++i)
          ds[layout::V + j * kInputs + i] = hidden_signal[j] * x[i] - c.v_leak * V[j * kInputs + i];
    }
  }
  if (critic_on) {
    critic_weight_derivative<T, Target>(c.gamma_f, c.f_leak, filtered_norm,
                                        out.critic.sigma_f.data(), actor.output.data(), F,
                                        ds + layout::F);
  } else {
    for (int i = 0; i < 2 * kRules * kAxes; ++i) ds[layout::F + i] = T(0.0);
  }
  for (int i = 0; i < 6; ++i)
    ds[layout::p_hat + i] =
        c.q_gain(i) * (out.H(i) * out.filtered_error_hat(i) - c.theta(i) * (p_hat[i] - c.p0(i)));
  return true;
}

//! The PD floor at one stage (PdController::evaluate): tau = J^T(-K_P e - K_D l2/k_o).
template <typename T>
AUVFUNNEL_ALWAYS_INLINE void evaluate_pd_law(const LawConstantsT<T>& c, const T* s,
                                             const KinematicsT<T>& kin,
                                             const PlantConstantsT<T>& plant, StageSignalsT<T>& out,
                                             T* ds, bool stage_form, T* input_signal, T* x,
                                             Mask<T>* inside) {
  estimate(c, false, false, s, kin, out, ds, inside);
  Vector6T<T> command;
  for (int i = 0; i < 6; ++i)
    command(i) = -(c.pd_kp(i) * out.e(i)) - c.pd_kd(i) * out.epsilon_dot_hat(i);
  kinematics_apply_transpose(kin, command, out.tau);
  saturate(plant, out.tau, out.tau_applied);
  for (int i = 0; i < kInputs; ++i) x[i] = T(0.0);
  for (int i = 0; i < 6; ++i) {
    out.actor.xi(i) = T(0.0);
    out.actor.sigma_prime_diagonal(i) = T(0.0);
    out.actor.output(i) = T(0.0);
    out.critic.output(i) = T(0.0);
    out.reinforcement(i) = out.filtered_error_hat(i);
    out.H(i) = T(0.0);
    out.hbar(i) = T(0.0);
  }
  for (int i = 0; i < 7; ++i) {
    out.actor.sigma(i) = T(0.0);
    out.actor.sigma_prime_xi(i) = T(0.0);
  }
  for (int i = 0; i < 12; ++i) out.critic.sigma_f(i) = T(0.0);
  for (int i = 0; i < 4; ++i) out.rho(i) = T(0.0);
  out.critic_sum = T(0.0);
  for (int i = layout::W; i < layout::V; ++i) ds[i] = T(0.0);
  if (stage_form) {
    for (int i = 0; i < 6; ++i) input_signal[i] = T(0.0);
  } else {
    for (int i = layout::V; i < layout::F; ++i) ds[i] = T(0.0);
  }
  for (int i = layout::F; i < layout::size; ++i) ds[i] = T(0.0);
}

}  // namespace auvfunnel::generic
