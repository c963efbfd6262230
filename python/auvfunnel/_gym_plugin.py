"""The ``gymnasium.envs`` entry point of the package (``auvfunnel._gym_plugin:register_envs``);
the registration lives in :mod:`auvfunnel.gym.plugin`, whose names this module re-exports."""

from .gym.plugin import ENV_ID, ENV_ID_V0, ENV_VERSIONS, register_envs

__all__ = ["ENV_ID", "ENV_ID_V0", "ENV_VERSIONS", "register_envs"]
