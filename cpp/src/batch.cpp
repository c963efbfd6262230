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
#include <thread>

#include "controller_generic.hpp"
#include "environment_generic.hpp"
#include "funnel_generic.hpp"
#include "lane_kernels.hpp"
#include "scalar.hpp"
#include "vehicle_generic.hpp"

namespace auvfunnel {

namespace {
bool avx512_available() {
#if AUVFUNNEL_AVX2_KERNELS
  return __builtin_cpu_supports("avx512f");
#else
  return false;
#endif
}
//! The batched code chosen here: 2 AVX-512 (eight lanes), 1 AVX2 (four), 0 portable (four);
//! AUVFUNNEL_SIMD=portable or =avx2 caps it.
int chosen_target() {
  static const int chosen = [] {
    if (!simd::use_avx2()) return 0;
    const char* forced = std::getenv("AUVFUNNEL_SIMD");
    if (forced != nullptr && std::strcmp(forced, "avx2") == 0) return 1;
    return avx512_available() ? 2 : 1;
  }();
  return chosen;
}
int resolve_target(int target) {
  if (target < 0) return chosen_target();
  if (target == 2 && !avx512_available()) target = 1;
  if (target >= 1 && !input_layer::avx2_available()) target = 0;
  return target;
}
int lanes_of(int target) { return target == 2 ? 8 : 4; }
}  // namespace

int batch_lane_width() { return lanes_of(chosen_target()); }

const char* batch_simd_target() {
  const int t = chosen_target();
  return t == 2 ? "avx512" : t == 1 ? "avx2" : "portable";
}

void BatchSettings::validate() const {
  if (threads < 0) detail::fail("threads", "must be >= 0 (0: one per hardware thread)", threads);
  if (target < -1 || target > 2)
    detail::fail("target", "must be -1 (chosen at run time), 0 (portable), 1 (avx2) or 2 (avx512)",
                 target);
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

// Every numeric field of the generic structs, as pairs (for pack/unpack).
template <typename A, typename B, typename F>
void each_field(A& a, B& b, F&& f) {
  f(a.t, b.t);
  f(a.desired.pose, b.desired.pose);
  f(a.desired.velocity, b.desired.velocity);
  f(a.desired.acceleration, b.desired.acceleration);
  auto funnel = [&](auto& x, auto& y) {
    f(x.eta, y.eta);
    f(x.eta_dot, y.eta_dot);
    f(x.eta_ddot, y.eta_ddot);
    f(x.lower, y.lower);
    f(x.lower_dot, y.lower_dot);
    f(x.lower_ddot, y.lower_ddot);
    f(x.upper, y.upper);
    f(x.upper_dot, y.upper_dot);
    f(x.upper_ddot, y.upper_ddot);
  };
  funnel(a.funnel, b.funnel);
  f(a.q_measured, b.q_measured);
  f(a.e, b.e);
  f(a.transform.z, b.transform.z);
  f(a.transform.epsilon, b.transform.epsilon);
  f(a.transform.T, b.transform.T);
  f(a.transform.d_eps_d_upper, b.transform.d_eps_d_upper);
  f(a.transform.d_eps_d_lower, b.transform.d_eps_d_lower);
  f(a.transform.Psi, b.transform.Psi);
  f(a.kappa, b.kappa);
  f(a.epsilon_dot_hat, b.epsilon_dot_hat);
  f(a.filtered_error_hat, b.filtered_error_hat);
  f(a.nu_hat, b.nu_hat);
  f(a.x_hat, b.x_hat);
  f(a.actor.xi, b.actor.xi);
  f(a.actor.sigma, b.actor.sigma);
  f(a.actor.sigma_prime_diagonal, b.actor.sigma_prime_diagonal);
  f(a.actor.sigma_prime_xi, b.actor.sigma_prime_xi);
  f(a.actor.output, b.actor.output);
  f(a.critic.sigma_f, b.critic.sigma_f);
  f(a.critic.output, b.critic.output);
  f(a.reinforcement, b.reinforcement);
  f(a.rho, b.rho);
  f(a.H, b.H);
  f(a.hbar, b.hbar);
  f(a.tau, b.tau);
  f(a.tau_applied, b.tau_applied);
  f(a.disturbance, b.disturbance);
  f(a.epsilon_dot_true, b.epsilon_dot_true);
  f(a.observer_error, b.observer_error);
  f(a.critic_sum, b.critic_sum);
}

template <typename A, typename B, typename F>
void each_constant(A& a, B& b, F&& f) {
  f(a.lambda_epsilon, b.lambda_epsilon);
  f(a.k_p, b.k_p);
  f(a.c_r, b.c_r);
  f(a.q_gain, b.q_gain);
  f(a.theta, b.theta);
  f(a.p0, b.p0);
  f(a.k_robust, b.k_robust);
  f(a.input_scale, b.input_scale);
  f(a.k_o, b.k_o);
  f(a.inverse_k_o, b.inverse_k_o);
  f(a.lambda_1, b.lambda_1);
  f(a.gamma_w, b.gamma_w);
  f(a.w_leak, b.w_leak);
  f(a.gamma_v, b.gamma_v);
  f(a.v_leak, b.v_leak);
  f(a.linear_lower, b.linear_lower);
  f(a.linear_upper, b.linear_upper);
  f(a.constant_lower, b.constant_lower);
  f(a.constant_upper, b.constant_upper);
  f(a.gamma_f, b.gamma_f);
  f(a.f_leak, b.f_leak);
  f(a.pd_kp, b.pd_kp);
  f(a.pd_kd, b.pd_kd);
}

template <typename A, typename B, typename F>
void each_plant(A& a, B& b, F&& f) {
  f(a.inertia, b.inertia);
  f(a.inertia_inverse, b.inertia_inverse);
  f(a.linear_damping, b.linear_damping);
  f(a.quadratic_drag, b.quadratic_drag);
  f(a.tau_max, b.tau_max);
  f(a.moment_gravity, b.moment_gravity);
  f(a.weight_minus_buoyancy, b.weight_minus_buoyancy);
  f(a.saturation_ratio, b.saturation_ratio);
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

//! The batch and its step (a friend of ClosedLoop: it advances the loops' own members).
struct BatchAccess {
  template <int N>
  struct alignas(64) Lanes {
    using R = RealN<N>;
    ClosedLoop* loops[N] = {};
    int count = 0;
    bool alive[N] = {};
    R s[layout::size], k1[layout::size], k2[layout::size], k3[layout::size], k4[layout::size],
        tmp[layout::size];
    R x[4][kInputs];
    StageSignalsT<R> sig;
    Vector6T<R> tau_prev, tau_stage1;
    LawConstantsT<R> law;
    PlantConstantsT<R> plant;
    R leak = R(0.0);
    R cos_theta_start = R(1.0);
    R input_weights_norm2 = R(0.0);
    LawFlags flags;
    bool enforced = false, noisy = false, current = false, record_now = false, weights_now = false;
    double time_signals_at = std::numeric_limits<double>::quiet_NaN();
    long step = 0;
    double time = 0.0;
    //! Per-lane constants of the signals of time: the funnel and the disturbance.
    struct FunnelLanes {
      Vector6T<R> eta_0, eta_inf, a, alpha, beta;
    } funnel;
    struct DisturbanceLanes {
      Vector6T<R> disturbance_frequency, disturbance_phase, disturbance_amplitude;
    } disturbance;
    // per-lane scratch (recording, failure messages)
    StateVector lane_state, lane_states[N];
    StageSignals lane_signals;
  };

  static std::string refusal(const ClosedLoop& l) {
    if (!l.builtin_) return "a user controller (the batch runs the built-in laws)";
    if (l.digital_) return "the digital loop (control_period > 0)";
    if (l.thrusters_) return "a vehicle with thrusters";
    if (l.step_ != 0 || l.status_.status != Status::running) return "a loop already stepped";
    return "";
  }

  static bool compatible(const ClosedLoop& a, const ClosedLoop& b) {
    const Scenario &p = a.scenario_, &q = b.scenario_;
    return a.builtin_->law_flags() == b.builtin_->law_flags() && p.dt == q.dt &&
           a.total_steps_ == b.total_steps_ && p.record_every == q.record_every &&
           p.weights.enabled == q.weights.enabled &&
           (!p.weights.enabled || p.weights.every == q.weights.every) && a.noisy_ == b.noisy_ &&
           a.current_ == b.current_;
  }

  // Loads lane k from loop l (a padding lane loads the first loop, and stays dead).
  template <int N>
  static void load_lane(Lanes<N>& b, int k, ClosedLoop& l) {
    for (int i = 0; i < layout::size; ++i) b.s[i].set(k, l.state_(i));
    pack(b.tau_prev, k, l.tau_prev_);
    LawConstantsT<double> c = l.builtin_->law_constants();
    each_constant(b.law, c, [&](auto& dst, auto& src) { pack(dst, k, src); });
    PlantConstantsT<double> p = l.vehicle_.constants();
    each_plant(b.plant, p, [&](auto& dst, auto& src) { pack(dst, k, src); });
    b.leak.set(k, l.builtin_->input_weight_leak());
    b.cos_theta_start.set(k, l.cos_theta_start_);
    b.input_weights_norm2.set(k, l.input_weights_norm2_);
    StageSignals s0 = l.signals_;
    each_field(b.sig, s0, [&](auto& dst, auto& src) { pack(dst, k, src); });
    const FunnelParameters& f = l.funnel_.parameters();
    pack(b.funnel.eta_0, k, f.eta_0);
    pack(b.funnel.eta_inf, k, f.eta_inf);
    pack(b.funnel.a, k, f.a);
    pack(b.funnel.alpha, k, f.alpha);
    pack(b.funnel.beta, k, f.beta);
    const EnvironmentParameters& e = l.environment_.parameters();
    pack(b.disturbance.disturbance_frequency, k, e.disturbance_frequency);
    pack(b.disturbance.disturbance_phase, k, e.disturbance_phase);
    pack(b.disturbance.disturbance_amplitude, k, e.disturbance_amplitude);
  }

  template <int N>
  static void unpack_state(const Lanes<N>& b, int k, StateVector& out) {
    for (int i = 0; i < layout::size; ++i) out(i) = b.s[i][k];
  }
  template <int N>
  static void unpack_signals(const Lanes<N>& b, int k, StageSignals& out) {
    each_field(out, b.sig, [&](auto& dst, auto& src) { unpack(dst, src, k); });
  }

  // Lane k stops: its loop takes the batch's state, time and step (its status is set).
  template <int N>
  static void retire(Lanes<N>& b, int k, bool state_unpacked = false) {
    ClosedLoop& l = *b.loops[k];
    if (!state_unpacked) unpack_state(b, k, l.state_);
    unpack(l.tau_prev_, b.tau_prev, k);
    unpack(l.tau_stage1_, b.tau_stage1, k);
    l.input_weights_norm2_ = b.input_weights_norm2[k];
    l.cos_theta_start_ = b.cos_theta_start[k];
    unpack_signals(b, k, l.signals_);
    l.step_ = b.step;
    l.time_ = b.time;
    l.time_signals_at_ = std::numeric_limits<double>::quiet_NaN();
    b.alive[k] = false;
  }

  template <int N>
  static bool any_alive(const Lanes<N>& b) {
    for (int k = 0; k < b.count; ++k)
      if (b.alive[k]) return true;
    return false;
  }

  // One evaluation of the closed loop at (t, s) for every lane: ClosedLoop::stage() in lanes.
  template <int N, int Target>
  AUVFUNNEL_ALWAYS_INLINE static void stage_body(Lanes<N>& b, int index, double t,
                                                 const RealN<N>* s, RealN<N>* ds,
                                                 const generic::StageWeightsT<RealN<N>>* view,
                                                 RealN<N>* input_signal, RealN<N>* x) {
    using R = RealN<N>;
    using MaskR = MaskN<N>;
    StageSignalsT<R>& sig = b.sig;
    {
      const MaskR finite = kernels::all_finite<R, Target>(s, layout::W);
      for (int k = 0; k < b.count; ++k)
        if (b.alive[k] && !lane(finite, k)) {
          b.loops[k]->fail_nonfinite_stage(index, t);
          retire(b, k);
        }
    }
    AttitudeT<R> attitude;
    generic::attitude_set(s + layout::q + 3, attitude);
    KinematicsT<R> kin;
    if (index == 1) b.cos_theta_start = attitude.cos_theta;
    const MaskR crossed = attitude.cos_theta * b.cos_theta_start < R(0.0);
    const MaskR singular = generic::kinematics_set(attitude, kin);
    for (int k = 0; k < b.count; ++k)
      if (b.alive[k] && (lane(singular, k) || lane(crossed, k))) {
        b.loops[k]->fail_singular(t, s[layout::q + 4][k], attitude.cos_theta[k], lane(crossed, k));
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
        evaluate_trajectory(b.loops[live]->scenario_.trajectory, t, d_live);
        for (int k = 0; k < N; ++k) {
          // dead and padding lanes repeat the first live lane's values (never used)
          const bool own = k < b.count && b.alive[k] && k != live;
          if (own) evaluate_trajectory(b.loops[k]->scenario_.trajectory, t, d);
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
        const Vector6& noise = b.loops[k]->environment_.measurement_noise();
        for (int i = 0; i < 6; ++i) sig.q_measured(i).set(k, s[layout::q + i][k] + noise(i));
      }
      AttitudeT<R> measured;
      generic::attitude_set(sig.q_measured.data() + 3, measured);
      const MaskR singular_measured = generic::kinematics_set(measured, kin_measured);
      for (int k = 0; k < b.count; ++k)
        if (b.alive[k] && lane(singular_measured, k)) {
          b.loops[k]->fail_singular_measured(t, measured.cos_theta[k]);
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
        b.loops[k]->track_margins(t, e, lower, upper);
      }
      if (breached) {
        unpack_signals(b, k, b.lane_signals);
        b.lane_signals.breach_axis = -1;
        for (int i = 0; i < 6; ++i)
          if (!lane(inside[i], k)) {
            b.lane_signals.breach_axis = i;
            break;
          }
        b.loops[k]->fail_breach(t, b.lane_signals);
        retire(b, k);
      }
    }
    Span<R> q_dot{ds + layout::q};
    generic::kinematics_apply(kin, ConstSpan<R>{s + layout::nu}, q_dot);
    Vector6T<R> nu_relative;
    for (int i = 0; i < 6; ++i) nu_relative(i) = s[layout::nu + i];
    if (b.current) {
      Vector3T<R> current;
      for (int i = 0; i < 3; ++i) current(i) = R(0.0);
      for (int k = 0; k < b.count; ++k)
        if (b.alive[k]) pack(current, k, b.loops[k]->environment_.current());
      generic::subtract_current(kin, current, nu_relative);
    }
    Span<R> nu_dot{ds + layout::nu};
    generic::acceleration(b.plant, attitude, nu_relative, sig.tau_applied, sig.disturbance, nu_dot);
    if (index == 1) {
      const MaskR derivative_finite =
          kernels::all_finite<R, Target>(ds, layout::V) &&
          kernels::all_finite<R, Target>(ds + layout::F, layout::size - layout::F) &&
          (view ? kernels::all_finite<R, Target>(input_signal, 6)
                : kernels::all_finite<R, Target>(ds + layout::V, layout::F - layout::V)) &&
          kernels::all_finite<R, Target>(sig.tau.data(), 6);
      for (int k = 0; k < b.count; ++k)
        if (b.alive[k] && !lane(derivative_finite, k)) {
          b.loops[k]->fail_diverged(t,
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
            if (!l.record(b.lane_states[k], b.lane_signals)) {
              l.fail_diverged(t, "a recorded signal is not finite", "");
              retire(b, k);
              continue;
            }
          }
          if (b.weights_now) l.record_weights(b.lane_states[k], t);
        }
      }
    }
  }

  // One out-of-line copy of the stage per target (the RK4 step calls it five times: inlining
  // it there would multiply the code and the build time, for a call's worth of time).
  using View4 = generic::StageWeightsT<RealN<4>>;
  using View8 = generic::StageWeightsT<RealN<8>>;
  static void stage_portable(Lanes<4>& b, int index, double t, const RealN<4>* s, RealN<4>* ds,
                             const View4* view, RealN<4>* input_signal, RealN<4>* x);
  static void stage_avx2(Lanes<4>& b, int index, double t, const RealN<4>* s, RealN<4>* ds,
                         const View4* view, RealN<4>* input_signal, RealN<4>* x);
  static void stage_avx512(Lanes<8>& b, int index, double t, const RealN<8>* s, RealN<8>* ds,
                           const View8* view, RealN<8>* input_signal, RealN<8>* x);
  template <int N, int Target>
  AUVFUNNEL_ALWAYS_INLINE static void stage(Lanes<N>& b, int index, double t, const RealN<N>* s,
                                            RealN<N>* ds,
                                            const generic::StageWeightsT<RealN<N>>* view,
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
  AUVFUNNEL_ALWAYS_INLINE static void stage_state(Lanes<N>& b, const RealN<N>* k, double a) {
    using R = RealN<N>;
    kernels::stage_state<R, Target>(b.tmp, b.s, k, R(a), layout::V);
    kernels::stage_state<R, Target>(b.tmp + layout::F, b.s + layout::F, k + layout::F, R(a),
                                    layout::size - layout::F);
  }

  // ClosedLoop::rk4_step_closed_loop() in lanes.
  template <int N, int Target>
  AUVFUNNEL_ALWAYS_INLINE static void rk4_step(Lanes<N>& b, double t, double t_next) {
    using R = RealN<N>;
    const double h = t_next - t, half = 0.5 * h;
    const R lambda = b.leak;
    const double t_half = t + half;
    generic::StageWeightsT<R> view;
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
  AUVFUNNEL_ALWAYS_INLINE static void check_state(Lanes<N>& b) {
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
          l.scenario_.monitors.max_weight_norm * l.scenario_.monitors.max_weight_norm;
      const double safe = bound2 * (1.0 - 1e-9);
      if (rest2[k] < 1e300 && w2[k] <= safe && f2[k] <= safe && v2 <= bound2 &&
          rate[k] <= l.scenario_.monitors.max_observer_rate)
        continue;
      unpack_state(b, k, l.state_);
      l.input_weights_norm2_ = v2;
      if (!l.check_state(b.time)) retire(b, k, true);
    }
  }

  // ClosedLoop::run() in lanes.
  template <int N, int Target>
  AUVFUNNEL_ALWAYS_INLINE static void run_lanes(Lanes<N>& b) {
    ClosedLoop& first = *b.loops[0];
    const double h = first.scenario_.dt;
    const int every = first.scenario_.record_every;
    const long total = first.total_steps_;
    const bool weights = first.scenario_.weights.enabled;
    const int weights_every = first.scenario_.weights.every;
    while (any_alive(b)) {
      if (b.step >= total) {
        b.record_now = true;
        b.weights_now = weights;
        stage<N, Target>(b, 1, b.time, b.s, b.k1, nullptr, nullptr, b.sig.x_hat.data());
        for (int k = 0; k < b.count; ++k)
          if (b.alive[k]) {
            b.loops[k]->finish(Status::finished, b.time, -1, 0.0, "finished");
            retire(b, k);
          }
        break;
      }
      if (b.noisy || b.current)
        for (int k = 0; k < b.count; ++k)
          if (b.alive[k]) b.loops[k]->environment_.advance(h);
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

  static void run_portable(Lanes<4>& b);
  static void run_avx2(Lanes<4>& b);
  static void run_avx512(Lanes<8>& b);

  template <int N>
  static std::unique_ptr<Lanes<N>> prepare(const std::vector<ClosedLoop*>& loops) {
    auto lanes = std::make_unique<Lanes<N>>();
    Lanes<N>& b = *lanes;
    b.count = int(loops.size());
    for (int k = 0; k < N; ++k) {
      ClosedLoop& l = *loops[k < b.count ? k : 0];
      b.loops[k] = k < b.count ? loops[k] : nullptr;
      b.alive[k] = k < b.count;
      load_lane(b, k, l);
    }
    b.flags = loops[0]->builtin_->law_flags();
    b.enforced = loops[0]->enforces_funnel_;
    b.noisy = loops[0]->noisy_;
    b.current = loops[0]->current_;
    b.tau_stage1 = b.tau_prev;
    return lanes;
  }

  template <int N>
  static void execute(Lanes<N>& b, int target) {
    const auto start = std::chrono::steady_clock::now();
    if constexpr (N == 8) {
      run_avx512(b);
    } else {
      if (target == 1)
        run_avx2(b);
      else
        run_portable(b);
    }
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    for (int k = 0; k < b.count; ++k) b.loops[k]->wall_time_ += elapsed / b.count;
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
AUVFUNNEL_NOINLINE void BatchAccess::stage_portable(Lanes<4>& b, int index, double t,
                                                    const RealN<4>* s, RealN<4>* ds,
                                                    const View4* view, RealN<4>* input_signal,
                                                    RealN<4>* x) {
  stage_body<4, 0>(b, index, t, s, ds, view, input_signal, x);
}
#if AUVFUNNEL_AVX2_KERNELS
AUVFUNNEL_NOINLINE AUVFUNNEL_AVX2 void BatchAccess::stage_avx2(Lanes<4>& b, int index, double t,
                                                               const RealN<4>* s, RealN<4>* ds,
                                                               const View4* view,
                                                               RealN<4>* input_signal,
                                                               RealN<4>* x) {
  stage_body<4, 1>(b, index, t, s, ds, view, input_signal, x);
}
AUVFUNNEL_NOINLINE __attribute__((target("avx512f,avx2"))) void BatchAccess::stage_avx512(
    Lanes<8>& b, int index, double t, const RealN<8>* s, RealN<8>* ds, const View8* view,
    RealN<8>* input_signal, RealN<8>* x) {
  stage_body<8, 1>(b, index, t, s, ds, view, input_signal, x);
}
#else
void BatchAccess::stage_avx2(Lanes<4>& b, int index, double t, const RealN<4>* s, RealN<4>* ds,
                             const View4* view, RealN<4>* input_signal, RealN<4>* x) {
  stage_body<4, 0>(b, index, t, s, ds, view, input_signal, x);
}
void BatchAccess::stage_avx512(Lanes<8>& b, int index, double t, const RealN<8>* s, RealN<8>* ds,
                               const View8* view, RealN<8>* input_signal, RealN<8>* x) {
  stage_body<8, 0>(b, index, t, s, ds, view, input_signal, x);
}
#endif

void BatchAccess::run_portable(Lanes<4>& b) { run_lanes<4, 0>(b); }
#if AUVFUNNEL_AVX2_KERNELS
AUVFUNNEL_AVX2 void BatchAccess::run_avx2(Lanes<4>& b) { run_lanes<4, 1>(b); }
__attribute__((target("avx512f,avx2"))) void BatchAccess::run_avx512(Lanes<8>& b) {
  run_lanes<8, 1>(b);
}
#else
void BatchAccess::run_avx2(Lanes<4>& b) { run_lanes<4, 0>(b); }
void BatchAccess::run_avx512(Lanes<8>& b) { run_lanes<8, 0>(b); }
#endif

std::string batch_refusal(const ClosedLoop& loop) { return BatchAccess::refusal(loop); }

struct ClosedLoopBatch::Impl {
  int target = 0;
  bool ran = false;
  std::unique_ptr<BatchAccess::Lanes<4>> four;
  std::unique_ptr<BatchAccess::Lanes<8>> eight;
};

ClosedLoopBatch::ClosedLoopBatch(const std::vector<ClosedLoop*>& loops, int target)
    : impl_(std::make_unique<Impl>()) {
  BatchSettings settings;
  settings.target = target;
  settings.validate();
  impl_->target = resolve_target(target);
  BatchAccess::check(loops, lanes_of(impl_->target));
  if (impl_->target == 2)
    impl_->eight = BatchAccess::prepare<8>(loops);
  else
    impl_->four = BatchAccess::prepare<4>(loops);
}

ClosedLoopBatch::~ClosedLoopBatch() = default;

int ClosedLoopBatch::lanes() const { return lanes_of(impl_->target); }

void ClosedLoopBatch::run() {
  if (impl_->ran) return;
  impl_->ran = true;
  if (impl_->eight)
    BatchAccess::execute(*impl_->eight, impl_->target);
  else
    BatchAccess::execute(*impl_->four, impl_->target);
}

bool batch_compatible(const ClosedLoop& a, const ClosedLoop& b) {
  return batch_refusal(a).empty() && batch_refusal(b).empty() && BatchAccess::compatible(a, b);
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
  const int target = resolve_target(settings.target);
  const std::size_t width = std::size_t(lanes_of(target));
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
        if (BatchAccess::compatible(*g.front(), *l)) {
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
