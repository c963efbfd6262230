#include "auvfunnel/funnel.hpp"
#include "bind_helpers.hpp"

namespace auvfunnel::bindings {

void bind_funnel(py::module_& m) {
  py::class_<FunnelParameters> p(m, "FunnelParameters",
                                 "Funnel of Section II-C: eta = (eta_0 - eta_inf) exp(-a t) + "
                                 "eta_inf, eta_l = -alpha eta, eta_u = beta eta. Defaults: "
                                 "Scenario 1.");
  p.def(py::init<>(), "Scenario 1 values.");
  eigen_field(p, "eta_0", &FunnelParameters::eta_0, "eta_0 > eta_inf [m, rad].");
  eigen_field(p, "eta_inf", &FunnelParameters::eta_inf, "eta_inf > 0 [m, rad].");
  eigen_field(p, "a", &FunnelParameters::a, "a > 0, decay rate [1/s].");
  eigen_field(p, "alpha", &FunnelParameters::alpha, "alpha > 0 of eta_l = -alpha eta [-].");
  eigen_field(p, "beta", &FunnelParameters::beta, "beta > 0 of eta_u = beta eta [-].");
  p.def("validate", &FunnelParameters::validate, "Raise ValueError naming the invalid field.");
  add_repr(p, "FunnelParameters");

  py::class_<FunnelState> s(m, "FunnelState", "eta, eta_l, eta_u and their derivatives.");
  s.def(py::init<>(), "Uninitialised values.");
  eigen_field(s, "eta", &FunnelState::eta, "eta(t).");
  eigen_field(s, "eta_dot", &FunnelState::eta_dot, "d eta/dt.");
  eigen_field(s, "eta_ddot", &FunnelState::eta_ddot, "d^2 eta/dt^2.");
  eigen_field(s, "lower", &FunnelState::lower, "eta_l = -alpha eta.");
  eigen_field(s, "lower_dot", &FunnelState::lower_dot, "d eta_l/dt.");
  eigen_field(s, "lower_ddot", &FunnelState::lower_ddot, "d^2 eta_l/dt^2.");
  eigen_field(s, "upper", &FunnelState::upper, "eta_u = beta eta.");
  eigen_field(s, "upper_dot", &FunnelState::upper_dot, "d eta_u/dt.");
  eigen_field(s, "upper_ddot", &FunnelState::upper_ddot, "d^2 eta_u/dt^2.");

  py::class_<Funnel>(m, "Funnel", "The performance funnel (Section II-C).")
      .def(py::init<const FunnelParameters&>(), py::arg("parameters") = FunnelParameters{},
           "Validate the parameters (ValueError).")
      .def_property_readonly("parameters", &Funnel::parameters, "The funnel's parameters.")
      .def(
          "evaluate",
          [](const Funnel& f, double t) {
            FunnelState out;
            f.evaluate(t, out);
            return out;
          },
          py::arg("t"), "FunnelState at t (exact derivatives).");

  py::class_<TransformState> tr(m, "TransformState", "Quantities of the transformation (8)-(12).");
  tr.def(py::init<>(), "Uninitialised values.");
  eigen_field(tr, "z", &TransformState::z, "(pi/2)(2e - eta_u - eta_l)/(eta_u - eta_l).");
  eigen_field(tr, "epsilon", &TransformState::epsilon, "epsilon_e = tan z, Eq. (8).");
  eigen_field(tr, "T", &TransformState::T, "d eps/d e, Eq. (10).");
  eigen_field(tr, "d_eps_d_upper", &TransformState::d_eps_d_upper, "d eps/d eta_u.");
  eigen_field(tr, "d_eps_d_lower", &TransformState::d_eps_d_lower, "d eps/d eta_l.");
  eigen_field(tr, "Psi", &TransformState::Psi, "Psi of Eq. (9).");

  py::class_<ErrorTransform>(m, "ErrorTransform",
                             "The transformation epsilon = rho^-1(e) of (7)-(12).")
      .def_static(
          "evaluate",
          [](const py::object& e, const FunnelState& f) {
            TransformState out;
            const int axis = ErrorTransform::evaluate(to_eigen<Vector6>(e, "e"), f, out);
            return py::make_tuple(out, axis);
          },
          py::arg("e"), py::arg("funnel"),
          "(TransformState, breach_axis): breach_axis is the first axis with |z| >= pi/2 "
          "(then the state is incomplete), or -1.")
      .def_static("inverse", &ErrorTransform::inverse, py::arg("epsilon"), py::arg("funnel"),
                  "e = rho(epsilon), Eq. (7).");
}

}  // namespace auvfunnel::bindings
