//! \file observer.hpp
//! \brief The high-gain observer (21)-(22) of the transformed error (order 2 per axis, Lemma 1).
#pragma once

#include "auvfunnel/common.hpp"

namespace auvfunnel {

//! High-gain observer parameters. Defaults: the paper's printed k_o = lambda_1 = 10.
struct ObserverParameters {
  //! k_o > 0, the observer's small parameter (poles scale with 1/k_o) [s].
  double k_o = 10.0;
  //! lambda_1 > 0, makes s^2 + lambda_1 s + 1 Hurwitz [-].
  double lambda_1 = 10.0;
  //! Throws std::invalid_argument naming the first invalid field and its value.
  void validate() const;
  //! Magnitude of the fastest observer pole [rad/s], max |root of k_o^2 s^2 + lambda_1 k_o s + 1|.
  double fastest_pole() const;
};

//! k_o l1_dot = l2, k_o l2_dot = -lambda_1 l2 - l1 + epsilon, Eq. (21)-(22);
//! l2/k_o estimates d epsilon/dt (Lemma 1).
class HighGainObserver {
 public:
  explicit HighGainObserver(const ObserverParameters& parameters = ObserverParameters{});
  const ObserverParameters& parameters() const { return parameters_; }
  //! Eq. (21)-(22): writes l1_dot, l2_dot for the observer state (l1, l2) fed with epsilon.
  void derivative(const Vector6& l1, const Vector6& l2, const Vector6& epsilon, Vector6& l1_dot,
                  Vector6& l2_dot) const;
  //! The estimate l2/k_o of d epsilon/dt.
  Vector6 rate_estimate(const Vector6& l2) const { return l2 / parameters_.k_o; }

 private:
  ObserverParameters parameters_;
};

}  // namespace auvfunnel
