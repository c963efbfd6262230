"""Scenario files whose *parsed values* are wrong: the digest is recomputed, so a damaged value
reaches ``scenario_from_dict`` and the field validation instead of failing on TOML syntax or on
the ``sha256`` check (what byte flips and line edits of a file mostly do).

Every refusal must be a ``ValueError`` naming the key; every accepted file must load the value
written, field by field; booleans are refused where numbers are expected (TOML's ``true`` would
otherwise load as 1 into ``record_every``, ``seed``, ``weights.every``, ...).
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
import tomli_w
from conftest import _leaves, _same, names_field
from hypothesis import event, given
from hypothesis import strategies as st

import auvfunnel as af
from auvfunnel.scenarios import _digest

LEAVES = sorted(p for p, _ in _leaves(af.paper_scenario(1)) if p[0] != "trajectory")
TRAJECTORY_LEAVES = [("trajectory", n) for n in ("radius", "center", "pitch", "yaw_rate")]


def _key(path) -> list[str]:
    """The key path of a bound attribute path in the scenario dict (gains are nested too)."""
    return list(path)


def _put(d, path, value):
    node = d
    for name in path[:-1]:
        node = node[name]
    node[path[-1]] = value


def _write(tmp_path, d, digest=True):
    path = tmp_path / "s.toml"
    data = {"sha256": _digest(d), **d} if digest else d
    path.write_text(tomli_w.dumps(data))
    return path


def _names_the_field(message: str, path) -> bool:
    """The dotted key, or the field's own name in the validators' '<field>[<i>]: ' form."""
    return names_field(message, ".".join(path))


def _load(path, partial):
    try:
        return af.load_scenario(path, partial=partial), None
    except ValueError as error:
        message = str(error)
        # the parser and the digest were passed: the refusal is about the value
        assert "sha256" not in message and "not a valid scenario TOML" not in message, message
        return None, message


# --------------------------------------------------------------------- every field, one bad value


def _nan_like(value):
    if isinstance(value, str):  # an enum's name (allocation.method)
        return float("nan")
    if isinstance(value, bool):
        return float("nan")
    if isinstance(value, (int, float)):
        return float("nan")
    if isinstance(value, list):
        return [float("nan")] if not value else [float("nan"), *value[1:]]
    array = np.array(value, dtype=float)
    array.flat[array.size // 2] = np.nan
    return array.tolist()


@pytest.mark.parametrize("path", LEAVES + TRAJECTORY_LEAVES, ids=".".join)
def test_nan_in_any_field_of_a_file_is_refused_naming_it(tmp_path, path):
    d = af.paper_scenario(1).to_dict()
    _put(d, _key(path), _nan_like(_leaves_dict(d, path)))
    for partial in (False, True):
        loaded, message = _load(_write(tmp_path, d, digest=not partial), partial)
        assert loaded is None, f"{'.'.join(path)} = NaN was accepted"
        assert _names_the_field(message, path), message


def _leaves_dict(d, path):
    node = d
    for name in path:
        node = node[name]
    return node


@pytest.mark.parametrize("path", LEAVES + TRAJECTORY_LEAVES, ids=".".join)
def test_booleans_where_numbers_are_expected_are_refused(tmp_path, path):
    d = af.paper_scenario(1).to_dict()
    value = _leaves_dict(d, path)
    if isinstance(value, bool):  # weights.enabled: a number where a boolean is expected
        bad = [1, 0.0, "true"]
    elif isinstance(value, list) and not value:  # recorded weight entries: none by default
        bad = [True, [True], [0, True]]
    elif isinstance(value, list):
        flat = np.array(value, dtype=object).ravel().tolist()
        bad = [True, np.array([True] * len(flat)).reshape(np.shape(value)).tolist()]
        bad.append(value[:-1] + [True] if value and not isinstance(value[0], list) else True)
    else:
        bad = [True, False]
    for b in bad:
        _put(d, _key(path), b)
        for partial in (False, True):
            loaded, message = _load(_write(tmp_path, d, digest=not partial), partial)
            assert loaded is None, f"{'.'.join(path)} = {b!r} was accepted"
            assert _names_the_field(message, path), message


def test_booleans_are_refused_in_a_table_trajectory(tmp_path):
    d = af.paper_scenario(1).to_dict()
    d["trajectory"] = {"kind": "table", "times": [0.0, True], "poses": [[0.0] * 6] * 2}
    _, message = _load(_write(tmp_path, d), False)
    assert message is not None and "trajectory.times" in message
    d["trajectory"] = {"kind": "table", "times": [0.0, 1.0], "poses": [[0.0] * 6, [True] * 6]}
    _, message = _load(_write(tmp_path, d), False)
    assert message is not None and "trajectory.poses" in message


def test_direct_from_dict_refuses_booleans_too():
    for key in ("record_every", "duration"):
        with pytest.raises(ValueError, match=key):
            af.Scenario.from_dict({key: True})
    with pytest.raises(ValueError, match="weights.enabled"):
        af.Scenario.from_dict({"weights": {"enabled": 1}})
    assert af.Scenario.from_dict({"weights": {"enabled": np.bool_(True)}}).weights.enabled


# ------------------------------------------------------------------ random values, strict or not

VALUES = st.recursive(
    st.one_of(
        st.booleans(),
        st.integers(-(2**70), 2**70),
        st.floats(),
        st.text(max_size=4),
        st.sampled_from([0, 1, 2, -1, 0.5, 1e300, -1e-300, 2**63, 2**64]),
    ),
    lambda children: st.lists(children, max_size=7),
    max_leaves=12,
)


@st.composite
def edited_dicts(draw):
    """A complete scenario dict with 1 to 3 fields given random parsed values (and, for the
    partial loader, other keys deleted)."""
    d = af.paper_scenario(draw(st.sampled_from([1, 2]))).to_dict()
    original = copy.deepcopy(d)  # plausible values scale the unedited default
    edits = {}
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(LEAVES + TRAJECTORY_LEAVES))
        if draw(st.booleans()):  # a plausible value: the default scaled, ints nudged
            default = _leaves_dict(original, path)
            if isinstance(default, bool):
                value = draw(st.booleans())
            elif isinstance(default, str):  # an enum's name (allocation.method)
                value = draw(st.sampled_from(list(af.AllocationMethod.__members__)))
            elif isinstance(default, int):
                value = default + draw(st.integers(0, 5))
            elif isinstance(default, list) and (not default or isinstance(default[0], int)):
                value = draw(st.lists(st.integers(0, 41), max_size=4))
            else:
                factor = draw(st.floats(0.5, 2.0))
                value = (np.asarray(default, dtype=float) * factor).tolist()
        else:
            value = draw(VALUES)
        _put(d, _key(path), value)
        edits[path] = value
    return d, edits


def _check_loaded(loaded, edits):
    """An accepted file holds exactly the values written (the last edit of each path)."""
    loaded.validate()
    for path, value in edits.items():
        got = loaded
        for name in path:
            got = getattr(got, name)
        if hasattr(type(got), "__members__"):  # an enum, written as its name
            assert got.name == value, (path, got, value)
            continue
        assert not _has_bool_where_number(got, value), (path, value)
        if isinstance(got, bool):
            assert got is value
        elif isinstance(got, (list, int)):
            assert got == value and not isinstance(value, bool), (path, got, value)
        else:
            want = np.asarray(value, dtype=float).reshape(np.shape(got))
            assert _same(np.asarray(got, dtype=float), want), (path, got, value)


def _has_bool_where_number(got, value):
    if isinstance(got, bool):
        return False
    return bool(np.any([isinstance(v, bool) for v in np.ravel(np.array(value, dtype=object))]))


@given(case=edited_dicts(), partial=st.booleans(), drop=st.lists(st.integers(0, 11), max_size=3))
def test_random_parsed_values_are_refused_naming_the_key_or_loaded_exactly(
    tmp_path_factory, case, partial, drop
):
    d, edits = case
    if partial:  # the partial loader also takes missing keys from Scenario 1
        for k in sorted(set(drop), reverse=True):
            keys = [key for key in d if key != "format_version"]
            d.pop(keys[k % len(keys)], None)
        edits = {p: v for p, v in edits.items() if p[0] in d}
    path = _write(tmp_path_factory.mktemp("v"), d, digest=not partial)
    loaded, message = _load(path, partial)
    if loaded is None:
        event("refused")
        assert any(_names_the_field(message, p) for p in edits) or "q0" in message, message
    else:
        event("loaded")
        _check_loaded(loaded, edits)
