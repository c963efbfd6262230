// The choice of vector code (simd_dispatch.cpp): CPU detection and the batches' SimdTarget.
#pragma once

#include "auvfunnel/simd_target.hpp"

namespace auvfunnel::internal {

//! Built with the AVX2 kernels and the CPU runs AVX-512F.
bool avx512_available();
//! The batches' code here: avx512 (eight lanes), avx2 or portable (four), decided once
//! (AUVFUNNEL_SIMD=portable or =avx2 caps it).
SimdTarget chosen_batch_target();
//! A requested target as it runs here: automatic -> chosen_batch_target(); a target the CPU
//! lacks falls back to the next one.
SimdTarget resolve_batch_target(SimdTarget target);
//! Cases per batch of a resolved target: 8 for avx512, else 4.
inline int lanes_of(SimdTarget target) { return target == SimdTarget::avx512 ? 8 : 4; }

}  // namespace auvfunnel::internal
