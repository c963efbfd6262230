"""The durable store of a sweep: every finished case's row on disk as it arrives.

A store is a folder::

    manifest.json          what the store is for: format, package version, kind, definition
    rows/NNNNNN-<sha>.parquet   row fragments, one per finished chunk of cases
    traces/<key>-<sha>.npz      the decimated traces of one case (sweeps with ``traces=k``)
    corrupt/               fragments that failed their check, moved aside (their cases rerun)
    .lock                  held (``flock``) by the one process writing the store

Why Parquet fragments (pyarrow) rather than one SQLite file: a fragment is written once and
never changed, so a crash can at worst leave a temporary file that no reader looks at; a
damaged fragment costs only its own cases (they run again), never the whole study; the rows
keep their types exactly (float64 bit for bit, lists of floats for vector grid values) and any
Parquet reader (pandas, DuckDB, Polars) reads the folder without auvfunnel.

How a fragment is written: to ``rows/.tmp-*``, flushed and ``fsync``-ed, renamed into place
(``os.replace``, atomic on POSIX) and the folder ``fsync``-ed. Its name carries the SHA-256 of
its bytes, checked on every read: a truncated or altered fragment is detected, moved to
``corrupt/`` with a warning, and its cases are run again by the next resume.

Every row carries its case's *key*: the SHA-256 of the case's scenario (as its dict), its
controller's description, its seed and the package version (:func:`case_key`). A resumed call
runs only the cases whose keys are missing. A store written by another package version or for
another sweep (another definition: base scenario, grid, samples, seed, controllers,
uncertainty, traces) is refused with a :class:`StoreMismatchError` naming what differs.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import io
import json
import os
import time
import uuid
import warnings
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "FORMAT",
    "StoreError",
    "StoreMismatchError",
    "StoreBusyError",
    "StoreWriteError",
    "SweepStore",
    "canonical_json",
    "content_key",
    "controller_description",
    "case_key",
]

FORMAT = "auvfunnel-sweep-store/1"
"""The store's layout version (written in ``manifest.json``)."""

_KEY = "_key"
_ORDER = "_order"
_TRACE = "_trace"


class StoreError(Exception):
    """Base class of the errors of a sweep store."""


class StoreMismatchError(StoreError, ValueError):
    """The store was written by another package version or for another sweep."""


class StoreBusyError(StoreError, RuntimeError):
    """Another process is writing the store."""


class StoreWriteError(StoreError, OSError):
    """A row or trace could not be written (disk full, read-only folder, ...); what was stored
    before stays readable."""


def _version() -> str:
    from . import __version__

    return __version__


def _plain(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_plain(v) for v in value]
    return value


def _json_default(value: Any) -> Any:
    if isinstance(value, (np.ndarray, np.generic)):
        return value.tolist()
    raise TypeError(f"cannot describe {type(value).__name__} in a sweep store's key")


def canonical_json(value: Any) -> str:
    """``value`` as JSON with sorted keys and exact floats (``repr``): equal content, equal text
    (NumPy arrays and scalars as their lists and numbers, tuples as lists)."""
    return json.dumps(
        value, sort_keys=True, separators=(",", ":"), allow_nan=True, default=_json_default
    )


def content_key(value: Any) -> str:
    """The SHA-256 (hex) of :func:`canonical_json` of ``value``."""
    return hashlib.sha256(canonical_json(value).encode()).hexdigest()


def _code_identity(obj: Any) -> dict[str, Any]:
    """A class's or function's name and the SHA-256 of its source (where Python finds it), so
    that editing a controller's code changes the keys of its cases."""
    import inspect

    out: dict[str, Any] = {
        "name": f"{getattr(obj, '__module__', '?')}.{getattr(obj, '__qualname__', repr(obj))}"
    }
    try:
        out["source_sha256"] = hashlib.sha256(inspect.getsource(obj).encode()).hexdigest()
    except (OSError, TypeError):
        pass  # built in, or defined where no source is kept
    return out


def _canonical(value: Any, depth: int = 0) -> Any:
    """``value`` as plain JSON data, the same in every process (sets sorted, no addresses):
    what a controller's description is made of."""
    if depth > 24:
        return f"<{type(value).__qualname__}>"
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, (np.ndarray, np.generic)):
        return value.tolist()
    if isinstance(value, (bytes, bytearray)):
        return {"bytes_sha256": hashlib.sha256(bytes(value)).hexdigest()}
    if isinstance(value, Mapping):
        return {
            str(k): _canonical(v, depth + 1)
            for k, v in sorted(value.items(), key=lambda i: str(i[0]))
        }
    if isinstance(value, (list, tuple)):
        return [_canonical(v, depth + 1) for v in value]
    if isinstance(value, (set, frozenset)):
        return sorted((_canonical(v, depth + 1) for v in value), key=canonical_json)
    if isinstance(value, type) or (callable(value) and hasattr(value, "__code__")):
        return _code_identity(value)
    try:
        reduced = value.__reduce_ex__(4)
    except Exception:  # noqa: BLE001 - an object that does not reduce: its type names it
        return {"type": _code_identity(type(value))}
    if isinstance(reduced, str):  # a global (e.g. an enum member)
        return {"global": reduced}
    return {
        "type": _code_identity(type(value)),
        "reduced": _canonical(list(reduced[1:3]), depth + 1),
    }


def controller_description(controller: Any) -> Any:
    """What identifies a controller in a case key: a name as is; an object by its name, its
    type (with the SHA-256 of its class's source) and its state (parameters and attributes,
    made canonical: the same in every process); a factory by its name and code."""
    from . import _core
    from .controllers import controller_label

    if isinstance(controller, str):
        return controller
    if isinstance(controller, _core.ControllerKind):
        return _core.controller_name(controller)
    description = {"label": controller_label(controller)}
    if isinstance(controller, _core.Controller):
        description["type"] = _code_identity(type(controller))
        description["state"] = _canonical(controller)
    else:
        description["factory"] = _canonical(controller)
    return description


def case_key(case: Mapping[str, Any]) -> str:
    """The key of a case of :func:`auvfunnel.sweep.make_cases`: the SHA-256 of its scenario, its
    controller's description, its seed (entropy and spawn key) and the package version."""
    return content_key(
        {
            "scenario": case["scenario"],
            "controller": controller_description(case.get("controller_object", case["controller"])),
            "seed": [case.get("seed_entropy"), list(case.get("seed_spawn_key", ()))],
            "version": _version(),
        }
    )


def _differences(stored: Any, given: Any, path: str = "", out: list | None = None) -> list[str]:
    out = [] if out is None else out
    if isinstance(stored, dict) and isinstance(given, dict):
        for name in list(stored) + [k for k in given if k not in stored]:
            where = f"{path}.{name}" if path else str(name)
            if name not in stored:
                out.append(f"{where}: absent in the store, {_short(given[name])} in this call")
            elif name not in given:
                out.append(f"{where}: {_short(stored[name])} in the store, absent in this call")
            else:
                _differences(stored[name], given[name], where, out)
    elif stored != given:
        out.append(f"{path}: {_short(stored)} in the store, {_short(given)} in this call")
    return out


def _short(value: Any) -> str:
    text = json.dumps(value, sort_keys=True)
    return text if len(text) <= 80 else text[:77] + "..."


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _write_atomic(path: Path, data: bytes) -> None:
    """``data`` to ``path`` through a temporary file, fsync and rename (never a partial file)."""
    tmp = path.parent / f".tmp-{uuid.uuid4().hex}-{path.name}"
    try:
        with open(tmp, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
        _fsync_dir(path.parent)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:24]


class SweepStore:
    """A sweep store folder (see the module's docstring). Open it with :meth:`open`; write with
    :meth:`write` while holding :meth:`writing`; read with :meth:`rows`."""

    path: Path
    """The store's folder."""
    manifest: dict[str, Any]
    """``manifest.json``: format, package version, kind and definition."""

    def __init__(self, path: str | os.PathLike, manifest: dict[str, Any]) -> None:
        self.path = Path(path)
        self.manifest = manifest
        self._lock_handle: Any = None
        self._sequence = 0
        self._keys: dict[str, int] | None = None
        self.stored_count = 0
        """Cases stored: those found by :meth:`keys` and those written since (no re-read)."""

    # -- opening ---------------------------------------------------------------------------------
    @classmethod
    def open(cls, path: str | os.PathLike, kind: str, definition: Mapping[str, Any]) -> SweepStore:
        """The store at ``path`` for a ``kind`` of run with this ``definition``: created when the
        folder is absent or empty; else its manifest must match (:class:`StoreMismatchError`
        naming each difference)."""
        folder = Path(path)
        manifest = {
            "format": FORMAT,
            "package_version": _version(),
            "kind": kind,
            "definition": json.loads(canonical_json(definition)),
        }
        target = folder / "manifest.json"
        if target.exists():
            stored = cls._read_manifest(folder)
            if stored.get("format") != FORMAT:
                raise StoreMismatchError(
                    f"sweep store {folder}: its format is {stored.get('format')!r}, this "
                    f"auvfunnel reads {FORMAT!r}; use another folder"
                )
            if stored.get("package_version") != manifest["package_version"]:
                raise StoreMismatchError(
                    f"sweep store {folder} was written by auvfunnel "
                    f"{stored.get('package_version')}, this is {manifest['package_version']}: "
                    "its rows would not be comparable; finish it with that version or use "
                    "another folder"
                )
            if stored.get("kind") != kind:
                raise StoreMismatchError(
                    f"sweep store {folder} holds a {stored.get('kind')!r} run, not a {kind!r} "
                    "one; use another folder"
                )
            diff = _differences(stored.get("definition"), manifest["definition"])
            if diff:
                shown = "; ".join(diff[:6]) + (
                    f"; and {len(diff) - 6} more" if len(diff) > 6 else ""
                )
                raise StoreMismatchError(
                    f"sweep store {folder} was written for another {kind}: {shown}. Use another "
                    "folder, or the same arguments to resume it"
                )
            return cls(folder, stored)
        if folder.exists() and any(folder.iterdir()):
            raise StoreMismatchError(
                f"sweep store {folder}: the folder exists, is not empty and has no manifest.json: "
                "not a sweep store; give an empty or new folder"
            )
        try:
            for sub in ("rows", "traces"):
                (folder / sub).mkdir(parents=True, exist_ok=True)
            manifest["created"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
            _write_atomic(target, json.dumps(manifest, indent=1, sort_keys=True).encode())
        except OSError as error:
            raise StoreWriteError(
                error.errno, f"sweep store {folder}: cannot create it: {error.strerror}"
            ) from error
        return cls(folder, manifest)

    @classmethod
    def read(cls, path: str | os.PathLike) -> SweepStore:
        """An existing store, for reading (ValueError when ``path`` holds none)."""
        folder = Path(path)
        return cls(folder, cls._read_manifest(folder))

    @staticmethod
    def _read_manifest(folder: Path) -> dict[str, Any]:
        target = folder / "manifest.json"
        try:
            return json.loads(target.read_text())
        except FileNotFoundError:
            raise StoreMismatchError(
                f"sweep store {folder}: no manifest.json, not a sweep store"
            ) from None
        except (OSError, ValueError) as error:
            raise StoreMismatchError(
                f"sweep store {folder}: manifest.json is unreadable ({error})"
            ) from None

    @property
    def definition(self) -> dict[str, Any]:
        """The definition of the run the store is for."""
        return self.manifest["definition"]

    # -- writing ---------------------------------------------------------------------------------
    @contextlib.contextmanager
    def writing(self) -> Iterator[SweepStore]:
        """Hold the store's lock (``flock`` on ``.lock``; released by the system if the process
        dies): a second process writing the same store gets :class:`StoreBusyError`."""
        import fcntl

        try:
            # read-only where it can (a file held open for writing keeps a file system from
            # being remounted read-only); NFS emulates flock with fcntl locks, which need a file
            # open for writing: then read-write
            fd = os.open(self.path / ".lock", os.O_RDONLY | os.O_CREAT, 0o644)
            handle = os.fdopen(fd, "rb")
        except OSError as error:
            raise StoreWriteError(
                error.errno, f"sweep store {self.path}: cannot open its lock: {error.strerror}"
            ) from error
        try:
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as error:
                if error.errno != errno.EBADF:
                    raise
                handle.close()  # NFS: the lock needs write access
                handle = os.fdopen(os.open(self.path / ".lock", os.O_RDWR), "rb")
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as error:
            handle.close()
            if error.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise StoreBusyError(
                    f"sweep store {self.path} is being written by another process; wait for it "
                    "to end (or stop it) and run again"
                ) from None
            raise StoreWriteError(
                error.errno, f"sweep store {self.path}: cannot lock it: {error.strerror}"
            ) from error
        self._lock_handle = handle
        try:
            yield self
        finally:
            self._lock_handle = None
            fcntl.flock(handle, fcntl.LOCK_UN)
            handle.close()

    def write(self, rows: Sequence[Mapping[str, Any]], keys: Sequence[str]) -> None:
        """Store ``rows`` (dicts with an ``_order``: their place in the run) under ``keys``:
        their traces first (one file per case), then one fragment; each atomic and fsync-ed.
        An OSError becomes a :class:`StoreWriteError` naming the path."""
        if not rows:
            return
        records = []
        target: Path = self.path
        try:
            for row, key in zip(rows, keys):
                record = {name: _plain(value) for name, value in row.items() if name != "trace"}
                record[_KEY] = key
                if "trace" in row:
                    buffer = io.BytesIO()
                    np.savez(buffer, **{n: np.asarray(v) for n, v in row["trace"].items()})
                    data = buffer.getvalue()
                    target = self.path / "traces" / f"{key}-{_sha(data)}.npz"
                    _write_atomic(target, data)
                    record[_TRACE] = target.name
                records.append(record)
            target = self._write_records(records)
        except OSError as error:
            stored = self.stored_count
            target = getattr(error, "target", target)
            raise StoreWriteError(
                error.errno,
                f"sweep store {self.path}: cannot write {target}: "
                f"{error.strerror or errno.errorcode.get(error.errno or 0, error)}. The {stored} "
                f"cases stored before are intact (auvfunnel.load_sweep({str(self.path)!r})); "
                "free space or make the folder writable and run the same call again to finish",
            ) from error
        # (the keys read at the start stay as they were: a long sweep keeps no per-row state)
        self._keys = None
        self.stored_count += len(records)

    def _write_records(self, records: Sequence[Mapping[str, Any]]) -> Path:
        """One fragment of ``records`` (plain dicts with their ``_key``), written atomically."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        names: list[str] = []
        seen: set[str] = set()
        for record in records:
            for name in record:
                if name not in seen:
                    seen.add(name)
                    names.append(name)
        columns = {}
        for name in names:
            values = [record.get(name) for record in records]
            try:
                columns[name] = pa.array(values)
            except (pa.ArrowInvalid, pa.ArrowTypeError, OverflowError):
                # mixed types in one column (e.g. a grid of strings and numbers): as JSON
                columns[name] = pa.array(
                    [None if v is None else "json:" + json.dumps(v) for v in values]
                )
        sink = pa.BufferOutputStream()
        pq.write_table(pa.Table.from_pydict(columns), sink)
        data = sink.getvalue().to_pybytes()
        self._sequence += 1
        name = f"{time.time_ns():020d}-{os.getpid()}-{self._sequence:06d}-{_sha(data)}.parquet"
        target = self.path / "rows" / name
        try:
            _write_atomic(target, data)
        except OSError as error:
            error.target = target  # type: ignore[attr-defined] - for the caller's message
            raise
        return target

    # -- reading ---------------------------------------------------------------------------------
    def _fragments(self) -> list[Path]:
        folder = self.path / "rows"
        if not folder.is_dir():
            return []
        return sorted(p for p in folder.iterdir() if p.suffix == ".parquet" and p.name[0] != ".")

    def _quarantine(self, path: Path, why: str) -> None:
        warnings.warn(
            f"sweep store {self.path}: {path.relative_to(self.path)} is {why}; moved to corrupt/, "
            "its cases run again",
            RuntimeWarning,
            stacklevel=4,
        )
        with contextlib.suppress(OSError):
            (self.path / "corrupt").mkdir(exist_ok=True)
            os.replace(path, self.path / "corrupt" / path.name)

    def _read_fragment(self, path: Path) -> list[dict[str, Any]] | None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        try:
            data = path.read_bytes()
        except OSError as error:
            self._quarantine(path, f"unreadable ({error.strerror})")
            return None
        if not path.stem.endswith(_sha(data)):
            self._quarantine(path, "damaged (its content does not match its checksum)")
            return None
        try:
            records = pq.read_table(pa.BufferReader(data)).to_pylist()
        except Exception as error:  # noqa: BLE001 - a fragment that passed its checksum but fails
            self._quarantine(path, f"unreadable ({error})")
            return None
        for record in records:
            for name, value in list(record.items()):
                if value is None:
                    del record[name]  # absent from this row
                elif isinstance(value, str) and value.startswith("json:"):
                    record[name] = json.loads(value[5:])
        return records

    def _trace_ok(self, record: Mapping[str, Any]) -> bool:
        name = record.get(_TRACE)
        if name is None:
            return True
        path = self.path / "traces" / name
        try:
            data = path.read_bytes()
        except OSError:
            return False
        if not Path(name).stem.endswith(_sha(data)):
            self._quarantine(path, "damaged (its content does not match its checksum)")
            return False
        return True

    def records(self) -> list[dict[str, Any]]:
        """Every stored row that passes its checks (fragment checksum, trace file), once per key,
        in the run's order (``_order``)."""
        seen: dict[str, dict[str, Any]] = {}
        for path in self._fragments():
            records = self._read_fragment(path)
            for record in records or ():
                key = record.get(_KEY)
                if key is not None and key not in seen and self._trace_ok(record):
                    seen[key] = record
        out = sorted(seen.values(), key=lambda record: record.get(_ORDER, 0))
        self._keys = {record[_KEY]: int(record.get(_ORDER, -1)) for record in out}
        self.stored_count = len(self._keys)
        return out

    def fragment_count(self) -> int:
        """How many row fragments the store holds."""
        return len(self._fragments())

    def compact(self) -> None:
        """Merge every fragment into one (written like any fragment, then the others removed):
        a finished sweep of 10^5 cases reads back from one file instead of thousands. A crash
        half-way leaves rows twice, which reading keeps once."""
        fragments = self._fragments()
        if len(fragments) <= 1:
            return
        records = self.records()
        if not records:
            return
        self._write_records(records)
        for path in fragments:
            with contextlib.suppress(OSError):
                path.unlink()
        with contextlib.suppress(OSError):
            _fsync_dir(self.path / "rows")

    def keys(self) -> dict[str, int]:
        """The keys of the stored cases and their places in the run."""
        if self._keys is None:
            self.records()
        return dict(self._keys or {})

    def rows(self, traces: bool = True, keys: bool = False) -> list[dict[str, Any]]:
        """The stored rows as the run made them (``_key``/``_order`` removed; with ``traces``
        the ``trace`` dicts read back; with ``keys`` each row's key as ``key``)."""
        out = []
        for record in self.records():
            row = {n: v for n, v in record.items() if n not in (_KEY, _ORDER, _TRACE)}
            if keys:
                row["key"] = record[_KEY]
            if traces and _TRACE in record:
                with np.load(self.path / "traces" / record[_TRACE]) as data:
                    row["trace"] = {name: data[name] for name in data.files}
            out.append(row)
        return out
