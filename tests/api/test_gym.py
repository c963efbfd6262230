"""auvfunnel.gym: the funnel-tracking env for learning agents (single and native vector)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")  # in the test extra: a missing one fails below

import auvfunnel as af  # noqa: E402
import auvfunnel.gym as ag  # noqa: E402


def test_gymnasium_is_installed_by_the_test_extra():
    assert gymnasium.__version__ >= "1.0"


def short(duration=3.0, **kwargs):
    scenario = af.paper_scenario(1)
    scenario.duration = duration
    for key, value in kwargs.items():
        setattr(scenario, key, value)
    return scenario


def test_make_and_check_env_with_no_warning():
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make(ag.ENV_ID)
    assert isinstance(env.unwrapped, ag.FunnelTrackingEnv)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []
    velocity = gymnasium.make(ag.ENV_ID, scenario=short(measure_velocity=True)).unwrapped
    assert velocity.observation_space.shape == (36,)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(velocity)
    assert [str(w.message) for w in caught] == []


def run_episode(env, seed, policy, limit=None):
    obs, _ = env.reset(seed=seed)
    rows = [obs]
    rewards = []
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        rows.append(obs)
        rewards.append(reward)
        if terminated or truncated or (limit and len(rewards) >= limit):
            return np.array(rows), np.array(rewards), terminated, truncated


def test_seeded_episodes_are_equal_and_seeds_matter():
    randomization = ag.Randomization(initial_pose_fraction=0.5, uncertainty=af.Uncertainty())
    scenario = short(environment=af.paper_scenario(1).environment)
    scenario.environment.measurement_noise_std = np.full(6, 1e-3)
    env = ag.FunnelTrackingEnv(scenario, randomization=randomization)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.3, 0.3, (60, 6))
    policy = iter(list(actions) * 10).__next__
    a = run_episode(env, 7, lambda o: policy())
    policy = iter(list(actions) * 10).__next__
    b = run_episode(env, 7, lambda o: policy())
    policy = iter(list(actions) * 10).__next__
    c = run_episode(env, 8, lambda o: policy())
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.array_equal(a[0][0], c[0][0])  # another initial pose and plant


def test_observation_is_the_error_in_its_funnel_and_bounded():
    env = ag.FunnelTrackingEnv(short())
    obs, _ = env.reset(seed=0)
    m = env.loop.measurement
    e = np.asarray(m.q) - np.asarray(m.q_desired)
    lower, upper = np.asarray(m.eta_lower), np.asarray(m.eta_upper)
    rho = (e - 0.5 * (upper + lower)) / (0.5 * (upper - lower))
    np.testing.assert_allclose(obs[:6], rho, rtol=1e-6)
    np.testing.assert_allclose(obs[6:12], 1.0)  # width over the width at t = 0
    assert env.observation_space.contains(obs)
    for _ in range(20):
        obs, *_ = env.step(np.full(6, 0.2))
        assert env.observation_space.contains(obs)
    np.testing.assert_allclose(obs[24:30], 0.2)  # the previous action


def test_termination_on_a_breach_with_the_penalty_and_truncation_at_the_end():
    env = ag.FunnelTrackingEnv(short(20.0))
    rows, rewards, terminated, truncated = run_episode(
        env, 0, lambda o: np.array([1.0, 0, 0, 0, 0, 0])
    )
    assert terminated and not truncated and len(rewards) < 400
    assert env.loop.first_breach_time >= 0.0
    assert rewards[-1] < -5.0  # breach_penalty 10
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(6))
    tracking = ag.FunnelTrackingEnv(short(2.0))
    law = af.make_controller(af.ControllerKind.nfrlc)
    obs, _ = tracking.reset(seed=0)
    law.reset(tracking.loop.scenario)
    steps = 0
    while True:
        m = tracking.loop.measurement
        action = np.clip(
            np.asarray(law.update(m.t, m)) / 300.0 * np.array([1, 1, 1, 3, 3, 3]), -1, 1
        )
        obs, reward, terminated, truncated, _ = tracking.step(action)
        steps += 1
        if terminated or truncated:
            break
    assert truncated and not terminated and steps == 40  # 2 s at 20 Hz


def test_bad_actions():
    env = ag.FunnelTrackingEnv(short())
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(5))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([0, np.nan, 0, 0, 0, 0]))
    clipped = ag.FunnelTrackingEnv(short())
    clipped.reset(seed=0)
    inside = ag.FunnelTrackingEnv(short())
    inside.reset(seed=0)
    big = clipped.step(np.full(6, 7.0))
    one = inside.step(np.ones(6))
    np.testing.assert_array_equal(big[0], one[0])  # clipped to the box (documented)
    venv = ag.FunnelTrackingVectorEnv(3, short())
    venv.reset(seed=0)
    bad = np.zeros((3, 6))
    bad[2, 1] = np.inf
    with pytest.raises(ValueError, match=r"env 2"):
        venv.step(bad)
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros((2, 6)))


@pytest.mark.parametrize("threads", [1, 2])
def test_vector_env_equals_separate_single_envs(threads):
    n = 5
    scenario = short(4.0)
    venv = gymnasium.make_vec(
        ag.ENV_ID,
        num_envs=n,
        vectorization_mode="vector_entry_point",
        scenario=scenario,
        threads=threads,
    )
    assert isinstance(venv, ag.FunnelTrackingVectorEnv)
    assert venv.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.NEXT_STEP
    singles = [ag.FunnelTrackingEnv(scenario) for _ in range(n)]
    obs, _ = venv.reset(seed=11)
    expected = np.stack([e.reset(seed=11 + i)[0] for i, e in enumerate(singles)])
    np.testing.assert_array_equal(obs, expected)
    rng = np.random.default_rng(1)
    done = np.zeros(n, bool)
    ended = 0
    for _ in range(150):  # 7.5 s: every env ends (breach or 4 s) and is autoreset
        actions = rng.uniform(-1, 1, (n, 6))
        actions[0] = 0.05  # one env tracks gently
        obs, rewards, terminated, truncated, _ = venv.step(actions)
        for i, env in enumerate(singles):
            if done[i]:
                o, r, te, tr = env.reset()[0], 0.0, False, False
            else:
                o, r, te, tr, _ = env.step(actions[i])
            np.testing.assert_array_equal(obs[i], o)
            assert rewards[i] == r and terminated[i] == te and truncated[i] == tr
            done[i] = te or tr
            ended += te or tr
    assert ended >= n


def test_reference_returns_are_reproducible_and_ordered():
    kwargs = dict(scenario=short(10.0))
    first = ag.reference_returns(("nfrlc", "pd"), seeds=(0, 1), **kwargs)
    again = ag.reference_returns(("nfrlc", "pd"), seeds=(0, 1), **kwargs)
    assert first == again
    assert min(first["nfrlc"]) > max(first["pd"])  # the funnel law beats the PD floor


def test_reference_returns_take_the_field_laws_by_name():
    """The field's laws (docs/controllers.md) score through the same action path, by name."""
    kwargs = dict(scenario=short(10.0))
    returns = ag.reference_returns(("lc_ppc", "funnel", "pd"), seeds=(0,), **kwargs)
    assert set(returns) == {"lc_ppc", "funnel", "pd"}
    assert all(np.isfinite(v).all() for v in returns.values())
    assert returns["lc_ppc"][0] > returns["pd"][0] and returns["funnel"][0] > returns["pd"][0]


def test_thruster_free_vehicle_limits_scale_the_action():
    scenario = short()
    scenario.vehicle.tau_max = np.array([100.0, 100.0, 100.0, 10.0, 10.0, 10.0])
    env = ag.FunnelTrackingEnv(scenario)
    env.reset(seed=0)
    env.step(np.full(6, 0.5))
    r = af.Result.from_loop(env.loop)
    np.testing.assert_allclose(r.tau[-1], [50, 50, 50, 5, 5, 5])


def test_same_step_autoreset_resets_within_the_step():
    n = 3
    venv = ag.FunnelTrackingVectorEnv(
        n, short(1.0), autoreset_mode=gymnasium.vector.AutoresetMode.SAME_STEP
    )
    single = ag.FunnelTrackingEnv(short(1.0))
    venv.reset(seed=4)
    first, _ = single.reset(seed=4)
    for _ in range(20):  # 1 s at 20 Hz: every env truncates at step 20
        obs, rewards, terminated, truncated, info = venv.step(np.zeros((n, 6)))
        last, *_ = single.step(np.zeros(6))
    assert truncated.all() and "final_obs" in info and info["_final_obs"].all()
    np.testing.assert_array_equal(info["final_obs"][0], last)
    np.testing.assert_array_equal(obs[0], first)  # the new episode's first observation


def test_loop_pool_reports_a_loop_that_is_not_waiting():
    ready = af.ClosedLoop(short(1.0, control_period=0.05), af.ExternalController())
    ready.start_external()
    fresh = af.ClosedLoop(short(1.0, control_period=0.05), af.ExternalController())  # no start
    pool = af.LoopPool(2)
    with pytest.raises(RuntimeError, match=r"loop 1: .*start_external"):
        pool.apply([ready, fresh], np.zeros((2, 6)), np.array([True, True]))
    assert ready.time == pytest.approx(0.05)  # the other loop still ran its period


def thruster_scenario(name="bluerov2_heavy", duration=3.0):
    scenario = af.vehicle_scenario(name)
    scenario.duration = duration
    return scenario


def test_check_env_on_a_thruster_driven_vehicle():
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make(ag.ENV_ID, scenario=thruster_scenario()).unwrapped
    assert env.action_space.shape == (8,)  # one entry per thruster (action="auto")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    assert [str(w.message) for w in caught] == []
    wrench = ag.FunnelTrackingEnv(thruster_scenario(), action="wrench")
    assert wrench.action_space.shape == (6,)
    with pytest.raises(ValueError, match="needs a vehicle with thrusters"):
        ag.FunnelTrackingEnv(short(), action="thrusters")
    with pytest.raises(ValueError, match="action: expected one of"):
        ag.FunnelTrackingEnv(short(), action="forces")


def test_thruster_actions_scale_to_each_thrusters_limits():
    scenario = thruster_scenario("rexrov2")
    thrusters = scenario.vehicle.thrusters
    for t in thrusters:
        t.max_reverse = -1000.0  # asymmetric: reverse actions scale to 1000 N
    scenario.vehicle.thrusters = thrusters
    env = ag.FunnelTrackingEnv(scenario)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(5))
    env.step(np.array([0.5, -0.25, 0.0, 2.0, 0.0, 0.0]))  # 2.0 is clipped to 1
    r = af.Result.from_loop(env.loop)
    np.testing.assert_allclose(r.thruster_demand[-1], [770.0, -250.0, 0.0, 1540.0, 0.0, 0.0])
    matrix = af.allocation_matrix(scenario.vehicle.thrusters)
    np.testing.assert_allclose(r.tau[-1], matrix @ r.thruster_demand[-1])
    # the observation's previous-action block is that wrench over tau_max
    obs = env.step(np.zeros(6))[0]
    assert obs.shape == (30,)


def test_thruster_vector_env_equals_single_envs():
    n = 3
    scenario = thruster_scenario(duration=2.0)
    venv = ag.FunnelTrackingVectorEnv(n, scenario, threads=2)
    singles = [ag.FunnelTrackingEnv(scenario) for _ in range(n)]
    obs, _ = venv.reset(seed=5)
    np.testing.assert_array_equal(
        obs, np.stack([e.reset(seed=5 + i)[0] for i, e in enumerate(singles)])
    )
    rng = np.random.default_rng(2)
    for _ in range(40):  # 2 s: to the end of the episodes
        actions = rng.uniform(-0.05, 0.05, (n, 8))
        obs, rewards, terminated, truncated, _ = venv.step(actions)
        for i, env in enumerate(singles):
            o, r, te, tr, _ = env.step(actions[i])
            np.testing.assert_array_equal(obs[i], o)
            assert rewards[i] == r and terminated[i] == te and truncated[i] == tr
        if truncated.all():
            break
    assert truncated.all()


def test_recording_is_optional_and_changes_no_observation():
    scenario = short(2.0)
    recorded, bare = ag.FunnelTrackingEnv(scenario), ag.FunnelTrackingEnv(scenario, record=False)
    a, _, _, _ = run_episode(recorded, 3, lambda obs: np.full(6, 0.05))
    b, _, _, _ = run_episode(bare, 3, lambda obs: np.full(6, 0.05))
    np.testing.assert_array_equal(a, b)
    assert len(af.Result.from_loop(recorded.loop).t) == 41  # one sample per env step
    assert len(af.Result.from_loop(bare.loop).t) == 2  # the first and the last


def test_vector_env_lanes_equal_one_env_at_a_time():
    # The native vector env's plants in SIMD lanes (batch=True, the default) against the same
    # envs stepped one at a time (batch=False) and a single env: noise, current, a delay, the
    # velocity measured, perturbed plants and initial poses, episodes ending at different steps.
    n = 11
    scenario = short(3.0, measurement_delay=0.003, measure_velocity=True, record_every=10**6)
    scenario.environment.current_std = np.array([0.1, 0.1, 0.05])
    scenario.environment.measurement_noise_std = np.full(6, 1e-3)
    randomization = ag.Randomization(
        initial_pose_fraction=0.5, uncertainty=af.Uncertainty(inertia=0.1, linear_damping=0.1)
    )
    kwargs = dict(scenario=scenario, randomization=randomization, threads=2)
    lanes = ag.FunnelTrackingVectorEnv(n, batch=True, **kwargs)
    alone = ag.FunnelTrackingVectorEnv(n, batch=False, **kwargs)
    single = ag.FunnelTrackingEnv(scenario, randomization=randomization)
    assert lanes._pool.batch and not alone._pool.batch
    a, _ = lanes.reset(seed=5)
    b, _ = alone.reset(seed=5)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(single.reset(seed=5 + 3)[0], a[3])
    rng = np.random.default_rng(2)
    ends, single_done = 0, False
    for _ in range(120):  # 6 s: every env ends at least once (3 s or a breach), at its own step
        actions = rng.uniform(-1, 1, (n, 6)) * np.linspace(0.02, 1.0, n)[:, None]
        out_a, out_b = lanes.step(actions), alone.step(actions)
        for x, y in zip(out_a[:4], out_b[:4]):
            np.testing.assert_array_equal(x, y)
        if single_done:
            o, single_done = single.reset()[0], False
        else:
            o, r, te, tr, _ = single.step(actions[3])
            assert r == out_a[1][3]
            single_done = te or tr
        np.testing.assert_array_equal(o, out_a[0][3])
        ends += int(out_a[2].sum() + out_a[3].sum())
    assert ends >= n
    for x, y in zip(lanes._loops, alone._loops):
        np.testing.assert_array_equal(np.asarray(x.state), np.asarray(y.state))
        assert x.step_index == y.step_index and x.first_breach_time == y.first_breach_time


# --- the package's import paths, versions, info, rendering and each reward term -------------


def test_import_paths_of_today_work_without_warnings():
    import importlib

    import auvfunnel._gym_plugin as plugin

    today = [
        "ENV_ID",
        "RewardWeights",
        "Randomization",
        "FunnelTrackingEnv",
        "FunnelTrackingVectorEnv",
        "ACTION_MODES",
        "reference_returns",
        "register_envs",
    ]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        importlib.reload(plugin)
        importlib.reload(ag)
        namespace: dict = {}
        exec(f"from auvfunnel.gym import {', '.join(today)}", namespace)
        exec("from auvfunnel._gym_plugin import ENV_ID, register_envs", namespace)
    assert [str(w.message) for w in caught] == []
    # (auvfunnel.gym.policy's names follow today's)
    assert ag.__all__ == today + ["PolicyController", "load_policy", "check_policy"]
    assert ag.FunnelTrackingEnv is ag.envs.FunnelTrackingEnv
    assert ag.reference_returns is ag.baselines.reference_returns
    assert plugin.register_envs is ag.plugin.register_envs and plugin.ENV_ID == ag.ENV_ID


def step_rewards(actions, scenario=None, **kwargs):
    """(observation, reward, terminated) of each step of a fresh env (seed 0)."""
    env = ag.FunnelTrackingEnv(scenario or short(), **kwargs)
    env.reset(seed=0)
    out = []
    for a in actions:
        obs, reward, terminated, truncated, _ = env.step(np.asarray(a, dtype=float))
        out.append((obs, reward, terminated))
        if terminated or truncated:
            break
    return out


ACTIONS = [
    [0.5, -0.25, 0.0, 0.0, 0.0, 0.1],
    [2.0, -0.25, 0.3, 0.0, -0.2, 0.1],  # 2.0 is clipped to 1
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
]


def test_each_reward_term_is_its_documented_formula():
    # tracking * (1 - mean(rho^2)), rho the observation's first 6 entries (float32 as float64)
    only = dict(tracking=0.0, effort=0.0, smoothness=0.0, breach_penalty=0.0)
    rows = step_rewards(ACTIONS, reward=ag.RewardWeights(**{**only, "tracking": 2.0}))
    for obs, reward, _ in rows:
        rho = obs[:6].astype(np.float64)
        assert np.any(np.abs(rho) > 0.1)  # the term is not trivially 2
        assert reward == pytest.approx(2.0 * (1.0 - (rho**2).sum() / 6.0), rel=1e-12, abs=1e-15)
    # effort * mean(a^2), a clipped to the box
    rows = step_rewards(ACTIONS, reward=ag.RewardWeights(**{**only, "effort": 0.3}))
    expected = [
        -0.3 * (0.25 + 0.0625 + 0.01) / 6,
        -0.3 * (1.0 + 0.0625 + 0.09 + 0.04 + 0.01) / 6,
        0.0,
    ]
    assert [r for _, r, _ in rows] == pytest.approx(expected, rel=1e-12)
    # smoothness * mean((a - a_prev)^2), a_prev zeros on the first step
    rows = step_rewards(ACTIONS, reward=ag.RewardWeights(**{**only, "smoothness": 0.4}))
    expected = [
        -0.4 * (0.25 + 0.0625 + 0.01) / 6,
        -0.4 * (0.25 + 0.09 + 0.04) / 6,
        -0.4 * (1.0 + 0.0625 + 0.09 + 0.04 + 0.01) / 6,
    ]
    assert [r for _, r, _ in rows] == pytest.approx(expected, rel=1e-12)
    # breach_penalty on the step that leaves the funnel, 0 before
    push = [[1.0, 0, 0, 0, 0, 0]] * 400
    rows = step_rewards(push, short(20.0), reward=ag.RewardWeights(**{**only, "breach_penalty": 7}))
    assert rows[-1][2] and [r for _, r, _ in rows] == [0.0] * (len(rows) - 1) + [-7.0]
    # the defaults (1, 0.05, 0.05, 10) and the reward as the sum of its terms
    rows = step_rewards(ACTIONS)
    previous = np.zeros(6)
    for (obs, reward, _), a in zip(rows, ACTIONS):
        a = np.clip(a, -1, 1)
        rho = obs[:6].astype(np.float64)
        tracking = 1.0 - (rho**2).sum() / 6.0
        effort = 0.05 * (a**2).sum() / 6.0
        smoothness = 0.05 * ((a - previous) ** 2).sum() / 6.0
        assert reward == pytest.approx(tracking - effort - smoothness, rel=1e-12)
        previous = a


def test_thruster_reward_terms_are_means_over_the_thrusters():
    # effort and smoothness: means over the n = 8 action entries; tracking: over the 6 axes
    a = np.array([0.5, -0.25, 0.0, 0.1, 0.0, 0.0, 0.0, 0.2])
    weights = ag.RewardWeights(tracking=0.5, effort=0.3, smoothness=0.0, breach_penalty=0.0)
    (obs, reward, _), *_ = step_rewards([a], thruster_scenario(), reward=weights)
    rho = obs[:6].astype(np.float64)
    tracking = 0.5 * (1.0 - (rho**2).sum() / 6.0)
    assert np.any(np.abs(rho) > 0.1)
    assert reward == pytest.approx(tracking - 0.3 * (0.25 + 0.0625 + 0.01 + 0.04) / 8, rel=1e-12)


def assert_infos_equal(ours, theirs, where="info"):
    assert sorted(ours) == sorted(theirs), where
    for key, value in theirs.items():
        mine = ours[key]
        if isinstance(value, dict):
            assert_infos_equal(mine, value, f"{where}[{key!r}]")
            continue
        assert mine.shape == value.shape and mine.dtype == value.dtype, (where, key)
        if value.dtype == object:
            for x, y in zip(mine, value):
                assert (x is None) == (y is None), (where, key)
                if y is not None:
                    np.testing.assert_array_equal(x, y)
        else:
            np.testing.assert_array_equal(mine, value, err_msg=f"{where}[{key!r}]")


@pytest.mark.parametrize("mode", ["NEXT_STEP", "SAME_STEP"])
def test_vector_info_is_gymnasiums_over_the_single_envs(mode):
    # the native vector env's info is what gymnasium's SyncVectorEnv makes of N single envs:
    # t and status with their masks, and on SAME_STEP final_obs and final_info
    n, autoreset = 4, getattr(gymnasium.vector.AutoresetMode, mode)
    scenario = short(1.0)
    native = ag.FunnelTrackingVectorEnv(n, scenario, threads=2, autoreset_mode=autoreset)
    sync = gymnasium.vector.SyncVectorEnv(
        [lambda: ag.FunnelTrackingEnv(scenario) for _ in range(n)], autoreset_mode=autoreset
    )
    obs, info = native.reset(seed=3)
    expected_obs, expected = sync.reset(seed=3)
    np.testing.assert_array_equal(obs, expected_obs)
    assert_infos_equal(info, expected)
    assert info["t"].tolist() == [0.0] * n and info["status"].tolist() == ["running"] * n
    rng = np.random.default_rng(5)
    seen, breaches = set(), 0
    for step in range(45):  # 1 s at 20 Hz: every env ends (truncated or a breach) and restarts
        actions = rng.uniform(-1, 1, (n, 6)) * np.array([0.02, 0.3, 1.0, 1.0])[:, None]
        actions[3] = 1.0  # leaves the funnel at 0.5 s
        out, theirs = native.step(actions), sync.step(actions)
        for x, y in zip(out[:4], theirs[:4]):
            np.testing.assert_array_equal(x, y)
        assert_infos_equal(out[4], theirs[4], f"step {step}")
        info, ended = out[4], out[2] | out[3]
        assert info["_t"].all() and info["_status"].all()
        assert info["t"].dtype == np.float64 and info["status"].dtype == object
        seen.update(info["status"].tolist())
        breaches += int(out[2].sum())
        if mode == "SAME_STEP" and ended.any():
            np.testing.assert_array_equal(info["_final_obs"], ended)
            np.testing.assert_array_equal(info["_final_info"], ended)
            final = info["final_info"]
            for i in range(n):
                assert (final["status"][i] is None) != ended[i]
            # a breach ends the episode while the loop's own status is still "running"
            ends = {final["status"][i] for i in np.flatnonzero(ended)}
            assert ends <= {"finished", "running"}
            seen |= ends
            assert (info["t"][ended] == 0.0).all()  # the new episodes' first sample
        else:
            assert "final_info" not in info and "final_obs" not in info
    assert seen == {"running", "finished"} and breaches >= 2


def test_same_step_final_info_holds_the_last_step():
    n = 3
    venv = ag.FunnelTrackingVectorEnv(
        n, short(1.0), autoreset_mode=gymnasium.vector.AutoresetMode.SAME_STEP
    )
    venv.reset(seed=0)
    for _ in range(20):
        obs, rewards, terminated, truncated, info = venv.step(np.zeros((n, 6)))
    assert truncated.all() and info["_final_info"].all()
    assert info["final_info"]["t"].tolist() == pytest.approx([1.0] * n)
    assert info["final_info"]["status"].tolist() == ["finished"] * n
    assert info["final_info"]["_t"].all() and info["final_info"]["_status"].all()
    assert info["t"].tolist() == [0.0] * n and info["status"].tolist() == ["running"] * n


def test_render_mode_is_validated():
    assert ag.FunnelTrackingEnv.metadata["render_modes"] == []
    assert ag.FunnelTrackingVectorEnv.metadata["render_modes"] == []
    assert ag.FunnelTrackingEnv(short(), render_mode=None).render_mode is None
    assert ag.FunnelTrackingVectorEnv(2, short(), render_mode=None).render_mode is None
    for mode in ("human", "rgb_array"):
        with pytest.raises(ValueError, match="render_mode"):
            ag.FunnelTrackingEnv(short(), render_mode=mode)
        with pytest.raises(ValueError, match="render_mode"):
            ag.FunnelTrackingVectorEnv(2, short(), render_mode=mode)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gymnasium's own warning on an unlisted render mode
        with pytest.raises(ValueError, match="render_mode"):
            gymnasium.make(ag.ENV_ID, render_mode="rgb_array")


def test_v0_keeps_its_defaults_and_v1_has_the_current_ones():
    from auvfunnel.gym.plugin import ENV_ID_V0, ENV_VERSIONS

    assert ag.ENV_ID == "auvfunnel/FunnelTracking-v1" and ENV_ID_V0.endswith("-v0")
    assert set(ENV_VERSIONS) == {ag.ENV_ID, ENV_ID_V0}
    assert gymnasium.spec(ENV_ID_V0).kwargs == {"action": "wrench"}
    assert gymnasium.spec(ag.ENV_ID).kwargs == {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # gymnasium: "v0 is out of date"
        v0 = gymnasium.make(ENV_ID_V0, scenario=thruster_scenario()).unwrapped
        v0_thrusters = gymnasium.make(ENV_ID_V0, scenario=thruster_scenario(), action="thrusters")
        v0_vec = gymnasium.make_vec(
            ENV_ID_V0,
            num_envs=2,
            vectorization_mode="vector_entry_point",
            scenario=thruster_scenario(),
        )
        v0_paper = gymnasium.make(ENV_ID_V0, scenario=short()).unwrapped
    v1 = gymnasium.make(ag.ENV_ID, scenario=thruster_scenario()).unwrapped
    v1_vec = gymnasium.make_vec(
        ag.ENV_ID, num_envs=2, vectorization_mode="vector_entry_point", scenario=thruster_scenario()
    )
    assert v0.action_space.shape == (6,) and not v0.config.thrusters  # the wrench, allocated
    assert v0_thrusters.action_space.shape == (8,)  # an argument still overrides the default
    assert v0_vec.single_action_space.shape == (6,)
    assert v1.action_space.shape == (8,) and v1_vec.single_action_space.shape == (8,)
    # v0 is FunnelTrackingEnv(action="wrench"), and the task of a thruster-free vehicle is v1's
    wrench = ag.FunnelTrackingEnv(thruster_scenario(), action="wrench")
    policy = lambda obs: np.full(6, 0.05)  # noqa: E731
    for a, b in [
        (run_episode(v0, 1, policy, 30), run_episode(wrench, 1, policy, 30)),
        (
            run_episode(v0_paper, 1, policy, 30),
            run_episode(ag.FunnelTrackingEnv(short()), 1, policy, 30),
        ),
    ]:
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])


def test_vector_env_uses_each_envs_own_allocation_matrix(monkeypatch):
    # Envs whose vehicles differ (here: thrusters moved per episode by a randomized plant) have
    # their own allocation matrix B_i: the previous-wrench block of env i's observation is
    # B_i f_i / tau_max_i, as the single env gives it, not env 0's B applied to every env.
    real_perturb = ag.envs.perturb

    def moved_thrusters(base, uncertainty, seed):
        scenario = real_perturb(base, uncertainty, seed)
        scale = np.random.default_rng(seed).uniform(0.7, 1.3)
        thrusters = scenario.vehicle.thrusters
        for t in thrusters:
            t.position = np.asarray(t.position) * scale
        scenario.vehicle.thrusters = thrusters
        return scenario

    monkeypatch.setattr(ag.envs, "perturb", moved_thrusters)
    n = 3
    randomization = ag.Randomization(uncertainty=af.Uncertainty(tau_max=0.2))
    kwargs = dict(scenario=thruster_scenario(duration=1.0), randomization=randomization)
    venv = ag.FunnelTrackingVectorEnv(n, threads=2, **kwargs)
    singles = [ag.FunnelTrackingEnv(**kwargs) for _ in range(n)]
    obs, _ = venv.reset(seed=8)
    np.testing.assert_array_equal(
        obs, np.stack([e.reset(seed=8 + i)[0] for i, e in enumerate(singles)])
    )
    matrices = [af.allocation_matrix(loop.scenario.vehicle.thrusters) for loop in venv._loops]
    assert not np.allclose(matrices[0], matrices[1])  # the vehicles do differ
    rng = np.random.default_rng(0)
    for _ in range(5):
        actions = rng.uniform(-0.1, 0.1, (n, 8))
        obs, *_ = venv.step(actions)
        for i, env in enumerate(singles):
            np.testing.assert_array_equal(obs[i], env.step(actions[i])[0])
            loop = venv._loops[i]
            forces = np.where(
                actions[i] >= 0, actions[i] * venv.config.forward, -actions[i] * venv.config.reverse
            )
            wrench = matrices[i] @ forces / np.asarray(loop.scenario.vehicle.tau_max)
            np.testing.assert_allclose(obs[i, 24:30], np.clip(wrench, -1, 1), rtol=1e-6, atol=1e-7)
