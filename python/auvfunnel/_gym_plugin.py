"""Gymnasium plugin hook (entry point group ``gymnasium.envs``): registers
``auvfunnel/FunnelTracking-v0`` by name only, so that ``gymnasium.make`` finds it without
importing :mod:`auvfunnel.gym` first (which happens when the env is made)."""

ENV_ID = "auvfunnel/FunnelTracking-v0"


def register_envs() -> None:
    """Register the single and the vector entry point of the funnel-tracking env (idempotent)."""
    from gymnasium.envs.registration import register, registry

    if ENV_ID in registry:
        return
    register(
        id=ENV_ID,
        entry_point="auvfunnel.gym:FunnelTrackingEnv",
        vector_entry_point="auvfunnel.gym:FunnelTrackingVectorEnv",
    )
