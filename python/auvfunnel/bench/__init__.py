"""A benchmark a paper can cite: fixed, versioned suites, one command, one scoreboard.

``auvfunnel bench core-v1 --controller NAME|module:Class|policy.zip --out DIR`` (or
:func:`run`) scores a controller on every case of a suite (:mod:`.suite`: tasks x conditions x
fixed Monte Carlo seeds), resumably, on threads, processes or a Dask cluster;
``auvfunnel bench-report DIR... --out REPORT`` (:func:`report`) puts any number of results
side by side in Markdown and static HTML. The score and its aggregate are defined in
:mod:`.score`; docs/bench.md explains them.
"""

from __future__ import annotations

from .report import report
from .run import BUILTIN_DIR, BenchResult, builtin_results, load_result, resolve_controller, run
from .score import aggregate, rank, score_table, wilson_interval
from .suite import Condition, Suite, Task, list_suites, load_suite

__all__ = [
    "BUILTIN_DIR",
    "BenchResult",
    "builtin_results",
    "Condition",
    "Suite",
    "Task",
    "aggregate",
    "list_suites",
    "load_result",
    "load_suite",
    "rank",
    "report",
    "resolve_controller",
    "run",
    "score_table",
    "wilson_interval",
]
