// The scalar types the components of the closed loop are written over (Drake-style scalar
// templates): a plain double, and RealN<N>, N independent cases in the lanes of one vector
// (GCC's vector extension: N = 8 one AVX-512 register; N = 4 one AVX2 register, or two SSE2
// registers in the portable build). Every operation of RealN is the double operation per lane
// (IEEE +, -, *, /, sqrt, selects, bit operations), so a case gives the same bits in a lane as
// alone.
//
// The generic code uses only what is here: arithmetic, comparisons giving Mask<T>, select(),
// vabs(), vcopysign(), vsqrt(), and the reductions below, whose orders of summation are those
// Eigen uses for the double expressions they replace (checked by the paper runs' bit-identical
// final states, tests/core/test_regression.py).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "numerics/lanes.hpp"

namespace auvfunnel {

#if defined(__GNUC__) || defined(__clang__)
//! The vector types of N doubles and N 64-bit integers (GCC's vector extension: one AVX-512
//! register for N = 8, one AVX2 or two SSE2 registers for N = 4).
template <int N>
struct VectorTypes {
  typedef double Real __attribute__((vector_size(8 * N)));
  typedef std::int64_t Int __attribute__((vector_size(8 * N)));
  typedef std::uint64_t Bits __attribute__((vector_size(8 * N)));
};

//! N doubles, one case per lane.
template <int N>
struct alignas(8 * N) RealN {
  typedef typename VectorTypes<N>::Real Vector;
  Vector v;
  RealN() = default;
  // Copies through the vector member: one whole-vector move (an aggregate copy may take 16-byte
  // pieces, whose later whole-vector load then misses store forwarding).
  AUVFUNNEL_ALWAYS_INLINE RealN(const RealN& o) : v(o.v) {}
  AUVFUNNEL_ALWAYS_INLINE RealN& operator=(const RealN& o) {
    v = o.v;
    return *this;
  }
  AUVFUNNEL_ALWAYS_INLINE RealN(double a) {  // NOLINT: a broadcast
    v = Vector{} + a;
  }
  AUVFUNNEL_ALWAYS_INLINE explicit RealN(const Vector& w) : v(w) {}
  AUVFUNNEL_ALWAYS_INLINE double operator[](int k) const { return v[k]; }
  AUVFUNNEL_ALWAYS_INLINE void set(int k, double x) { v[k] = x; }
  AUVFUNNEL_ALWAYS_INLINE RealN& operator+=(const RealN& b) {
    v += b.v;
    return *this;
  }
  AUVFUNNEL_ALWAYS_INLINE RealN& operator-=(const RealN& b) {
    v -= b.v;
    return *this;
  }
  AUVFUNNEL_ALWAYS_INLINE RealN& operator*=(const RealN& b) {
    v *= b.v;
    return *this;
  }
};
//! A lane mask (all ones: true).
template <int N>
struct alignas(8 * N) MaskN {
  typename VectorTypes<N>::Int m;
};
//! 64-bit integers per lane (the bit operations of vector_math.hpp).
template <int N>
struct alignas(8 * N) BitsN {
  typename VectorTypes<N>::Bits u;
};
using Real4 = RealN<4>;
using Mask4 = MaskN<4>;
using Real8 = RealN<8>;
using Mask8 = MaskN<8>;

#define AUVFUNNEL_N \
  template <int N>  \
  AUVFUNNEL_ALWAYS_INLINE
AUVFUNNEL_N RealN<N> operator+(const RealN<N>& a, const RealN<N>& b) { return RealN<N>(a.v + b.v); }
AUVFUNNEL_N RealN<N> operator-(const RealN<N>& a, const RealN<N>& b) { return RealN<N>(a.v - b.v); }
AUVFUNNEL_N RealN<N> operator*(const RealN<N>& a, const RealN<N>& b) { return RealN<N>(a.v * b.v); }
AUVFUNNEL_N RealN<N> operator/(const RealN<N>& a, const RealN<N>& b) { return RealN<N>(a.v / b.v); }
AUVFUNNEL_N RealN<N> operator-(const RealN<N>& a) { return RealN<N>(-a.v); }
AUVFUNNEL_N RealN<N> operator+(double a, const RealN<N>& b) { return RealN<N>(a) + b; }
AUVFUNNEL_N RealN<N> operator-(double a, const RealN<N>& b) { return RealN<N>(a) - b; }
AUVFUNNEL_N RealN<N> operator*(double a, const RealN<N>& b) { return RealN<N>(a) * b; }
AUVFUNNEL_N RealN<N> operator/(double a, const RealN<N>& b) { return RealN<N>(a) / b; }
AUVFUNNEL_N RealN<N> operator+(const RealN<N>& a, double b) { return a + RealN<N>(b); }
AUVFUNNEL_N RealN<N> operator-(const RealN<N>& a, double b) { return a - RealN<N>(b); }
AUVFUNNEL_N RealN<N> operator*(const RealN<N>& a, double b) { return a * RealN<N>(b); }
AUVFUNNEL_N RealN<N> operator/(const RealN<N>& a, double b) { return a / RealN<N>(b); }
AUVFUNNEL_N MaskN<N> operator<(const RealN<N>& a, const RealN<N>& b) { return {a.v < b.v}; }
AUVFUNNEL_N MaskN<N> operator<=(const RealN<N>& a, const RealN<N>& b) { return {a.v <= b.v}; }
AUVFUNNEL_N MaskN<N> operator>(const RealN<N>& a, const RealN<N>& b) { return {a.v > b.v}; }
AUVFUNNEL_N MaskN<N> operator>=(const RealN<N>& a, const RealN<N>& b) { return {a.v >= b.v}; }
AUVFUNNEL_N MaskN<N> operator==(const RealN<N>& a, const RealN<N>& b) { return {a.v == b.v}; }
AUVFUNNEL_N MaskN<N> operator&&(const MaskN<N>& a, const MaskN<N>& b) { return {a.m & b.m}; }
AUVFUNNEL_N MaskN<N> operator||(const MaskN<N>& a, const MaskN<N>& b) { return {a.m | b.m}; }
AUVFUNNEL_N MaskN<N> operator!(const MaskN<N>& a) { return {~a.m}; }
AUVFUNNEL_N bool lane(const MaskN<N>& a, int k) { return a.m[k] != 0; }
AUVFUNNEL_N RealN<N> select(const MaskN<N>& c, const RealN<N>& a, const RealN<N>& b) {
  return RealN<N>(c.m ? a.v : b.v);
}
AUVFUNNEL_N BitsN<N> bits(const RealN<N>& x) {
  BitsN<N> b;
  b.u = (typename VectorTypes<N>::Bits)x.v;
  return b;
}
AUVFUNNEL_N RealN<N> from_bits(const BitsN<N>& b) {
  return RealN<N>((typename VectorTypes<N>::Real)b.u);
}
AUVFUNNEL_N BitsN<N> operator+(const BitsN<N>& a, std::uint64_t b) { return {a.u + b}; }
AUVFUNNEL_N BitsN<N> operator-(const BitsN<N>& a, std::uint64_t b) { return {a.u - b}; }
AUVFUNNEL_N BitsN<N> operator-(std::uint64_t a, const BitsN<N>& b) { return {a - b.u}; }
AUVFUNNEL_N BitsN<N> operator&(const BitsN<N>& a, std::uint64_t b) { return {a.u & b}; }
AUVFUNNEL_N BitsN<N> operator&(const BitsN<N>& a, const BitsN<N>& b) { return {a.u & b.u}; }
AUVFUNNEL_N BitsN<N> operator|(const BitsN<N>& a, const BitsN<N>& b) { return {a.u | b.u}; }
AUVFUNNEL_N BitsN<N> operator^(const BitsN<N>& a, const BitsN<N>& b) { return {a.u ^ b.u}; }
AUVFUNNEL_N BitsN<N> operator~(const BitsN<N>& a) { return {~a.u}; }
AUVFUNNEL_N BitsN<N> operator<<(const BitsN<N>& a, int s) { return {a.u << s}; }
AUVFUNNEL_N RealN<N> vabs(const RealN<N>& x) {
  return from_bits(bits(x) & std::uint64_t(0x7fffffffffffffff));
}
AUVFUNNEL_N RealN<N> vcopysign(const RealN<N>& magnitude, const RealN<N>& sign) {
  const std::uint64_t s = 0x8000000000000000;
  return from_bits(BitsN<N>{(bits(magnitude).u & ~s) | (bits(sign).u & s)});
}
AUVFUNNEL_N RealN<N> vsqrt(const RealN<N>& x) {
  RealN<N> r;
  for (int k = 0; k < N; ++k) r.v[k] = __builtin_sqrt(x.v[k]);
  return r;
}
#undef AUVFUNNEL_N
#endif

// The double forms (the same names, so the generic code reads the same for both).
AUVFUNNEL_ALWAYS_INLINE double select(bool c, double a, double b) { return c ? a : b; }
AUVFUNNEL_ALWAYS_INLINE bool lane(bool a, int) { return a; }
AUVFUNNEL_ALWAYS_INLINE double vabs(double x) { return std::fabs(x); }
AUVFUNNEL_ALWAYS_INLINE double vcopysign(double m, double s) { return std::copysign(m, s); }
AUVFUNNEL_ALWAYS_INLINE double vsqrt(double x) { return std::sqrt(x); }
AUVFUNNEL_ALWAYS_INLINE std::uint64_t bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}
AUVFUNNEL_ALWAYS_INLINE double from_bits(std::uint64_t b) {
  double x;
  std::memcpy(&x, &b, sizeof x);
  return x;
}

//! The mask type of comparisons of T.
template <typename T>
using Mask = decltype(std::declval<T>() < std::declval<T>());

// ---------------------------------------------------------------------------------------------
// Reductions in the orders of Eigen's (SSE2 packets of two doubles) for the expressions the
// generic code replaces, over an array a (no callables: every helper of the lanes is inlined).

//! sum of a(0..5) as Eigen's vectorised redux of 6: (a0 + (a2 + a4)) + (a1 + (a3 + a5)).
template <typename T>
AUVFUNNEL_ALWAYS_INLINE T sum_packet6(const T* a) {
  return (a[0] + (a[2] + a[4])) + (a[1] + (a[3] + a[5]));
}
//! sum of 7: the 6 of sum_packet6, then the scalar tail.
template <typename T>
AUVFUNNEL_ALWAYS_INLINE T sum_packet7(const T* a) {
  return ((a[0] + (a[2] + a[4])) + (a[1] + (a[3] + a[5]))) + a[6];
}
//! sum of 12: six packets split 3 + 3.
template <typename T>
AUVFUNNEL_ALWAYS_INLINE T sum_packet12(const T* a) {
  return ((a[0] + (a[2] + a[4])) + (a[6] + (a[8] + a[10]))) +
         ((a[1] + (a[3] + a[5])) + (a[7] + (a[9] + a[11])));
}
//! sum of 4: two packets.
template <typename T>
AUVFUNNEL_ALWAYS_INLINE T sum_packet4(const T* a) {
  return (a[0] + a[2]) + (a[1] + a[3]);
}
//! sum of 6 as Eigen's scalar (unvectorised) redux: (a0 + (a1 + a2)) + (a3 + (a4 + a5)).
template <typename T>
AUVFUNNEL_ALWAYS_INLINE T sum_tree6(const T* a) {
  return (a[0] + (a[1] + a[2])) + (a[3] + (a[4] + a[5]));
}

}  // namespace auvfunnel

#if defined(__GNUC__) || defined(__clang__)
namespace Eigen {
//! Real4 as the scalar of fixed-size Eigen storage (the generic structs); the generic code
//! never uses Eigen arithmetic on it.
template <int N>
struct NumTraits<auvfunnel::RealN<N>> : GenericNumTraits<double> {
  typedef auvfunnel::RealN<N> Real;
  typedef auvfunnel::RealN<N> NonInteger;
  typedef auvfunnel::RealN<N> Nested;
  typedef auvfunnel::RealN<N> Literal;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 0,
    ReadCost = 1,
    AddCost = 1,
    MulCost = 1
  };
};
}  // namespace Eigen
#endif

// ---------------------------------------------------------------------------------------------
// Summation lanes of the four-lane kernels (lanes.hpp): lane k sums the terms i = k mod 4 and the
// lanes are added as (l0 + l1) + (l2 + l3). For double one SIMD vector simd::Lanes<Target> holds
// the four summation lanes (one pass); for RealN one RealN holds one summation lane of N cases
// (four passes, k0 = 0..3: the registers hold one lane's sums at a time). The kernels' bodies
// (lane_kernels.hpp) are written once over these.
namespace auvfunnel {
namespace lanes {
template <typename T, int Target>
struct Pass {
  using L = simd::Lanes<Target>;
  static constexpr int width = 4;  //!< summation lanes per vector
  //! Lanes k0.. of the four terms at p (p: the block's first term).
  static AUVFUNNEL_ALWAYS_INLINE L load(const double* p, int) { return simd::load<L>(p); }
  //! The same read entry by entry (a just-written array: store forwarding serves it).
  static AUVFUNNEL_ALWAYS_INLINE L gather(const double* p, int) { return simd::gather<L>(p); }
  static AUVFUNNEL_ALWAYS_INLINE void store(double* p, int, const L& v) { simd::store(p, v); }
  static AUVFUNNEL_ALWAYS_INLINE L broadcast(double a) { return simd::broadcast<L>(a); }
  //! The first n (< 4) terms at p, the others 0.
  static AUVFUNNEL_ALWAYS_INLINE L partial(const double* p, int n, int) {
    return simd::partial<L>(p, n);
  }
  //! Lane k0 + q of v into sums[k0 + q].
  static AUVFUNNEL_ALWAYS_INLINE void put(double* sums, int, const L& v) {
    for (int q = 0; q < 4; ++q) sums[q] = simd::get(v, q);
  }
  static AUVFUNNEL_ALWAYS_INLINE double get(const L& v, int q) { return simd::get(v, q); }
  static AUVFUNNEL_ALWAYS_INLINE void set(L& v, int q, double x) { simd::set(v, q, x); }
};
#if defined(__GNUC__) || defined(__clang__)
template <int N, int Target>
struct Pass<RealN<N>, Target> {
  using Real4 = RealN<N>;  // (the lane type of this pass)
  using L = RealN<N>;
  static constexpr int width = 1;
  static AUVFUNNEL_ALWAYS_INLINE Real4 load(const Real4* p, int k0) { return Real4(p[k0].v); }
  static AUVFUNNEL_ALWAYS_INLINE Real4 gather(const Real4* p, int k0) { return Real4(p[k0].v); }
  static AUVFUNNEL_ALWAYS_INLINE void store(Real4* p, int k0, const Real4& v) { p[k0].v = v.v; }
  static AUVFUNNEL_ALWAYS_INLINE Real4 broadcast(const Real4& a) { return Real4(a.v); }
  static AUVFUNNEL_ALWAYS_INLINE Real4 partial(const Real4* p, int n, int k0) {
    return k0 < n ? Real4(p[k0].v) : Real4(0.0);
  }
  static AUVFUNNEL_ALWAYS_INLINE void put(Real4* sums, int k0, const Real4& v) { sums[k0].v = v.v; }
  static AUVFUNNEL_ALWAYS_INLINE Real4 get(const Real4& v, int) { return v; }
  static AUVFUNNEL_ALWAYS_INLINE void set(Real4& v, int, const Real4& x) { v.v = x.v; }
};
#endif
//! (s0 + s1) + (s2 + s3): the total of the four summation lanes.
template <typename T>
AUVFUNNEL_ALWAYS_INLINE T total(const T* sums) {
  return (sums[0] + sums[1]) + (sums[2] + sums[3]);
}
}  // namespace lanes
}  // namespace auvfunnel
