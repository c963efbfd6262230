// The disturbance of docs/spec.md §1.2 written once over the scalar type (scalar.hpp).
#pragma once

#include "auvfunnel/environment.hpp"
#include "numerics/scalar.hpp"
#include "numerics/vector_math.hpp"

namespace auvfunnel::generic {

//! delta(t) = amplitude o sin(frequency t + phase) of docs/spec.md §1.2 (Environment::disturbance)
//! for parameters P with the members of EnvironmentParameters, at t (double, or lanes of times).
template <typename T, typename P, typename Out, typename Time = double>
AUVFUNNEL_ALWAYS_INLINE void disturbance(const P& p, const Time& t, Out& d) {
  T argument[6], sine[6], cosine[6];
  for (int i = 0; i < 6; ++i) argument[i] = p.disturbance_frequency(i) * t + p.disturbance_phase(i);
  vmath::sin_cos<6>(argument, sine, cosine);
  for (int i = 0; i < 6; ++i) d(i) = p.disturbance_amplitude(i) * sine[i];
}

}  // namespace auvfunnel::generic
