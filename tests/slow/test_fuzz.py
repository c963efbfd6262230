"""Runs the atheris fuzz target tests/slow/fuzz_scenario.py for a bounded time and reports how many
inputs it executed (libFuzzer's final stats). A crash or an unexpected exception makes
libFuzzer exit non-zero and write the input to the test's temp dir."""

from __future__ import annotations

import os
import pathlib
import re
import subprocess
import sys

import pytest
from conftest import require

import auvfunnel as af

ROOT = pathlib.Path(__file__).resolve().parents[2]
HARNESS = ROOT / "tests" / "slow" / "fuzz_scenario.py"
FUZZ_SECONDS = int(os.environ.get("AUVFUNNEL_FUZZ_SECONDS", "30"))
MIN_EXECUTIONS = 500

if sys.platform.startswith("linux"):
    require("atheris")  # in the test extra on Linux: fail, not skip, where it is missing
else:
    pytest.importorskip("atheris", reason="atheris is in the test extra on Linux only")


def _executions(output: str) -> int:
    match = re.search(r"stat::number_of_executed_units:\s*(\d+)", output)
    if match is None:
        match = re.search(r"Done (\d+) runs in", output)
    assert match is not None, output[-4000:]
    return int(match.group(1))


def test_fuzz_scenario_parser(tmp_path):
    sys.path.insert(0, str(HARNESS.parent))
    try:
        from fuzz_scenario import write_seed_corpus
    finally:
        sys.path.remove(str(HARNESS.parent))
    corpus = tmp_path / "corpus"
    seeds = write_seed_corpus(corpus)
    # the auvfunnel this test imported (installed, or the source tree in development)
    env = dict(os.environ, PYTHONPATH=os.path.dirname(os.path.dirname(af.__file__)))
    command = [
        sys.executable,
        str(HARNESS),
        f"-max_total_time={FUZZ_SECONDS}",
        "-runs=10000000",
        "-timeout=20",
        "-rss_limit_mb=4096",
        "-print_final_stats=1",
        f"-artifact_prefix={tmp_path}{os.sep}",
        str(corpus),
    ]
    done = subprocess.run(
        command,
        capture_output=True,
        text=True,
        timeout=FUZZ_SECONDS + 180,
        cwd=str(tmp_path),
        env=env,
    )
    output = done.stdout + done.stderr
    executions = _executions(output)
    print(
        f"fuzz_scenario: {executions} executions in {FUZZ_SECONDS} s from {len(seeds)} seeds "
        f"(corpus grew to {len(list(corpus.iterdir()))} inputs)"
    )
    crashes = sorted(
        p.name for p in tmp_path.iterdir() if p.name.startswith(("crash-", "timeout-", "oom-"))
    )
    assert done.returncode == 0 and not crashes, f"{crashes}\n{output[-6000:]}"
    assert executions > MIN_EXECUTIONS, output[-3000:]
