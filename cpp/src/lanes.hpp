// Four-lane double arithmetic for the hot kernels, compiled once per target: plain code (GCC's
// vector extension, lowered to two SSE2 or one AVX2 register) in a fixed order of operations,
// so the portable and the AVX2 instantiation of a kernel give the same bits. No Eigen inside:
// the AVX2 functions inline only what is here.
#pragma once

#include <cstring>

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

// Four summation lanes (one AVX2 register, two SSE2 ones): lane k sums the terms i = k mod 4,
// then the lanes are added as (l0 + l1) + (l2 + l3), the same on every target.
#if defined(__GNUC__)
typedef double Lanes __attribute__((vector_size(32)));
#else
struct Lanes {
  double v[4];
  double& operator[](int k) { return v[k]; }
  double operator[](int k) const { return v[k]; }
  Lanes& operator+=(const Lanes& o) {
    for (int k = 0; k < 4; ++k) v[k] += o.v[k];
    return *this;
  }
  friend Lanes operator*(const Lanes& a, const Lanes& b) {
    Lanes r;
    for (int k = 0; k < 4; ++k) r.v[k] = a.v[k] * b.v[k];
    return r;
  }
  friend Lanes operator*(double a, const Lanes& b) {
    Lanes r;
    for (int k = 0; k < 4; ++k) r.v[k] = a * b.v[k];
    return r;
  }
  friend Lanes operator+(const Lanes& a, const Lanes& b) {
    Lanes r = a;
    return r += b;
  }
};
#endif
constexpr int kLanes = 4;

AUVFUNNEL_ALWAYS_INLINE Lanes load(const double* p) {
  Lanes v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
AUVFUNNEL_ALWAYS_INLINE void store(double* p, const Lanes& v) { std::memcpy(p, &v, sizeof v); }
AUVFUNNEL_ALWAYS_INLINE Lanes broadcast(double a) {
  Lanes v;
  for (int k = 0; k < kLanes; ++k) v[k] = a;
  return v;
}
AUVFUNNEL_ALWAYS_INLINE double total(const Lanes& v) { return (v[0] + v[1]) + (v[2] + v[3]); }

}  // namespace auvfunnel::simd
