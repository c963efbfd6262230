"""The NMPC rows of docs/controllers.md: both paper scenarios at 10 and 20 Hz with the default
settings, the metrics of benchmarks/field_comparison.py and the solve time per period (median,
worst) against the period itself.

    python3 benchmarks/nmpc_study.py [--duration 100]
"""

from __future__ import annotations

import argparse
import time

from field_comparison import HEADER, _row  # noqa: E402  (benchmarks/ is the script's folder)

import auvfunnel as af
from auvfunnel.nmpc import NmpcController


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=None)
    args = parser.parse_args()
    print(HEADER.replace("| law |", "| scenario, rate |", 1))
    timings = []
    for number in (1, 2):
        for period in (0.1, 0.05):
            s = af.paper_scenario(number)
            s.control_period = period
            if args.duration is not None:
                s.duration = args.duration
            c = NmpcController()
            started = time.perf_counter()
            r = af.simulate(s, c)
            wall = time.perf_counter() - started
            row = _row("nmpc", r, s).replace(
                "| NMPC (CasADi) |", f"| paper {number}, {1 / period:.0f} Hz |", 1
            )
            print(row, flush=True)
            t = c.solve_time_summary()
            timings.append(
                f"| paper {number}, {1 / period:.0f} Hz | {t['solves']} | {t['median'] * 1e3:.1f} | "
                f"{t['worst'] * 1e3:.1f} | {period * 1e3:.0f} | {wall:.0f} |"
            )
    print(
        "\n| scenario, rate | solves | median solve (ms) | worst solve (ms) | period (ms) | run wall (s) |"
    )
    print("|---|---|---|---|---|---|")
    print("\n".join(timings))


if __name__ == "__main__":
    main()
