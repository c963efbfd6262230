//! \file sensors.hpp
//! \brief What the vehicle's sensors see (docs/spec.md §14): IMU, AHRS, DVL, depth sensor and
//! USBL, each with a rate (0 = off), a mount, a latency and its error model, sampled in the
//! digital loop at whole multiples of h, seeded with the portable generator of §9, and
//! recorded into preallocated tables.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "auvfunnel/common.hpp"
#include "auvfunnel/environment.hpp"
#include "auvfunnel/vehicle.hpp"

namespace auvfunnel {

//! Strapdown IMU: angular rate and specific force at its mount (docs/spec.md §14.1).
struct ImuParameters {
  double rate = 0.0;                        //!< samples per second; 0 = off; 1/(rate h) whole [Hz]
  double latency = 0.0;                     //!< delivery delay, a whole multiple of h [s]
  Vector3 position = Vector3::Zero();       //!< mount r in the body frame [m]
  Matrix3 rotation = Matrix3::Identity();   //!< R_s, sensor frame -> body frame [-]
  double gravity = 9.81;                    //!< g of g_n = (0, 0, g) [m/s^2]
  double gyro_noise_density = 0.0;          //!< N_g, white rate noise [rad/s/sqrt(Hz)]
  double gyro_bias_turn_on = 0.0;           //!< std of the constant turn-on bias [rad/s]
  double gyro_bias_instability = 0.0;       //!< stationary std of the Gauss-Markov bias [rad/s]
  double gyro_bias_correlation_time = 0.0;  //!< tau_b of that bias; 0 = no Gauss-Markov term [s]
  double gyro_bias_random_walk = 0.0;       //!< K_g, bias random walk [rad/s/sqrt(s)]
  Vector3 gyro_scale_error = Vector3::Zero();   //!< s of (1 + s) o omega [-]
  double accel_noise_density = 0.0;             //!< N_a [m/s^2/sqrt(Hz)]
  double accel_bias_turn_on = 0.0;              //!< [m/s^2]
  double accel_bias_instability = 0.0;          //!< [m/s^2]
  double accel_bias_correlation_time = 0.0;     //!< [s]
  double accel_bias_random_walk = 0.0;          //!< [m/s^2/sqrt(s)]
  Vector3 accel_scale_error = Vector3::Zero();  //!< [-]
  //! true: each sample reads the mean of the true rate and specific force over the interval
  //! that ends at it (a strapdown IMU's increments, a MEMS IMU's decimation filter); false:
  //! their values at t_k (docs/spec.md §14.1) [-]
  bool interval_average = false;
  //! Throws std::invalid_argument naming the field (as "sensors.imu.<field>") and the value.
  void validate(double dt) const;
};

//! Attitude and heading reference: roll, pitch, heading (docs/spec.md §14.2).
struct AhrsParameters {
  double rate = 0.0;                             //!< [Hz]; 0 = off
  double latency = 0.0;                          //!< [s]
  Vector3 attitude_noise_std = Vector3::Zero();  //!< std of roll, pitch, heading noise [rad]
  double heading_random_walk = 0.0;              //!< K of the heading bias [rad/sqrt(s)]
  void validate(double dt) const;
};

//! Doppler velocity log, bottom track (docs/spec.md §14.3).
struct DvlParameters {
  double rate = 0.0;                   //!< fastest rate f [Hz]; 0 = off
  double min_rate = 0.0;               //!< rate at rate_altitude and above (0: fixed rate f) [Hz]
  double rate_altitude = 50.0;         //!< a_r, altitude at which the rate falls to min_rate [m]
  double latency = 0.0;                //!< [s]
  Vector3 position = Vector3::Zero();  //!< mount r, body frame [m]
  Matrix3 rotation = Matrix3::Identity();  //!< R_s, sensor frame -> body frame [-]
  double noise_std = 0.0;                  //!< sigma_0 [m/s]
  double noise_proportional = 0.0;         //!< sigma_p of sigma = sigma_0 + sigma_p |v_s| [-]
  Vector3 scale_error = Vector3::Zero();   //!< s [-]
  double min_altitude = 0.0;               //!< bottom lock from [m]
  double max_altitude = std::numeric_limits<double>::infinity();  //!< bottom lock up to [m]
  double dropout_rate = 0.0;         //!< lambda, dropouts started per second [1/s]
  double dropout_duration = 0.0;     //!< length of a dropout [s]
  double outlier_probability = 0.0;  //!< p_o per sample [-]
  double outlier_std = 0.0;          //!< sigma_o of an outlier [m/s]
  void validate(double dt) const;
};

//! Pressure depth sensor (docs/spec.md §14.4).
struct DepthParameters {
  double rate = 0.0;                   //!< [Hz]; 0 = off
  double latency = 0.0;                //!< [s]
  Vector3 position = Vector3::Zero();  //!< mount r, body frame [m]
  double noise_std = 0.0;              //!< [m]
  double offset = 0.0;                 //!< d_0, unknown to the filter [m]
  void validate(double dt) const;
};

//! USBL / acoustic position fix (docs/spec.md §14.5).
struct UsblParameters {
  double rate = 0.0;                               //!< [Hz]; 0 = off
  double latency = 0.0;                            //!< processing latency L [s]
  Vector3 position = Vector3::Zero();              //!< transponder mount r, body frame [m]
  Vector3 transceiver_position = Vector3::Zero();  //!< p_t, NED [m]
  double noise_std = 0.0;                          //!< a of sigma = a + b rho [m]
  double noise_range_fraction = 0.0;               //!< b [-]
  double sound_speed = 1500.0;                     //!< c [m/s]
  double dropout_probability = 0.0;                //!< probability of an invalid fix [-]
  double outlier_probability = 0.0;                //!< [-]
  double outlier_std = 0.0;                        //!< [m]
  void validate(double dt) const;
};

//! The sensors of a vehicle (docs/spec.md §14); every one off by default.
struct SensorSuite {
  ImuParameters imu;
  AhrsParameters ahrs;
  DvlParameters dvl;
  DepthParameters depth;
  UsblParameters usbl;
  std::uint64_t seed = 0;  //!< seed of the sensors' generators (one per sensor, §14)
  //! True when any sensor has a rate > 0.
  bool any() const;
  //! Throws std::invalid_argument naming the first invalid field ("sensors.dvl.rate", ...).
  void validate(double dt) const;
  //! A BlueROV2-class suite: MEMS IMU/AHRS, an A50-class DVL, a Bar30-class depth sensor and
  //! an acoustic positioning system at 1 Hz (docs/navigation.md gives the sources).
  static SensorSuite bluerov2();
  //! A work-class suite: a FOG-grade INS IMU, a work-class DVL, a USBL at 1 Hz with 0.2 % of
  //! slant range (docs/navigation.md).
  static SensorSuite work_class();
};

//! The sensors, in the order they are sampled and delivered.
enum class SensorId : int { imu = 0, ahrs = 1, dvl = 2, depth = 3, usbl = 4, count = 5 };
constexpr int kSensorCount = 5;
const char* sensor_name(SensorId id);
//! The seed of generator j of a suite seeded with `seed` (docs/spec.md §14): splitmix64's j-th
//! output, mix(seed + j * 0x9E3779B97F4A7C15), so that the streams start far apart.
std::uint64_t sensor_seed(std::uint64_t seed, int j);
//! Values per sample: imu 6 (gyro, accel), ahrs 3, dvl 3, depth 1, usbl 3.
int sensor_width(SensorId id);

//! The recorded samples of one sensor: rows in sample order (validity times increasing).
struct SensorRecord {
  std::vector<double> t;        //!< validity time [s]
  std::vector<double> arrival;  //!< delivery time [s]
  std::vector<double> value;    //!< row-major, sensor_width columns
  std::vector<std::uint8_t> valid;
  long size = 0;       //!< rows recorded
  long delivered = 0;  //!< rows already delivered
  int width = 0;
};

namespace internal {
//! One IMU or aiding sample handed to the navigation filter.
struct DeliveredSample {
  SensorId sensor = SensorId::imu;
  double t = 0.0;  //!< validity time [s]
  bool valid = true;
  const double* value = nullptr;  //!< sensor_width values
};
}  // namespace internal

//! The stateful sensors of one run: sample the plant at its steps, record, deliver.
class Sensors {
 public:
  Sensors() = default;
  //! Validates and preallocates the tables for `total_steps` steps of h = dt.
  Sensors(const SensorSuite& suite, double dt, double seabed_depth, long total_steps);
  //! Restarts the generators and empties the tables.
  void reset();
  //! Whether the IMU samples at step k (the loop then computes nu_dot for it).
  bool imu_due(long k) const { return imu_steps_ > 0 && k % imu_steps_ == 0; }
  //! Whether any sensor samples at step k.
  bool due(long k) const;
  //! Whether the IMU averages over its intervals: the loop then calls accumulate() at every
  //! step, before sample().
  bool averaging() const { return imu_steps_ > 0 && suite_.imu.interval_average; }
  //! Adds step k's rate terms to the IMU's interval sums (docs/spec.md §14.1, interval_average).
  void accumulate(long k, const Vector6& nu, const Kinematics& kinematics);
  //! Takes the samples due at step k (t = k h) from the plant's q, nu and (for the IMU) nu_dot
  //! (docs/spec.md §14). Returns false when a table is full (never in a validated run).
  bool sample(long k, const Vector6& q, const Vector6& nu, const Vector6& nu_dot,
              const Kinematics& kinematics);
  //! The next sample due for delivery at step k (arrival <= t_k), in the order IMU, AHRS,
  //! DVL, depth, USBL; false when none is left for this step.
  bool next_delivery(long k, internal::DeliveredSample& out);
  const SensorRecord& record(SensorId id) const { return records_[int(id)]; }
  const SensorSuite& suite() const { return suite_; }
  bool enabled(SensorId id) const { return period_steps_[int(id)] > 0; }
  //! The IMU bias of its last sample b_k: [gyro 3, accel 3] (the truth the filter estimates).
  const Vector6& imu_bias() const { return last_imu_bias_; }
  //! The AHRS heading offset b_psi of its last sample (docs/spec.md §14.2; 0 before the first):
  //! the truth of the filter's heading-offset state.
  double heading_bias() const { return last_heading_bias_; }

 private:
  void push(SensorId id, double t, double arrival, const double* value, bool valid);
  SensorSuite suite_;
  double dt_ = 0.0, seabed_ = std::numeric_limits<double>::infinity();
  long imu_steps_ = 0;
  std::array<long, kSensorCount> period_steps_{}, latency_steps_{}, next_step_{};
  std::array<NormalGenerator, kSensorCount> generators_;
  std::array<SensorRecord, kSensorCount> records_;
  int deliver_cursor_ = 0;
  // IMU bias states
  bool imu_started_ = false;
  Vector3 gyro_on_ = Vector3::Zero(), gyro_gm_ = Vector3::Zero(), gyro_rw_ = Vector3::Zero();
  Vector3 accel_on_ = Vector3::Zero(), accel_gm_ = Vector3::Zero(), accel_rw_ = Vector3::Zero();
  double heading_bias_ = 0.0, last_heading_bias_ = 0.0;
  Vector6 last_imu_bias_ = Vector6::Zero();
  // interval_average: the trapezoid sums of omega, omega x nu_1, omega x (omega x r) and
  // R^T g_n since the last IMU sample, the terms of step k at a sample step, nu at that sample
  Eigen::Matrix<double, 12, 1> imu_sum_ = Eigen::Matrix<double, 12, 1>::Zero();
  Eigen::Matrix<double, 12, 1> imu_now_ = Eigen::Matrix<double, 12, 1>::Zero();
  Vector6 imu_nu_ = Vector6::Zero();
  double dvl_dropout_until_ = -std::numeric_limits<double>::infinity();
  double dvl_last_t_ = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace auvfunnel
