#include "auvfunnel/closed_loop.hpp"

#include <algorithm>

#include "model/vehicle_generic.hpp"
#include "numerics/input_layer.hpp"
#include "numerics/integrator.hpp"
#include "numerics/lane_kernels.hpp"
#include "numerics/lanes.hpp"

#if defined(__GNUC__) || defined(__clang__)
#define AUVFUNNEL_COLD __attribute__((cold, noinline))
#else
#define AUVFUNNEL_COLD
#endif

namespace auvfunnel {

// Elementwise kernels of the RK4 step on the state blocks (portable and AVX2, same bits).
namespace {
using simd::kLanes;
using simd::Lanes;

// The bodies are those of lane_kernels.hpp (written once for double and the batched lanes).
template <int Target>
AUVFUNNEL_ALWAYS_INLINE void stage_state_body(double* dst, const double* s, const double* k,
                                              double a, int n) {
  kernels::stage_state<double, Target>(dst, s, k, a, n);
}
template <int Target>
AUVFUNNEL_ALWAYS_INLINE void combine_body(double* s, const double* k1, const double* k2,
                                          const double* k3, const double* k4, double sixth, int n) {
  kernels::combine<double, Target>(s, k1, k2, k3, k4, sixth, n);
}
template <int Target>
AUVFUNNEL_ALWAYS_INLINE bool all_finite_body(const double* p, int n) {
  return kernels::all_finite<double, Target>(p, n);
}

void stage_state_portable(double* dst, const double* s, const double* k, double a, int n) {
  stage_state_body<0>(dst, s, k, a, n);
}
void combine_portable(double* s, const double* k1, const double* k2, const double* k3,
                      const double* k4, double sixth, int n) {
  combine_body<0>(s, k1, k2, k3, k4, sixth, n);
}
bool all_finite_portable(const double* p, int n) { return all_finite_body<0>(p, n); }
#if AUVFUNNEL_AVX2_KERNELS
AUVFUNNEL_AVX2 void stage_state_avx2(double* dst, const double* s, const double* k, double a,
                                     int n) {
  stage_state_body<1>(dst, s, k, a, n);
}
AUVFUNNEL_AVX2 void combine_avx2(double* s, const double* k1, const double* k2, const double* k3,
                                 const double* k4, double sixth, int n) {
  combine_body<1>(s, k1, k2, k3, k4, sixth, n);
}
AUVFUNNEL_AVX2 bool all_finite_avx2(const double* p, int n) { return all_finite_body<1>(p, n); }
#endif

struct StateKernels {
  decltype(&stage_state_portable) stage_state;
  decltype(&combine_portable) combine;
  decltype(&all_finite_portable) all_finite;
};
const StateKernels& state_kernels() {
#if AUVFUNNEL_AVX2_KERNELS
  static const StateKernels chosen =
      simd::use_avx2()
          ? StateKernels{&stage_state_avx2, &combine_avx2, &all_finite_avx2}
          : StateKernels{&stage_state_portable, &combine_portable, &all_finite_portable};
#else
  static const StateKernels chosen{&stage_state_portable, &combine_portable, &all_finite_portable};
#endif
  return chosen;
}
bool all_finite(const double* p, int n) { return state_kernels().all_finite(p, n); }
}  // namespace

const char* status_name(Status s) {
  switch (s) {
    case Status::running:
      return "running";
    case Status::finished:
      return "finished";
    case Status::funnel_breach:
      return "funnel_breach";
    case Status::diverged:
      return "diverged";
    case Status::singular_attitude:
      return "singular_attitude";
    case Status::controller_error:
      return "controller_error";
    case Status::navigation_failed:
      return "navigation_failed";
  }
  return "unknown";
}

const char* navigation_name(Navigation n) { return n == Navigation::filter ? "filter" : "truth"; }

namespace {
const char* kAxisNames[6] = {"x", "y", "z", "phi", "theta", "psi"};

std::string axis_label(int i) { return "axis " + std::to_string(i) + " (" + kAxisNames[i] + ")"; }

void validate_entries(const std::vector<int>& entries, int size, const char* field) {
  for (std::size_t k = 0; k < entries.size(); ++k)
    if (entries[k] < 0 || entries[k] >= size)
      detail::fail(detail::element(field, int(k)), "must be in [0, " + std::to_string(size) + ")",
                   entries[k]);
}

std::vector<int> all_or(const std::vector<int>& entries, int size) {
  if (!entries.empty()) return entries;
  std::vector<int> all(static_cast<std::size_t>(size));
  for (int i = 0; i < size; ++i) all[std::size_t(i)] = i;
  return all;
}
}  // namespace

void MonitorSettings::validate() const {
  if (!(max_weight_norm > 0.0)) detail::fail("max_weight_norm", "must be > 0", max_weight_norm);
  if (!(max_observer_rate > 0.0))
    detail::fail("max_observer_rate", "must be > 0", max_observer_rate);
}

void WeightRecording::validate() const {
  if (every < 1) detail::fail("weights.every", "must be >= 1", every);
  validate_entries(w_entries, 42, "w_entries");
  validate_entries(v_entries, 474, "v_entries");
}

long Scenario::steps() const { return std::lround(duration / dt); }

void Scenario::validate() const {
  using namespace detail;
  vehicle.validate();
  environment.validate();
  validate_trajectory(trajectory);
  gains.validate();
  require_finite("q0", q0);
  require_finite("nu0", nu0);
  require_positive("dt", dt);
  require_positive("duration", duration);
  if (!(duration >= dt)) fail("duration", "must be >= dt = " + format_number(dt), duration);
  if (double(steps()) > 1e9) fail("duration", "gives more than 1e9 steps of dt", duration);
  if (record_every < 1) fail("record_every", "must be >= 1", record_every);
  // The digital loop's period and delay: whole numbers of RK4 steps.
  auto whole_steps = [&](const char* field, double value) {
    require_nonnegative(field, value);
    const double n = std::round(value / dt);
    if (std::abs(value - n * dt) > 1e-9 * std::max(value, dt))
      fail(field,
           "must be a whole multiple of dt = " + format_number(dt) +
               " s (nearest: " + format_number(n * dt) + " s)",
           value);
  };
  whole_steps("control_period", control_period);
  whole_steps("measurement_delay", measurement_delay);
  allocation.validate();
  weights.validate();
  monitors.validate();
  sensors.validate(dt);
  filter.validate();
  // The recorder preallocates the whole run: refuse what cannot fit instead of failing later.
  {
    const double samples = double(steps()) / record_every + 2.0;
    double doubles = samples * doubles_per_sample();
    if (weights.enabled) {
      const double entries = double(weights.w_entries.empty() ? 42 : weights.w_entries.size()) +
                             double(weights.v_entries.empty() ? 474 : weights.v_entries.size()) +
                             1.0;
      doubles += (double(steps()) / weights.every + 2.0) * entries;
    }
    const double gib = doubles * 8.0 / double(1ull << 30);
    if (gib > kMaxRecordingGiB)
      fail("record_every",
           "with duration " + format_number(duration) + " s and dt " + format_number(dt) +
               " s the recording would take " + format_number(gib) + " GiB (limit " +
               format_number(kMaxRecordingGiB) +
               "): raise record_every or weights.every, disable weights, or shorten the run",
           record_every);
  }
  if (std::abs(std::cos(q0(4))) < kSingularCosine)
    fail("q0[4]", "theta must keep |cos(theta)| >= 1e-6 (J2 is singular at +-90 deg)", q0(4));
  // RK4's stability interval on the negative real axis is |lambda h| <= 2.785.
  const double pole = gains.observer.fastest_pole();
  if (pole * dt > 2.5)
    fail("dt",
         "is too large for the observer's fastest pole " + format_number(pole) +
             " rad/s under RK4 (need dt <= " + format_number(2.5 / pole) + " s)",
         dt);
}

Scenario paper_scenario(int number) {
  Scenario s;
  s.gains = ControllerGains::paper(number);
  return s;
}

ClosedLoop::ClosedLoop(const Scenario& scenario, ControllerKind kind)
    : ClosedLoop(scenario, make_controller(kind)) {}

ClosedLoop::ClosedLoop(const Scenario& scenario, std::shared_ptr<Controller> controller)
    : scenario_(scenario),
      vehicle_((scenario.validate(), scenario.vehicle)),
      environment_(scenario.environment),
      funnel_(scenario.gains.funnel),
      controller_(std::move(controller)) {
  if (!controller_) throw std::invalid_argument("controller: must not be null");
  builtin_ = dynamic_cast<BuiltinController*>(controller_.get());
  config_.total_steps = scenario_.steps();
  config_.noisy = (scenario_.environment.measurement_noise_std.array() > 0.0).any();
  config_.current = scenario_.environment.current_mean.squaredNorm() > 0.0 ||
                    (scenario_.environment.current_std.array() > 0.0).any();
  const double h = scenario_.dt;
  config_.digital = !builtin_ || scenario_.control_period > 0.0;
  config_.control_steps =
      scenario_.control_period > 0.0 ? std::lround(scenario_.control_period / h) : 1;
  config_.delay_steps = std::lround(scenario_.measurement_delay / h);
  if (builtin_ && !config_.digital && config_.delay_steps > 0)
    detail::fail("measurement_delay",
                 "needs control_period > 0 with a built-in controller (the continuous mode "
                 "evaluates the law on the present pose at every RK4 stage)",
                 scenario_.measurement_delay);
  if (builtin_ && config_.digital) {
    // One RK4 step of T_c per update: the dt rule of Scenario::validate applies to T_c.
    const double pole = scenario_.gains.observer.fastest_pole();
    const double period = double(config_.control_steps) * h;
    if (pole * period > 2.5)
      detail::fail("control_period",
                   "is too large for the observer's fastest pole " + detail::format_number(pole) +
                       " rad/s under the built-in laws' RK4 step of T_c (need control_period <= " +
                       detail::format_number(2.5 / pole) + " s)",
                   scenario_.control_period);
  }

  // Assumption 1: the initial error lies strictly inside the funnel.
  DesiredState d0;
  evaluate_trajectory(scenario_.trajectory, 0.0, d0);
  FunnelState f0;
  funnel_.evaluate(0.0, f0);
  const Vector6 e0 = scenario_.q0 - d0.pose;
  for (int i = 0; i < 6; ++i)
    if (!(e0(i) > f0.lower(i) && e0(i) < f0.upper(i)))
      throw std::invalid_argument(
          "q0: the initial error on " + axis_label(i) + " is e = " + detail::format_number(e0(i)) +
          ", outside the funnel (eta_lower = " + detail::format_number(f0.lower(i)) +
          ", eta_upper = " + detail::format_number(f0.upper(i)) +
          ") at t = 0; Assumption 1 needs eta_lower < e(0) < eta_upper: move q0 or widen "
          "eta_0/alpha/beta");
  controller_->reset(scenario_);
  config_.enforces_funnel = controller_->enforces_funnel();
  run_.state.setZero();
  run_.state.segment<6>(layout::q) = scenario_.q0;
  run_.state.segment<6>(layout::nu) = scenario_.nu0;
  if (builtin_) builtin_->initial_state(e0, f0, run_.state);
  run_.min_margin.setConstant(std::numeric_limits<double>::infinity());
  if (config_.digital) {
    run_.history_q.assign(std::size_t(config_.delay_steps + 1), Vector6::Zero());
    run_.history_nu.assign(std::size_t(config_.delay_steps + 1), Vector6::Zero());
    run_.measurement.period = double(config_.control_steps) * h;
    run_.measurement.has_velocity = scenario_.measure_velocity;
    run_.control_signals.transform.epsilon.setZero();
    run_.control_signals.nu_hat.setZero();
    run_.control_signals.observer_error.setZero();
    run_.control_signals.filtered_error_hat.setZero();
    run_.control_signals.reinforcement.setZero();
    run_.control_signals.rho.setZero();
    run_.control_signals.critic.sigma_f.setZero();
    run_.control_signals.critic.output.setZero();
    run_.control_signals.critic_sum = 0.0;
  }

  if (!scenario_.vehicle.thrusters.empty()) {
    actuator_ = ThrusterActuator(scenario_.vehicle.thrusters, scenario_.allocation, h);
    config_.thrusters = true;
  }

  // Sensors and the navigation filter (docs/spec.md §14-15): sampled loops only.
  config_.sensors = scenario_.sensors.any();
  config_.filter = scenario_.navigation == Navigation::filter;
  if (config_.sensors && !config_.digital)
    detail::fail("sensors",
                 "need the digital loop: set control_period > 0 (the continuous mode evaluates "
                 "the law at every RK4 stage, between sensor samples; control_period shown)",
                 scenario_.control_period);
  if (config_.filter) {
    if (!config_.digital)
      throw std::invalid_argument(
          "navigation: 'filter' needs the digital loop: set control_period > 0 (the continuous "
          "mode has no sample instants for the filter's estimate)");
    if (config_.noisy)
      detail::fail("environment.measurement_noise_std",
                   "must be 0 with navigation = filter (the noise of the estimate comes from the "
                   "sensors; the largest std shown)",
                   scenario_.environment.measurement_noise_std.maxCoeff());
  }
  if (config_.sensors)
    sensors_ =
        Sensors(scenario_.sensors, h, scenario_.environment.seabed_depth, config_.total_steps);
  if (config_.filter) {
    filter_ = NavigationFilter(scenario_.sensors, scenario_.filter, h, config_.total_steps);
    filter_.start(filter_.initial_estimate(scenario_.q0, scenario_.nu0), scenario_.q0(5));
    const std::size_t rows = std::size_t(config_.total_steps / scenario_.record_every + 2);
    navigation_.q_estimate.resize(6 * rows);
    navigation_.nu_estimate.resize(6 * rows);
    navigation_.estimate_std.resize(std::size_t(NavigationFilter::kErrorSize) * rows);
    navigation_.e_estimated.resize(6 * rows);
    navigation_.navigation_error.resize(std::size_t(NavigationFilter::kErrorSize) * rows);
    navigation_.nees.resize(rows);
  }

  config_.w_entries = all_or(scenario_.weights.w_entries, 42);
  config_.v_entries = all_or(scenario_.weights.v_entries, 474);
  const int every = scenario_.record_every;
  const long samples = config_.total_steps / every + 2;
  const long weight_samples =
      scenario_.weights.enabled ? config_.total_steps / scenario_.weights.every + 2 : 0;
  recorder_ = Recorder(int(samples), int(weight_samples), int(config_.w_entries.size()),
                       int(config_.v_entries.size()), actuator_.size());
  run_.status.message = "running";
}

bool ClosedLoop::evaluate(double t, const StateVector& s, const Vector6& tau_prev,
                          StageSignals& out, StateVector& ds) const {
  if (!builtin_)
    throw std::logic_error(
        "ClosedLoop.evaluate: needs a built-in controller (the law of a user controller is not a "
        "function of the closed-loop state)");
  const Vector6 q = s.segment<6>(layout::q);
  Attitude attitude;
  attitude.set(q);
  Kinematics kin;
  if (!kin.set(attitude)) return false;
  out.t = t;
  evaluate_trajectory(scenario_.trajectory, t, out.desired);
  funnel_.evaluate(t, out.funnel);
  out.q_measured = q;
  out.disturbance = environment_.disturbance(t);
  if (!builtin_->evaluate(s, kin, tau_prev, vehicle_, out, ds)) return false;
  auto q_dot = ds.segment<6>(layout::q);
  auto nu_dot = ds.segment<6>(layout::nu);
  generic::plant_derivative(vehicle_.constants(), attitude, kin, s.segment<6>(layout::nu),
                            static_cast<const Vector3*>(nullptr), out.tau_applied, out.disturbance,
                            q_dot, nu_dot);
  return true;
}

// The failure paths of a stage (message building), out of line and cold: the hot path of the
// step stays compact.
AUVFUNNEL_COLD bool ClosedLoop::fail_nonfinite_stage(int index, double t) {
  finish(Status::diverged, t, -1, 0.0,
         "diverged: a non-finite pose, velocity or observer state at RK4 stage " +
             std::to_string(index) + " (t = " + detail::format_number(t) + " s)");
  return false;
}

AUVFUNNEL_COLD bool ClosedLoop::fail_singular(double t, double theta, double cos_theta,
                                              bool crossed) {
  finish(Status::singular_attitude, t, 4, cos_theta,
         "attitude singularity: theta = " + detail::format_number(theta) +
             " rad reached +-90 deg (|cos(theta)| = " + detail::format_number(std::abs(cos_theta)) +
             (crossed ? ", crossed within the step" : " < 1e-6") + "), J2 is singular");
  return false;
}

AUVFUNNEL_COLD bool ClosedLoop::fail_singular_measured(double t, double cos_theta) {
  finish(Status::singular_attitude, t, 4, cos_theta,
         "attitude singularity in the measured pose: |cos(theta)| < 1e-6");
  return false;
}

AUVFUNNEL_COLD bool ClosedLoop::fail_breach(double t, const StageSignals& sig) {
  const int i = sig.breach_axis;
  finish(Status::funnel_breach, t, i, sig.e(i),
         "funnel breach on " + axis_label(i) + " at t = " + detail::format_number(t) +
             " s: e = " + detail::format_number(sig.e(i)) + " outside (" +
             detail::format_number(sig.funnel.lower(i)) + ", " +
             detail::format_number(sig.funnel.upper(i)) +
             "), z = " + detail::format_number(sig.transform.z(i)));
  return false;
}

AUVFUNNEL_COLD bool ClosedLoop::fail_diverged(double t, const char* what, const char* hint) {
  finish(Status::diverged, t, -1, 0.0,
         std::string("diverged: ") + what + " at t = " + detail::format_number(t) + " s" + hint);
  return false;
}

bool ClosedLoop::track_margins(double t, const StageSignals& sig) {
  return track_margins(t, sig.e.data(), sig.funnel.lower.data(), sig.funnel.upper.data());
}

namespace {
// The funnel margins of e (docs/spec.md §6) into min_margin and first_breach_time; false when
// an error is on or outside its funnel. (The true error's and, with the filter, the estimated
// error's records.)
bool update_margins(double t, const double* e, const double* lower, const double* upper,
                    Vector6& min_margin, double& first_breach_time) {
  bool breached = false;
  for (int i = 0; i < 6; ++i) {
    const double width = upper[i] - lower[i];
    const double margin = std::min(upper[i] - e[i], e[i] - lower[i]) / width;
    min_margin(i) = std::min(min_margin(i), margin);
    breached = breached || margin <= 0.0;
  }
  if (breached && first_breach_time < 0.0) first_breach_time = t;
  return !breached;
}
}  // namespace

bool ClosedLoop::track_margins(double t, const double* e, const double* lower,
                               const double* upper) {
  return update_margins(t, e, lower, upper, run_.min_margin, run_.first_breach_time);
}

bool ClosedLoop::stage(int index, double t, const StateVector& s, StateVector& ds,
                       const internal::StageForm* stage_form) {
  StageSignals& sig = run_.signals;
  // A non-finite stage state (an overflowing intermediate stage) is a divergence, not a breach.
  if (!all_finite(s.data(), layout::W)) return fail_nonfinite_stage(index, t);
  const Vector6 q = s.segment<6>(layout::q);
  const Vector6 nu = s.segment<6>(layout::nu);
  Attitude attitude;
  Kinematics kin;
  // A stage whose cos(theta) has the other sign than at the step's start crossed theta = +-90
  // deg between two evaluations: as singular as landing on it.
  // (stage 1 starts the step: no crossing yet, its cos(theta) is the step's start)
  bool crossed = false;
  const bool singular = generic::plant_attitude(q.data(), index == 1 ? 0.0 : run_.cos_theta_start,
                                                attitude, kin, crossed);
  if (index == 1) run_.cos_theta_start = attitude.cos_theta;
  if (singular) return fail_singular(t, q(4), attitude.cos_theta, crossed);
  sig.t = t;
  // The signals of time alone (q_d, funnel, delta) stay in run_.signals until the time changes: a
  // step evaluates them twice (t + h/2 for stages 2 and 3, t + h for stage 4 and the next
  // step's stage 1), never copied.
  if (!(run_.time_signals_at == t)) {
    evaluate_trajectory(scenario_.trajectory, t, sig.desired);
    funnel_.evaluate(t, sig.funnel);
    sig.disturbance = environment_.disturbance(t);
    run_.time_signals_at = t;
  }
  bool ok;
  if (config_.noisy) {
    sig.q_measured = q + environment_.measurement_noise();
    Attitude measured;
    measured.set(sig.q_measured);
    Kinematics kin_measured;
    if (!kin_measured.set(measured)) return fail_singular_measured(t, measured.cos_theta);
    ok = builtin_->evaluate(s, kin_measured, run_.tau_prev, vehicle_, sig, ds, stage_form);
  } else {
    sig.q_measured = q;
    ok = builtin_->evaluate(s, kin, run_.tau_prev, vehicle_, sig, ds, stage_form);
  }
  // Funnel margin of this step (every step, so that metrics see what samples miss), and of
  // the stage that breached an enforced funnel.
  if (index == 1 || !ok) track_margins(t, sig);
  if (!ok) return fail_breach(t, sig);
  if (config_.thrusters) {
    // The thrusters are sampled at h: stage 1's tau is allocated and its wrench held over the
    // step (the law itself never reads tau_applied).
    if (index == 1 && sig.tau.allFinite()) {
      actuator_.allocate(sig.tau);
      actuator_.step();
    }
    sig.tau_applied = actuator_.wrench();
  }
  auto q_dot = ds.segment<6>(layout::q);
  auto nu_dot = ds.segment<6>(layout::nu);
  generic::plant_derivative(vehicle_.constants(), attitude, kin, nu,
                            config_.current ? &environment_.current() : nullptr, sig.tau_applied,
                            sig.disturbance, q_dot, nu_dot);
  if (index == 1) {
    // Signals of a finite state can still overflow (huge gains): never record them.
    // (in the stage form the V block of ds is not written: its signal h stands for it)
    const bool derivative_finite =
        all_finite(ds.data(), layout::V) &&
        all_finite(ds.data() + layout::F, layout::size - layout::F) &&
        (stage_form ? stage_form->input_signal->allFinite()
                    : all_finite(ds.data() + layout::V, layout::F - layout::V));
    if (!derivative_finite || !sig.tau.allFinite())
      return fail_diverged(t, "the control law or the closed-loop derivative is not finite",
                           " (overflowing gains or weights?)");
    run_.tau_stage1 = sig.tau;
    if (run_.record_now && !record(s, sig))
      return fail_diverged(t, "a recorded signal is not finite", "");
    if (run_.weights_now) record_weights(s, t);
  }
  return true;
}

bool ClosedLoop::record(const StateVector& s, const StageSignals& sig) {
  if (!recorder_.begin_sample()) return true;
  bool finite = std::isfinite(sig.t);
  auto put = [&](Channel c, const auto& v) {
    finite = finite && v.allFinite();
    double* row = recorder_.row(c);
    for (int i = 0; i < v.size(); ++i) row[i] = v(i);
  };
  *recorder_.row(Channel::t) = sig.t;
  put(Channel::q, s.segment<6>(layout::q));
  put(Channel::q_desired, sig.desired.pose);
  put(Channel::e, sig.e);
  put(Channel::eta_lower, sig.funnel.lower);
  put(Channel::eta_upper, sig.funnel.upper);
  put(Channel::epsilon, sig.transform.epsilon);
  put(Channel::nu, s.segment<6>(layout::nu));
  put(Channel::nu_hat, sig.nu_hat);
  put(Channel::observer_error, sig.observer_error);
  put(Channel::filtered_error_hat, sig.filtered_error_hat);
  put(Channel::tau, sig.tau);
  put(Channel::tau_applied, sig.tau_applied);
  put(Channel::p_hat, s.segment<6>(layout::p_hat));
  const Vector3 norms(s.segment<layout::V - layout::W>(layout::W).norm(),
                      s.segment<layout::F - layout::V>(layout::V).norm(),
                      s.segment<layout::p_hat - layout::F>(layout::F).norm());
  finite = finite && norms.allFinite();
  *recorder_.row(Channel::W_norm) = norms(0);
  *recorder_.row(Channel::V_norm) = norms(1);
  *recorder_.row(Channel::F_norm) = norms(2);
  put(Channel::reinforcement, sig.reinforcement);
  put(Channel::rho, sig.rho);
  put(Channel::disturbance, sig.disturbance);
  if (config_.thrusters) {
    const int n = actuator_.size();
    const ThrusterVector* tables[3] = {&actuator_.demand(), &actuator_.command(),
                                       &actuator_.force()};
    for (int k = 0; k < 3; ++k) {
      double* row = recorder_.thruster_row(k);
      for (int i = 0; i < n; ++i) row[i] = (*tables[k])(i);
    }
  }
  put(Channel::critic_firing, sig.critic.sigma_f);
  put(Channel::critic_output, sig.critic.output);
  *recorder_.row(Channel::critic_input_sum) = sig.critic_sum;
  finite = finite && std::isfinite(sig.critic_sum);
  // A row with a non-finite number is not kept (the run then ends as diverged).
  if (!finite) return false;
  recorder_.end_sample();
  return true;
}

void ClosedLoop::record_weights(const StateVector& s, double t) {
  {
    double *w_row, *v_row;
    if (recorder_.begin_weight_sample(t, w_row, v_row)) {
      for (std::size_t k = 0; k < config_.w_entries.size(); ++k)
        w_row[k] = s(layout::W + config_.w_entries[k]);
      for (std::size_t k = 0; k < config_.v_entries.size(); ++k)
        v_row[k] = s(layout::V + config_.v_entries[k]);
      recorder_.end_weight_sample();
    }
  }
}

void ClosedLoop::finish(Status status, double t, int axis, double value, std::string message) {
  run_.status.status = status;
  run_.status.time = t;
  run_.status.axis = axis;
  run_.status.value = value;
  run_.status.message = std::move(message);
}

bool ClosedLoop::check_state(double t) {
  // Digital loop between control updates: only the plant moved (the controller blocks were
  // checked when the last update wrote them).
  if (config_.digital && !run_.controller_state_changed) {
    if (std::isfinite(run_.state.head<12>().squaredNorm())) return true;
    return check_state_failed(t, 0.0);
  }
  run_.controller_state_changed = false;
  const double w2 = run_.state.segment<layout::V - layout::W>(layout::W).squaredNorm();
  const double v2 = run_.input_weights_norm2;  // ||V_hat||^2, from the update of this step
  const double f2 = run_.state.segment<layout::p_hat - layout::F>(layout::F).squaredNorm();
  const double rest2 =
      run_.state.head<layout::W>().squaredNorm() + run_.state.tail<6>().squaredNorm();
  const double bound2 = scenario_.monitors.max_weight_norm * scenario_.monitors.max_weight_norm;
  const double rate =
      (run_.state.segment<6>(layout::l2) / scenario_.gains.observer.k_o).cwiseAbs().maxCoeff();
  // Finite sums of squares imply finite entries; the slow path below names the culprit.
  if (std::isfinite(rest2) && w2 <= bound2 && v2 <= bound2 && f2 <= bound2 &&
      rate <= scenario_.monitors.max_observer_rate)
    return true;
  return check_state_failed(t, rate);
}

AUVFUNNEL_COLD bool ClosedLoop::check_state_failed(double t, double rate) {
  if (!run_.state.allFinite()) {
    int index = 0;
    for (; index < layout::size; ++index)
      if (!std::isfinite(run_.state(index))) break;
    finish(Status::diverged, t, -1, double(index),
           "diverged: a non-finite value in the state (entry " + std::to_string(index) + ")");
    return false;
  }
  const double limit = scenario_.monitors.max_weight_norm;
  const double norms[3] = {run_.state.segment<layout::V - layout::W>(layout::W).norm(),
                           run_.state.segment<layout::F - layout::V>(layout::V).norm(),
                           run_.state.segment<layout::p_hat - layout::F>(layout::F).norm()};
  const char* names[3] = {"||W_hat||_F", "||V_hat||_F", "||F_hat||_F"};
  for (int k = 0; k < 3; ++k)
    if (norms[k] > limit) {
      finish(Status::diverged, t, -1, norms[k],
             std::string("diverged: ") + names[k] + " = " + detail::format_number(norms[k]) +
                 " above max_weight_norm = " + detail::format_number(limit));
      return false;
    }
  if (rate > scenario_.monitors.max_observer_rate) {
    finish(Status::diverged, t, -1, rate,
           "diverged: observer peaking |l2/k_o| = " + detail::format_number(rate) +
               " above max_observer_rate");
    return false;
  }
  return true;
}

namespace {
struct BusyGuard {
  std::atomic<bool>& flag;
  explicit BusyGuard(std::atomic<bool>& f) : flag(f) {
    bool expected = false;
    if (!flag.compare_exchange_strong(expected, true))
      throw std::runtime_error(
          "ClosedLoop: step()/run() called while another thread is running this loop; use one "
          "ClosedLoop per thread");
  }
  ~BusyGuard() { flag.store(false); }
};
}  // namespace

Status ClosedLoop::run(long steps) {
  BusyGuard guard(busy_);
  const auto start = std::chrono::steady_clock::now();
  const double h = scenario_.dt;
  const int every = scenario_.record_every;
  long done = 0;
  while (run_.status.status == Status::running && (steps < 0 || done < steps)) {
    if (run_.step >= config_.total_steps) {
      // Final sample at t_n with the tau_prev of the last step (docs/spec.md §3).
      run_.record_now = true;
      run_.weights_now = scenario_.weights.enabled;
      if (config_.digital)
        digital_step(true);
      else
        stage(1, run_.time, run_.state, work_.k1, nullptr);
      if (run_.status.status == Status::running)
        finish(Status::finished, run_.time, -1, 0.0, "finished");
      break;
    }
    if (config_.current || config_.noisy) environment_.advance(h);
    run_.record_now = run_.step % every == 0;
    run_.weights_now = scenario_.weights.enabled && run_.step % scenario_.weights.every == 0;
    const double t_next = double(run_.step + 1) * h;
    if (config_.digital) {
      if (!digital_step(false)) break;
    } else {
      if (!rk4_step_closed_loop(run_.time, t_next)) break;
      run_.tau_prev = run_.tau_stage1;
    }
    ++run_.step;
    run_.time = t_next;
    ++done;
    if (!check_state(run_.time)) break;
  }
  wall_time_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return run_.status.status;
}

Status ClosedLoop::step() { return run(1); }

bool ClosedLoop::rk4_step_closed_loop(double t, double t_next) {
  // Plain RK4 on [q, nu, l1, l2, W] and [F, p_hat]; V_hat through V_i = a_i V + sum x_j g_ij^T
  // (law (33) is V_dot = x h^T - lambda V), which is the same RK4, never forming V_i or V_dot.
  constexpr int head = layout::V, tail = layout::size - layout::F;
  const double h = t_next - t, half = 0.5 * h, lambda = builtin_->input_weight_leak();
  const double t_half = t + half;
  internal::StageWeights view;
  view.V = run_.state.data() + layout::V;
  Vector6 signal[4];
  internal::StageForm form;
  form.weights = &view;
  auto at = [&](int k) -> const internal::StageForm* {
    form.input_signal = &signal[k];
    form.x_out = &work_.stage_inputs[k];
    return &form;
  };
  // Stage 1: V_1 = V.
  if (!stage(1, t, run_.state, work_.k1, at(0))) return false;
  const StateKernels& kernels = state_kernels();
  // The pose, velocity and observer entries (the next stage's serial chain starts there) in
  // two-double lanes: their derivatives were just stored in pairs, which four-double loads could
  // not take forwarded. The weights in the chosen kernel. (Same for the combination below.)
  constexpr int chain = layout::W;
  auto stage_state = [&](const StateVector& k, double a) {
    stage_state_portable(work_.tmp.data(), run_.state.data(), k.data(), a, chain);
    kernels.stage_state(work_.tmp.data() + chain, run_.state.data() + chain, k.data() + chain, a,
                        head - chain);
    kernels.stage_state(work_.tmp.data() + layout::F, run_.state.data() + layout::F,
                        k.data() + layout::F, a, tail);
  };
  stage_state(work_.k1, half);
  // Stage 2: V_2 = V + (h/2) D_1 = a2 V + x1 g21^T.
  const double a2 = 1.0 - half * lambda;
  const Vector6 g21 = half * signal[0];
  view.alpha = a2;
  view.terms = 1;
  view.x[0] = work_.stage_inputs[0].data();
  view.g[0] = g21.data();
  if (!stage(2, t_half, work_.tmp, work_.k2, at(1))) return false;
  stage_state(work_.k2, half);
  // Stage 3: V_3 = V + (h/2)(x2 h2^T - lambda V_2).
  const double a3 = 1.0 - half * lambda * a2;
  const Vector6 g31 = -half * lambda * g21, g32 = half * signal[1];
  view.alpha = a3;
  view.terms = 2;
  view.x[1] = work_.stage_inputs[1].data();
  view.g[0] = g31.data();
  view.g[1] = g32.data();
  if (!stage(3, t_half, work_.tmp, work_.k3, at(2))) return false;
  stage_state(work_.k3, h);
  // Stage 4: V_4 = V + h (x3 h3^T - lambda V_3).
  const double a4 = 1.0 - h * lambda * a3;
  const Vector6 g41 = -h * lambda * g31, g42 = -h * lambda * g32, g43 = h * signal[2];
  view.alpha = a4;
  view.terms = 3;
  view.x[2] = work_.stage_inputs[2].data();
  view.g[0] = g41.data();
  view.g[1] = g42.data();
  view.g[2] = g43.data();
  if (!stage(4, t_next, work_.tmp, work_.k4, at(3))) return false;
  // Combination s += h/6 (k1 + 2 k2 + 2 k3 + k4).
  const double sixth = h / 6.0;
  combine_portable(run_.state.data(), work_.k1.data(), work_.k2.data(), work_.k3.data(),
                   work_.k4.data(), sixth, chain);
  kernels.combine(run_.state.data() + chain, work_.k1.data() + chain, work_.k2.data() + chain,
                  work_.k3.data() + chain, work_.k4.data() + chain, sixth, head - chain);
  kernels.combine(run_.state.data() + layout::F, work_.k1.data() + layout::F,
                  work_.k2.data() + layout::F, work_.k3.data() + layout::F,
                  work_.k4.data() + layout::F, sixth, tail);
  // V_new = V + h/6 sum_i w_i (x_i h_i^T - lambda V_i) = alpha V + sum_j x_j c_j^T.
  const double alpha = 1.0 - sixth * lambda * (1.0 + 2.0 * a2 + 2.0 * a3 + a4);
  const Vector6 c1 = sixth * (signal[0] - lambda * (2.0 * g21 + 2.0 * g31 + g41));
  const Vector6 c2 = sixth * (2.0 * signal[1] - lambda * (2.0 * g32 + g42));
  const Vector6 c3 = sixth * (2.0 * signal[2] - lambda * g43);
  const Vector6 c4 = sixth * signal[3];
  const double* x_terms[4] = {work_.stage_inputs[0].data(), work_.stage_inputs[1].data(),
                              work_.stage_inputs[2].data(), work_.stage_inputs[3].data()};
  const double* c_terms[4] = {c1.data(), c2.data(), c3.data(), c4.data()};
  run_.input_weights_norm2 =
      input_layer::rank4_update(run_.state.data() + layout::V, alpha, x_terms, c_terms);
  return true;
}

// ---------------------------------------------------------------------------------------------
// internal::LoopAccess: the lane backends' door (the step's operations a lane hands back).

bool internal::LoopAccess::fail_nonfinite_stage(ClosedLoop& l, int index, double t) {
  return l.fail_nonfinite_stage(index, t);
}
bool internal::LoopAccess::fail_singular(ClosedLoop& l, double t, double theta, double cos_theta,
                                         bool crossed) {
  return l.fail_singular(t, theta, cos_theta, crossed);
}
bool internal::LoopAccess::fail_singular_measured(ClosedLoop& l, double t, double cos_theta) {
  return l.fail_singular_measured(t, cos_theta);
}
bool internal::LoopAccess::fail_breach(ClosedLoop& l, double t, const StageSignals& signals) {
  return l.fail_breach(t, signals);
}
bool internal::LoopAccess::fail_diverged(ClosedLoop& l, double t, const char* what,
                                         const char* hint) {
  return l.fail_diverged(t, what, hint);
}
bool internal::LoopAccess::track_margins(ClosedLoop& l, double t, const double* e,
                                         const double* lower, const double* upper) {
  return l.track_margins(t, e, lower, upper);
}
bool internal::LoopAccess::record(ClosedLoop& l, const StateVector& s,
                                  const StageSignals& signals) {
  return l.record(s, signals);
}
void internal::LoopAccess::record_weights(ClosedLoop& l, const StateVector& s, double t) {
  l.record_weights(s, t);
}
void internal::LoopAccess::finish(ClosedLoop& l, Status status, double t, int axis, double value,
                                  std::string message) {
  l.finish(status, t, axis, value, std::move(message));
}
bool internal::LoopAccess::check_state(ClosedLoop& l, double t) { return l.check_state(t); }
void internal::LoopAccess::build_measurement(ClosedLoop& l, double t) { l.build_measurement(t); }

// ---------------------------------------------------------------------------------------------
// The digital loop: tau_k from the measurement of t_k - delay at t_k = k T_c, held (ZOH) over
// [t_k, t_k+1) while the plant alone is integrated by RK4 at dt.

AUVFUNNEL_COLD bool ClosedLoop::fail_controller(double t, const std::string& what) {
  finish(Status::controller_error, t, -1, 0.0,
         "controller_error: " + controller_->name() + " at t = " + detail::format_number(t) +
             " s: " + what);
  return false;
}

void ClosedLoop::build_measurement(double t) {
  // The measurement of t - delay (the first one before that).
  const long back = std::min(run_.step, config_.delay_steps);
  const std::size_t slot = std::size_t((run_.step - back) % (config_.delay_steps + 1));
  run_.measurement.t = t;
  run_.measurement.q = run_.history_q[slot];
  if (run_.measurement.has_velocity) run_.measurement.nu = run_.history_nu[slot];
  run_.measurement.desired = run_.signals.desired;
  run_.measurement.funnel = run_.signals.funnel;
  run_.measurement.tau_applied_previous = run_.tau_applied_held;
}

bool ClosedLoop::hold_command(double t, const Vector6& tau) {
  if (!tau.allFinite()) {
    std::string values;
    for (int i = 0; i < 6; ++i) values += (i ? ", " : "") + detail::format_number(tau(i));
    return fail_controller(t, "update() returned a non-finite tau (" + values + ")");
  }
  run_.tau_command = tau;
  if (config_.thrusters)
    actuator_.allocate(tau);  // its wrench is taken at every plant step (dynamics)
  else
    run_.tau_applied_held = vehicle_.saturate(tau);
  return true;
}

bool ClosedLoop::control_update(double t) {
  Vector6 tau;
  if (builtin_) {
    Attitude measured;
    measured.set(run_.measurement.q);
    if (measured.singular()) return fail_singular_measured(t, measured.cos_theta);
    // The recorded controller states over [t_k, t_k+1) are those tau_k was computed from.
    run_.state.segment<layout::size - layout::l1>(layout::l1) =
        builtin_->controller_state().segment<layout::size - layout::l1>(layout::l1);
    run_.input_weights_norm2 = run_.state.segment<layout::F - layout::V>(layout::V).squaredNorm();
    if (!builtin_->advance(run_.measurement, run_.state.segment<6>(layout::nu),
                           run_.control_signals))
      return fail_breach(t, run_.control_signals);
    run_.controller_state_changed = true;
    tau = run_.control_signals.tau;
  } else {
    try {
      tau = controller_->update(t, run_.measurement);
    } catch (const std::exception& error) {
      return fail_controller(t, error.what());
    }
  }
  return hold_command(t, tau);
}

bool ClosedLoop::sample_step() {
  const double t = run_.time;
  if (!all_finite(run_.state.data(), layout::l1)) return fail_nonfinite_stage(1, t);
  run_.step_attitude.set(run_.state.head<6>());
  if (!run_.step_kinematics.set(run_.step_attitude))
    return fail_singular(t, run_.state(4), run_.step_attitude.cos_theta, false);
  StageSignals& sig = run_.signals;
  sig.t = t;
  evaluate_trajectory(scenario_.trajectory, t, sig.desired);
  funnel_.evaluate(t, sig.funnel);
  sig.disturbance =
      run_.disturbance_next_at == t ? run_.disturbance_next : environment_.disturbance(t);
  sig.q_measured = run_.state.head<6>();
  if (config_.sensors && !sense(t)) return false;
  if (config_.filter) {
    sig.q_measured = filter_.pose();
  } else if (config_.noisy) {
    sig.q_measured += environment_.measurement_noise();
  }
  {
    const std::size_t slot = std::size_t(run_.step % (config_.delay_steps + 1));
    run_.history_q[slot] = sig.q_measured;
    run_.history_nu[slot] =
        config_.filter ? filter_.body_velocity() : Vector6(run_.state.segment<6>(layout::nu));
    if (run_.step == 0)
      for (std::size_t k = 1; k < run_.history_q.size(); ++k) {
        run_.history_q[k] = run_.history_q[0];
        run_.history_nu[k] = run_.history_nu[0];
      }
  }
  // The funnel at every step, on the measured pose of now (as the continuous mode's stage 1).
  sig.e = sig.q_measured - sig.desired.pose;
  // With the filter the true error's margins (what counts) are only monitored, and the run
  // ends, for a law that enforces its funnel, on the estimated error it sees (docs/spec.md §15).
  const Vector6 e_true = run_.state.head<6>() - sig.desired.pose;
  bool inside;
  if (config_.filter) {
    track_margins(t, e_true.data(), sig.funnel.lower.data(), sig.funnel.upper.data());
    inside = update_margins(t, sig.e.data(), sig.funnel.lower.data(), sig.funnel.upper.data(),
                            run_.min_margin_estimated, run_.first_breach_time_estimated);
  } else {
    inside = track_margins(t, sig);
  }
  if (!inside) {
    // (z of the transformation for the message; |z| >= pi/2 is margin <= 0)
    sig.breach_axis = ErrorTransform::evaluate(sig.e, sig.funnel, sig.transform);
    if (config_.enforces_funnel) {
      if (sig.breach_axis < 0)
        for (int i = 0; i < 6 && sig.breach_axis < 0; ++i)
          if (!(sig.e(i) > sig.funnel.lower(i) && sig.e(i) < sig.funnel.upper(i)))
            sig.breach_axis = i;
      return fail_breach(t, sig);
    }
  }
  if (config_.filter) {
    // Recorded: e of the true pose (as Result.q); the estimated one in the navigation record.
    run_.e_estimated = sig.e;
    sig.e = e_true;
  }
  if (run_.step % config_.control_steps == 0) build_measurement(t);
  return true;
}

AUVFUNNEL_COLD bool ClosedLoop::fail_navigation(double t) {
  finish(Status::navigation_failed, t, -1, 0.0, "navigation_failed: " + filter_.failure());
  return false;
}

bool ClosedLoop::sense(double t) {
  const long k = run_.step;
  if (sensors_.averaging())
    sensors_.accumulate(k, run_.state.segment<6>(layout::nu), run_.step_kinematics);
  if (sensors_.due(k)) {
    // The IMU reads the acceleration of t_k^-: the plant derivative at x_k under the wrench of
    // the step that ends at t_k (zero at t_0), delta(t_k) and the current of now (§14.1).
    Vector6 nu_dot = Vector6::Zero();
    const Vector6 nu = run_.state.segment<6>(layout::nu);
    if (sensors_.imu_due(k) && !(sensors_.averaging() && k > 0)) {  // a mean needs no nu_dot
      Vector6 q_dot;
      const Vector3* current = config_.current ? &environment_.current() : nullptr;
      generic::plant_derivative(vehicle_.constants(), run_.step_attitude, run_.step_kinematics, nu,
                                current, run_.tau_applied_held, run_.signals.disturbance, q_dot,
                                nu_dot);
    }
    if (!sensors_.sample(k, run_.state.head<6>(), nu, nu_dot, run_.step_kinematics))
      return fail_diverged(t, "a sensor's table is full", "");
  }
  if (config_.filter) {
    internal::DeliveredSample sample;
    bool delivered = false;
    while (sensors_.next_delivery(k, sample)) {
      delivered = true;
      if (!filter_.deliver(sample)) return fail_navigation(t);
    }
    if (delivered) filter_.end_step();
  }
  return true;
}

void ClosedLoop::record_navigation() {
  NavigationRecord& r = navigation_;
  if (std::size_t(r.rows + 1) * 6 > r.q_estimate.size()) return;
  const std::size_t row = std::size_t(r.rows++);
  const Vector6 &pose = filter_.pose(), &nu = filter_.body_velocity();
  constexpr int n = NavigationFilter::kErrorSize;
  const NavigationFilter::ErrorVector sd = filter_.standard_deviation();
  for (int i = 0; i < 6; ++i) {
    r.q_estimate[6 * row + std::size_t(i)] = pose(i);
    r.nu_estimate[6 * row + std::size_t(i)] = nu(i);
    r.e_estimated[6 * row + std::size_t(i)] = run_.e_estimated(i);
  }
  for (int i = 0; i < n; ++i) r.estimate_std[n * row + std::size_t(i)] = sd(i);
  // The truth of now against the estimate of the filter's time (the last IMU sample): NEES only
  // where the two times agree.
  const NavigationFilter::ErrorVector dx =
      filter_.error(run_.state.head<6>(), run_.state.segment<6>(layout::nu), sensors_.imu_bias(),
                    sensors_.heading_bias());
  for (int i = 0; i < n; ++i) r.navigation_error[n * row + std::size_t(i)] = dx(i);
  r.nees[row] = std::abs(filter_.time() - run_.time) < 0.5 * scenario_.dt ? filter_.nees(dx) : -1.0;
}

bool ClosedLoop::plant_step(bool final) {
  const double h = scenario_.dt, t = run_.time;
  StageSignals& sig = run_.signals;
  if (config_.thrusters) run_.tau_applied_held = actuator_.step();
  if (run_.record_now) {
    // Controller signals as of the last update (held); a user controller's: epsilon := e (as
    // NPPOFC), nu_hat := the measured nu (or 0), the built-in laws' internals 0.
    if (builtin_) {
      sig.transform.epsilon = run_.control_signals.transform.epsilon;
      sig.nu_hat = run_.control_signals.nu_hat;
      sig.observer_error = run_.control_signals.observer_error;
      sig.filtered_error_hat = run_.control_signals.filtered_error_hat;
      sig.reinforcement = run_.control_signals.reinforcement;
      sig.rho = run_.control_signals.rho;
      sig.critic = run_.control_signals.critic;
      sig.critic_sum = run_.control_signals.critic_sum;
    } else {
      sig.transform.epsilon = sig.e;
      sig.nu_hat = run_.measurement.nu;
      sig.observer_error.setZero();
      sig.filtered_error_hat.setZero();
      sig.reinforcement.setZero();
      sig.rho.setZero();
      sig.critic.sigma_f.setZero();
      sig.critic.output.setZero();
      sig.critic_sum = 0.0;
    }
    sig.tau = run_.tau_command;
    sig.tau_applied = run_.tau_applied_held;
    if (!record(run_.state, sig)) return fail_diverged(t, "a recorded signal is not finite", "");
    if (config_.filter) record_navigation();
  }
  if (run_.weights_now) record_weights(run_.state, t);
  if (final) return true;

  // The plant alone by RK4 at dt under the held tau_s.
  using PlantState = Eigen::Matrix<double, 12, 1>;
  PlantState x = run_.state.head<12>();
  const double t_next = double(run_.step + 1) * h, t_half = t + 0.5 * h;
  const Vector6 disturbance_half = environment_.disturbance(t_half);
  run_.disturbance_next = environment_.disturbance(t_next);
  run_.disturbance_next_at = t_next;
  const double cos_theta_start = run_.step_attitude.cos_theta;
  double failed_theta = 0.0, failed_cos = 0.0;
  const Vector3* current = config_.current ? &environment_.current() : nullptr;
  auto plant = [&](int index, double, const PlantState& xs, PlantState& dx) {
    Attitude a = run_.step_attitude;
    Kinematics k = run_.step_kinematics;
    bool crossed = false;
    if (index > 1 && generic::plant_attitude(xs.data(), cos_theta_start, a, k, crossed)) {
      failed_theta = xs(4);
      failed_cos = a.cos_theta;
      return false;
    }
    const Vector6& d = index == 1   ? sig.disturbance
                       : index == 4 ? run_.disturbance_next
                                    : disturbance_half;
    auto q_dot = dx.head<6>();
    auto nu_dot = dx.tail<6>();
    generic::plant_derivative(vehicle_.constants(), a, k, xs.tail<6>(), current,
                              run_.tau_applied_held, d, q_dot, nu_dot);
    return true;
  };
  PlantState k1, k2, k3, k4, tmp;
  int failed_stage = 0;
  if (!internal::rk4_step(plant, t, t_next, x, k1, k2, k3, k4, tmp, failed_stage))
    return fail_singular(failed_stage == 4 ? t_next : t_half, failed_theta, failed_cos,
                         failed_cos * cos_theta_start < 0.0);
  run_.state.head<12>() = x;
  run_.tau_prev = run_.tau_command;
  return true;
}

bool ClosedLoop::digital_step(bool final) {
  if (!sample_step()) return false;
  if (run_.step % config_.control_steps == 0 && !control_update(run_.time)) return false;
  return plant_step(final);
}

// ---------------------------------------------------------------------------------------------
// Driving the digital loop from outside (a learning agent): the loop waits at each sample.

Status ClosedLoop::start_external() {
  BusyGuard guard(busy_);
  if (!config_.digital)
    throw std::logic_error(
        "ClosedLoop: external driving needs the digital loop (a control_period "
        "> 0 or a user controller)");
  if (run_.waiting || run_.step != 0 || run_.status.status != Status::running)
    throw std::logic_error("ClosedLoop: start_external() must be the first call of a fresh loop");
  if (config_.current || config_.noisy) environment_.advance(scenario_.dt);
  run_.record_now = true;
  run_.weights_now = scenario_.weights.enabled;
  run_.waiting = sample_step();
  return run_.status.status;
}

Status ClosedLoop::apply(const Vector6& tau) {
  BusyGuard guard(busy_);
  if (!run_.waiting)
    throw std::logic_error(run_.status.status == Status::running
                               ? "ClosedLoop: call start_external() before apply()"
                               : "ClosedLoop: the run has ended (" +
                                     std::string(status_name(run_.status.status)) + ")");
  const auto start = std::chrono::steady_clock::now();
  run_.waiting = false;
  return run_to_next_sample(hold_command(run_.time, tau), start);
}

Status ClosedLoop::apply_thrusters(const ThrusterVector& forces) {
  BusyGuard guard(busy_);
  if (!config_.thrusters)
    throw std::invalid_argument(
        "apply_thrusters: the vehicle has no thrusters (use apply(tau), or a vehicle with "
        "thrusters such as VehicleParameters.bluerov2_heavy())");
  if (forces.size() != actuator_.size())
    throw std::invalid_argument("apply_thrusters: forces must have one entry per thruster (" +
                                std::to_string(actuator_.size()) + "), got " +
                                std::to_string(forces.size()));
  if (!forces.allFinite())
    throw std::invalid_argument("apply_thrusters: every force must be finite");
  if (!run_.waiting)
    throw std::logic_error(run_.status.status == Status::running
                               ? "ClosedLoop: call start_external() before apply_thrusters()"
                               : "ClosedLoop: the run has ended (" +
                                     std::string(status_name(run_.status.status)) + ")");
  const auto start = std::chrono::steady_clock::now();
  run_.waiting = false;
  actuator_.set_demand(forces);
  run_.tau_command.noalias() = actuator_.allocator().matrix() * actuator_.demand();
  return run_to_next_sample(true, start);
}

Status ClosedLoop::run_to_next_sample(bool ok, std::chrono::steady_clock::time_point start) {
  const double h = scenario_.dt;
  const int every = scenario_.record_every;
  while (ok) {
    if (!plant_step(false)) break;
    ++run_.step;
    run_.time = double(run_.step) * h;
    if (!check_state(run_.time)) break;
    const bool final = run_.step >= config_.total_steps;
    if (!final && (config_.current || config_.noisy)) environment_.advance(h);
    run_.record_now = final || run_.step % every == 0;
    run_.weights_now =
        scenario_.weights.enabled && (final || run_.step % scenario_.weights.every == 0);
    if (!sample_step()) break;
    if (final) {
      // The last sample at t_n, with the command held.
      if (plant_step(true)) finish(Status::finished, run_.time, -1, 0.0, "finished");
      break;
    }
    if (run_.step % config_.control_steps == 0) {
      run_.waiting = true;
      break;
    }
  }
  wall_time_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return run_.status.status;
}

OpenLoopResult simulate_open_loop(const VehicleParameters& vehicle_parameters,
                                  const EnvironmentParameters& environment_parameters,
                                  const Vector6& q0, const Vector6& nu0, double duration, double dt,
                                  const Vector6& tau, const std::vector<double>& tau_times,
                                  const std::vector<Vector6>& tau_values) {
  using namespace detail;
  const Vehicle vehicle(vehicle_parameters);
  Environment environment(environment_parameters);
  require_finite("q0", q0);
  require_finite("nu0", nu0);
  require_positive("dt", dt);
  require_positive("duration", duration);
  require_finite("tau", tau);
  if (tau_times.size() != tau_values.size())
    fail("tau_values",
         "must have one row per entry of tau_times (" + std::to_string(tau_times.size()) +
             "; number of rows shown)",
         double(tau_values.size()));
  for (std::size_t k = 0; k < tau_times.size(); ++k) {
    require_finite(element("tau_times", int(k)), tau_times[k]);
    require_finite("tau_values[" + std::to_string(k) + "]", tau_values[k]);
    if (k > 0 && !(tau_times[k] > tau_times[k - 1]))
      fail(element("tau_times", int(k)), "must be strictly increasing", tau_times[k]);
  }
  const bool table = !tau_times.empty();
  auto input = [&](double t) -> Vector6 {
    if (!table) return tau;
    if (t <= tau_times.front()) return tau_values.front();
    if (t >= tau_times.back()) return tau_values.back();
    const std::size_t k =
        std::size_t(std::upper_bound(tau_times.begin(), tau_times.end(), t) - tau_times.begin()) -
        1;
    const double w = (t - tau_times[k]) / (tau_times[k + 1] - tau_times[k]);
    return (1.0 - w) * tau_values[k] + w * tau_values[k + 1];
  };
  using State12 = Eigen::Matrix<double, 12, 1>;
  const long n = std::lround(duration / dt);
  OpenLoopResult result;
  result.t.reserve(std::size_t(n + 1));
  result.q.reserve(std::size_t(6 * (n + 1)));
  result.nu.reserve(std::size_t(6 * (n + 1)));
  State12 s, k1, k2, k3, k4, tmp;
  s << q0, nu0;
  auto push = [&](double t) {
    result.t.push_back(t);
    for (int i = 0; i < 6; ++i) result.q.push_back(s(i));
    for (int i = 0; i < 6; ++i) result.nu.push_back(s(6 + i));
  };
  Attitude a0;
  a0.set(q0);
  if (a0.singular()) fail("q0[4]", "theta must keep |cos(theta)| >= 1e-6", q0(4));
  push(0.0);
  // The current (Gauss-Markov) advances once per step as in the closed loop, with the same
  // draws (the noise draws too, unused here): a closed loop of the same environment sees the
  // same current.
  const bool current = environment_parameters.current_mean.squaredNorm() > 0.0 ||
                       (environment_parameters.current_std.array() > 0.0).any();
  const bool advances =
      current || (environment_parameters.measurement_noise_std.array() > 0.0).any();
  double cos_theta_start = 1.0;
  auto f = [&](int index, double t, const State12& x, State12& dx) {
    Attitude attitude;
    Kinematics kin;
    bool crossed = false;
    const bool singular = generic::plant_attitude(x.data(), index == 1 ? 0.0 : cos_theta_start,
                                                  attitude, kin, crossed);
    if (index == 1) cos_theta_start = attitude.cos_theta;
    if (singular) return false;
    auto q_dot = dx.head<6>();
    auto nu_dot = dx.tail<6>();
    generic::plant_derivative(
        vehicle.constants(), attitude, kin, x.tail<6>(), current ? &environment.current() : nullptr,
        vehicle.saturate(input(t)), environment.disturbance(t), q_dot, nu_dot);
    return true;
  };
  result.status.status = Status::finished;
  result.status.message = "finished";
  for (long k = 0; k < n; ++k) {
    const double t = double(k) * dt;
    int failed = 0;
    if (advances) environment.advance(dt);
    if (!internal::rk4_step(f, t, double(k + 1) * dt, s, k1, k2, k3, k4, tmp, failed)) {
      result.status = StatusInfo{Status::singular_attitude, t, 4, s(4),
                                 "attitude singularity: theta reached +-90 deg (|cos(theta)| < "
                                 "1e-6 or crossed within the step at t = " +
                                     detail::format_number(t) + " s), J2 is singular"};
      break;
    }
    if (!s.allFinite()) {
      result.status = StatusInfo{Status::diverged, t + dt, -1, 0.0, "diverged: non-finite state"};
      break;
    }
    push(double(k + 1) * dt);
  }
  if (result.status.status == Status::finished) result.status.time = result.t.back();
  return result;
}

}  // namespace auvfunnel
