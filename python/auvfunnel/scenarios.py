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
OPTIONAL_FIELDS = ("control_period", "measurement_delay", "measure_velocity")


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
                missing += [f"{key}.{n}" for n in value if n not in data[key]]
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
    sections = ["vehicle", "environment", "trajectory", "gains", "weights", "monitors"]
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
    for section, fields, target in (
        ("vehicle", VEHICLE_FIELDS, scenario.vehicle),
        ("environment", ENVIRONMENT_FIELDS, scenario.environment),
        ("weights", WEIGHT_FIELDS, scenario.weights),
        ("monitors", MONITOR_FIELDS, scenario.monitors),
    ):
        for name, value in _check_keys(data.get(section, {}), fields, section).items():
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
