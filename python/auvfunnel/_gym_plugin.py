"""The ``gymnasium.envs`` entry point of the package (``auvfunnel._gym_plugin:register_envs``,
in pyproject.toml); the registration lives in :mod:`auvfunnel.gym.plugin`, whose names this
module re-exports. Gymnasium 1.x does not load that entry point group itself: importing
:mod:`auvfunnel.gym` (or an id ``"auvfunnel.gym:auvfunnel/FunnelTracking-v1"``) registers the
ids."""

from .gym.plugin import ENV_ID, ENV_ID_V0, ENV_VERSIONS, register_envs

__all__ = ["ENV_ID", "ENV_ID_V0", "ENV_VERSIONS", "register_envs"]
