"""Sweeps: deterministic across backends and worker counts, failures reported per row, flat
memory without traces."""

from __future__ import annotations

import resource

import numpy as np
import pandas as pd
import pytest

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
    pytest.importorskip("dask.distributed")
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


def test_memory_of_a_long_sweep_without_traces_stays_flat():
    base = _base(0.05)
    base.record_every = 1
    sweep(base, samples=200, seed=1, backend="threads", workers=2)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    frame = sweep(base, samples=1000, seed=2, backend="threads", workers=2)
    after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    assert len(frame) == 1000 and (frame["status"] == "finished").all()
    assert (after - before) < 50_000, f"max RSS grew by {(after - before) / 1024:.1f} MiB"  # kB


def test_run_case_reports_invalid_scenario():
    case = make_cases(_base(), samples=1)[0]
    case["scenario"]["dt"] = -1.0
    row = run_case(case)
    assert row["status"] == "invalid" and "dt" in row["message"]
