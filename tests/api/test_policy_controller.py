"""auvfunnel.gym.policy: a trained policy of the funnel-tracking env flown by af.simulate as a
controller, with the env's observation and action bit for bit."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

pytest.importorskip("gymnasium")

import auvfunnel as af  # noqa: E402
import auvfunnel.gym as ag  # noqa: E402
from auvfunnel.gym.policy import ALGORITHMS  # noqa: E402

PERIOD = 0.05  # the env's default control period


class LinearPolicy:
    """A deterministic obs -> action map: -gain * rho plus a small map of every entry, NOT
    clipped (its actions leave [-1, 1]: the env's clipping is what keeps them in the box)."""

    def __init__(self, size: int = 30, gain: float = 6.0, seed: int = 0):
        rng = np.random.default_rng(seed)
        self.matrix = rng.normal(0.0, 0.05, (6, size))
        self.matrix[:, :6] -= gain * np.eye(6)
        self.calls = 0

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        self.calls += 1
        return self.matrix @ np.asarray(obs, dtype=np.float64)


class Spaces:
    """A policy that declares its spaces (as an SB3 model does: the env's observation space of
    that shape) and counts its calls."""

    def __init__(self, observation_shape, action_shape, low=-1.0, high=1.0):
        from gymnasium import spaces

        velocity = observation_shape == (36,)
        env = ag.FunnelTrackingEnv(noisy_scenario(measure_velocity=velocity))
        box = env.observation_space
        if box.shape != observation_shape:
            box = spaces.Box(-np.inf, np.inf, observation_shape, np.float32)
        self.observation_space = box
        self.action_space = spaces.Box(low, high, action_shape, np.float32)
        self.calls = 0

    def __call__(self, obs):
        self.calls += 1
        return np.zeros(self.action_space.shape)


def noisy_scenario(duration=8.0, **fields):
    """Scenario 1, shortened, with measurement noise (the env's and the run's seeds equal)."""
    scenario = af.paper_scenario(1)
    scenario.duration = duration
    scenario.environment.measurement_noise_std = np.full(6, 2e-3)
    scenario.environment.seed = 7
    for name, value in fields.items():
        setattr(scenario, name, value)
    return scenario


def env_episode(scenario, act, observation=None, randomization=None):
    """One episode of the env (by default its random parts off: the scenario as given): the
    observations (the first and each step's), the raw actions, the env and whether it was
    truncated."""
    env = ag.FunnelTrackingEnv(
        scenario,
        control_period=PERIOD,
        observation=observation,
        randomization=randomization or ag.Randomization(environment_seed=False),
    )
    obs, _ = env.reset(seed=0)
    observations, actions, done = [obs], [], False
    while not done:
        action = act(obs)
        actions.append(np.asarray(action))
        obs, _, terminated, truncated, _ = env.step(action)
        observations.append(obs)
        done = terminated or truncated
    return np.array(observations), np.array(actions), env, truncated


def digital(scenario):
    flown = scenario.copy()
    flown.control_period = PERIOD
    return flown


CASES = {
    "noise": dict(fields={}),
    "velocity, delay, tight limits": dict(
        fields={"measure_velocity": True, "measurement_delay": 0.002},
        observation=dict(rho_limit=0.3, rate_limit=0.05, position_scale=3.0),
    ),
    "navigation filter, randomized episode": dict(
        fields={"navigation": "filter"},
        filter=True,
        randomization=dict(initial_pose_fraction=0.5, uncertainty=af.Uncertainty()),
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_a_callable_flies_the_envs_episode_bit_for_bit(case):
    fields, settings = CASES[case]["fields"], CASES[case].get("observation")
    observation = None
    if settings:
        observation = af.ObservationSettings()
        for name, value in settings.items():
            setattr(observation, name, value)
    scenario = noisy_scenario(**fields)
    if CASES[case].get("filter"):
        scenario.sensors = af.SensorSuite.bluerov2()  # the noise is the sensors'
        scenario.environment.measurement_noise_std = np.zeros(6)
        scenario.environment.seabed_depth = 30.0
    randomization = None
    if "randomization" in CASES[case]:
        randomization = ag.Randomization(**CASES[case]["randomization"])
    size = 36 if scenario.measure_velocity else 30
    policy = LinearPolicy(size)
    env_obs, env_actions, env, truncated = env_episode(scenario, policy, observation, randomization)
    assert truncated, "the policy must keep the funnel: the two runs then end at the same time"
    assert np.abs(env_actions).max() > 1.0  # the clipping is exercised
    if settings:  # so are the observation's limits
        assert np.any(np.abs(env_obs[:, :6]) == np.float32(settings["rho_limit"]))
        assert np.any(np.abs(env_obs[:, 18:24]) == np.float32(settings["rate_limit"]))

    controller = ag.PolicyController(policy, observation, name="linear", record=True)
    # the episode's scenario: the one given with the env's period, or the one drawn at reset
    flown = env.loop.scenario if randomization else digital(scenario)
    if randomization:
        assert not np.array_equal(flown.q0, scenario.q0)  # (drawn)
    result = af.simulate(flown, controller)
    assert result.status_name == "finished" and result.controller == "linear"
    assert result.navigation == flown.navigation.name
    # one update per env step, and one at t_n (the env's last observation; its tau never acts)
    built = np.array(controller.observations)
    taken = np.array(controller.actions)
    assert built.dtype == np.float32 and built.shape == env_obs.shape
    assert np.array_equal(built, env_obs)  # bit for bit
    assert np.array_equal(taken[:-1], np.clip(env_actions, -1.0, 1.0))
    state = np.concatenate([result.q[-1], result.nu[-1]])
    assert result.t[-1] == env.loop.time
    assert np.array_equal(state, env.loop.state[:12])


def test_mismatched_spaces_are_refused_before_any_step():
    scenario = digital(noisy_scenario(duration=2.0))
    cases = [
        (Spaces((36,), (6,)), ["(36,)", "(30,)", "measure_velocity = True"]),
        (Spaces((30,), (4,)), ["(4,)", "(6,)"]),
        (Spaces((30,), (6,), low=-2.0, high=2.0), ["action bounds", "[-2, 2]"]),
        (LinearPolicy(size=36), ["(30,)", "36"]),  # its matrix takes 36 entries
        (lambda obs: np.zeros(4), ["(4,)", "(6,)"]),
    ]
    for policy, words in cases:
        with pytest.raises(ValueError) as caught:
            ag.check_policy(policy, scenario)
        for word in words:
            assert word in str(caught.value), (word, str(caught.value))
        controller = ag.PolicyController(policy)
        calls = getattr(policy, "calls", 0)
        with pytest.raises(ValueError) as raised:  # af.simulate raises: no run, no result
            af.simulate(scenario, controller)
        assert str(raised.value) == str(caught.value)
        assert getattr(policy, "calls", 0) <= calls + 1  # at most the check's one probe


def test_a_scenario_the_policy_cannot_fly_says_what_to_set():
    policy = LinearPolicy()
    continuous = noisy_scenario()  # control_period 0
    with pytest.raises(ValueError, match=r"is 0 \(the continuous.*control_period = 0.05"):
        ag.check_policy(policy, continuous)
    with pytest.raises(ValueError, match=r"is 0 \(the continuous.*the env's control_period"):
        ag.check_policy(policy, continuous, control_period=None)
    other = noisy_scenario()
    other.control_period = 0.1
    with pytest.raises(ValueError, match=r"acts every 0.05 s.*control_period=0.1"):
        ag.check_policy(policy, other)
    assert ag.check_policy(policy, other, control_period=None).control_period is None
    velocity = digital(noisy_scenario(measure_velocity=True))
    with pytest.raises(ValueError, match=r"\(30,\).*\(36,\).*measure_velocity = False"):
        ag.check_policy(Spaces((30,), (6,)), velocity)
    tight = af.ObservationSettings()
    tight.rho_limit = 1.2
    bounded = Spaces((30,), (6,))
    bounded.observation_space = ag.FunnelTrackingEnv(observation=tight).observation_space
    with pytest.raises(ValueError, match=r"observation bounds.*entry 0.*observation="):
        ag.check_policy(bounded, digital(noisy_scenario()))
    assert ag.check_policy(bounded, digital(noisy_scenario()), observation=tight)
    thrusters = af.vehicle_scenario("bluerov2_heavy")
    thrusters.control_period = PERIOD
    n = len(list(thrusters.vehicle.thrusters))
    with pytest.raises(ValueError, match=rf"\({n},\).*one per thruster.*action='wrench'"):
        ag.check_policy(Spaces((30,), (n,)), thrusters)


def test_stop_at_breach_ends_the_run_in_the_period_the_env_ends_its_episode():
    scenario = noisy_scenario(duration=4.0)

    def push(obs):
        return np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # full surge: leaves the funnel

    _, actions, env, truncated = env_episode(scenario, push)
    assert not truncated
    goes_on = af.simulate(digital(scenario), ag.PolicyController(push))
    stops = af.simulate(digital(scenario), ag.PolicyController(push, stop_at_breach=True))
    assert goes_on.status_name == "finished" and goes_on.first_breach_time > 0
    assert stops.status_name == "funnel_breach"
    assert stops.first_breach_time == goes_on.first_breach_time
    # the env finishes the period of the breach: its episode has that period as last step
    assert len(actions) - 1 == int(stops.first_breach_time // PERIOD)


def test_the_controller_pickles_and_copies_with_its_policy():
    scenario = digital(noisy_scenario(duration=2.0))
    controller = ag.PolicyController(LinearPolicy(), name="linear")
    first = af.simulate(scenario, controller)
    for other in (pickle.loads(pickle.dumps(controller)), copy.deepcopy(controller)):
        assert other.name() == "linear" and other.observation.rho_limit == 1.5
        again = af.simulate(scenario, other)
        assert np.array_equal(again.q, first.q) and np.array_equal(again.tau, first.tau)


# -- Stable-Baselines3 ----------------------------------------------------------------------


def sb3():
    pytest.importorskip("torch")
    return pytest.importorskip("stable_baselines3")


def test_a_trained_ppo_zip_is_scored_as_its_predict(tmp_path):
    stable_baselines3 = sb3()
    import torch

    torch.set_num_threads(1)
    scenario = noisy_scenario()
    env = ag.FunnelTrackingEnv(scenario, control_period=PERIOD)
    model = stable_baselines3.PPO(
        "MlpPolicy",
        env,
        n_steps=512,  # 4 rollouts of 512 steps, 2 epochs of 2 batches each
        batch_size=256,
        n_epochs=2,
        seed=0,
        device="cpu",
        policy_kwargs={"net_arch": [32, 32], "log_std_init": -2.0},
    )
    model.learn(2048)
    path = tmp_path / "ppo.zip"
    model.save(path)

    controller = ag.load_policy(path, name="ppo", record=True)
    assert type(controller.policy) is stable_baselines3.PPO
    result = af.simulate(digital(scenario), controller)
    assert result.controller == "ppo"

    def predict(obs):
        return model.predict(obs, deterministic=True)[0]

    env_obs, env_actions, env, _ = env_episode(scenario, predict)
    n = len(env_actions)  # the env's episode ends at a breach, the run goes on after it
    built = np.array(controller.observations[: n + 1])
    assert np.array_equal(built, env_obs)
    assert np.array_equal(np.array(controller.actions[:n]), env_actions.astype(np.float64))
    row = int(np.flatnonzero(result.t == env.loop.time)[0])
    assert np.array_equal(np.concatenate([result.q[row], result.nu[row]]), env.loop.state[:12])

    # pickles (process backends): the loaded model, and the trained one, whose env does not
    # pickle (the model travels as the bytes of its save)
    for held in (controller, ag.PolicyController(model, name="ppo")):
        again = af.simulate(digital(scenario), pickle.loads(pickle.dumps(held)))
        assert np.array_equal(again.q, result.q)


@pytest.mark.parametrize("name", ALGORITHMS)
def test_load_policy_reads_the_algorithm_from_the_zip(name, tmp_path):
    stable_baselines3 = sb3()
    env = ag.FunnelTrackingEnv(noisy_scenario(duration=1.0))
    options = {"buffer_size": 10, "learning_starts": 0} if name in ("SAC", "TD3", "DDPG") else {}
    model = getattr(stable_baselines3, name)("MlpPolicy", env, device="cpu", seed=0, **options)
    model.save(tmp_path / "model")  # SB3 appends .zip
    controller = ag.load_policy(tmp_path / "model")
    assert type(controller.policy) is type(model)
    obs, _ = env.reset(seed=0)
    loaded = controller.policy.predict(obs, deterministic=True)[0]
    assert np.array_equal(loaded, model.predict(obs, deterministic=True)[0])


def test_load_policy_names_a_missing_or_foreign_file(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        ag.load_policy(tmp_path / "missing.zip")
    sb3()
    foreign = tmp_path / "foreign.zip"
    foreign.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match=r"no Stable-Baselines3 model.*algorithm="):
        ag.load_policy(foreign)
