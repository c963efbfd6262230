#include "auvfunnel/environment.hpp"

#include "model/environment_generic.hpp"
#include "numerics/vector_math.hpp"

namespace auvfunnel {

void EnvironmentParameters::validate() const {
  using namespace detail;
  require_finite("disturbance_amplitude", disturbance_amplitude);
  require_nonnegative("disturbance_frequency", disturbance_frequency);
  require_finite("disturbance_phase", disturbance_phase);
  require_finite("current_mean", current_mean);
  require_nonnegative("current_std", current_std);
  require_positive("current_time_constant", current_time_constant);
  require_nonnegative("measurement_noise_std", measurement_noise_std);
  if (std::isnan(seabed_depth))
    fail("seabed_depth", "must not be NaN (+inf: no bottom)", seabed_depth);
}

double NormalGenerator::uniform() {
  // splitmix64
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return (double(z >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

double NormalGenerator::next() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double u1 = uniform(), u2 = uniform();
  const double radius = std::sqrt(-2.0 * std::log(u1));
  const double angle = 2.0 * kPi * u2;
  spare_ = radius * std::sin(angle);
  has_spare_ = true;
  return radius * std::cos(angle);
}

Environment::Environment(const EnvironmentParameters& parameters)
    : parameters_(parameters), generator_(parameters.seed) {
  parameters_.validate();
  reset();
}

void Environment::reset() {
  generator_ = NormalGenerator(parameters_.seed);
  current_ = parameters_.current_mean;
  noise_.setZero();
  started_ = false;
}

Vector6 Environment::disturbance(double t) const {
  Vector6 d;
  generic::disturbance<double>(parameters_, t, d);
  return d;
}

void Environment::advance(double h) {
  // The current starts at its mean; each later step applies the exact discretisation of
  // dv = -(v - mean)/T_c dt + sqrt(2/T_c) std dW.
  if (started_) {
    const double decay = std::exp(-h / parameters_.current_time_constant);
    const double spread = std::sqrt(std::max(0.0, 1.0 - decay * decay));
    for (int i = 0; i < 3; ++i) {
      if (parameters_.current_std(i) > 0.0)
        current_(i) = parameters_.current_mean(i) +
                      decay * (current_(i) - parameters_.current_mean(i)) +
                      parameters_.current_std(i) * spread * generator_.next();
    }
  }
  started_ = true;
  for (int i = 0; i < 6; ++i)
    noise_(i) = parameters_.measurement_noise_std(i) > 0.0
                    ? parameters_.measurement_noise_std(i) * generator_.next()
                    : 0.0;
}

}  // namespace auvfunnel
