//! \file funnel.hpp
//! \brief The performance funnel eta(t) (Section II-C) and the error transformation (7)-(12).
#pragma once

#include "auvfunnel/common.hpp"

namespace auvfunnel {

//! Funnel parameters (Section II-C). Defaults: the paper's Scenario 1.
struct FunnelParameters {
  //! eta_0 > eta_inf, funnel size at t = 0 [m (1-3), rad (4-6)].
  Vector6 eta_0 = vector6(2.0, 2.0, 2.0, 1.0, 1.0, 1.0);
  //! eta_inf > 0, funnel size as t -> infinity [m, rad].
  Vector6 eta_inf = vector6(0.01, 0.01, 0.01, 0.02, 0.02, 0.02);
  //! a > 0, decay rate of the funnel [1/s].
  Vector6 a = vector6(0.055, 0.055, 0.055, 0.1, 0.1, 0.1);
  //! alpha > 0, eta_l = -alpha o eta [-].
  Vector6 alpha = vector6(5.0, 5.0, 7.0, 1.0, 1.0, 1.0);
  //! beta > 0, eta_u = beta o eta [-].
  Vector6 beta = vector6(5.0, 5.0, 7.0, 1.2, 1.2, 1.2);
  //! Throws std::invalid_argument naming the first invalid field and its value.
  void validate() const;
};

//! eta, its bounds and their first and second time derivatives at one time.
template <typename T>
struct FunnelStateT {
  Vector6T<T> eta, eta_dot, eta_ddot;
  Vector6T<T> lower, lower_dot, lower_ddot;  //!< eta_l = -alpha o eta and derivatives
  Vector6T<T> upper, upper_dot, upper_ddot;  //!< eta_u = beta o eta and derivatives
};
using FunnelState = FunnelStateT<double>;

//! eta_i(t) = (eta_i0 - eta_i_inf) exp(-a_i t) + eta_i_inf, eta_l = -alpha eta, eta_u = beta eta.
class Funnel {
 public:
  explicit Funnel(const FunnelParameters& parameters = FunnelParameters{});
  const FunnelParameters& parameters() const { return parameters_; }
  //! Writes eta, eta_l, eta_u and their exact derivatives at t into out.
  void evaluate(double t, FunnelState& out) const;

 private:
  FunnelParameters parameters_;
};

//! Quantities of the transformation (8)-(12) at one state.
template <typename S>
struct TransformStateT {
  Vector6T<S> z;              //!< (pi/2)(2e - eta_u - eta_l)/(eta_u - eta_l), |z| < pi/2 inside
  Vector6T<S> epsilon;        //!< epsilon_e = tan z, Eq. (8)
  Vector6T<S> T;              //!< d eps / d e = pi sec^2 z / (eta_u - eta_l), Eq. (10)
  Vector6T<S> d_eps_d_upper;  //!< d eps / d eta_u
  Vector6T<S> d_eps_d_lower;  //!< d eps / d eta_l
  Vector6T<S> Psi;            //!< Psi of Eq. (9)
};
using TransformState = TransformStateT<double>;

//! The error transformation epsilon = rho^{-1}(e) of (7)-(8) and its derivatives (9)-(12).
class ErrorTransform {
 public:
  //! Evaluates (8)-(10) at the error e inside the funnel f. Returns the index of the first
  //! axis with |z_i| >= pi/2 (a funnel breach: z is complete, the other fields of breached
  //! axes are left unset), or -1.
  static int evaluate(const Vector6& e, const FunnelState& f, TransformState& out);
  //! e = rho(epsilon), Eq. (7).
  static Vector6 inverse(const Vector6& epsilon, const FunnelState& f);
};

}  // namespace auvfunnel
