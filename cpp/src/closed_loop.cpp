#include "auvfunnel/closed_loop.hpp"

#include <algorithm>

#include "integrator.hpp"
#include "lane_kernels.hpp"
#include "lanes.hpp"
#include "vehicle_generic.hpp"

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
  }
  return "unknown";
}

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
  total_steps_ = scenario_.steps();
  noisy_ = (scenario_.environment.measurement_noise_std.array() > 0.0).any();
  current_ = scenario_.environment.current_mean.squaredNorm() > 0.0 ||
             (scenario_.environment.current_std.array() > 0.0).any();
  const double h = scenario_.dt;
  digital_ = !builtin_ || scenario_.control_period > 0.0;
  control_steps_ = scenario_.control_period > 0.0 ? std::lround(scenario_.control_period / h) : 1;
  delay_steps_ = std::lround(scenario_.measurement_delay / h);
  if (builtin_ && !digital_ && delay_steps_ > 0)
    detail::fail("measurement_delay",
                 "needs control_period > 0 with a built-in controller (the continuous mode "
                 "evaluates the law on the present pose at every RK4 stage)",
                 scenario_.measurement_delay);
  if (builtin_ && digital_) {
    // One RK4 step of T_c per update: the dt rule of Scenario::validate applies to T_c.
    const double pole = scenario_.gains.observer.fastest_pole();
    const double period = double(control_steps_) * h;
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
  enforces_funnel_ = controller_->enforces_funnel();
  state_.setZero();
  state_.segment<6>(layout::q) = scenario_.q0;
  state_.segment<6>(layout::nu) = scenario_.nu0;
  if (builtin_) builtin_->initial_state(e0, f0, state_);
  min_margin_.setConstant(std::numeric_limits<double>::infinity());
  if (digital_) {
    history_q_.assign(std::size_t(delay_steps_ + 1), Vector6::Zero());
    history_nu_.assign(std::size_t(delay_steps_ + 1), Vector6::Zero());
    measurement_.period = double(control_steps_) * h;
    measurement_.has_velocity = scenario_.measure_velocity;
    control_signals_.transform.epsilon.setZero();
    control_signals_.nu_hat.setZero();
    control_signals_.observer_error.setZero();
    control_signals_.filtered_error_hat.setZero();
    control_signals_.reinforcement.setZero();
    control_signals_.rho.setZero();
    control_signals_.critic.sigma_f.setZero();
    control_signals_.critic.output.setZero();
    control_signals_.critic_sum = 0.0;
  }

  if (!scenario_.vehicle.thrusters.empty()) {
    actuator_ = ThrusterActuator(scenario_.vehicle.thrusters, scenario_.allocation, h);
    thrusters_ = true;
  }

  w_entries_ = all_or(scenario_.weights.w_entries, 42);
  v_entries_ = all_or(scenario_.weights.v_entries, 474);
  const int every = scenario_.record_every;
  const long samples = total_steps_ / every + 2;
  const long weight_samples =
      scenario_.weights.enabled ? total_steps_ / scenario_.weights.every + 2 : 0;
  recorder_ = Recorder(int(samples), int(weight_samples), int(w_entries_.size()),
                       int(v_entries_.size()), actuator_.size());
  status_.message = "running";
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
                            static_cast<const Vector3*>(nullptr), out.tau_applied,
                            out.disturbance, q_dot, nu_dot);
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

bool ClosedLoop::track_margins(double t, const double* e, const double* lower,
                               const double* upper) {
  bool breached = false;
  for (int i = 0; i < 6; ++i) {
    const double width = upper[i] - lower[i];
    const double margin = std::min(upper[i] - e[i], e[i] - lower[i]) / width;
    min_margin_(i) = std::min(min_margin_(i), margin);
    breached = breached || margin <= 0.0;
  }
  if (breached && first_breach_time_ < 0.0) first_breach_time_ = t;
  return !breached;
}

bool ClosedLoop::stage(int index, double t, const StateVector& s, StateVector& ds,
                       const InputWeightsStage* stage_weights, Vector6* input_signal) {
  StageSignals& sig = signals_;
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
  const bool singular =
      generic::plant_attitude(q.data(), index == 1 ? 0.0 : cos_theta_start_, attitude, kin, crossed);
  if (index == 1) cos_theta_start_ = attitude.cos_theta;
  if (singular) return fail_singular(t, q(4), attitude.cos_theta, crossed);
  sig.t = t;
  // The signals of time alone (q_d, funnel, delta) stay in signals_ until the time changes: a
  // step evaluates them twice (t + h/2 for stages 2 and 3, t + h for stage 4 and the next
  // step's stage 1), never copied.
  if (!(time_signals_at_ == t)) {
    evaluate_trajectory(scenario_.trajectory, t, sig.desired);
    funnel_.evaluate(t, sig.funnel);
    sig.disturbance = environment_.disturbance(t);
    time_signals_at_ = t;
  }
  bool ok;
  if (noisy_) {
    sig.q_measured = q + environment_.measurement_noise();
    Attitude measured;
    measured.set(sig.q_measured);
    Kinematics kin_measured;
    if (!kin_measured.set(measured)) return fail_singular_measured(t, measured.cos_theta);
    ok = builtin_->evaluate(s, kin_measured, tau_prev_, vehicle_, sig, ds, stage_weights,
                            input_signal);
  } else {
    sig.q_measured = q;
    ok = builtin_->evaluate(s, kin, tau_prev_, vehicle_, sig, ds, stage_weights, input_signal);
  }
  // Funnel margin of this step (every step, so that metrics see what samples miss), and of
  // the stage that breached an enforced funnel.
  if (index == 1 || !ok) track_margins(t, sig);
  if (!ok) return fail_breach(t, sig);
  if (thrusters_) {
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
                            current_ ? &environment_.current() : nullptr, sig.tau_applied,
                            sig.disturbance, q_dot, nu_dot);
  if (index == 1) {
    // Signals of a finite state can still overflow (huge gains): never record them.
    // (in the stage form the V block of ds is not written: its signal h stands for it)
    const bool derivative_finite =
        all_finite(ds.data(), layout::V) &&
        all_finite(ds.data() + layout::F, layout::size - layout::F) &&
        (stage_weights ? input_signal->allFinite()
                       : all_finite(ds.data() + layout::V, layout::F - layout::V));
    if (!derivative_finite || !sig.tau.allFinite())
      return fail_diverged(t, "the control law or the closed-loop derivative is not finite",
                           " (overflowing gains or weights?)");
    tau_stage1_ = sig.tau;
    if (record_now_ && !record(s, sig))
      return fail_diverged(t, "a recorded signal is not finite", "");
    if (weights_now_) record_weights(s, t);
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
  if (thrusters_) {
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
      for (std::size_t k = 0; k < w_entries_.size(); ++k) w_row[k] = s(layout::W + w_entries_[k]);
      for (std::size_t k = 0; k < v_entries_.size(); ++k) v_row[k] = s(layout::V + v_entries_[k]);
      recorder_.end_weight_sample();
    }
  }
}

void ClosedLoop::finish(Status status, double t, int axis, double value, std::string message) {
  status_.status = status;
  status_.time = t;
  status_.axis = axis;
  status_.value = value;
  status_.message = std::move(message);
}

bool ClosedLoop::check_state(double t) {
  // Digital loop between control updates: only the plant moved (the controller blocks were
  // checked when the last update wrote them).
  if (digital_ && !controller_state_changed_) {
    if (std::isfinite(state_.head<12>().squaredNorm())) return true;
    return check_state_failed(t, 0.0);
  }
  controller_state_changed_ = false;
  const double w2 = state_.segment<layout::V - layout::W>(layout::W).squaredNorm();
  const double v2 = input_weights_norm2_;  // ||V_hat||^2, from the update of this step
  const double f2 = state_.segment<layout::p_hat - layout::F>(layout::F).squaredNorm();
  const double rest2 = state_.head<layout::W>().squaredNorm() + state_.tail<6>().squaredNorm();
  const double bound2 = scenario_.monitors.max_weight_norm * scenario_.monitors.max_weight_norm;
  const double rate =
      (state_.segment<6>(layout::l2) / scenario_.gains.observer.k_o).cwiseAbs().maxCoeff();
  // Finite sums of squares imply finite entries; the slow path below names the culprit.
  if (std::isfinite(rest2) && w2 <= bound2 && v2 <= bound2 && f2 <= bound2 &&
      rate <= scenario_.monitors.max_observer_rate)
    return true;
  return check_state_failed(t, rate);
}

AUVFUNNEL_COLD bool ClosedLoop::check_state_failed(double t, double rate) {
  if (!state_.allFinite()) {
    int index = 0;
    for (; index < layout::size; ++index)
      if (!std::isfinite(state_(index))) break;
    finish(Status::diverged, t, -1, double(index),
           "diverged: a non-finite value in the state (entry " + std::to_string(index) + ")");
    return false;
  }
  const double limit = scenario_.monitors.max_weight_norm;
  const double norms[3] = {state_.segment<layout::V - layout::W>(layout::W).norm(),
                           state_.segment<layout::F - layout::V>(layout::V).norm(),
                           state_.segment<layout::p_hat - layout::F>(layout::F).norm()};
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
  while (status_.status == Status::running && (steps < 0 || done < steps)) {
    if (step_ >= total_steps_) {
      // Final sample at t_n with the tau_prev of the last step (SPEC 3).
      record_now_ = true;
      weights_now_ = scenario_.weights.enabled;
      if (digital_)
        digital_step(true);
      else
        stage(1, time_, state_, k1_, nullptr, nullptr);
      if (status_.status == Status::running) finish(Status::finished, time_, -1, 0.0, "finished");
      break;
    }
    if (current_ || noisy_) environment_.advance(h);
    record_now_ = step_ % every == 0;
    weights_now_ = scenario_.weights.enabled && step_ % scenario_.weights.every == 0;
    const double t_next = double(step_ + 1) * h;
    if (digital_) {
      if (!digital_step(false)) break;
    } else {
      if (!rk4_step_closed_loop(time_, t_next)) break;
      tau_prev_ = tau_stage1_;
    }
    ++step_;
    time_ = t_next;
    ++done;
    if (!check_state(time_)) break;
  }
  wall_time_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return status_.status;
}

Status ClosedLoop::step() { return run(1); }

bool ClosedLoop::rk4_step_closed_loop(double t, double t_next) {
  // Plain RK4 on [q, nu, l1, l2, W] and [F, p_hat]; V_hat through V_i = a_i V + sum x_j g_ij^T
  // (law (33) is V_dot = x h^T - lambda V), which is the same RK4, never forming V_i or V_dot.
  constexpr int head = layout::V, tail = layout::size - layout::F;
  const double h = t_next - t, half = 0.5 * h, lambda = builtin_->input_weight_leak();
  const double t_half = t + half;
  InputWeightsStage view;
  view.V = state_.data() + layout::V;
  view.x_out = &stage_inputs_[0];
  Vector6 signal[4];
  // Stage 1: V_1 = V.
  if (!stage(1, t, state_, k1_, &view, &signal[0])) return false;
  const StateKernels& kernels = state_kernels();
  // The pose, velocity and observer entries (the next stage's serial chain starts there) in
  // two-double lanes: their derivatives were just stored in pairs, which four-double loads could
  // not take forwarded. The weights in the chosen kernel. (Same for the combination below.)
  constexpr int chain = layout::W;
  auto stage_state = [&](const StateVector& k, double a) {
    stage_state_portable(tmp_.data(), state_.data(), k.data(), a, chain);
    kernels.stage_state(tmp_.data() + chain, state_.data() + chain, k.data() + chain, a,
                        head - chain);
    kernels.stage_state(tmp_.data() + layout::F, state_.data() + layout::F, k.data() + layout::F, a,
                        tail);
  };
  stage_state(k1_, half);
  // Stage 2: V_2 = V + (h/2) D_1 = a2 V + x1 g21^T.
  const double a2 = 1.0 - half * lambda;
  const Vector6 g21 = half * signal[0];
  view.alpha = a2;
  view.terms = 1;
  view.x[0] = &stage_inputs_[0];
  view.g[0] = g21;
  view.x_out = &stage_inputs_[1];
  if (!stage(2, t_half, tmp_, k2_, &view, &signal[1])) return false;
  stage_state(k2_, half);
  // Stage 3: V_3 = V + (h/2)(x2 h2^T - lambda V_2).
  const double a3 = 1.0 - half * lambda * a2;
  const Vector6 g31 = -half * lambda * g21, g32 = half * signal[1];
  view.alpha = a3;
  view.terms = 2;
  view.x[1] = &stage_inputs_[1];
  view.g[0] = g31;
  view.g[1] = g32;
  view.x_out = &stage_inputs_[2];
  if (!stage(3, t_half, tmp_, k3_, &view, &signal[2])) return false;
  stage_state(k3_, h);
  // Stage 4: V_4 = V + h (x3 h3^T - lambda V_3).
  const double a4 = 1.0 - h * lambda * a3;
  const Vector6 g41 = -h * lambda * g31, g42 = -h * lambda * g32, g43 = h * signal[2];
  view.alpha = a4;
  view.terms = 3;
  view.x[2] = &stage_inputs_[2];
  view.g[0] = g41;
  view.g[1] = g42;
  view.g[2] = g43;
  view.x_out = &stage_inputs_[3];
  if (!stage(4, t_next, tmp_, k4_, &view, &signal[3])) return false;
  // Combination s += h/6 (k1 + 2 k2 + 2 k3 + k4).
  const double sixth = h / 6.0;
  combine_portable(state_.data(), k1_.data(), k2_.data(), k3_.data(), k4_.data(), sixth, chain);
  kernels.combine(state_.data() + chain, k1_.data() + chain, k2_.data() + chain, k3_.data() + chain,
                  k4_.data() + chain, sixth, head - chain);
  kernels.combine(state_.data() + layout::F, k1_.data() + layout::F, k2_.data() + layout::F,
                  k3_.data() + layout::F, k4_.data() + layout::F, sixth, tail);
  // V_new = V + h/6 sum_i w_i (x_i h_i^T - lambda V_i) = alpha V + sum_j x_j c_j^T.
  const double alpha = 1.0 - sixth * lambda * (1.0 + 2.0 * a2 + 2.0 * a3 + a4);
  const Vector6 c1 = sixth * (signal[0] - lambda * (2.0 * g21 + 2.0 * g31 + g41));
  const Vector6 c2 = sixth * (2.0 * signal[1] - lambda * (2.0 * g32 + g42));
  const Vector6 c3 = sixth * (2.0 * signal[2] - lambda * g43);
  const Vector6 c4 = sixth * signal[3];
  const double* x_terms[4] = {stage_inputs_[0].data(), stage_inputs_[1].data(),
                              stage_inputs_[2].data(), stage_inputs_[3].data()};
  const double* c_terms[4] = {c1.data(), c2.data(), c3.data(), c4.data()};
  input_weights_norm2_ =
      input_layer::rank4_update(state_.data() + layout::V, alpha, x_terms, c_terms);
  return true;
}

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
  const long back = std::min(step_, delay_steps_);
  const std::size_t slot = std::size_t((step_ - back) % (delay_steps_ + 1));
  measurement_.t = t;
  measurement_.q = history_q_[slot];
  if (measurement_.has_velocity) measurement_.nu = history_nu_[slot];
  measurement_.desired = signals_.desired;
  measurement_.funnel = signals_.funnel;
  measurement_.tau_applied_previous = tau_applied_held_;
}

bool ClosedLoop::hold_command(double t, const Vector6& tau) {
  if (!tau.allFinite()) {
    std::string values;
    for (int i = 0; i < 6; ++i) values += (i ? ", " : "") + detail::format_number(tau(i));
    return fail_controller(t, "update() returned a non-finite tau (" + values + ")");
  }
  tau_command_ = tau;
  if (thrusters_)
    actuator_.allocate(tau);  // its wrench is taken at every plant step (dynamics)
  else
    tau_applied_held_ = vehicle_.saturate(tau);
  return true;
}

bool ClosedLoop::control_update(double t) {
  Vector6 tau;
  if (builtin_) {
    Attitude measured;
    measured.set(measurement_.q);
    if (measured.singular()) return fail_singular_measured(t, measured.cos_theta);
    // The recorded controller states over [t_k, t_k+1) are those tau_k was computed from.
    state_.segment<layout::size - layout::l1>(layout::l1) =
        builtin_->controller_state().segment<layout::size - layout::l1>(layout::l1);
    input_weights_norm2_ = state_.segment<layout::F - layout::V>(layout::V).squaredNorm();
    if (!builtin_->advance(measurement_, state_.segment<6>(layout::nu), control_signals_))
      return fail_breach(t, control_signals_);
    controller_state_changed_ = true;
    tau = control_signals_.tau;
  } else {
    try {
      tau = controller_->update(t, measurement_);
    } catch (const std::exception& error) {
      return fail_controller(t, error.what());
    }
  }
  return hold_command(t, tau);
}

bool ClosedLoop::sample_step() {
  const double t = time_;
  if (!all_finite(state_.data(), layout::l1)) return fail_nonfinite_stage(1, t);
  step_attitude_.set(state_.head<6>());
  if (!step_kinematics_.set(step_attitude_))
    return fail_singular(t, state_(4), step_attitude_.cos_theta, false);
  StageSignals& sig = signals_;
  sig.t = t;
  evaluate_trajectory(scenario_.trajectory, t, sig.desired);
  funnel_.evaluate(t, sig.funnel);
  sig.disturbance = disturbance_next_at_ == t ? disturbance_next_ : environment_.disturbance(t);
  sig.q_measured = state_.head<6>();
  if (noisy_) sig.q_measured += environment_.measurement_noise();
  {
    const std::size_t slot = std::size_t(step_ % (delay_steps_ + 1));
    history_q_[slot] = sig.q_measured;
    history_nu_[slot] = state_.segment<6>(layout::nu);
    if (step_ == 0)
      for (std::size_t k = 1; k < history_q_.size(); ++k) {
        history_q_[k] = history_q_[0];
        history_nu_[k] = history_nu_[0];
      }
  }
  // The funnel at every step, on the measured pose of now (as the continuous mode's stage 1).
  sig.e = sig.q_measured - sig.desired.pose;
  if (!track_margins(t, sig)) {
    // (z of the transformation for the message; |z| >= pi/2 is margin <= 0)
    sig.breach_axis = ErrorTransform::evaluate(sig.e, sig.funnel, sig.transform);
    if (enforces_funnel_) {
      if (sig.breach_axis < 0)
        for (int i = 0; i < 6 && sig.breach_axis < 0; ++i)
          if (!(sig.e(i) > sig.funnel.lower(i) && sig.e(i) < sig.funnel.upper(i)))
            sig.breach_axis = i;
      return fail_breach(t, sig);
    }
  }
  if (step_ % control_steps_ == 0) build_measurement(t);
  return true;
}

bool ClosedLoop::plant_step(bool final) {
  const double h = scenario_.dt, t = time_;
  StageSignals& sig = signals_;
  if (thrusters_) tau_applied_held_ = actuator_.step();
  if (record_now_) {
    // Controller signals as of the last update (held); a user controller's: epsilon := e (as
    // NPPOFC), nu_hat := the measured nu (or 0), the built-in laws' internals 0.
    if (builtin_) {
      sig.transform.epsilon = control_signals_.transform.epsilon;
      sig.nu_hat = control_signals_.nu_hat;
      sig.observer_error = control_signals_.observer_error;
      sig.filtered_error_hat = control_signals_.filtered_error_hat;
      sig.reinforcement = control_signals_.reinforcement;
      sig.rho = control_signals_.rho;
      sig.critic = control_signals_.critic;
      sig.critic_sum = control_signals_.critic_sum;
    } else {
      sig.transform.epsilon = sig.e;
      sig.nu_hat = measurement_.nu;
      sig.observer_error.setZero();
      sig.filtered_error_hat.setZero();
      sig.reinforcement.setZero();
      sig.rho.setZero();
      sig.critic.sigma_f.setZero();
      sig.critic.output.setZero();
      sig.critic_sum = 0.0;
    }
    sig.tau = tau_command_;
    sig.tau_applied = tau_applied_held_;
    if (!record(state_, sig)) return fail_diverged(t, "a recorded signal is not finite", "");
  }
  if (weights_now_) record_weights(state_, t);
  if (final) return true;

  // The plant alone by RK4 at dt under the held tau_s.
  using PlantState = Eigen::Matrix<double, 12, 1>;
  PlantState x = state_.head<12>();
  const double t_next = double(step_ + 1) * h, t_half = t + 0.5 * h;
  const Vector6 disturbance_half = environment_.disturbance(t_half);
  disturbance_next_ = environment_.disturbance(t_next);
  disturbance_next_at_ = t_next;
  const double cos_theta_start = step_attitude_.cos_theta;
  double failed_theta = 0.0, failed_cos = 0.0;
  const Vector3* current = current_ ? &environment_.current() : nullptr;
  auto plant = [&](int index, double, const PlantState& xs, PlantState& dx) {
    Attitude a = step_attitude_;
    Kinematics k = step_kinematics_;
    bool crossed = false;
    if (index > 1 && generic::plant_attitude(xs.data(), cos_theta_start, a, k, crossed)) {
      failed_theta = xs(4);
      failed_cos = a.cos_theta;
      return false;
    }
    const Vector6& d = index == 1   ? sig.disturbance
                       : index == 4 ? disturbance_next_
                                    : disturbance_half;
    auto q_dot = dx.head<6>();
    auto nu_dot = dx.tail<6>();
    generic::plant_derivative(vehicle_.constants(), a, k, xs.tail<6>(), current, tau_applied_held_,
                              d, q_dot, nu_dot);
    return true;
  };
  PlantState k1, k2, k3, k4, tmp;
  int failed_stage = 0;
  if (!internal::rk4_step(plant, t, t_next, x, k1, k2, k3, k4, tmp, failed_stage))
    return fail_singular(failed_stage == 4 ? t_next : t_half, failed_theta, failed_cos,
                         failed_cos * cos_theta_start < 0.0);
  state_.head<12>() = x;
  tau_prev_ = tau_command_;
  return true;
}

bool ClosedLoop::digital_step(bool final) {
  if (!sample_step()) return false;
  if (step_ % control_steps_ == 0 && !control_update(time_)) return false;
  return plant_step(final);
}

// ---------------------------------------------------------------------------------------------
// Driving the digital loop from outside (a learning agent): the loop waits at each sample.

Status ClosedLoop::start_external() {
  BusyGuard guard(busy_);
  if (!digital_)
    throw std::logic_error(
        "ClosedLoop: external driving needs the digital loop (a control_period "
        "> 0 or a user controller)");
  if (waiting_ || step_ != 0 || status_.status != Status::running)
    throw std::logic_error("ClosedLoop: start_external() must be the first call of a fresh loop");
  if (current_ || noisy_) environment_.advance(scenario_.dt);
  record_now_ = true;
  weights_now_ = scenario_.weights.enabled;
  waiting_ = sample_step();
  return status_.status;
}

Status ClosedLoop::apply(const Vector6& tau) {
  BusyGuard guard(busy_);
  if (!waiting_)
    throw std::logic_error(status_.status == Status::running
                               ? "ClosedLoop: call start_external() before apply()"
                               : "ClosedLoop: the run has ended (" +
                                     std::string(status_name(status_.status)) + ")");
  const auto start = std::chrono::steady_clock::now();
  waiting_ = false;
  return run_to_next_sample(hold_command(time_, tau), start);
}

Status ClosedLoop::apply_thrusters(const ThrusterVector& forces) {
  BusyGuard guard(busy_);
  if (!thrusters_)
    throw std::invalid_argument(
        "apply_thrusters: the vehicle has no thrusters (use apply(tau), or a vehicle with "
        "thrusters such as VehicleParameters.bluerov2_heavy())");
  if (forces.size() != actuator_.size())
    throw std::invalid_argument("apply_thrusters: forces must have one entry per thruster (" +
                                std::to_string(actuator_.size()) + "), got " +
                                std::to_string(forces.size()));
  if (!forces.allFinite())
    throw std::invalid_argument("apply_thrusters: every force must be finite");
  if (!waiting_)
    throw std::logic_error(status_.status == Status::running
                               ? "ClosedLoop: call start_external() before apply_thrusters()"
                               : "ClosedLoop: the run has ended (" +
                                     std::string(status_name(status_.status)) + ")");
  const auto start = std::chrono::steady_clock::now();
  waiting_ = false;
  actuator_.set_demand(forces);
  tau_command_.noalias() = actuator_.allocator().matrix() * actuator_.demand();
  return run_to_next_sample(true, start);
}

Status ClosedLoop::run_to_next_sample(bool ok, std::chrono::steady_clock::time_point start) {
  const double h = scenario_.dt;
  const int every = scenario_.record_every;
  while (ok) {
    if (!plant_step(false)) break;
    ++step_;
    time_ = double(step_) * h;
    if (!check_state(time_)) break;
    const bool final = step_ >= total_steps_;
    if (!final && (current_ || noisy_)) environment_.advance(h);
    record_now_ = final || step_ % every == 0;
    weights_now_ = scenario_.weights.enabled && (final || step_ % scenario_.weights.every == 0);
    if (!sample_step()) break;
    if (final) {
      // The last sample at t_n, with the command held.
      if (plant_step(true)) finish(Status::finished, time_, -1, 0.0, "finished");
      break;
    }
    if (step_ % control_steps_ == 0) {
      waiting_ = true;
      break;
    }
  }
  wall_time_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return status_.status;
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
    const bool singular = generic::plant_attitude(
        x.data(), index == 1 ? 0.0 : cos_theta_start, attitude, kin, crossed);
    if (index == 1) cos_theta_start = attitude.cos_theta;
    if (singular) return false;
    auto q_dot = dx.head<6>();
    auto nu_dot = dx.tail<6>();
    generic::plant_derivative(vehicle.constants(), attitude, kin, x.tail<6>(),
                              current ? &environment.current() : nullptr,
                              vehicle.saturate(input(t)), environment.disturbance(t), q_dot,
                              nu_dot);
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
