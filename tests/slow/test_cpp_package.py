"""The installed C++ package: a user's own CMake project (examples/cpp) finds it with
find_package(auvfunnel CONFIG), builds a ~30-line controller against it and runs Scenario 1;
its numbers equal those of the same controller written in Python."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import auvfunnel as af

ROOT = Path(__file__).resolve().parents[2]


class FiniteDifferencePD(af.Controller):
    def reset(self, scenario):
        self.previous = None

    def update(self, t, m):
        e = m.q - m.q_desired
        rate = np.zeros(6) if self.previous is None else (e - self.previous) / m.period
        self.previous = e
        return af.kinematics_matrix(m.q).T @ (-100.0 * e - 300.0 * rate)


def test_cpp_example_builds_and_runs_against_the_installed_package(tmp_path):
    if shutil.which("cmake") is None:
        pytest.fail("cmake is needed (pip install '.[test]')")
    package = Path(af.cmake_dir())  # FileNotFoundError when the package was not installed
    assert (package / "auvfunnelConfig.cmake").is_file()
    assert (Path(af.get_include()) / "auvfunnel" / "closed_loop.hpp").is_file()
    prefixes = [
        str(Path(p) / "cmeel.prefix") for p in sys.path if (Path(p) / "cmeel.prefix").is_dir()
    ]
    build = tmp_path / "build"
    configure = [
        "cmake",
        "-S",
        str(ROOT / "examples" / "cpp"),
        "-B",
        str(build),
        f"-Dauvfunnel_DIR={package}",
        "-DCMAKE_BUILD_TYPE=Release",
    ]
    if prefixes:
        configure.append("-DCMAKE_PREFIX_PATH=" + ";".join(prefixes))
    if shutil.which("ninja"):
        configure += ["-G", "Ninja"]
    env = dict(os.environ)
    for step in (configure, ["cmake", "--build", str(build)]):
        done = subprocess.run(step, capture_output=True, text=True, env=env)
        assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    ran = subprocess.run(
        [str(build / "my_controller")], capture_output=True, text=True, timeout=120
    )
    assert ran.returncode == 0, ran.stdout + ran.stderr
    assert "controller cpp_pd: finished at t = 100 s" in ran.stdout
    margins = [float(v) for v in re.search(r"min_margin (.*)", ran.stdout).group(1).split()]

    scenario = af.paper_scenario(1)
    scenario.control_period = 0.01
    python = af.simulate(scenario, FiniteDifferencePD())
    np.testing.assert_allclose(margins, python.min_margin, rtol=1e-3, atol=1e-3)
