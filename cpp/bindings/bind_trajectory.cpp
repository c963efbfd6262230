#include "auvfunnel/trajectory.hpp"
#include "bind_helpers.hpp"

namespace auvfunnel::bindings {

namespace {
template <typename T>
DesiredState evaluate_one(const T& trajectory, double t) {
  DesiredState d;
  trajectory.evaluate(t, d);
  return d;
}
}  // namespace

void bind_trajectory(py::module_& m) {
  py::class_<DesiredState> d(m, "DesiredState", "q_d, q_d_dot, q_d_ddot at one time.");
  d.def(py::init<>(), "Zeros.");
  eigen_field(d, "pose", &DesiredState::pose, "q_d [m, rad].");
  eigen_field(d, "velocity", &DesiredState::velocity, "q_d_dot [m/s, rad/s].");
  eigen_field(d, "acceleration", &DesiredState::acceleration, "q_d_ddot [m/s^2, rad/s^2].");

  py::class_<HelixTrajectory> h(
      m, "HelixTrajectory",
      "Helix of docs/spec.md §1.3: x = c_x + R cos(w t), y = c_y + R sin(w t), "
      "z = c_z + v_z t, phi = roll, theta = pitch, psi = yaw_0 + "
      "yaw_rate t.");
  h.def(py::init<>(), "The docs/spec.md §1.3 helix.");
  h.def_readwrite("radius", &HelixTrajectory::radius, "R [m].");
  h.def_readwrite("angular_rate", &HelixTrajectory::angular_rate, "w [rad/s].");
  eigen_field(h, "center", &HelixTrajectory::center, "(c_x, c_y, c_z) [m].");
  h.def_readwrite("climb_rate", &HelixTrajectory::climb_rate, "v_z [m/s].");
  h.def_readwrite("yaw_rate", &HelixTrajectory::yaw_rate, "[rad/s].");
  h.def_readwrite("yaw_0", &HelixTrajectory::yaw_0, "psi_d(0) [rad].");
  h.def_readwrite("roll", &HelixTrajectory::roll, "Constant phi_d [rad].");
  h.def_readwrite("pitch", &HelixTrajectory::pitch, "Constant theta_d [rad].");
  h.def("validate", &HelixTrajectory::validate, "Raise ValueError on an invalid field.");
  h.def("evaluate", &evaluate_one<HelixTrajectory>, py::arg("t"), "DesiredState at t.");
  add_repr(h, "HelixTrajectory");

  py::class_<ConstantTrajectory> c(m, "ConstantTrajectory", "A constant pose q_d.");
  c.def(py::init<>(), "Zero pose.");
  c.def(py::init([](const py::object& pose) {
          ConstantTrajectory t;
          t.pose = to_eigen<Vector6>(pose, "pose");
          return t;
        }),
        py::arg("pose"), "The constant pose q_d [m, rad].");
  eigen_field(c, "pose", &ConstantTrajectory::pose, "q_d [m, rad].");
  c.def("validate", &ConstantTrajectory::validate, "Raise ValueError on an invalid field.");
  c.def("evaluate", &evaluate_one<ConstantTrajectory>, py::arg("t"), "DesiredState at t.");
  add_repr(c, "ConstantTrajectory");

  py::class_<SinusoidTrajectory> s(m, "SinusoidTrajectory",
                                   "q_d,i = offset_i + amplitude_i sin(frequency_i t + phase_i).");
  s.def(py::init<>(), "All zeros.");
  eigen_field(s, "offset", &SinusoidTrajectory::offset, "[m, rad].");
  eigen_field(s, "amplitude", &SinusoidTrajectory::amplitude, "[m, rad].");
  eigen_field(s, "frequency", &SinusoidTrajectory::frequency, "[rad/s].");
  eigen_field(s, "phase", &SinusoidTrajectory::phase, "[rad].");
  s.def("validate", &SinusoidTrajectory::validate, "Raise ValueError on an invalid field.");
  s.def("evaluate", &evaluate_one<SinusoidTrajectory>, py::arg("t"), "DesiredState at t.");
  add_repr(s, "SinusoidTrajectory");

  py::class_<TableTrajectory> tb(m, "TableTrajectory",
                                 "A table (t_k, q_d,k) through a natural cubic spline per axis "
                                 "(C^2), extrapolated linearly with the end slope.");
  tb.def(py::init([](const py::object& times, const py::object& poses) {
           return TableTrajectory(to_values(times, "times"), to_rows(poses, "poses"));
         }),
         py::arg("times"), py::arg("poses"),
         "times: (n,) strictly increasing [s]; poses: (n, 6) [m, rad]. ValueError otherwise.");
  tb.def_property_readonly(
      "times",
      [](const TableTrajectory& t) {
        return to_numpy(t.times().data(), py::ssize_t(t.times().size()), 1);
      },
      "The table's times [s].");
  tb.def_property_readonly(
      "poses",
      [](const TableTrajectory& t) {
        return to_numpy(t.poses().empty() ? nullptr : t.poses()[0].data(),
                        py::ssize_t(t.poses().size()), 6);
      },
      "The table's poses (n, 6) [m, rad].");
  tb.def("validate", &TableTrajectory::validate, "Raise ValueError on an invalid table.");
  tb.def("evaluate", &evaluate_one<TableTrajectory>, py::arg("t"), "DesiredState at t.");
  tb.def("__repr__", [](const TableTrajectory& t) {
    return "TableTrajectory(<" + std::to_string(t.times().size()) + " samples>)";
  });
}

}  // namespace auvfunnel::bindings
