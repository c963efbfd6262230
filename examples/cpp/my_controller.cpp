//! A user controller in C++: a saturated PD with a finite-difference rate, run on the paper's
//! Scenario 1 at 100 Hz through the digital loop, its metrics printed.
#include <auvfunnel/closed_loop.hpp>
#include <cmath>
#include <cstdio>
#include <memory>

#include "finite_difference_pd.hpp"

int main() {
  af::Scenario scenario = af::paper_scenario(1);
  scenario.control_period = 0.01;  // 100 Hz, tau held in between
  af::ClosedLoop loop(scenario, std::make_shared<FiniteDifferencePd>(100.0, 300.0));
  loop.run();
  const af::Recorder& r = loop.recorder();
  const double* e = r.channel(af::Channel::e);
  const double* tau_s = r.channel(af::Channel::tau_applied);
  double sum_e2 = 0.0, energy = 0.0, saturated = 0.0;
  const double dt = scenario.dt * scenario.record_every;
  for (int k = 0; k < r.rows(); ++k) {
    bool any = false;
    for (int i = 0; i < 6; ++i) {
      sum_e2 += e[6 * k + i] * e[6 * k + i];
      energy += tau_s[6 * k + i] * tau_s[6 * k + i] * dt;
      any = any || std::abs(tau_s[6 * k + i]) >= scenario.vehicle.tau_max(i);
    }
    saturated += any ? 1.0 : 0.0;
  }
  std::printf("controller %s: %s at t = %g s (%s)\n", loop.controller().name().c_str(),
              af::status_name(loop.status().status), loop.status().time,
              loop.status().message.c_str());
  std::printf("samples %d, rms_error %.6g, control_energy %.6g, saturation_fraction %.4g\n",
              r.rows(), std::sqrt(sum_e2 / (6.0 * r.rows())), energy, saturated / r.rows());
  std::printf("min_margin");
  for (int i = 0; i < 6; ++i) std::printf(" %.4g", loop.min_margin()(i));
  std::printf("\nwall_time %.4f s\n", loop.wall_time());
  return loop.status().status == af::Status::finished ? 0 : 1;
}
