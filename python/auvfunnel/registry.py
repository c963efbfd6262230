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

__all__ = ["BuiltinLaw", "LAWS", "NAMES", "LABELS", "COLORS", "law", "label", "color"]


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

NAMES: tuple[str, ...] = tuple(entry.name for entry in LAWS)
"""The built-in controller names: ``("nfrlc", "ppc_mnn", "nppofc", "pd")``."""

LABELS: dict[str, str] = {entry.name: entry.label for entry in LAWS}
"""Name -> display label (the paper's names)."""

COLORS: dict[str, str] = {entry.name: entry.color for entry in LAWS}
"""Name -> Matplotlib colour."""

_BY_NAME = {entry.name: entry for entry in LAWS}


def law(name: str) -> BuiltinLaw:
    """The :class:`BuiltinLaw` called ``name``; ValueError listing the names otherwise."""
    try:
        return _BY_NAME[name]
    except (KeyError, TypeError):
        raise ValueError(f"controller: expected one of {', '.join(NAMES)}, got {name!r}") from None


def label(name: str) -> str:
    """The display label of a built-in law; any other name (a user controller's) as given."""
    entry = _BY_NAME.get(name)
    return entry.label if entry is not None else name


def color(name: str) -> str | None:
    """The plot colour of a built-in law; None for any other name (Matplotlib's cycle)."""
    entry = _BY_NAME.get(name)
    return entry.color if entry is not None else None
