"""Concurrency and file-integrity tests.

* Many ClosedLoop objects stepped in parallel Python threads (run() releases the GIL) give
  bit-identical results to serial runs, for every controller.
* One loop shared by two threads: the second caller is refused with RuntimeError and the run
  that goes on equals a serial run.
* Results and scenario files are written atomically: no temp file is left, a failed write
  leaves the old file intact; truncated or corrupted files are refused with ValueError.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import subprocess
import sys
import textwrap
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import auvfunnel as af
from auvfunnel.simulation import SIGNALS

CONTROLLERS = ("nfrlc", "ppc_mnn", "nppofc", "pd")
ARRAYS = (*SIGNALS, "t_weights", "W", "V", "min_margin")
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _scenarios():
    """Eight different short scenarios: both paper scenarios, noise, current, other paths."""
    out = []
    for k in range(8):
        s = af.paper_scenario(1 + k % 2)
        s.duration = 1.0
        s.record_every = 1 + k
        s.weights.every = 7 + k
        if k % 4 == 1:
            s.environment.measurement_noise_std[:] = 1e-4
            s.environment.seed = 1000 + k
        if k % 4 == 2:
            s.environment.current_std[:] = 0.1
            s.environment.current_mean[:] = [0.05, -0.02, 0.0]
            s.environment.seed = 2000 + k
        if k % 4 == 3:
            s.trajectory = af.ConstantTrajectory([9.0, 9.5, 10.5, 0.7, 0.7, 0.9])
        s.q0[0] += 0.01 * k
        out.append(s)
    return out


def _serial(scenario, controller):
    loop = af.ClosedLoop(scenario, controller)
    loop.run()
    return loop


def _assert_identical(a: af.ClosedLoop, b: af.ClosedLoop):
    ra, rb = af.Result.from_loop(a), af.Result.from_loop(b)
    assert ra.status_name == rb.status_name and ra.status.time == rb.status.time
    for name in ARRAYS:
        x, y = np.asarray(getattr(ra, name)), np.asarray(getattr(rb, name))
        assert x.shape == y.shape, name
        # bit-identical, NaN-aware (there should be none)
        assert x.tobytes() == y.tobytes(), name
    assert np.asarray(a.state).tobytes() == np.asarray(b.state).tobytes()


@pytest.mark.parametrize("chunk", [-1, 37])
def test_parallel_loops_are_bit_identical_to_serial_runs(chunk):
    jobs = [(s, c) for s in _scenarios() for c in CONTROLLERS]  # 32 loops
    serial = [_serial(s, c) for s, c in jobs]
    loops = [af.ClosedLoop(s, c) for s, c in jobs]

    def drive(loop):
        if chunk < 0:
            loop.run()
        else:
            while loop.run(chunk) == af.Status.running:
                pass
        return loop

    with ThreadPoolExecutor(max_workers=8) as pool:
        done = list(pool.map(drive, loops))
    for (_s, c), a, b in zip(jobs, done, serial):
        assert a.status.status != af.Status.running, c
        _assert_identical(a, b)


def test_parallel_simulate_calls_are_bit_identical():
    jobs = [(s, c) for s in _scenarios()[:4] for c in CONTROLLERS]
    serial = [af.simulate(s, c) for s, c in jobs]
    with ThreadPoolExecutor(max_workers=4) as pool:
        parallel = list(pool.map(lambda job: af.simulate(*job), jobs))
    for a, b in zip(parallel, serial):
        assert a.status_name == b.status_name
        for name in ARRAYS:
            assert (
                np.asarray(getattr(a, name)).tobytes() == np.asarray(getattr(b, name)).tobytes()
            ), name


def _long_scenario():
    s = af.paper_scenario(1)
    s.duration = 2.0
    s.dt = 2.5e-4  # 8000 steps: long enough for a second thread to arrive while it runs
    s.record_every = 20
    return s


def test_shared_loop_second_thread_is_refused():
    reference = _serial(_long_scenario(), "nfrlc")
    for _attempt in range(10):
        loop = af.ClosedLoop(_long_scenario(), "nfrlc")
        outcome = {}
        started = threading.Event()

        def first():
            started.set()
            try:
                outcome["first"] = loop.run()
            except RuntimeError as error:  # pragma: no cover - would be a bug
                outcome["first"] = error

        worker = threading.Thread(target=first)
        worker.start()
        started.wait()
        refused = None
        deadline = time.monotonic() + 10.0
        # wait until the worker's run() is under way (a benign read of a counter)
        while loop.step_index == 0 and worker.is_alive() and time.monotonic() < deadline:
            time.sleep(0)
        try:
            loop.step()  # refused while the worker runs; a no-op once it has finished
        except RuntimeError as error:
            refused = error
        worker.join()
        if refused is None:
            continue  # no overlap this time; try again with a fresh loop
        assert "another thread" in str(refused)
        assert outcome["first"] == af.Status.finished
        _assert_identical(loop, reference)
        return
    pytest.fail("could not get two threads to overlap on one loop in 10 attempts")


def test_shared_loop_two_threads_started_together():
    """Both threads call run() at once: at most one is refused, and the loop equals a serial
    run whatever the interleaving (a refused call changes nothing)."""
    reference = _serial(_long_scenario(), "ppc_mnn")
    refusals = 0
    for _ in range(3):
        loop = af.ClosedLoop(_long_scenario(), "ppc_mnn")
        barrier = threading.Barrier(2)
        results = [None, None]

        def go(k):
            barrier.wait()
            try:
                results[k] = loop.run()
            except RuntimeError as error:
                results[k] = error

        threads = [threading.Thread(target=go, args=(k,)) for k in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        errors = [r for r in results if isinstance(r, RuntimeError)]
        assert len(errors) <= 1
        assert any(r == af.Status.finished for r in results)
        refusals += len(errors)
        _assert_identical(loop, reference)


# ------------------------------------------------------------------------ atomic file writes


@pytest.fixture(scope="module")
def result():
    s = af.paper_scenario(1)
    s.duration = 0.3
    return af.simulate(s, "nfrlc")


def _listing(directory):
    return sorted(os.listdir(directory))


def test_result_save_is_atomic_and_leaves_no_temp_file(tmp_path, result):
    path = tmp_path / "run.npz"
    result.save(path)
    assert _listing(tmp_path) == ["run.npz"]
    loaded = af.load(path)
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(loaded, name), getattr(result, name))
    result.save(path)  # overwrite
    assert _listing(tmp_path) == ["run.npz"]


def test_scenario_save_is_atomic_and_leaves_no_temp_file(tmp_path):
    path = tmp_path / "s.toml"
    s = af.paper_scenario(2)
    s.to_toml(path)
    s.to_toml(path)
    assert _listing(tmp_path) == ["s.toml"]
    assert af.Scenario.from_toml(path).to_dict() == s.to_dict()


def _fail(*args, **kwargs):
    raise OSError(28, "No space left on device (simulated)")


@pytest.mark.parametrize("where", ["fsync", "replace"])
def test_failed_result_write_keeps_the_old_file(tmp_path, result, monkeypatch, where):
    path = tmp_path / "run.npz"
    result.save(path)
    before = path.read_bytes()
    monkeypatch.setattr(os, where, _fail)
    with pytest.raises(OSError):
        result.save(path)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert _listing(tmp_path) == ["run.npz"]
    af.load(path)


@pytest.mark.parametrize("where", ["fsync", "replace"])
def test_failed_scenario_write_keeps_the_old_file(tmp_path, monkeypatch, where):
    path = tmp_path / "s.toml"
    af.paper_scenario(1).to_toml(path)
    before = path.read_bytes()
    changed = af.paper_scenario(2)
    monkeypatch.setattr(os, where, _fail)
    with pytest.raises(OSError):
        changed.to_toml(path)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert _listing(tmp_path) == ["s.toml"]


def test_unserialisable_result_does_not_touch_the_old_file(tmp_path, result):
    import copy

    path = tmp_path / "run.npz"
    result.save(path)
    before = path.read_bytes()
    broken = copy.copy(result)
    broken.controller = object()  # not JSON-serialisable: fails before anything is written
    with pytest.raises(TypeError):
        broken.save(path)
    assert path.read_bytes() == before and _listing(tmp_path) == ["run.npz"]


def test_write_onto_a_directory_leaves_no_temp_file(tmp_path, result):
    target = tmp_path / "adir"
    target.mkdir()
    with pytest.raises(OSError):
        result.save(target)
    with pytest.raises(OSError):
        af.paper_scenario(1).to_toml(target)
    assert _listing(tmp_path) == ["adir"] and _listing(target) == []


_FS_IOC_GETFLAGS, _FS_IOC_SETFLAGS, _FS_IMMUTABLE_FL = 0x80086601, 0x40086602, 0x10


def _set_immutable(directory, on: bool) -> None:
    """chattr +i / -i: an immutable directory refuses new entries even to root (its existing
    files stay writable, so a non-atomic writer would still clobber them)."""
    import array
    import fcntl

    fd = os.open(directory, os.O_RDONLY)
    try:
        flags = array.array("i", [0])
        fcntl.ioctl(fd, _FS_IOC_GETFLAGS, flags, True)
        value = flags[0] | _FS_IMMUTABLE_FL if on else flags[0] & ~_FS_IMMUTABLE_FL
        fcntl.ioctl(fd, _FS_IOC_SETFLAGS, array.array("i", [value]))
    finally:
        os.close(fd)


@contextlib.contextmanager
def _read_only_directory(directory):
    """chmod 500 for an ordinary user; as root (CI), who ignores permissions, the immutable
    attribute. Where neither works the test fails: it must not skip silently."""
    if hasattr(os, "geteuid") and os.geteuid() != 0:
        os.chmod(directory, 0o500)
        try:
            yield
        finally:
            os.chmod(directory, 0o700)
        return
    try:
        _set_immutable(directory, True)
    except OSError as error:
        pytest.fail(
            f"running as root, a read-only directory needs the immutable attribute (chattr +i), "
            f"which the file system of {directory} refuses ({error}); run as a non-root user"
        )
    try:
        yield
    finally:
        _set_immutable(directory, False)


def test_read_only_directory_keeps_the_old_file(tmp_path, result):
    path = tmp_path / "run.npz"
    result.save(path)
    before = path.read_bytes()
    with _read_only_directory(tmp_path):
        with pytest.raises(OSError):  # truly read-only, even for root
            (tmp_path / "probe").write_bytes(b"")
        with pytest.raises(OSError):
            result.save(path)
        with pytest.raises(OSError):
            af.paper_scenario(1).to_toml(tmp_path / "s.toml")
    assert path.read_bytes() == before and _listing(tmp_path) == ["run.npz"]


def test_procfs_directory_refuses_the_write(result):
    """A directory no one can create files in (procfs): an OSError, and the file there is left
    as it was."""
    target = "/proc/self/status"
    assert os.path.isdir("/proc/self"), "this test needs Linux's procfs"
    with open(target) as handle:
        before = handle.readline()
    with pytest.raises(OSError):
        result.save(target)
    with pytest.raises(OSError):
        af.paper_scenario(1).to_toml(target)
    with open(target) as handle:
        assert handle.readline() == before  # still the kernel's file


def test_file_in_place_of_a_directory_is_an_error_and_leaves_nothing(tmp_path, result):
    """A path whose directory component is a regular file (no one can create files under it)."""
    blocker = tmp_path / "not_a_dir"
    blocker.write_bytes(b"keep me")
    with pytest.raises(OSError):
        result.save(blocker / "run.npz")
    with pytest.raises(OSError):
        af.paper_scenario(1).to_toml(blocker / "s.toml")
    assert blocker.read_bytes() == b"keep me" and _listing(tmp_path) == ["not_a_dir"]


def test_crash_during_write_keeps_the_old_file(tmp_path, result):
    """A process killed between writing the temp file and renaming it (os._exit in fsync)
    leaves the old file intact and readable; only its .tmp-* file may remain."""
    path = tmp_path / "run.npz"
    result.save(path)
    before = path.read_bytes()
    script = textwrap.dedent(
        f"""
        import os, auvfunnel as af
        s = af.paper_scenario(2); s.duration = 0.1
        r = af.simulate(s, "pd")
        os.fsync = lambda fd: os._exit(3)
        r.save({str(path)!r})
        """
    )
    # the auvfunnel this test imported (installed, or the source tree in development)
    env = dict(os.environ, PYTHONPATH=os.path.dirname(os.path.dirname(af.__file__)))
    done = subprocess.run([sys.executable, "-c", script], env=env, timeout=120)
    assert done.returncode == 3
    assert path.read_bytes() == before
    assert af.load(path).controller == "nfrlc"
    assert all(name == "run.npz" or name.startswith(".tmp-") for name in _listing(tmp_path))


# ------------------------------------------------------------- truncated and corrupted files


def test_truncated_result_files_are_refused(tmp_path, result):
    path = tmp_path / "run.npz"
    result.save(path)
    raw = path.read_bytes()
    broken = tmp_path / "broken.npz"
    for n in sorted({0, 1, 4, 22, 100, len(raw) // 3, len(raw) // 2, len(raw) - 22, len(raw) - 1}):
        broken.write_bytes(raw[:n])
        with pytest.raises(ValueError, match="broken.npz"):
            af.load(broken)


def test_foreign_files_are_refused(tmp_path):
    path = tmp_path / "x.npz"
    for payload in (b"", b"hello", b"PK\x03\x04" + b"\x00" * 40, b"\x93NUMPY\x01\x00"):
        path.write_bytes(payload)
        with pytest.raises(ValueError):
            af.load(path)
    buffer = io.BytesIO()
    np.savez(buffer, a=np.zeros(3))
    path.write_bytes(buffer.getvalue())
    with pytest.raises(ValueError):
        af.load(path)
    with pytest.raises(FileNotFoundError):
        af.load(tmp_path / "missing.npz")


def _flipped(raw: bytes, positions):
    for i in positions:
        b = bytearray(raw)
        b[i] ^= 0xFF
        yield i, bytes(b)


def _same_result(a, b) -> bool:
    same_arrays = all(
        np.asarray(getattr(a, n)).shape == np.asarray(getattr(b, n)).shape
        and np.asarray(getattr(a, n)).tobytes() == np.asarray(getattr(b, n)).tobytes()
        for n in ARRAYS
    )
    return (
        same_arrays
        and a.controller == b.controller
        and a.status_name == b.status_name
        and a.scenario.to_dict() == b.scenario.to_dict()
    )


def test_corrupted_result_files_are_refused(tmp_path, result):
    path = tmp_path / "run.npz"
    result.save(path)
    original = af.load(path)
    raw = path.read_bytes()
    broken = tmp_path / "broken.npz"
    # flip bytes across the whole file (headers, compressed data, central directory): each
    # damaged file is refused, or (a flip in a field no layer checks: a timestamp, an unused
    # header byte) loads the very same result. Silently different data is the failure.
    refused = loaded = 0
    for i, payload in _flipped(raw, range(40, len(raw) - 1, max(1, len(raw) // 200))):
        broken.write_bytes(payload)
        try:
            again = af.load(broken)
        except ValueError as error:
            assert "broken.npz" in str(error)
            refused += 1
            continue
        assert _same_result(again, original), f"byte {i} flipped: loaded different data"
        loaded += 1
    assert refused >= 0.9 * (refused + loaded), (refused, loaded)


def test_corrupted_compressed_data_is_refused_by_the_crc(tmp_path, result):
    """A flip inside a member's compressed data that zlib still inflates (a stored, i.e.
    uncompressed, member) is caught only by the zip CRC."""
    import zipfile

    path = tmp_path / "stored.npz"
    buffer = io.BytesIO()
    result.save(path)
    with zipfile.ZipFile(path) as source, zipfile.ZipFile(buffer, "w", zipfile.ZIP_STORED) as out:
        for item in source.infolist():
            out.writestr(item.filename, source.read(item.filename))
    raw = bytearray(buffer.getvalue())
    with zipfile.ZipFile(io.BytesIO(bytes(raw))) as z:
        info = z.getinfo("q.npy")
        start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    raw[start + info.file_size - 3] ^= 0x01  # the last bytes of q's data, not its npy header
    path.write_bytes(bytes(raw))
    with pytest.raises(ValueError, match="stored.npz"):
        af.load(path)


def _rewrite(path, meta=None, drop=(), **replace):
    """Save a result file with ``meta`` changed, arrays dropped or replaced."""
    old_meta, arrays = _valid_parts(path)
    meta = old_meta if meta is None else meta
    for name in drop:
        del arrays[name]
    arrays.update(replace)
    path.write_bytes(_npz(meta=np.array(json.dumps(meta)), **arrays))


@pytest.mark.parametrize("version", [0, 2, "1", None, "missing"])
def test_result_file_with_another_format_version_is_refused(tmp_path, result, version):
    path = tmp_path / "run.npz"
    result.save(path)
    meta, _ = _valid_parts(path)
    assert meta["format_version"] == 1
    if version == "missing":
        del meta["format_version"]
    else:
        meta["format_version"] = version
    _rewrite(path, meta)
    with pytest.raises(ValueError, match="format_version"):
        af.load(path)


@pytest.mark.parametrize("name", ["t", "q", "tau", "t_weights", "W", "V", "min_margin"])
def test_result_file_missing_an_array_is_refused(tmp_path, result, name):
    path = tmp_path / "run.npz"
    result.save(path)
    _rewrite(path, drop=[name])
    with pytest.raises(ValueError, match=f"lacks the arrays.*'{name}'"):
        af.load(path)


@pytest.mark.parametrize("name", ["t", "q", "e", "tau"])
def test_result_file_with_a_non_float_array_is_refused(tmp_path, result, name):
    path = tmp_path / "run.npz"
    result.save(path)
    _, arrays = _valid_parts(path)
    for bad in (arrays[name].astype(np.int64), arrays[name].astype(str)):
        _rewrite(path, **{name: bad})
        with pytest.raises(ValueError, match=f"array '{name}' has dtype"):
            af.load(path)


@pytest.mark.parametrize("name", ["q", "e", "tau"])
def test_result_file_with_mismatched_row_counts_is_refused(tmp_path, result, name):
    path = tmp_path / "run.npz"
    result.save(path)
    _, arrays = _valid_parts(path)
    _rewrite(path, **{name: arrays[name][:-1]})
    with pytest.raises(ValueError, match=f"array '{name}' has dtype .* and shape"):
        af.load(path)
    # the time vector one row short: every signal disagrees with it
    result.save(path)
    _rewrite(path, t=arrays["t"][:-1])
    with pytest.raises(ValueError, match="shape"):
        af.load(path)


def _npz(**arrays):
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


def _valid_parts(path):
    with np.load(path) as data:
        meta = json.loads(str(data["meta"]))
        arrays = {k: np.array(data[k]) for k in data.files if k != "meta"}
    return meta, arrays


@pytest.mark.parametrize(
    "case", ["no_status", "no_controller", "bogus_status", "meta_list", "time_str"]
)
def test_malformed_result_meta_is_refused(tmp_path, result, case):
    path = tmp_path / "run.npz"
    result.save(path)
    meta, arrays = _valid_parts(path)
    if case == "no_status":
        del meta["status"]
    elif case == "no_controller":
        del meta["controller"]
    elif case == "bogus_status":
        meta["status"]["status"] = "bogus"
    elif case == "time_str":
        meta["status"]["time"] = "abc"
    else:
        meta = [1, 2]
    path.write_bytes(_npz(meta=np.array(json.dumps(meta)), **arrays))
    with pytest.raises(ValueError):
        af.load(path)


def test_truncated_scenario_files_mid_line_are_refused(tmp_path):
    path = tmp_path / "s.toml"
    af.paper_scenario(1).to_toml(path)
    raw = path.read_bytes()
    broken = tmp_path / "broken.toml"
    tried = 0
    for n in range(1, len(raw)):
        # cut inside an array value: the TOML is unterminated
        if raw[n - 1 : n] in (b"[", b","):
            broken.write_bytes(raw[:n])
            with pytest.raises(ValueError):
                af.load_scenario(broken)
            tried += 1
    assert tried > 20


def test_corrupted_scenario_files_only_raise_value_errors(tmp_path):
    path = tmp_path / "s.toml"
    af.paper_scenario(1).to_toml(path)
    raw = path.read_bytes()
    broken = tmp_path / "broken.toml"
    accepted = 0
    for _i, payload in _flipped(raw, range(0, len(raw), 7)):
        broken.write_bytes(payload)
        try:
            af.load_scenario(broken)
            accepted += 1
        except ValueError:
            pass
    assert accepted < len(raw) // 7


@pytest.mark.slow
def test_truncated_scenario_files_are_refused(tmp_path):
    """load_scenario needs every key (partial=False by default): a cut file is refused.

    Cut at both sides of every line break (a file missing its last keys, whole lines), at every
    byte of the last three lines (a value cut short: ``12.5`` -> ``12``) and at every 7th byte
    elsewhere (cuts inside keys, headers and values): every byte took 7,000 loads, 39 s.
    """
    path = tmp_path / "s.toml"
    s = af.paper_scenario(2)
    s.duration = 12.5
    s.to_toml(path)
    raw = path.read_bytes()
    breaks = [i for i, byte in enumerate(raw) if byte == ord("\n")]
    tail = breaks[-4] if len(breaks) >= 4 else 0
    cuts = {i + d for i in breaks for d in (0, 1)} | set(range(tail, len(raw)))
    cuts |= set(range(1, len(raw), 7))
    broken = tmp_path / "broken.toml"
    for n in sorted(c for c in cuts if 1 <= c < len(raw) - 1):
        broken.write_bytes(raw[:n])
        try:
            loaded = af.load_scenario(broken)
        except ValueError:
            continue
        assert loaded.to_dict() == s.to_dict(), (
            f"truncated at byte {n} of {len(raw)} loads silently"
        )


def test_scenario_file_cut_inside_its_last_number_is_refused(tmp_path):
    path = tmp_path / "s.toml"
    s = af.paper_scenario(1)
    s.filter.process_noise_scale = 1000.0  # the file's last field
    s.to_toml(path)
    raw = path.read_bytes().rstrip(b"\n")
    assert raw.endswith(b"process_noise_scale = 1000.0")
    broken = tmp_path / "broken.toml"
    broken.write_bytes(raw[: -len(b"00.0")])  # '... = 10'
    with pytest.raises(ValueError):
        af.load_scenario(broken)
