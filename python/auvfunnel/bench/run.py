"""``af.bench.run``: score one controller on a suite, resumably, on any backend.

The output folder holds ``results.json`` (the suite, the package version, the controller's
description, every case's key, status and metrics, the scores per task and condition and the
aggregate: the same bytes for two runs of the same controller), ``timing.json`` (wall times:
they differ from run to run, so they are kept apart) and ``cases/`` (the durable store of
:mod:`auvfunnel.store`: an interrupted run resumes where it stopped).
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import _core
from ..controllers import (
    ControllerLike,
    check_picklable,
    controller_label,
    fresh_controller,
    plugin_from_spec,
)
from ..runner import check_backend, map_chunks, workers_from
from .score import aggregate, case_rows, failed_row, score_table
from .suite import Suite, load_suite

__all__ = [
    "BUILTIN_DIR",
    "BenchResult",
    "builtin_results",
    "resolve_controller",
    "run",
    "load_result",
    "RESULTS_FORMAT",
]

BUILTIN_DIR = Path(__file__).resolve().parent / "builtin"
"""The built-in laws' results shipped with the package (``builtin/<suite>/<law>/``), written by
``benchmarks/scoreboard.py``."""

RESULTS_FORMAT = "auvfunnel-bench-results/1"
"""The layout version of ``results.json``."""


@dataclass
class BenchResult:
    """The scores of one controller on one suite (what ``results.json`` holds)."""

    suite_id: str
    """The suite's id (``core-v1``)."""
    suite_sha256: str
    """The SHA-256 of the suite file the cases were scored on."""
    package_version: str
    """The auvfunnel version that scored them."""
    controller: str
    """The name it is reported under."""
    controller_description: Any
    """What identifies the controller (:func:`auvfunnel.store.controller_description`)."""
    rows: list[dict[str, Any]]
    """One per case, in the suite's order (without wall times)."""
    scores: list[dict[str, Any]]
    """One per task and condition (:func:`auvfunnel.bench.score.score_table`)."""
    aggregate: dict[str, Any]
    """The suite's aggregate (:func:`auvfunnel.bench.score.aggregate`)."""
    timing: dict[str, Any] = field(default_factory=dict)
    """Wall times (not part of ``results.json``)."""
    path: Path | None = None
    """The result folder (None: scored without one)."""

    def frame(self):
        """The rows as a pandas DataFrame indexed by case."""
        import pandas as pd

        return pd.DataFrame(self.rows).set_index("case")

    def scores_frame(self):
        """The scores as a pandas DataFrame indexed by (task, condition)."""
        import pandas as pd

        return pd.DataFrame(self.scores).set_index(["task", "condition"])

    def to_json(self) -> str:
        """``results.json``'s text: sorted keys, NaN as null, floats exact (``repr``)."""
        data = {
            "format": RESULTS_FORMAT,
            "suite": self.suite_id,
            "suite_sha256": self.suite_sha256,
            "package_version": self.package_version,
            "controller": self.controller,
            "controller_description": self.controller_description,
            "aggregate": self.aggregate,
            "scores": self.scores,
            "cases": self.rows,
        }
        return json.dumps(_nan_to_none(data), indent=1, sort_keys=True, allow_nan=False) + "\n"


def _nan_to_none(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _nan_to_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_nan_to_none(v) for v in value]
    return value


def _none_to_nan(value: Any, key: str = "") -> Any:
    if value is None and key not in ("controller_description",):
        return math.nan
    if isinstance(value, dict):
        return {k: _none_to_nan(v, k) for k, v in value.items()}
    if isinstance(value, list):
        return [_none_to_nan(v) for v in value]
    return value


def resolve_controller(spec: ControllerLike | str, name: str | None = None):
    """A controller from a name (:data:`auvfunnel.registry.ALL_NAMES`, or ``<law>@tuned``: a
    field law with the gains :mod:`auvfunnel.tuning` found for each case's plant),
    ``module:Class`` (a class or factory, made with no arguments), a C++ plugin library
    ``lib.so`` or ``lib.so:options`` (:class:`auvfunnel.PluginController`), the path of a
    Stable-Baselines3 ``.zip`` (through :func:`auvfunnel.gym.load_policy`), or a controller
    object or factory as it is. ValueError, before any case runs, when it cannot be loaded."""
    from .. import registry

    if isinstance(spec, (str, os.PathLike)):
        text = os.fspath(spec)
        if text in registry.ALL_NAMES or registry.tuned_base(text) is not None:
            return text
        if text.endswith(".zip"):
            if not os.path.isfile(text):
                raise ValueError(f"controller: no policy file {text!r}")
            try:
                from ..gym.policy import load_policy
            except ImportError as error:
                raise ValueError(f"controller: a policy needs gymnasium ({error})") from None
            return load_policy(text) if name is None else load_policy(text, name=name)
        plugin = plugin_from_spec(text)
        if plugin is not None:
            return plugin
        if ":" not in text:
            raise ValueError(
                f"controller: {text!r} is neither a built-in law ({', '.join(registry.ALL_NAMES)}),"
                " module:Class, a C++ plugin library (.so) nor a policy .zip"
            )
        import importlib

        module, _, attribute = text.partition(":")
        try:
            factory = getattr(importlib.import_module(module), attribute)
        except (ImportError, AttributeError) as error:
            raise ValueError(f"controller: cannot import {text!r} ({error})") from None
        spec = factory
    try:
        made = fresh_controller(spec)
    except TypeError as error:
        raise ValueError(f"controller: {error}") from None
    except Exception as error:  # noqa: BLE001 - a user factory may fail in any way
        raise ValueError(f"controller: {spec!r} could not be made ({error})") from None
    del made
    return spec


def _cases(suite: Suite, controller: Any, label: str) -> list[dict[str, Any]]:
    from .. import registry
    from ..files import scenario_to_dict

    out = []
    scenarios: dict[tuple[str, str], Any] = {}
    period = _policy_period(controller)
    tuned = registry.tuned_base(controller)
    for case in suite.cases():
        task = suite.task(case.task)
        scenario = suite.case_scenario(case)
        if period is not None:
            scenario.control_period = period
        scenarios.setdefault((case.task, case.condition), scenario)
        entry = {
            "case": case.index,
            "task": case.task,
            "condition": case.condition,
            "sample": case.sample,
            "settling_time": task.settling_time,
            "seed_entropy": suite.seed,
            "seed_spawn_key": tuple(case.spawn_key),
            "controller": label,
            "scenario": scenario_to_dict(scenario),
        }
        if tuned is not None:
            entry["controller_object"] = _tuned_for(tuned, task.base)
        elif not isinstance(controller, (str, _core.ControllerKind)):
            entry["controller_object"] = controller
        out.append(entry)
    _check_policy(controller, scenarios)
    return out


def _tuned_for(name: str, base: str) -> Any:
    """Law ``name`` with the gains tuned on plant ``base`` (ValueError where none were)."""
    from ..tuning import TUNED_FIELD_FACTORS, tuned_controller

    if (name, base) not in TUNED_FIELD_FACTORS:
        tuned = sorted(plant for law, plant in TUNED_FIELD_FACTORS if law == name)
        raise ValueError(
            f"controller: {name}@tuned has no tuned gains for the base {base!r} "
            f"(tuned on: {', '.join(tuned)})"
        )
    return tuned_controller(name, base)


def _is_policy(controller: Any) -> bool:
    try:
        from ..gym.policy import PolicyController
    except ImportError:  # no gymnasium: no policies
        return False
    return isinstance(controller, PolicyController)


def _policy_period(controller: Any) -> float | None:
    """A policy acts at the env step it was trained at: every case of a policy runs at that
    control period (the env's default, 0.05 s, for a policy that accepts any)."""
    if not _is_policy(controller):
        return None
    return controller.control_period if controller.control_period is not None else 0.05


def _check_policy(controller: Any, scenarios: Mapping[tuple[str, str], Any]) -> None:
    if not _is_policy(controller):
        return
    from ..gym.policy import check_policy

    for (task, condition), scenario in scenarios.items():
        try:
            check_policy(controller, scenario)
        except ValueError as error:
            raise ValueError(f"task {task!r}, condition {condition!r}: {error}") from None


def _rows(cases, batch):
    return case_rows(cases, batch)


def _crashed(case, message):
    return failed_row(case, "crashed", message)


def run(
    suite: str | Suite,
    controller: ControllerLike | str,
    out: str | os.PathLike | None = None,
    *,
    name: str | None = None,
    backend: str = "threads",
    workers: int | None = None,
    client: Any = None,
    progress: bool | None = None,
    batch: bool = True,
) -> BenchResult:
    """Score ``controller`` on ``suite`` (an id such as ``"core-v1"``, a name, a TOML path).

    ``controller``: a built-in law's name, ``module:Class``, a policy ``.zip``, a controller
    object or a factory (:func:`resolve_controller`; errors before any case runs). ``out``: a
    folder for ``results.json``, ``timing.json`` and the resumable store ``cases/`` (a second
    call with the same folder runs only the cases not scored yet; another controller or suite
    in the same folder is refused). ``backend``/``workers``/``client``/``progress``/``batch``:
    the knobs of :mod:`auvfunnel.runner`; the scores do not depend on them. A case in which the
    controller fails is scored as failed (its status in its row), and the run goes on.
    """
    from .. import __version__
    from ..store import SweepStore, case_key, controller_description
    from ..sweep import run_durable

    check_backend(backend)
    workers = workers_from("bench.run", workers)
    suite = load_suite(suite)
    controller = resolve_controller(controller, name)
    label = controller_label(controller)
    if backend != "threads":
        check_picklable(controller, backend)
    cases = _cases(suite, controller, label)
    description = controller_description(controller)
    lanes = _core.batch_lane_width() if batch else 1
    start = time.perf_counter()
    if out is not None:
        folder = Path(out)
        folder.mkdir(parents=True, exist_ok=True)
        definition = {
            "suite": suite.id,
            "suite_sha256": suite.sha256,
            "controller": description,
        }
        store = SweepStore.open(folder / "cases", "bench", definition)
        run_durable(
            _rows,
            ((case_key(case), case) for case in cases),
            (batch,),
            store,
            len(cases),
            order=lambda case: case["case"],
            on_crash=_crashed,
            workers=workers,
            backend=backend,
            client=client,
            lanes=lanes,
            chunk=None,
            progress=progress,
            desc=f"bench {suite.id}",
        )
        records = SweepStore.read(folder / "cases").records()
        if len(records) != len(cases):
            raise RuntimeError(
                f"bench: {len(cases) - len(records)} of {len(cases)} cases are missing from "
                f"{folder / 'cases'} (a damaged fragment was moved to corrupt/): run the same "
                "command again to score them"
            )
        keys = [r["_key"] for r in records]
        rows = [{k: v for k, v in r.items() if not k.startswith("_")} for r in records]
    else:
        folder = None
        rows = map_chunks(
            _rows,
            cases,
            (batch,),
            workers=workers,
            backend=backend,
            client=client,
            lanes=lanes,
            progress=progress,
            desc=f"bench {suite.id}",
            on_crash=_crashed,
        )
        keys = [case_key(case) for case in cases]
    wall = time.perf_counter() - start
    by_case = sorted(zip(rows, keys), key=lambda pair: pair[0]["case"])
    clean, timing_cases = [], []
    for row, key in by_case:
        timing_cases.append({"case": row["case"], "wall_time": row.get("wall_time", math.nan)})
        entry = {k: v for k, v in row.items() if k != "wall_time"}
        entry["key"] = key
        clean.append(entry)
    result = BenchResult(
        suite_id=suite.id,
        suite_sha256=suite.sha256,
        package_version=__version__,
        controller=label,
        controller_description=description,
        rows=clean,
        scores=score_table(clean, suite),
        aggregate=aggregate(clean, suite),
        timing={
            "wall_time": wall,
            "backend": backend,
            "workers": workers,
            "cpus": os.cpu_count(),
            "case_wall_time_sum": float(
                sum(c["wall_time"] for c in timing_cases if math.isfinite(c["wall_time"]))
            ),
            "cases": timing_cases,
        },
        path=folder,
    )
    if folder is not None:
        from ..store import _write_atomic

        _write_atomic(folder / "results.json", result.to_json().encode())
        _write_atomic(
            folder / "timing.json",
            (json.dumps(_nan_to_none(result.timing), indent=1, sort_keys=True) + "\n").encode(),
        )
    return result


def load_result(folder: str | os.PathLike) -> BenchResult:
    """The :class:`BenchResult` in ``folder`` (its ``results.json``, and ``timing.json`` when
    present). ValueError when the folder holds no results."""
    path = Path(folder)
    target = path / "results.json" if path.is_dir() else path
    try:
        data = json.loads(target.read_text())
    except FileNotFoundError:
        raise ValueError(f"{path}: no results.json (run `auvfunnel bench` first)") from None
    if data.get("format") != RESULTS_FORMAT:
        raise ValueError(f"{target}: not an auvfunnel bench result ({data.get('format')!r})")
    data = _none_to_nan(data)
    timing = {}
    if (target.parent / "timing.json").is_file():
        timing = json.loads((target.parent / "timing.json").read_text())
    return BenchResult(
        suite_id=data["suite"],
        suite_sha256=data["suite_sha256"],
        package_version=data["package_version"],
        controller=data["controller"],
        controller_description=data["controller_description"],
        rows=data["cases"],
        scores=data["scores"],
        aggregate=data["aggregate"],
        timing=timing,
        path=target.parent,
    )


def builtin_results(suite: str | Suite) -> list[BenchResult]:
    """The shipped results of the built-in laws on ``suite`` (scored by this package version on
    this suite's bytes; an empty list when none were shipped, as for a suite of one's own, given
    by its id or as a Suite)."""
    from .. import __version__

    try:
        suite = load_suite(suite)
    except ValueError:
        return []  # an id of no shipped suite (a suite of one's own): nothing was scored here
    folder = BUILTIN_DIR / suite.id
    out = []
    for path in sorted(folder.glob("*/results.json")) if folder.is_dir() else []:
        result = load_result(path.parent)
        if result.suite_sha256 == suite.sha256 and result.package_version == __version__:
            out.append(result)
    return out
