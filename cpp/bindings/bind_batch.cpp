//! \file bind_batch.cpp
//! \brief Bindings of the batched closed loop (batch.hpp).
#include "auvfunnel/batch.hpp"
#include "bind_helpers.hpp"

namespace auvfunnel::bindings {

namespace {
//! A target given from Python: a SimdTarget, its name, or (deprecated) the old int.
SimdTarget target_argument(const py::handle& value) {
  if (py::isinstance<SimdTarget>(value)) return value.cast<SimdTarget>();
  if (py::isinstance<py::str>(value)) {
    const std::string name = value.cast<std::string>();
    for (SimdTarget t :
         {SimdTarget::automatic, SimdTarget::portable, SimdTarget::avx2, SimdTarget::avx512})
      if (name == simd_target_name(t)) return t;
    throw std::invalid_argument("target: '" + name +
                                "' is not one of 'automatic', 'portable', 'avx2', 'avx512'");
  }
  if (py::isinstance<py::int_>(value) && !py::isinstance<py::bool_>(value)) {
    if (PyErr_WarnEx(PyExc_DeprecationWarning,
                     "target as an int is deprecated: pass auvfunnel.SimdTarget (automatic, "
                     "portable, avx2, avx512) or its name",
                     2) < 0)
      throw py::error_already_set();
    return simd_target_from_int(value.cast<int>());
  }
  throw std::invalid_argument("target: expected a SimdTarget or its name, got " +
                              std::string(py::str(py::type::of(value).attr("__name__"))));
}
}  // namespace

void bind_batch(py::module_& m) {
  py::enum_<SimdTarget>(m, "SimdTarget",
                        "The vector code of a batch: automatic (the best this CPU runs, chosen "
                        "at run time), portable (4 lanes), avx2 (4 lanes), avx512 (8 lanes); a "
                        "target the CPU lacks falls back to the next one.")
      .value("automatic", SimdTarget::automatic, "The best this CPU runs (AUVFUNNEL_SIMD caps it).")
      .value("portable", SimdTarget::portable, "Plain SSE2 code, four lanes.")
      .value("avx2", SimdTarget::avx2, "AVX2, four lanes.")
      .value("avx512", SimdTarget::avx512, "AVX-512, eight lanes.");
  m.def("simd_target_name", &simd_target_name, py::arg("target"),
        "'automatic', 'portable', 'avx2' or 'avx512'.");
  py::class_<BatchSettings>(m, "BatchSettings", "Settings of run_batch().")
      .def(py::init<>())
      .def_readwrite("threads", &BatchSettings::threads,
                     "Worker threads (0: one per hardware thread; 1: the calling thread only).")
      .def_readwrite("batch", &BatchSettings::batch,
                     "False: every loop runs alone (ClosedLoop.run), the reference for the "
                     "batched numbers.")
      .def_property(
          "target", [](const BatchSettings& b) { return b.target; },
          [](BatchSettings& b, const py::object& value) { b.target = target_argument(value); },
          "The vector code (SimdTarget, or its name): automatic (chosen at run time), portable "
          "(4 lanes), avx2 (4 lanes), avx512 (8 lanes); a target the CPU lacks falls back to the "
          "next one. (An int, -1/0/1/2, is deprecated.)")
      .def("validate", &BatchSettings::validate,
           "Raises ValueError naming the first invalid field and its value.");
  py::class_<ClosedLoopBatch>(m, "ClosedLoopBatch",
                              "One batch: up to batch_lane_width() batch_compatible loops "
                              "advanced together in the lanes of the vector units.")
      .def(py::init([](const std::vector<ClosedLoop*>& loops, const py::object& target) {
             return std::make_unique<ClosedLoopBatch>(loops, target_argument(target));
           }),
           py::arg("loops"), py::arg("target") = SimdTarget::automatic, py::keep_alive<1, 2>(),
           "Loads the loops (ValueError for an empty or too long list, a loop that cannot be "
           "batched or is not compatible with the first, or a loop given twice). target: a "
           "SimdTarget or its name (an int is deprecated).")
      .def_property_readonly("lanes", &ClosedLoopBatch::lanes,
                             "The lanes of this batch (4, or 8 with AVX-512).")
      .def("run", &ClosedLoopBatch::run, py::call_guard<py::gil_scoped_release>(),
           "Runs every loop to its end (GIL released); each then holds what ClosedLoop.run() "
           "would have left.");
  m.def("batch_lane_width", &batch_lane_width,
        "Cases one batch advances together (the lanes of the batched scalar type).");
  m.def("batch_simd_target", &batch_simd_target,
        "'avx512', 'avx2' or 'portable': the code the batched loop runs here "
        "(AUVFUNNEL_SIMD=portable or =avx2 caps the choice).");
  m.def("batch_refusal", &batch_refusal, py::arg("loop"),
        "Why the loop cannot run in a batch, or '' when it can (a built-in controller in the "
        "continuous mode, no thrusters, not yet stepped).");
  m.def("batch_compatible", &batch_compatible, py::arg("a"), py::arg("b"),
        "Whether two loops can share a batch (same controller kind and switches, dt, steps, "
        "recording intervals and use of noise and current; every value may differ).");
  m.def("apply_batch_ready", &apply_batch_ready, py::arg("loop"),
        "Whether the loop's next apply() can run in lanes (apply_batch): externally driven, "
        "waiting at a sample, no thrusters, and its next control period neither ends the run nor "
        "holds a record or weight sample.");
  m.def("apply_batch_compatible", &apply_batch_compatible, py::arg("a"), py::arg("b"),
        "Whether two apply_batch_ready loops can share lanes (the same dt, control period and "
        "use of noise and current; their step indices may differ).");
  m.def(
      "apply_batch",
      [](const std::vector<ClosedLoop*>& loops,
         const py::array_t<double, py::array::c_style | py::array::forcecast>& commands,
         const py::object& target_value) {
        const SimdTarget target = target_argument(target_value);
        const auto n = py::ssize_t(loops.size());
        if (commands.ndim() != 2 || commands.shape(0) != n || commands.shape(1) != 6)
          throw std::invalid_argument("commands: expected shape (" + std::to_string(n) +
                                      ", 6), one tau row per loop");
        for (py::ssize_t i = 0; i < n; ++i)
          if (!loops[std::size_t(i)])
            throw std::invalid_argument("loops[" + std::to_string(i) + "]: must not be None");
        std::vector<Vector6> tau(static_cast<std::size_t>(n));
        for (py::ssize_t i = 0; i < n; ++i)
          for (int j = 0; j < 6; ++j) tau[std::size_t(i)](j) = commands.at(i, j);
        std::vector<Status> status(std::size_t(n), Status::running);
        {
          py::gil_scoped_release release;
          apply_batch(loops.data(), tau.data(), int(n), status.data(), target);
        }
        py::list out;
        for (const Status st : status) out.append(st);
        return out;
      },
      py::arg("loops"), py::arg("commands"), py::arg("target") = SimdTarget::automatic,
      "ClosedLoop.apply(commands[k]) for 1 to batch_lane_width() apply_batch_ready, compatible "
      "loops, their plants in the lanes of one SIMD register (GIL released); returns their "
      "statuses. Each loop is left exactly as apply() would leave it; a lane that meets a "
      "singular attitude, a non-finite state or a breach of an enforced funnel runs its period "
      "alone. target as ClosedLoopBatch. ValueError for a loop that is "
      "not ready or not compatible with the first.");
  m.def(
      "run_batch",
      [](const std::vector<ClosedLoop*>& loops, const BatchSettings& settings) {
        py::gil_scoped_release release;
        run_batch(loops, settings);
      },
      py::arg("loops"), py::arg("settings") = BatchSettings{},
      "Runs every loop to its end with the GIL released, the batchable ones several per core "
      "in the lanes of the vector units (batch_lane_width() per batch, grouped by "
      "batch_compatible): each ends exactly as ClosedLoop.run() would leave it. A loop's "
      "wall_time is its share of its batch's time.");
}

}  // namespace auvfunnel::bindings
