"""The same tuning route for every field law (docs/controllers.md): one objective, one budget.

:func:`tune_field_law` searches the gains of ``lc_ppc``, ``funnel`` or ``backstepping`` with
Optuna's TPE sampler (seeded): each searched quantity is a log-uniform factor, between a tenth
and ten times (lower for backstepping's physical gains on a lighter vehicle:
:func:`search_range`), on a default gain vector of the law (:data:`SEARCH_SPACES`), one
factor for the vector's translational half (surge, sway, heave) and one for its rotational half
(roll, pitch, yaw): :func:`search_factors` names them (``k_velocity.translation``,
``k_velocity.rotation``). The two halves act on bodies of very different inertia (a BlueROV2's
roll inertia is about a thousandth of its mass in SI units), which one factor per vector cannot
serve; the search goes coarse to fine, whole vectors first and then the halves from the best
whole-vector point (:func:`tune_field_law`). A trial runs the scenario on its nominal plant and
on ``plants`` perturbed plants (the uncertainty of the NFRLC's
settings search, :data:`auvfunnel.paper.chatter.TUNING_UNCERTAINTY`) and is scored by
:func:`field_objective`: the NFRLC search's smoothness objective (total variation, energy and
saturation of tau_s against PPC-MNN's, lower is smoother) where every run finishes **inside
the funnel**, at least :data:`MARGIN_FLOOR` from its edge on every axis, and an infeasible score
above every feasible one otherwise (a funnel left counts like a run lost, for the laws that do
not stop at a breach too).

:data:`TUNED_FIELD_FACTORS` holds what the search found for each law and shipped plant (160
trials, 40 coarse and 120 fine, 2 perturbed plants, seed 0:
``python3 benchmarks/tune_field_laws.py``);
:func:`tuned_controller` builds the law with them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from . import _core, registry

__all__ = [
    "SEARCH_SPACES",
    "SEARCH_GROUPS",
    "PHYSICAL_GAINS",
    "search_factors",
    "search_range",
    "inertia_ratio",
    "TUNED_FIELD_FACTORS",
    "field_objective",
    "MARGIN_FLOOR",
    "keeps_funnel",
    "apply_factors",
    "tune_field_law",
    "tuned_controller",
]

SEARCH_SPACES: dict[str, tuple[str, ...]] = {
    "lc_ppc": ("k_position", "k_velocity", "velocity_funnel_final", "velocity_funnel_rate"),
    "funnel": ("gain_position", "gain_rate", "rate_funnel_final", "rate_funnel_rate"),
    "backstepping": ("lambda_error", "k_p", "k_d"),
}
"""The gain vectors each law's search scales (one factor per half of each vector, log-uniform
over :func:`search_range`: :data:`SEARCH_GROUPS`)."""

SEARCH_GROUPS: dict[str, slice] = {"translation": slice(0, 3), "rotation": slice(3, 6)}
"""The halves of a gain vector that the search scales apart: ``<field>.<group>`` factors."""

PHYSICAL_GAINS: dict[str, tuple[str, ...]] = {"backstepping": ("k_p", "k_d")}
"""Gain vectors in physical units (N/m, N m s/rad), sized for the paper's vehicle: on a lighter
vehicle their search reaches down to the defaults scaled by its inertia (:func:`search_range`)."""


def inertia_ratio(scenario: _core.Scenario, group: str = "") -> float:
    """The mean diagonal of the scenario's inertia (rigid body and added mass) over the paper
    vehicle's, on half ``group`` of :data:`SEARCH_GROUPS` (both halves' smaller where
    ``group`` is empty). The BlueROV2 Heavy: about 0.1 in translation, 0.007 in rotation."""
    from .scenarios import paper_scenario

    if not group:
        return min(inertia_ratio(scenario, g) for g in SEARCH_GROUPS)
    half = SEARCH_GROUPS[group]
    paper = np.diag(np.asarray(paper_scenario(1).vehicle.inertia))[half]
    return float(np.mean(np.diag(np.asarray(scenario.vehicle.inertia))[half]) / np.mean(paper))


def search_range(
    name: str, key: str, scenario: _core.Scenario | None = None
) -> tuple[float, float]:
    """The (lowest, highest) factor the search tries for ``key`` (``<field>`` or
    ``<field>.<group>``) of law ``name`` on ``scenario``: 0.1 to 10, except that the lower end of
    a :data:`PHYSICAL_GAINS` vector is 0.1 x the scenario's :func:`inertia_ratio` where that is
    below 1. Why: backstepping's default K_p and K_d suit the paper's vehicle; on the BlueROV2
    Heavy (roll inertia 0.45 against 40 kg m^2) its roll and pitch need far smaller ones (by
    hand, Lambda's rotational half at 1: 0.03 on K_p's and K_d's rotational halves keeps the
    funnel on the nominal plant, 0.1 does not; the search settled at 0.075 of K_p's and 0.0045
    of K_d's), below 0.1."""
    field, _, group = key.partition(".")
    if scenario is None or field not in PHYSICAL_GAINS.get(name, ()):
        return 0.1, 10.0
    return 0.1 * min(1.0, inertia_ratio(scenario, group)), 10.0


def search_factors(name: str) -> tuple[str, ...]:
    """The factors :func:`tune_field_law` searches for law ``name``: ``<field>.<group>`` for each
    gain vector of :data:`SEARCH_SPACES` and each half of :data:`SEARCH_GROUPS`."""
    if name not in SEARCH_SPACES:
        raise ValueError(f"name: expected one of {', '.join(SEARCH_SPACES)}, got {name!r}")
    return tuple(f"{field}.{group}" for field in SEARCH_SPACES[name] for group in SEARCH_GROUPS)


TUNED_FIELD_FACTORS: dict[tuple[str, str], dict[str, float]] = {
    ("lc_ppc", "paper1"): {
        "k_position.translation": 0.551,
        "k_position.rotation": 0.3828,
        "k_velocity.translation": 7.9521,
        "k_velocity.rotation": 4.3075,
        "velocity_funnel_final.translation": 7.539,
        "velocity_funnel_final.rotation": 5.1953,
        "velocity_funnel_rate.translation": 1.7149,
        "velocity_funnel_rate.rotation": 3.2824,
    },  # objective -2.305
    ("funnel", "paper1"): {
        "gain_position.translation": 0.447,
        "gain_position.rotation": 0.2319,
        "gain_rate.translation": 5.7112,
        "gain_rate.rotation": 3.1812,
        "rate_funnel_final.translation": 0.1132,
        "rate_funnel_final.rotation": 0.164,
        "rate_funnel_rate.translation": 0.4008,
        "rate_funnel_rate.rotation": 0.3785,
    },  # objective -2.001
    ("backstepping", "paper1"): {
        "lambda_error.translation": 0.1014,
        "lambda_error.rotation": 0.1847,
        "k_p.translation": 0.1583,
        "k_p.rotation": 0.1866,
        "k_d.translation": 1.9717,
        "k_d.rotation": 3.5693,
    },  # objective -1.526
    ("lc_ppc", "paper2"): {
        "k_position.translation": 0.3723,
        "k_position.rotation": 0.6701,
        "k_velocity.translation": 1.8763,
        "k_velocity.rotation": 1.4518,
        "velocity_funnel_final.translation": 0.6133,
        "velocity_funnel_final.rotation": 1.1444,
        "velocity_funnel_rate.translation": 2.0078,
        "velocity_funnel_rate.rotation": 1.7619,
    },  # objective -3.379
    ("funnel", "paper2"): {
        "gain_position.translation": 0.9359,
        "gain_position.rotation": 0.4362,
        "gain_rate.translation": 6.449,
        "gain_rate.rotation": 1.6038,
        "rate_funnel_final.translation": 0.1005,
        "rate_funnel_final.rotation": 0.2465,
        "rate_funnel_rate.translation": 0.2919,
        "rate_funnel_rate.rotation": 0.2286,
    },  # objective -2.973
    ("backstepping", "paper2"): {
        "lambda_error.translation": 0.1104,
        "lambda_error.rotation": 0.2225,
        "k_p.translation": 2.6853,
        "k_p.rotation": 0.3319,
        "k_d.translation": 4.391,
        "k_d.rotation": 3.6419,
    },  # objective -2.276
    ("lc_ppc", "bluerov2_heavy"): {
        "k_position.translation": 0.1164,
        "k_position.rotation": 1.2451,
        "k_velocity.translation": 6.0182,
        "k_velocity.rotation": 0.1459,
        "velocity_funnel_final.translation": 6.6452,
        "velocity_funnel_final.rotation": 5.378,
        "velocity_funnel_rate.translation": 0.1054,
        "velocity_funnel_rate.rotation": 0.1074,
    },  # objective -0.732
    ("funnel", "bluerov2_heavy"): {
        "gain_position.translation": 0.1042,
        "gain_position.rotation": 0.1228,
        "gain_rate.translation": 1.0892,
        "gain_rate.rotation": 0.108,
        "rate_funnel_final.translation": 5.0924,
        "rate_funnel_final.rotation": 9.5208,
        "rate_funnel_rate.translation": 0.2659,
        "rate_funnel_rate.rotation": 0.1342,
    },  # objective -0.797
    ("backstepping", "bluerov2_heavy"): {
        "lambda_error.translation": 0.223,
        "lambda_error.rotation": 0.8316,
        "k_p.translation": 0.4015,
        "k_p.rotation": 0.0752,
        "k_d.translation": 0.0319,
        "k_d.rotation": 0.0045,
    },  # objective -0.542
    ("lc_ppc", "rexrov2"): {
        "k_position.translation": 0.1359,
        "k_position.rotation": 0.1249,
        "k_velocity.translation": 9.7387,
        "k_velocity.rotation": 7.4148,
        "velocity_funnel_final.translation": 0.6917,
        "velocity_funnel_final.rotation": 0.7882,
        "velocity_funnel_rate.translation": 1.3379,
        "velocity_funnel_rate.rotation": 1.2234,
    },  # objective -0.674
    ("funnel", "rexrov2"): {
        "gain_position.translation": 9.4682,
        "gain_position.rotation": 8.8597,
        "gain_rate.translation": 9.7049,
        "gain_rate.rotation": 6.0677,
        "rate_funnel_final.translation": 0.7034,
        "rate_funnel_final.rotation": 0.8995,
        "rate_funnel_rate.translation": 0.4089,
        "rate_funnel_rate.rotation": 0.1689,
    },  # objective -0.477
    ("backstepping", "rexrov2"): {
        "lambda_error.translation": 0.1052,
        "lambda_error.rotation": 0.8233,
        "k_p.translation": 0.5822,
        "k_p.rotation": 7.1538,
        "k_d.translation": 1.6689,
        "k_d.rotation": 5.2502,
    },  # objective -0.504
}
"""(law, plant) -> the factors the search found; plant: ``paper1``, ``paper2``,
``bluerov2_heavy``, ``rexrov2``. Empty entries mean the defaults."""


MARGIN_FLOOR = 0.01
"""The smallest minimum normalised funnel margin (``min_margin``: the distance to the nearer
edge over the funnel's width, docs/spec.md §6) a tuning run must keep on every axis.
Without it the smoothness objective drives a law that does not enforce its funnel (backstepping)
to gains whose error just grazes the edge (measured: 1e-5 in sway on the BlueROV2), gains that
the four-digit rounding of :data:`TUNED_FIELD_FACTORS` or any last-bit change then breaks."""


def keeps_funnel(row: Mapping[str, Any], margin_floor: float = MARGIN_FLOOR) -> bool:
    """Whether a sweep row's every minimum normalised margin is at least ``margin_floor``."""
    margin = np.asarray(row.get("min_margin", -math.inf), dtype=float)
    return bool(np.all(margin >= margin_floor))


def apply_factors(name: str, factors: Mapping[str, float]) -> Any:
    """The law's default parameters with each named gain vector scaled by its factor: a
    ``<field>`` factor scales the whole vector, a ``<field>.<group>`` factor one half of it
    (:data:`SEARCH_GROUPS`); the velocity funnel's initial width is kept above the scaled final
    width."""
    p = registry.field_law(name).parameters()
    for key, factor in factors.items():
        field, _, group = key.partition(".")
        if field not in SEARCH_SPACES[name] or (group and group not in SEARCH_GROUPS):
            raise ValueError(
                f"{name}: {key!r} is not searched (one of {SEARCH_SPACES[name]}, each whole or "
                f"as <field>.{'|'.join(SEARCH_GROUPS)})"
            )
        value = np.array(getattr(p, field), dtype=float)
        value[SEARCH_GROUPS[group] if group else slice(None)] *= float(factor)
        setattr(p, field, value)
    for initial, final in (
        ("velocity_funnel_initial", "velocity_funnel_final"),
        ("rate_funnel_initial", "rate_funnel_final"),
    ):
        if hasattr(p, initial):
            setattr(p, initial, np.maximum(getattr(p, initial), getattr(p, final)))
    p.validate()
    return p


def field_objective(
    rows: Sequence[Mapping[str, Any]],
    reference: Mapping[str, float],
    duration: float,
    margin_floor: float = MARGIN_FLOOR,
) -> float:
    """The score of one trial (lower is better): 10 + 10 x (the worst part of a run lost,
    a run that leaves the funnel counting as wholly lost) where some run does not finish inside
    the funnel with a minimum normalised margin of at least ``margin_floor``
    (:data:`MARGIN_FLOOR`), else the smoothness objective of the NFRLC search
    (:func:`auvfunnel.paper.chatter.smoothness_objective`)."""
    from .paper.chatter import smoothness_objective

    kept = []
    for row in rows:
        row = dict(row)
        if row.get("status") == "finished" and not keeps_funnel(row, margin_floor):
            row["status"], row["end_time"] = "funnel_left", 0.0
        kept.append(row)
    return smoothness_objective(kept, reference, duration)


def tune_field_law(
    name: str,
    scenario: _core.Scenario,
    trials: int = 160,
    plants: int = 2,
    seed: int = 0,
    workers: int = 2,
    coarse_trials: int | None = None,
) -> tuple[dict[str, float], Any]:
    """Search the factors of ``name`` on ``scenario`` (Optuna TPE, ``seed``), coarse to fine.

    The coarse stage (``coarse_trials`` trials, a quarter of ``trials`` by default) scales each
    gain vector of :data:`SEARCH_SPACES` whole, starting from the defaults; the fine stage (the
    rest) scales each half apart (:func:`search_factors`), starting from the coarse stage's best
    with both halves at its factor, so the fine stage ends no worse than the coarse one and the
    six- to eight-factor search does not start blind. Returns (the best factors, keyed by
    :func:`search_factors`; the fine stage's study, whose ``user_attrs["coarse"]`` holds the
    coarse stage's best ``params`` and ``value``). Needs ``optuna``."""
    import optuna
    import pandas as pd

    from .metrics import summary
    from .paper.chatter import TUNING_UNCERTAINTY
    from .simulation import simulate
    from .sweep import Uncertainty, sweep

    if name not in SEARCH_SPACES:
        raise ValueError(f"name: expected one of {', '.join(SEARCH_SPACES)}, got {name!r}")
    reference = summary(simulate(scenario, controller="ppc_mnn"))
    uncertainty = Uncertainty(**TUNING_UNCERTAINTY)
    law = registry.field_law(name)

    def score(trial: Any, keys: Sequence[str]) -> float:
        factors = {
            f: trial.suggest_float(f, *search_range(name, f, scenario), log=True) for f in keys
        }
        try:
            controller = law.cls(apply_factors(name, factors))
        except ValueError:
            return 30.0
        rows = sweep(scenario, controllers=[controller], workers=workers, progress=False)
        if plants > 0:
            perturbed = sweep(
                scenario,
                controllers=[controller],
                samples=plants,
                seed=seed,
                uncertainty=uncertainty,
                workers=workers,
                progress=False,
            )
            rows = pd.concat([rows, perturbed])
        records = rows.to_dict("records")
        trial.set_user_attr(
            "kept", sum(r["status"] == "finished" and keeps_funnel(r) for r in records)
        )
        return field_objective(records, reference, scenario.duration)

    if coarse_trials is None:
        coarse_trials = trials // 4
    if not 0 <= coarse_trials <= trials:
        raise ValueError(f"coarse_trials: expected 0 to trials ({trials}), got {coarse_trials}")
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    whole = SEARCH_SPACES[name]
    start = {f: 1.0 for f in whole}
    coarse: dict[str, Any] = {"params": dict(start), "value": None}
    if coarse_trials > 0:
        study = optuna.create_study(
            direction="minimize", sampler=optuna.samplers.TPESampler(seed=seed)
        )
        study.enqueue_trial(start)
        study.optimize(lambda trial: score(trial, whole), n_trials=coarse_trials)
        coarse = {"params": dict(study.best_params), "value": study.best_value}
    halves = search_factors(name)
    study = optuna.create_study(direction="minimize", sampler=optuna.samplers.TPESampler(seed=seed))
    study.set_user_attr("coarse", coarse)
    study.enqueue_trial({key: coarse["params"][key.partition(".")[0]] for key in halves})
    study.optimize(lambda trial: score(trial, halves), n_trials=trials - coarse_trials)
    return dict(study.best_params), study


def tuned_controller(name: str, plant: str) -> _core.Controller:
    """The law with the factors :data:`TUNED_FIELD_FACTORS` holds for ``plant`` (the defaults
    where it holds none)."""
    factors = TUNED_FIELD_FACTORS.get((name, plant), {})
    return registry.field_law(name).cls(apply_factors(name, factors))
