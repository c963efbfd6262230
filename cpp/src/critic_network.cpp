#include "auvfunnel/critic_network.hpp"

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
  constant_lower_ = -0.5 * double(kInputs) * il * m.cwiseProduct(m);
  constant_upper_ = -0.5 * double(kInputs) * iu * m.cwiseProduct(m);
}

namespace {
// Max-shifted softmax of logits into out (6 entries).
template <typename Out>
void softmax(const Vector6& logits, Out&& out) {
  const double top = logits.maxCoeff();
  double shifted[kRules], v[kRules];
  for (int j = 0; j < kRules; ++j) shifted[j] = logits(j) - top;
  vmath::exp_nonpositive<kRules>(shifted, v);  // the top entry is exp(0) = 1: total >= 1
  double total = 0.0;
  for (int j = 0; j < kRules; ++j) total += v[j];
  const double inverse = 1.0 / total;
  for (int j = 0; j < kRules; ++j) out(j) = v[j] * inverse;
}
}  // namespace

void CriticNetwork::firing_strengths(const NetworkInput& x_hat,
                                     Eigen::Ref<FiringVector> sigma_f) const {
  // -0.5 sum_i (x_i - m_j)^2 / s^2 = -0.5 sum x_i^2 / s^2 + (m_j/s^2) sum x_i - 0.5 n m_j^2/s^2;
  // the first term is the same for every rule and cancels in the normalisation.
  const double sum = x_hat.sum();
  const Vector6 lower = constant_lower_ + sum * linear_coefficient_lower_;
  const Vector6 upper = constant_upper_ + sum * linear_coefficient_upper_;
  softmax(lower, sigma_f.head<kRules>());
  softmax(upper, sigma_f.tail<kRules>());
}

void CriticNetwork::evaluate(const NetworkInput& x_hat, const ConstCriticWeightsMap& F,
                             CriticState& out) const {
  firing_strengths(x_hat, out.sigma_f);
  out.output.noalias() = 0.5 * F.transpose() * out.sigma_f;
}

void CriticNetwork::weight_derivative(const CriticState& state, double filtered_error_norm,
                                      const Vector6& actor_output, const ConstCriticWeightsMap& F,
                                      CriticWeightsMap F_dot) const {
  const double gf = parameters_.gamma_f;
  const FiringVector direction = (gf * filtered_error_norm) * state.sigma_f;
  const double leak = parameters_.delta_f * gf;
  for (int j = 0; j < kAxes; ++j) F_dot.col(j) = actor_output(j) * direction - leak * F.col(j);
}

}  // namespace auvfunnel
