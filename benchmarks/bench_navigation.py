"""What the sensors and the navigation filter cost on top of a digital run.

A 100 s run of Scenario 1 at 20 Hz (``control_period = 0.05``, dt = 1 ms, 10^5 steps), in one
process and in alternating rounds (best round kept), for a controller (``--controller``, PD by
default): the truth (today's measurement) against the same run with the sensors sampled but the
truth read (``sensors``), and with the filter's estimate read (``filter``), for the BlueROV2
suite (IMU 100 Hz, AHRS 50 Hz, DVL up to 15 Hz, depth 20 Hz, USBL 1 Hz) and the work-class
suite (IMU 200 Hz). The issue's target is a cost of at most 30 % (ratio <= 1.30).

    python benchmarks/bench_navigation.py [--rounds 7] [--controller pd]
"""

from __future__ import annotations

import argparse
import os
import time

import auvfunnel as af


def scenario(suite: str | None, navigation: str) -> af.Scenario:
    s = af.paper_scenario(1)
    s.control_period = 0.05
    s.record_every = 100
    s.weights.enabled = False
    if suite is not None:
        s.sensors = getattr(af.SensorSuite, suite)()
        s.environment.seabed_depth = 30.0
    s.navigation = navigation
    return s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--controller", default="pd")
    args = parser.parse_args()
    cases = {
        "truth": scenario(None, "truth"),
        "bluerov2 sensors": scenario("bluerov2", "truth"),
        "bluerov2 filter": scenario("bluerov2", "filter"),
        "work_class sensors": scenario("work_class", "truth"),
        "work_class filter": scenario("work_class", "filter"),
    }
    best = dict.fromkeys(cases, float("inf"))
    load = os.getloadavg()[0]
    for _ in range(args.rounds):
        for name, s in cases.items():
            loop = af.ClosedLoop(s, args.controller)
            start = time.perf_counter()
            loop.run()
            best[name] = min(best[name], time.perf_counter() - start)
    print(
        f"100 s digital run at 20 Hz, {args.controller}, best of {args.rounds}, "
        f"{os.cpu_count()} cores, load {load:.1f} -> {os.getloadavg()[0]:.1f}"
    )
    for name in cases:
        print(f"  {name:20s} {best[name] * 1e3:8.1f} ms   x{best[name] / best['truth']:.3f}")


if __name__ == "__main__":
    main()
