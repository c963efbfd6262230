#include "auvfunnel/thrusters.hpp"
#include "bind_helpers.hpp"

namespace auvfunnel::bindings {

namespace {
ThrusterVector to_thruster_vector(const Eigen::VectorXd& v, const char* field) {
  if (v.size() < 1 || v.size() > kMaxThrusters)
    throw py::value_error(std::string(field) + ": expected 1 to 16 entries, got " +
                          std::to_string(v.size()));
  ThrusterVector out(v.size());
  for (Eigen::Index i = 0; i < v.size(); ++i) out(i) = v(i);
  return out;
}
}  // namespace

ThrusterVector thruster_vector_from(const Eigen::VectorXd& v, const char* field) {
  return to_thruster_vector(v, field);
}

void bind_thrusters(py::module_& m) {
  py::enum_<ThrusterDynamics>(m, "ThrusterDynamics",
                              "Dynamics from a thruster's static force F(u) to the force it "
                              "delivers.")
      .value("none", ThrusterDynamics::none, "The static force at once.")
      .value("first_order", ThrusterDynamics::first_order, "T f_dot = F(u) - f.")
      .value("transfer_function", ThrusterDynamics::transfer_function,
             "f = K(s) F(u), K a given rational function with K(0) = 1.");

  py::class_<ThrusterParameters> t(
      m, "ThrusterParameters",
      "One thruster in the body frame of Eq. (1)-(2) (x forward, y starboard, z down): its column "
      "of the allocation matrix is [d; r x d].");
  t.def(py::init<>(), "A unit thruster at the origin pointing forward (+-1 N).");
  t.def_readwrite("name", &ThrusterParameters::name, "Label used in messages and plots.");
  eigen_field(t, "position", &ThrusterParameters::position,
              "r_i, where the thrust acts, body frame [m].");
  eigen_field(t, "direction", &ThrusterParameters::direction,
              "d_i, unit direction of positive thrust, body frame (unit length within 1e-9).");
  t.def_readwrite("max_forward", &ThrusterParameters::max_forward,
                  "Largest forward force, > 0 [N].");
  t.def_readwrite("max_reverse", &ThrusterParameters::max_reverse,
                  "Largest reverse force, < 0 [N].");
  t.def_readwrite("force_curve", &ThrusterParameters::force_curve,
                  "Coefficients (c_1, c_3, c_5, ...) of the odd polynomial F(u) of the "
                  "normalised command u in [-1, 1], in N; empty: the command is the force.");
  t.def_readwrite("dynamics", &ThrusterParameters::dynamics,
                  "ThrusterDynamics from the static force to the delivered force.");
  t.def_readwrite("time_constant", &ThrusterParameters::time_constant,
                  "T of the first-order dynamics, > 0 [s].");
  t.def_readwrite("numerator", &ThrusterParameters::numerator,
                  "Numerator of K(s), highest power first.");
  t.def_readwrite("denominator", &ThrusterParameters::denominator,
                  "Denominator of K(s), highest power first (degree 1-4, K(0) = 1, stable).");
  t.def_readwrite("dead_band", &ThrusterParameters::dead_band,
                  "Commands with |u| below it give no force (u with a force curve, else N).");
  t.def("validate", &ThrusterParameters::validate, py::arg("index") = 0,
        "Raise ValueError naming the thruster and the invalid field.");
  add_repr(t, "ThrusterParameters");
  add_pickle<ThrusterParameters>(t);

  py::enum_<AllocationMethod>(m, "AllocationMethod", "How tau is shared among the thrusters.")
      .value("pseudo_inverse_clipped", AllocationMethod::pseudo_inverse_clipped,
             "f = B^+ tau, each f_i clipped to its limits.")
      .value("pseudo_inverse_scaled", AllocationMethod::pseudo_inverse_scaled,
             "f = B^+ tau scaled down uniformly until no thruster exceeds its limit (the "
             "direction of tau kept).")
      .value("constrained_least_squares", AllocationMethod::constrained_least_squares,
             "min |B f - tau|^2 + lambda |f|^2 subject to the limits (active set).");

  py::class_<AllocationSettings> a(m, "AllocationSettings",
                                   "Settings of the control allocation (per scenario).");
  a.def(py::init<>(), "Constrained least squares, lambda = 1e-5, 64 iterations.");
  a.def_readwrite("method", &AllocationSettings::method, "The AllocationMethod.");
  a.def_readwrite("regularization", &AllocationSettings::regularization,
                  "lambda >= 0, weight of |f|^2 in the constrained least squares [-].");
  a.def_readwrite("max_iterations", &AllocationSettings::max_iterations,
                  "Most active-set iterations per allocation (>= 1).");
  a.def("validate", &AllocationSettings::validate, "Raise ValueError naming the invalid field.");
  add_repr(a, "AllocationSettings");

  m.def(
      "allocation_matrix",
      [](const std::vector<ThrusterParameters>& thrusters) {
        return Eigen::MatrixXd(allocation_matrix(thrusters));
      },
      py::arg("thrusters"),
      "B (6 x n), column i = [d_i; r_i x d_i]; ValueError naming a bad thruster or the degrees "
      "of freedom a rank-deficient set cannot actuate.");

  py::class_<ControlAllocator>(m, "ControlAllocator",
                               "Allocation of tau to thruster forces (no allocation of memory "
                               "per call; the constrained method warm-starts from the last call).")
      .def(py::init<const std::vector<ThrusterParameters>&, const AllocationSettings&>(),
           py::arg("thrusters"),
           py::arg_v("settings", AllocationSettings{}, "AllocationSettings()"),
           "Validate the thrusters and settings (ValueError) and precompute B, B^+.")
      .def_property_readonly("size", &ControlAllocator::size, "Number of thrusters n.")
      .def_property_readonly(
          "matrix", [](const ControlAllocator& c) { return Eigen::MatrixXd(c.matrix()); },
          "B (6 x n).")
      .def_property_readonly(
          "pseudo_inverse",
          [](const ControlAllocator& c) { return Eigen::MatrixXd(c.pseudo_inverse()); },
          "B^+ = B^T (B B^T)^-1 (n x 6).")
      .def_property_readonly(
          "lower", [](const ControlAllocator& c) { return Eigen::VectorXd(c.lower()); },
          "Reverse limits (n,) [N].")
      .def_property_readonly(
          "upper", [](const ControlAllocator& c) { return Eigen::VectorXd(c.upper()); },
          "Forward limits (n,) [N].")
      .def_property_readonly("settings", &ControlAllocator::settings, "The AllocationSettings.")
      .def(
          "allocate",
          [](ControlAllocator& c, const Vector6& tau) {
            ThrusterVector f;
            c.allocate(tau, f);
            return Eigen::VectorXd(f);
          },
          py::arg("tau"), "Thruster forces f (n,) for tau [N] by the chosen method.")
      .def(
          "allocate_with_iterations",
          [](ControlAllocator& c, const Vector6& tau) {
            ThrusterVector f;
            const int iterations = c.allocate(tau, f);
            return py::make_tuple(Eigen::VectorXd(f), iterations);
          },
          py::arg("tau"), "(f, active-set iterations used) for tau.")
      .def("reset", &ControlAllocator::reset, "Forget the warm start.");

  py::class_<ThrusterActuator>(m, "ThrusterActuator",
                               "The thrusters of a run: allocation, force curve, dead band and "
                               "dynamics, advanced once per RK4 step h with the command held.")
      .def(py::init<const std::vector<ThrusterParameters>&, const AllocationSettings&, double>(),
           py::arg("thrusters"), py::arg("settings"), py::arg("h"),
           "Validate (ValueError) and discretise the dynamics exactly at h (ZOH).")
      .def_property_readonly("size", &ThrusterActuator::size, "Number of thrusters n.")
      .def("allocate", &ThrusterActuator::allocate, py::arg("tau"),
           "Demanded forces for tau by the allocation.")
      .def(
          "set_demand",
          [](ThrusterActuator& a, const Eigen::VectorXd& f) {
            if (!a.set_demand(to_thruster_vector(f, "forces")))
              throw py::value_error("forces: expected " + std::to_string(a.size()) +
                                    " finite entries");
          },
          py::arg("forces"), "Demanded forces set directly (clipped to the limits).")
      .def(
          "step", [](ThrusterActuator& a) { return Vector6(a.step()); },
          "Command, delivered force and tau_applied = B f for the step starting now; advances "
          "the dynamics by h. Returns tau_applied.")
      .def_property_readonly(
          "demand", [](const ThrusterActuator& a) { return Eigen::VectorXd(a.demand()); },
          "Demanded forces (n,) [N].")
      .def_property_readonly(
          "command", [](const ThrusterActuator& a) { return Eigen::VectorXd(a.command()); },
          "Commands u (n,) (normalised where there is a force curve, else N).")
      .def_property_readonly(
          "force", [](const ThrusterActuator& a) { return Eigen::VectorXd(a.force()); },
          "Delivered forces (n,) [N].")
      .def("static_force", &ThrusterActuator::static_force, py::arg("index"), py::arg("command"),
           "F(u) of thruster `index` after the dead band [N].")
      .def("command_for", &ThrusterActuator::command_for, py::arg("index"), py::arg("force"),
           "The command u with F(u) = force on the monotone branch through 0.")
      .def("reset", &ThrusterActuator::reset, "Thrusters at rest.");
}

}  // namespace auvfunnel::bindings
