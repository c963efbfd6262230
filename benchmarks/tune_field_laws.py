"""The tuning of the field laws (auvfunnel.tuning): every law on every shipped plant with the same
objective and budget; prints TUNED_FIELD_FACTORS for python/auvfunnel/tuning.py at the end
(paste it over the one there, then run ``ruff format``).

    python3 benchmarks/tune_field_laws.py [--trials 160] [--plants 2] [--laws ...] [--targets ...]
"""

from __future__ import annotations

import argparse
import json
import time

import auvfunnel as af
from auvfunnel.tuning import SEARCH_SPACES, tune_field_law

TARGETS = ("paper1", "paper2", "bluerov2_heavy", "rexrov2")


def scenario_of(target: str) -> af.Scenario:
    if target.startswith("paper"):
        return af.paper_scenario(int(target[-1]))
    return af.vehicle_scenario(target)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=160)
    parser.add_argument("--plants", type=int, default=2)
    parser.add_argument("--laws", nargs="+", default=list(SEARCH_SPACES))
    parser.add_argument("--targets", nargs="+", default=list(TARGETS))
    parser.add_argument("--out", default=None, help="JSON file of the results")
    args = parser.parse_args()
    found = {}
    for target in args.targets:
        for name in args.laws:
            started = time.perf_counter()
            best, study = tune_field_law(name, scenario_of(target), args.trials, args.plants)
            kept = study.best_trial.user_attrs.get("kept")
            found[f"{name}/{target}"] = {"factors": best, "value": study.best_value, "kept": kept}
            print(
                f"{name:13s} {target:15s} best {study.best_value:8.3f} kept {kept} "
                f"({time.perf_counter() - started:.0f} s) {json.dumps(best)}",
                flush=True,
            )
    if args.out:
        with open(args.out, "w") as f:
            json.dump(found, f, indent=1)
    print()
    print(literal(found))


def literal(found: dict) -> str:
    """TUNED_FIELD_FACTORS as Python source, as python/auvfunnel/tuning.py holds it: factors
    rounded to four decimals, the objective in a comment, a comment line (the defaults) where
    no trial kept the funnel on every plant."""
    lines = ["TUNED_FIELD_FACTORS: dict[tuple[str, str], dict[str, float]] = {"]
    for key, entry in found.items():
        name, target = key.split("/")
        value = entry["value"]
        if not entry["kept"] or value > 0:
            lines.append(
                f"    # ({name!r}, {target!r}): no trial kept the funnel on every plant "
                f"(best {value:.3f}): the defaults"
            )
            continue
        lines.append(f'    ("{name}", "{target}"): {{')
        lines += [f'        "{k}": {round(v, 4)},' for k, v in entry["factors"].items()]
        lines.append(f"    }},  # objective {value:.3f}")
    return "\n".join(lines + ["}"])


if __name__ == "__main__":
    main()
