"""The example notebooks run headless (AUVFUNNEL_QUICK=1) and are stored without outputs."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest
from conftest import require

nbformat = require("nbformat")  # the test extra: fail, never skip, where one is missing
nbclient = require("nbclient")
require("ipykernel")
require("matplotlib")

import auvfunnel  # noqa: E402

NOTEBOOK_DIR = Path(__file__).resolve().parents[2] / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
EXPECTED = [
    "01_scenario1.ipynb",
    "02_scenario2.ipynb",
    "03_compare_controllers.ipynb",
    "04_tuning.ipynb",
    "05_your_own_vehicle.ipynb",
    "06_monte_carlo.ipynb",
    "07_digital_control.ipynb",
    "08_your_own_controller.ipynb",
    "09_real_vehicles.ipynb",
    "10_gymnasium.ipynb",
    "11_chatter.ipynb",
    "12_navigation.ipynb",
    "13_field_controllers.ipynb",
]


def test_expected_notebooks_exist():
    assert [p.name for p in NOTEBOOKS] == EXPECTED


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_is_stored_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    for i, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        assert cell.get("outputs", []) == [], f"{path.name}: cell {i} has outputs"
        assert cell.get("execution_count") is None, f"{path.name}: cell {i} has an execution count"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_uses_only_the_public_api(path):
    nb = nbformat.read(path, as_version=4)
    source = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    assert "import auvfunnel as af" in source
    assert "_core" not in source, f"{path.name} uses the private extension module"
    private = re.findall(r"\b(?:af|plotting)\._\w+", source)
    assert not private, f"{path.name} uses private names {private}"
    assert "AUVFUNNEL_QUICK" in nb.cells[1].source or "AUVFUNNEL_QUICK" in nb.cells[0].source


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_executes(path, executed_notebooks):
    # executed once per session (tests/slow/conftest.py), in quick mode, by a kernel that
    # inherits this environment; the site renders the same executed copies
    error = executed_notebooks.errors.get(path.name)
    if error is not None:
        raise error  # CellExecutionError: the failing cell and its traceback
    errors = [o for o in executed_notebooks.outputs[path.name] if o.get("output_type") == "error"]
    assert not errors
    # The kernel imported the package under test, not another installed copy.
    printed = executed_notebooks.imported[path.name]
    assert f"AUVFUNNEL {os.path.realpath(auvfunnel.__file__)}" in printed
