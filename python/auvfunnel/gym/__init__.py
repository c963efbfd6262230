"""Gymnasium environments: the funnel-tracking task of the paper for learning agents.

``auvfunnel/FunnelTracking-v1`` (the current version) and ``auvfunnel/FunnelTracking-v0``
(its first: thruster-driven vehicles act through the wrench), registered on import of this
package::

    import gymnasium as gym
    import auvfunnel.gym  # registers the ids (or: gym.make("auvfunnel.gym:auvfunnel/...-v1"))
    env = gym.make("auvfunnel/FunnelTracking-v1")                      # Scenario 1, 20 Hz
    envs = gym.make_vec("auvfunnel/FunnelTracking-v1", num_envs=64,
                        vectorization_mode="vector_entry_point")      # stepped in C++

One env step is one control period of the digital loop (default 50 ms): the action is held
over it while the plant is integrated by RK4 at the scenario's ``dt``.
:class:`FunnelTrackingEnv`'s docstring describes the task in Gymnasium's sections (action and
observation spaces, rewards, starting state, episode end, arguments, version history);
:class:`FunnelTrackingVectorEnv` steps N of them in C++ with the same code.

* :mod:`auvfunnel.gym.envs`: the envs, their settings and the one transition implementation;
* :mod:`auvfunnel.gym.plugin`: the ids and their registration;
* :mod:`auvfunnel.gym.baselines`: :func:`reference_returns`, the built-in controllers' scores
  through the same action path (``auvfunnel gym-baselines`` prints them);
* :mod:`auvfunnel.gym.policy`: :class:`PolicyController`, a trained policy (a Stable-Baselines3
  model or any ``obs -> action`` callable) as a controller with the env's observation and
  action (:func:`load_policy` reads an SB3 ``.zip``, :func:`check_policy` refuses a mismatch).
"""

from __future__ import annotations

from .baselines import reference_returns
from .envs import (
    ACTION_MODES,
    FunnelTrackingEnv,
    FunnelTrackingVectorEnv,
    Randomization,
    RewardWeights,
)
from .plugin import ENV_ID, register_envs
from .policy import PolicyController, check_policy, load_policy

__all__ = [
    "ENV_ID",
    "RewardWeights",
    "Randomization",
    "FunnelTrackingEnv",
    "FunnelTrackingVectorEnv",
    "ACTION_MODES",
    "reference_returns",
    "register_envs",
    "PolicyController",
    "load_policy",
    "check_policy",
]

register_envs()
