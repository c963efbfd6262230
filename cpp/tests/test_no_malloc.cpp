// The hot loop allocates nothing: built against a core compiled with EIGEN_RUNTIME_NO_MALLOC
// (Eigen aborts on any heap allocation while it is disallowed) and with a counting global
// operator new (catches every other allocation, std::vector and std::string included).
#include <atomic>
#include <cstdlib>
#include <new>

#include "auvfunnel/closed_loop.hpp"
#include "check.hpp"

static std::atomic<long> g_allocations{0};
static std::atomic<bool> g_counting{false};

void* operator new(std::size_t size) {
  if (g_counting.load()) ++g_allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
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

static void run_without_allocation(ControllerKind kind, bool stochastic, double period = 0.0,
                                   bool user = false) {
  Scenario s = paper_scenario(1);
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
  std::shared_ptr<Controller> controller;
  if (user)
    controller = std::make_shared<MeasuredPd>();
  else
    controller = make_controller(kind);
  ClosedLoop loop(s, controller);
  g_allocations = 0;
  g_counting = true;
  Eigen::internal::set_is_malloc_allowed(false);
  const Status status = loop.run(loop.total_steps() - 1);  // stop before the final message
  Eigen::internal::set_is_malloc_allowed(true);
  g_counting = false;
  CHECK(status == Status::running);
  CHECK(g_allocations.load() == 0);
  if (g_allocations.load() != 0) std::printf("  %ld allocations\n", g_allocations.load());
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

int main() { return check::run_all(); }
