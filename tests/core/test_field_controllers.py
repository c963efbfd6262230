"""The field's controllers (docs/controllers.md): LC-PPC, the derivative-feedback funnel
controller and backstepping, each against its NumPy reference (auvfunnel.reference_field) call by
call under random gains and states, and in closed loop on both paper scenarios; J_dot against
finite differences; the model-free laws keep their funnels with the shipped gains; names,
validation, copies and pickles."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest
from conftest import require

import auvfunnel as af
from auvfunnel import reference as ref
from auvfunnel import reference_field as rf
from auvfunnel import registry
from auvfunnel.scenarios import reference_params

LAWS = ("lc_ppc", "funnel", "backstepping")


def _cpp(name, parameters=None):
    entry = registry.field_law(name)
    return entry.cls() if parameters is None else entry.cls(parameters)


def _reference(name, parameters, scenario):
    gains = rf.gains_of(parameters)
    measured = bool(scenario.measure_velocity)
    if name == "lc_ppc":
        return rf.LcPpc(gains, measured)
    if name == "funnel":
        return rf.FunnelDerivative(gains, measured)
    vehicle = ref.default_params(1)["vehicle"]
    v = scenario.vehicle
    vehicle = dict(
        vehicle,
        inertia=np.array(v.inertia),
        linear_damping=np.array(v.linear_damping),
        weight=v.weight,
        buoyancy=v.buoyancy,
        center_of_gravity=np.array(v.center_of_gravity),
        center_of_buoyancy=np.array(v.center_of_buoyancy),
    )
    return rf.Backstepping(gains, vehicle, measured)


class Wrapped(af.Controller):
    """A reference law in the C++ loop (its update called every period, the GIL taken)."""

    def __init__(self, law, enforces):
        super().__init__()
        self.law, self.enforces = law, enforces

    def name(self):
        return "reference_" + self.law.name

    def enforces_funnel(self):
        return self.enforces

    def reset(self, scenario):
        self.law.reset(scenario)

    def update(self, t, m):
        return self.law.update(t, m)


def _random_parameters(name, rng):
    p = registry.field_law(name).parameters()
    if name == "lc_ppc":
        p.k_position = rng.uniform(0.1, 2.0, 6)
        p.k_velocity = rng.uniform(5.0, 200.0, 6)
        p.velocity_funnel_final = rng.uniform(0.2, 2.0, 6)
        p.velocity_funnel_initial = p.velocity_funnel_final + rng.uniform(20.0, 60.0, 6)
        p.velocity_funnel_rate = rng.uniform(0.05, 2.0, 6)
    elif name == "funnel":
        p.gain_position = rng.uniform(1.0, 100.0, 6)
        p.gain_rate = rng.uniform(1.0, 300.0, 6)
        p.rate_funnel_final = rng.uniform(0.5, 3.0, 6)
        p.rate_funnel_initial = p.rate_funnel_final + rng.uniform(20.0, 60.0, 6)
        p.rate_funnel_rate = rng.uniform(0.05, 2.0, 6)
    else:
        p.lambda_error = rng.uniform(0.1, 3.0, 6)
        p.k_p = rng.uniform(0.0, 100.0, 6)
        p.k_d = rng.uniform(1.0, 500.0, 6)
    p.observer = af.ObserverParameters()
    p.observer.k_o = float(rng.uniform(0.02, 0.2))
    p.observer.lambda_1 = float(rng.uniform(1.0, 4.0))
    return p


def _random_measurement(rng, scenario, t, velocity):
    m = af.Measurement()
    m.t = t
    m.period = 0.01
    q_d, q_d_dot, q_d_ddot = ref.desired(t, reference_params(scenario)["trajectory"])
    m.q_desired, m.q_desired_dot, m.q_desired_ddot = q_d, q_d_dot, q_d_ddot
    m.funnel = af.Funnel(scenario.gains.funnel).evaluate(t)
    lower, upper = np.array(m.funnel.lower), np.array(m.funnel.upper)
    # a pose inside the funnel (a fraction of the way between its bounds)
    m.q = q_d + lower + rng.uniform(0.3, 0.7, 6) * (upper - lower)
    m.nu = rng.normal(0.0, 0.05, 6) if velocity else None
    return m


@pytest.mark.parametrize("name", LAWS)
@pytest.mark.parametrize("velocity", [True, False], ids=["measured", "observer"])
def test_each_update_matches_the_reference_under_random_gains(name, velocity):
    """Ten random gain sets, each through a sequence of 30 updates at random states (the
    observer's states carried from one to the next): tau equal to round-off."""
    rng = np.random.default_rng(17 + LAWS.index(name) + 10 * velocity)
    scenario = af.paper_scenario(1 + int(velocity))
    scenario.measure_velocity = velocity
    worst = 0.0
    for _ in range(10):
        p = _random_parameters(name, rng)
        cpp = _cpp(name, p)
        cpp.reset(scenario)
        law = _reference(name, p, scenario)
        law.reset(scenario)
        assert cpp.uses_observer == (not velocity) == law.rate.uses_observer
        for k in range(30):
            m = _random_measurement(rng, scenario, 0.2 * k + 0.01, velocity)
            try:
                expected = law.update(m.t, m)
            except RuntimeError:
                with pytest.raises(RuntimeError, match="left its funnel"):
                    cpp.update(m.t, m)
                law = _reference(name, p, scenario)  # start both again
                cpp.reset(scenario)
                continue
            got = cpp.update(m.t, m)
            scale = max(1.0, float(np.max(np.abs(expected))))
            worst = max(worst, float(np.max(np.abs(got - expected))) / scale)
        if not velocity and law.rate.l1 is not None:
            np.testing.assert_allclose(
                cpp.observer_state()[:, 0], law.rate.l1, rtol=1e-12, atol=1e-12
            )
    assert worst < 1e-12, worst


@pytest.mark.parametrize("name", LAWS)
@pytest.mark.parametrize("number", [1, 2])
def test_closed_loop_matches_the_reference_law(name, number):
    """5 s of each paper scenario at 100 Hz: the C++ law and its NumPy reference, each closing
    the same C++ loop, give the same run to round-off."""
    scenario = af.paper_scenario(number)
    scenario.duration = 5.0
    scenario.control_period = 0.01
    cpp = af.simulate(scenario, name)
    p = registry.field_law(name).parameters()
    wrapped = Wrapped(_reference(name, p, scenario), enforces=name != "backstepping")
    py = af.simulate(scenario, wrapped)
    assert cpp.status.status == py.status.status == af.Status.finished
    np.testing.assert_allclose(cpp.tau, py.tau, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(cpp.q, py.q, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("name", LAWS)
def test_the_numpy_sampled_loop_agrees(name):
    """Independent of the C++ loop too: 2 s of Scenario 1 at 100 Hz in
    auvfunnel.reference.simulate_sampled with the NumPy law, against the C++ law in the C++
    loop."""
    scenario = af.paper_scenario(1)
    scenario.duration = 2.0
    scenario.control_period = 0.01
    cpp = af.simulate(scenario, name)
    params = reference_params(scenario)
    law = _reference(name, registry.field_law(name).parameters(), scenario)
    out = ref.simulate_sampled(params, law, 0.01, duration=2.0)
    assert out["status"] == "finished"
    np.testing.assert_allclose(cpp.q[-1], out["q"][-1], rtol=1e-8, atol=1e-9)


def test_kinematics_derivative_against_finite_differences():
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = np.concatenate([rng.normal(0, 3, 3), rng.uniform(-1.2, 1.2, 3)])
        nu, nu_r = rng.normal(0, 1, 6), rng.normal(0, 1, 6)
        q_dot = af.kinematics_matrix(q) @ nu
        h = 1e-6
        fd = (af.kinematics_matrix(q + h * q_dot) - af.kinematics_matrix(q - h * q_dot)) / (2 * h)
        np.testing.assert_allclose(
            af.kinematics_derivative_times(q, nu, nu_r), fd @ nu_r, atol=1e-7
        )
        np.testing.assert_allclose(
            rf.kinematics_derivative_times(q, nu, nu_r),
            af.kinematics_derivative_times(q, nu, nu_r),
            rtol=1e-13,
            atol=1e-13,
        )


@pytest.mark.parametrize("name", ["lc_ppc", "funnel"])
@pytest.mark.parametrize("number", [1, 2])
def test_the_model_free_laws_keep_their_funnels(name, number):
    """The full 100 s of both paper scenarios at the simulation step (the digital loop with
    T_c = 0) with the shipped gains: finished, every margin positive, the funnel controller's
    gains finite."""
    scenario = af.paper_scenario(number)
    controller = _cpp(name)
    result = af.simulate(scenario, controller)
    assert result.status.status == af.Status.finished, result.status
    assert np.all(result.min_margin > 0), result.min_margin
    if name == "funnel":
        assert np.all(np.isfinite(controller.k0)) and np.all(np.isfinite(controller.k1))


def test_names_are_taken_everywhere_a_name_is():
    scenario = af.paper_scenario(1)
    scenario.duration = 1.0
    for name in LAWS:
        result = af.simulate(scenario, name)
        assert result.controller == name
        assert registry.label(name) != name and registry.color(name)
    table = af.compare(scenario, ["nfrlc", *LAWS])
    assert list(table.results) == ["nfrlc", *LAWS]
    assert list(table.table.index) == ["nfrlc", *LAWS]
    from auvfunnel.paper.studies import digital_control_study

    frame = digital_control_study(
        scenarios=(1,), controllers=LAWS, periods=(0.0, 0.05), delays=(0,), duration=1.0
    )
    assert set(frame["controller"]) == set(LAWS) and set(frame["status"]) == {"finished"}
    sweep = af.sweep(scenario, {"gains.funnel.a": [[0.055] * 6]}, controllers=list(LAWS))
    assert list(sweep["controller"]) == list(LAWS)


def test_the_command_line_runs_a_field_law(tmp_path, capsys):
    from auvfunnel import cli

    cli.main(["run", "paper1", "--controller", "funnel", "--duration", "1", "--out", str(tmp_path)])
    assert "status: finished at t = 1 s" in capsys.readouterr().out
    assert af.load(str(tmp_path / "result.npz")).controller == "funnel"


def test_validation_names_the_field():
    p = af.LcPpcParameters()
    p.velocity_funnel_initial = np.full(6, 0.1)  # below the final width
    with pytest.raises(ValueError, match="velocity_funnel_initial"):
        p.validate()
    with pytest.raises(ValueError, match="velocity_funnel_initial"):
        af.LcPpcController(p)
    f = af.FunnelControlParameters()
    f.gain_rate = -np.ones(6)
    with pytest.raises(ValueError, match=r"gain_rate\[0\]"):
        af.FunnelDerivativeController(f)
    b = af.BacksteppingParameters()
    b.k_d = np.zeros(6)
    with pytest.raises(ValueError, match=r"k_d\[0\]"):
        af.BacksteppingController(b)
    with pytest.raises(ValueError, match="velocity_source"):
        b.velocity_source = "guess"
    b = af.BacksteppingParameters()
    b.velocity_source = "measured"
    with pytest.raises(ValueError, match="measure_velocity"):
        af.ClosedLoop(af.paper_scenario(1), af.BacksteppingController(b))


def test_a_velocity_error_outside_its_funnel_is_a_status():
    p = af.LcPpcParameters()
    p.velocity_funnel_initial = np.full(6, 0.6)
    p.velocity_funnel_final = np.full(6, 0.5)
    result = af.simulate(af.paper_scenario(1), af.LcPpcController(p))
    assert result.status.status == af.Status.controller_error
    assert "left its funnel" in result.status.message


@pytest.mark.parametrize("name", LAWS)
def test_copies_and_pickles_keep_the_parameters(name):
    p = _random_parameters(name, np.random.default_rng(5))
    c = _cpp(name, p)
    for other in (copy.copy(c), copy.deepcopy(c), pickle.loads(pickle.dumps(c))):
        assert type(other) is type(c)
        assert repr(other.parameters) == repr(c.parameters)


def test_the_tuning_objective_counts_a_funnel_left_as_a_run_lost():
    from auvfunnel.paper.chatter import smoothness_objective
    from auvfunnel.tuning import field_objective

    reference = {"total_variation": 100.0, "control_energy": 10.0}
    good = {"status": "finished", "min_margin": 0.1, "total_variation": 10.0, "control_energy": 1.0}
    good["saturation_fraction"] = 0.0
    assert field_objective([good], reference, 100.0) == smoothness_objective(
        [good], reference, 100.0
    )
    assert field_objective([good], reference, 100.0) == pytest.approx(-2.0)
    left = dict(good, min_margin=-0.01)  # finished (a monitored funnel) but outside it
    assert field_objective([good, left], reference, 100.0) == 20.0
    stopped = dict(good, status="funnel_breach", end_time=50.0)
    assert field_objective([good, stopped], reference, 100.0) == 15.0
    # Inside, but closer to the edge than MARGIN_FLOOR (1 % of the funnel's width): lost too.
    grazing = dict(good, min_margin=0.005)
    assert field_objective([good, grazing], reference, 100.0) == 20.0
    assert field_objective([good, grazing], reference, 100.0, margin_floor=0.0) == -2.0


def test_factors_scale_the_default_gains_and_a_short_search_runs():
    require("optuna")  # the test extra: fail, never skip
    from auvfunnel.tuning import (
        SEARCH_SPACES,
        apply_factors,
        inertia_ratio,
        search_factors,
        search_range,
        tune_field_law,
    )

    p = apply_factors("funnel", {"gain_rate": 2.0, "rate_funnel_final": 30.0})
    default = af.FunnelControlParameters()
    np.testing.assert_array_equal(p.gain_rate, 2.0 * np.asarray(default.gain_rate))
    assert np.all(np.asarray(p.rate_funnel_initial) >= np.asarray(p.rate_funnel_final))
    # A half's factor scales that half only (translation: surge, sway, heave).
    p = apply_factors("lc_ppc", {"k_velocity.rotation": 0.5, "k_position.translation": 3.0})
    default = af.LcPpcParameters()
    expected = np.asarray(default.k_velocity, dtype=float)
    expected[3:] *= 0.5
    np.testing.assert_array_equal(p.k_velocity, expected)
    expected = np.asarray(default.k_position, dtype=float)
    expected[:3] *= 3.0
    np.testing.assert_array_equal(p.k_position, expected)
    for bad in ("k_p", "gain_rate.roll"):
        with pytest.raises(ValueError, match="not searched"):
            apply_factors("funnel", {bad: 2.0})
    assert search_factors("backstepping") == tuple(
        f"{field}.{half}"
        for field in SEARCH_SPACES["backstepping"]
        for half in ("translation", "rotation")
    )
    scenario = af.paper_scenario(1)
    scenario.duration = 2.0
    best, study = tune_field_law("backstepping", scenario, trials=3, plants=1, coarse_trials=0)
    assert set(best) == set(search_factors("backstepping")) and len(study.trials) == 3
    # The search draws from search_range: 0.1 to 10 on the paper's vehicle ...
    for key, distribution in study.trials[-1].distributions.items():
        assert (distribution.low, distribution.high) == (0.1, 10.0), key
    # ... and on a lighter vehicle backstepping's physical K_p, K_d reach down to the defaults
    # scaled by its inertia (the BlueROV2's roll and pitch need about 0.03 of them).
    bluerov2 = af.vehicle_scenario("bluerov2_heavy")
    assert inertia_ratio(bluerov2, "rotation") == pytest.approx(0.469 / 66.667, rel=1e-3)
    assert search_range("backstepping", "k_d.rotation", bluerov2)[0] < 0.03
    assert search_range("backstepping", "k_p", bluerov2)[0] == pytest.approx(
        0.1 * inertia_ratio(bluerov2, "rotation")
    )
    assert search_range("backstepping", "lambda_error.rotation", bluerov2) == (0.1, 10.0)
    assert search_range("lc_ppc", "k_velocity.rotation", bluerov2) == (0.1, 10.0)
    assert search_range("backstepping", "k_p", af.vehicle_scenario("rexrov2")) == (0.1, 10.0)
    bluerov2.duration = 1.0
    _, study = tune_field_law("backstepping", bluerov2, trials=2, plants=0, coarse_trials=0)
    low = study.trials[-1].distributions["k_d.rotation"].low
    assert low == search_range("backstepping", "k_d.rotation", bluerov2)[0]
    assert study.trials[0].params == {f: 1.0 for f in search_factors("backstepping")}
    # Coarse to fine: the fine stage starts from the coarse stage's best, both halves at its
    # whole-vector factor, and so ends no worse.
    best, study = tune_field_law("funnel", scenario, trials=5, plants=0, coarse_trials=3)
    coarse = study.user_attrs["coarse"]
    assert set(coarse["params"]) == set(SEARCH_SPACES["funnel"])
    assert coarse["params"] != {f: 1.0 for f in SEARCH_SPACES["funnel"]}
    assert len(study.trials) == 2
    assert study.trials[0].params == {
        key: coarse["params"][key.partition(".")[0]] for key in search_factors("funnel")
    }
    assert study.best_value <= coarse["value"]
    with pytest.raises(ValueError, match="coarse_trials"):
        tune_field_law("backstepping", scenario, trials=2, plants=0, coarse_trials=3)


def _tuned_entries() -> list[tuple[str, str]]:
    from auvfunnel.tuning import TUNED_FIELD_FACTORS

    return sorted(TUNED_FIELD_FACTORS)


def test_the_search_tuned_every_law_on_the_paper_scenarios():
    from auvfunnel.tuning import TUNED_FIELD_FACTORS

    for name in LAWS:
        for plant in ("paper1", "paper2"):
            assert (name, plant) in TUNED_FIELD_FACTORS


@pytest.mark.parametrize(("name", "plant"), _tuned_entries())
def test_the_tuned_gains_keep_the_funnel(name, plant):
    """The gains the tuning route found (auvfunnel.tuning.TUNED_FIELD_FACTORS, rounded to four
    digits) still keep every funnel over the full 100 s of the scenario they were tuned on."""
    from auvfunnel.tuning import MARGIN_FLOOR, tuned_controller

    scenario = (
        af.paper_scenario(int(plant[-1]))
        if plant.startswith("paper")
        else af.vehicle_scenario(plant)
    )
    result = af.simulate(scenario, tuned_controller(name, plant))
    assert result.status.status == af.Status.finished, result.status
    # The search kept MARGIN_FLOOR on every axis; the rounding may cost a little of it.
    assert np.all(result.min_margin > 0.5 * MARGIN_FLOOR), result.min_margin
