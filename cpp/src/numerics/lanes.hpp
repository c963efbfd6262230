// Four-lane double arithmetic for the hot kernels, compiled once per target: plain code (GCC's
// vector extension, lowered to two SSE2 or one AVX2 register) in a fixed order of operations,
// so the portable and the AVX2 instantiation of a kernel give the same bits. No Eigen inside:
// the AVX2 functions inline only what is here.
#pragma once

#include <cstring>
#include <type_traits>

#include "auvfunnel/common.hpp"

// x86-64 with GCC or clang: the kernels are also compiled for AVX2 and chosen once at run time
// (cpu check, or AUVFUNNEL_SIMD=portable to force the portable code).
#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__) && !defined(__AVX2__) && \
    !defined(AUVFUNNEL_NO_AVX2_KERNELS)
#define AUVFUNNEL_AVX2_KERNELS 1
#pragma GCC diagnostic ignored "-Wpsabi"  // 32-byte lane vectors in always-inline helpers only
#define AUVFUNNEL_AVX2 __attribute__((target("avx2")))
#else
#define AUVFUNNEL_AVX2_KERNELS 0
#define AUVFUNNEL_AVX2
#endif
#if defined(__GNUC__) || defined(__clang__)
#define AUVFUNNEL_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define AUVFUNNEL_ALWAYS_INLINE inline
#endif

namespace auvfunnel::simd {

//! Whether the AVX2 kernels run here (built with them, CPU has AVX2, AUVFUNNEL_SIMD unset or
//! not "portable"); decided once.
bool use_avx2();

// Four summation lanes: lane k sums the terms i = k mod 4, then the lanes are added as
// (l0 + l1) + (l2 + l3), the same on every target. Lanes<0> (portable) is a pair of two-double
// vectors (SSE2 registers), Lanes<1> (AVX2) one four-double vector: the same arithmetic per lane.
constexpr int kLanes = 4;
#if defined(__GNUC__) || defined(__clang__)
typedef double Half __attribute__((vector_size(16)));
typedef double Wide __attribute__((vector_size(32)));
struct Pair {
  Half lo, hi;
};
AUVFUNNEL_ALWAYS_INLINE Pair operator+(const Pair& a, const Pair& b) {
  return {a.lo + b.lo, a.hi + b.hi};
}
AUVFUNNEL_ALWAYS_INLINE Pair operator-(const Pair& a, const Pair& b) {
  return {a.lo - b.lo, a.hi - b.hi};
}
AUVFUNNEL_ALWAYS_INLINE Pair operator*(const Pair& a, const Pair& b) {
  return {a.lo * b.lo, a.hi * b.hi};
}
AUVFUNNEL_ALWAYS_INLINE Pair& operator+=(Pair& a, const Pair& b) { return a = a + b; }
AUVFUNNEL_ALWAYS_INLINE double get(const Pair& v, int k) { return k < 2 ? v.lo[k] : v.hi[k - 2]; }
AUVFUNNEL_ALWAYS_INLINE void set(Pair& v, int k, double x) {
  if (k < 2)
    v.lo[k] = x;
  else
    v.hi[k - 2] = x;
}
AUVFUNNEL_ALWAYS_INLINE double get(const Wide& v, int k) { return v[k]; }
AUVFUNNEL_ALWAYS_INLINE void set(Wide& v, int k, double x) { v[k] = x; }
template <int Target>
using Lanes = std::conditional_t<Target == 1, Wide, Pair>;
#else
struct Quad {
  double v[4];
};
inline Quad operator+(const Quad& a, const Quad& b) {
  return {{a.v[0] + b.v[0], a.v[1] + b.v[1], a.v[2] + b.v[2], a.v[3] + b.v[3]}};
}
inline Quad operator-(const Quad& a, const Quad& b) {
  return {{a.v[0] - b.v[0], a.v[1] - b.v[1], a.v[2] - b.v[2], a.v[3] - b.v[3]}};
}
inline Quad operator*(const Quad& a, const Quad& b) {
  return {{a.v[0] * b.v[0], a.v[1] * b.v[1], a.v[2] * b.v[2], a.v[3] * b.v[3]}};
}
inline Quad& operator+=(Quad& a, const Quad& b) { return a = a + b; }
inline double get(const Quad& v, int k) { return v.v[k]; }
inline void set(Quad& v, int k, double x) { v.v[k] = x; }
template <int Target>
using Lanes = Quad;
#endif

template <typename L>
AUVFUNNEL_ALWAYS_INLINE L load(const double* p) {
  L v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <typename L>
AUVFUNNEL_ALWAYS_INLINE void store(double* p, const L& v) {
  std::memcpy(p, &v, sizeof v);
}
template <typename L>
AUVFUNNEL_ALWAYS_INLINE L broadcast(double a) {
  L v;
  for (int k = 0; k < kLanes; ++k) set(v, k, a);
  return v;
}
#if defined(__GNUC__) || defined(__clang__)
// The pair field by field (a memcpy of the whole struct leaves stack copies behind).
template <>
AUVFUNNEL_ALWAYS_INLINE Pair load<Pair>(const double* p) {
  Pair v;
  std::memcpy(&v.lo, p, sizeof v.lo);
  std::memcpy(&v.hi, p + 2, sizeof v.hi);
  return v;
}
template <>
AUVFUNNEL_ALWAYS_INLINE void store<Pair>(double* p, const Pair& v) {
  std::memcpy(p, &v.lo, sizeof v.lo);
  std::memcpy(p + 2, &v.hi, sizeof v.hi);
}
template <>
AUVFUNNEL_ALWAYS_INLINE Pair broadcast<Pair>(double a) {
  return {Half{a, a}, Half{a, a}};
}
template <>
AUVFUNNEL_ALWAYS_INLINE Wide broadcast<Wide>(double a) {
  return Wide{a, a, a, a};
}
#endif
//! The first n (< 4) entries of p as lanes, the others 0.
template <typename L>
AUVFUNNEL_ALWAYS_INLINE L partial(const double* p, int n) {
  L v = broadcast<L>(0.0);
  for (int k = 0; k < n; ++k) set(v, k, p[k]);
  return v;
}
//! Four entries read one by one into lanes (a load per entry: forwarded from any recent store).
template <typename L>
AUVFUNNEL_ALWAYS_INLINE L gather(const double* p) {
#if defined(__GNUC__) || defined(__clang__)
  if constexpr (std::is_same_v<L, Wide>)
    return Wide{p[0], p[1], p[2], p[3]};
  else if constexpr (std::is_same_v<L, Pair>)
    return Pair{Half{p[0], p[1]}, Half{p[2], p[3]}};
  else
#endif
    return partial<L>(p, 4);
}
template <typename L>
AUVFUNNEL_ALWAYS_INLINE double total(const L& v) {
  return (get(v, 0) + get(v, 1)) + (get(v, 2) + get(v, 3));
}

}  // namespace auvfunnel::simd
