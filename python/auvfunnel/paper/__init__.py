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

from .._deprecation import lazy_attributes

#: Name -> (module, attribute or None for the module itself), imported on first use (PEP 562),
#: so that ``python -m auvfunnel.paper.studies`` finds its module not yet imported.
_LAZY = {
    "chatter": ("auvfunnel.paper.chatter", None),
    "experiments": ("auvfunnel.paper.experiments", None),
    "reproduction": ("auvfunnel.paper.reproduction", None),
    "studies": ("auvfunnel.paper.studies", None),
    "report": ("auvfunnel.paper.reproduction", "report"),
    "figures": ("auvfunnel.paper.reproduction", "figures"),
    "PAPER_CPU_MS": ("auvfunnel.paper.reproduction", "PAPER_CPU_MS"),
    "gain_study": ("auvfunnel.paper.experiments", "gain_study"),
    "time_controllers": ("auvfunnel.paper.experiments", "time_controllers"),
    "sensitivity": ("auvfunnel.paper.experiments", "sensitivity"),
    "digital_control_study": ("auvfunnel.paper.studies", "digital_control_study"),
}

__all__ = list(_LAZY)


# The modules and functions of the study (:data:`__all__`), imported on first use.
__getattr__, __dir__ = lazy_attributes(globals(), _LAZY, __name__)
