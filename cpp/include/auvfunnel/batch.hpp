//! \file batch.hpp
//! \brief The batched closed loop: several continuous-mode runs advanced in lockstep, one case
//! per lane of the vector units (the components are written once over the scalar type), each
//! giving exactly the numbers of its run alone.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "auvfunnel/closed_loop.hpp"
#include "auvfunnel/simd_target.hpp"

namespace auvfunnel {

//! Cases one batch advances together with the code chosen at run time: 8 with AVX-512 (one
//! register of eight doubles), else 4 (one AVX2 register or two SSE2 registers).
int batch_lane_width();

//! "avx512", "avx2" or "portable": the code the batched loop runs here (AUVFUNNEL_SIMD=portable
//! or =avx2 caps the choice).
const char* batch_simd_target();

//! Why a loop cannot run in a batch ("" when it can): it must have a built-in controller, run
//! in the continuous mode (control_period = 0), have no thrusters, and not have been stepped.
std::string batch_refusal(const ClosedLoop& loop);

//! Whether two batchable loops can share a batch: the same controller kind and law switches,
//! dt, number of steps, recording intervals, and the same use of noise and current (every
//! value may differ: vehicle, gains, funnel, initial state, trajectory, disturbance, seeds).
bool batch_compatible(const ClosedLoop& a, const ClosedLoop& b);

//! One batch: up to batch_lane_width() batch_compatible loops advanced together in the lanes.
//! The constructor loads them (and allocates); run() runs them to their ends and allocates
//! nothing; each loop then holds exactly what ClosedLoop::run() would have left.
class ClosedLoopBatch {
 public:
  //! target: the vector code (a target the CPU lacks falls back to the next one).
  //! std::invalid_argument for an empty or too long list, a loop that cannot be batched or is
  //! not compatible with the first, or a loop given twice.
  explicit ClosedLoopBatch(const std::vector<ClosedLoop*>& loops,
                           SimdTarget target = SimdTarget::automatic);
  //! Deprecated: target as an int (-1 automatic, 0 portable, 1 avx2, 2 avx512).
  [[deprecated("pass a SimdTarget")]] ClosedLoopBatch(const std::vector<ClosedLoop*>& loops,
                                                      int target);
  ~ClosedLoopBatch();
  ClosedLoopBatch(const ClosedLoopBatch&) = delete;
  ClosedLoopBatch& operator=(const ClosedLoopBatch&) = delete;
  //! The lanes of this batch (4, or 8 with AVX-512).
  int lanes() const;
  //! Runs every loop to its end (once; a second call does nothing).
  void run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

//! Whether loop's next ClosedLoop::apply() can run in lanes (apply_batch): an externally driven
//! loop waiting at a sample, without thrusters, whose next control period neither ends the run
//! nor holds a record or weight sample, and whose controller blocks were checked since their
//! last update (so the first period after start_external() always runs alone).
bool apply_batch_ready(const ClosedLoop& loop);

//! Whether two apply_batch_ready loops can share lanes: the same dt, control period, and use of
//! noise and current (every value may differ, and so may their step indices).
bool apply_batch_compatible(const ClosedLoop& a, const ClosedLoop& b);

//! ClosedLoop::apply(commands[k]) for count (1 to batch_lane_width()) apply_batch_ready,
//! compatible loops, the plant of each in the lanes of one SIMD register (the Gymnasium vector
//! env's step): each loop is left exactly as apply() would leave it, and status[k] is its
//! status. A lane that meets a singular attitude, a non-finite state or a funnel breach runs its
//! period alone (apply) from where it started. Allocates nothing. target as ClosedLoopBatch.
void apply_batch(ClosedLoop* const* loops, const Vector6* commands, int count, Status* status,
                 SimdTarget target = SimdTarget::automatic);
//! Deprecated: target as an int (-1 automatic, 0 portable, 1 avx2, 2 avx512).
[[deprecated("pass a SimdTarget")]] void apply_batch(ClosedLoop* const* loops,
                                                     const Vector6* commands, int count,
                                                     Status* status, int target);
//! The SimdTarget of the deprecated int targets (-1 automatic, 0 portable, 1 avx2, 2 avx512);
//! std::invalid_argument naming `target` otherwise.
SimdTarget simd_target_from_int(int target);

//! Settings of run_batch().
struct BatchSettings {
  //! Worker threads (0: one per hardware thread; 1: the calling thread only) [-]
  int threads = 0;
  //! false: every loop runs alone (ClosedLoop::run), as a reference for the batched numbers [-]
  bool batch = true;
  //! The vector code: automatic (chosen at run time), portable (4 lanes), avx2 (4 lanes),
  //! avx512 (8 lanes); a target the CPU lacks falls back to the next one [-]
  SimdTarget target = SimdTarget::automatic;
  //! Throws std::invalid_argument naming the field and its value.
  void validate() const;
};

//! Runs every loop to its end. Batchable loops are grouped (batch_compatible) into batches of
//! batch_lane_width() cases, the last one of a group padded; the others run alone. Each loop
//! ends exactly as ClosedLoop::run() would leave it: status, state, recorded signals and
//! weights, margins (a lane that breaches or diverges stops there while the others go on).
//! wall_time() of a batched loop is its share of its batch's time.
void run_batch(const std::vector<ClosedLoop*>& loops, const BatchSettings& settings = {});

}  // namespace auvfunnel
