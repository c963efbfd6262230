"""The wider comparison of docs/controllers.md: every law on both paper scenarios, the BlueROV2 and
the RexROV2, at the simulation step (the built-in laws continuous, the field's laws every h) and
at 20 Hz, and the digital rate study (control period and delay) on Scenario 1.

    python3 benchmarks/field_comparison.py [--duration 100] [--out field_comparison.md]

Prints Markdown tables (and writes them to --out): status, funnel kept, worst min margin, RMS
error over the second half (position m, attitude rad), control energy, saturation fraction and
total variation of tau (the columns of auvfunnel.compare).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import auvfunnel as af
from auvfunnel import registry
from auvfunnel.paper.chatter import tuned_scenario
from auvfunnel.tuning import SEARCH_SPACES, TUNED_FIELD_FACTORS, apply_factors, tuned_controller

LAWS = ("nfrlc", "ppc_mnn", "nppofc", "pd", "lc_ppc", "funnel", "backstepping")


def _scenarios(duration):
    out = {}
    for number in (1, 2):
        s = af.paper_scenario(number)
        out[f"paper{number}"] = s
    for name in ("bluerov2_heavy", "rexrov2"):
        out[name] = af.vehicle_scenario(name)
    for s in out.values():
        if duration is not None:
            s.duration = min(s.duration, duration)
    return out


def _halves(vector):
    """'t / r' where each half (surge-heave, roll-yaw) holds one value, the halves listed
    otherwise."""
    parts = []
    for half in (vector[:3], vector[3:]):
        values = sorted(set(half.tolist()), key=half.tolist().index)
        parts.append(", ".join(f"{v:.3g}" for v in (values if len(values) > 1 else half[:1])))
    return " / ".join(parts)


def _gain_tables(plants):
    """One table per field law: each searched gain vector as tuned for each plant (the defaults
    where TUNED_FIELD_FACTORS holds no entry), three significant digits."""
    lines = ["", "### Tuned gains (translation / rotation)"]
    for name, fields in SEARCH_SPACES.items():
        lines += ["", f"**{registry.label(name)}**", ""]
        lines.append("| plant | " + " | ".join(f"`{f}`" for f in fields) + " |")
        lines.append("|---|" + "---|" * len(fields))
        for plant in ("defaults", *plants):
            factors = TUNED_FIELD_FACTORS.get((name, plant), {})
            p = apply_factors(name, factors)
            cells = [_halves(np.asarray(getattr(p, f), dtype=float)) for f in fields]
            lines.append(f"| {plant} | " + " | ".join(cells) + " |")
    return lines


def _controller(name, plant):
    """The built-in laws by name (the scenario's gains), the field's with their tuned gains."""
    return tuned_controller(name, plant) if name in registry.FIELD_NAMES else name


def _row(name, result, scenario):
    e = np.asarray(result.e)
    half = e[len(e) // 2 :]
    rms_position = float(np.sqrt(np.mean(half[:, :3] ** 2)))
    rms_attitude = float(np.sqrt(np.mean(half[:, 3:] ** 2)))
    tau = np.asarray(result.tau_applied)
    t = np.asarray(result.t)
    dt = np.diff(t, prepend=t[0])
    energy = float(np.sum(np.sum(tau**2, axis=1) * dt))
    limit = np.asarray(scenario.vehicle.tau_max)
    saturated = float(np.mean(np.any(np.abs(tau) >= limit * (1 - 1e-9), axis=1)))
    variation = float(np.sum(np.abs(np.diff(tau, axis=0))))
    margin = float(np.min(result.min_margin))
    # kept: the whole run inside the funnel (a run stopped early kept it only until it stopped)
    kept = margin > 0 and result.status.status == af.Status.finished
    return (
        f"| {registry.label(name)} | {result.status.status.name} | {'yes' if kept else 'no'} | "
        f"{margin:.3f} | {rms_position:.4f} | {rms_attitude:.4f} | {energy:.3g} | "
        f"{saturated:.3f} | {variation:.3g} |"
    )


HEADER = (
    "| law | status | funnel kept | min margin | RMS e position (m) | RMS e attitude (rad) | "
    "energy (N²s) | saturated | total variation |\n|---|---|---|---|---|---|---|---|---|"
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=None)
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    lines = []
    started = time.perf_counter()
    for label, base in _scenarios(args.duration).items():
        for period in (0.0, 0.05):
            s = base.copy()
            s.control_period = period
            rate = "every step" if period == 0 else "20 Hz"
            lines += ["", f"### {label}, {rate}", "", HEADER]
            for name in LAWS:
                try:
                    result = af.simulate(s, _controller(name, label))
                except ValueError as error:
                    lines.append(f"| {registry.label(name)} | refused: {error} |")
                    continue
                lines.append(_row(name, result, s))
            # the NFRLC with the settings of its own search (docs/chatter.md), on every plant
            tuned = tuned_scenario(int(label[-1]) if label.startswith("paper") else label)
            tuned.control_period = period
            if args.duration is not None:
                tuned.duration = min(tuned.duration, args.duration)
            row = _row("nfrlc", af.simulate(tuned, "nfrlc"), tuned)
            lines.append(row.replace("| NFRLC |", "| NFRLC (tuned settings) |", 1))
    lines += ["", "### Rate study (paper scenario 1): funnel kept at control period / delay", ""]
    periods = (0.0, 0.01, 0.02, 0.05)
    delays = (0, 1)
    lines.append(
        "| law | "
        + " | ".join(f"T_c {p * 1000:.0f} ms, delay {d}" for p in periods for d in delays)
        + " |"
    )
    lines.append("|---|" + "---|" * (len(periods) * len(delays)))
    for name in LAWS:
        cells = []
        for period in periods:
            for delay in delays:
                s = af.paper_scenario(1)
                if args.duration is not None:
                    s.duration = min(s.duration, args.duration)
                s.control_period = period
                if delay and period == 0:
                    cells.append("-")
                    continue
                s.measurement_delay = delay * period
                try:
                    r = af.simulate(s, _controller(name, "paper1"))
                except ValueError:
                    cells.append("refused")
                    continue
                margin = float(np.min(r.min_margin))
                finished = r.status.status == af.Status.finished
                cells.append(
                    ("yes" if margin > 0 and finished else "no")
                    + f" ({margin:.3f}"
                    + ("" if finished else f", {r.status.status.name} at {r.status.time:.0f} s")
                    + ")"
                )
        lines.append(f"| {registry.label(name)} | " + " | ".join(cells) + " |")
    lines += _gain_tables(list(_scenarios(args.duration)))
    text = "\n".join(lines)
    print(text)
    print(f"\n({time.perf_counter() - started:.0f} s)")
    if args.out:
        with open(args.out, "w") as f:
            f.write(text + "\n")


if __name__ == "__main__":
    main()
