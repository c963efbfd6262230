"""The paper's scenarios, the vehicle presets and their ready scenarios.

``paper_scenario(1)`` / ``paper_scenario(2)`` return the benchmark of docs/spec.md §1-2: the
vehicle, the disturbance, the helix and the initial pose are the spec's substitute for the
paper's reference [6] (whose numbers are not published); the controller gains are the paper's
(Section IV). :func:`vehicle_preset` and :func:`vehicle_scenario` give the thruster-driven
presets. :func:`reference_params` converts a scenario into the plain dict of
:mod:`auvfunnel.reference`.

The scenario files (TOML) and the dicts behind them live in :mod:`auvfunnel.files`; their
functions and field lists are importable from here too (``auvfunnel.scenarios.save_scenario``
..., which ``Scenario.to_toml`` and the other methods call).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _core
from .files import (  # noqa: F401  (the file functions and schema, importable from here too)
    ALLOCATION_FIELDS,
    ENVIRONMENT_FIELDS,
    FORMAT_VERSION,
    GAIN_GROUPS,
    MONITOR_FIELDS,
    OPTIONAL_FIELDS,
    OPTIONAL_GAIN_FIELDS,
    OPTIONAL_VEHICLE_FIELDS,
    THRUSTER_FIELDS,
    TOP_FIELDS,
    TRAJECTORY_FIELDS,
    TRAJECTORY_TYPES,
    VEHICLE_FIELDS,
    WEIGHT_FIELDS,
    _atomic_write_bytes,
    _digest,
    _plain,
    load_scenario,
    save_scenario,
    scenario_from_dict,
    scenario_to_dict,
)

__all__ = [
    "paper_scenario",
    "vehicle_scenario",
    "vehicle_preset",
    "VEHICLE_PRESETS",
    "VEHICLE_SCENARIOS",
    "reference_params",
    "scenario_to_dict",
    "scenario_from_dict",
    "save_scenario",
    "load_scenario",
    "FORMAT_VERSION",
]


def paper_scenario(number: int) -> _core.Scenario:
    """Return the paper's Scenario 1 or 2 (docs/spec.md §1-2) as an editable :class:`Scenario`.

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
        return {
            "kind": "table",
            "times": np.array(trajectory.times),
            "poses": np.array(trajectory.poses),
        }
    raise TypeError(f"trajectory: unsupported type {type(trajectory).__name__}")


VEHICLE_SCENARIOS = ("bluerov2_heavy", "rexrov2")
"""The ready scenarios of the thruster-driven presets (:func:`vehicle_scenario`)."""

# Path, funnel, disturbance and gains of each preset's scenario (docs/vehicles.md explains the
# choices; the gains come from benchmarks/vehicle_gains.py, a random search keeping every funnel).
_VEHICLE_SETUPS: dict[str, dict[str, Any]] = {
    "bluerov2_heavy": {
        "helix": {
            "radius": 1.0,
            "angular_rate": 0.2,
            "center": [0.0, 1.0, 2.0],
            "climb_rate": 0.02,
            "yaw_rate": 0.05,
        },
        "initial_offset": [0.3, 0.3, 0.3, 0.1, 0.1, 0.1],
        "disturbance_amplitude": [2.0, 2.0, 2.0, 0.2, 0.2, 0.2],
        "eta_0": [1.0, 1.0, 1.0, 0.5, 0.5, 0.5],
        "eta_inf": [0.2, 0.2, 0.2, 0.15, 0.15, 0.15],
        "a": 0.1,
        "gains": {
            "observer": {"k_o": 10.0, "lambda_1": 3.0},
            "actor": {"gamma_w": 0.000427, "gamma_v": 1.52},
            "nfrlc": {
                "k_p": [0.28, 0.28, 0.28, 0.28, 0.28, 0.28],
                "k_robust": [0.00011, 0.00011, 0.00011, 0.00011],
                "lambda_epsilon": [0.463, 0.463, 0.463, 0.463, 0.463, 0.463],
                "p0": [0.04, 0.04, 0.04, 0.04, 0.04, 0.04],
                "c_r": [1.91, 1.91, 1.91, 1.91, 1.91, 1.91],
            },
            "pd": {
                "pd_kp": [91.0, 94.4, 147.0, 2.06, 1.67, 2.71],
                "pd_kd": [68.6, 71.2, 111.0, 1.55, 1.26, 2.04],
            },
        },
    },
    "rexrov2": {
        "helix": {
            "radius": 5.0,
            "angular_rate": 0.05,
            "center": [0.0, 5.0, 10.0],
            "climb_rate": 0.02,
            "yaw_rate": 0.02,
        },
        "initial_offset": [0.5, 0.5, 0.5, 0.1, 0.1, 0.1],
        "disturbance_amplitude": [100.0, 100.0, 100.0, 50.0, 50.0, 50.0],
        "eta_0": [2.0, 2.0, 2.0, 1.0, 1.0, 1.0],
        "eta_inf": [0.4, 0.4, 0.4, 0.3, 0.3, 0.3],
        "a": 0.1,
        "gains": {
            "observer": {"k_o": 0.3, "lambda_1": 3.0},
            "actor": {"gamma_w": 0.00267, "gamma_v": 2.55},
            "nfrlc": {
                "k_p": [49.4, 49.4, 49.4, 49.4, 49.4, 49.4],
                "k_robust": [1.48e-05, 1.48e-05, 1.48e-05, 1.48e-05],
                "lambda_epsilon": [0.35, 0.35, 0.35, 0.35, 0.35, 0.35],
                "p0": [0.193, 0.193, 0.193, 0.193, 0.193, 0.193],
                "c_r": [0.147, 0.147, 0.147, 0.147, 0.147, 0.147],
            },
            "pd": {
                "pd_kp": [1610.0, 1880.0, 3360.0, 645.0, 996.0, 557.0],
                "pd_kd": [2760.0, 3220.0, 5770.0, 1110.0, 1710.0, 957.0],
            },
        },
    },
}


def vehicle_scenario(name: str) -> _core.Scenario:
    """A ready closed-loop scenario for the thruster-driven preset ``name`` (one of
    :data:`VEHICLE_SCENARIOS`): the preset vehicle with its thrusters (constrained
    least-squares allocation), a helix sized for it (1 m radius at 0.2 m/s for the BlueROV2
    Heavy, 5 m at 0.25 m/s for the RexROV2), the paper's disturbance shape scaled to the
    vehicle, an initial pose off the path, symmetric funnels sized for it and gains for the
    NFRLC / PPC-MNN / NPPOFC (one set) and the PD, all documented in ``docs/vehicles.md``
    with what each controller achieves on it. 100 s at dt = 1 ms, continuous mode."""
    if name not in _VEHICLE_SETUPS:
        raise ValueError(
            f"vehicle scenario: expected one of {', '.join(VEHICLE_SCENARIOS)}, got {name!r}"
        )
    setup = _VEHICLE_SETUPS[name]
    scenario = _core._paper_scenario(1)
    scenario.vehicle = vehicle_preset(name)
    trajectory = _core.HelixTrajectory()
    for key, value in setup["helix"].items():
        setattr(trajectory, key, value)
    scenario.trajectory = trajectory
    scenario.environment.disturbance_amplitude = setup["disturbance_amplitude"]
    scenario.q0 = trajectory.evaluate(0.0).pose + np.asarray(setup["initial_offset"])
    funnel = scenario.gains.funnel
    funnel.eta_0 = setup["eta_0"]
    funnel.eta_inf = setup["eta_inf"]
    funnel.a = np.full(6, setup["a"])
    funnel.alpha = np.ones(6)
    funnel.beta = np.ones(6)
    gains = setup["gains"]
    if gains is not None:
        for group, values in gains.items():
            target = getattr(scenario.gains, group)
            for key, value in values.items():
                setattr(target, key, value)
    scenario.duration = 100.0
    scenario.validate()
    return scenario


def _fields(obj: Any, names: list[str]) -> dict[str, Any]:
    out = {}
    for name in names:
        value = getattr(obj, name)
        out[name] = np.array(value, dtype=float) if isinstance(value, np.ndarray) else value
    return out


DISTURBANCE_FIELDS = ["disturbance_amplitude", "disturbance_frequency", "disturbance_phase"]
"""The environment fields the reference takes (its disturbance; :func:`reference_params`)."""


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


VEHICLE_PRESETS = ("pe1999", "bluerov2_heavy", "rexrov2")
"""Vehicle presets by name: the constructors of :class:`VehicleParameters`."""


def vehicle_preset(name: str) -> _core.VehicleParameters:
    """The vehicle preset ``name`` (one of :data:`VEHICLE_PRESETS`): ``"pe1999"`` (docs/spec.md §1.1,
    the paper scenarios' plant), ``"bluerov2_heavy"`` or ``"rexrov2"`` (thruster-driven; sources
    and conventions in ``docs/vehicles.md``)."""
    if name not in VEHICLE_PRESETS:
        raise ValueError(
            f"vehicle preset: expected one of {', '.join(VEHICLE_PRESETS)}, got {name!r}"
        )
    return getattr(_core.VehicleParameters, name)()
