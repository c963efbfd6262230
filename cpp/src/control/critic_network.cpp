#include "auvfunnel/critic_network.hpp"

#include "auvfunnel/actor_network.hpp"
#include "control/networks_generic.hpp"
#include "numerics/input_layer.hpp"
#include "numerics/vector_math.hpp"

namespace auvfunnel {

void CriticParameters::validate() const {
  detail::require_positive("sigma_upper", sigma_upper);
  detail::require_positive("sigma_lower", sigma_lower);
  detail::require_finite("critic_means", critic_means);
  detail::require_nonnegative("gamma_f", gamma_f);
  detail::require_nonnegative("delta_f", delta_f);
}

CriticNetwork::CriticNetwork(const CriticParameters& parameters) : parameters_(parameters) {
  parameters_.validate();
  const double il = 1.0 / (parameters_.sigma_lower * parameters_.sigma_lower);
  const double iu = 1.0 / (parameters_.sigma_upper * parameters_.sigma_upper);
  const Vector6& m = parameters_.critic_means;
  linear_coefficient_lower_ = m * il;
  linear_coefficient_upper_ = m * iu;
  const double n = double(input_count());
  constant_lower_ = -0.5 * n * il * m.cwiseProduct(m);
  constant_upper_ = -0.5 * n * iu * m.cwiseProduct(m);
}

void CriticNetwork::firing_strengths(const NetworkInput& x_hat,
                                     Eigen::Ref<FiringVector> sigma_f) const {
  double moments[2];
  input_layer::input_moments(x_hat.data(), moments);
  firing_strengths_from_sum(firing_sum(x_hat, moments[0]), sigma_f);
}

void CriticNetwork::firing_strengths_from_sum(double sum, Eigen::Ref<FiringVector> sigma_f) const {
  // -0.5 sum_i (x_i - m_j)^2 / s^2 = -0.5 sum x_i^2 / s^2 + (m_j/s^2) sum x_i - 0.5 n m_j^2/s^2;
  // the first term is the same for every rule and cancels in the normalisation.
  double out[2 * kRules];
  generic::critic_firing(constant_lower_, linear_coefficient_lower_, constant_upper_,
                         linear_coefficient_upper_, sum, out);
  for (int j = 0; j < 2 * kRules; ++j) sigma_f(j) = out[j];
}

void CriticNetwork::evaluate(const NetworkInput& x_hat, const ConstCriticWeightsMap& F,
                             CriticState& out) const {
  firing_strengths(x_hat, out.sigma_f);
  vmath::transpose_times12(F.data(), out.sigma_f.data(), 0.5, out.output.data());
}

void CriticNetwork::evaluate_from_sum(double input_sum, const ConstCriticWeightsMap& F,
                                      CriticState& out) const {
  firing_strengths_from_sum(input_sum, out.sigma_f);
  vmath::transpose_times12(F.data(), out.sigma_f.data(), 0.5, out.output.data());
}

void CriticNetwork::weight_derivative(const CriticState& state, double filtered_error_norm,
                                      const Vector6& actor_output, const ConstCriticWeightsMap& F,
                                      CriticWeightsMap F_dot) const {
  const double gf = parameters_.gamma_f;
  generic::critic_weight_derivative<double, 0>(gf, parameters_.delta_f * gf, filtered_error_norm,
                                               state.sigma_f.data(), actor_output.data(), F.data(),
                                               F_dot.data());
}

}  // namespace auvfunnel
