"""auvfunnel: 6-DOF AUV closed loops with prescribed-performance (funnel) adaptive controllers.

The C++ core (``auvfunnel._core``) implements the plant of SPEC 1 and the NFRLC of Elhaki et al.
(IEEE Access 9, 2021, Eq. 5-35) with its baselines; this package re-exports it and adds the
Python-side parts: scenarios, results, metrics and comparisons.
"""

from ._core import *  # noqa: F401,F403
from ._core import (
    ClosedLoop,
    ControllerKind,
    Scenario,
    Status,
    StatusInfo,
)
from .comparison import Comparison, compare
from .metrics import metrics, summary
from .reproduction import report
from .scenarios import load_scenario, paper_scenario, save_scenario
from .simulation import Result, load, simulate
from .sweep import Uncertainty, perturb, sweep

__version__ = "0.1.0"

__all__ = [
    "ClosedLoop",
    "Comparison",
    "Uncertainty",
    "compare",
    "metrics",
    "perturb",
    "report",
    "summary",
    "sweep",
    "ControllerKind",
    "Result",
    "Scenario",
    "Status",
    "StatusInfo",
    "load",
    "load_scenario",
    "paper_scenario",
    "save_scenario",
    "simulate",
]
