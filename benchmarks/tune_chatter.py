"""The settings search of docs/chatter.md: Optuna over the NFRLC's settings for the
smoothest control that keeps the funnel, tuned on Scenario 1 / 2 and perturbed plants, checked
on held-out perturbed plants against PPC-MNN and the paper's gains.

    python benchmarks/tune_chatter.py --trials 60 --plants 3 --heldout 100 --out docs/scenarios

Writes ``nfrlc_tuned_s{1,2}.toml`` (full scenario files, ``Scenario.from_toml``),
``nfrlc_tuned_heldout.csv`` (one row per held-out run) and ``nfrlc_tuned_summary.json``
(the best settings, the search's history and the held-out figures). Takes some minutes on 2
cores; never run by the tests.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import auvfunnel as af
from auvfunnel.paper.chatter import (
    PAPER_SETTINGS,
    TUNING_UNCERTAINTY,
    apply_settings,
    input_scale,
    tune,
)
from auvfunnel.sweep import Uncertainty, sweep

HELDOUT_SEED = 20260415  # not the tuning seed: different plants


def heldout(scenario, tuned, plants, workers):
    """Tuned NFRLC, paper NFRLC and PPC-MNN (paper gains) on the same held-out plants."""
    import pandas as pd

    frames = []
    u = Uncertainty(**TUNING_UNCERTAINTY)
    # one-knob fixes on the paper's gains (docs/chatter.md): tau_prev / tau_max in x_hat, and
    # that with the critic's term out of S_x (32)-(33)
    scaled = scenario.copy()
    tau_max = np.asarray(scenario.vehicle.tau_max)
    scaled.gains.nfrlc.input_scale = input_scale(tau_prev=1.0 / tau_max)
    scaled_no_sx = scaled.copy()
    scaled_no_sx.gains.nfrlc.critic_in_reinforcement = False
    for label, base, controller in (
        ("nfrlc_tuned", tuned, "nfrlc"),
        ("nfrlc_paper", scenario, "nfrlc"),
        ("nfrlc_paper_tau_prev_scaled", scaled, "nfrlc"),
        ("nfrlc_paper_tau_prev_scaled_no_critic_in_S_x", scaled_no_sx, "nfrlc"),
        ("ppc_mnn", scenario, "ppc_mnn"),
    ):
        frame = sweep(
            base,
            samples=plants,
            seed=HELDOUT_SEED,
            uncertainty=u,
            controllers=(controller,),
            workers=workers,
            progress=False,
        )
        frame["setting"] = label
        frames.append(frame)
    return pd.concat(frames)


def figures(frame):
    out = {}
    for label, rows in frame.groupby("setting"):
        finished = rows["status"] == "finished"
        out[label] = {
            "runs": int(len(rows)),
            "breach_rate": float(np.mean(rows["status"] == "funnel_breach")),
            "not_finished_rate": float(np.mean(~finished)),
            "saturation_fraction_median": float(rows["saturation_fraction"].median()),
            "saturation_fraction_mean": float(rows["saturation_fraction"].mean()),
            "total_variation_median": float(rows["total_variation"].median()),
            "total_variation_max": float(rows["total_variation"].max()),
            "sign_change_rate_median": float(rows["sign_change_rate"].median()),
            "high_frequency_fraction_median": float(rows["high_frequency_fraction"].median()),
            "control_energy_median": float(rows["control_energy"].median()),
            "min_margin_min": float(rows["min_margin"].min()),
            "rms_error_median": float(rows["rms_error"].median()),
        }
    return out


LABELS = {
    "nfrlc_paper": "NFRLC, paper's gains",
    "nfrlc_paper_tau_prev_scaled": "NFRLC, paper's gains, tau_prev / tau_max",
    "nfrlc_paper_tau_prev_scaled_no_critic_in_S_x": "NFRLC, paper's gains, tau_prev / tau_max, no critic in S_x",
    "nfrlc_tuned": "NFRLC, tuned (nfrlc_tuned_s{n}.toml)",
    "ppc_mnn": "PPC-MNN, paper's gains",
}


def report(csv_path) -> str:
    """The held-out tables of docs/chatter.md (markdown) from the held-out CSV: per setting
    breach rate, saturation and total variation (median, 90th percentile), sign changes,
    and, paired plant by plant, the share of plants where it is smoother / less saturated than
    PPC-MNN and the median TV ratio to PPC-MNN."""
    import pandas as pd

    frame = pd.read_csv(csv_path)
    lines = []
    for n, rows in frame.groupby("scenario"):
        ppc = rows[rows["setting"] == "ppc_mnn"].set_index("sample")
        lines += [
            f"Scenario {n}, {len(ppc)} held-out plants:",
            "",
            "| setting | breach rate | saturation median / p90 | TV median / p90 | TV / PPC-MNN's (median, paired) | smoother than PPC-MNN | saturated less or equally | sign changes/s median | energy median | RMS error median |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for key, label in LABELS.items():
            r = rows[rows["setting"] == key].set_index("sample")
            if r.empty:
                continue
            tv_ratio = (r["total_variation"] / ppc["total_variation"]).median()
            smoother = (r["total_variation"] < ppc["total_variation"]).mean()
            less = (r["saturation_fraction"] <= ppc["saturation_fraction"]).mean()
            lines.append(
                f"| {label.format(n=n)} | {np.mean(r['status'] == 'funnel_breach'):.2f} | "
                f"{r['saturation_fraction'].median():.4f} / {r['saturation_fraction'].quantile(0.9):.4f} | "
                f"{r['total_variation'].median():.3g} / {r['total_variation'].quantile(0.9):.3g} | "
                f"{tv_ratio:.3g} | {smoother:.2f} | {less:.2f} | "
                f"{r['sign_change_rate'].median():.3g} | {r['control_energy'].median():.3g} | "
                f"{r['rms_error'].median():.3g} |"
            )
        lines.append("")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=60)
    parser.add_argument("--plants", type=int, default=3)
    parser.add_argument("--heldout", type=int, default=100)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--scenarios", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--out", default="docs/scenarios")
    parser.add_argument(
        "--reuse", action="store_true", help="no search: held-out check of the shipped files"
    )
    parser.add_argument(
        "--report", action="store_true", help="only print the held-out tables (markdown)"
    )
    args = parser.parse_args()
    out = Path(args.out)
    if args.report:
        print(report(out / "nfrlc_tuned_heldout.csv"))
        return
    out.mkdir(parents=True, exist_ok=True)
    summary_path = out / "nfrlc_tuned_summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.exists() else {}
    import pandas as pd

    csv_path = out / "nfrlc_tuned_heldout.csv"
    old = pd.read_csv(csv_path) if csv_path.exists() else None
    frames = [] if old is None else [old[~old["scenario"].isin(args.scenarios)]]
    for n in args.scenarios:
        scenario = af.paper_scenario(n)
        start = time.time()
        if args.reuse:
            # held-out check only, of the shipped file and the search recorded in the summary
            tuned = af.Scenario.from_toml(str(out / f"nfrlc_tuned_s{n}.toml"))
            record = summary[f"scenario{n}"]
            frame = heldout(scenario, tuned, args.heldout, args.workers)
            frame["scenario"] = n
            frames.append(frame.reset_index())
            record["heldout"] = figures(frame)
            record["heldout_plants"] = args.heldout
            print(json.dumps(record["heldout"], indent=1), flush=True)
            summary_path.write_text(json.dumps(summary, indent=1) + "\n")
            continue
        tau_max_start = {**PAPER_SETTINGS, "tau_prev_scale": "tau_max"}
        best, study = tune(
            scenario,
            trials=args.trials,
            plants=args.plants,
            seed=n,
            workers=args.workers,
            start=[tau_max_start],
        )
        search_time = time.time() - start
        tuned = apply_settings(scenario, best)
        tuned.to_toml(str(out / f"nfrlc_tuned_s{n}.toml"))
        frame = heldout(scenario, tuned, args.heldout, args.workers)
        frame["scenario"] = n
        frames.append(frame.reset_index())
        summary[f"scenario{n}"] = {
            "best_settings": best,
            "best_objective": float(study.best_value),
            "paper_objective": float(study.trials[0].value),
            "trials": len(study.trials),
            "feasible_trials": int(sum(t.value is not None and t.value < 10 for t in study.trials)),
            "search_seconds": round(search_time, 1),
            "tuning_plants": args.plants,
            "tuning_seed": n,
            "heldout_plants": args.heldout,
            "heldout_seed": HELDOUT_SEED,
            "uncertainty": TUNING_UNCERTAINTY,
            "heldout": figures(frame),
        }
        print(json.dumps(summary[f"scenario{n}"], indent=1), flush=True)
        summary_path.write_text(json.dumps(summary, indent=1) + "\n")
    keep = [c for c in pd.concat(frames).columns if c != "trace"]
    pd.concat(frames)[keep].to_csv(csv_path, index=False)


if __name__ == "__main__":
    main()
