"""The paper study: what this package finds about Elhaki et al. (IEEE Access 9, 2021).

The rest of :mod:`auvfunnel` is the library (scenarios, runs, metrics, comparisons, sweeps, the
Gymnasium env); this subpackage is the study built on it, imported only when asked for
(``import auvfunnel`` does not load it; ``af.report``, ``af.chatter`` and ``af.studies`` load it
on first use):

* :mod:`auvfunnel.paper.reproduction`: :func:`report`, every claim of the paper's Section IV
  checked, and :func:`figures`;
* :mod:`auvfunnel.paper.experiments`: the gain grid, the timing repeats and the sensitivity run
  the report uses (:func:`gain_study`, :func:`time_controllers`, :func:`sensitivity`);
* :mod:`auvfunnel.paper.chatter`: why the NFRLC chatters, the ablations and the tuned settings
  (``docs/chatter.md``);
* :mod:`auvfunnel.paper.studies`: the digital control study (``docs/digital.md``).
"""

from __future__ import annotations

from . import chatter, experiments, reproduction, studies
from .experiments import gain_study, sensitivity, time_controllers
from .reproduction import PAPER_CPU_MS, figures, report
from .studies import digital_control_study

__all__ = [
    "chatter",
    "experiments",
    "reproduction",
    "studies",
    "report",
    "figures",
    "PAPER_CPU_MS",
    "gain_study",
    "time_controllers",
    "sensitivity",
    "digital_control_study",
]
