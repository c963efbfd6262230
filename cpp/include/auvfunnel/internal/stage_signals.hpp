//! \file internal/stage_signals.hpp
//! \brief StageSignalsT: every quantity of one evaluation of a built-in law, generic over the
//! scalar type (the lanes evaluate it on RealN). Not part of the API: use StageSignals.
#pragma once

#include "auvfunnel/actor_network.hpp"
#include "auvfunnel/critic_network.hpp"
#include "auvfunnel/funnel.hpp"
#include "auvfunnel/trajectory.hpp"

namespace auvfunnel::internal {

//! Every quantity of one evaluation of the controller at one RK4 stage (generic over the scalar
//! type; the API uses auvfunnel::StageSignals, its double form).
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
  NetworkInputT<T> x_hat;          //!< the 79 inputs of docs/spec.md §2 (input_layout)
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

}  // namespace auvfunnel::internal
