#include "auvfunnel/controller.hpp"

#include "auvfunnel/closed_loop.hpp"
#include "vector_math.hpp"

namespace auvfunnel {

const char* controller_name(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::nfrlc:
      return "nfrlc";
    case ControllerKind::ppc_mnn:
      return "ppc_mnn";
    case ControllerKind::nppofc:
      return "nppofc";
    case ControllerKind::pd:
      return "pd";
  }
  return "unknown";
}

ControllerKind controller_from_name(const std::string& name) {
  for (ControllerKind k :
       {ControllerKind::nfrlc, ControllerKind::ppc_mnn, ControllerKind::nppofc, ControllerKind::pd})
    if (name == controller_name(k)) return k;
  throw std::invalid_argument("controller: unknown name '" + name +
                              "', expected one of 'nfrlc', 'ppc_mnn', 'nppofc', 'pd'");
}

void NfrlcParameters::validate() const {
  using namespace detail;
  require_positive("lambda_epsilon", lambda_epsilon);
  require_positive("k_p", k_p);
  require_nonnegative("k_robust", k_robust);
  require_positive("c_r", c_r);
  require_positive("q_gain", q_gain);
  require_nonnegative("theta", theta);
  require_finite("p0", p0);
  require_finite("input_scale", input_scale);
}

void PdParameters::validate() const {
  detail::require_nonnegative("pd_kp", pd_kp);
  detail::require_nonnegative("pd_kd", pd_kd);
}

void ControllerGains::validate() const {
  funnel.validate();
  observer.validate();
  actor.validate();
  critic.validate();
  nfrlc.validate();
  pd.validate();
}

ControllerGains ControllerGains::paper(int scenario) {
  if (scenario != 1 && scenario != 2)
    detail::fail("scenario", "must be 1 or 2 (the paper's scenarios)", scenario);
  ControllerGains g;
  if (scenario == 2) {
    g.funnel.a.head<3>().setConstant(0.1);
    g.nfrlc.lambda_epsilon = vector6(12.0, 12.0, 12.0, 1.0, 1.0, 1.0);
  }
  return g;
}

// ---------------------------------------------------------------------------------------------
// BuiltinController: the digital mode over the continuous-mode law.

BuiltinController::BuiltinController(ControllerKind kind) : kind_(kind) {
  state_.setZero();
  k1_.setZero();
  k2_.setZero();
  k3_.setZero();
  k4_.setZero();
  tmp_.setZero();
}

void BuiltinController::configure(const ControllerGains& gains) {
  gains.validate();
  gains_ = gains;
}

void BuiltinController::reset(const Scenario& scenario) {
  configure(scenario.gains);
  vehicle_ = Vehicle(scenario.vehicle);
  DesiredState d0;
  evaluate_trajectory(scenario.trajectory, 0.0, d0);
  FunnelState f0;
  Funnel(scenario.gains.funnel).evaluate(0.0, f0);
  state_.setZero();
  state_.segment<6>(layout::q) = scenario.q0;
  state_.segment<6>(layout::nu) = scenario.nu0;
  initial_state(scenario.q0 - d0.pose, f0, state_);
  k1_.setZero();
  k2_.setZero();
  k3_.setZero();
  k4_.setZero();
  tmp_.setZero();
  tau_prev_.setZero();
}

bool BuiltinController::advance(const Measurement& m, const Vector6& nu_true, StageSignals& out) {
  Attitude attitude;
  attitude.set(m.q);
  Kinematics kin;
  if (!kin.set(attitude))
    throw std::runtime_error(
        "the measured pose is at the attitude singularity (|cos theta| < "
        "1e-6): J2 is singular");
  // The plant blocks of the controller's ODE: the measured pose (held) and the true velocity
  // (read only by the diagnostic epsilon_dot_true). Their derivatives are never written (0).
  state_.segment<6>(layout::q) = m.q;
  state_.segment<6>(layout::nu) = nu_true;
  out.t = m.t;
  out.desired = m.desired;
  out.funnel = m.funnel;
  out.q_measured = m.q;
  out.disturbance.setZero();
  if (!evaluate(state_, kin, tau_prev_, vehicle_, out, k1_)) return false;
  // Stages 2-4 see the same held measurement (the transformation cannot breach there).
  const double h = m.period, half = 0.5 * h;
  scratch_ = out;
  tmp_ = state_ + half * k1_;
  evaluate(tmp_, kin, tau_prev_, vehicle_, scratch_, k2_);
  tmp_ = state_ + half * k2_;
  evaluate(tmp_, kin, tau_prev_, vehicle_, scratch_, k3_);
  tmp_ = state_ + h * k3_;
  evaluate(tmp_, kin, tau_prev_, vehicle_, scratch_, k4_);
  state_ += (h / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
  tau_prev_ = out.tau;
  return true;
}

Vector6 BuiltinController::update(double t, const Measurement& measurement) {
  if (!(measurement.period > 0.0))
    detail::fail("measurement.period", "must be > 0 (one RK4 step of the period per update)",
                 measurement.period);
  Measurement m = measurement;
  m.t = t;
  if (!advance(m, m.has_velocity ? m.nu : Vector6::Zero(), scratch_out_)) {
    const int i = scratch_out_.breach_axis;
    throw std::runtime_error(std::string(controller_name(kind_)) + ": funnel breach on axis " +
                             std::to_string(i) + " at t = " + detail::format_number(t) +
                             " s (e = " + detail::format_number(scratch_out_.e(i)) + ")");
  }
  return scratch_out_.tau;
}

void BuiltinController::write_initial_blocks(const Vector6& l1, StateVector& s) const {
  s.segment<6>(layout::l1) = l1;
  s.segment<6>(layout::l2).setZero();
  s.segment<layout::V - layout::W>(layout::W).setZero();
  s.segment<layout::F - layout::V>(layout::V).setZero();
  s.segment<layout::p_hat - layout::F>(layout::F).setZero();
  s.segment<6>(layout::p_hat) = gains_.nfrlc.p0;
}

bool BuiltinController::estimate(const HighGainObserver& observer, bool transformed, bool with_h,
                                 const StateVector& s, const Kinematics& kin, StageSignals& out,
                                 StateVector& ds) const {
  const Vector6 l1 = s.segment<6>(layout::l1);
  const Vector6 l2 = s.segment<6>(layout::l2);
  const Vector6 nu = s.segment<6>(layout::nu);
  const NfrlcParameters& g = gains_.nfrlc;

  // Error and transformation (8)-(12).
  out.e = out.q_measured - out.desired.pose;
  out.breach_axis = ErrorTransform::evaluate(out.e, out.funnel, out.transform);
  if (transformed) {
    if (out.breach_axis >= 0) return false;
  } else {
    // NPPOFC / PD: epsilon := e, T = 1, Psi = 0 (the funnel is only monitored).
    out.transform.epsilon = out.e;
    out.transform.T.setOnes();
    out.transform.Psi.setZero();
  }
  const TransformState& tr = out.transform;
  out.kappa = tr.Psi - tr.T.cwiseProduct(out.desired.velocity);

  // Observer (21)-(22) and the estimates built on it.
  Vector6 l1_dot, l2_dot;
  observer.derivative(l1, l2, tr.epsilon, l1_dot, l2_dot);
  ds.segment<6>(layout::l1) = l1_dot;
  ds.segment<6>(layout::l2) = l2_dot;
  out.epsilon_dot_hat = observer.rate_estimate(l2);
  const double saturation = 1.0 / std::sqrt(1.0 + tr.epsilon.squaredNorm());
  out.filtered_error_hat =
      out.epsilon_dot_hat + g.lambda_epsilon.cwiseProduct(tr.epsilon) * saturation;
  // nu_hat = D^{-1}(l2/k_o - varkappa), D = diag(T) J.
  // H of the control law (30), early: its tanh then overlaps the network evaluations below.
  if (with_h) {
    const Vector6 scaled = out.filtered_error_hat.cwiseQuotient(g.c_r);
    vmath::map<vmath::Function::tanh, 6>(scaled.data(), out.H.data());
  }
  out.nu_hat = kin.apply_inverse((out.epsilon_dot_hat - out.kappa).cwiseQuotient(tr.T));
  out.epsilon_dot_true = tr.T.cwiseProduct(kin.apply(nu)) + out.kappa;
  out.observer_error = out.epsilon_dot_hat - out.epsilon_dot_true;
  return true;
}

std::shared_ptr<BuiltinController> make_controller(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::nfrlc:
      return std::make_shared<NfrlcController>();
    case ControllerKind::ppc_mnn:
      return std::make_shared<PpcMnnController>();
    case ControllerKind::nppofc:
      return std::make_shared<NppofcController>();
    case ControllerKind::pd:
      return std::make_shared<PdController>();
  }
  throw std::invalid_argument("controller: unknown kind");
}

// ---------------------------------------------------------------------------------------------
// The NFRLC family.

FunnelController::FunnelController(ControllerKind kind) : BuiltinController(kind) {
  if (kind == ControllerKind::pd)
    throw std::invalid_argument(
        "FunnelController: kind must be nfrlc, ppc_mnn or nppofc; the PD "
        "is PdController");
  FunnelController::configure(gains_);
}

void FunnelController::configure(const ControllerGains& gains) {
  BuiltinController::configure(gains);
  observer_ = HighGainObserver(gains.observer);
  actor_ = ActorNetwork(gains.actor);
  critic_ = CriticNetwork(gains.critic);
  input_scaled_ = (gains.nfrlc.input_scale.array() != 1.0).any();
}

void FunnelController::initial_state(const Vector6& e0, const FunnelState& funnel0,
                                     StateVector& s) const {
  Vector6 l1 = e0;
  if (enforces_funnel()) {
    TransformState tr;
    if (ErrorTransform::evaluate(e0, funnel0, tr) >= 0)
      throw std::invalid_argument("initial error outside the funnel");
    l1 = tr.epsilon;
  }
  write_initial_blocks(l1, s);
}

bool FunnelController::evaluate(const StateVector& s, const Kinematics& kin,
                                const Vector6& tau_prev, const Vehicle& vehicle, StageSignals& out,
                                StateVector& ds, const InputWeightsStage* stage_weights,
                                Vector6* input_signal) const {
  const ConstOutputWeightsMap W(s.data() + layout::W);
  const ConstInputWeightsMap V(stage_weights ? stage_weights->V : s.data() + layout::V);
  const ConstCriticWeightsMap F(s.data() + layout::F);
  const Vector6 p_hat = s.segment<6>(layout::p_hat);
  const NfrlcParameters& g = gains_.nfrlc;
  const bool critic_on = kind_ == ControllerKind::nfrlc;

  if (!estimate(observer_, enforces_funnel(), true, s, kin, out, ds)) return false;
  const TransformState& tr = out.transform;

  OutputWeightsMap W_dot(ds.data() + layout::W);
  InputWeightsMap V_dot(ds.data() + layout::V);
  CriticWeightsMap F_dot(ds.data() + layout::F);

  // Network input x_hat (SPEC 2), in the RK4 stage form straight where the V update needs it.
  NetworkInput& x = stage_weights && stage_weights->x_out ? *stage_weights->x_out : out.x_hat;

  x(0) = 1.0;
  x.segment<6>(1) = tr.epsilon;
  x.segment<6>(7) = out.epsilon_dot_hat;
  x.segment<6>(13) = out.nu_hat;
  x.segment<6>(19) = g.tau_prev_applied ? vehicle.saturate(tau_prev) : tau_prev;
  x.segment<6>(25) = out.funnel.lower;
  x.segment<6>(31) = out.funnel.lower_dot;
  x.segment<6>(37) = out.funnel.lower_ddot;
  x.segment<6>(43) = out.funnel.upper;
  x.segment<6>(49) = out.funnel.upper_dot;
  x.segment<6>(55) = out.funnel.upper_ddot;
  x.segment<6>(61) = out.q_measured;
  x.segment<6>(67) = out.desired.velocity;
  x.segment<6>(73) = out.desired.acceleration;
  if (input_scaled_) x.array() *= g.input_scale.array();

  // Actor (18) and critic (25)-(26), reinforcement signal (29).
  // V^T x (stage form: V_i^T x without forming V_i), sum x and |x|^2 in one pass.
  double moments[2];
  {
    const double* x_terms[3] = {nullptr, nullptr, nullptr};
    const double* g_terms[3] = {nullptr, nullptr, nullptr};
    const int terms = stage_weights ? stage_weights->terms : 0;
    for (int k = 0; k < terms; ++k) {
      x_terms[k] = stage_weights->x[k]->data();
      g_terms[k] = stage_weights->g[k].data();
    }
    input_layer::stage_product(V.data(), stage_weights ? stage_weights->alpha : 1.0, terms, x_terms,
                               g_terms, x.data(), out.actor.xi.data(), moments);
  }
  ActorNetwork::evaluate_hidden(W, out.actor);
  out.critic_sum = critic_.firing_sum(x, moments[0]);
  critic_.evaluate_from_sum(out.critic_sum, F, out.critic);
  const double filtered_norm = out.filtered_error_hat.norm();
  out.reinforcement = critic_on && g.critic_in_reinforcement
                          ? reinforcement_signal(out.filtered_error_hat, out.critic.output)
                          : out.filtered_error_hat;

  // Robust terms (31).
  const double a = out.actor.sigma_prime_xi.norm() + out.actor.sigma.norm();
  const double x_norm2 = moments[1];
  // ||W^T sigma'||_F^2 = sum_j sigma'_j^2 ||W(j+1, :)||^2
  const double w_sigma_prime2 = out.actor.sigma_prime_diagonal.cwiseAbs2().dot(
      W.bottomRows<kHidden>().rowwise().squaredNorm());
  out.rho(3) = a * a + x_norm2 * w_sigma_prime2;
  if (critic_on) {
    const Vector6 f_sigma = 2.0 * out.critic.output;  // F^T sigma_f
    out.rho(0) = a * a * f_sigma.squaredNorm();
    const Vector6 chain =
        out.actor.sigma_prime_diagonal.cwiseProduct(W.bottomRows<kHidden>() * f_sigma);
    out.rho(1) = x_norm2 * chain.squaredNorm();
    out.rho(2) = out.critic.sigma_f.squaredNorm() * out.actor.output.squaredNorm();
  } else {
    out.rho.head<3>().setZero();
  }

  // Control law (30).
  const double robust_gain =
      g.critic_in_control ? g.k_robust.dot(out.rho) : g.k_robust(3) * out.rho(3);
  out.hbar = g.h_term ? Vector6(-robust_gain * out.filtered_error_hat - out.H.cwiseProduct(p_hat))
                      : Vector6(-robust_gain * out.filtered_error_hat);
  const Vector6 inner = -g.k_p.cwiseProduct(out.filtered_error_hat) - out.actor.output + out.hbar;
  out.tau = kin.apply_transpose(tr.T.cwiseProduct(inner));  // D^T inner = J^T (T o inner)
  out.tau_applied = vehicle.saturate(out.tau);

  // Adaptive laws (32)-(35).
  if (stage_weights) {
    actor_.output_weight_derivative(out.actor, out.reinforcement, W, W_dot);
    *input_signal = actor_.input_weight_signal(out.actor, out.reinforcement, W);
  } else {
    actor_.weight_derivatives(x, out.actor, out.reinforcement, W, V, W_dot, V_dot);
  }
  if (critic_on)
    critic_.weight_derivative(out.critic, filtered_norm, out.actor.output, F, F_dot);
  else
    F_dot.setZero();
  ds.segment<6>(layout::p_hat) = g.q_gain.cwiseProduct(out.H.cwiseProduct(out.filtered_error_hat) -
                                                       g.theta.cwiseProduct(p_hat - g.p0));
  return true;
}

// ---------------------------------------------------------------------------------------------
// The PD floor.

PdController::PdController() : BuiltinController(ControllerKind::pd) {
  PdController::configure(gains_);
}

void PdController::configure(const ControllerGains& gains) {
  BuiltinController::configure(gains);
  observer_ = HighGainObserver(gains.observer);
}

void PdController::initial_state(const Vector6& e0, const FunnelState&, StateVector& s) const {
  write_initial_blocks(e0, s);
}

bool PdController::evaluate(const StateVector& s, const Kinematics& kin, const Vector6&,
                            const Vehicle& vehicle, StageSignals& out, StateVector& ds,
                            const InputWeightsStage* stage_weights, Vector6* input_signal) const {
  estimate(observer_, false, false, s, kin, out, ds);
  NetworkInput& x = stage_weights && stage_weights->x_out ? *stage_weights->x_out : out.x_hat;
  const Vector6 command =
      -gains_.pd.pd_kp.cwiseProduct(out.e) - gains_.pd.pd_kd.cwiseProduct(out.epsilon_dot_hat);
  out.tau = kin.apply_transpose(command);
  out.tau_applied = vehicle.saturate(out.tau);
  x.setZero();
  out.actor.xi.setZero();
  out.actor.sigma.setZero();
  out.actor.sigma_prime_diagonal.setZero();
  out.actor.sigma_prime_xi.setZero();
  out.actor.output.setZero();
  out.critic.sigma_f.setZero();
  out.critic.output.setZero();
  out.critic_sum = 0.0;
  out.reinforcement = out.filtered_error_hat;
  out.rho.setZero();
  out.H.setZero();
  out.hbar.setZero();
  OutputWeightsMap(ds.data() + layout::W).setZero();
  if (stage_weights)
    input_signal->setZero();
  else
    InputWeightsMap(ds.data() + layout::V).setZero();
  CriticWeightsMap(ds.data() + layout::F).setZero();
  ds.segment<6>(layout::p_hat).setZero();
  return true;
}

}  // namespace auvfunnel
