// The input layer's SIMD kernels (internal; the actor and the continuous RK4 step use them, the
// C++ tests compare their two targets bit for bit). CPU detection is in simd_dispatch.cpp.
#pragma once

namespace auvfunnel {

//! The input layer V_hat (79x6, column-major as in the closed-loop state) on raw arrays: the two
//! kernels of the RK4 step that touch all 474 entries. Plain lane arithmetic in a fixed
//! summation order, compiled for the portable target and (x86-64, GCC/clang) for AVX2, the
//! latter chosen at run time where the CPU has it (AUVFUNNEL_SIMD=portable forces the former).
//! Floating-point contraction is off: both targets give the same bits (tested).
namespace input_layer {
//! xi = alpha V^T x + sum_k (x_k . x) g_k for k < terms (<= 3): V_i^T x of the RK4 stage
//! V_i = alpha V + sum_k x_k g_k^T, the stage form of (33), without forming V_i. In the same
//! pass, moments = {sum_i x_i, sum_i x_i^2} (the critic's (25) and the robust term (31) use them).
void stage_product(const double* V, double alpha, int terms, const double* const* x_terms,
                   const double* const* g_terms, const double* x, double* xi, double* moments);
//! V <- alpha V + sum_{k<4} x_k c_k^T (the RK4 combination of (33)); returns ||V||_F^2 after.
double rank4_update(double* V, double alpha, const double* const* x_terms,
                    const double* const* c_terms);
//! moments = {sum_i x_i, sum_i x_i^2} of the 79 inputs, summed as stage_product() does.
void input_moments(const double* x, double* moments);
//! "avx2" or "portable": the kernels stage_product/rank4_update use on this machine.
const char* simd_target();
//! Whether this build has AVX2 kernels and the CPU runs them.
bool avx2_available();
//! The two targets' kernels by name (for tests comparing them bit for bit; the avx2 ones fall
//! back to the portable code where avx2_available() is false).
void stage_product_portable(const double* V, double alpha, int terms, const double* const* x_terms,
                            const double* const* g_terms, const double* x, double* xi,
                            double* moments);
void stage_product_avx2(const double* V, double alpha, int terms, const double* const* x_terms,
                        const double* const* g_terms, const double* x, double* xi, double* moments);
double rank4_update_portable(double* V, double alpha, const double* const* x_terms,
                             const double* const* c_terms);
double rank4_update_avx2(double* V, double alpha, const double* const* x_terms,
                         const double* const* c_terms);
}  // namespace input_layer

}  // namespace auvfunnel
