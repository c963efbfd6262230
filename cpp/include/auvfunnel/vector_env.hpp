//! \file vector_env.hpp
//! \brief Many closed loops driven from outside at once (reinforcement-learning environments):
//! the observation of an externally driven loop, and a thread pool that applies one command to
//! each of N loops in parallel (ClosedLoop::apply), with no allocation per step.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "auvfunnel/closed_loop.hpp"

namespace auvfunnel {

//! Layout and scales of the funnel-tracking observation (float32, every entry bounded):
//! [rho (6), funnel width ratio (6), measured pose (6), q_d_dot (6), previous action (6),
//!  and the measured nu (6) where the scenario measures it].
struct ObservationSettings {
  //! rho_i = (e_i - (eta_u + eta_l)/2) / ((eta_u - eta_l)/2): -1..1 inside the funnel, clipped
  //! to +-rho_limit [-]
  double rho_limit = 1.5;
  //! positions of the measured pose divided by this, clipped to +-10 [m]
  double position_scale = 100.0;
  //! q_d_dot and nu clipped to +-rate_limit [m/s, rad/s]
  double rate_limit = 10.0;
  void validate() const;
  //! Number of entries: 30, or 36 with the velocity.
  static int size(bool velocity) { return velocity ? 36 : 30; }
};

//! Writes the observation of `loop`'s present measurement (ClosedLoop::measurement()) into
//! out[0..size): the error relative to its funnel, the funnel width over its initial width,
//! the measured pose (positions scaled, angles wrapped to [-pi, pi]), q_d_dot, the previous
//! action (in [-1, 1]) and nu where measured.
void write_observation(const ClosedLoop& loop, const Vector6& previous_action,
                       const ObservationSettings& settings, const Vector6& initial_width,
                       float* out);

//! A fixed set of worker threads that applies a command to each loop of a batch (the calling
//! thread works too). Not re-entrant: one apply() at a time. Between two apply() calls the
//! workers wait spinning for up to 2 ms (then blocked), so that a step's hand-off costs no
//! thread wake-up.
class LoopPool {
 public:
  //! threads >= 1 (1: everything on the calling thread). batch: the plants of the loops
  //! ready for it (apply_batch_ready) advance in SIMD lanes, batch_lane_width() at a time (the
  //! same numbers as one loop at a time, batch = false).
  explicit LoopPool(int threads, bool batch = true);
  ~LoopPool();
  LoopPool(const LoopPool&) = delete;
  LoopPool& operator=(const LoopPool&) = delete;
  int threads() const { return parts_; }
  //! Whether ready loops advance in lanes (the constructor's batch).
  bool batch() const { return batch_; }
  //! For every i with active[i]: status[i] = loops[i]->apply(tau of row i of `commands`, n x 6).
  //! The loops run to their ends; then the first exception of a loop (e.g. std::logic_error for
  //! a loop not waiting at a sample) is thrown here as std::runtime_error naming the loop.
  void apply(ClosedLoop* const* loops, int n, const double* commands, const bool* active,
             Status* status);
  //! The same with thruster force demands: row i of `commands` (n x width, width = the loops'
  //! thruster count) goes to loops[i]->apply_thrusters().
  void apply_thrusters(ClosedLoop* const* loops, int n, int width, const double* commands,
                       const bool* active, Status* status);

 private:
  void work(int part);
  void run_share(int part);
  //! Keeps the first error of a step for apply() to throw (any thread).
  void note_error(int index, const char* what);
  void dispatch(ClosedLoop* const* loops, int n, int width, const double* commands,
                const bool* active, Status* status);
  int parts_ = 1;
  bool batch_ = true;
  int width_ = 0;  //!< 0: tau rows of 6; else thruster rows of width_
  std::vector<std::thread> workers_;
  // Hand-off: the workers and the caller spin on the atomics for a while (an env's steps come
  // every few hundred microseconds; waking a blocked thread can take as long on a VM), then
  // block on the condition variables.
  std::mutex mutex_;
  std::condition_variable start_, done_;
  std::atomic<long> generation_{0};
  std::atomic<int> pending_{0};
  std::atomic<bool> stop_{false};
  int sleeping_ = 0;  //!< workers blocked on start_ (under mutex_)
  ClosedLoop* const* loops_ = nullptr;
  const double* commands_ = nullptr;
  const bool* active_ = nullptr;
  Status* status_ = nullptr;
  int n_ = 0;
  std::string error_;
};

}  // namespace auvfunnel
