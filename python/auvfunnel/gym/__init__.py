"""Gymnasium environments: the funnel-tracking task of the paper for learning agents
(:mod:`auvfunnel.gym.envs`)."""

from .envs import (
    ACTION_MODES,
    ENV_ID,
    FunnelTrackingEnv,
    FunnelTrackingVectorEnv,
    Randomization,
    RewardWeights,
    reference_returns,
    register_envs,
)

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
