"""What the restructuring guarantees beyond the numbers: the core stands alone (it imports
nothing of the Python package), the layouts of s and x_hat come from one table exported by the
C++ core, and the batches' SIMD target is an enum (the old ints still work, with a warning)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import auvfunnel as af
from auvfunnel import _core


def test_core_imports_nothing_of_the_python_package():
    """_core loaded alone (as a top-level module, no auvfunnel package): pickling a built-in
    controller and building scenarios work, the file methods say what to import, and no module
    of the package was imported."""
    code = textwrap.dedent(
        f"""
        import importlib.util, pickle, sys
        spec = importlib.util.spec_from_file_location("_core", {_core.__file__!r})
        core = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(core)
        sys.modules["_core"] = core
        c = core.NfrlcController()
        cls, args = c.__reduce__()
        assert cls is core.NfrlcController and args == (), (cls, args)
        assert core.PdController().__reduce__()[0] is core.PdController
        s = core.Scenario()
        try:
            s.to_dict()
        except RuntimeError as error:
            assert "import auvfunnel" in str(error), error
        else:
            raise AssertionError("to_dict without the package")
        leaked = sorted(m for m in sys.modules if m == "auvfunnel" or m.startswith("auvfunnel."))
        assert not leaked, leaked
        print("ALONE OK")
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "ALONE OK" in out.stdout


def test_pickled_builtin_controllers_are_fresh_controllers_of_their_kind():
    import pickle

    for cls in (
        _core.NfrlcController,
        _core.PpcMnnController,
        _core.NppofcController,
        _core.PdController,
    ):
        back = pickle.loads(pickle.dumps(cls()))
        assert type(back) is cls and back.kind == cls().kind


def test_the_scenario_file_methods_are_registered_by_the_package():
    s = af.paper_scenario(2)
    back = _core.Scenario.from_dict(s.to_dict())
    assert back.to_dict() == s.to_dict()


def test_state_layout_table():
    layout = _core.state_layout()
    assert list(layout) == ["q", "nu", "l1", "l2", "W", "V", "F", "p_hat"]
    sizes = [b.stop - b.start for b in layout.values()]
    assert sizes == [6, 6, 6, 6, 42, 474, 72, 6]
    starts = [b.start for b in layout.values()]
    assert starts == list(np.cumsum([0] + sizes[:-1]))  # contiguous, in order
    assert layout["p_hat"].stop == 618
    loop = _core.ClosedLoop(af.paper_scenario(1), "nfrlc")
    s = loop.state
    assert np.array_equal(s[layout["q"]], af.paper_scenario(1).q0)
    assert np.array_equal(s[layout["p_hat"]], af.paper_scenario(1).gains.nfrlc.p0)


def test_network_input_layout_table_is_what_the_law_builds():
    """Each block of x_hat sits where the table says: one evaluation's x_hat, read through the
    table, equals the signals it was built from."""
    layout = _core.network_input_layout()
    assert list(layout)[0] == "bias" and layout["bias"] == slice(0, 1, 1)
    assert sum(b.stop - b.start for b in layout.values()) == 79
    scenario = af.paper_scenario(1)
    loop = _core.ClosedLoop(scenario, "nfrlc")
    for _ in range(50):
        loop.step()
    tau_prev = np.linspace(-20.0, 20.0, 6)
    d = loop.evaluate(loop.time, loop.state, tau_prev)
    x = np.asarray(d["x_hat"])
    assert x[layout["bias"]][0] == 1.0
    assert np.array_equal(x[layout["epsilon"]], d["epsilon"])
    assert np.array_equal(x[layout["tau_prev"]], tau_prev)
    assert np.array_equal(x[layout["q"]], loop.state[:6])
    assert np.array_equal(x[layout["nu_hat"]], d["nu_hat"])
    assert np.array_equal(x[layout["epsilon_dot_hat"]], d["epsilon_dot_hat"])
    assert np.array_equal(x[layout["eta_lower"]], d["funnel"]["eta_lower"])
    assert np.array_equal(x[layout["eta_upper_ddot"]], d["funnel"]["eta_upper_ddot"])
    assert np.array_equal(x[layout["q_desired_dot"]], d["q_d_dot"])
    assert np.array_equal(x[layout["q_desired_ddot"]], d["q_d_ddot"])


def test_simd_target_enum_and_deprecated_ints():
    loops = [_core.ClosedLoop(af.paper_scenario(1), "pd")]
    assert _core.ClosedLoopBatch(loops, _core.SimdTarget.portable).lanes == 4
    assert (
        _core.ClosedLoopBatch([_core.ClosedLoop(af.paper_scenario(1), "pd")], "portable").lanes == 4
    )
    with pytest.warns(DeprecationWarning, match="SimdTarget"):
        _core.ClosedLoopBatch([_core.ClosedLoop(af.paper_scenario(1), "pd")], 0)
    settings = _core.BatchSettings()
    assert settings.target == _core.SimdTarget.automatic
    with pytest.warns(DeprecationWarning):
        settings.target = 1
    assert settings.target == _core.SimdTarget.avx2
    assert _core.simd_target_name(_core.SimdTarget.avx512) == "avx512"
    with pytest.raises(ValueError, match="target"):
        _core.ClosedLoopBatch([_core.ClosedLoop(af.paper_scenario(1), "pd")], "fast")


PARAMETER_STRUCTS = (
    "MonitorSettings",
    "WeightRecording",
    "NfrlcParameters",
    "PdParameters",
    "ControllerGains",
    "EnvironmentParameters",
    "FunnelParameters",
    "ActorParameters",
    "CriticParameters",
    "ObserverParameters",
    "ThrusterParameters",
    "AllocationSettings",
    "HelixTrajectory",
    "ConstantTrajectory",
    "SinusoidTrajectory",
    "ObservationSettings",
    "VehicleParameters",
)


@pytest.mark.parametrize("name", PARAMETER_STRUCTS)
def test_repr_shows_every_bound_field_in_binding_order(name):
    """The repr of a parameter struct is built from its bound fields (one list: the binding),
    so a field added in C++ shows up without a second list to edit."""
    import re

    cls = getattr(_core, name)
    fields = [k for k, v in cls.__dict__.items() if isinstance(v, property)]
    text = repr(cls())
    assert text.startswith(name + "(")
    depth, top = 0, []
    for m in re.finditer(r"[()\[\]]|(?:(?<=\()|(?<=, ))(\w+)=", text):
        token = m.group(0)
        if token in "([":
            depth += 1
        elif token in ")]":
            depth -= 1
        elif depth == 1:
            top.append(m.group(1))
    assert top == fields


@pytest.mark.slow
def test_the_whole_suite_collects_every_layer(tmp_path):
    """`pytest` from the repository root collects every test folder (pytest skips folders named
    like build trees, `build` among them, unless told), and the slow tier is marked slow.

    One collection (it takes most of this test's time): a plugin prints each collected test with
    whether `-m "not slow"` would keep it."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    (tmp_path / "layers_probe.py").write_text(
        textwrap.dedent(
            """
            def pytest_collection_finish(session):
                for item in session.items:
                    slow = item.get_closest_marker("slow") is not None
                    print("LAYER", "slow" if slow else "fast", item.nodeid)
            """
        )
    )
    out = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider"]
        + ["-p", "layers_probe"],
        cwd=root,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(tmp_path)},
    )
    tiers = [
        line.split(maxsplit=2)[1:] for line in out.stdout.splitlines() if line.startswith("LAYER ")
    ]
    folders = {nodeid.split("/")[1] for _, nodeid in tiers if nodeid.startswith("tests/")}
    assert {"core", "api", "paper", "slow"} <= folders, (folders, out.stderr[-2000:])
    fast_in_slow = [n for tier, n in tiers if tier == "fast" and n.startswith("tests/slow/")]
    assert not fast_in_slow, fast_in_slow
