//! \file flat_scenario.cpp
//! \brief The FMU's scenario resource reader (flat_scenario.hpp).
#include "flat_scenario.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>

namespace auvfunnel {
namespace fmi {
namespace {

std::string trim(const std::string& s) {
  const auto begin = s.find_first_not_of(" \t\r");
  if (begin == std::string::npos) return "";
  const auto end = s.find_last_not_of(" \t\r");
  return s.substr(begin, end - begin + 1);
}

bool parse_double(const std::string& token, double& out) {
  if (token.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(token.c_str(), &end);
  return end == token.c_str() + token.size();
}

[[noreturn]] void bad(const std::string& key, const std::string& what) {
  throw std::invalid_argument("scenario resource: " + key + ": " + what);
}

std::string format17(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

// The values of one entry, converted with the field's name in every message.
struct Values {
  const FlatEntry& e;
  std::vector<double> numbers() const {
    std::vector<double> out(e.tokens.size());
    for (std::size_t i = 0; i < out.size(); ++i)
      if (!parse_double(e.tokens[i], out[i]))
        bad(e.key, "value " + std::to_string(i + 1) + " ('" + e.tokens[i] + "') is not a number");
    return out;
  }
  std::vector<double> exactly(std::size_t n) const {
    if (e.tokens.size() != n)
      bad(e.key,
          "expected " + std::to_string(n) + " values, got " + std::to_string(e.tokens.size()));
    return numbers();
  }
  double scalar() const { return exactly(1)[0]; }
  long integer() const {
    const double v = scalar();
    if (v != double(long(v))) bad(e.key, "must be a whole number, got " + e.tokens[0]);
    return long(v);
  }
  std::uint64_t unsigned64() const {
    if (e.tokens.size() != 1) bad(e.key, "expected one value");
    char* end = nullptr;
    const unsigned long long v = std::strtoull(e.tokens[0].c_str(), &end, 10);
    if (e.tokens[0].empty() || end != e.tokens[0].c_str() + e.tokens[0].size() ||
        e.tokens[0][0] == '-')
      bad(e.key, "must be a non-negative whole number, got " + e.tokens[0]);
    return std::uint64_t(v);
  }
  std::string word() const {
    if (e.tokens.size() != 1) bad(e.key, "expected one word");
    return e.tokens[0];
  }
  bool boolean() const {
    const std::string w = word();
    if (w == "true" || w == "1") return true;
    if (w == "false" || w == "0") return false;
    bad(e.key, "expected true or false, got " + w);
  }
  template <int N>
  Eigen::Matrix<double, N, 1> vector() const {
    const auto v = exactly(std::size_t(N));
    Eigen::Matrix<double, N, 1> out;
    for (int i = 0; i < N; ++i) out(i) = v[std::size_t(i)];
    return out;
  }
  Matrix3 matrix3() const {  // row-major
    const auto v = exactly(9);
    Matrix3 out;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) out(r, c) = v[std::size_t(3 * r + c)];
    return out;
  }
  Matrix6 matrix6() const {  // row-major
    const auto v = exactly(36);
    Matrix6 out;
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c) out(r, c) = v[std::size_t(6 * r + c)];
    return out;
  }
};

using Setter = std::function<void(Scenario&, const Values&)>;

#define AF_REAL(path) [](Scenario& s, const Values& v) { s.path = v.scalar(); }
#define AF_VEC(path, n) [](Scenario& s, const Values& v) { s.path = v.vector<n>(); }
#define AF_BOOL(path) [](Scenario& s, const Values& v) { s.path = v.boolean(); }

const std::map<std::string, Setter>& setters() {
  static const std::map<std::string, Setter> table = {
      {"q0", AF_VEC(q0, 6)},
      {"nu0", AF_VEC(nu0, 6)},
      {"duration", AF_REAL(duration)},
      {"dt", AF_REAL(dt)},
      {"record_every", [](Scenario& s, const Values& v) { s.record_every = int(v.integer()); }},
      {"control_period", AF_REAL(control_period)},
      {"measurement_delay", AF_REAL(measurement_delay)},
      {"measure_velocity", AF_BOOL(measure_velocity)},
      {"navigation",
       [](Scenario& s, const Values& v) {
         const std::string w = v.word();
         if (w == "truth")
           s.navigation = Navigation::truth;
         else if (w == "filter")
           s.navigation = Navigation::filter;
         else
           bad(v.e.key, "expected truth or filter, got " + w);
       }},
      // the sensors (docs/spec.md §14) and the navigation filter (§15)
      {"sensors.imu.rate", AF_REAL(sensors.imu.rate)},
      {"sensors.imu.latency", AF_REAL(sensors.imu.latency)},
      {"sensors.imu.gravity", AF_REAL(sensors.imu.gravity)},
      {"sensors.imu.gyro_noise_density", AF_REAL(sensors.imu.gyro_noise_density)},
      {"sensors.imu.gyro_bias_turn_on", AF_REAL(sensors.imu.gyro_bias_turn_on)},
      {"sensors.imu.gyro_bias_instability", AF_REAL(sensors.imu.gyro_bias_instability)},
      {"sensors.imu.gyro_bias_correlation_time", AF_REAL(sensors.imu.gyro_bias_correlation_time)},
      {"sensors.imu.gyro_bias_random_walk", AF_REAL(sensors.imu.gyro_bias_random_walk)},
      {"sensors.imu.accel_noise_density", AF_REAL(sensors.imu.accel_noise_density)},
      {"sensors.imu.accel_bias_turn_on", AF_REAL(sensors.imu.accel_bias_turn_on)},
      {"sensors.imu.accel_bias_instability", AF_REAL(sensors.imu.accel_bias_instability)},
      {"sensors.imu.accel_bias_correlation_time", AF_REAL(sensors.imu.accel_bias_correlation_time)},
      {"sensors.imu.accel_bias_random_walk", AF_REAL(sensors.imu.accel_bias_random_walk)},
      {"sensors.imu.position", AF_VEC(sensors.imu.position, 3)},
      {"sensors.imu.gyro_scale_error", AF_VEC(sensors.imu.gyro_scale_error, 3)},
      {"sensors.imu.accel_scale_error", AF_VEC(sensors.imu.accel_scale_error, 3)},
      {"sensors.imu.interval_average", AF_BOOL(sensors.imu.interval_average)},
      {"sensors.imu.rotation",
       [](Scenario& s, const Values& v) { s.sensors.imu.rotation = v.matrix3(); }},
      {"sensors.ahrs.rate", AF_REAL(sensors.ahrs.rate)},
      {"sensors.ahrs.latency", AF_REAL(sensors.ahrs.latency)},
      {"sensors.ahrs.heading_random_walk", AF_REAL(sensors.ahrs.heading_random_walk)},
      {"sensors.ahrs.attitude_noise_std", AF_VEC(sensors.ahrs.attitude_noise_std, 3)},
      {"sensors.dvl.rate", AF_REAL(sensors.dvl.rate)},
      {"sensors.dvl.min_rate", AF_REAL(sensors.dvl.min_rate)},
      {"sensors.dvl.rate_altitude", AF_REAL(sensors.dvl.rate_altitude)},
      {"sensors.dvl.latency", AF_REAL(sensors.dvl.latency)},
      {"sensors.dvl.noise_std", AF_REAL(sensors.dvl.noise_std)},
      {"sensors.dvl.noise_proportional", AF_REAL(sensors.dvl.noise_proportional)},
      {"sensors.dvl.min_altitude", AF_REAL(sensors.dvl.min_altitude)},
      {"sensors.dvl.max_altitude", AF_REAL(sensors.dvl.max_altitude)},
      {"sensors.dvl.dropout_rate", AF_REAL(sensors.dvl.dropout_rate)},
      {"sensors.dvl.dropout_duration", AF_REAL(sensors.dvl.dropout_duration)},
      {"sensors.dvl.outlier_probability", AF_REAL(sensors.dvl.outlier_probability)},
      {"sensors.dvl.outlier_std", AF_REAL(sensors.dvl.outlier_std)},
      {"sensors.dvl.position", AF_VEC(sensors.dvl.position, 3)},
      {"sensors.dvl.scale_error", AF_VEC(sensors.dvl.scale_error, 3)},
      {"sensors.dvl.rotation",
       [](Scenario& s, const Values& v) { s.sensors.dvl.rotation = v.matrix3(); }},
      {"sensors.depth.rate", AF_REAL(sensors.depth.rate)},
      {"sensors.depth.latency", AF_REAL(sensors.depth.latency)},
      {"sensors.depth.noise_std", AF_REAL(sensors.depth.noise_std)},
      {"sensors.depth.offset", AF_REAL(sensors.depth.offset)},
      {"sensors.depth.position", AF_VEC(sensors.depth.position, 3)},
      {"sensors.usbl.rate", AF_REAL(sensors.usbl.rate)},
      {"sensors.usbl.latency", AF_REAL(sensors.usbl.latency)},
      {"sensors.usbl.noise_std", AF_REAL(sensors.usbl.noise_std)},
      {"sensors.usbl.noise_range_fraction", AF_REAL(sensors.usbl.noise_range_fraction)},
      {"sensors.usbl.sound_speed", AF_REAL(sensors.usbl.sound_speed)},
      {"sensors.usbl.dropout_probability", AF_REAL(sensors.usbl.dropout_probability)},
      {"sensors.usbl.outlier_probability", AF_REAL(sensors.usbl.outlier_probability)},
      {"sensors.usbl.outlier_std", AF_REAL(sensors.usbl.outlier_std)},
      {"sensors.usbl.position", AF_VEC(sensors.usbl.position, 3)},
      {"sensors.usbl.transceiver_position", AF_VEC(sensors.usbl.transceiver_position, 3)},
      {"sensors.seed", [](Scenario& s, const Values& v) { s.sensors.seed = v.unsigned64(); }},
      {"filter.initial_position_std", AF_VEC(filter.initial_position_std, 3)},
      {"filter.initial_velocity_std", AF_VEC(filter.initial_velocity_std, 3)},
      {"filter.initial_attitude_std", AF_VEC(filter.initial_attitude_std, 3)},
      {"filter.initial_accel_bias_std", AF_VEC(filter.initial_accel_bias_std, 3)},
      {"filter.initial_gyro_bias_std", AF_VEC(filter.initial_gyro_bias_std, 3)},
      {"filter.initial_heading_bias_std", AF_REAL(filter.initial_heading_bias_std)},
      {"filter.gate_probability", AF_REAL(filter.gate_probability)},
      {"filter.history_duration", AF_REAL(filter.history_duration)},
      {"filter.process_noise_scale", AF_REAL(filter.process_noise_scale)},
      {"vehicle.inertia", [](Scenario& s, const Values& v) { s.vehicle.inertia = v.matrix6(); }},
      {"vehicle.linear_damping",
       [](Scenario& s, const Values& v) { s.vehicle.linear_damping = v.matrix6(); }},
      {"vehicle.quadratic_drag", AF_VEC(vehicle.quadratic_drag, 6)},
      {"vehicle.weight", AF_REAL(vehicle.weight)},
      {"vehicle.buoyancy", AF_REAL(vehicle.buoyancy)},
      {"vehicle.center_of_gravity", AF_VEC(vehicle.center_of_gravity, 3)},
      {"vehicle.center_of_buoyancy", AF_VEC(vehicle.center_of_buoyancy, 3)},
      {"vehicle.tau_max", AF_VEC(vehicle.tau_max, 6)},
      {"vehicle.saturation_ratio", AF_REAL(vehicle.saturation_ratio)},
      {"allocation.method",
       [](Scenario& s, const Values& v) {
         const std::string w = v.word();
         if (w == "pseudo_inverse_clipped")
           s.allocation.method = AllocationMethod::pseudo_inverse_clipped;
         else if (w == "pseudo_inverse_scaled")
           s.allocation.method = AllocationMethod::pseudo_inverse_scaled;
         else if (w == "constrained_least_squares")
           s.allocation.method = AllocationMethod::constrained_least_squares;
         else
           bad(v.e.key, "unknown allocation method " + w);
       }},
      {"allocation.regularization", AF_REAL(allocation.regularization)},
      {"allocation.max_iterations",
       [](Scenario& s, const Values& v) { s.allocation.max_iterations = int(v.integer()); }},
      {"environment.disturbance_amplitude", AF_VEC(environment.disturbance_amplitude, 6)},
      {"environment.disturbance_frequency", AF_VEC(environment.disturbance_frequency, 6)},
      {"environment.disturbance_phase", AF_VEC(environment.disturbance_phase, 6)},
      {"environment.current_mean", AF_VEC(environment.current_mean, 3)},
      {"environment.current_std", AF_VEC(environment.current_std, 3)},
      {"environment.current_time_constant", AF_REAL(environment.current_time_constant)},
      {"environment.measurement_noise_std", AF_VEC(environment.measurement_noise_std, 6)},
      {"environment.seabed_depth", AF_REAL(environment.seabed_depth)},
      {"environment.seed",
       [](Scenario& s, const Values& v) { s.environment.seed = v.unsigned64(); }},
      {"gains.funnel.eta_0", AF_VEC(gains.funnel.eta_0, 6)},
      {"gains.funnel.eta_inf", AF_VEC(gains.funnel.eta_inf, 6)},
      {"gains.funnel.a", AF_VEC(gains.funnel.a, 6)},
      {"gains.funnel.alpha", AF_VEC(gains.funnel.alpha, 6)},
      {"gains.funnel.beta", AF_VEC(gains.funnel.beta, 6)},
      {"gains.observer.k_o", AF_REAL(gains.observer.k_o)},
      {"gains.observer.lambda_1", AF_REAL(gains.observer.lambda_1)},
      {"gains.actor.gamma_w", AF_REAL(gains.actor.gamma_w)},
      {"gains.actor.delta_w", AF_REAL(gains.actor.delta_w)},
      {"gains.actor.gamma_v", AF_REAL(gains.actor.gamma_v)},
      {"gains.actor.delta_v", AF_REAL(gains.actor.delta_v)},
      {"gains.critic.sigma_upper", AF_REAL(gains.critic.sigma_upper)},
      {"gains.critic.sigma_lower", AF_REAL(gains.critic.sigma_lower)},
      {"gains.critic.critic_means", AF_VEC(gains.critic.critic_means, 6)},
      {"gains.critic.gamma_f", AF_REAL(gains.critic.gamma_f)},
      {"gains.critic.delta_f", AF_REAL(gains.critic.delta_f)},
      {"gains.critic.firing_error_only", AF_BOOL(gains.critic.firing_error_only)},
      {"gains.nfrlc.lambda_epsilon", AF_VEC(gains.nfrlc.lambda_epsilon, 6)},
      {"gains.nfrlc.k_p", AF_VEC(gains.nfrlc.k_p, 6)},
      {"gains.nfrlc.k_robust", AF_VEC(gains.nfrlc.k_robust, 4)},
      {"gains.nfrlc.c_r", AF_VEC(gains.nfrlc.c_r, 6)},
      {"gains.nfrlc.q_gain", AF_VEC(gains.nfrlc.q_gain, 6)},
      {"gains.nfrlc.theta", AF_VEC(gains.nfrlc.theta, 6)},
      {"gains.nfrlc.p0", AF_VEC(gains.nfrlc.p0, 6)},
      {"gains.nfrlc.critic_in_reinforcement", AF_BOOL(gains.nfrlc.critic_in_reinforcement)},
      {"gains.nfrlc.critic_in_control", AF_BOOL(gains.nfrlc.critic_in_control)},
      {"gains.nfrlc.h_term", AF_BOOL(gains.nfrlc.h_term)},
      {"gains.nfrlc.input_scale", AF_VEC(gains.nfrlc.input_scale, kInputs)},
      {"gains.nfrlc.tau_prev_applied", AF_BOOL(gains.nfrlc.tau_prev_applied)},
      {"gains.pd.pd_kp", AF_VEC(gains.pd.pd_kp, 6)},
      {"gains.pd.pd_kd", AF_VEC(gains.pd.pd_kd, 6)},
      {"monitors.max_weight_norm", AF_REAL(monitors.max_weight_norm)},
      {"monitors.max_observer_rate", AF_REAL(monitors.max_observer_rate)},
  };
  return table;
}

#undef AF_REAL
#undef AF_VEC
#undef AF_BOOL

// vehicle.thrusters.<i>.<field>
void set_thruster(ThrusterParameters& t, const std::string& field, const Values& v) {
  if (field == "name")
    t.name = v.word();
  else if (field == "position")
    t.position = v.vector<3>();
  else if (field == "direction")
    t.direction = v.vector<3>();
  else if (field == "max_forward")
    t.max_forward = v.scalar();
  else if (field == "max_reverse")
    t.max_reverse = v.scalar();
  else if (field == "force_curve")
    t.force_curve = v.numbers();
  else if (field == "dynamics") {
    const std::string w = v.word();
    if (w == "none")
      t.dynamics = ThrusterDynamics::none;
    else if (w == "first_order")
      t.dynamics = ThrusterDynamics::first_order;
    else if (w == "transfer_function")
      t.dynamics = ThrusterDynamics::transfer_function;
    else
      bad(v.e.key, "unknown thruster dynamics " + w);
  } else if (field == "time_constant")
    t.time_constant = v.scalar();
  else if (field == "numerator")
    t.numerator = v.numbers();
  else if (field == "denominator")
    t.denominator = v.numbers();
  else if (field == "dead_band")
    t.dead_band = v.scalar();
  else
    bad(v.e.key, "unknown thruster field");
}

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

}  // namespace

FlatScenario FlatScenario::parse(const std::string& text) {
  FlatScenario out;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const auto eq = t.find('=');
    if (eq == std::string::npos)
      throw std::invalid_argument("scenario resource: line " + std::to_string(number) +
                                  ": expected 'name = value', got '" + t + "'");
    FlatEntry e;
    e.key = trim(t.substr(0, eq));
    e.line = number;
    std::istringstream values(t.substr(eq + 1));
    std::string token;
    while (values >> token) e.tokens.push_back(token);
    if (e.key.empty())
      throw std::invalid_argument("scenario resource: line " + std::to_string(number) +
                                  ": empty name");
    if (out.index_.count(e.key))
      throw std::invalid_argument("scenario resource: line " + std::to_string(number) + ": " +
                                  e.key + " is given twice");
    out.index_[e.key] = out.entries_.size();
    out.entries_.push_back(std::move(e));
  }
  return out;
}

std::string FlatScenario::text() const {
  std::string out;
  for (const FlatEntry& e : entries_) {
    out += e.key + " =";
    for (const std::string& token : e.tokens) out += " " + token;
    out += "\n";
  }
  return out;
}

const FlatEntry& FlatScenario::entry(const std::string& key) const {
  const auto it = index_.find(key);
  if (it == index_.end()) bad(key, "missing");
  return entries_[it->second];
}

double FlatScenario::number(const std::string& key, std::size_t i) const {
  const FlatEntry& e = entry(key);
  if (i >= e.tokens.size()) bad(key, "has no value " + std::to_string(i + 1));
  double v = 0.0;
  if (!parse_double(e.tokens[i], v)) bad(key, "value '" + e.tokens[i] + "' is not a number");
  return v;
}

void FlatScenario::set_number(const std::string& key, std::size_t i, double value) {
  const auto it = index_.find(key);
  if (it == index_.end()) bad(key, "missing");
  FlatEntry& e = entries_[it->second];
  if (i >= e.tokens.size()) bad(key, "has no value " + std::to_string(i + 1));
  e.tokens[i] = format17(value);
}

std::string FlatScenario::word(const std::string& key) const { return Values{entry(key)}.word(); }

Scenario FlatScenario::scenario() const {
  Scenario s;
  std::string trajectory_kind;
  for (const FlatEntry& e : entries_)
    if (e.key == "trajectory.kind") trajectory_kind = Values{e}.word();
  HelixTrajectory helix;
  ConstantTrajectory constant;
  SinusoidTrajectory sinusoid;
  std::vector<double> table_times, table_poses;
  bool any_trajectory = false;
  const std::string thruster_prefix = "vehicle.thrusters.";
  for (const FlatEntry& e : entries_) {
    const Values v{e};
    if (starts_with(e.key, "fmu.") || e.key == "format_version" || e.key == "trajectory.kind")
      continue;
    if (starts_with(e.key, "trajectory.")) {
      any_trajectory = true;
      const std::string f = e.key.substr(11);
      if (trajectory_kind == "helix") {
        if (f == "radius")
          helix.radius = v.scalar();
        else if (f == "angular_rate")
          helix.angular_rate = v.scalar();
        else if (f == "center")
          helix.center = v.vector<3>();
        else if (f == "climb_rate")
          helix.climb_rate = v.scalar();
        else if (f == "yaw_rate")
          helix.yaw_rate = v.scalar();
        else if (f == "yaw_0")
          helix.yaw_0 = v.scalar();
        else if (f == "roll")
          helix.roll = v.scalar();
        else if (f == "pitch")
          helix.pitch = v.scalar();
        else
          bad(e.key, "unknown helix field");
      } else if (trajectory_kind == "constant") {
        if (f == "pose")
          constant.pose = v.vector<6>();
        else
          bad(e.key, "unknown constant-trajectory field");
      } else if (trajectory_kind == "sinusoid") {
        if (f == "offset")
          sinusoid.offset = v.vector<6>();
        else if (f == "amplitude")
          sinusoid.amplitude = v.vector<6>();
        else if (f == "frequency")
          sinusoid.frequency = v.vector<6>();
        else if (f == "phase")
          sinusoid.phase = v.vector<6>();
        else
          bad(e.key, "unknown sinusoid field");
      } else if (trajectory_kind == "table") {
        if (f == "times")
          table_times = v.numbers();
        else if (f == "poses")
          table_poses = v.numbers();
        else
          bad(e.key, "unknown table-trajectory field");
      } else {
        bad("trajectory.kind",
            "expected helix, constant, sinusoid or table, got '" + trajectory_kind + "'");
      }
      continue;
    }
    if (starts_with(e.key, thruster_prefix)) {
      const std::string rest = e.key.substr(thruster_prefix.size());
      const auto dot = rest.find('.');
      char* end = nullptr;
      const long index = std::strtol(rest.c_str(), &end, 10);
      if (dot == std::string::npos || end != rest.c_str() + dot || index < 0 ||
          index >= kMaxThrusters)
        bad(e.key, "expected vehicle.thrusters.<index>.<field>");
      if (std::size_t(index) >= s.vehicle.thrusters.size())
        s.vehicle.thrusters.resize(std::size_t(index) + 1);
      set_thruster(s.vehicle.thrusters[std::size_t(index)], rest.substr(dot + 1), v);
      continue;
    }
    const auto it = setters().find(e.key);
    if (it == setters().end())
      bad(e.key,
          "not a field the FMU reads (recording settings and the weight record are not part "
          "of an FMU scenario)");
    it->second(s, v);
  }
  if (!trajectory_kind.empty() || any_trajectory) {
    if (trajectory_kind == "helix")
      s.trajectory = helix;
    else if (trajectory_kind == "constant")
      s.trajectory = constant;
    else if (trajectory_kind == "sinusoid")
      s.trajectory = sinusoid;
    else if (trajectory_kind == "table") {
      if (table_poses.size() != 6 * table_times.size())
        bad("trajectory.poses", "expected 6 values per time (" +
                                    std::to_string(6 * table_times.size()) + "), got " +
                                    std::to_string(table_poses.size()));
      std::vector<Vector6> poses(table_times.size());
      for (std::size_t k = 0; k < poses.size(); ++k)
        for (int i = 0; i < 6; ++i) poses[k](i) = table_poses[6 * k + std::size_t(i)];
      s.trajectory = TableTrajectory(table_times, poses);
    } else {
      bad("trajectory.kind", "missing or unknown ('" + trajectory_kind + "')");
    }
  }
  return s;
}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

}  // namespace fmi
}  // namespace auvfunnel
