"""Scenario and result files: TOML scenarios, ``.npz`` results, and the dicts behind them.

* :func:`save_scenario` / :func:`load_scenario` write and read a scenario as TOML (exact round
  trip, atomic write, a ``sha256`` digest that refuses truncated or damaged files);
  :func:`scenario_to_dict` / :func:`scenario_from_dict` are the same content as plain dicts
  (``Scenario.to_dict`` / ``from_dict`` / ``to_toml`` / ``from_toml`` call them).
* :func:`save_result` / :func:`load_result` write and read a :class:`~auvfunnel.Result` as a
  compressed ``.npz`` (``Result.save`` and :func:`auvfunnel.load` call them).

The schema of a scenario file is read from the bound C++ types, not copied here:
:func:`bound_fields` lists the data attributes of a pybind11 class (its ``property`` objects,
in the order the binding defines them), and every field list below is built from it, so a field
added to a bound struct is written, read and checked without editing this module. Where the
binding defines the fields is where a file lists them (the ``sha256`` digest and the loading do
not depend on that order). What stays written here is the file format's own history: the
``kind`` names of the trajectories (the bound class names), the ``preset`` key of a vehicle
table, the order of the first sections, and the keys a complete file written before they
existed may omit (``OPTIONAL_*``).
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from . import _core

__all__ = [
    "FORMAT_VERSION",
    "RESULT_FORMAT_VERSION",
    "bound_fields",
    "scenario_to_dict",
    "scenario_from_dict",
    "save_scenario",
    "load_scenario",
    "save_result",
    "load_result",
]

FORMAT_VERSION = 1
"""Version of the scenario file format written by :func:`save_scenario`."""
RESULT_FORMAT_VERSION = 1
"""Version of the result file format written by :func:`save_result` (``Result.save``)."""


# --------------------------------------------------------------------------------------------
# The schema, read from the bound types
# --------------------------------------------------------------------------------------------


def bound_fields(obj: Any) -> tuple[str, ...]:
    """The public data attributes of a bound class or object, in the binding's order.

    These are the ``property`` objects pybind11 makes for ``def_readwrite`` / ``def_property``
    (bases first); methods, enums' ``name``/``value`` and private names are not fields.
    """
    cls = obj if isinstance(obj, type) else type(obj)
    names: list[str] = []
    for klass in reversed(cls.__mro__):
        for name, value in vars(klass).items():
            if isinstance(value, property) and not name.startswith("_") and name not in names:
                names.append(name)
    return tuple(names)


def _is_enum(value: Any) -> bool:
    return hasattr(type(value), "__members__")


def _is_struct(value: Any) -> bool:
    return (
        not _is_enum(value)
        and type(value).__module__.startswith("auvfunnel")
        and bool(bound_fields(value))
    )


_LIST_OF = re.compile(r"->\s*list\[auvfunnel\._core\.(\w+)\]")


def _list_element(cls: type, name: str) -> type | None:
    """The bound struct a list field holds (``vehicle.thrusters``: ThrusterParameters), read
    from the getter's signature; None for any other field."""
    getter = getattr(vars(cls).get(name), "fget", None)
    match = _LIST_OF.search(getattr(getter, "__doc__", None) or "")
    return getattr(_core, match.group(1), None) if match else None


def _trajectory_types() -> dict[str, type]:
    suffix = "Trajectory"
    return {
        name[: -len(suffix)].lower(): value
        for name, value in vars(_core).items()
        if name.endswith(suffix) and isinstance(value, type) and name != suffix
    }


_DEFAULT = _core.Scenario()

SECTIONS: tuple[str, ...] = tuple(
    n for n in bound_fields(_core.Scenario) if _is_struct(getattr(_DEFAULT, n))
)
"""The tables of a scenario file (the struct-valued attributes of :class:`Scenario`)."""
TOP_FIELDS: list[str] = [n for n in bound_fields(_core.Scenario) if n not in SECTIONS]
"""The top-level keys of a scenario file (besides ``format_version`` and the tables)."""
_VEHICLE_LISTS = {
    n: t
    for n in bound_fields(_core.VehicleParameters)
    if (t := _list_element(_core.VehicleParameters, n)) is not None
}
VEHICLE_FIELDS: list[str] = [
    n for n in bound_fields(_core.VehicleParameters) if n not in _VEHICLE_LISTS
]
"""The plain keys of the ``[vehicle]`` table (its thrusters are ``[[vehicle.thrusters]]``)."""
THRUSTER_FIELDS: list[str] = list(bound_fields(_core.ThrusterParameters))
"""The keys of a ``[[vehicle.thrusters]]`` table."""
ALLOCATION_FIELDS: list[str] = list(bound_fields(_DEFAULT.allocation))
"""The keys of the ``[allocation]`` table."""
ENVIRONMENT_FIELDS: list[str] = list(bound_fields(_DEFAULT.environment))
"""The keys of the ``[environment]`` table."""
WEIGHT_FIELDS: list[str] = list(bound_fields(_DEFAULT.weights))
"""The keys of the ``[weights]`` table."""
MONITOR_FIELDS: list[str] = list(bound_fields(_DEFAULT.monitors))
"""The keys of the ``[monitors]`` table."""
GAIN_GROUPS: dict[str, list[str]] = {
    group: list(bound_fields(getattr(_DEFAULT.gains, group)))
    for group in bound_fields(_DEFAULT.gains)
}
"""The ``[gains.<group>]`` tables and their keys."""
TRAJECTORY_TYPES: dict[str, type] = _trajectory_types()
"""Trajectory ``kind`` -> bound class (``"helix"``: HelixTrajectory, ...)."""
TRAJECTORY_FIELDS: dict[str, list[str]] = {
    kind: list(bound_fields(cls)) for kind, cls in TRAJECTORY_TYPES.items()
}
"""Trajectory ``kind`` -> the keys of its ``[trajectory]`` table (besides ``kind``)."""

#: The order of the first tables in a file (the others follow in the binding's order): kept so
#: that a file's bytes do not depend on where the binding defines ``allocation``.
_FILE_ORDER = ("vehicle", "allocation")
OPTIONAL_FIELDS = ("control_period", "measurement_delay", "measure_velocity", "allocation")
"""Keys added to format version 1 later: a complete file written before them may omit them
(their defaults, the continuous loop, are what such a file meant)."""
OPTIONAL_VEHICLE_FIELDS = ("thrusters",)
"""Vehicle keys added later (the default, no thrusters, is what an older file meant)."""
OPTIONAL_GAIN_FIELDS = (
    "critic.firing_error_only",
    "nfrlc.critic_in_reinforcement",
    "nfrlc.critic_in_control",
    "nfrlc.h_term",
    "nfrlc.input_scale",
    "nfrlc.tau_prev_applied",
)
"""Gain fields added to format version 1 later (the ablation switches of docs/chatter.md): a
complete file written before them may omit them (their defaults, the paper's law, are what such
a file meant)."""
OPTIONAL_SENSOR_FIELDS = ("imu.interval_average",)
"""Sensor fields added later: a complete file written before them may omit them (the default,
point samples, is what such a file meant)."""
OPTIONAL_FILTER_FIELDS = ("initial_heading_bias_std",)
"""Navigation filter fields added later: a complete file written before them may omit them (the
default, a known heading offset of 0, is what such a file meant)."""
_OPTIONAL = {
    *OPTIONAL_FIELDS,
    *(f"sensors.{n}" for n in OPTIONAL_SENSOR_FIELDS),
    *(f"filter.{n}" for n in OPTIONAL_FILTER_FIELDS),
    *(f"vehicle.{n}" for n in OPTIONAL_VEHICLE_FIELDS),
    *(f"gains.{n}" for n in OPTIONAL_GAIN_FIELDS),
}


def _section_order() -> list[str]:
    return [*_FILE_ORDER, *(n for n in SECTIONS if n not in _FILE_ORDER)]


#: The order in which :func:`scenario_from_dict` reads the tables (which error a file with
#: several bad values reports first); tables the binding gains later follow, the trajectory
#: comes last.
_READ_ORDER = ("allocation", "vehicle", "environment", "weights", "monitors", "gains")


def _read_order() -> list[str]:
    rest = [n for n in SECTIONS if n not in _READ_ORDER and n != "trajectory"]
    return [n for n in (*_READ_ORDER, *rest) if n in SECTIONS]


# --------------------------------------------------------------------------------------------
# Scenario <-> dict
# --------------------------------------------------------------------------------------------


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


def _struct_to_dict(obj: Any) -> dict[str, Any]:
    """Every field of a bound struct: enums by name, structs and lists of them as tables."""
    out: dict[str, Any] = {}
    for name in bound_fields(obj):
        value = getattr(obj, name)
        if _is_enum(value):
            out[name] = value.name
        elif _is_struct(value):
            out[name] = _struct_to_dict(value)
        elif _list_element(type(obj), name) is not None:
            out[name] = [_struct_to_dict(item) for item in value]
        else:
            out[name] = _plain(value)
    return out


def _trajectory_to_dict(trajectory: Any) -> dict[str, Any]:
    kind = next((k for k, t in TRAJECTORY_TYPES.items() if isinstance(trajectory, t)), None)
    if kind is None:
        raise TypeError(f"trajectory: unsupported type {type(trajectory).__name__}")
    return {"kind": kind, **_struct_to_dict(trajectory)}


def scenario_to_dict(scenario: _core.Scenario) -> dict[str, Any]:
    """The scenario as a nested dict of plain numbers and lists (round-trips exactly)."""
    out: dict[str, Any] = {"format_version": FORMAT_VERSION}
    for name in TOP_FIELDS:
        value = getattr(scenario, name)
        out[name] = value.name if _is_enum(value) else _plain(value)
    for section in _section_order():
        value = getattr(scenario, section)
        if section == "trajectory":
            out[section] = _trajectory_to_dict(value)
        else:
            out[section] = _struct_to_dict(value)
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
    current = getattr(target, name, None)
    if _is_enum(current):
        members = type(current).__members__
        if not isinstance(value, str) or value not in members:
            raise ValueError(f"{key}: expected one of {', '.join(members)}, got {value!r}")
        setattr(target, name, members[value])
        return
    if isinstance(current, str):
        if not isinstance(value, str):
            raise ValueError(f"{key}: expected a string, got {value!r}")
        setattr(target, name, value)
        return
    _check_kind(key, value, isinstance(current, bool))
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


def _struct_from_dict(cls: type, data: Any, where: str) -> Any:
    """A new bound struct ``cls`` from a table (every field optional, checked by name)."""
    target = cls()
    for name, value in _check_keys(data, list(bound_fields(cls)), where).items():
        _assign(target, f"{where}.{name}", name, value)
    return target


def _set_fields(target: Any, data: dict[str, Any], where: str) -> None:
    """Set the plain (or enum, or nested struct) fields of a bound struct from a table."""
    for name, value in data.items():
        current = getattr(target, name)
        if _is_struct(current):
            fields = list(bound_fields(current))
            _set_fields(current, _check_keys(value, fields, f"{where}.{name}"), f"{where}.{name}")
            setattr(target, name, current)
        else:
            _assign(target, f"{where}.{name}", name, value)


def _missing(expected: dict, data: dict, prefix: str = "") -> list[str]:
    """Keys of the complete dict ``expected`` that ``data`` lacks (dotted paths)."""
    missing = []
    for key, value in expected.items():
        path = f"{prefix}{key}"
        if key not in data:
            if path not in _OPTIONAL:
                missing.append(path)
        elif path == "trajectory" and isinstance(data[key], dict):
            kind = data[key].get("kind")
            names = ["kind", *TRAJECTORY_FIELDS.get(kind, [])]
            missing += [f"trajectory.{n}" for n in names if n not in data[key]]
        elif isinstance(value, dict):
            if isinstance(data[key], dict):
                missing += _missing(value, data[key], f"{path}.")
            elif prefix:  # a group of a table that is not a table (gains.nfrlc = 1)
                missing.append(path)
    return missing


def _missing_keys(data: dict[str, Any]) -> list[str]:
    """Keys of a complete scenario dict that ``data`` lacks (dotted paths)."""
    return _missing(scenario_to_dict(_core.Scenario()), data)


def scenario_from_dict(
    data: dict[str, Any], base: _core.Scenario | None = None, partial: bool = True
) -> _core.Scenario:
    """Build a :class:`Scenario` from a dict of :func:`scenario_to_dict`'s shape.

    With ``partial=True`` keys may be omitted (the value of ``base``, default Scenario 1, is
    kept); with ``partial=False`` every key must be present (what :func:`save_scenario` writes).
    Unknown keys, missing keys and bad values raise ``ValueError`` naming the key. The result is
    validated.
    """
    _check_keys(data, ["format_version", *TOP_FIELDS, *SECTIONS], "")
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
        _check_keys(
            data.get("vehicle", {}), ["preset", *VEHICLE_FIELDS, *_VEHICLE_LISTS], "vehicle"
        )
    )
    if "preset" in vehicle_data:
        from .scenarios import vehicle_preset

        preset = vehicle_data.pop("preset")
        try:
            scenario.vehicle = vehicle_preset(preset)
        except ValueError as error:
            raise ValueError(f"vehicle.preset: {error}") from None
    for name, cls in _VEHICLE_LISTS.items():
        if name not in vehicle_data:
            continue
        items = vehicle_data.pop(name)
        if not isinstance(items, (list, tuple)):
            raise ValueError(
                f"vehicle.{name}: expected a list of tables, got {type(items).__name__}"
            )
        vehicle = scenario.vehicle
        setattr(
            vehicle,
            name,
            [_struct_from_dict(cls, t, f"vehicle.{name}[{i}]") for i, t in enumerate(items)],
        )
        scenario.vehicle = vehicle
    # the other tables in the order format version 1 always read them, the trajectory last
    for section in _read_order():
        values = vehicle_data if section == "vehicle" else data.get(section, {})
        target = getattr(scenario, section)
        allowed = VEHICLE_FIELDS if section == "vehicle" else list(bound_fields(target))
        values = _check_keys(values, allowed, section)
        if values:
            _set_fields(target, values, section)
            setattr(scenario, section, target)
    if "trajectory" in data:
        scenario.trajectory = _trajectory_from_dict(data["trajectory"])
    scenario.validate()
    return scenario


def _trajectory_from_dict(data: Any) -> Any:
    spec = dict(
        _check_keys(
            data,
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
    if kind == "table":  # built from its samples (no default table)
        for name in ("times", "poses"):
            if name in spec:
                _check_kind(f"trajectory.{name}", spec[name], False)
        try:
            return _core.TableTrajectory(spec["times"], spec["poses"])
        except KeyError as missing:
            raise ValueError(f"trajectory.{missing.args[0]}: required for a table") from None
        except ValueError as error:
            raise ValueError(f"trajectory.{error}") from None
    trajectory = TRAJECTORY_TYPES[kind]()
    for name, value in spec.items():
        _assign(trajectory, f"trajectory.{name}", name, value)
    return trajectory


# --------------------------------------------------------------------------------------------
# TOML scenario files
# --------------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------------
# Result files (.npz)
# --------------------------------------------------------------------------------------------


def save_result(result: Any, path: Any) -> None:
    """Write a :class:`~auvfunnel.Result` to a ``.npz`` file atomically (temp file + rename),
    with a format version, the scenario and the status; :func:`load_result` reads it back."""
    import io
    import json

    from .simulation import SIGNALS, THRUSTER_SIGNALS

    meta = {
        "format_version": RESULT_FORMAT_VERSION,
        "controller": result.controller,
        "status": {
            "status": result.status_name,
            "time": result.status.time,
            "axis": result.status.axis,
            "value": result.status.value,
            "message": result.status.message,
        },
        "first_breach_time": result.first_breach_time,
        "wall_time": result.wall_time,
        "mode": result.mode,
        "control_period": result.control_period,
        "scenario": scenario_to_dict(result.scenario),
    }
    arrays = {name: getattr(result, name) for name in SIGNALS}
    if result.has_thrusters:
        arrays.update({name: getattr(result, name) for name in THRUSTER_SIGNALS})
    arrays.update(t_weights=result.t_weights, W=result.W, V=result.V, min_margin=result.min_margin)
    # sensors and the navigation filter (docs/spec.md §14-15): flat keys sensor__<name>__<part>
    # and navigation__<name>
    meta["navigation"] = result.navigation
    meta["first_breach_time_estimated"] = result.first_breach_time_estimated
    for name, samples in result.sensors.items():
        for part in samples._fields:
            arrays[f"sensor__{name}__{part}"] = getattr(samples, part)
    if result.navigation == "filter":
        from .simulation import NAVIGATION_SIGNALS

        for name in NAVIGATION_SIGNALS:
            arrays[f"navigation__{name}"] = getattr(result, name)
        arrays["navigation__min_margin_estimated"] = result.min_margin_estimated
        log = result.navigation_log
        arrays["navigation__initial_state"] = log["initial_state"]
        for sensor, table in log["innovations"].items():
            for part, values in table.items():
                arrays[f"innovation__{sensor}__{part}"] = values
        meta["rejected"] = {k: int(v) for k, v in log["rejected"].items()}
        meta["nees_degrees_of_freedom"] = int(log.get("nees_degrees_of_freedom", 15))
    buffer = io.BytesIO()
    np.savez_compressed(buffer, meta=np.array(json.dumps(meta)), **arrays)
    _atomic_write_bytes(path, buffer.getvalue())


def load_result(path: Any) -> Any:
    """Read a result written by :func:`save_result` (``Result.save``); a truncated, corrupted
    or foreign file raises ``ValueError`` saying so."""
    import json

    from .simulation import SIGNALS, Result

    def broken(why: str) -> ValueError:
        return ValueError(f"{path}: not a readable auvfunnel result file ({why})")

    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            arrays = {name: np.array(data[name]) for name in data.files if name != "meta"}
    except FileNotFoundError:
        raise
    except Exception as error:  # a damaged archive fails in many ways (zlib, zipfile, numpy)
        raise broken(f"truncated or corrupted? {type(error).__name__}: {error}") from None
    if not isinstance(meta, dict):
        raise broken("its metadata is not a table")
    if meta.get("format_version") != RESULT_FORMAT_VERSION:
        raise ValueError(
            f"{path}: result format_version {meta.get('format_version')!r}, this auvfunnel "
            f"reads {RESULT_FORMAT_VERSION}"
        )
    try:
        info = meta["status"]
        status = _core.StatusInfo()
        status.status = _core.Status.__members__[info["status"]]
        status.time = float(info["time"])
        status.axis = int(info["axis"])
        status.value = float(info["value"])
        status.message = str(info["message"])
        controller = meta["controller"]
        if not isinstance(controller, str) or not controller:
            raise ValueError(f"controller: expected a name, got {controller!r}")
        mode = str(meta.get("mode", "continuous"))
        if mode not in ("continuous", "digital"):
            raise ValueError(f"mode: expected 'continuous' or 'digital', got {mode!r}")
        control_period = float(meta.get("control_period", 0.0))
        first_breach_time = float(meta["first_breach_time"])
        wall_time = float(meta["wall_time"])
        scenario = scenario_from_dict(meta["scenario"], partial=False)
    except (KeyError, TypeError, AttributeError, ValueError) as error:
        raise broken(f"bad metadata: {type(error).__name__}: {error}") from None
    missing = [n for n in (*SIGNALS, "t_weights", "W", "V", "min_margin") if n not in arrays]
    if missing:
        raise broken(f"it lacks the arrays {missing}")
    rows = len(arrays["t"])
    for name in SIGNALS:
        if arrays[name].dtype.kind != "f" or arrays[name].shape[:1] != (rows,):
            raise broken(
                f"array {name!r} has dtype {arrays[name].dtype} and shape {arrays[name].shape}"
            )
    navigation = _navigation_from_file(meta, arrays, broken)
    return Result(
        controller=controller,
        status=status,
        scenario=scenario,
        first_breach_time=first_breach_time,
        wall_time=wall_time,
        mode=mode,
        control_period=control_period,
        **navigation,
        **arrays,
    )


def _navigation_from_file(meta: dict, arrays: dict, broken: Any) -> dict[str, Any]:
    """Takes the sensor and navigation arrays of a result file out of ``arrays`` (as Result
    fields)."""
    from .simulation import SensorSamples

    out: dict[str, Any] = {"navigation": str(meta.get("navigation", "truth"))}
    if out["navigation"] not in ("truth", "filter"):
        raise broken(f"navigation: expected 'truth' or 'filter', got {out['navigation']!r}")
    sensors: dict[str, dict[str, np.ndarray]] = {}
    innovations: dict[str, dict[str, np.ndarray]] = {}
    for key in [k for k in arrays if "__" in k]:
        value = arrays.pop(key)
        kind, *rest = key.split("__")
        if kind == "sensor" and len(rest) == 2:
            sensors.setdefault(rest[0], {})[rest[1]] = value
        elif kind == "innovation" and len(rest) == 2:
            innovations.setdefault(rest[0], {})[rest[1]] = value
        elif kind == "navigation" and len(rest) == 1:
            out[rest[0]] = value
        else:
            raise broken(f"an unknown array {key!r}")
    try:
        out["sensors"] = {
            name: SensorSamples(**{part: parts[part] for part in SensorSamples._fields})
            for name, parts in sensors.items()
        }
    except KeyError as error:
        raise broken(f"a sensor's samples lack {error}") from None
    if out["navigation"] == "filter":
        if "initial_state" not in out:
            raise broken("a filter run without the filter's initial state")
        out["navigation_log"] = {
            "initial_state": out.pop("initial_state"),
            "innovations": innovations,
            "rejected": dict(meta.get("rejected", {})),
            # files written before the heading offset was a state (15 error states): 15
            "nees_degrees_of_freedom": int(meta.get("nees_degrees_of_freedom", 15)),
        }
        out["first_breach_time_estimated"] = float(meta.get("first_breach_time_estimated", -1.0))
    return out


# The file methods of the bound Scenario (to_dict, from_dict, to_toml, from_toml) call these: the
# package registers them with the core, which imports nothing of the package itself.
_core._register_scenario_files(
    {
        "scenario_to_dict": scenario_to_dict,
        "scenario_from_dict": scenario_from_dict,
        "save_scenario": save_scenario,
        "load_scenario": load_scenario,
    }
)
