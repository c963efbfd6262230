#include "auvfunnel/actor_network.hpp"

#include <cstdlib>
#include <cstring>

#include "control/networks_generic.hpp"
#include "numerics/input_layer.hpp"
#include "numerics/lane_kernels.hpp"
#include "numerics/lanes.hpp"
#include "numerics/vector_math.hpp"

namespace auvfunnel {

namespace input_layer {
namespace {
using simd::Lanes;
constexpr int kBlocks = kernels::kBlocks;
// The kernels' bodies (lane_kernels.hpp), inlined into one function per target.
template <int Target>
AUVFUNNEL_ALWAYS_INLINE void stage_product_body(const double* V, double alpha, int terms,
                                                const double* const* x_terms,
                                                const double* const* g_terms, const double* x,
                                                double* xi, double* moments) {
  kernels::stage_product<double, Target>(V, alpha, terms, x_terms, g_terms, x, xi, moments);
}
template <int Target>
AUVFUNNEL_ALWAYS_INLINE double rank4_update_body(double* V, double alpha,
                                                 const double* const* x_terms,
                                                 const double* const* c_terms) {
  return kernels::rank4_update<double, Target>(V, alpha, x_terms, c_terms);
}
}  // namespace

void stage_product_portable(const double* V, double alpha, int terms, const double* const* x_terms,
                            const double* const* g_terms, const double* x, double* xi,
                            double* moments) {
  stage_product_body<0>(V, alpha, terms, x_terms, g_terms, x, xi, moments);
}
double rank4_update_portable(double* V, double alpha, const double* const* x_terms,
                             const double* const* c_terms) {
  return rank4_update_body<0>(V, alpha, x_terms, c_terms);
}

#if AUVFUNNEL_AVX2_KERNELS
AUVFUNNEL_AVX2 void stage_product_avx2(const double* V, double alpha, int terms,
                                       const double* const* x_terms, const double* const* g_terms,
                                       const double* x, double* xi, double* moments) {
  stage_product_body<1>(V, alpha, terms, x_terms, g_terms, x, xi, moments);
}
AUVFUNNEL_AVX2 double rank4_update_avx2(double* V, double alpha, const double* const* x_terms,
                                        const double* const* c_terms) {
  return rank4_update_body<1>(V, alpha, x_terms, c_terms);
}
#else
void stage_product_avx2(const double* V, double alpha, int terms, const double* const* x_terms,
                        const double* const* g_terms, const double* x, double* xi,
                        double* moments) {
  stage_product_portable(V, alpha, terms, x_terms, g_terms, x, xi, moments);
}
double rank4_update_avx2(double* V, double alpha, const double* const* x_terms,
                         const double* const* c_terms) {
  return rank4_update_portable(V, alpha, x_terms, c_terms);
}
#endif

namespace {
struct Kernels {
  decltype(&stage_product_portable) stage;
  decltype(&rank4_update_portable) update;
  const char* name;
};
const Kernels& kernels() {
  static const Kernels chosen =
      simd::use_avx2() ? Kernels{&stage_product_avx2, &rank4_update_avx2, "avx2"}
                       : Kernels{&stage_product_portable, &rank4_update_portable, "portable"};
  return chosen;
}
}  // namespace

const char* simd_target() { return kernels().name; }

void input_moments(const double* x, double* moments) {
  using L = Lanes<0>;
  using simd::kLanes;
  L x_sum = simd::broadcast<L>(0.0), x_square_sum = simd::broadcast<L>(0.0);
  for (int b = 0; b < kBlocks; ++b) {
    const L xv = simd::load<L>(x + b * kLanes);
    x_sum += xv;
    x_square_sum += xv * xv;
  }
  const L xv = simd::partial<L>(x + kBlocks * kLanes, kernels::kTail);
  x_sum += xv;
  x_square_sum += xv * xv;
  moments[0] = simd::total(x_sum);
  moments[1] = simd::total(x_square_sum);
}

void stage_product(const double* V, double alpha, int terms, const double* const* x_terms,
                   const double* const* g_terms, const double* x, double* xi, double* moments) {
  kernels().stage(V, alpha, terms, x_terms, g_terms, x, xi, moments);
}
double rank4_update(double* V, double alpha, const double* const* x_terms,
                    const double* const* c_terms) {
  return kernels().update(V, alpha, x_terms, c_terms);
}
}  // namespace input_layer

void ActorParameters::validate() const {
  detail::require_nonnegative("gamma_w", gamma_w);
  detail::require_nonnegative("delta_w", delta_w);
  detail::require_nonnegative("gamma_v", gamma_v);
  detail::require_nonnegative("delta_v", delta_v);
}

ActorNetwork::ActorNetwork(const ActorParameters& parameters) : parameters_(parameters) {
  parameters_.validate();
}

double ActorNetwork::logistic(double xi) { return vmath::logistic(xi); }

void ActorNetwork::evaluate(const NetworkInput& x_hat, const ConstOutputWeightsMap& W,
                            const ConstInputWeightsMap& V, ActorState& out) {
  double moments[2];
  input_layer::stage_product(V.data(), 1.0, 0, nullptr, nullptr, x_hat.data(), out.xi.data(),
                             moments);
  evaluate_hidden(W, out);
}

void ActorNetwork::evaluate_hidden(const ConstOutputWeightsMap& W, ActorState& out) {
  generic::actor_hidden(W.data(), out);
}

Eigen::Matrix<double, kHidden + 1, kHidden> ActorNetwork::sigma_prime(const ActorState& state) {
  Eigen::Matrix<double, kHidden + 1, kHidden> m =
      Eigen::Matrix<double, kHidden + 1, kHidden>::Zero();
  m.bottomRows<kHidden>() = state.sigma_prime_diagonal.asDiagonal();
  return m;
}

Vector6 ActorNetwork::input_weight_signal(const ActorState& state, const Vector6& s_x,
                                          const ConstOutputWeightsMap& W) const {
  Vector6 h;
  generic::actor_input_signal(parameters_.gamma_v, state, s_x, W.data(), h.data());
  return h;
}

void ActorNetwork::output_weight_derivative(const ActorState& state, const Vector6& s_x,
                                            const ConstOutputWeightsMap& W,
                                            OutputWeightsMap W_dot) const {
  const double gw = parameters_.gamma_w;
  generic::actor_output_weight_derivative<double, 0>(gw, parameters_.delta_w * gw, state,
                                                     s_x.data(), W.data(), W_dot.data());
}

void ActorNetwork::weight_derivatives(const NetworkInput& x_hat, const ActorState& state,
                                      const Vector6& s_x, const ConstOutputWeightsMap& W,
                                      const ConstInputWeightsMap& V, OutputWeightsMap W_dot,
                                      InputWeightsMap V_dot) const {
  output_weight_derivative(state, s_x, W, W_dot);
  const Vector6 hidden_signal = input_weight_signal(state, s_x, W);
  const double v_leak = input_weight_leak();
  // Column by column, one fused pass each (outer product minus leakage).
  for (int j = 0; j < kHidden; ++j) V_dot.col(j) = hidden_signal(j) * x_hat - v_leak * V.col(j);
}

}  // namespace auvfunnel
