"""The durable sweep store: its overhead per case and the driver's memory over a long sweep.

    python benchmarks/sweep_store.py --overhead 2000          # store vs no store, same cases
    python benchmarks/sweep_store.py --memory 100000          # RSS over a 10^5-case stored sweep

``--overhead N``: the same N short cases (Scenario 1, PD, ``--duration`` s) swept without and
with a store (fresh folder), alternated over ``--repeats`` rounds in this process; prints the
wall time per case of each and the store's extra time per case (median of the rounds).

``--memory N``: one stored sweep of N short cases; a sampler thread reads the resident set
(/proc/self/statm) and the number of objects the garbage collector tracks every half second;
prints them at every tenth of the cases stored and the growth from the first tenth to the end
of the run (rows stream to the store: the driver keeps none of them), then the peak of the
compaction and read-back that follow.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import tempfile
import threading
import time

import auvfunnel as af

PAGE = os.sysconf("SC_PAGE_SIZE")


def rss() -> int:
    with open("/proc/self/statm") as handle:
        return int(handle.read().split()[1]) * PAGE


def _base(duration: float):
    scenario = af.paper_scenario(1)
    scenario.duration = duration
    scenario.record_every = 10
    return scenario


def overhead(cases: int, duration: float, repeats: int, workers: int | None) -> None:
    base = _base(duration)
    grid = {"duration": [duration + 1e-6 * i for i in range(cases)]}  # N distinct cases
    plain_times, store_times = [], []
    for _ in range(repeats):
        start = time.perf_counter()
        af.sweep(base, grid=grid, controllers=["pd"], workers=workers, progress=False)
        plain_times.append(time.perf_counter() - start)
        folder = tempfile.mkdtemp(prefix="store-bench-")
        try:
            start = time.perf_counter()
            af.sweep(
                base, grid=grid, controllers=["pd"], workers=workers, progress=False, store=folder
            )
            store_times.append(time.perf_counter() - start)
            fragments = len(os.listdir(os.path.join(folder, "rows")))
        finally:
            shutil.rmtree(folder, ignore_errors=True)
    plain, stored = statistics.median(plain_times), statistics.median(store_times)
    print(
        f"{cases} cases of {duration} s (PD, Scenario 1), workers={workers}, "
        f"median of {repeats} rounds; {fragments} fragments"
    )
    print(f"  without store: {1e3 * plain / cases:.3f} ms per case")
    print(
        f"  with store:    {1e3 * stored / cases:.3f} ms per case "
        f"(ratio {stored / plain:.2f}, +{1e3 * (stored - plain) / cases:.3f} ms per case)"
    )


def memory(cases: int, duration: float, workers: int | None) -> None:
    import gc

    from auvfunnel.store import SweepStore

    base = _base(duration)
    grid = {"duration": [duration + 1e-7 * i for i in range(cases)]}
    folder = tempfile.mkdtemp(prefix="store-memory-")
    # (time, fragments stored, RSS, objects tracked by gc, run over: compacting or reading back)
    samples: list[tuple[float, int, int, int, bool]] = []
    done, over = threading.Event(), threading.Event()
    rows = os.path.join(folder, "rows")
    compact = SweepStore.compact

    def compact_marked(self):  # the run ends where the compaction begins
        over.set()
        return compact(self)

    def sampler() -> None:
        while not done.is_set():
            ended = over.is_set()
            stored = len(os.listdir(rows)) if os.path.isdir(rows) else 0
            samples.append((time.perf_counter(), stored, rss(), len(gc.get_objects()), ended))
            done.wait(0.5)

    thread = threading.Thread(target=sampler, daemon=True)
    start = time.perf_counter()
    SweepStore.compact = compact_marked  # type: ignore[method-assign]
    thread.start()
    try:
        frame = af.sweep(
            base, grid=grid, controllers=["pd"], workers=workers, progress=False, store=folder
        )
        over.set()
        done.set()
        thread.join()
        end_rss = rss()
        fragments = len(os.listdir(rows))
    finally:
        SweepStore.compact = compact  # type: ignore[method-assign]
        shutil.rmtree(folder, ignore_errors=True)
    wall = time.perf_counter() - start
    print(
        f"{cases} cases of {duration} s in {wall:.0f} s ({1e3 * wall / cases:.2f} ms per case), "
        f"{fragments} fragments, {len(frame)} rows read back"
    )
    run = [sample for sample in samples if not sample[4]]
    most = max((stored for _, stored, *_ in run), default=0)
    print("  stored fragments   driver RSS [MiB]   gc objects")
    step = max(1, most // 10)
    shown = set()
    for _, stored, resident, objects, _ in run:
        if stored // step not in shown:
            shown.add(stored // step)
            print(f"  {stored:9d}          {resident / 2**20:8.1f}        {objects:9d}")
    tenth = [(stored, r, o) for _, stored, r, o, _ in run if stored >= step]
    if tenth:
        (first, r0, o0), (last, r1, o1) = tenth[0], tenth[-1]
        per_case = (last - first) / most * cases if most else 0
        print(
            f"  growth from the first tenth to the end of the run ({per_case:.0f} cases): "
            f"{(r1 - r0) / 2**20:+.1f} MiB ({(r1 - r0) / max(per_case, 1):+.0f} B per case), "
            f"{o1 - o0:+d} gc objects"
        )
    after = [r for _, _, r, _, ended in samples if ended]
    if after:
        print(
            f"  afterwards (compaction, reading the {len(frame)}-row table back): peak "
            f"{max(after) / 2**20:.1f} MiB, at the end {end_rss / 2**20:.1f} MiB"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--overhead", type=int, default=0)
    parser.add_argument("--memory", type=int, default=0)
    parser.add_argument("--duration", type=float, default=0.05)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args()
    if args.overhead:
        overhead(args.overhead, args.duration, args.repeats, args.workers)
    if args.memory:
        memory(args.memory, args.duration, args.workers)
    if not (args.overhead or args.memory):
        parser.print_help()


if __name__ == "__main__":
    main()
