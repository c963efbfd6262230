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
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict
from typing import Any

import numpy as np

from . import _core
from .controllers import ControllerLike, check_picklable, controller_label, fresh_controller
from .runner import check_backend, map_chunks, run_loops, workers_from
from .scenarios import scenario_from_dict, scenario_to_dict
from .uncertainty import Uncertainty, perturb

__all__ = ["Uncertainty", "perturb", "sweep", "make_cases", "run_case", "run_cases"]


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
    """Run one case and return its row: inputs, status and the docs/spec.md §6 metrics (never raises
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
    cases: Sequence[Mapping[str, Any]],
    trace_every: int = 0,
    batch: bool = True,
    workers: int | None = 1,
) -> list[dict[str, Any]]:
    """The rows of several cases, the batchable ones several at once in the lanes of the vector
    units (:func:`auvfunnel.runner.run_loops`); the rows are those of :func:`run_case`, bit for
    bit (but for ``wall_time``, a batched case's share of its batch). ``workers``: C++ threads
    (default 1, the calling thread: what each worker of :func:`sweep` runs; None: one per
    CPU)."""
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
    run_loops(loops, workers_from("run_cases", workers), batch)
    for loop, (i, row) in zip(loops, pending):
        rows[i] = _finish_row(row, Result.from_loop(loop), trace_every)
    return rows  # type: ignore[return-value]


def _run_batch(
    cases: Sequence[Mapping[str, Any]], trace_every: int = 0, batch: bool = True
) -> list[dict[str, Any]]:
    return run_cases(cases, trace_every, batch)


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
    docs/spec.md §6 metrics of :func:`auvfunnel.metrics.summary` and ``min_margin_<axis>``. With
    ``traces=k`` each row also keeps e, the funnel and tau_s decimated by k (column ``trace``).
    The knobs are those of :mod:`auvfunnel.runner`: ``backend`` "threads" (default),
    "processes" or "dask" (``client`` a ``dask.distributed.Client``; a ``LocalCluster`` of
    ``workers`` processes is started when None); ``workers`` (None: one per CPU; 1: serial);
    ``batch_size`` cases per task of "processes" and "dask" (default: whole batches of lanes,
    about four tasks per worker); ``progress`` a tqdm bar (None: on a terminal).
    ``controllers``: names, controller objects (each case runs its own deep copy) or factories;
    for "processes" and "dask" they must pickle (checked before any case runs: TypeError).
    ``batch`` (default True): on every backend each worker runs its cases several at once in
    the lanes of the vector units (:func:`auvfunnel.simulate_batch`), with the same rows as
    ``batch=False`` (one case at a time) but for ``wall_time``.
    """
    import pandas as pd

    check_backend(backend)
    workers = workers_from("sweep", workers)
    if isinstance(controllers, (str, _core.ControllerKind, _core.Controller)):
        controllers = (controllers,)
    if backend != "threads":
        for controller in controllers:
            check_picklable(controller, backend)
    cases = make_cases(base_scenario, grid, samples, seed, controllers, uncertainty)
    width = _core.batch_lane_width() if batch else 1
    if batch:
        # cases of one controller next to each other, so that a chunk fills whole batches (the
        # rows are put back in case order at the end)
        cases = sorted(cases, key=lambda case: str(case["controller"]))
    rows = map_chunks(
        _run_batch,
        cases,
        (traces, batch),
        workers=workers,
        backend=backend,
        client=client,
        lanes=width,
        chunk=batch_size,
        progress=progress,
        desc="sweep",
    )
    frame = pd.DataFrame(rows).sort_values("case").set_index("case")
    frame.attrs["seed"] = seed
    frame.attrs["uncertainty"] = asdict(uncertainty) if uncertainty is not None else None
    frame.attrs["backend"] = backend
    frame.attrs["batch"] = bool(batch)
    return frame


def collect_dask(cases, client, workers, batch_size, traces, collect, batch=True, width=1) -> None:
    """Deprecated (use ``sweep(..., backend="dask")`` or :func:`auvfunnel.runner.map_chunks`):
    submit the cases in batches to a dask.distributed client and pass the rows of each batch
    to ``collect`` as it ends."""
    import warnings

    from .runner import _map_dask

    warnings.warn(
        "auvfunnel.sweep.collect_dask is deprecated: use sweep(..., backend='dask') or "
        "auvfunnel.runner.map_chunks(..., backend='dask'); it will be removed in the next release",
        DeprecationWarning,
        stacklevel=2,
    )

    def done(rows):
        collect(rows)
        return rows

    _map_dask(_run_batch, list(cases), (traces, batch), workers, client, width, batch_size, done)
