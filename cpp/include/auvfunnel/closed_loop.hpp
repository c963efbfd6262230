//! \file closed_loop.hpp
//! \brief Scenario, the closed loop (plant + controller as one ODE, docs/spec.md §3), the
//! fixed-step RK4 integrator, run status and monitors, and the open-loop simulation of the plant.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <limits>
#include <memory>
#include <string>

#include "auvfunnel/controller.hpp"
#include "auvfunnel/environment.hpp"
#include "auvfunnel/internal/loop_state.hpp"
#include "auvfunnel/navigation.hpp"
#include "auvfunnel/recorder.hpp"
#include "auvfunnel/sensors.hpp"
#include "auvfunnel/status.hpp"

namespace auvfunnel {

//! Runtime monitors that end a run with Status::diverged (docs/reliability.md).
struct MonitorSettings {
  //! bound on ||W||_F, ||V||_F, ||F||_F (infinite = off: the specification (docs/spec.md) stops
  //! only on breach or a non-finite state; Scenario 2's NFRLC has transient ||V_hat|| spikes of
  //! 1e6..1e9 that recover) [-]
  double max_weight_norm = std::numeric_limits<double>::infinity();
  //! bound on |l2/k_o|_inf, observer peaking (infinite = off) [1/s]
  double max_observer_rate = std::numeric_limits<double>::infinity();
  void validate() const;
};

//! Weight recording options (signals are recorded every Scenario::record_every steps).
struct WeightRecording {
  bool enabled = true;         //!< record W_hat and V_hat at all
  int every = 100;             //!< steps between weight samples (>= 1)
  std::vector<int> w_entries;  //!< entries of vec(W) (column-major, 0..41); empty = all
  std::vector<int> v_entries;  //!< entries of vec(V) (column-major, 0..473); empty = all
  void validate() const;
};

//! What the controller's measurement is made of (docs/spec.md §15).
enum class Navigation {
  truth,  //!< the plant's pose (with measurement noise and delay, docs/spec.md §8-9)
  filter  //!< the navigation filter's estimate from the sensors (docs/spec.md §15)
};
const char* navigation_name(Navigation n);

//! The navigation filter's estimate at each recorded sample (rows of the recorder).
struct NavigationRecord {
  std::vector<double> q_estimate;    //!< rows x 6: p, phi, theta, psi (unwrapped) [m, rad]
  std::vector<double> nu_estimate;   //!< rows x 6: R^T v, omega [m/s, rad/s]
  std::vector<double> estimate_std;  //!< rows x 15: sqrt(diag P): p, v, theta, b_a, b_g
  std::vector<double> e_estimated;   //!< rows x 6: estimated error q_estimate - q_d
  //! rows x 15: the true error state against the estimate (NavigationFilter::error)
  std::vector<double> navigation_error;
  //! rows: its NEES (15 dof), where the filter's time is the row's (else NaN-free -1)
  std::vector<double> nees;
  long rows = 0;
};

//! Largest preallocated recording a scenario may ask for [GiB].
constexpr double kMaxRecordingGiB = 4.0;

//! Everything that defines one run. Defaults: Scenario 1 of the paper (docs/spec.md §1-2).
struct Scenario {
  VehicleParameters vehicle;
  EnvironmentParameters environment;
  TrajectoryVariant trajectory = HelixTrajectory{};
  ControllerGains gains;
  Vector6 q0 = vector6(10.0, 10.0, 10.0, kPi / 4, kPi / 4, kPi / 4);  //!< q(0) [m, rad]
  Vector6 nu0 = Vector6::Zero();                                      //!< nu(0) [m/s, rad/s]
  double duration = 100.0;                                            //!< [s]
  double dt = 1e-3;                                                   //!< RK4 step h [s]
  int record_every = 10;  //!< steps between recorded samples (>= 1)
  //! T_c, control period of the digital loop (a whole multiple of dt); 0 = continuous: the
  //! built-in laws evaluated at every RK4 stage (docs/spec.md §3), user controllers sampled every
  //! dt [s].
  double control_period = 0.0;
  //! Age of the measurement the controller reads at t_k: the pose at t_k - delay (a whole
  //! multiple of dt; the pose at t = 0 before that). Needs control_period > 0 for the built-in
  //! laws [s].
  double measurement_delay = 0.0;
  //! Whether the controller is given the body velocity nu (Measurement::nu). Off: output
  //! feedback, as the paper (the built-in laws never read it).
  bool measure_velocity = false;
  //! How the commanded tau is shared among the vehicle's thrusters (unused without thrusters).
  AllocationSettings allocation;
  WeightRecording weights;
  MonitorSettings monitors;
  //! The vehicle's sensors (docs/spec.md §14); all off by default.
  SensorSuite sensors;
  //! What the controller reads: the truth (default) or the navigation filter's estimate.
  Navigation navigation = Navigation::truth;
  //! The navigation filter's settings (used with navigation = filter, docs/spec.md §15).
  NavigationFilterParameters filter;
  //! Throws std::invalid_argument naming the first invalid field and its value.
  void validate() const;
  //! Number of RK4 steps, round(duration / dt).
  long steps() const;
};

//! The paper's Scenario 1 or 2 (docs/spec.md §1-2).
Scenario paper_scenario(int number);

//! Classical RK4 step of ds/dt = f(t, s) from t to t_next = t + h; f returns false to abort
//! (the step is then not applied and `failed_stage` tells which stage, 1..4, failed). The last
//! stage is evaluated at t_next exactly, so that callers may reuse time-only signals of it.
//! Deprecated: the library's own RK4 is internal (cpp/src/numerics/integrator.hpp); this copy goes
//! in the next release.
template <typename State, typename F>
[[deprecated("auvfunnel::rk4_step is not part of the API any more; it goes in the next release")]]
bool rk4_step(F&& f, double t, double t_next, State& s, State& k1, State& k2, State& k3, State& k4,
              State& tmp, int& failed_stage) {
  const double h = t_next - t, t_half = t + 0.5 * h;
  if (!f(1, t, s, k1)) return failed_stage = 1, false;
  tmp = s + (0.5 * h) * k1;
  if (!f(2, t_half, tmp, k2)) return failed_stage = 2, false;
  tmp = s + (0.5 * h) * k2;
  if (!f(3, t_half, tmp, k3)) return failed_stage = 3, false;
  tmp = s + h * k3;
  if (!f(4, t_next, tmp, k4)) return failed_stage = 4, false;
  s += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  return true;
}

//! Plant and controller as one ODE over s = [q, nu, l1, l2, vec W, vec V, vec F, p_hat],
//! integrated by RK4 at h; the control law is evaluated at every stage (docs/spec.md §3). Not
//! thread-safe for one object: a second thread calling step()/run() while one runs gets
//! std::runtime_error. Distinct objects are independent and may run in parallel.
class ClosedLoop {
 public:
  //! Validates the scenario and refuses (std::invalid_argument) initial errors outside the
  //! funnel (Assumption 1), naming the axis, the error and the bounds.
  ClosedLoop(const Scenario& scenario, ControllerKind kind);
  //! The same with any controller: a built-in one (continuous mode unless the scenario sets a
  //! control_period) or a user's (always the digital loop, every control_period or every dt).
  //! Calls controller->reset(scenario). The loop shares the controller: do not run one
  //! controller object in two loops at once.
  ClosedLoop(const Scenario& scenario, std::shared_ptr<Controller> controller);

  //! One RK4 step; returns the status afterwards (running while not done).
  Status step();
  //! Up to `steps` steps (all remaining when negative) or until the run ends.
  Status run(long steps = -1);

  const Scenario& scenario() const { return scenario_; }
  const Controller& controller() const { return *controller_; }
  //! The controller object (shared with the caller that gave it).
  const std::shared_ptr<Controller>& controller_ptr() const { return controller_; }
  //! True when the digital loop runs (a user controller, or control_period > 0).
  bool digital() const { return config_.digital; }
  //! T_c of the digital loop (dt for a user controller with control_period 0; 0 when
  //! continuous) [s].
  double control_period() const {
    return config_.digital ? double(config_.control_steps) * scenario_.dt : 0.0;
  }
  const Vehicle& vehicle() const { return vehicle_; }
  const StatusInfo& status() const { return run_.status; }
  const Recorder& recorder() const { return recorder_; }
  const StateVector& state() const { return run_.state; }
  double time() const { return run_.time; }
  long step_index() const { return run_.step; }
  long total_steps() const { return config_.total_steps; }
  //! Commanded tau of stage 1 of the last step (the tau_prev of the next step).
  const Vector6& tau_previous() const { return run_.tau_prev; }
  //! Minimum normalised funnel margin per axis over all steps so far (docs/spec.md §6).
  const Vector6& min_margin() const { return run_.min_margin; }
  //! First time an (unenforced) funnel was left, or NaN-free -1 when never.
  double first_breach_time() const { return run_.first_breach_time; }
  //! Wall-clock seconds spent in step()/run().
  double wall_time() const { return wall_time_; }
  //! Minimum normalised margin of the estimated error (navigation = filter; else +inf).
  const Vector6& min_margin_estimated() const { return run_.min_margin_estimated; }
  //! First time the estimated error left the funnel (-1: never, or no filter).
  double first_breach_time_estimated() const { return run_.first_breach_time_estimated; }
  //! The sensors of the run (their recorded samples; none without sensors).
  const Sensors& sensors() const { return sensors_; }
  //! The navigation filter (navigation = filter) and its recorded estimate.
  const NavigationFilter& navigation_filter() const { return filter_; }
  const NavigationRecord& navigation_record() const { return navigation_; }
  //! True when the controller reads the navigation filter's estimate.
  bool uses_filter() const { return config_.filter; }

  //! External driving of the digital loop (an agent in place of the controller): runs the
  //! start of the first step and waits at t = 0 with measurement() ready. The controller given
  //! at construction is reset but never updated.
  Status start_external();
  //! Holds tau (before the saturation (3)) over one control period, integrates to the next
  //! sample and waits there (or runs to the end: the last sample is recorded with tau held).
  //! std::logic_error when the loop is not waiting at a sample.
  Status apply(const Vector6& tau);
  //! The same with thruster force demands in place of tau (a vehicle with thrusters): f is
  //! clipped to each thruster's limits and held; tau (recorded) is B f. std::invalid_argument
  //! for a wrong length or a non-finite entry.
  Status apply_thrusters(const ThrusterVector& forces);
  //! The thrusters of the run (size() == 0 without).
  const ThrusterActuator& thrusters() const { return actuator_; }
  //! True while the loop waits at a sample for apply().
  bool waiting() const { return run_.waiting; }
  //! The measurement of the present sample (external driving) or of the last update.
  const Measurement& measurement() const { return run_.measurement; }
  //! The signals of the present step's start (q_d, funnel, e of the measured pose now).
  const StageSignals& signals() const { return run_.signals; }

  //! Evaluates every signal and the derivative at (t, s) with tau_prev, without noise or
  //! current. Returns false when the evaluation fails (breach or singular attitude).
  bool evaluate(double t, const StateVector& s, const Vector6& tau_prev, StageSignals& out,
                StateVector& ds) const;

 private:
  friend struct internal::LoopAccess;  // the lane backends' one door (batch.cpp)
  bool stage(int index, double t, const StateVector& s, StateVector& ds,
             const internal::StageForm* stage_form);
  //! Classical RK4 from the state's time to t_next over the whole state, with V_hat advanced
  //! once per step through its stage form (internal::StageWeights). False when a stage failed.
  bool rk4_step_closed_loop(double t, double t_next);
  bool record(const StateVector& s, const StageSignals& sig);
  //! The funnel margins of sig.e (docs/spec.md §6) into the state's min_margin and
  //! first_breach_time; false when an error is on or outside its funnel.
  bool track_margins(double t, const StageSignals& sig);
  bool track_margins(double t, const double* e, const double* lower, const double* upper);
  void record_weights(const StateVector& s, double t);
  void finish(Status status, double t, int axis, double value, std::string message);
  bool check_state(double t);
  // Failure paths (cold, out of line): set the status and return false.
  bool check_state_failed(double t, double rate);
  bool fail_nonfinite_stage(int index, double t);
  bool fail_singular(double t, double theta, double cos_theta, bool crossed);
  bool fail_singular_measured(double t, double cos_theta);
  bool fail_breach(double t, const StageSignals& sig);
  bool fail_diverged(double t, const char* what, const char* hint);
  bool fail_controller(double t, const std::string& what);
  bool fail_navigation(double t);
  //! Sensors and filter at the step's start (docs/spec.md §14-15): the samples due now, the
  //! deliveries of now into the filter.
  bool sense(double t);
  void record_navigation();
  //! Digital loop: the step from the state's time (monitor, control update at sample instants,
  //! record, plant RK4 under the held tau_s); with `final`, only the sample at the end of the run.
  bool digital_step(bool final);
  //! Its parts: the step's start (attitude, time signals, measured pose into the history,
  //! funnel monitor, the measurement at a sample instant) ...
  bool sample_step();
  //! ... the controller's update from that measurement ...
  bool control_update(double t);
  //! ... and the record and the plant's RK4 step under the held command.
  bool plant_step(bool final);
  void build_measurement(double t);
  //! Holds tau (and its saturation) from now on; controller_error when not finite.
  bool hold_command(double t, const Vector6& tau);
  //! apply()'s loop once the command is held.
  Status run_to_next_sample(bool ok, std::chrono::steady_clock::time_point start);

  // The constant parts: the scenario and the components built from it.
  Scenario scenario_;
  Vehicle vehicle_;
  Environment environment_;  //!< (stateful: its current and noise draws advance each step)
  Funnel funnel_;
  std::shared_ptr<Controller> controller_;
  BuiltinController* builtin_ = nullptr;  //!< controller_ when built in
  internal::LoopConfiguration config_;    //!< derived once from the scenario
  internal::LoopState run_;               //!< what a step reads and writes
  internal::LoopWorkspace work_;          //!< the continuous step's scratch
  Recorder recorder_;
  ThrusterActuator actuator_;
  double wall_time_ = 0.0;
  std::atomic<bool> busy_{false};
  // Sensors and the navigation filter (last: the members the steps read stay where they were).
  Sensors sensors_;
  NavigationFilter filter_;
  NavigationRecord navigation_;
};

// The lane backends' door into a loop (internal/loop_state.hpp): the plain accessors inline.
inline const internal::LoopConfiguration& internal::LoopAccess::configuration(const ClosedLoop& l) {
  return l.config_;
}
inline internal::LoopState& internal::LoopAccess::state(ClosedLoop& l) { return l.run_; }
inline const internal::LoopState& internal::LoopAccess::state(const ClosedLoop& l) {
  return l.run_;
}
inline Environment& internal::LoopAccess::environment(ClosedLoop& l) { return l.environment_; }
inline const Environment& internal::LoopAccess::environment(const ClosedLoop& l) {
  return l.environment_;
}
inline const Funnel& internal::LoopAccess::funnel(const ClosedLoop& l) { return l.funnel_; }
inline const BuiltinController* internal::LoopAccess::builtin(const ClosedLoop& l) {
  return l.builtin_;
}
inline void internal::LoopAccess::add_wall_time(ClosedLoop& l, double seconds) {
  l.wall_time_ += seconds;
}

//! Open-loop run of the plant alone under a constant or tabulated input.
struct OpenLoopResult {
  std::vector<double> t;      //!< n + 1 times
  std::vector<double> q, nu;  //!< (n + 1) x 6 row-major
  StatusInfo status;
};
//! Integrates the plant by RK4 at dt for duration under tau (constant, saturated by (3)), or
//! under a table (tau_times, tau_values) interpolated linearly per axis at each stage time and
//! held at its end values outside, with the environment's disturbance delta(t) and ocean current
//! (the velocity relative to the water drives the damping, as in the closed loop; the current's
//! draws are those of a closed loop of the same environment). Ends with singular_attitude or
//! diverged when they happen.
OpenLoopResult simulate_open_loop(const VehicleParameters& vehicle,
                                  const EnvironmentParameters& environment, const Vector6& q0,
                                  const Vector6& nu0, double duration, double dt,
                                  const Vector6& tau, const std::vector<double>& tau_times,
                                  const std::vector<Vector6>& tau_values);

}  // namespace auvfunnel
