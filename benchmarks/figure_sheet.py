"""Benchmark of the main job's figure sheet: ``figure_sheet(result)`` + ``savefig`` (PNG).

The figure of ``auvfunnel run paper1 --controller nfrlc``: Scenario 1 (100 s, every 10th
sample recorded: 10,001 samples per signal, 1,001 per weight entry), NFRLC, the sixteen
panels of Figure 4 on their 4x4 sheet, saved at the CLI's default 110 dpi. In one process,
in alternating rounds (best round kept): every sample drawn (``decimate=False``, the former
behaviour) against the lines decimated at draw time (``decimate=True``, the default), with
wall and CPU time of building the sheet and of saving it, and the ratio. ``--every N``
records every Nth step instead of every 10th (longer lines: more for decimation to drop).

    python benchmarks/figure_sheet.py [--rounds 3] [--dpi 110] [--every 10]
"""

from __future__ import annotations

import argparse
import io
import os
import time

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

import auvfunnel as af  # noqa: E402
from auvfunnel import plotting  # noqa: E402


def sheet_time(result, dpi: float, decimate: bool) -> tuple[float, float, float]:
    """(wall build, wall save, cpu total) seconds of one figure_sheet + savefig."""
    cpu = time.process_time()
    start = time.perf_counter()
    fig = plotting.figure_sheet(result, title="paper1: nfrlc", decimate=decimate)
    built = time.perf_counter()
    fig.savefig(io.BytesIO(), format="png", dpi=dpi)
    saved = time.perf_counter()
    cpu = time.process_time() - cpu
    plt.close(fig)
    return built - start, saved - built, cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--dpi", type=float, default=110.0)
    parser.add_argument("--every", type=int, default=None, help="record every Nth step")
    args = parser.parse_args()
    scenario = af.paper_scenario(1)
    if args.every:
        scenario.record_every = args.every
    result = af.simulate(scenario, controller="nfrlc")
    print(
        f"Scenario 1, NFRLC: {len(result.t)} samples per signal, {len(result.t_weights)} per "
        f"weight entry ({result.W.shape[1]} W_hat + {result.V.shape[1]} V_hat entries), "
        f"{args.dpi:g} dpi, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}, "
        f"matplotlib {matplotlib.__version__}"
    )
    sheet_time(result, args.dpi, True)  # warm-up: fonts, mathtext and import caches
    best: dict[bool, tuple[float, float, float]] = {}
    for _ in range(args.rounds):
        for decimate in (False, True):
            t = sheet_time(result, args.dpi, decimate)
            if decimate not in best or sum(t[:2]) < sum(best[decimate][:2]):
                best[decimate] = t
    for decimate, label in ((False, "every sample (before)"), (True, "decimated (after)")):
        build, save, cpu = best[decimate]
        print(
            f"{label:>22}: figure_sheet {build:6.2f} s + savefig {save:6.2f} s = "
            f"{build + save:6.2f} s wall ({cpu:6.2f} s CPU)"
        )
    before, after = sum(best[False][:2]), sum(best[True][:2])
    print(f"before / after: {before / after:.2f}x (wall, best of {args.rounds} rounds each)")


if __name__ == "__main__":
    main()
