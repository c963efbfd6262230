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
