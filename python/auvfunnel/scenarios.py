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

FORMAT_VERSION = 1
"""Version of the scenario file format written by :func:`save_scenario`."""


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


VEHICLE_FIELDS = [
    "inertia",
    "linear_damping",
    "quadratic_drag",
    "weight",
    "buoyancy",
    "center_of_gravity",
    "center_of_buoyancy",
    "tau_max",
    "saturation_ratio",
]
DISTURBANCE_FIELDS = ["disturbance_amplitude", "disturbance_frequency", "disturbance_phase"]
GAIN_GROUPS = {
    "funnel": ["eta_0", "eta_inf", "a", "alpha", "beta"],
    "observer": ["k_o", "lambda_1"],
    "actor": ["gamma_w", "delta_w", "gamma_v", "delta_v"],
    "critic": [
        "sigma_upper",
        "sigma_lower",
        "critic_means",
        "gamma_f",
        "delta_f",
        "firing_error_only",
    ],
    "nfrlc": [
        "lambda_epsilon",
        "k_p",
        "k_robust",
        "c_r",
        "q_gain",
        "theta",
        "p0",
        "critic_in_reinforcement",
        "critic_in_control",
        "h_term",
        "input_scale",
        "tau_prev_applied",
    ],
    "pd": ["pd_kp", "pd_kd"],
}
#: Gain fields added to format version 1 later (the ablation switches of docs/chatter.md): a
#: complete file written before them may omit them (their defaults, the paper's law, are what
#: such a file meant).
OPTIONAL_GAIN_FIELDS = (
    "critic.firing_error_only",
    "nfrlc.critic_in_reinforcement",
    "nfrlc.critic_in_control",
    "nfrlc.h_term",
    "nfrlc.input_scale",
    "nfrlc.tau_prev_applied",
)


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


ENVIRONMENT_FIELDS = DISTURBANCE_FIELDS + [
    "current_mean",
    "current_std",
    "current_time_constant",
    "measurement_noise_std",
    "seed",
]
TRAJECTORY_FIELDS = {
    "helix": [
        "radius",
        "angular_rate",
        "center",
        "climb_rate",
        "yaw_rate",
        "yaw_0",
        "roll",
        "pitch",
    ],
    "constant": ["pose"],
    "sinusoid": ["offset", "amplitude", "frequency", "phase"],
    "table": ["times", "poses"],
}
TRAJECTORY_TYPES = {
    "helix": _core.HelixTrajectory,
    "constant": _core.ConstantTrajectory,
    "sinusoid": _core.SinusoidTrajectory,
    "table": _core.TableTrajectory,
}
WEIGHT_FIELDS = ["enabled", "every", "w_entries", "v_entries"]
MONITOR_FIELDS = ["max_weight_norm", "max_observer_rate"]
THRUSTER_FIELDS = [
    "name",
    "position",
    "direction",
    "max_forward",
    "max_reverse",
    "force_curve",
    "dynamics",
    "time_constant",
    "numerator",
    "denominator",
    "dead_band",
]
ALLOCATION_FIELDS = ["method", "regularization", "max_iterations"]
VEHICLE_PRESETS = ("pe1999", "bluerov2_heavy", "rexrov2")
"""Vehicle presets by name: the constructors of :class:`VehicleParameters`."""
TOP_FIELDS = [
    "q0",
    "nu0",
    "duration",
    "dt",
    "record_every",
    "control_period",
    "measurement_delay",
    "measure_velocity",
]
#: Keys added to format version 1 later: a complete file written before them may omit them
#: (their defaults, the continuous loop, are what such a file meant).
OPTIONAL_FIELDS = ("control_period", "measurement_delay", "measure_velocity", "allocation")
#: Vehicle keys added later (the default, no thrusters, is what an older file meant).
OPTIONAL_VEHICLE_FIELDS = ("thrusters",)


def vehicle_preset(name: str) -> _core.VehicleParameters:
    """The vehicle preset ``name`` (one of :data:`VEHICLE_PRESETS`): ``"pe1999"`` (SPEC 1.1,
    the paper scenarios' plant), ``"bluerov2_heavy"`` or ``"rexrov2"`` (thruster-driven; sources
    and conventions in ``docs/vehicles.md``)."""
    if name not in VEHICLE_PRESETS:
        raise ValueError(
            f"vehicle preset: expected one of {', '.join(VEHICLE_PRESETS)}, got {name!r}"
        )
    return getattr(_core.VehicleParameters, name)()


def _thruster_to_dict(thruster: _core.ThrusterParameters) -> dict[str, Any]:
    out = {n: _plain(getattr(thruster, n)) for n in THRUSTER_FIELDS}
    out["dynamics"] = thruster.dynamics.name
    return out


def _thruster_from_dict(data: Any, where: str) -> _core.ThrusterParameters:
    _check_keys(data, THRUSTER_FIELDS, where)
    thruster = _core.ThrusterParameters()
    for name, value in data.items():
        if name == "dynamics":
            if not isinstance(value, str) or value not in _core.ThrusterDynamics.__members__:
                raise ValueError(
                    f"{where}.dynamics: expected one of "
                    f"{', '.join(_core.ThrusterDynamics.__members__)}, got {value!r}"
                )
            thruster.dynamics = _core.ThrusterDynamics.__members__[value]
        elif name == "name":
            if not isinstance(value, str):
                raise ValueError(f"{where}.name: expected a string, got {value!r}")
            thruster.name = value
        else:
            _assign(thruster, f"{where}.{name}", name, value)
    return thruster


def _plain(value: Any) -> Any:
    """Numbers and nested lists only (exact: floats are written with repr)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (np.floating,)):
        return float(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    return value


def scenario_to_dict(scenario: _core.Scenario) -> dict[str, Any]:
    """The scenario as a nested dict of plain numbers and lists (round-trips exactly)."""
    out: dict[str, Any] = {"format_version": FORMAT_VERSION}
    for name in TOP_FIELDS:
        out[name] = _plain(getattr(scenario, name))
    out["vehicle"] = {n: _plain(getattr(scenario.vehicle, n)) for n in VEHICLE_FIELDS}
    out["vehicle"]["thrusters"] = [_thruster_to_dict(t) for t in scenario.vehicle.thrusters]
    out["allocation"] = {n: _plain(getattr(scenario.allocation, n)) for n in ALLOCATION_FIELDS}
    out["allocation"]["method"] = scenario.allocation.method.name
    out["environment"] = {n: _plain(getattr(scenario.environment, n)) for n in ENVIRONMENT_FIELDS}
    trajectory = scenario.trajectory
    kind = next(k for k, t in TRAJECTORY_TYPES.items() if isinstance(trajectory, t))
    out["trajectory"] = {"kind": kind}
    out["trajectory"].update({n: _plain(getattr(trajectory, n)) for n in TRAJECTORY_FIELDS[kind]})
    out["gains"] = {
        group: {n: _plain(getattr(getattr(scenario.gains, group), n)) for n in names}
        for group, names in GAIN_GROUPS.items()
    }
    out["weights"] = {n: _plain(getattr(scenario.weights, n)) for n in WEIGHT_FIELDS}
    out["monitors"] = {n: _plain(getattr(scenario.monitors, n)) for n in MONITOR_FIELDS}
    return out


def _has_bool(value: Any) -> bool:
    """True for a boolean, or a list/array holding one (Python's bool is an int, NumPy turns
    it into 1.0: both would pass a number field silently)."""
    if isinstance(value, (bool, np.bool_)):
        return True
    if isinstance(value, np.ndarray):
        return value.dtype == np.bool_ or (
            value.dtype == object and any(map(_has_bool, value.flat))
        )
    if isinstance(value, (list, tuple)):
        return any(_has_bool(v) for v in value)
    return False


def _check_kind(key: str, value: Any, wants_bool: bool) -> None:
    if wants_bool and not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{key}: expected true or false, got {value!r}")
    if not wants_bool and _has_bool(value):
        raise ValueError(f"{key}: expected a number, got a boolean ({value!r})")


def _assign(target: Any, key: str, name: str, value: Any) -> None:
    _check_kind(key, value, isinstance(getattr(target, name, None), bool))
    try:
        setattr(target, name, value)
    except ValueError as error:
        raise ValueError(f"{key}: {error}") from None
    except TypeError as error:
        raise ValueError(f"{key}: bad value {value!r} ({error})") from None


def _check_keys(data: Any, allowed: list[str], where: str) -> dict[str, Any]:
    if not isinstance(data, dict):
        raise ValueError(f"{where or 'scenario'}: expected a table/dict, got {type(data).__name__}")
    unknown = [k for k in data if k not in allowed]
    if unknown:
        prefix = f"{where}." if where else ""
        raise ValueError(
            f"unknown key '{prefix}{unknown[0]}' (allowed in {where or 'the top level'}: "
            f"{', '.join(allowed)})"
        )
    return data


def _missing_keys(data: dict[str, Any]) -> list[str]:
    """Keys of a complete scenario dict that ``data`` lacks (dotted paths)."""
    expected = scenario_to_dict(_core.Scenario())
    missing = []
    for key, value in expected.items():
        if key not in data:
            if key not in OPTIONAL_FIELDS:
                missing.append(key)
        elif isinstance(value, dict) and isinstance(data[key], dict):
            if key == "trajectory":
                kind = data[key].get("kind")
                names = ["kind", *TRAJECTORY_FIELDS.get(kind, [])]
                missing += [f"trajectory.{n}" for n in names if n not in data[key]]
            elif key == "gains":
                for group, names in GAIN_GROUPS.items():
                    values = data[key].get(group)
                    if not isinstance(values, dict):
                        missing.append(f"gains.{group}")
                        continue
                    missing += [
                        f"gains.{group}.{n}"
                        for n in names
                        if n not in values and f"{group}.{n}" not in OPTIONAL_GAIN_FIELDS
                    ]
            else:
                optional = OPTIONAL_VEHICLE_FIELDS if key == "vehicle" else ()
                missing += [f"{key}.{n}" for n in value if n not in data[key] and n not in optional]
    return missing


def scenario_from_dict(
    data: dict[str, Any], base: _core.Scenario | None = None, partial: bool = True
) -> _core.Scenario:
    """Build a :class:`Scenario` from a dict of :func:`scenario_to_dict`'s shape.

    With ``partial=True`` keys may be omitted (the value of ``base``, default Scenario 1, is
    kept); with ``partial=False`` every key must be present (what :func:`save_scenario` writes).
    Unknown keys, missing keys and bad values raise ``ValueError`` naming the key. The result is
    validated.
    """
    sections = [
        "vehicle",
        "environment",
        "trajectory",
        "gains",
        "allocation",
        "weights",
        "monitors",
    ]
    _check_keys(data, ["format_version", *TOP_FIELDS, *sections], "")
    if not partial:
        missing = _missing_keys(data)
        if missing:
            raise ValueError(
                f"missing key '{missing[0]}' ({len(missing)} missing in all): a complete scenario "
                "lists every key (a truncated file?); pass partial=True to take missing keys "
                "from Scenario 1"
            )
    version = data.get("format_version", FORMAT_VERSION)
    if version != FORMAT_VERSION:
        raise ValueError(
            f"format_version: this auvfunnel reads version {FORMAT_VERSION}, got {version!r}"
        )
    scenario = base.copy() if base is not None else _core.Scenario()
    for name in TOP_FIELDS:
        if name in data:
            _assign(scenario, name, name, data[name])
    vehicle_data = dict(
        _check_keys(data.get("vehicle", {}), ["preset", *VEHICLE_FIELDS, "thrusters"], "vehicle")
    )
    if "preset" in vehicle_data:
        preset = vehicle_data.pop("preset")
        try:
            scenario.vehicle = vehicle_preset(preset)
        except ValueError as error:
            raise ValueError(f"vehicle.preset: {error}") from None
    if "thrusters" in vehicle_data:
        thrusters = vehicle_data.pop("thrusters")
        if not isinstance(thrusters, (list, tuple)):
            raise ValueError(
                f"vehicle.thrusters: expected a list of tables, got {type(thrusters).__name__}"
            )
        vehicle = scenario.vehicle
        vehicle.thrusters = [
            _thruster_from_dict(t, f"vehicle.thrusters[{i}]") for i, t in enumerate(thrusters)
        ]
        scenario.vehicle = vehicle
    allocation = _check_keys(data.get("allocation", {}), ALLOCATION_FIELDS, "allocation")
    if allocation:
        settings = scenario.allocation
        for name, value in allocation.items():
            if name == "method":
                if not isinstance(value, str) or value not in _core.AllocationMethod.__members__:
                    raise ValueError(
                        "allocation.method: expected one of "
                        f"{', '.join(_core.AllocationMethod.__members__)}, got {value!r}"
                    )
                settings.method = _core.AllocationMethod.__members__[value]
            else:
                _assign(settings, f"allocation.{name}", name, value)
        scenario.allocation = settings
    for section, fields, target in (
        ("vehicle", VEHICLE_FIELDS, scenario.vehicle),
        ("environment", ENVIRONMENT_FIELDS, scenario.environment),
        ("weights", WEIGHT_FIELDS, scenario.weights),
        ("monitors", MONITOR_FIELDS, scenario.monitors),
    ):
        values = vehicle_data if section == "vehicle" else data.get(section, {})
        for name, value in _check_keys(values, fields, section).items():
            _assign(target, f"{section}.{name}", name, value)
    gains = _check_keys(data.get("gains", {}), list(GAIN_GROUPS), "gains")
    for group, values in gains.items():
        target = getattr(scenario.gains, group)
        for name, value in _check_keys(values, GAIN_GROUPS[group], f"gains.{group}").items():
            _assign(target, f"gains.{group}.{name}", name, value)
    if "trajectory" in data:
        spec = dict(
            _check_keys(
                data["trajectory"],
                ["kind", *sorted({f for v in TRAJECTORY_FIELDS.values() for f in v})],
                "trajectory",
            )
        )
        kind = spec.pop("kind", None)
        if kind not in TRAJECTORY_TYPES:
            raise ValueError(
                f"trajectory.kind: expected one of {', '.join(TRAJECTORY_TYPES)}, got {kind!r}"
            )
        _check_keys(spec, TRAJECTORY_FIELDS[kind], f"trajectory ({kind})")
        if kind == "table":
            for name in ("times", "poses"):
                if name in spec:
                    _check_kind(f"trajectory.{name}", spec[name], False)
            try:
                scenario.trajectory = _core.TableTrajectory(spec["times"], spec["poses"])
            except KeyError as missing:
                raise ValueError(f"trajectory.{missing.args[0]}: required for a table") from None
            except ValueError as error:
                raise ValueError(f"trajectory.{error}") from None
        else:
            trajectory = TRAJECTORY_TYPES[kind]()
            for name, value in spec.items():
                _assign(trajectory, f"trajectory.{name}", name, value)
            scenario.trajectory = trajectory
    scenario.validate()
    return scenario


def _atomic_write_bytes(path: Any, payload: bytes) -> None:
    import os
    import tempfile

    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=directory)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # the permissions of an ordinary new file
        with os.fdopen(fd, "wb") as handle:
            handle.write(payload)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _digest(data: dict[str, Any]) -> str:
    """SHA-256 of a scenario dict's canonical JSON (written into files to detect truncation)."""
    import hashlib
    import json

    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


def save_scenario(scenario: _core.Scenario, path: Any) -> None:
    """Write the scenario to a TOML file atomically (temp file + rename), exact round trip.

    The file carries ``sha256``, the digest of its content, so that a truncated or damaged
    file is refused by :func:`load_scenario`.
    """
    import tomli_w

    data = scenario_to_dict(scenario)
    data = {"sha256": _digest(data), **data}
    _atomic_write_bytes(path, tomli_w.dumps(data).encode())


def load_scenario(path: Any, partial: bool = False) -> _core.Scenario:
    """Read a scenario TOML file; unknown keys, bad values and broken files raise ValueError.

    A file must hold every key and the ``sha256`` digest that :func:`save_scenario` writes, so
    that a truncated or damaged file is refused; ``partial=True`` accepts hand-written or
    hand-edited files (listing only what differs from Scenario 1, no digest needed).
    """
    try:
        import tomllib
    except ModuleNotFoundError:  # Python < 3.11
        import tomli as tomllib
    try:
        with open(path, "rb") as handle:
            data = tomllib.load(handle)
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"{path}: not a valid scenario TOML file ({error})") from None
    except UnicodeDecodeError as error:
        raise ValueError(f"{path}: not a valid scenario TOML file ({error})") from None
    digest = data.pop("sha256", None)
    if not partial:
        if digest is None:
            raise ValueError(
                f"{path}: no sha256 digest (not written by save_scenario); pass partial=True to "
                "load a hand-written scenario file"
            )
        if digest != _digest(data):
            raise ValueError(
                f"{path}: sha256 digest does not match the content (truncated or damaged? pass "
                "partial=True to load a hand-edited file)"
            )
    try:
        return scenario_from_dict(data, partial=partial)
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from None
