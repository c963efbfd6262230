#include "auvfunnel/environment.hpp"
#include "bind_helpers.hpp"

namespace auvfunnel::bindings {

void bind_environment(py::module_& m) {
  py::class_<EnvironmentParameters> p(m, "EnvironmentParameters",
                                      "Disturbance delta(t) of docs/spec.md §1.2, Gauss-Markov "
                                      "current and measurement noise (off by "
                                      "default).");
  p.def(py::init<>(), "docs/spec.md §1.2 defaults, no current, no noise.");
  eigen_field(p, "disturbance_amplitude", &EnvironmentParameters::disturbance_amplitude,
              "A of delta_i = A_i sin(omega_i t + phase_i) [N, N m].");
  eigen_field(p, "disturbance_frequency", &EnvironmentParameters::disturbance_frequency,
              "omega >= 0 [rad/s].");
  eigen_field(p, "disturbance_phase", &EnvironmentParameters::disturbance_phase,
              "phase [rad] (pi/2 gives the cos terms of docs/spec.md §1.2).");
  eigen_field(p, "current_mean", &EnvironmentParameters::current_mean,
              "Mean ocean current, inertial frame [m/s].");
  eigen_field(p, "current_std", &EnvironmentParameters::current_std,
              "Stationary std of the first-order Gauss-Markov current [m/s].");
  p.def_readwrite("current_time_constant", &EnvironmentParameters::current_time_constant,
                  "T_c > 0, correlation time of the current [s].");
  eigen_field(p, "measurement_noise_std", &EnvironmentParameters::measurement_noise_std,
              "Std of white noise on the measured pose q [m, rad].");
  p.def_readwrite("seabed_depth", &EnvironmentParameters::seabed_depth,
                  "Depth of a flat seabed for the DVL's bottom lock; inf = no bottom [m].");
  p.def_readwrite("seed", &EnvironmentParameters::seed, "Seed of the current and noise.");
  p.def("validate", &EnvironmentParameters::validate,
        "Raise ValueError naming the first invalid field and its value.");
  add_repr(p, "EnvironmentParameters");

  py::class_<Environment>(m, "Environment", "The stateful environment of one run.")
      .def(py::init<const EnvironmentParameters&>(),
           py::arg("parameters") = EnvironmentParameters{}, "Validate and seed.")
      .def("disturbance", &Environment::disturbance, py::arg("t"), "delta(t), docs/spec.md §1.2.")
      .def_property_readonly("current", &Environment::current,
                             "Current velocity (inertial) of the present step [m/s].")
      .def_property_readonly("measurement_noise", &Environment::measurement_noise,
                             "Noise on q of the present step.")
      .def("advance", &Environment::advance, py::arg("h"),
           "Draw the current and noise of the next step of length h.")
      .def("reset", &Environment::reset, "Restart the generators from the seed.");
}

}  // namespace auvfunnel::bindings
