// The plant (1)-(4) written once over the scalar type (scalar.hpp): attitude, kinematics J(q),
// Coriolis C(nu) nu, restoring g(q), the saturation (3) and the acceleration of (2). Vehicle and
// Kinematics (double) call these; the batched loop calls them on RealN.
//
// The sums of the matrix products run in the orders of the Eigen expressions these replaced
// (SSE2 packets of two rows: rows 0 and 1 of a 3x3 product summed left to right, row 2 as
// Eigen's scalar redux a0 + (a1 + a2)), so the paper runs keep their bits.
#pragma once

#include "auvfunnel/vehicle.hpp"
#include "numerics/scalar.hpp"
#include "numerics/vector_math.hpp"

namespace auvfunnel::generic {

template <typename T>
AUVFUNNEL_ALWAYS_INLINE T sum3_linear(const T& a0, const T& a1, const T& a2) {
  return (a0 + a1) + a2;
}
template <typename T>
AUVFUNNEL_ALWAYS_INLINE T sum3_tree(const T& a0, const T& a1, const T& a2) {
  return a0 + (a1 + a2);
}

//! sin and cos of phi, theta, psi = angles[0..2].
template <typename T>
AUVFUNNEL_ALWAYS_INLINE void attitude_set(const T* angles, AttitudeT<T>& a) {
  T sine[3], cosine[3];
  vmath::sin_cos<3>(angles, sine, cosine);
  a.sin_phi = sine[0];
  a.cos_phi = cosine[0];
  a.sin_theta = sine[1];
  a.cos_theta = cosine[1];
  a.sin_psi = sine[2];
  a.cos_psi = cosine[2];
}

//! |cos theta| < 1e-6: J2 singular (docs/spec.md §1.1).
template <typename T>
AUVFUNNEL_ALWAYS_INLINE Mask<T> attitude_singular(const AttitudeT<T>& a) {
  return vabs(a.cos_theta) < T(kSingularCosine);
}

//! J1, J2^{-1} and (where not singular) J2 of Eq. (2); returns the singular mask. For double
//! J2 is left unset when singular; for lanes every lane is written (a singular lane's values
//! are discarded by the caller).
template <typename T>
AUVFUNNEL_ALWAYS_INLINE Mask<T> kinematics_set(const AttitudeT<T>& a, KinematicsT<T>& k) {
  const T sf = a.sin_phi, cf = a.cos_phi, st = a.sin_theta, ct = a.cos_theta, sp = a.sin_psi,
          cp = a.cos_psi;
  auto& r = k.rotation;
  r(0, 0) = cp * ct;
  r(0, 1) = -sp * cf + cp * st * sf;
  r(0, 2) = sp * sf + cp * cf * st;
  r(1, 0) = sp * ct;
  r(1, 1) = cp * cf + sf * st * sp;
  r(1, 2) = -cp * sf + st * sp * cf;
  r(2, 0) = -st;
  r(2, 1) = ct * sf;
  r(2, 2) = ct * cf;
  auto& ri = k.euler_rate_inverse;
  ri(0, 0) = T(1.0);
  ri(0, 1) = T(0.0);
  ri(0, 2) = -st;
  ri(1, 0) = T(0.0);
  ri(1, 1) = cf;
  ri(1, 2) = ct * sf;
  ri(2, 0) = T(0.0);
  ri(2, 1) = -sf;
  ri(2, 2) = ct * cf;
  const auto singular = attitude_singular(a);
  if constexpr (std::is_same_v<T, double>) {
    if (singular) return singular;
  }
  const T inverse_ct = 1.0 / ct, tt = st * inverse_ct;  // one division
  auto& e = k.euler_rate;
  e(0, 0) = T(1.0);
  e(0, 1) = sf * tt;
  e(0, 2) = cf * tt;
  e(1, 0) = T(0.0);
  e(1, 1) = cf;
  e(1, 2) = -sf;
  e(2, 0) = T(0.0);
  e(2, 1) = sf * inverse_ct;
  e(2, 2) = cf * inverse_ct;
  return singular;
}

//! out = J(q) nu.
template <typename T, typename In, typename Out>
AUVFUNNEL_ALWAYS_INLINE void kinematics_apply(const KinematicsT<T>& k, const In& nu, Out& out) {
  const auto& r = k.rotation;
  const auto& e = k.euler_rate;
  out(0) = sum3_linear<T>(r(0, 0) * nu(0), r(0, 1) * nu(1), r(0, 2) * nu(2));
  out(1) = sum3_linear<T>(r(1, 0) * nu(0), r(1, 1) * nu(1), r(1, 2) * nu(2));
  out(2) = sum3_tree<T>(r(2, 0) * nu(0), r(2, 1) * nu(1), r(2, 2) * nu(2));
  for (int i = 0; i < 3; ++i)
    out(3 + i) = sum3_linear<T>(e(i, 0) * nu(3), e(i, 1) * nu(4), e(i, 2) * nu(5));
}

//! out = J(q)^{-1} y.
template <typename T, typename In, typename Out>
AUVFUNNEL_ALWAYS_INLINE void kinematics_apply_inverse(const KinematicsT<T>& k, const In& y,
                                                      Out& out) {
  const auto& r = k.rotation;
  const auto& ri = k.euler_rate_inverse;
  for (int i = 0; i < 3; ++i)
    out(i) = sum3_linear<T>(r(0, i) * y(0), r(1, i) * y(1), r(2, i) * y(2));
  for (int i = 0; i < 3; ++i)
    out(3 + i) = sum3_linear<T>(ri(i, 0) * y(3), ri(i, 1) * y(4), ri(i, 2) * y(5));
}

//! out = J(q)^T y.
template <typename T, typename In, typename Out>
AUVFUNNEL_ALWAYS_INLINE void kinematics_apply_transpose(const KinematicsT<T>& k, const In& y,
                                                        Out& out) {
  const auto& r = k.rotation;
  const auto& e = k.euler_rate;
  for (int i = 0; i < 3; ++i)
    out(i) = sum3_linear<T>(r(0, i) * y(0), r(1, i) * y(1), r(2, i) * y(2));
  for (int i = 0; i < 3; ++i)
    out(3 + i) = sum3_linear<T>(e(0, i) * y(3), e(1, i) * y(4), e(2, i) * y(5));
}

//! nu_r(0..2) -= J1^T current: the velocity relative to the water (the current is inertial).
template <typename T, typename In, typename Out>
AUVFUNNEL_ALWAYS_INLINE void subtract_current(const KinematicsT<T>& k, const In& current,
                                              Out& nu_r) {
  const auto& r = k.rotation;
  T body[3];
  for (int i = 0; i < 3; ++i)
    body[i] = sum3_linear<T>(r(0, i) * current(0), r(1, i) * current(1), r(2, i) * current(2));
  for (int i = 0; i < 3; ++i) nu_r(i) = nu_r(i) - body[i];
}

//! tau_s = clamp(r tau, -tau_max, tau_max), Eq. (3).
template <typename T, typename In, typename Out>
AUVFUNNEL_ALWAYS_INLINE void saturate(const PlantConstantsT<T>& c, const In& tau, Out& out) {
  for (int i = 0; i < 6; ++i) {
    const T v = c.saturation_ratio * tau(i), limit = c.tau_max(i);
    const T upper = select(limit < v, limit, v);
    out(i) = select(upper < T(-limit), T(-limit), upper);
  }
}

//! g(q), the general Fossen restoring vector (docs/spec.md §1.1).
template <typename T, typename Out>
AUVFUNNEL_ALWAYS_INLINE void restoring(const PlantConstantsT<T>& c, const AttitudeT<T>& a, Out& g) {
  const T wb = c.weight_minus_buoyancy;
  const T mx = c.moment_gravity(0), my = c.moment_gravity(1), mz = c.moment_gravity(2);
  const T st = a.sin_theta, ct = a.cos_theta, sf = a.sin_phi, cf = a.cos_phi;
  g(0) = wb * st;
  g(1) = -wb * ct * sf;
  g(2) = -wb * ct * cf;
  g(3) = -my * ct * cf + mz * ct * sf;
  g(4) = mz * st + mx * ct * cf;
  g(5) = -mx * ct * sf - my * st;
}

//! o = a x b.
template <typename T>
AUVFUNNEL_ALWAYS_INLINE void cross(const T* a, const T* b, T* o) {
  o[0] = a[1] * b[2] - a[2] * b[1];
  o[1] = a[2] * b[0] - a[0] * b[2];
  o[2] = a[0] * b[1] - a[1] * b[0];
}

//! C(nu) nu without forming C (the general form for a symmetric M).
template <typename T, typename In, typename Out>
AUVFUNNEL_ALWAYS_INLINE void coriolis_times(const PlantConstantsT<T>& c, const In& nu, Out& out) {
  const auto& m = c.inertia;
  T a1[3], a2[3];
  for (int i = 0; i < 3; ++i) {
    const T p1[3] = {m(i, 0) * nu(0), m(i, 1) * nu(1), m(i, 2) * nu(2)};
    const T p2[3] = {m(i, 3) * nu(3), m(i, 4) * nu(4), m(i, 5) * nu(5)};
    const T q1[3] = {m(i + 3, 0) * nu(0), m(i + 3, 1) * nu(1), m(i + 3, 2) * nu(2)};
    const T q2[3] = {m(i + 3, 3) * nu(3), m(i + 3, 4) * nu(4), m(i + 3, 5) * nu(5)};
    if (i < 2) {
      a1[i] = sum3_linear(p1[0], p1[1], p1[2]) + sum3_linear(p2[0], p2[1], p2[2]);
      a2[i] = sum3_linear(q1[0], q1[1], q1[2]) + sum3_linear(q2[0], q2[1], q2[2]);
    } else {
      a1[i] = sum3_tree(p1[0], p1[1], p1[2]) + sum3_tree(p2[0], p2[1], p2[2]);
      a2[i] = sum3_tree(q1[0], q1[1], q1[2]) + sum3_tree(q2[0], q2[1], q2[2]);
    }
  }
  const T v1[3] = {nu(0), nu(1), nu(2)}, v2[3] = {nu(3), nu(4), nu(5)};
  T c1[3], c2[3], c3[3];
  cross(a1, v2, c1);
  cross(a1, v1, c2);
  cross(a2, v2, c3);
  for (int i = 0; i < 3; ++i) {
    out(i) = -c1[i];
    out(3 + i) = -c2[i] - c3[i];
  }
}

//! u_d(nu)_i = c_i nu_i |nu_i|, the unmodeled term (quadratic drag).
template <typename T>
AUVFUNNEL_ALWAYS_INLINE T unmodeled(const T& drag, const T& nu) {
  return drag * nu * vabs(nu);
}

//! nu_dot of M nu_dot = -C(nu_r) nu_r - D nu_r - g(q) - u_d(nu_r) + tau_s + delta, Eq. (2).
template <typename T, typename In1, typename In2, typename In3, typename Out>
AUVFUNNEL_ALWAYS_INLINE void acceleration(const PlantConstantsT<T>& c, const AttitudeT<T>& a,
                                          const In1& nu_r, const In2& tau_applied,
                                          const In3& disturbance, Out& out) {
  T cor[6], rest[6], rhs[6];
  struct View {
    T* p;
    AUVFUNNEL_ALWAYS_INLINE T& operator()(int i) const { return p[i]; }
  };
  View cor_v{cor}, rest_v{rest};
  coriolis_times(c, nu_r, cor_v);
  restoring(c, a, rest_v);
  for (int i = 0; i < 6; ++i) {
    const T drag = unmodeled(c.quadratic_drag(i), nu_r(i));
    T damping = c.linear_damping(i, 0) * nu_r(0);
    for (int j = 1; j < 6; ++j) damping = damping + c.linear_damping(i, j) * nu_r(j);
    rhs[i] = ((((tau_applied(i) + disturbance(i)) - cor[i]) - rest[i]) - drag) - damping;
  }
  for (int i = 0; i < 6; ++i) {
    T s = c.inertia_inverse(i, 0) * rhs[0];
    for (int j = 1; j < 6; ++j) s = s + c.inertia_inverse(i, j) * rhs[j];
    out(i) = s;
  }
}

//! The one singularity test of the plant (docs/spec.md §1.1), for every mode, the lanes and the
//! open loop: sets the attitude and J(q) of `pose` and returns the mask of states where J2 is
//! singular (|cos theta| < 1e-6) or theta crossed +-90 deg since the step's first stage (cos
//! theta of the other sign than `cos_theta_start`: as singular as landing on it). `crossed`
//! receives the crossing part (for the message).
template <typename T>
AUVFUNNEL_ALWAYS_INLINE Mask<T> plant_attitude(const T* pose, const T& cos_theta_start,
                                               AttitudeT<T>& a, KinematicsT<T>& k,
                                               Mask<T>& crossed) {
  attitude_set(pose + 3, a);
  crossed = a.cos_theta * cos_theta_start < T(0.0);
  const Mask<T> singular = kinematics_set(a, k);
  return singular || crossed;
}

//! The plant's derivative, Eq. (1)-(2), the one copy every mode (continuous stage, digital
//! plant step), the lanes and the open loop evaluate: q_dot = J(q) nu and nu_dot of
//! M nu_dot = -C(nu_r) nu_r - D nu_r - g(q) - u_d(nu_r) + tau_s + delta, with nu_r the velocity
//! relative to the water, nu - [J1^T current; 0] (`current` in the inertial frame; null: no
//! current, nu_r = nu).
template <typename T, typename Nu, typename Tau, typename Disturbance, typename QDot,
          typename NuDot>
AUVFUNNEL_ALWAYS_INLINE void plant_derivative(const PlantConstantsT<T>& c, const AttitudeT<T>& a,
                                              const KinematicsT<T>& k, const Nu& nu,
                                              const Vector3T<T>* current, const Tau& tau_applied,
                                              const Disturbance& disturbance, QDot& q_dot,
                                              NuDot& nu_dot) {
  Vector6T<T> nu_r;
  for (int i = 0; i < 6; ++i) nu_r(i) = nu(i);
  if (current) subtract_current(k, *current, nu_r);
  kinematics_apply(k, nu, q_dot);
  acceleration(c, a, nu_r, tau_applied, disturbance, nu_dot);
}

}  // namespace auvfunnel::generic
