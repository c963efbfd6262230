"""The 8 paper runs (4 controllers x 2 scenarios, 100 s) end in exactly the stored final states.

``tests/data/paper_final_states.npz`` was written by the core before the controller interface
was reshaped; any change to the continuous-mode arithmetic (summation order, a formula, the
RK4 stage form) changes these bits. Regenerate it only for a deliberate change of the numbers,
and say so in the commit.
"""

from pathlib import Path

import numpy as np
import pytest

import auvfunnel as af

STORED = np.load(Path(__file__).resolve().parents[1] / "data" / "paper_final_states.npz")


@pytest.mark.parametrize("scenario", [1, 2])
@pytest.mark.parametrize("controller", ["nfrlc", "ppc_mnn", "nppofc", "pd"])
def test_paper_run_final_state_is_bit_identical(scenario, controller):
    loop = af.ClosedLoop(af.paper_scenario(scenario), controller)
    loop.run()
    assert loop.status.status == af.Status.finished
    expected = STORED[f"s{scenario}_{controller}"]
    got = loop.state
    differing = np.flatnonzero(got.view(np.uint64) != expected.view(np.uint64))
    assert differing.size == 0, (
        f"{differing.size} of 618 state entries differ in their bits, first at index "
        f"{differing[:5]}: {got[differing[:5]]} vs stored {expected[differing[:5]]}"
    )
