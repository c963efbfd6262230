"""The batched closed loop (cpp/src/simulation/batch.cpp): several cases in the lanes of the vector units
give, case by case, exactly the numbers of the same case run alone."""

from __future__ import annotations

import numpy as np
import pytest

import auvfunnel as af
from auvfunnel import _core
from auvfunnel.simulation import SIGNALS
from auvfunnel.sweep import Uncertainty, perturb, sweep

KINDS = ("nfrlc", "ppc_mnn", "nppofc", "pd")
TARGETS = (_core.SimdTarget.portable, _core.SimdTarget.avx2, _core.SimdTarget.avx512)
# (each falls back where the CPU lacks it)


def mixed_cases(kind: str, duration: float = 4.0) -> list[af.Scenario]:
    """Nine cases with different values everywhere, one breaching early, one diverging."""
    cases = []
    for i in range(9):
        s = af.paper_scenario(1 + i % 2)
        s.duration = duration
        s.record_every = 2  # (recording intervals must agree within a batch)
        s.weights.enabled = True
        s.weights.every = 5
        s = perturb(
            s, Uncertainty(inertia=0.2, linear_damping=0.2, random_disturbance_phase=True), i
        )
        s.gains.nfrlc.k_p = s.gains.nfrlc.k_p * (1.0 + 0.1 * i)
        s.gains.funnel.a = s.gains.funnel.a * (1.0 + 0.05 * i)
        s.gains.observer.k_o = 10.0 * (1.0 + 0.02 * i)
        s.q0 = s.q0 + 0.01 * i
        s.trajectory.radius = 5.0 + 0.3 * i
        cases.append(s)
    # an early breach of the enforced funnel (a funnel that closes in a second on the transient)
    cases[3].gains.funnel.a = np.full(6, 3.0)
    cases[3].gains.funnel.eta_inf = np.full(6, 1e-3)
    # a divergence: the weight monitor trips early (the PD has no weights: its observer monitor)
    cases[6].monitors.max_weight_norm = 0.05
    cases[6].monitors.max_observer_rate = 1e-4
    return cases


def assert_same_run(a: _core.ClosedLoop, b: _core.ClosedLoop) -> None:
    assert a.status.status == b.status.status
    assert a.status.time == b.status.time
    assert a.status.axis == b.status.axis
    assert a.status.message == b.status.message
    assert np.array_equal(np.asarray(a.state), np.asarray(b.state))
    assert np.array_equal(np.asarray(a.tau_previous), np.asarray(b.tau_previous))
    assert np.array_equal(np.asarray(a.min_margin), np.asarray(b.min_margin))
    assert a.first_breach_time == b.first_breach_time
    assert a.step_index == b.step_index and a.time == b.time
    sa, sb = a.signals(copy=True), b.signals(copy=True)
    assert sa.keys() == sb.keys()
    for name in sa:
        assert np.array_equal(sa[name], sb[name]), name
    wa, wb = a.weights(copy=True), b.weights(copy=True)
    for name in wa:
        assert np.array_equal(wa[name], wb[name]), name


def single_runs(scenarios, kind):
    loops = [_core.ClosedLoop(s, kind) for s in scenarios]
    for loop in loops:
        loop.run()
    return loops


@pytest.mark.parametrize("kind", KINDS)
def test_batched_equals_single_bit_for_bit(kind):
    scenarios = mixed_cases(kind)
    alone = single_runs(scenarios, kind)
    batched = [_core.ClosedLoop(s, kind) for s in scenarios]
    settings = _core.BatchSettings()
    settings.threads = 1
    _core.run_batch(batched, settings)  # 9 cases: a full batch and a padded remainder
    statuses = {loop.status.status.name for loop in batched}
    if kind in ("nfrlc", "ppc_mnn"):
        assert batched[3].status.status == _core.Status.funnel_breach
        assert batched[3].status.time < 4.0
    assert batched[6].status.status == _core.Status.diverged
    assert "finished" in statuses
    for a, b in zip(alone, batched):
        assert_same_run(a, b)


@pytest.mark.parametrize("target", TARGETS)
def test_every_target_gives_the_same_bits(target):
    scenarios = mixed_cases("nfrlc", duration=2.0)[:8]
    alone = single_runs(scenarios, "nfrlc")
    loops = [_core.ClosedLoop(s, "nfrlc") for s in scenarios]
    width = _core.ClosedLoopBatch(loops[:1], target).lanes
    assert width in (4, 8)
    for i in range(0, len(loops), width):
        _core.ClosedLoopBatch(loops[i : i + width], target).run()
    for a, b in zip(alone, loops):
        assert_same_run(a, b)


def test_noise_and_current_in_lanes():
    scenarios = []
    for i in range(5):
        s = af.paper_scenario(1)
        s.duration = 3.0
        s.environment.measurement_noise_std = np.full(6, 1e-3)
        s.environment.current_mean = np.array([0.1, 0.0, 0.0])
        s.environment.current_std = np.array([0.05, 0.05, 0.02])
        s.environment.seed = 100 + i
        scenarios.append(s)
    results = af.simulate_batch(scenarios, "nfrlc", workers=1)
    for scenario, batched in zip(scenarios, results):
        alone = af.simulate(scenario, "nfrlc")
        for name in SIGNALS:
            assert np.array_equal(getattr(alone, name), getattr(batched, name)), name
        assert batched.status_name == alone.status_name == "finished"


class HeldPD(af.Controller):
    def reset(self, scenario):
        pass

    def update(self, t, m):
        return -200.0 * (np.asarray(m.q) - np.asarray(m.desired.pose))


def test_cases_that_cannot_batch_run_alone_with_their_own_numbers():
    digital = af.paper_scenario(1)
    digital.duration = 2.0
    digital.control_period = 0.05
    thrusters = af.vehicle_scenario("bluerov2_heavy")
    thrusters.duration = 2.0
    plain = af.paper_scenario(1)
    plain.duration = 2.0
    assert "digital" in _core.batch_refusal(_core.ClosedLoop(digital, "nfrlc"))
    assert "thrusters" in _core.batch_refusal(_core.ClosedLoop(thrusters, "pd"))
    assert "user controller" in _core.batch_refusal(_core.ClosedLoop(plain, HeldPD()))
    assert _core.batch_refusal(_core.ClosedLoop(plain, "nfrlc")) == ""
    scenarios = [digital, thrusters, plain, plain]
    controllers = ["nfrlc", "pd", HeldPD(), "nfrlc"]
    results = af.simulate_batch(scenarios, controllers)
    for scenario, controller, batched in zip(scenarios, controllers, results):
        alone = af.simulate(scenario, controller)
        for name in SIGNALS:
            assert np.array_equal(getattr(alone, name), getattr(batched, name)), name


def test_incompatible_cases_are_grouped_apart():
    a = af.paper_scenario(1)
    a.duration = 2.0
    b = af.paper_scenario(1)
    b.duration = 1.0  # another number of steps
    c = af.paper_scenario(1)
    c.duration = 2.0
    c.gains.nfrlc.h_term = False  # another law switch
    loops = [_core.ClosedLoop(s, "nfrlc") for s in (a, b, c)]
    assert not _core.batch_compatible(loops[0], loops[1])
    assert not _core.batch_compatible(loops[0], loops[2])
    results = af.simulate_batch([a, b, c, a], "nfrlc")
    for scenario, batched in zip([a, b, c, a], results):
        alone = af.simulate(scenario, "nfrlc")
        assert np.array_equal(alone.e, batched.e)
        assert np.array_equal(alone.tau, batched.tau)


def test_sweep_rows_identical_with_and_without_batching():
    base = af.paper_scenario(1)
    base.duration = 2.0
    kwargs = dict(
        grid={"gains.nfrlc.k_p": [6.0, 8.0]},
        samples=5,
        seed=7,
        controllers=("nfrlc", "pd"),
        uncertainty=Uncertainty(inertia=0.2, linear_damping=0.2, random_disturbance_phase=True),
        progress=False,
        traces=50,
    )
    batched = sweep(base, **kwargs)
    alone = sweep(base, batch=False, **kwargs)
    assert batched.attrs["batch"] and not alone.attrs["batch"]
    columns = [c for c in batched.columns if c not in ("wall_time", "trace")]
    assert batched[columns].equals(alone[columns])
    for x, y in zip(batched["trace"], alone["trace"]):
        for name in x:
            assert np.array_equal(x[name], y[name])


def test_misuse_is_refused_with_a_message():
    s = af.paper_scenario(1)
    s.duration = 1.0
    loop = _core.ClosedLoop(s, "nfrlc")
    with pytest.raises(ValueError, match="must hold 1 to"):
        _core.ClosedLoopBatch([])
    with pytest.raises(ValueError, match="same loop"):
        _core.ClosedLoopBatch([loop, loop])
    with pytest.raises(ValueError, match="same loop"):
        _core.run_batch([loop, loop])
    other = af.paper_scenario(1)
    other.duration = 0.5
    with pytest.raises(ValueError, match="not batch_compatible"):
        _core.ClosedLoopBatch([loop, _core.ClosedLoop(other, "nfrlc")])
    stepped = _core.ClosedLoop(s, "nfrlc")
    stepped.step()
    with pytest.raises(ValueError, match="already stepped"):
        _core.ClosedLoopBatch([stepped])
    settings = _core.BatchSettings()
    with pytest.raises(ValueError, match="target"), pytest.warns(DeprecationWarning):
        settings.target = 5
    with pytest.raises(ValueError, match="target"):
        settings.target = "sse9"
    settings.target = "automatic"
    settings.threads = -2
    with pytest.raises(ValueError, match="threads"):
        _core.run_batch([loop], settings)
    with pytest.raises(ValueError, match="one entry per scenario"):
        af.simulate_batch([s, s], ["nfrlc"])
    with pytest.raises(TypeError, match="scenarios\\[1\\]"):
        af.simulate_batch([s, "nope"])
    bad = af.paper_scenario(1)
    bad.dt = -1.0
    with pytest.raises(ValueError, match="scenarios\\[0\\]: dt"):
        af.simulate_batch([bad])


def test_lane_width_and_target_are_reported():
    assert _core.batch_lane_width() in (4, 8)
    assert _core.batch_simd_target() in ("avx512", "avx2", "portable")
    assert (_core.batch_lane_width() == 8) == (_core.batch_simd_target() == "avx512")


def external_cases() -> list[af.Scenario]:
    """Nine externally driven digital loops (the Gymnasium env's), values differing everywhere:
    noise, current, a measurement delay, the velocity measured; one heads for theta = 90 deg."""
    cases = []
    for i in range(9):
        s = af.paper_scenario(1 + i % 2)
        s = perturb(
            s, Uncertainty(inertia=0.2, linear_damping=0.2, random_disturbance_phase=True), i
        )
        s.duration = 3.0
        s.control_period = 0.05
        s.measurement_delay = 0.003 * (i % 3)
        s.measure_velocity = i % 2 == 0
        s.record_every = 200  # a recorded sample every fourth period (those run alone)
        s.weights.enabled = False
        s.environment.current_std = np.array([0.1, 0.1, 0.05])
        s.environment.measurement_noise_std = np.full(6, 1e-3)
        s.environment.seed = 100 + i
        s.q0 = s.q0 + 0.01 * i
        s.trajectory.radius = 5.0 + 0.3 * i
        cases.append(s)
    cases[4].q0 = np.array([10.0, 10.0, 10.0, 0.0, 1.5, 0.0])  # pitched up: singular soon
    cases[2].gains.funnel.a = np.full(6, 3.0)  # a funnel that closes: noted breaches (not enforced)
    cases[2].gains.funnel.eta_inf = np.full(6, 1e-3)
    cases[4].nu0 = np.array([0.0, 0.0, 0.0, 0.0, 0.6, 0.0])  # theta = 90 deg in the third period
    cases[4].gains.funnel.eta_0 = cases[4].gains.funnel.eta_0 * 3.0
    return cases


@pytest.mark.parametrize("target", TARGETS)
def test_apply_batch_equals_apply_bit_for_bit(target):
    scenarios = external_cases()
    alone = [_core.ClosedLoop(s, _core.ExternalController("a")) for s in scenarios]
    lanes = [_core.ClosedLoop(s, _core.ExternalController("a")) for s in scenarios]
    for loop in alone + lanes:
        loop.start_external()
    rng = np.random.default_rng(7)
    for i in (0, 3, 6):  # step indices differ between lanes
        tau = rng.uniform(-50, 50, 6)
        alone[i].apply(tau)
        lanes[i].apply(tau)
    batched = 0
    width = 8 if target == 2 and _core.batch_lane_width() == 8 else 4
    for _ in range(80):  # past the end: every loop finishes or fails
        commands = rng.uniform(-80, 80, (9, 6))
        commands[4] = [0, 0, 0, 0, 400.0, 0]  # pitch up
        ready = [i for i, l in enumerate(lanes) if _core.apply_batch_ready(l)]
        group = ready[:width]
        if group:
            statuses = _core.apply_batch([lanes[i] for i in group], commands[group], target)
            batched += len(group)
        for i, loop in enumerate(alone):
            if loop.status.status != _core.Status.running:
                continue
            status = loop.apply(commands[i])
            if i in group:
                assert statuses[group.index(i)] == status
            elif lanes[i].status.status == _core.Status.running:
                lanes[i].apply(commands[i])
    assert batched > 200
    assert {l.status.status.name for l in lanes} == {"finished", "singular_attitude"}
    assert lanes[2].first_breach_time > 0.05  # after the first (recorded, lone) period
    for a, b in zip(alone, lanes):
        assert_same_run(a, b)
        assert np.array_equal(np.asarray(a.measurement.q), np.asarray(b.measurement.q))


def test_apply_batch_refuses_loops_it_cannot_run():
    s = af.paper_scenario(1)
    s.control_period = 0.05
    s.record_every = 10**6
    s.weights.enabled = False
    loop = _core.ClosedLoop(s, _core.ExternalController("a"))
    assert not _core.apply_batch_ready(loop)  # not started
    loop.start_external()
    assert not _core.apply_batch_ready(loop)  # the first period records the first sample
    loop.apply(np.zeros(6))
    assert _core.apply_batch_ready(loop)
    other = s.copy()
    other.dt = 5e-4
    other_loop = _core.ClosedLoop(other, _core.ExternalController("a"))
    other_loop.start_external()
    other_loop.apply(np.zeros(6))
    assert not _core.apply_batch_compatible(loop, other_loop)
    with pytest.raises(ValueError, match="not apply_batch_ready or not compatible"):
        _core.apply_batch([loop, other_loop], np.zeros((2, 6)))
    with pytest.raises(ValueError, match="expected shape"):
        _core.apply_batch([loop], np.zeros((2, 6)))
    with pytest.raises(ValueError, match="count"):
        _core.apply_batch([], np.zeros((0, 6)))
    with pytest.raises(ValueError, match="same loop as loops"):
        _core.apply_batch([loop, loop], np.zeros((2, 6)))


def test_loop_pool_takes_a_loop_given_twice_one_period_after_the_other():
    s = af.paper_scenario(1)
    s.control_period = 0.05
    s.record_every = 10**6
    s.weights.enabled = False
    loops = [_core.ClosedLoop(s, _core.ExternalController("a")) for _ in range(5)]
    twins = [_core.ClosedLoop(s, _core.ExternalController("a")) for _ in range(5)]
    for loop in loops + twins:
        loop.start_external()
        loop.apply(np.zeros(6))
    pool = _core.LoopPool(1)
    commands = np.tile(np.linspace(-20, 20, 6), (6, 1)) * np.arange(1, 7)[:, None]
    order = [0, 1, 2, 0, 3, 4]  # loop 0 twice, in one group of lanes
    pool.apply([loops[i] for i in order], commands, np.ones(6, bool))
    for row, i in enumerate(order):
        twins[i].apply(commands[row])
    for a, b in zip(loops, twins):
        assert a.step_index == b.step_index
        assert np.array_equal(np.asarray(a.state), np.asarray(b.state))
