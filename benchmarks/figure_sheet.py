"""Benchmark of the main job's figure sheet: ``figure_sheet(result)`` + ``savefig`` (PNG).

The figure of ``auvfunnel run paper1 --controller nfrlc``: Scenario 1 (100 s, every 10th
sample recorded: 10,001 samples per signal, 1,001 per weight entry), NFRLC, the sixteen
panels of Figure 4 on their 4x4 sheet, saved at the CLI's default 110 dpi. In one process,
in alternating rounds (best round of each kept), three ways of making the same sheet:

* ``constrained, every sample``: matplotlib's constrained layout at each draw (savefig lays
  the sheet out on a draft drawing, then draws it again) and every sample drawn
  (``decimate=False``): the sheet before line decimation;
* ``constrained, decimated``: constrained layout, lines decimated at draw time: the sheet
  before its fixed layout (``plotting._figure_sheet(..., constrained=True)``);
* ``fixed, decimated``: ``figure_sheet(result)`` as it is, the axes placed once where
  constrained layout would put them, no layout engine: one draw.

* ``matplotlib's floor``: no auvfunnel code at all: a plain matplotlib sheet of the same size,
  dpi and 4x4 grid (panel (a) in 3-D), placed once (no layout engine, one draw), each panel with a title, axis labels, a grid, three
  short lines (100 samples) and their legend. What any sheet of sixteen such panels costs in
  matplotlib: the sheet cannot get much below it.

For each: wall time of building the sheet and of saving it, CPU time, and the ratio of each
to the fixed layout's. The machine's load is printed before and after (the times are wall times of
one process: on a busy machine take the best of more rounds). ``--every N`` records every
Nth step instead of every 10th (longer lines: more for decimation to drop).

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

FLOOR = "matplotlib's floor"
VARIANTS = {
    # name: (constrained layout, decimate)
    "constrained, every sample": (True, False),
    "constrained, decimated": (True, True),
    "fixed, decimated": (False, True),
    FLOOR: (None, False),
}


def floor_sheet(figsize=(22.0, 17.0)):
    """Sixteen plain matplotlib panels on the sheet's grid (see the module docstring)."""
    import numpy as np

    fig = plt.figure(figsize=figsize)  # no layout engine, like the sheet: one draw
    fig.subplots_adjust(left=0.04, right=0.99, bottom=0.04, top=0.95, wspace=0.3, hspace=0.35)
    t = np.linspace(0.0, 100.0, 100)
    for n in range(16):
        ax = fig.add_subplot(4, 4, n + 1, projection="3d" if n == 0 else None)
        for j in range(3):
            if n == 0:
                ax.plot(t, np.sin(t / (10 + j)), np.cos(t / (10 + j)), label=f"line {j + 1}")
            else:
                ax.plot(t, np.sin(t / (10 + j)), label=f"line {j + 1}")
        ax.set_title(f"({'abcdefghijklmnop'[n]}) panel {n + 1}", loc="left", fontsize="medium")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("value [-]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
    fig.suptitle("paper1: nfrlc", fontsize="x-large")
    return fig


def build(result, constrained: bool | None, decimate: bool):
    """The sheet of ``figure_sheet(result, title=..., decimate=...)``, laid out either way
    (``constrained=None``: :func:`floor_sheet` instead)."""
    if constrained is None:
        return floor_sheet()
    if not constrained:
        return plotting.figure_sheet(result, title="paper1: nfrlc", decimate=decimate)
    return plotting._figure_sheet(
        result,
        None,
        "paper1: nfrlc",
        None,
        (22.0, 17.0),
        None,
        decimate,
        {},
        constrained=True,
    )


def sheet_time(
    result, dpi: float, constrained: bool | None, decimate: bool
) -> tuple[float, float, float]:
    """(wall build, wall save, cpu total) seconds of one sheet + savefig."""
    cpu = time.process_time()
    start = time.perf_counter()
    fig = build(result, constrained, decimate)
    built = time.perf_counter()
    fig.savefig(io.BytesIO(), format="png", dpi=dpi)
    saved = time.perf_counter()
    cpu = time.process_time() - cpu
    plt.close(fig)
    return built - start, saved - built, cpu


def load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load {one:.1f} / {five:.1f} / {fifteen:.1f} (1 / 5 / 15 min) on {os.cpu_count()} cores"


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
        f"{args.dpi:g} dpi, matplotlib {matplotlib.__version__}"
    )
    print(f"before: {load()}")
    for constrained, decimate in VARIANTS.values():  # warm-up: fonts, imports, caches
        sheet_time(result, args.dpi, constrained, decimate)
    best: dict[str, tuple[float, float, float]] = {}
    for _ in range(args.rounds):
        for name, (constrained, decimate) in VARIANTS.items():
            t = sheet_time(result, args.dpi, constrained, decimate)
            if name not in best or sum(t[:2]) < sum(best[name][:2]):
                best[name] = t
    print(f"after:  {load()}")
    now = sum(best["fixed, decimated"][:2])
    for name, (build_s, save_s, cpu) in best.items():
        total = build_s + save_s
        print(
            f"{name:>26}: figure_sheet {build_s:5.2f} s + savefig {save_s:5.2f} s = "
            f"{total:5.2f} s wall ({cpu:5.2f} s CPU), {total / now:4.2f}x the fixed layout's"
        )
    print(f"(wall, best of {args.rounds} rounds each, alternating in one process)")
    floor = sum(best[FLOOR][:2])
    print(f"the sheet is {now / floor:.2f}x matplotlib's floor for sixteen panels ({floor:.2f} s)")


if __name__ == "__main__":
    main()
