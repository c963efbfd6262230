"""The paper-reproduction report: every claim of Section IV of Elhaki et al. (2021), checked.

:func:`report` runs the paper's Scenarios 1 and 2 with every controller
(:func:`auvfunnel.compare`), the gain study, serial timing repeats and the sensitivity run of
docs/spec.md §7 (:mod:`auvfunnel.paper.experiments`), and writes tables, figures and
``reproduction.md`` (the verdict on each claim) into a folder. ``docs/reproduction.md`` of the
repository is its output for the full 100 s runs. Each claim is judged by its own function
(``_claim_1`` ... ``_claim_6``, and ``_claim_3_tuned`` for claim (3) with the tuned settings of
docs/chatter.md), which ``_claims`` calls in the report's order.
"""

from __future__ import annotations

import math
import os
import platform
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import registry
from ..comparison import DEFAULT_CONTROLLERS, LABELS, SettlingLike, compare, convergence_times
from ..metrics import AXES, UNITS, metrics, summary
from ..runner import _UNSET, workers_from
from ..scenarios import paper_scenario
from ..simulation import Result, simulate
from .chatter import tuned_scenario
from .experiments import gain_study, sensitivity, time_controllers

__all__ = ["PAPER_CPU_MS", "FIGURES", "report", "figures"]

PAPER_CPU_MS = {"nfrlc": 62.0, "ppc_mnn": 46.0, "nppofc": 15.0}
"""CPU times the paper reports for Scenario 1 (Section IV-A), ms."""

FIGURES = ("errors", "forces", "torques")
"""The figures :func:`report` and :func:`figures` write per scenario n: ``scenario{n}_{name}.png``."""

_AXIS_LABELS = ("x_e [m]", "y_e [m]", "z_e [m]", "phi_e [rad]", "theta_e [rad]", "psi_e [rad]")
_TAU_LABELS = (
    "tau_x [N]",
    "tau_y [N]",
    "tau_z [N]",
    "tau_phi [N m]",
    "tau_theta [N m]",
    "tau_psi [N m]",
)


# --------------------------------------------------------------------------------------------
# Figures (private; pure matplotlib object API, no pyplot state, thread-safe)
# --------------------------------------------------------------------------------------------


def _figure(nrows: int, ncols: int, height: float):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.0 * ncols, height * nrows), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False, sharex=True)
    return fig, axes.ravel()


def _longest(results: dict[str, Result]) -> Result:
    return max(results.values(), key=lambda r: len(r.t))


def _plot_errors(path: Path, results: dict[str, Result], title: str) -> None:
    fig, axes = _figure(3, 2, 2.4)
    ref = _longest(results)
    for i, ax in enumerate(axes[[0, 2, 4, 1, 3, 5]]):
        ax.fill_between(
            ref.t,
            ref.eta_lower[:, i],
            ref.eta_upper[:, i],
            color="0.85",
            label="funnel",
            linewidth=0,
        )
        for name, r in results.items():
            ax.plot(
                r.t,
                r.e[:, i],
                color=registry.color(name),
                linewidth=0.9,
                label=LABELS.get(name, name),
            )
        ax.axhline(0.0, color="0.5", linewidth=0.5)
        ax.set_ylabel(_AXIS_LABELS[i])
        ax.grid(True, linewidth=0.3)
    for ax in axes[-2:]:
        ax.set_xlabel("t [s]")
    axes[0].legend(fontsize=7, loc="upper right")
    fig.suptitle(title)
    fig.savefig(path, dpi=110)


def _plot_tau(path: Path, results: dict[str, Result], first: int, title: str) -> None:
    fig, axes = _figure(3, 1, 2.2)
    for k, ax in enumerate(axes):
        i = first + k
        for name, r in results.items():
            ax.plot(
                r.t,
                r.tau_applied[:, i],
                color=registry.color(name),
                linewidth=0.6,
                label=LABELS.get(name, name),
                alpha=0.85,
            )
        tmax = float(np.asarray(_longest(results).scenario.vehicle.tau_max)[i])
        for sign in (1.0, -1.0):
            ax.axhline(sign * tmax, color="k", linestyle="--", linewidth=0.8)
        ax.set_ylabel(_TAU_LABELS[i])
        ax.grid(True, linewidth=0.3)
    axes[-1].set_xlabel("t [s]")
    axes[0].legend(fontsize=7, loc="upper right")
    fig.suptitle(title + " (applied tau_s, dashed: +-tau_max)")
    fig.savefig(path, dpi=110)


# --------------------------------------------------------------------------------------------
# Markdown helpers
# --------------------------------------------------------------------------------------------


def _fmt(value: Any, digits: int = 4) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        if math.isnan(value):
            return "n/a"
        if value == 0:
            return "0"
        return f"{value:.{digits}g}"
    return str(value)


def _cell(value: Any) -> str:
    return _fmt(value).replace("|", "\\|")


def _md(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    lines = ["| " + " | ".join(_cell(h) for h in header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        lines.append("| " + " | ".join(_cell(v) for v in row) + " |")
    return "\n".join(lines)


_OVERALL_COLS = (
    "min_margin",
    "breached",
    "breach_time",
    "rms_error",
    "max_abs_error",
    "iae",
    "control_energy",
    "saturation_fraction",
    "total_variation",
    "final_abs_error",
    "wall_time",
    "status",
)


def _overall_md(table) -> str:
    header = ["controller"] + list(_OVERALL_COLS)
    rows = [[LABELS.get(c, c)] + [table.loc[c, k] for k in _OVERALL_COLS] for c in table.index]
    return _md(header, rows)


def _margins_md(table) -> str:
    header = ["controller"] + [f"min_margin_{a}" for a in AXES]
    rows = [
        [LABELS.get(c, c)] + [table.loc[c, f"min_margin_{a}"] for a in AXES] for c in table.index
    ]
    return _md(header, rows)


def _axes_md(df) -> str:
    cols = (
        "min_margin",
        "breached",
        "rms_error",
        "max_abs_error",
        "iae",
        "control_energy",
        "saturation_fraction",
        "total_variation",
        "final_abs_error",
    )
    header = ["axis"] + list(cols)
    rows = [[a] + [df.loc[a, k] for k in cols] for a in df.index]
    return _md(header, rows)


def _units_md(table) -> str:
    units = table.attrs.get("units", UNITS)
    overall = table.attrs.get("overall", {})
    rows = [[k, units.get(k, ""), overall.get(k, "")] for k in _OVERALL_COLS]
    return _md(["column", "unit (per axis)", "overall value"], rows)


# --------------------------------------------------------------------------------------------
# The report
# --------------------------------------------------------------------------------------------


def _cmp(a: float, b: float) -> str:
    return "lower" if a < b else ("equal" if a == b else "higher")


def _ratio(a: float, b: float) -> float:
    return a / b if b != 0 else (math.nan if a == 0 else math.inf)


def _verdict(flags: Sequence[bool]) -> str:
    flags = list(flags)
    if not flags:
        return "Not evaluated"
    if all(flags):
        return "Reproduced"
    if any(flags):
        return "Partly reproduced"
    return "Not reproduced"


def _write_figures(out: Path, n: int, results: dict[str, Result]) -> list[Path]:
    paths = [out / f"scenario{n}_{name}.png" for name in FIGURES]
    _plot_errors(paths[0], results, f"Scenario {n}: tracking errors and funnels")
    _plot_tau(paths[1], results, 0, f"Scenario {n}: forces")
    _plot_tau(paths[2], results, 3, f"Scenario {n}: torques")
    return paths


def figures(
    out_dir: str | os.PathLike,
    scenarios: Sequence[int] = (1, 2),
    controllers: Sequence[str] = DEFAULT_CONTROLLERS,
    duration: float | None = None,
    workers: int | None = None,
    *,
    parallel: Any = _UNSET,
) -> list[Path]:
    """Write only the figures of :func:`report` (``scenario{n}_errors/forces/torques.png``).

    Runs :func:`~auvfunnel.compare` on the paper's scenarios (the same runs, so the
    same figures, as :func:`report`, without its gain study, timing and sensitivity runs) and
    returns the paths written. The documentation site uses it to draw the figures of
    ``docs/reproduction.md`` at build time. ``workers``: as :func:`auvfunnel.compare`
    (``parallel=`` is the deprecated former knob).
    """
    workers = workers_from("figures", workers, parallel=parallel)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if isinstance(controllers, str):
        controllers = (controllers,)
    written: list[Path] = []
    for n in tuple(int(k) for k in scenarios):
        s = paper_scenario(n)
        if duration is not None:
            s.duration = float(duration)
        written += _write_figures(out, n, compare(s, tuple(controllers), None, workers).results)
    return written


def report(
    out_dir: str | os.PathLike,
    scenarios: Sequence[int] = (1, 2),
    controllers: Sequence[str] = DEFAULT_CONTROLLERS,
    duration: float | None = None,
    *,
    settling_time: SettlingLike = None,
    gain_factors: Sequence[float] = (0.5, 1.0, 2.0),
    timing_repeats: int = 3,
    workers: int | None = None,
    parallel: Any = _UNSET,
) -> dict:
    """Run the paper's scenarios, write tables, figures and ``reproduction.md`` into ``out_dir``.

    For each scenario n in ``scenarios`` (the paper's 1 and/or 2, optionally shortened to
    ``duration`` seconds) it runs :func:`compare` and writes ``scenario{n}_metrics.md``,
    ``scenario{n}_metrics.csv`` (one row per controller), ``scenario{n}_metrics_axes.csv``
    (per controller and axis), ``scenario{n}_errors.png``, ``scenario{n}_forces.png`` and
    ``scenario{n}_torques.png``; then a gain study (K_p and Λ scaled by ``gain_factors``), serial
    timing repeats and the docs/spec.md §7 sensitivity run, and ``reproduction.md`` with the verdict on
    each claim of the paper's Section IV (tables inlined, the figures linked relatively: keep
    them next to it).

    Returns ``{"out_dir", "files", "tables", "axes", "results", "gain_study", "timing",
    "convergence", "sensitivity", "claims"}`` (``claims``: a list of dicts with ``claim``,
    ``verdict`` and ``detail``). ``workers``: threads of the comparisons and the gain study
    (None: one per CPU; 1: serial; ``parallel=`` is the deprecated former knob); the timing
    repeats are serial whatever it is.
    """
    import pandas as pd

    workers = workers_from("report", workers, parallel=parallel)

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if isinstance(controllers, str):
        controllers = (controllers,)
    controllers = tuple(controllers)
    scenarios = tuple(int(n) for n in scenarios)
    files: list[Path] = []
    tables, axes_tables, all_results, gains, timing, conv, sens = {}, {}, {}, {}, {}, {}, {}
    tuned: dict[int, dict] = {}

    for n in scenarios:
        s = paper_scenario(n)
        if duration is not None:
            s.duration = float(duration)
        comparison = compare(s, controllers, settling_time, workers)
        table, results = comparison.table, comparison.results
        tables[n], all_results[n] = table, results
        per_axis = {c: metrics(r, settling_time) for c, r in results.items()}
        axes_tables[n] = pd.concat(per_axis, names=["controller", "axis"])
        conv[n] = {c: convergence_times(r) for c, r in results.items()}

        csv = out / f"scenario{n}_metrics.csv"
        table.to_csv(csv)
        axes_csv = out / f"scenario{n}_metrics_axes.csv"
        axes_tables[n].to_csv(axes_csv)
        md = out / f"scenario{n}_metrics.md"
        parts = [
            f"# Scenario {n}: metrics ({s.duration:g} s)",
            "",
            "## Overall",
            "",
            _overall_md(table),
            "",
            "## Minimum funnel margin per axis",
            "",
            _margins_md(table),
            "",
        ]
        for c, df in per_axis.items():
            parts += [f"## {LABELS.get(c, c)} per axis", "", _axes_md(df), ""]
        parts += ["## Units and aggregation", "", _units_md(table), ""]
        md.write_text("\n".join(parts))
        files += _write_figures(out, n, results)
        files += [md, csv, axes_csv]

        study = tuple(c for c in ("nppofc", "nfrlc", "ppc_mnn") if c in controllers)
        if study:
            gains[n] = gain_study(s, study, gain_factors, gain_factors, settling_time, workers)
            gpath = out / f"scenario{n}_gain_study.csv"
            gains[n].to_csv(gpath)
            files.append(gpath)
        load = os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan
        timing[n] = time_controllers(s, controllers, timing_repeats)
        timing[n].attrs["load_average"] = load
        if "nfrlc" in results:
            sens[n] = sensitivity(s, "nfrlc", base=results["nfrlc"], settling_time=settling_time)
            # claim (3) once more with the tuned settings of docs/chatter.md
            tuned_s = tuned_scenario(n)
            tuned_s.duration = s.duration
            tuned[n] = summary(simulate(tuned_s, "nfrlc"), settling_time)

    claims = _claims(scenarios, controllers, tables, gains, timing, conv, sens, tuned)
    text = _reproduction_md(
        scenarios,
        controllers,
        duration,
        tables,
        axes_tables,
        gains,
        timing,
        conv,
        sens,
        claims,
        gain_factors,
        timing_repeats,
    )
    rpath = out / "reproduction.md"
    rpath.write_text(text)
    files.append(rpath)
    return {
        "out_dir": out,
        "files": files,
        "tables": tables,
        "axes": axes_tables,
        "results": all_results,
        "gain_study": gains,
        "timing": timing,
        "convergence": conv,
        "sensitivity": sens,
        "claims": claims,
    }


def _claims(scenarios, controllers, tables, gains, timing, conv, sens, tuned=None) -> list[dict]:
    """The verdict on each claim, in the order of the report: one function per claim."""
    claims = [
        _claim_1(scenarios, tables, gains),
        _claim_2(scenarios, gains),
        _claim_3(scenarios, tables),
        _claim_4(scenarios, controllers, tables, conv),
        _claim_5(scenarios, timing),
        _claim_6(sens),
        _claim_3_tuned(scenarios, tables, tuned),
    ]
    return [claim for claim in claims if claim is not None]


def _claim_1(scenarios, tables, gains) -> dict:
    """Claim (1) NFRLC and [6] keep the errors inside the funnels."""
    flags, lines = [], []
    for n in scenarios:
        for c in ("nfrlc", "ppc_mnn"):
            if c in tables[n].index:
                row = tables[n].loc[c]
                flags.append(not bool(row["breached"]))
                lines.append(
                    f"Scenario {n}, {LABELS[c]}: min margin {_fmt(row['min_margin'])}"
                    f" ({'breach' if row['breached'] else 'inside'}, "
                    f"status {row['status']})"
                )
    robust = []
    for n in scenarios:
        g = gains.get(n)
        if g is None:
            continue
        for c in ("nfrlc", "ppc_mnn"):
            if c in g.index.get_level_values(0):
                sub = g.loc[c]
                robust.append(
                    f"Scenario {n}, {LABELS[c]}: {int((~sub['breached']).sum())} of "
                    f"{len(sub)} perturbed gain sets stay inside (min margin over the "
                    f"grid {_fmt(sub['min_margin'].min())})"
                )
    return {
        "claim": "(1) The errors of NFRLC and of [6] (PPC-MNN) stay inside the funnels.",
        "verdict": _verdict(flags),
        "detail": lines
        + (
            ['Same gain grid as claim (2) ("without any concern about gain tuning"):'] + robust
            if robust
            else []
        ),
    }


def _claim_2(scenarios, gains) -> dict:
    """Claim (2) NPPOFC depends on the gain choice."""
    flags, lines = [], []
    for n in scenarios:
        g = gains.get(n)
        if g is None or "nppofc" not in g.index.get_level_values(0):
            continue
        sub = g.loc["nppofc"]
        inside = int((~sub["breached"]).sum())
        lo, hi = float(sub["min_margin"].min()), float(sub["min_margin"].max())
        flags.append(0 < inside < len(sub))
        lines.append(
            f"Scenario {n}: NPPOFC stays inside its funnels for {inside} of {len(sub)} "
            f"gain sets; its min margin ranges from {_fmt(lo)} to {_fmt(hi)}."
        )
    verdict = _verdict(flags)
    if flags and not any(flags):
        all_breach = all(
            int((~gains[n].loc["nppofc"]["breached"]).sum()) == 0
            for n in scenarios
            if n in gains and "nppofc" in gains[n].index.get_level_values(0)
        )
        if all_breach:
            verdict = "Partly reproduced"
            lines.append(
                'NPPOFC breaches the funnel for every tested gain set: "a random '
                'choice cannot ensure good tracking" holds, but no tested choice gives '
                "good tracking either, so the dependence on the *exact* gains shows "
                "only in the size of the breach, not as a breach/no-breach switch."
            )
    return {
        "claim": "(2) NPPOFC's tracking depends on the exact gains; a random choice of gains "
        "cannot ensure good tracking.",
        "verdict": verdict,
        "detail": lines,
    }


def _claim_3(scenarios, tables) -> dict:
    """Claim (3) NFRLC signals smoother and less saturated."""
    flags_tv, flags_sat, lines = [], [], []
    for n in scenarios:
        t = tables[n]
        if "nfrlc" not in t.index:
            continue
        others = [c for c in ("ppc_mnn", "nppofc") if c in t.index]
        for c in others:
            tv_n, tv_c = t.loc["nfrlc", "total_variation"], t.loc[c, "total_variation"]
            sat_n, sat_c = t.loc["nfrlc", "saturation_fraction"], t.loc[c, "saturation_fraction"]
            flags_tv.append(bool(tv_n < tv_c))
            # Saturation: "less saturated" also holds when neither saturates at all.
            flags_sat.append(bool(sat_n < sat_c or sat_n == sat_c == 0))
            lines.append(
                f"Scenario {n}, NFRLC vs {LABELS[c]}: total variation {_fmt(tv_n)} vs "
                f"{_fmt(tv_c)} ({_cmp(tv_n, tv_c)}, ratio {_fmt(_ratio(tv_n, tv_c), 3)}); "
                f"saturation fraction {_fmt(sat_n)} vs {_fmt(sat_c)} ({_cmp(sat_n, sat_c)}); "
                f"control energy {_fmt(t.loc['nfrlc', 'control_energy'])} vs "
                f"{_fmt(t.loc[c, 'control_energy'])}."
            )
        if "ppc_mnn" in t.index:
            lines.append(
                f"Scenario {n}: PPC-MNN is the NFRLC with the critic removed (docs/spec.md §4), so the "
                "difference between these two rows is the critic's contribution."
            )
    if lines:
        lines.append(
            "Why the NFRLC chatters with the paper's gains (a limit cycle of the sampled loop "
            "through tau_prev and the critic's arg-max rule, amplified by the growth of F_hat), "
            "its ablations and settings that do not chatter: docs/chatter.md."
        )
    return {
        "claim": "(3) NFRLC's control signals are smoother and less saturated than those of "
        "[6] and NPPOFC.",
        "verdict": _verdict(flags_tv + flags_sat),
        "detail": lines,
    }


def _claim_4(scenarios, controllers, tables, conv) -> dict:
    """Claim (4) Scenario 2 converges faster and needs more control effort."""
    flags, lines = [], []
    if 1 in scenarios and 2 in scenarios:
        for c in controllers:
            if c not in tables[1].index or c not in tables[2].index:
                continue
            t1, t2 = np.max(conv[1][c]), np.max(conv[2][c])
            p1, p2 = np.max(conv[1][c][:3]), np.max(conv[2][c][:3])
            e1, e2 = tables[1].loc[c, "control_energy"], tables[2].loc[c, "control_energy"]
            i1, i2 = tables[1].loc[c, "iae"], tables[2].loc[c, "iae"]
            faster = bool(np.isfinite(p2) and (not np.isfinite(p1) or p2 < p1))
            more = bool(e2 > e1)
            if c == "nfrlc":
                if np.isfinite(p1) or np.isfinite(p2):  # else: not settled in either run
                    flags.append(faster)
                flags.append(more)
            lines.append(
                f"{LABELS.get(c, c)}: position convergence time (2 % of |e(0)|, max over x, y, z) "
                f"{_fmt(p1)} s -> {_fmt(p2)} s, all six axes {_fmt(t1)} s -> {_fmt(t2)} s; "
                f"IAE {_fmt(i1)} -> {_fmt(i2)}; control energy {_fmt(e1)} -> {_fmt(e2)} "
                f"({'more' if more else 'less'} effort in Scenario 2)."
                + ("" if c == "nfrlc" else " (context only)")
            )
        if 2 in conv and "nfrlc" in conv[2]:
            pn = np.max(conv[2]["nfrlc"][:3])
            for c in ("ppc_mnn", "nppofc"):
                if c in conv[2]:
                    pc = np.max(conv[2][c][:3])
                    ok = bool(np.isfinite(pn) and (not np.isfinite(pc) or pn < pc))
                    if np.isfinite(pn) or np.isfinite(pc):
                        flags.append(ok)
                    lines.append(
                        f"Scenario 2, NFRLC converges {'faster' if ok else 'not faster'}"
                        f" than {LABELS[c]} (position: {_fmt(pn)} s vs {_fmt(pc)} s)."
                    )
    return {
        "claim": "(4) With Scenario 2's gains NFRLC converges faster (and faster than the other "
        "controllers) but needs more control action than in Scenario 1.",
        "verdict": _verdict(flags),
        "detail": lines,
    }


def _claim_5(scenarios, timing) -> dict:
    """Claim (5) CPU time ordering."""
    flags, lines = [], []
    for n in scenarios:
        tt = timing[n]
        have = [c for c in ("nfrlc", "ppc_mnn", "nppofc") if c in tt.index]
        med = {c: float(tt.loc[c, "median"]) for c in tt.index}
        load = tt.attrs.get("load_average", math.nan)
        lines.append(
            f"Scenario {n}, median C++ wall time of {int(tt['repeats'].iloc[0])} serial "
            "runs: "
            + ", ".join(f"{LABELS.get(c, c)} {1e3 * med[c]:.0f} ms" for c in tt.index)
            + f" (1-min load average before timing: {_fmt(load, 3)} on "
            f"{os.cpu_count()} CPUs)."
        )
        if len(have) == 3:
            ok = med["nfrlc"] > med["ppc_mnn"] > med["nppofc"]
            lo = {c: float(tt.loc[c, "min"]) for c in have}
            hi = {c: float(tt.loc[c, "max"]) for c in have}
            # The ordering counts only if the repeats' [min, max] ranges do not overlap.
            distinct = lo["nfrlc"] > hi["ppc_mnn"] and lo["ppc_mnn"] > hi["nppofc"]
            if n == 1 or 1 not in scenarios:  # the paper times Scenario 1 only
                flags.append(bool(ok and distinct))
            if ok and distinct:
                how = "holds, beyond the spread of the repeats"
            elif ok:
                how = (
                    "holds for the medians, but the repeats' min-max ranges overlap: the "
                    "differences are within timing noise"
                )
            else:
                how = "does not hold"
            lines.append(
                f"Ratios to NPPOFC: NFRLC {med['nfrlc'] / med['nppofc']:.2f}, [6] "
                f"{med['ppc_mnn'] / med['nppofc']:.2f} (paper: "
                f"{62 / 15:.2f}, {46 / 15:.2f}); ordering NFRLC > [6] > NPPOFC {how}."
            )
    lines.append(
        "Paper (Scenario 1 only, 2.4 GHz Core i5): NFRLC 62 ms, [6] 46 ms, NPPOFC 15 "
        "ms. Absolute times are not comparable (different machine, language, "
        "integrator and step, unknown in the paper); only the ordering is tested, and "
        "the verdict uses Scenario 1 (other scenarios: context). Timings on a shared "
        "machine vary by some 10 % between repeats."
    )
    return {
        "claim": "(5) CPU time: NFRLC costs a little more than [6], which costs more than "
        "NPPOFC (62 / 46 / 15 ms).",
        "verdict": _verdict(flags),
        "detail": lines,
    }


def _claim_6(sens) -> dict:
    """Claim (6) docs/spec.md §7 sensitivity (not a paper claim)."""
    lines = [
        "docs/spec.md §7 (an independent implementation): round-off level up to t = 5 s, about "
        "1e-7 of the funnel width by t = 10 s, about 2 % by t = 20 s, similar margins."
    ]
    for n, sv in sens.items():
        drift = ", ".join(f"t = {t:g} s: {_fmt(d, 2)}" for t, d in zip(sv["times"], sv["drift"]))
        b, p = sv["base"], sv["perturbed"]
        lines.append(
            f"Scenario {n}, NFRLC, q(0) x (1 + {sv['relative']:g}): largest error difference so "
            f"far, as a fraction of the funnel width: {drift}. Statistics of the two runs: "
            f"min margin {_fmt(b['min_margin'])} / {_fmt(p['min_margin'])}, RMS error "
            f"{_fmt(b['rms_error'])} / {_fmt(p['rms_error'])}, control energy "
            f"{_fmt(b['control_energy'])} / {_fmt(p['control_energy'])}, total variation "
            f"{_fmt(b['total_variation'])} / {_fmt(p['total_variation'])}."
        )
        rel = {
            k: abs(p[k] - b[k]) / abs(b[k]) if b[k] else math.nan
            for k in ("rms_error", "control_energy", "total_variation")
        }
        lines.append(
            f"Scenario {n}: relative change of the statistics between the two runs: RMS error "
            f"{100 * rel['rms_error']:.2g} %, control energy {100 * rel['control_energy']:.2g} "
            f"%, total variation {100 * rel['total_variation']:.2g} %; differences between "
            "controllers smaller than this are not meaningful."
        )
    return {
        "claim": "(6) docs/spec.md §7: with the paper's gains the loop is not smooth; round-off-sized "
        "changes grow, so runs are compared by statistics, not point by point.",
        "verdict": "Observed" if sens else "Not evaluated",
        "detail": lines,
    }


def _claim_3_tuned(scenarios, tables, tuned) -> dict | None:
    """Claim (3) again with the tuned settings of docs/chatter.md (the paper's law, other gains)."""
    if not tuned:
        return None
    flags_tv, flags_sat, lines = [], [], []
    for n in scenarios:
        t = tables[n]
        if n not in tuned:
            continue
        row = tuned[n]
        tv_n, sat_n = row["total_variation"], row["saturation_fraction"]
        keeps = row["status"] == "finished" and row["min_margin"] > 0
        lines.append(
            f"Scenario {n}, tuned NFRLC (docs/scenarios/nfrlc_tuned_s{n}.toml): status "
            f"{row['status']}, min margin {_fmt(row['min_margin'])}, total variation "
            f"{_fmt(tv_n)}, saturation fraction {_fmt(sat_n)}, control energy "
            f"{_fmt(row['control_energy'])}, RMS error {_fmt(row['rms_error'])}."
        )
        for c in (c for c in ("ppc_mnn", "nppofc") if c in t.index):
            tv_c, sat_c = t.loc[c, "total_variation"], t.loc[c, "saturation_fraction"]
            flags_tv.append(bool(keeps and tv_n < tv_c))
            flags_sat.append(bool(keeps and (sat_n < sat_c or sat_n == sat_c == 0)))
            lines.append(
                f"Scenario {n}, tuned NFRLC vs {LABELS[c]} (paper gains): total variation "
                f"{_fmt(tv_n)} vs {_fmt(tv_c)} ({_cmp(tv_n, tv_c)}, ratio "
                f"{_fmt(_ratio(tv_n, tv_c), 3)}); saturation fraction {_fmt(sat_n)} vs "
                f"{_fmt(sat_c)} ({_cmp(sat_n, sat_c)})."
            )
    lines.append(
        "The tuned settings come from an Optuna search for the smoothest control that keeps "
        "the funnel; their held-out figures on 100 perturbed plants, and the mechanism of the "
        "chatter with the paper's gains, are in docs/chatter.md."
    )
    return {
        "claim": "(3) with the tuned settings of docs/chatter.md: NFRLC's control signals "
        "are smoother and less saturated than those of [6] and NPPOFC.",
        "verdict": _verdict(flags_tv + flags_sat),
        "detail": lines,
    }


def _reproduction_md(
    scenarios,
    controllers,
    duration,
    tables,
    axes_tables,
    gains,
    timing,
    conv,
    sens,
    claims,
    gain_factors,
    timing_repeats,
) -> str:
    from .. import __version__

    dur = "the paper's 100 s" if duration is None else f"{duration:g} s (shortened)"
    sample = next(iter(tables.values())) if tables else None
    stride = sample.attrs.get("record_every", "?") if sample is not None else "?"
    period = sample.attrs.get("sample_period", float("nan")) if sample is not None else math.nan
    L = [
        "# Reproduction of the paper's Section IV",
        "",
        "Generated by `auvfunnel.paper.report` (auvfunnel "
        f"{__version__}) for scenario(s) {', '.join(map(str, scenarios))}, controllers "
        f"{', '.join(controllers)}, duration {dur}. Machine: {platform.machine()}, "
        f"{os.cpu_count()} CPU(s), Python {platform.python_version()}; gain factors "
        f"{', '.join(map(str, gain_factors))}, {timing_repeats} timing repeats. Regenerate with "
        "`auvfunnel.paper.report(out_dir, timing_repeats=...)` (the CLI's "
        "`python -m auvfunnel report --out DIR` calls it). The same call also "
        "writes per-scenario tables (`scenario{n}_metrics.md/.csv`, `*_axes.csv`, "
        "`*_gain_study.csv`) and figures (`scenario{n}_errors.png`, `_forces.png`, "
        "`_torques.png`) into its output folder; the figures are shown below each scenario's "
        "tables, every other number is inlined here.",
        "",
        "Paper: Elhaki, Shojaei, Shanahan, Montazeri, *Saturated Output-Feedback Hybrid "
        "Reinforcement Learning Controller for Submersible Vehicles Guaranteeing Output "
        "Constraints*, IEEE Access 9, 2021.",
        "",
        "## What is the paper's and what is the substitute",
        "",
        "* **The paper's values:** the NFRLC law and adaptive laws (Eq. 5-35), every controller "
        "gain of Section IV (funnel η0, η∞, a, α, β; Λ; k_o, λ1; critic σ̄, σ̲, means; Γ_w, δ_w, "
        "Γ_v, δ_v, Γ_f, δ_f; Q, Θ, p⁰, c_r, k1..k4, K_p), Scenario 2's changes (a_1..a_3 = 0.1, "
        "Λ = diag(12, 12, 12, 1, 1, 1)), the initial pose q(0) = (10, 10, 10, π/4, π/4, π/4), "
        "the claims checked below and the CPU times 62 / 46 / 15 ms.",
        "* **The specification's substitute benchmark (docs/spec.md §1),** because the paper takes them from its "
        'reference [6], whose numbers are not available: the vehicle "pe1999" (Pettersen & '
        "Egeland 1999 diagonal M, D, W = B = 1813 N, r_g = (0, 0, 0.02) m, quadratic "
        "unmodeled drag), the actuator limits τ_max = (300, 300, 300) N, (100, 100, 100) N m and "
        "r = 1, the disturbance δ(t), the helix x_d = 5cos 0.1t, y_d = 5 + 5 sin 0.1t, "
        "z_d = 5 + 0.1t, ψ_d = 0.05t, ν(0) = 0, RK4 with h = 1 ms over 100 s.",
        "* **Reconstructed baselines (docs/spec.md §4):** the paper does not print [6] or NPPOFC. "
        '"PPC-MNN" stands for [6] (NFRLC without the critic); "NPPOFC" is PPC-MNN without the '
        "performance transformation (funnels checked, not enforced). The PD controller is ours "
        "(a floor), not in the paper. A verdict on a baseline is therefore a verdict on these "
        "reconstructions, not on the authors' code.",
        "",
        "## Metrics",
        "",
        "docs/spec.md §6, computed by `auvfunnel.metrics.metrics`. Minimum margin "
        "min(η_u − e, e − η_l)/(η_u − η_l) over every integration step (≤ 0: breach; a "
        "funnel-enforcing run stops at its first breach). RMS and max |e| after the settling "
        "time: by default ln(20)/a_i per axis (the funnel's decaying part down to 5 %): 54.5 s "
        "(x, y, z) and 30 s (φ, θ, ψ) in Scenario 1, 30 s in Scenario 2. Integrals (IAE, "
        "control energy ∫τ_s² dt) by the trapezoidal rule on the recorded samples; RMS and "
        "saturation fraction (|τ_s,i| ≥ τ_max,i(1 − 1e-9), overall: any axis) as sample means; "
        f"total variation Σ‖τ_s,k+1 − τ_s,k‖ over recorded samples (stride {stride} steps = "
        f"{_fmt(period)} s; it depends on the stride). Overall rows: RMS root-sum-square over "
        "axes, energy and IAE summed over axes (mixed units: they rank controllers). "
        "Convergence time (claim 4): first time after which |e_i| ≤ 2 % of |e_i(0)| until the "
        "end (n/a: never).",
        "",
    ]
    L += ["## Verdicts", ""]
    L += _md(["claim", "verdict"], [[c["claim"], c["verdict"]] for c in claims]).splitlines()
    L.append("")
    for c in claims:
        L += [f"### {c['claim']}", "", f"**{c['verdict']}.**", ""]
        L += [f"* {line}" for line in c["detail"]]
        L.append("")

    for n in scenarios:
        t = tables[n]
        L += [
            f"## Scenario {n} tables",
            "",
            "Overall metrics per controller (the wall_time column comes from the parallel "
            "runs of compare(); the timing table below is serial):",
            "",
            _overall_md(t),
            "",
            "Minimum funnel margin per axis:",
            "",
            _margins_md(t),
            "",
        ]
        L += [
            f"![Scenario {n}: tracking errors in their funnels](scenario{n}_errors.png)",
            "",
            f"![Scenario {n}: forces](scenario{n}_forces.png)",
            "",
            f"![Scenario {n}: torques](scenario{n}_torques.png)",
            "",
        ]
        L += ["Convergence time per axis (s, 2 % of |e_i(0)|):", ""]
        L += _md(
            ["controller"] + list(AXES), [[LABELS.get(c, c)] + list(conv[n][c]) for c in conv[n]]
        ).splitlines()
        L.append("")
        if "nfrlc" in axes_tables[n].index.get_level_values(0):
            L += ["NFRLC per axis:", "", _axes_md(axes_tables[n].loc["nfrlc"]), ""]
        if n in gains:
            g = gains[n]
            ctrls = list(dict.fromkeys(g.index.get_level_values(0)))
            L += [
                f"Gain study (K_p and Λ scaled by {', '.join(map(str, gain_factors))}; "
                "min margin, * = breach / run stopped):",
                "",
            ]
            rows = []
            for kf in gain_factors:
                for lf in gain_factors:
                    row = [kf, lf]
                    for c in ctrls:
                        r = g.loc[(c, float(kf), float(lf))]
                        mark = "*" if r["breached"] else ""
                        row.append(f"{_fmt(r['min_margin'])}{mark}")
                    rows.append(row)
            L += _md(["K_p ×", "Λ ×"] + [LABELS.get(c, c) for c in ctrls], rows).splitlines()
            L.append("")
        tt = timing[n]
        L += [f"Wall time of the C++ loop, {timing_repeats} serial runs (ms):", ""]
        L += _md(
            ["controller", "median", "min", "max"],
            [
                [
                    LABELS.get(c, c),
                    1e3 * tt.loc[c, "median"],
                    1e3 * tt.loc[c, "min"],
                    1e3 * tt.loc[c, "max"],
                ]
                for c in tt.index
            ],
        ).splitlines()
        L.append("")
    units = tables[scenarios[0]] if scenarios else None
    if units is not None:
        L += ["## Units and aggregation", "", _units_md(units), ""]
    return "\n".join(L) + "\n"
