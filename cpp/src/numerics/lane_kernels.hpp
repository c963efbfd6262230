// The four-lane kernels of the RK4 step, written once over the scalar type T (double, or RealN
// for N cases at once) and the target (0 portable, 1 AVX2): the input layer V_hat (79x6) of
// the actor, the small matrices of the adaptive laws (32) and (34), and the state updates of RK4.
// The sums run in four summation lanes (lane k sums the terms i = k mod 4, then
// (l0 + l1) + (l2 + l3)); for double the lanes are one SIMD vector, for RealN four vectors of
// N cases (scalar.hpp), so each case sums in the same order either way.
#pragma once

#include "auvfunnel/common.hpp"
#include "numerics/input_layer.hpp"
#include "numerics/scalar.hpp"

namespace auvfunnel::kernels {

constexpr int kLanes = simd::kLanes;
constexpr int kBlocks = kInputs / kLanes;          // 19 full blocks of inputs
constexpr int kTail = kInputs - kBlocks * kLanes;  // and 3 more

// Each kernel runs in passes over the summation lanes: one pass of four lanes for double, four
// passes of one lane (N cases) for RealN. Within a lane the terms are summed in the same
// order either way.

//! xi = alpha V^T x + sum_k (x_k . x) g_k (k < Terms), moments = {sum x, sum x^2}: the RK4 stage
//! form of the input layer (see input_layer::stage_product).
template <typename T, int Target, int Terms>
AUVFUNNEL_ALWAYS_INLINE void stage_product(const T* V, const T& alpha, const T* const* x_terms,
                                           const T* const* g_terms, const T* x, T* xi, T* moments) {
  using P = lanes::Pass<T, Target>;
  using L = typename P::L;
  T column_total[kHidden][4], term_total[Terms > 0 ? Terms : 1][4], x_total[4], x_square_total[4];
  for (int k0 = 0; k0 < kLanes; k0 += P::width) {
    L column_sum[kHidden], term_sum[Terms > 0 ? Terms : 1];
    L x_sum = P::broadcast(T(0.0)), x_square_sum = P::broadcast(T(0.0));
    for (int j = 0; j < kHidden; ++j) column_sum[j] = P::broadcast(T(0.0));
    for (int k = 0; k < Terms; ++k) term_sum[k] = P::broadcast(T(0.0));
    for (int b = 0; b < kBlocks; ++b) {
      const int i = b * kLanes;
      // x entry by entry: it was just written by narrower stores, which a vector load could not
      // take forwarded (it would wait until they reach the cache)
      const L xv = P::gather(x + i, k0);
      x_sum += xv;
      x_square_sum += xv * xv;
      for (int j = 0; j < kHidden; ++j) column_sum[j] += P::load(V + j * kInputs + i, k0) * xv;
      for (int k = 0; k < Terms; ++k) term_sum[k] += P::load(x_terms[k] + i, k0) * xv;
    }
    {
      // The last kTail inputs as a block padded with zeros (0 * 0 adds +0 to the unused lane).
      constexpr int t0 = kBlocks * kLanes;
      const L xv = P::partial(x + t0, kTail, k0);
      x_sum += xv;
      x_square_sum += xv * xv;
      for (int j = 0; j < kHidden; ++j)
        column_sum[j] += P::partial(V + j * kInputs + t0, kTail, k0) * xv;
      for (int k = 0; k < Terms; ++k) term_sum[k] += P::partial(x_terms[k] + t0, kTail, k0) * xv;
    }
    P::put(x_total, k0, x_sum);
    P::put(x_square_total, k0, x_square_sum);
    for (int j = 0; j < kHidden; ++j) P::put(column_total[j], k0, column_sum[j]);
    for (int k = 0; k < Terms; ++k) P::put(term_total[k], k0, term_sum[k]);
  }
  moments[0] = lanes::total(x_total);
  moments[1] = lanes::total(x_square_total);
  T d[3] = {T(0.0), T(0.0), T(0.0)};
  for (int k = 0; k < Terms; ++k) d[k] = lanes::total(term_total[k]);
  for (int j = 0; j < kHidden; ++j) {
    T value = alpha * lanes::total(column_total[j]);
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
  using P = lanes::Pass<T, Target>;
  using L = typename P::L;
  T norm_total[4];
  for (int k0 = 0; k0 < kLanes; k0 += P::width) {
    L norm = P::broadcast(T(0.0));
    for (int j = 0; j < kHidden; ++j) {
      T* column = V + j * kInputs;
      const T c1 = c_terms[0][j], c2 = c_terms[1][j], c3 = c_terms[2][j], c4 = c_terms[3][j];
      const L a = P::broadcast(alpha), b1 = P::broadcast(c1), b2 = P::broadcast(c2),
              b3 = P::broadcast(c3), b4 = P::broadcast(c4);
      for (int b = 0; b < kBlocks; ++b) {
        const int i = b * kLanes;
        const L v = a * P::load(column + i, k0) + b1 * P::load(x1 + i, k0) +
                    b2 * P::load(x2 + i, k0) + b3 * P::load(x3 + i, k0) + b4 * P::load(x4 + i, k0);
        P::store(column + i, k0, v);
        norm += v * v;
      }
      // the tail entry r belongs to summation lane r
      for (int r = 0; r < kTail; ++r) {
        if (P::width == 1 && r != k0) continue;
        const int i = kBlocks * kLanes + r;
        const T v = alpha * column[i] + c1 * x1[i] + c2 * x2[i] + c3 * x3[i] + c4 * x4[i];
        column[i] = v;
        P::set(norm, r, P::get(norm, r) + v * v);
      }
    }
    P::put(norm_total, k0, norm);
  }
  return lanes::total(norm_total);
}

//! dst(:, j) = a_j u - leak M(:, j) for an N x 6 column-major M (laws (32), N = 7, and (34),
//! N = 12).
template <typename T, int Target, int N>
AUVFUNNEL_ALWAYS_INLINE void outer_minus_leak(const T* u, const T* a, const T& leak, const T* M,
                                              T* dst) {
  if constexpr (!std::is_same_v<T, double>) {
    // elementwise: the lanes of the cases need no summation lanes
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < N; ++i) dst[j * N + i] = a[j] * u[i] - leak * M[j * N + i];
  } else {
    using L = simd::Lanes<Target>;
    constexpr int blocks = N / kLanes, tail = N - blocks * kLanes;
    const L leak_v = simd::broadcast<L>(leak);
    // u was just computed (stored in pairs): read entry by entry, which store forwarding serves
    L u_v[blocks > 0 ? blocks : 1];
    for (int b = 0; b < blocks; ++b) u_v[b] = simd::gather<L>(u + b * kLanes);
    for (int j = 0; j < 6; ++j) {
      const L a_v = simd::broadcast<L>(a[j]);
      for (int b = 0; b < blocks; ++b) {
        const int i = b * kLanes;
        simd::store(dst + j * N + i, a_v * u_v[b] - leak_v * simd::load<L>(M + j * N + i));
      }
      for (int r = 0; r < tail; ++r) {
        const int i = blocks * kLanes + r;
        dst[j * N + i] = a[j] * u[i] - leak * M[j * N + i];
      }
    }
  }
}

//! out_j = scale (M(:, j) . v) for an N x 6 column-major M (N a multiple of 4; the output of
//! (26), N = 12).
template <typename T, int Target, int N>
AUVFUNNEL_ALWAYS_INLINE void transpose_times(const T* M, const T* v, const T& scale, T* out) {
  static_assert(N % kLanes == 0, "whole blocks only");
  using P = lanes::Pass<T, Target>;
  using L = typename P::L;
  T totals[6][4];
  for (int k0 = 0; k0 < kLanes; k0 += P::width) {
    L v_v[N / kLanes];  // (v just computed: entry by entry, as above)
    for (int b = 0; b < N / kLanes; ++b) v_v[b] = P::gather(v + b * kLanes, k0);
    for (int j = 0; j < 6; ++j) {
      L sum = P::broadcast(T(0.0));
      for (int b = 0; b < N / kLanes; ++b) sum += P::load(M + j * N + b * kLanes, k0) * v_v[b];
      P::put(totals[j], k0, sum);
    }
  }
  for (int j = 0; j < 6; ++j) out[j] = scale * lanes::total(totals[j]);
}

//! dst = s + a k over n entries (elementwise).
template <typename T, int Target>
AUVFUNNEL_ALWAYS_INLINE void stage_state(T* dst, const T* s, const T* k, const T& a, int n) {
  if constexpr (!std::is_same_v<T, double>) {
    for (int i = 0; i < n; ++i) dst[i] = s[i] + a * k[i];
  } else {
    using L = simd::Lanes<Target>;
    const L av = simd::broadcast<L>(a);
    int i = 0;
    for (; i + kLanes <= n; i += kLanes)
      simd::store(dst + i, simd::load<L>(s + i) + av * simd::load<L>(k + i));
    for (; i < n; ++i) dst[i] = s[i] + a * k[i];
  }
}

//! s += sixth (((k1 + 2 k2) + 2 k3) + k4) over n entries (elementwise).
template <typename T, int Target>
AUVFUNNEL_ALWAYS_INLINE void combine(T* s, const T* k1, const T* k2, const T* k3, const T* k4,
                                     const T& sixth, int n) {
  if constexpr (!std::is_same_v<T, double>) {
    for (int i = 0; i < n; ++i)
      s[i] = s[i] + sixth * (((k1[i] + 2.0 * k2[i]) + 2.0 * k3[i]) + k4[i]);
  } else {
    using L = simd::Lanes<Target>;
    const L two = simd::broadcast<L>(2.0), w = simd::broadcast<L>(sixth);
    int i = 0;
    for (; i + kLanes <= n; i += kLanes) {
      const L sum =
          ((simd::load<L>(k1 + i) + two * simd::load<L>(k2 + i)) + two * simd::load<L>(k3 + i)) +
          simd::load<L>(k4 + i);
      simd::store(s + i, simd::load<L>(s + i) + w * sum);
    }
    for (; i < n; ++i) s[i] = s[i] + sixth * (((k1[i] + 2.0 * k2[i]) + 2.0 * k3[i]) + k4[i]);
  }
}

//! Every entry finite (per case): x * 0 is 0 for finite x and NaN for inf/NaN (the sum of such
//! terms is 0 exactly when all are, whatever its order).
template <typename T, int Target>
AUVFUNNEL_ALWAYS_INLINE Mask<T> all_finite(const T* p, int n) {
  if constexpr (!std::is_same_v<T, double>) {
    T acc = T(0.0);
    for (int i = 0; i < n; ++i) acc += p[i] * 0.0;
    return acc == T(0.0);
  } else {
    using L = simd::Lanes<Target>;
    L acc = simd::broadcast<L>(0.0);
    const L zero = simd::broadcast<L>(0.0);
    int i = 0;
    for (; i + kLanes <= n; i += kLanes) acc += simd::load<L>(p + i) * zero;
    double rest = 0.0;
    for (; i < n; ++i) rest += p[i] * 0.0;
    return simd::total(acc) + rest == 0.0;
  }
}

}  // namespace auvfunnel::kernels
