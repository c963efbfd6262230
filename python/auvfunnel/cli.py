"""The ``auvfunnel`` command line: run a scenario, compare controllers, write the report.

auvfunnel run paper1 --controller nfrlc --out results/
auvfunnel run bluerov2_heavy --controller pd --out bluerov2/
auvfunnel run my_scenario.toml --controller ppc_mnn --duration 20 --out out/
auvfunnel compare paper2 --controllers nfrlc ppc_mnn nppofc pd --out cmp/
auvfunnel report --out report/
auvfunnel run paper1 --controller nfrlc --control-period 0.01 --delay 0.01 --out digital/
auvfunnel run paper1 --controller mypackage.controllers:MyController --control-period 0.01
auvfunnel digital-study --out digital_study/ --store digital_store/
auvfunnel export-fmu bluerov2_heavy --what plant --out bluerov2.fmu
auvfunnel bench core-v1 --controller my_module:MyController --out bench/mine/
auvfunnel bench-report bench/mine/ bench/nfrlc/ --out scoreboard/
auvfunnel sweep paper1 --controllers nfrlc pd --samples 200 --uncertainty inertia=0.2 \
    --store mc_store/ --out mc/     # kill it at any moment; the same line resumes it
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from . import registry

CONTROLLERS = registry.ALL_NAMES
"""The controller names the subcommands accept (:data:`auvfunnel.registry.ALL_NAMES`: the built-in
laws and the field's)."""


def _controller(spec: str):
    """A built-in name, ``module:Class`` (a user controller class, made with no arguments) or a
    C++ plugin library ``lib.so[:options]``."""
    if spec in CONTROLLERS:
        return spec
    from .controllers import plugin_from_spec

    plugin = plugin_from_spec(spec)
    if plugin is not None:
        return plugin
    if ":" not in spec:
        raise ValueError(
            f"controller: '{spec}' is neither one of {', '.join(CONTROLLERS)}, module:Class nor "
            "a plugin lib.so"
        )
    import importlib

    module, _, name = spec.partition(":")
    try:
        factory = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as error:
        raise ValueError(f"controller: cannot import '{spec}' ({error})") from None
    return factory


def _scenario(
    name: str,
    duration: float | None,
    partial: bool = False,
    control_period: float | None = None,
    delay: float | None = None,
):
    from .scenarios import VEHICLE_SCENARIOS, load_scenario, paper_scenario, vehicle_scenario

    if name in ("paper1", "paper2", "1", "2"):
        scenario = paper_scenario(int(name[-1]))
    elif name in VEHICLE_SCENARIOS:
        scenario = vehicle_scenario(name)
    elif os.path.exists(name):
        scenario = load_scenario(name, partial=partial)
    else:
        raise ValueError(
            f"scenario '{name}' is neither paper1, paper2, {', '.join(VEHICLE_SCENARIOS)} nor an "
            "existing TOML file"
        )
    if duration is not None:
        scenario.duration = duration
    if control_period is not None:
        scenario.control_period = control_period
    if delay is not None:
        scenario.measurement_delay = delay
    scenario.validate()
    return scenario


def _write_metrics(frame, out: str, stem: str) -> None:
    frame.to_csv(os.path.join(out, f"{stem}.csv"))
    with open(os.path.join(out, f"{stem}.md"), "w") as handle:
        handle.write(frame.to_markdown() if _has_tabulate() else frame.to_string())
        handle.write("\n")


def _has_tabulate() -> bool:
    try:
        import tabulate  # noqa: F401
    except ImportError:
        return False
    return True


def cmd_run(args: argparse.Namespace) -> int:
    """``auvfunnel run``: one scenario, one controller; writes the results folder ``--out``.

    Returns 0 when the run finished, 2 when it ended early (breach, divergence, singularity).
    """
    import matplotlib

    matplotlib.use("Agg")
    import pandas as pd

    from . import plotting
    from .metrics import metrics
    from .simulation import simulate

    scenario = _scenario(
        args.scenario, args.duration, args.partial, args.control_period, args.delay
    )
    os.makedirs(args.out, exist_ok=True)
    result = simulate(scenario, _controller(args.controller), progress=None)
    result.save(os.path.join(args.out, "result.npz"))
    result.to_dataframe().to_csv(os.path.join(args.out, "signals.csv"))
    scenario.to_toml(os.path.join(args.out, "scenario.toml"))
    table = metrics(result)
    _write_metrics(table, args.out, "metrics")
    figure = plotting.figure_sheet(result, title=f"{args.scenario}: {result.controller}")
    figure_path = os.path.join(args.out, "figure_sheet.png")
    figure.savefig(figure_path, dpi=args.dpi)
    written = "result.npz, signals.csv, scenario.toml, metrics.csv, metrics.md, figure_sheet.png"
    if result.has_thrusters:
        import matplotlib.pyplot as plt

        thruster_figure, ax = plt.subplots(figsize=(9, 4.5), layout="constrained")
        plotting.plot_thruster_forces(result, ax=ax, title=f"{args.scenario}: thruster forces")
        thruster_figure.savefig(os.path.join(args.out, "thrusters.png"), dpi=args.dpi)
        plt.close(thruster_figure)
        written += ", thrusters.png"
    with pd.option_context("display.width", 160, "display.max_columns", 20):
        print(
            f"status: {result.status_name} at t = {result.status.time:g} s ({result.status.message})"
        )
        print(table.to_string(float_format=lambda v: f"{v:.4g}"))
    print(f"wrote {args.out}/{written}")
    return 0 if result.finished else 2


def cmd_compare(args: argparse.Namespace) -> int:
    """``auvfunnel compare``: several controllers on one scenario (:func:`~auvfunnel.compare`)."""
    import matplotlib

    matplotlib.use("Agg")

    from . import plotting
    from .comparison import compare

    scenario = _scenario(
        args.scenario, args.duration, args.partial, args.control_period, args.delay
    )
    os.makedirs(args.out, exist_ok=True)
    comparison = compare(scenario, controllers=[_controller(c) for c in args.controllers])
    table, results = comparison.table, comparison.results
    _write_metrics(table, args.out, "comparison")
    for name, result in results.items():
        result.save(os.path.join(args.out, f"{name}.npz"))
    figure = plotting.figure_sheet(list(results.values()), title=args.scenario)
    figure.savefig(os.path.join(args.out, "figure_sheet.png"), dpi=args.dpi)
    print(table.to_string(float_format=lambda v: f"{v:.4g}"))
    print(
        f"wrote {args.out}/comparison.csv, comparison.md, figure_sheet.png and one .npz per controller"
    )
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    """``auvfunnel report``: the paper-reproduction report (:func:`auvfunnel.paper.report`)."""
    import matplotlib

    matplotlib.use("Agg")
    from .paper.reproduction import report

    os.makedirs(args.out, exist_ok=True)
    report(args.out, controllers=tuple(args.controllers), duration=args.duration)
    print(f"wrote the reproduction report to {args.out}/reproduction.md")
    return 0


def cmd_digital_study(args: argparse.Namespace) -> int:
    """``auvfunnel digital-study``: the control-rate and delay study (docs/digital.md)."""
    from .paper.studies import main as study

    return study(
        ["--out", args.out]
        + ([] if args.duration is None else ["--duration", str(args.duration)])
        + ([] if args.store is None else ["--store", args.store])
    )


def _assignments(items: Sequence[str], what: str) -> dict[str, str]:
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name or not value:
            raise ValueError(f"{what}: expected NAME=VALUE, got {item!r}")
        out[name] = value
    return out


def _uncertainty(items: Sequence[str]):
    from dataclasses import fields

    from .uncertainty import Uncertainty

    known = {f.name: f.type for f in fields(Uncertainty)}
    values: dict = {}
    for name, text in _assignments(items, "--uncertainty").items():
        if name not in known:
            raise ValueError(f"--uncertainty: unknown field {name!r} (one of {', '.join(known)})")
        if name == "random_disturbance_phase":
            if text.lower() not in ("true", "false", "1", "0"):
                raise ValueError(f"--uncertainty: {name} takes true or false, got {text!r}")
            values[name] = text.lower() in ("true", "1")
        else:
            try:
                values[name] = float(text)
            except ValueError:
                raise ValueError(f"--uncertainty: {name}={text!r} is not a number") from None
    return Uncertainty(**values) if values else None


def _grid(items: Sequence[str]) -> dict[str, list[float]]:
    grid = {}
    for path, text in _assignments(items, "--grid").items():
        try:
            grid[path] = [float(v) for v in text.split(",")]
        except ValueError:
            raise ValueError(
                f"--grid: {path}={text!r}: expected numbers separated by commas"
            ) from None
    return grid


def cmd_sweep(args: argparse.Namespace) -> int:
    """``auvfunnel sweep``: a Monte Carlo / grid sweep, resumable with ``--store``."""
    from .sweep import sweep

    scenario = _scenario(args.scenario, args.duration, args.partial, args.control_period)
    controllers = [_controller(spec) for spec in args.controllers]
    frame = sweep(
        scenario,
        grid=_grid(args.grid),
        samples=args.samples,
        seed=args.seed,
        controllers=controllers,
        uncertainty=_uncertainty(args.uncertainty),
        backend=args.backend,
        workers=args.workers,
        store=args.store,
        progress=None,
    )
    os.makedirs(args.out, exist_ok=True)
    frame.to_csv(os.path.join(args.out, "sweep.csv"))
    kept = frame["status"].eq("finished") & frame.filter(like="min_margin_").gt(0.0).all(axis=1)
    table = (
        frame.assign(kept=kept)
        .groupby("controller")
        .agg(cases=("status", "size"), kept=("kept", "mean"), rms_error=("rms_error", "mean"))
    )
    print(table.to_string())
    where = f" (store: {args.store})" if args.store else ""
    print(f"wrote {args.out}/sweep.csv ({len(frame)} cases){where}")
    return 0


def cmd_gym_baselines(args: argparse.Namespace) -> int:
    """``auvfunnel gym-baselines``: the built-in controllers' returns on the Gymnasium env."""
    from .gym import ENV_ID, reference_returns

    scenario = _scenario(args.scenario, args.duration)
    returns = reference_returns(
        tuple(args.controllers),
        seeds=tuple(range(args.seeds)),
        scenario=scenario,
        control_period=args.control_period,
    )
    print(
        f"reference returns on {ENV_ID} ({args.scenario}, "
        f"{1.0 / args.control_period:g} Hz, seeds 0..{args.seeds - 1}):"
    )
    for name, values in returns.items():
        print(
            f"  {name:8s} mean {sum(values) / len(values):9.2f}   per seed "
            + " ".join(f"{v:.2f}" for v in values)
        )
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """``auvfunnel bench``: score a controller on a benchmark suite (docs/bench.md)."""
    from . import bench

    result = bench.run(
        args.suite,
        args.controller,
        args.out,
        name=args.name,
        backend=args.backend,
        workers=args.workers,
        progress=None,
    )
    a = result.aggregate
    print(
        f"{result.controller} on {result.suite_id}: score {a['score']:.4f}, funnel kept in "
        f"{a['kept']}/{a['cases']} cases [{a['kept_low']:.2f}, {a['kept_high']:.2f}], "
        f"quality {a['quality']:.4f}"
    )
    print(
        result.scores_frame()[
            ["cases", "kept", "margin_median", "rms_error", "total_variation"]
        ].to_string()
    )
    print(f"wrote {args.out}/results.json and timing.json")
    return 0


def cmd_bench_report(args: argparse.Namespace) -> int:
    """``auvfunnel bench-report``: the scoreboard of several bench results."""
    from .bench import builtin_results, load_result, report

    results = [load_result(folder) for folder in args.results]
    if args.builtins:
        if not results:
            raise ValueError("bench-report --builtins: give at least one result folder")
        given = {r.controller for r in results}
        shipped = [r for r in builtin_results(results[0].suite_id) if r.controller not in given]
        if not shipped:
            raise ValueError(
                f"bench-report --builtins: no built-in results shipped for {results[0].suite_id} "
                "and this package version (run benchmarks/scoreboard.py)"
            )
        results += shipped
    paths = report(results, args.out)
    print(f"wrote {paths['markdown']} and {paths['html']}")
    return 0


def _digital_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--control-period",
        type=float,
        default=None,
        help="T_c of the digital loop [s] (a multiple of dt; 0 = continuous)",
    )
    parser.add_argument(
        "--delay", type=float, default=None, help="measurement delay [s] (a multiple of dt)"
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``auvfunnel`` command (subcommands run, compare, report)."""
    parser = argparse.ArgumentParser(
        prog="auvfunnel",
        description="Simulate the paper's NFRLC and its baselines on a 6-DOF AUV (the scenarios of docs/spec.md).",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run one scenario with one controller")
    run.add_argument("scenario", help="paper1, paper2 or a scenario TOML file")
    run.add_argument(
        "--controller",
        default="nfrlc",
        help=f"one of {', '.join(CONTROLLERS)}, or module:Class of your own controller",
    )
    _digital_options(run)
    run.add_argument(
        "--partial",
        action="store_true",
        help="accept a hand-written TOML file listing only what differs from Scenario 1",
    )
    run.add_argument("--duration", type=float, default=None, help="override the duration [s]")
    run.add_argument("--out", default="results", help="output folder (created)")
    run.add_argument("--dpi", type=int, default=110)
    run.set_defaults(func=cmd_run)
    cmp = sub.add_parser("compare", help="run several controllers on one scenario")
    cmp.add_argument("scenario", help="paper1, paper2 or a scenario TOML file")
    cmp.add_argument(
        "--controllers",
        nargs="+",
        default=list(registry.NAMES),
        help="names (default: the paper's four; also "
        + ", ".join(registry.FIELD_NAMES)
        + ") and/or module:Class of your own controllers",
    )
    _digital_options(cmp)
    cmp.add_argument(
        "--partial",
        action="store_true",
        help="accept a hand-written TOML file listing only what differs from Scenario 1",
    )
    cmp.add_argument("--duration", type=float, default=None)
    cmp.add_argument("--out", default="comparison")
    cmp.add_argument("--dpi", type=int, default=110)
    cmp.set_defaults(func=cmd_compare)
    rep = sub.add_parser("report", help="tables, figures and claim-by-claim reproduction notes")
    rep.add_argument("--out", default="report")
    rep.add_argument(
        "--controllers", nargs="+", default=list(registry.NAMES), choices=registry.NAMES
    )
    rep.add_argument("--duration", type=float, default=None)
    rep.set_defaults(func=cmd_report)
    dig = sub.add_parser(
        "digital-study",
        help="NFRLC, PPC-MNN and PD at control periods 0-50 ms and delays 0-2 periods",
    )
    dig.add_argument("--out", default="digital_study")
    dig.add_argument("--duration", type=float, default=None)
    dig.add_argument(
        "--store", default=None, help="a folder: each run stored as it ends; the same line resumes"
    )
    dig.set_defaults(func=cmd_digital_study)
    swp = sub.add_parser(
        "sweep", help="Monte Carlo / grid sweep over perturbed plants (resumable with --store)"
    )
    swp.add_argument("scenario", help="paper1, paper2, a vehicle scenario or a TOML file")
    swp.add_argument("--controllers", nargs="+", default=["nfrlc"], help="names or module:Class")
    swp.add_argument("--samples", type=int, default=10, help="perturbed plants per grid point")
    swp.add_argument("--seed", type=int, default=0)
    swp.add_argument(
        "--uncertainty",
        nargs="*",
        default=[],
        metavar="FIELD=VALUE",
        help="fields of auvfunnel.Uncertainty, e.g. inertia=0.2 linear_damping=0.2",
    )
    swp.add_argument(
        "--grid",
        nargs="*",
        default=[],
        metavar="PATH=V1,V2",
        help="scenario parameter paths and values, e.g. gains.funnel.a[0:3]=0.5,1.0",
    )
    swp.add_argument("--backend", default="threads", choices=["threads", "processes", "dask"])
    swp.add_argument("--workers", type=int, default=None)
    swp.add_argument(
        "--store", default=None, help="a folder: each case stored as it ends; the same line resumes"
    )
    swp.add_argument("--control-period", type=float, default=None)
    swp.add_argument("--partial", action="store_true")
    swp.add_argument("--duration", type=float, default=None)
    swp.add_argument("--out", default="sweep")
    swp.set_defaults(func=cmd_sweep)
    from .fmi import add_cli as add_fmi_cli

    add_fmi_cli(sub)  # export-fmu
    bench = sub.add_parser(
        "bench", help="score a controller on a fixed, versioned benchmark suite (core-v1, quick)"
    )
    bench.add_argument("suite", help="a suite id (core-v1, quick-v1), name (core) or TOML file")
    bench.add_argument(
        "--controller",
        required=True,
        help="a built-in law, <law>@tuned (lc_ppc, funnel, backstepping at the gains tuned for "
        "each task's plant), module:Class of your own, a C++ plugin lib.so[:options], or a "
        "Stable-Baselines3 policy .zip",
    )
    bench.add_argument("--out", required=True, help="result folder (resumes when it exists)")
    bench.add_argument("--name", default=None, help="the name a policy is reported under")
    bench.add_argument("--backend", default="threads", choices=["threads", "processes", "dask"])
    bench.add_argument("--workers", type=int, default=None)
    bench.set_defaults(func=cmd_bench)
    bench_report = sub.add_parser(
        "bench-report", help="a Markdown and HTML scoreboard of bench result folders"
    )
    bench_report.add_argument("results", nargs="*", help="folders written by auvfunnel bench")
    bench_report.add_argument(
        "--builtins",
        action="store_true",
        help="add the shipped results of every built-in law on the same suite",
    )
    bench_report.add_argument("--out", default="scoreboard")
    bench_report.set_defaults(func=cmd_bench_report)
    gym = sub.add_parser(
        "gym-baselines",
        help="returns of the built-in controllers on the Gymnasium env (reference scores)",
    )
    gym.add_argument("scenario", nargs="?", default="paper1")
    gym.add_argument("--controllers", nargs="+", default=["nfrlc", "ppc_mnn", "pd"])
    gym.add_argument("--seeds", type=int, default=3)
    gym.add_argument("--control-period", type=float, default=0.05)
    gym.add_argument("--duration", type=float, default=None)
    gym.set_defaults(func=cmd_gym_baselines)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``auvfunnel`` command: a ``ValueError`` or a store that cannot be
    written prints its message (exit 1); Ctrl-C of a stored run says what is stored (exit 130)."""
    from .store import StoreWriteError

    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (ValueError, StoreWriteError) as error:
        print(f"auvfunnel: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as interrupt:
        print(f"auvfunnel: {interrupt}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
