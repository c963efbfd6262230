"""The reproduction verdicts of ``report()`` (``auvfunnel.paper.reproduction._claims``) on
constructed inputs.

Each table below is built by hand so that the right verdict of every claim is known; flipping
one number must flip the verdict. No simulation runs here.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from auvfunnel.paper.reproduction import _claims, _verdict

CONTROLLERS = ("nfrlc", "ppc_mnn", "nppofc", "pd")


def _tables(overrides=None):
    """Scenario tables in which every claim holds; ``overrides[(n, c, column)] = value``."""
    tables = {}
    for n in (1, 2):
        rows = {
            "nfrlc": dict(total_variation=1.0, saturation_fraction=0.0, control_energy=10.0 * n),
            "ppc_mnn": dict(total_variation=2.0, saturation_fraction=0.1, control_energy=20.0),
            "nppofc": dict(total_variation=3.0, saturation_fraction=0.2, control_energy=30.0),
            "pd": dict(total_variation=4.0, saturation_fraction=0.3, control_energy=40.0),
        }
        for row in rows.values():
            row.update(breached=False, min_margin=0.5, status="finished", iae=1.0)
        table = pd.DataFrame.from_dict(rows, orient="index")
        for (m, c, column), value in (overrides or {}).items():
            if m == n:
                table.loc[c, column] = value
        tables[n] = table
    return tables


def _gains(nppofc_breached=(True, False), nfrlc_breached=(False, False)):
    """Gain studies: two gain sets per controller and scenario."""
    out = {}
    for n in (1, 2):
        rows = {}
        for c, breached in (
            ("nppofc", nppofc_breached),
            ("nfrlc", nfrlc_breached),
            ("ppc_mnn", (False, False)),
        ):
            for k, b in enumerate(breached):
                rows[(c, float(k + 1), 1.0)] = {"breached": b, "min_margin": -0.1 if b else 0.2}
        table = pd.DataFrame.from_dict(rows, orient="index")
        table.index = pd.MultiIndex.from_tuples(
            table.index, names=["controller", "kp_factor", "lambda_factor"]
        )
        out[n] = table
    return out


def _timing(medians=None, spread=0.001):
    medians = medians or {"nfrlc": 0.062, "ppc_mnn": 0.046, "nppofc": 0.015, "pd": 0.010}
    out = {}
    for n in (1, 2):
        rows = {
            c: {"median": m, "min": m - spread, "max": m + spread, "repeats": 3}
            for c, m in medians.items()
        }
        table = pd.DataFrame.from_dict(rows, orient="index")
        table.attrs["load_average"] = 1.0
        out[n] = table
    return out


def _conv(nfrlc_position=(4.0, 2.0)):
    """Convergence times (s) per scenario: NFRLC settles faster in Scenario 2 and fastest."""
    conv = {}
    for n, p in zip((1, 2), nfrlc_position):
        conv[n] = {
            "nfrlc": np.array([p, p, p, 1.0, 1.0, 1.0]),
            "ppc_mnn": np.full(6, 5.0),
            "nppofc": np.full(6, 6.0),
            "pd": np.full(6, 7.0),
        }
    return conv


def _verdicts(tables=None, gains=None, timing=None, conv=None, sens=None):
    claims = _claims(
        (1, 2),
        CONTROLLERS,
        tables if tables is not None else _tables(),
        gains if gains is not None else _gains(),
        timing if timing is not None else _timing(),
        conv if conv is not None else _conv(),
        sens if sens is not None else {},
    )
    return [c["verdict"] for c in claims]


def test_verdict_of_flags():
    assert _verdict([]) == "Not evaluated"
    assert _verdict([True, True]) == "Reproduced"
    assert _verdict([True, False]) == "Partly reproduced"
    assert _verdict([False, False]) == "Not reproduced"


def test_every_claim_reproduced_when_the_inputs_say_so():
    assert _verdicts()[:5] == ["Reproduced"] * 5
    assert _verdicts()[5] == "Not evaluated"  # no sensitivity run


def test_claim_1_breaches():
    one = _tables({(1, "nfrlc", "breached"): True})
    assert _verdicts(tables=one)[0] == "Partly reproduced"
    every = {(n, c, "breached"): True for n in (1, 2) for c in ("nfrlc", "ppc_mnn")}
    assert _verdicts(tables=_tables(every))[0] == "Not reproduced"
    # the baselines that do not enforce the funnel do not count
    others = {(n, c, "breached"): True for n in (1, 2) for c in ("nppofc", "pd")}
    assert _verdicts(tables=_tables(others))[0] == "Reproduced"


def test_claim_2_gain_dependence():
    # NPPOFC inside for some gain sets, outside for others: the claim
    assert _verdicts(gains=_gains(nppofc_breached=(True, False)))[1] == "Reproduced"
    # inside for every gain set: the gains do not matter, the claim fails
    assert _verdicts(gains=_gains(nppofc_breached=(False, False)))[1] == "Not reproduced"
    # breached for every gain set: only partly
    assert _verdicts(gains=_gains(nppofc_breached=(True, True)))[1] == "Partly reproduced"
    assert _verdicts(gains={})[1] == "Not evaluated"


def test_claim_3_smoothness_and_saturation():
    rougher = _tables({(n, "nfrlc", "total_variation"): 2.5 for n in (1, 2)})
    assert _verdicts(tables=rougher)[2] == "Partly reproduced"  # rougher than [6] only
    worst = {(n, "nfrlc", "total_variation"): 9.0 for n in (1, 2)}
    worst.update({(n, "nfrlc", "saturation_fraction"): 0.9 for n in (1, 2)})
    assert _verdicts(tables=_tables(worst))[2] == "Not reproduced"
    # neither saturating counts as "less saturated"
    none = {(n, c, "saturation_fraction"): 0.0 for n in (1, 2) for c in CONTROLLERS}
    assert _verdicts(tables=_tables(none))[2] == "Reproduced"
    # equal saturation above zero does not
    equal = {(n, c, "saturation_fraction"): 0.2 for n in (1, 2) for c in CONTROLLERS}
    equal.update({(n, "nfrlc", "total_variation"): 9.0 for n in (1, 2)})
    assert _verdicts(tables=_tables(equal))[2] == "Not reproduced"


def test_claim_4_convergence_and_effort():
    slower = _conv(nfrlc_position=(2.0, 4.0))  # Scenario 2 slower than Scenario 1
    assert _verdicts(conv=slower)[3] == "Partly reproduced"
    less = _tables({(2, "nfrlc", "control_energy"): 5.0})  # less effort in Scenario 2
    assert _verdicts(tables=less)[3] == "Partly reproduced"
    conv = _conv()
    conv[2]["ppc_mnn"][:3] = 1.0  # [6] converges faster than NFRLC in Scenario 2
    assert _verdicts(conv=conv)[3] == "Partly reproduced"
    conv = _conv(nfrlc_position=(2.0, 4.0))
    for c in ("ppc_mnn", "nppofc"):
        conv[2][c][:3] = 1.0
    assert _verdicts(conv=conv, tables=less)[3] == "Not reproduced"
    # a baseline that never settles (NaN) loses to an NFRLC that does
    conv = _conv()
    conv[2]["nppofc"][:] = np.nan
    assert _verdicts(conv=conv)[3] == "Reproduced"


def test_claim_5_timing_order():
    swapped = _timing({"nfrlc": 0.046, "ppc_mnn": 0.062, "nppofc": 0.015, "pd": 0.01})
    assert _verdicts(timing=swapped)[4] == "Not reproduced"
    # the medians in order but the repeats' ranges overlapping: within noise, not reproduced
    assert _verdicts(timing=_timing(spread=0.02))[4] == "Not reproduced"


@pytest.mark.parametrize("drift", [[1e-15, 1e-7]])
def test_claim_6_observed_with_a_sensitivity_run(drift):
    stats = {"min_margin": 0.1, "rms_error": 1.0, "control_energy": 2.0, "total_variation": 3.0}
    sens = {
        1: {
            "relative": 1e-15,
            "times": [5.0, 10.0],
            "drift": drift,
            "base": stats,
            "perturbed": stats,
        }
    }
    assert _verdicts(sens=sens)[5] == "Observed"


def test_claim_3_with_the_tuned_settings():
    def tuned(**overrides):
        row = dict(
            status="finished",
            min_margin=0.1,
            total_variation=0.5,
            saturation_fraction=0.0,
            control_energy=1.0,
            rms_error=0.01,
        )
        return {n: {**row, **overrides} for n in (1, 2)}

    def verdicts(rows):
        return [
            c["verdict"]
            for c in _claims((1, 2), CONTROLLERS, _tables(), _gains(), _timing(), _conv(), {}, rows)
        ]

    assert len(verdicts(None)) == 6  # no tuned runs: the six claims of the paper
    assert verdicts(tuned())[6] == "Reproduced"
    assert verdicts(tuned(total_variation=2.5))[6] == "Partly reproduced"  # rougher than [6]
    # smoother but saturating more than both: partly; a breach counts against every flag
    assert verdicts(tuned(saturation_fraction=0.5))[6] == "Partly reproduced"
    assert verdicts(tuned(status="funnel_breach", min_margin=-0.1))[6] == "Not reproduced"
