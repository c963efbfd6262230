"""Bad input is refused with a ValueError naming the field; expected outcomes are statuses."""

from __future__ import annotations

import re

import numpy as np
import pytest
from conftest import names_field

import auvfunnel as af
from auvfunnel.simulation import SIGNALS


def _run_validate(obj):
    obj.validate()


VEHICLE_CASES = [
    (
        "inertia",
        lambda v: setattr(v, "inertia", np.array(v.inertia) + np.triu(np.ones((6, 6)), 1)),
        "symmetric",
    ),
    ("inertia", lambda v: setattr(v, "inertia", -np.eye(6)), "positive definite"),
    (
        "inertia",
        lambda v: setattr(v, "inertia", np.diag([215, 265, 265, 40, 80, 0.0])),
        "positive definite",
    ),
    ("linear_damping", lambda v: setattr(v, "linear_damping", -np.eye(6)), "negative damping"),
    ("quadratic_drag[2]", lambda v: setattr(v, "quadratic_drag", [1, 1, -1, 1, 1, 1]), ">= 0"),
    ("tau_max[0]", lambda v: setattr(v, "tau_max", [0, 1, 1, 1, 1, 1]), "> 0"),
    ("tau_max[5]", lambda v: setattr(v, "tau_max", [1, 1, 1, 1, 1, -3]), "> 0"),
    ("saturation_ratio", lambda v: setattr(v, "saturation_ratio", 0.0), "> 0"),
    ("weight", lambda v: setattr(v, "weight", float("nan")), "finite"),
    ("buoyancy", lambda v: setattr(v, "buoyancy", float("inf")), "finite"),
    ("center_of_gravity[1]", lambda v: setattr(v, "center_of_gravity", [0, np.nan, 0]), "finite"),
    ("inertia[2,3]", lambda v: v.inertia.__setitem__((2, 3), np.inf), "finite"),
]


@pytest.mark.parametrize("field,mutate,what", VEHICLE_CASES)
def test_vehicle_fields_are_validated(field, mutate, what):
    v = af.VehicleParameters()
    mutate(v)
    with pytest.raises(ValueError) as info:
        v.validate()
    assert names_field(str(info.value), field.split("[")[0]) and what in str(info.value)
    if "[" in field:
        assert names_field(str(info.value), field)
    with pytest.raises(ValueError):
        af.Vehicle(v)
    s = af.paper_scenario(1)
    s.vehicle = v
    with pytest.raises(ValueError, match=field.split("[")[0]):
        af.simulate(s)


@pytest.mark.parametrize(
    "obj,field,value",
    [
        (af.VehicleParameters(), "tau_max", np.ones(5)),
        (af.VehicleParameters(), "inertia", np.eye(5)),
        (af.VehicleParameters(), "center_of_gravity", np.zeros(6)),
        (af.FunnelParameters(), "eta_0", np.ones((2, 3))),
        (af.EnvironmentParameters(), "disturbance_phase", "abc"),
        (af.Scenario(), "q0", [1, 2, 3]),
    ],
)
def test_wrong_shapes_name_the_field(obj, field, value):
    with pytest.raises(ValueError, match=field):
        setattr(obj, field, value)


def test_in_place_edits_reach_the_struct():
    v = af.VehicleParameters()
    v.tau_max[2] = 123.0
    assert v.tau_max[2] == 123.0
    s = af.paper_scenario(1)
    s.gains.funnel.a[0] = 0.2
    s.trajectory.radius = 3.0
    assert s.gains.funnel.a[0] == 0.2 and s.trajectory.radius == 3.0


SCENARIO_CASES = [
    ("dt", lambda s: setattr(s, "dt", 0.0)),
    ("dt", lambda s: setattr(s, "dt", -1e-3)),
    ("dt", lambda s: setattr(s, "dt", float("nan"))),
    ("duration", lambda s: setattr(s, "duration", 0.0)),
    ("record_every", lambda s: setattr(s, "record_every", 0)),
    ("q0[3]", lambda s: s.q0.__setitem__(3, np.nan)),
    ("nu0[1]", lambda s: s.nu0.__setitem__(1, np.inf)),
    ("eta_0[1]", lambda s: s.gains.funnel.eta_0.__setitem__(1, 0.001)),
    ("eta_inf[0]", lambda s: s.gains.funnel.eta_inf.__setitem__(0, 0.0)),
    ("alpha[2]", lambda s: s.gains.funnel.alpha.__setitem__(2, -1.0)),
    ("beta[4]", lambda s: s.gains.funnel.beta.__setitem__(4, 0.0)),
    ("a[5]", lambda s: s.gains.funnel.a.__setitem__(5, -0.1)),
    ("k_o", lambda s: setattr(s.gains.observer, "k_o", 0.0)),
    ("lambda_1", lambda s: setattr(s.gains.observer, "lambda_1", -1.0)),
    ("sigma_lower", lambda s: setattr(s.gains.critic, "sigma_lower", 0.0)),
    ("k_p[0]", lambda s: s.gains.nfrlc.k_p.__setitem__(0, 0.0)),
    ("c_r[3]", lambda s: s.gains.nfrlc.c_r.__setitem__(3, 0.0)),
    ("delta_v", lambda s: setattr(s.gains.actor, "delta_v", -1.0)),
    (
        "disturbance_frequency[0]",
        lambda s: s.environment.disturbance_frequency.__setitem__(0, -1.0),
    ),
    ("current_time_constant", lambda s: setattr(s.environment, "current_time_constant", 0.0)),
    (
        "measurement_noise_std[2]",
        lambda s: s.environment.measurement_noise_std.__setitem__(2, -0.1),
    ),
    ("max_weight_norm", lambda s: setattr(s.monitors, "max_weight_norm", 0.0)),
    ("v_entries[0]", lambda s: setattr(s.weights, "v_entries", [474])),
    ("radius", lambda s: setattr(s.trajectory, "radius", np.nan)),
]


@pytest.mark.parametrize("field,mutate", SCENARIO_CASES)
def test_scenario_fields_are_validated(field, mutate):
    s = af.paper_scenario(1)
    mutate(s)
    with pytest.raises(ValueError) as info:
        af.simulate(s)
    assert names_field(str(info.value), field), str(info.value)


def test_dt_too_large_for_the_observer_is_refused():
    s = af.paper_scenario(1)
    s.gains.observer.k_o = 0.01
    s.gains.observer.lambda_1 = 2.0
    s.dt = 0.1
    with pytest.raises(ValueError, match="dt.*observer"):
        af.simulate(s)


def test_trajectory_table_must_increase():
    poses = np.zeros((3, 6))
    with pytest.raises(ValueError, match=r"times\[2\].*increasing"):
        af.TableTrajectory([0.0, 1.0, 1.0], poses)
    with pytest.raises(ValueError, match="times"):
        af.TableTrajectory([0.0], np.zeros((1, 6)))
    with pytest.raises(ValueError, match="poses"):
        af.TableTrajectory([0.0, 1.0, 2.0], np.zeros((2, 6)))
    with pytest.raises(ValueError, match="poses"):
        af.TableTrajectory([0.0, 1.0], np.zeros((2, 5)))
    with pytest.raises(ValueError, match=r"times\[1\].*finite"):
        af.TableTrajectory([0.0, np.nan], np.zeros((2, 6)))


def test_unknown_controller_is_refused():
    with pytest.raises(ValueError, match="nfrlc"):
        af.simulate(af.paper_scenario(1), "lqr")
    with pytest.raises(TypeError):
        af.simulate(af.paper_scenario(1), 3)
    with pytest.raises(TypeError):
        af.simulate("paper1")


def test_initial_error_outside_funnel_is_refused():
    s = af.paper_scenario(1)
    s.q0[2] = 5.0 + 14.5  # e_z(0) = 14.5 > eta_u(0) = 14
    with pytest.raises(ValueError) as info:
        af.simulate(s)
    msg = str(info.value)
    assert "axis 2 (z)" in msg and "14.5" in msg and "-14" in msg and "Assumption 1" in msg
    s = af.paper_scenario(1)
    s.q0[4] = -1.0  # e_theta(0) = -1 = eta_l(0): on the bound is outside
    with pytest.raises(ValueError, match="axis 4"):
        af.simulate(s, "nppofc")


def test_singular_initial_pitch_is_refused():
    s = af.paper_scenario(1)
    s.gains.funnel.eta_0[4] = 2.0
    s.q0[4] = np.pi / 2
    with pytest.raises(ValueError, match=r"q0\[4\]"):
        af.simulate(s)


# ------------------------------------------------------------------- the edges of the rules


def _largest_allowed_dt(message: str) -> float:
    match = re.search(r"need dt <= ([0-9.eE+-]+) s", message)
    assert match, message
    return float(match.group(1))


@pytest.mark.parametrize("k_o,lambda_1", [(0.05, 3.0), (0.05, 1.0), (0.2, 2.0), (10.0, 10.0)])
def test_dt_observer_rule_at_its_edge(k_o, lambda_1):
    """dt * p_max <= 2.5, p_max the largest |root| of k_o^2 s^2 + lambda_1 k_o s + 1 (real and
    complex roots): just inside is accepted, just outside refused, naming the largest dt."""
    s = af.paper_scenario(1)
    s.gains.observer.k_o = k_o
    s.gains.observer.lambda_1 = lambda_1
    p_max = max(abs(np.roots([k_o**2, lambda_1 * k_o, 1.0])))
    dt_max = 2.5 / p_max
    s.duration = 1000 * dt_max
    s.dt = dt_max * (1 - 1e-9)
    s.validate()
    s.dt = dt_max * (1 + 1e-9)
    with pytest.raises(ValueError, match=r"^dt: .*observer") as info:
        s.validate()
    assert _largest_allowed_dt(str(info.value)) == pytest.approx(dt_max, rel=1e-9)
    # RK4's interval is 2.785: the 2.5 is a margin, not RK4's own limit
    s.dt = dt_max * 2.785 / 2.5 * 0.999
    with pytest.raises(ValueError, match="^dt: "):
        s.validate()


def _doubles_per_sample() -> int:
    s = af.paper_scenario(1)
    s.duration = 3 * s.dt
    r = af.simulate(s, "pd")
    return sum(int(np.prod(np.shape(getattr(r, n))[1:])) for n in SIGNALS)


@pytest.mark.parametrize("record_every,weights_every", [(1, 0), (7, 0), (3, 50)])
def test_recording_limit_of_4_gib_at_its_edge(record_every, weights_every):
    """(steps/record_every + 2) rows of the samples (+ steps/weights.every + 2 rows of weights)
    at 8 bytes a number: the longest run within 4 GiB is accepted, one more row refused."""
    s = af.paper_scenario(1)
    s.dt = 1e-3
    s.record_every = record_every
    s.weights.enabled = weights_every > 0
    if weights_every:
        s.weights.every = weights_every
        s.weights.w_entries, s.weights.v_entries = [0, 1], [2]
    dps, limit = _doubles_per_sample(), 4 * 2**30 / 8

    def doubles(steps):
        total = (steps / record_every + 2) * dps
        if weights_every:
            total += (steps / weights_every + 2) * (2 + 1 + 1)
        return total

    steps = int(limit / dps * record_every)  # a first guess, then the exact edge
    while doubles(steps) > limit:
        steps -= 1
    while doubles(steps + 1) <= limit:
        steps += 1
    s.duration = steps * s.dt
    assert s.steps() == steps
    s.validate()  # only validated: constructing the loop would allocate the 4 GiB
    s.duration = (steps + record_every) * s.dt
    with pytest.raises(ValueError, match=r"^record_every: .*GiB \(limit 4\)"):
        s.validate()
