"""Benchmark: Scenario 1 closed loop, C++ core against the NumPy reference in the same run.

Prints the wall time of each, their ratio per RK4 step, microseconds per step of the C++ loop,
the core clock measured before each run and the cycles per step it gives (a shared host moves
its clock by up to a quarter within minutes; cycles are what compares across machines and
moments), and (when valgrind is available) the instructions per step counted by callgrind, which are
stable across noisy machines. Targets: C++ >= 200x / 300x (docs/performance.md) faster than the
reference; a 100 s run in <= 0.5 s / 0.3 s on one core.

    python benchmarks/closed_loop.py                # 100 s C++, 10 s reference
    python benchmarks/closed_loop.py --reference-duration 100
"""

from __future__ import annotations

import argparse
import os
import pathlib
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import auvfunnel as af
from auvfunnel import reference
from auvfunnel.scenarios import reference_params

ROOT = pathlib.Path(__file__).resolve().parents[1]


def time_cpp(
    duration: float, controller: str, repeats: int, bench: pathlib.Path | None
) -> tuple[list[float], list[float], int]:
    """Wall times of `repeats` runs (simulate(): construction, loop, arrays), and the core clock
    [GHz] measured just before each (empty when bench_step could not be built)."""
    s = af.paper_scenario(1)
    s.duration = duration
    walls, clocks = [], []
    for _ in range(repeats):
        if bench is not None:
            clocks.append(core_clock_ghz(bench))
        start = time.perf_counter()
        r = af.simulate(s, controller)
        walls.append(time.perf_counter() - start)
        assert r.finished, r.status
    return walls, clocks, s.steps()


def time_reference(duration: float, controller: str) -> tuple[float, int]:
    s = af.paper_scenario(1)
    s.duration = duration
    params = reference_params(s)
    start = time.perf_counter()
    out = reference.simulate_closed_loop(params, controller, record_every=s.record_every)
    wall = time.perf_counter() - start
    assert out["status"] == "finished", out["status"]
    return wall, s.steps()


def build_bench_step() -> pathlib.Path | None:
    """benchmarks/bench_step.cpp built in a temporary directory (None without cmake)."""
    if shutil.which("cmake") is None:
        return None
    build = pathlib.Path(tempfile.gettempdir()) / "auvfunnel-bench-build"
    cmd = [
        "cmake",
        "-S",
        str(ROOT),
        "-B",
        str(build),
        "-DCMAKE_BUILD_TYPE=Release",
        "-DAUVFUNNEL_BUILD_PYTHON=OFF",
        "-DAUVFUNNEL_BUILD_BENCHMARKS=ON",
        f"-DPython_EXECUTABLE={sys.executable}",
    ]
    try:
        subprocess.run(cmd, check=True, capture_output=True)
        subprocess.run(
            [
                "cmake",
                "--build",
                str(build),
                "--target",
                "bench_step",
                "-j",
                str(os.cpu_count() or 2),
            ],
            check=True,
            capture_output=True,
        )
    except subprocess.CalledProcessError:
        return None
    return build / "bench_step"


def run_bench_step(bench: pathlib.Path, duration: str, controller: str) -> dict[str, float]:
    """The numbers bench_step prints (us_per_step, core_ghz, cycles_per_step, ...) by name."""
    out = subprocess.run(
        [str(bench), duration, controller], capture_output=True, text=True, check=True
    ).stdout
    return {key: float(value) for key, value in re.findall(r"(\w+)=([0-9.]+)", out)}


def core_clock_ghz(bench: pathlib.Path) -> float:
    """The core clock now: bench_step measures it with a chain of dependent additions before and
    after its (here 1 ms, i.e. one-step) run; a shared host changes it by up to a quarter within
    minutes."""
    return run_bench_step(bench, "0.001", "nfrlc")["core_ghz"]


def callgrind_instructions(
    bench: pathlib.Path | None, controller: str, seconds: float = 2.0
) -> float | None:
    """Instructions per RK4 step of the C++ loop alone (bench_step under callgrind), with the
    fixed cost of construction removed by differencing two durations."""
    if bench is None or shutil.which("valgrind") is None:
        return None
    counts = []
    for duration in (seconds, 2 * seconds):
        done = subprocess.run(
            [
                "valgrind",
                "--tool=callgrind",
                "--callgrind-out-file=/dev/null",
                str(bench),
                str(duration),
                controller,
            ],
            capture_output=True,
            text=True,
        )
        match = re.search(r"Collected : (\d+)", done.stderr)
        if not match:
            return None
        counts.append(int(match.group(1)))
    steps = round(seconds / 1e-3)
    return (counts[1] - counts[0]) / steps


def loop_alone(bench: pathlib.Path, controller: str, repeats: int) -> list[tuple[float, float]]:
    """(us per step, core clock GHz) of `repeats` 20 s runs of the C++ loop alone (bench_step)."""
    runs = [run_bench_step(bench, "20", controller) for _ in range(repeats)]
    return [(run["us_per_step"], run["core_ghz"]) for run in runs]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=100.0, help="C++ run length [s]")
    parser.add_argument(
        "--reference-duration", type=float, default=10.0, help="NumPy run length [s]"
    )
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--controllers", nargs="+", default=["nfrlc"])
    parser.add_argument("--no-callgrind", action="store_true")
    args = parser.parse_args()
    print(
        f"SIMD kernels: {af._core.simd_target()} (AUVFUNNEL_SIMD=portable forces the portable "
        "path; both give the same bits)"
    )
    bench = build_bench_step()
    if bench is None:
        print("bench_step: not built (no cmake or the build failed): no clock, no callgrind")
    for controller in args.controllers:
        # C++ runs before and after the reference: the machine's speed drifts over minutes,
        # and the ratio should compare the same stretch of time
        before, clocks, cpp_steps = time_cpp(
            args.duration, controller, (args.repeats + 1) // 2, bench
        )
        ref_wall, ref_steps = time_reference(args.reference_duration, controller)
        after, clocks_after, _ = time_cpp(args.duration, controller, args.repeats // 2, bench)
        walls, clocks = before + after, clocks + clocks_after
        cpp_wall, cpp_best = statistics.median(walls), min(walls)
        cpp_us = 1e6 * cpp_wall / cpp_steps
        ref_us = 1e6 * ref_wall / ref_steps
        print(
            f"[{controller}] C++ : {args.duration:g} s run in {cpp_wall:.3f} s "
            f"(median of {args.repeats}; best {cpp_best:.3f} s), {cpp_us:.2f} us per RK4 step "
            f"(best {1e6 * cpp_best / cpp_steps:.2f}; target <= 3 us, docs/performance.md)"
        )
        if clocks and min(clocks) > 0.0:  # bench_step gives 0 where it cannot measure
            # cycles of each run at the clock measured just before it: comparable across
            # machines and across the clock changes of a shared host
            cycles = [1e9 * w / cpp_steps * c for w, c in zip(walls, clocks)]
            print(
                f"[{controller}] core clock before the runs {min(clocks):.2f}-{max(clocks):.2f} "
                f"GHz: {statistics.median(cycles):,.0f} cycles per RK4 step (median; best "
                f"{min(cycles):,.0f}); 3 us is {3e3 * statistics.median(clocks):,.0f} cycles "
                "at the median clock"
            )
        print(
            f"[{controller}] NumPy reference: {args.reference_duration:g} s run in {ref_wall:.2f} s, "
            f"{ref_us:.1f} us per RK4 step"
        )
        print(
            f"[{controller}] ratio (per step) NumPy / C++ = {ref_us / cpp_us:.0f}x with the C++ "
            f"median, {ref_us / (1e6 * cpp_best / cpp_steps):.0f}x with its best "
            f"(targets: >= 200x and >= 300x, docs/performance.md)"
        )
        print(
            f"[{controller}] 100 s Scenario 1 run: {cpp_us * 1e5 / 1e6:.3f} s "
            f"(targets: <= 0.5 s and <= 0.3 s, docs/performance.md)"
        )
        if bench is not None:
            runs = loop_alone(bench, controller, args.repeats)
            us = [u for u, _ in runs]
            cycles = [1e3 * u * c for u, c in runs]
            clock_text = (
                f"{statistics.median(cycles):,.0f} cycles (best {min(cycles):,.0f}) at "
                f"{min(c for _, c in runs):.2f}-{max(c for _, c in runs):.2f} GHz"
                if min(c for _, c in runs) > 0.0
                else "core clock not measured on this CPU"
            )
            print(
                f"[{controller}] C++ loop alone (bench_step, {args.repeats} runs of 20 s): "
                f"{statistics.median(us):.2f} us per step (best {min(us):.2f}), {clock_text}"
            )
        if not args.no_callgrind:
            instructions = callgrind_instructions(bench, controller)
            if instructions is None:
                print(f"[{controller}] callgrind: not available")
            else:
                print(f"[{controller}] callgrind: {instructions:,.0f} instructions per RK4 step")


if __name__ == "__main__":
    main()
