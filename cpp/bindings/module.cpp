//! \file module.cpp
//! \brief The single pybind11 module auvfunnel._core: one bind_<component> per component file.
#include "bind_helpers.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() =
      "auvfunnel._core: the C++17/Eigen core of auvfunnel (6-DOF AUV plant, funnel, high-gain "
      "observer, actor MNN, critic IT2FNN, NFRLC and baselines, closed loop). Equation numbers "
      "refer to Elhaki et al., IEEE Access 9 (2021); section numbers (§n) to the model "
      "specification, docs/spec.md.";
  using namespace auvfunnel::bindings;
  bind_thrusters(m);
  bind_vehicle(m);
  bind_environment(m);
  bind_trajectory(m);
  bind_funnel(m);
  bind_observer(m);
  bind_networks(m);
  bind_controller(m);
  bind_sensors(m);
  bind_navigation(m);
  bind_closed_loop(m);
  bind_controller_interface(m);
  bind_field_controllers(m);
  bind_vector_env(m);
  bind_batch(m);
}
