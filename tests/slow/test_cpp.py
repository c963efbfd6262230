"""Builds the C++ unit tests (ctest) and runs them: the mirrored C++ side of the test suite,
including the no-allocation test of the hot loop. The build is Release, but CMakeLists.txt
builds the no-malloc core and test with EIGEN_RUNTIME_NO_MALLOC and without NDEBUG (so Eigen's
guard is armed) and, on Linux, counts every malloc of the core (ld --wrap)."""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _cmake() -> str | None:
    return shutil.which("cmake")


@pytest.fixture(scope="module")
def cpp_build(tmp_path_factory):
    if _cmake() is None:
        pytest.fail("cmake is needed for the C++ tests (pip install '.[test]' brings it)")
    build = tmp_path_factory.mktemp("cpp-build")
    configure = [
        _cmake(),
        "-S",
        str(ROOT),
        "-B",
        str(build),
        "-DCMAKE_BUILD_TYPE=Release",
        "-DAUVFUNNEL_BUILD_PYTHON=OFF",
        "-DAUVFUNNEL_BUILD_TESTS=ON",
        f"-DPython_EXECUTABLE={sys.executable}",
    ]
    if shutil.which("ninja"):
        configure += ["-G", "Ninja"]
    subprocess.run(configure, check=True, capture_output=True, text=True)
    jobs = str(os.cpu_count() or 2)
    done = subprocess.run(
        [_cmake(), "--build", str(build), "-j", jobs], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-4000:]
    return build


@pytest.mark.parametrize("executable", ["auvfunnel_tests", "auvfunnel_nomalloc_tests"])
def test_cpp_unit_tests(cpp_build, executable):
    done = subprocess.run(
        [str(cpp_build / executable)], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stdout
    assert " 0 failed" in done.stdout.splitlines()[-1]
    if executable == "auvfunnel_nomalloc_tests":
        # the guards' self-test ran: Eigen's assertion is compiled in (and, on Linux, the
        # malloc counter sees an Eigen temporary)
        assert "ok     guards_catch_an_eigen_temporary" in done.stdout
