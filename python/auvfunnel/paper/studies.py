"""Studies built on the public API. :func:`digital_control_study`: at what control rate, and
with how much measurement delay, does each controller still keep its funnels?

Every case is one run of a paper scenario with ``Scenario.control_period`` = T_c (0: the
continuous mode of docs/spec.md §3) and ``Scenario.measurement_delay`` = d periods; the built-in
laws advance their states by one RK4 step of T_c per sample (see
:class:`~auvfunnel.BuiltinController`). ``python -m auvfunnel.paper.studies`` (or ``auvfunnel
digital-study``) writes the table and ``digital.md``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from .. import _core
from ..controllers import fresh_controller
from ..metrics import AXES, summary
from ..runner import check_backend, map_chunks, run_loops, workers_from
from ..scenarios import paper_scenario
from ..simulation import Result

__all__ = [
    "DIGITAL_PERIODS",
    "DIGITAL_DELAYS",
    "digital_control_study",
    "digital_study_markdown",
    "last_kept_period",
]

DIGITAL_PERIODS = (0.0, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05)
"""Control periods of the study [s]; 0 = continuous."""
DIGITAL_DELAYS = (0, 1, 2)
"""Measurement delays of the study, in control periods."""


def _case_scenario(number: int, period: float, delay: int, duration: float | None):
    scenario = paper_scenario(number)
    if duration is not None:
        scenario.duration = duration
    scenario.control_period = period
    scenario.measurement_delay = delay * period
    scenario.weights.enabled = False
    return scenario


def _row(number: int, controller: str, period: float, delay: int, result: Result):
    row: dict[str, Any] = {
        "scenario": number,
        "controller": controller,
        "control_period": period,
        "delay_periods": delay,
        "delay": delay * period,
    }
    metrics = summary(result)
    kept = result.finished and bool(np.all(result.min_margin > 0.0))
    worst = int(np.argmin(result.min_margin))
    if result.status_name == "funnel_breach":
        breach_time, breach_axis = result.status.time, AXES[result.status.axis]
    elif result.first_breach_time >= 0.0:
        breach_time, breach_axis = result.first_breach_time, AXES[worst]
    else:
        breach_time, breach_axis = math.nan, ""
    row.update(
        status=result.status_name,
        end_time=result.status.time,
        kept=kept,
        breach_time=breach_time,
        breach_axis=breach_axis,
        min_margin=float(np.min(result.min_margin)),
        worst_axis=AXES[worst],
        rms_error=metrics["rms_error"],
        control_energy=metrics["control_energy"],
        saturation_fraction=metrics["saturation_fraction"],
        total_variation=metrics["total_variation"],
    )
    return row


def _rows(cases: Sequence[tuple], duration: float | None, batch: bool) -> list[dict[str, Any]]:
    """The rows of a chunk of (scenario, controller, period, delay) cases, run on this thread."""
    loops = [
        _core.ClosedLoop(_case_scenario(n, p, d, duration), fresh_controller(c))
        for n, c, p, d in cases
    ]
    run_loops(loops, 1, batch)
    return [_row(n, c, p, d, Result.from_loop(loop)) for (n, c, p, d), loop in zip(cases, loops)]


def _crashed_row(case: tuple, message: str) -> dict[str, Any]:
    number, controller, period, delay = case
    return {
        "scenario": number,
        "controller": controller,
        "control_period": period,
        "delay_periods": delay,
        "delay": delay * period,
        "status": "crashed",
        "kept": False,
        "message": message,
    }


def digital_control_study(
    scenarios: Sequence[int] = (1, 2),
    controllers: Sequence[str] = ("nfrlc", "ppc_mnn", "pd"),
    periods: Sequence[float] = DIGITAL_PERIODS,
    delays: Sequence[int] = DIGITAL_DELAYS,
    duration: float | None = None,
    workers: int | None = None,
    backend: str = "threads",
    batch: bool = False,
    progress: bool | None = None,
    client: Any = None,
    store: Any = None,
):
    """Run every (scenario, controller, period, delay) case; return a pandas DataFrame.

    Columns: the case, ``status`` and ``end_time``, ``kept`` (finished with every funnel margin
    > 0), ``breach_time`` and ``breach_axis`` (the stop of an enforced funnel, else the first
    time an unenforced one was left and the axis of the smallest margin), ``min_margin``
    (docs/spec.md §6, over every step) and its ``worst_axis``, ``rms_error``,
    ``control_energy``, ``saturation_fraction`` and ``total_variation`` of
    :func:`auvfunnel.summary` (up to the end of the run). The continuous mode (period 0) runs
    without delay only. The knobs are those of :mod:`auvfunnel.runner`: ``workers`` (None: one
    per CPU; 1: serial), ``backend`` ("threads": the core releases the GIL; "processes";
    "dask" with ``client``), ``batch`` (the continuous cases in vector lanes; off by default:
    the digital cases cannot batch) and ``progress``; the rows do not depend on them.
    ``store`` (a folder): each row is written there as its case ends and the same call again
    runs only the cases not stored yet (:func:`auvfunnel.sweep.sweep`'s store, kind
    ``digital_study``); a case whose process dies is a row with status ``crashed``.
    """
    import pandas as pd

    check_backend(backend)
    workers = workers_from("digital_control_study", workers)
    cases = [
        (n, c, p, d)
        for n in scenarios
        for c in controllers
        for p in periods
        for d in (delays if p > 0 else (0,))
    ]
    lanes = _core.batch_lane_width() if batch else 1
    if store is not None:
        from ..store import SweepStore, content_key, controller_description
        from ..sweep import run_durable

        definition = {
            "scenarios": list(scenarios),
            "controllers": [controller_description(c) for c in controllers],
            "periods": list(periods),
            "delays": list(delays),
            "duration": duration,
        }
        opened = SweepStore.open(store, "digital_study", definition)
        version = opened.manifest["package_version"]
        place = {case: i for i, case in enumerate(cases)}
        run_durable(
            _rows,
            ((content_key([list(case), duration, version]), case) for case in cases),
            (duration, batch),
            opened,
            len(cases),
            order=place.__getitem__,
            on_crash=_crashed_row,
            workers=workers,
            backend=backend,
            client=client,
            lanes=lanes,
            chunk=None,
            progress=progress,
            desc="digital study",
        )
        rows = SweepStore.read(store).rows()
    else:
        rows = map_chunks(
            _rows,
            cases,
            (duration, batch),
            workers=workers,
            backend=backend,
            client=client,
            lanes=lanes,
            progress=progress,
            desc="digital study",
            on_crash=_crashed_row,
        )
    frame = pd.DataFrame(rows)
    frame.attrs["duration"] = duration
    return frame


def last_kept_period(frame, scenario: int, controller: str, delay: int = 0) -> float:
    """The longest control period (0 = continuous) from which every shorter one, and the
    continuous mode, keep the funnel at that delay; NaN when even the continuous run breaches."""
    rows = frame[(frame.scenario == scenario) & (frame.controller == controller)]
    continuous = rows[rows.control_period == 0.0]
    if continuous.empty or not bool(continuous.kept.iloc[0]):
        return math.nan
    best = 0.0
    sampled = rows[(rows.control_period > 0.0) & (rows.delay_periods == delay)]
    for _, row in sampled.sort_values("control_period").iterrows():
        if not row.kept:
            break
        best = float(row.control_period)
    return best


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        if math.isnan(value):
            return "–"
        return f"{value:.3g}"
    return str(value)


def digital_study_markdown(frame) -> str:
    """The study as Markdown: one table per scenario and controller, and the verdicts."""
    lines = []
    for number in sorted(frame.scenario.unique()):
        for controller in frame.controller.unique():
            rows = frame[(frame.scenario == number) & (frame.controller == controller)]
            lines += [
                f"### Scenario {number}, {controller}",
                "",
                "| T_c [ms] | delay [periods] | status | kept | breach (t, axis) | min margin "
                "(axis) | RMS error | energy | saturated | total variation |",
                "|---|---|---|---|---|---|---|---|---|---|",
            ]
            for _, r in rows.sort_values(["control_period", "delay_periods"]).iterrows():
                period = "continuous" if r.control_period == 0 else f"{r.control_period * 1e3:g}"
                breach = "–" if r.breach_axis == "" else f"{r.breach_time:.4g} s, {r.breach_axis}"
                lines.append(
                    f"| {period} | {r.delay_periods} | {r.status} at {r.end_time:g} s | "
                    f"{'yes' if r.kept else 'no'} | {breach} | {r.min_margin:.3g} "
                    f"({r.worst_axis}) | {_fmt(r.rms_error)} | {_fmt(r.control_energy)} | "
                    f"{_fmt(r.saturation_fraction)} | {_fmt(r.total_variation)} |"
                )
            verdicts = []
            for delay in sorted(rows.delay_periods.unique()):
                last = last_kept_period(frame, number, controller, int(delay))
                if math.isnan(last):
                    verdicts.append(f"delay {delay}: not even the continuous run keeps the funnel")
                elif last == 0.0:
                    verdicts.append(f"delay {delay}: only the continuous mode keeps the funnel")
                else:
                    verdicts.append(
                        f"delay {delay}: keeps it up to T_c = {last * 1e3:g} ms (every shorter "
                        "period too)"
                    )
            lines += ["", "Where it stops keeping its funnel: " + "; ".join(verdicts) + ".", ""]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    import argparse

    parser = argparse.ArgumentParser(description="The digital control study (docs/digital.md).")
    parser.add_argument("--out", default="digital_study")
    parser.add_argument("--duration", type=float, default=None)
    parser.add_argument(
        "--store",
        default=None,
        help="a folder: every run is stored as it ends; rerun the same line to resume",
    )
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    frame = digital_control_study(duration=args.duration, store=args.store)
    frame.to_csv(os.path.join(args.out, "digital_study.csv"), index=False)
    with open(os.path.join(args.out, "digital_study.md"), "w") as handle:
        handle.write(digital_study_markdown(frame))
    print(f"wrote {args.out}/digital_study.csv and digital_study.md ({len(frame)} runs)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
