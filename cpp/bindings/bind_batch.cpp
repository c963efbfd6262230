//! \file bind_batch.cpp
//! \brief Bindings of the batched closed loop (batch.hpp).
#include "auvfunnel/batch.hpp"
#include "bind_helpers.hpp"

namespace auvfunnel::bindings {

void bind_batch(py::module_& m) {
  py::class_<BatchSettings>(m, "BatchSettings", "Settings of run_batch().")
      .def(py::init<>())
      .def_readwrite("threads", &BatchSettings::threads,
                     "Worker threads (0: one per hardware thread; 1: the calling thread only).")
      .def_readwrite("batch", &BatchSettings::batch,
                     "False: every loop runs alone (ClosedLoop.run), the reference for the "
                     "batched numbers.")
      .def_readwrite("target", &BatchSettings::target,
                     "-1: the code chosen at run time; 0: portable (4 lanes); 1: AVX2 (4 lanes); "
                     "2: AVX-512 (8 lanes); a target the CPU lacks falls back to the next one.")
      .def("validate", &BatchSettings::validate,
           "Raises ValueError naming the first invalid field and its value.");
  py::class_<ClosedLoopBatch>(m, "ClosedLoopBatch",
                              "One batch: up to batch_lane_width() batch_compatible loops "
                              "advanced together in the lanes of the vector units.")
      .def(py::init<const std::vector<ClosedLoop*>&, int>(), py::arg("loops"),
           py::arg("target") = -1, py::keep_alive<1, 2>(),
           "Loads the loops (ValueError for an empty or too long list, a loop that cannot be "
           "batched or is not compatible with the first, or a loop given twice). target: -1 "
           "chosen at run time, 0 portable, 1 AVX2, 2 AVX-512.")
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
         int target) {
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
      py::arg("loops"), py::arg("commands"), py::arg("target") = -1,
      "ClosedLoop.apply(commands[k]) for 1 to batch_lane_width() apply_batch_ready, compatible "
      "loops, their plants in the lanes of one SIMD register (GIL released); returns their "
      "statuses. Each loop is left exactly as apply() would leave it; a lane that meets a "
      "singular attitude, a non-finite state or a breach of an enforced funnel runs its period "
      "alone. target as ClosedLoopBatch (-1: chosen at run time). ValueError for a loop that is "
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
