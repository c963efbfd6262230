"""Why the NFRLC chatters (docs/chatter.md): the ablation switches of the NFRLC law (each changes what its
equation says, against the NumPy reference too; defaults change nothing), the chatter metrics
on hand-made signals, and the shipped tuned scenario files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import random_state, ref, reference_params, relative_error, require
from test_closed_loop import INTERMEDIATES

import auvfunnel as af
from auvfunnel.metrics import high_frequency_fraction, metrics, sign_change_rate
from auvfunnel.paper.chatter import INPUT_BLOCKS, input_scale, smoothness_objective

ROOT = Path(__file__).resolve().parents[2]
TAU_MAX = np.array([300.0, 300.0, 300.0, 100.0, 100.0, 100.0])
SCALE = input_scale(tau_prev=1.0 / TAU_MAX, q=0.1, epsilon=np.arange(1.0, 7.0))

SWITCHES = {
    "critic_in_reinforcement": ("nfrlc", "critic_in_reinforcement", False),
    "critic_in_control": ("nfrlc", "critic_in_control", False),
    "h_term": ("nfrlc", "h_term", False),
    "input_scale": ("nfrlc", "input_scale", SCALE),
    "tau_prev_applied": ("nfrlc", "tau_prev_applied", True),
    "firing_error_only": ("critic", "firing_error_only", True),
}


def _with(switch, scenario=None):
    s = (scenario or af.paper_scenario(1)).copy()
    group, name, value = SWITCHES[switch]
    setattr(getattr(s.gains, group), name, value)
    return s


def _states(seed, params, count):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        state = random_state(rng, params)
        t = rng.uniform(0.0, 30.0)
        tau_prev = rng.normal(0.0, 400.0, 6)  # beyond the limits: tau_prev_applied matters
        if not ref.controller_evaluate(t, state, tau_prev, params, "nfrlc")["breach"]:
            out.append((t, state, tau_prev))
    return out


@pytest.mark.parametrize("switch", list(SWITCHES))
def test_switch_matches_reference(switch):
    """With the switch set, every intermediate of the C++ law equals the reference's."""
    s = _with(switch)
    params = reference_params(s)
    loop = af.ClosedLoop(s, "nfrlc")
    for t, state, tau_prev in _states(7, params, 30):
        ours = loop.evaluate(t, state, tau_prev)
        theirs = ref.controller_evaluate(t, state, tau_prev, params, "nfrlc")
        for key in INTERMEDIATES:
            assert relative_error(ours[key], theirs[key]) < 1e-10, (switch, key)


@pytest.mark.parametrize("switch", list(SWITCHES))
def test_switch_changes_what_its_equation_says(switch):
    default = af.ClosedLoop(af.paper_scenario(1), "nfrlc")
    s = _with(switch)
    loop = af.ClosedLoop(s, "nfrlc")
    params = reference_params(s)
    k = np.asarray(s.gains.nfrlc.k_robust)
    for t, state, tau_prev in _states(11, params, 5):
        a, b = default.evaluate(t, state, tau_prev), loop.evaluate(t, state, tau_prev)
        eps_f = b["filtered_error_hat"]
        if switch == "critic_in_reinforcement":  # (29) out of (32)-(33): S_x = eps_f
            assert np.array_equal(b["reinforcement"], eps_f)
            assert not np.allclose(a["reinforcement"], eps_f)
            assert np.array_equal(a["tau"], b["tau"])  # the law (30) itself is untouched
        elif switch == "critic_in_control":  # hbar of (30) keeps k_4 rho_4 only
            expected = -k[3] * b["rho"][3] * eps_f - b["H"] * state[612:618]
            assert np.allclose(b["hbar"], expected, rtol=1e-13, atol=0)
            assert not np.allclose(a["hbar"], b["hbar"])
            assert np.array_equal(a["reinforcement"], b["reinforcement"])
        elif switch == "h_term":  # -H p_hat out of hbar of (30)
            assert np.allclose(b["hbar"], -(k @ b["rho"]) * eps_f, rtol=1e-13, atol=0)
            assert np.allclose(a["hbar"] - b["hbar"], -a["H"] * state[612:618], rtol=1e-9)
        elif switch == "input_scale":  # x_hat entry by entry
            assert np.allclose(b["x_hat"], SCALE * a["x_hat"], rtol=1e-15, atol=0)
            assert not np.allclose(a["xi"], b["xi"])
        elif switch == "tau_prev_applied":  # tau_prev -> sat(tau_prev), Eq. (3)
            assert np.array_equal(a["x_hat"][19:25], tau_prev)
            assert np.array_equal(b["x_hat"][19:25], np.clip(tau_prev, -TAU_MAX, TAU_MAX))
        elif switch == "firing_error_only":  # memberships (25) over epsilon only
            assert np.allclose(
                b["sigma_f"][:6],
                ref._critic_firing(b["x_hat"][1:7], ref._vec(params["gains"]["critic_means"]), 0.1),
                rtol=1e-12,
            )
            assert not np.allclose(a["sigma_f"], b["sigma_f"])


def test_defaults_change_nothing():
    """Every switch set explicitly to its default: the same bits as the untouched scenario."""
    s = af.paper_scenario(2)
    s.duration = 3.0
    t = s.copy()
    t.gains.nfrlc.critic_in_reinforcement = True
    t.gains.nfrlc.critic_in_control = True
    t.gains.nfrlc.h_term = True
    t.gains.nfrlc.input_scale = np.ones(79)
    t.gains.nfrlc.tau_prev_applied = False
    t.gains.critic.firing_error_only = False
    a, b = af.simulate(s, "nfrlc"), af.simulate(t, "nfrlc")
    for name in ("q", "nu", "tau", "reinforcement", "rho", "critic_firing", "critic_input_sum"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_no_critic_anywhere_is_ppc_mnn():
    """Both critic switches off: the NFRLC's commands are PPC-MNN's (docs/spec.md §4), bit for bit."""
    s = af.paper_scenario(1)
    s.duration = 5.0
    t = s.copy()
    t.gains.nfrlc.critic_in_reinforcement = False
    t.gains.nfrlc.critic_in_control = False
    a, b = af.simulate(s, "ppc_mnn"), af.simulate(t, "nfrlc")
    assert np.array_equal(a.tau, b.tau) and np.array_equal(a.q, b.q)


def test_recorded_critic_signals_are_the_laws():
    s = af.paper_scenario(1)
    s.duration = 2.0
    r = af.simulate(s, "nfrlc")
    firing = r.critic_firing
    assert firing.shape == (len(r.t), 12)
    assert np.allclose(firing[:, :6].sum(axis=1), 1.0) and np.allclose(
        firing[:, 6:].sum(axis=1), 1.0
    )
    # S_x = eps_f + ||eps_f|| * critic_output, Eq. (29)
    eps_f = r.filtered_error_hat
    assert np.allclose(
        r.reinforcement, eps_f + np.linalg.norm(eps_f, axis=1)[:, None] * r.critic_output
    )
    # the input sum: 1 + sum of the blocks (tau_prev included) -- the reference's x_hat
    params = reference_params(s)
    state = ref.initial_state(params)
    x = ref.controller_evaluate(0.0, state, np.zeros(6), params, "nfrlc")["x_hat"]
    assert r.critic_input_sum[0] == pytest.approx(x.sum(), rel=1e-12)


def test_input_scale_blocks():
    assert INPUT_BLOCKS["tau_prev"] == slice(19, 25)
    assert sum(b.stop - b.start for b in INPUT_BLOCKS.values()) == 79
    scale = input_scale(tau_prev=1.0 / TAU_MAX, bias=2.0)
    assert scale[0] == 2.0 and np.array_equal(scale[19:25], 1.0 / TAU_MAX)
    assert np.count_nonzero(scale != 1.0) == 7
    with pytest.raises(ValueError, match="unknown block"):
        input_scale(tau=1.0)
    with pytest.raises(ValueError, match="takes 1 or 6"):
        input_scale(q=[1.0, 2.0])
    s = af.paper_scenario(1)
    s.gains.nfrlc.input_scale = np.full(79, np.nan)
    with pytest.raises(ValueError, match="input_scale"):
        s.validate()


def test_sign_change_rate_on_hand_made_signals():
    t = np.arange(0.0, 10.0 + 1e-9, 0.01)  # 10 s
    square = np.where(np.floor(t * 4.0) % 2 == 0, 1.0, -1.0)  # 2 Hz square: 40 edges
    # a direction change between consecutive edges (+2 then -2): 39 changes over 10 s
    assert sign_change_rate(t, square) == pytest.approx(3.9)
    sine = np.sin(2 * np.pi * 0.5 * t)  # 0.5 Hz: extrema at 0.5, 1.5, ... 9.5 s: 10
    assert sign_change_rate(t, sine) == pytest.approx(1.0)
    both = sign_change_rate(t, np.column_stack([square, sine]))
    assert both == pytest.approx([3.9, 1.0])
    assert sign_change_rate(t, np.ones_like(t)) == 0.0
    assert sign_change_rate(t[:2], square[:2]) == 0.0


def test_high_frequency_fraction_on_hand_made_signals():
    t = np.arange(0.0, 10.0, 0.01)  # whole periods of both tones
    low, high = 3.0 * np.sin(2 * np.pi * 1.0 * t), 1.0 * np.sin(2 * np.pi * 12.0 * t)
    assert high_frequency_fraction(t, low + high) == pytest.approx(1.0 / 10.0, rel=1e-9)
    assert high_frequency_fraction(t, low + 7.0) == pytest.approx(0.0, abs=1e-12)
    assert high_frequency_fraction(t, high, cutoff=20.0) == pytest.approx(0.0, abs=1e-12)
    assert high_frequency_fraction(t, np.full_like(t, 5.0)) == 0.0
    with pytest.raises(ValueError, match="cutoff"):
        high_frequency_fraction(t, low, cutoff=-1.0)


def test_chatter_columns_in_metrics():
    s = af.paper_scenario(1)
    s.duration = 20.0
    m = metrics(af.simulate(s, "nfrlc"))
    for column in ("sign_change_rate", "high_frequency_fraction"):
        assert column in m.columns and column in m.attrs["units"]
        assert np.all(np.isfinite(m[column]))
    axes = m.loc[["x", "y", "z", "phi", "theta", "psi"], "sign_change_rate"]
    assert m.loc["overall", "sign_change_rate"] == pytest.approx(axes.mean())
    assert 0.0 <= m.loc["overall", "high_frequency_fraction"] <= 1.0


def test_smoothness_objective():
    reference = {"total_variation": 100.0, "control_energy": 10.0}
    good = {
        "status": "finished",
        "total_variation": 10.0,
        "control_energy": 10.0,
        "saturation_fraction": 0.0,
    }
    assert smoothness_objective([good], reference, 100.0) == pytest.approx(-1.0)
    saturated = dict(good, saturation_fraction=0.2)
    assert smoothness_objective([good, saturated], reference, 100.0) == pytest.approx(-0.5)
    breach = {"status": "funnel_breach", "end_time": 75.0}
    assert smoothness_objective([good, breach], reference, 100.0) == pytest.approx(12.5)


@pytest.mark.parametrize("number", [1, 2])
def test_shipped_tuned_scenarios_load_and_keep_the_funnel(number):
    path = ROOT / "docs" / "scenarios" / f"nfrlc_tuned_s{number}.toml"
    s = af.Scenario.from_toml(str(path))
    paper = af.paper_scenario(number)
    assert np.array_equal(s.gains.funnel.a, paper.gains.funnel.a)  # the paper's funnel
    assert np.array_equal(s.gains.nfrlc.lambda_epsilon, paper.gains.nfrlc.lambda_epsilon)
    assert s.duration == paper.duration and np.array_equal(s.q0, paper.q0)
    # the package's tuned settings are the file's scenario
    assert af.chatter.tuned_scenario(number).to_dict() == s.to_dict()
    r = af.simulate(s, "nfrlc")
    assert r.status_name == "finished"
    assert np.min(r.min_margin) > 0


def test_files_written_before_the_switches_still_load():
    """A complete file of format 1 written before the ablation switches existed lacks their
    keys: it loads (partial=False) with the paper's law, and a file with them round-trips."""
    s = af.paper_scenario(1)
    s.gains.nfrlc.input_scale = SCALE
    s.gains.critic.firing_error_only = True
    d = s.to_dict()
    assert np.array_equal(af.Scenario.from_dict(d, partial=False).gains.nfrlc.input_scale, SCALE)
    for group, name in (k.split(".") for k in af.scenarios.OPTIONAL_GAIN_FIELDS):
        del d["gains"][group][name]
    old = af.Scenario.from_dict(d, partial=False)
    assert np.array_equal(old.gains.nfrlc.input_scale, np.ones(79))
    assert old.gains.critic.firing_error_only is False
    assert old.gains.nfrlc.critic_in_reinforcement and not old.gains.nfrlc.tau_prev_applied
    del d["gains"]["nfrlc"]["k_p"]  # an original field is still required
    with pytest.raises(ValueError, match="gains.nfrlc.k_p"):
        af.Scenario.from_dict(d, partial=False)


@pytest.mark.slow  # a long run of the NumPy reference: the full suite runs it, not the fast tier
def test_switched_run_matches_reference():
    """Two seconds of the closed loop (RK4, the stage form of V_hat's law with the scaled x_hat)
    with every non-default switch at once, against the reference's run."""
    s = af.paper_scenario(1)
    s.duration, s.record_every = 2.0, 25
    s.gains.nfrlc.input_scale = SCALE
    s.gains.nfrlc.tau_prev_applied = True
    s.gains.nfrlc.critic_in_reinforcement = False
    s.gains.nfrlc.h_term = False
    s.gains.critic.firing_error_only = True
    ours = af.simulate(s, "nfrlc")
    theirs = ref.simulate_closed_loop(reference_params(s), "nfrlc", record_every=25)
    assert ours.status_name == theirs["status"] == "finished"
    for key in ("q", "nu", "tau", "reinforcement", "F_norm", "V_norm", "p_hat"):
        assert relative_error(getattr(ours, key), theirs[key]) < 1e-8, key


def test_a_scenarios_settings_round_trip_and_a_search_around_them_starts_there():
    """scenario_settings is the inverse of apply_settings (the paper's scenario and both
    vehicles, whose settings lie outside the paper-sized ranges); a search ``around`` them
    starts with them and draws factors of 0.1 to 10 on each."""
    require("optuna")  # the test extra: fail, never skip
    from auvfunnel.paper.chatter import apply_settings, scenario_settings, tune

    for s in (
        af.paper_scenario(1),
        af.vehicle_scenario("bluerov2_heavy"),
        af.vehicle_scenario("rexrov2"),
    ):
        assert apply_settings(s, scenario_settings(s)).to_dict() == s.to_dict()
    s = af.vehicle_scenario("rexrov2")
    s.duration = 1.0
    own = scenario_settings(s)
    assert own["k_1_3"] < 1e-3 and own["k_o"] < 0.5  # below the paper-sized search's floors
    _, study = tune(s, trials=2, plants=0, around=own)
    assert study.trials[0].params == own
    k = study.trials[1].distributions["k_1_3"]
    assert (k.low, k.high) == pytest.approx((own["k_1_3"] / 10, own["k_1_3"] * 10))


@pytest.mark.parametrize("name", ["bluerov2_heavy", "rexrov2"])
def test_the_tuned_vehicle_settings_keep_the_funnel_more_smoothly(name):
    """TUNED_VEHICLE_SETTINGS (the search around each vehicle's own settings): on the vehicle's
    nominal plant the NFRLC keeps the funnel and its control varies less than with the
    settings the vehicle's scenario carries."""
    from auvfunnel.metrics import summary

    tuned = af.chatter.tuned_scenario(name)
    own = af.vehicle_scenario(name)
    assert np.array_equal(tuned.q0, own.q0) and tuned.duration == own.duration
    a, b = af.simulate(tuned, "nfrlc"), af.simulate(own, "nfrlc")
    assert a.status_name == "finished" and np.min(a.min_margin) > 0
    assert summary(a)["total_variation"] < summary(b)["total_variation"]
    with pytest.raises(ValueError, match="rexrov2"):
        af.chatter.tuned_scenario("no_such_vehicle")
