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


# --------------------------------------------------------------------- library and paper study

STUDY_MODULES = (
    "auvfunnel.paper",
    "auvfunnel.chatter",
    "auvfunnel.studies",
    "auvfunnel.reproduction",
)


def _python(code: str, *options: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, *options, "-c", code], capture_output=True, text=True, timeout=120
    )


def test_import_auvfunnel_loads_no_study_module():
    done = _python("import sys, auvfunnel; print(' '.join(sorted(sys.modules)))")
    assert done.returncode == 0, done.stderr
    loaded = done.stdout.split()
    assert "auvfunnel.comparison" in loaded  # (the check sees the package's modules)
    assert not [m for m in loaded if m.startswith(STUDY_MODULES)]


def test_the_package_uses_no_deprecated_path():
    code = (
        "import auvfunnel as af, auvfunnel.paper, auvfunnel.cli\n"
        "af.report, af.chatter, af.studies, af.paper.report\n"
        "import auvfunnel.paper.reproduction, auvfunnel.paper.studies, auvfunnel.paper.chatter\n"
    )
    done = _python(code, "-W", "error::DeprecationWarning")
    assert done.returncode == 0, done.stderr


def _repository_imports() -> list[str]:
    """The top-level auvfunnel imports of the benchmarks, examples, tests and notebooks' code
    cells (an import inside a function is a test's own business: the deprecation tests)."""
    import ast
    import json

    sources = [ROOT.glob("benchmarks/*.py"), ROOT.glob("examples/*.py"), ROOT.glob("tests/*/*.py")]
    texts = [p.read_text() for group in sources for p in group]
    for notebook in ROOT.glob("notebooks/*.ipynb"):
        cells = json.loads(notebook.read_text())["cells"]
        texts += ["".join(c["source"]) for c in cells if c["cell_type"] == "code"]
    lines = set()
    for text in texts:
        text = "\n".join(line for line in text.splitlines() if not line.startswith(("%", "!")))
        for node in ast.parse(text).body:
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module or ""]
            if any(name.split(".")[0] == "auvfunnel" for name in names):
                lines.add(ast.unparse(node))
    return sorted(lines)


def test_benchmarks_examples_tests_and_notebooks_import_no_deprecated_path():
    lines = [
        line
        for line in _repository_imports()
        if "gym" not in line  # (gymnasium is an optional extra)
    ]
    assert any("auvfunnel.paper" in line for line in lines)
    code = "import warnings\nwarnings.simplefilter('error', DeprecationWarning)\n" + "\n".join(
        lines
    )
    done = _python(code)
    assert done.returncode == 0, done.stderr


def test_api_pages_name_no_deprecated_path():
    import importlib
    import warnings

    directives = set()
    for page in (ROOT / "docs" / "api").glob("*.md"):
        directives.update(re.findall(r"^::: *([\w.]+) *$", page.read_text(), flags=re.M))
    assert "auvfunnel.paper.reproduction" in directives
    for directive in sorted(directives):
        if ".gym" in directive:
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("error", DeprecationWarning)
            parts = directive.split(".")
            for k in range(len(parts), 0, -1):  # the longest importable module, then attributes
                try:
                    obj = importlib.import_module(".".join(parts[:k]))
                    break
                except ModuleNotFoundError:
                    continue
            for name in parts[k:]:
                obj = getattr(obj, name)
        assert obj.__name__.split(".")[-1] == parts[-1] or hasattr(obj, "__doc__"), directive


def _fresh_import(name: str):
    """Import ``name`` again (its old shim runs again: the warning is seen each time)."""
    import importlib

    for key in [k for k in sys.modules if k == name]:
        del sys.modules[key]
    return importlib.import_module(name)


@pytest.mark.parametrize(
    "old, new",
    [
        ("auvfunnel.reproduction", "auvfunnel.paper.reproduction"),
        ("auvfunnel.studies", "auvfunnel.paper.studies"),
        ("auvfunnel.chatter", "auvfunnel.paper.chatter"),
    ],
)
def test_moved_modules_warn_and_are_the_new_modules(old, new):
    import importlib

    with pytest.warns(DeprecationWarning, match=re.escape(new)):
        module = _fresh_import(old)
    assert module is importlib.import_module(new)
    assert sys.modules[old] is module


@pytest.mark.parametrize(
    "name, new",
    [
        ("gain_study", "auvfunnel.paper.experiments.gain_study"),
        ("time_controllers", "auvfunnel.paper.experiments.time_controllers"),
        ("sensitivity", "auvfunnel.paper.experiments.sensitivity"),
        ("report", "auvfunnel.paper.report"),
        ("PAPER_CPU_MS", "auvfunnel.paper.reproduction.PAPER_CPU_MS"),
    ],
)
def test_moved_comparison_names_warn_and_are_the_same_objects(name, new):
    import importlib

    import auvfunnel.comparison as comparison

    module, _, attribute = new.rpartition(".")
    with pytest.warns(DeprecationWarning, match=re.escape(new)):
        old = getattr(comparison, name)
    assert old is getattr(importlib.import_module(module), attribute)


def test_lazy_study_attributes_are_the_paper_objects_without_a_warning():
    import warnings

    import auvfunnel.paper as paper

    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        assert af.report is paper.report is paper.reproduction.report
        assert af.chatter is paper.chatter and af.studies is paper.studies
        assert af.paper is paper
    assert {"report", "chatter", "studies", "paper"} <= set(dir(af))
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        af.nope  # noqa: B018


# --------------------------------------------------------------------- the controller registry


def test_the_registry_lists_the_core_laws_once():
    from auvfunnel import cli, comparison, reference, registry
    from auvfunnel.paper import reproduction

    assert set(registry.NAMES) == set(_core.ControllerKind.__members__)
    for law in registry.LAWS:
        assert issubclass(law.cls, _core.Controller)
        assert law.cls().name() == law.name
        assert law.kind == _core.controller_from_name(law.name)
        assert law.description and law.label and law.color
    assert registry.NAMES == comparison.DEFAULT_CONTROLLERS
    # the command line takes the field's laws too (docs/controllers.md)
    assert cli.CONTROLLERS == registry.ALL_NAMES == registry.NAMES + registry.FIELD_NAMES
    for law in registry.FIELD_LAWS:
        assert issubclass(law.cls, _core.Controller) and law.cls().name() == law.name
        assert isinstance(law.cls().parameters, law.parameters)
        assert law.name not in _core.ControllerKind.__members__
        assert registry.label(law.name) == law.label and registry.color(law.name) == law.color
    assert len(set(registry.COLORS.values())) == len(registry.ALL_NAMES)
    assert comparison.LABELS == registry.LABELS
    assert reproduction.LABELS is registry.LABELS
    # the NumPy oracle keeps its own list (it implements these laws by hand): the same names
    assert reference.CONTROLLERS == registry.NAMES
    assert registry.law("pd").label == "PD (floor)" and registry.color("mine") is None
    assert registry.label("mine") == "mine"
    with pytest.raises(ValueError, match="controller: expected one of nfrlc, ppc_mnn"):
        registry.law("nope")


def _top_level_imports(path: pathlib.Path) -> set[str]:
    import ast

    found = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            found.add("." * node.level + (node.module or ""))
    return found


def test_registry_and_reference_import_nothing_of_the_core_at_import():
    package = ROOT / "python" / "auvfunnel"
    assert _top_level_imports(package / "registry.py") <= {"__future__", "dataclasses", "typing"}
    # the NumPy reference stays independent of the C++ core (and of the rest of the package)
    assert _top_level_imports(package / "reference.py") <= {"numpy", "types"}


def test_controller_error_messages_list_the_registry():
    with pytest.raises(TypeError, match="'nfrlc', 'ppc_mnn', 'nppofc', 'pd'"):
        af.simulate(af.paper_scenario(1), 3.5)


# --------------------------------------------------------------------- runner knobs


def _short(duration=0.5):
    s = af.paper_scenario(1)
    s.duration = duration
    return s


def test_simulate_batch_takes_workers_and_warns_for_threads():
    scenarios = [_short(), _short(0.3)]
    want = [r.e for r in af.simulate_batch(scenarios, "pd", workers=1)]
    with pytest.warns(
        DeprecationWarning, match="simulate_batch: threads=2 is deprecated, use workers"
    ):
        got = af.simulate_batch(scenarios, "pd", threads=2)
    assert all(np.array_equal(a, b.e) for a, b in zip(want, got))
    with pytest.raises(ValueError, match="workers: must be None"):
        af.simulate_batch(scenarios, "pd", workers=0)
    with pytest.raises(ValueError, match="not both"):
        af.simulate_batch(scenarios, "pd", workers=2, threads=2)


def test_run_many_takes_workers_and_batch_and_warns_for_parallel():
    from auvfunnel.comparison import run_many

    jobs = [(k, _short(), c) for k, c in enumerate(("nfrlc", "nfrlc", "pd"))]
    want = run_many(jobs, workers=1)
    for kwargs in ({"workers": None}, {"workers": 2, "batch": True}):
        got = run_many(jobs, **kwargs)
        assert all(np.array_equal(want[k].e, got[k].e) for k in want)
    with pytest.warns(
        DeprecationWarning, match="run_many: parallel=False is deprecated, use workers"
    ):
        got = run_many(jobs, parallel=False)
    assert all(np.array_equal(want[k].e, got[k].e) for k in want)
    with pytest.warns(DeprecationWarning, match="a bool for workers"):
        run_many(jobs[:1], True)  # the former positional parallel


def test_gain_study_and_figures_warn_for_parallel(tmp_path):
    from auvfunnel.paper import experiments, figures

    s = _short(0.2)
    args = (s, ("pd",), (1.0,), (1.0,))
    want = experiments.gain_study(*args, workers=1)
    with pytest.warns(DeprecationWarning, match="gain_study: parallel=True is deprecated"):
        got = experiments.gain_study(*args, parallel=True)
    assert want.drop(columns="wall_time").equals(got.drop(columns="wall_time"))
    with pytest.warns(DeprecationWarning, match="figures: parallel=False is deprecated"):
        figures(tmp_path, scenarios=(1,), controllers=("pd",), duration=0.1, parallel=False)


# --------------------------------------------------------------------- uncertainty


def test_draw_initial_pose_is_perturbs_draw_and_inside_the_funnel():
    from auvfunnel.uncertainty import draw_initial_pose

    s = _short()
    for seed in range(5):
        perturbed = af.perturb(s, af.Uncertainty(initial_pose=0.7), seed)
        rng = np.random.default_rng(seed)
        rng.uniform(0.0, 2.0 * np.pi, 6)  # perturb's draws before the pose: the phases
        rng.integers(0, 2**63 - 1)  # and the environment's seed
        q0 = draw_initial_pose(s, rng, 0.7)
        assert np.array_equal(q0, perturbed.q0)
        # the arithmetic of the draw, in this order (bit for bit what sweeps have always drawn)
        rng = np.random.default_rng(seed)
        rng.uniform(0.0, 2.0 * np.pi, 6)
        rng.integers(0, 2**63 - 1)
        unit = rng.uniform(-1.0, 1.0, 6)
        funnel = _core.Funnel(s.gains.funnel).evaluate(0.0)
        lower, upper = np.array(funnel.lower), np.array(funnel.upper)
        q_d0 = np.array(s.trajectory.evaluate(0.0).pose)
        assert np.array_equal(
            q0, q_d0 + 0.5 * (upper + lower) + 0.7 * (0.5 * (upper - lower)) * unit
        )
        funnel = _core.Funnel(s.gains.funnel).evaluate(0.0)
        e0 = q0 - np.array(s.trajectory.evaluate(0.0).pose)
        assert np.all((e0 > np.array(funnel.lower)) & (e0 < np.array(funnel.upper)))
    middle = draw_initial_pose(s, np.random.default_rng(0), 0.0)
    assert np.array_equal(middle, draw_initial_pose(s, np.random.default_rng(1), 0))
    for bad in (-0.1, float("nan"), "x"):
        with pytest.raises(ValueError, match="fraction: must be a finite number >= 0"):
            draw_initial_pose(s, np.random.default_rng(0), bad)
    import importlib

    sweep_module = importlib.import_module("auvfunnel.sweep")  # (af.sweep is the function)
    assert sweep_module.Uncertainty is af.Uncertainty and sweep_module.perturb is af.perturb
