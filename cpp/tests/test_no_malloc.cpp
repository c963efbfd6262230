// The hot loop allocates nothing: built against a core compiled with EIGEN_RUNTIME_NO_MALLOC
// and without NDEBUG (Eigen aborts on any heap allocation while it is disallowed; NDEBUG would
// compile that check away), with a counting global operator new (catches every other
// allocation, std::vector and std::string included) and, on Linux, with every malloc, calloc,
// realloc, aligned_alloc and posix_memalign call of the core routed through a counting wrapper
// (ld --wrap), so that an Eigen temporary is counted even where its assertion is off.
#ifdef NDEBUG
#error "the no-malloc test needs Eigen's assertions: build it without NDEBUG"
#endif
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "auvfunnel/batch.hpp"
#include "auvfunnel/closed_loop.hpp"
#include "auvfunnel/vector_env.hpp"
#include "check.hpp"

static std::atomic<long> g_allocations{0};
static std::atomic<long> g_mallocs{0};
static std::atomic<bool> g_counting{false};

#ifdef AUVFUNNEL_WRAP_MALLOC
extern "C" {
void* __real_malloc(std::size_t size);
void* __real_calloc(std::size_t n, std::size_t size);
void* __real_realloc(void* p, std::size_t size);
void* __real_aligned_alloc(std::size_t alignment, std::size_t size);
int __real_posix_memalign(void** p, std::size_t alignment, std::size_t size);
void* __wrap_malloc(std::size_t size) {
  if (g_counting.load()) ++g_mallocs;
  return __real_malloc(size);
}
void* __wrap_calloc(std::size_t n, std::size_t size) {
  if (g_counting.load()) ++g_mallocs;
  return __real_calloc(n, size);
}
void* __wrap_realloc(void* p, std::size_t size) {
  if (g_counting.load()) ++g_mallocs;
  return __real_realloc(p, size);
}
void* __wrap_aligned_alloc(std::size_t alignment, std::size_t size) {
  if (g_counting.load()) ++g_mallocs;
  return __real_aligned_alloc(alignment, size);
}
int __wrap_posix_memalign(void** p, std::size_t alignment, std::size_t size) {
  if (g_counting.load()) ++g_mallocs;
  return __real_posix_memalign(p, alignment, size);
}
}
#define AUVFUNNEL_RAW_MALLOC __real_malloc
#else
#define AUVFUNNEL_RAW_MALLOC std::malloc
#endif

void* operator new(std::size_t size) {
  if (g_counting.load()) ++g_allocations;
  if (void* p = AUVFUNNEL_RAW_MALLOC(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace auvfunnel;

// A user controller of the digital loop (a PD on the measured pose and velocity).
class MeasuredPd : public Controller {
 public:
  void reset(const Scenario&) override {}
  Vector6 update(double, const Measurement& m) override {
    return -100.0 * (m.q - m.desired.pose) - 300.0 * m.nu;
  }
};

static void run_without_allocation(
    ControllerKind kind, bool stochastic, double period = 0.0, bool user = false, int vehicle = 0,
    AllocationMethod method = AllocationMethod::constrained_least_squares, bool sensors = false) {
  Scenario s = paper_scenario(1);
  // thruster-driven vehicles (1: BlueROV2 Heavy, rational thruster dynamics; 2: RexROV2)
  if (vehicle == 1) s.vehicle = VehicleParameters::bluerov2_heavy();
  if (vehicle == 2) s.vehicle = VehicleParameters::rexrov2();
  s.allocation.method = method;
  s.duration = 3.0;
  s.record_every = 3;
  s.weights.every = 7;
  s.control_period = period;
  s.measurement_delay = 2.0 * period;
  s.measure_velocity = user;
  if (stochastic) {
    s.environment.current_std = vector3(0.1, 0.1, 0.05);
    s.environment.measurement_noise_std.setConstant(1e-4);
  }
  if (sensors) {
    // every sensor, DVL dropouts and outliers, delayed USBL fixes (replays) and a history ring
    // that wraps within the run; the controller reads the filter (docs/spec.md §14-15)
    s.sensors = SensorSuite::bluerov2();
    s.environment.seabed_depth = 30.0;
    s.sensors.dvl.dropout_rate = 1.0;
    s.sensors.dvl.dropout_duration = 0.3;
    s.sensors.dvl.outlier_probability = 0.2;
    s.sensors.dvl.outlier_std = 1.0;
    s.sensors.usbl.rate = 2.0;
    s.sensors.usbl.latency = 0.3;
    s.filter.history_duration = 0.5;
    s.navigation = Navigation::filter;
  }
  std::shared_ptr<Controller> controller;
  if (user)
    controller = std::make_shared<MeasuredPd>();
  else
    controller = make_controller(kind);
  ClosedLoop loop(s, controller);
  g_allocations = 0;
  g_mallocs = 0;
  g_counting = true;
  Eigen::internal::set_is_malloc_allowed(false);
  const Status status = loop.run(loop.total_steps() - 1);  // stop before the final message
  Eigen::internal::set_is_malloc_allowed(true);
  g_counting = false;
  CHECK(status == Status::running);
  CHECK(g_allocations.load() == 0);
  CHECK(g_mallocs.load() == 0);
  if (g_allocations.load() != 0 || g_mallocs.load() != 0)
    std::printf("  %ld operator new, %ld malloc calls\n", g_allocations.load(), g_mallocs.load());
  CHECK(loop.run() == Status::finished);
}

TEST_CASE(nfrlc_loop_allocates_nothing) { run_without_allocation(ControllerKind::nfrlc, false); }
TEST_CASE(ppc_mnn_loop_allocates_nothing) {
  run_without_allocation(ControllerKind::ppc_mnn, false);
}
TEST_CASE(nppofc_loop_allocates_nothing) { run_without_allocation(ControllerKind::nppofc, false); }
TEST_CASE(pd_loop_allocates_nothing) { run_without_allocation(ControllerKind::pd, false); }
TEST_CASE(noisy_loop_allocates_nothing) { run_without_allocation(ControllerKind::nfrlc, true); }
TEST_CASE(digital_nfrlc_loop_allocates_nothing) {
  run_without_allocation(ControllerKind::nfrlc, true, 0.01);
}
TEST_CASE(digital_pd_loop_allocates_nothing) {
  run_without_allocation(ControllerKind::pd, false, 0.005);
}
TEST_CASE(user_controller_loop_allocates_nothing) {
  run_without_allocation(ControllerKind::pd, true, 0.01, true);
}
TEST_CASE(sensor_and_filter_loops_allocate_nothing) {
  const AllocationMethod method = AllocationMethod::constrained_least_squares;
  run_without_allocation(ControllerKind::pd, false, 0.05, false, 0, method, true);
  run_without_allocation(ControllerKind::nfrlc, false, 0.01, false, 0, method, true);
  run_without_allocation(ControllerKind::pd, false, 0.01, true, 1, method, true);
}
TEST_CASE(thruster_loops_allocate_nothing) {
  for (AllocationMethod method :
       {AllocationMethod::constrained_least_squares, AllocationMethod::pseudo_inverse_clipped,
        AllocationMethod::pseudo_inverse_scaled}) {
    run_without_allocation(ControllerKind::nfrlc, false, 0.0, false, 1, method);
    run_without_allocation(ControllerKind::pd, true, 0.01, false, 2, method);
    run_without_allocation(ControllerKind::pd, false, 0.01, true, 1, method);
  }
}

// The batched loop: lanes of different gains, funnels and disturbance phases, with noise and
// current or without, on every target (the loops and batches are built before the guard is
// armed; only finishing runs: a failure builds its message).
static void run_batch_without_allocation(ControllerKind kind, bool stochastic, SimdTarget target) {
  std::vector<std::unique_ptr<ClosedLoop>> loops;
  std::vector<ClosedLoop*> pointers;
  for (int k = 0; k < 6; ++k) {
    Scenario s = paper_scenario(1);
    s.duration = 2.0;
    s.record_every = 3;
    s.weights.every = 7;
    s.gains.nfrlc.k_p *= 1.0 + 0.1 * k;
    s.gains.funnel.a *= 1.0 + 0.05 * k;
    s.environment.disturbance_phase.setConstant(0.3 * k);
    if (stochastic) {
      s.environment.current_std = vector3(0.1, 0.1, 0.05);
      s.environment.measurement_noise_std.setConstant(1e-4);
      s.environment.seed = 10 + k;
    }
    loops.push_back(std::make_unique<ClosedLoop>(s, kind));
    pointers.push_back(loops.back().get());
  }
  // up to the lane width per batch, as run_batch groups them
  ClosedLoopBatch probe({pointers[0]}, target);
  const int width = probe.lanes();
  std::vector<std::unique_ptr<ClosedLoopBatch>> batches;
  for (std::size_t i = 0; i < pointers.size(); i += std::size_t(width))
    batches.push_back(std::make_unique<ClosedLoopBatch>(
        std::vector<ClosedLoop*>(pointers.begin() + long(i),
                                 pointers.begin() + long(std::min(pointers.size(), i + width))),
        target));
  g_allocations = 0;
  g_mallocs = 0;
  g_counting = true;
  Eigen::internal::set_is_malloc_allowed(false);
  for (auto& b : batches) b->run();
  Eigen::internal::set_is_malloc_allowed(true);
  g_counting = false;
  CHECK(g_allocations.load() == 0);
  CHECK(g_mallocs.load() == 0);
  if (g_allocations.load() != 0 || g_mallocs.load() != 0)
    std::printf("  %ld operator new, %ld malloc calls\n", g_allocations.load(), g_mallocs.load());
  for (auto& l : loops) CHECK(l->status().status == Status::finished);
}

TEST_CASE(batched_nfrlc_loop_allocates_nothing) {
  for (SimdTarget target : {SimdTarget::portable, SimdTarget::avx2, SimdTarget::avx512})
    run_batch_without_allocation(ControllerKind::nfrlc, false, target);
}
TEST_CASE(batched_noisy_pd_loop_allocates_nothing) {
  for (SimdTarget target : {SimdTarget::portable, SimdTarget::avx2, SimdTarget::avx512})
    run_batch_without_allocation(ControllerKind::pd, true, target);
}

// The vector env's step: a LoopPool applying one command to each of 11 externally driven loops
// (noise, current, a delay), their plants in lanes (apply_batch) or one at a time.
static void run_pool_without_allocation(bool batch) {
  std::vector<std::unique_ptr<ClosedLoop>> loops;
  std::vector<ClosedLoop*> pointers;
  for (int k = 0; k < 11; ++k) {
    Scenario s = paper_scenario(1);
    s.duration = 2.0;
    s.control_period = 0.05;
    s.measurement_delay = 0.002;
    s.record_every = 100000;
    s.weights.enabled = false;
    s.environment.current_std = vector3(0.1, 0.1, 0.05);
    s.environment.measurement_noise_std.setConstant(1e-4);
    s.environment.seed = 10 + k;
    loops.push_back(std::make_unique<ClosedLoop>(s, std::make_shared<ExternalController>()));
    pointers.push_back(loops.back().get());
    loops.back()->start_external();
  }
  LoopPool pool(2, batch);
  std::vector<double> commands(6 * pointers.size(), 0.0);
  bool active[11];
  Status status[11];
  for (bool& a : active) a = true;
  pool.apply(pointers.data(), 11, commands.data(), active, status);  // the first (recorded) one
  g_allocations = 0;
  g_mallocs = 0;
  g_counting = true;
  Eigen::internal::set_is_malloc_allowed(false);
  for (int step = 0; step < 20; ++step)
    pool.apply(pointers.data(), 11, commands.data(), active, status);
  Eigen::internal::set_is_malloc_allowed(true);
  g_counting = false;
  CHECK(g_allocations.load() == 0);
  CHECK(g_mallocs.load() == 0);
  for (const Status st : status) CHECK(st == Status::running);
  CHECK(pointers[0]->step_index() == 21 * 50);
  if (g_allocations.load() != 0 || g_mallocs.load() != 0)
    std::printf("  batch=%d: %ld operator new, %ld malloc calls\n", int(batch),
                g_allocations.load(), g_mallocs.load());
}

TEST_CASE(vector_env_step_allocates_nothing) {
  run_pool_without_allocation(true);
  run_pool_without_allocation(false);
}

// The guards themselves: an Eigen heap temporary is seen by the malloc counter (where the
// wrapper is linked) and, while malloc is disallowed, aborts (the assertion is compiled in).
TEST_CASE(guards_catch_an_eigen_temporary) {
  volatile double sink = 0.0;
#ifdef AUVFUNNEL_WRAP_MALLOC
  g_mallocs = 0;
  g_counting = true;
  {
    Eigen::VectorXd v = Eigen::VectorXd::Constant(64, 1.0);
    sink = sink + v.sum();
  }
  g_counting = false;
  CHECK(g_mallocs.load() >= 1);
#endif
  std::fflush(stdout);
  const pid_t child = fork();
  if (child == 0) {
    if (!std::freopen("/dev/null", "w", stderr)) std::_Exit(2);  // Eigen's expected message
    Eigen::internal::set_is_malloc_allowed(false);
    Eigen::VectorXd v = Eigen::VectorXd::Constant(64, 1.0);
    sink = sink + v.sum();
    std::_Exit(0);  // reached only if the guard is off
  }
  int status = 0;
  CHECK(child > 0 && waitpid(child, &status, 0) == child);
  CHECK(WIFSIGNALED(status) && WTERMSIG(status) == SIGABRT);
}

int main() { return check::run_all(); }
