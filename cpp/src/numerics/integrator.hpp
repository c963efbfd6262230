// The classical RK4 step, written once for the plant's RK4 steps: the digital loop's plant step
// (ClosedLoop), the open loop (simulate_open_loop) and the plant lanes of the vector env
// (batch.cpp), over Eigen vectors of double or arrays of RealN lanes. The continuous closed
// loop's step (ClosedLoop::rk4_step_closed_loop and its lanes in batch.cpp) is the one
// documented special case: the same RK4, unrolled so that V_hat advances once per step through
// its stage form (docs/architecture.md, "The continuous step").
#pragma once

#include "numerics/scalar.hpp"

namespace auvfunnel::internal {

//! The state updates of an Eigen state vector: tmp = s + a k and
//! s += sixth (k1 + 2 k2 + 2 k3 + k4), as Eigen evaluates them.
struct EigenRk4Ops {
  template <typename State, typename Time>
  static void stage(State& tmp, const State& s, const State& k, const Time& a) {
    tmp = s + a * k;
  }
  template <typename State, typename Time>
  static void combine(State& s, const State& k1, const State& k2, const State& k3, const State& k4,
                      const Time& sixth) {
    s += sixth * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
};

//! Classical RK4 step of ds/dt = f(t, s) from t to t_next (h = t_next - t): f(index, time,
//! state, derivative) evaluates stage index 1..4 and returns false to abort (the step is then
//! not applied and `failed_stage` tells which stage failed). The last stage is evaluated at
//! t_next exactly, so that callers may reuse time-only signals of it. `Time` is double or a
//! RealN of per-lane times; Ops supplies the two state updates (EigenRk4Ops, or the lanes'
//! kernels). In a function compiled for another target (AVX2, AVX-512), pass f as a functor
//! whose operator() is AUVFUNNEL_ALWAYS_INLINE: a lambda's body is compiled for the default
//! target.
template <typename Ops = EigenRk4Ops, typename Time, typename State, typename F>
AUVFUNNEL_ALWAYS_INLINE bool rk4_step(F&& f, const Time& t, const Time& t_next, State& s, State& k1,
                                      State& k2, State& k3, State& k4, State& tmp,
                                      int& failed_stage) {
  const Time h = t_next - t, half = Time(0.5) * h, t_half = t + half;
  if (!f(1, t, s, k1)) return failed_stage = 1, false;
  Ops::stage(tmp, s, k1, half);
  if (!f(2, t_half, tmp, k2)) return failed_stage = 2, false;
  Ops::stage(tmp, s, k2, half);
  if (!f(3, t_half, tmp, k3)) return failed_stage = 3, false;
  Ops::stage(tmp, s, k3, h);
  if (!f(4, t_next, tmp, k4)) return failed_stage = 4, false;
  Ops::combine(s, k1, k2, k3, k4, h / Time(6.0));
  return true;
}

}  // namespace auvfunnel::internal
