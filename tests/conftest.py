"""Shared fixtures and helpers of the test suite."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

import auvfunnel as af
from auvfunnel import reference as ref
from auvfunnel.scenarios import reference_params


def relative_error(a, b) -> float:
    """Norm-wise relative error ||a - b|| / ||b|| (absolute when b is zero)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    scale = np.linalg.norm(b)
    diff = np.linalg.norm(a - b)
    return float(diff / scale) if scale > 0 else float(diff)


_COMMON = dict(
    deadline=None,
    print_blob=True,
    suppress_health_check=[
        HealthCheck.too_slow,
        HealthCheck.data_too_large,
        HealthCheck.filter_too_much,
    ],
)
settings.register_profile("ci", max_examples=60, **_COMMON)
settings.register_profile("long", max_examples=2000, **_COMMON)
if os.environ.get("HYPOTHESIS_PROFILE"):
    settings.load_profile(os.environ["HYPOTHESIS_PROFILE"])
elif settings.get_current_profile_name() == "default":
    settings.load_profile("ci")


@pytest.fixture
def scenario1():
    return af.paper_scenario(1)


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


def random_state(rng, params):
    """A random closed-loop state near the scenario's initial state (inside the funnel)."""
    s = ref.initial_state(params).copy()
    s[0:6] = params["q0"] + rng.normal(0.0, 0.3, 6)
    s[6:12] = rng.normal(0.0, 0.5, 6)
    s[12:24] = rng.normal(0.0, 1.0, 12)
    s[24:] = rng.normal(0.0, 0.3, s.size - 24)
    return s


__all__ = ["relative_error", "random_state", "reference_params", "ref"]
