"""Comparing controllers on one scenario: :func:`compare` and the studies built on it.

* :func:`compare` runs several controllers on copies of a scenario (in parallel threads; the C++
  core releases the GIL, and every run owns its scenario copy, so the results are bit-identical
  to serial runs) and returns a :class:`Comparison`: the table of the overall metrics of
  :mod:`auvfunnel.metrics` and the results by controller name.
* :func:`gain_study`, :func:`time_controllers`, :func:`sensitivity` and
  :func:`convergence_times` are generic studies on one scenario; the paper-specific report
  that combines them (claim by claim, Section IV) is :func:`auvfunnel.reproduction.report`.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Optional, Union

import numpy as np

from . import _core
from .controllers import ControllerLike, controller_label, fresh_controller
from .metrics import AXES, UNITS, convergence_time, metrics, summary
from .simulation import Result, simulate

__all__ = [
    "DEFAULT_CONTROLLERS",
    "LABELS",
    "CONVERGENCE_FRACTION",
    "Comparison",
    "run_many",
    "compare",
    "convergence_times",
    "gain_study",
    "time_controllers",
    "sensitivity",
]

DEFAULT_CONTROLLERS = ("nfrlc", "ppc_mnn", "nppofc", "pd")
"""The controllers compared by default: the paper's NFRLC, its two baselines and a PD floor."""

LABELS = {
    "nfrlc": "NFRLC",
    "ppc_mnn": "PPC-MNN ([6])",
    "nppofc": "NPPOFC",
    "pd": "PD (floor)",
}
"""Display names (the paper's) of the controllers."""

CONVERGENCE_FRACTION = 0.02
"""Convergence criterion of :func:`convergence_times`: |e_i| ≤ 2 % of |e_i(0)| from then on."""

SettlingLike = Optional[Union[float, Sequence[float]]]


# --------------------------------------------------------------------------------------------
# Running and tabulating
# --------------------------------------------------------------------------------------------


def run_many(jobs: Sequence[tuple[Any, Any, Any]], parallel: bool = True) -> dict[Any, Result]:
    """Run ``(key, scenario, controller)`` jobs; returns {key: Result} in job order.

    Every job runs on its own ``scenario.copy()`` and its own controller (a name, or a fresh
    copy of a controller object, or what a factory makes). With ``parallel`` the jobs run in a
    :class:`~concurrent.futures.ThreadPoolExecutor` (the core releases the GIL); the results do
    not depend on it.
    """
    keys = [job[0] for job in jobs]
    if len(set(keys)) != len(keys):
        raise ValueError(f"jobs: duplicate keys in {keys!r}")
    copies = [
        (key, scenario.copy(), fresh_controller(controller)) for key, scenario, controller in jobs
    ]
    if parallel and len(copies) > 1:
        workers = max(1, min(len(copies), os.cpu_count() or 1))
        with ThreadPoolExecutor(max_workers=workers) as pool:
            futures = [pool.submit(simulate, sc, ctrl) for _, sc, ctrl in copies]
            results = [f.result() for f in futures]
    else:
        results = [simulate(sc, ctrl) for _, sc, ctrl in copies]
    return dict(zip(keys, results))


def _table(results: dict[str, Result], settling_time: SettlingLike):
    import pandas as pd

    rows = {}
    for name, result in results.items():
        df = metrics(result, settling_time)
        row = {k: v for k, v in summary(result, settling_time).items() if k != "controller"}
        for axis in AXES:
            row[f"min_margin_{axis}"] = float(df.loc[axis, "min_margin"])
        rows[name] = row
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.index.name = "controller"
    units = dict(UNITS)
    units.update({f"min_margin_{a}": UNITS["min_margin"] for a in AXES})
    table.attrs["units"] = units
    if results:
        first = metrics(next(iter(results.values())), settling_time)
        for key in (
            "overall",
            "integration",
            "rms_and_fractions",
            "settling_rule",
            "saturation_test",
            "record_every",
            "dt",
            "sample_period",
            "total_variation_note",
        ):
            table.attrs[key] = first.attrs[key]
    return table


@dataclass(frozen=True)
class Comparison:
    """What :func:`compare` returns: the metrics table and the results by controller name.

    ``table`` is a :class:`pandas.DataFrame` with one row per controller (index = controller
    name): every column of the ``overall`` row of :func:`auvfunnel.metrics.metrics` plus
    ``min_margin_x`` … ``min_margin_psi``; units in ``table.attrs["units"]``. ``results`` maps
    each controller name to its :class:`~auvfunnel.Result`, in the order they were given.

    Unpacking it as the former ``(table, results)`` tuple (``table, results = compare(...)``
    or ``compare(...)[0]``) still works in this release and emits a :class:`DeprecationWarning`.
    """

    table: Any
    """DataFrame, one row per controller: the overall metrics and ``min_margin_<axis>``."""
    results: dict[str, Result] = field(default_factory=dict)
    """Controller name -> its :class:`~auvfunnel.Result`, in the order given."""

    def __getitem__(self, key: Any) -> Any:
        """A controller's :class:`~auvfunnel.Result` by name; 0 / 1 (deprecated): table / results."""
        if isinstance(key, str):
            return self.results[key]
        self._warn()
        return (self.table, self.results)[key]

    def __iter__(self) -> Iterator[Any]:
        """Deprecated: ``table, results = compare(...)``; use ``.table`` and ``.results``."""
        self._warn()
        return iter((self.table, self.results))

    def __len__(self) -> int:
        """2, like the former ``(table, results)`` tuple."""
        return 2

    @property
    def controllers(self) -> list[str]:
        """The controller names, in the order they were run."""
        return list(self.results)

    @staticmethod
    def _warn() -> None:
        warnings.warn(
            "compare() returns a Comparison: use .table and .results; indexing or unpacking it "
            "as a (table, results) tuple is deprecated and will be removed in the next release",
            DeprecationWarning,
            stacklevel=3,
        )


def compare(
    scenario: _core.Scenario,
    controllers: Sequence[ControllerLike] = DEFAULT_CONTROLLERS,
    settling_time: SettlingLike = None,
    parallel: bool = True,
) -> Comparison:
    """Run ``controllers`` on copies of ``scenario``; return a :class:`Comparison`.

    ``comparison.table`` is a DataFrame with one row per controller (index = controller name):
    every column of the ``overall`` row of :func:`auvfunnel.metrics.metrics` plus
    ``min_margin_x`` … ``min_margin_psi``; units in ``table.attrs["units"]``.
    ``comparison.results`` maps controller name to its :class:`~auvfunnel.Result`.
    ``controllers`` holds names, controller objects (each run gets a deep copy) or factories,
    named by their ``name()``. Parallel and serial runs give identical results. ``scenario`` is
    not modified.
    """
    if isinstance(controllers, (str, _core.ControllerKind, _core.Controller)):
        controllers = (controllers,)
    controllers = tuple(controllers)
    if not controllers:
        raise ValueError("controllers: give at least one controller")
    labels = [controller_label(c) for c in controllers]
    if len(set(labels)) != len(labels):
        raise ValueError(
            f"controllers: two controllers share a name in {labels!r}; give each a distinct name()"
        )
    results = run_many(
        [(label, scenario, c) for label, c in zip(labels, controllers)], parallel=parallel
    )
    return Comparison(_table(results, settling_time), results)


def convergence_times(result: Result, fraction: float = CONVERGENCE_FRACTION) -> np.ndarray:
    """Per axis, the first time after which |e_i| ≤ ``fraction``·|e_i(0)| until the run's end.

    The classical 2 % settling criterion, relative to the initial error (where e_i(0) = 0 the
    threshold is ``fraction`` of the initial funnel half-width). NaN where the run never
    settles within its duration (or ended early without settling).
    """
    e = np.asarray(result.e, dtype=float)
    if e.shape[0] == 0:
        return np.full(6, np.nan)
    thr = fraction * np.abs(e[0])
    half = 0.5 * (np.asarray(result.eta_upper[0]) - np.asarray(result.eta_lower[0]))
    thr = np.where(thr > 0, thr, fraction * half)
    return np.asarray(convergence_time(result.t, e, thr), dtype=float)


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
    parallel: bool = True,
):
    """Run every controller with K_p × kp_factor and Λ × lambda_factor (full grid).

    Returns a DataFrame indexed by (controller, kp_factor, lambda_factor) with the overall
    metrics and per-axis minimum margins.
    """
    import pandas as pd

    jobs = []
    for c in controllers:
        for kf in kp_factors:
            for lf in lambda_factors:
                jobs.append(((c, float(kf), float(lf)), _scaled(scenario, kf, lf), c))
    results = run_many(jobs, parallel=parallel)
    rows = {}
    for key, result in results.items():
        df = metrics(result, settling_time)
        row = {k: v for k, v in summary(result, settling_time).items() if k != "controller"}
        for axis in AXES:
            row[f"min_margin_{axis}"] = float(df.loc[axis, "min_margin"])
        rows[key] = row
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
    """SPEC 7: rerun with q(0) × (1 + ``relative``) and measure how far the runs drift apart.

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


def __getattr__(name: str) -> Any:
    """Deprecated names moved to :mod:`auvfunnel.reproduction` (``report``, ``PAPER_CPU_MS``)."""
    if name in ("report", "PAPER_CPU_MS"):
        warnings.warn(
            f"auvfunnel.comparison.{name} moved to auvfunnel.reproduction.{name}; the old name "
            "will be removed in the next release",
            DeprecationWarning,
            stacklevel=2,
        )
        from . import reproduction

        return getattr(reproduction, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
