"""How runs are spread over workers: one vocabulary, one implementation for every runner.

Every function of the package that runs several closed loops (:func:`auvfunnel.simulate_batch`,
:func:`auvfunnel.comparison.run_many` and :func:`auvfunnel.compare`,
:func:`auvfunnel.sweep.run_cases` and :func:`auvfunnel.sweep.sweep`, the studies of
:mod:`auvfunnel.paper`) takes the knobs below that it can use, with these meanings:

* ``workers: int | None``: how many run at once; ``None`` one per CPU, ``1`` the calling thread
  only (serial);
* ``backend``: ``"threads"`` (native threads of this process: the C++ core releases the GIL),
  ``"processes"`` (a process pool) or ``"dask"`` (a ``dask.distributed`` client), where rows are
  made in the workers (:func:`auvfunnel.sweep.sweep`, the studies);
* ``batch: bool``: batchable runs (built-in law, continuous mode, no thrusters) go several at
  once in the lanes of the vector units (:func:`auvfunnel.batch_lane_width` per batch);
* ``progress: bool | None``: a tqdm bar (None: only on a terminal, for more than one task).

None of them changes a number: every run owns its scenario and controller, so each result is
bit for bit the one of :func:`auvfunnel.simulate` (``wall_time`` aside, which a batched run
shares with its batch). The former knobs ``parallel`` (a bool) and ``threads`` are still
accepted for one release, with a :class:`DeprecationWarning` naming ``workers``.

Two functions do the work: :func:`run_loops` runs closed loops in this process (C++ threads,
lanes) and :func:`map_chunks` spreads chunks of tasks over a backend.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Callable, Sequence
from typing import Any

from . import _core

__all__ = [
    "BACKENDS",
    "check_workers",
    "check_backend",
    "resolve_workers",
    "workers_from",
    "run_loops",
    "map_chunks",
]

BACKENDS = ("threads", "processes", "dask")
"""Where :func:`map_chunks` runs its chunks."""

_UNSET: Any = object()


def check_workers(workers: Any) -> int | None:
    """``workers`` validated: None or an int >= 1 (ValueError naming the bad value)."""
    if workers is None:
        return None
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(
            f"workers: must be None (one per CPU) or an int >= 1 (1 = serial), got {workers!r}"
        )
    return int(workers)


def check_backend(backend: Any) -> str:
    """``backend`` validated: one of :data:`BACKENDS` (ValueError otherwise)."""
    if backend not in BACKENDS:
        raise ValueError(f"backend: expected 'threads', 'processes' or 'dask', got {backend!r}")
    return backend


def resolve_workers(workers: int | None, tasks: int | None = None) -> int:
    """The number of workers to start: ``workers`` (None: the CPU count), at most ``tasks``."""
    count = check_workers(workers) or os.cpu_count() or 1
    if tasks is not None:
        count = min(count, max(1, tasks))
    return count


def _warn(where: str, old: str, new: str, stacklevel: int) -> None:
    warnings.warn(
        f"{where}: {old} is deprecated, use {new} (workers=None: one per CPU, workers=1: "
        "serial); the old knob will be removed in the next release",
        DeprecationWarning,
        stacklevel=stacklevel + 1,
    )


def workers_from(
    where: str,
    workers: Any = None,
    *,
    parallel: Any = _UNSET,
    threads: Any = _UNSET,
    stacklevel: int = 3,
) -> int | None:
    """``workers`` of a runner that used to take ``parallel`` (a bool) or ``threads``.

    A bool given as ``workers`` (the former positional ``parallel``), ``parallel=`` or
    ``threads=`` is mapped (``True`` -> None, ``False`` -> 1, ``threads`` as is) with a
    :class:`DeprecationWarning` naming ``workers``; ``stacklevel`` points it at the caller of
    ``where``. Giving both the old and the new knob is a ValueError.
    """
    if isinstance(workers, bool):
        _warn(where, f"a bool for workers (the former parallel={workers})", "workers", stacklevel)
        workers = None if workers else 1
    if parallel is not _UNSET:
        if workers is not None:
            raise ValueError(f"{where}: give workers or the deprecated parallel, not both")
        _warn(where, f"parallel={parallel!r}", "workers", stacklevel)
        workers = None if parallel else 1
    if threads is not _UNSET:
        if workers is not None:
            raise ValueError(f"{where}: give workers or the deprecated threads, not both")
        _warn(where, f"threads={threads!r}", "workers", stacklevel)
        workers = threads
    return check_workers(workers)


def run_loops(loops: Sequence[_core.ClosedLoop], workers: int | None = None, batch: bool = True):
    """Run every :class:`ClosedLoop` to its end in this process (:func:`auvfunnel.run_batch`).

    ``workers`` C++ threads (None: one per CPU; 1: the calling thread), the GIL released;
    with ``batch`` the batchable loops run in the lanes of the vector units, grouped by
    :func:`auvfunnel.batch_compatible`. Each loop then holds what its ``run()`` alone leaves.
    """
    settings = _core.BatchSettings()
    workers = check_workers(workers)
    settings.threads = 0 if workers is None else workers
    settings.batch = bool(batch)
    _core.run_batch(list(loops), settings)


def _want_progress(progress: bool | None, tasks: int) -> bool:
    if progress is not None:
        return bool(progress)
    import sys

    return tasks > 1 and bool(getattr(sys.stderr, "isatty", lambda: False)())


def _chunks(items: Sequence[Any], size: int) -> list[Sequence[Any]]:
    return [items[i : i + size] for i in range(0, len(items), size)]


def _chunk_size(items: int, workers: int, lanes: int, chunk: int | None) -> int:
    # by default whole batches of lanes, about four chunks per worker
    return chunk or lanes * math.ceil(items / (4 * workers) / lanes)


def map_chunks(
    fn: Callable[..., list],
    items: Sequence[Any],
    args: tuple = (),
    *,
    workers: int | None = None,
    backend: str = "threads",
    client: Any = None,
    lanes: int = 1,
    chunk: int | None = None,
    progress: bool | None = None,
    desc: str = "run",
    unit: str = "case",
) -> list:
    """``fn(chunk, *args)`` over chunks of ``items`` on ``backend``; the outputs in item order.

    ``fn`` returns one output per item of its chunk. Chunks: with ``"threads"`` ``lanes`` items
    each (one batch of vector lanes per task); with ``"processes"`` and ``"dask"`` ``chunk``
    items, by default whole batches of ``lanes`` with about four chunks per worker (``fn`` and
    the items must pickle). ``workers``: threads or processes (None: one per CPU), or the
    worker processes of the ``LocalCluster`` started when ``client`` is None (``"dask"``).
    ``progress`` counts items on a tqdm bar.
    """
    check_backend(backend)
    items = list(items)
    workers = check_workers(workers)
    bar = None
    if items and _want_progress(progress, len(items)):
        from tqdm.auto import tqdm

        bar = tqdm(total=len(items), unit=unit, desc=desc)

    def done(rows: list) -> list:
        if bar is not None:
            bar.update(len(rows))
        return rows

    try:
        if backend == "threads":
            chunks = _chunks(items, max(1, lanes))
            count = resolve_workers(workers, len(chunks))
            if count <= 1:
                outputs = [done(fn(part, *args)) for part in chunks]
            else:
                from concurrent.futures import ThreadPoolExecutor

                with ThreadPoolExecutor(max_workers=count) as pool:
                    outputs = [done(rows) for rows in pool.map(lambda p: fn(p, *args), chunks)]
        elif backend == "processes":
            import itertools
            from concurrent.futures import ProcessPoolExecutor

            count = resolve_workers(workers)
            chunks = _chunks(items, _chunk_size(len(items), count, lanes, chunk))
            with ProcessPoolExecutor(max_workers=count) as pool:
                mapped = pool.map(fn, chunks, *(itertools.repeat(a) for a in args))
                outputs = [done(rows) for rows in mapped]
        else:
            outputs = _map_dask(fn, items, args, workers, client, lanes, chunk, done)
    finally:
        if bar is not None:
            bar.close()
    return [row for rows in outputs for row in rows]


def _map_dask(fn, items, args, workers, client, lanes, chunk, done) -> list:
    """Chunks submitted to a dask.distributed client, collected as they end (in item order)."""
    from dask.distributed import Client, LocalCluster, as_completed

    own = client is None
    cluster = None
    if own:
        cluster = LocalCluster(
            n_workers=resolve_workers(workers),
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
        )
        client = Client(cluster)
    try:
        n_workers = max(
            1, len(client.scheduler_info().get("workers", {})) or resolve_workers(workers)
        )
        chunks = _chunks(items, _chunk_size(len(items), n_workers, lanes, chunk))
        outputs: list = [None] * len(chunks)
        futures = {
            client.submit(fn, list(part), *args, pure=False): i for i, part in enumerate(chunks)
        }
        for future in as_completed(list(futures)):
            outputs[futures[future]] = done(future.result())
            future.release()
    finally:
        if own:
            client.close()
            cluster.close()
    return outputs
