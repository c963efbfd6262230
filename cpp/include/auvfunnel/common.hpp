//! \file common.hpp
//! \brief Shared Eigen types, problem sizes and validation helpers of auvfunnel.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

namespace auvfunnel {

using Vector3 = Eigen::Matrix<double, 3, 1>;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Vector4 = Eigen::Matrix<double, 4, 1>;
using Matrix3 = Eigen::Matrix<double, 3, 3>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

constexpr double kPi = 3.14159265358979323846;

//! Number of axes (surge, sway, heave, roll, pitch, yaw).
constexpr int kAxes = 6;
//! N_h, hidden sigmoids of the actor MNN (18).
constexpr int kHidden = 6;
//! N, rules of the critic IT2FNN (25).
constexpr int kRules = 6;
//! N_i + 1, length of the network input x_hat (docs/spec.md §2).
constexpr int kInputs = 79;

// Fixed-size storage generic over the scalar type (double, or the four-lane scalar of the
// batched loop, cpp/src/numerics/scalar.hpp): the data structs below are templates with a double
// alias.
template <typename T>
using Vector3T = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Vector4T = Eigen::Matrix<T, 4, 1>;
template <typename T>
using Vector6T = Eigen::Matrix<T, 6, 1>;
template <typename T>
using Matrix3T = Eigen::Matrix<T, 3, 3>;
template <typename T>
using Matrix6T = Eigen::Matrix<T, 6, 6>;
template <typename T>
using NetworkInputT = Eigen::Matrix<T, kInputs, 1>;
template <typename T>
using HiddenVectorT = Eigen::Matrix<T, kHidden + 1, 1>;
template <typename T>
using FiringVectorT = Eigen::Matrix<T, 2 * kRules, 1>;

using NetworkInput = Eigen::Matrix<double, kInputs, 1>;           //!< x_hat
using HiddenVector = Eigen::Matrix<double, kHidden + 1, 1>;       //!< sigma(V^T x)
using OutputWeights = Eigen::Matrix<double, kHidden + 1, kAxes>;  //!< W_hat (7x6)
using InputWeights = Eigen::Matrix<double, kInputs, kHidden>;     //!< V_hat (79x6)
using FiringVector = Eigen::Matrix<double, 2 * kRules, 1>;        //!< sigma_f (12)
using CriticWeights = Eigen::Matrix<double, 2 * kRules, kAxes>;   //!< F_hat (12x6)
using OutputWeightsMap = Eigen::Map<OutputWeights>;  //!< W_hat block of the closed-loop state
using InputWeightsMap = Eigen::Map<InputWeights>;    //!< V_hat block of the closed-loop state
using CriticWeightsMap = Eigen::Map<CriticWeights>;  //!< F_hat block of the closed-loop state
using ConstOutputWeightsMap = Eigen::Map<const OutputWeights>;  //!< read-only W_hat view
using ConstInputWeightsMap = Eigen::Map<const InputWeights>;    //!< read-only V_hat view
using ConstCriticWeightsMap = Eigen::Map<const CriticWeights>;  //!< read-only F_hat view

//! |cos(theta)| below which the Euler-rate matrix J2 is treated as singular (docs/spec.md §1.1).
constexpr double kSingularCosine = 1e-6;

//! sin(x) and cos(x) in one call where the C library offers it (glibc's sincos).
inline void sin_cos(double x, double& s, double& c) {
#if defined(__GLIBC__)
  ::sincos(x, &s, &c);
#else
  s = std::sin(x);
  c = std::cos(x);
#endif
}

//! Returns diag(a, ..., f) as a 6x6 matrix.
inline Matrix6 diagonal6(double a, double b, double c, double d, double e, double f) {
  Vector6 v;
  v << a, b, c, d, e, f;
  return v.asDiagonal();
}

//! Returns the 6-vector (a, ..., f).
inline Vector6 vector6(double a, double b, double c, double d, double e, double f) {
  Vector6 v;
  v << a, b, c, d, e, f;
  return v;
}

//! Returns the 3-vector (a, b, c).
inline Vector3 vector3(double a, double b, double c) { return Vector3(a, b, c); }

//! Returns the cross-product (skew-symmetric) matrix S(a), S(a) b = a x b.
inline Matrix3 skew(const Vector3& a) {
  Matrix3 s;
  s << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return s;
}

namespace detail {

//! Formats a number so that messages show it exactly enough to act on.
inline std::string format_number(double value) {
  std::ostringstream out;
  out.precision(12);
  out << value;
  return out.str();
}

//! Throws std::invalid_argument("<field>: <what>, got <value>").
[[noreturn]] inline void fail(const std::string& field, const std::string& what, double value) {
  throw std::invalid_argument(field + ": " + what + ", got " + format_number(value));
}

inline void require_finite(const std::string& field, double value) {
  if (!std::isfinite(value)) fail(field, "must be finite", value);
}

inline void require_positive(const std::string& field, double value) {
  require_finite(field, value);
  if (!(value > 0.0)) fail(field, "must be > 0", value);
}

inline void require_nonnegative(const std::string& field, double value) {
  require_finite(field, value);
  if (!(value >= 0.0)) fail(field, "must be >= 0", value);
}

//! Element name "field[i]" or "field[i,j]".
inline std::string element(const std::string& field, int i) {
  return field + "[" + std::to_string(i) + "]";
}
inline std::string element(const std::string& field, int i, int j) {
  return field + "[" + std::to_string(i) + "," + std::to_string(j) + "]";
}

template <typename Derived>
void require_finite(const std::string& field, const Eigen::DenseBase<Derived>& m) {
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      if (!std::isfinite(m(i, j)))
        fail(m.cols() == 1 ? element(field, int(i)) : element(field, int(i), int(j)),
             "must be finite", m(i, j));
}

template <typename Derived>
void require_positive(const std::string& field, const Eigen::DenseBase<Derived>& v) {
  require_finite(field, v);
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!(v(i) > 0.0)) fail(element(field, int(i)), "must be > 0", v(i));
}

template <typename Derived>
void require_nonnegative(const std::string& field, const Eigen::DenseBase<Derived>& v) {
  require_finite(field, v);
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!(v(i) >= 0.0)) fail(element(field, int(i)), "must be >= 0", v(i));
}

}  // namespace detail
}  // namespace auvfunnel
