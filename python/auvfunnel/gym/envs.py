"""The funnel-tracking envs: :class:`FunnelTrackingEnv` (one loop) and
:class:`FunnelTrackingVectorEnv` (N loops stepped together in C++), one transition
implementation for both (the single env is its N = 1 case), and their settings
(:class:`RewardWeights`, :class:`Randomization`, :data:`ACTION_MODES`).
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
from ..scenarios import paper_scenario
from ..uncertainty import Uncertainty, draw_initial_pose, perturb

__all__ = [
    "RewardWeights",
    "Randomization",
    "FunnelTrackingEnv",
    "FunnelTrackingVectorEnv",
    "ACTION_MODES",
]


@dataclass
class RewardWeights:
    """Weights of the per-step reward (all >= 0).

    The reward of a step with action a (clipped to the box), previous action a_prev (zeros on
    an episode's first step) and the observation's rho (its first 6 entries, float32, taken as
    float64) is ``tracking * (1 - sum(rho^2) / 6) - effort * sum(a^2) / m - smoothness *
    sum((a - a_prev)^2) / m - breach_penalty * [the step left the funnel]``, m the action's
    size (6, or the number of thrusters).
    """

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
    """Draw the scenario's noise and current seed per episode (their std is the scenario's)."""


ACTION_MODES = ("auto", "wrench", "thrusters")
"""The env's action modes: ``"wrench"`` (tau / tau_max), ``"thrusters"`` (one entry per
thruster), ``"auto"`` (thrusters where the vehicle has them)."""

RENDER_MODES: list[str] = []
"""The render modes the envs implement: none (plot ``auvfunnel.Result.from_loop(env.loop)``)."""

_STATUS_NAMES = np.full(1 + max(int(v) for v in _core.Status.__members__.values()), None, object)
"""The name of each Status value (its int)."""
for _name, _value in _core.Status.__members__.items():
    _STATUS_NAMES[int(_value)] = _name
del _name, _value
_ENDS_EARLY = np.array([name not in ("running", "finished") for name in _STATUS_NAMES])
"""Per Status value: the run ended before its duration (a breach, divergence, ...)."""
_FINISHES = _STATUS_NAMES == "finished"
"""Per Status value: the run reached its duration."""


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


def _check_render_mode(render_mode) -> None:
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(
            f"render_mode: the funnel-tracking envs render nothing (metadata['render_modes'] is "
            f"{RENDER_MODES}): pass None and plot auvfunnel.Result.from_loop(env.loop) instead, "
            f"got {render_mode!r}"
        )


def _forces(config: _Config, actions: np.ndarray) -> np.ndarray:
    """Thruster forces of normalised thruster actions (rows)."""
    return np.where(actions >= 0.0, actions * config.forward, -actions * config.reverse)


class _Episode:
    """One env's loop and the constants of its episode."""

    def __init__(self, config: _Config):
        self.config = config
        self.loop = None
        self.scenario = None
        self.width0 = np.ones(6)
        self.tau_max = np.ones(6)
        self.allocation = np.zeros((6, 0))

    def reset(self, rng: np.random.Generator) -> None:
        c = self.config
        scenario = c.scenario.copy()
        r = c.randomization
        if r.uncertainty is not None:
            scenario = perturb(scenario, r.uncertainty, int(rng.integers(2**63)))
        if r.environment_seed:
            scenario.environment.seed = int(rng.integers(2**63))
        if r.initial_pose_fraction is not None:
            scenario.q0 = draw_initial_pose(scenario, rng, r.initial_pose_fraction)
        self.scenario = scenario
        self.loop = _core.ClosedLoop(scenario, _core.ExternalController("agent"))
        self.loop.start_external()
        m = self.loop.measurement
        self.width0 = np.asarray(m.eta_upper) - np.asarray(m.eta_lower)
        self.tau_max = np.asarray(scenario.vehicle.tau_max)
        # B of this episode's vehicle (its own: a perturbed or another vehicle has its own)
        self.allocation = np.asarray(self.loop.thruster_allocation_matrix)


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
    """The reward of each row (:class:`RewardWeights`' formula)."""
    w = config.reward
    rho = obs[:, :6].astype(np.float64)
    # means of rows as sum / count (what np.mean computes, without its per-call overhead)
    r = w.tracking * (1.0 - np.add.reduce(rho * rho, axis=1) / rho.shape[1])
    r -= w.effort * (np.add.reduce(actions * actions, axis=1) / actions.shape[1])
    change = actions - previous
    r -= w.smoothness * (np.add.reduce(change * change, axis=1) / actions.shape[1])
    return r - w.breach_penalty * breached_now


class _Envs:
    """N envs' episode state and THE transition of the funnel-tracking task: the single env
    is the N = 1 case, the vector env the N-env case with autoreset around it.

    ``apply(loops, commands, active, thrusters)`` advances the active loops one control period
    and returns (their statuses as ints, whether each has left its funnel so far): a loop's own
    ``apply`` for the single env, the :class:`LoopPool` for the vector env (the same numbers,
    tested bit for bit). Everything else of a step (the commands, the observation's previous
    wrench with each env's own allocation matrix, the reward, terminated and truncated, the
    info's t and status) is computed here, once for both envs.
    """

    def __init__(self, config: _Config, n: int, observation_size: int, apply):
        self.config = config
        self.n = n
        self.apply = apply
        self.episodes = [_Episode(config) for _ in range(n)]
        self.loops: list = [None] * n
        self.obs = np.zeros((n, observation_size), np.float32)
        self.previous = np.zeros((n, config.action_size))
        self.previous_wrench = np.zeros((n, 6))
        self.widths = np.ones((n, 6))
        self.tau_max = np.ones((n, 6))
        self.done = np.zeros(n, dtype=bool)
        self.every = np.ones(n, dtype=bool)
        self.time = np.zeros(n)
        self.codes = np.zeros(n, dtype=np.intp)
        """Each env's Status (as its int) after its last reset or step."""
        # the envs' allocation matrices, one per distinct matrix, and which one each env has
        self.matrices: list[np.ndarray] = []
        self.matrix_of = np.zeros(n, dtype=np.intp)

    def reset_one(self, i: int, rng: np.random.Generator) -> None:
        """Start env i's episode (its random parts from ``rng``)."""
        episode = self.episodes[i]
        episode.reset(rng)
        self.loops[i] = episode.loop
        self.tau_max[i] = episode.tau_max
        self.previous[i] = 0.0
        self.previous_wrench[i] = 0.0
        self.widths[i] = episode.width0
        self.done[i] = False
        self.time[i] = episode.loop.time
        self.codes[i] = int(episode.loop.status.status)
        if self.config.thrusters:
            self._set_matrix(i, episode.allocation)

    def _set_matrix(self, i: int, matrix: np.ndarray) -> None:
        for k, known in enumerate(self.matrices):
            if np.array_equal(known, matrix):
                self.matrix_of[i] = k
                return
        self.matrices.append(matrix)
        self.matrix_of[i] = len(self.matrices) - 1
        if len(self.matrices) > 2 * self.n:  # forget the matrices no env has any more
            in_use = np.unique(self.matrix_of)
            self.matrices = [self.matrices[k] for k in in_use]
            self.matrix_of = np.searchsorted(in_use, self.matrix_of).astype(np.intp)

    def observe(self) -> np.ndarray:
        """Write every env's observation into :attr:`obs` (C++) and return it (not a copy)."""
        _core.write_observations(
            self.loops, self.previous_wrench, self.config.observation, self.widths, self.obs
        )
        return self.obs

    def wrenches(self, forces: np.ndarray) -> np.ndarray:
        """B_i f_i / tau_max_i of each row, clipped to +-1, with each env's own B_i."""
        if len(self.matrices) == 1:
            wrench = forces @ self.matrices[0].T
        else:
            wrench = np.empty((self.n, 6))
            for k in np.unique(self.matrix_of):
                rows = self.matrix_of == k
                wrench[rows] = (forces @ self.matrices[k].T)[rows]
        return np.clip(wrench / self.tau_max, -1.0, 1.0)

    def step(self, a: np.ndarray, active: np.ndarray | None = None):
        """One control period of the active envs (None: all) with the (checked, clipped)
        actions ``a``: (observations (a view of :attr:`obs`), rewards, terminated, truncated);
        an inactive env's reward is 0 and its flags False."""
        c = self.config
        every = active is None
        if every:
            active = self.every
        if c.thrusters:
            forces = _forces(c, a)
            status, breached = self.apply(self.loops, forces, active, True)
            wrench = self.wrenches(forces)
        else:
            status, breached = self.apply(self.loops, a * self.tau_max, active, False)
            wrench = a
        if every:
            self.previous_wrench[:] = wrench
        else:
            self.previous_wrench[active] = wrench[active]
        obs = self.observe()
        rewards = _rewards(c, obs, a, self.previous, breached if every else breached & active)
        terminated = breached | _ENDS_EARLY[status]
        truncated = _FINISHES[status] & ~terminated
        if every:
            self.previous[:] = a
            for i, loop in enumerate(self.loops):
                self.time[i] = loop.time
            self.codes[:] = status
        else:
            terminated &= active
            truncated &= active
            rewards[~active] = 0.0
            self.previous[active] = a[active]
            for i in np.flatnonzero(active):
                self.time[i] = self.loops[i].time
            self.codes[active] = status[active]
        self.done = terminated | truncated
        return obs, rewards, terminated, truncated


def _apply_one(loops: list, commands: np.ndarray, active: np.ndarray, thrusters: bool):
    """The single env's ``apply``: its one loop (always active), directly (no thread pool)."""
    loop = loops[0]
    status = loop.apply_thrusters(commands[0]) if thrusters else loop.apply(commands[0])
    return np.array([int(status)]), np.array([loop.first_breach_time >= 0.0])


class FunnelTrackingEnv(gymnasium.Env):
    """The funnel-tracking task of Elhaki et al. (2021) on one closed loop of an AUV.

    ## Description

    A 6-DOF underwater vehicle must track a reference trajectory q_d(t) while every error
    e = q - q_d stays inside its prescribed-performance funnel eta_l(t) < e < eta_u(t), which
    narrows from its width at t = 0 to a steady-state width (docs/spec.md §1, §2). The agent
    replaces the funnel controller of the paper's digital loop: one env step is one control
    period (``control_period``, default 50 ms: 20 Hz), over which its action is held while the
    plant is integrated by RK4 at the scenario's ``dt`` (docs/spec.md §3). The default task is
    the paper's Scenario 1; any :class:`auvfunnel.Scenario` (vehicle, trajectory, disturbance,
    current, measurement noise and delay) can be given.

    ## Action Space

    ``Box(-1, 1, (6,), float32)``, the wrench over its limits: tau = action * tau_max (the
    vehicle's generalized-force limits: surge, sway, heave forces in N, roll, pitch, yaw moments
    in N m; a thruster-driven vehicle allocates tau to its thrusters). With ``action=
    "thrusters"`` (which ``"auto"`` picks where the vehicle has thrusters) it is
    ``Box(-1, 1, (n,), float32)``, one entry per thruster: f_i = a_i * max_forward_i for
    a_i >= 0 and a_i * |max_reverse_i| below (no allocation). Actions outside the box are
    clipped; NaN/inf or a wrong shape raise ``ValueError``.

    ## Observation Space

    ``Box`` of float32, 30 entries (36 where ``Scenario.measure_velocity``), every one bounded
    (:class:`auvfunnel.ObservationSettings` sets the limits). The measurement carries the
    scenario's noise and delay; with sensors and ``scenario.navigation = "filter"`` it is the
    navigation filter's estimate (docs/spec.md §15: the agent observes what a vehicle knows,
    while the breach penalty and the end of an episode follow the true error).

    | Index | Observation | Min | Max |
    |-------|-------------|-----|-----|
    | 0-5 | rho: the error's place in its funnel (below) | -rho_limit | rho_limit |
    | 6-11 | the funnel's width over its width at t = 0 | 0 | 1 |
    | 12-14 | the measured position / 100 m | -10 | 10 |
    | 15-17 | the measured roll, pitch, yaw [rad], wrapped | -pi | pi |
    | 18-23 | q_d_dot, the reference's rate [m/s, rad/s] | -rate_limit | rate_limit |
    | 24-29 | the previous action (thruster actions: B f / tau_max) | -1 | 1 |
    | 30-35 | the measured body velocity nu (``measure_velocity``) | -rate_limit | rate_limit |

    rho = (e - (eta_u + eta_l)/2) / ((eta_u - eta_l)/2) per axis, -1..1 inside the funnel,
    clipped to +-rho_limit (1.5); rate_limit is 10 by default; every entry is clipped to its
    bounds. With thruster actions entries 24-29 are the previous commanded wrench
    B f / tau_max (B the allocation matrix of the episode's vehicle), clipped to +-1.

    ## Rewards

    Per step, with a the clipped action, a_prev the previous one (zeros on an episode's first
    step), rho the observation's entries 0-5 (float32, as float64) and m the action's size
    (:class:`RewardWeights`, defaults 1, 0.05, 0.05, 10):

        r = tracking * (1 - sum(rho^2) / 6)
            - effort * sum(a^2) / m
            - smoothness * sum((a - a_prev)^2) / m
            - breach_penalty * [this step left the funnel]

    A step on the funnel's centre line with no effort earns ``tracking`` (1): the return of an
    episode that keeps the funnel for Scenario 1's 100 s at 20 Hz is near 2,000.

    ## Starting State

    The scenario's initial pose q0 and velocity nu0 (Scenario 1: q0 inside the funnel, at rest).
    ``reset(seed=...)`` seeds ``np_random`` and from it every random part: the seed of the
    scenario's noise and current generators (``Randomization.environment_seed``) and, with
    :class:`Randomization`, an initial pose drawn inside the funnel at t = 0
    (``initial_pose_fraction`` of its half-width around its middle) and a perturbed plant
    (``uncertainty``: :class:`auvfunnel.Uncertainty`). Equal seeds give equal episodes.

    ## Episode End

    1. Termination: an error leaves its funnel (checked at every ``dt`` step of the plant; the
       step earns the ``- breach_penalty``).
    2. Termination: the run ends otherwise early (divergence, singular attitude).
    3. Truncation: the scenario's duration is reached (2,000 steps for Scenario 1's 100 s at
       20 Hz).

    ``step`` after the end without ``reset`` raises ``RuntimeError``. ``info`` holds ``t``
    (the loop's time, s) and ``status`` (the name of its :class:`auvfunnel.Status`) after every
    reset and step.

    ## Arguments

    ```python
    import gymnasium as gym
    import auvfunnel as af
    import auvfunnel.gym  # registers the ids
    env = gym.make("auvfunnel/FunnelTracking-v1", scenario=af.vehicle_scenario("bluerov2_heavy"))
    ```

    | Parameter | Type | Default | Description |
    |-----------|------|---------|-------------|
    | `scenario` | `Scenario` | Scenario 1 | the task: vehicle, trajectory, funnel, duration, ... |
    | `control_period` | float | `0.05` | one env step [s], a whole multiple of `dt` |
    | `reward` | `RewardWeights` | its defaults | the reward's weights |
    | `randomization` | `Randomization` | its defaults | what `reset` draws from `np_random` |
    | `observation` | `ObservationSettings` | its defaults | the observation's limits |
    | `render_mode` | None | `None` | nothing renders: any other value raises `ValueError` |
    | `action` | str | `"auto"` (v0: `"wrench"`) | one of `ACTION_MODES` |
    | `record` | bool | `True` | record one sample per step in `env.loop` |

    ``record=True`` keeps one sample per step for ``auvfunnel.Result.from_loop(env.loop)``;
    ``False`` records the episode's first and last samples only and steps faster (the
    observations and rewards are the same).

    ## Vectorized environment

    ``gym.make_vec("auvfunnel/FunnelTracking-v1", num_envs=64,
    vectorization_mode="vector_entry_point")`` gives :class:`FunnelTrackingVectorEnv`: the
    loops stepped together in C++, the numbers of N single envs.

    ## Version History

    * v1: the default action of a thruster-driven vehicle is one entry per thruster
      (``action="auto"``); the task is otherwise v0's.
    * v0: initial version; the action is the wrench over its limits for every vehicle
      (``action="wrench"``, allocated to the thrusters of a thruster-driven vehicle).
    """

    metadata = {"render_modes": RENDER_MODES}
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
        _check_render_mode(render_mode)
        self.render_mode = render_mode
        """Always None: the env renders nothing."""
        self.config = _config(
            scenario, control_period, reward, randomization, observation, action, record
        )
        """The env's settings (scenario, control period, reward, randomization, observation)."""
        self.action_space = spaces.Box(-1.0, 1.0, (self.config.action_size,), np.float32)
        """Box(-1, 1, (6,)): tau / tau_max; or (n,): thruster forces over their limits."""
        self.observation_space = _observation_space(self.config)
        """Box of the 30 (36 with nu) bounded float32 entries."""
        self._envs = _Envs(self.config, 1, self.observation_space.shape[0], _apply_one)
        self._done = True

    @property
    def loop(self) -> _core.ClosedLoop:
        """The episode's ClosedLoop (driven externally)."""
        return self._envs.loops[0]

    @property
    def _episode(self) -> _Episode:
        return self._envs.episodes[0]

    def _info(self) -> dict[str, Any]:
        return {"t": float(self._envs.time[0]), "status": _STATUS_NAMES[self._envs.codes[0]]}

    def reset(self, *, seed=None, options=None):
        """Start an episode (``seed`` seeds ``np_random`` and every random part of it);
        (observation, info with ``t`` and ``status``)."""
        super().reset(seed=seed)
        self._envs.reset_one(0, self.np_random)
        self._done = False
        return self._envs.observe()[0].copy(), self._info()

    def step(self, action):
        """Hold the action over one control period; (obs, reward, terminated, truncated, info
        with ``t`` and ``status``)."""
        if self._done:
            raise RuntimeError("step() after the episode ended: call reset() first")
        a = _check_actions(action, None, self.config.action_size)
        obs, rewards, terminated, truncated = self._envs.step(a[None])
        self._done = bool(self._envs.done[0])
        return (
            obs[0].copy(),
            float(rewards[0]),
            bool(terminated[0]),
            bool(truncated[0]),
            self._info(),
        )


class FunnelTrackingVectorEnv(gymnasium.vector.VectorEnv):
    """``num_envs`` funnel-tracking envs stepped together in C++ on threads (GIL released).

    The task is :class:`FunnelTrackingEnv`'s, computed by the same code (the single env is
    its N = 1 case). Env i is seeded with ``seed + i`` at ``reset(seed=seed)`` (as gymnasium's
    SyncVectorEnv does), so it gives the numbers of a single :class:`FunnelTrackingEnv` reset
    with that seed. Autoreset mode NEXT_STEP (default): the step after an env's episode ended
    resets it (its action ignored, reward 0, terminated and truncated False). With
    ``autoreset_mode=AutoresetMode.SAME_STEP`` an ended env is reset within the same step: the
    returned observation is the new episode's first, the last one is in ``info["final_obs"]``
    and the last step's info in ``info["final_info"]``, as gymnasium's own vector envs give them.
    ``info`` holds ``t`` (float array) and ``status`` (array of status names) of every env, with
    the masks ``_t`` and ``_status`` (gymnasium's vector info convention). ``threads``
    (default: the CPU count). ``record`` (default False, for speed: the loops record only their
    first and last samples; the observations are the same either way). ``batch`` (default
    True): the plants of the envs advance in SIMD lanes, ``batch_lane_width()`` envs at a time
    (:func:`apply_batch`), with the numbers of one env at a time (``batch=False``).
    ``render_mode``: None only (no rendering).
    """

    metadata = {
        "render_modes": RENDER_MODES,
        "autoreset_mode": gymnasium.vector.AutoresetMode.NEXT_STEP,
    }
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
        _check_render_mode(render_mode)
        self.render_mode = render_mode
        """Always None: the envs render nothing."""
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
        self._pool = _core.LoopPool(
            max(1, min(threads or os.cpu_count() or 1, self.num_envs)), bool(batch)
        )
        self._envs = _Envs(
            self.config, self.num_envs, self.single_observation_space.shape[0], self._apply
        )
        self._rngs = [np.random.default_rng() for _ in range(self.num_envs)]
        self._started = False

    def _apply(self, loops: list, commands: np.ndarray, active: np.ndarray, thrusters: bool):
        if thrusters:
            return self._pool.apply_thrusters(loops, commands, active)
        return self._pool.apply(loops, commands, active)

    @property
    def _loops(self) -> list:
        return self._envs.loops

    def _info(self) -> dict[str, Any]:
        e = self._envs
        return {
            "t": e.time.copy(),
            "_t": e.every.copy(),
            "status": _STATUS_NAMES[e.codes],
            "_status": e.every.copy(),
        }

    def reset(self, *, seed=None, options=None):
        """Start every env's episode (env i seeded with seed + i); (observations, info with
        ``t`` and ``status``)."""
        if seed is not None:
            seeds = [seed + i for i in range(self.num_envs)] if isinstance(seed, int) else seed
            self._rngs = [np.random.default_rng(s) for s in seeds]
        for i in range(self.num_envs):
            self._envs.reset_one(i, self._rngs[i])
        self._started = True
        return self._envs.observe().copy(), self._info()

    def step(self, actions):
        """Step every env one control period (C++ threads, GIL released), with autoreset."""
        if not self._started:
            raise RuntimeError("step() before reset()")
        e = self._envs
        a = _check_actions(actions, self.num_envs, self.config.action_size)
        resetting = e.done.copy()
        for i in np.flatnonzero(resetting):
            e.reset_one(int(i), self._rngs[i])
        obs, rewards, terminated, truncated = e.step(a, ~resetting if resetting.any() else None)
        if not (self._same_step and e.done.any()):
            return obs.copy(), rewards, terminated, truncated, self._info()
        ended = e.done.copy()
        final_obs = np.full(self.num_envs, None, dtype=object)
        final_status = np.full(self.num_envs, None, dtype=object)
        final_t = np.zeros(self.num_envs)
        for i in np.flatnonzero(ended):
            final_obs[i] = obs[i].copy()
            final_t[i], final_status[i] = e.time[i], _STATUS_NAMES[e.codes[i]]
            e.reset_one(int(i), self._rngs[i])
        info = {
            "final_obs": final_obs,
            "_final_obs": ended,
            "final_info": {
                "t": final_t,
                "_t": ended.copy(),
                "status": final_status,
                "_status": ended.copy(),
            },
            "_final_info": ended.copy(),
            **self._info(),
        }
        return e.observe().copy(), rewards, terminated, truncated, info

    def close_extras(self, **kwargs):
        """Stop the pool's threads."""
        self._pool = None
