#include "auvfunnel/vector_env.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>

#include "auvfunnel/batch.hpp"

namespace auvfunnel {

void ObservationSettings::validate() const {
  detail::require_positive("rho_limit", rho_limit);
  detail::require_positive("position_scale", position_scale);
  detail::require_positive("rate_limit", rate_limit);
}

namespace {
float clipped(double value, double limit) {
  return float(std::max(-limit, std::min(limit, value)));
}
}  // namespace

void write_observation(const ClosedLoop& loop, const Vector6& previous_action,
                       const ObservationSettings& settings, const Vector6& initial_width,
                       float* out) {
  const Measurement& m = loop.measurement();
  for (int i = 0; i < 6; ++i) {
    const double lower = m.funnel.lower(i), upper = m.funnel.upper(i);
    const double e = m.q(i) - m.desired.pose(i);
    const double half = 0.5 * (upper - lower);
    out[i] = clipped((e - 0.5 * (upper + lower)) / half, settings.rho_limit);
    out[6 + i] = clipped((upper - lower) / initial_width(i), 1.0);
    out[12 + i] = i < 3 ? clipped(m.q(i) / settings.position_scale, 10.0)
                        : float(std::atan2(std::sin(m.q(i)), std::cos(m.q(i))));
    out[18 + i] = clipped(m.desired.velocity(i), settings.rate_limit);
    out[24 + i] = clipped(previous_action(i), 1.0);
    if (m.has_velocity) out[30 + i] = clipped(m.nu(i), settings.rate_limit);
  }
}

LoopPool::LoopPool(int threads, bool batch) : parts_(threads), batch_(batch) {
  if (threads < 1) detail::fail("threads", "must be >= 1", threads);
  workers_.reserve(std::size_t(threads - 1));
  for (int k = 1; k < threads; ++k) workers_.emplace_back([this, k] { work(k); });
}

LoopPool::~LoopPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  start_.notify_all();
  for (auto& w : workers_) w.join();
}

namespace {
// How long a thread spins on an atomic before it blocks (the gap between two env steps).
constexpr double kSpinSeconds = 2e-3;

inline void pause() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

// Spins until ready() or kSpinSeconds have passed; true when ready.
template <typename F>
bool spin_until(F&& ready) {
  const auto start = std::chrono::steady_clock::now();
  for (;;) {
    for (int i = 0; i < 64; ++i) {
      if (ready()) return true;
      pause();
    }
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >
        kSpinSeconds)
      return ready();
  }
}
}  // namespace

void LoopPool::note_error(int index, const char* what) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (error_.empty()) error_ = "loop " + std::to_string(index) + ": " + what;
}

void LoopPool::run_share(int part) {
  const int parts = parts_;
  // Loops ready for the lanes go in groups of the lane width (apply_batch); the others alone.
  // The portable code's lanes (two SSE2 registers) are slower than one loop at a time, and a
  // group pays only from 3 (AVX-512, 8 lanes) or 2 (AVX2, 4 lanes) loops on (measured with
  // bench_step ... external batch): smaller ones run alone.
  const bool lanes = batch_ && std::strcmp(batch_simd_target(), "portable") != 0;
  const int width = lanes ? batch_lane_width() : 1;
  const int minimum = width == 8 ? 3 : 2;
  ClosedLoop* group[8];
  Vector6 group_tau[8];
  Status group_status[8];
  int group_index[8];
  int grouped = 0;
  auto flush = [&] {
    if (grouped == 0) return;
    if (grouped < minimum) {
      for (int k = 0; k < grouped; ++k) {
        const int i = group_index[k];
        try {
          status_[i] = group[k]->apply(group_tau[k]);
        } catch (const std::exception& error) {
          status_[i] = group[k]->status().status;
          note_error(i, error.what());
        }
      }
      grouped = 0;
      return;
    }
    try {
      apply_batch(group, group_tau, grouped, group_status);
      for (int k = 0; k < grouped; ++k) status_[group_index[k]] = group_status[k];
    } catch (const std::exception& error) {
      for (int k = 0; k < grouped; ++k) status_[group_index[k]] = group[k]->status().status;
      note_error(group_index[0], error.what());
    }
    grouped = 0;
  };
  for (int i = part; i < n_; i += parts) {
    if (!active_[i]) continue;
    try {
      if (width_ == 0) {
        Vector6 tau;
        for (int j = 0; j < 6; ++j) tau(j) = commands_[6 * i + j];
        if (width > 1 && tau.allFinite() && apply_batch_ready(*loops_[i])) {
          bool repeated = false;  // a loop given twice takes its periods one after the other
          for (int k = 0; k < grouped; ++k) repeated = repeated || group[k] == loops_[i];
          if (repeated || (grouped > 0 && !apply_batch_compatible(*group[0], *loops_[i]))) flush();
          group[grouped] = loops_[i];
          group_tau[grouped] = tau;
          group_index[grouped] = i;
          if (++grouped == width) flush();
          continue;
        }
        status_[i] = loops_[i]->apply(tau);
      } else {
        ThrusterVector forces(width_);
        for (int j = 0; j < width_; ++j) forces(j) = commands_[std::size_t(width_) * i + j];
        status_[i] = loops_[i]->apply_thrusters(forces);
      }
    } catch (const std::exception& error) {
      // a misuse (a loop not waiting at a sample): reported by apply() on the calling thread
      status_[i] = loops_[i]->status().status;
      note_error(i, error.what());
    }
  }
  flush();
}

void LoopPool::work(int part) {
  long seen = 0;
  for (;;) {
    auto started = [&] {
      return stop_.load(std::memory_order_acquire) ||
             generation_.load(std::memory_order_acquire) != seen;
    };
    if (!spin_until(started)) {
      std::unique_lock<std::mutex> lock(mutex_);
      ++sleeping_;
      start_.wait(lock, started);
      --sleeping_;
    }
    if (stop_.load(std::memory_order_acquire)) return;
    seen = generation_.load(std::memory_order_acquire);
    run_share(part);
    if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      std::lock_guard<std::mutex> lock(mutex_);
      done_.notify_one();
    }
  }
}

void LoopPool::apply(ClosedLoop* const* loops, int n, const double* commands, const bool* active,
                     Status* status) {
  dispatch(loops, n, 0, commands, active, status);
}

void LoopPool::apply_thrusters(ClosedLoop* const* loops, int n, int width, const double* commands,
                               const bool* active, Status* status) {
  if (width < 1 || width > kMaxThrusters)
    throw std::invalid_argument("LoopPool.apply_thrusters: width must be 1..16, got " +
                                std::to_string(width));
  dispatch(loops, n, width, commands, active, status);
}

void LoopPool::dispatch(ClosedLoop* const* loops, int n, int width, const double* commands,
                        const bool* active, Status* status) {
  width_ = width;
  loops_ = loops;
  n_ = n;
  commands_ = commands;
  active_ = active;
  status_ = status;
  error_.clear();
  pending_.store(int(workers_.size()), std::memory_order_relaxed);
  generation_.fetch_add(1, std::memory_order_acq_rel);  // publishes the job
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (sleeping_ > 0) start_.notify_all();
  }
  run_share(0);
  auto done = [&] { return pending_.load(std::memory_order_acquire) == 0; };
  if (!spin_until(done)) {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, done);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (!error_.empty()) throw std::runtime_error("LoopPool.apply: " + error_);
}

}  // namespace auvfunnel
