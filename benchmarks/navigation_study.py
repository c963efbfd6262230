"""The study of docs/navigation.md: NFRLC, PPC-MNN and PD on Scenario 1 with the work-class
suite and on the BlueROV2 with its own suite, under the truth, white pose noise, the
navigation filter on nominal sensors and on degraded ones (auvfunnel.navigation). Prints the
table (Markdown) that the page shows.

    python benchmarks/navigation_study.py [--duration 100] [--seed 0]
"""

from __future__ import annotations

import argparse
import time

from auvfunnel.navigation import navigation_study


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=None)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    start = time.perf_counter()
    table = navigation_study(duration=args.duration, seed=args.seed)
    columns = [
        "task",
        "measurement",
        "controller",
        "status",
        "true_margin",
        "estimated_margin",
        "true_breach",
        "rms_position_error",
        "rms_navigation_position",
        "max_navigation_position",
        "rms_navigation_attitude",
    ]
    print(table[columns].to_markdown(index=False, floatfmt=".4g"))
    print(f"\n{len(table)} runs in {time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    main()
