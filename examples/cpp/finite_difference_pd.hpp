//! The user controller of both examples (my_controller.cpp, my_controller_plugin.cpp): a
//! saturated PD with a finite-difference rate, written against the installed C++ API only.
#pragma once

#include <auvfunnel/closed_loop.hpp>
#include <string>

namespace af = auvfunnel;

//! tau = J(q)^T (-K_P e - K_D de/dt), de/dt by a backward difference over the control period.
class FiniteDifferencePd : public af::Controller {
 public:
  FiniteDifferencePd(double kp, double kd) : kp_(kp), kd_(kd) {}
  std::string name() const override { return "cpp_pd"; }
  void reset(const af::Scenario&) override { first_ = true; }
  af::Vector6 update(double, const af::Measurement& m) override {
    const af::Vector6 e = m.q - m.desired.pose;
    const af::Vector6 rate = first_ ? af::Vector6::Zero() : af::Vector6((e - previous_) / m.period);
    previous_ = e;
    first_ = false;
    af::Attitude attitude;
    attitude.set(m.q);
    af::Kinematics kinematics;
    kinematics.set(attitude);
    return kinematics.apply_transpose(-kp_ * e - kd_ * rate);
  }

 private:
  double kp_, kd_;
  bool first_ = true;
  af::Vector6 previous_ = af::Vector6::Zero();
};
