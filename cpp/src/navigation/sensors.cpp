// The sensor models of docs/spec.md §14.
#include "auvfunnel/sensors.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace auvfunnel {

namespace {

constexpr double kWholeTolerance = 1e-9;
constexpr std::uint64_t kGoldenGamma = 0x9E3779B97F4A7C15ull;

std::string field(const char* sensor, const char* name) {
  return std::string("sensors.") + sensor + "." + name;
}

// round(x) when x is a whole number within 1e-9, else -1.
long whole(double x) {
  const double r = std::round(x);
  return std::abs(x - r) <= kWholeTolerance ? long(r) : -1;
}

void check_rate(const char* sensor, double rate, double dt) {
  detail::require_finite(field(sensor, "rate"), rate);
  detail::require_nonnegative(field(sensor, "rate"), rate);
  if (rate > 0.0 && whole(1.0 / (rate * dt)) < 1)
    detail::fail(field(sensor, "rate"),
                 "must give a sample period 1/rate that is a whole multiple of dt = " +
                     detail::format_number(dt) + " s",
                 rate);
}

void check_latency(const char* sensor, double latency, double dt) {
  detail::require_finite(field(sensor, "latency"), latency);
  detail::require_nonnegative(field(sensor, "latency"), latency);
  if (whole(latency / dt) < 0)
    detail::fail(field(sensor, "latency"),
                 "must be a whole multiple of dt = " + detail::format_number(dt) + " s", latency);
}

void check_nonnegative(const char* sensor, const char* name, double v) {
  detail::require_finite(field(sensor, name), v);
  detail::require_nonnegative(field(sensor, name), v);
}

void check_probability(const char* sensor, const char* name, double v) {
  check_nonnegative(sensor, name, v);
  if (v > 1.0) detail::fail(field(sensor, name), "must be a probability in [0, 1]", v);
}

void check_rotation(const char* sensor, const Matrix3& r) {
  detail::require_finite(field(sensor, "rotation"), r);
  const double orthogonality = (r.transpose() * r - Matrix3::Identity()).cwiseAbs().maxCoeff();
  if (orthogonality > 1e-9)
    detail::fail(field(sensor, "rotation"),
                 "must be a rotation matrix (R^T R = I within 1e-9; the largest deviation shown)",
                 orthogonality);
  const double det = r.determinant();
  if (std::abs(det - 1.0) > 1e-9)
    detail::fail(field(sensor, "rotation"),
                 "must be a proper rotation (det R = +1; a reflection has -1; det shown)", det);
}

double wrap_angle(double a) {
  // to (-pi, pi]
  a = std::remainder(a, 2.0 * kPi);
  if (a <= -kPi) a += 2.0 * kPi;
  return a;
}

long steps_of(double seconds, double dt) { return std::lround(seconds / dt); }

}  // namespace

void ImuParameters::validate(double dt) const {
  check_rate("imu", rate, dt);
  check_latency("imu", latency, dt);
  detail::require_finite(field("imu", "position"), position);
  check_rotation("imu", rotation);
  detail::require_finite(field("imu", "gravity"), gravity);
  check_nonnegative("imu", "gyro_noise_density", gyro_noise_density);
  check_nonnegative("imu", "gyro_bias_turn_on", gyro_bias_turn_on);
  check_nonnegative("imu", "gyro_bias_instability", gyro_bias_instability);
  check_nonnegative("imu", "gyro_bias_correlation_time", gyro_bias_correlation_time);
  check_nonnegative("imu", "gyro_bias_random_walk", gyro_bias_random_walk);
  detail::require_finite(field("imu", "gyro_scale_error"), gyro_scale_error);
  check_nonnegative("imu", "accel_noise_density", accel_noise_density);
  check_nonnegative("imu", "accel_bias_turn_on", accel_bias_turn_on);
  check_nonnegative("imu", "accel_bias_instability", accel_bias_instability);
  check_nonnegative("imu", "accel_bias_correlation_time", accel_bias_correlation_time);
  check_nonnegative("imu", "accel_bias_random_walk", accel_bias_random_walk);
  detail::require_finite(field("imu", "accel_scale_error"), accel_scale_error);
}

void AhrsParameters::validate(double dt) const {
  check_rate("ahrs", rate, dt);
  check_latency("ahrs", latency, dt);
  detail::require_finite(field("ahrs", "attitude_noise_std"), attitude_noise_std);
  detail::require_nonnegative(field("ahrs", "attitude_noise_std"), attitude_noise_std);
  check_nonnegative("ahrs", "heading_random_walk", heading_random_walk);
}

void DvlParameters::validate(double dt) const {
  check_rate("dvl", rate, dt);
  check_nonnegative("dvl", "min_rate", min_rate);
  if (min_rate > 0.0 && rate > 0.0 && min_rate > rate)
    detail::fail(field("dvl", "min_rate"), "must be <= rate (the fastest rate)", min_rate);
  detail::require_positive(field("dvl", "rate_altitude"), rate_altitude);
  check_latency("dvl", latency, dt);
  detail::require_finite(field("dvl", "position"), position);
  check_rotation("dvl", rotation);
  check_nonnegative("dvl", "noise_std", noise_std);
  check_nonnegative("dvl", "noise_proportional", noise_proportional);
  detail::require_finite(field("dvl", "scale_error"), scale_error);
  check_nonnegative("dvl", "min_altitude", min_altitude);
  if (std::isnan(max_altitude) || !(max_altitude >= min_altitude))
    detail::fail(field("dvl", "max_altitude"), "must be >= min_altitude", max_altitude);
  check_nonnegative("dvl", "dropout_rate", dropout_rate);
  check_nonnegative("dvl", "dropout_duration", dropout_duration);
  check_probability("dvl", "outlier_probability", outlier_probability);
  check_nonnegative("dvl", "outlier_std", outlier_std);
}

void DepthParameters::validate(double dt) const {
  check_rate("depth", rate, dt);
  check_latency("depth", latency, dt);
  detail::require_finite(field("depth", "position"), position);
  check_nonnegative("depth", "noise_std", noise_std);
  detail::require_finite(field("depth", "offset"), offset);
}

void UsblParameters::validate(double dt) const {
  check_rate("usbl", rate, dt);
  check_latency("usbl", latency, dt);
  detail::require_finite(field("usbl", "position"), position);
  detail::require_finite(field("usbl", "transceiver_position"), transceiver_position);
  check_nonnegative("usbl", "noise_std", noise_std);
  check_nonnegative("usbl", "noise_range_fraction", noise_range_fraction);
  detail::require_finite(field("usbl", "sound_speed"), sound_speed);
  detail::require_positive(field("usbl", "sound_speed"), sound_speed);
  check_probability("usbl", "dropout_probability", dropout_probability);
  check_probability("usbl", "outlier_probability", outlier_probability);
  check_nonnegative("usbl", "outlier_std", outlier_std);
}

bool SensorSuite::any() const {
  return imu.rate > 0.0 || ahrs.rate > 0.0 || dvl.rate > 0.0 || depth.rate > 0.0 || usbl.rate > 0.0;
}

void SensorSuite::validate(double dt) const {
  imu.validate(dt);
  ahrs.validate(dt);
  dvl.validate(dt);
  depth.validate(dt);
  usbl.validate(dt);
}

const char* sensor_name(SensorId id) {
  switch (id) {
    case SensorId::imu:
      return "imu";
    case SensorId::ahrs:
      return "ahrs";
    case SensorId::dvl:
      return "dvl";
    case SensorId::depth:
      return "depth";
    case SensorId::usbl:
      return "usbl";
    default:
      return "?";
  }
}

std::uint64_t sensor_seed(std::uint64_t seed, int j) {
  std::uint64_t z = seed + std::uint64_t(j) * kGoldenGamma;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

int sensor_width(SensorId id) {
  switch (id) {
    case SensorId::imu:
      return 6;
    case SensorId::depth:
      return 1;
    default:
      return 3;
  }
}

// ---------------------------------------------------------------------------------------------

Sensors::Sensors(const SensorSuite& suite, double dt, double seabed_depth, long total_steps)
    : suite_(suite), dt_(dt), seabed_(seabed_depth) {
  suite_.validate(dt);
  const double rates[kSensorCount] = {suite.imu.rate, suite.ahrs.rate, suite.dvl.rate,
                                      suite.depth.rate, suite.usbl.rate};
  const double latencies[kSensorCount] = {suite.imu.latency, suite.ahrs.latency, suite.dvl.latency,
                                          suite.depth.latency, suite.usbl.latency};
  for (int j = 0; j < kSensorCount; ++j) {
    period_steps_[std::size_t(j)] = rates[j] > 0.0 ? whole(1.0 / (rates[j] * dt)) : 0;
    latency_steps_[std::size_t(j)] = steps_of(latencies[j], dt);
    SensorRecord& r = records_[std::size_t(j)];
    r.width = sensor_width(SensorId(j));
    if (period_steps_[std::size_t(j)] > 0) {
      const std::size_t rows = std::size_t(total_steps / period_steps_[std::size_t(j)] + 2);
      r.t.resize(rows);
      r.arrival.resize(rows);
      r.value.resize(rows * std::size_t(r.width));
      r.valid.resize(rows);
    }
  }
  imu_steps_ = period_steps_[0];
  reset();
}

void Sensors::reset() {
  for (int j = 0; j < kSensorCount; ++j) {
    generators_[std::size_t(j)] = NormalGenerator(sensor_seed(suite_.seed, j + 1));
    records_[std::size_t(j)].size = 0;
    records_[std::size_t(j)].delivered = 0;
    next_step_[std::size_t(j)] = 0;
  }
  deliver_cursor_ = 0;
  imu_started_ = false;
  gyro_on_.setZero();
  gyro_gm_.setZero();
  gyro_rw_.setZero();
  accel_on_.setZero();
  accel_gm_.setZero();
  accel_rw_.setZero();
  heading_bias_ = 0.0;
  last_heading_bias_ = 0.0;
  last_imu_bias_.setZero();
  imu_sum_.setZero();
  imu_now_.setZero();
  imu_nu_.setZero();
  dvl_dropout_until_ = -std::numeric_limits<double>::infinity();
  dvl_last_t_ = std::numeric_limits<double>::quiet_NaN();
}

bool Sensors::due(long k) const {
  for (int j = 0; j < kSensorCount; ++j)
    if (period_steps_[std::size_t(j)] > 0 && k == next_step_[std::size_t(j)]) return true;
  return false;
}

void Sensors::push(SensorId id, double t, double arrival, const double* value, bool valid) {
  SensorRecord& r = records_[int(id)];
  const std::size_t row = std::size_t(r.size);
  r.t[row] = t;
  r.arrival[row] = arrival;
  for (int c = 0; c < r.width; ++c) r.value[row * std::size_t(r.width) + std::size_t(c)] = value[c];
  r.valid[row] = valid ? 1 : 0;
  ++r.size;
}

namespace {
// One triad of the IMU (docs/spec.md §14.1): bias b_k, then the steps to b_{k+1}.
void bias_step(NormalGenerator& g, double instability, double correlation_time, double random_walk,
               double period, Vector3& gm, Vector3& rw) {
  const double phi = correlation_time > 0.0 ? std::exp(-period / correlation_time) : 0.0;
  const double spread = instability * std::sqrt(1.0 - phi * phi);
  for (int i = 0; i < 3; ++i) {
    const double w = g.next();
    if (correlation_time > 0.0) gm(i) = phi * gm(i) + spread * w;
  }
  const double walk = random_walk * std::sqrt(period);
  for (int i = 0; i < 3; ++i) rw(i) += walk * g.next();
}
}  // namespace

void Sensors::accumulate(long k, const Vector6& nu, const Kinematics& kinematics) {
  const ImuParameters& p = suite_.imu;
  const Vector3 v1 = nu.head<3>(), omega = nu.tail<3>();
  Eigen::Matrix<double, 12, 1> terms;
  terms << omega, omega.cross(v1), omega.cross(omega.cross(p.position)),
      kinematics.rotation.transpose() * Vector3(0.0, 0.0, p.gravity);
  if (k == next_step_[0])
    imu_now_ = terms;  // the sample of this step closes the interval (sample())
  else
    imu_sum_ += terms;
}

bool Sensors::sample(long k, const Vector6& q, const Vector6& nu, const Vector6& nu_dot,
                     const Kinematics& kinematics) {
  const double t = double(k) * dt_;
  const Matrix3& rotation = kinematics.rotation;
  const Vector3 v1 = nu.head<3>(), omega = nu.tail<3>();
  auto full = [&](SensorId id) {
    const SensorRecord& r = records_[int(id)];
    return r.size >= long(r.t.size());
  };
  double value[6];

  // IMU (§14.1)
  if (period_steps_[0] > 0 && k == next_step_[0]) {
    if (full(SensorId::imu)) return false;
    const ImuParameters& p = suite_.imu;
    NormalGenerator& g = generators_[0];
    const double period = double(period_steps_[0]) * dt_;
    if (!imu_started_) {
      for (int i = 0; i < 3; ++i) gyro_on_(i) = p.gyro_bias_turn_on * g.next();
      for (int i = 0; i < 3; ++i) accel_on_(i) = p.accel_bias_turn_on * g.next();
      for (int i = 0; i < 3; ++i) {
        const double w = g.next();
        gyro_gm_(i) = p.gyro_bias_correlation_time > 0.0 ? p.gyro_bias_instability * w : 0.0;
      }
      for (int i = 0; i < 3; ++i) {
        const double w = g.next();
        accel_gm_(i) = p.accel_bias_correlation_time > 0.0 ? p.accel_bias_instability * w : 0.0;
      }
      imu_started_ = true;
    }
    Vector3 f_s, omega_s;
    if (p.interval_average && k > 0) {
      // The means over (t_k - T, t_k]: of nu_dot exactly (nu_k - nu_{k-n}) / T, of the other
      // terms by the trapezoid rule over the interval's steps.
      const Eigen::Matrix<double, 12, 1> mean =
          (imu_sum_ + 0.5 * imu_now_) / double(period_steps_[0]);
      const Vector6 nu_dot_mean = (nu - imu_nu_) / period;
      const Vector3 a_mount = nu_dot_mean.head<3>() + mean.segment<3>(3) +
                              nu_dot_mean.tail<3>().cross(p.position) + mean.segment<3>(6);
      f_s = p.rotation.transpose() * (a_mount - mean.segment<3>(9));
      omega_s = p.rotation.transpose() * mean.head<3>();
    } else {
      const Vector3 omega_dot = nu_dot.tail<3>();
      const Vector3 gravity_n(0.0, 0.0, p.gravity);
      const Vector3 a_mount = nu_dot.head<3>() + omega.cross(v1) + omega_dot.cross(p.position) +
                              omega.cross(omega.cross(p.position));
      f_s = p.rotation.transpose() * (a_mount - rotation.transpose() * gravity_n);
      omega_s = p.rotation.transpose() * omega;
    }
    if (p.interval_average) {  // the next interval starts here
      imu_sum_ = 0.5 * imu_now_;
      imu_nu_ = nu;
    }
    const double sigma_g = p.gyro_noise_density * std::sqrt(suite_.imu.rate);
    const double sigma_a = p.accel_noise_density * std::sqrt(suite_.imu.rate);
    const Vector3 bias_g = gyro_on_ + gyro_gm_ + gyro_rw_;
    const Vector3 bias_a = accel_on_ + accel_gm_ + accel_rw_;
    last_imu_bias_ << bias_g, bias_a;
    for (int i = 0; i < 3; ++i)
      value[i] = (1.0 + p.gyro_scale_error(i)) * omega_s(i) + bias_g(i) + sigma_g * g.next();
    for (int i = 0; i < 3; ++i)
      value[3 + i] = (1.0 + p.accel_scale_error(i)) * f_s(i) + bias_a(i) + sigma_a * g.next();
    bias_step(g, p.gyro_bias_instability, p.gyro_bias_correlation_time, p.gyro_bias_random_walk,
              period, gyro_gm_, gyro_rw_);
    bias_step(g, p.accel_bias_instability, p.accel_bias_correlation_time, p.accel_bias_random_walk,
              period, accel_gm_, accel_rw_);
    push(SensorId::imu, t, t + double(latency_steps_[0]) * dt_, value, true);
    next_step_[0] += period_steps_[0];
  }

  // AHRS (§14.2)
  if (period_steps_[1] > 0 && k == next_step_[1]) {
    if (full(SensorId::ahrs)) return false;
    const AhrsParameters& p = suite_.ahrs;
    NormalGenerator& g = generators_[1];
    const double period = double(period_steps_[1]) * dt_;
    value[0] = q(3) + p.attitude_noise_std(0) * g.next();
    value[1] = q(4) + p.attitude_noise_std(1) * g.next();
    value[2] = wrap_angle(q(5) + heading_bias_ + p.attitude_noise_std(2) * g.next());
    last_heading_bias_ = heading_bias_;
    heading_bias_ += p.heading_random_walk * std::sqrt(period) * g.next();
    push(SensorId::ahrs, t, t + double(latency_steps_[1]) * dt_, value, true);
    next_step_[1] += period_steps_[1];
  }

  // DVL (§14.3)
  if (period_steps_[2] > 0 && k == next_step_[2]) {
    if (full(SensorId::dvl)) return false;
    const DvlParameters& p = suite_.dvl;
    NormalGenerator& g = generators_[2];
    const double z_mount = q(2) + (rotation * p.position)(2);
    const double altitude = seabed_ - z_mount;  // +inf without a bottom
    const bool lock = altitude >= p.min_altitude && altitude <= p.max_altitude;
    const double fastest = 1.0 / p.rate;
    double period = fastest;
    if (p.min_rate > 0.0) {
      const double slowest = 1.0 / p.min_rate;
      const double fraction =
          std::isfinite(altitude) ? std::clamp(altitude / p.rate_altitude, 0.0, 1.0) : 1.0;
      period = fastest + (slowest - fastest) * fraction;
    }
    const long steps = std::max(1L, long(std::ceil(period / dt_ - kWholeTolerance)));
    const double since = std::isnan(dvl_last_t_) ? fastest : t - dvl_last_t_;
    const double u_dropout = g.uniform(), u_outlier = g.uniform();
    const bool in_dropout = t < dvl_dropout_until_;
    const bool starts =
        !in_dropout && p.dropout_rate > 0.0 && u_dropout < 1.0 - std::exp(-p.dropout_rate * since);
    if (starts) dvl_dropout_until_ = t + p.dropout_duration;
    const bool dropped = in_dropout || starts;
    const Vector3 v_s = p.rotation.transpose() * (v1 + omega.cross(p.position));
    const double sigma = p.noise_std + p.noise_proportional * v_s.norm();
    double noise[3], outlier[3];
    for (double& n : noise) n = g.next();
    for (double& o : outlier) o = g.next();
    const bool is_outlier = u_outlier < p.outlier_probability;
    const bool valid = lock && !dropped;
    for (int i = 0; i < 3; ++i)
      value[i] = valid ? (1.0 + p.scale_error(i)) * v_s(i) + sigma * noise[i] +
                             (is_outlier ? p.outlier_std * outlier[i] : 0.0)
                       : 0.0;
    push(SensorId::dvl, t, t + double(latency_steps_[2]) * dt_, value, valid);
    dvl_last_t_ = t;
    next_step_[2] += steps;
  }

  // Depth (§14.4)
  if (period_steps_[3] > 0 && k == next_step_[3]) {
    if (full(SensorId::depth)) return false;
    const DepthParameters& p = suite_.depth;
    const double z_mount = q(2) + (rotation * p.position)(2);
    value[0] = z_mount + p.offset + p.noise_std * generators_[3].next();
    push(SensorId::depth, t, t + double(latency_steps_[3]) * dt_, value, true);
    next_step_[3] += period_steps_[3];
  }

  // USBL (§14.5)
  if (period_steps_[4] > 0 && k == next_step_[4]) {
    if (full(SensorId::usbl)) return false;
    const UsblParameters& p = suite_.usbl;
    NormalGenerator& g = generators_[4];
    const Vector3 p_mount = q.head<3>() + rotation * p.position;
    const double range = (p_mount - p.transceiver_position).norm();
    const double u_invalid = g.uniform(), u_outlier = g.uniform();
    const double sigma = p.noise_std + p.noise_range_fraction * range;
    double noise[3], outlier[3];
    for (double& n : noise) n = g.next();
    for (double& o : outlier) o = g.next();
    const bool valid = !(u_invalid < p.dropout_probability);
    const bool is_outlier = u_outlier < p.outlier_probability;
    for (int i = 0; i < 3; ++i)
      value[i] =
          valid ? p_mount(i) + sigma * noise[i] + (is_outlier ? p.outlier_std * outlier[i] : 0.0)
                : 0.0;
    const long delay =
        std::max(0L, long(std::ceil((range / p.sound_speed + p.latency) / dt_ - kWholeTolerance)));
    push(SensorId::usbl, t, t + double(delay) * dt_, value, valid);
    next_step_[4] += period_steps_[4];
  }
  return true;
}

bool Sensors::next_delivery(long k, internal::DeliveredSample& out) {
  const double t = double(k) * dt_;
  const double tolerance = 0.5 * dt_;
  for (; deliver_cursor_ < kSensorCount; ++deliver_cursor_) {
    SensorRecord& r = records_[std::size_t(deliver_cursor_)];
    if (r.delivered < r.size && r.arrival[std::size_t(r.delivered)] <= t + tolerance) {
      const std::size_t row = std::size_t(r.delivered++);
      out.sensor = SensorId(deliver_cursor_);
      out.t = r.t[row];
      out.valid = r.valid[row] != 0;
      out.value = r.value.data() + row * std::size_t(r.width);
      return true;
    }
  }
  deliver_cursor_ = 0;  // ready for the next step
  return false;
}

// ---------------------------------------------------------------------------------------------
// Presets (docs/navigation.md: which numbers are datasheet values and which are choices).

SensorSuite SensorSuite::bluerov2() {
  SensorSuite s;
  const double deg = kPi / 180.0;
  // MEMS IMU (ICM-20602-class, as on the BlueROV2's flight controller), 100 Hz.
  s.imu.rate = 100.0;
  s.imu.interval_average = true;  // its output is low-pass filtered and decimated, not a point
  s.imu.gyro_noise_density = 0.004 * deg;             // 0.004 deg/s/sqrt(Hz)
  s.imu.gyro_bias_turn_on = 0.05 * deg;               // after the start-up calibration
  s.imu.gyro_bias_instability = 10.0 * deg / 3600.0;  // 10 deg/h
  s.imu.gyro_bias_correlation_time = 100.0;
  s.imu.accel_noise_density = 100e-6 * 9.81;      // 100 ug/sqrt(Hz)
  s.imu.accel_bias_turn_on = 5e-3 * 9.81;         // 5 mg
  s.imu.accel_bias_instability = 0.05e-3 * 9.81;  // 0.05 mg
  s.imu.accel_bias_correlation_time = 100.0;
  // AHRS (magnetometer heading inside a vehicle with thrusters), 50 Hz.
  s.ahrs.rate = 50.0;
  s.ahrs.attitude_noise_std = Vector3(0.1 * deg, 0.1 * deg, 2.0 * deg);
  s.ahrs.heading_random_walk = 0.002;
  // DVL A50-class: 15 Hz near the bottom (67 ms on the 1 ms grid), 2 Hz at 50 m,
  // bottom lock 0.05-50 m, 1 % of speed.
  s.dvl.rate = 1000.0 / 67.0;
  s.dvl.min_rate = 2.0;
  s.dvl.rate_altitude = 50.0;
  s.dvl.position = Vector3(-0.1, 0.0, 0.15);
  s.dvl.noise_std = 0.002;
  s.dvl.noise_proportional = 0.01;
  s.dvl.min_altitude = 0.05;
  s.dvl.max_altitude = 50.0;
  // Depth, Bar30-class (MS5837-30BA): 20 Hz, 1 cm noise.
  s.depth.rate = 20.0;
  s.depth.position = Vector3(-0.2, 0.0, 0.0);
  s.depth.noise_std = 0.01;
  // Acoustic positioning (Underwater GPS-class): 1 Hz, 0.1 m + 1 % of range, 0.1 s processing.
  s.usbl.rate = 1.0;
  s.usbl.latency = 0.1;
  s.usbl.position = Vector3(0.0, 0.0, -0.1);
  s.usbl.noise_std = 0.1;
  s.usbl.noise_range_fraction = 0.01;
  s.usbl.dropout_probability = 0.05;
  return s;
}

SensorSuite SensorSuite::work_class() {
  SensorSuite s;
  const double deg = kPi / 180.0;
  // FOG-grade INS IMU, 200 Hz: ARW 0.005 deg/sqrt(h), bias stability 0.01 deg/h.
  s.imu.rate = 200.0;
  s.imu.interval_average = true;  // an INS IMU outputs angle and velocity increments
  s.imu.gyro_noise_density = 0.005 * deg / 60.0;
  s.imu.gyro_bias_turn_on = 0.01 * deg / 3600.0;
  s.imu.gyro_bias_instability = 0.01 * deg / 3600.0;
  s.imu.gyro_bias_correlation_time = 3600.0;
  s.imu.accel_noise_density = 20e-6 * 9.81;
  s.imu.accel_bias_turn_on = 50e-6 * 9.81;
  s.imu.accel_bias_instability = 20e-6 * 9.81;
  s.imu.accel_bias_correlation_time = 3600.0;
  // the INS attitude output, 50 Hz
  s.ahrs.rate = 50.0;
  s.ahrs.attitude_noise_std = Vector3(0.01 * deg, 0.01 * deg, 0.05 * deg);
  // work-class DVL (600 kHz-class): 5 Hz, 1 Hz at 90 m, 0.2 % of speed, lock 0.7-90 m
  s.dvl.rate = 5.0;
  s.dvl.min_rate = 1.0;
  s.dvl.rate_altitude = 90.0;
  s.dvl.position = Vector3(0.0, 0.0, 0.3);
  s.dvl.noise_std = 0.001;
  s.dvl.noise_proportional = 0.002;
  s.dvl.min_altitude = 0.7;
  s.dvl.max_altitude = 90.0;
  // quartz depth sensor, 10 Hz, 1 cm
  s.depth.rate = 10.0;
  s.depth.noise_std = 0.01;
  // USBL, 1 Hz, 0.2 % of slant range, 0.2 s processing
  s.usbl.rate = 1.0;
  s.usbl.latency = 0.2;
  s.usbl.noise_std = 0.05;
  s.usbl.noise_range_fraction = 0.002;
  s.usbl.dropout_probability = 0.02;
  return s;
}

}  // namespace auvfunnel
