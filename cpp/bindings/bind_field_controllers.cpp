// The field's controllers (field_controllers.hpp, docs/controllers.md): their parameters field by
// field, the controllers as subclasses of Controller (the loop calls them without the GIL).
#include "auvfunnel/field_controllers.hpp"
#include "bind_helpers.hpp"

namespace auvfunnel::bindings {

namespace {

template <typename Parameters>
VelocitySource source_from(const py::object& value) {
  if (py::isinstance<py::str>(value)) {
    const std::string name = value.cast<std::string>();
    for (VelocitySource s :
         {VelocitySource::automatic, VelocitySource::measured, VelocitySource::observer})
      if (name == velocity_source_name(s)) return s;
    throw py::value_error("velocity_source: expected 'automatic', 'measured' or 'observer', got '" +
                          name + "'");
  }
  return value.cast<VelocitySource>();
}

template <typename Parameters, typename Class>
void bind_source_and_observer(Class& cls) {
  cls.def_property(
      "velocity_source", [](const Parameters& p) { return p.velocity_source; },
      [](Parameters& p, const py::object& value) {
        p.velocity_source = source_from<Parameters>(value);
      },
      "Where e_dot comes from: VelocitySource (or its name): automatic (measured where the "
      "scenario measures nu, else the observer), measured, observer.");
  cls.def_readwrite("observer", &Parameters::observer,
                    "ObserverParameters of an estimated e_dot (default k_o = 0.05 s, lambda_1 = "
                    "2: a double pole at -20 rad/s).");
}

template <typename ControllerType, typename Parameters, typename Class>
void bind_common(Class& cls) {
  cls.def(py::init<const Parameters&>(), py::arg("parameters") = Parameters{},
          "The law with these parameters (validated: ValueError naming the field).");
  cls.def_property_readonly(
      "parameters", [](const ControllerType& c) { return c.parameters(); },
      "The parameters (a copy).");
  cls.def_property_readonly(
      "uses_observer", [](const ControllerType& c) { return c.error_rate().uses_observer(); },
      "True when e_dot comes from the observer (after reset, i.e. once a loop holds it).");
  cls.def(
      "observer_state",
      [](const ControllerType& c) {
        Eigen::Matrix<double, 6, 2> out;
        out.col(0) = c.error_rate().l1();
        out.col(1) = c.error_rate().l2();
        return out;
      },
      "The observer's (l1, l2) as a (6, 2) array (zeros with a measured velocity).");
  cls.def(
      "__copy__",
      [](const ControllerType& c) { return std::make_shared<ControllerType>(c.parameters()); },
      "A fresh controller with the same parameters (its states are set by reset()).");
  cls.def(
      "__deepcopy__",
      [](const ControllerType& c, py::dict) {
        return std::make_shared<ControllerType>(c.parameters());
      },
      py::arg("memo"), "A fresh controller with the same parameters.");
  cls.def(
      "__reduce__",
      [](const py::object& self) {
        return py::make_tuple(py::type::of(self),
                              py::make_tuple(self.cast<const ControllerType&>().parameters()));
      },
      "Pickled as its class and parameters (a fresh controller where it lands).");
}

}  // namespace

void bind_field_controllers(py::module_& m) {
  py::enum_<VelocitySource>(m, "VelocitySource",
                            "Where a field law takes the error rate e_dot = J(q) nu - q_d_dot "
                            "from (docs/controllers.md).")
      .value("automatic", VelocitySource::automatic,
             "Measured where the scenario measures nu (Scenario.measure_velocity), else observer.")
      .value("measured", VelocitySource::measured,
             "From the measured nu (a scenario that does not measure it is refused).")
      .value("observer", VelocitySource::observer,
             "l2/k_o of the high-gain observer (21)-(22) fed with e, one RK4 step per period.");

  py::class_<LcPpcParameters> lp(
      m, "LcPpcParameters",
      "Gains of low-complexity prescribed-performance control (Bechlioulis & Rovithakis, "
      "Automatica 2014): alpha = -k_position T(xi_1), u = -k_velocity T(xi_2), T(xi) = "
      "ln((1+xi)/(1-xi)), the velocity error in rho_v(t) = (rho_v0 - rho_vinf) exp(-l t) + "
      "rho_vinf.");
  lp.def(py::init<>(), "The defaults (docs/controllers.md).");
  eigen_field(lp, "k_position", &LcPpcParameters::k_position,
              "k_1 > 0 of the virtual rate alpha = -k_1 T(xi_1) [m/s, rad/s].");
  eigen_field(lp, "k_velocity", &LcPpcParameters::k_velocity,
              "k_2 > 0 of u = -k_2 T(xi_2) [N, N m].");
  eigen_field(lp, "velocity_funnel_initial", &LcPpcParameters::velocity_funnel_initial,
              "rho_v(0) >= rho_v(inf); must exceed |e_v(0)| [m/s, rad/s].");
  eigen_field(lp, "velocity_funnel_final", &LcPpcParameters::velocity_funnel_final,
              "rho_v(inf) > 0 [m/s, rad/s].");
  eigen_field(lp, "velocity_funnel_rate", &LcPpcParameters::velocity_funnel_rate,
              "l > 0, the decay rate of rho_v [1/s].");
  bind_source_and_observer<LcPpcParameters>(lp);
  lp.def("validate", &LcPpcParameters::validate, "Raise ValueError naming the invalid field.");
  add_repr(lp, "LcPpcParameters");
  add_pickle<LcPpcParameters>(lp);

  py::class_<FunnelControlParameters> fp(
      m, "FunnelControlParameters",
      "Gains of the derivative-feedback funnel controller (Hackl et al., SIAM J. Control Optim. "
      "2013): u = -gain_position k_0^2 e~ - gain_rate k_1 e~_dot, k_0 = 1/(1 - |e~|/w), k_1 = "
      "1/(1 - |e~_dot|/psi_1(t)).");
  fp.def(py::init<>(), "The defaults (docs/controllers.md).");
  eigen_field(fp, "gain_position", &FunnelControlParameters::gain_position,
              "g_0 > 0 scaling k_0^2 e~ (1: the paper's law) [N/m, N m/rad].");
  eigen_field(fp, "gain_rate", &FunnelControlParameters::gain_rate,
              "g_1 > 0 scaling k_1 e~_dot (1: the paper's law) [N s/m, N m s/rad].");
  eigen_field(fp, "rate_funnel_initial", &FunnelControlParameters::rate_funnel_initial,
              "psi_1(0) >= psi_1(inf); must exceed |e~_dot(0)| [m/s, rad/s].");
  eigen_field(fp, "rate_funnel_final", &FunnelControlParameters::rate_funnel_final,
              "psi_1(inf) > 0 [m/s, rad/s].");
  eigen_field(fp, "rate_funnel_rate", &FunnelControlParameters::rate_funnel_rate,
              "Decay rate of psi_1 [1/s].");
  bind_source_and_observer<FunnelControlParameters>(fp);
  fp.def("validate", &FunnelControlParameters::validate,
         "Raise ValueError naming the invalid field.");
  add_repr(fp, "FunnelControlParameters");
  add_pickle<FunnelControlParameters>(fp);

  py::class_<BacksteppingParameters> bp(
      m, "BacksteppingParameters",
      "Gains of nonlinear backstepping on the nominal model (Fossen 2011, Ch. 13.3): tau = M "
      "nu_r_dot + C(nu) nu_r + D nu_r + g(q) - J^T K_p z_1 - K_d z_2.");
  bp.def(py::init<>(), "The defaults (docs/controllers.md).");
  eigen_field(bp, "lambda_error", &BacksteppingParameters::lambda_error,
              "diag(Lambda) > 0 of q_r_dot = q_d_dot - Lambda e [1/s].");
  eigen_field(bp, "k_p", &BacksteppingParameters::k_p, "diag(K_p) >= 0 [N/m, N m/rad].");
  eigen_field(bp, "k_d", &BacksteppingParameters::k_d, "diag(K_d) > 0 [N s/m, N m s/rad].");
  bind_source_and_observer<BacksteppingParameters>(bp);
  bp.def_readwrite("model_from_scenario", &BacksteppingParameters::model_from_scenario,
                   "True: the model is the scenario's vehicle; False: `model`.");
  bp.def_readwrite("model", &BacksteppingParameters::model,
                   "VehicleParameters of the nominal model where model_from_scenario is False.");
  bp.def("validate", &BacksteppingParameters::validate,
         "Raise ValueError naming the invalid field.");
  add_repr(bp, "BacksteppingParameters");
  add_pickle<BacksteppingParameters>(bp);

  py::class_<LcPpcController, Controller, std::shared_ptr<LcPpcController>> lc(
      m, "LcPpcController",
      "Low-complexity prescribed-performance control (Bechlioulis & Rovithakis 2014), a "
      "Controller of the digital loop: no model, no approximator; the position funnel is "
      "enforced, a velocity error outside its funnel ends the run with controller_error.");
  bind_common<LcPpcController, LcPpcParameters>(lc);

  py::class_<FunnelDerivativeController, Controller, std::shared_ptr<FunnelDerivativeController>>
      fc(m, "FunnelDerivativeController",
         "The derivative-feedback funnel controller (Hackl et al. 2013), a Controller of the "
         "digital loop: gains k_0, k_1 grow as e~ and e~_dot near their funnels.");
  bind_common<FunnelDerivativeController, FunnelControlParameters>(fc);
  fc.def_property_readonly(
      "k0", [](const FunnelDerivativeController& c) { return Vector6(c.k0()); },
      "k_0 of the last update (ones before the first).");
  fc.def_property_readonly(
      "k1", [](const FunnelDerivativeController& c) { return Vector6(c.k1()); },
      "k_1 of the last update (ones before the first).");

  py::class_<BacksteppingController, Controller, std::shared_ptr<BacksteppingController>> bc(
      m, "BacksteppingController",
      "Nonlinear backstepping on the nominal model (Fossen 2011, Ch. 13.3), a Controller of the "
      "digital loop: M, C(nu), D and g(q) of the model, without its unmodelled drag and the "
      "current; the funnel is monitored, not enforced.");
  bind_common<BacksteppingController, BacksteppingParameters>(bc);

  m.def(
      "kinematics_derivative_times",
      [](const Vector6& q, const Vector6& nu, const Vector6& nu_r) {
        Attitude attitude;
        attitude.set(q);
        if (attitude.singular())
          throw py::value_error("q: the attitude is singular (|cos theta| < 1e-6)");
        Kinematics k;
        k.set(attitude);
        return kinematics_derivative_times(attitude, k, nu, nu_r);
      },
      py::arg("q"), py::arg("nu"), py::arg("nu_r"),
      "J_dot(q, nu) nu_r, the time derivative of J(q) along body velocity nu applied to nu_r.");
}

}  // namespace auvfunnel::bindings
