//! \file internal/fields.hpp
//! \brief One field list per generic struct: visit_<struct>(f, s...) calls f(name, s.field...)
//! for every numeric field of the structs s (the same struct over different scalar types, e.g.
//! the lanes' RealN form and the double form), in declaration order. The lane backends pack and
//! unpack through these lists, and a unit test checks that each list covers its struct (every
//! byte of the double form is a visited field or alignment padding), so a member added to a
//! struct and forgotten here fails that test instead of going unnoticed. Not part of the API.
#pragma once

#include "auvfunnel/environment.hpp"
#include "auvfunnel/funnel.hpp"
#include "auvfunnel/internal/law.hpp"
#include "auvfunnel/internal/stage_signals.hpp"
#include "auvfunnel/vehicle.hpp"

namespace auvfunnel::internal {

#define AUVFUNNEL_FIELD(name) f(#name, s.name...)

//! DesiredStateT: q_d and its derivatives.
template <typename F, typename... S>
void visit_desired_state(F&& f, S&... s) {
  AUVFUNNEL_FIELD(pose);
  AUVFUNNEL_FIELD(velocity);
  AUVFUNNEL_FIELD(acceleration);
}

//! FunnelStateT: eta, eta_l, eta_u and their derivatives.
template <typename F, typename... S>
void visit_funnel_state(F&& f, S&... s) {
  AUVFUNNEL_FIELD(eta);
  AUVFUNNEL_FIELD(eta_dot);
  AUVFUNNEL_FIELD(eta_ddot);
  AUVFUNNEL_FIELD(lower);
  AUVFUNNEL_FIELD(lower_dot);
  AUVFUNNEL_FIELD(lower_ddot);
  AUVFUNNEL_FIELD(upper);
  AUVFUNNEL_FIELD(upper_dot);
  AUVFUNNEL_FIELD(upper_ddot);
}

//! TransformStateT: the quantities of the transformation (8)-(12).
template <typename F, typename... S>
void visit_transform_state(F&& f, S&... s) {
  AUVFUNNEL_FIELD(z);
  AUVFUNNEL_FIELD(epsilon);
  AUVFUNNEL_FIELD(T);
  AUVFUNNEL_FIELD(d_eps_d_upper);
  AUVFUNNEL_FIELD(d_eps_d_lower);
  AUVFUNNEL_FIELD(Psi);
}

//! ActorStateT: xi, sigma, sigma', W^T sigma of (18).
template <typename F, typename... S>
void visit_actor_state(F&& f, S&... s) {
  AUVFUNNEL_FIELD(xi);
  AUVFUNNEL_FIELD(sigma);
  AUVFUNNEL_FIELD(sigma_prime_diagonal);
  AUVFUNNEL_FIELD(sigma_prime_xi);
  AUVFUNNEL_FIELD(output);
}

//! CriticStateT: sigma_f and the critic's output of (25)-(26).
template <typename F, typename... S>
void visit_critic_state(F&& f, S&... s) {
  AUVFUNNEL_FIELD(sigma_f);
  AUVFUNNEL_FIELD(output);
}

//! StageSignalsT: every numeric quantity of one law evaluation (breach_axis, an index, is not
//! one: the lanes keep their own).
template <typename F, typename... S>
void visit_stage_signals(F&& f, S&... s) {
  AUVFUNNEL_FIELD(t);
  visit_desired_state(f, s.desired...);
  visit_funnel_state(f, s.funnel...);
  AUVFUNNEL_FIELD(q_measured);
  AUVFUNNEL_FIELD(e);
  visit_transform_state(f, s.transform...);
  AUVFUNNEL_FIELD(kappa);
  AUVFUNNEL_FIELD(epsilon_dot_hat);
  AUVFUNNEL_FIELD(filtered_error_hat);
  AUVFUNNEL_FIELD(nu_hat);
  AUVFUNNEL_FIELD(x_hat);
  visit_actor_state(f, s.actor...);
  visit_critic_state(f, s.critic...);
  AUVFUNNEL_FIELD(reinforcement);
  AUVFUNNEL_FIELD(rho);
  AUVFUNNEL_FIELD(H);
  AUVFUNNEL_FIELD(hbar);
  AUVFUNNEL_FIELD(tau);
  AUVFUNNEL_FIELD(tau_applied);
  AUVFUNNEL_FIELD(disturbance);
  AUVFUNNEL_FIELD(epsilon_dot_true);
  AUVFUNNEL_FIELD(observer_error);
  AUVFUNNEL_FIELD(critic_sum);
}

//! LawConstantsT: the built-in laws' constants.
template <typename F, typename... S>
void visit_law_constants(F&& f, S&... s) {
  AUVFUNNEL_FIELD(lambda_epsilon);
  AUVFUNNEL_FIELD(k_p);
  AUVFUNNEL_FIELD(c_r);
  AUVFUNNEL_FIELD(q_gain);
  AUVFUNNEL_FIELD(theta);
  AUVFUNNEL_FIELD(p0);
  AUVFUNNEL_FIELD(k_robust);
  AUVFUNNEL_FIELD(input_scale);
  AUVFUNNEL_FIELD(k_o);
  AUVFUNNEL_FIELD(inverse_k_o);
  AUVFUNNEL_FIELD(lambda_1);
  AUVFUNNEL_FIELD(gamma_w);
  AUVFUNNEL_FIELD(w_leak);
  AUVFUNNEL_FIELD(gamma_v);
  AUVFUNNEL_FIELD(v_leak);
  AUVFUNNEL_FIELD(linear_lower);
  AUVFUNNEL_FIELD(linear_upper);
  AUVFUNNEL_FIELD(constant_lower);
  AUVFUNNEL_FIELD(constant_upper);
  AUVFUNNEL_FIELD(gamma_f);
  AUVFUNNEL_FIELD(f_leak);
  AUVFUNNEL_FIELD(pd_kp);
  AUVFUNNEL_FIELD(pd_kd);
}

//! PlantConstantsT: the plant's constants of (1)-(3).
template <typename F, typename... S>
void visit_plant_constants(F&& f, S&... s) {
  AUVFUNNEL_FIELD(inertia);
  AUVFUNNEL_FIELD(inertia_inverse);
  AUVFUNNEL_FIELD(linear_damping);
  AUVFUNNEL_FIELD(quadratic_drag);
  AUVFUNNEL_FIELD(tau_max);
  AUVFUNNEL_FIELD(moment_gravity);
  AUVFUNNEL_FIELD(weight_minus_buoyancy);
  AUVFUNNEL_FIELD(saturation_ratio);
}

//! FunnelParameters (and the lanes' copy of it): eta_0, eta_inf, a, alpha, beta.
template <typename F, typename... S>
void visit_funnel_parameters(F&& f, S&... s) {
  AUVFUNNEL_FIELD(eta_0);
  AUVFUNNEL_FIELD(eta_inf);
  AUVFUNNEL_FIELD(a);
  AUVFUNNEL_FIELD(alpha);
  AUVFUNNEL_FIELD(beta);
}

//! The disturbance delta(t) of EnvironmentParameters (the part the lanes evaluate; the noise and
//! the current stay with each loop).
template <typename F, typename... S>
void visit_disturbance_parameters(F&& f, S&... s) {
  AUVFUNNEL_FIELD(disturbance_amplitude);
  AUVFUNNEL_FIELD(disturbance_frequency);
  AUVFUNNEL_FIELD(disturbance_phase);
}

#undef AUVFUNNEL_FIELD

}  // namespace auvfunnel::internal
