"""The built-in control laws, listed once: name, display label, plot colour, class, description.

Every list of the built-in controllers in the package reads this one (the command line's
choices, :func:`auvfunnel.compare`'s defaults and labels, the paper report's colours and labels,
the messages of :mod:`auvfunnel.controllers`). The module imports nothing of the C++ core at
import time: :attr:`BuiltinLaw.cls` and :attr:`BuiltinLaw.kind` resolve the bound class and
enum member when they are asked for. The laws themselves are described in docs/spec.md §2
(NFRLC) and §4 (the baselines).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = [
    "BuiltinLaw",
    "FieldLaw",
    "LAWS",
    "FIELD_LAWS",
    "NAMES",
    "FIELD_NAMES",
    "ALL_NAMES",
    "LABELS",
    "COLORS",
    "law",
    "field_law",
    "label",
    "color",
]


@dataclass(frozen=True)
class BuiltinLaw:
    """One built-in control law of the C++ core."""

    name: str
    """The name runs take (``simulate(scenario, "nfrlc")``) and report (``Result.controller``)."""
    label: str
    """The display name of tables and legends (the paper's names)."""
    color: str
    """The Matplotlib colour of its curves (``"C0"`` ...)."""
    class_name: str
    """The name of its class in ``auvfunnel._core`` (:attr:`cls` resolves it)."""
    description: str
    """One line: what the law is."""

    @property
    def cls(self) -> type:
        """The bound controller class (``auvfunnel.NfrlcController`` ...), resolved on demand."""
        from . import _core

        return getattr(_core, self.class_name)

    @property
    def kind(self) -> Any:
        """The :class:`auvfunnel.ControllerKind` member of the law, resolved on demand."""
        from . import _core

        return _core.ControllerKind.__members__[self.name]


LAWS: tuple[BuiltinLaw, ...] = (
    BuiltinLaw(
        "nfrlc",
        "NFRLC",
        "C0",
        "NfrlcController",
        "The paper's NFRLC, Eq. (30)-(35): actor, IT2FNN critic, HGO and funnel transformation.",
    ),
    BuiltinLaw(
        "ppc_mnn",
        "PPC-MNN ([6])",
        "C1",
        "PpcMnnController",
        "NFRLC without the critic (F = 0, S_x = eps_f, rho_1..3 = 0): stands for the paper's [6].",
    ),
    BuiltinLaw(
        "nppofc",
        "NPPOFC",
        "C2",
        "NppofcController",
        "PPC-MNN without the transformation (eps := e): funnels monitored, not enforced.",
    ),
    BuiltinLaw(
        "pd",
        "PD (floor)",
        "C3",
        "PdController",
        "Saturated PD on the HGO rate estimate, no adaptation (a floor; not in the paper).",
    ),
)
"""The built-in laws, in the order of tables and legends."""


@dataclass(frozen=True)
class FieldLaw:
    """One of the field's own controllers (docs/controllers.md): a C++ law on the
    :class:`auvfunnel.Controller` interface, run in the digital loop (every ``control_period``,
    or every ``dt`` where it is 0)."""

    name: str
    """The name runs take (``simulate(scenario, "lc_ppc")``) and report."""
    label: str
    """The display name of tables and legends."""
    color: str
    """The Matplotlib colour of its curves."""
    class_name: str
    """The name of its class in ``auvfunnel._core``."""
    parameters_name: str
    """The name of its parameter struct in ``auvfunnel._core``."""
    description: str
    """One line: what the law is and where it comes from."""
    module: str = "auvfunnel._core"
    """The module of its class (``auvfunnel._core`` for the C++ laws)."""

    @property
    def cls(self) -> type:
        """The controller class, resolved on demand (``cls()``: the default gains)."""
        import importlib

        return getattr(importlib.import_module(self.module), self.class_name)

    @property
    def parameters(self) -> type:
        """The parameter struct (or settings class), resolved on demand."""
        import importlib

        return getattr(importlib.import_module(self.module), self.parameters_name)


FIELD_LAWS: tuple[FieldLaw, ...] = (
    FieldLaw(
        "lc_ppc",
        "LC-PPC",
        "C4",
        "LcPpcController",
        "LcPpcParameters",
        "Low-complexity prescribed-performance control (Bechlioulis & Rovithakis 2014): no "
        "model, no approximator.",
    ),
    FieldLaw(
        "funnel",
        "Funnel (derivative)",
        "C5",
        "FunnelDerivativeController",
        "FunnelControlParameters",
        "Funnel control for relative degree two, u = -k0^2 e - k1 e_dot (Hackl et al. 2013).",
    ),
    FieldLaw(
        "backstepping",
        "Backstepping (model)",
        "C6",
        "BacksteppingController",
        "BacksteppingParameters",
        "Nonlinear backstepping on the nominal vehicle model (Fossen 2011, Ch. 13.3).",
    ),
    FieldLaw(
        "nmpc",
        "NMPC (CasADi)",
        "C7",
        "NmpcController",
        "NmpcSettings",
        "Nonlinear MPC on the nominal model, tau box hard, funnel soft (exact penalty); IPOPT.",
        module="auvfunnel.nmpc",
    ),
)
"""The field's controllers, in the order of tables and legends (after :data:`LAWS`)."""

NAMES: tuple[str, ...] = tuple(entry.name for entry in LAWS)
"""The built-in controller names: ``("nfrlc", "ppc_mnn", "nppofc", "pd")``."""

FIELD_NAMES: tuple[str, ...] = tuple(entry.name for entry in FIELD_LAWS)
"""The field's controllers: ``("lc_ppc", "funnel", "backstepping", "nmpc")``."""

ALL_NAMES: tuple[str, ...] = NAMES + FIELD_NAMES
"""Every name a run takes: the built-in laws, then the field's."""

LABELS: dict[str, str] = {entry.name: entry.label for entry in (*LAWS, *FIELD_LAWS)}
"""Name -> display label (the paper's names for the built-in laws)."""

COLORS: dict[str, str] = {entry.name: entry.color for entry in (*LAWS, *FIELD_LAWS)}
"""Name -> Matplotlib colour."""

_BY_NAME = {entry.name: entry for entry in LAWS}
_FIELD_BY_NAME = {entry.name: entry for entry in FIELD_LAWS}


def law(name: str) -> BuiltinLaw:
    """The :class:`BuiltinLaw` called ``name``; ValueError listing the names otherwise."""
    try:
        return _BY_NAME[name]
    except (KeyError, TypeError):
        raise ValueError(f"controller: expected one of {', '.join(NAMES)}, got {name!r}") from None


def field_law(name: str) -> FieldLaw:
    """The :class:`FieldLaw` called ``name``; ValueError listing the names otherwise."""
    try:
        return _FIELD_BY_NAME[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"controller: expected one of {', '.join(FIELD_NAMES)}, got {name!r}"
        ) from None


TUNED_SUFFIX = "@tuned"
"""``<law>@tuned``: a field law with the gains :mod:`auvfunnel.tuning` found for each plant,
chosen per case by its plant (the benchmark's ``<law>@tuned`` entries)."""


def tuned_base(name: Any) -> str | None:
    """The field law of a ``<law>@tuned`` name (``lc_ppc@tuned`` -> ``lc_ppc``); None for any
    other name or object."""
    if isinstance(name, str) and name.endswith(TUNED_SUFFIX):
        base = name[: -len(TUNED_SUFFIX)]
        if base in _FIELD_BY_NAME and base != "nmpc":
            return base
    return None


def label(name: str) -> str:
    """The display label of a built-in or field law (``<law>@tuned``: its label and
    "(tuned)"); any other name (a user controller's) as given."""
    base = tuned_base(name)
    if base is not None:
        return f"{LABELS[base]} (tuned)"
    return LABELS.get(name, name)


def color(name: str) -> str | None:
    """The plot colour of a built-in or field law (``<law>@tuned``: the law's); None for any
    other name (Matplotlib's cycle)."""
    return COLORS.get(tuned_base(name) or name)
