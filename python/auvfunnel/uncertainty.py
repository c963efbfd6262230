"""Uncertain plants and initial poses: :class:`Uncertainty`, :func:`perturb` and
:func:`draw_initial_pose`.

One place for the random parts of a case: the sweeps (:func:`auvfunnel.sweep.sweep`) and the
Gymnasium env's randomisation draw their perturbed plants with :func:`perturb` and their
initial poses inside the funnel with :func:`draw_initial_pose` (docs/spec.md §1.4).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from . import _core

__all__ = ["Uncertainty", "perturb", "draw_initial_pose"]


@dataclass
class Uncertainty:
    """How the true plant of a case is perturbed (uniform relative spreads; 0 = unperturbed).

    Every relative field r draws a factor uniformly in [1 - r, 1 + r] per entry (diagonal
    entries for the matrices, which keeps M symmetric positive definite for r < 1).
    """

    inertia: float = 0.0
    """Relative spread of the diagonal of M."""
    linear_damping: float = 0.0
    """Relative spread of the diagonal of D."""
    quadratic_drag: float = 0.0
    """Relative spread of the drag coefficients."""
    restoring: float = 0.0
    """Relative spread of W, B and r_g."""
    tau_max: float = 0.0
    """Relative spread of the actuator limits."""
    disturbance_amplitude: float = 0.0
    """Relative spread of the disturbance amplitudes."""
    random_disturbance_phase: bool = False
    """Draw the disturbance phases uniformly in [0, 2 pi)."""
    current_std: float = 0.0
    """Gauss-Markov current std [m/s] (0 = no current)."""
    measurement_noise_std: float = 0.0
    """Pose noise std [m, rad] (0 = none)."""
    initial_pose: float = 0.0
    """q(0) drawn in this fraction of the funnel's half-width around its middle
    (:func:`draw_initial_pose`; 0 = the scenario's q0)."""

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if isinstance(value, bool):
                continue
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"Uncertainty.{name}: must be a finite number >= 0, got {value!r}")
            if (
                name in ("inertia", "linear_damping", "restoring", "tau_max", "initial_pose")
                and value >= 1
            ):
                raise ValueError(f"Uncertainty.{name}: must be < 1, got {value!r}")


def _factor(rng: np.random.Generator, spread: float, size: int) -> np.ndarray:
    return 1.0 + spread * rng.uniform(-1.0, 1.0, size) if spread > 0 else np.ones(size)


def perturb(base: _core.Scenario, uncertainty: Uncertainty, seed: Any) -> _core.Scenario:
    """A copy of ``base`` whose true plant is perturbed as ``uncertainty`` says, from ``seed``
    (an int or a ``numpy.random.SeedSequence``); the controller gains are untouched."""
    rng = np.random.default_rng(seed)
    s = base.copy()
    u = uncertainty
    v = s.vehicle
    inertia = np.array(v.inertia)
    idx = np.diag_indices(6)
    inertia[idx] *= _factor(rng, u.inertia, 6)
    v.inertia = inertia
    damping = np.array(v.linear_damping)
    damping[idx] *= _factor(rng, u.linear_damping, 6)
    v.linear_damping = damping
    v.quadratic_drag = np.array(v.quadratic_drag) * _factor(rng, u.quadratic_drag, 6)
    restoring = _factor(rng, u.restoring, 3)
    v.weight = v.weight * restoring[0]
    v.buoyancy = v.buoyancy * restoring[1]
    v.center_of_gravity = np.array(v.center_of_gravity) * restoring[2]
    v.tau_max = np.array(v.tau_max) * _factor(rng, u.tau_max, 6)
    env = s.environment
    env.disturbance_amplitude = np.array(env.disturbance_amplitude) * _factor(
        rng, u.disturbance_amplitude, 6
    )
    phases = rng.uniform(0.0, 2.0 * np.pi, 6)
    if u.random_disturbance_phase:
        env.disturbance_phase = phases
    if u.current_std > 0:
        env.current_std = np.full(3, u.current_std)
    if u.measurement_noise_std > 0:
        env.measurement_noise_std = np.full(6, u.measurement_noise_std)
    env.seed = int(rng.integers(0, 2**63 - 1))
    if u.initial_pose > 0:  # the last draws: skipping them changes no other draw
        s.q0 = draw_initial_pose(s, rng, u.initial_pose)
    return s


def draw_initial_pose(
    scenario: _core.Scenario, rng: np.random.Generator, fraction: float
) -> np.ndarray:
    """An initial pose q(0) inside the funnel of ``scenario`` at t = 0, drawn from ``rng``.

    Per axis, q(0) = q_d(0) + (eta_u + eta_l)/2 + ``fraction`` * (eta_u - eta_l)/2 * u with u
    uniform in [-1, 1] (six draws of ``rng.uniform(-1, 1, 6)``, whatever ``fraction``): the
    error lies in +-``fraction`` of the funnel's half-width around its middle. ``fraction`` 0
    gives the funnel's middle; it must be finite and >= 0 (below 1 to stay inside the funnel).
    Returns the pose (6,) [m, rad]; ``scenario`` is not modified.
    """
    try:
        value = float(fraction)
    except (TypeError, ValueError):
        raise ValueError(f"fraction: must be a finite number >= 0, got {fraction!r}") from None
    if not (math.isfinite(value) and value >= 0.0):
        raise ValueError(f"fraction: must be a finite number >= 0, got {fraction!r}")
    unit = rng.uniform(-1.0, 1.0, 6)
    funnel = _core.Funnel(scenario.gains.funnel).evaluate(0.0)
    lower, upper = np.array(funnel.lower), np.array(funnel.upper)
    centre, half = 0.5 * (upper + lower), 0.5 * (upper - lower)
    q_d0 = np.array(scenario.trajectory.evaluate(0.0).pose)
    return q_d0 + centre + value * half * unit
