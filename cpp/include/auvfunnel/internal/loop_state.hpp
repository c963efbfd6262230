//! \file internal/loop_state.hpp
//! \brief The closed loop as data (not part of the API): what ClosedLoop derives once from its
//! scenario (LoopConfiguration), what a step reads and writes (LoopState) and its scratch
//! (LoopWorkspace). The lane backends (batch.cpp) load and store a loop's state through
//! LoopAccess. A new signal between the plant and the controller (a sensor) adds its settings
//! to LoopConfiguration, its state to LoopState and its update to the step
//! (ClosedLoop::sample_step for the digital loop, ClosedLoop::stage for the continuous one):
//! docs/architecture.md, "Adding a sensor".
#pragma once

#include <limits>
#include <vector>

#include "auvfunnel/controller.hpp"
#include "auvfunnel/status.hpp"
#include "auvfunnel/vehicle.hpp"

namespace auvfunnel {
class ClosedLoop;
class Environment;
class Funnel;
class Recorder;

namespace internal {

//! Derived once from the scenario and the controller at construction; never changed by a step.
struct LoopConfiguration {
  long total_steps = 0;          //!< round(duration / dt)
  bool digital = false;          //!< the digital loop (a user controller or control_period > 0)
  long control_steps = 1;        //!< T_c / dt (1 when continuous)
  long delay_steps = 0;          //!< measurement_delay / dt
  bool noisy = false;            //!< measurement noise on some axis
  bool current = false;          //!< an ocean current (mean or Gauss-Markov)
  bool thrusters = false;        //!< the vehicle has thrusters (the actuator is used)
  bool enforces_funnel = false;  //!< a breach ends the run (nfrlc, ppc_mnn)
  bool sensors = false;          //!< some sensor is on (docs/spec.md §14)
  bool filter = false;           //!< the controller reads the navigation filter (§15)
  std::vector<int> w_entries, v_entries;  //!< recorded entries of vec(W), vec(V)
};

//! Everything a step of the loop reads and writes (besides the workspace, the recorder and the
//! environment's generator): the time, the closed-loop state vector, the tau history, the
//! signals of the present step, the funnel margins and the status.
struct LoopState {
  double time = 0.0;                        //!< t_k [s]
  long step = 0;                            //!< k
  StateVector state = StateVector::Zero();  //!< s = [q, nu, l1, l2, vec W, vec V, vec F, p_hat]
  Vector6 tau_prev = Vector6::Zero();       //!< tau_prev of the step (stage 1 of the last one)
  Vector6 tau_stage1 = Vector6::Zero();     //!< commanded tau of this step's stage 1
  double input_weights_norm2 = 0.0;         //!< ||V_hat||_F^2 after the last step (check_state)
  double cos_theta_start = 1.0;             //!< cos(theta) at the step's first stage
  StageSignals signals;                     //!< the signals of the present step's start
  //! The time of the time-only signals (q_d, funnel, delta) now in signals (NaN: none yet).
  double time_signals_at = std::numeric_limits<double>::quiet_NaN();
  Vector6 min_margin = Vector6::Constant(std::numeric_limits<double>::infinity());
  double first_breach_time = -1.0;  //!< first time an unenforced funnel was left (-1: never)
  StatusInfo status;
  bool record_now = false, weights_now = false;  //!< this step records a sample / weights
  // The digital loop.
  std::vector<Vector6> history_q, history_nu;  //!< measured poses of the last delay+1 steps
  Measurement measurement;                     //!< of the present (or last) sample
  StageSignals control_signals;           //!< stage-1 signals of the last update of a built-in law
  Vector6 tau_command = Vector6::Zero();  //!< held commanded tau
  Vector6 tau_applied_held = Vector6::Zero();  //!< held tau_s (or the thrusters' wrench)
  Vector6 disturbance_next = Vector6::Zero();  //!< delta at disturbance_next_at
  double disturbance_next_at = std::numeric_limits<double>::quiet_NaN();
  Attitude step_attitude;      //!< of the pose at the step's start
  Kinematics step_kinematics;  //!< J(q) of the pose at the step's start
  bool waiting = false;        //!< external driving: at a sample, waiting for apply()
  //! Digital loop: a control update wrote the controller blocks since the last check_state.
  bool controller_state_changed = true;
  // The navigation filter (docs/spec.md §15; last, so that the members above keep their places).
  //! The margins of the estimated error (navigation = filter), as min_margin of the true one.
  Vector6 min_margin_estimated = Vector6::Constant(std::numeric_limits<double>::infinity());
  double first_breach_time_estimated = -1.0;
  Vector6 e_estimated = Vector6::Zero();  //!< the estimated error of the present step
};

//! The scratch of the continuous RK4 step (its four stages and the stage inputs x_hat).
struct LoopWorkspace {
  StateVector k1 = StateVector::Zero(), k2 = StateVector::Zero(), k3 = StateVector::Zero(),
              k4 = StateVector::Zero(), tmp = StateVector::Zero();
  NetworkInput stage_inputs[4];
};

//! The one door of the lane backends (batch.cpp) into a loop: its configuration and state, and
//! the step's own operations that a lane hands back to its loop (failures, margins, records).
struct LoopAccess {
  static const LoopConfiguration& configuration(const ClosedLoop& l);
  static LoopState& state(ClosedLoop& l);
  static const LoopState& state(const ClosedLoop& l);
  static Environment& environment(ClosedLoop& l);
  static const Environment& environment(const ClosedLoop& l);
  static const Funnel& funnel(const ClosedLoop& l);
  static const BuiltinController* builtin(const ClosedLoop& l);
  static void add_wall_time(ClosedLoop& l, double seconds);
  static bool fail_nonfinite_stage(ClosedLoop& l, int index, double t);
  static bool fail_singular(ClosedLoop& l, double t, double theta, double cos_theta, bool crossed);
  static bool fail_singular_measured(ClosedLoop& l, double t, double cos_theta);
  static bool fail_breach(ClosedLoop& l, double t, const StageSignals& signals);
  static bool fail_diverged(ClosedLoop& l, double t, const char* what, const char* hint);
  static bool track_margins(ClosedLoop& l, double t, const double* e, const double* lower,
                            const double* upper);
  static bool record(ClosedLoop& l, const StateVector& s, const StageSignals& signals);
  static void record_weights(ClosedLoop& l, const StateVector& s, double t);
  static void finish(ClosedLoop& l, Status status, double t, int axis, double value,
                     std::string message);
  static bool check_state(ClosedLoop& l, double t);
  static void build_measurement(ClosedLoop& l, double t);
};

}  // namespace internal
}  // namespace auvfunnel
