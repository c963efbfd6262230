"""Registration of the funnel-tracking env's ids with Gymnasium (by name only: the envs'
module is imported when an env is made).

``register_envs()`` runs on ``import auvfunnel.gym``; ``gym.make("auvfunnel.gym:<id>")``
imports it for you. Each id fixes the defaults of its version (:data:`ENV_VERSIONS`); the
keyword arguments of ``gym.make``/``gym.make_vec`` override them.
"""

from __future__ import annotations

from typing import Any

__all__ = ["ENV_ID", "ENV_ID_V0", "ENV_VERSIONS", "register_envs"]

ENV_ID = "auvfunnel/FunnelTracking-v1"
"""The id of the current version of the funnel-tracking env."""

ENV_ID_V0 = "auvfunnel/FunnelTracking-v0"
"""The id of its first version (thruster-driven vehicles act through the wrench)."""

ENV_VERSIONS: dict[str, dict[str, Any]] = {
    ENV_ID_V0: {"action": "wrench"},
    ENV_ID: {},
}
"""Each registered id and the keyword arguments it gives the envs (over their constructors'
defaults). v0: the action is the wrench over its limits for every vehicle (a thruster-driven
vehicle allocates it), as when v0 was introduced; v1: ``action="auto"``, one entry per
thruster where the vehicle has thrusters."""


def register_envs() -> None:
    """Register every version's single and vector entry point (idempotent)."""
    from gymnasium.envs.registration import register, registry

    for env_id, kwargs in ENV_VERSIONS.items():
        if env_id in registry:
            continue
        register(
            id=env_id,
            entry_point="auvfunnel.gym:FunnelTrackingEnv",
            vector_entry_point="auvfunnel.gym:FunnelTrackingVectorEnv",
            kwargs=dict(kwargs),
        )
