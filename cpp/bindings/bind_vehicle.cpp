#include "auvfunnel/vehicle.hpp"
#include "bind_helpers.hpp"

namespace auvfunnel::bindings {

void bind_vehicle(py::module_& m) {
  py::class_<VehicleParameters> p(
      m, "VehicleParameters",
      "Physical parameters of the vehicle, Eq. (1)-(4). Defaults: "
      "the 'pe1999' set of docs/spec.md §1.1 (Pettersen & Egeland 1999).");
  p.def(py::init<>(), "The pe1999 defaults.");
  eigen_field(p, "inertia", &VehicleParameters::inertia,
              "M = M_RB + M_A (6x6, symmetric positive definite) [kg, kg m^2].");
  eigen_field(p, "linear_damping", &VehicleParameters::linear_damping,
              "D, linear damping (6x6, D + D^T positive semidefinite) [kg/s, kg m^2/s].");
  eigen_field(p, "quadratic_drag", &VehicleParameters::quadratic_drag,
              "c >= 0 of u_d(nu) = c o nu o |nu|, the unmodeled term [kg/m, kg m^2].");
  p.def_readwrite("weight", &VehicleParameters::weight, "W, weight [N].");
  p.def_readwrite("buoyancy", &VehicleParameters::buoyancy, "B, buoyancy [N].");
  eigen_field(p, "center_of_gravity", &VehicleParameters::center_of_gravity,
              "r_g, centre of gravity, body frame [m].");
  eigen_field(p, "center_of_buoyancy", &VehicleParameters::center_of_buoyancy,
              "r_b, centre of buoyancy, body frame [m].");
  eigen_field(p, "tau_max", &VehicleParameters::tau_max,
              "tau_max > 0, actuator limits of Eq. (3) [N, N m].");
  p.def_readwrite("saturation_ratio", &VehicleParameters::saturation_ratio,
                  "r > 0 of Eq. (3) [-].");
  p.def_readwrite("thrusters", &VehicleParameters::thrusters,
                  "List of ThrusterParameters (empty: tau applied directly through the box "
                  "saturation (3)). Assign a whole list: the property returns a copy.");
  p.def("validate", &VehicleParameters::validate,
        "Raise ValueError naming the first invalid field and its value.");
  p.def_static("pe1999", &VehicleParameters::pe1999, "The parameter set of docs/spec.md §1.1.");
  p.def_static(
      "bluerov2_heavy", &VehicleParameters::bluerov2_heavy,
      "BlueROV2 Heavy of von Benzon et al., J. Mar. Sci. Eng. 10 (2022) 1898, Table A1 "
      "(errata applied: signs of added mass and damping, beta_3 = 3 pi/2), NED body frame; "
      "8 thrusters of +-30.4 N with the T200 force curve F(V) and K(s) = (6136 s + "
      "108700)/(s^3 + 89 s^2 + 9258 s + 108700). See docs/vehicles.md.");
  p.def_static("rexrov2", &VehicleParameters::rexrov2,
               "RexROV2 of the UUV Simulator (uuvsimulator/rexrov2, after Berg 2012), converted "
               "from ROS (x fwd, y left, z up) to NED by T = diag(1, -1, -1); 6 thrusters of "
               "+-1540 N, first order T = 0.05 s. See docs/vehicles.md.");
  add_repr(p, "VehicleParameters");
  add_pickle<VehicleParameters>(p);

  py::class_<Vehicle>(m, "Vehicle", "The plant of Eq. (1)-(4) with validated parameters.")
      .def(py::init<const VehicleParameters&>(), py::arg("parameters") = VehicleParameters{},
           "Validate the parameters (ValueError) and precompute M^-1.")
      .def_property_readonly("parameters", &Vehicle::parameters, "The vehicle's parameters.")
      .def("saturate", &Vehicle::saturate, py::arg("tau"),
           "tau_s = clamp(r tau, -tau_max, tau_max), Eq. (3).")
      .def("saturation_nonlinearity", &Vehicle::saturation_nonlinearity, py::arg("tau"),
           "d_tau(tau) = tau_s - tau, Eq. (4).")
      .def("restoring", py::overload_cast<const Vector6&>(&Vehicle::restoring, py::const_),
           py::arg("q"), "g(q), the general Fossen restoring vector (docs/spec.md §1.1).")
      .def("unmodeled", &Vehicle::unmodeled, py::arg("nu"), "u_d(nu) = c o nu o |nu|.")
      .def("coriolis_times", &Vehicle::coriolis_times, py::arg("nu"), "C(nu) nu.")
      .def("acceleration",
           py::overload_cast<const Vector6&, const Vector6&, const Vector6&, const Vector6&>(
               &Vehicle::acceleration, py::const_),
           py::arg("q"), py::arg("nu"), py::arg("tau_applied"), py::arg("disturbance"),
           "nu_dot from M nu_dot = -C(nu)nu - D nu - g(q) - u_d(nu) + tau_s + delta, Eq. (2).")
      .def("kinetic_energy", &Vehicle::kinetic_energy, py::arg("nu"), "0.5 nu^T M nu [J].");

  m.def("skew", &skew, py::arg("a"), "S(a), the cross-product matrix: S(a) b = a x b.");
  m.def("rotation_matrix", &rotation_matrix, py::arg("q"),
        "J1(phi, theta, psi): zyx rotation body -> inertial (docs/spec.md §1.1).");
  m.def("euler_rate_matrix", &euler_rate_matrix, py::arg("q"),
        "J2(phi, theta): Euler-rate matrix; ValueError when |cos theta| < 1e-6.");
  m.def("kinematics_matrix", &kinematics_matrix, py::arg("q"),
        "J(q) = blkdiag(J1, J2) of Eq. (2); ValueError when singular.");
  m.def("coriolis_matrix", &coriolis_matrix, py::arg("inertia"), py::arg("nu"),
        "C(nu) of Eq. (2), general Fossen form for symmetric M (skew-symmetric).");
}

}  // namespace auvfunnel::bindings
