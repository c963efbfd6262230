//! \file actor_network.hpp
//! \brief The actor: the multilayer neural network (18) and its adaptive laws (32)-(33).
#pragma once

#include "auvfunnel/common.hpp"

namespace auvfunnel {

//! Actor adaptation gains (32)-(33): Gamma_w = gamma_w I_7, Gamma_v = gamma_v I_79.
struct ActorParameters {
  double gamma_w = 0.01;  //!< gamma_w >= 0, learning rate of W_hat [-]
  double delta_w = 1.0;   //!< delta_w >= 0, sigma-modification of W_hat [-]
  double gamma_v = 2.0;   //!< gamma_v >= 0, learning rate of V_hat [-]
  double delta_v = 0.1;   //!< delta_v >= 0, sigma-modification of V_hat [-]
  //! Throws std::invalid_argument naming the first invalid field and its value.
  void validate() const;
};

//! Quantities of the MNN (18) at one input.
template <typename T>
struct ActorStateT {
  Vector6T<T> xi;                    //!< V_hat^T x_hat
  HiddenVectorT<T> sigma;            //!< sigma = [1, sigma_bar(xi_1..6)]
  Vector6T<T> sigma_prime_diagonal;  //!< sigma_bar_j (1 - sigma_bar_j); sigma' = [0; diag(.)]
  HiddenVectorT<T> sigma_prime_xi;   //!< sigma' V_hat^T x_hat = [0; sigma'_j xi_j]
  Vector6T<T> output;                //!< W_hat^T sigma, the actor's estimate of varsigma
};
using ActorState = ActorStateT<double>;

//! The multilayer NN (18): varsigma_hat = W_hat^T sigma(V_hat^T x_hat).
class ActorNetwork {
 public:
  explicit ActorNetwork(const ActorParameters& parameters = ActorParameters{});
  const ActorParameters& parameters() const { return parameters_; }

  //! Overflow-free logistic sigma_bar(xi) = 1/(1 + exp(-xi)).
  static double logistic(double xi);
  //! Evaluates (18) and sigma' at x_hat for the weights (W, V).
  static void evaluate(const NetworkInput& x_hat, const ConstOutputWeightsMap& W,
                       const ConstInputWeightsMap& V, ActorState& out);
  //! Evaluates (18) from out.xi = V^T x_hat already set.
  static void evaluate_hidden(const ConstOutputWeightsMap& W, ActorState& out);
  //! gamma_v sigma'^T W S_x: V_dot = x_hat h^T - delta_v gamma_v V, Eq. (33), with this h.
  Vector6 input_weight_signal(const ActorState& state, const Vector6& reinforcement,
                              const ConstOutputWeightsMap& W) const;
  //! delta_v gamma_v, the leakage rate of V_hat in (33).
  double input_weight_leak() const { return parameters_.delta_v * parameters_.gamma_v; }
  //! sigma' as the 7x6 matrix [0_(1x6); diag(sigma_bar (1 - sigma_bar))].
  static Eigen::Matrix<double, kHidden + 1, kHidden> sigma_prime(const ActorState& state);
  //! Adaptive laws (32)-(33) with reinforcement S_x:
  //! W_dot = Gamma_w (sigma - sigma' V^T x) S_x^T - delta_w Gamma_w W,
  //! V_dot = Gamma_v x (S_x^T W^T sigma') - delta_v Gamma_v V.
  void weight_derivatives(const NetworkInput& x_hat, const ActorState& state,
                          const Vector6& reinforcement, const ConstOutputWeightsMap& W,
                          const ConstInputWeightsMap& V, OutputWeightsMap W_dot,
                          InputWeightsMap V_dot) const;
  //! W_dot of (32) alone.
  void output_weight_derivative(const ActorState& state, const Vector6& reinforcement,
                                const ConstOutputWeightsMap& W, OutputWeightsMap W_dot) const;

 private:
  ActorParameters parameters_;
};

}  // namespace auvfunnel
