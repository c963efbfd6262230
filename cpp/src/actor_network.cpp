#include "auvfunnel/actor_network.hpp"

namespace auvfunnel {

void ActorParameters::validate() const {
  detail::require_nonnegative("gamma_w", gamma_w);
  detail::require_nonnegative("delta_w", delta_w);
  detail::require_nonnegative("gamma_v", gamma_v);
  detail::require_nonnegative("delta_v", delta_v);
}

ActorNetwork::ActorNetwork(const ActorParameters& parameters) : parameters_(parameters) {
  parameters_.validate();
}

double ActorNetwork::logistic(double xi) {
  if (xi >= 0.0) return 1.0 / (1.0 + std::exp(-xi));
  const double e = std::exp(xi);
  return e / (1.0 + e);
}

void ActorNetwork::evaluate(const NetworkInput& x_hat, const ConstOutputWeightsMap& W,
                            const ConstInputWeightsMap& V, ActorState& out) {
  out.xi.noalias() = V.transpose() * x_hat;
  evaluate_hidden(W, out);
}

void ActorNetwork::evaluate_hidden(const ConstOutputWeightsMap& W, ActorState& out) {
  out.sigma(0) = 1.0;
  out.sigma_prime_xi(0) = 0.0;
  for (int j = 0; j < kHidden; ++j) {
    const double s = logistic(out.xi(j));
    out.sigma(j + 1) = s;
    out.sigma_prime_diagonal(j) = s * (1.0 - s);
    out.sigma_prime_xi(j + 1) = out.sigma_prime_diagonal(j) * out.xi(j);
  }
  out.output.noalias() = W.transpose() * out.sigma;
}

Eigen::Matrix<double, kHidden + 1, kHidden> ActorNetwork::sigma_prime(const ActorState& state) {
  Eigen::Matrix<double, kHidden + 1, kHidden> m =
      Eigen::Matrix<double, kHidden + 1, kHidden>::Zero();
  m.bottomRows<kHidden>() = state.sigma_prime_diagonal.asDiagonal();
  return m;
}

Vector6 ActorNetwork::input_weight_signal(const ActorState& state, const Vector6& s_x,
                                          const ConstOutputWeightsMap& W) const {
  // S_x^T W^T sigma' = (sigma'^T W S_x)^T; sigma'^T W = diag(sigma'_j) W(1:, :).
  return parameters_.gamma_v *
         state.sigma_prime_diagonal.cwiseProduct(W.bottomRows<kHidden>() * s_x);
}

void ActorNetwork::output_weight_derivative(const ActorState& state, const Vector6& s_x,
                                            const ConstOutputWeightsMap& W,
                                            OutputWeightsMap W_dot) const {
  const double gw = parameters_.gamma_w;
  const HiddenVector w_direction = gw * (state.sigma - state.sigma_prime_xi);
  const double w_leak = parameters_.delta_w * gw;
  for (int j = 0; j < kAxes; ++j) W_dot.col(j) = s_x(j) * w_direction - w_leak * W.col(j);
}

void ActorNetwork::weight_derivatives(const NetworkInput& x_hat, const ActorState& state,
                                      const Vector6& s_x, const ConstOutputWeightsMap& W,
                                      const ConstInputWeightsMap& V, OutputWeightsMap W_dot,
                                      InputWeightsMap V_dot) const {
  output_weight_derivative(state, s_x, W, W_dot);
  const Vector6 hidden_signal = input_weight_signal(state, s_x, W);
  const double v_leak = input_weight_leak();
  // Column by column, one fused pass each (outer product minus leakage).
  for (int j = 0; j < kHidden; ++j) V_dot.col(j) = hidden_signal(j) * x_hat - v_leak * V.col(j);
}

}  // namespace auvfunnel
