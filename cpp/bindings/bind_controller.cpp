#include "auvfunnel/closed_loop.hpp"
#include "auvfunnel/controller.hpp"
#include "auvfunnel/plugin.hpp"
#include "bind_helpers.hpp"

namespace auvfunnel::bindings {

namespace {

// Python subclasses of Controller: reset() and update() overridden in Python. update() runs
// inside the C++ loop (GIL released there): it takes the GIL for the call and turns whatever
// goes wrong (an exception, a wrong shape, a non-number) into a std::runtime_error with the
// message, so that the loop ends the run with Status.controller_error.
class PyController : public Controller {
 public:
  using Controller::Controller;

  std::string name() const override {
    py::gil_scoped_acquire gil;
    py::function override = py::get_override(static_cast<const Controller*>(this), "name");
    if (override) return override().cast<std::string>();
    return py::str(py::type::of(py::cast(this)).attr("__name__"));
  }
  void reset(const Scenario& scenario) override {
    PYBIND11_OVERRIDE_PURE(void, Controller, reset, scenario);
  }
  bool enforces_funnel() const override { PYBIND11_OVERRIDE(bool, Controller, enforces_funnel, ); }
  Vector6 update(double t, const Measurement& measurement) override {
    py::gil_scoped_acquire gil;
    py::function override = py::get_override(static_cast<const Controller*>(this), "update");
    if (!override) throw std::runtime_error("update() is not implemented by the subclass");
    Vector6 tau;
    std::string problem;
    try {
      const py::object result = override(t, py::cast(measurement, py::return_value_policy::copy));
      const py::array_t<double, py::array::forcecast> values =
          py::array_t<double, py::array::forcecast>::ensure(result);
      if (!values)
        problem = "update() returned " +
                  std::string(py::str(py::type::of(result).attr("__name__"))) +
                  ", expected 6 numbers (tau in N, N m)";
      else if (values.ndim() != 1 || values.shape(0) != 6)
        problem = "update() returned an array of shape " +
                  std::string(py::str(py::tuple(py::cast(
                      std::vector<py::ssize_t>(values.shape(), values.shape() + values.ndim()))))) +
                  ", expected (6,) (tau in N, N m)";
      else
        for (int i = 0; i < 6; ++i) tau(i) = values.at(i);
    } catch (py::error_already_set& error) {
      problem = "update() raised " + std::string(py::str(error.type().attr("__name__"))) + ": " +
                std::string(py::str(error.value()));
    }
    if (!problem.empty()) throw std::runtime_error(problem);
    return tau;
  }
};

}  // namespace

void bind_controller(py::module_& m) {
  auto layout_dict = [](const std::vector<LayoutBlock>& blocks) {
    py::dict d;
    for (const LayoutBlock& b : blocks)
      d[b.name] = py::slice(py::ssize_t(b.offset), py::ssize_t(b.offset + b.size), 1);
    return d;
  };
  m.def(
      "state_layout", [layout_dict]() { return layout_dict(state_layout()); },
      "The blocks of the closed-loop state s (ClosedLoop.state, docs/spec.md §3) as an ordered "
      "dict name -> slice: q, nu, l1, l2, W (vec, column-major 7x6), V (79x6), F (12x6), p_hat.");
  m.def(
      "network_input_layout", [layout_dict]() { return layout_dict(network_input_layout()); },
      "The blocks of the network input x_hat (79 entries, docs/spec.md §2) as an ordered dict "
      "name -> slice: bias, epsilon, epsilon_dot_hat, nu_hat, tau_prev, eta_lower, "
      "eta_lower_dot, eta_lower_ddot, eta_upper, eta_upper_dot, eta_upper_ddot, q, "
      "q_desired_dot, q_desired_ddot.");
  py::enum_<ControllerKind>(m, "ControllerKind",
                            "Which controller closes the loop (docs/spec.md §2, 4).")
      .value("nfrlc", ControllerKind::nfrlc, "The paper's NFRLC, Eq. (30)-(35).")
      .value("ppc_mnn", ControllerKind::ppc_mnn,
             "NFRLC without critic (F = 0, S_x = eps_f, rho_1..3 = 0): stands for [6].")
      .value("nppofc", ControllerKind::nppofc,
             "PPC-MNN without transformation (eps := e); funnels monitored, not enforced.")
      .value("pd", ControllerKind::pd, "Saturated PD on the HGO rate estimate, no adaptation.");
  m.def("controller_from_name", &controller_from_name, py::arg("name"),
        "ControllerKind from 'nfrlc', 'ppc_mnn', 'nppofc' or 'pd' (ValueError otherwise).");
  m.def("controller_name", &controller_name, py::arg("kind"), "The name of a ControllerKind.");

  py::class_<NfrlcParameters> n(m, "NfrlcParameters",
                                "Gains of the control law (30)-(31) and of (35); diagonal "
                                "matrices by their diagonals. Defaults: Scenario 1.");
  n.def(py::init<>(), "Scenario 1 values.");
  eigen_field(n, "lambda_epsilon", &NfrlcParameters::lambda_epsilon, "diag(Lambda) > 0 of (15).");
  eigen_field(n, "k_p", &NfrlcParameters::k_p, "diag(K_p) > 0 of (30).");
  eigen_field(n, "k_robust", &NfrlcParameters::k_robust, "k_1..k_4 >= 0 of (30).");
  eigen_field(n, "c_r", &NfrlcParameters::c_r, "c_ir > 0 of H = diag(tanh(eps_f/c_r)).");
  eigen_field(n, "q_gain", &NfrlcParameters::q_gain, "diag(Q) > 0 of (35).");
  eigen_field(n, "theta", &NfrlcParameters::theta, "diag(Theta) >= 0 of (35).");
  eigen_field(n, "p0", &NfrlcParameters::p0, "p^0 = p_hat(0) of (35).");
  n.def_readwrite("critic_in_reinforcement", &NfrlcParameters::critic_in_reinforcement,
                  "Ablation (default True, the paper): the critic's term 0.5 ||eps_f|| F^T "
                  "sigma_f of S_x (29) in the adaptive laws (32)-(33); False: S_x = eps_f.");
  n.def_readwrite("critic_in_control", &NfrlcParameters::critic_in_control,
                  "Ablation (default True, the paper): k_1 rho_1 + k_2 rho_2 + k_3 rho_3 (31) in "
                  "hbar of (30); False: only k_4 rho_4 (rho_1..3 still recorded).");
  n.def_readwrite("h_term", &NfrlcParameters::h_term,
                  "Ablation (default True, the paper): -H p_hat in hbar of (30); False: dropped "
                  "(p_hat still adapts by (35)).");
  eigen_field(
      n, "input_scale", &NfrlcParameters::input_scale,
      "Factor of each of the 79 entries of x_hat (docs/spec.md §2 order; default 1, the paper); "
      "auvfunnel.chatter.input_scale builds it by block.");
  n.def_readwrite(
      "tau_prev_applied", &NfrlcParameters::tau_prev_applied,
      "Ablation (default False, docs/spec.md §2): tau_prev in x_hat is the commanded tau; "
      "True: its saturation tau_s of (3).");
  n.def("validate", &NfrlcParameters::validate, "Raise ValueError naming the invalid field.");
  add_repr(n, "NfrlcParameters");

  py::class_<PdParameters> pd(m, "PdParameters",
                              "Gains of the PD floor tau = J^T(-K_P e - K_D l2/k_o).");
  pd.def(py::init<>(), "Default PD gains.");
  eigen_field(pd, "pd_kp", &PdParameters::pd_kp, "K_P >= 0 [N/m, N m/rad].");
  eigen_field(pd, "pd_kd", &PdParameters::pd_kd, "K_D >= 0 [N s/m, N m s/rad].");
  pd.def("validate", &PdParameters::validate, "Raise ValueError naming the invalid field.");
  add_repr(pd, "PdParameters");

  py::class_<ControllerGains> g(m, "ControllerGains", "Every gain of every controller.");
  g.def(py::init<>(), "Scenario 1 gains.");
  g.def_readwrite("funnel", &ControllerGains::funnel, "FunnelParameters.");
  g.def_readwrite("observer", &ControllerGains::observer, "ObserverParameters.");
  g.def_readwrite("actor", &ControllerGains::actor, "ActorParameters.");
  g.def_readwrite("critic", &ControllerGains::critic, "CriticParameters.");
  g.def_readwrite("nfrlc", &ControllerGains::nfrlc, "NfrlcParameters.");
  g.def_readwrite("pd", &ControllerGains::pd, "PdParameters.");
  g.def("validate", &ControllerGains::validate, "Raise ValueError naming the invalid field.");
  g.def_static("paper", &ControllerGains::paper, py::arg("scenario"),
               "The paper's gains of Scenario 1 or 2.");
  add_repr(g, "ControllerGains");
  py::class_<Measurement> me(m, "Measurement",
                             "What a controller sees at a sample time t_k: the measured pose (the "
                             "plant's at t_k - measurement_delay, with noise), the reference and "
                             "the funnel at t_k, the previous applied tau; the velocity only where "
                             "the scenario measures it. Arrays are copies.");
  me.def(py::init<>(), "An empty measurement (zeros).");
  me.def_readwrite("t", &Measurement::t, "Sample time t_k [s].");
  me.def_readwrite("period", &Measurement::period, "Control period T_c of the loop [s].");
  eigen_field(me, "q", &Measurement::q, "Measured pose [m, rad] (delayed, noisy).");
  me.def_readwrite("has_velocity", &Measurement::has_velocity,
                   "True when the scenario measures the body velocity.");
  me.def_property(
      "nu",
      [](const Measurement& x) -> py::object {
        if (!x.has_velocity) return py::none();
        return py::cast(Vector6(x.nu));
      },
      [](Measurement& x, const py::object& value) {
        x.has_velocity = !value.is_none();
        x.nu = x.has_velocity ? to_eigen<Vector6>(value, "nu") : Vector6::Zero();
      },
      "Measured body velocity [m/s, rad/s], or None where the scenario does not measure it "
      "(Scenario.measure_velocity).");
  me.def_property(
      "q_desired", [](const Measurement& x) { return Vector6(x.desired.pose); },
      [](Measurement& x, const py::object& v) {
        x.desired.pose = to_eigen<Vector6>(v, "q_desired");
      },
      "q_d(t_k) [m, rad].");
  me.def_property(
      "q_desired_dot", [](const Measurement& x) { return Vector6(x.desired.velocity); },
      [](Measurement& x, const py::object& v) {
        x.desired.velocity = to_eigen<Vector6>(v, "q_desired_dot");
      },
      "dq_d/dt(t_k) [m/s, rad/s].");
  me.def_property(
      "q_desired_ddot", [](const Measurement& x) { return Vector6(x.desired.acceleration); },
      [](Measurement& x, const py::object& v) {
        x.desired.acceleration = to_eigen<Vector6>(v, "q_desired_ddot");
      },
      "d^2q_d/dt^2(t_k) [m/s^2, rad/s^2].");
  me.def_property(
      "eta_lower", [](const Measurement& x) { return Vector6(x.funnel.lower); },
      [](Measurement& x, const py::object& v) {
        x.funnel.lower = to_eigen<Vector6>(v, "eta_lower");
      },
      "Lower funnel bound eta_l(t_k) of the error e = q - q_d [m, rad].");
  me.def_property(
      "eta_upper", [](const Measurement& x) { return Vector6(x.funnel.upper); },
      [](Measurement& x, const py::object& v) {
        x.funnel.upper = to_eigen<Vector6>(v, "eta_upper");
      },
      "Upper funnel bound eta_u(t_k) [m, rad].");
  me.def_readwrite("funnel", &Measurement::funnel,
                   "The whole FunnelState at t_k (bounds and their derivatives).");
  eigen_field(me, "tau_applied_previous", &Measurement::tau_applied_previous,
              "tau_s applied over the previous period (zeros at first) [N, N m].");
  me.def(
      "__repr__",
      [](const Measurement& x) {
        return "Measurement(t=" + detail::format_number(x.t) +
               ", period=" + detail::format_number(x.period) + ")";
      },
      "t and period.");

  py::class_<Controller, PyController, std::shared_ptr<Controller>> c(
      m, "Controller",
      "Base of every controller: subclass it and implement reset(self, scenario) and "
      "update(self, t, measurement) -> tau (6 floats, N and N m, before the saturation (3)); "
      "call super().__init__() in __init__. update() is called once per control period "
      "(Scenario.control_period, or every dt where it is 0); tau is held in between. An "
      "exception, a non-finite tau or a wrong shape ends the run with Status.controller_error. "
      "Override enforces_funnel() to return True to stop the run at a funnel breach.");
  c.def(py::init<>(), "A controller (for subclasses).");
  c.def("name", &Controller::name,
        "A name for results and tables (default: the class name for Python subclasses).");
  c.def("update", &Controller::update, py::arg("t"), py::arg("measurement"),
        "tau_k (6 floats) from the Measurement at the sample time t.");
  c.def("enforces_funnel", &Controller::enforces_funnel,
        "True when a funnel breach must stop the run (default False: reported in the metrics).");

  py::class_<BuiltinController, Controller, std::shared_ptr<BuiltinController>> b(
      m, "BuiltinController",
      "A built-in law (NFRLC family or PD): its states are blocks of the closed-loop state in the "
      "continuous mode (docs/spec.md §3); in the digital mode one RK4 step of T_c of the "
      "controller's ODE "
      "per update with the measurement held.");
  b.def_property_readonly("kind", &BuiltinController::kind, "The ControllerKind.");
  b.def_property_readonly("gains", &BuiltinController::gains,
                          "The gains in use (the scenario's after reset()).");
  b.def(
      "controller_state",
      [](const BuiltinController& x) {
        return to_numpy(x.controller_state().data() + layout::l1, layout::size - layout::l1, 1);
      },
      "Digital mode: the controller's states [l1, l2, vec W, vec V, vec F, p_hat] (copy).");
  b.def(
      "__copy__", [](const BuiltinController& x) { return make_controller(x.kind()); },
      "A fresh controller of the same kind.");
  b.def(
      "__deepcopy__",
      [](const BuiltinController& x, py::dict) { return make_controller(x.kind()); },
      py::arg("memo"), "A fresh controller of the same kind (states are set by reset()).");
  b.def(
      "__reduce__",
      [](const BuiltinController& x) -> py::tuple {
        // the class of the kind (its constructor takes no argument): no Python package needed
        py::object cls;
        switch (x.kind()) {
          case ControllerKind::nfrlc:
            cls = py::type::of<NfrlcController>();
            break;
          case ControllerKind::ppc_mnn:
            cls = py::type::of<PpcMnnController>();
            break;
          case ControllerKind::nppofc:
            cls = py::type::of<NppofcController>();
            break;
          case ControllerKind::pd:
            cls = py::type::of<PdController>();
            break;
        }
        return py::make_tuple(cls, py::tuple());
      },
      "Pickles as a fresh controller of the same kind.");
  py::class_<FunnelController, BuiltinController, std::shared_ptr<FunnelController>>(
      m, "FunnelController",
      "The NFRLC family (nfrlc, ppc_mnn, nppofc): funnel, transformation (8)-(12), HGO "
      "(21)-(22), actor (18), critic (25)-(29), control law (30)-(31), adaptive laws (32)-(35).")
      .def(py::init<ControllerKind>(), py::arg("kind"),
           "kind: nfrlc, ppc_mnn or nppofc (ValueError for pd).");
  py::class_<NfrlcController, FunnelController, std::shared_ptr<NfrlcController>>(
      m, "NfrlcController", "The paper's NFRLC, Eq. (30)-(35).")
      .def(py::init<>(), "Gains from the scenario at reset().");
  py::class_<PpcMnnController, FunnelController, std::shared_ptr<PpcMnnController>>(
      m, "PpcMnnController",
      "PPC-MNN (docs/spec.md §4, the paper's [6]): the NFRLC without critic.")
      .def(py::init<>(), "Gains from the scenario at reset().");
  py::class_<NppofcController, FunnelController, std::shared_ptr<NppofcController>>(
      m, "NppofcController",
      "NPPOFC (docs/spec.md §4): PPC-MNN with epsilon := e; funnel not enforced.")
      .def(py::init<>(), "Gains from the scenario at reset().");
  py::class_<PdController, BuiltinController, std::shared_ptr<PdController>>(
      m, "PdController",
      "The saturated PD floor tau = J^T(-K_P e - K_D l2/k_o) on the HGO rate estimate.")
      .def(py::init<>(), "Gains from the scenario at reset().");
  py::class_<ExternalController, Controller, std::shared_ptr<ExternalController>>(
      m, "ExternalController",
      "The controller of a loop driven from outside (ClosedLoop.start_external() and apply(), "
      "e.g. a learning agent): never updated by such a loop.")
      .def(py::init<std::string>(), py::arg("name") = "external", "A name for results.");
  py::class_<PluginController, Controller, std::shared_ptr<PluginController>> plugin(
      m, "PluginController",
      "A controller from a C++ plugin library (auvfunnel/plugin.hpp, "
      "AUVFUNNEL_CONTROLLER_PLUGIN): written and built in C++ only, run at native speed (no "
      "GIL in its update). A copy or an unpickled one is a fresh controller from the same "
      "library and options. ValueError when the library cannot be loaded, is not a plugin, was "
      "built against other headers, or its controller cannot be made.");
  plugin.def(py::init<std::string, std::string>(), py::arg("path"), py::arg("options") = "",
             "path: the shared library; options: a string handed to the plugin's constructor.");
  plugin.def_property_readonly("path", &PluginController::path, "The library's path.");
  plugin.def_property_readonly("options", &PluginController::options,
                               "The options it was made with.");
  auto fresh = [](const PluginController& x) {
    return std::make_shared<PluginController>(x.path(), x.options());
  };
  plugin.def("__copy__", fresh, "A fresh controller from the same library and options.");
  plugin.def(
      "__deepcopy__", [fresh](const PluginController& x, py::dict) { return fresh(x); },
      py::arg("memo"), "A fresh controller from the same library and options.");
  plugin.def(
      "__reduce__",
      [](const PluginController& x) {
        return py::make_tuple(py::type::of<PluginController>(),
                              py::make_tuple(x.path(), x.options()));
      },
      "Pickles as its library's path and options.");
  plugin.def(
      "__repr__",
      [](const PluginController& x) {
        return "PluginController(" + py::repr(py::str(x.path())).cast<std::string>() + ", " +
               py::repr(py::str(x.options())).cast<std::string>() + ")";
      },
      "The path and options.");
  m.def("make_controller", &make_controller, py::arg("kind"),
        "A new built-in controller of that ControllerKind.");
}

// After bind_closed_loop: the signatures name Scenario.
void bind_controller_interface(py::module_& m) {
  auto c =
      py::reinterpret_borrow<py::class_<Controller, PyController, std::shared_ptr<Controller>>>(
          m.attr("Controller"));
  c.def("reset", &Controller::reset, py::arg("scenario"),
        "Called once before a run with its Scenario: set the internal states.");
}

}  // namespace auvfunnel::bindings
