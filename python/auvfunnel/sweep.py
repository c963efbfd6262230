"""Monte Carlo and grid sweeps over scenarios: on threads, processes or a Dask cluster.

A sweep is a list of *cases*: every point of a parameter ``grid`` (Cartesian product), times
``samples`` random perturbations of the true plant drawn from an :class:`Uncertainty` (the
controller is never changed), times every controller. Each case is fully determined by the base
scenario, its grid point and its own seed (``numpy.random.SeedSequence(seed).spawn``), so the
numbers are the same whatever the backend and the number of workers.

Backends: ``"threads"`` runs cases in a pool of native threads (the C++ core releases the GIL,
so the cores are used in parallel); ``"processes"`` in a process pool; ``"dask"`` submits
batches to a ``dask.distributed`` client (a ``LocalCluster`` by default, any real cluster when
``client=`` is given). Failing cases (breach, divergence, singular attitude, invalid perturbed
parameters) are reported in their row and never abort the sweep.
"""

from __future__ import annotations

import itertools
import math
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from . import _core
from .controllers import ControllerLike, check_picklable, controller_label, fresh_controller
from .scenarios import scenario_from_dict, scenario_to_dict

__all__ = ["Uncertainty", "perturb", "sweep", "make_cases", "run_case", "run_cases"]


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
    """q(0) drawn in this fraction of the funnel around q_d(0) (0 = the scenario's q0)."""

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
    fraction = rng.uniform(-1.0, 1.0, 6)
    if u.initial_pose > 0:
        funnel = _core.Funnel(s.gains.funnel).evaluate(0.0)
        lower, upper = np.array(funnel.lower), np.array(funnel.upper)
        centre, half = 0.5 * (upper + lower), 0.5 * (upper - lower)
        q_d0 = np.array(s.trajectory.evaluate(0.0).pose)
        s.q0 = q_d0 + centre + u.initial_pose * half * fraction
    return s


_PATH = re.compile(r"^([A-Za-z_][\w.]*?)(?:\[(\d*)(?::(\d*))?\])?$")


def _set_path(scenario: _core.Scenario, path: str, value: Any) -> None:
    """Set ``scenario.<path>`` where path is ``a.b.c``, ``a.b[i]`` or ``a.b[i:j]``."""
    match = _PATH.match(path)
    if not match:
        raise ValueError(f"grid: bad parameter path {path!r} (use e.g. 'gains.funnel.a[0:3]')")
    dotted, start, stop = match.group(1), match.group(2), match.group(3)
    *parents, name = dotted.split(".")
    target: Any = scenario
    for part in parents:
        if not hasattr(target, part):
            raise ValueError(f"grid: {path!r}: no field {part!r}")
        target = getattr(target, part)
    if not hasattr(target, name):
        raise ValueError(f"grid: {path!r}: no field {name!r}")
    if start is None and stop is None:
        current = getattr(target, name)
        if isinstance(current, np.ndarray) and np.ndim(value) == 0:
            value = np.full(current.shape, float(value))  # a scalar sets every entry
        setattr(target, name, value)
        return
    array = np.array(getattr(target, name), dtype=float)
    if stop is None and ":" not in path:
        array[int(start)] = value
    else:
        array[slice(int(start) if start else None, int(stop) if stop else None)] = value
    setattr(target, name, array)


def make_cases(
    base: _core.Scenario,
    grid: Mapping[str, Sequence[Any]] | None = None,
    samples: int = 1,
    seed: int = 0,
    controllers: Sequence[ControllerLike] = ("nfrlc",),
    uncertainty: Uncertainty | None = None,
) -> list[dict[str, Any]]:
    """The list of cases of a sweep, each a plain dict with the scenario as a dict (picklable
    where its controller is: a name always, a controller object or factory when it pickles)."""
    grid = dict(grid or {})
    for path, values in grid.items():
        if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
            raise ValueError(f"grid[{path!r}]: expected a sequence of values")
    if samples < 1:
        raise ValueError(f"samples: must be >= 1, got {samples}")
    if isinstance(controllers, (str, _core.ControllerKind, _core.Controller)):
        controllers = (controllers,)
    labels = [controller_label(controller) for controller in controllers]
    if len(set(labels)) != len(labels):
        raise ValueError(
            f"controllers: two controllers share a name in {labels!r}; give each a distinct name()"
        )
    points = list(itertools.product(*grid.values())) if grid else [()]
    seeds = np.random.SeedSequence(seed).spawn(len(points) * samples)
    cases = []
    for p, point in enumerate(points):
        for k in range(samples):
            sequence = seeds[p * samples + k]
            scenario = base.copy()
            for path, value in zip(grid, point):
                _set_path(scenario, path, value)
            if uncertainty is not None:
                scenario = perturb(scenario, uncertainty, sequence)
            for label, controller in zip(labels, controllers):
                case = {
                    "case": len(cases),
                    "point": p,
                    "sample": k,
                    "seed_entropy": int(sequence.entropy),
                    "seed_spawn_key": tuple(sequence.spawn_key),
                    "controller": label,
                    "inputs": {path: _plain(value) for path, value in zip(grid, point)},
                    "scenario": scenario_to_dict(scenario),
                }
                if not isinstance(controller, (str, _core.ControllerKind)):
                    case["controller_object"] = controller  # a fresh copy per run (run_case)
                cases.append(case)
    return cases


def _plain(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


TRACE_SIGNALS = ("t", "e", "eta_lower", "eta_upper", "tau_applied")


def _row_head(case: Mapping[str, Any]) -> dict[str, Any]:
    return {
        "case": case["case"],
        "point": case["point"],
        "sample": case["sample"],
        "controller": case["controller"],
        **case["inputs"],
    }


def _case_scenario(case: Mapping[str, Any]) -> _core.Scenario:
    scenario = scenario_from_dict(case["scenario"])
    # rows hold metrics and signal traces only: no weight samples to record and copy
    scenario.weights.enabled = False
    return scenario


def _finish_row(row: dict[str, Any], result, trace_every: int) -> dict[str, Any]:
    from .metrics import summary

    metrics = summary(result)
    metrics.pop("controller", None)
    row.update(metrics)
    row["status"] = result.status_name
    row["status_time"] = result.status.time
    row["message"] = result.status.message
    for axis, value in zip(("x", "y", "z", "phi", "theta", "psi"), result.min_margin):
        row[f"min_margin_{axis}"] = float(value)
    row["wall_time"] = result.wall_time
    if trace_every > 0:
        row["trace"] = {
            name: np.asarray(getattr(result, name))[::trace_every].copy() for name in TRACE_SIGNALS
        }
    return row


def run_case(case: Mapping[str, Any], trace_every: int = 0) -> dict[str, Any]:
    """Run one case and return its row: inputs, status and the SPEC 6 metrics (never raises
    for a failing case: invalid parameters give status 'invalid' with the message)."""
    from .simulation import simulate

    row = _row_head(case)
    try:
        result = simulate(
            _case_scenario(case),
            fresh_controller(case.get("controller_object", case["controller"])),
        )
    except ValueError as error:
        row.update(status="invalid", message=str(error))
        return row
    return _finish_row(row, result, trace_every)


def run_cases(
    cases: Sequence[Mapping[str, Any]], trace_every: int = 0, batch: bool = True
) -> list[dict[str, Any]]:
    """The rows of several cases run on the calling thread, the batchable ones several at once in
    the lanes of the vector units (:func:`auvfunnel.simulate_batch`); the rows are those of
    :func:`run_case`, bit for bit (but for ``wall_time``, a batched case's share of its batch)."""
    from .simulation import Result

    rows: list[dict[str, Any] | None] = [None] * len(cases)
    loops, pending = [], []
    for i, case in enumerate(cases):
        row = _row_head(case)
        try:
            loop = _core.ClosedLoop(
                _case_scenario(case),
                fresh_controller(case.get("controller_object", case["controller"])),
            )
        except ValueError as error:
            row.update(status="invalid", message=str(error))
            rows[i] = row
            continue
        loops.append(loop)
        pending.append((i, row))
    settings = _core.BatchSettings()
    settings.threads = 1
    settings.batch = bool(batch)
    _core.run_batch(loops, settings)
    for loop, (i, row) in zip(loops, pending):
        rows[i] = _finish_row(row, Result.from_loop(loop), trace_every)
    return rows  # type: ignore[return-value]


def _run_batch(
    cases: Sequence[Mapping[str, Any]], trace_every: int = 0, batch: bool = True
) -> list[dict[str, Any]]:
    return run_cases(cases, trace_every, batch)


def _batches(cases: Sequence[Any], size: int) -> list[Sequence[Any]]:
    return [cases[i : i + size] for i in range(0, len(cases), size)]


def sweep(
    base_scenario: _core.Scenario,
    grid: Mapping[str, Sequence[Any]] | None = None,
    samples: int = 1,
    seed: int = 0,
    controllers: Sequence[ControllerLike] = ("nfrlc",),
    uncertainty: Uncertainty | None = None,
    backend: str = "threads",
    workers: int | None = None,
    client: Any = None,
    batch_size: int | None = None,
    traces: int = 0,
    progress: bool | None = None,
    batch: bool = True,
):
    """Run every case of a sweep and return a pandas DataFrame, one row per case.

    ``grid`` maps parameter paths of the scenario (``"gains.funnel.a[0:3]"``,
    ``"gains.nfrlc.lambda_epsilon"``, ``"duration"``) to the values to try (a number given for
    a vector field or slice sets every entry); ``samples`` random
    plants are drawn per grid point from ``uncertainty`` with seeds spawned from ``seed``.
    Columns: the case's inputs, ``controller``, ``status`` (and its time and message), the overall
    SPEC 6 metrics of :func:`auvfunnel.metrics.summary` and ``min_margin_<axis>``. With
    ``traces=k`` each row also keeps e, the funnel and tau_s decimated by k (column ``trace``).
    ``backend``: "threads" (default, ``workers`` = CPU count), "processes" or "dask" (``client``
    a ``dask.distributed.Client``; a 2-worker ``LocalCluster`` is started when None).
    ``controllers``: names, controller objects (each case runs its own deep copy) or factories;
    for "processes" and "dask" they must pickle (checked before any case runs: TypeError).
    ``batch`` (default True): on every backend each worker runs its cases several at once in
    the lanes of the vector units (:func:`auvfunnel.simulate_batch`), with the same rows as
    ``batch=False`` (one case at a time) but for ``wall_time``.
    """
    import pandas as pd

    if backend not in ("threads", "processes", "dask"):
        raise ValueError(f"backend: expected 'threads', 'processes' or 'dask', got {backend!r}")
    if isinstance(controllers, (str, _core.ControllerKind, _core.Controller)):
        controllers = (controllers,)
    if backend != "threads":
        for controller in controllers:
            check_picklable(controller, backend)
    cases = make_cases(base_scenario, grid, samples, seed, controllers, uncertainty)
    workers = workers or os.cpu_count() or 1
    rows: list[dict[str, Any]] = []
    bar = None
    if progress or (progress is None and len(cases) > 1 and _isatty()):
        from tqdm.auto import tqdm

        bar = tqdm(total=len(cases), unit="case", desc="sweep")

    def collect(batch_rows: list[dict[str, Any]]) -> None:
        rows.extend(batch_rows)
        if bar is not None:
            bar.update(len(batch_rows))

    width = _core.batch_lane_width() if batch else 1
    if batch:
        # cases of one controller next to each other, so that a chunk fills whole batches (the
        # rows are put back in case order at the end)
        cases = sorted(cases, key=lambda case: str(case["controller"]))
    if backend == "threads":
        # chunks of one batch width per task: each worker fills its vector lanes
        with ThreadPoolExecutor(max_workers=workers) as pool:
            for chunk_rows in pool.map(
                lambda c: run_cases(c, traces, batch), _batches(cases, width)
            ):
                collect(chunk_rows)
    elif backend == "processes":
        from concurrent.futures import ProcessPoolExecutor

        size = batch_size or width * math.ceil(len(cases) / (4 * workers) / width)
        with ProcessPoolExecutor(max_workers=workers) as pool:
            for batch_rows in pool.map(
                _run_batch,
                _batches(cases, size),
                itertools.repeat(traces),
                itertools.repeat(batch),
            ):
                collect(batch_rows)
    elif backend == "dask":
        collect_dask(cases, client, workers, batch_size, traces, collect, batch, width)
    else:
        raise ValueError(f"backend: expected 'threads', 'processes' or 'dask', got {backend!r}")
    if bar is not None:
        bar.close()
    frame = pd.DataFrame(rows).sort_values("case").set_index("case")
    frame.attrs["seed"] = seed
    frame.attrs["uncertainty"] = asdict(uncertainty) if uncertainty is not None else None
    frame.attrs["backend"] = backend
    frame.attrs["batch"] = bool(batch)
    return frame


def collect_dask(cases, client, workers, batch_size, traces, collect, batch=True, width=1) -> None:
    """Submit the cases in batches to a dask.distributed client and collect rows as they end."""
    from dask.distributed import Client, LocalCluster, as_completed

    own = client is None
    cluster = None
    if own:
        cluster = LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        )
        client = Client(cluster)
    try:
        n_workers = max(1, len(client.scheduler_info().get("workers", {})) or workers)
        # (by default whole batches of lanes per task)
        size = batch_size or width * math.ceil(len(cases) / (4 * n_workers) / width)
        futures = [
            client.submit(_run_batch, list(chunk), traces, batch, pure=False)
            for chunk in _batches(cases, size)
        ]
        for future in as_completed(futures):
            collect(future.result())
            future.release()
    finally:
        if own:
            client.close()
            cluster.close()


def _isatty() -> bool:
    import sys

    return bool(getattr(sys.stderr, "isatty", lambda: False)())
