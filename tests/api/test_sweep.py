"""Sweeps: deterministic across backends and worker counts, failures reported per row, flat
memory without traces."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from conftest import require

import auvfunnel as af
from auvfunnel.sweep import Uncertainty, make_cases, perturb, run_case, sweep

NUMERIC_EXCLUDE = ("wall_time",)


def _base(duration=2.0):
    s = af.paper_scenario(1)
    s.duration = duration
    return s


def _same(a: pd.DataFrame, b: pd.DataFrame) -> bool:
    cols = [c for c in a.columns if c not in NUMERIC_EXCLUDE and c != "trace"]
    return a[cols].equals(b[cols])


UNCERTAINTY = Uncertainty(inertia=0.2, linear_damping=0.2, random_disturbance_phase=True)


def test_perturb_changes_the_plant_not_the_controller():
    base = _base()
    a = perturb(base, UNCERTAINTY, 7)
    b = perturb(base, UNCERTAINTY, 7)
    c = perturb(base, UNCERTAINTY, 8)
    assert a.to_dict() == b.to_dict() and a.to_dict() != c.to_dict()
    assert a.to_dict()["gains"] == base.to_dict()["gains"]
    ratio = np.diag(a.vehicle.inertia) / np.diag(base.vehicle.inertia)
    assert np.all((ratio >= 0.8) & (ratio <= 1.2)) and np.any(ratio != 1.0)
    assert np.array_equal(a.vehicle.inertia, np.array(a.vehicle.inertia).T)
    moved = perturb(base, Uncertainty(initial_pose=0.5), 3)
    assert not np.array_equal(moved.q0, base.q0)
    af.ClosedLoop(moved, "nfrlc")  # still inside the funnel (Assumption 1)


def test_threads_equal_serial_runs_bit_for_bit():
    base = _base()
    frame = sweep(
        base,
        samples=4,
        seed=11,
        uncertainty=UNCERTAINTY,
        backend="threads",
        workers=2,
        controllers=["nfrlc", "ppc_mnn"],
    )
    assert len(frame) == 8
    for case in make_cases(
        base, samples=4, seed=11, uncertainty=UNCERTAINTY, controllers=["nfrlc", "ppc_mnn"]
    ):
        serial = af.simulate(af.Scenario.from_dict(case["scenario"]), case["controller"])
        row = frame.loc[case["case"]]
        assert row["control_energy"] == af.summary(serial)["control_energy"]
        assert row["min_margin_z"] == serial.min_margin[2]


def test_same_numbers_whatever_backend_and_workers():
    base = _base(1.0)
    kwargs = dict(grid={"gains.nfrlc.k_p": [4.0, 8.0]}, samples=2, seed=5, uncertainty=UNCERTAINTY)
    one = sweep(base, backend="threads", workers=1, **kwargs)
    two = sweep(base, backend="threads", workers=2, **kwargs)
    processes = sweep(base, backend="processes", workers=2, **kwargs)
    assert _same(one, two) and _same(one, processes)
    assert list(one["gains.nfrlc.k_p"]) == [4.0, 4.0, 8.0, 8.0]


def test_dask_local_cluster_gives_identical_numbers():
    require("dask.distributed")  # the test extra: fail, never skip
    from dask.distributed import Client, LocalCluster

    base = _base(1.0)
    kwargs = dict(samples=4, seed=9, uncertainty=UNCERTAINTY, controllers=["nfrlc", "nppofc"])
    threads = sweep(base, backend="threads", **kwargs)
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        with Client(cluster) as client:
            dask = sweep(base, backend="dask", client=client, batch_size=3, **kwargs)
    assert _same(threads, dask)


def test_failing_cases_are_rows_not_exceptions():
    base = _base(5.0)
    grid = {"gains.funnel.a[5]": [0.1, 5.0], "vehicle.tau_max[0]": [300.0, -1.0]}
    frame = sweep(base, grid=grid, backend="threads", workers=2)
    assert len(frame) == 4
    status = dict(
        zip(zip(frame["gains.funnel.a[5]"], frame["vehicle.tau_max[0]"]), frame["status"])
    )
    assert status[(0.1, 300.0)] == "finished"
    assert status[(5.0, 300.0)] == "funnel_breach"
    assert status[(0.1, -1.0)] == "invalid" and status[(5.0, -1.0)] == "invalid"
    assert frame.loc[frame["status"] == "invalid", "message"].str.contains("tau_max").all()


def test_traces_are_decimated():
    frame = sweep(_base(1.0), samples=2, backend="threads", traces=10)
    trace = frame.iloc[0]["trace"]
    assert trace["e"].shape == (11, 6) and trace["t"][1] == pytest.approx(0.1)


def test_bad_grid_paths_are_refused():
    with pytest.raises(ValueError, match="no field"):
        make_cases(_base(), grid={"gains.funnel.speed": [1]})
    with pytest.raises(ValueError, match="samples"):
        make_cases(_base(), samples=0)
    with pytest.raises(ValueError, match="Uncertainty.inertia"):
        Uncertainty(inertia=-0.1)


_MEMORY_PROBE = """
import gc, json, os, sys
import auvfunnel as af
from auvfunnel.sweep import sweep

PAGE = os.sysconf("SC_PAGE_SIZE")


def rss():  # the resident set now (not the high-water mark)
    gc.collect()
    with open("/proc/self/statm") as handle:
        return int(handle.read().split()[1]) * PAGE


def run(seed):
    return sweep(base, samples=n, seed=seed, backend="threads", workers=2)


n = int(sys.argv[1])
base = af.paper_scenario(1)
base.duration, base.record_every = 0.1, 1
run(1)  # warm up: the worker threads' malloc arenas, caches, imports
run(2)
before = rss()
frame = run(3)
after = rss()  # what a sweep leaves behind in the resident set
kept = [af.simulate(base, "nfrlc") for _ in range(100)]  # calibration: a leak of 100 cases
case = (rss() - after) / 100
print(json.dumps({"rows": len(frame), "finished": int((frame["status"] == "finished").sum()),
                  "growth": after - before, "case": case}))
"""


def test_memory_of_a_long_sweep_without_traces_stays_flat():
    """The resident set of a fresh process (the process-wide high-water mark is already set by
    earlier tests), before and after a 600-case sweep without traces, after two warm-up sweeps:
    it may grow by less than what keeping 150 of its cases' results takes (measured: about 50,
    allocator slack of the rows and case dicts). Keeping every case's results (600) exceeds
    the bound four times; the probe calibrates it by keeping 100 results."""
    import json
    import os
    import subprocess
    import sys

    env = dict(os.environ, PYTHONPATH=os.path.dirname(os.path.dirname(af.__file__)))
    done = subprocess.run(
        [sys.executable, "-c", _MEMORY_PROBE, "600"],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    m = json.loads(done.stdout.strip().splitlines()[-1])
    assert m["rows"] == m["finished"] == 600
    assert m["case"] > 50_000, m  # the measure sees a kept result (about 130 KiB)
    assert m["growth"] < 150 * m["case"], (
        f"the sweep's resident memory grew by {m['growth'] / 2**20:.1f} MiB, "
        f"{m['growth'] / m['case']:.0f} cases' results ({m['case'] / 1024:.0f} KiB each)"
    )


def test_run_case_reports_invalid_scenario():
    case = make_cases(_base(), samples=1)[0]
    case["scenario"]["dt"] = -1.0
    row = run_case(case)
    assert row["status"] == "invalid" and "dt" in row["message"]


def test_run_cases_takes_the_runner_knobs():
    from auvfunnel.sweep import run_cases

    cases = make_cases(_base(0.5), samples=3, seed=2, uncertainty=UNCERTAINTY)
    cases[1]["scenario"]["dt"] = -1.0  # an invalid case stays a row
    serial = pd.DataFrame(run_cases(cases))
    for kwargs in ({"workers": None}, {"workers": 2, "batch": False}):
        assert _same(serial, pd.DataFrame(run_cases(cases, **kwargs)))
    assert serial["status"].tolist() == ["finished", "invalid", "finished"]
    with pytest.raises(ValueError, match="workers: must be None"):
        run_cases(cases, workers=0)
    with pytest.raises(ValueError, match="backend: expected 'threads', 'processes' or 'dask'"):
        sweep(_base(0.5), backend="mpi")


def test_sweep_progress_counts_every_case(capsys):
    frame = sweep(_base(0.3), samples=3, seed=1, uncertainty=UNCERTAINTY, progress=True)
    assert len(frame) == 3
    assert "3/3" in capsys.readouterr().err


def test_collect_dask_still_works_and_warns():
    require("dask.distributed")
    from dask.distributed import Client, LocalCluster

    from auvfunnel.sweep import collect_dask, run_cases

    cases = make_cases(_base(0.3), samples=3, seed=3, uncertainty=UNCERTAINTY)
    rows = []
    with LocalCluster(n_workers=1, processes=False, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            with pytest.warns(DeprecationWarning, match="backend='dask'"):
                collect_dask(cases, client, 1, 2, 0, rows.extend)
    got = pd.DataFrame(rows).sort_values("case").reset_index(drop=True)
    assert _same(got, pd.DataFrame(run_cases(cases)))
