"""The ``auvfunnel`` command line writes a complete results folder."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

import auvfunnel as af
from auvfunnel.cli import main


def test_run_writes_results_metrics_and_figure(tmp_path, capsys):
    out = tmp_path / "run"
    assert (
        main(["run", "paper1", "--controller", "nfrlc", "--duration", "2", "--out", str(out)]) == 0
    )
    for name in (
        "result.npz",
        "signals.csv",
        "scenario.toml",
        "metrics.csv",
        "metrics.md",
        "figure_sheet.png",
    ):
        assert (out / name).stat().st_size > 0, name
    printed = capsys.readouterr().out
    assert "status: finished" in printed and "min_margin" in printed
    result = af.load(out / "result.npz")
    assert result.finished and result.t[-1] == 2.0
    assert af.load_scenario(out / "scenario.toml").duration == 2.0


def test_run_a_thruster_driven_preset_by_name(tmp_path, capsys):
    out = tmp_path / "blue"
    assert (
        main(["run", "bluerov2_heavy", "--controller", "pd", "--duration", "1", "--out", str(out)])
        == 0
    )
    assert (out / "thrusters.png").stat().st_size > 0
    assert "thruster_saturation_fraction" in capsys.readouterr().out
    result = af.load(out / "result.npz")
    assert result.has_thrusters and result.thruster_force.shape[1] == 8
    np.testing.assert_array_equal(
        result.thruster_force, af.simulate(result.scenario, "pd").thruster_force
    )
    assert len(af.load_scenario(out / "scenario.toml").vehicle.thrusters) == 8


@pytest.mark.slow  # renders or runs whole scenarios; the full suite runs it
def test_run_from_a_scenario_file_and_compare(tmp_path):
    s = af.paper_scenario(2)
    s.duration = 1.0
    path = tmp_path / "mine.toml"
    s.to_toml(path)
    assert main(["run", str(path), "--controller", "ppc_mnn", "--out", str(tmp_path / "a")]) == 0
    assert (
        main(["compare", str(path), "--controllers", "nfrlc", "pd", "--out", str(tmp_path / "b")])
        == 0
    )
    assert (tmp_path / "b" / "comparison.csv").exists() and (tmp_path / "b" / "pd.npz").exists()
    a = af.load(tmp_path / "a" / "result.npz")
    b = af.simulate(s, "ppc_mnn")
    assert np.array_equal(a.q, b.q)


def test_bad_scenario_name_and_help(capsys):
    assert main(["run", "nonexistent.toml"]) == 1
    assert "neither paper1, paper2" in capsys.readouterr().err
    env = dict(os.environ)
    done = subprocess.run(
        [sys.executable, "-m", "auvfunnel", "--help"], capture_output=True, text=True, env=env
    )
    assert done.returncode == 0 and "run" in done.stdout and "report" in done.stdout
    done = subprocess.run(
        [sys.executable, "-m", "auvfunnel", "run", "--help"],
        capture_output=True,
        text=True,
        env=env,
    )
    assert done.returncode == 0 and "--controller" in done.stdout
