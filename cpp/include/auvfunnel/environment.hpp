//! \file environment.hpp
//! \brief The environment: the sinusoidal disturbance delta(t) of docs/spec.md §1.2, a seeded
//! first-order Gauss-Markov ocean current and seeded white measurement noise on the pose q.
#pragma once

#include <limits>

#include "auvfunnel/common.hpp"

namespace auvfunnel {

//! Environment parameters. Defaults: docs/spec.md §1.2 disturbance, current and noise off.
struct EnvironmentParameters {
  //! A, amplitude of delta_i(t) = A_i sin(omega_i t + phase_i) [N (1-3), N m (4-6)].
  Vector6 disturbance_amplitude = vector6(10.0, 10.0, 10.0, 2.0, 2.0, 2.0);
  //! omega >= 0, angular frequency of the disturbance [rad/s].
  Vector6 disturbance_frequency = vector6(0.1, 0.1, 0.2, 0.1, 0.1, 0.2);
  //! Phase of the disturbance [rad]; pi/2 turns sin into the cos of docs/spec.md §1.2.
  Vector6 disturbance_phase = vector6(0.0, kPi / 2, 0.0, 0.0, kPi / 2, 0.0);
  //! Mean of the ocean current, inertial frame [m/s].
  Vector3 current_mean = vector3(0.0, 0.0, 0.0);
  //! Stationary standard deviation of the Gauss-Markov current, per inertial axis [m/s]
  //! (0 = constant current equal to current_mean).
  Vector3 current_std = vector3(0.0, 0.0, 0.0);
  //! T_c > 0, correlation time of the Gauss-Markov current [s].
  double current_time_constant = 100.0;
  //! Standard deviation of white noise added to the measured pose q [m (1-3), rad (4-6)].
  Vector6 measurement_noise_std = vector6(0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
  //! Depth of a flat seabed below the surface, for the DVL's bottom lock (docs/spec.md §14.3);
  //! infinite: no bottom [m].
  double seabed_depth = std::numeric_limits<double>::infinity();
  //! Seed of the current and noise generators (same seed, same numbers on every platform).
  std::uint64_t seed = 0;

  //! Throws std::invalid_argument naming the first invalid field and its value.
  void validate() const;
  //! True when the current or the noise draws random numbers.
  bool stochastic() const {
    return (current_std.array() > 0.0).any() || (measurement_noise_std.array() > 0.0).any();
  }
};

//! A small portable generator of standard normal numbers (splitmix64 + Box-Muller), so that
//! results are identical across compilers and standard libraries.
class NormalGenerator {
 public:
  explicit NormalGenerator(std::uint64_t seed = 0) : state_(seed) {}
  //! Returns the next standard normal number.
  double next();
  //! Returns the next uniform number in (0, 1) (one splitmix64 output; a cached Box-Muller
  //! spare stays for the next normal draw).
  double uniform();

 private:
  std::uint64_t state_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

//! The environment of one run: stateful (current and noise), advanced once per step.
class Environment {
 public:
  explicit Environment(const EnvironmentParameters& parameters = EnvironmentParameters{});

  const EnvironmentParameters& parameters() const { return parameters_; }
  //! delta(t) of docs/spec.md §1.2.
  Vector6 disturbance(double t) const;
  //! Current velocity in the inertial frame, held over the present step [m/s].
  const Vector3& current() const { return current_; }
  //! Measurement noise on q held over the present step.
  const Vector6& measurement_noise() const { return noise_; }
  //! Draws the current and noise for the step [t, t + h] (exact Gauss-Markov discretisation).
  void advance(double h);
  //! Restarts the generators from the seed.
  void reset();

 private:
  EnvironmentParameters parameters_;
  NormalGenerator generator_;
  Vector3 current_;
  Vector6 noise_;
  bool started_ = false;
};

}  // namespace auvfunnel
