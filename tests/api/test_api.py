"""The public API: docstrings on every bound name, stubs in sync, scenario and result files."""

from __future__ import annotations

import inspect
import pathlib
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest
from conftest import assert_same_scenario

import auvfunnel as af
from auvfunnel import _core

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _bound_names():
    for name, obj in vars(_core).items():
        if name.startswith("__"):
            continue
        yield name, obj
        if inspect.isclass(obj):
            for member, value in vars(obj).items():
                if member.startswith("_") or member in ("name", "value"):
                    continue
                if isinstance(value, (staticmethod,)):
                    value = value.__func__
                yield f"{name}.{member}", value


# pybind11 writes the signature into every function's __doc__ ("name(arg: type) -> type", one
# per overload, numbered, after "Overloaded function."): it is no documentation.
_SIGNATURE = re.compile(r"^\s*(\d+\.\s+)?[A-Za-z_]\w*\(.*\)(\s*->\s*.*)?\s*$")


def _text_beyond_signatures(doc: str) -> str:
    lines = [
        line
        for line in doc.splitlines()
        if not _SIGNATURE.match(line) and line.strip() != "Overloaded function."
    ]
    return "\n".join(lines).strip()


def test_text_beyond_signatures():
    assert _text_beyond_signatures("f(x: float) -> float\n") == ""
    assert _text_beyond_signatures("f(self: a.B) -> None\n\nDoes it.\n") == "Does it."
    overloads = "f(*args, **kwargs)\nOverloaded function.\n\n1. f(x: int) -> int\n\n2. f() -> int\n"
    assert _text_beyond_signatures(overloads) == ""


def test_every_bound_name_has_a_docstring():
    missing = []
    for name, obj in _bound_names():
        if isinstance(obj, (int, float, str)) or type(obj).__name__ in ("ControllerKind", "Status"):
            continue
        doc = getattr(obj, "__doc__", None)
        if not doc or not _text_beyond_signatures(doc):
            missing.append(name)
    assert not missing, missing


def test_stubs_are_in_sync(tmp_path):
    if shutil.which("pybind11-stubgen") is None:
        pytest.fail("pybind11-stubgen is needed (pip install '.[test]')")
    subprocess.run(
        [sys.executable, "-m", "pybind11_stubgen", "auvfunnel._core", "-o", str(tmp_path)],
        check=True,
        capture_output=True,
    )
    generated = (tmp_path / "auvfunnel" / "_core.pyi").read_text()
    shipped = (ROOT / "python" / "auvfunnel" / "_core.pyi").read_text()
    assert generated == shipped, "regenerate: pybind11-stubgen auvfunnel._core -o python"
    assert (ROOT / "python" / "auvfunnel" / "py.typed").exists()


def test_scenario_toml_round_trip_is_exact(tmp_path):
    s = af.paper_scenario(2)
    s.vehicle.inertia[0, 1] = s.vehicle.inertia[1, 0] = 0.1 + 1e-13
    s.environment.seed = 123456789012
    s.gains.funnel.a[0] = 1.0 / 3.0
    s.weights.v_entries = [1, 7, 400]
    s.monitors.max_observer_rate = float("inf")
    path = tmp_path / "s.toml"
    s.to_toml(path)
    t = af.Scenario.from_toml(path)
    assert t.to_dict() == s.to_dict()
    assert_same_scenario(t, s)  # through the bound attributes, not the same field lists
    for trajectory in (
        af.ConstantTrajectory(np.arange(6.0) / 7),
        af.TableTrajectory([0.0, 1.5, 3.0], np.random.default_rng(1).normal(size=(3, 6)) / 100),
    ):
        s.trajectory = trajectory
        s.q0 = np.array(trajectory.evaluate(0.0).pose) + 0.01
        s.to_toml(path)
        assert af.Scenario.from_toml(path).to_dict() == s.to_dict()
        assert_same_scenario(af.Scenario.from_toml(path), s)
    # the simulation of a reloaded scenario is the same, bit for bit
    s = af.paper_scenario(1)
    s.duration = 1.0
    s.to_toml(path)
    a, b = af.simulate(s), af.simulate(af.load_scenario(path))
    assert np.array_equal(a.q, b.q) and np.array_equal(a.tau, b.tau)


@pytest.mark.parametrize(
    "data,key",
    [
        ({"vehicle": {"tau_mx": [1] * 6}}, "vehicle.tau_mx"),
        ({"durration": 3.0}, "durration"),
        ({"gains": {"funnel": {"eta": 1.0}}}, "gains.funnel.eta"),
        ({"gains": {"critic2": {}}}, "gains.critic2"),
        ({"gains": {"funnel": {"a": [1, 2]}}}, "gains.funnel.a"),
        ({"vehicle": {"tau_max": [0, 1, 1, 1, 1, 1]}}, "tau_max[0]"),
        ({"vehicle": {"weight": "heavy"}}, "vehicle.weight"),
        ({"trajectory": {"kind": "spiral"}}, "trajectory.kind"),
        ({"trajectory": {"kind": "constant", "radius": 2.0}}, "radius"),
        (
            {"trajectory": {"kind": "table", "times": [0, 0], "poses": [[0] * 6, [0] * 6]}},
            "times[1]",
        ),
        ({"format_version": 99}, "format_version"),
        ({"dt": -1.0}, "dt"),
    ],
)
def test_bad_scenario_files_name_the_key(data, key):
    with pytest.raises(ValueError) as info:
        af.Scenario.from_dict(data)
    assert key in str(info.value)


def test_broken_toml_file_is_a_clear_error(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("duration = [1, \n")
    with pytest.raises(ValueError, match="not a valid scenario TOML"):
        af.load_scenario(path)


def test_result_save_load_and_corruption(tmp_path):
    s = af.paper_scenario(1)
    s.duration = 2.0
    r = af.simulate(s, "ppc_mnn")
    path = tmp_path / "r.npz"
    r.save(path)
    back = af.load(path)
    assert back.controller == "ppc_mnn" and back.status.status == r.status.status
    for name in ("t", "q", "tau", "W", "V", "min_margin"):
        assert np.array_equal(getattr(back, name), getattr(r, name))
    assert back.scenario.to_dict() == r.scenario.to_dict()
    assert not list(tmp_path.glob(".tmp-*")), "atomic write left a temp file"
    data = path.read_bytes()
    (tmp_path / "truncated.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="truncated or corrupted"):
        af.load(tmp_path / "truncated.npz")
    (tmp_path / "garbage.npz").write_bytes(b"not a result")
    with pytest.raises(ValueError, match="auvfunnel result"):
        af.load(tmp_path / "garbage.npz")


def test_result_to_dataframe():
    s = af.paper_scenario(1)
    s.duration = 1.0
    r = af.simulate(s)
    frame = r.to_dataframe()
    assert len(frame) == len(r.t)
    assert np.array_equal(frame["e_z"].to_numpy(), r.e[:, 2])
    assert np.array_equal(frame["rho_4"].to_numpy(), r.rho[:, 3])
    assert frame.attrs["controller"] == "nfrlc"


def test_recorded_views_equal_copies_outlive_the_loop_and_never_change():
    s = af.paper_scenario(1)
    s.duration = 0.5
    loop = _core.ClosedLoop(s, "nfrlc")
    loop.run(200)
    copies, views = loop.signals(), loop.signals(copy=False)
    w_copies, w_views = loop.weights(), loop.weights(copy=False)
    assert copies.keys() == views.keys()
    for name in copies:
        assert views[name].shape == copies[name].shape
        assert np.array_equal(views[name], copies[name]), name
        assert copies[name].flags.owndata and not views[name].flags.owndata
    for name in ("t", "W", "V"):
        assert np.array_equal(w_views[name], w_copies[name]), name
    before = {name: views[name].copy() for name in views}
    loop.run()  # more rows are appended; the viewed ones stay as they were
    assert loop.status.status == _core.Status.finished
    assert all(np.array_equal(views[name], before[name]) for name in views)
    assert len(loop.signals()["t"]) > len(views["t"])
    result = af.Result.from_loop(loop)
    del loop  # the result's arrays keep the recorder alive
    import gc

    gc.collect()
    assert result.t[-1] == pytest.approx(0.5) and np.all(np.isfinite(result.e))
    assert result.V.shape[1] == 474 and np.isfinite(result.V).all()


def test_one_recorded_weight_entry_is_still_a_column():
    s = af.paper_scenario(1)
    s.duration = 0.5
    s.weights.w_entries = [3]
    s.weights.v_entries = [5]
    loop = _core.ClosedLoop(s, "nfrlc")
    loop.run()
    for copy in (True, False):
        weights = loop.weights(copy=copy)
        assert weights["W"].shape == weights["V"].shape == (len(weights["t"]), 1)
