"""Benchmark: a Scenario 1 robustness sweep (+-20 % on M and D, random disturbance phases),
batched (several cases per core in the lanes of the vector units, the default) against one case
at a time, on 1 and 2 threads, and on a 2-worker Dask LocalCluster.

It prints, in one run:
- cases per second per core, batched and one at a time, and their ratio (target >= 3x);
- the time per case-step and an estimate of cycles per case-step (at the CPU's nominal clock
  from /proc/cpuinfo, no performance counters here) next to the ~0.3 us arithmetic bound
  (~15,000 flop per RK4 step at the core's vector peak);
- the thread scaling 1 -> 2 cores of the batched sweep (target >= 1.8x);
- whether every configuration gives identical rows (it must).

On a shared machine the speed of a core drifts over minutes: the runs alternate
(batched x1, single x1, batched x2, ...) for --rounds rounds, and each rate is the best of its
runs; the ratios of adjacent pairs are printed too.

    python benchmarks/sweep.py                  # 200 cases of the full 100 s scenario
    python benchmarks/sweep.py --cases 48 --duration 20   # quicker
"""

from __future__ import annotations

import argparse
import re
import time

import auvfunnel as af
from auvfunnel import _core
from auvfunnel.sweep import Uncertainty, sweep

ARITHMETIC_BOUND_US = 0.3


def nominal_ghz() -> float:
    """The CPU's clock from /proc/cpuinfo (its model name's '@ x.xxGHz', else 'cpu MHz')."""
    try:
        text = open("/proc/cpuinfo").read()
    except OSError:
        return float("nan")
    match = re.search(r"model name\s*:.*@\s*([\d.]+)\s*GHz", text)
    if match:
        return float(match.group(1))
    match = re.search(r"cpu MHz\s*:\s*([\d.]+)", text)
    return float(match.group(1)) / 1e3 if match else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=200)
    parser.add_argument("--duration", type=float, default=100.0)
    parser.add_argument("--no-dask", action="store_true")
    parser.add_argument("--rounds", type=int, default=2, help="alternating rounds")
    args = parser.parse_args()
    base = af.paper_scenario(1)
    base.duration = args.duration
    steps = round(args.duration / base.dt)
    uncertainty = Uncertainty(inertia=0.2, linear_damping=0.2, random_disturbance_phase=True)
    kwargs = dict(samples=args.cases, seed=2021, uncertainty=uncertainty, progress=False)
    print(
        f"batched loop: {_core.batch_lane_width()} lanes ({_core.batch_simd_target()}); "
        f"{args.cases} cases of {args.duration:g} s ({steps} RK4 steps each)"
    )
    frames, rates = {}, {}
    pairs: dict[str, list[float]] = {"batch": [], "threads": []}
    last: dict[str, float] = {}
    runs = [("threads", 1, True), ("threads", 1, False), ("threads", 2, True)] * max(1, args.rounds)
    runs += [] if args.no_dask else [("dask", 2, True)]
    for backend, workers, batch in runs:
        if backend == "dask":
            from dask.distributed import Client, LocalCluster

            with (
                LocalCluster(
                    n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
                ) as cluster,
                Client(cluster) as client,
            ):
                client.run(lambda: __import__("auvfunnel"))  # warm the workers' imports
                start = time.perf_counter()
                frame = sweep(base, backend="dask", client=client, batch=batch, **kwargs)
                wall = time.perf_counter() - start
        else:
            start = time.perf_counter()
            frame = sweep(base, backend=backend, workers=workers, batch=batch, **kwargs)
            wall = time.perf_counter() - start
        key = f"{backend}x{workers}{'' if batch else '-single'}"
        rate = args.cases / wall
        frames[key] = frame
        rates[key] = max(rates.get(key, 0.0), rate)
        if key == "threadsx1-single" and "threadsx1" in last:
            pairs["batch"].append(last["threadsx1"] / rate)
        if key == "threadsx2" and "threadsx1" in last:
            pairs["threads"].append(rate / last["threadsx1"])
        last[key] = rate
        per_step_us = 1e6 * wall * workers / (args.cases * steps)
        print(
            f"{key:17s}: {wall:7.2f} s = {rate:6.2f} cases/s = {rate / workers:6.2f} cases/s per "
            f"core, {per_step_us:5.2f} us per case-step per core  "
            f"(statuses: {dict(frame['status'].value_counts())})"
        )
    ghz = nominal_ghz()
    single, batched = rates["threadsx1-single"], rates["threadsx1"]
    for name, rate in (("one case at a time", single), ("batched", batched)):
        us = 1e6 / (rate * steps)
        print(
            f"{name:18s}: {rate:6.2f} cases/s per core, {us:5.2f} us = ~{us * ghz * 1e3:,.0f} "
            f"cycles per case-step at {ghz:.2f} GHz ({us / ARITHMETIC_BOUND_US:4.1f}x the "
            f"{ARITHMETIC_BOUND_US} us arithmetic bound)"
        )
    print(
        f"batched vs one at a time, per core: {batched / single:.2f}x best vs best, adjacent "
        f"pairs {', '.join(f'{r:.2f}x' for r in pairs['batch'])} (target >= 3x)"
    )
    print(
        f"batched thread scaling 1 -> 2 cores: {rates['threadsx2'] / rates['threadsx1']:.2f}x best "
        f"vs best, adjacent pairs {', '.join(f'{r:.2f}x' for r in pairs['threads'])} "
        "(target >= 1.8x)"
    )
    cols = [c for c in frames["threadsx1"].columns if c != "wall_time"]
    for key, frame in frames.items():
        same = frame[cols].equals(frames["threadsx1"][cols])
        print(f"{key:17s}: identical rows to threadsx1: {same}")


if __name__ == "__main__":
    main()
