// Times the NFRLC closed loop of Scenario 1 in C++ alone: prints microseconds per RK4 step.
// Built by CMake with -DAUVFUNNEL_BUILD_BENCHMARKS=ON; also the target of the callgrind count
// in benchmarks/closed_loop.py (pass a duration in seconds as argv[1]).
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "auvfunnel/closed_loop.hpp"

int main(int argc, char** argv) {
  using namespace auvfunnel;
  Scenario s = paper_scenario(1);
  s.duration = argc > 1 ? std::atof(argv[1]) : 100.0;
  const char* controller = argc > 2 ? argv[2] : "nfrlc";
  const auto start = std::chrono::steady_clock::now();
  ClosedLoop loop(s, controller_from_name(controller));
  loop.run();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("controller=%s status=%s steps=%ld wall=%.6f s us_per_step=%.4f\n", controller,
              status_name(loop.status().status), loop.step_index(), seconds,
              1e6 * loop.wall_time() / double(loop.step_index()));
  return loop.status().status == Status::finished ? 0 : 1;
}
