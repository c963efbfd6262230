//! \file state_layout.hpp
//! \brief Where each quantity sits: the blocks of the closed-loop state s (docs/spec.md §3) and
//! the 79 entries of the network input x_hat (docs/spec.md §2), as constants and as one table
//! (bound to Python as auvfunnel.state_layout() and auvfunnel.network_input_layout()).
#pragma once

#include <vector>

#include "auvfunnel/common.hpp"

namespace auvfunnel {

//! Offsets of the blocks of the closed-loop state s (docs/spec.md §3): ClosedLoop::state().
namespace layout {
constexpr int q = 0, nu = 6, l1 = 12, l2 = 18, W = 24, V = W + (kHidden + 1) * kAxes,
              F = V + kInputs * kHidden, p_hat = F + 2 * kRules * kAxes, size = p_hat + 6;
static_assert(size == 618, "docs/spec.md §3: the closed-loop state has 618 numbers");
}  // namespace layout
using StateVector = Eigen::Matrix<double, layout::size, 1>;

//! Offsets of the blocks of the network input x_hat in (18) (docs/spec.md §2): [1, epsilon,
//! l2/k_o, nu_hat, tau_prev, eta_l, eta_l_dot, eta_l_ddot, eta_u, eta_u_dot, eta_u_ddot, q,
//! q_d_dot, q_d_ddot]; every block but the bias has 6 entries.
namespace input_layout {
constexpr int bias = 0, epsilon = 1, epsilon_dot_hat = 7, nu_hat = 13, tau_prev = 19,
              eta_lower = 25, eta_lower_dot = 31, eta_lower_ddot = 37, eta_upper = 43,
              eta_upper_dot = 49, eta_upper_ddot = 55, q = 61, q_desired_dot = 67,
              q_desired_ddot = 73, size = 79;
static_assert(size == kInputs, "docs/spec.md §2: x_hat has 79 entries");
}  // namespace input_layout

//! One block of a layout: its name, first entry and number of entries.
struct LayoutBlock {
  const char* name;
  int offset;
  int size;
};
//! The blocks of the closed-loop state s in order (q, nu, l1, l2, W, V, F, p_hat).
const std::vector<LayoutBlock>& state_layout();
//! The blocks of the network input x_hat in order (bias, epsilon, ..., q_desired_ddot).
const std::vector<LayoutBlock>& network_input_layout();

}  // namespace auvfunnel
