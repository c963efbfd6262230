// The high-gain observer (21)-(22) written once over the scalar type (scalar.hpp).
#pragma once

#include "numerics/scalar.hpp"

namespace auvfunnel::generic {

//! The high-gain observer (21)-(22): l1_dot = l2 / k_o, l2_dot = (-lambda_1 l2 - l1 + eps) / k_o
//! (as products with inverse_k_o = 1 / k_o).
template <typename T>
AUVFUNNEL_ALWAYS_INLINE void observer_derivative(const T& inverse_k_o, const T& lambda_1,
                                                 const T* l1, const T* l2, const T* epsilon,
                                                 T* l1_dot, T* l2_dot) {
  for (int i = 0; i < 6; ++i) {
    l1_dot[i] = l2[i] * inverse_k_o;
    l2_dot[i] = (-lambda_1 * l2[i] - l1[i] + epsilon[i]) * inverse_k_o;
  }
}

}  // namespace auvfunnel::generic
