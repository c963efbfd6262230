#include "auvfunnel/vehicle.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "model/vehicle_generic.hpp"
#include "numerics/vector_math.hpp"

namespace auvfunnel {

void VehicleParameters::validate() const {
  using namespace detail;
  require_finite("inertia", inertia);
  for (int i = 0; i < 6; ++i)
    for (int j = i + 1; j < 6; ++j) {
      const double scale =
          std::max(1.0, std::max(std::abs(inertia(i, j)), std::abs(inertia(j, i))));
      if (std::abs(inertia(i, j) - inertia(j, i)) > 1e-12 * scale)
        fail(element("inertia", i, j),
             "must equal inertia[" + std::to_string(j) + "," + std::to_string(i) +
                 "] (M must be symmetric)",
             inertia(i, j));
    }
  {
    Eigen::SelfAdjointEigenSolver<Matrix6> eig(inertia, Eigen::EigenvaluesOnly);
    const double smallest = eig.eigenvalues().minCoeff();
    if (!(smallest > 0.0))
      fail("inertia", "must be positive definite (smallest eigenvalue shown)", smallest);
  }
  require_finite("linear_damping", linear_damping);
  {
    const Matrix6 sym = 0.5 * (linear_damping + linear_damping.transpose());
    Eigen::SelfAdjointEigenSolver<Matrix6> eig(sym, Eigen::EigenvaluesOnly);
    const double smallest = eig.eigenvalues().minCoeff();
    const double tol = 1e-12 * std::max(1.0, sym.cwiseAbs().maxCoeff());
    if (smallest < -tol)
      fail("linear_damping",
           "must be positive semidefinite, no negative damping (smallest "
           "eigenvalue of its symmetric part shown)",
           smallest);
  }
  require_nonnegative("quadratic_drag", quadratic_drag);
  require_nonnegative("weight", weight);
  require_nonnegative("buoyancy", buoyancy);
  require_finite("center_of_gravity", center_of_gravity);
  require_finite("center_of_buoyancy", center_of_buoyancy);
  require_positive("tau_max", tau_max);
  require_positive("saturation_ratio", saturation_ratio);
  if (!thrusters.empty()) (void)allocation_matrix(thrusters);  // each thruster, and rank 6
}

namespace {
Matrix3 rotation_z(double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Matrix3 r;
  r << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
  return r;
}
}  // namespace

VehicleParameters VehicleParameters::bluerov2_heavy() {
  VehicleParameters p;
  const double m = 13.5, g = 9.82, rho = 1000.0, volume = 0.0134;
  // M = M_RB + M_A (r_g = 0), Table A1; added mass printed as magnitudes (X_udot = -6.36 ...).
  p.inertia = diagonal6(m + 6.36, m + 7.12, m + 18.68, 0.26 + 0.189, 0.23 + 0.135, 0.37 + 0.222);
  // D(nu) = D_l + D_q |nu|, printed as magnitudes (X_u = -13.7 ...): dissipative with these signs.
  p.linear_damping = diagonal6(13.7, 0.0, 33.0, 0.0, 0.8, 0.0);
  p.quadratic_drag = vector6(141.0, 217.0, 190.0, 1.19, 0.47, 1.5);
  p.weight = m * g;
  p.buoyancy = rho * g * volume;
  p.center_of_gravity = Vector3::Zero();
  p.center_of_buoyancy = vector3(0.0, 0.0, -0.01);
  p.saturation_ratio = 1.0;
  const double alpha[4] = {0.0, 5.05, 1.91, kPi}, beta[4] = {0.0, kPi / 2, 3 * kPi / 2, kPi},
               gamma[4] = {0.0, 4.15, 1.01, kPi};
  const Vector3 horizontal = vector3(0.156, 0.111, 0.085), vertical = vector3(0.120, 0.218, 0.0);
  const Vector3 heading = vector3(1.0 / std::sqrt(2.0), -1.0 / std::sqrt(2.0), 0.0);
  for (int i = 0; i < 8; ++i) {
    ThrusterParameters t;
    t.name = "T" + std::to_string(i + 1);
    if (i < 4) {
      t.position = rotation_z(alpha[i]) * horizontal;
      t.direction = rotation_z(beta[i]) * heading;
    } else {
      t.position = rotation_z(gamma[i - 4]) * vertical;
      t.direction = vector3(0.0, 0.0, -1.0);
    }
    t.max_forward = 30.4;
    t.max_reverse = -30.4;
    t.force_curve = {8.9, 176.0, -404.1, 389.9, -140.3};  // F(V), V in [-1, 1]
    t.dynamics = ThrusterDynamics::transfer_function;
    t.numerator = {6136.0, 108700.0};
    t.denominator = {1.0, 89.0, 9258.0, 108700.0};
    p.thrusters.push_back(t);
  }
  // The largest pure force / moment per axis within +-30.4 N (linear program, tests check it).
  p.tau_max = vector6(85.97825753523, 85.97825753523, 121.51237862, 26.42099, 14.617925, 22.949017);
  return p;
}

VehicleParameters VehicleParameters::rexrov2() {
  VehicleParameters p;
  const double m = 1862.87, g = 9.81, rho = 1028.0, volume = 1.83826;
  // ROS (x forward, y left, z up) -> NED body frame: T = diag(1, -1, -1).
  const Vector3 flip = vector3(1.0, -1.0, -1.0);
  Vector6 flip6;
  flip6 << flip, flip;
  Matrix3 inertia_ros;  // URDF inertia tensor (ixx, ixy, ixz, iyy, iyz, izz)
  inertia_ros << 525.39, 1.44, 33.41, 1.44, 794.20, 2.6, 33.41, 2.6, 691.23;
  Matrix6 added_ros;  // rexrov2.gazebo.xacro, <added_mass> (Berg 2012 p. 28)
  added_ros << 779.79, -6.8773, -103.32, 8.5426, -165.54, -7.8033,  //
      -6.8773, 1222, 51.29, 409.44, -5.8488, 62.726,                //
      -103.32, 51.29, 3659.9, 6.1112, -386.42, 10.774,              //
      8.5426, 409.44, 6.1112, 534.9, -10.027, 21.019,               //
      -165.54, -5.8488, -386.42, -10.027, 842.69, -1.1162,          //
      -7.8033, 62.726, 10.775, 21.019, -1.1162, 224.32;
  // The printed matrix is symmetric but for 10.774 / 10.775 at (2, 5): its symmetric part.
  const Matrix6 added = 0.5 * (added_ros + added_ros.transpose());
  Matrix6 rigid = Matrix6::Zero();
  rigid.topLeftCorner<3, 3>() = m * Matrix3::Identity();
  rigid.bottomRightCorner<3, 3>() = inertia_ros;
  p.inertia = flip6.asDiagonal() * (rigid + added) * flip6.asDiagonal();
  // <linear_damping> and <quadratic_damping> are printed negative (X_u < 0 convention).
  p.linear_damping = diagonal6(74.82, 69.48, 728.4, 268.8, 309.77, 105.0);
  p.quadratic_drag = vector6(748.22, 992.53, 1821.01, 672.0, 774.44, 523.27);
  p.weight = m * g;
  p.buoyancy = rho * g * volume;  // 1028 kg/m^3: the UUV Simulator's sea water
  p.center_of_gravity = Vector3::Zero();
  p.center_of_buoyancy = flip.cwiseProduct(vector3(0.0, 0.0, 0.3));
  const double position[6][3] = {{0.4878, 0, 0.2373},       {-0.8217, 0, 0.589},
                                 {0.8654, -0.5322, 0.5332}, {0.8654, 0.5322, 0.5332},
                                 {-0.7076, 0.5129, 0.2404}, {-0.7076, -0.5129, 0.2404}};
  const double pitch_deg[6] = {0, -75, -67.5, 67.5, 0, 0}, yaw_deg[6] = {90, 0, 90, 90, 25, -25};
  for (int i = 0; i < 6; ++i) {
    ThrusterParameters t;
    t.name = "thruster_" + std::to_string(i);
    const double pitch = pitch_deg[i] * kPi / 180.0, yaw = yaw_deg[i] * kPi / 180.0;
    // the thruster's x axis under URDF rpy (roll about it changes nothing)
    const Vector3 d_ros =
        vector3(std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw), -std::sin(pitch));
    t.position = flip.cwiseProduct(vector3(position[i][0], position[i][1], position[i][2]));
    t.direction = flip.cwiseProduct(d_ros).normalized();
    t.max_forward = 1540.0;  // rexrov2_control/config/thruster_manager.yaml max_thrust
    t.max_reverse = -1540.0;
    t.dynamics = ThrusterDynamics::first_order;
    t.time_constant = 0.05;  // dyn_time_constant of the thruster macro
    p.thrusters.push_back(t);
  }
  p.tau_max = vector6(2693.965985, 1599.627302, 3060.492468, 1863.769214, 2648.550182, 2988.696751);
  return p;
}

void Attitude::set(const Vector6& q) { generic::attitude_set(q.data() + 3, *this); }

bool Kinematics::set(const Attitude& a) { return !generic::kinematics_set(a, *this); }

Vector6 Kinematics::apply(const Vector6& nu) const {
  Vector6 out;
  generic::kinematics_apply(*this, nu, out);
  return out;
}

Vector6 Kinematics::apply_inverse(const Vector6& y) const {
  Vector6 out;
  generic::kinematics_apply_inverse(*this, y, out);
  return out;
}

Vector6 Kinematics::apply_transpose(const Vector6& y) const {
  Vector6 out;
  generic::kinematics_apply_transpose(*this, y, out);
  return out;
}

Matrix6 Kinematics::matrix() const {
  Matrix6 j = Matrix6::Zero();
  j.topLeftCorner<3, 3>() = rotation;
  j.bottomRightCorner<3, 3>() = euler_rate;
  return j;
}

Matrix3 rotation_matrix(const Vector6& q) {
  Attitude a;
  a.set(q);
  Kinematics k;
  k.set(a);
  return k.rotation;
}

Matrix3 euler_rate_matrix(const Vector6& q) {
  Attitude a;
  a.set(q);
  Kinematics k;
  if (!k.set(a))
    throw std::domain_error("euler_rate_matrix: |cos(theta)| < 1e-6 (theta = " +
                            detail::format_number(q(4)) + " rad), J2 is singular");
  return k.euler_rate;
}

Matrix6 kinematics_matrix(const Vector6& q) {
  Attitude a;
  a.set(q);
  Kinematics k;
  if (!k.set(a))
    throw std::domain_error("kinematics_matrix: |cos(theta)| < 1e-6 (theta = " +
                            detail::format_number(q(4)) + " rad), J2 is singular");
  return k.matrix();
}

Matrix6 coriolis_matrix(const Matrix6& m, const Vector6& nu) {
  const Vector3 a1 =
      m.topLeftCorner<3, 3>() * nu.head<3>() + m.topRightCorner<3, 3>() * nu.tail<3>();
  const Vector3 a2 =
      m.bottomLeftCorner<3, 3>() * nu.head<3>() + m.bottomRightCorner<3, 3>() * nu.tail<3>();
  Matrix6 c = Matrix6::Zero();
  c.topRightCorner<3, 3>() = -skew(a1);
  c.bottomLeftCorner<3, 3>() = -skew(a1);
  c.bottomRightCorner<3, 3>() = -skew(a2);
  return c;
}

Vehicle::Vehicle(const VehicleParameters& parameters) : parameters_(parameters) {
  parameters_.validate();
  constants_.inertia = parameters_.inertia;
  constants_.inertia_inverse = parameters_.inertia.llt().solve(Matrix6::Identity());
  constants_.linear_damping = parameters_.linear_damping;
  constants_.quadratic_drag = parameters_.quadratic_drag;
  constants_.tau_max = parameters_.tau_max;
  constants_.moment_gravity = parameters_.weight * parameters_.center_of_gravity -
                              parameters_.buoyancy * parameters_.center_of_buoyancy;
  constants_.weight_minus_buoyancy = parameters_.weight - parameters_.buoyancy;
  constants_.saturation_ratio = parameters_.saturation_ratio;
}

Vector6 Vehicle::saturate(const Vector6& tau) const {
  Vector6 out;
  generic::saturate(constants_, tau, out);
  return out;
}

Vector6 Vehicle::saturation_nonlinearity(const Vector6& tau) const { return saturate(tau) - tau; }

Vector6 Vehicle::restoring(const Attitude& a) const {
  Vector6 g;
  generic::restoring(constants_, a, g);
  return g;
}

Vector6 Vehicle::restoring(const Vector6& q) const {
  Attitude a;
  a.set(q);
  return restoring(a);
}

Vector6 Vehicle::unmodeled(const Vector6& nu) const {
  Vector6 out;
  for (int i = 0; i < 6; ++i) out(i) = generic::unmodeled(constants_.quadratic_drag(i), nu(i));
  return out;
}

Vector6 Vehicle::coriolis_times(const Vector6& nu) const {
  Vector6 out;
  generic::coriolis_times(constants_, nu, out);
  return out;
}

Vector6 Vehicle::acceleration(const Attitude& attitude, const Vector6& nu_r,
                              const Vector6& tau_applied, const Vector6& disturbance) const {
  Vector6 out;
  generic::acceleration(constants_, attitude, nu_r, tau_applied, disturbance, out);
  return out;
}

Vector6 Vehicle::acceleration(const Vector6& q, const Vector6& nu, const Vector6& tau_applied,
                              const Vector6& disturbance) const {
  Attitude a;
  a.set(q);
  return acceleration(a, nu, tau_applied, disturbance);
}

}  // namespace auvfunnel
