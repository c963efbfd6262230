"""Property-based tests (hypothesis) of the Python API: random valid and invalid scenarios.

Contract under test: every call either returns a Result with a final status or raises
ValueError/TypeError; never a crash, a hang or a non-finite number in a recorded array (even of
a run that ended early); a 'finished' run ends at its duration; the scenario dict/TOML round
trip is exact; random bytes, strings and nested dicts fed to the scenario loaders only raise
ValueError/TypeError.

Profiles (registered here, at import time):

* ``ci`` (default): a modest number of examples, the whole file well under 2 minutes on 2 cores;
* ``long``: thousands of examples per property.

Select one with ``--hypothesis-profile=long`` or ``HYPOTHESIS_PROFILE=long`` (the profiles are
registered in tests/conftest.py)::

    python3 -m pytest --hypothesis-profile=long tests/core/test_properties.py

``--hypothesis-show-statistics`` prints how many examples each property tried and the outcome
``event``s recorded below (finished / funnel_breach / ... / refused).
"""

from __future__ import annotations

import math
import os
import re
import tempfile

import numpy as np
import pytest
from conftest import assert_same_scenario, names_field
from hypothesis import assume, event, example, given, settings
from hypothesis import strategies as st

import auvfunnel as af
from auvfunnel.simulation import SIGNALS

# The hypothesis profiles ('ci', the default, and 'long') are registered in conftest.py so that
# pytest's --hypothesis-profile=long option finds them.

CONTROLLERS = ("nfrlc", "ppc_mnn", "nppofc", "pd")
FINAL = (
    af.Status.finished,
    af.Status.funnel_breach,
    af.Status.diverged,
    af.Status.singular_attitude,
)
ARRAYS = (*SIGNALS, "t_weights", "W", "V")


# ----------------------------------------------------------------------------------- helpers


def finite_floats(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def vec(n, lo, hi):
    return st.lists(finite_floats(lo, hi), min_size=n, max_size=n).map(np.array)


def spd(scale_lo, scale_hi, coupling):
    """A random symmetric positive definite 6x6 matrix (diagonal plus a small coupling)."""

    @st.composite
    def build(draw):
        diag = draw(vec(6, scale_lo, scale_hi))
        a = draw(vec(36, -1.0, 1.0)).reshape(6, 6) * coupling
        m = np.diag(diag) + a @ a.T
        return 0.5 * (m + m.T)

    return build()


def check_result(result, scenario, controller):
    """The invariants every Result must satisfy."""
    status = result.status
    assert status.status in FINAL, status
    assert isinstance(status.message, str) and status.message
    for name in ARRAYS:
        values = np.asarray(getattr(result, name))
        assert np.all(np.isfinite(values)), (
            f"non-finite {name} in a {result.status_name} result ({status.message})"
        )
    n = len(result.t)
    for name in SIGNALS:
        assert len(getattr(result, name)) == n, name
    assert np.all(np.diff(result.t) > 0)
    assert result.tau.shape == (n, 6) and result.rho.shape == (n, 4)
    assert np.all(np.isfinite(result.min_margin)) or n == 0 or not result.finished
    if n:
        assert result.t[0] == 0.0
        assert result.t[-1] <= scenario.duration * (1 + 1e-12) + scenario.dt
        limit = np.asarray(scenario.vehicle.tau_max)
        assert np.all(np.abs(result.tau_applied) <= limit * (1 + 1e-12))
    if result.finished:
        assert n >= 1
        assert result.t[-1] == pytest.approx(scenario.steps() * scenario.dt, rel=1e-12, abs=1e-12)
        assert status.time == pytest.approx(result.t[-1])
        if controller in ("nfrlc", "ppc_mnn"):
            # The funnel is enforced: every sample lies strictly inside it.
            assert np.all(result.e > result.eta_lower) and np.all(result.e < result.eta_upper)
            assert np.all(result.min_margin > 0.0)
    if scenario.weights.enabled:
        width_w = len(scenario.weights.w_entries) or 42
        width_v = len(scenario.weights.v_entries) or 474
        assert result.W.shape[1:] == (width_w,) and result.V.shape[1:] == (width_v,)
        assert len(result.t_weights) == len(result.W) == len(result.V)
    else:
        assert len(result.t_weights) == 0


def run_or_refuse(scenario, controller):
    """simulate(); returns the Result or None when the scenario was refused (ValueError)."""
    try:
        result = af.simulate(scenario, controller)
    except (ValueError, TypeError) as error:
        event(f"refused ({type(error).__name__}: {str(error).split(':')[0][:30]})")
        assert str(error)
        return None
    event(f"{controller}: {result.status_name}")
    check_result(result, scenario, controller)
    return result


# -------------------------------------------------------------------------------- strategies


@st.composite
def trajectories(draw, table_only=False):
    kind = (
        "table" if table_only else draw(st.sampled_from(["helix", "constant", "sinusoid", "table"]))
    )
    if kind == "helix":
        t = af.HelixTrajectory()
        t.radius = draw(finite_floats(0.0, 10.0))
        t.angular_rate = draw(finite_floats(-1.0, 1.0))
        t.center = draw(vec(3, -20.0, 20.0))
        t.climb_rate = draw(finite_floats(-1.0, 1.0))
        t.yaw_rate = draw(finite_floats(-1.0, 1.0))
        t.yaw_0 = draw(finite_floats(-math.pi, math.pi))
        t.roll = draw(finite_floats(-0.5, 0.5))
        t.pitch = draw(finite_floats(-1.0, 1.0))
        return t
    if kind == "constant":
        pose = np.concatenate(
            [draw(vec(3, -20.0, 20.0)), draw(vec(2, -1.0, 1.0)), draw(vec(1, -3.2, 3.2))]
        )
        return af.ConstantTrajectory(pose)
    if kind == "sinusoid":
        t = af.SinusoidTrajectory()
        t.offset = np.concatenate([draw(vec(3, -10.0, 10.0)), draw(vec(3, -0.5, 0.5))])
        t.amplitude = np.concatenate([draw(vec(3, 0.0, 5.0)), draw(vec(3, 0.0, 0.5))])
        t.frequency = draw(vec(6, 0.0, 2.0))
        t.phase = draw(vec(6, -math.pi, math.pi))
        return t
    n = draw(st.integers(2, 8))
    start = draw(finite_floats(-1.0, 0.5))
    gaps = draw(vec(n - 1, 0.05, 1.0))
    times = start + np.concatenate([[0.0], np.cumsum(gaps)])
    positions = draw(vec(3 * n, -10.0, 10.0)).reshape(n, 3)
    angles = draw(vec(3 * n, -0.6, 0.6)).reshape(n, 3)
    return af.TableTrajectory(times, np.hstack([positions, angles]))


@st.composite
def valid_scenarios(draw):
    """Random scenarios within moderate magnitudes (most of them valid; a few refused by the
    dt/observer or Assumption 1 checks, which is an allowed outcome)."""
    s = af.paper_scenario(draw(st.sampled_from([1, 2])))
    # Run length: duration = n dt exactly, at most 1 s and 500 steps.
    s.dt = draw(st.sampled_from([5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2]))
    n = draw(st.integers(1, min(500, int(round(1.0 / s.dt)))))
    s.duration = n * s.dt
    s.record_every = draw(st.integers(1, 50))
    if draw(st.booleans()):
        v = s.vehicle
        v.inertia = draw(spd(5.0, 400.0, draw(st.sampled_from([0.0, 1.0, 5.0]))))
        d = draw(spd(0.0, 150.0, draw(st.sampled_from([0.0, 1.0]))))
        v.linear_damping = d
        v.quadratic_drag = draw(vec(6, 0.0, 300.0))
        v.weight = draw(finite_floats(0.0, 3000.0))
        v.buoyancy = draw(finite_floats(0.0, 3000.0))
        v.center_of_gravity = draw(vec(3, -0.1, 0.1))
        v.center_of_buoyancy = draw(vec(3, -0.1, 0.1))
        v.tau_max = draw(vec(6, 1.0, 500.0))
        v.saturation_ratio = draw(finite_floats(0.1, 2.0))
    if draw(st.booleans()):
        e = s.environment
        e.disturbance_amplitude = draw(vec(6, -20.0, 20.0))
        e.disturbance_frequency = draw(vec(6, 0.0, 5.0))
        e.disturbance_phase = draw(vec(6, -math.pi, math.pi))
        e.current_mean = draw(vec(3, -0.5, 0.5))
        e.current_std = draw(vec(3, 0.0, 0.3))
        e.current_time_constant = draw(finite_floats(0.1, 200.0))
        e.measurement_noise_std = draw(vec(6, 0.0, 1e-3))
        e.seed = draw(st.integers(0, 2**64 - 1))
    if draw(st.booleans()):
        s.trajectory = draw(trajectories())
    g = s.gains
    if draw(st.booleans()):
        g.funnel.eta_inf = draw(vec(6, 1e-3, 0.5))
        g.funnel.eta_0 = np.asarray(g.funnel.eta_inf) * (1.0 + draw(vec(6, 0.5, 50.0)))
        g.funnel.a = draw(vec(6, 1e-3, 2.0))
        g.funnel.alpha = draw(vec(6, 0.2, 10.0))
        g.funnel.beta = draw(vec(6, 0.2, 10.0))
    if draw(st.booleans()):
        g.observer.k_o = draw(finite_floats(0.05, 20.0))
        g.observer.lambda_1 = draw(finite_floats(0.1, 20.0))
    if draw(st.booleans()):
        g.actor.gamma_w = draw(finite_floats(0.0, 1.0))
        g.actor.delta_w = draw(finite_floats(0.0, 2.0))
        g.actor.gamma_v = draw(finite_floats(0.0, 5.0))
        g.actor.delta_v = draw(finite_floats(0.0, 1.0))
        g.critic.sigma_upper = draw(finite_floats(0.05, 5.0))
        g.critic.sigma_lower = draw(finite_floats(0.05, 5.0))
        g.critic.critic_means = draw(vec(6, -20.0, 20.0))
        g.critic.gamma_f = draw(finite_floats(0.0, 2.0))
        g.critic.delta_f = draw(finite_floats(0.0, 1.0))
    if draw(st.booleans()):
        g.nfrlc.lambda_epsilon = draw(vec(6, 0.1, 15.0))
        g.nfrlc.k_p = draw(vec(6, 0.1, 20.0))
        g.nfrlc.k_robust = draw(vec(4, 0.0, 3.0))
        g.nfrlc.c_r = draw(vec(6, 0.05, 2.0))
        g.nfrlc.q_gain = draw(vec(6, 0.01, 5.0))
        g.nfrlc.theta = draw(vec(6, 0.0, 2.0))
        g.nfrlc.p0 = draw(vec(6, -3.0, 3.0))
        g.pd.pd_kp = draw(vec(6, 0.0, 500.0))
        g.pd.pd_kd = draw(vec(6, 0.0, 500.0))
    # Initial pose: a random fraction of the funnel around q_d(0) (or, sometimes, anywhere).
    qd0 = np.asarray(s.trajectory.evaluate(0.0).pose)
    if draw(st.integers(0, 9)) == 9:
        s.q0 = draw(vec(6, -30.0, 30.0))
    else:
        u = draw(vec(6, -0.95, 0.95))
        eta0 = np.asarray(g.funnel.eta_0)
        bound = np.where(u > 0, np.asarray(g.funnel.beta), np.asarray(g.funnel.alpha)) * eta0
        s.q0 = qd0 + u * bound
    s.nu0 = np.concatenate([draw(vec(3, -1.0, 1.0)), draw(vec(3, -0.3, 0.3))])
    w = s.weights
    w.enabled = draw(st.booleans())
    w.every = draw(st.integers(1, 200))
    w.w_entries = draw(st.lists(st.integers(0, 41), max_size=5))
    w.v_entries = draw(st.lists(st.integers(0, 473), max_size=5))
    s.monitors.max_weight_norm = draw(st.sampled_from([1e6, 1e3, 10.0]))
    s.monitors.max_observer_rate = draw(st.sampled_from([math.inf, 1e6, 100.0]))
    return s


# ---------------------------------------------------------------------- valid random scenarios


# The only refusals a scenario of valid_scenarios() may meet: Assumption 1 (a q0 drawn
# anywhere) and the dt/observer rule (a small k_o with a large dt).
ALLOWED_REFUSALS = re.compile(r"^q0: the initial error .* outside the funnel|^dt: .*observer")


@pytest.mark.parametrize("controller", CONTROLLERS)  # every controller gets its examples
@given(scenario=valid_scenarios())
def test_random_scenarios_give_a_status_and_finite_recordings(scenario, controller):
    try:
        af.ClosedLoop(scenario, controller)
    except ValueError as error:
        assert ALLOWED_REFUSALS.search(str(error)), str(error)
    run_or_refuse(scenario, controller)


def test_random_scenarios_are_mostly_accepted():
    """A validation that refuses too much (a bound too strict) would pass the property above,
    which accepts the documented refusals: here at least 80 % of 100 draws must construct."""
    outcomes = []

    @settings(max_examples=100, database=None, derandomize=True)
    @given(scenario=valid_scenarios(), controller=st.sampled_from(CONTROLLERS))
    def construct(scenario, controller):
        try:
            af.ClosedLoop(scenario, controller)
            outcomes.append(True)
        except ValueError as error:
            assert ALLOWED_REFUSALS.search(str(error)), str(error)
            outcomes.append(False)

    construct()
    assert len(outcomes) >= 90
    assert sum(outcomes) >= 0.8 * len(outcomes), f"{sum(outcomes)} of {len(outcomes)} accepted"


@given(
    steps=st.integers(1, 40),
    dt=st.sampled_from([1e-3, 3e-3, 7e-3]),
    ratio=finite_floats(1.0, 40.0),
    controller=st.sampled_from(CONTROLLERS),
)
def test_duration_that_is_not_a_multiple_of_dt(steps, dt, ratio, controller):
    """round(duration/dt) steps are taken: the run ends within dt/2 of the duration."""
    s = af.paper_scenario(1)
    s.dt = dt
    s.duration = ratio * dt
    s.record_every = 3
    result = run_or_refuse(s, controller)
    assert result is not None
    if result.finished:
        assert abs(result.t[-1] - s.duration) <= 0.5 * dt * (1 + 1e-9)


@given(
    scenario=valid_scenarios(),
    controller=st.sampled_from(CONTROLLERS),
    chunks=st.lists(st.integers(-1, 60), min_size=1, max_size=6),
)
def test_closed_loop_in_chunks_equals_simulate(scenario, controller, chunks):
    """Stepping a ClosedLoop in arbitrary chunks gives the same recordings as one simulate()."""
    try:
        loop = af.ClosedLoop(scenario, controller)
    except (ValueError, TypeError):
        event("refused")
        return
    for n in chunks:
        status = loop.run(n)
        if status != af.Status.running:
            break
    loop.run()
    assert loop.status.status in FINAL
    assert loop.run(5) == loop.status.status  # a finished loop stays finished
    chunked = af.Result.from_loop(loop)
    whole = af.simulate(scenario, controller)
    assert chunked.status_name == whole.status_name
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(chunked, name), getattr(whole, name), err_msg=name)


@given(trajectory=trajectories(table_only=True), t=finite_floats(-5.0, 20.0))
def test_table_trajectories_are_finite_and_pass_through_their_samples(trajectory, t):
    d = trajectory.evaluate(t)
    for part in (d.pose, d.velocity, d.acceleration):
        assert np.all(np.isfinite(part))
    times, poses = np.asarray(trajectory.times), np.asarray(trajectory.poses)
    for k in range(len(times)):
        np.testing.assert_allclose(
            trajectory.evaluate(times[k]).pose, poses[k], rtol=1e-9, atol=1e-9
        )


# --------------------------------------------------------------------------- invalid values

# (path, kind, size): kind "finite" (any finite value), "nonneg" (>= 0), "pos" (> 0);
# size () for a scalar, (n,) or (n, m) for arrays.
FIELDS = [
    ("vehicle.inertia", "spd", (6, 6)),
    ("vehicle.linear_damping", "psd", (6, 6)),
    ("vehicle.quadratic_drag", "nonneg", (6,)),
    ("vehicle.weight", "nonneg", ()),
    ("vehicle.buoyancy", "nonneg", ()),
    ("vehicle.center_of_gravity", "finite", (3,)),
    ("vehicle.center_of_buoyancy", "finite", (3,)),
    ("vehicle.tau_max", "pos", (6,)),
    ("vehicle.saturation_ratio", "pos", ()),
    ("environment.disturbance_amplitude", "finite", (6,)),
    ("environment.disturbance_frequency", "nonneg", (6,)),
    ("environment.disturbance_phase", "finite", (6,)),
    ("environment.current_mean", "finite", (3,)),
    ("environment.current_std", "nonneg", (3,)),
    ("environment.current_time_constant", "pos", ()),
    ("environment.measurement_noise_std", "nonneg", (6,)),
    ("gains.funnel.eta_0", "finite", (6,)),
    ("gains.funnel.eta_inf", "pos", (6,)),
    ("gains.funnel.a", "pos", (6,)),
    ("gains.funnel.alpha", "pos", (6,)),
    ("gains.funnel.beta", "pos", (6,)),
    ("gains.observer.k_o", "pos", ()),
    ("gains.observer.lambda_1", "pos", ()),
    ("gains.actor.gamma_w", "nonneg", ()),
    ("gains.actor.delta_w", "nonneg", ()),
    ("gains.actor.gamma_v", "nonneg", ()),
    ("gains.actor.delta_v", "nonneg", ()),
    ("gains.critic.sigma_upper", "pos", ()),
    ("gains.critic.sigma_lower", "pos", ()),
    ("gains.critic.critic_means", "finite", (6,)),
    ("gains.critic.gamma_f", "nonneg", ()),
    ("gains.critic.delta_f", "nonneg", ()),
    ("gains.nfrlc.lambda_epsilon", "pos", (6,)),
    ("gains.nfrlc.k_p", "pos", (6,)),
    ("gains.nfrlc.k_robust", "nonneg", (4,)),
    ("gains.nfrlc.c_r", "pos", (6,)),
    ("gains.nfrlc.q_gain", "pos", (6,)),
    ("gains.nfrlc.theta", "nonneg", (6,)),
    ("gains.nfrlc.p0", "finite", (6,)),
    ("gains.pd.pd_kp", "nonneg", (6,)),
    ("gains.pd.pd_kd", "nonneg", (6,)),
    ("trajectory.radius", "finite", ()),
    ("trajectory.angular_rate", "finite", ()),
    ("trajectory.center", "finite", (3,)),
    ("trajectory.climb_rate", "finite", ()),
    ("trajectory.yaw_rate", "finite", ()),
    ("trajectory.yaw_0", "finite", ()),
    ("trajectory.roll", "finite", ()),
    ("trajectory.pitch", "finite", ()),
    ("q0", "finite", (6,)),
    ("nu0", "finite", (6,)),
    ("duration", "pos", ()),
    ("dt", "pos", ()),
    ("monitors.max_weight_norm", "pos", ()),
    ("monitors.max_observer_rate", "pos", ()),
]
INF_ALLOWED = {"monitors.max_weight_norm", "monitors.max_observer_rate"}


def _owner(scenario, path):
    parts = path.split(".")
    target = scenario
    for part in parts[:-1]:
        target = getattr(target, part)
    return target, parts[-1]


def _short_scenario():
    s = af.paper_scenario(1)
    s.duration = 0.02
    s.record_every = 2
    return s


BAD_NUMBERS = st.sampled_from([math.nan, math.inf, -math.inf])


@st.composite
def invalid_assignments(draw):
    """(path, value, index, why): a value that makes the scenario invalid."""
    path, kind, shape = draw(st.sampled_from(FIELDS))
    how = draw(st.sampled_from(["nonfinite", "sign", "shape", "type"]))
    if how == "sign" and kind in ("finite",):
        how = "nonfinite"
    if how == "nonfinite" and path in INF_ALLOWED:
        value = math.nan
    elif how == "nonfinite":
        value = draw(BAD_NUMBERS)
    elif how == "sign":
        if kind in ("pos", "spd"):
            value = draw(st.one_of(st.just(0.0), st.just(-0.0), finite_floats(-1e300, -1e-300)))
        elif kind == "psd":
            # D + D^T may be negative by round-off (1e-12 relative): a clearly negative entry
            value = draw(finite_floats(-1e300, -1e-6))
        else:
            value = draw(finite_floats(-1e300, -1e-300))
    if how in ("nonfinite", "sign"):
        if shape == ():
            return path, value, None, how
        if kind in ("spd", "psd"):
            if how == "sign":
                # a negative eigenvalue: symmetric, so that the symmetry check passes
                k = draw(st.integers(0, 5))
                return path, value, (k, k), how
            i, j = draw(st.integers(0, 5)), draw(st.integers(0, 5))
            return path, value, (i, j), how
        return path, value, draw(st.integers(0, shape[0] - 1)), how
    if how == "shape":
        if shape == ():
            bad = draw(st.sampled_from([[1.0, 2.0], [], np.ones((2, 2)), np.zeros(1)]))
        else:
            accepted = {shape, (shape[0], 1)} if len(shape) == 1 else {shape}
            dims = draw(
                st.lists(st.integers(0, 7), min_size=1, max_size=3).filter(
                    lambda d: tuple(d) not in accepted
                )
            )
            bad = np.zeros(dims)
        return path, bad, None, how
    bad = draw(
        st.sampled_from(["abc", None, {"a": 1}, object(), b"\x00", ["x"] * 6, [[1.0, 2.0]] * 6])
    )
    return path, bad, None, how


@given(case=invalid_assignments(), controller=st.sampled_from(CONTROLLERS))
def test_invalid_values_are_refused(case, controller):
    path, value, index, how = case
    s = _short_scenario()
    target, name = _owner(s, path)
    try:
        if index is None:
            setattr(target, name, value)
        else:
            array = np.array(getattr(target, name), dtype=float)
            array[index] = value
            if isinstance(index, tuple) and how == "sign":
                pass  # diagonal entry, still symmetric
            setattr(target, name, array)
    except (ValueError, TypeError) as error:
        event(f"refused at assignment ({how})")
        if isinstance(error, ValueError):
            assert names_field(str(error), name), str(error)
        return
    with pytest.raises((ValueError, TypeError)) as info:
        af.simulate(s, controller)
    event(f"refused by validate ({how})")
    message = str(info.value)
    assert (
        names_field(message, name)
        or (name == "dt" and names_field(message, "duration"))
        or (name == "eta_inf" and names_field(message, "eta_0"))
    ), message


@given(
    data=st.data(),
    controller=st.sampled_from(CONTROLLERS),
)
def test_invalid_tables_are_refused(data, controller):
    n = data.draw(st.integers(0, 6))
    times = data.draw(
        st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=n, max_size=n)
    )
    rows = data.draw(st.integers(0, 7))
    cols = data.draw(st.sampled_from([6, 6, 5, 7]))
    poses = data.draw(
        st.lists(st.floats(-1e3, 1e3) | BAD_NUMBERS, min_size=rows * cols, max_size=rows * cols)
    )
    poses = np.array(poses, dtype=float).reshape(rows, cols)
    valid = (
        n >= 2
        and rows == n
        and cols == 6
        and all(math.isfinite(x) for x in times)
        and all(b > a for a, b in zip(times, times[1:]))
        and np.all(np.isfinite(poses))
    )
    try:
        table = af.TableTrajectory(times, poses)
    except ValueError as error:
        assert not valid, error
        event("table refused")
        return
    assert valid
    s = _short_scenario()
    s.trajectory = table
    event("table accepted")
    run_or_refuse(s, controller)


@given(
    w=st.lists(st.integers(-(2**31), 2**31 - 1), max_size=4),
    v=st.lists(st.integers(-(2**31), 2**31 - 1), max_size=4),
    every=st.integers(-(2**31), 2**31 - 1),
    record_every=st.integers(-(2**31), 2**31 - 1),
)
def test_recording_options(w, v, every, record_every):
    s = _short_scenario()
    s.weights.w_entries, s.weights.v_entries, s.weights.every = w, v, every
    s.record_every = record_every
    valid = (
        all(0 <= k < 42 for k in w)
        and all(0 <= k < 474 for k in v)
        and every >= 1
        and record_every >= 1
    )
    if not valid:
        with pytest.raises(ValueError):
            af.simulate(s, "pd")
        return
    check_result(af.simulate(s, "pd"), s, "pd")


NOT_AN_INT = st.one_of(
    st.floats(), st.text(max_size=3), st.none(), st.lists(st.integers(), max_size=2)
)


@given(
    int32=st.one_of(st.integers(2**31, 2**80), st.integers(-(2**80), -(2**31) - 1), NOT_AN_INT),
    uint64=st.one_of(st.integers(2**64, 2**80), st.integers(-(2**80), -1), NOT_AN_INT),
)
def test_out_of_range_integers_are_type_errors(int32, uint64):
    s = _short_scenario()
    for target, name in ((s, "record_every"), (s.weights, "every")):
        with pytest.raises((TypeError, ValueError)):
            setattr(target, name, int32)
    with pytest.raises((TypeError, ValueError)):
        s.environment.seed = uint64


# ---------------------------------------------------------------------- extreme magnitudes

HUGE = st.sampled_from([1e300, 1e308, -1e308, 1e-300, 5e-324, 1e150])


@st.composite
def extreme_scenarios(draw):
    """A short paper scenario with one or a few fields set to a huge or tiny (finite) value."""
    s = af.paper_scenario(1)
    s.duration = 0.05
    s.record_every = 1
    for _ in range(draw(st.integers(1, 3))):
        path, kind, shape = draw(st.sampled_from(FIELDS))
        if kind in ("spd", "psd") or path in ("dt", "duration"):
            continue
        value = abs(draw(HUGE)) if kind in ("pos", "nonneg") else draw(HUGE)
        target, name = _owner(s, path)
        if shape == ():
            setattr(target, name, value)
        else:
            array = np.array(getattr(target, name), dtype=float)
            array[draw(st.integers(0, shape[0] - 1))] = value
            setattr(target, name, array)
    return s


def _status_or_error(scenario, controller):
    try:
        result = af.simulate(scenario, controller)
    except (ValueError, TypeError):
        event("refused")
        return None
    assert result.status.status in FINAL
    event(f"{result.status_name}")
    return result


@given(scenario=extreme_scenarios(), controller=st.sampled_from(CONTROLLERS))
def test_extreme_values_give_a_status_or_an_error(scenario, controller):
    """Huge or tiny finite parameters: a status or ValueError, never a crash or a hang."""
    _status_or_error(scenario, controller)


def _huge_gain_scenario():
    s = af.paper_scenario(1)
    s.duration = 0.05
    s.gains.nfrlc.k_p[:] = 1e308
    return s


def _overflowing_funnel_scenario():
    s = af.paper_scenario(1)
    s.duration = 0.05
    s.gains.funnel.eta_0[:] = 1e300
    s.gains.funnel.alpha[:] = 1e10
    s.gains.funnel.beta[:] = 1e10
    return s


def _close_table_scenario():
    s = af.paper_scenario(1)
    s.duration = 0.05
    s.trajectory = af.TableTrajectory([0.0, 1e-300], np.vstack([s.q0, np.asarray(s.q0) + 1.0]))
    return s


@example(scenario=_huge_gain_scenario(), controller="nfrlc")
@example(scenario=_huge_gain_scenario(), controller="pd")
@example(scenario=_overflowing_funnel_scenario(), controller="pd")
@example(scenario=_overflowing_funnel_scenario(), controller="nppofc")
@example(scenario=_close_table_scenario(), controller="nfrlc")
@given(scenario=extreme_scenarios(), controller=st.sampled_from(CONTROLLERS))
def test_extreme_values_keep_recordings_finite(scenario, controller):
    """Even a run that overflows keeps only finite samples (it ends 'diverged' first)."""
    result = _status_or_error(scenario, controller)
    if result is not None:
        for name in ARRAYS:
            assert np.all(np.isfinite(getattr(result, name))), (name, result.status.message)


@pytest.mark.parametrize("controller", ["nfrlc", "ppc_mnn"])
def test_nonfinite_stage_is_diverged_not_a_breach(controller):
    """A stage state that overflowed (k_p = 1e308) ends the run as diverged, not as a breach."""
    result = af.simulate(_huge_gain_scenario(), controller)
    assert math.isfinite(result.status.value), result.status
    assert result.status.status == af.Status.diverged, result.status


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_overflowing_funnel_is_refused_naming_the_field(controller):
    with pytest.raises(ValueError, match="eta_0|alpha|beta"):
        af.simulate(_overflowing_funnel_scenario(), controller)


# ----------------------------------------------------------------------------- round trips


def _assert_same_dict(a, b):
    assert a.keys() == b.keys()
    for key in a:
        if isinstance(a[key], dict):
            _assert_same_dict(a[key], b[key])
        else:
            assert type(a[key]) is type(b[key]) and a[key] == b[key], (key, a[key], b[key])


@given(scenario=valid_scenarios())
def test_dict_and_toml_round_trips_are_exact(scenario):
    assume_valid = True
    try:
        scenario.validate()
    except ValueError:
        assume_valid = False
    assume(assume_valid)
    d = scenario.to_dict()
    again = af.Scenario.from_dict(d)
    _assert_same_dict(again.to_dict(), d)
    assert_same_scenario(again, scenario)  # bound attributes: sees a field the lists drop
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "s.toml")
        scenario.to_toml(path)
        loaded = af.Scenario.from_toml(path)
        _assert_same_dict(loaded.to_dict(), d)
        assert_same_scenario(loaded, scenario)
        loaded_again = af.load_scenario(path)
        _assert_same_dict(loaded_again.to_dict(), d)
        assert_same_scenario(loaded_again, scenario)
        assert sorted(os.listdir(tmp)) == ["s.toml"]  # no temp file left behind


# ------------------------------------------------------------------ loaders on random input

KEYS = [
    "format_version",
    "q0",
    "nu0",
    "duration",
    "dt",
    "record_every",
    "vehicle",
    "environment",
    "trajectory",
    "gains",
    "weights",
    "monitors",
    "kind",
    "times",
    "poses",
    "funnel",
    "observer",
    "eta_0",
    "k_o",
    "inertia",
    "seed",
    "enabled",
    "w_entries",
    "helix",
    "table",
    "radius",
]
SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(),
    st.floats(),
    st.text(max_size=8),
    st.binary(max_size=8),
    st.sampled_from(["helix", "table", "constant", "sinusoid", 1, 1.0]),
)


def _containers(children):
    return st.one_of(
        st.lists(children, max_size=7),
        st.dictionaries(st.sampled_from(KEYS) | st.text(max_size=5), children, max_size=5),
    )


NESTED = st.recursive(SCALARS, _containers, max_leaves=40)


@st.composite
def mutated_scenario_dicts(draw):
    """A valid scenario dict with random subtrees replaced, deleted or added."""
    d = af.paper_scenario(draw(st.sampled_from([1, 2]))).to_dict()
    for _ in range(draw(st.integers(1, 4))):
        node = d
        while isinstance(node, dict) and node and draw(st.booleans()):
            key = draw(st.sampled_from(sorted(node, key=str)))
            if isinstance(node[key], dict):
                node = node[key]
            else:
                break
        if not isinstance(node, dict):
            continue
        action = draw(st.sampled_from(["replace", "delete", "add"]))
        if action == "add" or not node:
            node[draw(st.sampled_from(KEYS) | st.text(max_size=4))] = draw(NESTED)
        elif action == "delete":
            del node[draw(st.sampled_from(sorted(node, key=str)))]
        else:
            node[draw(st.sampled_from(sorted(node, key=str)))] = draw(NESTED)
    return d


def _from_dict(data):
    try:
        s = af.Scenario.from_dict(data)
    except (ValueError, TypeError) as error:
        event(f"from_dict refused ({type(error).__name__})")
        return None
    event("from_dict accepted")
    assert isinstance(s, af.Scenario)
    s.validate()
    return s


@given(data=NESTED)
def test_from_dict_on_random_nested_data(data):
    _from_dict(data)


@given(data=mutated_scenario_dicts(), controller=st.sampled_from(CONTROLLERS))
def test_from_dict_on_mutated_scenarios(data, controller):
    s = _from_dict(data)
    if s is not None:
        s.duration = min(s.duration, 0.05)
        try:
            s.dt = min(s.dt, 0.01)
            loop = af.ClosedLoop(s, controller)
        except ValueError:
            return
        loop.run(20)
        assert loop.status.status in (*FINAL, af.Status.running)
        assert np.all(np.isfinite(loop.state)) or loop.status.status == af.Status.diverged


def _load_bytes(payload: bytes):
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "s.toml")
        with open(path, "wb") as handle:
            handle.write(payload)
        try:
            s = af.load_scenario(path)
        except (ValueError, TypeError) as error:
            event(f"load refused ({type(error).__name__})")
            return None
        event("load accepted")
        return s


@given(payload=st.binary(max_size=300))
def test_load_scenario_on_random_bytes(payload):
    _load_bytes(payload)


@given(text=st.text(max_size=300))
def test_load_scenario_on_random_text(text):
    _load_bytes(text.encode("utf-8", "surrogatepass"))


@st.composite
def mutated_toml(draw):
    """The TOML text of a valid scenario with random lines dropped, duplicated or cut short."""
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "s.toml")
        af.paper_scenario(1).to_toml(path)
        with open(path, "rb") as handle:
            lines = handle.read().split(b"\n")
    for _ in range(draw(st.integers(1, 5))):
        if not lines:
            break
        k = draw(st.integers(0, len(lines) - 1))
        action = draw(st.sampled_from(["drop", "dup", "cut", "flip", "insert"]))
        if action == "drop":
            del lines[k]
        elif action == "dup":
            lines.insert(k, lines[k])
        elif action == "cut":
            lines[k] = lines[k][: draw(st.integers(0, max(0, len(lines[k]) - 1)))]
        elif action == "flip" and lines[k]:
            i = draw(st.integers(0, len(lines[k]) - 1))
            lines[k] = lines[k][:i] + bytes([draw(st.integers(0, 255))]) + lines[k][i + 1 :]
        else:
            lines.insert(
                k,
                draw(
                    st.sampled_from(
                        [
                            b"duration = nan",
                            b"dt = -1",
                            b"[vehicle]",
                            b"q0 = []",
                            b"seed = -5",
                            b"x = 1",
                            b"record_every = 0",
                        ]
                    )
                ),
            )
    return b"\n".join(lines)


@given(payload=mutated_toml())
def test_load_scenario_on_mutated_toml(payload):
    s = _load_bytes(payload)
    if s is not None:
        s.validate()


# ------------------------------------------------------------------------ resource bounds

_MEMORY_PROBE = """
import resource, sys
resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))  # 3 GiB: fail fast, never swap
import auvfunnel as af
s = af.paper_scenario(1)
s.duration = float(sys.argv[1])  # duration/dt <= 1e9 steps
try:
    af.ClosedLoop(s, "pd")
except ValueError as error:
    print("REFUSED", error)
    sys.exit(0)
except MemoryError:
    print("MEMORYERROR")
    sys.exit(2)
print("CONSTRUCTED")
"""


def test_huge_valid_duration_is_refused_not_out_of_memory():
    """The recorder preallocates the run: a 1e6 s run (1e9 steps, ~110 GiB of samples) must be
    refused with a ValueError naming the field, never raise MemoryError or get OOM-killed."""
    import subprocess
    import sys

    env = dict(os.environ, PYTHONPATH=os.path.dirname(os.path.dirname(af.__file__)))
    done = subprocess.run(
        [sys.executable, "-c", _MEMORY_PROBE, "1e6"],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert "REFUSED" in done.stdout, done.stdout + done.stderr[-2000:]
    assert "record_every" in done.stdout or "duration" in done.stdout
