#include "auvfunnel/vector_env.hpp"

#include <algorithm>
#include <cmath>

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

LoopPool::LoopPool(int threads) : parts_(threads) {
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

void LoopPool::run_share(int part) {
  const int parts = parts_;
  for (int i = part; i < n_; i += parts) {
    if (!active_[i]) continue;
    try {
      if (width_ == 0) {
        Vector6 tau;
        for (int j = 0; j < 6; ++j) tau(j) = commands_[6 * i + j];
        status_[i] = loops_[i]->apply(tau);
      } else {
        ThrusterVector forces(width_);
        for (int j = 0; j < width_; ++j) forces(j) = commands_[std::size_t(width_) * i + j];
        status_[i] = loops_[i]->apply_thrusters(forces);
      }
    } catch (const std::exception& error) {
      // a misuse (a loop not waiting at a sample): reported by apply() on the calling thread
      status_[i] = loops_[i]->status().status;
      std::lock_guard<std::mutex> lock(mutex_);
      if (error_.empty()) error_ = "loop " + std::to_string(i) + ": " + error.what();
    }
  }
}

void LoopPool::work(int part) {
  long seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
    }
    run_share(part);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (--pending_ == 0) done_.notify_one();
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
  {
    std::lock_guard<std::mutex> lock(mutex_);
    width_ = width;
    loops_ = loops;
    n_ = n;
    commands_ = commands;
    active_ = active;
    status_ = status;
    error_.clear();
    pending_ = int(workers_.size());
    ++generation_;
  }
  start_.notify_all();
  run_share(0);
  std::unique_lock<std::mutex> lock(mutex_);
  done_.wait(lock, [&] { return pending_ == 0; });
  if (!error_.empty()) throw std::runtime_error("LoopPool.apply: " + error_);
}

}  // namespace auvfunnel
