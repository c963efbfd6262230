//! \file trajectory.hpp
//! \brief Desired trajectories q_d(t) with exact first and second derivatives (docs/spec.md §1.3):
//! helix (default), constant pose, per-axis sinusoid and a user table (natural C^2 cubic spline).
#pragma once

#include <variant>
#include <vector>

#include "auvfunnel/common.hpp"

namespace auvfunnel {

//! q_d, q_d_dot, q_d_ddot at one time.
template <typename T>
struct DesiredStateT {
  Vector6T<T> pose = Vector6T<T>::Zero();          //!< q_d [m, rad]
  Vector6T<T> velocity = Vector6T<T>::Zero();      //!< q_d_dot [m/s, rad/s]
  Vector6T<T> acceleration = Vector6T<T>::Zero();  //!< q_d_ddot [m/s^2, rad/s^2]
};
using DesiredState = DesiredStateT<double>;

//! Helix of docs/spec.md §1.3: x = c_x + R cos(w t), y = c_y + R sin(w t), z = c_z + v_z t,
//! phi = roll, theta = pitch, psi = yaw_0 + yaw_rate t.
struct HelixTrajectory {
  double radius = 5.0;                      //!< R [m]
  double angular_rate = 0.1;                //!< w [rad/s]
  Vector3 center = vector3(0.0, 5.0, 5.0);  //!< (c_x, c_y, c_z) [m]
  double climb_rate = 0.1;                  //!< v_z [m/s]
  double yaw_rate = 0.05;                   //!< [rad/s]
  double yaw_0 = 0.0;                       //!< psi at t = 0 [rad]
  double roll = 0.0;                        //!< constant phi_d [rad]
  double pitch = 0.0;                       //!< constant theta_d [rad]
  void validate() const;
  void evaluate(double t, DesiredState& out) const;
};

//! A constant pose q_d (set-point regulation).
struct ConstantTrajectory {
  Vector6 pose = Vector6::Zero();  //!< q_d [m, rad]
  void validate() const;
  void evaluate(double t, DesiredState& out) const;
};

//! Per-axis sinusoid q_d,i = offset_i + amplitude_i sin(frequency_i t + phase_i).
struct SinusoidTrajectory {
  Vector6 offset = Vector6::Zero();     //!< [m, rad]
  Vector6 amplitude = Vector6::Zero();  //!< [m, rad]
  Vector6 frequency = Vector6::Zero();  //!< [rad/s]
  Vector6 phase = Vector6::Zero();      //!< [rad]
  void validate() const;
  void evaluate(double t, DesiredState& out) const;
};

//! A user table (t_k, q_d,k) interpolated per axis by a natural cubic spline (C^2, zero second
//! derivative at both ends) and extrapolated linearly with the end slope outside the table.
class TableTrajectory {
 public:
  TableTrajectory() = default;
  //! times: n >= 2 strictly increasing [s]; poses: n x 6, row k = q_d(t_k) [m, rad].
  TableTrajectory(std::vector<double> times, std::vector<Vector6> poses);
  const std::vector<double>& times() const { return times_; }
  const std::vector<Vector6>& poses() const { return poses_; }
  void validate() const;
  void evaluate(double t, DesiredState& out) const;

 private:
  std::vector<double> times_;
  std::vector<Vector6> poses_;
  std::vector<Vector6> second_derivatives_;  //!< spline moments at the knots
};

//! One of the trajectory kinds; evaluated without allocation or Python callbacks.
using TrajectoryVariant =
    std::variant<HelixTrajectory, ConstantTrajectory, SinusoidTrajectory, TableTrajectory>;

//! Evaluates a trajectory variant at t.
void evaluate_trajectory(const TrajectoryVariant& trajectory, double t, DesiredState& out);
//! Validates a trajectory variant (throws std::invalid_argument).
void validate_trajectory(const TrajectoryVariant& trajectory);

}  // namespace auvfunnel
