"""Tests of auvfunnel.plotting: the panels (a)-(p) of the paper's Figures 4/5."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import require

matplotlib = require("matplotlib")  # the test extra: fail, never skip
matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402

import auvfunnel as af  # noqa: E402
from auvfunnel import plotting  # noqa: E402

CONTROLLERS = ("nfrlc", "ppc_mnn", "nppofc")


def _scenario(number: int = 1, duration: float = 5.0):
    s = af.paper_scenario(number)
    s.duration = duration
    s.record_every = 50
    return s


@pytest.fixture(scope="module")
def runs():
    s = _scenario()
    return [af.simulate(s, c) for c in CONTROLLERS]


@pytest.fixture(scope="module")
def one(runs):
    return runs[0]


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _data_lines(ax):
    """2-D lines carrying data (more than two points: not axhlines)."""
    return [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 2]


def _entries(ax):
    """(x, y) of every drawn data line: the 2-D lines with more than two points and each line
    of a line collection (the weight panels draw their entries as one collection)."""
    from matplotlib.collections import LineCollection

    out = [
        (np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float))
        for ln in _data_lines(ax)
    ]
    for collection in ax.collections:
        if isinstance(collection, LineCollection):
            out += [(seg[:, 0], seg[:, 1]) for seg in collection.get_segments()]
    return out


def _has_line(ax, x, y):
    x, y = np.asarray(x), np.asarray(y)
    for ln in ax.get_lines():
        lx, ly = np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)
        if lx.shape == x.shape and np.allclose(lx, x) and np.allclose(ly, y):
            return True
    return False


def _has_entry(ax, x, y):
    x, y = np.asarray(x), np.asarray(y)
    return any(
        lx.shape == x.shape and np.allclose(lx, x) and np.allclose(ly, y) for lx, ly in _entries(ax)
    )


def _hlines(ax):
    """y values of the horizontal lines (axhline) of ``ax``."""
    out = []
    for ln in ax.get_lines():
        y = np.asarray(ln.get_ydata(), float)
        x = np.asarray(ln.get_xdata(), float)
        if len(y) == 2 and y[0] == y[1] and np.allclose(x, [0, 1]):
            out.append(float(y[0]))
    return sorted(out)


def _legend_texts(ax):
    leg = ax.get_legend()
    assert leg is not None, "panel has no legend"
    return [t.get_text() for t in leg.get_texts()]


# ------------------------------------------------------------------------------- basics
def test_import_does_not_need_matplotlib():
    code = (
        "import sys, auvfunnel, auvfunnel.plotting\n"
        "assert 'matplotlib' not in sys.modules, 'matplotlib imported eagerly'\n"
    )
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(Path(af.__file__).resolve().parent.parent), env.get("PYTHONPATH", "")]
    )
    subprocess.run([sys.executable, "-c", code], check=True, env=env)


def test_panels_registry_covers_a_to_p():
    assert list(plotting.PANELS) == list("abcdefghijklmnop")
    for panel in plotting.PANELS.values():
        func, description = panel
        assert callable(func)
        assert isinstance(description, str) and description
    assert plotting.PANELS["a"].function is plotting.plot_trajectory_3d
    assert plotting.PANELS["i"].function is plotting.plot_forces
    assert plotting.PANELS["p"].function is plotting.plot_observer_error
    for k, letter in enumerate("cdefgh"):
        assert plotting.PANELS[letter].function.keywords == {"axis": k}


def test_public_functions_have_docstrings():
    for name in plotting.__all__:
        obj = getattr(plotting, name)
        if callable(obj) and not isinstance(obj, dict):
            assert obj.__doc__ and obj.__doc__.strip(), name
    for letter, panel in plotting.PANELS.items():
        if letter in "cdefgh":
            continue
        assert f"Panel ({letter})" in panel.function.__doc__, letter


@pytest.mark.parametrize("letter", list("abcdefghijklmnop"))
@pytest.mark.parametrize("several", [False, True])
def test_every_panel_draws_on_one_and_several(runs, letter, several):
    results = runs if several else runs[0]
    func = plotting.PANELS[letter].function
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d") if letter == "a" else fig.add_subplot()
    out = func(results, ax=ax)
    assert out is ax
    assert ax.get_lines() or _entries(ax), f"panel {letter} drew no line"
    assert ax.get_legend() is not None, f"panel {letter} has no legend"
    if letter != "a":
        assert ax.get_xlabel() == "t [s]"
    assert ax.get_ylabel()
    fig.canvas.draw()


@pytest.mark.parametrize("letter", list("abcdefghijklmnop"))
def test_every_panel_creates_its_own_axes(one, letter):
    ax = plotting.PANELS[letter].function(one)
    assert ax is not None and ax.figure is not None


def test_labels_argument_and_dict_input(runs):
    ax = plotting.plot_error(runs, 0, labels=["A", "B", "C"])
    assert {"A", "B", "C"} <= set(_legend_texts(ax))
    ax = plotting.plot_error({"first": runs[0], "second": runs[1]}, 1)
    assert {"first", "second"} <= set(_legend_texts(ax))
    with pytest.raises(ValueError):
        plotting.plot_error(runs, 0, labels=["only one"])
    with pytest.raises(ValueError):
        plotting.plot_p_hat([])


def test_same_controller_twice_gets_distinct_labels(one):
    ax = plotting.plot_error([one, one], 0)
    texts = _legend_texts(ax)
    assert "nfrlc #1" in texts and "nfrlc #2" in texts


def test_style_kwargs_reach_the_data_lines(one):
    ax = plotting.plot_error(one, 2, linewidth=3.5)
    line = [ln for ln in ax.get_lines() if ln.get_label() == "nfrlc"][0]
    assert line.get_linewidth() == 3.5


# ---------------------------------------------------------------------------- panel (a)
def test_trajectory_3d_draws_paths_and_desired(runs):
    ax = plotting.plot_trajectory_3d(runs)
    assert ax.name == "3d"
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    assert set(CONTROLLERS) | {"desired"} <= set(lines)
    for r in runs:
        x, y, z = lines[r.controller].get_data_3d()
        np.testing.assert_allclose(np.c_[x, y, z], r.q[:, :3])
    x, y, z = lines["desired"].get_data_3d()
    np.testing.assert_allclose(np.c_[x, y, z], runs[0].q_desired[:, :3])
    # The shared desired path is drawn once.
    assert (
        sum(ln.get_label() == "desired" or ln.get_linestyle() == "--" for ln in ax.get_lines()) == 1
    )
    assert ax.get_xlabel() == "x [m]" and ax.get_zlabel() == "z [m]"


def test_trajectory_3d_rejects_2d_axes(one):
    _, ax = plt.subplots()
    with pytest.raises(ValueError, match="3-D"):
        plotting.plot_trajectory_3d(one, ax=ax)


# ---------------------------------------------------------------------------- panel (b)
def test_p_hat_six_lines_per_result(runs, one):
    ax = plotting.plot_p_hat(one)
    assert len(_data_lines(ax)) == 6
    for j in range(6):
        assert _has_line(ax, one.t, one.p_hat[:, j])
    ax = plotting.plot_p_hat(runs)
    assert len(_data_lines(ax)) == 6 * len(runs)
    for r in runs:
        assert _has_line(ax, r.t, r.p_hat[:, 5])
    assert set(CONTROLLERS) <= set(_legend_texts(ax))


# ------------------------------------------------------------------------ panels (c)-(h)
@pytest.mark.parametrize("axis", range(6))
def test_error_panel_has_funnel_and_error(runs, axis):
    ax = plotting.plot_error(runs, axis)
    polys = [c for c in ax.collections if isinstance(c, PolyCollection)]
    assert len(polys) == 1, "a shared funnel is shaded once"
    verts = polys[0].get_paths()[0].vertices
    r = runs[0]
    lo, hi = r.eta_lower[:, axis], r.eta_upper[:, axis]
    assert np.isclose(verts[:, 1].max(), hi.max())
    assert np.isclose(verts[:, 1].min(), lo.min())
    assert np.isclose(verts[:, 0].min(), r.t[0]) and np.isclose(verts[:, 0].max(), r.t[-1])
    assert _has_line(ax, r.t, lo) and _has_line(ax, r.t, hi)
    for res in runs:
        line = [ln for ln in ax.get_lines() if ln.get_label() == res.controller]
        assert len(line) == 1
        np.testing.assert_allclose(line[0].get_ydata(), res.e[:, axis])
        np.testing.assert_allclose(line[0].get_xdata(), res.t)
    unit = "m" if axis < 3 else "rad"
    assert ax.get_ylabel().endswith(f"[{unit}]")
    assert "funnel" in _legend_texts(ax)


def test_error_panel_shades_each_distinct_funnel():
    s1 = _scenario(1)
    s2 = _scenario(1)
    s2.gains.funnel.a = np.array(s2.gains.funnel.a) * 3.0
    r1, r2 = af.simulate(s1, "nfrlc"), af.simulate(s2, "nfrlc")
    ax = plotting.plot_error([r1, r2], 0, labels=["slow", "fast"])
    polys = [c for c in ax.collections if isinstance(c, PolyCollection)]
    assert len(polys) == 2
    assert {"funnel (slow)", "funnel (fast)"} <= set(_legend_texts(ax))
    # Each band is the funnel of its own run.
    for poly, r in zip(polys, (r1, r2)):
        y = poly.get_paths()[0].vertices[:, 1]
        assert np.isclose(y.max(), r.eta_upper[:, 0].max())
        assert np.isclose(y.min(), r.eta_lower[:, 0].min())
    assert not np.allclose(r1.eta_upper[-1, 0], r2.eta_upper[-1, 0])
    ax = plotting.plot_error(r1, 0, funnel=False)
    assert not [c for c in ax.collections if isinstance(c, PolyCollection)]


def test_error_panel_rejects_bad_axis(one):
    with pytest.raises(ValueError):
        plotting.plot_error(one, 6)


def test_error_panel_symlog(one):
    ax = plotting.plot_error(one, 0, yscale="symlog")
    assert ax.get_yscale() == "symlog"


def test_plot_errors_draws_six_axes(runs):
    axes = plotting.plot_errors(runs)
    assert len(axes) == 6
    for k, ax in enumerate(axes):
        assert _has_line(ax, runs[1].t, runs[1].e[:, k])
        assert ax.get_ylabel().startswith(plotting.ERROR_SYMBOLS[k])
    fig, grid = plt.subplots(3, 2)
    out = plotting.plot_errors(runs[0], axes=grid)
    assert list(out) == list(grid.ravel())
    with pytest.raises(ValueError):
        plotting.plot_errors(runs[0], axes=grid.ravel()[:4])


# ------------------------------------------------------------------------ panels (i)-(j)
@pytest.mark.parametrize(
    "func, cols", [(plotting.plot_forces, slice(0, 3)), (plotting.plot_torques, slice(3, 6))]
)
def test_inputs_panel_draws_applied_and_limits(runs, func, cols):
    for results in (runs[0], runs):
        ax = func(results)
        items = results if isinstance(results, list) else [results]
        tau_max = np.asarray(items[0].scenario.vehicle.tau_max)[cols]
        limits = _hlines(ax)
        for v in np.unique(tau_max):
            assert v in limits and -v in limits
        dashed = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == 2]
        assert all(ln.get_linestyle() == "--" for ln in dashed)
        for r in items:
            for j in range(3):
                assert _has_line(ax, r.t, r.tau_applied[:, cols][:, j])
        assert len(_data_lines(ax)) == 3 * len(items)
        unit = "[N]" if cols.start == 0 else "[N m]"
        assert ax.get_ylabel().endswith(unit)
        texts = " ".join(_legend_texts(ax))
        assert "tau" in texts
    ax = func(runs[0], commanded=True)
    assert len(_data_lines(ax)) == 6
    for j in range(3):
        assert _has_line(ax, runs[0].t, runs[0].tau[:, cols][:, j])
    ax = func(runs[0], limits=False)
    assert not _hlines(ax)


def test_force_limits_follow_the_vehicle():
    s = _scenario()
    s.vehicle.tau_max = np.array([250.0, 250.0, 250.0, 80.0, 80.0, 80.0])
    r = af.simulate(s, "nfrlc")
    assert _hlines(plotting.plot_forces(r)) == [-250.0, 250.0]
    assert _hlines(plotting.plot_torques(r)) == [-80.0, 80.0]


# ---------------------------------------------------------------------------- panel (k)
def test_weight_norms(runs, one):
    ax = plotting.plot_weight_norms(one)
    for name in ("W_norm", "V_norm", "F_norm"):
        assert _has_line(ax, one.t, getattr(one, name))
    assert len(_data_lines(ax)) == 3
    ax = plotting.plot_weight_norms(runs, include_F=False)
    assert len(_data_lines(ax)) == 2 * len(runs)
    for r in runs:
        assert _has_line(ax, r.t, r.V_norm)


# ------------------------------------------------------------------------ panels (l)-(m)
@pytest.mark.parametrize(
    "func, cols",
    [
        (plotting.plot_reinforcement_linear, [0, 1, 2]),
        (plotting.plot_reinforcement_angular, [3, 4, 5]),
    ],
)
def test_reinforcement(runs, func, cols):
    ax = func(runs[0])
    assert len(_data_lines(ax)) == 3
    for j in cols:
        assert _has_line(ax, runs[0].t, runs[0].reinforcement[:, j])
    other = [c for c in range(6) if c not in cols]
    assert not any(_has_line(ax, runs[0].t, runs[0].reinforcement[:, j]) for j in other)
    ax = func(runs)
    assert len(_data_lines(ax)) == 3 * len(runs)


# ------------------------------------------------------------------------ panels (n)-(o)
@pytest.mark.parametrize("decimate", [True, False])
def test_weight_entries(runs, one, decimate):
    ax = plotting.plot_W_weights(one, decimate=decimate)
    assert len(_entries(ax)) == one.W.shape[1] == 42
    for k in (0, 17, 41):
        assert _has_entry(ax, one.t_weights, one.W[:, k])
    ax = plotting.plot_V_weights(one, decimate=decimate)
    assert len(_entries(ax)) == one.V.shape[1]
    assert _has_entry(ax, one.t_weights, one.V[:, 123])
    ax = plotting.plot_V_weights(runs, decimate=decimate)
    assert len(_entries(ax)) == sum(r.V.shape[1] for r in runs)
    assert set(CONTROLLERS) <= set(_legend_texts(ax))


def test_weight_entries_look_as_lines_do(one):
    """The decimated weight panel's one collection has the colours, width, caps and view
    limits of the lines ``ax.plot`` makes of the same entries (decimate=False)."""
    import matplotlib as mpl

    drawn = {}
    for decimate in (True, False):
        fig = plt.figure(figsize=(6, 4))
        ax = plotting.plot_W_weights(one, ax=fig.add_subplot(), decimate=decimate)
        fig.canvas.draw()
        drawn[decimate] = ax
    collection, lines = drawn[True].collections[0], _data_lines(drawn[False])
    colors = [mpl.colors.to_rgba(ln.get_color()) for ln in lines]
    np.testing.assert_array_equal(collection.get_colors(), colors)
    assert set(collection.get_linewidths()) == {ln.get_linewidth() for ln in lines} == {0.7}
    assert collection.get_capstyle() == lines[0].get_solid_capstyle()
    assert collection.get_joinstyle() == lines[0].get_solid_joinstyle()
    np.testing.assert_allclose(drawn[True].get_xlim(), drawn[False].get_xlim())
    np.testing.assert_allclose(drawn[True].get_ylim(), drawn[False].get_ylim())


def test_weight_entries_chosen_subset():
    s = _scenario()
    s.weights.v_entries = [0, 5, 100]
    r = af.simulate(s, "nfrlc")
    assert r.V.shape[1] == 3
    ax = plotting.plot_V_weights(r)
    assert len(_entries(ax)) == 3


# ---------------------------------------------------------------------------- panel (p)
def test_observer_error(runs, one):
    ax = plotting.plot_observer_error(one)
    assert len(_data_lines(ax)) == 6
    for j in range(6):
        assert _has_line(ax, one.t, one.observer_error[:, j])
    ax = plotting.plot_observer_error(runs, color_by="result")
    assert len(_data_lines(ax)) == 6 * len(runs)
    with pytest.raises(ValueError):
        plotting.plot_observer_error(runs, color_by="nonsense")


# ------------------------------------------------------------------------- figure sheet
@pytest.mark.parametrize("several", [False, True])
def test_figure_sheet(runs, tmp_path, several):
    fig = plotting.figure_sheet(runs if several else runs[0], title="Scenario 1")
    axes = fig.get_axes()
    assert len(axes) == 16
    titles = [ax.get_title(loc="left") for ax in axes]
    for letter, title in zip("abcdefghijklmnop", titles):
        assert title.startswith(f"({letter})"), title
    assert axes[0].name == "3d"
    assert all(ax.name != "3d" for ax in axes[1:])
    assert fig._suptitle is not None and fig._suptitle.get_text() == "Scenario 1"
    # Panel (c) is the x error with its funnel.
    assert _has_line(axes[2], runs[0].t, runs[0].e[:, 0])
    assert any(isinstance(c, PolyCollection) for c in axes[2].collections)
    path = tmp_path / "sheet.png"
    fig.savefig(path, dpi=40)
    assert path.stat().st_size > 10_000


def test_figure_sheet_reuses_a_figure(one):
    fig = plt.figure()
    fig.add_subplot()
    out = plotting.figure_sheet(one, fig=fig)
    assert out is fig and len(fig.get_axes()) == 16


def _sheet_with_big_values(monkeypatch):
    """Panels (k) and (l) of a sheet swapped for signals of 5e6 (a y offset text "1e6" that lifts
    the title) and of 40,000 (5-digit tick labels): decorations the layout must make room for."""

    def big(scale):
        def panel(results, ax=None, labels=None, legend=True, decimate=True, **style):
            r = results[0]
            ax.plot(r.t, scale * np.sin(r.t) ** 2, label="big")
            ax.set_xlabel(plotting.TIME_LABEL)
            ax.set_ylabel("big signal [-]")
            ax.legend(loc=legend)
            return ax

        return plotting.Panel(panel, "a large signal")

    monkeypatch.setitem(plotting.PANELS, "k", big(5e6))
    monkeypatch.setitem(plotting.PANELS, "l", big(4e4))


def _check_sheet_decorations(fig, dpi=60):
    """What a reader of the sheet sees: every panel with its title, labels and legend; no two
    panels' decorations (tick labels, axis labels, titles) overlapping; all inside the figure;
    no title on an offset text or on the suptitle."""
    fig.set_dpi(dpi)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    axes = fig.get_axes()
    assert len(axes) == 16
    page = fig.bbox.padded(0.5)
    boxes = []
    for ax, letter in zip(axes, "abcdefghijklmnop"):
        assert ax.get_title(loc="left").startswith(f"({letter}) "), letter
        assert ax.get_xlabel() and ax.get_ylabel(), letter
        assert _legend_texts(ax), letter
        box = ax.get_tightbbox(renderer)
        assert page.containsx(box.x0) and page.containsx(box.x1), f"({letter}) leaves the page"
        assert page.containsy(box.y0) and page.containsy(box.y1), f"({letter}) leaves the page"
        title = ax._left_title.get_window_extent(renderer)
        offset = ax.yaxis.offsetText
        if ax.name != "3d" and offset.get_visible() and offset.get_text():
            shown = offset.get_window_extent(renderer)
            assert title.y0 >= shown.y1 - 0.5, f"the title of ({letter}) is on its offset text"
        if fig._suptitle is not None:
            assert title.y1 <= fig._suptitle.get_window_extent(renderer).y0 + 0.5, letter
        boxes.append((letter, box))
    for i, (a, box_a) in enumerate(boxes):
        for b, box_b in boxes[i + 1 :]:
            overlap_x = min(box_a.x1, box_b.x1) - max(box_a.x0, box_b.x0)
            overlap_y = min(box_a.y1, box_b.y1) - max(box_a.y0, box_b.y0)
            assert min(overlap_x, overlap_y) <= 0.5, f"panels ({a}) and ({b}) overlap"


@pytest.mark.parametrize("several", [False, True])
def test_figure_sheet_leaves_room_for_every_decoration(runs, several):
    fig = plotting.figure_sheet(runs if several else runs[0], title="Scenario 1")
    assert fig.get_layout_engine() is None  # placed once: savefig draws it once
    _check_sheet_decorations(fig)


def test_figure_sheet_makes_room_for_wide_tick_labels_and_offset_texts(one, monkeypatch):
    _sheet_with_big_values(monkeypatch)
    fig = plotting.figure_sheet(one, title="Scenario 1")
    _check_sheet_decorations(fig)
    k, l = fig.axes[10], fig.axes[11]
    assert k.yaxis.offsetText.get_text() == "1e6"
    assert max(len(t.get_text()) for t in l.yaxis.get_ticklabels()) >= 5  # "40000"
    # The title above the offset text is lifted; the others sit on their axes.
    assert k._left_title.get_position()[1] > 1.0
    assert l._left_title.get_position()[1] == 1.0


def test_figure_sheet_into_a_constrained_figure(one):
    fig = plt.figure(figsize=(22, 17), layout="constrained")
    plotting.figure_sheet(one, fig=fig)
    before = [ax.get_position().bounds for ax in fig.axes]
    _check_sheet_decorations(fig)
    assert [ax.get_position().bounds for ax in fig.axes] == before  # not laid out again


def _constrained_sheet(results, title):
    """The sheet as matplotlib's constrained layout places it at every draw (the former way)."""
    return plotting._figure_sheet(
        results, None, title, None, (22.0, 17.0), None, True, {}, constrained=True
    )


@pytest.mark.slow  # renders whole sheets at 110 dpi, with constrained layout too
@pytest.mark.parametrize("case", ["paper", "several", "big values"])
def test_figure_sheet_is_placed_like_constrained_layout(paper_run, runs, monkeypatch, case):
    """The fixed layout puts every axes where constrained layout does (within half a pixel at
    the CLI's 110 dpi), the suptitle too; on the main job's sheet hardly a pixel differs (measured:
    21 of 4.5 million by more than 64/255)."""
    results = {"paper": paper_run, "several": runs, "big values": runs[0]}[case]
    if case == "big values":
        _sheet_with_big_values(monkeypatch)
    dpi = 110
    reference = _constrained_sheet(results, "paper1: nfrlc")
    expected = _render(reference, dpi)
    fig = plotting.figure_sheet(results, title="paper1: nfrlc")
    image = _render(fig, dpi)
    for ax, ref in zip(fig.axes, reference.axes):
        got = np.array(ax.get_position(original=True).bounds)
        want = np.array(ref.get_position(original=True).bounds)
        scale = np.tile(fig.get_size_inches() * dpi, 2)
        np.testing.assert_allclose(
            got * scale, want * scale, atol=0.5, err_msg=ax.get_title("left")
        )
        assert ax._left_title.get_position() == pytest.approx(ref._left_title.get_position())
    y = fig._suptitle.get_position()[1]
    assert y == pytest.approx(reference._suptitle.get_position()[1])
    if case == "paper":
        visible = (np.abs(expected - image).max(axis=2) > 64).mean()
        assert visible < 1e-4, f"{visible:.4%} of the pixels differ visibly"


# ---------------------------------------------------------------------------- animation
def test_vehicle_geometry_uses_J1():
    q = np.array([1.0, -2.0, 3.0, 0.3, -0.4, 1.1])
    hull, tips = plotting.vehicle_geometry(q, size=2.0)
    R = af.rotation_matrix(q)
    np.testing.assert_allclose(tips - q[:3], 1.6 * 2.0 * R.T, atol=1e-12)
    # The hull's centre is the position; its long axis is the body x axis.
    corners = np.unique(np.round(hull, 9), axis=0)
    assert corners.shape == (8, 3)
    np.testing.assert_allclose(corners.mean(axis=0), q[:3], atol=1e-9)
    body = (corners - q[:3]) @ R
    np.testing.assert_allclose(np.abs(body), np.tile([2.0, 0.6, 0.6], (8, 1)), atol=1e-9)


def test_animate_vehicle_frames(one, tmp_path):
    from matplotlib.animation import FuncAnimation, PillowWriter

    anim = plotting.animate_vehicle(one, interval=20, stride=30)
    assert isinstance(anim, FuncAnimation)
    n = len(one.t)
    assert anim.frame_indices[0] == 0 and anim.frame_indices[-1] == n - 1
    assert (n - 1) % 30 != 0, "pick a stride that misses the last sample"
    assert anim.frame_indices == list(range(0, n, 30)) + [n - 1]
    ax = anim._fig.axes[0]
    assert ax.name == "3d"
    # Draw the last frame and check the vehicle sits at the last recorded pose.
    artists = anim._func(len(anim.frame_indices) - 1)
    hull_line = artists[0]
    x, y, z = hull_line.get_data_3d()
    hull, tips = plotting.vehicle_geometry(one.q[-1], anim_size(ax, one))
    np.testing.assert_allclose(np.c_[x, y, z], hull, atol=1e-9)
    for line, tip in zip(artists[3:], tips):
        lx, ly, lz = line.get_data_3d()
        np.testing.assert_allclose([lx[0], ly[0], lz[0]], one.q[-1, :3])
        np.testing.assert_allclose([lx[1], ly[1], lz[1]], tip)
    trail = artists[1]
    np.testing.assert_allclose(np.column_stack(trail.get_data_3d()), one.q[:, :3])
    assert "t = " in artists[2].get_text()
    anim._fig.canvas.draw()
    path = tmp_path / "run.gif"
    anim.save(path, writer=PillowWriter(fps=5), dpi=30)
    assert path.stat().st_size > 1000
    from PIL import Image

    with Image.open(path) as im:
        assert im.n_frames == len(anim.frame_indices)


def anim_size(ax, result):
    """The default hull size animate_vehicle picks (6 % of the path's extent)."""
    pts = np.vstack([result.q[:, :3], result.q_desired[:, :3]])
    return 0.06 * float(np.max(pts.max(axis=0) - pts.min(axis=0)))


def test_animate_vehicle_rejects_several(runs):
    with pytest.raises(ValueError):
        plotting.animate_vehicle(runs)


@pytest.mark.parametrize("letter", list("abcdefghijklmnop"))
def test_legend_can_be_placed_or_dropped(runs, letter):
    func = plotting.PANELS[letter].function
    for results in (runs[0], runs):
        fig = plt.figure()
        ax = fig.add_subplot(projection="3d") if letter == "a" else fig.add_subplot()
        func(results, ax=ax, legend=False)
        assert ax.get_legend() is None
        fig = plt.figure()
        ax = fig.add_subplot(projection="3d") if letter == "a" else fig.add_subplot()
        func(results, ax=ax, legend="lower left")
        assert ax.get_legend()._loc == 3  # matplotlib's code of 'lower left'


def test_figure_sheet_legend_options(one):
    fig = plotting.figure_sheet(one, legend=False)
    assert all(ax.get_legend() is None for ax in fig.get_axes())
    fig = plotting.figure_sheet(one)
    assert all(ax.get_legend() is not None for ax in fig.get_axes())


def test_weight_panels_without_recorded_weights():
    s = _scenario()
    s.weights.enabled = False
    r = af.simulate(s, "nfrlc")
    for func in (plotting.plot_W_weights, plotting.plot_V_weights):
        ax = func(r)
        assert not _entries(ax)
    fig = plotting.figure_sheet(r)
    assert len(fig.get_axes()) == 16


# ---------------------------------------------------------------------------- decimation
def _decimate(columns, y):
    columns = np.asarray(columns)
    mask = plotting.minmax_decimation(columns, y)
    return mask, np.asarray(y)[mask]


def test_decimation_keeps_one_sample_spikes_and_each_columns_extremes():
    rng = np.random.default_rng(3)
    n = 1000
    columns = np.arange(n) // 13  # 13 samples per pixel column, the last one shorter
    y = 0.1 * rng.standard_normal(n)
    y[137] = 5.0  # spikes one sample wide, up and down, mid-column
    y[500] = -4.0
    mask = plotting.minmax_decimation(columns, y)
    assert mask.shape == y.shape and mask.dtype == bool
    assert mask[137] and mask[500]
    assert mask.sum() <= 8 * (columns[-1] + 1)
    for c in np.unique(columns):
        col = columns == c
        kept = y[col & mask]
        assert kept.min() == y[col].min() and kept.max() == y[col].max()
        idx = np.flatnonzero(col)
        assert mask[idx[0]] and mask[idx[-1]], "each column keeps its first and last sample"


def test_decimation_of_ramps_and_flat_stretches_keeps_end_points_only():
    n = 600
    columns = np.arange(n) // 20
    for y in (np.linspace(-1.0, 3.0, n), np.linspace(2.0, -2.0, n)):
        mask = plotting.minmax_decimation(columns, y)
        starts, ends = np.arange(0, n, 20), np.arange(19, n, 20)
        expected = np.zeros(n, bool)
        # min / max are the column's ends; their neighbours inside the column come along
        expected[starts] = expected[starts + 1] = expected[ends - 1] = expected[ends] = True
        np.testing.assert_array_equal(mask, expected)
        assert mask[0] and mask[-1]
    # A flat line (a saturated input): ties keep the first sample (and its neighbour), not
    # the whole column.
    mask = plotting.minmax_decimation(columns, np.full(n, 7.0))
    assert mask.sum() == 3 * (n // 20)


def test_decimation_keeps_gaps_and_their_neighbours():
    n = 200
    columns = np.arange(n) // 10
    y = np.sin(np.arange(n) / 7.0)
    y[55] = np.nan  # a gap mid-column
    y[120:140] = np.nan  # two columns with no finite value
    y[170] = np.inf
    mask = plotting.minmax_decimation(columns, y)
    for i in (54, 55, 56, 119, 120, 139, 140, 169, 170, 171):
        assert mask[i], i
    assert mask[120:140].all()
    # Away from gaps it still decimates.
    assert mask[:50].sum() <= 8 * 5
    finite_col = (columns == 3) & np.isfinite(y)
    assert y[finite_col & mask].max() == y[finite_col].max()


def test_decimation_of_several_lines_matches_one_at_a_time():
    rng = np.random.default_rng(5)
    n, k = 777, 9
    columns = np.arange(n) * 40 // n
    y = np.cumsum(rng.standard_normal((n, k)), axis=0)
    mask = plotting.minmax_decimation(columns, y)
    assert mask.shape == (n, k)
    for j in range(k):
        np.testing.assert_array_equal(mask[:, j], plotting.minmax_decimation(columns, y[:, j]))
    # Decreasing columns (an inverted x axis) are runs too: the same samples, mirrored.
    np.testing.assert_array_equal(
        plotting.minmax_decimation(columns[::-1], y[::-1, 0])[::-1],
        plotting.minmax_decimation(columns, y[:, 0]),
    )


def test_decimation_rejects_bad_input():
    with pytest.raises(ValueError, match="monotone"):
        plotting.minmax_decimation(np.array([0, 1, 0]), np.zeros(3))
    with pytest.raises(ValueError, match="shape"):
        plotting.minmax_decimation(np.arange(4), np.zeros(5))
    assert plotting.minmax_decimation(np.arange(0), np.zeros(0)).shape == (0,)


@pytest.fixture(scope="module")
def paper_run():
    """The main job's run: Scenario 1, NFRLC, 100 s (10,001 samples, 1,001 per weight)."""
    return af.simulate(af.paper_scenario(1), "nfrlc")


def _render(fig, dpi):
    fig.set_dpi(dpi)
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].astype(int)


def _drawn_vertices(monkeypatch, fig):
    """Vertex counts of the paths the Agg renderer is handed while ``fig`` draws."""
    from matplotlib.backends.backend_agg import RendererAgg

    counts = []
    original = RendererAgg.draw_path

    def spy(self, gc, path, transform, rgbFace=None):
        counts.append(len(path.vertices))
        return original(self, gc, path, transform, rgbFace)

    renderer = fig.canvas.get_renderer()
    collections = renderer.draw_path_collection  # bound per renderer, not a method

    def collection_spy(gc, master_transform, paths, *args, **kwargs):
        counts.extend(len(path.vertices) for path in paths)
        return collections(gc, master_transform, paths, *args, **kwargs)

    with monkeypatch.context() as patch:
        patch.setattr(RendererAgg, "draw_path", spy)
        patch.setattr(renderer, "draw_path_collection", collection_spy)
        fig.canvas.draw()
    return counts


@pytest.mark.slow  # renders or runs whole scenarios; the full suite runs it
def test_decimated_sheet_looks_like_the_full_one(paper_run):
    """The main job's sheet at the CLI's 110 dpi, decimated and in full, pixel by pixel.

    At most 0.3 % of the pixels may differ by more than 64/255 in a channel (anti-aliasing
    of a line inside a pixel column) and the mean absolute difference must stay under
    0.4/255 (measured: 0.07 % and 0.09). Broken decimation misses both by far: keeping only
    each column's first and last sample (spikes and chattering lost) gives about 1.5 % and
    1.7, columns 4 pixels wide about 1.2 % and 1.3.
    """
    dpi = 110
    full = _render(plotting.figure_sheet(paper_run, decimate=False), dpi)
    fig = plotting.figure_sheet(paper_run)
    decimated = _render(fig, dpi)
    line = _data_lines(fig.axes[8])[0]  # panel (i): the surge force, 10,001 samples
    assert line._decimation_cache.keep.sum() < len(line.get_xdata()) / 2, "not decimated"
    diff = np.abs(full - decimated)
    visible = (diff.max(axis=2) > 64).mean()
    assert visible < 0.003, f"{visible:.2%} of the pixels differ visibly"
    assert diff.mean() < 0.4, f"mean absolute difference {diff.mean():.3f}"


def _strays(image, other):
    """Dark pixels of ``image`` with no dark pixel of ``other`` in the same row within a column."""
    dark, near = image.max(axis=2) < 128, other.max(axis=2) < 128
    near = near.copy()
    near[:, 1:] |= near[:, :-1].copy()
    near[:, :-1] |= near[:, 1:].copy()
    return int((dark & ~near).sum())


def test_decimated_line_keeps_the_envelope_of_one_sample_spikes():
    """Noise with 40 spikes one sample wide, 40 samples per pixel column, drawn both ways.

    Every dark pixel of each image has a dark pixel of the other in its row within one column
    (up to 0.1 %; measured: none). Keeping only each column's first and last sample leaves
    about half of the full line's dark pixels (the spikes) stray, columns 4 pixels wide 11 %.
    """
    rng = np.random.default_rng(11)
    n = 20_000
    t = np.linspace(0.0, 1.0, n)
    y = 0.05 * rng.standard_normal(n)
    spikes = rng.choice(n, 40, replace=False)
    y[spikes] = rng.choice([-1.0, 1.0], 40) * rng.uniform(0.5, 1.0, 40)
    images = []
    for decimate in (False, True):
        fig = plt.figure(figsize=(5, 3), dpi=100)
        ax = fig.add_axes((0, 0, 1, 1))
        ax.set_axis_off()
        lines = plotting._plot(ax, t, y, decimate=decimate, color="k", linewidth=0.7)
        ax.set_xlim(0, 1)
        ax.set_ylim(-1.1, 1.1)
        images.append(_render(fig, 100))
    assert lines[0]._decimation_cache.keep.sum() < n / 4, "not decimated"
    full, decimated = images
    dark = int((full.max(axis=2) < 128).sum())
    assert _strays(full, decimated) <= 0.001 * dark, "the full line shows what is not drawn"
    assert _strays(decimated, full) <= 0.001 * dark, "the decimated line shows extra ink"


def test_decimate_false_draws_every_sample(paper_run, monkeypatch):
    n, m = len(paper_run.t), len(paper_run.t_weights)
    for decimate in (True, False):
        fig = plt.figure(figsize=(4, 3), dpi=50)
        ax_e, ax_w = fig.subplots(1, 2)
        plotting.plot_error(paper_run, 0, ax=ax_e, funnel=False, decimate=decimate)
        plotting.plot_W_weights(paper_run, ax=ax_w, decimate=decimate)
        counts = np.array(_drawn_vertices(monkeypatch, fig))
        if decimate:
            assert counts.max() < m / 2, "the long lines are decimated"
        else:
            assert (counts == n).sum() == 1, "every sample of the error line is drawn"
            assert (counts == m).sum() == paper_run.W.shape[1], "and of every W_hat entry"
        line = _data_lines(ax_e)[0]
        np.testing.assert_array_equal(line.get_ydata(), paper_run.e[:, 0])  # data kept whole


def test_decimation_follows_the_view_when_zoomed(paper_run):
    fig = plt.figure(figsize=(6, 4), dpi=80)
    ax = fig.add_subplot()
    plotting.plot_forces(paper_run, ax=ax, limits=False, legend=False)
    t = paper_run.t
    fig.canvas.draw()
    lines = _data_lines(ax)
    assert all(line._decimation_cache.keep.sum() < len(t) / 2 for line in lines)
    # Zoomed to 4 s (401 samples, about one per pixel column): every sample in view and the
    # one on each side (the segments into the view) is drawn, hardly anything else.
    ax.set_xlim(30.0, 34.0)
    fig.canvas.draw()
    inside = np.flatnonzero((t > 30.0) & (t < 34.0))
    for line in lines:
        keep = line._decimation_cache.keep
        assert keep[inside].all()
        assert keep[inside[0] - 1] and keep[inside[-1] + 1]
        assert keep.sum() <= len(inside) + 2 + 2 * 8  # the edges, 8 a column outside
        np.testing.assert_array_equal(line.get_xdata(), t)  # the data stays whole


def test_vector_output_gets_every_sample(paper_run, monkeypatch, tmp_path):
    from matplotlib.backends.backend_svg import RendererSVG

    counts = []
    original = RendererSVG.draw_path

    def spy(self, gc, path, transform, rgbFace=None):
        counts.append(len(path.vertices))
        return original(self, gc, path, transform, rgbFace)

    monkeypatch.setattr(RendererSVG, "draw_path", spy)
    fig = plt.figure(figsize=(4, 3))
    ax = fig.add_subplot()
    plotting.plot_weight_norms(paper_run, ax=ax)
    fig.savefig(tmp_path / "norms.svg")
    assert counts.count(len(paper_run.t)) == 3, "the three norm lines are drawn in full"


def test_decimated_figure_pickles(paper_run):
    import pickle

    fig = plt.figure(figsize=(4, 3))
    ax = fig.add_subplot()
    plotting.plot_error(paper_run, 2, ax=ax)
    fig.canvas.draw()
    data = pickle.dumps(fig)
    code = (
        "import pickle, sys, matplotlib\n"
        "matplotlib.use('Agg')\n"
        "fig = pickle.loads(sys.stdin.buffer.read())\n"
        "fig.canvas.draw()\n"
        "print(type(fig.axes[0].get_lines()[-1]).__name__)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], input=data, capture_output=True, check=True
    ).stdout
    assert out.decode().strip() == "_DecimatedLine2D"
