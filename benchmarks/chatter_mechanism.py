"""The evidence of docs/chatter.md: the recorded signals of the NFRLC around the
onsets of its chatter, the ablation table and the observer comparison; writes the figures
docs/chatter/*.png and prints the tables (markdown) that the note quotes.

    python benchmarks/chatter_mechanism.py --out docs/chatter
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import auvfunnel as af
from auvfunnel.paper.chatter import ablation_table, window_signals

WINDOWS = {
    1: [5.0, 10.0, 12.0, 13.0, 15.0, 30.0, 75.0, 78.0, 80.0],
    2: [0.5, 1.0, 2.0, 5.0, 10.0, 30.0],
}


def figure(result, title, path, zoom=None):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = result.scenario
    t = result.t
    k = np.asarray(s.gains.nfrlc.k_robust)
    fig, ax = plt.subplots(5, 1, figsize=(10, 11), sharex=True)
    ax[0].plot(t, result.tau_applied[:, 0], lw=0.5, label="τ_s,x [N]")
    ax[0].plot(t, result.tau_applied[:, 3], lw=0.5, label="τ_s,φ [N m]")
    ax[0].set_ylabel("applied τ")
    ax[0].legend(loc="upper right")
    ax[1].semilogy(t, np.maximum(result.rho @ k, 1e-12), lw=0.6, label="k·ϱ (robust gain)")
    for j in range(4):
        ax[1].semilogy(
            t, np.maximum(k[j] * result.rho[:, j], 1e-12), lw=0.4, label=f"k{j + 1}ϱ{j + 1}"
        )
    ax[1].semilogy(
        t, np.maximum(np.abs(result.tau).max(axis=1), 1e-12), "k", lw=0.4, label="max|τ| commanded"
    )
    ax[1].legend(loc="upper right", ncol=3, fontsize=7)
    ax[2].semilogy(t, result.F_norm, label="‖F̂‖_F")
    ax[2].semilogy(t, result.W_norm, label="‖Ŵ‖_F")
    ax[2].semilogy(t, np.linalg.norm(result.filtered_error_hat, axis=1), label="‖ε̂_f‖")
    ax[2].semilogy(t, np.linalg.norm(result.reinforcement, axis=1), lw=0.5, label="‖Ŝ_x‖")
    ax[2].legend(loc="upper right", ncol=2, fontsize=7)
    sums = result.critic_input_sum
    ax[3].plot(t, np.sign(sums) * np.log10(1 + np.abs(sums)), lw=0.5, label="sign·log10(1+|Σx̂|)")
    ax[3].plot(
        t, np.argmax(result.critic_firing[:, :6], axis=1), lw=0.7, label="winning lower rule j"
    )
    ax[3].legend(loc="upper right", fontsize=7)
    ax[4].plot(t, np.abs(result.observer_error).max(axis=1), lw=0.5, label="max |ℓ2/k_o − ε̇|")
    ax[4].set_xlabel("t [s]")
    ax[4].legend(loc="upper right", fontsize=7)
    if zoom:
        ax[-1].set_xlim(*zoom)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def markdown(frame, floatfmt=".3g"):
    cols = list(frame.columns)
    lines = [
        "| " + " | ".join([frame.index.name or "", *cols]) + " |",
        "|" + "---|" * (len(cols) + 1),
    ]
    for name, row in frame.iterrows():
        cells = [
            format(v, floatfmt) if isinstance(v, (float, np.floating)) else str(v) for v in row
        ]
        lines.append("| " + " | ".join([str(name), *cells]) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--out", default="docs/chatter")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    evidence = {}
    for n in (1, 2):
        s = af.paper_scenario(n)
        r = af.simulate(s, "nfrlc")
        figure(r, f"Scenario {n}, NFRLC with the paper's gains", out / f"s{n}_signals.png")
        figure(
            r,
            f"Scenario {n}, NFRLC, onset",
            out / f"s{n}_onset.png",
            zoom=(0, 20) if n == 1 else (0, 6),
        )
        if n == 1:
            figure(r, "Scenario 1, NFRLC, second onset", out / "s1_onset78.png", zoom=(70, 90))
        rows = [window_signals(r, t0) for t0 in WINDOWS[n]]
        evidence[f"scenario{n}_windows"] = rows
        keys = [
            "t0",
            "saturation_fraction",
            "sign_change_rate",
            "max_abs_tau",
            "robust_gain",
            "rho_1",
            "rho_2",
            "rho_4",
            "F_norm",
            "W_norm",
            "eps_f_norm",
            "critic_sum_min",
            "critic_sum_max",
            "rule_changes",
            "observer_error",
        ]
        print(f"\n### Scenario {n}: windows of ±1 s\n")
        print("| " + " | ".join(keys) + " |")
        print("|" + "---|" * len(keys))
        for row in rows:
            print("| " + " | ".join(format(row[k], ".3g") for k in keys) + " |")
        print(f"\n### Scenario {n}: ablations (100 s)\n")
        table = ablation_table(s)
        print(markdown(table))
        evidence[f"scenario{n}_ablations"] = table.reset_index().to_dict("records")
        # the observer: paper (k_o = 10) vs faster ones
        print(f"\n### Scenario {n}: observer\n")
        obs = []
        for k_o in (10.0, 1.0, 0.5):
            so = s.copy()
            so.gains.observer.k_o = k_o
            ro = af.simulate(so, "nfrlc")
            early = ro.t <= 10.0
            gain = ro.rho @ np.asarray(so.gains.nfrlc.k_robust)
            obs.append(
                {
                    "k_o": k_o,
                    "status": ro.status_name,
                    "end": float(ro.status.time),
                    "axis": int(ro.status.axis),
                    "mean_eps_f_0_10s": float(
                        np.mean(np.linalg.norm(ro.filtered_error_hat[early], axis=1))
                    ),
                    "F_norm_at_10s": float(ro.F_norm[np.searchsorted(ro.t, 10.0)]),
                    "max_F_norm": float(ro.F_norm.max()),
                    "max_robust_gain": float(gain.max()),
                    "max_abs_tau": float(np.abs(ro.tau).max()),
                    "max_observer_error": float(np.abs(ro.observer_error).max()),
                }
            )
            if k_o == 1.0:
                figure(ro, f"Scenario {n}, NFRLC with k_o = 1 (breaches)", out / f"s{n}_k_o_1.png")
        print("| " + " | ".join(obs[0]) + " |")
        print("|" + "---|" * len(obs[0]))
        for row in obs:
            print(
                "| "
                + " | ".join(
                    format(v, ".3g") if isinstance(v, float) else str(v) for v in row.values()
                )
                + " |"
            )
        evidence[f"scenario{n}_observer"] = obs
    # step level: the switching is a cycle of the sampled map tau -> tau_prev -> sum x_hat ->
    # winning rule -> tau, with a period of integration steps (it follows dt, not physics)
    print("\n### Scenario 1 at step level, from t = 13 s\n")
    steps = []
    for dt in (0.001, 0.0005):
        s = af.paper_scenario(1)
        s.dt, s.duration, s.record_every = dt, 13.05, 1
        r = af.simulate(s, "nfrlc")
        i = int(np.searchsorted(r.t, 13.0))
        rule = np.argmax(r.critic_firing[i : i + 12, :6], axis=1)
        row = {
            "dt": dt,
            "winning_lower_rule": "".join(map(str, rule)),
            "tau_s_x": np.round(r.tau_applied[i : i + 6, 0]).astype(int).tolist(),
            "critic_input_sum": np.round(r.critic_input_sum[i : i + 6]).astype(int).tolist(),
            "sum_tau_prev": np.round(r.tau[i - 1 : i + 5].sum(axis=1)).astype(int).tolist(),
        }
        steps.append(row)
        print(row)
    evidence["scenario1_steps"] = steps
    (out / "evidence.json").write_text(json.dumps(evidence, indent=1, default=str) + "\n")


if __name__ == "__main__":
    main()
