"""Scoring a controller on a suite: the cases, their rows, the scores and the aggregate.

The aggregate of a suite (docs/bench.md), for N cases of which K keep the funnel (finished,
and the true error inside the funnel on every axis at every step: every ``min_margin`` > 0):

    score = (K + Q) / (N + 1),   Q = (1/N) sum_c q_c,
    q_c = 1 / ((1 + rms_c / r_T) (1 + V_c / V_T))   for a kept case c of task T, else 0,

with rms_c the RMS error after the task's settling time, V_c the total variation of the
applied tau, r_T and V_T the task's fixed reference scales. Each q_c < 1, so Q < 1: a
controller that keeps the funnel in more cases always scores higher, whatever its accuracy
or effort elsewhere; accuracy and smoothness only order controllers that keep it equally
often. Rankings sort by (K, Q) (:func:`rank`), the same order as the score.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .. import _core
from ..controllers import fresh_controller
from ..metrics import summary
from ..runner import run_loops

__all__ = [
    "METRICS",
    "wilson_interval",
    "case_rows",
    "case_quality",
    "score_table",
    "aggregate",
    "rank",
]

METRICS = (
    "rms_error",
    "max_abs_error",
    "control_energy",
    "saturation_fraction",
    "total_variation",
    "sign_change_rate",
    "high_frequency_fraction",
)
"""The per-case metrics of :func:`auvfunnel.summary` a result keeps (docs/spec.md §6)."""


def wilson_interval(kept: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval of a proportion ``kept/n`` (95 % for the default ``z``):
    ``(p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)``; (0, 1) for n = 0."""
    if n <= 0:
        return (0.0, 1.0)
    p = kept / n
    denominator = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / denominator
    return (max(0.0, centre - half), min(1.0, centre + half))


def _row(case: Mapping[str, Any], result: Any) -> dict[str, Any]:
    row = _head(case)
    metrics = summary(result, settling_time=case["settling_time"])
    margins = np.asarray(result.min_margin, dtype=float)
    row.update(
        status=result.status_name,
        message=result.status.message,
        end_time=float(result.status.time),
        kept=bool(result.finished and np.all(margins > 0.0)),
        min_margin=float(np.min(margins)),
        min_margin_axes=[float(v) for v in margins],
    )
    estimated = getattr(result, "min_margin_estimated", None)
    if estimated is not None and np.size(estimated):
        row["min_margin_estimated"] = float(np.min(estimated))
    for name in METRICS:
        row[name] = float(metrics[name])
    row["wall_time"] = float(result.wall_time)
    return row


def _head(case: Mapping[str, Any]) -> dict[str, Any]:
    return {
        "case": case["case"],
        "task": case["task"],
        "condition": case["condition"],
        "sample": case["sample"],
    }


def failed_row(case: Mapping[str, Any], status: str, message: str) -> dict[str, Any]:
    """The row of a case that did not run (invalid for the controller, or its process died):
    not kept, no metrics."""
    row = _head(case)
    row.update(status=status, message=message, kept=False)
    return row


def case_rows(cases: Sequence[Mapping[str, Any]], batch: bool = True) -> list[dict[str, Any]]:
    """The rows of a chunk of bench cases (dicts with the scenario as a dict), run on this
    thread; the batchable ones in vector lanes. A case that cannot start (the controller
    refuses the scenario) is a row with status ``invalid``."""
    from ..scenarios import scenario_from_dict
    from ..simulation import Result

    rows: list[dict[str, Any] | None] = [None] * len(cases)
    loops, pending = [], []
    for i, case in enumerate(cases):
        try:
            scenario = scenario_from_dict(case["scenario"], partial=False)
            loop = _core.ClosedLoop(
                scenario, fresh_controller(case.get("controller_object", case["controller"]))
            )
        except (ValueError, TypeError, RuntimeError) as error:
            rows[i] = failed_row(case, "invalid", str(error))
            continue
        loops.append(loop)
        pending.append(i)
    run_loops(loops, 1, batch)
    for loop, i in zip(loops, pending):
        rows[i] = _row(cases[i], Result.from_loop(loop))
    return rows  # type: ignore[return-value]


def case_quality(row: Mapping[str, Any], rms_scale: float, effort_scale: float) -> float:
    """q_c of the module's docstring: 0 unless the case kept its funnel with finite metrics."""
    if not row.get("kept"):
        return 0.0
    rms, effort = row.get("rms_error", math.nan), row.get("total_variation", math.nan)
    if not (math.isfinite(rms) and math.isfinite(effort)):
        return 0.0
    return 1.0 / ((1.0 + rms / rms_scale) * (1.0 + effort / effort_scale))


def _mean(values: Sequence[float]) -> float:
    finite = [v for v in values if isinstance(v, (int, float)) and math.isfinite(v)]
    return float(np.mean(finite)) if finite else math.nan


def _quantile(values: Sequence[float], q: float) -> float:
    finite = [v for v in values if isinstance(v, (int, float)) and math.isfinite(v)]
    return float(np.quantile(finite, q)) if finite else math.nan


def score_table(rows: Sequence[Mapping[str, Any]], suite: Any) -> list[dict[str, Any]]:
    """Per task and condition: cases, kept, the kept rate and its Wilson 95 % interval, the
    true-error margin distribution (min, 5 %, median), the mean metrics and the mean quality."""
    out = []
    for task in suite.tasks:
        for condition in task.conditions:
            group = [r for r in rows if r["task"] == task.name and r["condition"] == condition]
            n = len(group)
            kept = sum(bool(r.get("kept")) for r in group)
            low, high = wilson_interval(kept, n)
            margins = [r.get("min_margin", math.nan) for r in group]
            entry: dict[str, Any] = {
                "task": task.name,
                "condition": condition,
                "cases": n,
                "kept": kept,
                "kept_rate": kept / n if n else math.nan,
                "kept_low": low,
                "kept_high": high,
                "margin_min": float(np.nanmin(margins)) if np.isfinite(margins).any() else math.nan,
                "margin_p05": _quantile(margins, 0.05),
                "margin_median": _quantile(margins, 0.5),
                "failed": sum(r.get("status") not in ("finished", "funnel_breach") for r in group),
            }
            for name in METRICS:
                entry[name] = _mean([r.get(name, math.nan) for r in group])
            entry["quality"] = _mean(
                [case_quality(r, task.rms_scale, task.effort_scale) for r in group]
            )
            out.append(entry)
    return out


def aggregate(rows: Sequence[Mapping[str, Any]], suite: Any) -> dict[str, Any]:
    """The suite's aggregate (module docstring): N, K, Q, the score and the kept rate with
    its Wilson interval."""
    scales = {t.name: (t.rms_scale, t.effort_scale) for t in suite.tasks}
    n = len(rows)
    kept = sum(bool(r.get("kept")) for r in rows)
    quality = sum(case_quality(r, *scales[r["task"]]) for r in rows) / n if n else 0.0
    low, high = wilson_interval(kept, n)
    return {
        "cases": n,
        "kept": kept,
        "quality": quality,
        "score": (kept + quality) / (n + 1),
        "kept_rate": kept / n if n else math.nan,
        "kept_low": low,
        "kept_high": high,
    }


def rank(results: Sequence[Any]) -> list[Any]:
    """``results`` (each with an ``aggregate`` dict) best first: by kept cases, then quality.
    They must be scores of the same suite (ValueError otherwise)."""
    suites = {(r.suite_id, r.suite_sha256) for r in results}
    if len(suites) > 1:
        raise ValueError(
            "rank: results of different suites are not comparable: "
            + ", ".join(sorted(f"{s} ({h[:12]})" for s, h in suites))
        )
    return sorted(results, key=lambda r: (-r.aggregate["kept"], -r.aggregate["quality"]))
