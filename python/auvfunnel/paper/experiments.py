"""The experiments of the paper report beyond :func:`auvfunnel.compare`: the gain grid
(:func:`gain_study`), serial timing repeats (:func:`time_controllers`) and the sensitivity run
of docs/spec.md §7 (:func:`sensitivity`). Generic in the scenario; :func:`auvfunnel.paper.report`
combines them claim by claim.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .. import _core
from ..comparison import DEFAULT_CONTROLLERS, SettlingLike, metrics_row, run_many
from ..metrics import summary
from ..runner import _UNSET, workers_from
from ..simulation import Result, simulate

__all__ = ["gain_study", "time_controllers", "sensitivity"]


def _scaled(scenario: _core.Scenario, kp_factor: float, lambda_factor: float) -> _core.Scenario:
    s = scenario.copy()
    s.gains.nfrlc.k_p = np.asarray(s.gains.nfrlc.k_p, dtype=float) * kp_factor
    s.gains.nfrlc.lambda_epsilon = np.asarray(s.gains.nfrlc.lambda_epsilon, dtype=float) * (
        lambda_factor
    )
    return s


def gain_study(
    scenario: _core.Scenario,
    controllers: Sequence[str] = ("nppofc", "nfrlc", "ppc_mnn"),
    kp_factors: Sequence[float] = (0.5, 1.0, 2.0),
    lambda_factors: Sequence[float] = (0.5, 1.0, 2.0),
    settling_time: SettlingLike = None,
    workers: int | None = None,
    *,
    parallel: Any = _UNSET,
):
    """Run every controller with K_p × kp_factor and Λ × lambda_factor (full grid).

    Returns a DataFrame indexed by (controller, kp_factor, lambda_factor) with the overall
    metrics and per-axis minimum margins. ``workers``: as :func:`auvfunnel.comparison.run_many`
    (``parallel=`` is the deprecated former knob).
    """
    import pandas as pd

    workers = workers_from("gain_study", workers, parallel=parallel)

    jobs = []
    for c in controllers:
        for kf in kp_factors:
            for lf in lambda_factors:
                jobs.append(((c, float(kf), float(lf)), _scaled(scenario, kf, lf), c))
    results = run_many(jobs, workers)
    rows = {key: metrics_row(result, settling_time) for key, result in results.items()}
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.index = pd.MultiIndex.from_tuples(
        table.index, names=["controller", "kp_factor", "lambda_factor"]
    )
    return table


def time_controllers(
    scenario: _core.Scenario, controllers: Sequence[str] = DEFAULT_CONTROLLERS, repeats: int = 3
):
    """Serial repeats per controller; DataFrame of the C++ loop wall times (s): median, min, max.

    Runs one at a time (no thread contention), interleaving the controllers per repeat.
    """
    import pandas as pd

    if repeats < 1:
        raise ValueError(f"repeats: must be >= 1, got {repeats}")
    times: dict[str, list[float]] = {c: [] for c in controllers}
    statuses: dict[str, str] = {}
    for _ in range(repeats):
        for c in controllers:
            r = simulate(scenario.copy(), c)
            times[c].append(float(r.wall_time))
            statuses[c] = r.status_name
    rows = {
        c: {
            "median": float(np.median(v)),
            "min": float(np.min(v)),
            "max": float(np.max(v)),
            "repeats": len(v),
            "status": statuses[c],
        }
        for c, v in times.items()
    }
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.index.name = "controller"
    return table


def sensitivity(
    scenario: _core.Scenario,
    controller: str = "nfrlc",
    relative: float = 1e-15,
    times: Sequence[float] = (5.0, 10.0, 20.0, 50.0, 100.0),
    base: Result | None = None,
    settling_time: SettlingLike = None,
) -> dict:
    """docs/spec.md §7: rerun with q(0) × (1 + ``relative``) and measure how far the runs drift apart.

    Returns ``{"times": [...], "drift": [...], "max_drift": float, "base": summary,
    "perturbed": summary}`` where drift(t) = max over axes and over samples up to t of
    |e_a − e_b| / (η_u − η_l) (a fraction of the funnel width). ``times`` beyond the common
    length of the two runs are dropped.
    """
    if base is None:
        base = simulate(scenario.copy(), controller)
    s = scenario.copy()
    s.q0 = np.asarray(s.q0, dtype=float) * (1.0 + relative)
    other = simulate(s, controller)
    n = min(len(base.t), len(other.t))
    t = np.asarray(base.t[:n])
    width = np.asarray(base.eta_upper[:n]) - np.asarray(base.eta_lower[:n])
    d = np.max(np.abs(np.asarray(base.e[:n]) - np.asarray(other.e[:n])) / width, axis=1)
    running = np.maximum.accumulate(d) if n else d
    out_t, out_d = [], []
    for tk in times:
        if n and tk <= t[-1] + 1e-9:
            k = int(np.searchsorted(t, tk - 1e-9))
            out_t.append(float(tk))
            out_d.append(float(running[min(k, n - 1)]))
    return {
        "controller": controller,
        "relative": relative,
        "times": out_t,
        "drift": out_d,
        "max_drift": float(running[-1]) if n else math.nan,
        "base": summary(base, settling_time),
        "perturbed": summary(other, settling_time),
    }
