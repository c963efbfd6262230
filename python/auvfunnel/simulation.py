"""Running a scenario: :func:`simulate` and the :class:`Result` it returns."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Union

import numpy as np

from . import _core

__all__ = ["Result", "simulate", "SIGNALS"]

#: Recorded signals (SPEC 5); rows are samples, columns axes.
SIGNALS = (
    "t", "q", "q_desired", "e", "eta_lower", "eta_upper", "epsilon", "nu", "nu_hat",
    "observer_error", "filtered_error_hat", "tau", "tau_applied", "p_hat", "W_norm", "V_norm",
    "F_norm", "reinforcement", "rho", "disturbance",
)

ControllerLike = Union[str, _core.ControllerKind]


@dataclass
class Result:
    """The outcome of one closed-loop run.

    ``status`` says how it ended (:class:`StatusInfo`: finished, funnel breach, diverged,
    singular attitude, with time, axis and message); every array holds what was recorded up to
    that point. Signals are sampled every ``scenario.record_every`` steps at the start of a step
    (SPEC 3); the weights ``W``, ``V`` every ``scenario.weights.every`` steps at ``t_weights``.
    ``min_margin`` is the minimum normalised funnel margin per axis over *every* step (SPEC 6).
    """

    controller: str
    status: _core.StatusInfo
    scenario: _core.Scenario
    t: np.ndarray
    q: np.ndarray
    q_desired: np.ndarray
    e: np.ndarray
    eta_lower: np.ndarray
    eta_upper: np.ndarray
    epsilon: np.ndarray
    nu: np.ndarray
    nu_hat: np.ndarray
    observer_error: np.ndarray
    filtered_error_hat: np.ndarray
    tau: np.ndarray
    tau_applied: np.ndarray
    p_hat: np.ndarray
    W_norm: np.ndarray
    V_norm: np.ndarray
    F_norm: np.ndarray
    reinforcement: np.ndarray
    rho: np.ndarray
    disturbance: np.ndarray
    t_weights: np.ndarray
    W: np.ndarray
    V: np.ndarray
    min_margin: np.ndarray
    first_breach_time: float
    wall_time: float
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def finished(self) -> bool:
        """True when the run reached its duration."""
        return self.status.status == _core.Status.finished

    @property
    def status_name(self) -> str:
        """The status as a string ('finished', 'funnel_breach', ...)."""
        return self.status.status.name

    @classmethod
    def from_loop(cls, loop: _core.ClosedLoop) -> Result:
        """Collect the recorded arrays of a :class:`ClosedLoop`."""
        signals = loop.signals()
        weights = loop.weights()
        return cls(
            controller=_core.controller_name(loop.controller),
            status=loop.status,
            scenario=loop.scenario,
            **{name: signals[name] for name in SIGNALS},
            t_weights=weights["t"],
            W=weights["W"],
            V=weights["V"],
            min_margin=np.array(loop.min_margin),
            first_breach_time=float(loop.first_breach_time),
            wall_time=float(loop.wall_time),
        )

    def __repr__(self) -> str:
        return (
            f"Result(controller={self.controller!r}, status={self.status_name!r}, "
            f"t=[{self.t[0] if len(self.t) else 0:g}, {self.t[-1] if len(self.t) else 0:g}] s, "
            f"samples={len(self.t)})"
        )


def _controller_name(controller: ControllerLike) -> str:
    if isinstance(controller, _core.ControllerKind):
        return _core.controller_name(controller)
    if not isinstance(controller, str):
        raise TypeError(
            "controller: expected a name ('nfrlc', 'ppc_mnn', 'nppofc', 'pd') or a "
            f"ControllerKind, got {type(controller).__name__}"
        )
    _core.controller_from_name(controller)  # ValueError listing the valid names
    return controller


def simulate(scenario: _core.Scenario, controller: ControllerLike = "nfrlc") -> Result:
    """Run ``scenario`` in closed loop with ``controller`` and return its :class:`Result`.

    The C++ core runs the whole RK4 loop with the GIL released. Invalid scenarios raise
    ``ValueError`` naming the field; expected outcomes (funnel breach, divergence, singular
    attitude) are reported in ``result.status``, never as NaN.
    """
    if not isinstance(scenario, _core.Scenario):
        raise TypeError(f"scenario: expected an auvfunnel.Scenario, got {type(scenario).__name__}")
    loop = _core.ClosedLoop(scenario, _controller_name(controller))
    loop.run()
    return Result.from_loop(loop)
