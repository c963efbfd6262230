"""auvfunnel: 6-DOF AUV closed loops with prescribed-performance (funnel) adaptive controllers.

The C++ core (``auvfunnel._core``) implements the plant of docs/spec.md §1 and the NFRLC of
Elhaki et al. (IEEE Access 9, 2021, Eq. 5-35) with its baselines; this package re-exports it and
adds the Python-side library: scenarios and their files, runs and results, metrics, comparisons,
sweeps. The paper study built on it lives in :mod:`auvfunnel.paper`, which ``import auvfunnel``
does not load: ``af.report``, ``af.chatter`` and ``af.studies`` import it on first use.
"""

from ._core import *  # noqa: F401,F403
from ._core import (
    ClosedLoop,
    ControllerKind,
    Measurement,
    NfrlcController,
    NppofcController,
    PdController,
    PpcMnnController,
    Scenario,
    Status,
    StatusInfo,
)
from ._deprecation import lazy_attributes
from .comparison import Comparison, compare
from .controllers import Controller
from .fmi import FmuController, export_fmu
from .metrics import metrics, summary
from .navigation import funnel_width_rule, navigation_study
from .nmpc import NmpcController, NmpcSettings
from .scenarios import (  # (the name tuples are documented with auvfunnel.scenarios)
    VEHICLE_PRESETS,  # noqa: F401
    VEHICLE_SCENARIOS,  # noqa: F401
    load_scenario,
    paper_scenario,
    save_scenario,
    vehicle_preset,
    vehicle_scenario,
)
from .simulation import Result, SensorSamples, load, simulate, simulate_batch
from .sweep import load_sweep, sweep
from .uncertainty import Uncertainty, perturb

__version__ = "0.1.0"

#: Names of the paper study served lazily (PEP 562): attribute -> (module, attribute or None
#: for the module itself). They are public and stay, without a warning.
_LAZY = {
    "report": ("auvfunnel.paper.reproduction", "report"),
    "paper": ("auvfunnel.paper", None),
    "chatter": ("auvfunnel.paper.chatter", None),
    "studies": ("auvfunnel.paper.studies", None),
}


# ``af.report``, ``af.paper``, ``af.chatter``, ``af.studies``: imported on first use.
__getattr__, __dir__ = lazy_attributes(globals(), _LAZY, __name__)


def cmake_dir() -> str:
    """The folder of auvfunnel's CMake package (``find_package(auvfunnel CONFIG)``: pass it as
    ``-Dauvfunnel_DIR=...``); the headers and the static C++ library are installed beside it.
    Eigen is needed too: PyPI's cmeel-eigen (``pip install cmeel-eigen``) or libeigen3-dev."""
    from pathlib import Path

    from . import _core as core

    folder = Path(core.__file__).resolve().parent / "lib" / "cmake" / "auvfunnel"
    if not (folder / "auvfunnelConfig.cmake").is_file():
        raise FileNotFoundError(
            f"{folder}: no auvfunnelConfig.cmake (this auvfunnel was not installed from a wheel "
            "or `pip install .`)"
        )
    return str(folder)


def get_include() -> str:
    """The folder holding the ``auvfunnel/*.hpp`` headers of the installed C++ library."""
    from pathlib import Path

    return str(Path(cmake_dir()).parents[2] / "include")


__all__ = [
    "ClosedLoop",
    "cmake_dir",
    "get_include",
    "Comparison",
    "Controller",
    "FmuController",
    "export_fmu",
    "Measurement",
    "NfrlcController",
    "PpcMnnController",
    "NppofcController",
    "PdController",
    "Uncertainty",
    "compare",
    "metrics",
    "perturb",
    "report",  # noqa: F405  (served by __getattr__, from auvfunnel.paper)
    "summary",
    "sweep",
    "load_sweep",
    "ControllerKind",
    "Result",
    "SensorSamples",
    "funnel_width_rule",
    "navigation_study",
    "NmpcController",
    "NmpcSettings",
    "Scenario",
    "Status",
    "StatusInfo",
    "load",
    "load_scenario",
    "paper_scenario",
    "vehicle_preset",
    "vehicle_scenario",
    "save_scenario",
    "simulate",
    "simulate_batch",
]
