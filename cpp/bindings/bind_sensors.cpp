// Bindings of the sensors and the navigation filter's settings (docs/spec.md §14-15).
#include "auvfunnel/closed_loop.hpp"
#include "auvfunnel/navigation.hpp"
#include "auvfunnel/sensors.hpp"
#include "bind_helpers.hpp"

namespace auvfunnel::bindings {

namespace {
template <typename T, typename Class>
void bind_rate_latency(Class& c) {
  c.def_readwrite("rate", &T::rate, "Samples per second; 0 = off; 1/(rate dt) whole [Hz].");
  c.def_readwrite("latency", &T::latency, "Delivery delay, a whole multiple of dt [s].");
}
}  // namespace

void bind_sensors(py::module_& m) {
  py::class_<ImuParameters> imu(m, "ImuParameters",
                                "Strapdown IMU: angular rate and specific force at its mount, "
                                "with white noise, turn-on, Gauss-Markov and random-walk biases "
                                "and scale errors (docs/spec.md §14.1). Off (rate 0) by default.");
  imu.def(py::init<>(), "Off, noiseless.");
  bind_rate_latency<ImuParameters>(imu);
  eigen_field(imu, "position", &ImuParameters::position, "Mount r in the body frame [m].");
  eigen_field(imu, "rotation", &ImuParameters::rotation,
              "R_s, sensor frame -> body frame (a rotation matrix) [-].");
  imu.def_readwrite("gravity", &ImuParameters::gravity, "g of g_n = (0, 0, g) [m/s^2].");
  imu.def_readwrite("gyro_noise_density", &ImuParameters::gyro_noise_density,
                    "White rate noise density N_g [rad/s/sqrt(Hz)].");
  imu.def_readwrite("gyro_bias_turn_on", &ImuParameters::gyro_bias_turn_on,
                    "Std of the constant turn-on gyro bias [rad/s].");
  imu.def_readwrite("gyro_bias_instability", &ImuParameters::gyro_bias_instability,
                    "Stationary std of the Gauss-Markov gyro bias [rad/s].");
  imu.def_readwrite("gyro_bias_correlation_time", &ImuParameters::gyro_bias_correlation_time,
                    "Correlation time of that bias; 0 = no Gauss-Markov term [s].");
  imu.def_readwrite("gyro_bias_random_walk", &ImuParameters::gyro_bias_random_walk,
                    "Gyro bias random walk K_g [rad/s/sqrt(s)].");
  eigen_field(imu, "gyro_scale_error", &ImuParameters::gyro_scale_error,
              "Scale error s of (1 + s) o omega [-].");
  imu.def_readwrite("accel_noise_density", &ImuParameters::accel_noise_density,
                    "White specific-force noise density N_a [m/s^2/sqrt(Hz)].");
  imu.def_readwrite("accel_bias_turn_on", &ImuParameters::accel_bias_turn_on,
                    "Std of the constant turn-on accelerometer bias [m/s^2].");
  imu.def_readwrite("accel_bias_instability", &ImuParameters::accel_bias_instability,
                    "Stationary std of the Gauss-Markov accelerometer bias [m/s^2].");
  imu.def_readwrite("accel_bias_correlation_time", &ImuParameters::accel_bias_correlation_time,
                    "Correlation time of that bias; 0 = no Gauss-Markov term [s].");
  imu.def_readwrite("accel_bias_random_walk", &ImuParameters::accel_bias_random_walk,
                    "Accelerometer bias random walk [m/s^2/sqrt(s)].");
  eigen_field(imu, "accel_scale_error", &ImuParameters::accel_scale_error,
              "Scale error of the accelerometers [-].");
  imu.def_readwrite("interval_average", &ImuParameters::interval_average,
                    "True: each sample reads the mean of the true rate and specific force over "
                    "the interval that ends at it (a strapdown IMU's increments, a MEMS IMU's "
                    "decimation filter); False (default): their values at t_k "
                    "(docs/spec.md §14.1).");
  imu.def("validate", &ImuParameters::validate, py::arg("dt"),
          "Raise ValueError naming the first invalid field and its value.");
  add_repr(imu, "ImuParameters");

  py::class_<AhrsParameters> ahrs(m, "AhrsParameters",
                                  "Roll, pitch and heading with noise and a heading random walk "
                                  "(docs/spec.md §14.2). Off by default.");
  ahrs.def(py::init<>(), "Off, noiseless.");
  bind_rate_latency<AhrsParameters>(ahrs);
  eigen_field(ahrs, "attitude_noise_std", &AhrsParameters::attitude_noise_std,
              "Std of the roll, pitch and heading noise [rad].");
  ahrs.def_readwrite("heading_random_walk", &AhrsParameters::heading_random_walk,
                     "Heading bias random walk [rad/sqrt(s)].");
  ahrs.def("validate", &AhrsParameters::validate, py::arg("dt"),
           "Raise ValueError naming the first invalid field and its value.");
  add_repr(ahrs, "AhrsParameters");

  py::class_<DvlParameters> dvl(m, "DvlParameters",
                                "Doppler velocity log, bottom track: velocity of the mount in "
                                "the sensor frame, bottom lock in an altitude window, an "
                                "altitude-dependent rate, dropouts and outliers (docs/spec.md "
                                "§14.3). Off by default.");
  dvl.def(py::init<>(), "Off, noiseless.");
  bind_rate_latency<DvlParameters>(dvl);
  dvl.def_readwrite("min_rate", &DvlParameters::min_rate,
                    "Rate at rate_altitude and above; 0: a fixed rate [Hz].");
  dvl.def_readwrite("rate_altitude", &DvlParameters::rate_altitude,
                    "Altitude at which the rate falls to min_rate [m].");
  eigen_field(dvl, "position", &DvlParameters::position, "Mount r in the body frame [m].");
  eigen_field(dvl, "rotation", &DvlParameters::rotation, "R_s, sensor -> body frame [-].");
  dvl.def_readwrite("noise_std", &DvlParameters::noise_std, "sigma_0 [m/s].");
  dvl.def_readwrite("noise_proportional", &DvlParameters::noise_proportional,
                    "sigma_p of sigma = sigma_0 + sigma_p |v_s| [-].");
  eigen_field(dvl, "scale_error", &DvlParameters::scale_error, "Scale error s [-].");
  dvl.def_readwrite("min_altitude", &DvlParameters::min_altitude,
                    "Bottom lock from this altitude [m].");
  dvl.def_readwrite("max_altitude", &DvlParameters::max_altitude,
                    "Bottom lock up to this altitude [m].");
  dvl.def_readwrite("dropout_rate", &DvlParameters::dropout_rate,
                    "Dropouts started per second [1/s].");
  dvl.def_readwrite("dropout_duration", &DvlParameters::dropout_duration,
                    "Length of a dropout [s].");
  dvl.def_readwrite("outlier_probability", &DvlParameters::outlier_probability,
                    "Probability of an outlier per sample [-].");
  dvl.def_readwrite("outlier_std", &DvlParameters::outlier_std, "Std of an outlier [m/s].");
  dvl.def("validate", &DvlParameters::validate, py::arg("dt"),
          "Raise ValueError naming the first invalid field and its value.");
  add_repr(dvl, "DvlParameters");

  py::class_<DepthParameters> depth(m, "DepthParameters",
                                    "Pressure depth sensor: depth of the mount with noise and an "
                                    "offset (docs/spec.md §14.4). Off by default.");
  depth.def(py::init<>(), "Off, noiseless.");
  bind_rate_latency<DepthParameters>(depth);
  eigen_field(depth, "position", &DepthParameters::position, "Mount r in the body frame [m].");
  depth.def_readwrite("noise_std", &DepthParameters::noise_std, "Std of the noise [m].");
  depth.def_readwrite("offset", &DepthParameters::offset, "Offset d_0, unknown to the filter [m].");
  depth.def("validate", &DepthParameters::validate, py::arg("dt"),
            "Raise ValueError naming the first invalid field and its value.");
  add_repr(depth, "DepthParameters");

  py::class_<UsblParameters> usbl(m, "UsblParameters",
                                  "USBL / acoustic position fix: the transponder's position with "
                                  "sigma = a + b range, delivered range/c + latency later, "
                                  "invalid fixes and outliers (docs/spec.md §14.5). Off by "
                                  "default.");
  usbl.def(py::init<>(), "Off, noiseless.");
  bind_rate_latency<UsblParameters>(usbl);
  eigen_field(usbl, "position", &UsblParameters::position,
              "Transponder mount r in the body frame [m].");
  eigen_field(usbl, "transceiver_position", &UsblParameters::transceiver_position,
              "Transceiver position p_t, NED [m].");
  usbl.def_readwrite("noise_std", &UsblParameters::noise_std, "a of sigma = a + b rho [m].");
  usbl.def_readwrite("noise_range_fraction", &UsblParameters::noise_range_fraction,
                     "b of sigma = a + b rho [-].");
  usbl.def_readwrite("sound_speed", &UsblParameters::sound_speed, "Sound speed c [m/s].");
  usbl.def_readwrite("dropout_probability", &UsblParameters::dropout_probability,
                     "Probability of an invalid fix [-].");
  usbl.def_readwrite("outlier_probability", &UsblParameters::outlier_probability,
                     "Probability of an outlier [-].");
  usbl.def_readwrite("outlier_std", &UsblParameters::outlier_std, "Std of an outlier [m].");
  usbl.def("validate", &UsblParameters::validate, py::arg("dt"),
           "Raise ValueError naming the first invalid field and its value.");
  add_repr(usbl, "UsblParameters");

  py::class_<SensorSuite> suite(m, "SensorSuite",
                                "The vehicle's sensors (docs/spec.md §14): imu, ahrs, dvl, depth, "
                                "usbl and the seed of their generators; all off by default.");
  suite.def(py::init<>(), "Every sensor off.");
  suite.def_readwrite("imu", &SensorSuite::imu, "ImuParameters.");
  suite.def_readwrite("ahrs", &SensorSuite::ahrs, "AhrsParameters.");
  suite.def_readwrite("dvl", &SensorSuite::dvl, "DvlParameters.");
  suite.def_readwrite("depth", &SensorSuite::depth, "DepthParameters.");
  suite.def_readwrite("usbl", &SensorSuite::usbl, "UsblParameters.");
  suite.def_readwrite("seed", &SensorSuite::seed, "Seed of the sensors' generators.");
  suite.def("any", &SensorSuite::any, "True when any sensor is on.");
  suite.def("validate", &SensorSuite::validate, py::arg("dt"),
            "Raise ValueError naming the first invalid field and its value.");
  suite.def_static("bluerov2", &SensorSuite::bluerov2,
                   "A BlueROV2-class suite: MEMS IMU/AHRS, an A50-class DVL, a Bar30-class depth "
                   "sensor, acoustic positioning at 1 Hz (docs/navigation.md gives the sources).");
  suite.def_static("work_class", &SensorSuite::work_class,
                   "A work-class suite: FOG-grade INS IMU, work-class DVL, USBL at 1 Hz with "
                   "0.2 % of slant range (docs/navigation.md).");
  suite.def("copy", [](const SensorSuite& s) { return SensorSuite(s); }, "A deep copy.");
  add_repr(suite, "SensorSuite");

  py::class_<NavigationFilterParameters> nf(
      m, "NavigationFilterParameters",
      "Settings of the error-state EKF of docs/spec.md §15 (initial covariance, gate, history).");
  nf.def(py::init<>(), "The defaults of docs/spec.md §15.");
  eigen_field(nf, "initial_position_std", &NavigationFilterParameters::initial_position_std,
              "sigma_p of P_0 (and of the initial error drawn) [m].");
  eigen_field(nf, "initial_velocity_std", &NavigationFilterParameters::initial_velocity_std,
              "sigma_v of P_0 [m/s].");
  eigen_field(nf, "initial_attitude_std", &NavigationFilterParameters::initial_attitude_std,
              "sigma_theta of P_0 [rad].");
  eigen_field(nf, "initial_accel_bias_std", &NavigationFilterParameters::initial_accel_bias_std,
              "sigma_ba of P_0; a negative entry: the IMU's accel_bias_turn_on [m/s^2].");
  eigen_field(nf, "initial_gyro_bias_std", &NavigationFilterParameters::initial_gyro_bias_std,
              "sigma_bg of P_0; a negative entry: the IMU's gyro_bias_turn_on [rad/s].");
  nf.def_readwrite("initial_heading_bias_std",
                   &NavigationFilterParameters::initial_heading_bias_std,
                   "sigma of the AHRS heading offset b_psi in P_0; 0 (the default): known, "
                   "b_psi,0 = 0 as in the loop's sensor model (the 1e-9 floor) [rad].");
  nf.def_readwrite("gate_probability", &NavigationFilterParameters::gate_probability,
                   "p_g of the chi-square innovation gate; 1 = no gate [-].");
  nf.def_readwrite("history_duration", &NavigationFilterParameters::history_duration,
                   "How far back a delayed sample can be fused [s].");
  nf.def_readwrite("process_noise_scale", &NavigationFilterParameters::process_noise_scale,
                   "Factor on the process noise Q [-].");
  nf.def("validate", &NavigationFilterParameters::validate,
         "Raise ValueError naming the first invalid field and its value.");
  add_repr(nf, "NavigationFilterParameters");

  py::enum_<Navigation>(m, "Navigation",
                        "What the controller's measurement is: the truth or the filter's "
                        "estimate (docs/spec.md §15).")
      .value("truth", Navigation::truth, "The plant's pose (with noise and delay, §8-9).")
      .value("filter", Navigation::filter, "The navigation filter's estimate (§15).");

  m.def(
      "sensor_names",
      [] {
        py::tuple names(kSensorCount);
        for (int j = 0; j < kSensorCount; ++j) names[j] = sensor_name(SensorId(j));
        return names;
      },
      "The sensors' names in their order of sampling and delivery.");
  m.def("chi_square_quantile", &NavigationFilter::chi_square_quantile, py::arg("m"), py::arg("p"),
        "chi2_m(p) for m = 1 or 3, as the filter's gate computes it.");
}

}  // namespace auvfunnel::bindings
