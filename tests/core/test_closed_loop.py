"""The NFRLC closed loop (docs/spec.md §2-3, Eq. 5-35) against the NumPy reference, and its maths."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import random_state, ref, reference_params, relative_error

import auvfunnel as af

INTERMEDIATES = [
    "e",
    "z",
    "epsilon",
    "T",
    "Psi",
    "D_frak",
    "kappa",
    "epsilon_dot_hat",
    "filtered_error_hat",
    "nu_hat",
    "x_hat",
    "xi",
    "sigma",
    "sigma_prime",
    "actor_output",
    "sigma_f",
    "critic_output",
    "reinforcement",
    "rho",
    "H",
    "hbar",
    "tau",
    "tau_s",
    "W_dot",
    "V_dot",
    "F_dot",
    "p_dot",
    "l1_dot",
    "l2_dot",
    "q_dot",
    "nu_dot",
    "epsilon_dot_true",
    "observer_error",
    "derivative",
]
# PD has no network: compare what it computes.
PD_INTERMEDIATES = [
    "e",
    "epsilon",
    "epsilon_dot_hat",
    "filtered_error_hat",
    "nu_hat",
    "tau",
    "tau_s",
    "W_dot",
    "V_dot",
    "F_dot",
    "p_dot",
    "l1_dot",
    "l2_dot",
    "q_dot",
    "nu_dot",
    "derivative",
]


@pytest.mark.parametrize("controller", ["nfrlc", "ppc_mnn", "nppofc", "pd"])
def test_every_intermediate_matches_reference(rng, controller):
    bad = _compare_intermediates(rng, af.paper_scenario(1), controller, 200)
    assert not bad, bad


def _random_gains(rng, s):
    """Scenario ``s`` with every gain drawn at random (valid, and unlike Scenario 1's special
    values Lambda = I, k_o = lambda_1, sigma_upper = gamma_f = 1)."""
    g = s.gains
    u = rng.uniform
    g.funnel.eta_inf = u(0.005, 0.05, 6)
    g.funnel.eta_0 = u(1.6, 3.0, 6)
    g.funnel.a = u(0.03, 0.3, 6)
    g.funnel.alpha = u(3.5, 8.0, 6)  # alpha eta_0 > |e(0)| = 5: Assumption 1
    g.funnel.beta = u(3.5, 8.0, 6)
    g.observer.k_o = u(2.0, 20.0)
    g.observer.lambda_1 = u(2.0, 20.0)
    g.actor.gamma_w, g.actor.delta_w = u(0.005, 0.05), u(0.2, 2.0)
    g.actor.gamma_v, g.actor.delta_v = u(0.5, 3.0), u(0.05, 0.5)
    g.critic.sigma_upper = u(0.5, 3.0)
    g.critic.sigma_lower = u(0.05, 0.5)
    g.critic.critic_means = np.sort(rng.uniform(-12.0, 12.0, 6))
    g.critic.gamma_f, g.critic.delta_f = u(0.2, 3.0), u(0.005, 0.05)
    g.nfrlc.lambda_epsilon = u(0.3, 15.0, 6)
    g.nfrlc.k_p = u(2.0, 20.0, 6)
    g.nfrlc.k_robust = u(0.2, 3.0, 4)
    g.nfrlc.c_r = u(0.1, 2.0, 6)
    g.nfrlc.q_gain = u(0.1, 3.0, 6)
    g.nfrlc.theta = u(0.05, 1.5, 6)
    g.nfrlc.p0 = u(0.5, 3.0, 6)
    g.pd.pd_kp = u(10.0, 150.0, 6)
    g.pd.pd_kd = u(10.0, 300.0, 6)
    s.validate()
    return s


def _compare_intermediates(rng, s, controller, count):
    params = reference_params(s)
    loop = af.ClosedLoop(s, controller)
    keys = PD_INTERMEDIATES if controller == "pd" else INTERMEDIATES
    worst = dict.fromkeys(keys, 0.0)
    compared = tries = 0
    while compared < count:
        tries += 1
        assert tries < 20 * count, "almost every random state breaches the funnel"
        state = random_state(rng, params)
        t = rng.uniform(0.0, 30.0)
        tau_prev = rng.normal(0.0, 150.0, 6)
        ours = loop.evaluate(t, state, tau_prev)
        theirs = ref.controller_evaluate(t, state, tau_prev, params, controller)
        if controller in ("nfrlc", "ppc_mnn") and theirs["breach"]:
            assert not ours["ok"] and ours["breach"]
            continue
        assert ours["ok"]
        for key in keys:
            worst[key] = max(worst[key], relative_error(ours[key], theirs[key]))
        compared += 1
    return {k: v for k, v in worst.items() if v > 1e-10}


@pytest.mark.parametrize("controller", ["nfrlc", "ppc_mnn", "nppofc", "pd"])
def test_every_intermediate_matches_reference_under_random_gains(controller):
    """Scenario 1's gains hide whole classes of wrong formulas (Lambda = I, k_o = lambda_1,
    sigma_upper = gamma_f = 1): five random gain sets, 40 random states each."""
    rng = np.random.default_rng(1919)
    for _ in range(5):
        s = _random_gains(rng, af.paper_scenario(1))
        bad = _compare_intermediates(rng, s, controller, 40)
        assert not bad, bad


@pytest.mark.parametrize("controller", ["nfrlc", "ppc_mnn", "nppofc", "pd"])
def test_every_intermediate_matches_reference_in_scenario_2(rng, controller):
    bad = _compare_intermediates(rng, af.paper_scenario(2), controller, 100)
    assert not bad, bad


@pytest.mark.slow  # a long run of the NumPy reference: the full suite runs it, not the fast tier
@pytest.mark.parametrize("controller", ["nfrlc", "ppc_mnn", "nppofc", "pd"])
def test_five_second_run_matches_reference(controller):
    s = af.paper_scenario(1)
    s.duration = 5.0
    s.record_every = 25
    ours = af.simulate(s, controller)
    theirs = ref.simulate_closed_loop(reference_params(s), controller, record_every=25)
    assert ours.status_name == theirs["status"] == "finished"
    assert len(ours.t) == len(theirs["t"]) == 201
    for key in [
        "t",
        "q",
        "e",
        "epsilon",
        "nu",
        "nu_hat",
        "observer_error",
        "filtered_error_hat",
        "tau",
        "tau_applied",
        "p_hat",
        "W_norm",
        "V_norm",
        "F_norm",
        "reinforcement",
    ]:
        assert relative_error(getattr(ours, key), theirs[key]) < 1e-8, key
    if controller != "pd":
        assert relative_error(ours.rho, theirs["rho"]) < 1e-8
    w = theirs["W"][::4]  # weights every 100 steps, signals every 25
    assert relative_error(ours.W, w) < 1e-8
    assert relative_error(ours.V, theirs["V"][::4]) < 1e-8


def test_funnel_derivatives_match_finite_differences():
    funnel = af.Funnel(af.paper_scenario(2).gains.funnel)
    h, h2 = 1e-5, 1e-3  # central differences for the first and the second derivative
    for t in (0.0, 1.3, 17.0, 60.0):
        f0, fp, fm = funnel.evaluate(t), funnel.evaluate(t + h), funnel.evaluate(t - h)
        fp2, fm2 = funnel.evaluate(t + h2), funnel.evaluate(t - h2)
        for name in ("eta", "lower", "upper"):
            d = (getattr(fp, name) - getattr(fm, name)) / (2 * h)
            dd = (getattr(fp2, name) - 2 * getattr(f0, name) + getattr(fm2, name)) / h2**2
            assert np.allclose(getattr(f0, name + "_dot"), d, rtol=1e-7, atol=1e-9)
            assert np.allclose(getattr(f0, name + "_ddot"), dd, rtol=1e-5, atol=1e-9)
    p = af.FunnelParameters()
    f = funnel.evaluate(0.0)
    assert np.allclose(f.upper, np.array(p.beta) * np.array(p.eta_0))
    assert np.allclose(funnel.evaluate(1e4).eta, p.eta_inf)


def test_transform_is_increasing_and_inverts_eq7():
    funnel = af.Funnel()
    f = funnel.evaluate(3.0)
    lower, upper = np.array(f.lower), np.array(f.upper)
    grid = np.linspace(0.0005, 0.9995, 801)
    previous = None
    for u in grid:
        e = lower + u * (upper - lower)
        tr, axis = af.ErrorTransform.evaluate(e, f)
        assert axis == -1
        assert np.all(np.array(tr.T) > 0)
        if previous is not None:
            assert np.all(np.array(tr.epsilon) > previous)
        previous = np.array(tr.epsilon)
        assert np.allclose(af.ErrorTransform.inverse(tr.epsilon, f), e, rtol=1e-12, atol=1e-12)
    # the derivative T matches a finite difference of epsilon in e
    e = lower + 0.3 * (upper - lower)
    h = 1e-7
    tp, _ = af.ErrorTransform.evaluate(e + h, f)
    tm, _ = af.ErrorTransform.evaluate(e - h, f)
    tr, _ = af.ErrorTransform.evaluate(e, f)
    assert np.allclose(tr.T, (np.array(tp.epsilon) - np.array(tm.epsilon)) / (2 * h), rtol=1e-6)
    # on the bound it is a breach
    _, axis = af.ErrorTransform.evaluate(np.where(np.arange(6) == 3, upper, 0.0), f)
    assert axis == 3


def _observer_rate_error(k_o, lambda_1=2.0, h=1e-4, duration=4.0):
    params = af.ObserverParameters()
    params.k_o, params.lambda_1 = k_o, lambda_1
    observer = af.HighGainObserver(params)
    omega = np.array([1.0, 2.0, 0.5, 1.5, 3.0, 0.7])
    l1, l2 = np.zeros(6), np.zeros(6)

    def f(t, l1, l2):
        return observer.derivative(l1, l2, np.sin(omega * t))

    t = 0.0
    for _ in range(int(round(duration / h))):
        k1 = f(t, l1, l2)
        k2 = f(t + h / 2, l1 + h / 2 * k1[0], l2 + h / 2 * k1[1])
        k3 = f(t + h / 2, l1 + h / 2 * k2[0], l2 + h / 2 * k2[1])
        k4 = f(t + h, l1 + h * k3[0], l2 + h * k3[1])
        l1 = l1 + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        l2 = l2 + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        t += h
    return np.abs(observer.rate_estimate(l2) - omega * np.cos(omega * t)), omega


def test_observer_recovers_the_rate_of_a_smooth_signal():
    """HGO (21)-(22): l2/k_o tracks d/dt sin(w t), with an error O(k_o) (Lemma 1)."""
    error, omega = _observer_rate_error(0.01)
    # the lag of the filter is lambda_1 k_o: error <~ lambda_1 k_o w^2
    assert np.all(error < 2 * 2.0 * 0.01 * omega**2 + 1e-3), error
    smaller, _ = _observer_rate_error(0.002)
    assert np.all(smaller < 0.35 * error), (smaller, error)


def test_firing_strengths_finite_and_normalised_for_large_inputs(rng):
    critic = af.CriticNetwork()
    for scale in (1.0, 1e2, 1e3, 1e4):
        for _ in range(50):
            x = rng.normal(0, scale, 79)
            x[0] = 1.0
            f = critic.firing_strengths(x)
            assert np.all(np.isfinite(f)) and np.all(f >= 0)
            assert abs(f[:6].sum() - 1.0) < 1e-14 and abs(f[6:].sum() - 1.0) < 1e-14
            # the raw products the paper writes would underflow: our two-sum form agrees with the
            # reference's direct log-domain sum (absolutely: both are probability vectors; the
            # direct sum loses relative accuracy in entries below ~1e-16 at large inputs)
            means = np.array(critic.parameters.critic_means)
            expected = np.concatenate(
                [ref._critic_firing(x, means, 0.1), ref._critic_firing(x, means, 1.0)]
            )
            # the direct sum rounds its exponents by ~1e-16 * sum(x^2) / sigma^2
            tolerance = 1e-14 + 1e-15 * np.sum(x**2) / 0.1**2
            assert np.max(np.abs(f - expected)) < tolerance


def test_zero_critic_gains_reduce_nfrlc_to_actor_only():
    s = af.paper_scenario(1)
    s.duration = 10.0
    s.gains.critic.gamma_f = 0.0
    s.gains.nfrlc.k_robust[:3] = 0.0
    a = af.simulate(s, "nfrlc")
    b = af.simulate(s, "ppc_mnn")
    assert np.all(a.F_norm == 0.0)
    for key in ("q", "tau", "W", "V", "p_hat", "reinforcement"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key


@pytest.mark.parametrize("number", [1, 2])
def test_paper_scenarios_stay_inside_their_funnels(number):
    s = af.paper_scenario(number)
    r = af.simulate(s, "nfrlc")
    assert r.finished and r.status.time == pytest.approx(100.0)
    assert len(r.t) == 10001 and r.t[-1] == pytest.approx(100.0)
    assert np.all(r.min_margin > 0.0), r.min_margin
    assert np.all(r.e > r.eta_lower) and np.all(r.e < r.eta_upper)
    eta_inf = np.array(s.gains.funnel.eta_inf)
    assert np.all(np.abs(r.e[-1]) < eta_inf), (r.e[-1], eta_inf)
    for name in ("q", "nu", "tau", "W", "V", "p_hat", "observer_error"):
        assert np.all(np.isfinite(getattr(r, name))), name


def test_step_interface_equals_one_run():
    s = af.paper_scenario(1)
    s.duration = 2.0
    whole = af.simulate(s)
    loop = af.ClosedLoop(s, "nfrlc")
    assert loop.step() == af.Status.running
    assert loop.run(499) == af.Status.running and loop.step_index == 500
    while loop.step() == af.Status.running:
        pass
    stepped = af.Result.from_loop(loop)
    assert stepped.finished and loop.step_index == loop.total_steps == 2000
    for key in ("t", "q", "tau", "W", "V", "F_norm"):
        assert np.array_equal(getattr(stepped, key), getattr(whole, key)), key
    assert not np.array_equal(loop.state, af.ClosedLoop(s, "nfrlc").state)  # it moved


def test_breach_is_a_status_with_time_axis_and_message():
    s = af.paper_scenario(1)
    s.gains.funnel.a[5] = 5.0  # the yaw funnel closes far faster than the loop can follow
    s.duration = 10.0
    r = af.simulate(s, "nfrlc")
    assert r.status.status == af.Status.funnel_breach
    assert 0 < r.status.time < 10.0 and r.status.axis >= 0
    assert "funnel breach" in r.status.message and "axis" in r.status.message
    assert len(r.t) > 0 and r.t[-1] <= r.status.time
    for name in ("q", "tau", "epsilon", "W"):
        assert np.all(np.isfinite(getattr(r, name)))
    # NPPOFC does not enforce the funnel: the same funnel is only monitored
    n = af.simulate(s, "nppofc")
    assert n.finished, n.status
    assert n.first_breach_time > 0 and np.min(n.min_margin) <= 0.0


def test_recording_memory_follows_the_stride():
    s = af.paper_scenario(1)
    s.duration = 1.0
    s.record_every = 7
    s.weights.every = 70
    s.weights.v_entries = [0, 5, 473]
    r = af.simulate(s)
    assert len(r.t) == 1000 // 7 + 1 + 1  # every 7th step plus the final sample
    assert np.allclose(np.diff(r.t[:-1]), 7e-3)
    assert r.V.shape == (1000 // 70 + 1 + 1, 3) and r.W.shape[1] == 42
    s.weights.v_entries = []  # all 474 entries: the chosen subset is their columns
    full = af.simulate(s)
    assert np.array_equal(full.V[:, [0, 5, 473]], r.V)
