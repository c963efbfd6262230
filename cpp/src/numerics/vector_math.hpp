// Elementwise exp, expm1, tanh, logistic and tan over small fixed-size arrays, written as plain
// branch-free loops that the compiler vectorises (SSE2 in the portable build): the RK4 step
// evaluates six or twelve of each per stage, and libm's scalar calls were a fifth of its cost.
//
// Accuracy (tested against libm in cpp/tests/test_main.cpp): a few
// ulp over the domains used here. Same lanes, same code: a value's result does not depend on N or
// on its neighbours, so scalar and array calls agree bit for bit.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

#include "numerics/scalar.hpp"

// Always inlined: the RK4 stage calls them on its serial chain, where a call costs latency.
#if defined(__GNUC__) || defined(__clang__)
#define AUVFUNNEL_VMATH_INLINE inline __attribute__((always_inline))
#else
#define AUVFUNNEL_VMATH_INLINE inline
#endif

namespace auvfunnel::vmath {

// Each function is generic over the scalar type (scalar.hpp): double, or Real4 with the same
// operations per lane (selects for the conditionals, 64-bit lane integers for the bit tricks).
namespace detail {
constexpr double kLog2e = 1.4426950408889634074;
constexpr double kLn2Hi = 6.93147180369123816490e-01;  // 32 significant bits: n * kLn2Hi exact
constexpr double kLn2Lo = 1.90821492927058770002e-10;
constexpr double kShift = 6755399441055744.0;  // 1.5 * 2^52: x + kShift - kShift rounds x
constexpr std::uint64_t kShiftBits = 0x4338000000000000;  // bits of kShift
// (bit operations in unsigned 64-bit: wrap-around is defined, also for NaN inputs' garbage)
constexpr double kMinArgument = -708.0;  // 2^n stays normal

// x <= 0 (clamped to >= -708): x = n ln2 + r with |r| <= ln2/2; returns 2^n and e^r - 1.
template <typename T>
AUVFUNNEL_VMATH_INLINE void reduce(const T& x, T& two_n, T& p) {
  const T shifted = x * kLog2e + kShift;
  const T n = shifted - kShift;
  const auto n_int = bits(shifted) - kShiftBits;
  two_n = from_bits((n_int + 1023) << 52);
  const T r = (x - n * kLn2Hi) - n * kLn2Lo;
  // e^r - 1 = r + r^2 q(r), q = 1/2! + r/3! + ... + r^11/13! (truncation < 2e-17 relative on
  // |r| <= 0.347), q by Estrin's scheme: a third of Horner's dependent steps (latency).
  const T r2 = r * r, r4 = r2 * r2, r8 = r4 * r4;
  const T a0 = 1.0 / 2.0 + r * (1.0 / 6.0), a1 = 1.0 / 24.0 + r * (1.0 / 120.0),
          a2 = 1.0 / 720.0 + r * (1.0 / 5040.0), a3 = 1.0 / 40320.0 + r * (1.0 / 362880.0),
          a4 = 1.0 / 3628800.0 + r * (1.0 / 39916800.0),
          a5 = 1.0 / 479001600.0 + r * (1.0 / 6227020800.0);
  const T b0 = a0 + r2 * a1, b1 = a2 + r2 * a3, b2 = a4 + r2 * a5;
  const T q = (b0 + r4 * b1) + r8 * b2;
  p = r + r2 * q;
}
}  // namespace detail

//! e^x for x <= 0 (0 below -708, where libm's result is subnormal; NaN propagates).
template <typename T>
AUVFUNNEL_VMATH_INLINE T exp_nonpositive(const T& x) {
  const T lowest = detail::kMinArgument;
  // Below -708 the result is 0 (selected at the end): reduce 0 there instead of -708, whose
  // 2^n p is subnormal (a microcode assist of ~150 cycles per vector; the critic's memberships
  // (25) with sigma_lower = 0.1 put most logits there). The other inputs are untouched.
  const T clamped = select(x < lowest, T(0.0), x);
  T two_n, p;
  detail::reduce(clamped, two_n, p);
  const T value = two_n + two_n * p;
  return select(x < lowest, T(0.0), value);
}

//! e^x - 1 for x <= 0 (NaN propagates).
template <typename T>
AUVFUNNEL_VMATH_INLINE T expm1_nonpositive(const T& x) {
  const T lowest = detail::kMinArgument;
  const T clamped = select(x < lowest, lowest, x);
  T two_n, p;
  detail::reduce(clamped, two_n, p);
  return two_n * p + (two_n - 1.0);
}

//! tanh(y) = sign(y) (-m) / (2 + m) with m = expm1(-2|y|): no cancellation near 0.
template <typename T>
AUVFUNNEL_VMATH_INLINE T tanh(const T& y) {
  const T m = expm1_nonpositive(T(-2.0 * vabs(y)));
  const T magnitude = -m / (2.0 + m);
  return vcopysign(magnitude, y);
}

//! Overflow-free logistic 1 / (1 + e^-xi): with e = e^-|xi|, 1/(1+e) for xi >= 0, e/(1+e) else.
template <typename T>
AUVFUNNEL_VMATH_INLINE T logistic(const T& xi) {
  const T e = exp_nonpositive(T(-vabs(xi)));
  const T r = 1.0 / (1.0 + e);
  return select(xi >= T(0.0), r, T(e * r));
}

//! tan(z) for |z| < pi/2 (Cephes' rational approximation on |r| <= pi/4, r = z or z -+ pi/2
//! with pi/2 split in three parts, then tan(z) = -1/tan(r)).
template <typename T>
AUVFUNNEL_VMATH_INLINE T tan_half_period(const T& z) {
  constexpr double kFourOverPi = 1.27323954473516268615;
  constexpr double kDp1 = 7.853981554508209228515625e-1, kDp2 = 7.94662735614792836714e-9,
                   kDp3 = 3.06161699786838294307e-17;  // pi/4 = kDp1 + kDp2 + kDp3
  const T x = vabs(z);
  const auto cotangent = x * kFourOverPi >= T(1.0);
  const T y = select(cotangent, T(2.0), T(0.0));
  const T r = ((x - y * kDp1) - y * kDp2) - y * kDp3;
  const T rr = r * r;
  const T num =
      (-1.30936939181383777646e4 * rr + 1.15351664838587416140e6) * rr - 1.79565251976484877988e7;
  const T den = (((rr + 1.36812963470692954678e4) * rr - 1.32089234440210967447e6) * rr +
                 2.50083801823357915839e7) *
                    rr -
                5.38695755929454629881e7;
  // tan r = n / d with n = r (den + rr num), d = den; -1 / tan r = -d / n: one division
  const T n = r * den + r * (rr * num), d = den;
  const T magnitude = select(cotangent, T(-d), n) / select(cotangent, n, d);
  return vcopysign(magnitude, z);
}

//! |x| below which sin_cos() reduces with a three-part pi/2 (k pi/2 parts exact for |k| < 2^29).
constexpr double kSinCosLimit = 1e8;

//! sin(x) and cos(x) for |x| <= kSinCosLimit: x = k pi/2 + r, |r| <= pi/4, Cephes' polynomials of
//! sin r and cos r, then the quadrant k mod 4 picks and signs them. Non-finite x gives NaN.
template <typename T>
AUVFUNNEL_VMATH_INLINE void sin_cos_reduced(const T& x, T& sine, T& cosine) {
  constexpr double kTwoOverPi = 0.63661977236758134308;
  constexpr double kP1 = 1.57079625129699707031, kP2 = 7.54978941586159635335e-8,
                   kP3 = 5.39030285815811905290e-15;  // pi/2 = kP1 + kP2 + kP3
  const T shifted = x * kTwoOverPi + detail::kShift;
  const T k = shifted - detail::kShift;
  const auto quadrant = (bits(shifted) - detail::kShiftBits) & 3;
  const T r = ((x - k * kP1) - k * kP2) - k * kP3;
  const T rr = r * r;
  // Cephes' polynomials in rr by Estrin's scheme (fewer dependent steps than Horner)
  const T r4 = rr * rr;
  const T ps = ((-1.66666666666666307295e-1 + rr * 8.33333333332211858878e-3) +
                r4 * (-1.98412698295895385996e-4 + rr * 2.75573136213857245213e-6)) +
               (r4 * r4) * (-2.50507477628578072866e-8 + rr * 1.58962301576546568060e-10);
  const T pc = ((4.16666666666665929218e-2 + rr * -1.38888888888730564116e-3) +
                r4 * (2.48015872888517045348e-5 + rr * -2.75573141792967388112e-7)) +
               (r4 * r4) * (2.08757008419747316778e-9 + rr * -1.13585365213876817300e-11);
  const T sin_r = r + r * rr * ps;
  const T cos_r = (1.0 - 0.5 * rr) + rr * rr * pc;
  // Quadrant selects as bit operations on 64-bit lanes (SSE2 has no 64-bit compares):
  // odd quadrants swap sin and cos, bit 1 of k (of k + 1) flips the sign of sin (of cos).
  const auto swap = std::uint64_t(0) - (quadrant & 1);  // all ones or zero
  const auto sb = bits(sin_r), cb = bits(cos_r);
  const auto s = (sb & ~swap) | (cb & swap), c = (cb & ~swap) | (sb & swap);
  sine = from_bits(s ^ ((quadrant & 2) << 62));
  cosine = from_bits(c ^ (((quadrant + 1) & 2) << 62));
}

//! The elementwise functions above, named for the array form below.
enum class Function { exp_nonpositive, tanh, logistic, tan_half_period };

//! out[i] = f(x[i]) for N values: the same scalar code per lane (the loop is what the compiler
//! vectorises), so a value's result does not depend on N or on its neighbours.
template <Function f, int N>
AUVFUNNEL_VMATH_INLINE void map(const double* __restrict x, double* __restrict out) {
  for (int i = 0; i < N; ++i) {
    if constexpr (f == Function::exp_nonpositive) out[i] = exp_nonpositive(x[i]);
    if constexpr (f == Function::tanh) out[i] = tanh(x[i]);
    if constexpr (f == Function::logistic) out[i] = logistic(x[i]);
    if constexpr (f == Function::tan_half_period) out[i] = tan_half_period(x[i]);
  }
}

//! sin and cos of N angles (libm's for all of them if one exceeds kSinCosLimit in magnitude).
template <int N>
AUVFUNNEL_VMATH_INLINE void sin_cos(const double* __restrict x, double* __restrict sine,
                                    double* __restrict cosine) {
  double largest = 0.0;
  for (int i = 0; i < N; ++i) largest = std::fabs(x[i]) > largest ? std::fabs(x[i]) : largest;
  if (largest <= kSinCosLimit) {  // false for NaN too: libm then gives its NaN
    for (int i = 0; i < N; ++i) sin_cos_reduced(x[i], sine[i], cosine[i]);
  } else {
    for (int i = 0; i < N; ++i) {
      sine[i] = std::sin(x[i]);
      cosine[i] = std::cos(x[i]);
    }
  }
}

#if defined(__GNUC__) || defined(__clang__)
//! map() over N values of W lanes each.
template <Function f, int N, int W>
AUVFUNNEL_VMATH_INLINE void map(const RealN<W>* __restrict x, RealN<W>* __restrict out) {
  for (int i = 0; i < N; ++i) {
    if constexpr (f == Function::exp_nonpositive) out[i] = exp_nonpositive(x[i]);
    if constexpr (f == Function::tanh) out[i] = tanh(x[i]);
    if constexpr (f == Function::logistic) out[i] = logistic(x[i]);
    if constexpr (f == Function::tan_half_period) out[i] = tan_half_period(x[i]);
  }
}
//! sin_cos() per lane: the reduced form where every lane's angles are within kSinCosLimit, else
//! each lane as the double form decides for its own N angles.
template <int N, int W>
AUVFUNNEL_VMATH_INLINE void sin_cos(const RealN<W>* __restrict x, RealN<W>* __restrict sine,
                                    RealN<W>* __restrict cosine) {
  bool small = true;
  for (int i = 0; i < N; ++i)
    for (int k = 0; k < W; ++k) small = small && std::fabs(x[i].v[k]) <= kSinCosLimit;
  if (small) {
    for (int i = 0; i < N; ++i) sin_cos_reduced(x[i], sine[i], cosine[i]);
    return;
  }
  for (int k = 0; k < W; ++k) {
    double xs[N], ss[N], cs[N];
    for (int i = 0; i < N; ++i) xs[i] = x[i].v[k];
    sin_cos<N>(xs, ss, cs);
    for (int i = 0; i < N; ++i) {
      sine[i].v[k] = ss[i];
      cosine[i].v[k] = cs[i];
    }
  }
}
#endif

// The elementwise functions are called inline (map, sin_cos) in the portable code that uses them,
// not through dispatched kernels: they sit on the serial chain of an RK4 stage, where a call
// through a pointer with its arrays in memory (whose vector loads cannot be forwarded from the
// caller's narrower stores) cost more latency than the wider registers saved.
//
// Dispatched kernels (vector_math.cpp): the same per-lane code compiled for the portable target
// and for AVX2, chosen once with the input-layer kernels (simd::use_avx2()).
// Small column-major matrices (n rows, 6 columns) of the adaptive laws, four-lane sums:
//! dst(:, j) = a_j u - leak M(:, j), the form of the laws (32) (n = 7) and (34) (n = 12).
void outer_minus_leak7(const double* u, const double* a, double leak, const double* M, double* dst);
void outer_minus_leak12(const double* u, const double* a, double leak, const double* M,
                        double* dst);
//! out_j = scale (M(:, j) . v) for the 12x6 critic weights, the output of (26).
void transpose_times12(const double* M, const double* v, double scale, double* out);

}  // namespace auvfunnel::vmath
