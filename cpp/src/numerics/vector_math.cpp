// The matrix kernels of the adaptive laws (vector_math.hpp), compiled per target and dispatched
// once.
#include "numerics/vector_math.hpp"

#include "numerics/lane_kernels.hpp"
#include "numerics/lanes.hpp"

namespace auvfunnel::vmath {

namespace {
template <int Target, int N>
AUVFUNNEL_ALWAYS_INLINE void outer_minus_leak(const double* u, const double* a, double leak,
                                              const double* M, double* dst) {
  kernels::outer_minus_leak<double, Target, N>(u, a, leak, M, dst);
}
template <int Target, int N>
AUVFUNNEL_ALWAYS_INLINE void transpose_times(const double* M, const double* v, double scale,
                                             double* out) {
  kernels::transpose_times<double, Target, N>(M, v, scale, out);
}

#define AUVFUNNEL_VMATH_KERNELS(suffix, attribute, target)                                        \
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

using Outer = void (*)(const double*, const double*, double, const double*, double*);
using Transpose = void (*)(const double*, const double*, double, double*);
struct Kernels {
  Outer outer7, outer12;
  Transpose transpose12;
};
const Kernels& kernels() {
#if AUVFUNNEL_AVX2_KERNELS
  static const Kernels chosen =
      simd::use_avx2() ? Kernels{&outer7_avx2, &outer12_avx2, &transpose12_avx2}
                       : Kernels{&outer7_portable, &outer12_portable, &transpose12_portable};
#else
  static const Kernels chosen{&outer7_portable, &outer12_portable, &transpose12_portable};
#endif
  return chosen;
}
}  // namespace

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
