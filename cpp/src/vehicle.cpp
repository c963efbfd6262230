#include "auvfunnel/vehicle.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "vector_math.hpp"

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
}

void Attitude::set(const Vector6& q) {
  double sine[3], cosine[3];
  vmath::sin_cos<3>(q.data() + 3, sine, cosine);
  sin_phi = sine[0];
  cos_phi = cosine[0];
  sin_theta = sine[1];
  cos_theta = cosine[1];
  sin_psi = sine[2];
  cos_psi = cosine[2];
}

bool Kinematics::set(const Attitude& a) {
  const double sf = a.sin_phi, cf = a.cos_phi, st = a.sin_theta, ct = a.cos_theta, sp = a.sin_psi,
               cp = a.cos_psi;
  rotation << cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st,  //
      sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf,          //
      -st, ct * sf, ct * cf;
  euler_rate_inverse << 1.0, 0.0, -st, 0.0, cf, ct * sf, 0.0, -sf, ct * cf;
  if (a.singular()) return false;
  const double inverse_ct = 1.0 / ct, tt = st * inverse_ct;  // one division
  euler_rate << 1.0, sf * tt, cf * tt, 0.0, cf, -sf, 0.0, sf * inverse_ct, cf * inverse_ct;
  return true;
}

Vector6 Kinematics::apply(const Vector6& nu) const {
  Vector6 out;
  out.head<3>().noalias() = rotation * nu.head<3>();
  out.tail<3>().noalias() = euler_rate * nu.tail<3>();
  return out;
}

Vector6 Kinematics::apply_inverse(const Vector6& y) const {
  Vector6 out;
  out.head<3>().noalias() = rotation.transpose() * y.head<3>();
  out.tail<3>().noalias() = euler_rate_inverse * y.tail<3>();
  return out;
}

Vector6 Kinematics::apply_transpose(const Vector6& y) const {
  Vector6 out;
  out.head<3>().noalias() = rotation.transpose() * y.head<3>();
  out.tail<3>().noalias() = euler_rate.transpose() * y.tail<3>();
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
  inertia_inverse_ = parameters_.inertia.llt().solve(Matrix6::Identity());
  moment_gravity_ = parameters_.weight * parameters_.center_of_gravity -
                    parameters_.buoyancy * parameters_.center_of_buoyancy;
}

Vector6 Vehicle::saturate(const Vector6& tau) const {
  // min(max(r tau, -tau_max), tau_max) per axis, as branch-free selects
  Vector6 out;
  const double r = parameters_.saturation_ratio;
  for (int i = 0; i < 6; ++i) {
    const double v = r * tau(i), limit = parameters_.tau_max(i);
    const double upper = limit < v ? limit : v;
    out(i) = upper < -limit ? -limit : upper;
  }
  return out;
}

Vector6 Vehicle::saturation_nonlinearity(const Vector6& tau) const { return saturate(tau) - tau; }

Vector6 Vehicle::restoring(const Attitude& a) const {
  const double wb = parameters_.weight - parameters_.buoyancy;
  const double mx = moment_gravity_.x(), my = moment_gravity_.y(), mz = moment_gravity_.z();
  const double st = a.sin_theta, ct = a.cos_theta, sf = a.sin_phi, cf = a.cos_phi;
  Vector6 g;
  g << wb * st, -wb * ct * sf, -wb * ct * cf,  //
      -my * ct * cf + mz * ct * sf,            //
      mz * st + mx * ct * cf,                  //
      -mx * ct * sf - my * st;
  return g;
}

Vector6 Vehicle::restoring(const Vector6& q) const {
  Attitude a;
  a.set(q);
  return restoring(a);
}

Vector6 Vehicle::unmodeled(const Vector6& nu) const {
  return parameters_.quadratic_drag.cwiseProduct(nu).cwiseProduct(nu.cwiseAbs());
}

Vector6 Vehicle::coriolis_times(const Vector6& nu) const {
  const Matrix6& m = parameters_.inertia;
  const Vector3 v1 = nu.head<3>(), v2 = nu.tail<3>();
  const Vector3 a1 = m.topLeftCorner<3, 3>() * v1 + m.topRightCorner<3, 3>() * v2;
  const Vector3 a2 = m.bottomLeftCorner<3, 3>() * v1 + m.bottomRightCorner<3, 3>() * v2;
  Vector6 out;
  out.head<3>() = -a1.cross(v2);
  out.tail<3>() = -a1.cross(v1) - a2.cross(v2);
  return out;
}

Vector6 Vehicle::acceleration(const Attitude& attitude, const Vector6& nu_r,
                              const Vector6& tau_applied, const Vector6& disturbance) const {
  Vector6 rhs =
      tau_applied + disturbance - coriolis_times(nu_r) - restoring(attitude) - unmodeled(nu_r);
  rhs.noalias() -= parameters_.linear_damping * nu_r;
  Vector6 out;
  out.noalias() = inertia_inverse_ * rhs;
  return out;
}

Vector6 Vehicle::acceleration(const Vector6& q, const Vector6& nu, const Vector6& tau_applied,
                              const Vector6& disturbance) const {
  Attitude a;
  a.set(q);
  return acceleration(a, nu, tau_applied, disturbance);
}

}  // namespace auvfunnel
