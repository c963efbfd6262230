"""One style for all code: ruff (settings in pyproject.toml) and .clang-format."""

from __future__ import annotations

import pathlib
import shutil
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
PYTHON_DIRS = ["python", "tests", "benchmarks", "tools"]


def _cpp_files():
    for pattern in ("cpp/**/*.hpp", "cpp/**/*.cpp", "benchmarks/*.cpp", "examples/**/*.cpp"):
        yield from sorted(ROOT.glob(pattern))


def test_ruff_lint_and_format():
    if shutil.which("ruff") is None:
        pytest.fail("ruff is needed (pip install '.[test]')")
    lint = subprocess.run(["ruff", "check", *PYTHON_DIRS], cwd=ROOT, capture_output=True, text=True)
    assert lint.returncode == 0, lint.stdout[-3000:]
    fmt = subprocess.run(
        ["ruff", "format", "--check", *PYTHON_DIRS], cwd=ROOT, capture_output=True, text=True
    )
    assert fmt.returncode == 0, fmt.stdout[-3000:]


def test_cpp_follows_clang_format():
    exe = shutil.which("clang-format")
    if exe is None:
        pytest.fail("clang-format is needed (pip install '.[test]')")
    files = [str(p) for p in _cpp_files()]
    assert len(files) > 20
    done = subprocess.run(
        [exe, "--dry-run", "--Werror", *files], cwd=ROOT, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr[-3000:]
