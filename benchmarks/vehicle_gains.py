"""How the gains of ``af.vehicle_scenario("bluerov2_heavy" | "rexrov2")`` were found, and what
the built-in controllers do with them.

    python benchmarks/vehicle_gains.py [--preset bluerov2_heavy] [--trials 150] [--refine 60]

Stage 1, a random search of the NFRLC's gains (K_p, k_1..4, Lambda, p^0, c_r, gamma_w, gamma_v
and the observer's k_o, lambda_1, log-uniform) on the preset's scenario, keeps the settings
whose 100 s run finishes inside every funnel and ranks them by thruster saturation plus total
variation. Stage 2 perturbs the best of them (log-normal, sigma = 0.5) with the observer fixed
and scores each setting by the smaller funnel margin of the NFRLC and the PPC-MNN (one set of
gains); stage 3 searches the PD's natural frequency and damping ratio (K_P = M w^2, K_D = 2 z w
M) with that observer. The shipped values are the winners, rounded to 3 digits; the script
ends by running the shipped scenario with every controller. Not run in CI (minutes).
"""

from __future__ import annotations

import argparse
import json

import numpy as np

import auvfunnel as af


def apply(scenario, p):
    n = scenario.gains.nfrlc
    n.k_p = np.full(6, p["kp"])
    n.k_robust = np.full(4, p["kr"])
    n.lambda_epsilon = np.full(6, p["lam"])
    n.p0 = np.full(6, p["p0"])
    n.c_r = np.full(6, p["cr"])
    scenario.gains.actor.gamma_w = p["gw"]
    scenario.gains.actor.gamma_v = p["gv"]
    scenario.gains.observer.k_o = p["ko"]
    scenario.gains.observer.lambda_1 = p["l1"]
    mass = np.diag(scenario.vehicle.inertia)
    scenario.gains.pd.pd_kp = mass * p["w"] ** 2
    scenario.gains.pd.pd_kd = 2 * p["z"] * p["w"] * mass


def score(preset, p, controller):
    scenario = af.vehicle_scenario(preset)
    scenario.weights.enabled = False
    apply(scenario, p)
    result = af.simulate(scenario, controller)
    row = af.metrics(result).loc["overall"]
    kept = result.finished and result.min_margin.min() > 0
    return {
        "kept": bool(kept),
        "margin": float(result.min_margin.min()),
        "thruster_saturation": float(row["thruster_saturation_fraction"]),
        "tv_per_s": float(row["total_variation"]) / max(float(result.t[-1]), 1e-9),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--preset", default="bluerov2_heavy", choices=list(af.VEHICLE_SCENARIOS))
    parser.add_argument("--trials", type=int, default=150)
    parser.add_argument("--refine", type=int, default=60)
    parser.add_argument("--seed", type=int, default=2)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    found = []
    for _ in range(args.trials):
        p = {
            "kp": 10 ** rng.uniform(-1.5, 1.5),
            "kr": 10 ** rng.uniform(-5, -0.5),
            "lam": 10 ** rng.uniform(-0.7, 0.5),
            "ko": float(rng.choice([0.3, 1.0, 3.0, 10.0])),
            "l1": float(rng.choice([1.5, 3.0, 10.0])),
            "p0": 10 ** rng.uniform(-2, 0.3),
            "gw": 10 ** rng.uniform(-3.5, -1),
            "gv": 10 ** rng.uniform(-2, 0.3),
            "cr": 10 ** rng.uniform(-1, 0.5),
            "w": 1.0,
            "z": 1.0,
        }
        try:
            s = score(args.preset, p, "nfrlc")
        except ValueError:  # e.g. an observer too fast for dt
            continue
        if s["kept"]:
            found.append((s["thruster_saturation"] + s["tv_per_s"] / 100, p))
    print(f"stage 1: {len(found)} of {args.trials} settings keep every funnel")
    if not found:
        return
    base = min(found, key=lambda f: f[0])[1]
    best = None
    for k in range(args.refine):
        p = dict(base)
        if k:
            for key in ("kp", "kr", "lam", "p0", "gw", "gv", "cr"):
                p[key] = base[key] * float(np.exp(0.5 * rng.normal()))
        try:
            runs = {c: score(args.preset, p, c) for c in ("nfrlc", "ppc_mnn")}
        except ValueError:
            continue
        value = min(r["margin"] for r in runs.values())
        if all(r["kept"] for r in runs.values()) and (best is None or value > best[0]):
            best = (value, runs, p)
    if best is None:
        print("stage 2: no setting kept the funnels of NFRLC and PPC-MNN together")
        return
    print("stage 2 best:", json.dumps({"runs": best[1], "gains": best[2]}, indent=1))
    # Stage 3: the PD's natural frequency and damping ratio with that observer.
    pd_best = None
    for _ in range(args.refine):
        p = dict(best[2], w=10 ** rng.uniform(-0.7, 0.6), z=rng.uniform(0.6, 1.5))
        run = score(args.preset, p, "pd")
        if run["kept"] and (pd_best is None or run["margin"] > pd_best[0]["margin"]):
            pd_best = (run, p["w"], p["z"])
    print("stage 3 best PD:", pd_best)
    print("\nthe shipped scenario:")
    for controller in ("nfrlc", "ppc_mnn", "nppofc", "pd"):
        result = af.simulate(af.vehicle_scenario(args.preset), controller)
        row = af.metrics(result).loc["overall"]
        print(
            f"  {controller:8s} {result.status_name:14s} min margin {result.min_margin.min():+.3f}"
            f"  thruster saturation {row['thruster_saturation_fraction']:.3f}"
            f"  TV {row['total_variation']:.4g}  RMS error {row['rms_error']:.3f}"
        )


if __name__ == "__main__":
    main()
