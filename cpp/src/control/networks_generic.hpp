// The actor (18), (32)-(33) and the critic (25), (34) written once over the scalar type
// (scalar.hpp): ActorNetwork, CriticNetwork (double) and the built-in laws (double or lanes) call
// these.
#pragma once

#include "auvfunnel/actor_network.hpp"
#include "auvfunnel/critic_network.hpp"
#include "numerics/lane_kernels.hpp"
#include "numerics/scalar.hpp"
#include "numerics/vector_math.hpp"

namespace auvfunnel::generic {

// Dispatch of the four-lane kernels: double through the run-time chosen kernels (one call per
// target), lanes inline in the caller's target.
template <typename T, int Target>
AUVFUNNEL_ALWAYS_INLINE void outer_minus_leak7(const T* u, const T* a, const T& leak, const T* M,
                                               T* dst) {
  if constexpr (std::is_same_v<T, double>)
    vmath::outer_minus_leak7(u, a, leak, M, dst);
  else
    kernels::outer_minus_leak<T, Target, 7>(u, a, leak, M, dst);
}
template <typename T, int Target>
AUVFUNNEL_ALWAYS_INLINE void outer_minus_leak12(const T* u, const T* a, const T& leak, const T* M,
                                                T* dst) {
  if constexpr (std::is_same_v<T, double>)
    vmath::outer_minus_leak12(u, a, leak, M, dst);
  else
    kernels::outer_minus_leak<T, Target, 12>(u, a, leak, M, dst);
}
template <typename T, int Target>
AUVFUNNEL_ALWAYS_INLINE void transpose_times12(const T* M, const T* v, const T& scale, T* out) {
  if constexpr (std::is_same_v<T, double>)
    vmath::transpose_times12(M, v, scale, out);
  else
    kernels::transpose_times<T, Target, 12>(M, v, scale, out);
}

//! (18) from actor.xi = V^T x: sigma = [1, logistic(xi)], sigma', sigma' xi and W^T sigma
//! (W: 7x6 column-major).
template <typename T>
AUVFUNNEL_ALWAYS_INLINE void actor_hidden(const T* W, ActorStateT<T>& actor) {
  actor.sigma(0) = T(1.0);
  actor.sigma_prime_xi(0) = T(0.0);
  T hidden[kHidden];
  vmath::map<vmath::Function::logistic, 6>(actor.xi.data(), hidden);
  for (int j = 0; j < kHidden; ++j) {
    const T sj = hidden[j];
    actor.sigma(j + 1) = sj;
    actor.sigma_prime_diagonal(j) = sj * (1.0 - sj);
    actor.sigma_prime_xi(j + 1) = actor.sigma_prime_diagonal(j) * actor.xi(j);
  }
  for (int j = 0; j < kAxes; ++j) {
    T a[7];
    for (int i = 0; i < 7; ++i) a[i] = W[j * 7 + i] * actor.sigma(i);
    actor.output(j) = sum_packet7<T>(a);
  }
}

//! h = gamma_v sigma'^T W S_x of (33) (V_dot = x h^T - delta_v gamma_v V).
template <typename T, typename S>
AUVFUNNEL_ALWAYS_INLINE void actor_input_signal(const T& gamma_v, const ActorStateT<T>& actor,
                                                const S& s_x, const T* W, T* h) {
  for (int i = 0; i < 6; ++i) {
    T sum = W[i + 1] * s_x(0);
    for (int j = 1; j < 6; ++j) sum = sum + W[j * 7 + i + 1] * s_x(j);
    h[i] = gamma_v * (actor.sigma_prime_diagonal(i) * sum);
  }
}

//! W_dot = gamma_w (sigma - sigma' V^T x) S_x^T - delta_w gamma_w W, Eq. (32).
template <typename T, int Target>
AUVFUNNEL_ALWAYS_INLINE void actor_output_weight_derivative(const T& gamma_w, const T& w_leak,
                                                            const ActorStateT<T>& actor,
                                                            const T* s_x, const T* W, T* W_dot) {
  T w_direction[7];
  for (int i = 0; i < 7; ++i) w_direction[i] = gamma_w * (actor.sigma(i) - actor.sigma_prime_xi(i));
  outer_minus_leak7<T, Target>(w_direction, s_x, w_leak, W, W_dot);
}

//! Normalised firing strengths (25) from the sum of the inputs: per half (lower, upper) a
//! max-shifted softmax of the logits c_j + sum m_j / sigma^2.
template <typename T, typename C>
AUVFUNNEL_ALWAYS_INLINE void critic_firing(const C& constant_lower, const C& linear_lower,
                                           const C& constant_upper, const C& linear_upper,
                                           const T& sum, T* sigma_f) {
  T lower[6], upper[6];
  for (int j = 0; j < kRules; ++j) {
    lower[j] = constant_lower(j) + sum * linear_lower(j);
    upper[j] = constant_upper(j) + sum * linear_upper(j);
  }
  T top_lower = lower[0], top_upper = upper[0];
  for (int j = 1; j < kRules; ++j) {
    top_lower = select(top_lower < lower[j], lower[j], top_lower);
    top_upper = select(top_upper < upper[j], upper[j], top_upper);
  }
  T shifted[2 * kRules], v[2 * kRules];
  for (int j = 0; j < kRules; ++j) {
    shifted[j] = lower[j] - top_lower;
    shifted[kRules + j] = upper[j] - top_upper;
  }
  vmath::map<vmath::Function::exp_nonpositive, 12>(shifted, v);  // each top is exp(0) = 1
  T total_lower = T(0.0), total_upper = T(0.0);
  for (int j = 0; j < kRules; ++j) {
    total_lower += v[j];
    total_upper += v[kRules + j];
  }
  const T inverse_lower = 1.0 / total_lower, inverse_upper = 1.0 / total_upper;
  for (int j = 0; j < kRules; ++j) {
    sigma_f[j] = v[j] * inverse_lower;
    sigma_f[kRules + j] = v[kRules + j] * inverse_upper;
  }
}

//! F_dot = gamma_f ||eps_f_hat|| sigma_f (W^T sigma)^T - delta_f gamma_f F, Eq. (34).
template <typename T, int Target>
AUVFUNNEL_ALWAYS_INLINE void critic_weight_derivative(const T& gamma_f, const T& f_leak,
                                                      const T& filtered_norm, const T* sigma_f,
                                                      const T* actor_output, const T* F, T* F_dot) {
  T direction[12];
  const T scale = gamma_f * filtered_norm;
  for (int i = 0; i < 12; ++i) direction[i] = scale * sigma_f[i];
  outer_minus_leak12<T, Target>(direction, actor_output, f_leak, F, F_dot);
}

}  // namespace auvfunnel::generic
