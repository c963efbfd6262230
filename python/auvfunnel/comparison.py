"""Comparing controllers on one scenario: :func:`compare`, :class:`Comparison`, :func:`run_many`
and :func:`convergence_times`.

* :func:`compare` runs several controllers on copies of a scenario (on threads; the C++ core
  releases the GIL, and every run owns its scenario copy, so the results are bit-identical to
  serial runs) and returns a :class:`Comparison`: the table of the overall metrics of
  :mod:`auvfunnel.metrics` and the results by controller name.
* :func:`run_many` runs ``(key, scenario, controller)`` jobs (the knobs of
  :mod:`auvfunnel.runner`); :func:`convergence_times` is the 2 % settling time per axis.

The paper's studies built on them (the gain grid, the timing repeats, the sensitivity run) are
in :mod:`auvfunnel.paper.experiments`, and the claim-by-claim report of the paper's Section IV
is :func:`auvfunnel.paper.report`; their former names here (``gain_study``,
``time_controllers``, ``sensitivity``, ``report``, ``PAPER_CPU_MS``) still work for one
release, with a :class:`DeprecationWarning`.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, Optional, Union

import numpy as np

from . import _core, registry
from .controllers import ControllerLike, controller_label, fresh_controller
from .metrics import AXES, UNITS, convergence_time, metrics, summary
from .runner import _UNSET, run_loops, workers_from
from .simulation import Result

__all__ = [
    "DEFAULT_CONTROLLERS",
    "LABELS",
    "CONVERGENCE_FRACTION",
    "Comparison",
    "run_many",
    "compare",
    "convergence_times",
]

DEFAULT_CONTROLLERS = registry.NAMES
"""The controllers compared by default (every built-in law of :mod:`auvfunnel.registry`): the
paper's NFRLC, its two baselines and a PD floor."""

LABELS = registry.LABELS
"""Display names (the paper's) of the controllers (:data:`auvfunnel.registry.LABELS`)."""

CONVERGENCE_FRACTION = 0.02
"""Convergence criterion of :func:`convergence_times`: |e_i| ≤ 2 % of |e_i(0)| from then on."""

SettlingLike = Optional[Union[float, Sequence[float]]]


# --------------------------------------------------------------------------------------------
# Running and tabulating
# --------------------------------------------------------------------------------------------


def run_many(
    jobs: Sequence[tuple[Any, Any, Any]],
    workers: int | None = None,
    batch: bool = False,
    *,
    parallel: Any = _UNSET,
) -> dict[Any, Result]:
    """Run ``(key, scenario, controller)`` jobs; returns {key: Result} in job order.

    Every job runs on its own ``scenario.copy()`` and its own controller (a name, or a fresh
    copy of a controller object, or what a factory makes), in ``workers`` C++ threads (None:
    one per CPU; 1: the calling thread; the GIL is released) with the knobs of
    :mod:`auvfunnel.runner`; ``batch=True`` runs batchable jobs in vector lanes (worth it for
    many runs of one controller: a lone batchable run is slower in a batch). The results do not
    depend on either. ``parallel=`` is the deprecated former knob (True: ``workers=None``,
    False: ``workers=1``).
    """
    workers = workers_from("run_many", workers, parallel=parallel)
    keys = [job[0] for job in jobs]
    if len(set(keys)) != len(keys):
        raise ValueError(f"jobs: duplicate keys in {keys!r}")
    loops = []
    for _, scenario, controller in jobs:
        if not isinstance(scenario, _core.Scenario):
            raise TypeError(
                f"scenario: expected an auvfunnel.Scenario, got {type(scenario).__name__}"
            )
        loops.append(_core.ClosedLoop(scenario.copy(), fresh_controller(controller)))
    run_loops(loops, workers, batch)
    return dict(zip(keys, (Result.from_loop(loop) for loop in loops)))


def metrics_row(result: Result, settling_time: SettlingLike) -> dict[str, Any]:
    """One row of a comparison table: the run's summary (without its controller) and the
    minimum funnel margin of each axis (``min_margin_<axis>``)."""
    df = metrics(result, settling_time)
    row = {k: v for k, v in summary(result, settling_time).items() if k != "controller"}
    for axis in AXES:
        row[f"min_margin_{axis}"] = float(df.loc[axis, "min_margin"])
    return row


def _table(results: dict[str, Result], settling_time: SettlingLike):
    import pandas as pd

    rows = {name: metrics_row(result, settling_time) for name, result in results.items()}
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
    workers: int | None = None,
    *,
    parallel: Any = _UNSET,
) -> Comparison:
    """Run ``controllers`` on copies of ``scenario``; return a :class:`Comparison`.

    ``comparison.table`` is a DataFrame with one row per controller (index = controller name):
    every column of the ``overall`` row of :func:`auvfunnel.metrics.metrics` plus
    ``min_margin_x`` … ``min_margin_psi``; units in ``table.attrs["units"]``.
    ``comparison.results`` maps controller name to its :class:`~auvfunnel.Result`.
    ``controllers`` holds names, controller objects (each run gets a deep copy) or factories,
    named by their ``name()``. ``workers``: threads (None: one per CPU; 1: serial; see
    :func:`run_many`; ``parallel=`` is the deprecated former knob); parallel and serial runs
    give identical results. ``scenario`` is not modified.
    """
    workers = workers_from("compare", workers, parallel=parallel)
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
    results = run_many([(label, scenario, c) for label, c in zip(labels, controllers)], workers)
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


_MOVED = {
    "gain_study": "auvfunnel.paper.experiments",
    "time_controllers": "auvfunnel.paper.experiments",
    "sensitivity": "auvfunnel.paper.experiments",
    "report": "auvfunnel.paper",
    "PAPER_CPU_MS": "auvfunnel.paper.reproduction",
}


def __getattr__(name: str) -> Any:
    """Deprecated names moved to :mod:`auvfunnel.paper` (``gain_study``, ``time_controllers``,
    ``sensitivity``, ``report``, ``PAPER_CPU_MS``): a warning naming the new path, then the
    object itself."""
    if name in _MOVED:
        import importlib

        new = _MOVED[name]
        warnings.warn(
            f"auvfunnel.comparison.{name} moved to {new}.{name}; the old name will be removed "
            "in the next release",
            DeprecationWarning,
            stacklevel=2,
        )
        return getattr(importlib.import_module(new), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
