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

import copy
import itertools
import re
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import asdict
from typing import Any

import numpy as np

from . import _core
from .controllers import ControllerLike, check_picklable, controller_label, fresh_controller
from .runner import check_backend, map_chunks, run_loops, workers_from
from .scenarios import scenario_from_dict, scenario_to_dict
from .uncertainty import Uncertainty, perturb

__all__ = [
    "Uncertainty",
    "perturb",
    "sweep",
    "load_sweep",
    "make_cases",
    "iter_cases",
    "run_case",
    "run_cases",
]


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


def _check_sweep(grid, samples, controllers) -> tuple[dict, list, list[str]]:
    grid = dict(grid or {})
    for path, values in grid.items():
        if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
            raise ValueError(f"grid[{path!r}]: expected a sequence of values")
    if samples < 1:
        raise ValueError(f"samples: must be >= 1, got {samples}")
    if isinstance(controllers, (str, _core.ControllerKind, _core.Controller)):
        controllers = (controllers,)
    controllers = list(controllers)
    labels = [controller_label(controller) for controller in controllers]
    if len(set(labels)) != len(labels):
        raise ValueError(
            f"controllers: two controllers share a name in {labels!r}; give each a distinct name()"
        )
    return grid, controllers, labels


def iter_cases(
    base: _core.Scenario,
    grid: Mapping[str, Sequence[Any]] | None = None,
    samples: int = 1,
    seed: int = 0,
    controllers: Sequence[ControllerLike] = ("nfrlc",),
    uncertainty: Uncertainty | None = None,
    by_controller: bool = False,
) -> Iterator[dict[str, Any]]:
    """The cases of :func:`make_cases`, made one at a time (the memory of a long sweep stays
    flat). In case order; with ``by_controller`` the cases of each controller (by name) next
    to each other, each group in case order (how :func:`sweep` fills whole batches of lanes).
    Case ``c`` of grid point ``p``, sample ``k`` and controller ``i`` (of ``n``) is
    ``(p * samples + k) * n + i``; its seed is child ``p * samples + k`` of
    ``numpy.random.SeedSequence(seed)``."""
    grid, controllers, labels = _check_sweep(grid, samples, controllers)
    points = list(itertools.product(*grid.values())) if grid else [()]
    order = range(len(controllers))
    if by_controller:
        order = sorted(order, key=lambda i: labels[i])  # type: ignore[assignment]
        groups: Iterable[Sequence[int]] = [[i] for i in order]
    else:
        groups = [list(order)]
    for group in groups:
        for p, point in enumerate(points):
            for k in range(samples):
                # the same child as SeedSequence(seed).spawn(n)[p * samples + k]
                sequence = np.random.SeedSequence(seed, spawn_key=(p * samples + k,))
                scenario = base.copy()
                for path, value in zip(grid, point):
                    _set_path(scenario, path, value)
                if uncertainty is not None:
                    scenario = perturb(scenario, uncertainty, sequence)
                as_dict = scenario_to_dict(scenario)
                for i in group:
                    case = {
                        "case": (p * samples + k) * len(controllers) + i,
                        "point": p,
                        "sample": k,
                        "seed_entropy": int(sequence.entropy),
                        "seed_spawn_key": tuple(sequence.spawn_key),
                        "controller": labels[i],
                        "inputs": {path: _plain(value) for path, value in zip(grid, point)},
                        "scenario": as_dict if len(group) == 1 else copy.deepcopy(as_dict),
                    }
                    if not isinstance(controllers[i], (str, _core.ControllerKind)):
                        case["controller_object"] = controllers[i]  # a fresh copy per run
                    yield case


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
    return list(iter_cases(base, grid, samples, seed, controllers, uncertainty))


def _plain(value: Any) -> Any:
    if isinstance(value, (np.ndarray, tuple)):
        return np.asarray(value).tolist() if isinstance(value, np.ndarray) else list(value)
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
    store: Any = None,
) -> list[dict[str, Any]]:
    """The rows of several cases, the batchable ones several at once in the lanes of the vector
    units (:func:`auvfunnel.runner.run_loops`); the rows are those of :func:`run_case`, bit for
    bit (but for ``wall_time``, a batched case's share of its batch). ``workers``: C++ threads
    (default 1, the calling thread: what each worker of :func:`sweep` runs; None: one per
    CPU). ``store`` (a folder): as :func:`sweep`'s, each row is written there as it ends and a
    second call with the same cases runs only those not stored (a store written for another
    list of cases is refused); the rows are then read back from it, in the order of ``cases``."""
    if store is not None:
        return _run_cases_stored(cases, trace_every, batch, workers, store)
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


def _run_cases_stored(cases, trace_every, batch, workers, store) -> list[dict[str, Any]]:
    from .store import SweepStore, case_key, content_key

    cases = list(cases)
    # a case's place is part of its key: the same case given twice is two rows
    keys = [content_key([case_key(case), i]) for i, case in enumerate(cases)]
    definition = {"cases_sha256": content_key(keys), "count": len(cases), "traces": trace_every}
    opened = SweepStore.open(store, "cases", definition)
    positioned = [(key, (i, case)) for i, (key, case) in enumerate(zip(keys, cases))]
    width = _core.batch_lane_width() if batch else 1
    run_durable(
        _run_positioned,
        positioned,
        (trace_every, batch),
        opened,
        len(cases),
        order=lambda item: item[0],
        on_crash=lambda item, message: _crashed_row(item[1], message),
        workers=workers,
        backend="threads",
        client=None,
        lanes=width,
        chunk=None,
        progress=False,
        desc="run_cases",
    )
    return SweepStore.read(store).rows(traces=True)


def _run_positioned(items, trace_every: int = 0, batch: bool = True) -> list[dict[str, Any]]:
    return run_cases([case for _, case in items], trace_every, batch)


def _run_batch(
    cases: Sequence[Mapping[str, Any]], trace_every: int = 0, batch: bool = True
) -> list[dict[str, Any]]:
    return run_cases(cases, trace_every, batch)


def _batchable(controller: Any) -> bool:
    from .registry import NAMES

    return isinstance(controller, (_core.ControllerKind, _core.BuiltinController)) or (
        isinstance(controller, str) and controller in NAMES
    )


def _crashed_row(case: Mapping[str, Any], message: str) -> dict[str, Any]:
    """The row of a case whose process died (status ``crashed``)."""
    row = _row_head(case)
    row.update(status="crashed", message=message)
    return row


def _definition(base, grid, samples, seed, labels, controllers, uncertainty, traces) -> dict:
    from .store import content_key, controller_description

    return {
        "base_scenario_sha256": content_key(scenario_to_dict(base)),
        "grid": {path: [_plain(v) for v in values] for path, values in grid.items()},
        "samples": int(samples),
        "seed": int(seed),
        "controllers": [
            {"name": label, "description": controller_description(controller)}
            for label, controller in zip(labels, controllers)
        ],
        "uncertainty": asdict(uncertainty) if uncertainty is not None else None,
        "traces": int(traces),
    }


def _interrupted(what: str, stored: int, total: int, path: Any) -> KeyboardInterrupt:
    return KeyboardInterrupt(
        f"{what} interrupted: {stored} of {total} cases are stored in {path}; run the same "
        "call again to finish the rest"
    )


COMPACT_ABOVE = 256
"""A finished stored run with more fragments than this is merged into one
(:meth:`auvfunnel.store.SweepStore.compact`)."""


def run_durable(
    fn: Any,
    keyed_items: Iterable[tuple[str, Any]],
    args: tuple,
    store: Any,
    total: int,
    *,
    order: Any,
    on_crash: Any,
    workers: int | None,
    backend: str,
    client: Any,
    lanes: int,
    chunk: int | None,
    progress: bool | None,
    desc: str,
) -> None:
    """Run the ``(key, item)`` pairs whose key ``store`` (a :class:`~auvfunnel.store.SweepStore`)
    lacks, in chunks on ``backend``, and store every chunk's rows as it ends (row ``i`` of a
    chunk under its item's key, at place ``order(item)``). The progress bar starts from the
    cases already stored; Ctrl-C raises a KeyboardInterrupt saying what is stored where."""
    from .runner import _bar, chunk_size, stream_chunks

    with store.writing():
        stored = store.keys()
        missing = max(0, total - len(stored))
        size = chunk_size(missing, workers, backend, client, lanes, chunk)

        def chunks():
            part: list = []
            index = 0
            for key, item in keyed_items:
                if key in stored:
                    continue
                part.append((key, item))
                if len(part) == size:
                    yield index, part
                    index, part = index + 1, []
            if part:
                yield index, part

        def sink(index, part, rows):
            for (_, item), row in zip(part, rows):
                row["_order"] = order(item)
            store.write(rows, [key for key, _ in part])

        bar = _bar(progress, total, min(len(stored), total), desc, "case")
        try:
            stream_chunks(
                _keyed,
                chunks(),
                (fn, args),
                sink=sink,
                workers=workers,
                backend=backend,
                client=client,
                on_crash=(lambda pair, message: on_crash(pair[1], message)),
                bar=bar,
            )
        except KeyboardInterrupt:
            raise _interrupted(desc, store.stored_count, total, store.path) from None
        finally:
            if bar is not None:
                bar.close()
        if store.stored_count >= total and store.fragment_count() > COMPACT_ABOVE:
            store.compact()  # a finished long run reads back from one fragment


def _keyed(part: Sequence[tuple[str, Any]], fn: Any, args: tuple) -> list:
    return fn([item for _, item in part], *args)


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
    store: Any = None,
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

    ``store`` (a folder): every finished case's row is written there as it arrives
    (:mod:`auvfunnel.store`), and the same call with the same folder runs only the cases not
    stored yet; the result is then read back from the store (:func:`load_sweep`), equal to an
    uninterrupted run's in every column but ``wall_time``. A store written by another package
    version or for other arguments is refused (:class:`~auvfunnel.store.StoreMismatchError`
    naming what differs). Ctrl-C starts no new case and raises KeyboardInterrupt saying how many
    cases are stored where; a full disk or a read-only folder raises
    :class:`~auvfunnel.store.StoreWriteError` naming the path. Without a store the rows are
    kept in memory until the end.

    Under "processes" (and "dask") a case that takes its process down (``os._exit``, an abort,
    a crash of native code) is a row with status ``crashed``; the pool is rebuilt and every
    other case completes.
    """
    import pandas as pd

    check_backend(backend)
    workers = workers_from("sweep", workers)
    grid, controllers, labels = _check_sweep(grid, samples, controllers)
    if backend != "threads":
        for controller in controllers:
            check_picklable(controller, backend)
    # lanes only help the built-in laws; others run one by one, so a chunk of one case each
    # (stored as soon as it ends)
    width = _core.batch_lane_width() if batch and any(map(_batchable, controllers)) else 1
    if store is not None:
        from .store import SweepStore, case_key

        definition = _definition(
            base_scenario, grid, samples, seed, labels, controllers, uncertainty, traces
        )
        opened = SweepStore.open(store, "sweep", definition)
        total = len(list(itertools.product(*grid.values())) if grid else [()]) * samples
        total *= len(controllers)
        cases = iter_cases(
            base_scenario, grid, samples, seed, controllers, uncertainty, by_controller=batch
        )
        run_durable(
            _run_batch,
            ((case_key(case), case) for case in cases),
            (traces, batch),
            opened,
            total,
            order=lambda case: case["case"],
            on_crash=_crashed_row,
            workers=workers,
            backend=backend,
            client=client,
            lanes=width,
            chunk=batch_size,
            progress=progress,
            desc="sweep",
        )
        frame = load_sweep(store)
    else:
        cases = make_cases(base_scenario, grid, samples, seed, controllers, uncertainty)
        if batch:
            # cases of one controller next to each other, so that a chunk fills whole batches
            # (the rows are put back in case order at the end)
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
            on_crash=_crashed_row,
        )
        frame = pd.DataFrame(rows).sort_values("case").set_index("case")
        frame.attrs["seed"] = seed
        frame.attrs["uncertainty"] = asdict(uncertainty) if uncertainty is not None else None
    frame.attrs["backend"] = backend
    frame.attrs["batch"] = bool(batch)
    return frame


def load_sweep(path: Any, traces: bool = True, keys: bool = False):
    """The DataFrame of the sweep stored at ``path`` (``sweep(..., store=path)``), as
    :func:`sweep` returns it, with the cases stored so far (``frame.attrs["cases_total"]``: how
    many the sweep has; ``attrs["complete"]``). ``traces``: read the ``trace`` column back;
    ``keys``: add each case's key (column ``key``). Damaged fragments are moved aside with a
    warning and left out (a resume runs their cases again)."""
    import pandas as pd

    from .store import SweepStore

    opened = SweepStore.read(path)
    if opened.manifest.get("kind") != "sweep":
        rows = opened.rows(traces)
        return pd.DataFrame(rows)
    rows = opened.rows(traces, keys=keys)
    definition = opened.definition
    frame = pd.DataFrame(rows)
    if len(frame):
        frame = frame.sort_values("case").set_index("case")
    grid = definition.get("grid") or {}
    total = int(np.prod([len(v) for v in grid.values()])) if grid else 1
    total *= int(definition["samples"]) * len(definition["controllers"])
    frame.attrs["seed"] = definition["seed"]
    frame.attrs["uncertainty"] = definition["uncertainty"]
    frame.attrs["store"] = str(opened.path)
    frame.attrs["cases_total"] = total
    frame.attrs["complete"] = len(frame) == total
    return frame


def collect_dask(cases, client, workers, batch_size, traces, collect, batch=True, width=1) -> None:
    """Deprecated (use ``sweep(..., backend="dask")`` or :func:`auvfunnel.runner.map_chunks`):
    submit the cases in batches to a dask.distributed client and pass the rows of each batch
    to ``collect`` as it ends."""
    import warnings

    from .runner import chunk_size, stream_chunks

    warnings.warn(
        "auvfunnel.sweep.collect_dask is deprecated: use sweep(..., backend='dask') or "
        "auvfunnel.runner.map_chunks(..., backend='dask'); it will be removed in the next release",
        DeprecationWarning,
        stacklevel=2,
    )

    cases = list(cases)
    size = chunk_size(len(cases), workers, "dask", client, width, batch_size)
    parts = [cases[i : i + size] for i in range(0, len(cases), size)]
    stream_chunks(
        _run_batch,
        enumerate(parts),
        (traces, batch),
        sink=lambda key, part, rows: collect(rows),
        workers=workers,
        backend="dask",
        client=client,
    )
