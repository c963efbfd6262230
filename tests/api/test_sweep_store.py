"""Sweeps that lose nothing: the durable store, resume, and faults injected for real.

Each fault runs the sweep in a subprocess (or a real Dask worker, or a real pool process) and
is compared with an uninterrupted run of the same cases: every numeric column bit for bit
(``wall_time`` aside, which is measured), rows in the sweep's order. The controllers that
inject the faults are in tests/api/faults.py.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import require

import auvfunnel as af
from auvfunnel import store as store_module
from auvfunnel.scenarios import scenario_from_dict
from auvfunnel.store import StoreBusyError, StoreMismatchError, StoreWriteError, SweepStore
from auvfunnel.sweep import load_sweep, make_cases, run_cases, sweep

require("pyarrow")

HERE = Path(__file__).resolve().parent
DURATIONS = [round(0.20 + 0.01 * i, 2) for i in range(12)]
GRID = {"duration": DURATIONS}
LONG = [round(1.0 + 0.01 * i, 2) for i in range(12)]
UNCERTAINTY = af.Uncertainty(inertia=0.2, linear_damping=0.2, random_disturbance_phase=True)


def _base():
    return af.paper_scenario(1)


def _env():
    python = os.path.dirname(os.path.dirname(af.__file__))
    return dict(os.environ, PYTHONPATH=os.pathsep.join([str(HERE), python]))


def _numbers(frame: pd.DataFrame) -> pd.DataFrame:
    return frame.drop(columns=[c for c in ("wall_time", "trace") if c in frame.columns])


def _same(a: pd.DataFrame, b: pd.DataFrame) -> None:
    assert list(a.index) == list(b.index)
    pd.testing.assert_frame_equal(_numbers(a), _numbers(b), check_exact=True)


def faults_module():
    import faults

    return faults


def _reference(grid=None, **kwargs) -> pd.DataFrame:
    from faults import StatefulPd

    return sweep(_base(), grid=grid or GRID, controllers=[StatefulPd()], progress=False, **kwargs)


_DRIVER = r"""
import json, os, sys
os.environ["SWEEP_DRIVER_PID"] = str(os.getpid())
import auvfunnel as af
from faults import Fault
spec = json.loads(sys.argv[1])
base = af.paper_scenario(1)
fault = Fault(spec["action"], spec["trigger"], marker=spec.get("marker"), target=spec.get("target"))
frame = af.sweep(base, grid={"duration": spec["durations"]}, controllers=[fault],
                 store=spec["store"], workers=spec.get("workers", 1),
                 backend=spec.get("backend", "threads"), progress=False)
print("rows", len(frame))
"""


def _python(
    script: str, *args: str, timeout: float = 300, **options
) -> subprocess.CompletedProcess:
    """``python -c script args...`` in the test environment, its output captured."""
    options.setdefault("env", _env())
    return subprocess.run(
        [sys.executable, "-c", script, *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        **options,
    )


def _drive(**spec) -> subprocess.CompletedProcess:
    spec.setdefault("durations", DURATIONS)
    return _python(_DRIVER, json.dumps(spec), cwd=HERE)


def _resume(store, marker, action="sigkill", **kwargs) -> pd.DataFrame:
    from faults import Fault

    fault = Fault(action, DURATIONS[5], marker=str(marker), target=kwargs.pop("target", None))
    return sweep(_base(), grid=GRID, controllers=[fault], store=store, progress=False, **kwargs)


def test_a_stored_sweep_equals_the_plain_one_and_reads_back():
    plain = sweep(
        _base(),
        grid={"duration": [0.3, 0.4]},
        samples=3,
        seed=4,
        controllers=["pd", "nfrlc"],
        uncertainty=UNCERTAINTY,
        progress=False,
    )
    folder = Path(os.environ.get("TMPDIR", "/tmp")) / f"store-{os.getpid()}-a"
    try:
        stored = sweep(
            _base(),
            grid={"duration": [0.3, 0.4]},
            samples=3,
            seed=4,
            controllers=["pd", "nfrlc"],
            uncertainty=UNCERTAINTY,
            store=folder,
            progress=False,
        )
        _same(plain, stored)
        assert list(plain.columns) == list(stored.columns)
        assert (plain.dtypes == stored.dtypes).all()
        assert len(stored) == 12 and stored.attrs["complete"]
        again = load_sweep(folder)
        pd.testing.assert_frame_equal(stored, again, check_exact=True)  # wall_time too: not rerun
        keys = load_sweep(folder, keys=True)["key"]
        assert keys.is_unique and keys.str.len().eq(64).all()
    finally:
        import shutil

        shutil.rmtree(folder, ignore_errors=True)


def test_traces_are_stored_one_file_per_case(tmp_path):
    plain = sweep(
        _base(), grid={"duration": [0.3, 0.4]}, controllers=["pd"], traces=7, progress=False
    )
    stored = sweep(
        _base(),
        grid={"duration": [0.3, 0.4]},
        controllers=["pd"],
        traces=7,
        store=tmp_path / "s",
        progress=False,
    )
    assert len(list((tmp_path / "s" / "traces").glob("*.npz"))) == 2
    for a, b in zip(plain["trace"], stored["trace"]):
        assert a.keys() == b.keys()
        for name in a:
            np.testing.assert_array_equal(a[name], b[name])


def test_the_key_tells_every_case_apart(tmp_path):
    """Without uncertainty the samples of a sweep have equal scenarios and differ only by their
    seeds: a key that ignored the seed would store one row for five. Controller objects are
    told apart by their parameters."""
    from faults import StatefulPd

    frame = sweep(
        _base(),
        grid={"duration": [0.2]},
        samples=5,
        seed=9,
        controllers=["pd"],
        store=tmp_path / "s",
        progress=False,
    )
    assert len(frame) == 5 and frame.attrs["complete"]
    describe = store_module.controller_description
    assert describe(StatefulPd(kp=100.0)) == describe(StatefulPd(kp=100.0))
    assert describe(StatefulPd(kp=100.0)) != describe(StatefulPd(kp=101.0))
    # the same in every process: a set attribute under two hash seeds (a pickle differs)
    probe = (
        "import json, faults; c = faults.StatefulPd(); c.tags = {'alpha', 'beta', 'gamma'}; "
        "from auvfunnel.store import controller_description as d; "
        "print(json.dumps(d(c), sort_keys=True))"
    )
    outputs = {
        subprocess.run(
            [sys.executable, "-c", probe],
            capture_output=True,
            text=True,
            env={**_env(), "PYTHONHASHSEED": seed},
            check=True,
        ).stdout
        for seed in ("1", "2")
    }
    assert len(outputs) == 1
    # a controller's code is part of it: another class body, another description
    assert (
        describe(StatefulPd())["type"]["source_sha256"]
        != store_module._code_identity(faults_module().Fault)["source_sha256"]
    )


def test_resume_after_the_driver_is_killed(tmp_path):
    """SIGKILL of the driver mid-sweep (the case of duration DURATIONS[5] kills its own process):
    the rerun finishes the sweep; the rows stored before the kill are kept as they were (their
    wall times too: they did not run again) and the table equals an uninterrupted run's."""
    store, marker = tmp_path / "store", tmp_path / "marker"
    done = _drive(action="sigkill", trigger=DURATIONS[5], marker=str(marker), store=str(store))
    assert done.returncode == -signal.SIGKILL, done.stderr[-2000:]
    before = load_sweep(store)
    assert 0 < len(before) < len(DURATIONS) and not before.attrs["complete"]
    finished = _resume(store, marker)
    assert finished.attrs["complete"]
    pd.testing.assert_frame_equal(finished.loc[before.index], before, check_exact=True)
    _same(finished, _reference())


def test_ctrl_c_starts_no_new_case_and_says_what_is_stored(tmp_path):
    """A real SIGINT to the driver while case LONG[5] starts, on 2 worker threads (4 cases
    in flight): the KeyboardInterrupt names the count and the folder; every case that began is
    stored (the running ones end first), no queued case begins after; a rerun finishes it."""
    store, marker, log = tmp_path / "store", tmp_path / "marker", tmp_path / "log"
    # cases of about 0.1 s: longer than the driver takes to see the Ctrl-C
    script = _DRIVER.replace('Fault(spec["action"]', 'Fault(spec["action"]')
    spec = {
        "action": "sigint_driver",
        "trigger": LONG[5],
        "marker": str(marker),
        "store": str(store),
        "durations": LONG,
        "workers": 2,
    }
    script = script.replace('target=spec.get("target"))', f"target=None, log={str(log)!r})")
    done = _python(script, json.dumps(spec), cwd=HERE)
    assert done.returncode != 0
    stored = load_sweep(store)
    message = done.stderr.strip().splitlines()[-1]
    assert message == (
        f"KeyboardInterrupt: sweep interrupted: {len(stored)} of {len(LONG)} cases are "
        f"stored in {store}; run the same call again to finish the rest"
    ), done.stderr[-2000:]
    order = [float(x) for x in log.read_text().split()]
    assert set(order) == set(stored["duration"]) and len(stored) < len(LONG)
    # after the SIGINT (sent as the case LONG[5] began) only the parts already queued in the
    # pool may begin (4 in flight on 2 workers: 2 running, at most 2 queued; the driver cancels
    # them once its store write in progress ends); no part is submitted after it
    assert len(order[order.index(LONG[5]) + 1 :]) <= 2, order
    from faults import Fault

    fault = Fault("sigint_driver", LONG[5], marker=str(marker), log=str(log))
    finished = sweep(
        _base(), grid={"duration": LONG}, controllers=[fault], store=store, progress=False
    )
    _same(finished, _reference(grid={"duration": LONG}))


def test_a_killed_dask_worker_loses_no_row(tmp_path, monkeypatch):
    """A worker of a local 2-worker Dask cluster is SIGKILLed by its case mid-sweep: Dask
    reschedules the lost task (its nanny restarts the worker); every row arrives once."""
    require("dask.distributed")
    from dask.distributed import Client, LocalCluster
    from faults import Fault

    monkeypatch.setenv("PYTHONPATH", _env()["PYTHONPATH"])
    marker = tmp_path / "marker"
    fault = Fault("sigkill", DURATIONS[5], marker=str(marker))
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        pids = set(client.run(os.getpid).values())
        frame = sweep(
            _base(),
            grid=GRID,
            controllers=[fault],
            backend="dask",
            client=client,
            batch_size=2,
            store=tmp_path / "store",
            progress=False,
        )
        after = set(client.run(os.getpid).values())
    assert marker.exists() and pids != after  # the fault fired: a worker was replaced
    assert frame.attrs["complete"]
    _same(frame, _reference())


@pytest.mark.parametrize("with_store", [False, True])
def test_a_case_that_kills_its_process_is_a_crashed_row(tmp_path, monkeypatch, with_store):
    """Under "processes" one case calls os._exit and another abort(): both are rows with status
    'crashed' and a message; the pool is rebuilt and every other case completes, equal to an
    uninterrupted run."""
    from faults import Fault

    monkeypatch.setenv("PYTHONPATH", _env()["PYTHONPATH"])  # the pool's processes import faults
    fault = Fault(["exit", "abort"], [DURATIONS[3], DURATIONS[8]])
    frame = sweep(
        _base(),
        grid=GRID,
        controllers=[fault],
        backend="processes",
        workers=2,
        batch_size=3,
        store=(tmp_path / "s") if with_store else None,
        progress=False,
    )
    crashed = frame[frame["status"] == "crashed"]
    assert list(crashed["duration"]) == [DURATIONS[3], DURATIONS[8]]
    assert crashed["message"].str.contains("died").all()
    ok = frame.index[frame["status"] != "crashed"]
    assert len(ok) == len(DURATIONS) - 2
    reference = _reference().loc[ok]
    # (the crashed rows' gaps made some columns object-typed: compare the values)
    _same(frame.loc[ok, reference.columns].astype(reference.dtypes.to_dict()), reference)


class _Tmpfs:
    """A small tmpfs of its own (a real full disk, a real read-only remount); skipped where
    this process may not mount."""

    def __init__(self, path: Path, size: str = "2m") -> None:
        self.path = path
        path.mkdir()
        done = subprocess.run(
            ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
            capture_output=True,
            text=True,
        )
        if done.returncode != 0:
            pytest.skip(f"cannot mount a tmpfs here ({done.stderr.strip()})")

    def close(self) -> None:
        subprocess.run(["umount", "-l", str(self.path)], capture_output=True)


@pytest.mark.parametrize(
    "action, why",
    [("fill_disk", "No space left on device"), ("read_only", "Read-only file system")],
)
def test_a_full_or_read_only_disk_is_a_clear_error(tmp_path, action, why):
    """The store on a 2 MiB tmpfs: mid-sweep the disk is filled (or remounted read-only) by
    the case DURATIONS[5]: the sweep stops with a StoreWriteError naming the path and the
    cause; what was stored before is readable; with space (write access) back, the same call
    finishes the sweep, equal to an uninterrupted run."""
    disk = _Tmpfs(tmp_path / "disk")
    try:
        store, marker = disk.path / "store", tmp_path / "marker"
        done = _drive(
            action=action,
            trigger=DURATIONS[5],
            marker=str(marker),
            store=str(store),
            target=str(disk.path),
        )
        assert done.returncode == 1
        last = done.stderr.strip().splitlines()[-1]
        assert last.startswith("auvfunnel.store.StoreWriteError: ") and why in last, last
        assert f"cannot write {store}/rows/" in last and "are intact" in last
        before = load_sweep(store)
        assert 0 < len(before) < len(DURATIONS)
        if action == "fill_disk":
            (disk.path / "filler").unlink()
        else:
            subprocess.run(["mount", "-o", "remount,rw", str(disk.path)], check=True)
        assert not [p for p in (store / "rows").iterdir() if p.name.startswith(".tmp")]
        finished = _resume(store, marker, action=action, target=str(disk.path))
        pd.testing.assert_frame_equal(finished.loc[before.index], before, check_exact=True)
        _same(finished, _reference())
    finally:
        disk.close()


def test_a_write_error_is_a_clear_error_where_mount_is_not_allowed(tmp_path, monkeypatch):
    """The same promise with the error injected (ENOSPC on the third fragment), for machines
    where the test above cannot mount a file system."""
    real = store_module._write_atomic
    calls = []

    def failing(path, data):
        if path.parent.name == "rows":
            calls.append(path)
            if len(calls) == 3:
                raise OSError(28, "No space left on device")
        real(path, data)

    monkeypatch.setattr(store_module, "_write_atomic", failing)
    with pytest.raises(StoreWriteError, match=r"No space left on device\. The 2 cases stored"):
        sweep(
            _base(),
            grid=GRID,
            controllers=["pd"],
            batch=False,
            store=tmp_path / "s",
            progress=False,
        )
    assert len(load_sweep(tmp_path / "s")) == 2


_HALF_WRITE = r"""
import os, sys, json
import auvfunnel as af
from auvfunnel import store
real = store._write_atomic
count = [0]
def dying(path, data):
    if path.parent.name == "rows":
        count[0] += 1
        if count[0] == 3:
            real_open = open
            # the process dies half-way through writing a fragment
            import builtins
            def half(file, mode="r", *a, **k):
                handle = real_open(file, mode, *a, **k)
                if "w" in mode:
                    write = handle.write
                    def cut(b):
                        write(b[: len(b) // 2]); handle.flush(); os._exit(9)
                    handle.write = cut
                return handle
            builtins.open = half
    real(path, data)
store._write_atomic = dying
af.sweep(af.paper_scenario(1), grid={"duration": json.loads(sys.argv[2])}, controllers=["pd"],
         batch=False, store=sys.argv[1], progress=False)
"""


def test_a_process_dying_mid_write_leaves_no_partial_fragment(tmp_path):
    """The driver dies half-way through writing its third fragment: the half-written bytes are
    in a temporary file only, never under a fragment's name (write, fsync, rename), so the
    store reads back its two fragments without a warning and a resume finishes it."""
    store = tmp_path / "s"
    done = _python(_HALF_WRITE, str(store), json.dumps(DURATIONS))
    assert done.returncode == 9, done.stderr[-2000:]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a damaged fragment would warn
        before = load_sweep(store)
    assert len(before) == 2
    assert [p.name[:5] for p in (store / "rows").iterdir()].count(".tmp-") == 1
    finished = sweep(
        _base(), grid=GRID, controllers=["pd"], batch=False, store=store, progress=False
    )
    plain = sweep(_base(), grid=GRID, controllers=["pd"], batch=False, progress=False)
    _same(finished, plain)


def test_a_damaged_fragment_is_detected_and_its_cases_rerun(tmp_path):
    """One fragment truncated, one with a flipped byte: both are moved to corrupt/ with a
    warning, never read as data; the resume runs exactly their cases again."""
    store = tmp_path / "s"
    plain = sweep(_base(), grid=GRID, controllers=["pd"], batch=False, progress=False)
    sweep(_base(), grid=GRID, controllers=["pd"], batch=False, store=store, progress=False)
    fragments = sorted((store / "rows").glob("*.parquet"))
    assert len(fragments) == len(DURATIONS)
    import pyarrow.parquet as pq

    damaged = sorted(pq.read_table(fragments[i]).column("case")[0].as_py() for i in (2, 7))
    data = fragments[2].read_bytes()
    fragments[2].write_bytes(data[: len(data) // 3])
    data = bytearray(fragments[7].read_bytes())
    data[len(data) // 2] ^= 0x01
    fragments[7].write_bytes(bytes(data))
    with pytest.warns(RuntimeWarning, match="damaged") as caught:
        partial = load_sweep(store)
    assert len(caught) == 2 and len(partial) == len(DURATIONS) - 2
    assert sorted(set(plain.index) - set(partial.index)) == damaged
    assert sorted(p.name for p in (store / "corrupt").iterdir()) == sorted(
        [fragments[2].name, fragments[7].name]
    )
    finished = sweep(
        _base(), grid=GRID, controllers=["pd"], batch=False, store=store, progress=False
    )
    _same(finished, plain)
    # the others were not run again: their rows, wall times included, are those stored before
    pd.testing.assert_frame_equal(finished.drop(index=damaged), partial, check_exact=True)


def test_a_store_for_another_sweep_or_version_is_refused(tmp_path, monkeypatch):
    store = tmp_path / "s"
    sweep(
        _base(),
        grid={"duration": [0.2, 0.3]},
        samples=2,
        seed=1,
        controllers=["pd"],
        store=store,
        progress=False,
    )
    cases = [
        ({"seed": 2}, r"seed: 1 in the store, 2 in this call"),
        ({"samples": 3}, r"samples: 2 in the store, 3 in this call"),
        ({"controllers": ["nfrlc"]}, r"controllers"),
        ({"grid": {"duration": [0.2, 0.4]}}, r"grid\.duration: \[0\.2, 0\.3\] in the store"),
        ({"traces": 5}, r"traces: 0 in the store, 5 in this call"),
    ]
    for change, message in cases:
        kwargs = {
            "grid": {"duration": [0.2, 0.3]},
            "samples": 2,
            "seed": 1,
            "controllers": ["pd"],
            **change,
        }
        with pytest.raises(StoreMismatchError, match=message):
            sweep(_base(), store=store, progress=False, **kwargs)
    other = _base()
    other.record_every = other.record_every + 1
    with pytest.raises(StoreMismatchError, match="base_scenario_sha256"):
        sweep(
            other,
            grid={"duration": [0.2, 0.3]},
            samples=2,
            seed=1,
            controllers=["pd"],
            store=store,
            progress=False,
        )
    monkeypatch.setattr(af, "__version__", "9.9.9")
    with pytest.raises(StoreMismatchError, match=r"written by auvfunnel 0\.1\.0, this is 9\.9\.9"):
        sweep(
            _base(),
            grid={"duration": [0.2, 0.3]},
            samples=2,
            seed=1,
            controllers=["pd"],
            store=store,
            progress=False,
        )
    monkeypatch.undo()
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    with pytest.raises(StoreMismatchError, match="not a sweep store"):
        sweep(_base(), store=tmp_path / "other", progress=False)
    with pytest.raises(StoreMismatchError, match="holds a 'sweep' run, not a 'cases' one"):
        run_cases(make_cases(_base()), store=store)


def test_two_writers_are_refused(tmp_path):
    store = SweepStore.open(tmp_path / "s", "sweep", {"x": 1})
    with store.writing():
        with pytest.raises(StoreBusyError, match="being written by another process"):
            with SweepStore.open(tmp_path / "s", "sweep", {"x": 1}).writing():
                pass
    with SweepStore.open(tmp_path / "s", "sweep", {"x": 1}).writing():
        pass  # released


def test_the_progress_bar_starts_from_the_stored_cases(tmp_path, capsys):
    store = tmp_path / "s"
    sweep(
        _base(),
        grid={"duration": DURATIONS[:4]},
        controllers=["pd"],
        batch=False,
        store=store,
        progress=False,
    )
    fragments = sorted((store / "rows").glob("*.parquet"))
    fragments[-1].unlink()  # one case left to run
    capsys.readouterr()
    sweep(
        _base(),
        grid={"duration": DURATIONS[:4]},
        controllers=["pd"],
        batch=False,
        store=store,
        progress=True,
    )
    err = capsys.readouterr().err
    assert "3/4" in err and "4/4" in err and "0/4" not in err


def test_run_cases_with_a_store_resumes(tmp_path):
    cases = make_cases(
        _base(),
        grid={"duration": [0.2, 0.3, 0.4]},
        samples=2,
        seed=5,
        controllers=["pd", "nfrlc"],
        uncertainty=UNCERTAINTY,
    )
    plain = pd.DataFrame(run_cases(cases))
    first = pd.DataFrame(run_cases(cases[:5], store=tmp_path / "part"))
    assert len(first) == 5
    stored = pd.DataFrame(run_cases(cases, store=tmp_path / "s"))
    pd.testing.assert_frame_equal(_numbers(plain), _numbers(stored), check_exact=True)
    with pytest.raises(StoreMismatchError, match="another cases"):
        run_cases(cases[:5], store=tmp_path / "s")


# -- runs never share a controller's state -------------------------------------------------------


@pytest.mark.parametrize("backend", ["threads", "processes", "dask"])
def test_parallel_cases_never_share_a_controller(backend, monkeypatch):
    """One stateful Python controller object handed to a sweep of 8 cases on 2 workers: each
    case must run its own copy, with exactly the numbers of the same cases run one by one with
    fresh copies (a shared object mixes the integral states of cases running at once)."""
    import copy

    from faults import StatefulPd

    if backend == "dask":
        require("dask.distributed")
    monkeypatch.setenv("PYTHONPATH", _env()["PYTHONPATH"])
    controller = StatefulPd(kp=10.0, kd=30.0, ki=50.0)  # never saturated: tau is the law's
    grid = {"duration": [round(1.0 + 0.05 * i, 2) for i in range(8)]}
    frame = sweep(
        _base(),
        grid=grid,
        controllers=[controller],
        backend=backend,
        workers=2,
        batch_size=2,
        progress=False,
    )
    cases = make_cases(_base(), grid=grid, controllers=[controller])
    one_by_one = []
    for case in cases:
        scenario = scenario_from_dict(case["scenario"])
        scenario.weights.enabled = False
        one_by_one.append(af.summary(af.simulate(scenario, copy.deepcopy(controller))))
    for (_, row), expected in zip(frame.iterrows(), one_by_one):
        for name in ("iae", "final_abs_error", "control_energy", "total_variation"):
            assert row[name] == expected[name], (row.name, name)


def test_a_comparison_never_shares_a_controller():
    """compare() runs each controller object on its own copy: the same object listed under
    two scenarios' comparisons, run at once on threads, gives the one-by-one numbers."""
    import copy
    from concurrent.futures import ThreadPoolExecutor

    from faults import StatefulPd

    controller = StatefulPd(kp=10.0, kd=30.0, ki=50.0)
    scenarios = []
    for duration in (1.0, 1.1, 1.2, 1.3):
        scenario = _base()
        scenario.duration = duration
        scenarios.append(scenario)
    with ThreadPoolExecutor(4) as pool:
        tables = list(pool.map(lambda s: af.compare(s, [controller, "pd"]).table, scenarios))
    for scenario, table in zip(scenarios, tables):
        alone = af.summary(af.simulate(scenario, copy.deepcopy(controller)))
        for name in ("iae", "control_energy", "total_variation"):
            assert table.loc["stateful_pd", name] == alone[name]


def test_the_digital_study_resumes_from_its_store(tmp_path):
    from auvfunnel.paper.studies import digital_control_study

    kwargs = dict(
        scenarios=(1,),
        controllers=("pd", "nfrlc"),
        periods=(0.0, 0.01),
        delays=(0, 1),
        duration=0.3,
        progress=False,
    )
    plain = digital_control_study(**kwargs)
    digital_control_study(store=tmp_path / "s", workers=1, **kwargs)
    fragments = sorted((tmp_path / "s" / "rows").glob("*.parquet"))
    assert len(fragments) == len(plain)  # one case per chunk: each stored as it ended
    for fragment in fragments[1::2]:
        fragment.unlink()
    resumed = digital_control_study(store=tmp_path / "s", **kwargs)
    pd.testing.assert_frame_equal(plain, resumed, check_exact=True)
    with pytest.raises(StoreMismatchError, match=r"duration: 0\.3 in the store, 0\.4"):
        digital_control_study(store=tmp_path / "s", **{**kwargs, "duration": 0.4})


def test_the_command_line_sweep_resumes_and_refuses_another(tmp_path, capsys):
    from auvfunnel.cli import main

    line = [
        "sweep",
        "paper1",
        "--controllers",
        "pd",
        "--samples",
        "3",
        "--uncertainty",
        "inertia=0.2",
        "--duration",
        "0.3",
        "--store",
        str(tmp_path / "s"),
        "--out",
        str(tmp_path / "out"),
    ]
    assert main(line) == 0
    first = pd.read_csv(tmp_path / "out" / "sweep.csv")
    (sorted((tmp_path / "s" / "rows").glob("*.parquet"))[-1]).unlink()
    assert main(line) == 0
    pd.testing.assert_frame_equal(
        _numbers(first), _numbers(pd.read_csv(tmp_path / "out" / "sweep.csv"))
    )
    capsys.readouterr()
    assert main(line[:7] + ["inertia=0.3"] + line[8:]) == 1
    assert "uncertainty.inertia: 0.2 in the store, 0.3 in this call" in capsys.readouterr().err
    assert main(line[:7] + ["inertia"] + line[8:]) == 1
    assert "expected NAME=VALUE" in capsys.readouterr().err


_STORE_MEMORY_PROBE = r"""
import json, os, sys, threading, time
import auvfunnel as af
page = os.sysconf("SC_PAGE_SIZE")
def rss():
    with open("/proc/self/statm") as handle:
        return int(handle.read().split()[1]) * page
base = af.paper_scenario(1)
base.duration, base.record_every = 0.01, 10
n = int(sys.argv[2])
grid = {"duration": [0.01 + 1e-7 * i for i in range(n)]}
rows = os.path.join(sys.argv[1], "rows")
samples = []
done = threading.Event()
def sample():
    while not done.is_set():
        stored = len(os.listdir(rows)) if os.path.isdir(rows) else 0
        samples.append((stored, rss()))
        done.wait(0.05)
warm = {"duration": [0.03 + 1e-7 * i for i in range(100)]}  # imports, arenas, pools
af.sweep(base, grid=warm, controllers=["pd"], workers=1, progress=False,
         store=sys.argv[1] + "-warm")
before = rss()
thread = threading.Thread(target=sample, daemon=True)
thread.start()
af.sweep(base, grid=grid, controllers=["pd"], workers=1, progress=False, store=sys.argv[1])
done.set()
thread.join()
total = len(os.listdir(rows))
running = [r for s, r in samples if s < total]  # before the table is read back
print(json.dumps({"fragments": total, "before": before, "peak": max(running)}))
"""


def test_a_stored_sweep_keeps_the_drivers_memory_flat(tmp_path):
    """1000 short cases streamed to a store, after a warm-up sweep: the driver's resident set
    peaks less than 6 MiB above where it started (cases are made as the workers need them,
    rows go to disk). Building every case up front, as a sweep without a store does, takes
    about 28 KiB per case here (27 MiB)."""
    done = _python(_STORE_MEMORY_PROBE, str(tmp_path / "s"), "1000")
    assert done.returncode == 0, done.stderr[-3000:]
    m = json.loads(done.stdout.strip().splitlines()[-1])
    assert m["fragments"] == 1000 // af.batch_lane_width()
    # measured: 2.8 MiB (3.6 to 4 MiB while stream_chunks kept its finished futures)
    assert m["peak"] - m["before"] < 6 * 2**20, m


class _Token:
    """An output whose lifetime a weak reference shows."""


def _slow_tokens(part):
    import time

    time.sleep(0.004)  # long enough for the driver to see the part running
    return [_Token() for _ in part]


@pytest.mark.parametrize("backend", ["threads", "processes"])
def test_stream_chunks_keeps_no_output_it_handed_on(backend):
    """200 parts on 2 workers: once sink returned, stream_chunks holds nothing of a part (no
    finished future, which holds its outputs): at most the parts in flight are alive. It used to
    keep every future it had seen running (here 195 of the 200 parts on threads, 102 on
    processes; 0.8 KB per case of a stored sweep's driver)."""
    import weakref

    from auvfunnel.runner import stream_chunks

    delivered: list = []
    alive: list[int] = []

    def sink(key, part, outputs):
        alive.append(sum(ref() is not None for ref in delivered))
        delivered.extend(weakref.ref(output) for output in outputs)

    stream_chunks(
        _slow_tokens, enumerate([[i] for i in range(200)]), sink=sink, workers=2, backend=backend
    )
    assert len(delivered) == 200
    assert max(alive) <= 4, alive[-20:]  # in flight: twice the workers


_QUEUED_PROBE = r"""
import json, os, signal, sys, threading, time
from auvfunnel.runner import stream_chunks
backend = sys.argv[1]
def slow(part):
    with open(sys.argv[2], "a") as handle:
        handle.write(f"{part[0]} {time.time()}\n")
    time.sleep(0.6)
    return [x * 10 for x in part]
if __name__ == "__main__":
    got = []
    start = time.time()
    threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
    try:
        stream_chunks(slow, enumerate([[i] for i in range(8)]), sink=lambda k, p, r: got.extend(r),
                      workers=2, backend=backend, in_flight=4)
    except KeyboardInterrupt:
        print(json.dumps({"got": sorted(got), "sigint": start + 0.3, "end": time.time()}))
"""


@pytest.mark.parametrize("backend", ["threads", "processes"])
def test_the_first_ctrl_c_cancels_what_is_queued(tmp_path, backend):
    """stream_chunks with 2 workers and 4 parts in flight, each 0.6 s long, SIGINT at 0.3 s:
    the two running parts end and are delivered, the two queued never start."""
    log = tmp_path / "log"
    done = _python(_QUEUED_PROBE, backend, str(log), timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    m = json.loads(done.stdout.strip().splitlines()[-1])
    starts = [float(line.split()[1]) for line in log.read_text().splitlines()]
    assert m["got"] == [0, 10] and len(starts) == 2, (m, starts)
    assert all(t < m["sigint"] for t in starts)
    assert m["end"] - m["sigint"] < 1.0  # the running parts' remaining 0.3 s, not 0.9 more


def test_run_cases_keeps_a_case_given_twice_and_resumes(tmp_path):
    """The same case twice is two rows, in the order given, with or without a store; a
    half-finished store of run_cases resumes to the same rows."""
    cases = make_cases(_base(), grid={"duration": [0.2, 0.3, 0.4]}, controllers=["pd"])
    given = [cases[0], cases[1], cases[0], cases[2]]
    plain = pd.DataFrame(run_cases(given))
    stored = pd.DataFrame(run_cases(given, store=tmp_path / "s"))
    pd.testing.assert_frame_equal(_numbers(plain), _numbers(stored), check_exact=True)
    assert list(stored["case"]) == [0, 1, 0, 2]
    fragments = sorted((tmp_path / "s" / "rows").glob("*.parquet"))
    for fragment in fragments[1:]:  # a half-finished store
        fragment.unlink()
    resumed = pd.DataFrame(run_cases(given, store=tmp_path / "s"))
    pd.testing.assert_frame_equal(_numbers(plain), _numbers(resumed), check_exact=True)


def test_a_long_finished_sweep_is_compacted_into_one_fragment(tmp_path, monkeypatch):
    """Above COMPACT_ABOVE fragments a finished stored sweep is merged into one fragment (a
    10^5-case sweep then reads back from one file); the table is unchanged, and a crash after
    the merge but before the old fragments are removed reads each row once."""
    sweep_module = sys.modules["auvfunnel.sweep"]  # (auvfunnel.sweep is also the function)
    monkeypatch.setattr(sweep_module, "COMPACT_ABOVE", 4)
    store = tmp_path / "s"
    plain = sweep(_base(), grid=GRID, controllers=["pd"], batch=False, progress=False)
    stored = sweep(_base(), grid=GRID, controllers=["pd"], batch=False, store=store, progress=False)
    assert len(list((store / "rows").glob("*.parquet"))) == 1
    _same(plain, stored)
    pd.testing.assert_frame_equal(load_sweep(store), stored, check_exact=True)
    opened = SweepStore.read(store)
    opened._write_records(opened.records())  # as if the merge ran and the crash came before
    assert len(list((store / "rows").glob("*.parquet"))) == 2
    pd.testing.assert_frame_equal(load_sweep(store), stored, check_exact=True)
