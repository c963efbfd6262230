// The array kernels of vector_math.hpp, compiled per target and dispatched once.
#include "vector_math.hpp"

#include "lanes.hpp"

namespace auvfunnel::vmath {

namespace {
// Arrays padded to whole vectors (P lanes, a multiple of 4) so that the loops have no
// remainder: the padding lanes compute f(0) and are dropped.
template <Function f, int N, int P>
AUVFUNNEL_ALWAYS_INLINE void padded(const double* x, double* out) {
  double in[P], result[P];
  for (int i = 0; i < P; ++i) in[i] = i < N ? x[i] : 0.0;
  map<f, P>(in, result);
  for (int i = 0; i < N; ++i) out[i] = result[i];
}
template <int N, int P>
AUVFUNNEL_ALWAYS_INLINE void padded_sin_cos(const double* x, double* sine, double* cosine) {
  double in[P], s[P], c[P];
  for (int i = 0; i < P; ++i) in[i] = i < N ? x[i] : 0.0;
  sin_cos<P>(in, s, c);
  for (int i = 0; i < N; ++i) {
    sine[i] = s[i];
    cosine[i] = c[i];
  }
}

template <int Target, int N>
AUVFUNNEL_ALWAYS_INLINE void outer_minus_leak(const double* u, const double* a, double leak,
                                              const double* M, double* dst) {
  using L = simd::Lanes<Target>;
  constexpr int blocks = N / simd::kLanes, tail = N - blocks * simd::kLanes;
  const L leak_v = simd::broadcast<L>(leak);
  for (int j = 0; j < 6; ++j) {
    const L a_v = simd::broadcast<L>(a[j]);
    for (int b = 0; b < blocks; ++b) {
      const int i = b * simd::kLanes;
      simd::store(dst + j * N + i,
                  a_v * simd::load<L>(u + i) - leak_v * simd::load<L>(M + j * N + i));
    }
    for (int r = 0; r < tail; ++r) {
      const int i = blocks * simd::kLanes + r;
      dst[j * N + i] = a[j] * u[i] - leak * M[j * N + i];
    }
  }
}
template <int Target, int N>
AUVFUNNEL_ALWAYS_INLINE void transpose_times(const double* M, const double* v, double scale,
                                             double* out) {
  static_assert(N % simd::kLanes == 0, "whole blocks only");
  using L = simd::Lanes<Target>;
  for (int j = 0; j < 6; ++j) {
    L sum = simd::broadcast<L>(0.0);
    for (int i = 0; i < N; i += simd::kLanes)
      sum += simd::load<L>(M + j * N + i) * simd::load<L>(v + i);
    out[j] = scale * simd::total(sum);
  }
}

#define AUVFUNNEL_VMATH_KERNELS(suffix, attribute, target)                                        \
  attribute void exp6_##suffix(const double* x, double* out) {                                    \
    padded<Function::exp_nonpositive, 6, 8>(x, out);                                              \
  }                                                                                               \
  attribute void exp12_##suffix(const double* x, double* out) {                                   \
    map<Function::exp_nonpositive, 12>(x, out);                                                   \
  }                                                                                               \
  attribute void tanh6_##suffix(const double* y, double* out) {                                   \
    padded<Function::tanh, 6, 8>(y, out);                                                         \
  }                                                                                               \
  attribute void logistic6_##suffix(const double* xi, double* out) {                              \
    padded<Function::logistic, 6, 8>(xi, out);                                                    \
  }                                                                                               \
  attribute void tan6_##suffix(const double* z, double* out) {                                    \
    padded<Function::tan_half_period, 6, 8>(z, out);                                              \
  }                                                                                               \
  attribute void sin_cos3_##suffix(const double* x, double* sine, double* cosine) {               \
    padded_sin_cos<3, 4>(x, sine, cosine);                                                        \
  }                                                                                               \
  attribute void sin_cos6_##suffix(const double* x, double* sine, double* cosine) {               \
    padded_sin_cos<6, 8>(x, sine, cosine);                                                        \
  }                                                                                               \
  attribute void outer7_##suffix(const double* u, const double* a, double leak, const double* M,  \
                                 double* dst) {                                                   \
    outer_minus_leak<target, 7>(u, a, leak, M, dst);                                              \
  }                                                                                               \
  attribute void outer12_##suffix(const double* u, const double* a, double leak, const double* M, \
                                  double* dst) {                                                  \
    outer_minus_leak<target, 12>(u, a, leak, M, dst);                                             \
  }                                                                                               \
  attribute void transpose12_##suffix(const double* M, const double* v, double scale,             \
                                      double* out) {                                              \
    transpose_times<target, 12>(M, v, scale, out);                                                \
  }

AUVFUNNEL_VMATH_KERNELS(portable, , 0)
#if AUVFUNNEL_AVX2_KERNELS
AUVFUNNEL_VMATH_KERNELS(avx2, AUVFUNNEL_AVX2, 1)
#endif
#undef AUVFUNNEL_VMATH_KERNELS

using Unary = void (*)(const double*, double*);
using SinCos = void (*)(const double*, double*, double*);
using Outer = void (*)(const double*, const double*, double, const double*, double*);
using Transpose = void (*)(const double*, const double*, double, double*);
struct Kernels {
  Unary exp6, exp12, tanh6, logistic6, tan6;
  SinCos sin_cos3, sin_cos6;
  Outer outer7, outer12;
  Transpose transpose12;
};
const Kernels& kernels() {
#if AUVFUNNEL_AVX2_KERNELS
  static const Kernels chosen =
      simd::use_avx2() ? Kernels{&exp6_avx2,    &exp12_avx2,      &tanh6_avx2,    &logistic6_avx2,
                                 &tan6_avx2,    &sin_cos3_avx2,   &sin_cos6_avx2, &outer7_avx2,
                                 &outer12_avx2, &transpose12_avx2}
                       : Kernels{&exp6_portable,       &exp12_portable,  &tanh6_portable,
                                 &logistic6_portable,  &tan6_portable,   &sin_cos3_portable,
                                 &sin_cos6_portable,   &outer7_portable, &outer12_portable,
                                 &transpose12_portable};
#else
  static const Kernels chosen{&exp6_portable,       &exp12_portable,  &tanh6_portable,
                              &logistic6_portable,  &tan6_portable,   &sin_cos3_portable,
                              &sin_cos6_portable,   &outer7_portable, &outer12_portable,
                              &transpose12_portable};
#endif
  return chosen;
}
}  // namespace

void exp_nonpositive6(const double* x, double* out) { kernels().exp6(x, out); }
void exp_nonpositive12(const double* x, double* out) { kernels().exp12(x, out); }
void tanh6(const double* y, double* out) { kernels().tanh6(y, out); }
void logistic6(const double* xi, double* out) { kernels().logistic6(xi, out); }
void tan_half_period6(const double* z, double* out) { kernels().tan6(z, out); }
void sin_cos3(const double* x, double* sine, double* cosine) {
  kernels().sin_cos3(x, sine, cosine);
}
void sin_cos6(const double* x, double* sine, double* cosine) {
  kernels().sin_cos6(x, sine, cosine);
}

void outer_minus_leak7(const double* u, const double* a, double leak, const double* M,
                       double* dst) {
  kernels().outer7(u, a, leak, M, dst);
}
void outer_minus_leak12(const double* u, const double* a, double leak, const double* M,
                        double* dst) {
  kernels().outer12(u, a, leak, M, dst);
}
void transpose_times12(const double* M, const double* v, double scale, double* out) {
  kernels().transpose12(M, v, scale, out);
}

}  // namespace auvfunnel::vmath
