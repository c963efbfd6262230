"""FMI 2.0 co-simulation: auvfunnel's vehicle and closed loop as FMUs, and controller FMUs that fly
auvfunnel vehicles (docs/fmi.md).

* :func:`export_fmu` packs an FMI 2.0 co-simulation unit from a scenario: ``"plant"`` (the 6-DOF
  vehicle of docs/spec.md §1 with its thrusters: inputs tau or thruster forces, outputs pose,
  body velocity, applied wrench), ``"loop"`` (the library's digital loop, docs/digital.md, with a
  built-in law: pose, desired pose, tau, funnel, margins of docs/spec.md §6, status) or
  ``"controller"`` (a built-in law alone: inputs pose and velocity, output tau). The unit is the
  C++ library compiled once with the wheel (``auvfunnel/fmu/binaries/linux64/auvfunnel_fmu.so``,
  no Python at run time); the scenario travels as its resource ``resources/scenario.txt`` (a flat
  ``name = value`` text that the unit reads into the C++ ``Scenario``), its numeric fields as
  FMU parameters.
* :class:`FmuController` flies any auvfunnel vehicle from a controller FMU (fmpy, the ``fmi``
  extra): an :class:`auvfunnel.Controller` whose ``update`` sets the FMU's pose (and velocity)
  inputs, takes one step of the control period and returns its ``tau``.
* :func:`add_cli` adds the ``auvfunnel export-fmu`` subcommand to an argparse parser.
"""

from __future__ import annotations

import argparse
import ctypes
import hashlib
import os
import tempfile
import uuid
import zipfile
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

import numpy as np

from . import _core
from .controllers import Controller

__all__ = [
    "export_fmu",
    "FmuController",
    "fmu_binary",
    "FMU_KINDS",
    "MODEL_IDENTIFIER",
    "add_cli",
]

FMU_KINDS = ("plant", "loop", "controller")
"""What :func:`export_fmu` packs: the vehicle, the closed loop, or a built-in law alone."""
MODEL_IDENTIFIER = "auvfunnel_fmu"
"""The FMUs' model identifier (the name of their shared library)."""
_PARAMETER_BASE = 1000  # value references of the parameters start here; the I/O below
_NO_PARAMETER = {
    "format_version",
    "record_every",
    "allocation.max_iterations",
    "environment.seed",
    "trajectory.times",
    "trajectory.poses",
    "gains.nfrlc.input_scale",
}
_AXES = ("x", "y", "z", "phi", "theta", "psi")
_VELOCITY_AXES = ("u", "v", "w", "p", "q", "r")

# Units of the FMUs (modelDescription UnitDefinitions): name -> SI base-unit exponents.
_UNITS: dict[str, dict[str, int]] = {
    "m": {"m": 1},
    "rad": {"rad": 1},
    "s": {"s": 1},
    "m/s": {"m": 1, "s": -1},
    "rad/s": {"rad": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "N.s/m": {"kg": 1, "s": -1},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
}
_POSE = ("m",) * 3 + ("rad",) * 3
_RATE = ("m/s",) * 3 + ("rad/s",) * 3
_WRENCH = ("N",) * 3 + ("N.m",) * 3
_AXIS_UNITS: dict[str, tuple[str, ...]] = {
    "q0": _POSE,
    "nu0": _RATE,
    "gains.funnel.eta_0": _POSE,
    "gains.funnel.eta_inf": _POSE,
    "trajectory.pose": _POSE,
    "trajectory.offset": _POSE,
    "trajectory.amplitude": _POSE,
    "environment.measurement_noise_std": _POSE,
    "vehicle.tau_max": _WRENCH,
    "environment.disturbance_amplitude": _WRENCH,
    "gains.pd.pd_kp": ("N/m",) * 3 + ("N.m/rad",) * 3,
    "gains.pd.pd_kd": ("N.s/m",) * 3 + ("N.m.s/rad",) * 3,
}
_FIELD_UNITS: dict[str, str] = {
    "duration": "s",
    "dt": "s",
    "control_period": "s",
    "measurement_delay": "s",
    "vehicle.weight": "N",
    "vehicle.buoyancy": "N",
    "vehicle.center_of_gravity": "m",
    "vehicle.center_of_buoyancy": "m",
    "environment.current_mean": "m/s",
    "environment.current_std": "m/s",
    "environment.current_time_constant": "s",
    "environment.seabed_depth": "m",
    "environment.disturbance_frequency": "rad/s",
    "environment.disturbance_phase": "rad",
    "trajectory.radius": "m",
    "trajectory.center": "m",
    "trajectory.angular_rate": "rad/s",
    "trajectory.yaw_rate": "rad/s",
    "trajectory.climb_rate": "m/s",
    "trajectory.yaw_0": "rad",
    "trajectory.roll": "rad",
    "trajectory.pitch": "rad",
    "trajectory.frequency": "rad/s",
    "trajectory.phase": "rad",
}
_THRUSTER_UNITS = {
    "position": "m",
    "max_forward": "N",
    "max_reverse": "N",
    "time_constant": "s",
}
_DESCRIPTIONS = {
    "q0": "initial pose q(0) (docs/spec.md §2)",
    "nu0": "initial body velocity nu(0)",
    "duration": "run length used when the importer gives no stop time",
    "dt": "RK4 step h of the plant (docs/spec.md §3)",
    "control_period": "control period T_c of the digital loop; the unit's default communication step (docs/digital.md)",
    "measurement_delay": "age of the measurement the law reads (docs/digital.md)",
    "vehicle.inertia": "M = M_RB + M_A (docs/spec.md §1.1)",
    "vehicle.linear_damping": "linear damping D",
    "vehicle.quadratic_drag": "quadratic drag c of u_d(nu)",
    "vehicle.weight": "weight W",
    "vehicle.buoyancy": "buoyancy B",
    "vehicle.tau_max": "actuator limits tau_max of (3)",
    "vehicle.saturation_ratio": "ratio r of (3)",
    "gains.funnel.eta_0": "funnel width at t = 0 (docs/spec.md §4)",
    "gains.funnel.eta_inf": "funnel width as t -> inf",
    "gains.funnel.a": "funnel decay rate",
    "gains.pd.pd_kp": "PD proportional gain",
    "gains.pd.pd_kd": "PD derivative gain",
    "environment.disturbance_amplitude": "amplitude of the disturbance delta(t) (docs/spec.md §1.2)",
}


def fmu_binary() -> Path:
    """The FMU's shared library built with the package (``auvfunnel/fmu/binaries/linux64``), or
    the file ``AUVFUNNEL_FMU_BINARY`` names. FileNotFoundError when it was not built (the wheel
    builds it where fmpy's FMI headers were found at build time)."""
    override = os.environ.get("AUVFUNNEL_FMU_BINARY")
    inside = Path("fmu") / "binaries" / "linux64" / f"{MODEL_IDENTIFIER}.so"
    # the package's folder, or the extension's (an editable install keeps the built files there)
    candidates = (
        [Path(override)]
        if override
        else [Path(__file__).parent / inside, Path(_core.__file__).parent / inside]
    )
    path = next((c for c in candidates if c.is_file()), candidates[0])
    if not path.is_file():
        raise FileNotFoundError(
            f"the FMU binary {path} is missing: the package was built without fmpy's FMI 2.0 "
            "headers (pip install fmpy, then reinstall auvfunnel), or on a platform other than "
            "linux64"
        )
    return path


# --------------------------------------------------------------------------------------------
# The scenario resource
# --------------------------------------------------------------------------------------------


def _resolve_scenario(scenario: Any) -> _core.Scenario:
    from .scenarios import VEHICLE_SCENARIOS, load_scenario, paper_scenario, vehicle_scenario

    if isinstance(scenario, _core.Scenario):
        return scenario.copy() if hasattr(scenario, "copy") else scenario
    name = os.fspath(scenario)
    if name in ("paper1", "paper2", "1", "2"):
        return paper_scenario(int(name[-1]))
    if name in VEHICLE_SCENARIOS:
        return vehicle_scenario(name)
    if os.path.exists(name):
        return load_scenario(name)
    raise ValueError(
        f"scenario {name!r} is neither a Scenario, paper1, paper2, "
        f"{', '.join(VEHICLE_SCENARIOS)} nor an existing TOML file"
    )


def _flatten(value: Any, prefix: str, out: list[tuple[str, Any]]) -> None:
    if isinstance(value, dict):
        for key, item in value.items():
            _flatten(item, f"{prefix}{key}.", out)
    elif isinstance(value, list) and value and isinstance(value[0], dict):
        for index, item in enumerate(value):
            _flatten(item, f"{prefix}{index}.", out)
    else:
        out.append((prefix[:-1], value))


def _tokens(key: str, value: Any) -> list[str]:
    if isinstance(value, bool):
        return ["true" if value else "false"]
    if isinstance(value, str):
        if not value or any(c.isspace() for c in value):
            raise ValueError(f"{key}: the FMU resource takes words without spaces, got {value!r}")
        return [value]
    if isinstance(value, int):
        return [str(value)]
    if isinstance(value, float):
        return [repr(value)]
    if isinstance(value, (list, tuple)):
        return [t for item in value for t in _tokens(key, item)]
    raise TypeError(f"{key}: cannot write {type(value).__name__} into the FMU resource")


def _scenario_entries(scenario: _core.Scenario) -> list[tuple[str, Any]]:
    """The scenario's fields the unit reads, flat (``vehicle.inertia``, ...), checked."""
    from .files import scenario_to_dict

    data = scenario_to_dict(scenario)
    entries: list[tuple[str, Any]] = []
    data.pop("weights", None)  # the weight record is not part of an FMU
    _flatten(data, "", entries)
    return entries


def _parameter_name(key: str, index: int, size: int, value: list) -> str:
    name = key
    parts = key.split(".")
    if len(parts) > 3 and parts[0] == "vehicle" and parts[1] == "thrusters":
        name = f"vehicle.thrusters[{int(parts[2]) + 1}].{'.'.join(parts[3:])}"
    if size == 1 and not isinstance(value, list):
        return name
    if size == 36 and key in ("vehicle.inertia", "vehicle.linear_damping"):
        return f"{name}[{index // 6 + 1},{index % 6 + 1}]"
    return f"{name}[{index + 1}]"


def _parameter_unit(key: str, index: int) -> str | None:
    if key in _AXIS_UNITS:
        return _AXIS_UNITS[key][index]
    if key in _FIELD_UNITS:
        return _FIELD_UNITS[key]
    if key.startswith("vehicle.thrusters."):
        return _THRUSTER_UNITS.get(key.rsplit(".", 1)[-1])
    return None


# --------------------------------------------------------------------------------------------
# Variables
# --------------------------------------------------------------------------------------------


class _Variable:
    def __init__(
        self,
        name: str,
        vr: int,
        causality: str,
        signal: str,
        index: int,
        *,
        integer: bool = False,
        unit: str | None = None,
        description: str = "",
        start: float | None = None,
        variability: str = "continuous",
    ) -> None:
        self.name, self.vr, self.causality, self.signal, self.index = (
            name,
            vr,
            causality,
            signal,
            index,
        )
        self.integer, self.unit, self.description = integer, unit, description
        self.start, self.variability = start, variability


_SIGNALS = {
    # signal: (description, units per element or one unit, per-axis names)
    "q": ("pose q = (x, y, z, phi, theta, psi) (docs/spec.md §1.1)", _POSE, _AXES),
    "nu": ("body velocity nu = (u, v, w, p, q, r)", _RATE, _VELOCITY_AXES),
    "q_d": ("desired pose q_d(t) (docs/spec.md §2)", _POSE, _AXES),
    "e": ("tracking error e = q - q_d", _POSE, _AXES),
    "tau": (
        "commanded tau, held over the last communication step (0 at the start)",
        _WRENCH,
        _AXES,
    ),
    "tau_applied": ("applied wrench tau_s (Eq. 3, or B f with thrusters)", _WRENCH, _AXES),
    "eta_lower": ("lower funnel bound eta_l(t) (docs/spec.md §4)", _POSE, _AXES),
    "eta_upper": ("upper funnel bound eta_u(t)", _POSE, _AXES),
    "margin": (
        "normalised funnel margin min(eta_u - e, e - eta_l)/(eta_u - eta_l) now (docs/spec.md §6)",
        None,
        _AXES,
    ),
    "min_margin": ("minimum normalised funnel margin so far (docs/spec.md §6)", None, _AXES),
    "q_estimate": (
        "the navigation filter's pose estimate, what the law reads (docs/spec.md §15)",
        _POSE,
        _AXES,
    ),
    "min_margin_estimated": (
        "minimum normalised margin of the estimated error so far",
        None,
        _AXES,
    ),
}


def _vector(
    variables: list,
    signal: str,
    causality: str,
    *,
    what: str | None = None,
    start: float | None = None,
    variability: str = "continuous",
) -> None:
    description, units, axes = _SIGNALS[signal]
    for i in range(6):
        variables.append(
            _Variable(
                f"{signal}[{i + 1}]",
                len(variables),
                causality,
                signal,
                i,
                unit=units[i] if units else None,
                description=f"{what or description}; axis {axes[i]}",
                start=start,
                variability=variability,
            )
        )


# each sensor's sample (docs/spec.md §14): its elements, their units and what they are
_SENSOR_OUTPUTS = {
    "imu": (
        ["rad/s"] * 3 + ["m/s2"] * 3,
        ["gyro x", "gyro y", "gyro z", "specific force x", "specific force y", "specific force z"],
    ),
    "ahrs": (["rad"] * 3, ["roll", "pitch", "heading"]),
    "dvl": (["m/s"] * 3, ["velocity x", "velocity y", "velocity z"]),
    "depth": (["m"], ["depth"]),
    "usbl": (["m"] * 3, ["north", "east", "down"]),
}


def _sensor_variables(scenario: _core.Scenario, first: int) -> list[_Variable]:
    """The outputs of each sensor that is on: its latest sample delivered by now (values,
    validity flag, validity time), as the loop sees it (docs/spec.md §14)."""
    out: list[_Variable] = []
    for name, (units, labels) in _SENSOR_OUTPUTS.items():
        if not getattr(scenario.sensors, name).rate > 0.0:
            continue
        signal = f"sensor.{name}"
        for i, (unit, label) in enumerate(zip(units, labels)):
            out.append(
                _Variable(
                    f"sensor_{name}[{i + 1}]",
                    first + len(out),
                    "output",
                    signal,
                    i,
                    unit=unit,
                    variability="discrete",
                    description=f"{name}: {label} of its latest sample delivered by now",
                )
            )
        for suffix, integer, unit, description in (
            ("valid", True, None, "1 when that sample is valid, 0 otherwise (or none yet)"),
            ("time", False, "s", "the validity time of that sample (-1 before the first)"),
        ):
            out.append(
                _Variable(
                    f"sensor_{name}_{suffix}",
                    first + len(out),
                    "output",
                    f"{signal}.{suffix}",
                    0,
                    integer=integer,
                    unit=unit,
                    variability="discrete",
                    description=f"{name}: {description}",
                )
            )
    return out


def _io_variables(what: str, scenario: _core.Scenario, inputs: str) -> list[_Variable]:
    v: list[_Variable] = []
    thrusters = len(scenario.vehicle.thrusters)
    if what == "plant":
        if inputs == "thrusters":
            for i in range(thrusters):
                v.append(
                    _Variable(
                        f"thrust_demand[{i + 1}]",
                        len(v),
                        "input",
                        "thrust_demand",
                        i,
                        unit="N",
                        start=0.0,
                        description=f"demanded force of thruster {i + 1}, held over each step "
                        "(clipped to its limits)",
                    )
                )
        else:
            _vector(
                v,
                "tau",
                "input",
                start=0.0,
                what="commanded tau (body frame), held over each communication step and "
                "saturated by (3) or allocated to the thrusters",
            )
        _vector(v, "q", "output")
        _vector(v, "nu", "output")
        _vector(v, "tau_applied", "output")
    elif what == "loop":
        for signal in (
            "q",
            "nu",
            "q_d",
            "e",
            "tau",
            "tau_applied",
            "eta_lower",
            "eta_upper",
            "margin",
            "min_margin",
        ):
            _vector(v, signal, "output")
        v.append(
            _Variable(
                "status",
                len(v),
                "output",
                "status",
                0,
                integer=True,
                variability="discrete",
                description="run status: 0 running, 1 finished, 2 funnel_breach, "
                "3 diverged, 4 singular_attitude, 5 controller_error, 6 navigation_failed",
            )
        )
        v.append(
            _Variable(
                "first_breach_time",
                len(v),
                "output",
                "first_breach_time",
                0,
                unit="s",
                variability="discrete",
                description="first time an error left its funnel (-1: never)",
            )
        )
    else:
        _vector(
            v,
            "q",
            "input",
            start=0.0,
            what="measured pose q at the step's start (held over the step)",
        )
        _vector(
            v,
            "nu",
            "input",
            start=0.0,
            what="measured body velocity (read only where the scenario's measure_velocity is set)",
        )
        _vector(
            v,
            "tau",
            "output",
            variability="discrete",
            what="tau_k of the law for the measurement of the step's start",
        )
    if what in ("plant", "loop"):
        v += _sensor_variables(scenario, len(v))
    if what == "loop" and scenario.navigation == _core.Navigation.filter:
        _vector(v, "q_estimate", "output")
        _vector(v, "min_margin_estimated", "output")
    if thrusters and what in ("plant", "loop"):
        for i in range(thrusters):
            v.append(
                _Variable(
                    f"thrust[{i + 1}]",
                    len(v),
                    "output",
                    "thrust",
                    i,
                    unit="N",
                    description=f"delivered force of thruster {i + 1}",
                )
            )
    return v


def _parameters(entries: list[tuple[str, Any]]) -> list[_Variable]:
    out: list[_Variable] = []
    for key, value in entries:
        if key in _NO_PARAMETER or key.startswith("trajectory.kind"):
            continue
        values = value if isinstance(value, list) else [value]
        flat = list(np.asarray(values, dtype=object).ravel()) if values else []
        if not flat or not all(isinstance(x, float) and np.isfinite(x) for x in flat):
            continue  # (an infinite default, e.g. seabed_depth: only in the resource)
        if key.endswith(("force_curve", "numerator", "denominator")):
            continue
        for i, x in enumerate(flat):
            description = _DESCRIPTIONS.get(key, f"scenario field {key}")
            out.append(
                _Variable(
                    _parameter_name(key, i, len(flat), value),
                    _PARAMETER_BASE + len(out),
                    "parameter",
                    key,
                    i,
                    unit=_parameter_unit(key, i),
                    description=description,
                    start=x,
                    variability="fixed",
                )
            )
    return out


# --------------------------------------------------------------------------------------------
# The XML
# --------------------------------------------------------------------------------------------


def _real(x: float) -> str:
    return repr(float(x))


def _model_description(
    what: str,
    law: str | None,
    guid: str,
    variables: list[_Variable],
    scenario: _core.Scenario,
    name: str,
) -> str:
    description = {
        "plant": "auvfunnel 6-DOF AUV plant (docs/spec.md §1): inputs held over each step",
        "loop": f"auvfunnel digital closed loop with the built-in {law} (docs/digital.md)",
        "controller": f"auvfunnel built-in {law} as a sampled controller (docs/digital.md)",
    }[what]
    used = sorted({v.unit for v in variables if v.unit})
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        "<fmiModelDescription",
        '  fmiVersion="2.0"',
        f"  modelName={quoteattr(name)}",
        f'  guid="{guid}"',
        f"  description={quoteattr(description)}",
        '  generationTool="auvfunnel.fmi"',
        '  variableNamingConvention="structured"',
        '  numberOfEventIndicators="0">',
        "  <CoSimulation",
        f'    modelIdentifier="{MODEL_IDENTIFIER}"',
        '    needsExecutionTool="false"',
        f'    canHandleVariableCommunicationStepSize="{"false" if what == "controller" else "true"}"',
        '    canInterpolateInputs="false"',
        '    maxOutputDerivativeOrder="0"',
        '    canRunAsynchronuously="false"',
        '    canBeInstantiatedOnlyOncePerProcess="false"',
        '    canNotUseMemoryManagementFunctions="true"',
        '    canGetAndSetFMUstate="true"',
        '    canSerializeFMUstate="true"',
        '    providesDirectionalDerivative="false"/>',
        "  <UnitDefinitions>",
    ]
    for unit in used:
        exponents = " ".join(f'{k}="{e}"' for k, e in _UNITS[unit].items())
        lines.append(f'    <Unit name="{unit}"><BaseUnit {exponents}/></Unit>')
    lines += [
        "  </UnitDefinitions>",
        "  <LogCategories>",
        '    <Category name="logStatusError" description="errors: the library\'s message"/>',
        '    <Category name="logStatusDiscard" description="a run that ended (breach, divergence, singular attitude)"/>',
        "  </LogCategories>",
        f'  <DefaultExperiment startTime="0" stopTime="{_real(scenario.duration)}" '
        f'stepSize="{_real(scenario.control_period)}"/>',
        "  <ModelVariables>",
    ]
    for v in variables:
        attributes = [
            f"name={quoteattr(v.name)}",
            f'valueReference="{v.vr}"',
            f"description={quoteattr(v.description)}",
            f'causality="{v.causality}"',
            f'variability="{v.variability}"',
        ]
        if v.causality == "parameter":
            attributes.append('initial="exact"')
        element = "Integer" if v.integer else "Real"
        inner = []
        if v.unit:
            inner.append(f'unit="{v.unit}"')
        if v.start is not None:
            inner.append(f'start="{_real(v.start)}"')
        lines.append(f"    <ScalarVariable {' '.join(attributes)}>")
        lines.append(f"      <{element} {' '.join(inner)}/>")
        lines.append("    </ScalarVariable>")
    lines.append("  </ModelVariables>")
    lines.append("  <ModelStructure>")
    outputs = [i + 1 for i, v in enumerate(variables) if v.causality == "output"]
    lines.append("    <Outputs>")
    lines += [f'      <Unknown index="{i}" dependencies=""/>' for i in outputs]
    lines.append("    </Outputs>")
    lines.append("    <InitialUnknowns>")
    lines += [f'      <Unknown index="{i}"/>' for i in outputs]
    lines.append("    </InitialUnknowns>")
    lines.append("  </ModelStructure>")
    lines.append("</fmiModelDescription>")
    return "\n".join(lines) + "\n"


_OSP_GROUPS = {
    "q": "pose",
    "nu": "body_velocity",
    "q_d": "desired_pose",
    "e": "error",
    "tau": "tau",
    "tau_applied": "tau_applied",
    "eta_lower": "funnel_lower",
    "eta_upper": "funnel_upper",
    "margin": "funnel_margin",
    "min_margin": "funnel_min_margin",
    "thrust": "thrust",
    "thrust_demand": "thrust_demand",
}


def _osp_description(variables: list[_Variable]) -> str:
    """OSP-IS OspModelDescription: the units and the I/O grouped (Generic groups)."""
    used = sorted({v.unit for v in variables if v.unit})
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        '<OspModelDescription xmlns="https://opensimulationplatform.com/xsd/OspModelDescription"'
        ' version="1.0">',
        "  <UnitDefinitions>",
    ]
    for unit in used:
        exponents = " ".join(f'{k}="{e}"' for k, e in _UNITS[unit].items())
        lines.append(f'    <Unit name="{unit}"><BaseUnit {exponents}/></Unit>')
    lines += ["  </UnitDefinitions>", "  <VariableGroups>"]
    groups: dict[str, list[_Variable]] = {}
    for v in variables:
        if v.causality != "parameter" and v.signal in _OSP_GROUPS:
            groups.setdefault(f"{_OSP_GROUPS[v.signal]}_{v.causality}", []).append(v)
    for name, members in groups.items():
        lines.append(f'    <Generic name="{name}">')
        for v in members:
            unit = f' unit="{v.unit}"' if v.unit else ""
            lines.append(f'      <Variable ref="{v.name}"{unit}/>')
        lines.append("    </Generic>")
    lines += ["  </VariableGroups>", "</OspModelDescription>"]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------
# Export
# --------------------------------------------------------------------------------------------


def export_fmu(
    scenario: _core.Scenario | str | os.PathLike,
    what: str,
    out: str | os.PathLike,
    *,
    controller: str = "nfrlc",
    step: float | None = None,
    inputs: str = "tau",
) -> Path:
    """Write an FMI 2.0 co-simulation FMU of ``scenario`` to ``out`` (``NAME.fmu``) and return
    its path; an ``OspModelDescription.xml`` is packed inside and written beside it as
    ``NAME_OspModelDescription.xml`` (the OSP convention: the model name is ``NAME``).

    ``scenario``: a :class:`Scenario`, ``"paper1"``/``"paper2"``, a vehicle scenario name
    (``"bluerov2_heavy"``) or a TOML file. ``what``: ``"plant"`` (the vehicle of docs/spec.md §1
    with its thrusters; ``inputs="tau"`` or ``"thrusters"``), ``"loop"`` (the library's digital
    loop of docs/digital.md with the built-in ``controller``) or ``"controller"`` (the built-in
    ``controller`` alone, inputs ``q``/``nu``, output ``tau``). ``step``: the control period
    T_c, the unit's default communication step (default: the scenario's ``control_period``, or
    10 ms where it is 0); a whole multiple of the scenario's ``dt``. The loop and the controller
    are checked by building them here, so that an impossible setting fails now (ValueError with
    the library's message), not in the importer.
    """
    if what not in FMU_KINDS:
        raise ValueError(f"what: expected one of {', '.join(FMU_KINDS)}, got {what!r}")
    if inputs not in ("tau", "thrusters"):
        raise ValueError(f"inputs: expected 'tau' or 'thrusters', got {inputs!r}")
    binary = fmu_binary()
    scenario = _resolve_scenario(scenario)
    if step is None:
        step = scenario.control_period if scenario.control_period > 0 else 0.01
    if not (float(step) > 0.0):
        raise ValueError(f"step: must be > 0, got {step!r}")
    scenario.control_period = float(step)
    scenario.validate()
    law = None
    if what in ("loop", "controller"):
        law = _core.controller_name(_core.controller_from_name(controller))
        _core.ClosedLoop(scenario, _core.controller_from_name(law))  # refuses what cannot run
    elif inputs == "thrusters" and not len(scenario.vehicle.thrusters):
        raise ValueError("inputs: 'thrusters' needs a vehicle with thrusters (e.g. bluerov2_heavy)")
    entries = _scenario_entries(scenario)
    variables = _io_variables(what, scenario, inputs)
    variables += _parameters(entries)
    body = "".join(f"{key} = {' '.join(_tokens(key, value))}\n" for key, value in entries)
    variables_text = "# vr type causality signal index name\n" + "".join(
        f"{v.vr} {'integer' if v.integer else 'real'} {v.causality} {v.signal} {v.index} {v.name}\n"
        for v in variables
    )
    header = f"fmu.kind = {what}\n" + (f"fmu.controller = {law}\n" if law else "")
    header += f"fmu.inputs = {inputs}\n" if what == "plant" else ""
    digest = hashlib.sha256((header + body + variables_text).encode()).hexdigest()
    guid = "{" + str(uuid.UUID(digest[:32])) + "}"
    resource = f"# auvfunnel FMU scenario (auvfunnel.fmi), format 1\nfmu.guid = {guid}\n"
    resource += header + body
    out = Path(out)
    if out.suffix != ".fmu":
        raise ValueError(f"out: an FMU file ends in .fmu, got {str(out)!r}")
    # The model name is the file's stem: libcosim finds the OSP sidecar as
    # <modelName>_OspModelDescription.xml beside the FMU.
    model = _model_description(what, law, guid, variables, scenario, out.stem)
    osp = _osp_description(variables)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".part")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("modelDescription.xml", model)
        archive.write(binary, f"binaries/linux64/{MODEL_IDENTIFIER}.so")
        archive.writestr("resources/scenario.txt", resource)
        archive.writestr("resources/variables.txt", variables_text)
        archive.writestr("OspModelDescription.xml", osp)
    os.replace(tmp, out)
    out.with_name(f"{out.stem}_OspModelDescription.xml").write_text(osp)
    return out


# --------------------------------------------------------------------------------------------
# Import: a controller FMU as an auvfunnel controller
# --------------------------------------------------------------------------------------------


def _rebuild_fmu_controller(
    path: str, name: str | None, variables: dict[str, str], period: float | None
) -> FmuController:
    return FmuController(path, name=name, variables=variables, period=period)


class FmuController(Controller):
    """A controller FMU (FMI 2.0 co-simulation, any tool) flying an auvfunnel vehicle through
    the controller interface (docs/fmi.md; needs fmpy, the ``fmi`` extra).

    The FMU must have the Real inputs ``q[1]`` .. ``q[6]`` (the measured pose, m and rad), may
    have ``nu[1]`` .. ``nu[6]`` (the body velocity, set where the scenario measures it) and must
    have the Real outputs ``tau[1]`` .. ``tau[6]`` (N, N m, body frame); anything else is refused
    here with the list of what is missing, before any run. An FMU built elsewhere with other
    names maps them with ``variables`` (``{"q": "eta", "tau": "tau_cmd"}``: ``eta[1..6]``,
    ``tau_cmd[1..6]``). Its ``DefaultExperiment`` step is the control period (``period``
    where the FMU gives none): a run must use ``Scenario.control_period`` equal to it (checked
    at reset).
    Parameters named ``q0[1]`` .. ``q0[6]`` / ``nu0[...]``, where the FMU has them, are set from
    the scenario. At each sample t_k: the inputs are set to the measurement, the FMU takes one
    step from t_k of T_c, and its ``tau`` is tau_k (held over [t_k, t_k+1) by the loop). An FMU
    that returns fmi2Error or fmi2Discard ends the run with ``controller_error`` and the FMU's
    log messages.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        *,
        name: str | None = None,
        variables: dict[str, str] | None = None,
        period: float | None = None,
    ) -> None:
        super().__init__()
        try:
            from fmpy import extract, read_model_description
        except ImportError as error:  # pragma: no cover - the fmi extra
            raise ImportError("FmuController needs fmpy: pip install 'auvfunnel[fmi]'") from error
        self.path = str(path)
        """The controller FMU's file."""
        self._name = name
        self._variables = {"q": "q", "nu": "nu", "tau": "tau", **(variables or {})}
        unknown = set(self._variables) - {"q", "nu", "tau"}
        if unknown:
            raise ValueError(
                f"variables: the roles are 'q', 'nu' and 'tau', got {sorted(unknown)} (map each "
                "role to the name of the FMU's 6 variables, e.g. {'q': 'eta'})"
            )
        self._period_given = period
        md = read_model_description(self.path)
        if md.fmiVersion != "2.0" or md.coSimulation is None:
            raise ValueError(
                f"{self.path}: FmuController takes FMI 2.0 co-simulation FMUs, got FMI "
                f"{md.fmiVersion} {'without' if md.coSimulation is None else 'with'} co-simulation"
            )
        by_name = {v.name: v for v in md.modelVariables}

        def refs(role: str, causality: str, required: bool) -> list[int] | None:
            prefix = self._variables[role]
            found, problems = [], []
            for i in range(1, 7):
                v = by_name.get(f"{prefix}[{i}]")
                if v is None:
                    problems.append(f"{prefix}[{i}] is missing")
                elif v.type != "Real" or v.causality != causality:
                    problems.append(
                        f"{prefix}[{i}] is a {v.type} {v.causality}, expected a Real {causality}"
                    )
                else:
                    found.append(v.valueReference)
            if problems and (required or len(problems) < 6):
                raise ValueError(
                    f"{self.path}: not a controller FMU for FmuController: "
                    + "; ".join(problems)
                    + " (it needs Real inputs q[1..6], optional Real inputs nu[1..6] and Real "
                    "outputs tau[1..6]; other names: FmuController(path, variables={'q': ...}))"
                )
            return found or None

        self._q = refs("q", "input", True)
        self._nu = refs("nu", "input", False)
        self._tau = refs("tau", "output", True)
        self._parameters = {
            key: [by_name[f"{key}[{i}]"].valueReference for i in range(1, 7)]
            for key in ("q0", "nu0")
            if all(
                f"{key}[{i}]" in by_name and by_name[f"{key}[{i}]"].causality == "parameter"
                for i in range(1, 7)
            )
        }
        step = md.defaultExperiment.stepSize if md.defaultExperiment else None
        step = period if period is not None else step
        if step is None or not float(step) > 0.0:
            raise ValueError(
                f"{self.path}: the FMU gives no DefaultExperiment stepSize (its control period): "
                "pass FmuController(path, period=...)"
            )
        self.period = float(step)
        """The control period T_c: the FMU's DefaultExperiment step [s]."""
        self._md = md
        self._tmp = tempfile.TemporaryDirectory(prefix="auvfunnel_fmu_")
        self._dir = extract(self.path, unzipdir=self._tmp.name)
        self._fmu = None
        self._time = 0.0
        self.messages: list[str] = []
        """The FMU's log messages of the present run (its errors and discards)."""
        self._callbacks = None

    def name(self) -> str:
        """The FMU's model name (or the name given)."""
        return self._name or f"fmu:{self._md.modelName}"

    def __reduce_ex__(self, protocol: Any) -> tuple:
        return (
            _rebuild_fmu_controller,
            (self.path, self._name, dict(self._variables), self._period_given),
        )

    def _logger(self, env, instance, status, category, message) -> None:
        self.messages.append(message.decode("utf-8", "replace") if message else "")

    def _instance(self):
        from fmpy.fmi2 import (
            FMU2Slave,
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )

        if self._fmu is None:
            libc = ctypes.CDLL(None)
            libc.calloc.restype = ctypes.c_void_p
            libc.free.argtypes = [ctypes.c_void_p]
            callbacks = fmi2CallbackFunctions()
            callbacks.logger = fmi2CallbackLoggerTYPE(self._logger)
            callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(libc.calloc)
            callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(libc.free)
            try:
                from fmpy.logging import addLoggerProxy

                addLoggerProxy(ctypes.byref(callbacks))
            except Exception:  # noqa: BLE001 - the proxy only formats printf-style messages
                pass
            self._callbacks = callbacks
            fmu = FMU2Slave(
                guid=self._md.guid,
                unzipDirectory=self._dir,
                modelIdentifier=self._md.coSimulation.modelIdentifier,
                instanceName="auvfunnel_controller",
            )
            fmu.instantiate(callbacks=callbacks, loggingOn=False)
            self._fmu = fmu
        else:
            self._fmu.reset()
        return self._fmu

    def _call(self, what: str, function, *args):
        try:
            return function(*args)
        except Exception as error:
            log = "; ".join(m for m in self.messages[-3:] if m) or "no message"
            raise RuntimeError(
                f"controller FMU {self.path}: {what} failed ({error}): {log}"
            ) from None

    def reset(self, scenario: _core.Scenario) -> None:
        """Instantiate (or reset) the FMU for a run of ``scenario``: checks that its control
        period is the FMU's step, sets ``q0``/``nu0`` where the FMU has them, initialises."""
        period = scenario.control_period if scenario.control_period > 0 else scenario.dt
        if abs(period - self.period) > 1e-12 * self.period:
            raise ValueError(
                f"control_period: the controller FMU {self.path} steps every {self.period!r} s; "
                f"set Scenario.control_period = {self.period!r} (got {period!r})"
            )
        self.messages = []
        fmu = self._instance()
        self._call("fmi2SetupExperiment", fmu.setupExperiment, None, 0.0, scenario.duration)
        self._call("fmi2EnterInitializationMode", fmu.enterInitializationMode)
        for key, vrs in self._parameters.items():
            self._call("fmi2SetReal", fmu.setReal, vrs, [float(x) for x in getattr(scenario, key)])
        self._call("fmi2ExitInitializationMode", fmu.exitInitializationMode)
        self._time = 0.0

    def update(self, t: float, m: Any) -> np.ndarray:
        """tau_k from one FMU step of the control period at t_k = ``t`` (docs/digital.md)."""
        fmu = self._fmu
        if fmu is None:
            raise RuntimeError("FmuController: reset() was not called")
        self._call("fmi2SetReal", fmu.setReal, self._q, [float(x) for x in m.q])
        if self._nu is not None and m.nu is not None:
            self._call("fmi2SetReal", fmu.setReal, self._nu, [float(x) for x in m.nu])
        self._call(f"fmi2DoStep at t = {t!r} s", fmu.doStep, float(t), self.period)
        self._time = float(t) + self.period
        return np.array(self._call("fmi2GetReal", fmu.getReal, self._tau), dtype=float)

    def __del__(self) -> None:
        fmu = getattr(self, "_fmu", None)
        if fmu is not None:
            try:
                fmu.terminate()
                fmu.freeInstance()
            except Exception:  # noqa: BLE001 - best effort at interpreter shutdown
                pass
            self._fmu = None


# --------------------------------------------------------------------------------------------
# The command line
# --------------------------------------------------------------------------------------------


def _cmd_export_fmu(args: argparse.Namespace) -> int:
    try:
        path = export_fmu(
            args.scenario,
            args.what,
            args.out,
            controller=args.controller,
            step=args.step,
            inputs=args.inputs,
        )
    except FileNotFoundError as error:  # no unit in this build: the command's error message
        raise ValueError(str(error)) from None
    print(f"wrote {path} (and {path.with_name(path.stem + '_OspModelDescription.xml')})")
    return 0


def add_cli(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``export-fmu`` to the ``auvfunnel`` command's subparsers (``build_parser``'s
    ``add_subparsers``): ``auvfunnel export-fmu SCENARIO --what plant|loop|controller --out
    NAME.fmu [--controller nfrlc] [--step 0.01] [--inputs tau|thrusters]``."""
    from . import registry

    p = subparsers.add_parser(
        "export-fmu", help="an FMI 2.0 co-simulation FMU of the plant, the loop or a law"
    )
    p.add_argument("scenario", help="paper1, paper2, bluerov2_heavy, rexrov2 or a scenario TOML")
    p.add_argument("--what", required=True, choices=FMU_KINDS)
    p.add_argument("--out", required=True, help="the FMU file (NAME.fmu)")
    p.add_argument(
        "--controller",
        default="nfrlc",
        choices=registry.NAMES,
        help="the built-in law of a loop or controller FMU",
    )
    p.add_argument(
        "--step",
        type=float,
        default=None,
        help="control period and default communication step [s] (default: the "
        "scenario's control_period, or 0.01)",
    )
    p.add_argument(
        "--inputs",
        default="tau",
        choices=("tau", "thrusters"),
        help="a plant's inputs: tau, or the thrusters' forces",
    )
    p.set_defaults(func=_cmd_export_fmu)
    return p
