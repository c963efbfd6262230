"""The paper's scenarios and conversions of a :class:`Scenario` into plain dicts.

``paper_scenario(1)`` / ``paper_scenario(2)`` return the SPEC 1-2 benchmark: the vehicle, the
disturbance, the helix and the initial pose are the SPEC's substitute for the paper's
reference [6] (whose numbers are not published); the controller gains are the paper's
(Section IV).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _core

__all__ = ["paper_scenario", "reference_params"]


def paper_scenario(number: int) -> _core.Scenario:
    """Return the paper's Scenario 1 or 2 (SPEC 1-2) as an editable :class:`Scenario`.

    Scenario 2 differs from Scenario 1 in the funnel rates a_1..a_3 = 0.1 and
    Lambda = diag(12, 12, 12, 1, 1, 1) (paper, Section IV-B).
    """
    if number not in (1, 2):
        raise ValueError(f"number: the paper has scenarios 1 and 2, got {number!r}")
    return _core._paper_scenario(int(number))


def _trajectory_dict(trajectory: Any) -> dict[str, Any]:
    if isinstance(trajectory, _core.HelixTrajectory):
        return {
            "kind": "helix",
            "radius": trajectory.radius,
            "angular_rate": trajectory.angular_rate,
            "center": np.array(trajectory.center),
            "climb_rate": trajectory.climb_rate,
            "yaw_rate": trajectory.yaw_rate,
            "yaw_0": trajectory.yaw_0,
            "roll": trajectory.roll,
            "pitch": trajectory.pitch,
        }
    if isinstance(trajectory, _core.ConstantTrajectory):
        return {"kind": "constant", "pose": np.array(trajectory.pose)}
    if isinstance(trajectory, _core.SinusoidTrajectory):
        return {
            "kind": "sinusoid",
            "offset": np.array(trajectory.offset),
            "amplitude": np.array(trajectory.amplitude),
            "frequency": np.array(trajectory.frequency),
            "phase": np.array(trajectory.phase),
        }
    if isinstance(trajectory, _core.TableTrajectory):
        return {"kind": "table", "times": np.array(trajectory.times), "poses": np.array(trajectory.poses)}
    raise TypeError(f"trajectory: unsupported type {type(trajectory).__name__}")


def _fields(obj: Any, names: list[str]) -> dict[str, Any]:
    out = {}
    for name in names:
        value = getattr(obj, name)
        out[name] = np.array(value, dtype=float) if isinstance(value, np.ndarray) else value
    return out


VEHICLE_FIELDS = [
    "inertia", "linear_damping", "quadratic_drag", "weight", "buoyancy",
    "center_of_gravity", "center_of_buoyancy", "tau_max", "saturation_ratio",
]
DISTURBANCE_FIELDS = ["disturbance_amplitude", "disturbance_frequency", "disturbance_phase"]
GAIN_GROUPS = {
    "funnel": ["eta_0", "eta_inf", "a", "alpha", "beta"],
    "observer": ["k_o", "lambda_1"],
    "actor": ["gamma_w", "delta_w", "gamma_v", "delta_v"],
    "critic": ["sigma_upper", "sigma_lower", "critic_means", "gamma_f", "delta_f"],
    "nfrlc": ["lambda_epsilon", "k_p", "k_robust", "c_r", "q_gain", "theta", "p0"],
    "pd": ["pd_kp", "pd_kd"],
}


def reference_params(scenario: _core.Scenario) -> dict[str, Any]:
    """The scenario as the plain dict of :mod:`auvfunnel.reference` (flat ``gains``)."""
    gains: dict[str, Any] = {}
    for group, names in GAIN_GROUPS.items():
        gains.update(_fields(getattr(scenario.gains, group), names))
    return {
        "vehicle": _fields(scenario.vehicle, VEHICLE_FIELDS),
        "environment": _fields(scenario.environment, DISTURBANCE_FIELDS),
        "trajectory": _trajectory_dict(scenario.trajectory),
        "gains": gains,
        "q0": np.array(scenario.q0),
        "nu0": np.array(scenario.nu0),
        "duration": scenario.duration,
        "dt": scenario.dt,
    }
