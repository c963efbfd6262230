#include "auvfunnel/observer.hpp"
#include "bind_helpers.hpp"

namespace auvfunnel::bindings {

void bind_observer(py::module_& m) {
  py::class_<ObserverParameters> p(m, "ObserverParameters",
                                   "High-gain observer (21)-(22). Defaults: k_o = lambda_1 = 10.");
  p.def(py::init<>(), "The paper's values.");
  p.def_readwrite("k_o", &ObserverParameters::k_o, "k_o > 0 [s].");
  p.def_readwrite("lambda_1", &ObserverParameters::lambda_1, "lambda_1 > 0 [-].");
  p.def("validate", &ObserverParameters::validate, "Raise ValueError naming the invalid field.");
  p.def("fastest_pole", &ObserverParameters::fastest_pole,
        "Magnitude of the fastest observer pole [rad/s].");
  add_repr(p, "ObserverParameters");
  add_pickle<ObserverParameters>(p);

  py::class_<HighGainObserver>(m, "HighGainObserver",
                               "k_o l1' = l2, k_o l2' = -lambda_1 l2 - l1 + eps, Eq. (21)-(22).")
      .def(py::init<const ObserverParameters&>(), py::arg("parameters") = ObserverParameters{},
           "Validate the parameters (ValueError).")
      .def_property_readonly("parameters", &HighGainObserver::parameters, "The parameters.")
      .def(
          "derivative",
          [](const HighGainObserver& o, const Vector6& l1, const Vector6& l2, const Vector6& eps) {
            Vector6 d1, d2;
            o.derivative(l1, l2, eps, d1, d2);
            return py::make_tuple(d1, d2);
          },
          py::arg("l1"), py::arg("l2"), py::arg("epsilon"), "(l1_dot, l2_dot), Eq. (21)-(22).")
      .def("rate_estimate", &HighGainObserver::rate_estimate, py::arg("l2"),
           "l2/k_o, the estimate of d epsilon/dt (Lemma 1).");
}

}  // namespace auvfunnel::bindings
