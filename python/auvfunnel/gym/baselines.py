"""Reference scores of the funnel-tracking env: the built-in controllers acting through the
env's own action path (``auvfunnel gym-baselines`` prints them)."""

from __future__ import annotations

import numpy as np

from .. import _core
from ..controllers import fresh_controller
from .envs import FunnelTrackingEnv

__all__ = ["reference_returns"]


def reference_returns(controllers=("nfrlc", "ppc_mnn", "pd"), seeds=(0, 1, 2), **env_kwargs):
    """The return of each built-in or field controller (any name of
    :data:`auvfunnel.registry.ALL_NAMES`) on the env, acting through the same action path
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
            law = fresh_controller(name)
            if isinstance(law, str):
                law = _core.make_controller(_core.controller_from_name(law))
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
