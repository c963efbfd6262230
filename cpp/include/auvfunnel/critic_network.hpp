//! \file critic_network.hpp
//! \brief The critic: the interval type-2 fuzzy NN (25)-(26), the reinforcement signal (29) and
//! its adaptive law (34).
#pragma once

#include "auvfunnel/common.hpp"

namespace auvfunnel {

//! Critic parameters. Defaults: the paper's Scenario 1 (Gamma_f = gamma_f I_12).
struct CriticParameters {
  double sigma_upper = 1.0;  //!< upper membership width sigma_bar > 0 (25) [-]
  double sigma_lower = 0.1;  //!< lower membership width sigma_underbar > 0 (25) [-]
  //! m_j, mean of rule j for every input (25) [-].
  Vector6 critic_means = vector6(-10.0, -6.0, -2.0, 2.0, 6.0, 10.0);
  double gamma_f = 1.0;   //!< gamma_f >= 0, learning rate of F_hat (34) [-]
  double delta_f = 0.01;  //!< delta_f >= 0, sigma-modification of F_hat (34) [-]
  //! Ablation (docs/chatter.md). false (the paper, docs/spec.md §2): the memberships (25) run over
  //! all 79 entries of x_hat; true: over the error block epsilon (entries 1..6) only [-]
  bool firing_error_only = false;
  //! Throws std::invalid_argument naming the first invalid field and its value.
  void validate() const;
};

//! Quantities of the IT2FNN at one input.
template <typename T>
struct CriticStateT {
  FiringVectorT<T> sigma_f;  //!< normalised firing strengths [lower (6); upper (6)]
  Vector6T<T> output;        //!< 0.5 F_hat^T sigma_f, Eq. (26)
};
using CriticState = CriticStateT<double>;

//! The IT2FNN critic y = 0.5 F^T sigma_f(x) of (25)-(26).
class CriticNetwork {
 public:
  explicit CriticNetwork(const CriticParameters& parameters = CriticParameters{});
  const CriticParameters& parameters() const { return parameters_; }

  //! Normalised firing strengths in the log domain: softmax_j of
  //! -0.5 sum_i ((x_i - m_j)/sigma)^2, computed from the two sums sum x_i and n m_j^2 (the
  //! common term sum x_i^2 cancels), separately for the lower and upper widths.
  void firing_strengths(const NetworkInput& x_hat, Eigen::Ref<FiringVector> sigma_f) const;
  //! Number of inputs the memberships run over: 79, or 6 with firing_error_only.
  int input_count() const { return parameters_.firing_error_only ? kAxes : kInputs; }
  //! The sum of the inputs the firing strengths depend on: sum of all x_i (input_sum, in
  //! input_layer::input_moments' order), or of epsilon = x_1..x_6 with firing_error_only.
  double firing_sum(const NetworkInput& x_hat, double input_sum) const {
    return parameters_.firing_error_only ? x_hat.segment<kAxes>(1).sum() : input_sum;
  }
  //! The same from input_sum, the sum of the inputs firing_sum() gives.
  void firing_strengths_from_sum(double input_sum, Eigen::Ref<FiringVector> sigma_f) const;
  //! Evaluates sigma_f and the output 0.5 F^T sigma_f.
  void evaluate(const NetworkInput& x_hat, const ConstCriticWeightsMap& F, CriticState& out) const;
  //! The same from input_sum = sum_i x_i. Deprecated (no caller; goes in the next release).
  [[deprecated("no caller; goes in the next release")]] void evaluate_from_sum(
      double input_sum, const ConstCriticWeightsMap& F, CriticState& out) const;
  //! Eq. (34): F_dot = Gamma_f ||eps_f_hat|| sigma_f (W^T sigma)^T - delta_f Gamma_f F.
  void weight_derivative(const CriticState& state, double filtered_error_norm,
                         const Vector6& actor_output, const ConstCriticWeightsMap& F,
                         CriticWeightsMap F_dot) const;

 private:
  CriticParameters parameters_;
  Vector6 linear_coefficient_lower_, linear_coefficient_upper_;  //!< m_j / sigma^2
  Vector6 constant_lower_, constant_upper_;                      //!< -0.5 n m_j^2 / sigma^2
};

//! Reinforcement signal (29): S_x = eps_f_hat + 0.5 ||eps_f_hat|| F_hat^T sigma_f.
inline Vector6 reinforcement_signal(const Vector6& filtered_error, const Vector6& critic_output) {
  return filtered_error + filtered_error.norm() * critic_output;
}

}  // namespace auvfunnel
