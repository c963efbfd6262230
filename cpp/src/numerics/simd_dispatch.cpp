// CPU detection and the choice of vector code, in one place: what the single loop's kernels use
// (simd::use_avx2, input_layer::simd_target) and what a batch runs (SimdTarget, resolved here).
// The kernels' own dispatch tables sit beside the kernels (closed_loop.cpp, actor_network.cpp,
// vector_math.cpp, batch.cpp) and ask these functions.
#include "numerics/simd_dispatch.hpp"

#include <cstdlib>
#include <cstring>

#include "numerics/input_layer.hpp"
#include "numerics/lanes.hpp"

namespace auvfunnel {

bool input_layer::avx2_available() {
#if AUVFUNNEL_AVX2_KERNELS
  return __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}

bool simd::use_avx2() {
  static const bool chosen = [] {
    const char* forced = std::getenv("AUVFUNNEL_SIMD");
    const bool portable = forced != nullptr && std::strcmp(forced, "portable") == 0;
    return !portable && input_layer::avx2_available();
  }();
  return chosen;
}

bool internal::avx512_available() {
#if AUVFUNNEL_AVX2_KERNELS
  return __builtin_cpu_supports("avx512f");
#else
  return false;
#endif
}

SimdTarget internal::chosen_batch_target() {
  static const SimdTarget chosen = [] {
    if (!simd::use_avx2()) return SimdTarget::portable;
    const char* forced = std::getenv("AUVFUNNEL_SIMD");
    if (forced != nullptr && std::strcmp(forced, "avx2") == 0) return SimdTarget::avx2;
    return avx512_available() ? SimdTarget::avx512 : SimdTarget::avx2;
  }();
  return chosen;
}

SimdTarget internal::resolve_batch_target(SimdTarget target) {
  if (target == SimdTarget::automatic) return chosen_batch_target();
  if (target == SimdTarget::avx512 && !avx512_available()) target = SimdTarget::avx2;
  if (target == SimdTarget::avx2 && !input_layer::avx2_available()) target = SimdTarget::portable;
  return target;
}

const char* simd_target_name(SimdTarget target) {
  switch (target) {
    case SimdTarget::automatic:
      return "automatic";
    case SimdTarget::portable:
      return "portable";
    case SimdTarget::avx2:
      return "avx2";
    case SimdTarget::avx512:
      return "avx512";
  }
  return "unknown";
}

const char* simd_target() { return input_layer::simd_target(); }

}  // namespace auvfunnel
