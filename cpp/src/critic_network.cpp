#include "auvfunnel/critic_network.hpp"

#include "auvfunnel/actor_network.hpp"
#include "vector_math.hpp"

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
  // the first term is the same for every rule and cancels in the normalisation. Each half
  // (lower, upper membership) is a max-shifted softmax of these logits.
  const Vector6 lower = constant_lower_ + sum * linear_coefficient_lower_;
  const Vector6 upper = constant_upper_ + sum * linear_coefficient_upper_;
  const double top_lower = lower.maxCoeff(), top_upper = upper.maxCoeff();
  double shifted[2 * kRules], v[2 * kRules];
  for (int j = 0; j < kRules; ++j) {
    shifted[j] = lower(j) - top_lower;
    shifted[kRules + j] = upper(j) - top_upper;
  }
  vmath::map<vmath::Function::exp_nonpositive, 12>(shifted,
                                                   v);  // each top entry is exp(0) = 1: totals >= 1
  double total_lower = 0.0, total_upper = 0.0;
  for (int j = 0; j < kRules; ++j) {
    total_lower += v[j];
    total_upper += v[kRules + j];
  }
  const double inverse_lower = 1.0 / total_lower, inverse_upper = 1.0 / total_upper;
  for (int j = 0; j < kRules; ++j) {
    sigma_f(j) = v[j] * inverse_lower;
    sigma_f(kRules + j) = v[kRules + j] * inverse_upper;
  }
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
  const FiringVector direction = (gf * filtered_error_norm) * state.sigma_f;
  const double leak = parameters_.delta_f * gf;
  vmath::outer_minus_leak12(direction.data(), actor_output.data(), leak, F.data(), F_dot.data());
}

}  // namespace auvfunnel
