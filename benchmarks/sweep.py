"""Benchmark: a 200-case Scenario 1 robustness sweep (+-20 % on M and D, random disturbance
phases) on 1 and 2 threads and on a 2-worker Dask LocalCluster; prints cases per second, the
thread scaling ratio (target >= 1.8x from 1 to 2 cores) and checks that all backends agree.
On a shared machine the speed of a core drifts over minutes: the thread runs alternate
(1, 2, 1, 2, ...) for --rounds rounds, and the ratio is taken from the best run of each and
from each adjacent pair. Each run also prints the C++ loop's own time per case and the share of
the workers' time spent in it: a pool that keeps its workers in the loop scales as the
machine's cores do (two loops at once run slower per core on a shared host).

    python benchmarks/sweep.py                 # 200 cases of the full 100 s scenario
    python benchmarks/sweep.py --duration 20   # quicker
"""

from __future__ import annotations

import argparse
import time

import auvfunnel as af
from auvfunnel.sweep import Uncertainty, sweep


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=200)
    parser.add_argument("--duration", type=float, default=100.0)
    parser.add_argument("--no-dask", action="store_true")
    parser.add_argument("--rounds", type=int, default=2, help="alternating 1/2-thread rounds")
    args = parser.parse_args()
    base = af.paper_scenario(1)
    base.duration = args.duration
    uncertainty = Uncertainty(inertia=0.2, linear_damping=0.2, random_disturbance_phase=True)
    kwargs = dict(samples=args.cases, seed=2021, uncertainty=uncertainty, progress=False)
    frames, rates = {}, {}
    pairs: list[float] = []
    last_single = float("nan")
    runs = [("threads", 1), ("threads", 2)] * max(1, args.rounds)
    runs += [] if args.no_dask else [("dask", 2)]
    for backend, workers in runs:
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
                frame = sweep(base, backend="dask", client=client, **kwargs)
                wall = time.perf_counter() - start
        else:
            start = time.perf_counter()
            frame = sweep(base, backend=backend, workers=workers, **kwargs)
            wall = time.perf_counter() - start
        key = f"{backend}x{workers}"
        rate = args.cases / wall
        frames[key] = frame
        rates[key] = max(rates.get(key, 0.0), rate)
        if backend == "threads" and workers == 2:
            pairs.append(rate / last_single)
        if backend == "threads" and workers == 1:
            last_single = rate
        # the C++ loop's own time per case, and the share of the workers' time spent in it:
        # what tells a slower machine (both cores busy) from a pool that waits (GIL, Python)
        loop_ms = 1e3 * frame["wall_time"].mean()
        busy = frame["wall_time"].sum() / (workers * wall)
        print(
            f"{key:10s}: {args.cases} cases of {args.duration:g} s in {wall:7.2f} s = "
            f"{rate:6.2f} cases/s, C++ loop {loop_ms:6.1f} ms per case, workers {100 * busy:3.0f} % "
            f"in it  (statuses: {dict(frame['status'].value_counts())})"
        )
    print(
        f"thread scaling 1 -> 2 cores: {rates['threadsx2'] / rates['threadsx1']:.2f}x best vs best, "
        f"adjacent pairs {', '.join(f'{r:.2f}x' for r in pairs)} (target >= 1.8x)"
    )
    cols = [c for c in frames["threadsx1"].columns if c != "wall_time"]
    for key, frame in frames.items():
        same = frame[cols].equals(frames["threadsx1"][cols])
        print(f"{key:10s}: identical numbers to threadsx1: {same}")


if __name__ == "__main__":
    main()
