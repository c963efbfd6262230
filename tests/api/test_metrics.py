"""Metrics (docs/spec.md §6) on hand-made signals with known answers, and compare() against serial runs."""

from __future__ import annotations

import importlib
import math
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

import auvfunnel as af
from auvfunnel.comparison import DEFAULT_CONTROLLERS, compare, convergence_times
from auvfunnel.paper import report

# The module, not the function: the package may export a function named `metrics` too.
m = importlib.import_module("auvfunnel.metrics")

TAU_MAX = np.array([300.0, 300.0, 300.0, 100.0, 100.0, 100.0])
A = np.array([0.055, 0.055, 0.055, 0.1, 0.1, 0.1])


def fake_result(
    t,
    e=None,
    tau=None,
    lower=None,
    upper=None,
    *,
    min_margin=None,
    status="finished",
    status_axis=-1,
    status_value=0.0,
    first_breach_time=-1.0,
    wall_time=0.25,
    record_every=1,
):
    """A stand-in for af.Result with just the attributes metrics() reads."""
    t = np.asarray(t, dtype=float)
    n = t.size
    e = np.zeros((n, 6)) if e is None else np.asarray(e, dtype=float)
    tau = np.zeros((n, 6)) if tau is None else np.asarray(tau, dtype=float)
    lower = np.full((n, 6), -1.0) if lower is None else np.asarray(lower, dtype=float)
    upper = np.full((n, 6), 1.0) if upper is None else np.asarray(upper, dtype=float)
    if min_margin is None:
        min_margin = m.funnel_margin(e, lower, upper).min(axis=0) if n else np.full(6, np.nan)
    dt = float(t[1] - t[0]) / record_every if n > 1 else 0.001
    funnel = SimpleNamespace(
        a=A, eta_0=np.ones(6), eta_inf=np.ones(6), alpha=np.ones(6), beta=np.ones(6)
    )
    scenario = SimpleNamespace(
        vehicle=SimpleNamespace(tau_max=TAU_MAX),
        gains=SimpleNamespace(funnel=funnel),
        dt=dt,
        record_every=record_every,
    )
    st = SimpleNamespace(
        status=SimpleNamespace(name=status),
        time=float(t[-1]) if n else 0.0,
        axis=status_axis,
        value=status_value,
    )
    return SimpleNamespace(
        controller="fake",
        t=t,
        e=e,
        tau_applied=tau,
        eta_lower=lower,
        eta_upper=upper,
        min_margin=np.asarray(min_margin, dtype=float),
        first_breach_time=first_breach_time,
        wall_time=wall_time,
        status=st,
        status_name=status,
        scenario=scenario,
    )


T_END, H = 10.0, 0.01
T = np.linspace(0.0, T_END, int(round(T_END / H)) + 1)


# ------------------------------------------------------------------ pure functions


def test_funnel_margin_centre_bound_and_outside():
    assert m.funnel_margin(0.0, -1.0, 1.0) == pytest.approx(0.5)
    assert m.funnel_margin(1.0, -1.0, 1.0) == 0.0
    assert m.funnel_margin(-1.0, -1.0, 1.0) == 0.0
    assert m.funnel_margin(2.0, -1.0, 1.0) == pytest.approx(-0.5)
    assert m.funnel_margin(0.5, -1.0, 3.0) == pytest.approx(1.5 / 4.0)


def test_integrate_is_trapezoidal_and_exact_on_lines():
    assert m.integrate(T, 3.0 * np.ones_like(T)) == pytest.approx(30.0, rel=1e-12)
    assert m.integrate(T, 2.0 * T) == pytest.approx(T_END**2, rel=1e-12)
    # Trapezoidal (not exact) on a parabola: ∫t² = T³/3 plus h²T/6.
    assert m.integrate(T, T**2) == pytest.approx(T_END**3 / 3 + H**2 * T_END / 6, rel=1e-12)
    # Non-uniform grid, 2-D.
    t = np.array([0.0, 1.0, 3.0])
    y = np.array([[0.0, 1.0], [2.0, 1.0], [2.0, 1.0]])
    np.testing.assert_allclose(m.integrate(t, y), [1.0 + 4.0, 3.0])
    assert m.integrate([0.0], [5.0]) == 0.0


def test_total_variation_and_norm():
    y = np.array([0.0, 0.0, 2.0, 2.0, -1.0])
    assert m.total_variation(y) == pytest.approx(5.0)
    two = np.column_stack([[0.0, 3.0], [0.0, 4.0]])
    assert m.total_variation_norm(two) == pytest.approx(5.0)
    np.testing.assert_allclose(m.total_variation(two), [3.0, 4.0])
    assert m.total_variation(np.array([1.0])) == 0.0


def test_saturated_tolerance():
    tm = np.array([300.0, 100.0])
    s = m.saturated(np.array([[300.0, -100.0], [300.0 * (1 - 1e-12), 100.0 * (1 - 1e-6)]]), tm)
    np.testing.assert_array_equal(s, [[True, True], [True, False]])


def test_convergence_time():
    t = np.arange(6.0)
    e = np.array([5.0, 3.0, 0.5, 2.0, 0.5, 0.1])
    assert m.convergence_time(t, e, 1.0) == 4.0
    assert math.isnan(m.convergence_time(t, np.append(e[:-1], 3.0), 1.0))
    assert m.convergence_time(t, 0.1 * np.ones(6), 1.0) == 0.0


def test_funnel_settling_time_default_rule():
    np.testing.assert_allclose(
        m.funnel_settling_time([0.055, 0.1]), np.log(20.0) / np.array([0.055, 0.1])
    )
    assert m.funnel_settling_time([0.0])[0] == 0.0


# ------------------------------------------------------------------ metrics on fake results


def test_constant_error():
    c = -0.3
    e = np.zeros((T.size, 6))
    e[:, 0] = c
    df = m.metrics(fake_result(T, e), settling_time=0.0)
    x = df.loc["x"]
    assert x["rms_error"] == pytest.approx(abs(c), rel=1e-12)
    assert x["max_abs_error"] == pytest.approx(abs(c))
    assert x["iae"] == pytest.approx(abs(c) * T_END, rel=1e-12)
    assert x["final_abs_error"] == pytest.approx(abs(c))
    assert x["min_margin"] == pytest.approx((1.0 + c) / 2.0)
    assert not x["breached"]
    assert df.loc["y", "rms_error"] == 0.0
    assert df.loc["overall", "rms_error"] == pytest.approx(abs(c))
    assert df.loc["overall", "iae"] == pytest.approx(abs(c) * T_END)
    assert df.loc["overall", "min_margin"] == pytest.approx(0.35)


def test_ramp_error_and_settling_window():
    k = 0.05
    e = np.zeros((T.size, 6))
    e[:, 1] = k * T
    df = m.metrics(fake_result(T, e), settling_time=4.0)
    y = df.loc["y"]
    assert y["iae"] == pytest.approx(k * T_END**2 / 2, rel=1e-12)
    assert y["max_abs_error"] == pytest.approx(k * T_END)
    assert y["final_abs_error"] == pytest.approx(k * T_END)
    window = T[T >= 4.0]
    assert y["rms_error"] == pytest.approx(k * np.sqrt(np.mean(window**2)), rel=1e-12)
    # RMS after settling is not the RMS over the whole run.
    assert y["rms_error"] > k * np.sqrt(np.mean(T**2)) * 1.2
    assert y["settling_time"] == 4.0


def test_default_settling_time_is_ln20_over_a():
    e = np.zeros((T.size, 6))
    e[T < 9.0, 3] = 1.0  # phi error that vanishes only after t = 9 s
    r = fake_result(T, e, lower=np.full((T.size, 6), -2.0), upper=np.full((T.size, 6), 2.0))
    df = m.metrics(r)
    np.testing.assert_allclose(df["settling_time"].iloc[:6], np.log(20.0) / A)
    # ln(20)/0.1 ≈ 30 s > 10 s: no sample after the settling time.
    assert math.isnan(df.loc["phi", "rms_error"])
    assert math.isnan(df.loc["overall", "rms_error"])
    df = m.metrics(r, settling_time=[0, 0, 0, 8.0, 0, 0])
    window = T[T >= 8.0]
    assert df.loc["phi", "rms_error"] == pytest.approx(np.sqrt(np.mean(window < 9.0)))
    assert df.loc["phi", "max_abs_error"] == 1.0


def test_error_touching_bound_is_a_breach():
    e = np.zeros((T.size, 6))
    lower = np.full((T.size, 6), -0.5)
    upper = np.full((T.size, 6), 0.5)
    k = 300
    e[k, 2] = 0.5  # exactly on the upper bound
    df = m.metrics(fake_result(T, e, lower=lower, upper=upper), settling_time=0.0)
    z = df.loc["z"]
    assert z["min_margin"] == 0.0
    assert z["min_margin_sampled"] == 0.0
    assert z["breached"]
    assert z["breach_time"] == pytest.approx(T[k])
    assert not df.loc["x", "breached"]
    assert math.isnan(df.loc["x", "breach_time"])
    assert df.loc["overall", "breached"]
    assert df.loc["overall", "min_margin"] == 0.0


def test_every_step_margin_wins_over_samples():
    # The core saw a breach between samples that the recorded samples miss.
    every = np.full(6, 0.5)
    every[4] = -0.01
    df = m.metrics(fake_result(T, min_margin=every, first_breach_time=3.3), settling_time=0.0)
    assert df.loc["theta", "min_margin"] == -0.01
    assert df.loc["theta", "min_margin_sampled"] == 0.5
    assert df.loc["theta", "breached"]
    assert df.loc["overall", "breach_time"] == 3.3


def test_funnel_breach_status_counts_as_breach():
    # A real run stopped at a breach: the core's min_margin includes the breaching stage.
    s = af.paper_scenario(1)
    s.gains.funnel.a[5] = 5.0
    s.duration = 10.0
    r = af.simulate(s, "nfrlc")
    assert r.status_name == "funnel_breach" and r.status.axis == 5
    df = m.metrics(r)
    assert df.loc["psi", "breached"] and df.loc["psi", "min_margin"] <= 0.0
    assert df.loc["psi", "breach_time"] == pytest.approx(r.status.time)
    assert r.first_breach_time == pytest.approx(r.status.time)
    assert df.loc["overall", "breached"] and df.loc["overall", "status"] == "funnel_breach"
    assert not df.loc["x", "breached"]


def test_saturated_constant_tau():
    tau = np.zeros((T.size, 6))
    tau[:, 0] = -TAU_MAX[0]
    tau[:, 4] = 0.5 * TAU_MAX[4]
    df = m.metrics(fake_result(T, tau=tau), settling_time=0.0)
    assert df.loc["x", "saturation_fraction"] == 1.0
    assert df.loc["x", "control_energy"] == pytest.approx(TAU_MAX[0] ** 2 * T_END, rel=1e-12)
    assert df.loc["theta", "saturation_fraction"] == 0.0
    assert df.loc["theta", "control_energy"] == pytest.approx(50.0**2 * T_END, rel=1e-12)
    assert df.loc["overall", "saturation_fraction"] == 1.0
    assert df.loc["overall", "control_energy"] == pytest.approx((300.0**2 + 50.0**2) * T_END)
    assert df.loc["x", "total_variation"] == 0.0


def test_saturation_fraction_partial_and_any_axis():
    tau = np.zeros((T.size, 6))
    k = 250
    tau[:k, 1] = TAU_MAX[1]  # first k samples on y
    tau[-k:, 5] = -TAU_MAX[5]  # last k samples on psi
    df = m.metrics(fake_result(T, tau=tau), settling_time=0.0)
    q = k / T.size
    assert df.loc["y", "saturation_fraction"] == pytest.approx(q)
    assert df.loc["psi", "saturation_fraction"] == pytest.approx(q)
    assert df.loc["overall", "saturation_fraction"] == pytest.approx(2 * q)


def test_total_variation_of_a_step():
    tau = np.zeros((T.size, 6))
    tau[T >= 5.0, 0] = 30.0
    tau[T >= 5.0, 1] = -40.0
    tau[T >= 7.0, 3] = 2.0
    df = m.metrics(fake_result(T, tau=tau), settling_time=0.0)
    assert df.loc["x", "total_variation"] == pytest.approx(30.0)
    assert df.loc["y", "total_variation"] == pytest.approx(40.0)
    assert df.loc["phi", "total_variation"] == pytest.approx(2.0)
    assert df.loc["overall", "total_variation"] == pytest.approx(50.0 + 2.0)
    assert df.attrs["record_every"] == 1


def test_single_sample_and_empty_windows():
    e = np.array([[0.2, 0, 0, 0, 0, 0]])
    tau = np.array([[300.0, 0, 0, 0, 0, 0]])
    r = fake_result([0.0], e, tau)
    df = m.metrics(r)
    assert df.loc["x", "iae"] == 0.0
    assert df.loc["x", "control_energy"] == 0.0
    assert df.loc["x", "total_variation"] == 0.0
    assert df.loc["overall", "total_variation"] == 0.0
    assert df.loc["x", "saturation_fraction"] == 1.0
    assert math.isnan(df.loc["x", "rms_error"])
    assert df.loc["x", "final_abs_error"] == pytest.approx(0.2)
    df0 = m.metrics(r, settling_time=0.0)
    assert df0.loc["x", "rms_error"] == pytest.approx(0.2)
    s = m.summary(r)
    assert isinstance(s["total_variation"], float)


def test_columns_units_and_summary():
    df = m.metrics(fake_result(T), settling_time=1.0)
    assert list(df.index) == [*m.AXES, "overall"]
    assert list(df.columns) == list(m.COLUMNS)
    assert set(df.attrs["units"]) == set(df.columns)
    assert set(df.attrs["overall"]) == set(df.columns)
    assert "trapezoidal" in df.attrs["integration"]
    assert df.attrs["sample_period"] == pytest.approx(H)
    assert math.isnan(df.loc["x", "wall_time"])
    assert df.loc["overall", "wall_time"] == 0.25
    s = m.summary(fake_result(T), settling_time=1.0)
    assert s["controller"] == "fake"
    assert s["status"] == "finished"
    assert s["breached"] is False
    for key, value in s.items():
        if key not in ("controller", "status", "breached"):
            assert type(value) is float, key
    assert set(s) == {"controller", *m.COLUMNS}


# ------------------------------------------------------------------ on the simulator


@pytest.fixture(scope="module")
def short_scenario():
    s = af.paper_scenario(1)
    s.duration = 5.0
    return s


@pytest.fixture(scope="module")
def compared(short_scenario):
    return compare(short_scenario, DEFAULT_CONTROLLERS)


def test_compare_rows_and_columns(compared):
    table, results = compared.table, compared.results
    assert list(table.index) == list(DEFAULT_CONTROLLERS)
    assert set(results) == set(DEFAULT_CONTROLLERS)
    expected = set(m.COLUMNS) | {f"min_margin_{a}" for a in m.AXES}
    assert expected <= set(table.columns)
    for c in DEFAULT_CONTROLLERS:
        assert results[c].controller == c
        assert table.loc[c, "end_time"] == pytest.approx(5.0)
        assert table.loc[c, "min_margin"] == pytest.approx(
            min(table.loc[c, f"min_margin_{a}"] for a in m.AXES)
        )
    assert set(table.attrs["units"]) >= expected


def test_compare_equals_serial_runs(compared, short_scenario):
    table, results = compared.table, compared.results
    for c in DEFAULT_CONTROLLERS:
        serial = af.simulate(short_scenario.copy(), c)
        par = results[c]
        assert par.status_name == serial.status_name
        for name in ("t", "e", "q", "nu_hat", "tau", "tau_applied", "eta_lower", "eta_upper"):
            np.testing.assert_array_equal(getattr(par, name), getattr(serial, name), err_msg=name)
        np.testing.assert_array_equal(par.min_margin, serial.min_margin)
        got = table.loc[c].drop("wall_time")
        want = pd.Series(m.summary(serial)).drop(["wall_time", "controller"])
        for key, value in want.items():
            if isinstance(value, float) and math.isnan(value):
                assert math.isnan(got[key]), key
            else:
                assert got[key] == value, key
    # Serial compare gives the same table (up to wall times), and so does the former knob.
    table2 = compare(short_scenario, DEFAULT_CONTROLLERS, workers=1).table
    pd.testing.assert_frame_equal(table.drop(columns="wall_time"), table2.drop(columns="wall_time"))
    with pytest.warns(DeprecationWarning, match="use workers"):
        table3 = compare(short_scenario, DEFAULT_CONTROLLERS, parallel=False).table
    pd.testing.assert_frame_equal(table.drop(columns="wall_time"), table3.drop(columns="wall_time"))


def test_compare_returns_a_comparison_and_the_tuple_form_warns(compared):
    assert isinstance(compared, af.Comparison)
    assert compared.controllers == list(DEFAULT_CONTROLLERS)
    assert compared["pd"] is compared.results["pd"]
    with pytest.warns(DeprecationWarning, match="Comparison"):
        table, results = compared
    assert table is compared.table and results is compared.results
    with pytest.warns(DeprecationWarning, match="Comparison"):
        assert compared[0] is compared.table and compared[1] is compared.results
    with pytest.warns(DeprecationWarning, match="auvfunnel.paper.report"):
        from auvfunnel.comparison import report as old_report
    assert old_report is report


def test_compare_does_not_modify_scenario(short_scenario):
    before = short_scenario.copy()
    compare(short_scenario, ("pd",))
    assert short_scenario.duration == before.duration
    np.testing.assert_array_equal(short_scenario.q0, before.q0)


def test_metrics_of_real_run(compared):
    r = compared.results["nfrlc"]
    df = m.metrics(r)
    np.testing.assert_allclose(df["settling_time"].iloc[:6], np.log(20.0) / A)
    np.testing.assert_allclose(
        df["min_margin"].iloc[:6], np.fmin(r.min_margin, df["min_margin_sampled"][:6])
    )
    assert df.loc["overall", "wall_time"] == r.wall_time
    energy = (
        np.trapezoid(r.tau_applied**2, r.t, axis=0)
        if hasattr(np, "trapezoid")
        else np.trapz(r.tau_applied**2, r.t, axis=0)
    )
    np.testing.assert_allclose(df["control_energy"].iloc[:6], energy, rtol=1e-12)
    assert convergence_times(r).shape == (6,)


def test_report_smoke(tmp_path):
    out = report(
        tmp_path, scenarios=(1, 2), duration=1.0, timing_repeats=1, gain_factors=(1.0, 2.0)
    )
    for n in (1, 2):
        for name in ("errors.png", "forces.png", "torques.png", "metrics.md", "metrics.csv"):
            assert (tmp_path / f"scenario{n}_{name}").stat().st_size > 0
    text = (tmp_path / "reproduction.md").read_text()
    for n in (1, 2):  # the figures are linked relatively, next to the document
        for name in ("errors", "forces", "torques"):
            assert f"](scenario{n}_{name}.png)" in text
    for k in range(1, 7):
        assert f"### ({k})" in text
    assert "docs/spec.md §1" in text and "62" in text
    # the paper's six claims, and claim (3) once more with the tuned settings (docs/chatter.md)
    assert len(out["claims"]) == 7
    assert out["claims"][6]["claim"].startswith("(3) with the tuned settings")
    assert set(out["tables"]) == {1, 2}
    csv = pd.read_csv(tmp_path / "scenario1_metrics.csv", index_col=0)
    assert list(csv.index) == list(DEFAULT_CONTROLLERS)
