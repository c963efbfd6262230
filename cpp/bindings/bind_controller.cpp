#include "auvfunnel/controller.hpp"
#include "bind_helpers.hpp"

namespace auvfunnel::bindings {

void bind_controller(py::module_& m) {
  py::enum_<ControllerKind>(m, "ControllerKind", "Which controller closes the loop (SPEC 2, 4).")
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
  n.def("validate", &NfrlcParameters::validate, "Raise ValueError naming the invalid field.");
  add_repr(n, "NfrlcParameters",
           {"lambda_epsilon", "k_p", "k_robust", "c_r", "q_gain", "theta", "p0"});

  py::class_<PdParameters> pd(m, "PdParameters",
                              "Gains of the PD floor tau = J^T(-K_P e - K_D l2/k_o).");
  pd.def(py::init<>(), "Default PD gains.");
  eigen_field(pd, "pd_kp", &PdParameters::pd_kp, "K_P >= 0 [N/m, N m/rad].");
  eigen_field(pd, "pd_kd", &PdParameters::pd_kd, "K_D >= 0 [N s/m, N m s/rad].");
  pd.def("validate", &PdParameters::validate, "Raise ValueError naming the invalid field.");
  add_repr(pd, "PdParameters", {"pd_kp", "pd_kd"});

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
  add_repr(g, "ControllerGains", {"funnel", "observer", "actor", "critic", "nfrlc", "pd"});
}

}  // namespace auvfunnel::bindings
