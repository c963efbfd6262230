#include "auvfunnel/observer.hpp"

#include <complex>

#include "control/observer_generic.hpp"

namespace auvfunnel {

void ObserverParameters::validate() const {
  detail::require_positive("k_o", k_o);
  detail::require_positive("lambda_1", lambda_1);
}

double ObserverParameters::fastest_pole() const {
  // Roots of k_o^2 s^2 + lambda_1 k_o s + 1 = 0: s = (-lambda_1 +- sqrt(lambda_1^2 - 4)) / (2 k_o).
  const std::complex<double> root = std::sqrt(std::complex<double>(lambda_1 * lambda_1 - 4.0, 0.0));
  const double a = std::abs((-lambda_1 + root) / (2.0 * k_o));
  const double b = std::abs((-lambda_1 - root) / (2.0 * k_o));
  return std::max(a, b);
}

HighGainObserver::HighGainObserver(const ObserverParameters& parameters) : parameters_(parameters) {
  parameters_.validate();
}

void HighGainObserver::derivative(const Vector6& l1, const Vector6& l2, const Vector6& epsilon,
                                  Vector6& l1_dot, Vector6& l2_dot) const {
  generic::observer_derivative(1.0 / parameters_.k_o, parameters_.lambda_1, l1.data(), l2.data(),
                               epsilon.data(), l1_dot.data(), l2_dot.data());
}

}  // namespace auvfunnel
