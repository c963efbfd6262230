// Times the NFRLC closed loop of Scenario 1 in C++ alone: prints microseconds per RK4 step, the
// core clock measured just before and after the run, and their product, cycles per step (the
// figure to compare across machines and across the clock changes of a shared host).
// Built by CMake with -DAUVFUNNEL_BUILD_BENCHMARKS=ON; also the target of the callgrind count
// in benchmarks/closed_loop.py. Arguments: [duration in seconds (100)] [controller (nfrlc)]
// [batch]: with "batch", one batch of batch_lane_width() cases (gains varied) runs in the lanes,
// after the same cases one at a time, and both times per case-step are printed. [external]: the
// digital loop driven from outside at a 20 Hz control rate (ClosedLoop::apply, the Gymnasium
// env's path; the plant alone between samples), microseconds per plant RK4 step. [digital]: the
// built-in law sampled at 20 Hz (control_period = 0.05 s, tau held, the plant at dt),
// microseconds per plant RK4 step.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "auvfunnel/batch.hpp"
#include "auvfunnel/closed_loop.hpp"

namespace {
// Core clock [GHz] from a chain of dependent register additions, one cycle each on x86-64 cores
// (a register operand: some cores fold chains of immediate additions). 0 where not measured.
double core_clock_ghz() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  constexpr long kIterations = 10'000'000;  // 40 M cycles, ~15 ms
  long x = 0;
  const auto start = std::chrono::steady_clock::now();
  for (long i = 0; i < kIterations; ++i)
    __asm__ volatile("add %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\tadd %1, %0" : "+r"(x) : "r"(i));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return 4.0 * double(kIterations) / seconds * 1e-9;
#else
  return 0.0;
#endif
}
}  // namespace

int main(int argc, char** argv) {
  using namespace auvfunnel;
  Scenario s = paper_scenario(1);
  s.duration = argc > 1 ? std::atof(argv[1]) : 100.0;
  const char* controller = argc > 2 ? argv[2] : "nfrlc";
  if (argc > 3 && std::string(argv[3]) == "batch") {
    const int width = batch_lane_width();
    std::vector<std::unique_ptr<ClosedLoop>> alone, lanes;
    std::vector<ClosedLoop*> pointers;
    for (int k = 0; k < width; ++k) {
      Scenario c = s;
      c.gains.nfrlc.k_p *= 1.0 + 0.02 * k;
      alone.push_back(std::make_unique<ClosedLoop>(c, controller_from_name(controller)));
      lanes.push_back(std::make_unique<ClosedLoop>(c, controller_from_name(controller)));
      pointers.push_back(lanes.back().get());
    }
    const double clock_before = core_clock_ghz();
    auto start = std::chrono::steady_clock::now();
    for (auto& l : alone) l->run();
    const double single =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    start = std::chrono::steady_clock::now();
    ClosedLoopBatch batch(pointers);
    batch.run();
    const double batched =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double clock = 0.5 * (clock_before + core_clock_ghz());
    const double case_steps = double(width) * double(alone[0]->step_index());
    bool same = true;
    for (int k = 0; k < width; ++k) same = same && alone[k]->state() == lanes[k]->state();
    std::printf(
        "controller=%s lanes=%d target=%s single_us_per_case_step=%.4f "
        "batched_us_per_case_step=%.4f ratio=%.2f core_ghz=%.3f single_cycles=%.0f "
        "batched_cycles=%.0f identical=%d\n",
        controller, width, batch_simd_target(), 1e6 * single / case_steps,
        1e6 * batched / case_steps, single / batched, clock,
        1e3 * clock * 1e6 * single / case_steps, 1e3 * clock * 1e6 * batched / case_steps,
        int(same));
    return same ? 0 : 1;
  }
  if (argc > 3 && std::string(argv[3]) == "external") {
    s.control_period = 0.05;
    s.record_every = 1 << 30;  // as the vector env (record=False): the first and last samples
    s.weights.enabled = false;
    s.gains.funnel.eta_0 *= 1e3;  // wide funnels: the drift under tau = 0 stays inside them
    s.gains.funnel.eta_inf *= 1e3;
    // [batch]: batch_lane_width() loops at once through apply_batch (the vector env's lanes)
    const bool lanes = argc > 4 && std::string(argv[4]) == "batch";
    const int width = lanes ? batch_lane_width() : 1;
    std::vector<std::unique_ptr<ClosedLoop>> loops;
    std::vector<ClosedLoop*> pointers;
    for (int k = 0; k < width; ++k) {
      loops.push_back(std::make_unique<ClosedLoop>(s, std::make_shared<ExternalController>()));
      pointers.push_back(loops.back().get());
    }
    const Vector6 tau = Vector6::Zero();  // the vehicle drifts under the disturbance
    std::vector<Vector6> taus(std::size_t(width), tau);
    std::vector<Status> statuses(std::size_t(width), Status::running);
    const double clock_before = core_clock_ghz();
    const auto start = std::chrono::steady_clock::now();
    Status status = Status::running;
    for (auto& l : loops) status = l->start_external();
    while (status == Status::running) {
      if (lanes && apply_batch_ready(*pointers[0])) {
        apply_batch(pointers.data(), taus.data(), width, statuses.data());
        status = statuses[0];
      } else {
        for (auto& l : loops) status = l->apply(tau);
      }
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double clock = 0.5 * (clock_before + core_clock_ghz());
    const double us_per_step = 1e6 * seconds / double(loops[0]->step_index()) / width;
    std::printf(
        "external lanes=%d target=%s status=%s breached=%d steps=%ld us_per_plant_step=%.4f "
        "core_ghz=%.3f cycles=%.0f\n",
        width, lanes ? batch_simd_target() : "scalar", status_name(status),
        int(loops[0]->first_breach_time() >= 0.0), loops[0]->step_index(), us_per_step, clock,
        us_per_step * 1e3 * clock);
    return 0;
  }
  if (argc > 3 && std::string(argv[3]) == "digital") s.control_period = 0.05;
  const double clock_before = core_clock_ghz();
  const auto start = std::chrono::steady_clock::now();
  ClosedLoop loop(s, controller_from_name(controller));
  loop.run();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double clock = 0.5 * (clock_before + core_clock_ghz());
  const double us_per_step = 1e6 * loop.wall_time() / double(loop.step_index());
  std::printf(
      "controller=%s status=%s steps=%ld wall=%.6f s us_per_step=%.4f core_ghz=%.3f "
      "cycles_per_step=%.0f\n",
      controller, status_name(loop.status().status), loop.step_index(), seconds, us_per_step, clock,
      us_per_step * 1e3 * clock);
  return loop.status().status == Status::finished ? 0 : 1;
}
