"""Gymnasium environments: the funnel-tracking task of the paper for learning agents.

``auvfunnel/FunnelTracking-v0`` (registered on import of this module, and through the
``gymnasium.envs`` entry point when the package is installed)::

    import gymnasium as gym
    env = gym.make("auvfunnel/FunnelTracking-v0")                      # Scenario 1, 20 Hz
    envs = gym.make_vec("auvfunnel/FunnelTracking-v0", num_envs=64,
                        vectorization_mode="vector_entry_point")      # stepped in C++

One env step is one control period of the digital loop (:mod:`auvfunnel` ``control_period``,
default 50 ms): the action is held over it while the plant is integrated by RK4 at the
scenario's ``dt``.

* **Action** ``Box(-1, 1, (6,), float32)``: tau = action * tau_max (the vehicle's
  generalized-force limits, N and N m; a thruster-driven vehicle allocates it to its thrusters);
  or, with ``action="thrusters"`` (the default ``"auto"`` where the vehicle has thrusters),
  ``Box(-1, 1, (n,), float32)``, one entry per thruster: f_i = a_i * max_forward_i for
  a_i >= 0 and a_i * |max_reverse_i| below (no allocation). Actions outside the box are
  clipped, NaN/inf or a wrong shape raise ``ValueError``.
* **Observation** (float32, bounded; :class:`auvfunnel.ObservationSettings`): rho (6) = the
  error's place in its funnel, (e - (eta_u + eta_l)/2) / ((eta_u - eta_l)/2), -1..1 inside,
  clipped to +-1.5; the funnel width over its width at t = 0 (6); the measured pose (6:
  positions / 100 m, angles wrapped to [-pi, pi]); q_d_dot (6, clipped to +-10); the previous
  action (6; with thruster actions the previous wrench B f / tau_max, clipped to +-1); and the
  measured nu (6) where the scenario measures it. The measurement has the
  scenario's noise and delay.
* **Reward** (:class:`RewardWeights`): ``tracking * (1 - mean(rho^2)) - effort * mean(a^2) -
  smoothness * mean((a - a_prev)^2)``, and ``- breach_penalty`` on the step that leaves the
  funnel.
* **terminated** when an error leaves its funnel (checked at every dt step) or the run ends
  otherwise early (divergence, singular attitude); **truncated** at the scenario's duration.
* ``reset(seed=...)`` seeds ``np_random`` and from it every random part: the noise and current
  seed of the scenario, and, with :class:`Randomization`, an initial pose inside the funnel and
  a perturbed plant (:class:`auvfunnel.Uncertainty`). Equal seeds give equal episodes.

:func:`reference_returns` scores the built-in controllers acting through the same action path;
``auvfunnel gym-baselines`` prints them.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
    from gymnasium.vector.utils import batch_space
except ImportError as error:  # pragma: no cover - exercised without the extra
    raise ImportError("auvfunnel.gym needs gymnasium: pip install 'auvfunnel[rl]'") from error

from .. import _core
from .._gym_plugin import ENV_ID, register_envs
from ..scenarios import paper_scenario
from ..sweep import Uncertainty, perturb

__all__ = [
    "ENV_ID",
    "RewardWeights",
    "Randomization",
    "FunnelTrackingEnv",
    "FunnelTrackingVectorEnv",
    "ACTION_MODES",
    "reference_returns",
    "register_envs",
]


@dataclass
class RewardWeights:
    """Weights of the per-step reward (all >= 0)."""

    tracking: float = 1.0
    """Weight of 1 - mean(rho^2), rho the error's place in its funnel."""
    effort: float = 0.05
    """Weight of mean(action^2)."""
    smoothness: float = 0.05
    """Weight of mean((action - previous action)^2)."""
    breach_penalty: float = 10.0
    """Subtracted on the step that leaves the funnel."""

    def validate(self) -> None:
        """Raise ValueError naming a negative or non-finite weight."""
        for name in ("tracking", "effort", "smoothness", "breach_penalty"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"reward.{name}: must be finite and >= 0, got {value!r}")


@dataclass
class Randomization:
    """Random parts of an episode drawn from the env's ``np_random`` at ``reset``."""

    initial_pose_fraction: float | None = None
    """Initial error as a fraction of the funnel's half-width at t = 0, drawn uniformly in
    +-initial_pose_fraction around the funnel's middle per axis (None: the scenario's q0)."""
    uncertainty: Uncertainty | None = None
    """A perturbed plant per episode (None: the scenario's plant)."""
    environment_seed: bool = True
    """Draw the scenario's noise and current seed per episode (their std comes from the scenario)."""


@dataclass
class _Config:
    scenario: Any
    control_period: float
    reward: RewardWeights
    randomization: Randomization
    observation: Any = field(default_factory=_core.ObservationSettings)
    thrusters: bool = False
    """Actions are thruster forces (one per thruster) instead of tau / tau_max."""
    forward: np.ndarray = field(default_factory=lambda: np.ones(0))
    reverse: np.ndarray = field(default_factory=lambda: np.ones(0))

    @property
    def action_size(self) -> int:
        return len(self.forward) if self.thrusters else 6


ACTION_MODES = ("auto", "wrench", "thrusters")
"""The env's action modes: ``"wrench"`` (tau / tau_max), ``"thrusters"`` (one entry per
thruster), ``"auto"`` (thrusters where the vehicle has them)."""


def _config(
    scenario, control_period, reward, randomization, observation, action="auto", record=True
) -> _Config:
    base = paper_scenario(1) if scenario is None else scenario.copy()
    if not isinstance(base, _core.Scenario):
        raise TypeError(f"scenario: expected an auvfunnel.Scenario, got {type(base).__name__}")
    period = float(control_period)
    base.control_period = period
    base.weights.enabled = False
    # one recorded sample per env step; without recording (the vector env's default, about a
    # third of the stepping time at dt = 10 ms) only the first and last samples
    per_step = max(1, int(round(period / base.dt)))
    base.record_every = per_step if record else max(per_step, base.steps())
    base.validate()  # control_period: a whole multiple of dt, > 0
    if not period > 0.0:
        raise ValueError(f"control_period: must be > 0 for an env, got {control_period!r}")
    reward = reward or RewardWeights()
    reward.validate()
    observation = observation or _core.ObservationSettings()
    observation.validate()
    if action not in ACTION_MODES:
        raise ValueError(f"action: expected one of {', '.join(ACTION_MODES)}, got {action!r}")
    thrusters = list(base.vehicle.thrusters)
    if action == "thrusters" and not thrusters:
        raise ValueError(
            "action: 'thrusters' needs a vehicle with thrusters (e.g. "
            "af.vehicle_scenario('bluerov2_heavy')); this one is driven by tau directly"
        )
    config = _Config(base, period, reward, randomization or Randomization(), observation)
    if thrusters and action != "wrench":
        config.thrusters = True
        config.forward = np.array([t.max_forward for t in thrusters])
        config.reverse = np.array([t.max_reverse for t in thrusters])
    return config


def _forces(config: _Config, actions: np.ndarray) -> np.ndarray:
    """Thruster forces of normalised thruster actions (rows)."""
    return np.where(actions >= 0.0, actions * config.forward, -actions * config.reverse)


class _Episode:
    """One env's loop and episode state (shared by the single and the vector env)."""

    def __init__(self, config: _Config):
        self.config = config
        self.loop = None
        self.scenario = None
        self.previous = np.zeros(config.action_size)
        self.previous_wrench = np.zeros(6)
        self.width0 = np.ones(6)

    def reset(self, rng: np.random.Generator) -> None:
        c = self.config
        scenario = c.scenario.copy()
        r = c.randomization
        if r.uncertainty is not None:
            scenario = perturb(scenario, r.uncertainty, int(rng.integers(2**63)))
        if r.environment_seed:
            scenario.environment.seed = int(rng.integers(2**63))
        if r.initial_pose_fraction is not None:
            state = _core.Funnel(scenario.gains.funnel).evaluate(0.0)
            lower, upper = np.array(state.lower), np.array(state.upper)
            desired = scenario.trajectory.evaluate(0.0)
            u = rng.uniform(-1.0, 1.0, 6) * float(r.initial_pose_fraction)
            scenario.q0 = np.array(desired.pose) + 0.5 * (upper + lower) + u * 0.5 * (upper - lower)
        self.scenario = scenario
        self.loop = _core.ClosedLoop(scenario, _core.ExternalController("agent"))
        self.loop.start_external()
        m = self.loop.measurement
        self.width0 = np.asarray(m.eta_upper) - np.asarray(m.eta_lower)
        self.previous = np.zeros(c.action_size)
        self.previous_wrench = np.zeros(6)
        self.tau_max = np.asarray(scenario.vehicle.tau_max)


def _check_actions(actions: Any, n: int | None, width: int = 6) -> np.ndarray:
    a = np.asarray(actions, dtype=np.float64)
    shape = (width,) if n is None else (n, width)
    if a.shape != shape:
        raise ValueError(f"action: expected shape {shape}, got {a.shape}")
    bad = ~np.isfinite(a)
    if bad.any():
        if n is None:
            raise ValueError(f"action: must be finite, got {a.tolist()}")
        index = int(np.argwhere(bad)[0][0])
        raise ValueError(f"actions[{index}] (env {index}): must be finite, got {a[index].tolist()}")
    return np.clip(a, -1.0, 1.0)


def _previous_wrench(config: _Config, loop, actions: np.ndarray, tau_max: np.ndarray) -> np.ndarray:
    """The observation's "previous action": the action itself, or with thruster actions the
    commanded wrench B f / tau_max (clipped to +-1)."""
    if not config.thrusters:
        return actions
    matrix = loop.thruster_allocation_matrix
    return np.clip((_forces(config, actions) @ matrix.T) / tau_max, -1.0, 1.0)


def _observation_space(config: _Config) -> spaces.Box:
    o = config.observation
    velocity = config.scenario.measure_velocity
    size = _core.ObservationSettings.size(velocity)
    high = np.concatenate(
        [
            np.full(6, o.rho_limit),
            np.ones(6),
            [10.0, 10.0, 10.0, np.pi, np.pi, np.pi],
            np.full(6, o.rate_limit),
            np.ones(6),
            np.full(6, o.rate_limit) if velocity else [],
        ]
    ).astype(np.float32)
    low = -high
    low[6:12] = 0.0
    assert high.shape == (size,)
    return spaces.Box(low, high, dtype=np.float32)


def _rewards(
    config: _Config,
    obs: np.ndarray,
    actions: np.ndarray,
    previous: np.ndarray,
    breached_now: np.ndarray,
) -> np.ndarray:
    w = config.reward
    rho = obs[:, :6].astype(np.float64)
    # means of rows as sum / count (what np.mean computes, without its per-call overhead)
    r = w.tracking * (1.0 - np.add.reduce(rho * rho, axis=1) / rho.shape[1])
    r -= w.effort * (np.add.reduce(actions * actions, axis=1) / actions.shape[1])
    change = actions - previous
    r -= w.smoothness * (np.add.reduce(change * change, axis=1) / actions.shape[1])
    return r - w.breach_penalty * breached_now


class FunnelTrackingEnv(gymnasium.Env):
    """The funnel-tracking task on one loop (see the module's docstring).

    ``scenario`` (default the paper's Scenario 1; any vehicle, trajectory, disturbance, current
    and noise), ``control_period`` (s, a multiple of dt: one env step), ``reward``
    (:class:`RewardWeights`), ``randomization`` (:class:`Randomization`), ``observation``
    (:class:`auvfunnel.ObservationSettings`), ``action`` (:data:`ACTION_MODES`), ``record``
    (record one sample per step in :attr:`loop`, for ``Result.from_loop(env.loop)``; False
    records only the episode's first and last samples and steps faster).
    """

    metadata = {"render_modes": []}
    """No rendering (plot a :class:`auvfunnel.Result` of :attr:`loop` instead)."""

    def __init__(
        self,
        scenario=None,
        control_period: float = 0.05,
        reward=None,
        randomization=None,
        observation=None,
        render_mode=None,
        action: str = "auto",
        record: bool = True,
    ):
        super().__init__()
        self.config = _config(
            scenario, control_period, reward, randomization, observation, action, record
        )
        """The env's settings (scenario, control period, reward, randomization, observation)."""
        self.action_space = spaces.Box(-1.0, 1.0, (self.config.action_size,), np.float32)
        """Box(-1, 1, (6,)): tau / tau_max; or (n,): thruster forces over their limits."""
        self.observation_space = _observation_space(self.config)
        """Box of the 30 (36 with nu) bounded float32 entries."""
        self._episode = _Episode(self.config)
        self._obs = np.zeros((1, self.observation_space.shape[0]), np.float32)
        self._done = True

    @property
    def loop(self) -> _core.ClosedLoop:
        """The episode's ClosedLoop (driven externally)."""
        return self._episode.loop

    def _observe(self) -> np.ndarray:
        e = self._episode
        _core.write_observations(
            [e.loop],
            e.previous_wrench.reshape(1, 6),
            self.config.observation,
            e.width0.reshape(1, 6),
            self._obs,
        )
        return self._obs[0].copy()

    def reset(self, *, seed=None, options=None):
        """Start an episode (``seed`` seeds ``np_random`` and every random part of it)."""
        super().reset(seed=seed)
        self._episode.reset(self.np_random)
        self._done = False
        return self._observe(), {"t": 0.0}

    def step(self, action):
        """Hold tau = action * tau_max over one control period; (obs, reward, terminated,
        truncated, info)."""
        if self._done:
            raise RuntimeError("step() after the episode ended: call reset() first")
        c = self.config
        a = _check_actions(action, None, c.action_size)
        e = self._episode
        if c.thrusters:
            status = e.loop.apply_thrusters(_forces(c, a))
        else:
            status = e.loop.apply(a * e.tau_max)
        breached_now = e.loop.first_breach_time >= 0.0
        e.previous_wrench = _previous_wrench(c, e.loop, a, e.tau_max)
        obs = self._observe()
        reward = float(
            _rewards(self.config, obs[None], a[None], e.previous[None], np.array([breached_now]))[0]
        )
        e.previous = a
        terminated = bool(
            breached_now or status not in (_core.Status.running, _core.Status.finished)
        )
        truncated = bool(status == _core.Status.finished and not terminated)
        self._done = terminated or truncated
        return obs, reward, terminated, truncated, {"t": e.loop.time, "status": status.name}


class FunnelTrackingVectorEnv(gymnasium.vector.VectorEnv):
    """``num_envs`` funnel-tracking envs stepped together in C++ on threads (GIL released).

    Env i is seeded with ``seed + i`` at ``reset(seed=seed)`` (as gymnasium's SyncVectorEnv
    does), so it gives the numbers of a single :class:`FunnelTrackingEnv` reset with that seed.
    Autoreset mode NEXT_STEP (default): the step after an env's episode ended resets it (its
    action ignored, reward 0, terminated and truncated False). With
    ``autoreset_mode=AutoresetMode.SAME_STEP`` an ended env is reset within the same step: the
    returned observation is the new episode's first, the last one is in
    ``info["final_obs"]`` (``info["_final_obs"]`` marks which), as Stable-Baselines3 expects.
    ``threads`` (default: the CPU count). ``record`` (default False, for speed: the loops record
    only their first and last samples; the observations are the same either way). ``batch``
    (default True): the plants of the envs advance in SIMD lanes, ``batch_lane_width()`` envs at
    a time (:func:`apply_batch`), with the numbers of one env at a time (``batch=False``).
    """

    metadata = {"render_modes": [], "autoreset_mode": gymnasium.vector.AutoresetMode.NEXT_STEP}
    """No rendering; autoreset mode NEXT_STEP unless SAME_STEP is asked for."""

    def __init__(
        self,
        num_envs: int = 1,
        scenario=None,
        control_period: float = 0.05,
        reward=None,
        randomization=None,
        observation=None,
        threads: int | None = None,
        autoreset_mode=gymnasium.vector.AutoresetMode.NEXT_STEP,
        render_mode=None,
        action: str = "auto",
        record: bool = False,
        batch: bool = True,
    ):
        if int(num_envs) < 1:
            raise ValueError(f"num_envs: must be >= 1, got {num_envs!r}")
        modes = (gymnasium.vector.AutoresetMode.NEXT_STEP, gymnasium.vector.AutoresetMode.SAME_STEP)
        if autoreset_mode not in modes:
            raise ValueError(
                f"autoreset_mode: expected NEXT_STEP or SAME_STEP, got {autoreset_mode!r}"
            )
        self.metadata = {**self.metadata, "autoreset_mode": autoreset_mode}
        self._same_step = autoreset_mode == gymnasium.vector.AutoresetMode.SAME_STEP
        self.num_envs = int(num_envs)
        """Number of envs."""
        self.config = _config(
            scenario, control_period, reward, randomization, observation, action, record
        )
        """The envs' settings (shared)."""
        self.single_action_space = spaces.Box(-1.0, 1.0, (self.config.action_size,), np.float32)
        """One env's action space."""
        self.single_observation_space = _observation_space(self.config)
        """One env's observation space."""
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        """The batched action space (num_envs, 6 or thrusters)."""
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        """The batched observation space."""
        self._episodes = [_Episode(self.config) for _ in range(self.num_envs)]
        self._rngs = [np.random.default_rng() for _ in range(self.num_envs)]
        self._pool = _core.LoopPool(
            max(1, min(threads or os.cpu_count() or 1, self.num_envs)), bool(batch)
        )
        self._obs = np.zeros((self.num_envs, self.single_observation_space.shape[0]), np.float32)
        self._previous = np.zeros((self.num_envs, self.config.action_size))
        self._previous_wrench = np.zeros((self.num_envs, 6))
        self._widths = np.ones((self.num_envs, 6))
        self._done = np.zeros(self.num_envs, dtype=bool)
        self._loops: list = [None] * self.num_envs
        self._tau_max = np.ones((self.num_envs, 6))
        self._started = False

    def _reset_one(self, i: int) -> None:
        episode = self._episodes[i]
        episode.reset(self._rngs[i])
        self._loops[i] = episode.loop
        self._tau_max[i] = episode.tau_max
        self._previous[i] = 0.0
        self._previous_wrench[i] = 0.0
        self._widths[i] = episode.width0
        self._done[i] = False

    def _observe(self) -> np.ndarray:
        _core.write_observations(
            self._loops,
            self._previous_wrench,
            self.config.observation,
            self._widths,
            self._obs,
        )
        return self._obs.copy()

    def reset(self, *, seed=None, options=None):
        """Start every env's episode (env i seeded with seed + i)."""
        if seed is not None:
            seeds = [seed + i for i in range(self.num_envs)] if isinstance(seed, int) else seed
            self._rngs = [np.random.default_rng(s) for s in seeds]
        for i in range(self.num_envs):
            self._reset_one(i)
        self._started = True
        return self._observe(), {}

    def step(self, actions):
        """Step every env one control period (C++ threads, GIL released), with autoreset."""
        if not self._started:
            raise RuntimeError("step() before reset()")
        c = self.config
        a = _check_actions(actions, self.num_envs, c.action_size)
        resetting = self._done.copy()
        for i in np.flatnonzero(resetting):
            self._reset_one(int(i))
        active = ~resetting
        if c.thrusters:
            status, breached = self._pool.apply_thrusters(self._loops, _forces(c, a), active)
            wrench = _forces(c, a) @ self._loops[0].thruster_allocation_matrix.T
            wrench = np.clip(wrench / self._tau_max, -1.0, 1.0)
        else:
            status, breached = self._pool.apply(self._loops, a * self._tau_max, active)
            wrench = a
        self._previous_wrench[active] = wrench[active]
        obs = self._observe()
        rewards = _rewards(self.config, obs, a, self._previous, breached & active)
        running, finished = int(_core.Status.running), int(_core.Status.finished)
        terminated = active & (breached | ((status != running) & (status != finished)))
        truncated = active & (status == finished) & ~terminated
        rewards[resetting] = 0.0
        self._previous[active] = a[active]
        self._done = terminated | truncated
        info: dict[str, Any] = {}
        if self._same_step and self._done.any():
            ended = self._done.copy()
            final = obs.copy()
            for i in np.flatnonzero(ended):
                self._reset_one(int(i))
            obs = self._observe()
            info = {"final_obs": final, "_final_obs": ended}
        return obs, rewards, terminated, truncated, info

    def close_extras(self, **kwargs):
        """Stop the pool's threads."""
        self._pool = None


def reference_returns(controllers=("nfrlc", "ppc_mnn", "pd"), seeds=(0, 1, 2), **env_kwargs):
    """The return of each built-in controller on the env, acting through the same action path
    (its tau_k from the env's measurement, divided by tau_max and clipped to the box; with
    thruster actions allocated by the scenario's allocation and divided by the thrusters'
    limits), per seed. Returns {controller: [return per seed]}."""
    out: dict[str, list[float]] = {}
    for name in controllers:
        returns = []
        for seed in seeds:
            env = FunnelTrackingEnv(**env_kwargs)
            env.reset(seed=int(seed))
            allocator = None
            law = _core.make_controller(_core.controller_from_name(name))
            law.reset(env._episode.scenario)
            total, done = 0.0, False
            while not done:
                m = env.loop.measurement
                try:
                    tau = np.asarray(law.update(m.t, m))
                except RuntimeError:  # an enforced law's own funnel check on the measurement
                    tau = np.zeros(6)
                if env.config.thrusters:
                    if allocator is None:
                        vehicle = env._episode.scenario.vehicle
                        allocator = _core.ControlAllocator(
                            vehicle.thrusters, env._episode.scenario.allocation
                        )
                    f = allocator.allocate(tau)
                    c = env.config
                    action = np.clip(np.where(f >= 0, f / c.forward, -f / c.reverse), -1, 1)
                else:
                    action = np.clip(tau / env._episode.tau_max, -1.0, 1.0)
                _, reward, terminated, truncated, _ = env.step(action)
                total += reward
                done = terminated or truncated
            returns.append(total)
        out[name] = returns
    return out


register_envs()
