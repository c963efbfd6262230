"""Benchmark: Scenario 1 closed loop, C++ core against the NumPy reference in the same run.

Prints the wall time of each, their ratio per RK4 step, microseconds per step of the C++ loop,
and (when valgrind is available) the instructions per step counted by callgrind, which are
stable across noisy machines. Targets: C++ >= 200x (issue 3) / 300x (issue 6) faster than the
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


def time_cpp(duration: float, controller: str, repeats: int) -> tuple[list[float], int]:
    """Wall times of `repeats` runs (simulate(): construction, loop, arrays)."""
    s = af.paper_scenario(1)
    s.duration = duration
    walls = []
    for _ in range(repeats):
        start = time.perf_counter()
        r = af.simulate(s, controller)
        walls.append(time.perf_counter() - start)
        assert r.finished, r.status
    return walls, s.steps()


def time_reference(duration: float, controller: str) -> tuple[float, int]:
    s = af.paper_scenario(1)
    s.duration = duration
    params = reference_params(s)
    start = time.perf_counter()
    out = reference.simulate_closed_loop(params, controller, record_every=s.record_every)
    wall = time.perf_counter() - start
    assert out["status"] == "finished", out["status"]
    return wall, s.steps()


def callgrind_instructions(controller: str, seconds: float = 2.0) -> float | None:
    """Instructions per RK4 step of the C++ loop alone (bench_step under callgrind), with the
    fixed cost of construction removed by differencing two durations."""
    if shutil.which("valgrind") is None or shutil.which("cmake") is None:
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
    subprocess.run(cmd, check=True, capture_output=True)
    subprocess.run(
        ["cmake", "--build", str(build), "--target", "bench_step", "-j", str(os.cpu_count() or 2)],
        check=True,
        capture_output=True,
    )
    counts = []
    for duration in (seconds, 2 * seconds):
        done = subprocess.run(
            [
                "valgrind",
                "--tool=callgrind",
                "--callgrind-out-file=/dev/null",
                str(build / "bench_step"),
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
    for controller in args.controllers:
        # C++ runs before and after the reference: the machine's speed drifts over minutes,
        # and the ratio should compare the same stretch of time
        before, cpp_steps = time_cpp(args.duration, controller, (args.repeats + 1) // 2)
        ref_wall, ref_steps = time_reference(args.reference_duration, controller)
        after, _ = time_cpp(args.duration, controller, args.repeats // 2)
        cpp_wall, cpp_best = statistics.median(before + after), min(before + after)
        cpp_us = 1e6 * cpp_wall / cpp_steps
        ref_us = 1e6 * ref_wall / ref_steps
        print(
            f"[{controller}] C++ : {args.duration:g} s run in {cpp_wall:.3f} s "
            f"(median of {args.repeats}; best {cpp_best:.3f} s), {cpp_us:.2f} us per RK4 step "
            f"(best {1e6 * cpp_best / cpp_steps:.2f}; target <= 3 us, issue 6)"
        )
        print(
            f"[{controller}] NumPy reference: {args.reference_duration:g} s run in {ref_wall:.2f} s, "
            f"{ref_us:.1f} us per RK4 step"
        )
        print(
            f"[{controller}] ratio (per step) NumPy / C++ = {ref_us / cpp_us:.0f}x with the C++ "
            f"median, {ref_us / (1e6 * cpp_best / cpp_steps):.0f}x with its best "
            f"(targets: >= 200x issue 3, >= 300x issue 6)"
        )
        print(
            f"[{controller}] 100 s Scenario 1 run: {cpp_us * 1e5 / 1e6:.3f} s "
            f"(targets: <= 0.5 s issue 3, <= 0.3 s issue 6)"
        )
        if not args.no_callgrind:
            instructions = callgrind_instructions(controller)
            if instructions is None:
                print(f"[{controller}] callgrind: not available")
            else:
                print(f"[{controller}] callgrind: {instructions:,.0f} instructions per RK4 step")


if __name__ == "__main__":
    main()
