#include "auvfunnel/vector_env.hpp"
#include "bind_helpers.hpp"

namespace auvfunnel::bindings {

namespace {
std::vector<ClosedLoop*> loop_pointers(const py::sequence& loops) {
  std::vector<ClosedLoop*> pointers;
  pointers.reserve(py::len(loops));
  for (const py::handle item : loops) pointers.push_back(&item.cast<ClosedLoop&>());
  return pointers;
}

void require_shape(const py::array& a, py::ssize_t rows, py::ssize_t cols, const char* field) {
  const bool ok = cols < 0 ? (a.ndim() == 1 && a.shape(0) == rows)
                           : (a.ndim() == 2 && a.shape(0) == rows && a.shape(1) == cols);
  if (!ok)
    throw py::value_error(std::string(field) + ": expected shape (" + std::to_string(rows) +
                          (cols < 0 ? "" : ", " + std::to_string(cols)) + ")");
}

using Commands = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Flags = py::array_t<bool, py::array::c_style | py::array::forcecast>;

// LoopPool.apply / apply_thrusters: rows of tau (n x 6) or of thruster forces (n x width).
py::tuple pool_apply(LoopPool& pool, const py::sequence& loops, const Commands& commands,
                     const Flags& active, bool thrusters) {
  const std::vector<ClosedLoop*> pointers = loop_pointers(loops);
  const auto n = py::ssize_t(pointers.size());
  const auto width =
      thrusters ? (commands.ndim() == 2 ? commands.shape(1) : py::ssize_t(0)) : py::ssize_t(6);
  require_shape(commands, n, width, "commands");
  require_shape(active, n, -1, "active");
  std::vector<Status> status(std::size_t(n), Status::running);
  {
    py::gil_scoped_release release;
    if (thrusters)
      pool.apply_thrusters(pointers.data(), int(n), int(width), commands.data(), active.data(),
                           status.data());
    else
      pool.apply(pointers.data(), int(n), commands.data(), active.data(), status.data());
  }
  py::array_t<int> out(n);
  py::array_t<bool> breached(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    out.mutable_at(i) = int(status[std::size_t(i)]);
    breached.mutable_at(i) = pointers[std::size_t(i)]->first_breach_time() >= 0.0;
  }
  return py::make_tuple(out, breached);
}
}  // namespace

void bind_vector_env(py::module_& m) {
  py::class_<ObservationSettings> o(
      m, "ObservationSettings",
      "Scales of the funnel-tracking observation (float32, every entry bounded): rho, the funnel "
      "width ratio, the measured pose, q_d_dot, the previous action (and nu where measured).");
  o.def(py::init<>(), "Defaults.");
  o.def_readwrite("rho_limit", &ObservationSettings::rho_limit,
                  "rho = (e - mid)/half-width, -1..1 inside the funnel, clipped to +-rho_limit.");
  o.def_readwrite("position_scale", &ObservationSettings::position_scale,
                  "Positions divided by this [m] (then clipped to +-10).");
  o.def_readwrite("rate_limit", &ObservationSettings::rate_limit,
                  "q_d_dot and nu clipped to +-rate_limit [m/s, rad/s].");
  o.def("validate", &ObservationSettings::validate, "Raise ValueError naming the invalid field.");
  o.def_static("size", &ObservationSettings::size, py::arg("velocity"),
               "Entries of the observation: 30, or 36 with the velocity.");
  add_repr(o, "ObservationSettings");

  m.def(
      "write_observations",
      [](const py::sequence& loops, const py::array_t<double, py::array::c_style>& previous,
         const ObservationSettings& settings, const py::array_t<double, py::array::c_style>& widths,
         py::array_t<float, py::array::c_style> out) {
        const std::vector<ClosedLoop*> pointers = loop_pointers(loops);
        const auto n = py::ssize_t(pointers.size());
        require_shape(previous, n, 6, "previous_actions");
        require_shape(widths, n, 6, "initial_widths");
        if (out.ndim() != 2 || out.shape(0) != n || out.shape(1) < 30)
          throw py::value_error("out: expected shape (n, 30 or 36)");
        const double* p = previous.data();
        const double* w = widths.data();
        float* o = out.mutable_data();
        const py::ssize_t stride = out.shape(1);
        py::gil_scoped_release release;
        for (py::ssize_t i = 0; i < n; ++i)
          write_observation(*pointers[std::size_t(i)], Eigen::Map<const Vector6>(p + 6 * i),
                            settings, Eigen::Map<const Vector6>(w + 6 * i), o + stride * i);
      },
      py::arg("loops"), py::arg("previous_actions"), py::arg("settings"), py::arg("initial_widths"),
      py::arg("out"),
      "Write the observation of each externally driven loop into the rows of out (float32, n "
      "x 30 or 36), GIL released.");

  py::class_<LoopPool>(m, "LoopPool",
                       "Worker threads applying one command to each of many externally driven "
                       "loops at once (GIL released).")
      .def(py::init<int, bool>(), py::arg("threads"), py::arg("batch") = true,
           "threads >= 1 (the calling thread included). batch: the plants of the loops ready "
           "for it (apply_batch_ready) advance in SIMD lanes, batch_lane_width() at a time, "
           "with the numbers of one loop at a time (batch=False).")
      .def_property_readonly("batch", &LoopPool::batch,
                             "Whether ready loops advance in SIMD lanes.")
      .def_property_readonly("threads", &LoopPool::threads, "Number of threads.")
      .def(
          "apply",
          [](LoopPool& pool, const py::sequence& loops, const Commands& commands,
             const Flags& active) { return pool_apply(pool, loops, commands, active, false); },
          py::arg("loops"), py::arg("commands"), py::arg("active"),
          "For each active loop i: loops[i].apply(commands[i]) on the pool's threads; returns "
          "(statuses as ints (Status values), whether each loop has left its funnel so far); "
          "RuntimeError naming the first loop that was not waiting at a sample.")
      .def(
          "apply_thrusters",
          [](LoopPool& pool, const py::sequence& loops, const Commands& commands,
             const Flags& active) { return pool_apply(pool, loops, commands, active, true); },
          py::arg("loops"), py::arg("commands"), py::arg("active"),
          "As apply() with thruster force demands: loops[i].apply_thrusters(commands[i]) (n x "
          "thrusters, N).");
}

}  // namespace auvfunnel::bindings
