// The batched closed loop: four or eight continuous-mode runs in the lanes of RealN, advanced in
// lockstep by the generic components (controller_generic.hpp, vehicle_generic.hpp,
// lane_kernels.hpp) that the single runs use with double. The step mirrors ClosedLoop::run()
// and ClosedLoop::stage() operation for operation; what is per case and not arithmetic of the
// law (the trajectory, funnel and disturbance of time, noise and current draws, recording,
// failure messages) is done by each case's own ClosedLoop, lane by lane.
#include "auvfunnel/batch.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "auvfunnel/internal/fields.hpp"
#include "control/controller_generic.hpp"
#include "control/funnel_generic.hpp"
#include "model/environment_generic.hpp"
#include "model/vehicle_generic.hpp"
#include "numerics/input_layer.hpp"
#include "numerics/integrator.hpp"
#include "numerics/lane_kernels.hpp"
#include "numerics/scalar.hpp"
#include "numerics/simd_dispatch.hpp"

namespace auvfunnel {

using Access = internal::LoopAccess;

int batch_lane_width() { return internal::lanes_of(internal::chosen_batch_target()); }

const char* batch_simd_target() { return simd_target_name(internal::chosen_batch_target()); }

void BatchSettings::validate() const {
  if (threads < 0) detail::fail("threads", "must be >= 0 (0: one per hardware thread)", threads);
  if (int(target) < int(SimdTarget::automatic) || int(target) > int(SimdTarget::avx512))
    detail::fail("target", "must be a SimdTarget (automatic, portable, avx2 or avx512)",
                 int(target));
}

namespace {
// Lane k of Eigen storage of RealN <-> the same storage of double.
template <int N, int Rows, int Cols>
void pack(Eigen::Matrix<RealN<N>, Rows, Cols>& dst, int k,
          const Eigen::Matrix<double, Rows, Cols>& src) {
  for (int i = 0; i < Rows * Cols; ++i) dst.data()[i].set(k, src.data()[i]);
}
template <int N>
void pack(RealN<N>& dst, int k, double v) {
  dst.set(k, v);
}
template <int N, int Rows, int Cols>
void unpack(Eigen::Matrix<double, Rows, Cols>& dst, const Eigen::Matrix<RealN<N>, Rows, Cols>& src,
            int k) {
  for (int i = 0; i < Rows * Cols; ++i) dst.data()[i] = src.data()[i][k];
}
template <int N>
void unpack(double& dst, const RealN<N>& src, int k) {
  dst = src[k];
}

//! A read-only or writable view of lanes as an indexable vector.
template <typename R>
struct Span {
  R* p;
  AUVFUNNEL_ALWAYS_INLINE R& operator()(int i) const { return p[i]; }
};
template <typename R>
struct ConstSpan {
  const R* p;
  AUVFUNNEL_ALWAYS_INLINE const R& operator()(int i) const { return p[i]; }
};

}  // namespace

//! The two lane backends: cases of the continuous loop in the lanes of CaseLanes, and the plants
//! of externally driven loops in PlantLanes. They read and write each loop's configuration and
//! state through internal::LoopAccess (the one door into a ClosedLoop).
struct LaneBackend {
  template <int N>
  struct alignas(64) CaseLanes {
    using R = RealN<N>;
    ClosedLoop* loops[N] = {};
    int count = 0;
    bool alive[N] = {};
    R s[layout::size], k1[layout::size], k2[layout::size], k3[layout::size], k4[layout::size],
        tmp[layout::size];
    R x[4][kInputs];
    internal::StageSignalsT<R> sig;
    Vector6T<R> tau_prev, tau_stage1;
    internal::LawConstantsT<R> law;
    PlantConstantsT<R> plant;
    R leak = R(0.0);
    R cos_theta_start = R(1.0);
    R input_weights_norm2 = R(0.0);
    internal::LawFlags flags;
    bool enforced = false, noisy = false, current = false, record_now = false, weights_now = false;
    double time_signals_at = std::numeric_limits<double>::quiet_NaN();
    long step = 0;
    double time = 0.0;
    //! Per-lane constants of the signals of time: the funnel and the disturbance.
    struct FunnelLanes {
      Vector6T<R> eta_0, eta_inf, a, alpha, beta;
    } funnel;
    struct DisturbanceLanes {
      Vector6T<R> disturbance_amplitude, disturbance_frequency, disturbance_phase;
    } disturbance;
    // per-lane scratch (recording, failure messages)
    StateVector lane_state, lane_states[N];
    StageSignals lane_signals;
  };

  static std::string refusal(const ClosedLoop& l) {
    if (!Access::builtin(l)) return "a user controller (the batch runs the built-in laws)";
    if (Access::configuration(l).digital) return "the digital loop (control_period > 0)";
    if (Access::configuration(l).thrusters) return "a vehicle with thrusters";
    if (Access::state(l).step != 0 || Access::state(l).status.status != Status::running)
      return "a loop already stepped";
    return "";
  }

  static bool compatible(const ClosedLoop& a, const ClosedLoop& b) {
    const Scenario &p = a.scenario(), &q = b.scenario();
    return Access::builtin(a)->law_flags() == Access::builtin(b)->law_flags() && p.dt == q.dt &&
           Access::configuration(a).total_steps == Access::configuration(b).total_steps &&
           p.record_every == q.record_every && p.weights.enabled == q.weights.enabled &&
           (!p.weights.enabled || p.weights.every == q.weights.every) &&
           Access::configuration(a).noisy == Access::configuration(b).noisy &&
           Access::configuration(a).current == Access::configuration(b).current;
  }

  // Loads lane k from loop l (a padding lane loads the first loop, and stays dead).
  template <int N>
  static void load_lane(CaseLanes<N>& b, int k, ClosedLoop& l) {
    for (int i = 0; i < layout::size; ++i) b.s[i].set(k, Access::state(l).state(i));
    pack(b.tau_prev, k, Access::state(l).tau_prev);
    internal::LawConstantsT<double> c = Access::builtin(l)->law_constants();
    internal::visit_law_constants([&](const char*, auto& dst, auto& src) { pack(dst, k, src); },
                                  b.law, c);
    PlantConstantsT<double> p = l.vehicle().constants();
    internal::visit_plant_constants([&](const char*, auto& dst, auto& src) { pack(dst, k, src); },
                                    b.plant, p);
    b.leak.set(k, Access::builtin(l)->input_weight_leak());
    b.cos_theta_start.set(k, Access::state(l).cos_theta_start);
    b.input_weights_norm2.set(k, Access::state(l).input_weights_norm2);
    StageSignals s0 = Access::state(l).signals;
    internal::visit_stage_signals([&](const char*, auto& dst, auto& src) { pack(dst, k, src); },
                                  b.sig, s0);
    load_time_parameters(b.funnel, b.disturbance, k, l);
  }

  // Lane k of the parameters of the signals of time (funnel, disturbance) from loop l.
  template <typename FunnelLanes, typename DisturbanceLanes>
  static void load_time_parameters(FunnelLanes& funnel, DisturbanceLanes& disturbance, int k,
                                   const ClosedLoop& l) {
    auto pack_lane = [k](const char*, auto& dst, const auto& src) { pack(dst, k, src); };
    internal::visit_funnel_parameters(pack_lane, funnel, Access::funnel(l).parameters());
    internal::visit_disturbance_parameters(pack_lane, disturbance,
                                           Access::environment(l).parameters());
  }

  template <int N>
  static void unpack_state(const CaseLanes<N>& b, int k, StateVector& out) {
    for (int i = 0; i < layout::size; ++i) out(i) = b.s[i][k];
  }
  template <int N>
  static void unpack_signals(const CaseLanes<N>& b, int k, StageSignals& out) {
    internal::visit_stage_signals([&](const char*, auto& dst, auto& src) { unpack(dst, src, k); },
                                  out, b.sig);
  }

  // Lane k stops: its loop takes the batch's state, time and step (its status is set).
  template <int N>
  static void retire(CaseLanes<N>& b, int k, bool state_unpacked = false) {
    ClosedLoop& l = *b.loops[k];
    if (!state_unpacked) unpack_state(b, k, Access::state(l).state);
    unpack(Access::state(l).tau_prev, b.tau_prev, k);
    unpack(Access::state(l).tau_stage1, b.tau_stage1, k);
    Access::state(l).input_weights_norm2 = b.input_weights_norm2[k];
    Access::state(l).cos_theta_start = b.cos_theta_start[k];
    unpack_signals(b, k, Access::state(l).signals);
    Access::state(l).step = b.step;
    Access::state(l).time = b.time;
    Access::state(l).time_signals_at = std::numeric_limits<double>::quiet_NaN();
    b.alive[k] = false;
  }

  template <int N>
  static bool any_alive(const CaseLanes<N>& b) {
    for (int k = 0; k < b.count; ++k)
      if (b.alive[k]) return true;
    return false;
  }

  // One evaluation of the closed loop at (t, s) for every lane: ClosedLoop::stage() in lanes.
  template <int N, int Target>
  AUVFUNNEL_ALWAYS_INLINE static void stage_body(CaseLanes<N>& b, int index, double t,
                                                 const RealN<N>* s, RealN<N>* ds,
                                                 const internal::StageWeightsT<RealN<N>>* view,
                                                 RealN<N>* input_signal, RealN<N>* x) {
    using R = RealN<N>;
    using MaskR = MaskN<N>;
    internal::StageSignalsT<R>& sig = b.sig;
    {
      const MaskR finite = kernels::all_finite<R, Target>(s, layout::W);
      for (int k = 0; k < b.count; ++k)
        if (b.alive[k] && !lane(finite, k)) {
          Access::fail_nonfinite_stage(*b.loops[k], index, t);
          retire(b, k);
        }
    }
    AttitudeT<R> attitude;
    KinematicsT<R> kin;
    MaskR crossed = R(0.0) < R(0.0);
    // (stage 1 starts the step: no crossing yet, its cos(theta) is the step's start)
    const MaskR singular = generic::plant_attitude(
        s + layout::q, index == 1 ? R(0.0) : b.cos_theta_start, attitude, kin, crossed);
    if (index == 1) b.cos_theta_start = attitude.cos_theta;
    for (int k = 0; k < b.count; ++k)
      if (b.alive[k] && lane(singular, k)) {
        Access::fail_singular(*b.loops[k], t, s[layout::q + 4][k], attitude.cos_theta[k],
                              lane(crossed, k));
        retire(b, k);
      }
    sig.t = R(t);
    if (!(b.time_signals_at == t)) {
      // The funnel and the disturbance in lanes; each lane's own trajectory (its kind may
      // differ per case), transposed through a table (whole-vector loads of its rows).
      generic::funnel_evaluate(b.funnel, t, sig.funnel);
      generic::disturbance<R>(b.disturbance, t, sig.disturbance);
      alignas(64) double table[18][N];
      int live = 0;
      while (live < b.count && !b.alive[live]) ++live;
      if (live < b.count) {
        DesiredState d, d_live;
        evaluate_trajectory((*b.loops[live]).scenario().trajectory, t, d_live);
        for (int k = 0; k < N; ++k) {
          // dead and padding lanes repeat the first live lane's values (never used)
          const bool own = k < b.count && b.alive[k] && k != live;
          if (own) evaluate_trajectory((*b.loops[k]).scenario().trajectory, t, d);
          const DesiredState& v = own ? d : d_live;
          for (int i = 0; i < 6; ++i) {
            table[i][k] = v.pose(i);
            table[6 + i][k] = v.velocity(i);
            table[12 + i][k] = v.acceleration(i);
          }
        }
      } else {
        std::memset(table, 0, sizeof table);
      }
      for (int i = 0; i < 6; ++i) {
        std::memcpy(&sig.desired.pose(i).v, table[i], sizeof(typename R::Vector));
        std::memcpy(&sig.desired.velocity(i).v, table[6 + i], sizeof(typename R::Vector));
        std::memcpy(&sig.desired.acceleration(i).v, table[12 + i], sizeof(typename R::Vector));
      }
      b.time_signals_at = t;
    }
    MaskR inside[6];
    const KinematicsT<R>* law_kin = &kin;
    KinematicsT<R> kin_measured;
    if (b.noisy) {
      for (int i = 0; i < 6; ++i) sig.q_measured(i) = s[layout::q + i];
      for (int k = 0; k < b.count; ++k) {
        if (!b.alive[k]) continue;
        const Vector6& noise = Access::environment(*b.loops[k]).measurement_noise();
        for (int i = 0; i < 6; ++i) sig.q_measured(i).set(k, s[layout::q + i][k] + noise(i));
      }
      AttitudeT<R> measured;
      generic::attitude_set(sig.q_measured.data() + 3, measured);
      const MaskR singular_measured = generic::kinematics_set(measured, kin_measured);
      for (int k = 0; k < b.count; ++k)
        if (b.alive[k] && lane(singular_measured, k)) {
          Access::fail_singular_measured(*b.loops[k], t, measured.cos_theta[k]);
          retire(b, k);
        }
      law_kin = &kin_measured;
    } else {
      for (int i = 0; i < 6; ++i) sig.q_measured(i) = s[layout::q + i];
    }
    if (b.flags.kind == ControllerKind::pd)
      generic::evaluate_pd_law(b.law, s, *law_kin, b.plant, sig, ds, view != nullptr, input_signal,
                               x, inside);
    else
      generic::evaluate_funnel_law<R, Target>(b.law, b.flags, s, *law_kin, b.tau_prev, b.plant, sig,
                                              ds, view, input_signal, x, inside);
    for (int k = 0; k < b.count; ++k) {
      if (!b.alive[k]) continue;
      bool breached = false;
      for (int i = 0; i < 6; ++i) breached = breached || !lane(inside[i], k);
      breached = breached && b.enforced;
      if (index == 1 || breached) {
        double e[6], lower[6], upper[6];
        for (int i = 0; i < 6; ++i) {
          e[i] = sig.e(i)[k];
          lower[i] = sig.funnel.lower(i)[k];
          upper[i] = sig.funnel.upper(i)[k];
        }
        Access::track_margins(*b.loops[k], t, e, lower, upper);
      }
      if (breached) {
        unpack_signals(b, k, b.lane_signals);
        b.lane_signals.breach_axis = -1;
        for (int i = 0; i < 6; ++i)
          if (!lane(inside[i], k)) {
            b.lane_signals.breach_axis = i;
            break;
          }
        Access::fail_breach(*b.loops[k], t, b.lane_signals);
        retire(b, k);
      }
    }
    Vector3T<R> current;
    if (b.current) {
      for (int i = 0; i < 3; ++i) current(i) = R(0.0);
      for (int k = 0; k < b.count; ++k)
        if (b.alive[k]) pack(current, k, Access::environment(*b.loops[k]).current());
    }
    Span<R> q_dot{ds + layout::q}, nu_dot{ds + layout::nu};
    generic::plant_derivative(b.plant, attitude, kin, ConstSpan<R>{s + layout::nu},
                              b.current ? &current : nullptr, sig.tau_applied, sig.disturbance,
                              q_dot, nu_dot);
    if (index == 1) {
      const MaskR derivative_finite =
          kernels::all_finite<R, Target>(ds, layout::V) &&
          kernels::all_finite<R, Target>(ds + layout::F, layout::size - layout::F) &&
          (view ? kernels::all_finite<R, Target>(input_signal, 6)
                : kernels::all_finite<R, Target>(ds + layout::V, layout::F - layout::V)) &&
          kernels::all_finite<R, Target>(sig.tau.data(), 6);
      for (int k = 0; k < b.count; ++k)
        if (b.alive[k] && !lane(derivative_finite, k)) {
          Access::fail_diverged(*b.loops[k], t,
                                "the control law or the closed-loop derivative is not finite",
                                " (overflowing gains or weights?)");
          retire(b, k);
        }
      b.tau_stage1 = sig.tau;
      if (b.record_now || b.weights_now) {
        // every lane's state in one pass over the lanes' vectors
        for (int i = 0; i < layout::size; ++i) {
          alignas(64) double entry[N];
          std::memcpy(entry, &s[i].v, sizeof(typename R::Vector));
          for (int k = 0; k < N; ++k) b.lane_states[k](i) = entry[k];
        }
        for (int k = 0; k < b.count; ++k) {
          if (!b.alive[k]) continue;
          ClosedLoop& l = *b.loops[k];
          if (b.record_now) {
            unpack_signals(b, k, b.lane_signals);
            if (!Access::record(l, b.lane_states[k], b.lane_signals)) {
              Access::fail_diverged(l, t, "a recorded signal is not finite", "");
              retire(b, k);
              continue;
            }
          }
          if (b.weights_now) Access::record_weights(l, b.lane_states[k], t);
        }
      }
    }
  }

  // One out-of-line copy of the stage per target (the RK4 step calls it five times: inlining
  // it there would multiply the code and the build time, for a call's worth of time).
  using View4 = internal::StageWeightsT<RealN<4>>;
  using View8 = internal::StageWeightsT<RealN<8>>;
  static void stage_portable(CaseLanes<4>& b, int index, double t, const RealN<4>* s, RealN<4>* ds,
                             const View4* view, RealN<4>* input_signal, RealN<4>* x);
  static void stage_avx2(CaseLanes<4>& b, int index, double t, const RealN<4>* s, RealN<4>* ds,
                         const View4* view, RealN<4>* input_signal, RealN<4>* x);
  static void stage_avx512(CaseLanes<8>& b, int index, double t, const RealN<8>* s, RealN<8>* ds,
                           const View8* view, RealN<8>* input_signal, RealN<8>* x);
  template <int N, int Target>
  AUVFUNNEL_ALWAYS_INLINE static void stage(CaseLanes<N>& b, int index, double t, const RealN<N>* s,
                                            RealN<N>* ds,
                                            const internal::StageWeightsT<RealN<N>>* view,
                                            RealN<N>* input_signal, RealN<N>* x) {
    if constexpr (N == 8)
      stage_avx512(b, index, t, s, ds, view, input_signal, x);
    else if constexpr (Target == 1)
      stage_avx2(b, index, t, s, ds, view, input_signal, x);
    else
      stage_portable(b, index, t, s, ds, view, input_signal, x);
  }

  // tmp = s + a k on every block but V_hat (advanced in its stage form).
  template <int N, int Target>
  AUVFUNNEL_ALWAYS_INLINE static void stage_state(CaseLanes<N>& b, const RealN<N>* k, double a) {
    using R = RealN<N>;
    kernels::stage_state<R, Target>(b.tmp, b.s, k, R(a), layout::V);
    kernels::stage_state<R, Target>(b.tmp + layout::F, b.s + layout::F, k + layout::F, R(a),
                                    layout::size - layout::F);
  }

  // ClosedLoop::rk4_step_closed_loop() in lanes.
  template <int N, int Target>
  AUVFUNNEL_ALWAYS_INLINE static void rk4_step(CaseLanes<N>& b, double t, double t_next) {
    using R = RealN<N>;
    const double h = t_next - t, half = 0.5 * h;
    const R lambda = b.leak;
    const double t_half = t + half;
    internal::StageWeightsT<R> view;
    view.V = b.s + layout::V;
    R signal[4][6];
    stage<N, Target>(b, 1, t, b.s, b.k1, &view, signal[0], b.x[0]);
    stage_state<N, Target>(b, b.k1, half);
    const R a2 = 1.0 - half * lambda;
    R g21[6], g31[6], g32[6], g41[6], g42[6], g43[6];
    for (int i = 0; i < 6; ++i) g21[i] = half * signal[0][i];
    view.alpha = a2;
    view.terms = 1;
    view.x[0] = b.x[0];
    view.g[0] = g21;
    stage<N, Target>(b, 2, t_half, b.tmp, b.k2, &view, signal[1], b.x[1]);
    stage_state<N, Target>(b, b.k2, half);
    const R a3 = 1.0 - half * lambda * a2;
    for (int i = 0; i < 6; ++i) {
      g31[i] = -half * lambda * g21[i];
      g32[i] = half * signal[1][i];
    }
    view.alpha = a3;
    view.terms = 2;
    view.x[1] = b.x[1];
    view.g[0] = g31;
    view.g[1] = g32;
    stage<N, Target>(b, 3, t_half, b.tmp, b.k3, &view, signal[2], b.x[2]);
    stage_state<N, Target>(b, b.k3, h);
    const R a4 = 1.0 - h * lambda * a3;
    for (int i = 0; i < 6; ++i) {
      g41[i] = -h * lambda * g31[i];
      g42[i] = -h * lambda * g32[i];
      g43[i] = h * signal[2][i];
    }
    view.alpha = a4;
    view.terms = 3;
    view.x[2] = b.x[2];
    view.g[0] = g41;
    view.g[1] = g42;
    view.g[2] = g43;
    stage<N, Target>(b, 4, t_next, b.tmp, b.k4, &view, signal[3], b.x[3]);
    const double sixth = h / 6.0;
    kernels::combine<R, Target>(b.s, b.k1, b.k2, b.k3, b.k4, R(sixth), layout::V);
    kernels::combine<R, Target>(b.s + layout::F, b.k1 + layout::F, b.k2 + layout::F,
                                b.k3 + layout::F, b.k4 + layout::F, R(sixth),
                                layout::size - layout::F);
    const R alpha = 1.0 - sixth * lambda * (1.0 + 2.0 * a2 + 2.0 * a3 + a4);
    R c1[6], c2[6], c3[6], c4[6];
    for (int i = 0; i < 6; ++i) {
      c1[i] = sixth * (signal[0][i] - lambda * (2.0 * g21[i] + 2.0 * g31[i] + g41[i]));
      c2[i] = sixth * (2.0 * signal[1][i] - lambda * (2.0 * g32[i] + g42[i]));
      c3[i] = sixth * (2.0 * signal[2][i] - lambda * g43[i]);
      c4[i] = sixth * signal[3][i];
    }
    const R* x_terms[4] = {b.x[0], b.x[1], b.x[2], b.x[3]};
    const R* c_terms[4] = {c1, c2, c3, c4};
    b.input_weights_norm2 =
        kernels::rank4_update<R, Target>(b.s + layout::V, alpha, x_terms, c_terms);
  }

  // ClosedLoop::check_state() in lanes: a fast test with a margin, the loop's own exact test
  // where a lane is near a limit (so the outcome is the single run's, whatever the order of
  // the sums).
  template <int N>
  AUVFUNNEL_ALWAYS_INLINE static void check_state(CaseLanes<N>& b) {
    using R = RealN<N>;
    R w2 = R(0.0), f2 = R(0.0), rest2 = R(0.0), rate = R(0.0);
    for (int i = layout::W; i < layout::V; ++i) w2 += b.s[i] * b.s[i];
    for (int i = layout::F; i < layout::p_hat; ++i) f2 += b.s[i] * b.s[i];
    for (int i = 0; i < layout::W; ++i) rest2 += b.s[i] * b.s[i];
    for (int i = layout::p_hat; i < layout::size; ++i) rest2 += b.s[i] * b.s[i];
    for (int i = 0; i < 6; ++i) {
      const R r = vabs(R(b.s[layout::l2 + i] / b.law.k_o));
      rate = select(rate < r, r, rate);  // (NaN: caught by rest2)
    }
    for (int k = 0; k < b.count; ++k) {
      if (!b.alive[k]) continue;
      ClosedLoop& l = *b.loops[k];
      const double v2 = b.input_weights_norm2[k];
      const double bound2 =
          l.scenario().monitors.max_weight_norm * l.scenario().monitors.max_weight_norm;
      const double safe = bound2 * (1.0 - 1e-9);
      if (rest2[k] < 1e300 && w2[k] <= safe && f2[k] <= safe && v2 <= bound2 &&
          rate[k] <= l.scenario().monitors.max_observer_rate)
        continue;
      unpack_state(b, k, Access::state(l).state);
      Access::state(l).input_weights_norm2 = v2;
      if (!Access::check_state(l, b.time)) retire(b, k, true);
    }
  }

  // ClosedLoop::run() in lanes.
  template <int N, int Target>
  AUVFUNNEL_ALWAYS_INLINE static void run_lanes(CaseLanes<N>& b) {
    ClosedLoop& first = *b.loops[0];
    const double h = first.scenario().dt;
    const int every = first.scenario().record_every;
    const long total = Access::configuration(first).total_steps;
    const bool weights = first.scenario().weights.enabled;
    const int weights_every = first.scenario().weights.every;
    while (any_alive(b)) {
      if (b.step >= total) {
        b.record_now = true;
        b.weights_now = weights;
        stage<N, Target>(b, 1, b.time, b.s, b.k1, nullptr, nullptr, b.sig.x_hat.data());
        for (int k = 0; k < b.count; ++k)
          if (b.alive[k]) {
            Access::finish(*b.loops[k], Status::finished, b.time, -1, 0.0, "finished");
            retire(b, k);
          }
        break;
      }
      if (b.noisy || b.current)
        for (int k = 0; k < b.count; ++k)
          if (b.alive[k]) Access::environment(*b.loops[k]).advance(h);
      b.record_now = b.step % every == 0;
      b.weights_now = weights && b.step % weights_every == 0;
      const double t_next = double(b.step + 1) * h;
      rk4_step<N, Target>(b, b.time, t_next);
      b.tau_prev = b.tau_stage1;
      ++b.step;
      b.time = t_next;
      check_state(b);
    }
  }

  static void run_portable(CaseLanes<4>& b);
  static void run_avx2(CaseLanes<4>& b);
  static void run_avx512(CaseLanes<8>& b);

  template <int N>
  static std::unique_ptr<CaseLanes<N>> prepare(const std::vector<ClosedLoop*>& loops) {
    auto lanes = std::make_unique<CaseLanes<N>>();
    CaseLanes<N>& b = *lanes;
    b.count = int(loops.size());
    for (int k = 0; k < N; ++k) {
      ClosedLoop& l = *loops[k < b.count ? k : 0];
      b.loops[k] = k < b.count ? loops[k] : nullptr;
      b.alive[k] = k < b.count;
      load_lane(b, k, l);
    }
    b.flags = Access::builtin(*loops[0])->law_flags();
    b.enforced = Access::configuration(*loops[0]).enforces_funnel;
    b.noisy = Access::configuration(*loops[0]).noisy;
    b.current = Access::configuration(*loops[0]).current;
    b.tau_stage1 = b.tau_prev;
    return lanes;
  }

  template <int N>
  static void execute(CaseLanes<N>& b, SimdTarget target) {
    const auto start = std::chrono::steady_clock::now();
    if constexpr (N == 8) {
      run_avx512(b);
    } else {
      if (target == SimdTarget::avx2)
        run_avx2(b);
      else
        run_portable(b);
    }
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    for (int k = 0; k < b.count; ++k) Access::add_wall_time(*b.loops[k], elapsed / b.count);
  }

  // ---------------------------------------------------------------------------------------------
  // Externally driven digital loops (the Gymnasium vector env): one control period of
  // ClosedLoop::apply() per lane, the plant alone between two samples. The step mirrors
  // run_to_next_sample(), plant_step() and sample_step() operation for operation, each lane at
  // its own step index (episodes restart at different times). A lane that meets anything but a
  // plain period (a singular attitude, a failed check, a breach of an enforced funnel) leaves the
  // lanes, and its loop, untouched but for its environment's draws and signals' transformation
  // (both restored), runs the period alone. The breach of a funnel that is not enforced is only
  // noted (first_breach_time_ and the transformation of the breaching error), as by the loop.

  //! Whether l's next apply() can run in lanes: waiting at a sample, no thrusters or sensors, the
  //! period ends before the run does, and no record or weight sample falls inside it.
  static bool external_ready(const ClosedLoop& l) {
    if (!Access::state(l).waiting || !Access::configuration(l).digital ||
        Access::configuration(l).thrusters || Access::configuration(l).sensors ||
        Access::state(l).controller_state_changed ||
        Access::state(l).status.status != Status::running || Access::state(l).record_now ||
        Access::state(l).weights_now)
      return false;
    const long end = Access::state(l).step + Access::configuration(l).control_steps;
    if (end >= Access::configuration(l).total_steps) return false;
    const long every = l.scenario().record_every;
    if ((Access::state(l).step / every + 1) * every < end) return false;
    if (l.scenario().weights.enabled) {
      const long w = l.scenario().weights.every;
      if ((Access::state(l).step / w + 1) * w < end) return false;
    }
    return true;
  }

  static bool external_compatible(const ClosedLoop& a, const ClosedLoop& b) {
    return a.scenario().dt == b.scenario().dt &&
           Access::configuration(a).control_steps == Access::configuration(b).control_steps &&
           Access::configuration(a).noisy == Access::configuration(b).noisy &&
           Access::configuration(a).current == Access::configuration(b).current;
  }

  template <int N>
  struct alignas(64) PlantLanes {
    using R = RealN<N>;
    ClosedLoop* loops[N] = {};
    Vector6 tau[N];
    int count = 0;
    bool alive[N] = {};
    R x[12], k1[12], k2[12], k3[12], k4[12], tmp[12];
    Vector6T<R> tau_applied, disturbance, disturbance_half, disturbance_next, q_measured, e;
    R min_margin[6];
    R step_index = R(0.0);  //!< double(step_) per lane
    PlantConstantsT<R> plant;
    typename CaseLanes<N>::FunnelLanes funnel;
    typename CaseLanes<N>::DisturbanceLanes disturbance_parameters;
    AttitudeT<R> attitude;  //!< step_attitude_ (of the present sample)
    KinematicsT<R> kinematics;
    FunnelStateT<R> funnel_state;
    DesiredState desired[N];  //!< q_d and its rates per lane at the latest sample
    bool noisy = false, current = false;
    bool enforced[N] = {};        //!< a breach ends the lane's run (else only noted)
    double first_breach_time[N];  //!< first_breach_time_ per lane
    //! the environments at the period's start (noise or current), restored for a lane that
    //! runs its period alone (copies: no validation, no allocation)
    std::optional<Environment> saved[N];
    TransformState saved_transform[N];  //!< the loops' signals_.transform at the start
    int saved_breach_axis[N] = {};      //!< and signals_.breach_axis
  };

  template <int N>
  static void load_plant_lane(PlantLanes<N>& b, int k, ClosedLoop& l, const Vector6& tau) {
    for (int i = 0; i < 12; ++i) b.x[i].set(k, Access::state(l).state(i));
    pack(b.tau_applied, k, l.vehicle().saturate(tau));
    pack(b.disturbance, k, Access::state(l).signals.disturbance);
    for (int i = 0; i < 6; ++i) b.min_margin[i].set(k, Access::state(l).min_margin(i));
    b.enforced[k] = Access::configuration(l).enforces_funnel;
    b.first_breach_time[k] = Access::state(l).first_breach_time;
    b.step_index.set(k, double(Access::state(l).step));
    PlantConstantsT<double> p = l.vehicle().constants();
    internal::visit_plant_constants([&](const char*, auto& dst, auto& src) { pack(dst, k, src); },
                                    b.plant, p);
    load_time_parameters(b.funnel, b.disturbance_parameters, k, l);
  }

  // The plant's derivative at one RK4 stage (the lambda of plant_step).
  template <int N>
  AUVFUNNEL_ALWAYS_INLINE static void plant_derivative(
      PlantLanes<N>& b, const AttitudeT<RealN<N>>& a, const KinematicsT<RealN<N>>& kin,
      const RealN<N>* xs, const Vector6T<RealN<N>>& d, const Vector3T<RealN<N>>& current,
      RealN<N>* dx) {
    using R = RealN<N>;
    Span<R> q_dot{dx}, nu_dot{dx + 6};
    generic::plant_derivative(b.plant, a, kin, ConstSpan<R>{xs + 6}, b.current ? &current : nullptr,
                              b.tau_applied, d, q_dot, nu_dot);
  }

  // Stage 2..4: the attitude of the stage state; a singular or crossed lane leaves.
  template <int N>
  AUVFUNNEL_ALWAYS_INLINE static void plant_stage(PlantLanes<N>& b, const RealN<N>& cos_start,
                                                  const RealN<N>* xs, const Vector6T<RealN<N>>& d,
                                                  const Vector3T<RealN<N>>& current, RealN<N>* dx) {
    using R = RealN<N>;
    AttitudeT<R> a;
    KinematicsT<R> kin;
    MaskN<N> crossed = R(0.0) < R(0.0);
    const MaskN<N> singular = generic::plant_attitude(xs, cos_start, a, kin, crossed);
    for (int k = 0; k < b.count; ++k)
      if (lane(singular, k)) b.alive[k] = false;
    plant_derivative(b, a, kin, xs, d, current, dx);
  }

  //! The plant's derivative at each RK4 stage of one plant step in lanes (the f of
  //! internal::rk4_step). A functor inlined into each target's step, not a lambda: GCC compiles
  //! a lambda's body for the default target, outside the AVX2/AVX-512 function it sits in.
  template <int N>
  struct PlantStages {
    PlantLanes<N>& b;
    const RealN<N>& cos_start;
    const Vector3T<RealN<N>>& current;
    template <typename State>
    AUVFUNNEL_ALWAYS_INLINE bool operator()(int index, const RealN<N>&, const State& xs,
                                            State& dx) const {
      if (index == 1)
        plant_derivative(b, b.attitude, b.kinematics, xs, b.disturbance, current, dx);
      else
        plant_stage(b, cos_start, xs, index == 4 ? b.disturbance_next : b.disturbance_half, current,
                    dx);
      return true;
    }
  };

  //! The state updates of internal::rk4_step on the lanes' arrays (the lanes' kernels).
  template <int Target>
  struct LaneRk4Ops {
    template <typename R, int M>
    AUVFUNNEL_ALWAYS_INLINE static void stage(R (&tmp)[M], const R (&s)[M], const R (&k)[M],
                                              const R& a) {
      kernels::stage_state<R, Target>(tmp, s, k, a, M);
    }
    template <typename R, int M>
    AUVFUNNEL_ALWAYS_INLINE static void combine(R (&s)[M], const R (&k1)[M], const R (&k2)[M],
                                                const R (&k3)[M], const R (&k4)[M],
                                                const R& sixth) {
      kernels::combine<R, Target>(s, k1, k2, k3, k4, sixth, M);
    }
  };

  template <int N, int Target>
  AUVFUNNEL_ALWAYS_INLINE static void run_plant_lanes(PlantLanes<N>& b) {
    using R = RealN<N>;
    const ClosedLoop& first = *b.loops[0];
    const double dt = first.scenario().dt;
    const long steps = Access::configuration(first).control_steps;
    Vector3T<R> current;
    for (int i = 0; i < 3; ++i) current(i) = R(0.0);
    for (long j = 0; j < steps; ++j) {
      // plant_step(false) at t = double(step_) h: RK4 from t to t_next under the held tau_s
      const R t = b.step_index * R(dt);
      const R next_index = b.step_index + R(1.0);
      const R t_next = next_index * R(dt);
      const R t_half = t + R(0.5 * dt);
      generic::disturbance<R>(b.disturbance_parameters, t_half, b.disturbance_half);
      generic::disturbance<R>(b.disturbance_parameters, t_next, b.disturbance_next);
      if (b.current)
        for (int k = 0; k < b.count; ++k)
          if (b.alive[k]) pack(current, k, Access::environment(*b.loops[k]).current());
      const R cos_start = b.attitude.cos_theta;
      // The stages never fail here: a singular or crossed lane leaves the lanes (alive false).
      const PlantStages<N> f{b, cos_start, current};
      int failed_stage = 0;
      internal::rk4_step<LaneRk4Ops<Target>>(f, t, t_next, b.x, b.k1, b.k2, b.k3, b.k4, b.tmp,
                                             failed_stage);
      b.step_index = next_index;
      // check_state(): a finite plant state (a sum far from overflow is finite in any order)
      R norm2 = R(0.0);
      for (int i = 0; i < 12; ++i) norm2 += b.x[i] * b.x[i];
      const MaskN<N> finite = norm2 < R(1e300);
      for (int k = 0; k < b.count; ++k)
        if (!lane(finite, k)) b.alive[k] = false;
      if (b.noisy || b.current)
        for (int k = 0; k < b.count; ++k)
          if (b.alive[k]) Access::environment(*b.loops[k]).advance(dt);
      // sample_step() at t_next
      generic::attitude_set(b.x + 3, b.attitude);
      const MaskN<N> singular = generic::kinematics_set(b.attitude, b.kinematics);
      for (int k = 0; k < b.count; ++k)
        if (lane(singular, k)) b.alive[k] = false;
      b.disturbance = b.disturbance_next;
      for (int i = 0; i < 6; ++i) b.q_measured(i) = b.x[i];
      alignas(64) double pose[6][N];
      for (int k = 0; k < N; ++k) {
        if (k < b.count && b.alive[k]) {
          ClosedLoop& l = *b.loops[k];
          DesiredState& d = b.desired[k];  // kept: the last one is the sample's q_d
          evaluate_trajectory(l.scenario().trajectory, t_next[k], d);
          for (int i = 0; i < 6; ++i) pose[i][k] = d.pose(i);
          if (b.noisy) {
            const Vector6& noise = Access::environment(l).measurement_noise();
            for (int i = 0; i < 6; ++i) b.q_measured(i).set(k, b.x[i][k] + noise(i));
          }
        } else {
          for (int i = 0; i < 6; ++i) pose[i][k] = 0.0;
        }
      }
      generic::funnel_evaluate(b.funnel, t_next, b.funnel_state);
      // The history of measured poses: only the last delay + 1 steps of the period can ever be
      // read (at this sample or later), so only those are written.
      for (int k = 0; k < b.count; ++k) {
        ClosedLoop& l = *b.loops[k];
        if (!b.alive[k] || j < steps - 1 - Access::configuration(l).delay_steps) continue;
        const long n = long(b.step_index[k]);
        const std::size_t slot = std::size_t(n % (Access::configuration(l).delay_steps + 1));
        for (int i = 0; i < 6; ++i) {
          Access::state(l).history_q[slot](i) = b.q_measured(i)[k];
          Access::state(l).history_nu[slot](i) = b.x[6 + i][k];
        }
      }
      // track_margins(): a breach of an enforced funnel leaves the lanes
      MaskN<N> breached_any = R(0.0) < R(0.0);
      for (int i = 0; i < 6; ++i) {
        R p;
        std::memcpy(&p.v, pose[i], sizeof(typename R::Vector));
        b.e(i) = b.q_measured(i) - p;
        const R upper = b.funnel_state.upper(i), lower = b.funnel_state.lower(i);
        const R width = upper - lower;
        const R to_upper = upper - b.e(i), to_lower = b.e(i) - lower;
        const R margin = select(to_lower < to_upper, to_lower, to_upper) / width;
        b.min_margin[i] = select(margin < b.min_margin[i], margin, b.min_margin[i]);
        breached_any = breached_any || margin <= R(0.0);
      }
      for (int k = 0; k < b.count; ++k) {
        if (!b.alive[k] || !lane(breached_any, k)) continue;
        if (b.enforced[k]) {
          b.alive[k] = false;
          continue;
        }
        // not enforced: noted, and the transformation of the breaching error evaluated into
        // the loop's signals (sample_step(); restored if the lane leaves)
        if (b.first_breach_time[k] < 0.0) b.first_breach_time[k] = t_next[k];
        ClosedLoop& l = *b.loops[k];
        StageSignals& sig = Access::state(l).signals;
        unpack(sig.e, b.e, k);
        internal::visit_funnel_state(
            [&](const char*, auto& dst, auto& src) { unpack(dst, src, k); }, sig.funnel,
            b.funnel_state);
        sig.breach_axis = ErrorTransform::evaluate(sig.e, sig.funnel, sig.transform);
      }
    }
  }

  static void plant_portable(PlantLanes<4>& b);
  static void plant_avx2(PlantLanes<4>& b);
  static void plant_avx512(PlantLanes<8>& b);

  // A lane's loop takes the end of its period (what run_to_next_sample() leaves at a sample).
  template <int N>
  static void finish_plant_lane(PlantLanes<N>& b, int k, double wall_share) {
    ClosedLoop& l = *b.loops[k];
    for (int i = 0; i < 12; ++i) Access::state(l).state(i) = b.x[i][k];
    Access::state(l).step = long(b.step_index[k]);
    Access::state(l).time = double(Access::state(l).step) * l.scenario().dt;
    Access::state(l).tau_command = b.tau[k];
    Access::state(l).tau_prev = b.tau[k];
    unpack(Access::state(l).tau_applied_held, b.tau_applied, k);
    unpack(Access::state(l).disturbance_next, b.disturbance_next, k);
    Access::state(l).disturbance_next_at = Access::state(l).time;
    for (int i = 0; i < 6; ++i) Access::state(l).min_margin(i) = b.min_margin[i][k];
    Access::state(l).first_breach_time = b.first_breach_time[k];
    StageSignals& sig = Access::state(l).signals;
    sig.t = Access::state(l).time;
    sig.desired = b.desired[k];
    internal::visit_funnel_state([&](const char*, auto& dst, auto& src) { unpack(dst, src, k); },
                                 sig.funnel, b.funnel_state);
    sig.disturbance = Access::state(l).disturbance_next;
    unpack(sig.q_measured, b.q_measured, k);
    unpack(sig.e, b.e, k);
    Access::state(l).step_attitude.set(Access::state(l).state.head<6>());
    Access::state(l).step_kinematics.set(Access::state(l).step_attitude);
    Access::state(l).record_now = Access::state(l).step % l.scenario().record_every == 0;
    Access::state(l).weights_now =
        l.scenario().weights.enabled && Access::state(l).step % l.scenario().weights.every == 0;
    Access::build_measurement(l, Access::state(l).time);
    Access::state(l).waiting = true;
    Access::add_wall_time(l, wall_share);
  }

  template <int N>
  static void apply_plant_lanes(ClosedLoop* const* loops, const Vector6* commands, int count,
                                Status* status, SimdTarget target) {
    PlantLanes<N> b;
    b.count = count;
    b.noisy = Access::configuration(*loops[0]).noisy;
    b.current = Access::configuration(*loops[0]).current;
    for (int k = 0; k < N; ++k) {
      const int from = k < count ? k : 0;  // padding lanes repeat the first loop, dead
      b.loops[k] = k < count ? loops[k] : nullptr;
      b.alive[k] = k < count;
      b.tau[k] = commands[from];
      load_plant_lane(b, k, *loops[from], commands[from]);
      if (k < count && (b.noisy || b.current)) b.saved[k].emplace(Access::environment(*loops[k]));
      if (k < count && !b.enforced[k]) {
        b.saved_transform[k] = Access::state(*loops[k]).signals.transform;
        b.saved_breach_axis[k] = Access::state(*loops[k]).signals.breach_axis;
      }
    }
    generic::attitude_set(b.x + 3, b.attitude);
    generic::kinematics_set(b.attitude, b.kinematics);
    const auto start = std::chrono::steady_clock::now();
    if constexpr (N == 8) {
      plant_avx512(b);
    } else {
      if (target == SimdTarget::avx2)
        plant_avx2(b);
      else
        plant_portable(b);
    }
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    for (int k = 0; k < count; ++k) {
      if (b.alive[k]) {
        finish_plant_lane(b, k, elapsed / count);
        status[k] = Status::running;
      } else {
        if (b.noisy || b.current) Access::environment(*loops[k]) = *b.saved[k];
        if (!b.enforced[k]) {
          Access::state(*loops[k]).signals.transform = b.saved_transform[k];
          Access::state(*loops[k]).signals.breach_axis = b.saved_breach_axis[k];
        }
        status[k] = loops[k]->apply(commands[k]);
      }
    }
  }

  static void check(const std::vector<ClosedLoop*>& loops, int width) {
    if (loops.empty() || int(loops.size()) > width)
      detail::fail("loops", "must hold 1 to " + std::to_string(width) + " loops (the lanes)",
                   double(loops.size()));
    for (std::size_t i = 0; i < loops.size(); ++i) {
      if (!loops[i]) detail::fail("loops[" + std::to_string(i) + "]", "must not be null", 0.0);
      const std::string why = refusal(*loops[i]);
      if (!why.empty())
        throw std::invalid_argument("loops[" + std::to_string(i) +
                                    "]: cannot run in a batch: " + why);
      if (!compatible(*loops[0], *loops[i]))
        throw std::invalid_argument("loops[" + std::to_string(i) +
                                    "]: not batch_compatible with loops[0] (controller kind and "
                                    "switches, dt, steps, recording, noise and current)");
      for (std::size_t j = 0; j < i; ++j)
        if (loops[j] == loops[i])
          detail::fail("loops[" + std::to_string(i) + "]",
                       "is the same loop as loops[" + std::to_string(j) + "]", double(i));
    }
  }
};

#if defined(__GNUC__) || defined(__clang__)
#define AUVFUNNEL_NOINLINE __attribute__((noinline))
#else
#define AUVFUNNEL_NOINLINE
#endif
AUVFUNNEL_NOINLINE void LaneBackend::stage_portable(CaseLanes<4>& b, int index, double t,
                                                    const RealN<4>* s, RealN<4>* ds,
                                                    const View4* view, RealN<4>* input_signal,
                                                    RealN<4>* x) {
  stage_body<4, 0>(b, index, t, s, ds, view, input_signal, x);
}
#if AUVFUNNEL_AVX2_KERNELS
AUVFUNNEL_NOINLINE AUVFUNNEL_AVX2 void LaneBackend::stage_avx2(CaseLanes<4>& b, int index, double t,
                                                               const RealN<4>* s, RealN<4>* ds,
                                                               const View4* view,
                                                               RealN<4>* input_signal,
                                                               RealN<4>* x) {
  stage_body<4, 1>(b, index, t, s, ds, view, input_signal, x);
}
AUVFUNNEL_NOINLINE __attribute__((target("avx512f,avx2"))) void LaneBackend::stage_avx512(
    CaseLanes<8>& b, int index, double t, const RealN<8>* s, RealN<8>* ds, const View8* view,
    RealN<8>* input_signal, RealN<8>* x) {
  stage_body<8, 1>(b, index, t, s, ds, view, input_signal, x);
}
#else
void LaneBackend::stage_avx2(CaseLanes<4>& b, int index, double t, const RealN<4>* s, RealN<4>* ds,
                             const View4* view, RealN<4>* input_signal, RealN<4>* x) {
  stage_body<4, 0>(b, index, t, s, ds, view, input_signal, x);
}
void LaneBackend::stage_avx512(CaseLanes<8>& b, int index, double t, const RealN<8>* s,
                               RealN<8>* ds, const View8* view, RealN<8>* input_signal,
                               RealN<8>* x) {
  stage_body<8, 0>(b, index, t, s, ds, view, input_signal, x);
}
#endif

void LaneBackend::run_portable(CaseLanes<4>& b) { run_lanes<4, 0>(b); }
#if AUVFUNNEL_AVX2_KERNELS
AUVFUNNEL_AVX2 void LaneBackend::run_avx2(CaseLanes<4>& b) { run_lanes<4, 1>(b); }
__attribute__((target("avx512f,avx2"))) void LaneBackend::run_avx512(CaseLanes<8>& b) {
  run_lanes<8, 1>(b);
}
#else
void LaneBackend::run_avx2(CaseLanes<4>& b) { run_lanes<4, 0>(b); }
void LaneBackend::run_avx512(CaseLanes<8>& b) { run_lanes<8, 0>(b); }
#endif

AUVFUNNEL_NOINLINE void LaneBackend::plant_portable(PlantLanes<4>& b) { run_plant_lanes<4, 0>(b); }
#if AUVFUNNEL_AVX2_KERNELS
AUVFUNNEL_NOINLINE AUVFUNNEL_AVX2 void LaneBackend::plant_avx2(PlantLanes<4>& b) {
  run_plant_lanes<4, 1>(b);
}
AUVFUNNEL_NOINLINE __attribute__((target("avx512f,avx2"))) void LaneBackend::plant_avx512(
    PlantLanes<8>& b) {
  run_plant_lanes<8, 1>(b);
}
#else
void LaneBackend::plant_avx2(PlantLanes<4>& b) { run_plant_lanes<4, 0>(b); }
void LaneBackend::plant_avx512(PlantLanes<8>& b) { run_plant_lanes<8, 0>(b); }
#endif

bool apply_batch_ready(const ClosedLoop& loop) { return LaneBackend::external_ready(loop); }

bool apply_batch_compatible(const ClosedLoop& a, const ClosedLoop& b) {
  return LaneBackend::external_compatible(a, b);
}

void apply_batch(ClosedLoop* const* loops, const Vector6* commands, int count, Status* status,
                 SimdTarget target) {
  target = internal::resolve_batch_target(target);
  const int width = internal::lanes_of(target);
  if (count < 1 || count > width)
    detail::fail("count", "must be 1 to " + std::to_string(width) + " (the lanes)", count);
  for (int k = 0; k < count; ++k)
    if (!LaneBackend::external_ready(*loops[k]) ||
        !LaneBackend::external_compatible(*loops[0], *loops[k]))
      throw std::invalid_argument("apply_batch: loops[" + std::to_string(k) +
                                  "] is not apply_batch_ready or not compatible with loops[0]");
  for (int k = 1; k < count; ++k)
    for (int j = 0; j < k; ++j)
      if (loops[j] == loops[k])
        detail::fail("loops[" + std::to_string(k) + "]",
                     "is the same loop as loops[" + std::to_string(j) + "]", double(k));
  if (width == 8)
    LaneBackend::apply_plant_lanes<8>(loops, commands, count, status, target);
  else
    LaneBackend::apply_plant_lanes<4>(loops, commands, count, status, target);
}

std::string batch_refusal(const ClosedLoop& loop) { return LaneBackend::refusal(loop); }

struct ClosedLoopBatch::Impl {
  SimdTarget target = SimdTarget::portable;
  bool ran = false;
  std::unique_ptr<LaneBackend::CaseLanes<4>> four;
  std::unique_ptr<LaneBackend::CaseLanes<8>> eight;
};

ClosedLoopBatch::ClosedLoopBatch(const std::vector<ClosedLoop*>& loops, SimdTarget target)
    : impl_(std::make_unique<Impl>()) {
  BatchSettings settings;
  settings.target = target;
  settings.validate();
  impl_->target = internal::resolve_batch_target(target);
  LaneBackend::check(loops, internal::lanes_of(impl_->target));
  if (impl_->target == SimdTarget::avx512)
    impl_->eight = LaneBackend::prepare<8>(loops);
  else
    impl_->four = LaneBackend::prepare<4>(loops);
}

ClosedLoopBatch::~ClosedLoopBatch() = default;

int ClosedLoopBatch::lanes() const { return internal::lanes_of(impl_->target); }

void ClosedLoopBatch::run() {
  if (impl_->ran) return;
  impl_->ran = true;
  if (impl_->eight)
    LaneBackend::execute(*impl_->eight, impl_->target);
  else
    LaneBackend::execute(*impl_->four, impl_->target);
}

SimdTarget simd_target_from_int(int target) {
  switch (target) {
    case -1:
      return SimdTarget::automatic;
    case 0:
      return SimdTarget::portable;
    case 1:
      return SimdTarget::avx2;
    case 2:
      return SimdTarget::avx512;
  }
  detail::fail("target", "must be -1 (automatic), 0 (portable), 1 (avx2) or 2 (avx512)", target);
}

ClosedLoopBatch::ClosedLoopBatch(const std::vector<ClosedLoop*>& loops, int target)
    : ClosedLoopBatch(loops, simd_target_from_int(target)) {}

void apply_batch(ClosedLoop* const* loops, const Vector6* commands, int count, Status* status,
                 int target) {
  apply_batch(loops, commands, count, status, simd_target_from_int(target));
}

bool batch_compatible(const ClosedLoop& a, const ClosedLoop& b) {
  return batch_refusal(a).empty() && batch_refusal(b).empty() && LaneBackend::compatible(a, b);
}

void run_batch(const std::vector<ClosedLoop*>& loops, const BatchSettings& settings) {
  settings.validate();
  for (std::size_t i = 0; i < loops.size(); ++i) {
    if (!loops[i]) detail::fail("loops[" + std::to_string(i) + "]", "must not be null", 0.0);
    for (std::size_t j = 0; j < i; ++j)
      if (loops[j] == loops[i])
        detail::fail("loops[" + std::to_string(i) + "]",
                     "is the same loop as loops[" + std::to_string(j) + "] (one entry per run)",
                     double(i));
  }
  const SimdTarget target = internal::resolve_batch_target(settings.target);
  const std::size_t width = std::size_t(internal::lanes_of(target));
  // Work items: batches of compatible loops (in the order given) and single loops.
  std::vector<std::vector<ClosedLoop*>> items;
  {
    std::vector<std::vector<ClosedLoop*>> groups;
    for (ClosedLoop* l : loops) {
      if (!settings.batch || !batch_refusal(*l).empty()) {
        items.push_back({l});
        continue;
      }
      bool placed = false;
      for (auto& g : groups)
        if (LaneBackend::compatible(*g.front(), *l)) {
          g.push_back(l);
          placed = true;
          break;
        }
      if (!placed) groups.push_back({l});
    }
    for (auto& g : groups)
      for (std::size_t i = 0; i < g.size(); i += width)
        items.emplace_back(g.begin() + long(i), g.begin() + long(std::min(g.size(), i + width)));
  }
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= items.size()) return;
      try {
        if (items[i].size() == 1 && (!settings.batch || !batch_refusal(*items[i][0]).empty()))
          items[i][0]->run();
        else
          ClosedLoopBatch(items[i], target).run();
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
      }
    }
  };
  int threads = settings.threads > 0 ? settings.threads
                                     : int(std::max(1u, std::thread::hardware_concurrency()));
  threads =
      int(std::min<std::size_t>(std::size_t(threads), std::max<std::size_t>(1, items.size())));
  if (threads <= 1) {
    work();
  } else {
    std::vector<std::thread> pool;
    for (int i = 0; i < threads; ++i) pool.emplace_back(work);
    for (auto& t : pool) t.join();
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace auvfunnel
