"""Atheris (libFuzzer for Python) harness for the scenario-file parser and Scenario.from_dict.

Each input is one of (chosen by its first byte):

* ``0``: the rest is a scenario TOML file, fed to :func:`auvfunnel.load_scenario` (written to a
  temp file) — the seed corpus holds ``paper_scenario(1).to_toml()`` variations in this mode;
* ``1``: the rest drives a :class:`atheris.FuzzedDataProvider` that builds a nested dict (keys
  mostly from the scenario format) for :meth:`auvfunnel.Scenario.from_dict`;
* ``2``: the rest edits a valid scenario dict (replace/delete/add entries) before from_dict.

A scenario that parses is then run: ``ClosedLoop`` with a fuzzed controller for a few steps
(its duration capped first so the recorder stays small). Any exception other than ValueError or
TypeError, a crash, a status outside the documented ones or a non-finite state in a loop that
is still running or finished is a bug. With ``AUVFUNNEL_FUZZ_STRICT_FINITE=1`` the recorded
signals must be finite too (known to fail for huge parameters; see docs/reliability.md).

Run::

    python3 tests/slow/fuzz_scenario.py -max_total_time=60 [CORPUS_DIR ...]

Without a corpus directory a seed corpus is written to a temp dir. ``write_seed_corpus(dir)``
writes it for other callers (tests/slow/test_fuzz.py).
"""

from __future__ import annotations

import os
import pathlib
import sys
import tempfile

import atheris

with atheris.instrument_imports(include=["auvfunnel", "tomllib", "tomli", "tomli_w"]):
    try:
        import tomllib  # noqa: F401 (imported here so that its parser is instrumented)
    except ModuleNotFoundError:  # Python < 3.11
        import tomli  # noqa: F401
    import tomli_w  # noqa: F401

    import auvfunnel as af
    from auvfunnel import scenarios as _scenarios

import numpy as np

CONTROLLERS = ("nfrlc", "ppc_mnn", "nppofc", "pd")
FINAL = {
    af.Status.running,
    af.Status.finished,
    af.Status.funnel_breach,
    af.Status.diverged,
    af.Status.singular_attitude,
}
STRICT_FINITE = os.environ.get("AUVFUNNEL_FUZZ_STRICT_FINITE") == "1"
KEYS = sorted(
    {
        "format_version",
        *_scenarios.TOP_FIELDS,
        "vehicle",
        "environment",
        "trajectory",
        "gains",
        "weights",
        "monitors",
        "kind",
        *_scenarios.VEHICLE_FIELDS,
        *_scenarios.ENVIRONMENT_FIELDS,
        *_scenarios.GAIN_GROUPS,
        *(f for v in _scenarios.GAIN_GROUPS.values() for f in v),
        *(f for v in _scenarios.TRAJECTORY_FIELDS.values() for f in v),
        *_scenarios.TRAJECTORY_TYPES,
        *_scenarios.WEIGHT_FIELDS,
        *_scenarios.MONITOR_FIELDS,
    }
)
_TEMP = tempfile.NamedTemporaryFile(prefix="fuzz-scenario-", suffix=".toml", delete=False)
_TEMP.close()


def _value(fdp: atheris.FuzzedDataProvider, depth: int = 0):
    kind = fdp.ConsumeIntInRange(0, 11 if depth < 3 else 7)
    if kind == 0:
        return None
    if kind == 1:
        return fdp.ConsumeBool()
    if kind == 2:
        return fdp.ConsumeInt(fdp.ConsumeIntInRange(1, 10))
    if kind == 3:
        return fdp.ConsumeFloat()
    if kind == 4:
        return fdp.ConsumeRegularFloat()
    if kind == 5:
        return fdp.ConsumeUnicodeNoSurrogates(fdp.ConsumeIntInRange(0, 8))
    if kind == 6:
        return fdp.PickValueInList(list(_scenarios.TRAJECTORY_TYPES))
    if kind == 7:
        return fdp.ConsumeFloatList(fdp.PickValueInList([0, 1, 3, 4, 6, 7]))
    if kind == 8:
        n = fdp.PickValueInList([0, 1, 2, 5, 6])
        return [fdp.ConsumeFloatList(fdp.PickValueInList([5, 6, 6, 7])) for _ in range(n)]
    if kind == 9:
        return [_value(fdp, depth + 1) for _ in range(fdp.ConsumeIntInRange(0, 6))]
    return _dict(fdp, depth + 1)


def _key(fdp):
    if fdp.ConsumeIntInRange(0, 7) == 0:
        return fdp.ConsumeUnicodeNoSurrogates(fdp.ConsumeIntInRange(0, 6))
    return fdp.PickValueInList(KEYS)


def _dict(fdp, depth=0):
    return {_key(fdp): _value(fdp, depth) for _ in range(fdp.ConsumeIntInRange(0, 6))}


def _edited_scenario_dict(fdp):
    d = af.paper_scenario(1 + fdp.ConsumeIntInRange(0, 1)).to_dict()
    for _ in range(fdp.ConsumeIntInRange(1, 6)):
        node = d
        while isinstance(node, dict) and node and fdp.ConsumeBool():
            key = fdp.PickValueInList(sorted(node, key=str))
            if not isinstance(node[key], dict):
                break
            node = node[key]
        if not isinstance(node, dict):
            continue
        action = fdp.ConsumeIntInRange(0, 2)
        if action == 0 or not node:
            node[_key(fdp)] = _value(fdp)
        elif action == 1:
            del node[fdp.PickValueInList(sorted(node, key=str))]
        else:
            node[fdp.PickValueInList(sorted(node, key=str))] = _value(fdp)
    return d


def _exercise(scenario, fdp):
    """Run a parsed scenario for a few steps."""
    assert isinstance(scenario, af.Scenario)
    scenario.validate()
    again = af.Scenario.from_dict(scenario.to_dict())  # a valid scenario round-trips
    assert again.to_dict() == scenario.to_dict()
    scenario.duration = min(scenario.duration, 40 * scenario.dt)
    controller = CONTROLLERS[fdp.ConsumeIntInRange(0, 3)]
    try:
        loop = af.ClosedLoop(scenario, controller)
    except ValueError:
        return
    status = loop.run(fdp.ConsumeIntInRange(1, 40))
    assert status in FINAL, status
    info = loop.status
    assert isinstance(info.message, str) and info.message
    if status in (af.Status.running, af.Status.finished):
        assert np.all(np.isfinite(loop.state)), info
    if STRICT_FINITE:
        for name, values in loop.signals().items():
            assert np.all(np.isfinite(values)), (name, info)


def TestOneInput(data: bytes) -> None:  # noqa: N802 (libFuzzer's name)
    if not data:
        return
    mode, body = data[0] % 3, data[1:]
    fdp = atheris.FuzzedDataProvider(body)
    try:
        if mode == 0:
            with open(_TEMP.name, "wb") as handle:
                handle.write(body)
            scenario = af.load_scenario(_TEMP.name)
        elif mode == 1:
            scenario = af.Scenario.from_dict(_dict(fdp) if fdp.ConsumeBool() else _value(fdp))
        else:
            scenario = af.Scenario.from_dict(_edited_scenario_dict(fdp))
    except (ValueError, TypeError):
        return
    _exercise(scenario, fdp)


def write_seed_corpus(directory) -> list[pathlib.Path]:
    """Write a small seed corpus (mode-0 TOML files and a few mode-1/2 inputs) to directory."""
    directory = pathlib.Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    variants = []
    for number in (1, 2):
        s = af.paper_scenario(number)
        variants.append(s)
        for controller_duration in (0.05, 0.5):
            t = s.copy()
            t.duration = controller_duration
            t.record_every = 3
            variants.append(t)
    s = af.paper_scenario(1)
    s.trajectory = af.TableTrajectory(
        [0.0, 0.5, 1.0], np.tile([9.0, 9.0, 9.5, 0.7, 0.7, 0.7], (3, 1))
    )
    variants.append(s)
    s = af.paper_scenario(1)
    s.trajectory = af.ConstantTrajectory([9.0, 9.0, 9.0, 0.5, 0.5, 0.5])
    s.environment.measurement_noise_std[:] = 1e-4
    s.environment.current_std[:] = 0.05
    s.environment.seed = 42
    s.weights.w_entries = [0, 5]
    s.monitors.max_observer_rate = 1e3
    variants.append(s)
    s = af.paper_scenario(1)
    sinusoid = af.SinusoidTrajectory()
    sinusoid.offset = [10.0, 10.0, 10.0, 0.7, 0.7, 0.7]
    sinusoid.amplitude[:] = 0.3
    sinusoid.frequency[:] = 0.5
    s.trajectory = sinusoid
    variants.append(s)
    written = []
    for k, scenario in enumerate(variants):
        path = directory / f"seed-{k:02d}.toml"
        scenario.to_toml(path)
        text = path.read_bytes()
        path.write_bytes(b"\x00" + text)
        written.append(path)
    for k, payload in enumerate(
        [b"\x01" + bytes(range(64)), b"\x02" + bytes(range(255, 0, -3)), b"\x02\x00"]
    ):
        path = directory / f"seed-dict-{k}.bin"
        path.write_bytes(payload)
        written.append(path)
    return written


def main(argv: list[str]) -> None:
    corpus = [a for a in argv[1:] if not a.startswith("-")]
    if not corpus:
        seed_dir = tempfile.mkdtemp(prefix="fuzz-scenario-corpus-")
        write_seed_corpus(seed_dir)
        argv = [*argv, seed_dir]
    atheris.Setup(argv, TestOneInput)
    atheris.Fuzz()


if __name__ == "__main__":
    try:
        main(sys.argv)
    finally:
        try:
            os.unlink(_TEMP.name)
        except OSError:
            pass
