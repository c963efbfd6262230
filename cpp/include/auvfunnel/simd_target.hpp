//! \file simd_target.hpp
//! \brief Which vector code runs: SimdTarget (the batches' choice) and the names of the code
//! chosen on this machine. The environment variable AUVFUNNEL_SIMD=portable forces the portable
//! code everywhere, =avx2 caps the batches at AVX2.
#pragma once

namespace auvfunnel {

//! The vector code of a batch (ClosedLoopBatch, run_batch, apply_batch).
enum class SimdTarget {
  automatic,  //!< the best this CPU runs (and AUVFUNNEL_SIMD allows), chosen at run time
  portable,   //!< plain SSE2 code, four lanes
  avx2,       //!< AVX2, four lanes (falls back to portable where the CPU lacks it)
  avx512      //!< AVX-512, eight lanes (falls back to avx2, then portable)
};

//! "automatic", "portable", "avx2" or "avx512".
const char* simd_target_name(SimdTarget target);

//! "avx2" or "portable": the kernels one loop's input layer and RK4 step use on this machine.
const char* simd_target();

}  // namespace auvfunnel
