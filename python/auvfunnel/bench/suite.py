"""Benchmark suites as data: versioned TOML files of tasks and conditions (docs/bench.md).

A suite (``python/auvfunnel/bench/suites/<name>-v<version>.toml``) lists *conditions* (what is
changed on a scenario: a partial scenario dict, a plant :class:`~auvfunnel.Uncertainty` drawn
``samples`` times, thruster dynamics, the vehicle's sensors) and *tasks* (a base scenario, a
partial scenario dict on top of it, the conditions it is scored under, its settling time and
the reference scales of its quality term). A released suite never changes: a change is a new
version (``core-v2``), and every result carries the suite's SHA-256, so two results are
comparable only when they were scored on the same bytes.
"""

from __future__ import annotations

import hashlib
import re
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import _core

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python < 3.11
    import tomli as tomllib

__all__ = [
    "SUITES_DIR",
    "Condition",
    "Task",
    "Suite",
    "BenchCase",
    "list_suites",
    "load_suite",
]

SUITES_DIR = Path(__file__).resolve().parent / "suites"
"""The suites shipped with the package."""

_FILE = re.compile(r"^([a-z][a-z0-9_]*)-v(\d+)\.toml$")
_SENSOR_PRESETS = {"bluerov2_heavy": "bluerov2", "rexrov2": "work_class"}


@dataclass(frozen=True)
class Condition:
    """What a condition changes on a task's scenario (a ``[conditions.<name>]`` table)."""

    name: str
    """The condition's name (its table in the suite file)."""
    description: str = ""
    """What it changes, in words."""
    samples: int = 1
    """Cases drawn under this condition (Monte Carlo count; seeds fixed by the suite)."""
    uncertainty: Mapping[str, Any] | None = None
    """Fields of :class:`auvfunnel.Uncertainty` drawn per sample (None: no draw)."""
    scenario: Mapping[str, Any] = field(default_factory=dict)
    """A partial scenario dict laid over the task's scenario."""
    requires: str | None = None
    """``"thrusters"``: only for tasks whose vehicle has thrusters."""
    thruster_dynamics: Mapping[str, Any] | None = None
    """``{dynamics = "first_order", time_constant = 0.2}``: set on every thruster."""
    sensors: str | None = None
    """``"vehicle"``: the vehicle's sensor preset (BlueROV2: ``bluerov2``, RexROV2: ``work_class``)."""
    seabed_below: float | None = None
    """A flat seabed this far [m] below the initial depth (the DVL's bottom lock)."""


@dataclass(frozen=True)
class Task:
    """A scenario to score (a ``[[tasks]]`` entry)."""

    name: str
    """The task's name."""
    base: str
    """``paper1``, ``paper2``, ``bluerov2_heavy`` or ``rexrov2``."""
    conditions: tuple[str, ...]
    """The names of the conditions it is scored under."""
    description: str = ""
    """What it is, in words."""
    scenario: Mapping[str, Any] = field(default_factory=dict)
    """A partial scenario dict laid over the base."""
    settling_time: float = 0.0
    """The settling time of the RMS error [s] (docs/spec.md §6)."""
    rms_scale: float = 1.0
    """r_T of the quality term [m, rad] (docs/bench.md)."""
    effort_scale: float = 1.0
    """V_T of the quality term, in units of the total variation of tau."""


@dataclass(frozen=True)
class BenchCase:
    """One case of a suite: a task under a condition, sample ``sample`` (its seed fixed)."""

    index: int
    """Its place in the suite (``Suite.cases()``)."""
    task: str
    """The task's name."""
    condition: str
    """The condition's name."""
    sample: int
    """Its sample number under the condition."""
    spawn_key: tuple[int, ...]
    """``(t, c, k)``: the spawn key of its SeedSequence."""


@dataclass(frozen=True)
class Suite:
    """A loaded suite (see the module's docstring)."""

    name: str
    """The suite's name (``core``)."""
    version: int
    """Its version (``1`` for ``core-v1``)."""
    seed: int
    """The entropy of every case's SeedSequence."""
    description: str
    """What it is, in words."""
    conditions: Mapping[str, Condition]
    """Its conditions by name."""
    tasks: tuple[Task, ...]
    """Its tasks, in order."""
    source: str
    """The suite file's text (what its ``sha256`` is of)."""

    @property
    def id(self) -> str:
        """``<name>-v<version>``."""
        return f"{self.name}-v{self.version}"

    @property
    def sha256(self) -> str:
        """The SHA-256 of the suite file's bytes."""
        return hashlib.sha256(self.source.encode()).hexdigest()

    def task(self, name: str) -> Task:
        """The task called ``name`` (ValueError naming the tasks otherwise)."""
        for task in self.tasks:
            if task.name == name:
                return task
        raise ValueError(
            f"suite {self.id}: no task {name!r} (tasks: {', '.join(t.name for t in self.tasks)})"
        )

    def cases(self) -> list[BenchCase]:
        """Every case, in the suite's order: task by task, condition by condition, sample by
        sample; case ``(t, c, k)`` draws from ``SeedSequence(seed, spawn_key=(t, c, k))``."""
        out = []
        for t, task in enumerate(self.tasks):
            for c, name in enumerate(task.conditions):
                for k in range(self.conditions[name].samples):
                    out.append(BenchCase(len(out), task.name, name, k, (t, c, k)))
        return out

    def scenario(self, task: Task | str, condition: Condition | str) -> _core.Scenario:
        """The scenario of ``task`` under ``condition``, before its per-sample draw."""
        from ..scenarios import paper_scenario, scenario_from_dict, vehicle_scenario

        task = self.task(task) if isinstance(task, str) else task
        condition = self.conditions[condition] if isinstance(condition, str) else condition
        where = f"suite {self.id}, task {task.name!r}, condition {condition.name!r}"
        if task.base in ("paper1", "paper2"):
            scenario = paper_scenario(int(task.base[-1]))
        else:
            scenario = vehicle_scenario(task.base)
        try:
            if task.scenario:
                scenario = scenario_from_dict(dict(task.scenario), base=scenario, partial=True)
            if condition.scenario:
                scenario = scenario_from_dict(dict(condition.scenario), base=scenario, partial=True)
            if condition.thruster_dynamics is not None:
                spec = dict(condition.thruster_dynamics)
                kind = getattr(_core.ThrusterDynamics, str(spec.pop("dynamics")))
                thrusters = list(scenario.vehicle.thrusters)
                for thruster in thrusters:
                    thruster.dynamics = kind
                    for name, value in spec.items():
                        setattr(thruster, name, value)
                vehicle = scenario.vehicle
                vehicle.thrusters = thrusters
                scenario.vehicle = vehicle
            if condition.sensors is not None:
                preset = _SENSOR_PRESETS.get(task.base)
                if condition.sensors != "vehicle" or preset is None:
                    raise ValueError(
                        f"sensors: {condition.sensors!r} needs a vehicle with a sensor preset "
                        f"({', '.join(_SENSOR_PRESETS)}), not {task.base!r}"
                    )
                scenario.sensors = getattr(_core.SensorSuite, preset)()
            if condition.seabed_below is not None:
                environment = scenario.environment
                environment.seabed_depth = float(scenario.q0[2]) + float(condition.seabed_below)
                scenario.environment = environment
            scenario.weights.enabled = False
            scenario.validate()
        except (ValueError, AttributeError, TypeError) as error:
            raise ValueError(f"{where}: {error}") from None
        return scenario

    def case_scenario(self, case: BenchCase) -> _core.Scenario:
        """The scenario of one case: its task and condition, and its draws. The plant is
        perturbed from ``SeedSequence(seed, spawn_key=(t, c, k))`` where the condition has an
        uncertainty; the seeds of the environment's random streams (noise, current) and of the
        sensors then come from ``SeedSequence(seed, spawn_key=(t, c, k, 1))``, so that every
        sample of a condition draws its own noise."""
        from ..uncertainty import Uncertainty, perturb

        scenario = self.scenario(case.task, case.condition)
        condition = self.conditions[case.condition]
        if condition.uncertainty:
            sequence = np.random.SeedSequence(self.seed, spawn_key=case.spawn_key)
            scenario = perturb(scenario, Uncertainty(**condition.uncertainty), sequence)
        streams = np.random.SeedSequence(self.seed, spawn_key=(*case.spawn_key, 1))
        environment_seed, sensor_seed = (int(v) >> 1 for v in streams.generate_state(2, np.uint64))
        environment = scenario.environment
        environment.seed = environment_seed
        scenario.environment = environment
        sensors = scenario.sensors
        sensors.seed = sensor_seed
        scenario.sensors = sensors
        return scenario


def _fields(table: Mapping[str, Any], allowed: set[str], where: str) -> None:
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise ValueError(
            f"{where}: unknown key {unknown[0]!r} (known: {', '.join(sorted(allowed))})"
        )


def _parse(source: str, where: str) -> Suite:
    from ..uncertainty import Uncertainty

    try:
        data = tomllib.loads(source)
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"{where}: not valid TOML ({error})") from None
    _fields(data, {"name", "version", "seed", "description", "conditions", "tasks"}, where)
    for key in ("name", "version", "tasks", "conditions"):
        if key not in data:
            raise ValueError(f"{where}: missing key {key!r}")
    conditions = {}
    condition_keys = set(Condition.__dataclass_fields__) - {"name"}
    for name, table in data["conditions"].items():
        _fields(table, condition_keys, f"{where}: conditions.{name}")
        condition = Condition(name=name, **table)
        if not (isinstance(condition.samples, int) and condition.samples >= 1):
            raise ValueError(f"{where}: conditions.{name}.samples must be an int >= 1")
        if condition.uncertainty:
            try:
                Uncertainty(**condition.uncertainty)
            except (TypeError, ValueError) as error:
                raise ValueError(f"{where}: conditions.{name}.uncertainty: {error}") from None
        if condition.requires not in (None, "thrusters"):
            raise ValueError(f"{where}: conditions.{name}.requires: expected 'thrusters'")
        conditions[name] = condition
    tasks = []
    task_keys = set(Task.__dataclass_fields__)
    for i, table in enumerate(data["tasks"]):
        _fields(table, task_keys, f"{where}: tasks[{i}]")
        try:
            task = Task(**{**table, "conditions": tuple(table["conditions"])})
        except (TypeError, KeyError) as error:
            raise ValueError(f"{where}: tasks[{i}]: {error}") from None
        if task.base not in ("paper1", "paper2", "bluerov2_heavy", "rexrov2"):
            raise ValueError(f"{where}: task {task.name!r}: unknown base {task.base!r}")
        for name in task.conditions:
            if name not in conditions:
                raise ValueError(
                    f"{where}: task {task.name!r}: unknown condition {name!r} "
                    f"(defined: {', '.join(conditions)})"
                )
        tasks.append(task)
    if len({t.name for t in tasks}) != len(tasks):
        raise ValueError(f"{where}: two tasks share a name")
    suite = Suite(
        name=str(data["name"]),
        version=int(data["version"]),
        seed=int(data.get("seed", 0)),
        description=str(data.get("description", "")),
        conditions=conditions,
        tasks=tuple(tasks),
        source=source,
    )
    for task in suite.tasks:  # every scenario builds and validates before anything runs
        for name in task.conditions:
            condition = conditions[name]
            if condition.requires == "thrusters":
                base = suite.scenario(task, "nominal" if "nominal" in conditions else name)
                if not len(base.vehicle.thrusters):
                    raise ValueError(
                        f"{where}: task {task.name!r}: condition {name!r} needs thrusters, and "
                        f"{task.base!r} has none"
                    )
            suite.scenario(task, condition)
    return suite


def list_suites() -> list[str]:
    """The ids of the shipped suites (``core-v1``, ``quick-v1``, ...)."""
    return sorted(p.stem for p in SUITES_DIR.glob("*.toml") if _FILE.match(p.name))


def load_suite(suite: str | Path | Suite) -> Suite:
    """A suite by id (``core-v1``), by name (``core``: its latest version) or from a TOML file.
    ValueError naming the shipped suites when there is no such suite."""
    if isinstance(suite, Suite):
        return suite
    text = str(suite)
    path = Path(text)
    if path.suffix == ".toml" and path.is_file():
        return _parse(path.read_text(), str(path))
    shipped = list_suites()
    if text in shipped:
        chosen = text
    else:
        versions = [s for s in shipped if s.rsplit("-v", 1)[0] == text]
        if not versions:
            raise ValueError(
                f"suite {text!r}: no such suite (shipped: {', '.join(shipped)}; or give a path "
                "to a suite .toml file)"
            )
        chosen = max(versions, key=lambda s: int(s.rsplit("-v", 1)[1]))
    path = SUITES_DIR / f"{chosen}.toml"
    suite_ = _parse(path.read_text(), path.name)
    if suite_.id != chosen:
        raise ValueError(f"{path.name}: declares {suite_.id}, its file name says {chosen}")
    return suite_
