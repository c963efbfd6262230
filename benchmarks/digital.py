"""Benchmark of the digital loop and of Python controllers (100 s Scenario 1 runs, one core).

Prints, measured in one run (interleaved, best and median of --repeat runs each):
* a 10-line Python PD at 100 Hz: seconds per run (target <= 0.15 s);
* the built-in NFRLC at 100 Hz against the continuous NFRLC: the speed-up (target >= 20x);
* the per-call overhead of a Python controller (a controller returning zeros, called every dt
  against called every 1 s: the difference per call) in microseconds;
* the floor of the digital loop: the plant's RK4 step with the per-step funnel monitor and
  recording, which every digital run pays 100,000 times whatever the control rate.

    python benchmarks/digital.py [--repeat 7]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import auvfunnel as af


class PythonPD(af.Controller):
    """The benchmark's 10-line PD (finite-difference rate)."""

    def reset(self, scenario):
        self.previous = None

    def update(self, t, m):
        e = m.q - m.q_desired
        rate = 0.0 if self.previous is None else (e - self.previous) / m.period
        self.previous = e
        return -100.0 * e - 300.0 * rate


class Zero(af.Controller):
    """The cheapest Python controller: the cost of a call itself."""

    def update(self, t, m):
        return (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


ENDED: dict[str, str] = {}


def loop_seconds(scenario, controller) -> float:
    """Wall time of the C++ loop alone (construction and result collection excluded), per
    100 s simulated (a run that ends early, e.g. at a funnel breach, is scaled by its steps)."""
    loop = af.ClosedLoop(scenario, controller)
    start = time.perf_counter()
    loop.run()
    elapsed = time.perf_counter() - start
    ENDED[loop.controller_name + f"@{scenario.control_period:g}"] = (
        f"{loop.status.status.name} at t = {loop.time:g} s"
    )
    return elapsed * loop.total_steps / max(loop.step_index, 1)


def simulate_seconds(scenario, controller) -> float:
    """Wall time of af.simulate() end to end (the run must finish)."""
    start = time.perf_counter()
    result = af.simulate(scenario, controller)
    elapsed = time.perf_counter() - start
    assert result.finished, result.status
    return elapsed


def scenario(period: float) -> af.Scenario:
    s = af.paper_scenario(1)
    s.control_period = period
    return s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    cases = {
        "python_pd_100hz": (scenario(0.01), PythonPD, simulate_seconds),
        "nfrlc_100hz": (scenario(0.01), lambda: "nfrlc", loop_seconds),
        "nfrlc_continuous": (scenario(0.0), lambda: "nfrlc", loop_seconds),
        "zero_every_dt": (scenario(0.001), Zero, loop_seconds),
        "zero_every_1s": (scenario(1.0), Zero, loop_seconds),
    }
    times: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(args.repeat):  # interleaved: the machine's speed drifts over minutes
        for name, (s, make, measure) in cases.items():
            times[name].append(measure(s, make()))
    print(f"100 s Scenario 1 runs, dt = 1 ms, {args.repeat} interleaved repeats, one core")
    for name, values in times.items():
        print(f"  {name:18s} best {min(values):.4f} s   median {statistics.median(values):.4f} s")
    print(
        "  (nfrlc times are of the C++ loop per 100 s simulated; runs ended: "
        + "; ".join(f"{k}: {v}" for k, v in ENDED.items() if k.startswith("nfrlc"))
        + ")"
    )
    best = {name: min(v) for name, v in times.items()}
    median = {name: statistics.median(v) for name, v in times.items()}
    print(
        f"python PD at 100 Hz: {median['python_pd_100hz']:.3f} s per run (median), "
        f"{best['python_pd_100hz']:.3f} s best; target <= 0.15 s: "
        f"{'met' if median['python_pd_100hz'] <= 0.15 else 'NOT met'}"
    )
    ratio = median["nfrlc_continuous"] / median["nfrlc_100hz"]
    ratio_best = best["nfrlc_continuous"] / best["nfrlc_100hz"]
    print(
        f"built-in NFRLC at 100 Hz vs continuous: {ratio:.1f}x (medians), {ratio_best:.1f}x "
        f"(bests); target >= 20x: {'met' if ratio >= 20 else 'NOT met'}"
    )
    calls = 100_000 - 100
    overhead = [
        (a - b) / calls * 1e6 for a, b in zip(times["zero_every_dt"], times["zero_every_1s"])
    ]
    print(
        f"Python controller call overhead: {statistics.median(overhead):.2f} us per call "
        f"(median of pairs; min {min(overhead):.2f})"
    )
    floor = median["zero_every_1s"] / 100_000 * 1e6
    print(
        f"digital-loop floor (plant RK4 + funnel monitor + recording per dt step): {floor:.2f} "
        f"us per step = {median['zero_every_1s']:.3f} s per 100 s run; the 20x target needs "
        f"{median['nfrlc_continuous'] / 20:.3f} s per run"
    )
    print(f"(NumPy {np.__version__}, SIMD path {af._core.simd_target()})")


if __name__ == "__main__":
    main()
