// The four-lane kernels of the RK4 step, written once over the scalar type T (double, or Real4
// for four cases at once) and the target (0 portable, 1 AVX2): the input layer V_hat (79x6) of
// the actor, the small matrices of the adaptive laws (32) and (34), and the state updates of RK4.
// The sums run in four summation lanes (lane k sums the terms i = k mod 4, then
// (l0 + l1) + (l2 + l3)); for double the lanes are one SIMD vector, for Real4 four vectors of
// four cases (scalar.hpp), so each case sums in the same order either way.
#pragma once

#include "auvfunnel/common.hpp"
#include "scalar.hpp"

namespace auvfunnel::kernels {

constexpr int kLanes = simd::kLanes;
constexpr int kBlocks = kInputs / kLanes;          // 19 full blocks of inputs
constexpr int kTail = kInputs - kBlocks * kLanes;  // and 3 more

//! xi = alpha V^T x + sum_k (x_k . x) g_k (k < Terms), moments = {sum x, sum x^2}: the RK4 stage
//! form of the input layer (see input_layer::stage_product).
template <typename T, int Target, int Terms>
AUVFUNNEL_ALWAYS_INLINE void stage_product(const T* V, const T& alpha, const T* const* x_terms,
                                           const T* const* g_terms, const T* x, T* xi,
                                           T* moments) {
  using L = SumLanes<T, Target>;
  L column_sum[kHidden], term_sum[Terms > 0 ? Terms : 1];
  L x_sum = lanes::broadcast<L>(T(0.0)), x_square_sum = lanes::broadcast<L>(T(0.0));
  for (int j = 0; j < kHidden; ++j) column_sum[j] = lanes::broadcast<L>(T(0.0));
  for (int k = 0; k < Terms; ++k) term_sum[k] = lanes::broadcast<L>(T(0.0));
  for (int b = 0; b < kBlocks; ++b) {
    const int i = b * kLanes;
    // x entry by entry: it was just written by narrower stores, which a vector load could not
    // take forwarded (it would wait until they reach the cache)
    const L xv = lanes::gather<L>(x + i);
    x_sum += xv;
    x_square_sum += xv * xv;
    for (int j = 0; j < kHidden; ++j) column_sum[j] += lanes::load<L>(V + j * kInputs + i) * xv;
    for (int k = 0; k < Terms; ++k) term_sum[k] += lanes::load<L>(x_terms[k] + i) * xv;
  }
  {
    // The last kTail inputs as a block padded with zeros (0 * 0 adds +0 to the unused lane).
    const L xv = lanes::partial<L>(x + kBlocks * kLanes, kTail);
    x_sum += xv;
    x_square_sum += xv * xv;
    for (int j = 0; j < kHidden; ++j)
      column_sum[j] += lanes::partial<L>(V + j * kInputs + kBlocks * kLanes, kTail) * xv;
    for (int k = 0; k < Terms; ++k)
      term_sum[k] += lanes::partial<L>(x_terms[k] + kBlocks * kLanes, kTail) * xv;
  }
  moments[0] = lanes::total(x_sum);
  moments[1] = lanes::total(x_square_sum);
  T d[3] = {T(0.0), T(0.0), T(0.0)};
  for (int k = 0; k < Terms; ++k) d[k] = lanes::total(term_sum[k]);
  for (int j = 0; j < kHidden; ++j) {
    T value = alpha * lanes::total(column_sum[j]);
    for (int k = 0; k < Terms; ++k) value += d[k] * g_terms[k][j];
    xi[j] = value;
  }
}

template <typename T, int Target>
AUVFUNNEL_ALWAYS_INLINE void stage_product(const T* V, const T& alpha, int terms,
                                           const T* const* x_terms, const T* const* g_terms,
                                           const T* x, T* xi, T* moments) {
  switch (terms) {
    case 0:
      return stage_product<T, Target, 0>(V, alpha, x_terms, g_terms, x, xi, moments);
    case 1:
      return stage_product<T, Target, 1>(V, alpha, x_terms, g_terms, x, xi, moments);
    case 2:
      return stage_product<T, Target, 2>(V, alpha, x_terms, g_terms, x, xi, moments);
    default:
      return stage_product<T, Target, 3>(V, alpha, x_terms, g_terms, x, xi, moments);
  }
}

//! V <- alpha V + sum_{k<4} x_k c_k^T; returns ||V||_F^2 after.
template <typename T, int Target>
AUVFUNNEL_ALWAYS_INLINE T rank4_update(T* V, const T& alpha, const T* const* x_terms,
                                       const T* const* c_terms) {
  const T *x1 = x_terms[0], *x2 = x_terms[1], *x3 = x_terms[2], *x4 = x_terms[3];
  using L = SumLanes<T, Target>;
  L norm = lanes::broadcast<L>(T(0.0));
  for (int j = 0; j < kHidden; ++j) {
    T* column = V + j * kInputs;
    const T c1 = c_terms[0][j], c2 = c_terms[1][j], c3 = c_terms[2][j], c4 = c_terms[3][j];
    const L a = lanes::broadcast<L>(alpha), b1 = lanes::broadcast<L>(c1),
            b2 = lanes::broadcast<L>(c2), b3 = lanes::broadcast<L>(c3),
            b4 = lanes::broadcast<L>(c4);
    for (int b = 0; b < kBlocks; ++b) {
      const int i = b * kLanes;
      const L v = a * lanes::load<L>(column + i) + b1 * lanes::load<L>(x1 + i) +
                  b2 * lanes::load<L>(x2 + i) + b3 * lanes::load<L>(x3 + i) +
                  b4 * lanes::load<L>(x4 + i);
      lanes::store(column + i, v);
      norm += v * v;
    }
    for (int r = 0; r < kTail; ++r) {
      const int i = kBlocks * kLanes + r;
      const T v = alpha * column[i] + c1 * x1[i] + c2 * x2[i] + c3 * x3[i] + c4 * x4[i];
      column[i] = v;
      lanes::set(norm, r, lanes::get(norm, r) + v * v);
    }
  }
  return lanes::total(norm);
}

//! dst(:, j) = a_j u - leak M(:, j) for an N x 6 column-major M (laws (32), N = 7, and (34),
//! N = 12).
template <typename T, int Target, int N>
AUVFUNNEL_ALWAYS_INLINE void outer_minus_leak(const T* u, const T* a, const T& leak, const T* M,
                                              T* dst) {
  using L = SumLanes<T, Target>;
  constexpr int blocks = N / kLanes, tail = N - blocks * kLanes;
  const L leak_v = lanes::broadcast<L>(leak);
  // u was just computed (stored in pairs): read entry by entry, which store forwarding serves
  L u_v[blocks > 0 ? blocks : 1];
  for (int b = 0; b < blocks; ++b) u_v[b] = lanes::gather<L>(u + b * kLanes);
  for (int j = 0; j < 6; ++j) {
    const L a_v = lanes::broadcast<L>(a[j]);
    for (int b = 0; b < blocks; ++b) {
      const int i = b * kLanes;
      lanes::store(dst + j * N + i, a_v * u_v[b] - leak_v * lanes::load<L>(M + j * N + i));
    }
    for (int r = 0; r < tail; ++r) {
      const int i = blocks * kLanes + r;
      dst[j * N + i] = a[j] * u[i] - leak * M[j * N + i];
    }
  }
}

//! out_j = scale (M(:, j) . v) for an N x 6 column-major M (N a multiple of 4; the output of
//! (26), N = 12).
template <typename T, int Target, int N>
AUVFUNNEL_ALWAYS_INLINE void transpose_times(const T* M, const T* v, const T& scale, T* out) {
  static_assert(N % kLanes == 0, "whole blocks only");
  using L = SumLanes<T, Target>;
  L v_v[N / kLanes];  // (v just computed: entry by entry, as above)
  for (int b = 0; b < N / kLanes; ++b) v_v[b] = lanes::gather<L>(v + b * kLanes);
  for (int j = 0; j < 6; ++j) {
    L sum = lanes::broadcast<L>(T(0.0));
    for (int b = 0; b < N / kLanes; ++b) sum += lanes::load<L>(M + j * N + b * kLanes) * v_v[b];
    out[j] = scale * lanes::total(sum);
  }
}

//! dst = s + a k over n entries.
template <typename T, int Target>
AUVFUNNEL_ALWAYS_INLINE void stage_state(T* dst, const T* s, const T* k, const T& a, int n) {
  using L = SumLanes<T, Target>;
  const L av = lanes::broadcast<L>(a);
  int i = 0;
  for (; i + kLanes <= n; i += kLanes)
    lanes::store(dst + i, lanes::load<L>(s + i) + av * lanes::load<L>(k + i));
  for (; i < n; ++i) dst[i] = s[i] + a * k[i];
}

//! s += sixth (((k1 + 2 k2) + 2 k3) + k4) over n entries.
template <typename T, int Target>
AUVFUNNEL_ALWAYS_INLINE void combine(T* s, const T* k1, const T* k2, const T* k3, const T* k4,
                                     const T& sixth, int n) {
  using L = SumLanes<T, Target>;
  const L two = lanes::broadcast<L>(T(2.0)), w = lanes::broadcast<L>(sixth);
  int i = 0;
  for (; i + kLanes <= n; i += kLanes) {
    const L sum = ((lanes::load<L>(k1 + i) + two * lanes::load<L>(k2 + i)) +
                   two * lanes::load<L>(k3 + i)) +
                  lanes::load<L>(k4 + i);
    lanes::store(s + i, lanes::load<L>(s + i) + w * sum);
  }
  for (; i < n; ++i) s[i] = s[i] + sixth * (((k1[i] + 2.0 * k2[i]) + 2.0 * k3[i]) + k4[i]);
}

//! Every entry finite (per case): x * 0 is 0 for finite x and NaN for inf/NaN.
template <typename T, int Target>
AUVFUNNEL_ALWAYS_INLINE Mask<T> all_finite(const T* p, int n) {
  using L = SumLanes<T, Target>;
  L acc = lanes::broadcast<L>(T(0.0));
  const L zero = lanes::broadcast<L>(T(0.0));
  int i = 0;
  for (; i + kLanes <= n; i += kLanes) acc += lanes::load<L>(p + i) * zero;
  T rest = T(0.0);
  for (; i < n; ++i) rest += p[i] * 0.0;
  return lanes::total(acc) + rest == T(0.0);
}

}  // namespace auvfunnel::kernels
