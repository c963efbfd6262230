//! \file recorder.hpp
//! \brief Preallocated, decimated recording of the signals of docs/spec.md §5 into row-major
//! arrays.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "auvfunnel/common.hpp"

namespace auvfunnel {

//! The recorded channels: name and width of each.
enum class Channel : int {
  t,
  q,
  q_desired,
  e,
  eta_lower,
  eta_upper,
  epsilon,
  nu,
  nu_hat,
  observer_error,
  filtered_error_hat,
  tau,
  tau_applied,
  p_hat,
  W_norm,
  V_norm,
  F_norm,
  reinforcement,
  rho,
  disturbance,
  critic_firing,     //!< sigma_f of (25)-(26): [lower (6); upper (6)]
  critic_output,     //!< 0.5 F_hat^T sigma_f of (26)
  critic_input_sum,  //!< the sum of the critic's inputs that alone sets sigma_f
  count
};
constexpr int kChannelCount = int(Channel::count);
const char* channel_name(Channel c);
int channel_width(Channel c);
//! Numbers stored per signal sample (the widths of all channels).
int doubles_per_sample();

//! The per-thruster tables recorded with each signal sample of a thruster-driven vehicle.
enum class ThrusterTable : int {
  demand,   //!< allocated force f of each thruster [N]
  command,  //!< command u sent to it (normalised where it has a force curve, else N)
  force     //!< force it delivers (after dead band, force curve and dynamics) [N]
};
const char* thruster_table_name(int k);

//! A fixed-capacity table of rows per channel, cleared when made; appending never allocates.
class Recorder {
 public:
  Recorder() = default;
  //! Reserves room for `capacity` signal samples and `weight_capacity` weight samples, and for
  //! `thrusters` entries per sample of each thruster table (ThrusterTable).
  Recorder(int capacity, int weight_capacity, int w_width, int v_width, int thrusters = 0);
  //! Pointer to the row of channel c for the next sample (call begin_sample() first).
  double* row(Channel c) { return channels_[int(c)].get() + std::size_t(rows_) * channel_width(c); }
  //! Starts a new signal sample; returns false when the capacity is exhausted.
  bool begin_sample() {
    if (rows_ >= capacity_) return false;
    return true;
  }
  void end_sample() { ++rows_; }
  //! Starts a weight sample; returns pointers for (t, W, V) rows, or false if full.
  bool begin_weight_sample(double t, double*& w_row, double*& v_row);
  void end_weight_sample() { ++weight_rows_; }

  //! Row of thruster table k (ThrusterTable) for the next sample.
  double* thruster_row(int k) {
    return thruster_tables_[std::size_t(k)].get() + std::size_t(rows_) * thrusters_;
  }
  //! Row-major data of thruster table k (rows() x thrusters()).
  const double* thruster_table(int k) const { return thruster_tables_[std::size_t(k)].get(); }
  int thrusters() const { return thrusters_; }

  int rows() const { return rows_; }
  int weight_rows() const { return weight_rows_; }
  int w_width() const { return w_width_; }
  int v_width() const { return v_width_; }
  //! Row-major data of channel c (rows() x width; rows once written never change).
  const double* channel(Channel c) const { return channels_[int(c)].get(); }
  const double* weight_times() const { return weight_t_.get(); }
  const double* weights_W() const { return weight_W_.get(); }  //!< weight_rows() x w_width()
  const double* weights_V() const { return weight_V_.get(); }  //!< weight_rows() x v_width()

 private:
  std::array<std::unique_ptr<double[]>, kChannelCount> channels_;
  std::unique_ptr<double[]> weight_t_, weight_W_, weight_V_;
  std::array<std::unique_ptr<double[]>, 3> thruster_tables_;
  int thrusters_ = 0;
  int capacity_ = 0, weight_capacity_ = 0, rows_ = 0, weight_rows_ = 0, w_width_ = 0, v_width_ = 0;
};

}  // namespace auvfunnel
