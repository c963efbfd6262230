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
from auvfunnel.store import StoreBusyError, StoreMismatchError, StoreWriteError, SweepStore
from auvfunnel.sweep import load_sweep, make_cases, run_cases, sweep

require("pyarrow")

HERE = Path(__file__).resolve().parent
DURATIONS = [round(0.20 + 0.01 * i, 2) for i in range(12)]
GRID = {"duration": DURATIONS}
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


def _reference(**kwargs) -> pd.DataFrame:
    from faults import StatefulPd

    return sweep(_base(), grid=GRID, controllers=[StatefulPd()], progress=False, **kwargs)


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


def _drive(**spec) -> subprocess.CompletedProcess:
    spec.setdefault("durations", DURATIONS)
    return subprocess.run(
        [sys.executable, "-c", _DRIVER, json.dumps(spec)],
        capture_output=True,
        text=True,
        timeout=300,
        env=_env(),
        cwd=HERE,
    )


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
    """A real SIGINT to the driver while case DURATIONS[5] starts, on 2 worker threads: the
    KeyboardInterrupt names the count and the folder; every case that began is stored (the
    running ones end first), none began after; a rerun finishes the sweep."""
    store, marker, log = tmp_path / "store", tmp_path / "marker", tmp_path / "log"
    script = _DRIVER.replace('Fault(spec["action"]', 'Fault(spec["action"]')
    spec = {
        "action": "sigint_driver",
        "trigger": DURATIONS[5],
        "marker": str(marker),
        "store": str(store),
        "durations": DURATIONS,
        "workers": 2,
    }
    done = subprocess.run(
        [
            sys.executable,
            "-c",
            script.replace('target=spec.get("target"))', f"target=None, log={str(log)!r})"),
            json.dumps(spec),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=_env(),
        cwd=HERE,
    )
    assert done.returncode != 0
    stored = load_sweep(store)
    message = done.stderr.strip().splitlines()[-1]
    assert message == (
        f"KeyboardInterrupt: sweep interrupted: {len(stored)} of {len(DURATIONS)} cases are "
        f"stored in {store}; run the same call again to finish the rest"
    ), done.stderr[-2000:]
    began = {float(x) for x in log.read_text().split()}
    assert began == set(stored["duration"]) and len(stored) < len(DURATIONS)
    from faults import Fault

    fault = Fault("sigint_driver", DURATIONS[5], marker=str(marker), log=str(log))
    finished = sweep(_base(), grid=GRID, controllers=[fault], store=store, progress=False)
    _same(finished, _reference())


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
