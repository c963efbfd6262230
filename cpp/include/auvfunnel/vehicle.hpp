//! \file vehicle.hpp
//! \brief The 6-DOF vehicle plant: parameters, kinematics J(q), Coriolis C(nu), restoring g(q),
//! actuator saturation (3)-(4) and the dynamics (1)-(2) of the paper.
#pragma once

#include <vector>

#include "auvfunnel/common.hpp"
#include "auvfunnel/thrusters.hpp"

namespace auvfunnel {

//! Physical parameters of the vehicle, Eq. (1)-(4). Defaults: the "pe1999" set of docs/spec.md
//! §1.1.
struct VehicleParameters {
  //! M = M_RB + M_A, symmetric positive definite [kg (1-3), kg m^2 (4-6)].
  Matrix6 inertia = diagonal6(215.0, 265.0, 265.0, 40.0, 80.0, 80.0);
  //! D, linear damping; D + D^T must be positive semidefinite [kg/s, kg m^2/s].
  Matrix6 linear_damping = diagonal6(70.0, 100.0, 100.0, 30.0, 50.0, 50.0);
  //! c >= 0 of the unmodeled term u_d(nu) = c o nu o |nu| (quadratic drag) [kg/m, kg m^2].
  Vector6 quadratic_drag = vector6(100.0, 200.0, 200.0, 50.0, 100.0, 100.0);
  //! W, weight [N].
  double weight = 1813.0;
  //! B, buoyancy [N].
  double buoyancy = 1813.0;
  //! r_g, centre of gravity in the body frame [m].
  Vector3 center_of_gravity = vector3(0.0, 0.0, 0.02);
  //! r_b, centre of buoyancy in the body frame [m].
  Vector3 center_of_buoyancy = vector3(0.0, 0.0, 0.0);
  //! tau_max > 0, actuator limits of (3) [N (1-3), N m (4-6)].
  Vector6 tau_max = vector6(300.0, 300.0, 300.0, 100.0, 100.0, 100.0);
  //! r > 0, ratio between commanded and applied input in (3) [-].
  double saturation_ratio = 1.0;
  //! The thrusters (empty: tau is applied directly through the box saturation (3), as in the
  //! paper). With thrusters the commanded tau is allocated to them (Scenario::allocation) and
  //! the plant sees tau_applied = B f; tau_max then only scales normalised actions and PD gains.
  std::vector<ThrusterParameters> thrusters;

  //! Throws std::invalid_argument naming the first invalid field and its value.
  void validate() const;
  //! The Pettersen & Egeland (1999) parameter set of docs/spec.md §1.1 (the defaults).
  static VehicleParameters pe1999() { return VehicleParameters{}; }
  //! BlueROV2 Heavy (8 T200 thrusters) of von Benzon et al., "An Open-Source Benchmark
  //! Simulator: Control of a BlueROV2 Underwater Robot", J. Mar. Sci. Eng. 10 (2022) 1898,
  //! Table A1, with its errata (added mass and damping entered with the signs that add mass and
  //! dissipate; beta_3 = 3 pi / 2). Body frame x forward, y starboard, z down (NED, as Eq. (2)).
  //! Thrusters: +-30.4 N, force curve F(V) of the normalised voltage, K(s) =
  //! (6136 s + 108700) / (s^3 + 89 s^2 + 9258 s + 108700). tau_max: the largest pure wrench
  //! per axis the thrusters can give (a linear program over their limits).
  static VehicleParameters bluerov2_heavy();
  //! RexROV2 of the UUV Simulator (uuvsimulator/rexrov2: urdf/rexrov2_base.xacro,
  //! xacro/rexrov2.gazebo.xacro, urdf/rexrov2_actuators.xacro, after Berg 2012), converted from
  //! the ROS body frame (x forward, y left, z up) to NED by T = diag(1, -1, -1) on every vector
  //! (M -> T6 M T6, T6 = blkdiag(T, T)). Six thrusters, +-1540 N, first order T = 0.05 s.
  static VehicleParameters rexrov2();
};

//! The trigonometric values of an attitude, generic over the scalar type.
template <typename T>
struct AttitudeT {
  T sin_phi = T(0.0), cos_phi = T(1.0), sin_theta = T(0.0), cos_theta = T(1.0), sin_psi = T(0.0),
    cos_psi = T(1.0);
};

//! J1, J2 and J2^{-1}, generic over the scalar type.
template <typename T>
struct KinematicsT {
  Matrix3T<T> rotation;            //!< J1: zyx rotation body -> inertial.
  Matrix3T<T> euler_rate;          //!< J2: body rates -> Euler-angle rates.
  Matrix3T<T> euler_rate_inverse;  //!< J2^{-1} (analytic).
};

//! The constants of the plant's dynamics (2), generic over the scalar type.
template <typename T>
struct PlantConstantsT {
  Matrix6T<T> inertia;          //!< M
  Matrix6T<T> inertia_inverse;  //!< M^{-1}
  Matrix6T<T> linear_damping;   //!< D
  Vector6T<T> quadratic_drag;   //!< c of u_d
  Vector6T<T> tau_max;          //!< saturation limits of (3)
  Vector3T<T> moment_gravity;   //!< W r_g - B r_b
  T weight_minus_buoyancy = T(0.0);
  T saturation_ratio = T(1.0);
};

//! Trigonometric values of the attitude (phi, theta, psi), computed once per evaluation.
struct Attitude : AttitudeT<double> {
  //! Fills the values from q(3..5).
  void set(const Vector6& q);
  //! True when |cos theta| < 1e-6, where J2 of docs/spec.md §1.1 is singular.
  bool singular() const { return std::abs(cos_theta) < kSingularCosine; }
};

//! J(q) = blkdiag(J1, J2) of Eq. (2) and its inverse, from one set of trig values.
struct Kinematics : KinematicsT<double> {
  //! Fills J1, J2, J2^{-1}; returns false (leaving J2 unset) when the attitude is singular.
  bool set(const Attitude& attitude);
  //! J(q) nu.
  Vector6 apply(const Vector6& nu) const;
  //! J(q)^{-1} y.
  Vector6 apply_inverse(const Vector6& y) const;
  //! J(q)^T y.
  Vector6 apply_transpose(const Vector6& y) const;
  //! J(q) as a 6x6 matrix.
  Matrix6 matrix() const;
};

//! J1(phi, theta, psi), zyx rotation matrix body -> inertial (docs/spec.md §1.1).
Matrix3 rotation_matrix(const Vector6& q);
//! J2(phi, theta), Euler-rate matrix; throws std::domain_error when |cos theta| < 1e-6.
Matrix3 euler_rate_matrix(const Vector6& q);
//! J(q) = blkdiag(J1, J2) of Eq. (2); throws std::domain_error when singular.
Matrix6 kinematics_matrix(const Vector6& q);
//! C(nu) of Eq. (2), the general Fossen form for a symmetric M (skew-symmetric).
Matrix6 coriolis_matrix(const Matrix6& inertia, const Vector6& nu);

//! The plant of Eq. (1)-(4): holds validated parameters and M^{-1}.
class Vehicle {
 public:
  explicit Vehicle(const VehicleParameters& parameters = VehicleParameters{});

  const VehicleParameters& parameters() const { return parameters_; }
  const Matrix6& inertia_inverse() const { return constants_.inertia_inverse; }
  //! The constants of (2) the generic dynamics use.
  const PlantConstantsT<double>& constants() const { return constants_; }

  //! tau_s = clamp(r tau, -tau_max, tau_max), Eq. (3).
  Vector6 saturate(const Vector6& tau) const;
  //! d_tau(tau) = tau_s - tau, Eq. (4).
  Vector6 saturation_nonlinearity(const Vector6& tau) const;
  //! g(q), general Fossen restoring vector (docs/spec.md §1.1).
  Vector6 restoring(const Attitude& attitude) const;
  //! g(q) from a pose.
  Vector6 restoring(const Vector6& q) const;
  //! u_d(nu) = c o nu o |nu|, the unmodeled term.
  Vector6 unmodeled(const Vector6& nu) const;
  //! C(nu) nu without forming C.
  Vector6 coriolis_times(const Vector6& nu) const;
  //! nu_dot from M nu_dot = -C(nu_r)nu_r - D nu_r - g(q) - u_d(nu_r) + tau_s + delta, Eq. (2),
  //! where nu_r = nu - nu_current is the velocity relative to the water (nu_current = 0 by
  //! default).
  Vector6 acceleration(const Attitude& attitude, const Vector6& nu_relative,
                       const Vector6& tau_applied, const Vector6& disturbance) const;
  //! Convenience overload computing the attitude from q (no current).
  Vector6 acceleration(const Vector6& q, const Vector6& nu, const Vector6& tau_applied,
                       const Vector6& disturbance) const;
  //! 0.5 nu^T M nu [J].
  double kinetic_energy(const Vector6& nu) const { return 0.5 * nu.dot(parameters_.inertia * nu); }

 private:
  VehicleParameters parameters_;
  PlantConstantsT<double> constants_;
};

}  // namespace auvfunnel
