"""Benchmark: a 200-case Scenario 1 robustness sweep (+-20 % on M and D, random disturbance
phases) on 1 and 2 threads and on a 2-worker Dask LocalCluster; prints cases per second, the
thread scaling ratio (target >= 1.8x from 1 to 2 cores) and checks that all backends agree.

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
    args = parser.parse_args()
    base = af.paper_scenario(1)
    base.duration = args.duration
    uncertainty = Uncertainty(inertia=0.2, linear_damping=0.2, random_disturbance_phase=True)
    kwargs = dict(samples=args.cases, seed=2021, uncertainty=uncertainty, progress=False)
    frames, rates = {}, {}
    runs = [("threads", 1), ("threads", 2)] + ([] if args.no_dask else [("dask", 2)])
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
        frames[key], rates[key] = frame, args.cases / wall
        print(
            f"{key:10s}: {args.cases} cases of {args.duration:g} s in {wall:7.2f} s = "
            f"{rates[key]:6.2f} cases/s  (statuses: {dict(frame['status'].value_counts())})"
        )
    print(
        f"thread scaling 1 -> 2 cores: {rates['threadsx2'] / rates['threadsx1']:.2f}x (target >= 1.8x)"
    )
    cols = [c for c in frames["threadsx1"].columns if c != "wall_time"]
    for key, frame in frames.items():
        same = frame[cols].equals(frames["threadsx1"][cols])
        print(f"{key:10s}: identical numbers to threadsx1: {same}")


if __name__ == "__main__":
    main()
