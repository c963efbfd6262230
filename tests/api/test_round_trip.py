"""Scenario round trips compared through the bound attributes, not through ``to_dict``.

``to_dict``, ``from_dict``, ``save_scenario`` and ``load_scenario`` all use the field lists of
``auvfunnel.scenarios``; comparing two ``to_dict`` outputs cannot see a field missing from
those lists (it would be dropped on both sides and reload as its default). Here every field of
the bound classes is found by introspection (``property`` objects of the pybind11 classes),
changed one at a time to a valid non-default value, saved, reloaded and compared field by field
with ``getattr``; and the field lists are checked against the bound classes' attributes.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import _leaves, _properties, _same, assert_same_scenario

import auvfunnel as af
from auvfunnel import _core
from auvfunnel import scenarios as sc

SECTIONS = [
    "vehicle",
    "environment",
    "trajectory",
    "gains",
    "allocation",
    "weights",
    "monitors",
    "sensors",
    "filter",
]
# a valid edit of a mount (a sensor's rotation must be a rotation matrix)
QUARTER_TURN = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


def _get(obj, path):
    for name in path:
        obj = obj[name] if isinstance(name, int) else getattr(obj, name)
    return obj


def _set(scenario, path, value):
    if path[0] == "trajectory":  # the property returns a copy
        trajectory = scenario.trajectory
        setattr(trajectory, path[1], value)
        scenario.trajectory = trajectory
        return
    if "thrusters" in path:  # a list property: a copy, edited and assigned back
        k = path.index("thrusters")
        owner = _get(scenario, path[:k])
        thrusters = owner.thrusters
        setattr(thrusters[path[k + 1]], path[-1], value)
        owner.thrusters = thrusters
        return
    setattr(_get(scenario, path[:-1]), path[-1], value)


def _candidates(value):
    """Values unlike ``value``, for one of which the scenario should stay valid."""
    if hasattr(type(value), "__members__"):  # a bound enum: its other members
        return [m for m in type(value).__members__.values() if m != value]
    if isinstance(value, bool):
        return [not value]
    if isinstance(value, int):
        return [value + 1, value + 2, max(0, value - 1)]
    if isinstance(value, float):
        if not np.isfinite(value):  # a monitor switched off
            return [1e6, 123.0]
        return [value * 1.001 + 1e-3, value * 0.999 - 1e-3, value + 0.5, 2.0 * value + 1.0]
    if isinstance(value, list):  # recorded weight entries
        return [[0, 3], [1], [0]]
    array = np.asarray(value, dtype=float)
    return [array * 1.001 + 1e-3, array * 0.999 + 1e-3, array + 0.5]


def _save_and_load(scenario, tmp_path):
    path = tmp_path / "s.toml"
    af.save_scenario(scenario, path)
    return af.load_scenario(path)


def test_field_lists_match_the_bound_classes():
    s = af.paper_scenario(1)
    assert sorted([*sc.TOP_FIELDS, *SECTIONS]) == _properties(s)
    assert sorted([*sc.VEHICLE_FIELDS, "thrusters"]) == _properties(s.vehicle)
    assert sorted(sc.ALLOCATION_FIELDS) == _properties(s.allocation)
    assert sorted(sc.THRUSTER_FIELDS) == _properties(_core.ThrusterParameters())
    assert sorted(sc.ENVIRONMENT_FIELDS) == _properties(s.environment)
    assert sorted(sc.WEIGHT_FIELDS) == _properties(s.weights)
    assert sorted(sc.MONITOR_FIELDS) == _properties(s.monitors)
    assert sorted(sc.GAIN_GROUPS) == _properties(s.gains)
    for group, names in sc.GAIN_GROUPS.items():
        assert sorted(names) == _properties(getattr(s.gains, group)), group
    assert set(sc.TRAJECTORY_FIELDS) == set(sc.TRAJECTORY_TYPES)
    trajectories = {
        "helix": _core.HelixTrajectory(),
        "constant": _core.ConstantTrajectory(),
        "sinusoid": _core.SinusoidTrajectory(),
        "table": _core.TableTrajectory([0.0, 1.0], np.zeros((2, 6))),
    }
    for kind, names in sc.TRAJECTORY_FIELDS.items():
        assert isinstance(trajectories[kind], sc.TRAJECTORY_TYPES[kind])
        assert sorted(names) == _properties(trajectories[kind]), kind
    # the reference's disturbance fields are environment fields
    assert set(sc.DISTURBANCE_FIELDS) <= set(sc.ENVIRONMENT_FIELDS)


def test_every_field_survives_the_toml_and_dict_round_trips(tmp_path):
    """Each field, one at a time, set to a valid value unlike its default, is reloaded as that
    value (and every other field is unchanged)."""
    base = af.paper_scenario(2)
    default = af.Scenario()
    # (the paper's vehicle has no thrusters: their fields are edited on the BlueROV2 below)
    leaves = [p for p, _ in _leaves(base) if p != ("vehicle", "thrusters")]
    assert len(leaves) > 50
    untested = []
    for path in leaves:
        edited = None
        candidates = [QUARTER_TURN] if path[-1] == "rotation" else _candidates(_get(base, path))
        for candidate in candidates:
            s = base.copy()
            try:
                _set(s, path, candidate)
                s.validate()
            except (ValueError, TypeError):
                continue
            if _same(_get(s, path), _get(default, path)):
                continue  # equal to the default: a dropped field would not show
            edited = s
            break
        if edited is None:
            untested.append(".".join(path))
            continue
        assert not _same(_get(edited, path), _get(base, path)), path
        assert_same_scenario(_save_and_load(edited, tmp_path), edited)
        assert_same_scenario(af.Scenario.from_dict(edited.to_dict()), edited)
        assert_same_scenario(af.Scenario.from_dict(edited.to_dict(), partial=False), edited)
    assert not untested, untested


def test_every_thruster_field_survives_the_round_trips(tmp_path):
    base = af.vehicle_scenario("bluerov2_heavy")
    leaves = [p for p, _ in _leaves(base) if "thrusters" in p and p[-1] not in ("len", "name")]
    assert len(leaves) == 8 * 10
    for path in leaves[:10] + leaves[-10:]:  # every field of the first and the last thruster
        value = _get(base, path)
        if path[-1] == "dynamics":
            candidates = [_core.ThrusterDynamics.none]
        elif path[-1] == "numerator":
            candidates = [[6000.0, 108700.0]]
        elif path[-1] == "denominator":
            candidates = [[1.0, 90.0, 9258.0, 108700.0]]
        elif path[-1] == "force_curve":
            candidates = [[9.0, 176.0, -404.1, 389.9, -140.3]]
        elif path[-1] == "direction":
            candidates = [np.array([0.0, 0.6, -0.8])]
        else:
            candidates = _candidates(value)
        for candidate in candidates:
            s = base.copy()
            try:
                _set(s, path, candidate)
                s.validate()
            except (ValueError, TypeError):
                continue
            break
        else:
            raise AssertionError(f"no valid edit of {path}")
        assert not _same(_get(s, path), value), path
        assert_same_scenario(_save_and_load(s, tmp_path), s)
        assert_same_scenario(af.Scenario.from_dict(s.to_dict(), partial=False), s)
    s = base.copy()
    thrusters = s.vehicle.thrusters
    thrusters[2].name = "starboard aft"
    s.vehicle.thrusters = thrusters
    assert_same_scenario(_save_and_load(s, tmp_path), s)


@pytest.mark.parametrize("kind", ["helix", "constant", "sinusoid", "table"])
def test_each_trajectory_kind_round_trips_field_by_field(kind, tmp_path):
    rng = np.random.default_rng(19)
    s = af.paper_scenario(1)
    if kind == "helix":
        t = _core.HelixTrajectory()
        for name in _properties(t):
            value = getattr(t, name)
            setattr(t, name, np.asarray(value) + rng.uniform(0.1, 0.3, np.shape(value)))
    elif kind == "constant":
        t = _core.ConstantTrajectory(rng.normal(size=6) / 10)
    elif kind == "sinusoid":
        t = _core.SinusoidTrajectory()
        for name in _properties(t):
            setattr(t, name, rng.normal(size=6) / 10)
    else:
        t = _core.TableTrajectory([0.0, 0.7, 2.0], rng.normal(size=(3, 6)) / 10)
    s.trajectory = t
    for name in _properties(t):
        value = getattr(t, name)
        assert np.any(np.asarray(value) != 0), name  # not a default that a drop would give
    assert_same_scenario(_save_and_load(s, tmp_path), s)
    assert_same_scenario(af.Scenario.from_dict(s.to_dict()), s)


def test_the_file_schema_is_read_from_the_bound_classes():
    """``auvfunnel.files`` builds its field lists with ``bound_fields`` (the same ``property``
    objects as ``_properties`` above, in the binding's order), and a file lists its keys in
    that order."""
    from auvfunnel import files

    s = af.paper_scenario(1)
    for obj in (s, s.vehicle, s.environment, s.allocation, s.weights, s.monitors, s.gains):
        names = files.bound_fields(obj)
        assert sorted(names) == _properties(obj)
        assert list(names) == [n for n in vars(type(obj)) if n in names]  # definition order
    assert files.bound_fields(_core.Scenario) == files.bound_fields(s)
    assert sc.VEHICLE_FIELDS is files.VEHICLE_FIELDS and sc.GAIN_GROUPS is files.GAIN_GROUPS
    d = s.to_dict()
    assert list(d["vehicle"]) == list(files.bound_fields(s.vehicle))
    assert list(d["gains"]["nfrlc"]) == list(files.bound_fields(s.gains.nfrlc))
    top = [k for k in d if not isinstance(d[k], dict)]
    assert top == ["format_version", *(n for n in files.bound_fields(s) if n not in files.SECTIONS)]
    assert [k for k in d if isinstance(d[k], dict)] == [
        "vehicle",
        "allocation",
        *(n for n in files.SECTIONS if n not in ("vehicle", "allocation")),
    ]


def test_a_field_added_to_a_bound_struct_is_written_and_read_without_a_list_to_edit():
    from auvfunnel import files

    class Wider(_core.MonitorSettings):
        """MonitorSettings with one more data attribute (what a new C++ field looks like)."""

        def _get(self):
            return getattr(self, "_extra", 1.5)

        def _set(self, value):
            self._extra = float(value)

        extra = property(_get, _set)

    wider = Wider()
    assert files.bound_fields(wider)[-1] == "extra"
    written = files._struct_to_dict(wider)
    assert written["extra"] == 1.5 and list(written)[:-1] == list(
        files.bound_fields(_core.MonitorSettings)
    )
    read = Wider()
    files._set_fields(read, {**written, "extra": 2.5}, "monitors")
    assert read.extra == 2.5 and read.max_weight_norm == wider.max_weight_norm
    with pytest.raises(ValueError, match="monitors.extra: expected a number, got a boolean"):
        files._set_fields(read, {"extra": True}, "monitors")


def test_a_file_written_before_interval_average_reads_point_samples(tmp_path):
    """A complete file from before ``sensors.imu.interval_average`` existed (its digest over a
    content without the key) loads, and its IMU reads point samples, as the file meant; a file
    without an older key is still refused."""
    import tomli_w

    from auvfunnel import files

    s = af.paper_scenario(1)
    s.sensors = af.SensorSuite.bluerov2()  # the preset's means: the key is true here
    for key, loads in (("interval_average", True), ("rate", False)):
        data = files.scenario_to_dict(s)
        del data["sensors"]["imu"][key]
        path = tmp_path / f"without_{key}.toml"
        path.write_bytes(tomli_w.dumps({"sha256": files._digest(data), **data}).encode())
        if loads:
            loaded = af.load_scenario(path)
            assert loaded.sensors.imu.interval_average is False
            assert loaded.sensors.imu.rate == s.sensors.imu.rate
        else:
            with pytest.raises(ValueError, match="sensors.imu.rate"):
                af.load_scenario(path)
