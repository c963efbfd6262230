#include "auvfunnel/actor_network.hpp"
#include "auvfunnel/critic_network.hpp"
#include "auvfunnel/simd_target.hpp"
#include "bind_helpers.hpp"

namespace auvfunnel::bindings {

void bind_networks(py::module_& m) {
  m.def("simd_target", &simd_target,
        "'avx2' or 'portable': the code path of the input-layer kernels (V_hat^T x_hat and the "
        "RK4 update of V_hat) on this machine. AUVFUNNEL_SIMD=portable, set before import, forces "
        "the portable one; both give the same bits.");
  py::class_<ActorParameters> ap(m, "ActorParameters",
                                 "Actor adaptation gains (32)-(33): Gamma_w = gamma_w I_7, "
                                 "Gamma_v = gamma_v I_79.");
  ap.def(py::init<>(), "The paper's values.");
  ap.def_readwrite("gamma_w", &ActorParameters::gamma_w, "gamma_w >= 0 [-].");
  ap.def_readwrite("delta_w", &ActorParameters::delta_w, "delta_w >= 0 [-].");
  ap.def_readwrite("gamma_v", &ActorParameters::gamma_v, "gamma_v >= 0 [-].");
  ap.def_readwrite("delta_v", &ActorParameters::delta_v, "delta_v >= 0 [-].");
  ap.def("validate", &ActorParameters::validate, "Raise ValueError naming the invalid field.");
  add_repr(ap, "ActorParameters");

  py::class_<ActorState> as(m, "ActorState", "Quantities of the MNN (18) at one input.");
  as.def(py::init<>(), "Uninitialised values.");
  eigen_field(as, "xi", &ActorState::xi, "V^T x_hat.");
  eigen_field(as, "sigma", &ActorState::sigma, "[1, sigma_bar(xi)] (7).");
  eigen_field(as, "sigma_prime_diagonal", &ActorState::sigma_prime_diagonal,
              "sigma_bar (1 - sigma_bar) (6).");
  eigen_field(as, "sigma_prime_xi", &ActorState::sigma_prime_xi, "sigma' V^T x_hat (7).");
  eigen_field(as, "output", &ActorState::output, "W^T sigma (6).");

  py::class_<ActorNetwork>(m, "ActorNetwork", "The multilayer NN (18) and its laws (32)-(33).")
      .def(py::init<const ActorParameters&>(), py::arg("parameters") = ActorParameters{},
           "Validate the parameters (ValueError).")
      .def_property_readonly("parameters", &ActorNetwork::parameters, "The parameters.")
      .def_static("logistic", &ActorNetwork::logistic, py::arg("xi"),
                  "Overflow-free 1/(1 + exp(-xi)).")
      .def_static(
          "evaluate",
          [](const NetworkInput& x, const OutputWeights& W, const InputWeights& V) {
            ActorState s;
            ActorNetwork::evaluate(x, ConstOutputWeightsMap(W.data()),
                                   ConstInputWeightsMap(V.data()), s);
            return s;
          },
          py::arg("x_hat"), py::arg("W"), py::arg("V"), "ActorState of (18) at x_hat.")
      .def_static("sigma_prime", &ActorNetwork::sigma_prime, py::arg("state"),
                  "sigma' as the 7x6 matrix [0; diag(sigma_bar (1 - sigma_bar))].")
      .def(
          "weight_derivatives",
          [](const ActorNetwork& a, const NetworkInput& x, const ActorState& s, const Vector6& sx,
             const OutputWeights& W, const InputWeights& V) {
            OutputWeights wd;
            InputWeights vd;
            a.weight_derivatives(x, s, sx, ConstOutputWeightsMap(W.data()),
                                 ConstInputWeightsMap(V.data()), OutputWeightsMap(wd.data()),
                                 InputWeightsMap(vd.data()));
            return py::make_tuple(wd, vd);
          },
          py::arg("x_hat"), py::arg("state"), py::arg("reinforcement"), py::arg("W"), py::arg("V"),
          "(W_dot, V_dot) of Eq. (32)-(33).");

  py::class_<CriticParameters> cp(m, "CriticParameters",
                                  "Critic IT2FNN (25)-(26), (34). Defaults: the paper's values.");
  cp.def(py::init<>(), "The paper's values.");
  cp.def_readwrite("sigma_upper", &CriticParameters::sigma_upper, "Upper width > 0 [-].");
  cp.def_readwrite("sigma_lower", &CriticParameters::sigma_lower, "Lower width > 0 [-].");
  eigen_field(cp, "critic_means", &CriticParameters::critic_means, "m_j per rule [-].");
  cp.def_readwrite("gamma_f", &CriticParameters::gamma_f, "gamma_f >= 0 [-].");
  cp.def_readwrite("delta_f", &CriticParameters::delta_f, "delta_f >= 0 [-].");
  cp.def_readwrite("firing_error_only", &CriticParameters::firing_error_only,
                   "Ablation (default False, the paper): the memberships (25) over all 79 inputs; "
                   "True: over the error block epsilon (x_hat entries 1..6) only.");
  cp.def("validate", &CriticParameters::validate, "Raise ValueError naming the invalid field.");
  add_repr(cp, "CriticParameters");

  py::class_<CriticState> cs(m, "CriticState", "Quantities of the IT2FNN at one input.");
  cs.def(py::init<>(), "Uninitialised values.");
  eigen_field(cs, "sigma_f", &CriticState::sigma_f, "Normalised firing strengths (12).");
  eigen_field(cs, "output", &CriticState::output, "0.5 F^T sigma_f, Eq. (26).");

  py::class_<CriticNetwork>(m, "CriticNetwork", "The IT2FNN critic (25)-(26) and its law (34).")
      .def(py::init<const CriticParameters&>(), py::arg("parameters") = CriticParameters{},
           "Validate the parameters (ValueError).")
      .def_property_readonly("parameters", &CriticNetwork::parameters, "The parameters.")
      .def(
          "firing_strengths",
          [](const CriticNetwork& c, const NetworkInput& x) {
            FiringVector f;
            c.firing_strengths(x, f);
            return f;
          },
          py::arg("x_hat"), "Normalised firing strengths [lower; upper] in the log domain.")
      .def(
          "evaluate",
          [](const CriticNetwork& c, const NetworkInput& x, const CriticWeights& F) {
            CriticState s;
            c.evaluate(x, ConstCriticWeightsMap(F.data()), s);
            return s;
          },
          py::arg("x_hat"), py::arg("F"), "CriticState at x_hat.")
      .def(
          "weight_derivative",
          [](const CriticNetwork& c, const CriticState& s, double norm, const Vector6& out,
             const CriticWeights& F) {
            CriticWeights fd;
            c.weight_derivative(s, norm, out, ConstCriticWeightsMap(F.data()),
                                CriticWeightsMap(fd.data()));
            return fd;
          },
          py::arg("state"), py::arg("filtered_error_norm"), py::arg("actor_output"), py::arg("F"),
          "F_dot of Eq. (34).");
  m.def("reinforcement_signal", &reinforcement_signal, py::arg("filtered_error"),
        py::arg("critic_output"), "S_x = eps_f + ||eps_f|| (0.5 F^T sigma_f), Eq. (29).");
}

}  // namespace auvfunnel::bindings
