"""The scoreboard: any number of bench results side by side, as Markdown and static HTML.

``report(["results/pd", "results/nfrlc"], "scoreboard/")`` writes ``scoreboard.md``,
``scoreboard.html`` and the figures they show (``figures/*.png``): the ranking by the suite's
aggregate, the funnel-kept rate with its Wilson 95 % interval per task and condition, the
distribution of the true error's smallest margin per task, breach rates with their intervals,
and effort against accuracy per controller.
"""

from __future__ import annotations

import html
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .run import BenchResult, load_result
from .score import rank

__all__ = ["report"]


def _fmt(value: Any, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    if isinstance(value, float):
        if value != 0 and (abs(value) >= 1e4 or abs(value) < 1e-3):
            return f"{value:.{digits - 1}e}"
        return f"{value:.{digits}g}" if abs(value) >= 1 else f"{value:.{digits}f}"
    return str(value)


def _rate(entry: dict[str, Any]) -> str:
    return f"{entry['kept']}/{entry['cases']} [{entry['kept_low']:.2f}, {entry['kept_high']:.2f}]"


def _time_per_case(result: BenchResult) -> float:
    timing = result.timing or {}
    cases = len(result.rows)
    wall = timing.get("case_wall_time_sum")
    return float(wall) / cases if wall is not None and cases else math.nan


def _tables(results: Sequence[BenchResult]) -> list[tuple[str, list[str], list[list[str]]]]:
    """(title, header, rows) of every table of the report."""
    tables = []
    ranked = rank(results)
    tables.append(
        (
            "Ranking (by funnel-kept cases, then quality; score = (K + Q) / (N + 1))",
            ["rank", "controller", "score", "kept K/N [95 % CI]", "quality Q", "s per case"],
            [
                [
                    str(i + 1),
                    r.controller,
                    f"{r.aggregate['score']:.4f}",
                    _rate(r.aggregate),
                    f"{r.aggregate['quality']:.4f}",
                    _fmt(_time_per_case(r)),
                ]
                for i, r in enumerate(ranked)
            ],
        )
    )
    first = ranked[0]
    keys = [(s["task"], s["condition"]) for s in first.scores]
    scores = {r.controller: {(s["task"], s["condition"]): s for s in r.scores} for r in ranked}
    tables.append(
        (
            "Funnel kept (true error), per task and condition: kept/cases [Wilson 95 %]",
            ["task", "condition", *[r.controller for r in ranked]],
            [[t, c, *[_rate(scores[r.controller][(t, c)]) for r in ranked]] for t, c in keys],
        )
    )
    tables.append(
        (
            "Smallest true-error margin: median (5 % quantile)",
            ["task", "condition", *[r.controller for r in ranked]],
            [
                [
                    t,
                    c,
                    *[
                        f"{_fmt(scores[r.controller][(t, c)]['margin_median'])} "
                        f"({_fmt(scores[r.controller][(t, c)]['margin_p05'])})"
                        for r in ranked
                    ],
                ]
                for t, c in keys
            ],
        )
    )
    for metric, title in (
        ("rms_error", "RMS error after the settling time [m, rad]"),
        ("control_energy", "Control energy"),
        ("saturation_fraction", "Saturation fraction"),
        ("total_variation", "Total variation of tau"),
        ("sign_change_rate", "Chatter: sign changes of d tau/dt per second"),
        ("high_frequency_fraction", "Chatter: fraction of tau's power above the cutoff"),
    ):
        tables.append(
            (
                f"{title} (mean over the cases)",
                ["task", "condition", *[r.controller for r in ranked]],
                [
                    [t, c, *[_fmt(scores[r.controller][(t, c)][metric]) for r in ranked]]
                    for t, c in keys
                ],
            )
        )
    return tables


def _figures(results: Sequence[BenchResult], folder: Path) -> list[tuple[str, str]]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    folder.mkdir(parents=True, exist_ok=True)
    ranked = rank(results)
    names = [r.controller for r in ranked]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    out = []
    tasks = list(dict.fromkeys(s["task"] for s in ranked[0].scores))
    for task in tasks:
        conditions = [s["condition"] for s in ranked[0].scores if s["task"] == task]
        fig, ax = plt.subplots(figsize=(min(14.0, 2.0 + 1.4 * len(conditions)), 3.6))
        width = 0.8 / max(1, len(names))
        for j, result in enumerate(ranked):
            for i, condition in enumerate(conditions):
                margins = [
                    r.get("min_margin", math.nan)
                    for r in result.rows
                    if r["task"] == task and r["condition"] == condition
                ]
                margins = [m for m in margins if m is not None and math.isfinite(m)]
                x = i + (j - (len(names) - 1) / 2) * width
                if margins:
                    ax.scatter(
                        np.full(len(margins), x),
                        margins,
                        s=12,
                        color=colors[j % len(colors)],
                        label=result.controller if i == 0 else None,
                        zorder=3,
                    )
                    ax.hlines(
                        np.median(margins),
                        x - width / 2,
                        x + width / 2,
                        color=colors[j % len(colors)],
                    )
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_yscale("symlog", linthresh=0.1)  # breaches can be far deeper than margins are wide
        ax.set_xticks(range(len(conditions)), conditions, rotation=20)
        ax.set_ylabel("smallest true-error margin (symlog)")
        ax.set_title(f"{task}: margin of every case (line: median; < 0: funnel left)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        name = f"margins_{task}.png"
        fig.savefig(folder / name, dpi=100)
        plt.close(fig)
        out.append((name, f"{task}: the smallest true-error margin of every case"))
    rows_of_panels = math.ceil(len(tasks) / 2)
    fig, axes = plt.subplots(
        rows_of_panels, 2, figsize=(13.0, 2.8 * rows_of_panels), squeeze=False, sharey=True
    )
    width = 0.8 / max(1, len(names))
    for panel, task in zip(axes.flat, tasks):
        conditions = [s["condition"] for s in ranked[0].scores if s["task"] == task]
        for j, result in enumerate(ranked):
            by_key = {(s["task"], s["condition"]): s for s in result.scores}
            xs = np.arange(len(conditions)) + (j - (len(names) - 1) / 2) * width
            rates = np.array([by_key[(task, c)]["kept_rate"] for c in conditions])
            low = rates - np.array([by_key[(task, c)]["kept_low"] for c in conditions])
            high = np.array([by_key[(task, c)]["kept_high"] for c in conditions]) - rates
            panel.errorbar(
                xs,
                1.0 - rates,
                yerr=[high, low],
                fmt="o",
                ms=3,
                capsize=2,
                color=colors[j % len(colors)],
                label=result.controller,
            )
        panel.set_xticks(range(len(conditions)), conditions, fontsize=8)
        panel.set_title(task, fontsize=9)
        panel.set_ylim(-0.05, 1.05)
        panel.set_ylabel("breach rate")
    for panel in list(axes.flat)[len(tasks) :]:
        panel.set_visible(False)
    axes.flat[0].legend(fontsize=7, ncol=min(4, len(names)))
    fig.suptitle("Breach rate (1 - kept rate) with its Wilson 95 % interval", fontsize=10)
    fig.tight_layout()
    fig.savefig(folder / "breach_rates.png", dpi=100)
    plt.close(fig)
    out.append(("breach_rates.png", "Breach rate (1 - kept rate) with its Wilson 95 % interval"))
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    markers = "osD^v<>ph*"
    for j, result in enumerate(ranked):
        for t, task in enumerate(tasks):
            rows = [r for r in result.rows if r["task"] == task and r.get("kept")]
            rms = [r["rms_error"] for r in rows if math.isfinite(r.get("rms_error", math.nan))]
            tv = [
                r["total_variation"]
                for r in rows
                if math.isfinite(r.get("total_variation", math.nan))
            ]
            if rms and tv:
                ax.scatter(
                    np.mean(tv),
                    np.mean(rms),
                    color=colors[j % len(colors)],
                    marker=markers[t % len(markers)],
                    label=f"{result.controller}" if t == 0 else None,
                )
    for t, task in enumerate(tasks):
        ax.scatter([], [], color="gray", marker=markers[t % len(markers)], label=task)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("total variation of tau (mean over kept cases)")
    ax.set_ylabel("RMS error (mean over kept cases)")
    ax.set_title("Effort against accuracy (lower left is better)")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(folder / "effort_accuracy.png", dpi=100)
    plt.close(fig)
    out.append(("effort_accuracy.png", "Effort (total variation) against accuracy (RMS error)"))
    return out


def _markdown(results, tables, figures, figure_dir: str) -> str:
    first = results[0]
    lines = [
        f"# Scoreboard: {first.suite_id}",
        "",
        f"Suite `{first.suite_id}` (SHA-256 `{first.suite_sha256[:16]}…`), "
        f"auvfunnel {', '.join(sorted({r.package_version for r in results}))}, "
        f"{len(results)} controllers, {len(first.rows)} cases each. A case *keeps* its funnel "
        "when it finishes with the true error inside the funnel on every axis at every step.",
        "",
    ]
    for title, header, rows in tables:
        lines += [f"## {title}", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        lines += ["| " + " | ".join(row) + " |" for row in rows]
        lines.append("")
    lines += ["## Figures", ""]
    for name, caption in figures:
        lines += [f"![{caption}]({figure_dir}/{name})", "", f"*{caption}*", ""]
    return "\n".join(lines)


def _html(results, tables, figures, figure_dir: str) -> str:
    first = results[0]
    parts = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'>",
        f"<title>Scoreboard: {html.escape(first.suite_id)}</title>",
        "<style>body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em}"
        "table{border-collapse:collapse;margin:1em 0;font-size:0.85em}"
        "td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}"
        "th{background:#eef}td:first-child,td:nth-child(2){text-align:left}"
        "img{max-width:100%}</style></head><body>",
        f"<h1>Scoreboard: {html.escape(first.suite_id)}</h1>",
        f"<p>Suite <code>{html.escape(first.suite_id)}</code> (SHA-256 "
        f"<code>{first.suite_sha256[:16]}…</code>), {len(results)} controllers, "
        f"{len(first.rows)} cases each. A case <em>keeps</em> its funnel when it finishes with "
        "the true error inside the funnel on every axis at every step.</p>",
    ]
    for title, header, rows in tables:
        parts.append(f"<h2>{html.escape(title)}</h2><table><tr>")
        parts += [f"<th>{html.escape(h)}</th>" for h in header]
        parts.append("</tr>")
        for row in rows:
            parts.append("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>")
        parts.append("</table>")
    parts.append("<h2>Figures</h2>")
    for name, caption in figures:
        parts.append(
            f"<figure><img src='{figure_dir}/{name}' alt='{html.escape(caption)}'>"
            f"<figcaption>{html.escape(caption)}</figcaption></figure>"
        )
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def report(
    results: Sequence[str | os.PathLike | BenchResult], out: str | os.PathLike
) -> dict[str, Path]:
    """Write ``scoreboard.md``, ``scoreboard.html`` and ``figures/`` into ``out`` for the
    bench ``results`` (folders written by :func:`auvfunnel.bench.run`, or results). They must
    be of the same suite (ValueError naming them otherwise); two results with the same
    controller name are refused. Returns the paths written."""
    loaded = [r if isinstance(r, BenchResult) else load_result(r) for r in results]
    if not loaded:
        raise ValueError("bench-report: give at least one result folder")
    names = [r.controller for r in loaded]
    if len(set(names)) != len(names):
        raise ValueError(f"bench-report: two results share a controller name in {names}")
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    tables = _tables(loaded)
    figures = _figures(loaded, folder / "figures")
    paths = {"markdown": folder / "scoreboard.md", "html": folder / "scoreboard.html"}
    paths["markdown"].write_text(_markdown(loaded, tables, figures, "figures"))
    paths["html"].write_text(_html(loaded, tables, figures, "figures"))
    return paths
