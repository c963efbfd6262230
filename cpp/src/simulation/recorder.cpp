#include "auvfunnel/recorder.hpp"

namespace auvfunnel {

const char* channel_name(Channel c) {
  static const char* names[] = {"t",
                                "q",
                                "q_desired",
                                "e",
                                "eta_lower",
                                "eta_upper",
                                "epsilon",
                                "nu",
                                "nu_hat",
                                "observer_error",
                                "filtered_error_hat",
                                "tau",
                                "tau_applied",
                                "p_hat",
                                "W_norm",
                                "V_norm",
                                "F_norm",
                                "reinforcement",
                                "rho",
                                "disturbance",
                                "critic_firing",
                                "critic_output",
                                "critic_input_sum"};
  return names[int(c)];
}

int channel_width(Channel c) {
  switch (c) {
    case Channel::t:
    case Channel::W_norm:
    case Channel::V_norm:
    case Channel::F_norm:
    case Channel::critic_input_sum:
      return 1;
    case Channel::critic_firing:
      return 12;
    case Channel::rho:
      return 4;
    default:
      return 6;
  }
}

int doubles_per_sample() {
  int total = 0;
  for (int c = 0; c < kChannelCount; ++c) total += channel_width(Channel(c));
  return total;
}

const char* thruster_table_name(int k) {
  static const char* names[] = {"thruster_demand", "thruster_command", "thruster_force"};
  return names[k];
}

Recorder::Recorder(int capacity, int weight_capacity, int w_width, int v_width, int thrusters)
    : thrusters_(thrusters),
      capacity_(capacity),
      weight_capacity_(weight_capacity),
      w_width_(w_width),
      v_width_(v_width) {
  // new double[n]() clears the storage here: the loop then writes to memory already mapped (a
  // first touch inside the loop, page by page, measured 10-15 % slower per step on this VM)
  auto storage = [](long n) { return std::unique_ptr<double[]>(new double[std::size_t(n)]()); };
  for (int c = 0; c < kChannelCount; ++c)
    channels_[c] = storage(long(capacity) * channel_width(Channel(c)));
  for (auto& table : thruster_tables_) table = storage(long(capacity) * thrusters);
  weight_t_ = storage(weight_capacity);
  weight_W_ = storage(long(weight_capacity) * w_width);
  weight_V_ = storage(long(weight_capacity) * v_width);
}

bool Recorder::begin_weight_sample(double t, double*& w_row, double*& v_row) {
  if (weight_rows_ >= weight_capacity_) return false;
  weight_t_[weight_rows_] = t;
  w_row = weight_W_.get() + std::size_t(weight_rows_) * w_width_;
  v_row = weight_V_.get() + std::size_t(weight_rows_) * v_width_;
  return true;
}

}  // namespace auvfunnel
