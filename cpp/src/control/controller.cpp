#include "auvfunnel/controller.hpp"

#include "auvfunnel/closed_loop.hpp"
#include "control/controller_generic.hpp"
#include "numerics/integrator.hpp"
#include "numerics/vector_math.hpp"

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

const std::vector<LayoutBlock>& state_layout() {
  static const std::vector<LayoutBlock> blocks = {
      {"q", layout::q, 6},
      {"nu", layout::nu, 6},
      {"l1", layout::l1, 6},
      {"l2", layout::l2, 6},
      {"W", layout::W, layout::V - layout::W},
      {"V", layout::V, layout::F - layout::V},
      {"F", layout::F, layout::p_hat - layout::F},
      {"p_hat", layout::p_hat, layout::size - layout::p_hat}};
  return blocks;
}

const std::vector<LayoutBlock>& network_input_layout() {
  namespace x = input_layout;
  static const std::vector<LayoutBlock> blocks = {{"bias", x::bias, 1},
                                                  {"epsilon", x::epsilon, 6},
                                                  {"epsilon_dot_hat", x::epsilon_dot_hat, 6},
                                                  {"nu_hat", x::nu_hat, 6},
                                                  {"tau_prev", x::tau_prev, 6},
                                                  {"eta_lower", x::eta_lower, 6},
                                                  {"eta_lower_dot", x::eta_lower_dot, 6},
                                                  {"eta_lower_ddot", x::eta_lower_ddot, 6},
                                                  {"eta_upper", x::eta_upper, 6},
                                                  {"eta_upper_dot", x::eta_upper_dot, 6},
                                                  {"eta_upper_ddot", x::eta_upper_ddot, 6},
                                                  {"q", x::q, 6},
                                                  {"q_desired_dot", x::q_desired_dot, 6},
                                                  {"q_desired_ddot", x::q_desired_ddot, 6}};
  return blocks;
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

void internal::law_constants(ControllerKind kind, const ControllerGains& g,
                             LawConstantsT<double>& c, LawFlags& flags) {
  const NfrlcParameters& n = g.nfrlc;
  c.lambda_epsilon = n.lambda_epsilon;
  c.k_p = n.k_p;
  c.c_r = n.c_r;
  c.q_gain = n.q_gain;
  c.theta = n.theta;
  c.p0 = n.p0;
  c.k_robust = n.k_robust;
  c.input_scale = n.input_scale;
  c.k_o = g.observer.k_o;
  c.inverse_k_o = 1.0 / g.observer.k_o;
  c.lambda_1 = g.observer.lambda_1;
  c.gamma_w = g.actor.gamma_w;
  c.w_leak = g.actor.delta_w * g.actor.gamma_w;
  c.gamma_v = g.actor.gamma_v;
  c.v_leak = g.actor.delta_v * g.actor.gamma_v;
  // The critic's logits (CriticNetwork's constructor, the same expressions).
  const double il = 1.0 / (g.critic.sigma_lower * g.critic.sigma_lower);
  const double iu = 1.0 / (g.critic.sigma_upper * g.critic.sigma_upper);
  const Vector6& m = g.critic.critic_means;
  c.linear_lower = m * il;
  c.linear_upper = m * iu;
  const double inputs = double(g.critic.firing_error_only ? kAxes : kInputs);
  c.constant_lower = -0.5 * inputs * il * m.cwiseProduct(m);
  c.constant_upper = -0.5 * inputs * iu * m.cwiseProduct(m);
  c.gamma_f = g.critic.gamma_f;
  c.f_leak = g.critic.delta_f * g.critic.gamma_f;
  c.pd_kp = g.pd.pd_kp;
  c.pd_kd = g.pd.pd_kd;
  flags.kind = kind;
  flags.critic_in_reinforcement = n.critic_in_reinforcement;
  flags.critic_in_control = n.critic_in_control;
  flags.h_term = n.h_term;
  flags.tau_prev_applied = n.tau_prev_applied;
  flags.firing_error_only = g.critic.firing_error_only;
  flags.input_scaled = (n.input_scale.array() != 1.0).any();
}

void BuiltinController::configure(const ControllerGains& gains) {
  gains.validate();
  gains_ = gains;
  internal::law_constants(kind_, gains_, law_, flags_);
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
  // One RK4 step of T_c (internal::rk4_step): tau_k and every signal from stage 1 (a breach
  // there advances nothing); stages 2-4 see the same held measurement (the transformation
  // cannot breach there).
  auto f = [&](int index, double, const StateVector& s, StateVector& ds) {
    if (index == 1) return evaluate(s, kin, tau_prev_, vehicle_, out, ds);
    if (index == 2) scratch_ = out;
    evaluate(s, kin, tau_prev_, vehicle_, scratch_, ds);
    return true;
  };
  int failed_stage = 0;
  if (!internal::rk4_step(f, 0.0, m.period, state_, k1_, k2_, k3_, k4_, tmp_, failed_stage))
    return false;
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
  BuiltinController::configure(gains_);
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

namespace {
int first_outside(const bool* inside) {
  for (int i = 0; i < 6; ++i)
    if (!inside[i]) return i;
  return -1;
}
}  // namespace

bool FunnelController::evaluate(const StateVector& s, const Kinematics& kin,
                                const Vector6& tau_prev, const Vehicle& vehicle, StageSignals& out,
                                StateVector& ds, const internal::StageForm* stage) const {
  NetworkInput& x = stage && stage->x_out ? *stage->x_out : out.x_hat;
  bool inside[6];
  const bool ok = generic::evaluate_funnel_law<double, 0>(
      law_, flags_, s.data(), kin, tau_prev, vehicle.constants(), out, ds.data(),
      stage ? stage->weights : nullptr,
      stage && stage->input_signal ? stage->input_signal->data() : nullptr, x.data(), inside);
  out.breach_axis = first_outside(inside);
  return ok;
}

// ---------------------------------------------------------------------------------------------
// The PD floor.

PdController::PdController() : BuiltinController(ControllerKind::pd) {
  BuiltinController::configure(gains_);
}

void PdController::initial_state(const Vector6& e0, const FunnelState&, StateVector& s) const {
  write_initial_blocks(e0, s);
}

bool PdController::evaluate(const StateVector& s, const Kinematics& kin, const Vector6&,
                            const Vehicle& vehicle, StageSignals& out, StateVector& ds,
                            const internal::StageForm* stage) const {
  NetworkInput& x = stage && stage->x_out ? *stage->x_out : out.x_hat;
  bool inside[6];
  generic::evaluate_pd_law(law_, s.data(), kin, vehicle.constants(), out, ds.data(),
                           stage != nullptr && stage->weights != nullptr,
                           stage && stage->input_signal ? stage->input_signal->data() : nullptr,
                           x.data(), inside);
  out.breach_axis = first_outside(inside);
  return true;
}

}  // namespace auvfunnel
