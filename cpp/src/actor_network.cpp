#include "auvfunnel/actor_network.hpp"

namespace auvfunnel {

void ActorParameters::validate() const {
  detail::require_positive("gamma_w", gamma_w);
  detail::require_nonnegative("delta_w", delta_w);
  detail::require_positive("gamma_v", gamma_v);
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

void ActorNetwork::evaluate(const NetworkInput& x_hat, const OutputWeights& W,
                            const InputWeights& V, ActorState& out) {
  out.xi.noalias() = V.transpose() * x_hat;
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
  Eigen::Matrix<double, kHidden + 1, kHidden> m = Eigen::Matrix<double, kHidden + 1, kHidden>::Zero();
  m.bottomRows<kHidden>() = state.sigma_prime_diagonal.asDiagonal();
  return m;
}

void ActorNetwork::weight_derivatives(const NetworkInput& x_hat, const ActorState& state,
                                      const Vector6& s_x, const OutputWeights& W,
                                      const InputWeights& V, Eigen::Ref<OutputWeights> W_dot,
                                      Eigen::Ref<InputWeights> V_dot) const {
  const double gw = parameters_.gamma_w, gv = parameters_.gamma_v;
  const HiddenVector w_direction = gw * (state.sigma - state.sigma_prime_xi);
  W_dot.noalias() = w_direction * s_x.transpose();
  W_dot.noalias() -= (parameters_.delta_w * gw) * W;
  // S_x^T W^T sigma' = (sigma'^T W S_x)^T; sigma'^T W = diag(sigma'_j) W(1:, :).
  const Vector6 hidden_signal =
      state.sigma_prime_diagonal.cwiseProduct(W.bottomRows<kHidden>() * s_x);
  V_dot.noalias() = (gv * x_hat) * hidden_signal.transpose();
  V_dot.noalias() -= (parameters_.delta_v * gv) * V;
}

}  // namespace auvfunnel
