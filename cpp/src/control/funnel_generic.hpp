// The error transformation (7)-(12) written once over the scalar type (scalar.hpp).
#pragma once

#include "auvfunnel/funnel.hpp"
#include "numerics/scalar.hpp"
#include "numerics/vector_math.hpp"

namespace auvfunnel::generic {

//! eta, eta_l, eta_u and their exact derivatives at t (Funnel::evaluate) for parameters P with
//! the members of FunnelParameters (double, or lanes of T). Time: double, or lanes of times
//! (each lane its own t, all >= 0).
template <typename T, typename P, typename Time = double>
AUVFUNNEL_ALWAYS_INLINE void funnel_evaluate(const P& p, const Time& t, FunnelStateT<T>& out) {
  T argument[6], exponential[6];
  for (int i = 0; i < 6; ++i) argument[i] = -p.a(i) * t;
  bool nonnegative = true;  // lanes of times: t >= 0 by contract
  if constexpr (std::is_same_v<Time, double>) nonnegative = t >= 0.0;
  if (nonnegative) {
    vmath::map<vmath::Function::exp_nonpositive, 6>(argument, exponential);
  } else {
    for (int i = 0; i < 6; ++i) {
      if constexpr (std::is_same_v<T, double>) {
        exponential[i] = std::exp(argument[i]);
      } else {
        for (int k = 0; k < int(sizeof(T) / sizeof(double)); ++k)
          exponential[i].set(k, std::exp(argument[i][k]));
      }
    }
  }
  for (int i = 0; i < 6; ++i) {
    const T decay = (p.eta_0(i) - p.eta_inf(i)) * exponential[i];
    out.eta(i) = decay + p.eta_inf(i);
    out.eta_dot(i) = -p.a(i) * decay;
    out.eta_ddot(i) = p.a(i) * p.a(i) * decay;
  }
  for (int i = 0; i < 6; ++i) {
    out.lower(i) = -(p.alpha(i) * out.eta(i));
    out.lower_dot(i) = -(p.alpha(i) * out.eta_dot(i));
    out.lower_ddot(i) = -(p.alpha(i) * out.eta_ddot(i));
    out.upper(i) = p.beta(i) * out.eta(i);
    out.upper_dot(i) = p.beta(i) * out.eta_dot(i);
    out.upper_ddot(i) = p.beta(i) * out.eta_ddot(i);
  }
}

//! Evaluates (8)-(10) at e inside the funnel f: z for every axis; epsilon, T, the derivatives
//! and Psi where the axis is inside (|z| < pi/2), the previous values kept elsewhere.
//! inside[i] tells which axes are inside.
template <typename T>
AUVFUNNEL_ALWAYS_INLINE void transform_error(const Vector6T<T>& e, const FunnelStateT<T>& f,
                                             TransformStateT<T>& out, Mask<T>* inside) {
  // All six axes as lanes (the loops vectorise); an axis outside the funnel (|z| >= pi/2, where
  // tan would wrap) keeps its previous transform values and only its z is written.
  T inverse_width[6], epsilon[6], Tv[6], d_upper[6], d_lower[6], Psi[6];
  for (int i = 0; i < 6; ++i) {
    // z by division: e on a funnel bound gives |z| = pi/2 exactly (a breach)
    const T width = f.upper(i) - f.lower(i);
    inverse_width[i] = 1.0 / width;
    out.z(i) = 0.5 * kPi * (2.0 * e(i) - f.upper(i) - f.lower(i)) / width;
  }
  vmath::map<vmath::Function::tan_half_period, 6>(out.z.data(), epsilon);
  for (int i = 0; i < 6; ++i) {
    const T scale = kPi * (1.0 + epsilon[i] * epsilon[i]) * inverse_width[i];  // pi sec^2/w
    Tv[i] = scale;
    d_upper[i] = scale * (f.lower(i) - e(i)) * inverse_width[i];
    d_lower[i] = scale * (e(i) - f.upper(i)) * inverse_width[i];
    Psi[i] = d_upper[i] * f.upper_dot(i) + d_lower[i] * f.lower_dot(i);
  }
  // Selects, not branches: the loop vectorises and the results are stored in whole vectors,
  // which the readers' vector loads take forwarded (scalar stores would make them wait).
  for (int i = 0; i < 6; ++i) {
    inside[i] = vabs(out.z(i)) < T(0.5 * kPi);
    out.epsilon(i) = select(inside[i], epsilon[i], out.epsilon(i));
    out.T(i) = select(inside[i], Tv[i], out.T(i));
    out.d_eps_d_upper(i) = select(inside[i], d_upper[i], out.d_eps_d_upper(i));
    out.d_eps_d_lower(i) = select(inside[i], d_lower[i], out.d_eps_d_lower(i));
    out.Psi(i) = select(inside[i], Psi[i], out.Psi(i));
  }
}

}  // namespace auvfunnel::generic
