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

import contextlib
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
    on_crash: Callable[[Any, str], Any] | None = None,
) -> list:
    """``fn(chunk, *args)`` over chunks of ``items`` on ``backend``; the outputs in item order.

    ``fn`` returns one output per item of its chunk. Chunks: with ``"threads"`` ``lanes`` items
    each (one batch of vector lanes per task); with ``"processes"`` and ``"dask"`` ``chunk``
    items, by default whole batches of ``lanes`` with about four chunks per worker (``fn`` and
    the items must pickle). ``workers``: threads or processes (None: one per CPU), or the
    worker processes of the ``LocalCluster`` started when ``client`` is None (``"dask"``).
    ``progress`` counts items on a tqdm bar. ``on_crash(item, message)``: the output of an item
    whose process died (see :func:`stream_chunks`); None: such a death raises.
    """
    check_backend(backend)
    items = list(items)
    workers = check_workers(workers)
    size = chunk_size(len(items), workers, backend, client, lanes, chunk)
    parts = _chunks(items, size)
    outputs: dict = {}

    def keep(key: Any, part: Sequence[Any], rows: list) -> None:
        outputs[key] = rows  # key: (chunk index, offset in the chunk)

    bar = _bar(progress, len(items), 0, desc, unit)
    try:
        stream_chunks(
            fn,
            enumerate(parts),
            args,
            sink=keep,
            workers=resolve_workers(workers, len(parts)) if backend == "threads" else workers,
            backend=backend,
            client=client,
            on_crash=on_crash,
            bar=bar,
        )
    finally:
        if bar is not None:
            bar.close()
    return [row for key in sorted(outputs) for row in outputs[key]]


def _bar(progress: bool | None, total: int, initial: int, desc: str, unit: str):
    if total <= initial or not _want_progress(progress, total - initial):
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, initial=initial, unit=unit, desc=desc)


def chunk_size(
    items: int, workers: int | None, backend: str, client: Any, lanes: int, chunk: int | None
) -> int:
    """Items per task: ``lanes`` on threads; else ``chunk``, by default whole batches of
    ``lanes`` with about four chunks per worker (of the Dask client where one is given)."""
    if backend == "threads":
        return max(1, lanes)
    count = resolve_workers(workers)
    if backend == "dask" and client is not None:
        count = max(1, len(client.scheduler_info().get("workers", {})) or count)
    return max(1, _chunk_size(max(1, items), count, max(1, lanes), chunk))


def _ignore_sigint() -> None:  # a process worker: Ctrl-C is the driver's to handle
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


class WorkerCrash(RuntimeError):
    """A worker process died while it ran a task (and no ``on_crash`` was given)."""


def stream_chunks(
    fn: Callable[..., list],
    chunks: Any,
    args: tuple = (),
    *,
    sink: Callable[[int, Sequence[Any], list], None],
    workers: int | None = None,
    backend: str = "threads",
    client: Any = None,
    on_crash: Callable[[Any, str], Any] | None = None,
    bar: Any = None,
    in_flight: int | None = None,
) -> None:
    """Run ``fn(part, *args)`` for every ``(index, part)`` of the iterable ``chunks`` and hand
    each result to ``sink(key, part, outputs)`` in this thread as soon as it ends; ``key`` is
    ``(index, offset)``, the part being ``chunk[offset:offset + len(part)]`` (a chunk is split
    only to find an item that kills its process, below).

    Memory stays bounded: ``chunks`` is consumed lazily, at most ``in_flight`` (default twice
    the workers; with "processes" at most one per worker, since the pool hands each worker a
    task ahead) parts are submitted at once, and nothing is kept once ``sink`` returned.

    Faults:

    * **Ctrl-C** (in the main thread): no new part starts (those submitted but not yet handed
      to a worker are cancelled); the parts already running end and go to ``sink``
      ("threads" and "processes": their workers ignore SIGINT; "dask": unfinished parts are
      cancelled); then KeyboardInterrupt propagates. A second Ctrl-C stops at once (a process
      pool's workers are terminated; running threads end on their own).
    * **A process that dies** ("processes": ``os._exit``, an abort, a segfault; "dask": a task
      that killed its workers until Dask gave up, ``KilledWorker``): the pool is rebuilt; the
      parts that had not started are submitted again as they were, those that were running are
      split in halves and run again (bisection), down to single items that run alone, so that
      the item that kills its process is found; its output is ``on_crash(item, message)``
      (None: a :class:`WorkerCrash` is raised). A Dask worker lost for another reason is
      Dask's to handle: it reschedules the task on another worker.
    * **An exception from sink** (e.g. the store's disk is full): nothing new starts, the
      running parts end unread, the exception propagates.
    """
    check_backend(backend)
    if backend == "dask":
        _stream_dask(fn, chunks, args, sink, workers, client, on_crash, bar, in_flight)
    else:
        _stream_pool(fn, chunks, args, sink, workers, backend, on_crash, bar, in_flight)


class _Interrupts:
    """While active (in the main thread only), the first Ctrl-C sets ``requested`` instead of
    raising where the driver happens to be (half-way through storing a chunk, say); a second
    one raises KeyboardInterrupt at once."""

    def __init__(self) -> None:
        self.requested = False
        self._previous: Any = None

    def __enter__(self) -> _Interrupts:
        import signal
        import threading

        if threading.current_thread() is threading.main_thread():
            current = signal.getsignal(signal.SIGINT)
            if current is signal.default_int_handler:
                self._previous = current

                def handler(signum, frame):
                    self.requested = True
                    signal.signal(signal.SIGINT, signal.default_int_handler)

                signal.signal(signal.SIGINT, handler)
        return self

    def __exit__(self, *exc: Any) -> None:
        import signal

        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)


def _stream_pool(fn, chunks, args, sink, workers, backend, on_crash, bar, in_flight) -> None:
    from collections import deque
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, ThreadPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    count = resolve_workers(workers)
    processes = backend == "processes"
    limit = in_flight or 2 * count
    if processes:
        # a process pool hands each worker one task ahead (its call queue): with at most one
        # part per worker in flight, a part not started is always one that can be cancelled
        limit = min(limit, count)

    def new_pool():
        if processes:
            return ProcessPoolExecutor(max_workers=count, initializer=_ignore_sigint)
        return ThreadPoolExecutor(max_workers=count)

    def deliver(key, part, rows):
        sink(key, part, rows)
        if bar is not None:
            bar.update(len(part))

    # tasks are (key, part), key = (chunk index, offset of the part in its chunk): after a
    # worker process died, a part that was running is split in halves to find the item that
    # kills its process (bisection), a part that had not started is submitted again as it was
    iterator = (((index, 0), part) for index, part in chunks)
    retry: deque = deque()  # parts to submit before the iterator's
    alone: deque = deque()  # single items that were running when a process died
    pending: dict = {}
    started: set = set()  # futures of ``pending`` seen running (handed to a worker)
    requeued: set = set()  # keys of parts submitted again after a break
    pool = [new_pool()]
    interrupts = _Interrupts()

    def cancel_queued() -> None:
        """Cancel the parts not handed to a worker yet (they leave ``pending``)."""
        for future in [f for f in pending if f.cancel()]:
            del pending[future]

    def next_task():
        if retry:
            return retry.popleft()
        return next(iterator, None)

    def broke() -> None:
        """The pool broke: keep what finished, split what was running, requeue the rest."""
        wait(list(pending))  # a broken pool reports every future
        failed = [f for f in pending if f.exception() is not None]
        # a part that died before it was seen running is a suspect too when no other was seen
        # (and a part that failed twice without being seen running is one)
        suspects = {f for f in failed if f in started or pending[f][0] in requeued}
        suspects = suspects or set(failed)
        for future, (key, part) in list(pending.items()):
            if future.exception() is None:
                deliver(key, part, future.result())
            elif future in suspects and len(part) > 1:
                half = len(part) // 2
                retry.appendleft(((key[0], key[1] + half), part[half:]))
                retry.appendleft(((key[0], key[1]), part[:half]))
            elif future in suspects:
                alone.append((key, part))
            else:
                retry.append((key, part))
                requeued.add(key)
        pending.clear()
        started.clear()
        pool[0].shutdown(wait=True, cancel_futures=True)
        pool[0] = new_pool()

    def run_alone() -> None:
        """Each suspect item alone in the pool: the one that kills its process is a crash."""
        while alone and not interrupts.requested:
            key, part = alone.popleft()
            try:
                rows = pool[0].submit(fn, part, *args).result()
            except BrokenProcessPool as error:
                if on_crash is None:
                    raise WorkerCrash(
                        f"a worker process died while it ran {part[0]!r}: {error}"
                    ) from None
                rows = [on_crash(part[0], _crash_message(error))]
                pool[0].shutdown(wait=True, cancel_futures=True)
                pool[0] = new_pool()
            deliver(key, part, rows)

    try:
        with interrupts:
            held = None  # a task that could not be submitted (the pool broke meanwhile)
            while True:
                if interrupts.requested:
                    # no new part starts: cancel those not handed to a worker yet
                    cancel_queued()
                    retry.clear()
                    alone.clear()
                    held = None
                broken = False
                if alone and not pending:
                    run_alone()
                    continue
                while len(pending) < limit and not interrupts.requested and not alone:
                    task = held if held is not None else next_task()
                    if task is None:
                        break
                    try:
                        future = pool[0].submit(fn, task[1], *args)
                    except BrokenProcessPool:
                        held, broken = task, True
                        break
                    held = None
                    pending[future] = task
                if not pending and not broken and not alone:
                    break
                if pending:
                    # A Ctrl-C that lands in a worker thread (as it may: any thread takes a
                    # process's signal) is seen here only when this wait returns: 50 ms.
                    done, _ = wait(list(pending), timeout=0.05, return_when=FIRST_COMPLETED)
                    if interrupts.requested:
                        # cancel the queued parts before storing what finished (a store's
                        # write takes long enough for a free worker to begin one more)
                        cancel_queued()
                    # the futures of ``pending`` seen running: never one that left it (a
                    # finished future holds its rows; a long sweep's memory)
                    started.intersection_update(pending)
                    started.update(f for f in pending if f.running())
                    for future in done:
                        key, part = pending[future]
                        if future.cancelled():
                            del pending[future]
                            continue
                        try:
                            rows = future.result()
                        except BrokenProcessPool:
                            broken = True
                            continue
                        deliver(key, part, rows)
                        del pending[future]
                if broken:
                    if held is not None:
                        retry.appendleft(held)
                        held = None
                    broke()
            if interrupts.requested:
                raise KeyboardInterrupt
    except KeyboardInterrupt:
        # After the first Ctrl-C in the main thread the loop above let the running parts end
        # and stored them: this is a second Ctrl-C (stop at once). Raised directly (a driver
        # outside the main thread): no new part starts, those running end and are stored.
        for future in pending:
            future.cancel()
        if not interrupts.requested:
            try:
                for future, (key, part) in pending.items():
                    if not future.cancelled():
                        try:
                            rows = future.result()
                        except Exception:  # noqa: BLE001 - a part that failed is not stored
                            continue
                        deliver(key, part, rows)
            except KeyboardInterrupt:
                pass  # Ctrl-C again: stop waiting
        _stop(pool[0], processes)
        raise
    except BaseException:
        for future in pending:
            future.cancel()
        pool[0].shutdown(wait=True, cancel_futures=True)
        raise
    pool[0].shutdown(wait=True)


def _stop(pool: Any, processes: bool) -> None:
    """Shut ``pool`` down without waiting; a process pool's workers are terminated (they
    ignore SIGINT), a thread pool's running tasks end on their own."""
    if processes:
        for process in list(getattr(pool, "_processes", {}).values()):
            with contextlib.suppress(Exception):
                process.terminate()
    pool.shutdown(wait=False, cancel_futures=True)


def _crash_message(error: BaseException) -> str:
    return (
        "the worker process running this case died (os._exit, an abort or a crash of native "
        f"code); the pool was rebuilt and the other cases ran on ({type(error).__name__})"
    )


def _stream_dask(fn, chunks, args, sink, workers, client, on_crash, bar, in_flight) -> None:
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
    pending: dict = {}
    try:
        n_workers = max(
            1, len(client.scheduler_info().get("workers", {})) or resolve_workers(workers)
        )
        limit = in_flight or 2 * n_workers
        iterator = iter(chunks)
        queue = as_completed()

        def submit() -> None:
            while len(pending) < limit:
                task = next(iterator, None)
                if task is None:
                    return
                index, part = task
                future = client.submit(fn, list(part), *args, pure=False)
                pending[future] = ((index, 0), part)
                queue.add(future)

        interrupts = _Interrupts()
        with interrupts:
            submit()
            for future in queue:
                _dask_deliver(future, pending, client, fn, args, sink, on_crash, bar)
                if interrupts.requested:
                    raise KeyboardInterrupt
                submit()
    except KeyboardInterrupt:
        done = [f for f in pending if f.done() and f.status == "finished"]
        client.cancel([f for f in pending if f not in done])
        for future in done:
            index, part = pending[future]
            sink(index, part, future.result())
        raise
    except BaseException:
        with contextlib.suppress(Exception):
            client.cancel(list(pending))
        raise
    finally:
        if own:
            client.close()
            cluster.close()


def _dask_deliver(future, pending, client, fn, args, sink, on_crash, bar) -> None:
    from distributed.scheduler import KilledWorker

    index, part = pending[future]
    try:
        rows = future.result()
    except KilledWorker as error:
        rows = []
        for item in part:
            single = client.submit(fn, [item], *args, pure=False)
            try:
                rows.extend(single.result())
            except KilledWorker as again:
                if on_crash is None:
                    raise WorkerCrash(
                        f"Dask gave up on {item!r}: it killed its workers: {again}"
                    ) from error
                rows.append(on_crash(item, _crash_message(again)))
            single.release()
    sink(index, part, rows)
    del pending[future]
    future.release()
    if bar is not None:
        bar.update(len(part))
