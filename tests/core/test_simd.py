"""The SIMD kernels: the AVX2 and the portable code path give the same bits (C++ tests compare
the kernels themselves; here whole closed-loop runs in a child forced onto the portable path)."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

import auvfunnel as af

SCRIPT = """
import sys, numpy as np, auvfunnel as af
assert af._core.simd_target() == "portable", af._core.simd_target()
s = af.paper_scenario(int(sys.argv[2])); s.duration = 3.0
out = {}
for c in ("nfrlc", "ppc_mnn", "nppofc", "pd"):
    r = af.simulate(s, c)
    for k, v in vars(r).items():
        if isinstance(v, np.ndarray): out[c + "/" + k] = v
np.savez(sys.argv[1], **out)
"""


def test_simd_target_is_named():
    assert af._core.simd_target() in ("avx2", "portable")
    assert af._core.simd_target.__doc__


@pytest.mark.parametrize("scenario", [1, 2])
def test_portable_path_gives_the_same_bits(tmp_path, scenario):
    if af._core.simd_target() != "avx2":
        pytest.skip("this CPU runs the portable path already: nothing to compare it with")
    path = tmp_path / "portable.npz"
    env = dict(
        os.environ,
        AUVFUNNEL_SIMD="portable",
        PYTHONPATH=os.path.dirname(os.path.dirname(af.__file__)),
    )
    subprocess.run(
        [sys.executable, "-c", SCRIPT, str(path), str(scenario)], env=env, check=True, timeout=300
    )
    theirs = np.load(path)
    s = af.paper_scenario(scenario)
    s.duration = 3.0
    compared = 0
    for c in ("nfrlc", "ppc_mnn", "nppofc", "pd"):
        r = af.simulate(s, c)
        for k, v in vars(r).items():
            if isinstance(v, np.ndarray):
                other = theirs[c + "/" + k]
                assert v.shape == other.shape and v.tobytes() == other.tobytes(), (c, k)
                compared += 1
    assert compared >= 4 * 20
