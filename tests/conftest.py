"""Shared fixtures and helpers of the test suite."""

from __future__ import annotations

import os
import re
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

import auvfunnel as af
from auvfunnel import reference as ref
from auvfunnel.scenarios import reference_params

_SLOW = os.path.join(os.path.dirname(os.path.abspath(__file__)), "slow") + os.sep


def pytest_collection_modifyitems(config, items):
    """Every test under tests/slow/ (compilers, sanitizers, fuzzing, the site, notebooks) is
    ``slow``: ``pytest -m "not slow"`` is the fast tier."""
    for item in items:
        if str(item.path).startswith(_SLOW):
            item.add_marker(pytest.mark.slow)
        # pytest-xdist (-n auto --dist loadgroup): the tests that share an expensive session
        # fixture run on one worker, so that it is made once (the sanitizer build; the executed
        # notebooks, which the site renders)
        name = item.path.name
        if name == "test_sanitizers.py":
            item.add_marker(pytest.mark.xdist_group("sanitizer_build"))
        elif name in ("test_notebooks.py", "test_docs.py"):
            item.add_marker(pytest.mark.xdist_group("executed_notebooks"))


def relative_error(a, b) -> float:
    """Norm-wise relative error ||a - b|| / ||b|| (absolute when b is zero)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    scale = np.linalg.norm(b)
    diff = np.linalg.norm(a - b)
    return float(diff / scale) if scale > 0 else float(diff)


_COMMON = dict(
    deadline=None,
    print_blob=True,
    suppress_health_check=[
        HealthCheck.too_slow,
        HealthCheck.data_too_large,
        HealthCheck.filter_too_much,
    ],
)
settings.register_profile("ci", max_examples=60, **_COMMON)
settings.register_profile("long", max_examples=2000, **_COMMON)
# the properties re-run on the sanitized core (tests/slow/test_sanitizers.py): the same
# strategies, fewer draws (the 'ci' draws already ran on the Release core)
settings.register_profile("sanitize", max_examples=10, **_COMMON)
if os.environ.get("HYPOTHESIS_PROFILE"):
    settings.load_profile(os.environ["HYPOTHESIS_PROFILE"])
elif settings.get_current_profile_name() == "default":
    settings.load_profile("ci")


@pytest.fixture
def scenario1():
    return af.paper_scenario(1)


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


def random_state(rng, params):
    """A random closed-loop state near the scenario's initial state (inside the funnel)."""
    s = ref.initial_state(params).copy()
    s[0:6] = params["q0"] + rng.normal(0.0, 0.3, 6)
    s[6:12] = rng.normal(0.0, 0.5, 6)
    s[12:24] = rng.normal(0.0, 1.0, 12)
    s[24:] = rng.normal(0.0, 0.3, s.size - 24)
    return s


def require(module: str):
    """Import a module of the test extra, or fail (never skip): CI installs '.[test]', so a
    missing one is a broken environment, not an optional feature."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as error:
        pytest.fail(
            f"{module} is part of the test extra: pip install '.[test]' ({error})", pytrace=False
        )


def names_field(message: str, field: str) -> bool:
    """``message`` names ``field`` (``a``, ``a[5]``, ``gains.funnel.a``) as the validators do,
    "<field>[<index>]: ..." or the dotted key, not merely as a substring: "a[5]" is inside
    "beta[5]", and a one-letter name is inside almost any message."""
    if "." in field and field in message:
        return True
    name, _, index = field.rpartition(".")[2].partition("[")
    index = re.escape("[" + index) if index else r"(?:\[[0-9, ]+\])?"
    return re.search(rf"(?:^|[\s(.'\"]){re.escape(name)}{index}: ", message) is not None


# ------------------------------------------------ scenarios compared through bound attributes


def _properties(obj) -> list[str]:
    """The public data attributes of a bound object (pybind11 def_readwrite / def_property)."""
    return sorted(
        n
        for n in dir(type(obj))
        if not n.startswith("_") and isinstance(getattr(type(obj), n), property)
    )


def _is_struct(value) -> bool:
    if hasattr(type(value), "__members__"):  # a bound enum (its name/value are not fields)
        return False
    return type(value).__module__.startswith("auvfunnel") and bool(_properties(value))


def _leaves(obj, prefix=()):
    """(path, value) of every data attribute below ``obj``, recursing into bound structs."""
    for name in _properties(obj):
        value = getattr(obj, name)
        if _is_struct(value):
            yield from _leaves(value, (*prefix, name))
        elif isinstance(value, list) and value and all(_is_struct(v) for v in value):
            yield (*prefix, name, "len"), len(value)  # a list of structs (thrusters)
            for i, item in enumerate(value):
                yield from _leaves(item, (*prefix, name, i))
        else:
            yield (*prefix, name), value


def _same(a, b) -> bool:
    """Bit-identical values of the same kind (floats, ints, bools, arrays, lists)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()
    if type(a) is not type(b):
        return False
    if isinstance(a, float):
        return np.float64(a).tobytes() == np.float64(b).tobytes()
    return a == b


def assert_same_scenario(a, b):
    """Every bound field of ``a`` equals the one of ``b``, bit for bit (trajectory included)."""
    assert type(a.trajectory) is type(b.trajectory)
    la, lb = dict(_leaves(a)), dict(_leaves(b))
    assert la.keys() == lb.keys()
    different = [".".join(p) for p in la if not _same(la[p], lb[p])]
    assert not different, different


__all__ = [
    "relative_error",
    "random_state",
    "reference_params",
    "ref",
    "assert_same_scenario",
    "names_field",
    "require",
]


# The notebooks executed once per session: tests/slow/test_notebooks.py checks each executed
# notebook, and tests/slow/test_docs.py renders the same executed copies into the site
# (AUVFUNNEL_DOCS_EXECUTED, read by tools/mkdocs_hooks.py), so they run once, not twice.
NOTEBOOK_DIR = Path(__file__).resolve().parents[1] / "notebooks"
NOTEBOOK_CELL_TIMEOUT = 300
#: the cell appended (in memory only) that reports which auvfunnel the kernel imported
CHECK_CELL = (
    "import auvfunnel as _af, os as _os\nprint('AUVFUNNEL', _os.path.realpath(_af.__file__))"
)


class ExecutedNotebooks:
    """Every notebook of ``notebooks/`` executed in quick mode (``AUVFUNNEL_QUICK=1``).

    ``folder`` holds the executed copies (without the check cell) for the site;
    ``errors[name]`` is the exception of a notebook that failed, ``imported[name]`` the
    auvfunnel its kernel imported (printed by the check cell)."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.errors: dict[str, BaseException] = {}
        self.imported: dict[str, str] = {}
        self.outputs: dict[str, list] = {}


def _execute(path: Path, workdir: Path, result: ExecutedNotebooks) -> None:
    import nbclient
    import nbformat

    nb = nbformat.read(path, as_version=4)
    nb.cells.append(nbformat.v4.new_code_cell(CHECK_CELL))
    workdir.mkdir(parents=True, exist_ok=True)
    client = nbclient.NotebookClient(
        nb,
        timeout=NOTEBOOK_CELL_TIMEOUT,
        kernel_name="python3",
        resources={"metadata": {"path": str(workdir)}},
        allow_errors=False,
    )
    try:
        client.execute()  # raises CellExecutionError on the first failing cell
    except BaseException as error:  # reported by the notebook's own test
        result.errors[path.name] = error
        return
    check = nb.cells.pop()
    result.imported[path.name] = "".join(out.get("text", "") for out in check.get("outputs", []))
    result.outputs[path.name] = [
        out for cell in nb.cells if cell.cell_type == "code" for out in cell.get("outputs", [])
    ]
    nbformat.write(nb, result.folder / path.name)


@pytest.fixture(scope="session")
def executed_notebooks(tmp_path_factory) -> ExecutedNotebooks:
    """The notebooks executed once, two kernels at a time (each kernel in its own scratch
    folder). The kernels are subprocesses that inherit this environment: PYTHONPATH puts the
    auvfunnel under test first, and AUVFUNNEL_QUICK=1 selects the quick variant."""
    import auvfunnel

    result = ExecutedNotebooks(tmp_path_factory.mktemp("executed-notebooks"))
    work = tmp_path_factory.mktemp("notebook-work")
    package_root = str(Path(auvfunnel.__file__).resolve().parent.parent)
    with pytest.MonkeyPatch.context() as patch:
        pythonpath = os.environ.get("PYTHONPATH", "")
        patch.setenv("PYTHONPATH", os.pathsep.join(p for p in (package_root, pythonpath) if p))
        patch.setenv("AUVFUNNEL_QUICK", "1")
        with ThreadPoolExecutor(max_workers=2) as pool:
            for future in [
                pool.submit(_execute, path, work / path.stem, result)
                for path in sorted(NOTEBOOK_DIR.glob("*.ipynb"))
            ]:
                future.result()
    return result
