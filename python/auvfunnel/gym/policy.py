"""Scoring a trained policy: an ``obs -> action`` policy of the funnel-tracking env (a
Stable-Baselines3 model or any callable) as an :class:`auvfunnel.Controller`, so that
:func:`auvfunnel.simulate`, :func:`auvfunnel.compare` and the sweeps run it like any other law.

* :class:`PolicyController`: at every sample of the digital loop it builds the observation the
  env would give there, calls the policy, and turns its action into tau as the env does;
* :func:`load_policy`: a Stable-Baselines3 ``.zip`` (PPO, SAC, TD3, A2C, DDPG: the algorithm
  read from the file) as a :class:`PolicyController`;
* :func:`check_policy`: refuses, with a message saying what to change, a policy whose spaces
  are not the env's for a scenario, or a scenario it cannot fly (no ``control_period``, another
  one than the policy's).

The contract (that of ``auvfunnel/FunnelTracking-v0/v1`` with ``action="wrench"``)::

    scenario.control_period = 0.05                  # the env step the policy acts at
    controller = load_policy("ppo.zip")             # or PolicyController(lambda obs: ...)
    result = af.simulate(scenario, controller)

At the sample t_k the observation is the env's (:class:`FunnelTrackingEnv`'s docstring): rho,
the funnel width over its width at t = 0, the measured pose, q_d_dot, the previous (clipped)
action and, with ``Scenario.measure_velocity``, nu; each entry computed as
``auvfunnel::write_observation`` computes it (in double, clipped as its ``std::min``/``std::max``
do, then rounded to float32), from the same :class:`auvfunnel.Measurement`. The action is
checked and clipped to [-1, 1] by the env's own function and tau_k = action * tau_max is held
over the period, saturated by the loop as the env's ``apply`` saturates it. Equal to the env
bit for bit (``tests/api/test_policy_controller.py``).
"""

from __future__ import annotations

import importlib
import io
import json
import math
import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Union

import numpy as np

from .. import _core
from ..controllers import Controller, _rebuild
from .envs import _check_actions, _config, _observation_space

__all__ = ["ALGORITHMS", "Policy", "PolicyController", "check_policy", "load_policy"]

ALGORITHMS = ("PPO", "SAC", "TD3", "A2C", "DDPG")
"""The Stable-Baselines3 algorithms :func:`load_policy` recognises in a ``.zip``."""

Policy = Union[Callable[[np.ndarray], Any], Any]
"""An SB3 model (anything with ``predict(obs, deterministic=True) -> (action, state)``) or a
callable ``obs -> action`` (obs: float32 array of 30 or 36 entries; action: 6 numbers)."""

ACTION_SIZE = 6
"""Entries of the action a :class:`PolicyController` flies: tau / tau_max."""


def _clipped(value: Any, limit: float) -> np.ndarray:
    """``auvfunnel::write_observation``'s ``clipped``: max(-limit, min(limit, value)) in
    double with std::min/std::max's comparisons (NaN becomes +limit), before the float32
    rounding."""
    inner = np.where(value < limit, value, limit)
    return np.where(-limit < inner, inner, -limit)


def _is_sb3(policy: Any) -> bool:
    """True for a Stable-Baselines3 (or sb3-contrib) model, saved and loaded as a file."""
    base = sys.modules.get("stable_baselines3.common.base_class")  # no model without it
    return base is not None and isinstance(policy, base.BaseAlgorithm)


@dataclass
class _SavedModel:
    """An SB3 model as the bytes of its ``.zip`` (how a :class:`PolicyController` holding
    one pickles: torch modules are saved by SB3's own ``save``, not by pickle)."""

    module: str
    qualname: str
    data: bytes

    @classmethod
    def of(cls, model: Any) -> _SavedModel:
        buffer = io.BytesIO()
        model.save(buffer)
        kind = type(model)
        return cls(kind.__module__, kind.__qualname__, buffer.getvalue())

    def load(self) -> Any:
        kind = importlib.import_module(self.module)
        for part in self.qualname.split("."):
            kind = getattr(kind, part)
        return kind.load(io.BytesIO(self.data), device="cpu")


_SETTINGS = ("rho_limit", "position_scale", "rate_limit")
"""The fields of :class:`auvfunnel.ObservationSettings` (which does not pickle itself)."""


def _settings(values: dict[str, float]) -> _core.ObservationSettings:
    settings = _core.ObservationSettings()
    for key, value in values.items():
        setattr(settings, key, value)
    return settings


def _rebuild_policy_controller(cls: type, state: dict[str, Any]) -> PolicyController:
    state = {**state, "observation": _settings(state["observation"])}
    if isinstance(state.get("policy"), _SavedModel):
        state["policy"] = state["policy"].load()
    return _rebuild(cls, state)


class PolicyController(Controller):
    """A policy of the funnel-tracking env flown as a controller in the digital loop.

    ``policy``: a Stable-Baselines3 model (``predict(obs, deterministic=...)``) or any
    callable ``obs -> action``. At every sample (every ``Scenario.control_period``)
    :meth:`update` builds the env's observation of that sample (:meth:`observe`), calls the
    policy and returns ``tau = clip(action, -1, 1) * tau_max`` (:meth:`tau_of`): the numbers of
    ``FunnelTrackingEnv(scenario, control_period, observation=observation, action="wrench")``
    stepped with the same policy.

    Arguments:

    * ``observation``: the env's :class:`auvfunnel.ObservationSettings` the policy was trained
      with (None: the defaults, as the env's).
    * ``control_period``: the env step the policy acts at [s]; :func:`check_policy` refuses a
      scenario with another ``control_period`` (None: any period > 0).
    * ``name``: what :meth:`name` returns (results and tables).
    * ``deterministic``: passed to an SB3 model's ``predict`` (True: the mean action).
    * ``stop_at_breach``: end a run at its first funnel breach (:meth:`enforces_funnel`), as
      the env ends its episode; False (default): the breach is in the metrics and the run goes on.
    * ``record``: keep each sample's observation and clipped action in :attr:`observations`
      and :attr:`actions` (reset by :meth:`reset`).

    Pickles (the ``processes`` and ``dask`` backends) when the policy does; an SB3 model is
    pickled as the bytes of its ``save`` and loaded back on the CPU. A deep copy (one per run of
    ``compare``/``sweep``) is such a round trip too.
    """

    def __init__(
        self,
        policy: Policy,
        observation: _core.ObservationSettings | None = None,
        *,
        control_period: float | None = 0.05,
        name: str = "policy",
        deterministic: bool = True,
        stop_at_breach: bool = False,
        record: bool = False,
    ) -> None:
        super().__init__()
        if not (callable(policy) or hasattr(policy, "predict")):
            raise TypeError(
                "policy: expected a Stable-Baselines3 model (with predict(obs, deterministic)) "
                f"or a callable obs -> action, got {type(policy).__name__}"
            )
        if observation is not None and not isinstance(observation, _core.ObservationSettings):
            raise TypeError(
                "observation: expected an auvfunnel.ObservationSettings (the env's "
                f"observation=), got {type(observation).__name__}"
            )
        if control_period is not None and not (
            math.isfinite(float(control_period)) and float(control_period) > 0.0
        ):
            raise ValueError(
                f"control_period: must be > 0 (the env step the policy acts at) or None, got "
                f"{control_period!r}"
            )
        if not isinstance(name, str) or not name:
            raise ValueError(f"name: expected a non-empty string, got {name!r}")
        self.policy = policy
        """The policy (an SB3 model or a callable)."""
        self.observation = _settings(
            {} if observation is None else {key: getattr(observation, key) for key in _SETTINGS}
        )
        """The observation's settings (the env's ``observation=``)."""
        self.control_period = None if control_period is None else float(control_period)
        """The env step the policy acts at [s] (None: any)."""
        self.deterministic = bool(deterministic)
        """Passed to an SB3 model's ``predict``."""
        self.stop_at_breach = bool(stop_at_breach)
        """End runs at the first funnel breach."""
        self.record = bool(record)
        """Keep :attr:`observations` and :attr:`actions`."""
        self.observations: list[np.ndarray] = []
        """Each sample's observation (float32) since the last :meth:`reset`, with ``record``."""
        self.actions: list[np.ndarray] = []
        """Each sample's action as the env takes it (float64, clipped), with ``record``."""
        self._name = name
        self._size = 0
        self._velocity = False
        self._limits = np.zeros(0)
        self._tau_max = np.ones(ACTION_SIZE)
        self._width0: np.ndarray | None = None
        self._previous = np.zeros(ACTION_SIZE)

    # -- the controller interface ----------------------------------------------------------

    def name(self) -> str:
        """The name given at construction (default ``"policy"``)."""
        return self._name

    def enforces_funnel(self) -> bool:
        """``stop_at_breach``: end the run at the first breach, as the env's episode ends."""
        return self.stop_at_breach

    def reset(self, scenario: _core.Scenario) -> None:
        """Check the policy against ``scenario`` (:func:`check_policy`: ValueError before any
        step) and start a run: the previous action zeros, the funnel's initial width taken at
        the first sample."""
        check_policy(self, scenario)
        self._velocity = bool(scenario.measure_velocity)
        self._size = _core.ObservationSettings.size(self._velocity)
        o = self.observation
        self._limits = np.concatenate(
            [
                np.full(6, o.rho_limit),  # rho
                np.ones(6),  # the width ratio
                np.full(3, 10.0),  # the position over position_scale
                np.full(3, np.inf),  # (the angles: wrapped, not clipped)
                np.full(6, o.rate_limit),  # q_d_dot
                np.ones(6),  # the previous action
                np.full(6, o.rate_limit) if self._velocity else [],  # nu
            ]
        )
        self._tau_max = np.array(scenario.vehicle.tau_max, dtype=np.float64)
        self._width0 = None
        self._previous = np.zeros(ACTION_SIZE)
        self.observations = []
        self.actions = []

    def update(self, t: float, m: _core.Measurement) -> np.ndarray:
        """tau_k of the sample t: the env's observation of ``m``, the policy's action, the
        env's clipping and scaling."""
        obs = self.observe(m)
        action = self.act(obs)
        tau = self.tau_of(action)
        if self.record:
            self.observations.append(obs)
            self.actions.append(self._previous.copy())
        return tau

    # -- the env's observation and action ----------------------------------------------------

    def observe(self, m: _core.Measurement) -> np.ndarray:
        """The env's observation (float32, 30 or 36 entries) of the measurement ``m``, with the
        previous action of this run: ``auvfunnel::write_observation``'s arithmetic, entry by
        entry. The first call of a run takes the funnel's width at t = 0 from ``m``."""
        if self._size == 0:
            raise RuntimeError("PolicyController.observe() before reset(scenario)")
        q = np.asarray(m.q, dtype=np.float64)
        lower = np.asarray(m.eta_lower, dtype=np.float64)
        upper = np.asarray(m.eta_upper, dtype=np.float64)
        if self._width0 is None:
            self._width0 = upper - lower  # the env's episode.width0 (its first measurement)
        e = q - np.asarray(m.q_desired, dtype=np.float64)
        half = 0.5 * (upper - lower)
        raw = np.zeros(self._size)  # in double, each entry clipped to its own limit below
        raw[0:6] = (e - 0.5 * (upper + lower)) / half
        raw[6:12] = (upper - lower) / self._width0
        raw[12:15] = q[:3] / self.observation.position_scale
        raw[18:24] = np.asarray(m.q_desired_dot, dtype=np.float64)
        raw[24:30] = self._previous
        if self._velocity:
            raw[30:36] = np.asarray(m.nu, dtype=np.float64)
        out = _clipped(raw, self._limits).astype(np.float32)
        # the angles, wrapped and not clipped: the C++ calls glibc's sin, cos and atan2, which
        # math.* are (NumPy's own loops gave the same float32 entries in the tests, but need not)
        out[15:18] = [math.atan2(math.sin(a), math.cos(a)) for a in q[3:].tolist()]
        return out

    def act(self, obs: np.ndarray) -> Any:
        """The policy's action for ``obs`` (an SB3 model's ``predict``, else ``policy(obs)``),
        as the policy returns it."""
        predict = getattr(self.policy, "predict", None)
        if predict is not None:
            action, _ = predict(obs, deterministic=self.deterministic)
            return action
        return self.policy(obs)

    def tau_of(self, action: Any) -> np.ndarray:
        """tau of an action as the env applies it: checked (shape (6,), finite: ValueError
        otherwise) and clipped to [-1, 1] by the env's own function, times tau_max; the
        clipped action is the next observation's previous action."""
        a = _check_actions(action, None, ACTION_SIZE)
        self._previous = a
        return a * self._tau_max

    # -- pickling -----------------------------------------------------------------------------

    def __reduce_ex__(self, protocol: Any) -> tuple:
        state = dict(self.__dict__)
        state["observation"] = {key: getattr(self.observation, key) for key in _SETTINGS}
        if _is_sb3(self.policy):
            state["policy"] = _SavedModel.of(self.policy)
        return (_rebuild_policy_controller, (type(self), state))

    def __repr__(self) -> str:
        return (
            f"PolicyController({type(self.policy).__name__}, name={self._name!r}, "
            f"control_period={self.control_period!r})"
        )


# -- the checks ---------------------------------------------------------------------------------


def _space_of(policy: Any, which: str) -> Any:
    """The policy's declared ``observation_space``/``action_space`` (a Box), or None."""
    space = getattr(policy, which, None)
    return space if hasattr(space, "shape") else None


def _bounds_problem(space: Any, low: np.ndarray, high: np.ndarray) -> str | None:
    """Where a declared Box's bounds differ from the env's (None: they agree)."""
    if not (hasattr(space, "low") and hasattr(space, "high")):
        return None
    given_low = np.broadcast_to(np.asarray(space.low, dtype=np.float64), low.shape)
    given_high = np.broadcast_to(np.asarray(space.high, dtype=np.float64), high.shape)
    bad = np.flatnonzero((given_low != low) | (given_high != high))
    if bad.size == 0:
        return None
    i = int(bad[0])
    return (
        f"entry {i} (of {bad.size} that differ): the policy's bounds are "
        f"[{given_low[i]:g}, {given_high[i]:g}], the env's [{low[i]:g}, {high[i]:g}]"
    )


def _observation_hint(given: tuple, velocity: bool) -> str:
    size = _core.ObservationSettings.size
    if given == (size(True),) and not velocity:
        return (
            f"; {size(True)} entries is the observation with the measured velocity: set "
            "scenario.measure_velocity = True"
        )
    if given == (size(False),) and velocity:
        return (
            f"; {size(False)} entries is the observation without the velocity: set "
            "scenario.measure_velocity = False"
        )
    return ""


def check_policy(
    controller_or_policy: PolicyController | Policy,
    scenario: _core.Scenario,
    **options: Any,
) -> PolicyController:
    """Raise ValueError, before any run, when the policy cannot fly ``scenario`` as the env
    would; returns the :class:`PolicyController` (``controller_or_policy`` itself, or a new
    one of the policy with ``options``, :class:`PolicyController`'s keyword arguments).

    Checked: ``scenario.control_period`` > 0 (the env steps: ``ValueError`` saying what to
    set) and the policy's own ``control_period``; the env's settings for the scenario (a whole
    multiple of ``dt``, valid ObservationSettings); the policy's observation space (shape and
    bounds) against the env's for the scenario (30 entries, 36 with
    ``Scenario.measure_velocity``); its action space against ``Box(-1, 1, (6,))``. A policy
    that declares no spaces (a plain callable) is called once with the observation in the
    middle of the env's box and its action's shape checked; an exception there is reported as
    the ValueError, naming the observation's shape.
    """
    if isinstance(controller_or_policy, PolicyController):
        if options:
            raise TypeError(
                f"check_policy: options ({', '.join(options)}) are for a policy, not for a "
                "PolicyController (it has its own)"
            )
        controller = controller_or_policy
    else:
        controller = PolicyController(controller_or_policy, **options)
    if not isinstance(scenario, _core.Scenario):
        raise TypeError(f"scenario: expected an auvfunnel.Scenario, got {type(scenario).__name__}")
    period = float(scenario.control_period)
    wanted = controller.control_period
    if period <= 0.0:
        to_set = wanted if wanted is not None else "the env's control_period (default 0.05)"
        raise ValueError(
            f"scenario.control_period is {period:g} (the continuous mode, or every dt for a "
            f"controller): a policy acts once per env step; set scenario.control_period = "
            f"{to_set} (s), the period it was trained at"
        )
    if wanted is not None and period != wanted:
        raise ValueError(
            f"scenario.control_period is {period:g} s but the policy acts every {wanted:g} s "
            f"(PolicyController(control_period={wanted:g})): set scenario.control_period = "
            f"{wanted:g}, or pass control_period={period:g} (None: any) if it was trained at "
            f"{period:g} s"
        )
    # the env's own settings for this scenario (validation included) and its spaces
    config = _config(scenario, period, None, None, controller.observation, "wrench", False)
    env_obs = _observation_space(config)
    velocity = bool(scenario.measure_velocity)
    policy = controller.policy
    expected_obs = tuple(env_obs.shape)
    obs_space = _space_of(policy, "observation_space")
    if obs_space is not None:
        given = tuple(obs_space.shape)
        if given != expected_obs:
            raise ValueError(
                f"policy: its observation shape is {given}, the env's for this scenario is "
                f"{expected_obs}{_observation_hint(given, velocity)}"
            )
        low = env_obs.low.astype(np.float64)
        high = env_obs.high.astype(np.float64)
        problem = _bounds_problem(obs_space, low, high)
        if problem is not None:
            o = controller.observation
            raise ValueError(
                f"policy: its observation bounds are not the env's for this scenario ({problem})"
                f"; pass the ObservationSettings it was trained with as observation= (here "
                f"rho_limit = {o.rho_limit:g}, rate_limit = {o.rate_limit:g})"
            )
    expected_action = (ACTION_SIZE,)
    thrusters = len(list(scenario.vehicle.thrusters))
    act_space = _space_of(policy, "action_space")
    if act_space is not None:
        given = tuple(act_space.shape)
        if given != expected_action:
            hint = ""
            if thrusters and given == (thrusters,):
                hint = (
                    f": {thrusters} entries is one per thruster of this vehicle (the env's "
                    "action='thrusters', v1's default for it), which a controller cannot fly "
                    "exactly (its tau is allocated by the loop); train with action='wrench' "
                    "(auvfunnel/FunnelTracking-v0) or score it in FunnelTrackingEnv itself"
                )
            raise ValueError(
                f"policy: its action shape is {given}, a PolicyController flies the env's "
                f"action='wrench' of shape {expected_action} (tau / tau_max){hint}"
            )
        problem = _bounds_problem(act_space, -np.ones(ACTION_SIZE), np.ones(ACTION_SIZE))
        if problem is not None:
            raise ValueError(
                f"policy: its action bounds are not the env's Box(-1, 1, (6,)) ({problem})"
            )
    if obs_space is None or act_space is None:
        probe = (0.5 * (env_obs.low.astype(np.float64) + env_obs.high)).astype(np.float32)
        try:
            action = controller.act(probe)
        except Exception as error:  # noqa: BLE001 - any failure of the policy on the env's shape
            raise ValueError(
                f"policy: calling it with an observation of the env's shape {expected_obs} "
                f"(this scenario's) raised {type(error).__name__}: {error}"
            ) from error
        given = np.shape(action)
        if given != expected_action:
            raise ValueError(
                f"policy: it returned an action of shape {given} for an observation of shape "
                f"{expected_obs}; the env's action has shape {expected_action} (tau / tau_max)"
            )
    return controller


# -- loading a Stable-Baselines3 zip -----------------------------------------------------------


def _algorithm_class(name: str) -> Any:
    try:
        import stable_baselines3
    except ImportError as error:
        raise ImportError(
            "load_policy needs stable-baselines3: pip install stable-baselines3"
        ) from error
    if name not in ALGORITHMS:
        raise ValueError(f"algorithm: expected one of {', '.join(ALGORITHMS)}, got {name!r}")
    return getattr(stable_baselines3, name)


def _detect_algorithm(path: Path) -> str | None:
    """The algorithm of an SB3 zip from its ``data`` entry (the policy class's module and the
    algorithm's own hyperparameters), or None where it does not tell."""
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None
    policy_class = data.get("policy_class", {})
    module = policy_class.get("__module__", "") if isinstance(policy_class, dict) else ""
    if ".sac." in module:
        return "SAC"
    if ".td3." in module:  # DDPG is TD3 with one policy update per critic update, no noise
        ddpg = data.get("policy_delay") == 1 and data.get("target_noise_clip") == 0.0
        return "DDPG" if ddpg else "TD3"
    if module.endswith("common.policies"):  # ActorCriticPolicy: PPO or A2C
        return "PPO" if "clip_range" in data or "n_epochs" in data else "A2C"
    return None


def load_policy(
    path: str | Path,
    algorithm: str | type | None = None,
    *,
    device: str = "cpu",
    **options: Any,
) -> PolicyController:
    """A Stable-Baselines3 model saved by ``model.save(path)`` as a :class:`PolicyController`
    (``options``: its keyword arguments: ``observation``, ``control_period``, ``name``, ...).

    ``algorithm``: one of :data:`ALGORITHMS`, an algorithm class (e.g. sb3-contrib's), or None:
    read from the zip (SAC, TD3/DDPG by their policy class, PPO/A2C by PPO's own
    hyperparameters); where the file does not tell, each of :data:`ALGORITHMS` is tried in
    turn. ``device``: where torch runs the policy (``"cpu"``: one sample at a time is faster
    there). A missing file, or one no algorithm loads, raises ValueError naming the path.
    """
    path = Path(path)
    if not path.exists() and path.with_suffix(".zip").exists():
        path = path.with_suffix(".zip")  # SB3's own save appends .zip
    if not path.is_file():
        raise ValueError(f"load_policy: no such file {str(path)!r} (a Stable-Baselines3 .zip)")
    if isinstance(algorithm, type):
        return PolicyController(algorithm.load(path, device=device), **options)
    names = [algorithm] if algorithm else None
    if names is None:
        found = _detect_algorithm(path)
        names = [found] if found else list(ALGORITHMS)
    problems = []
    for name in names:
        cls = _algorithm_class(name)
        try:
            model = cls.load(path, device=device)
        except Exception as error:  # noqa: BLE001 - SB3 fails in many ways on a foreign file
            problems.append(f"{name}: {type(error).__name__}: {error}")
            continue
        return PolicyController(model, **options)
    raise ValueError(
        f"load_policy: {str(path)!r} is no Stable-Baselines3 model this can load ("
        + "; ".join(problems)
        + "); pass algorithm= (a name of ALGORITHMS or the algorithm's class)"
    )
