"""Why the NFRLC chatters, and settings that do not (``docs/chatter.md``).

* :func:`input_scale` builds the 79 factors of ``gains.nfrlc.input_scale`` block by block
  (x̂ = [1, ε, ℓ2/k_o, ν̂, τ_prev, η_l, η̇_l, η̈_l, η_u, η̇_u, η̈_u, q, q̇_d, q̈_d], docs/spec.md §2);
* :func:`ablations` lists the ablation switches of the law (each a function editing a
  scenario) and :func:`ablation_table` runs them;
* :func:`smoothness_objective` is the documented objective of the settings search and
  :func:`tune` runs that search with Optuna (trials through :func:`auvfunnel.sweep.sweep`);
  the search itself is run by ``benchmarks/tune_chatter.py``, never by the tests;
* :func:`window_signals` summarises the recorded signals of the mechanism around a time.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from .. import _core

__all__ = [
    "INPUT_BLOCKS",
    "TUNING_UNCERTAINTY",
    "input_scale",
    "ablations",
    "ablation_table",
    "smoothness_objective",
    "apply_settings",
    "tune",
    "TUNED_SETTINGS",
    "tuned_scenario",
    "TUNED_VEHICLE_SETTINGS",
    "scenario_settings",
    "window_signals",
]

# The blocks of x_hat in order, from the core's one table (state_layout.hpp).
INPUT_BLOCKS: dict[str, slice] = {
    name: slice(block.start, block.stop) for name, block in _core.network_input_layout().items()
}
"""The blocks of x̂ (docs/spec.md §2 order) and their entries."""

TUNING_UNCERTAINTY = dict(inertia=0.2, linear_damping=0.2, random_disturbance_phase=True)
"""The perturbed plants of the search and of its held-out check: ±20 % on the diagonals of M
and D, disturbance phases uniform in [0, 2π) (keyword arguments of
:class:`auvfunnel.Uncertainty`)."""


def input_scale(**blocks: Any) -> np.ndarray:
    """The 79 factors of ``gains.nfrlc.input_scale`` from factors per block of x̂.

    Keywords are the names of :data:`INPUT_BLOCKS`; each value is one number (every entry of
    the block) or one number per entry (6 for the 6-blocks). Blocks not named keep 1 (the
    paper). Example: ``input_scale(tau_prev=1 / tau_max)`` feeds τ_prev/τ_max to the networks.
    """
    scale = np.ones(79)
    for name, value in blocks.items():
        if name not in INPUT_BLOCKS:
            raise ValueError(
                f"input_scale: unknown block {name!r}, expected one of {list(INPUT_BLOCKS)}"
            )
        block = INPUT_BLOCKS[name]
        width = block.stop - block.start
        values = np.asarray(value, dtype=float).reshape(-1)
        if values.size not in (1, width):
            raise ValueError(f"input_scale: {name} takes 1 or {width} numbers, got {values.size}")
        if not np.all(np.isfinite(values)):
            raise ValueError(f"input_scale: {name} must be finite, got {values.tolist()}")
        scale[block] = values
    return scale


def _set(**fields: Any) -> Callable[[_core.Scenario], None]:
    def edit(scenario: _core.Scenario) -> None:
        for path, value in fields.items():
            group, name = path.split("__")
            setattr(getattr(scenario.gains, group), name, value)

    return edit


def ablations(scenario: _core.Scenario) -> dict[str, Callable[[_core.Scenario], None]]:
    """The ablations of docs/chatter.md: name -> function editing a scenario copy in place.

    "paper" changes nothing; the others switch one term of the law off (the equation each one
    changes is in the field's docstring) or change one input of the networks. ``scenario``
    gives τ_max for the ``tau_prev / tau_max`` scaling.
    """
    tau_max = np.asarray(scenario.vehicle.tau_max, dtype=float)
    return {
        "paper": _set(),
        "no critic in S_x (32)-(33)": _set(nfrlc__critic_in_reinforcement=False),
        "no critic in control (rho_1..3)": _set(nfrlc__critic_in_control=False),
        "no critic at all": _set(
            nfrlc__critic_in_reinforcement=False, nfrlc__critic_in_control=False
        ),
        "k_1 = 0": _set(nfrlc__k_robust=np.array([0.0, 1.5, 1.5, 1.5])),
        "k_2 = 0": _set(nfrlc__k_robust=np.array([1.5, 0.0, 1.5, 1.5])),
        "k_3 = 0": _set(nfrlc__k_robust=np.array([1.5, 1.5, 0.0, 1.5])),
        "k_4 = 0": _set(nfrlc__k_robust=np.array([1.5, 1.5, 1.5, 0.0])),
        "all k_j = 0": _set(nfrlc__k_robust=np.zeros(4)),
        "no H p_hat": _set(nfrlc__h_term=False),
        "tau_prev applied (tau_s)": _set(nfrlc__tau_prev_applied=True),
        "tau_prev / tau_max": _set(nfrlc__input_scale=input_scale(tau_prev=1.0 / tau_max)),
        "firing on epsilon only": _set(critic__firing_error_only=True),
        "tau_prev / tau_max, no critic in S_x": _set(
            nfrlc__input_scale=input_scale(tau_prev=1.0 / tau_max),
            nfrlc__critic_in_reinforcement=False,
        ),
        "sigma_lower = 0.5": _set(critic__sigma_lower=0.5),
        "k_o = 1": _set(observer__k_o=1.0),
        "delta_f = 1": _set(critic__delta_f=1.0),
    }


ABLATION_COLUMNS: tuple[str, ...] = (
    "status",
    "end_time",
    "min_margin",
    "saturation_fraction",
    "total_variation",
    "sign_change_rate",
    "high_frequency_fraction",
    "control_energy",
    "rms_error",
    "max_F_norm",
    "max_robust_gain",
)
"""Columns of :func:`ablation_table`."""


def ablation_table(
    scenario: _core.Scenario,
    names: Sequence[str] | None = None,
    duration: float | None = None,
    baseline: bool = True,
):
    """Run the :func:`ablations` of the NFRLC (and PPC-MNN with ``baseline``) on ``scenario``
    and return a DataFrame, one row each: status, overall metrics, max ‖F̂‖_F and max k·ϱ."""
    import pandas as pd

    from ..metrics import summary
    from ..simulation import simulate

    table = ablations(scenario)
    names = list(table) if names is None else list(names)
    rows = []
    runs = [(name, "nfrlc", table[name]) for name in names]
    if baseline:
        runs.append(("PPC-MNN (baseline)", "ppc_mnn", _set()))
    for name, controller, edit in runs:
        s = scenario.copy()
        if duration is not None:
            s.duration = duration
        edit(s)
        result = simulate(s, controller=controller)
        row = summary(result)
        gain = np.asarray(result.rho) @ np.asarray(s.gains.nfrlc.k_robust)
        row["max_F_norm"] = float(np.max(result.F_norm)) if len(result.t) else 0.0
        row["max_robust_gain"] = float(np.max(gain)) if len(gain) else 0.0
        rows.append({"ablation": name, **{k: row[k] for k in ABLATION_COLUMNS}})
    return pd.DataFrame(rows).set_index("ablation")


def smoothness_objective(
    rows: Sequence[Mapping[str, Any]], reference: Mapping[str, float], duration: float
) -> float:
    """The objective of the settings search (lower is better), from sweep rows of one trial.

    Any run that does not finish (a funnel breach, a divergence) makes the trial infeasible:
    10 + 10 × (the part of the run lost), always above every feasible value. Otherwise the mean
    over the runs of log10(TV / TV_ref) + log10(E / E_ref) + 5 × saturation fraction, with TV
    the total variation of τ_s, E the control energy and the references those of PPC-MNN on
    the nominal scenario (``reference`` keys ``total_variation``, ``control_energy``): 0 is
    PPC-MNN's smoothness and effort, −1 ten times smoother.
    """
    worst = 0.0
    values = []
    for row in rows:
        if row.get("status") != "finished":
            end = float(row.get("end_time", 0.0))
            end = end if math.isfinite(end) else 0.0
            worst = max(worst, 1.0 - min(max(end / duration, 0.0), 1.0))
            continue
        tv = max(float(row["total_variation"]), 1e-12)
        energy = max(float(row["control_energy"]), 1e-12)
        values.append(
            math.log10(tv / reference["total_variation"])
            + math.log10(energy / reference["control_energy"])
            + 5.0 * float(row["saturation_fraction"])
        )
    if len(values) < len(rows):
        return 10.0 + 10.0 * worst
    return float(np.mean(values))


def apply_settings(scenario: _core.Scenario, settings: Mapping[str, Any]) -> _core.Scenario:
    """A copy of ``scenario`` with the searched settings (the keys :func:`tune` draws)."""
    s = scenario.copy()
    g = s.gains
    g.observer.k_o = float(settings["k_o"])
    g.observer.lambda_1 = float(settings["lambda_1"])
    g.critic.sigma_lower = float(settings["sigma_lower"])
    g.critic.sigma_upper = float(settings["sigma_lower"]) * float(settings["sigma_ratio"])
    g.critic.gamma_f = float(settings["gamma_f"])
    g.critic.delta_f = float(settings["delta_f"])
    g.actor.gamma_w = float(settings["gamma_w"])
    g.actor.gamma_v = float(settings["gamma_v"])
    k13, k4 = float(settings["k_1_3"]), float(settings["k_4"])
    g.nfrlc.k_robust = np.array([k13, k13, k13, k4])
    tau_max = np.asarray(s.vehicle.tau_max, dtype=float)
    blocks: dict[str, Any] = {}
    if settings["tau_prev_scale"] == "tau_max":
        blocks["tau_prev"] = 1.0 / tau_max
    if float(settings["q_scale"]) != 1.0:
        blocks["q"] = float(settings["q_scale"])
    g.nfrlc.input_scale = input_scale(**blocks)
    return s


def scenario_settings(scenario: _core.Scenario) -> dict[str, Any]:
    """The searched settings a scenario carries (the inverse of :func:`apply_settings` for a
    scenario whose robust gains k_1 = k_2 = k_3 and whose input scaling is one of the searched
    forms)."""
    g = scenario.gains
    scale = np.asarray(g.nfrlc.input_scale, dtype=float)
    tau_max = np.asarray(scenario.vehicle.tau_max, dtype=float)
    tau_prev = scale[INPUT_BLOCKS["tau_prev"]]
    return {
        "k_o": float(g.observer.k_o),
        "lambda_1": float(g.observer.lambda_1),
        "sigma_lower": float(g.critic.sigma_lower),
        "sigma_ratio": float(g.critic.sigma_upper) / float(g.critic.sigma_lower),
        "gamma_f": float(g.critic.gamma_f),
        "delta_f": float(g.critic.delta_f),
        "gamma_w": float(g.actor.gamma_w),
        "gamma_v": float(g.actor.gamma_v),
        "k_1_3": float(g.nfrlc.k_robust[0]),
        "k_4": float(g.nfrlc.k_robust[3]),
        "tau_prev_scale": "tau_max" if np.allclose(tau_prev, 1.0 / tau_max) else "one",
        "q_scale": float(scale[INPUT_BLOCKS["q"]][0]),
    }


def _suggest_around(trial: Any, base: Mapping[str, Any]) -> dict[str, Any]:
    """Each continuous setting a log-uniform factor of 0.1 to 10 on ``base`` (the critic's
    width ratio kept at least 1), the two scalings as in :func:`_suggest`."""
    out: dict[str, Any] = {}
    for key, value in base.items():
        if key in ("tau_prev_scale", "q_scale"):
            continue
        low = max(1.0, value / 10.0) if key == "sigma_ratio" else value / 10.0
        out[key] = trial.suggest_float(key, low, max(low, value) * 10.0, log=True)
    out["tau_prev_scale"] = trial.suggest_categorical("tau_prev_scale", ["one", "tau_max"])
    out["q_scale"] = trial.suggest_categorical("q_scale", [1.0, 0.1])
    return out


def _suggest(trial: Any) -> dict[str, Any]:
    return {
        "k_o": trial.suggest_float("k_o", 0.5, 20.0, log=True),
        "lambda_1": trial.suggest_float("lambda_1", 2.0, 30.0, log=True),
        "sigma_lower": trial.suggest_float("sigma_lower", 0.05, 5.0, log=True),
        "sigma_ratio": trial.suggest_float("sigma_ratio", 1.0, 20.0, log=True),
        "gamma_f": trial.suggest_float("gamma_f", 1e-3, 1.0, log=True),
        "delta_f": trial.suggest_float("delta_f", 1e-3, 1.0, log=True),
        "gamma_w": trial.suggest_float("gamma_w", 1e-3, 0.1, log=True),
        "gamma_v": trial.suggest_float("gamma_v", 0.1, 5.0, log=True),
        "k_1_3": trial.suggest_float("k_1_3", 1e-3, 3.0, log=True),
        "k_4": trial.suggest_float("k_4", 0.05, 5.0, log=True),
        "tau_prev_scale": trial.suggest_categorical("tau_prev_scale", ["one", "tau_max"]),
        "q_scale": trial.suggest_categorical("q_scale", [1.0, 0.1]),
    }


PAPER_SETTINGS = {
    "k_o": 10.0,
    "lambda_1": 10.0,
    "sigma_lower": 0.1,
    "sigma_ratio": 10.0,
    "gamma_f": 1.0,
    "delta_f": 0.01,
    "gamma_w": 0.01,
    "gamma_v": 2.0,
    "k_1_3": 1.5,
    "k_4": 1.5,
    "tau_prev_scale": "one",
    "q_scale": 1.0,
}
"""The paper's values of the searched settings (the search's first trial)."""


def tune(
    scenario: _core.Scenario,
    trials: int = 60,
    plants: int = 3,
    seed: int = 0,
    workers: int = 2,
    backend: str = "threads",
    start: Sequence[Mapping[str, Any]] = (),
    around: Mapping[str, Any] | None = None,
) -> tuple[dict[str, Any], Any]:
    """Search the NFRLC's settings for the smoothest control that keeps the funnel (Optuna TPE).

    Each trial sets the searched settings (observer k_o, λ1; critic widths, γ_f, δ_f; actor
    γ_w, γ_v; robust gains k_1 = k_2 = k_3 and k_4; τ_prev and q input scaling) on
    ``scenario`` and runs it with :func:`auvfunnel.sweep.sweep` on the nominal plant and on
    ``plants`` perturbed plants (:data:`TUNING_UNCERTAINTY`, seed ``seed``), scored by
    :func:`smoothness_objective`. The paper's settings and ``start`` are the first trials.
    ``around`` (e.g. :func:`scenario_settings` of a vehicle's scenario, whose settings lie
    outside the paper-sized ranges): search factors of 0.1 to 10 on those settings instead,
    ``around`` itself the first trial.
    Returns (best settings, the Optuna study). Needs ``optuna`` (``pip install "auvfunnel[tune]"`` or ``pip install optuna``).
    """
    import optuna
    import pandas as pd

    from ..metrics import summary
    from ..simulation import simulate
    from ..sweep import Uncertainty, sweep

    reference = summary(simulate(scenario, controller="ppc_mnn"))
    uncertainty = Uncertainty(**TUNING_UNCERTAINTY)

    def objective(trial: Any) -> float:
        drawn = _suggest(trial) if around is None else _suggest_around(trial, around)
        candidate = apply_settings(scenario, drawn)
        rows = sweep(candidate, workers=workers, backend=backend, progress=False)
        if plants > 0:
            perturbed = sweep(
                candidate,
                samples=plants,
                seed=seed,
                uncertainty=uncertainty,
                workers=workers,
                backend=backend,
                progress=False,
            )
            rows = pd.concat([rows, perturbed])
        records = rows.to_dict("records")
        for key in ("saturation_fraction", "total_variation", "control_energy"):
            trial.set_user_attr(key, float(np.mean([r.get(key, np.nan) for r in records])))
        trial.set_user_attr("finished", sum(r.get("status") == "finished" for r in records))
        return smoothness_objective(records, reference, scenario.duration)

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="minimize", sampler=optuna.samplers.TPESampler(seed=seed))
    study.enqueue_trial(dict(PAPER_SETTINGS if around is None else around))
    for settings in start:
        study.enqueue_trial(dict(settings))
    study.optimize(objective, n_trials=trials)
    return dict(study.best_params), study


TUNED_SETTINGS: dict[int, dict[str, Any]] = {
    1: {
        "k_o": 11.598284791840282,
        "lambda_1": 2.6798463901729686,
        "sigma_lower": 0.09896938647778727,
        "sigma_ratio": 1.3419347431594446,
        "gamma_f": 0.04529166694673269,
        "delta_f": 0.001973288562903034,
        "gamma_w": 0.010976374061082218,
        "gamma_v": 0.19656053747760108,
        "k_1_3": 0.021600824684136665,
        "k_4": 4.719406485770337,
        "tau_prev_scale": "tau_max",
        "q_scale": 1.0,
    },
    2: {
        "k_o": 11.784823699833735,
        "lambda_1": 2.310917190367702,
        "sigma_lower": 4.1864584647779015,
        "sigma_ratio": 13.536165205221597,
        "gamma_f": 0.003178819291894781,
        "delta_f": 0.06389599887178597,
        "gamma_w": 0.00354412093644709,
        "gamma_v": 3.979192515449641,
        "k_1_3": 0.002124181844013381,
        "k_4": 0.10339845514995867,
        "tau_prev_scale": "tau_max",
        "q_scale": 1.0,
    },
}
"""The settings the search of ``benchmarks/tune_chatter.py`` found (80 trials per scenario, in
``docs/scenarios/nfrlc_tuned_summary.json``); :func:`tuned_scenario` applies them. The shipped
files ``docs/scenarios/nfrlc_tuned_s{1,2}.toml`` are the same scenarios (tested)."""


TUNED_VEHICLE_SETTINGS: dict[str, dict[str, Any]] = {
    "bluerov2_heavy": {
        "k_o": 99.27585537792362,
        "lambda_1": 1.2541210082593122,
        "sigma_lower": 0.7070573346568431,
        "sigma_ratio": 4.212415765033371,
        "gamma_f": 1.8288108798055356,
        "delta_f": 0.0070866967350160966,
        "gamma_w": 4.903262319948702e-05,
        "gamma_v": 0.3152866677029842,
        "k_1_3": 5.2928272164955624e-05,
        "k_4": 2.004304932428031e-05,
        "tau_prev_scale": "tau_max",
        "q_scale": 1.0,
    },  # objective 0.017 (the vehicle's own settings: 0.039)
    "rexrov2": {
        "k_o": 0.036052955645614664,
        "lambda_1": 0.4086449525992249,
        "sigma_lower": 0.7328334186096905,
        "sigma_ratio": 1.399579049995341,
        "gamma_f": 0.10419060775723321,
        "delta_f": 0.015398093851262201,
        "gamma_w": 0.015012478264797428,
        "gamma_v": 0.364531310810026,
        "k_1_3": 4.925802004683301e-06,
        "k_4": 2.7192512421787033e-05,
        "tau_prev_scale": "one",
        "q_scale": 1.0,
    },  # objective -0.209 (the vehicle's own settings: 0.349)
}
"""The same search on the shipped vehicles' own scenarios (:func:`auvfunnel.vehicle_scenario`;
80 trials, 3 perturbed plants, seed 0), ``around`` each scenario's own settings
(:func:`scenario_settings`, which lie outside the paper-sized ranges): a factor of 0.1 to 10 on
each. :func:`tuned_scenario` applies them."""


def tuned_scenario(number: int | str) -> _core.Scenario:
    """The paper's Scenario 1 or 2 with the NFRLC settings of :data:`TUNED_SETTINGS` (the
    scenario of ``docs/scenarios/nfrlc_tuned_s{number}.toml``), or a vehicle's scenario
    (``"bluerov2_heavy"``, ``"rexrov2"``) with those of :data:`TUNED_VEHICLE_SETTINGS`."""
    from ..scenarios import paper_scenario, vehicle_scenario

    if isinstance(number, str):
        if number not in TUNED_VEHICLE_SETTINGS:
            raise ValueError(
                f"number: tuned settings exist for scenarios 1 and 2 and the vehicles "
                f"{', '.join(TUNED_VEHICLE_SETTINGS)}, got {number!r}"
            )
        return apply_settings(vehicle_scenario(number), TUNED_VEHICLE_SETTINGS[number])
    if number not in TUNED_SETTINGS:
        raise ValueError(f"number: tuned settings exist for scenarios 1 and 2, got {number!r}")
    return apply_settings(paper_scenario(number), TUNED_SETTINGS[number])


def window_signals(result: Any, t0: float, half_width: float = 1.0) -> dict[str, float]:
    """The mechanism's signals of a run in [t0 − w, t0 + w] (docs/chatter.md), as means or
    extremes: saturation fraction, sign changes of τ_s per second, max |τ| commanded, mean ϱ_j,
    ‖F̂‖_F, ‖Ŵ‖_F, ‖ε̂_f‖, |Ŝ_x|, the critic's input sum (its range) and the number of changes
    of its winning lower rule, the max observer error."""
    from ..metrics import saturated, sign_change_rate

    t = np.asarray(result.t)
    mask = (t >= t0 - half_width) & (t <= t0 + half_width)
    if np.count_nonzero(mask) < 3:
        raise ValueError(
            f"window_signals: fewer than 3 samples in [{t0 - half_width}, {t0 + half_width}] s"
        )
    tau_max = np.asarray(result.scenario.vehicle.tau_max)
    k = np.asarray(result.scenario.gains.nfrlc.k_robust)
    rho = np.asarray(result.rho)[mask]
    rule = np.argmax(np.asarray(result.critic_firing)[mask, :6], axis=1)
    sums = np.asarray(result.critic_input_sum)[mask]
    return {
        "t0": float(t0),
        "saturation_fraction": float(
            np.mean(np.any(saturated(result.tau_applied[mask], tau_max), axis=1))
        ),
        "sign_change_rate": float(np.mean(sign_change_rate(t[mask], result.tau_applied[mask]))),
        "max_abs_tau": float(np.max(np.abs(result.tau[mask]))),
        "rho_1": float(np.mean(rho[:, 0])),
        "rho_2": float(np.mean(rho[:, 1])),
        "rho_3": float(np.mean(rho[:, 2])),
        "rho_4": float(np.mean(rho[:, 3])),
        "robust_gain": float(np.mean(rho @ k)),
        "F_norm": float(np.mean(np.asarray(result.F_norm)[mask])),
        "W_norm": float(np.mean(np.asarray(result.W_norm)[mask])),
        "eps_f_norm": float(np.mean(np.linalg.norm(result.filtered_error_hat[mask], axis=1))),
        "S_x_norm": float(np.mean(np.linalg.norm(result.reinforcement[mask], axis=1))),
        "critic_sum_min": float(np.min(sums)),
        "critic_sum_max": float(np.max(sums)),
        "rule_changes": int(np.count_nonzero(np.diff(rule))),
        "observer_error": float(np.max(np.abs(result.observer_error[mask]))),
    }
