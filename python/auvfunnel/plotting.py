"""Plots of closed-loop runs: one function per panel of the paper's Figures 4 and 5.

Elhaki et al. (IEEE Access 9, 2021), Figures 4 (Scenario 1) and 5 (Scenario 2) show sixteen
panels (a)-(p); each has a function here, listed in :data:`PANELS`:

====== ================================ ===================================================
panel  function                         content
====== ================================ ===================================================
(a)    :func:`plot_trajectory_3d`       paths in xyz space against the desired path
(b)    :func:`plot_p_hat`               upper-bound estimate ``p_hat`` of the unknown vector p
(c)-(h) :func:`plot_error` (axis 0..5)  tracking errors inside the funnel (performance bounds)
(i)    :func:`plot_forces`              input forces with the actuator limits
(j)    :func:`plot_torques`             input torques with the actuator limits
(k)    :func:`plot_weight_norms`        Frobenius norms of W_hat, V_hat (and F_hat)
(l)    :func:`plot_reinforcement_linear`   linear reinforcement signals S_x(1..3)
(m)    :func:`plot_reinforcement_angular`  angular reinforcement signals S_x(4..6)
(n)    :func:`plot_W_weights`           growth of the W_hat weights
(o)    :func:`plot_V_weights`           growth of the V_hat weights
(p)    :func:`plot_observer_error`      HGO estimation errors
====== ================================ ===================================================

:func:`figure_sheet` lays the sixteen panels out on a 4x4 grid like the paper's figures (placed
once, where matplotlib's constrained layout would put them, so that saving draws the sheet
once) and :func:`animate_vehicle` animates the vehicle along its path.

Every panel function takes ``results`` -- one :class:`~auvfunnel.Result`, a sequence of them,
or a dict ``name -> Result`` (as returned by ``auvfunnel.compare``) -- and overlays them; the
legend labels are the controller names unless ``labels=`` is given. Extra keyword arguments
(``linewidth``, ``alpha``, ...) are passed on to the data lines. Each returns the
:class:`matplotlib.axes.Axes` it drew on (a new figure when ``ax`` is None).

Long lines are decimated at draw time (``decimate=True``, the default of every panel
function and of :func:`figure_sheet`): each time a raster (Agg) renderer draws a solid line --
``savefig`` to PNG, a notebook's inline or interactive figure -- it hands over only the first
and last sample of each pixel column of the axes as they are then (view limits, width in
pixels = figure size x dpi) and the column's minimum and maximum with their neighbours
(:func:`minmax_decimation`). At that resolution the drawn envelope is that of every sample --
spikes one sample wide included -- and the line keeps all its data (``get_data``), so a zoom
or pan redraws exactly from it. The trade-off: the pixels are those of the full line up to
anti-aliasing inside a column (on the Scenario 1 sheet at 110 dpi, 0.07 % of the pixels
differ by more than 64/255), and only the renderer's own resolution is exact: vector output
(PDF, SVG, PS), which a viewer may zoom, gets every sample, and so do dashed or dotted lines
(their dash pattern follows the path's length) and lines with markers. ``decimate=False``
draws every sample everywhere. The weight panels draw their entries as one decimated line
collection (``ax.collections``; with ``decimate=False`` or a line-only keyword such as a
marker, one line each). Decimation saves drawing time in proportion to the samples per pixel
column; the cost of the axes themselves (ticks, labels, legends) stays.

matplotlib is imported only when a function is called, so ``import auvfunnel`` (and even
``from auvfunnel import plotting``) works without it.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Callable, NamedTuple, Union

import numpy as np

from . import _core

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.animation import FuncAnimation
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .simulation import Result

__all__ = [
    "PANELS",
    "Panel",
    "animate_vehicle",
    "figure_sheet",
    "minmax_decimation",
    "plot_V_weights",
    "plot_W_weights",
    "plot_error",
    "plot_errors",
    "plot_forces",
    "plot_observer_error",
    "plot_p_hat",
    "plot_reinforcement_angular",
    "plot_reinforcement_linear",
    "plot_thruster_forces",
    "plot_torques",
    "plot_trajectory_3d",
    "plot_weight_norms",
]

ResultsLike = Union["Result", Sequence["Result"], Mapping[str, "Result"]]

AXIS_NAMES = ("x", "y", "z", "phi", "theta", "psi")
"""Axis names, error symbols and units of the six degrees of freedom (panels (c)-(h))."""
ERROR_SYMBOLS = (r"$x_e$", r"$y_e$", r"$z_e$", r"$\phi_e$", r"$\theta_e$", r"$\psi_e$")
AXIS_UNITS = ("m", "m", "m", "rad", "rad", "rad")

TIME_LABEL = "t [s]"
# Line styles that tell several results apart in the panels whose colours mean components.
_RESULT_LINESTYLES = ("-", "--", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1, 1, 1)))
_LEGEND_FONTSIZE = "small"


# --------------------------------------------------------------------------------- helpers
def _pyplot():
    try:
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            "auvfunnel.plotting needs matplotlib: pip install 'auvfunnel[plot]'"
        ) from exc
    return plt


def _as_results(results: ResultsLike, labels: Sequence[str] | None) -> tuple[list, list[str]]:
    """Normalise ``results`` to a list and pick one legend label per result."""
    if isinstance(results, Mapping):
        items = list(results.values())
        default = [str(k) for k in results.keys()]
    elif hasattr(results, "t") and hasattr(results, "controller"):
        items = [results]
        default = [str(results.controller)]
    else:
        items = list(results)
        default = [str(getattr(r, "controller", f"result {i}")) for i, r in enumerate(items)]
    if not items:
        raise ValueError("results: expected at least one Result")
    for r in items:
        if not (hasattr(r, "t") and hasattr(r, "controller")):
            raise TypeError(f"results: expected auvfunnel.Result objects, got {type(r).__name__}")
    if labels is None:
        # Several runs of the same controller: number them so the legend tells them apart.
        counts = {name: default.count(name) for name in default}
        seen: dict[str, int] = {}
        out = []
        for name in default:
            if counts[name] > 1:
                seen[name] = seen.get(name, 0) + 1
                out.append(f"{name} #{seen[name]}")
            else:
                out.append(name)
        labels = out
    else:
        labels = [str(lab) for lab in labels]
        if len(labels) != len(items):
            raise ValueError(f"labels: expected {len(items)} labels, got {len(labels)}")
    return items, labels


def _new_axes(ax, projection: str | None = None, figsize=(7.0, 4.2)):
    if ax is not None:
        if projection == "3d" and getattr(ax, "name", "") != "3d":
            raise ValueError("ax: this panel needs a 3-D axes (projection='3d')")
        return ax
    plt = _pyplot()
    fig = plt.figure(figsize=figsize)
    return fig.add_subplot(1, 1, 1, projection=projection) if projection else fig.add_subplot()


def _legend_loc(legend: bool | str) -> str | None:
    """``legend``: True -> 'best', False/None -> no legend, a string -> that location."""
    if legend is True:
        return "best"
    if not legend:
        return None
    return str(legend)


def _result_color(i: int) -> str:
    return f"C{i % 10}"


def _line_kwargs(style: dict, **defaults) -> dict:
    kw = dict(defaults)
    kw.update(style)
    return kw


# ----------------------------------------------------------------------------- decimation
# Lines drawn with decimate=True are of this class (see _decimated_line_class): at draw time
# they hand the renderer only the samples their pixel columns can show.
_DECIMATED_LINE_CLASS: type | None = None
_SOLID_LINESTYLES = ("-", "solid")
_NO_MARKERS = (None, "None", "none", "", " ")


def minmax_decimation(columns: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Mask of the samples that draw the same line as all of them, one pixel column at a time.

    ``columns``: the pixel column of each of the n samples (integers, monotone along the line:
    the samples in x order), e.g. ``floor`` of their display x; ``y``: their values, (n,) or
    (n, k) for k lines that share the x samples. In every run of equal columns each line keeps
    its first and last sample and the first sample of its minimum and of its maximum with
    their neighbours (in time order, as they are drawn): the polyline through them spans the
    same vertical extent in each column, joins the columns by the same segments as the full
    line and reaches each extreme along its true flanks, so at that resolution it draws the
    same envelope -- a spike one sample wide survives, a ramp keeps its end points. At most 8
    samples per column and line are kept. Non-finite values (NaN, +-inf: the gaps matplotlib
    leaves in a line) are kept with both neighbours, so every gap starts and ends where it
    does in the full line.

    Returns a boolean mask of ``y``'s shape; ``x[mask]``, ``y[mask]`` (per column of a 2-D
    ``y``) is the decimated line. ValueError for mismatched lengths or non-monotone columns.
    """
    c = np.asarray(columns)
    y = np.asarray(y, dtype=float)
    if c.ndim != 1 or y.ndim not in (1, 2) or y.shape[0] != c.shape[0]:
        raise ValueError(
            f"columns, y: expected columns of shape (n,) and y of shape (n,) or (n, k), got "
            f"{c.shape} and {y.shape}"
        )
    n = c.shape[0]
    y2 = y.reshape(n, 1 if y.ndim == 1 else y.shape[1])
    keep = np.zeros(y2.shape, dtype=bool)
    if n == 0 or y2.shape[1] == 0:
        return keep.reshape(y.shape)
    step = np.diff(c)
    if (step < 0).any() and (step > 0).any():
        raise ValueError("columns: expected monotone pixel columns (the samples in x order)")
    starts = np.concatenate(([0], np.flatnonzero(step) + 1))
    counts = np.diff(np.append(starts, n))
    keep[starts] = True
    keep[starts + counts - 1] = True
    finite = np.isfinite(y2)
    values = y2 if finite.all() else np.where(finite, y2, np.nan)
    index = np.arange(n)[:, None]
    for extreme in (np.fmin, np.fmax):  # fmin/fmax skip NaN: NaN only for all-gap columns
        bound = extreme.reduceat(values, starts, axis=0)
        hit = values == np.repeat(bound, counts, axis=0)
        first = np.minimum.reduceat(np.where(hit, index, n), starts, axis=0)
        rows, lines = np.nonzero(first < n)
        at = first[rows, lines]
        keep[at, lines] = True
        # Its neighbours too: a spike keeps its true flanks, not a slope from the column's
        # first sample (which would shade the next column differently).
        keep[np.maximum(at - 1, 0), lines] = True
        keep[np.minimum(at + 1, n - 1), lines] = True
    if not finite.all():
        gap = ~finite
        keep |= gap
        keep[1:] |= gap[:-1]
        keep[:-1] |= gap[1:]
    return keep.reshape(y.shape)


class _Decimation(NamedTuple):
    """What a decimated line drew last: for which data and view, which samples, the path."""

    xy: np.ndarray
    view: tuple
    keep: np.ndarray
    path: Any


def _decimated_line_class() -> type:
    """The Line2D subclass of decimated lines (made on first use: matplotlib is imported late)."""
    global _DECIMATED_LINE_CLASS
    if _DECIMATED_LINE_CLASS is not None:
        return _DECIMATED_LINE_CLASS
    from matplotlib.backends.backend_agg import RendererAgg
    from matplotlib.lines import Line2D
    from matplotlib.path import Path
    from matplotlib.transforms import TransformedPath

    class _DecimatedLine2D(Line2D):
        """A Line2D that a raster (Agg) renderer draws from the samples its pixels can show.

        At each draw the samples are mapped to the pixel columns of the axes as they are now
        (view limits, axes width in pixels = figure size x dpi) and
        :func:`minmax_decimation` keeps the first, last, minimum and maximum of each column
        (the extremes with their neighbours); a zoom or resize redraws from the full data,
        which the line keeps (``get_data``).
        Only solid lines without markers in default draw style, on rectilinear axes in data
        coordinates, are decimated; vector renderers (PDF, SVG, PS) get every sample, so a
        zoomed document stays exact.
        """

        _decimating = None  # the renderer while Line2D.draw runs
        _decimation_cache = None  # the _Decimation of the last draw

        def __getstate__(self):
            state = super().__getstate__()
            state["_decimation_cache"] = None  # made again at the next draw
            return state

        def draw(self, renderer):
            self._decimating = renderer
            try:
                super().draw(renderer)
            finally:
                self._decimating = None

        def _get_transformed_path(self):
            if self._decimating is not None:
                tpath = self._decimated_path()
                if tpath is not None:
                    return tpath
            return super()._get_transformed_path()

        def _decimated_path(self):
            ax = self.axes
            if (
                not isinstance(self._decimating, RendererAgg)
                or ax is None
                or ax.name != "rectilinear"
                or self.get_transform() != ax.transData
                or self.get_drawstyle() != "default"
                or self.get_marker() not in _NO_MARKERS
                or self.get_linestyle() not in _SOLID_LINESTYLES
            ):
                return None
            xy = self.get_xydata()
            left, right = sorted(ax.bbox.intervalx)
            if len(xy) <= 8 * (right - left + 3):
                return None  # no more samples than decimation would keep
            view = (left, right, *ax.viewLim.intervalx, ax.get_xscale())
            cache = self._decimation_cache
            if cache is not None and cache.xy is xy and cache.view == view:
                return cache.path
            # Display x of the samples (the y of the points is a valid in-view value, so that
            # a log y scale cannot turn the affine part's 0 * y into NaN).
            points = np.column_stack((xy[:, 0], np.full(len(xy), ax.viewLim.y0)))
            px = ax.transData.transform(points)[:, 0]
            step = np.diff(px)
            if not np.isfinite(px).all() or ((step < 0).any() and (step > 0).any()):
                return None  # gaps in x or x not in order: draw every sample
            # Samples left / right of the axes share one column each: clipped away, only the
            # segments into the axes show.
            columns = np.clip(np.floor(px), np.floor(left) - 1, np.ceil(right)).astype(np.int64)
            keep = minmax_decimation(columns, xy[:, 1])
            tpath = TransformedPath(Path(xy[keep]), self.get_transform())
            self._decimation_cache = _Decimation(xy, view, keep, tpath)
            return tpath

    # Picklable by name (figures are): the module's __getattr__ makes it on lookup.
    _DecimatedLine2D.__module__ = __name__
    _DecimatedLine2D.__qualname__ = "_DecimatedLine2D"
    _DECIMATED_LINE_CLASS = _DecimatedLine2D
    return _DecimatedLine2D


_DECIMATED_COLLECTION_CLASS: type | None = None


def _decimated_collection_class() -> type:
    """The LineCollection subclass of many decimated lines on shared x samples (made on first use)."""
    global _DECIMATED_COLLECTION_CLASS
    if _DECIMATED_COLLECTION_CLASS is not None:
        return _DECIMATED_COLLECTION_CLASS
    from matplotlib.backends.backend_agg import RendererAgg
    from matplotlib.collections import LineCollection
    from matplotlib.path import Path

    class _DecimatedLineCollection(LineCollection):
        """k lines on the same n x samples (``y`` of shape (n, k)) as one artist, each drawn
        like a :class:`_DecimatedLine2D`: on a raster (Agg) renderer from the samples its pixel
        columns can show (:func:`minmax_decimation` of all k lines at once), on vector
        renderers in full. One artist instead of k lines: the weight panels' hundreds of
        entries cost one artist's set-up and one draw call, not hundreds.
        """

        def __init__(self, x: np.ndarray, y: np.ndarray, **kwargs: Any):
            self._x = np.asarray(x, dtype=float)
            self._y = np.asarray(y, dtype=float)
            segments = [np.column_stack((self._x, self._y[:, j])) for j in range(self._y.shape[1])]
            super().__init__(segments, **kwargs)
            self._decimation_cache = None  # (view, keep, paths) of the last draw

        def __getstate__(self):
            state = super().__getstate__()
            state["_decimation_cache"] = None  # made again at the next draw
            return state

        def draw(self, renderer):
            paths = self._decimated_paths(renderer)
            if paths is None:
                return super().draw(renderer)
            full = self._paths
            self._paths = paths
            try:
                return super().draw(renderer)
            finally:
                self._paths = full

        def _decimated_paths(self, renderer):
            ax = self.axes
            if (
                not isinstance(renderer, RendererAgg)
                or ax is None
                or ax.name != "rectilinear"
                or self.get_transform() != ax.transData
                or any(dashes[1] is not None for dashes in self.get_linestyle())
            ):
                return None
            left, right = sorted(ax.bbox.intervalx)
            if len(self._x) <= 8 * (right - left + 3):
                return None  # no more samples than decimation would keep
            view = (left, right, *ax.viewLim.intervalx, ax.get_xscale())
            cache = self._decimation_cache
            if cache is not None and cache[0] == view:
                return cache[2]
            points = np.column_stack((self._x, np.full(len(self._x), ax.viewLim.y0)))
            px = ax.transData.transform(points)[:, 0]
            step = np.diff(px)
            if not np.isfinite(px).all() or ((step < 0).any() and (step > 0).any()):
                return None  # gaps in x or x not in order: draw every sample
            columns = np.clip(np.floor(px), np.floor(left) - 1, np.ceil(right)).astype(np.int64)
            keep = minmax_decimation(columns, self._y)
            paths = [
                Path(np.column_stack((self._x[keep[:, j]], self._y[keep[:, j], j])))
                for j in range(self._y.shape[1])
            ]
            self._decimation_cache = (view, keep, paths)
            return paths

    _DecimatedLineCollection.__module__ = __name__
    _DecimatedLineCollection.__qualname__ = "_DecimatedLineCollection"
    _DECIMATED_COLLECTION_CLASS = _DecimatedLineCollection
    return _DecimatedLineCollection


def __getattr__(name: str) -> Any:
    # Unpickling a figure looks the line classes up by name before any plot made them.
    if name == "_DecimatedLine2D":
        return _decimated_line_class()
    if name == "_DecimatedLineCollection":
        return _decimated_collection_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _plot(ax, *args: Any, decimate: bool = True, **kwargs: Any) -> list:
    """``ax.plot(*args, **kwargs)``; with ``decimate``, its lines draw decimated (see above)."""
    lines = ax.plot(*args, **kwargs)
    if decimate:
        cls = _decimated_line_class()
        for line in lines:
            line.__class__ = cls  # same state, one more draw step: no copy of the data
    return lines


def _finish(ax, ylabel: str, title: str | None, legend, xlabel: str = TIME_LABEL):
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.3)
    loc = _legend_loc(legend)
    if loc and ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=_LEGEND_FONTSIZE, loc=loc, framealpha=0.7)
    return ax


def _plot_components(
    ax,
    items: list,
    labels: list[str],
    series: Callable[[Any], tuple[np.ndarray, np.ndarray]],
    component_labels: Sequence[str],
    style: dict,
    color_by: str = "component",
    legend: bool | str = True,
    decimate: bool = True,
):
    """Draw a (n, k) signal of each result: k lines per result.

    One result: one colour per component. Several results: ``color_by="component"`` keeps a
    colour per component and gives each result its own line style; ``color_by="result"`` gives
    each result its colour and each component a line style. The legend explains both.
    """
    from matplotlib.lines import Line2D

    if color_by not in ("component", "result"):
        raise ValueError(f"color_by: expected 'component' or 'result', got {color_by!r}")
    several = len(items) > 1
    k = len(component_labels)
    for i, (r, _lab) in enumerate(zip(items, labels)):
        t, y = series(r)
        y = np.asarray(y, dtype=float).reshape(len(t), -1)
        for j in range(y.shape[1]):
            if not several:
                kw = _line_kwargs(
                    style, color=_result_color(j), linewidth=1.2, label=component_labels[j]
                )
            elif color_by == "component":
                kw = _line_kwargs(
                    style,
                    color=_result_color(j),
                    linewidth=1.2,
                    linestyle=_RESULT_LINESTYLES[i % len(_RESULT_LINESTYLES)],
                )
            else:
                kw = _line_kwargs(
                    style,
                    color=_result_color(i),
                    linewidth=1.2,
                    linestyle=_RESULT_LINESTYLES[j % len(_RESULT_LINESTYLES)],
                )
            _plot(ax, t, y[:, j], decimate=decimate, **kw)
    if several and _legend_loc(legend):
        handles = []
        if color_by == "component":
            handles += [
                Line2D([], [], color=_result_color(j), label=component_labels[j]) for j in range(k)
            ]
            handles += [
                Line2D(
                    [],
                    [],
                    color="0.3",
                    label=lab,
                    linestyle=_RESULT_LINESTYLES[i % len(_RESULT_LINESTYLES)],
                )
                for i, lab in enumerate(labels)
            ]
        else:
            handles += [
                Line2D([], [], color=_result_color(i), label=lab) for i, lab in enumerate(labels)
            ]
            handles += [
                Line2D(
                    [],
                    [],
                    color="0.3",
                    label=component_labels[j],
                    linestyle=_RESULT_LINESTYLES[j % len(_RESULT_LINESTYLES)],
                )
                for j in range(k)
            ]
        ax.legend(
            handles=handles,
            fontsize=_LEGEND_FONTSIZE,
            loc=_legend_loc(legend),
            ncol=2 if len(handles) > 5 else 1,
            framealpha=0.7,
        )
    return ax


# ------------------------------------------------------------------------------ panel (a)
def plot_trajectory_3d(
    results: ResultsLike,
    ax: Axes | None = None,
    *,
    labels: Sequence[str] | None = None,
    desired: bool = True,
    markers: bool = True,
    title: str | None = None,
    legend: bool | str = True,
    decimate: bool = True,
    **style: Any,
) -> Axes:
    """Panel (a) of Figures 4/5: trajectories of the AUVs in xyz space.

    Draws the path ``q[:, :3]`` of each result and, dashed black, the desired path
    ``q_desired[:, :3]`` (once when the results share it); ``markers`` marks the start (circle)
    and end (square) of each path. ``ax`` must be a 3-D axes (``projection='3d'``).
    ``decimate`` is accepted like in the other panels; the 3-D paths are drawn in full.
    """
    items, labels = _as_results(results, labels)
    ax = _new_axes(ax, projection="3d", figsize=(6.5, 5.5))
    drawn: list[np.ndarray] = []
    if desired:
        for r in items:
            qd = np.asarray(r.q_desired)[:, :3]
            if any(d.shape == qd.shape and np.allclose(d, qd) for d in drawn):
                continue
            ax.plot(
                qd[:, 0],
                qd[:, 1],
                qd[:, 2],
                color="k",
                linestyle="--",
                linewidth=1.0,
                label="desired" if not drawn else None,
            )
            drawn.append(qd)
    for i, (r, lab) in enumerate(zip(items, labels)):
        p = np.asarray(r.q)[:, :3]
        kw = _line_kwargs(style, color=_result_color(i), linewidth=1.4, label=lab)
        line = ax.plot(p[:, 0], p[:, 1], p[:, 2], **kw)[0]
        if markers and len(p):
            c = line.get_color()
            ax.scatter(*p[0], color=c, marker="o", s=18)
            ax.scatter(*p[-1], color=c, marker="s", s=18)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    if title:
        ax.set_title(title)
    if legend:
        ax.legend(
            fontsize=_LEGEND_FONTSIZE, loc="upper left" if legend is True else _legend_loc(legend)
        )
    return ax


# ------------------------------------------------------------------------------ panel (b)
def plot_p_hat(
    results: ResultsLike,
    ax: Axes | None = None,
    *,
    labels: Sequence[str] | None = None,
    color_by: str = "component",
    title: str | None = None,
    legend: bool | str = True,
    decimate: bool = True,
    **style: Any,
) -> Axes:
    """Panel (b) of Figures 4/5: the upper-bound estimate ``p_hat`` of the unknown vector p.

    Six lines per result (Eq. 35); several results are told apart by line style.
    """
    items, labels = _as_results(results, labels)
    ax = _new_axes(ax)
    comps = [rf"$\hat p_{j + 1}$" for j in range(6)]
    _plot_components(
        ax, items, labels, lambda r: (r.t, r.p_hat), comps, style, color_by, legend, decimate
    )
    return _finish(ax, r"$\hat p$ [-]", title, legend if len(items) == 1 else False)


# -------------------------------------------------------------------------- panels (c)-(h)
def plot_error(
    results: ResultsLike,
    axis: int,
    ax: Axes | None = None,
    *,
    labels: Sequence[str] | None = None,
    funnel: bool = True,
    yscale: str = "linear",
    title: str | None = None,
    legend: bool | str = True,
    decimate: bool = True,
    **style: Any,
) -> Axes:
    """Panels (c)-(h) of Figures 4/5: tracking error of one axis inside its funnel.

    ``axis`` 0..5 selects x_e, y_e, z_e [m] (panels c-e) or phi_e, theta_e, psi_e [rad]
    (panels f-h). The funnel ``eta_lower < e < eta_upper`` (the performance bounds) is shaded
    (``fill_between``): grey once when the results share it, else in each result's colour;
    the error of each result is a line. ``yscale='symlog'`` shows the late, narrow part of the
    funnel.
    """
    axis = int(axis)
    if not 0 <= axis < 6:
        raise ValueError(f"axis: expected 0..5 (x, y, z, phi, theta, psi), got {axis}")
    items, labels = _as_results(results, labels)
    ax = _new_axes(ax)
    if funnel:
        # Distinct funnels only: one grey band when the results share it, else one band in
        # each result's colour.
        bands: list[tuple[int, np.ndarray, np.ndarray, np.ndarray]] = []
        for i, r in enumerate(items):
            t = np.asarray(r.t)
            lo = np.asarray(r.eta_lower)[:, axis]
            hi = np.asarray(r.eta_upper)[:, axis]
            if any(
                b[1].shape == t.shape
                and np.allclose(b[1], t)
                and np.allclose(b[2], lo)
                and np.allclose(b[3], hi)
                for b in bands
            ):
                continue
            bands.append((i, t, lo, hi))
        for i, t, lo, hi in bands:
            if len(bands) == 1:
                color, edge, label, alpha = "0.6", "0.35", "funnel", 0.3
            else:
                color = edge = _result_color(i)
                label, alpha = f"funnel ({labels[i]})", 0.12
            ax.fill_between(t, lo, hi, color=color, alpha=alpha, linewidth=0, label=label)
            _plot(ax, t, lo, decimate=decimate, color=edge, linewidth=0.8, alpha=0.8)
            _plot(ax, t, hi, decimate=decimate, color=edge, linewidth=0.8, alpha=0.8)
    for i, (r, lab) in enumerate(zip(items, labels)):
        kw = _line_kwargs(style, color=_result_color(i), linewidth=1.3, label=lab)
        _plot(ax, r.t, np.asarray(r.e)[:, axis], decimate=decimate, **kw)
    if yscale == "symlog":
        ax.set_yscale("symlog", linthresh=0.01 if axis < 3 else 0.005)
    elif yscale != "linear":
        ax.set_yscale(yscale)
    return _finish(ax, f"{ERROR_SYMBOLS[axis]} [{AXIS_UNITS[axis]}]", title, legend)


def plot_errors(
    results: ResultsLike,
    axes: Sequence[Axes] | None = None,
    **kwargs: Any,
) -> np.ndarray:
    """Panels (c)-(h) of Figures 4/5 together: the six tracking errors with their funnels.

    ``axes``: six axes to draw on (a new 2x3 figure when None). ``kwargs`` go to
    :func:`plot_error`. Returns the six axes as an array.
    """
    if axes is None:
        plt = _pyplot()
        fig, grid = plt.subplots(2, 3, figsize=(14, 6.5), constrained_layout=True)
        axes = grid.ravel()
    axes = np.asarray(axes, dtype=object).ravel()
    if axes.size != 6:
        raise ValueError(f"axes: expected 6 axes, got {axes.size}")
    for k in range(6):
        plot_error(results, k, ax=axes[k], **kwargs)
    return axes


# --------------------------------------------------------------------------- panels (i)-(j)
def _plot_inputs(
    ax,
    results,
    labels,
    cols,
    comp_labels,
    unit,
    commanded,
    limits,
    color_by,
    title,
    legend,
    style,
    decimate,
):
    items, labels = _as_results(results, labels)
    ax = _new_axes(ax)
    k = len(cols)
    _plot_components(
        ax,
        items,
        labels,
        lambda r: (r.t, np.asarray(r.tau_applied)[:, cols]),
        comp_labels,
        style,
        color_by,
        legend,
        decimate,
    )
    if commanded:
        for i, r in enumerate(items):
            tau = np.asarray(r.tau)[:, cols]
            for j in range(k):
                c = _result_color(i if (len(items) > 1 and color_by == "result") else j)
                _plot(
                    ax,
                    r.t,
                    tau[:, j],
                    decimate=decimate,
                    color=c,
                    linewidth=0.7,
                    alpha=0.45,
                    linestyle=":",
                )
    if limits:
        tau_max = np.vstack([np.asarray(r.scenario.vehicle.tau_max)[cols] for r in items])
        values = np.unique(np.round(tau_max.ravel(), 12))
        first = True
        for v in values:
            for sign in (1.0, -1.0):
                ax.axhline(
                    sign * v,
                    color="k",
                    linestyle="--",
                    linewidth=1.0,
                    label=r"$\pm\tau_{\max}$" if first else None,
                )
                first = False
    loc = _legend_loc(legend)
    if loc:
        from matplotlib.lines import Line2D

        if len(items) == 1:
            handles = list(ax.get_legend_handles_labels()[0])
        else:  # _plot_components made a legend of results and components
            leg = ax.get_legend()
            handles = list(getattr(leg, "legend_handles", None) or leg.legendHandles)
            if limits:
                handles.append(Line2D([], [], color="k", linestyle="--", label=r"$\pm\tau_{\max}$"))
        if commanded:
            handles.append(Line2D([], [], color="0.3", linestyle=":", label="commanded"))
        ax.legend(
            handles=handles,
            fontsize=_LEGEND_FONTSIZE,
            loc=loc,
            ncol=2 if len(handles) > 5 else 1,
            framealpha=0.7,
        )
    return _finish(ax, f"applied input [{unit}]", title, False)


def plot_forces(
    results: ResultsLike,
    ax: Axes | None = None,
    *,
    labels: Sequence[str] | None = None,
    commanded: bool = False,
    limits: bool = True,
    color_by: str = "result",
    title: str | None = None,
    legend: bool | str = True,
    decimate: bool = True,
    **style: Any,
) -> Axes:
    """Panel (i) of Figures 4/5: input forces tau_1..3 [N].

    Draws the applied (saturated) forces ``tau_applied[:, :3]``, the commanded ``tau`` dotted
    when ``commanded=True``, and the actuator limits ``+-tau_max`` as dashed black lines.
    Several results: one colour per result and a line style per component
    (``color_by="component"`` swaps that).
    """
    comps = [r"$\tau_1$ (surge)", r"$\tau_2$ (sway)", r"$\tau_3$ (heave)"]
    return _plot_inputs(
        ax,
        results,
        labels,
        [0, 1, 2],
        comps,
        "N",
        commanded,
        limits,
        color_by,
        title,
        legend,
        style,
        decimate,
    )


def plot_torques(
    results: ResultsLike,
    ax: Axes | None = None,
    *,
    labels: Sequence[str] | None = None,
    commanded: bool = False,
    limits: bool = True,
    color_by: str = "result",
    title: str | None = None,
    legend: bool | str = True,
    decimate: bool = True,
    **style: Any,
) -> Axes:
    """Panel (j) of Figures 4/5: input torques tau_4..6 [N m].

    Draws the applied (saturated) torques ``tau_applied[:, 3:]``, the commanded ``tau`` dotted
    when ``commanded=True``, and the actuator limits ``+-tau_max`` as dashed black lines.
    Several results: one colour per result and a line style per component
    (``color_by="component"`` swaps that).
    """
    comps = [r"$\tau_4$ (roll)", r"$\tau_5$ (pitch)", r"$\tau_6$ (yaw)"]
    return _plot_inputs(
        ax,
        results,
        labels,
        [3, 4, 5],
        comps,
        "N m",
        commanded,
        limits,
        color_by,
        title,
        legend,
        style,
        decimate,
    )


# ------------------------------------------------------------------------------ panel (k)
def plot_weight_norms(
    results: ResultsLike,
    ax: Axes | None = None,
    *,
    labels: Sequence[str] | None = None,
    include_F: bool = True,
    yscale: str = "linear",
    color_by: str = "component",
    title: str | None = None,
    legend: bool | str = True,
    decimate: bool = True,
    **style: Any,
) -> Axes:
    """Panel (k) of Figures 4/5: Frobenius norms of the approximated NN weight matrices.

    ``||W_hat||_F`` and ``||V_hat||_F`` of the actor MNN and, with ``include_F``, ``||F_hat||_F``
    of the critic IT2FNN (zero for controllers without a critic).
    """
    items, labels = _as_results(results, labels)
    ax = _new_axes(ax)
    comps = [r"$\|\hat W\|_F$", r"$\|\hat V\|_F$"] + ([r"$\|\hat F\|_F$"] if include_F else [])

    def series(r):
        cols = [r.W_norm, r.V_norm] + ([r.F_norm] if include_F else [])
        return r.t, np.column_stack(cols)

    _plot_components(ax, items, labels, series, comps, style, color_by, legend, decimate)
    if yscale != "linear":
        ax.set_yscale(yscale)
    return _finish(ax, "Frobenius norm [-]", title, legend if len(items) == 1 else False)


# --------------------------------------------------------------------------- panels (l)-(m)
def plot_reinforcement_linear(
    results: ResultsLike,
    ax: Axes | None = None,
    *,
    labels: Sequence[str] | None = None,
    color_by: str = "component",
    title: str | None = None,
    legend: bool | str = True,
    decimate: bool = True,
    **style: Any,
) -> Axes:
    """Panel (l) of Figures 4/5: linear reinforcement signals S_x(1..3) (Eq. 29)."""
    items, labels = _as_results(results, labels)
    ax = _new_axes(ax)
    comps = [rf"$\hat S_{{x,{j + 1}}}$" for j in range(3)]
    _plot_components(
        ax,
        items,
        labels,
        lambda r: (r.t, np.asarray(r.reinforcement)[:, :3]),
        comps,
        style,
        color_by,
        legend,
        decimate,
    )
    return _finish(ax, "linear reinforcement [-]", title, legend if len(items) == 1 else False)


def plot_reinforcement_angular(
    results: ResultsLike,
    ax: Axes | None = None,
    *,
    labels: Sequence[str] | None = None,
    color_by: str = "component",
    title: str | None = None,
    legend: bool | str = True,
    decimate: bool = True,
    **style: Any,
) -> Axes:
    """Panel (m) of Figures 4/5: angular reinforcement signals S_x(4..6) (Eq. 29)."""
    items, labels = _as_results(results, labels)
    ax = _new_axes(ax)
    comps = [rf"$\hat S_{{x,{j + 1}}}$" for j in range(3, 6)]
    _plot_components(
        ax,
        items,
        labels,
        lambda r: (r.t, np.asarray(r.reinforcement)[:, 3:]),
        comps,
        style,
        color_by,
        legend,
        decimate,
    )
    return _finish(ax, "angular reinforcement [-]", title, legend if len(items) == 1 else False)


# --------------------------------------------------------------------------- panels (n)-(o)
# The keyword arguments a weight panel's entries may take as one collection (with others, e.g.
# a marker, each entry is a line of its own).
_ENTRY_COLLECTION_KEYS = {"color", "c", "linewidth", "lw", "alpha", "zorder", "label"}


def _plot_entries(ax, t: np.ndarray, w: np.ndarray, decimate: bool, kw: dict) -> None:
    """Every column of ``w`` against ``t`` as it looks drawn by ``ax.plot(t, w, **kw)``.

    With ``decimate`` (and only the keywords of :data:`_ENTRY_COLLECTION_KEYS`): one
    :class:`_DecimatedLineCollection`, coloured from the axes' colour cycle like ``ax.plot``
    (one colour for all given ``color``), solid with matplotlib's line caps and joins, the
    view autoscaled as ``ax.plot`` does. Otherwise ``ax.plot`` itself: one Line2D per entry.
    """
    import matplotlib as mpl

    if not decimate or not set(kw) <= _ENTRY_COLLECTION_KEYS or w.shape[1] == 1:
        _plot(ax, t, w, decimate=decimate, **kw)
        return
    kw = dict(kw)
    color = kw.pop("color", kw.pop("c", None))
    colors = (
        [color]
        if color is not None
        else [ax._get_lines.get_next_color() for _ in range(w.shape[1])]
    )
    collection = _decimated_collection_class()(
        t,
        w,
        colors=colors,
        linewidths=kw.pop("linewidth", kw.pop("lw", mpl.rcParams["lines.linewidth"])),
        capstyle=mpl.rcParams["lines.solid_capstyle"],
        joinstyle=mpl.rcParams["lines.solid_joinstyle"],
        antialiaseds=mpl.rcParams["lines.antialiased"],
        **kw,
    )
    ax.add_collection(collection, autolim=True)
    ax.autoscale_view()


def _plot_weights(ax, results, labels, attr, ylabel, title, legend, style, decimate):
    from matplotlib.lines import Line2D

    items, labels = _as_results(results, labels)
    ax = _new_axes(ax)
    several = len(items) > 1
    handles = []
    for i, (r, lab) in enumerate(zip(items, labels)):
        t = np.asarray(r.t_weights)
        w = np.asarray(getattr(r, attr), dtype=float)
        if w.ndim != 2 or w.shape[0] == 0 or w.shape[1] == 0:
            continue  # weight recording disabled for this run
        if several:
            kw = _line_kwargs(style, color=_result_color(i), linewidth=0.6, alpha=0.6)
            _plot_entries(ax, t, w, decimate, kw)
            handles.append(Line2D([], [], color=_result_color(i), label=lab))
        else:
            # One result: matplotlib's colour cycle over the entries, like the paper.
            kw = _line_kwargs(style, linewidth=0.7)
            _plot_entries(ax, t, w, decimate, kw)
    loc = _legend_loc(legend)
    if not handles and not several:
        handles = [Line2D([], [], color="0.3", label=f"{labels[0]} (all recorded entries)")]
    if loc and handles:
        ax.legend(handles=handles, fontsize=_LEGEND_FONTSIZE, loc=loc, framealpha=0.7)
    return _finish(ax, ylabel, title, False)


def plot_W_weights(
    results: ResultsLike,
    ax: Axes | None = None,
    *,
    labels: Sequence[str] | None = None,
    title: str | None = None,
    legend: bool | str = True,
    decimate: bool = True,
    **style: Any,
) -> Axes:
    """Panel (n) of Figures 4/5: the growth of the W_hat weights (Eq. 32).

    Every recorded entry of ``vec(W_hat)`` (``result.W``) against ``result.t_weights``; one
    colour per result when several are overlaid. Runs without recorded weights draw nothing.
    """
    return _plot_weights(
        ax, results, labels, "W", r"$\hat W$ entries [-]", title, legend, style, decimate
    )


def plot_V_weights(
    results: ResultsLike,
    ax: Axes | None = None,
    *,
    labels: Sequence[str] | None = None,
    title: str | None = None,
    legend: bool | str = True,
    decimate: bool = True,
    **style: Any,
) -> Axes:
    """Panel (o) of Figures 4/5: the growth of the V_hat weights (Eq. 33).

    Every recorded entry of ``vec(V_hat)`` (``result.V``, all 474 or the chosen subset)
    against ``result.t_weights``; one colour per result when several are overlaid.
    """
    return _plot_weights(
        ax, results, labels, "V", r"$\hat V$ entries [-]", title, legend, style, decimate
    )


# ------------------------------------------------------------------------------ panel (p)
def plot_observer_error(
    results: ResultsLike,
    ax: Axes | None = None,
    *,
    labels: Sequence[str] | None = None,
    color_by: str = "component",
    title: str | None = None,
    legend: bool | str = True,
    decimate: bool = True,
    **style: Any,
) -> Axes:
    """Panel (p) of Figures 4/5: HGO estimation errors ``l2/k_o - d(epsilon)/dt`` (6 lines).

    The high-gain observer's estimate of the transformed-error rate minus the true rate
    (Eq. 21-22), one line per axis.
    """
    items, labels = _as_results(results, labels)
    ax = _new_axes(ax)
    comps = [f"{name} axis" for name in ("x", "y", "z", r"$\phi$", r"$\theta$", r"$\psi$")]
    _plot_components(
        ax,
        items,
        labels,
        lambda r: (r.t, r.observer_error),
        comps,
        style,
        color_by,
        legend,
        decimate,
    )
    return _finish(ax, "HGO estimation error [1/s]", title, legend if len(items) == 1 else False)


# ------------------------------------------------------------------------------ registry
class Panel(NamedTuple):
    """One panel of Figures 4/5: ``function(results, ax=None, **style) -> Axes``, description."""

    function: Callable[..., Any]
    """Draws the panel: ``function(results, ax=None, **style) -> Axes``."""
    description: str
    """What the panel shows (the paper's caption)."""


def plot_thruster_forces(
    result: Result,
    ax: Axes | None = None,
    *,
    thrusters: Sequence[int] | None = None,
    demand: bool = True,
    limits: bool = True,
    title: str | None = None,
    legend: bool | str = True,
    decimate: bool = True,
    **style: Any,
) -> Axes:
    """Forces of a thruster-driven vehicle's thrusters with their limits [N].

    Solid: the force each thruster delivers (``result.thruster_force``: after dead band, force
    curve and dynamics); dotted (``demand=True``): the force the allocation asked of it
    (``result.thruster_demand``); dashed black: the forward and reverse limits. ``thrusters``:
    the indices to draw (default all). ValueError for a result without thrusters.
    """
    if not getattr(result, "has_thrusters", False):
        raise ValueError(
            "plot_thruster_forces: the result has no thrusters (its vehicle has none: use "
            "plot_forces / plot_torques)"
        )
    ax = _new_axes(ax)
    vehicle = result.scenario.vehicle
    chosen = list(range(result.thruster_force.shape[1])) if thrusters is None else list(thrusters)
    names = [vehicle.thrusters[i].name or f"thruster {i}" for i in chosen]
    for k, (i, name) in enumerate(zip(chosen, names)):
        color = _result_color(k)
        _plot(
            ax,
            result.t,
            result.thruster_force[:, i],
            decimate=decimate,
            **_line_kwargs(style, color=color, label=name),
        )
        if demand:
            _plot(
                ax,
                result.t,
                result.thruster_demand[:, i],
                decimate=decimate,
                color=color,
                linewidth=0.7,
                alpha=0.5,
                linestyle=":",
            )
    if limits:
        values = sorted(
            {round(vehicle.thrusters[i].max_forward, 12) for i in chosen}
            | {round(vehicle.thrusters[i].max_reverse, 12) for i in chosen}
        )
        for j, v in enumerate(values):
            ax.axhline(
                v, color="k", linestyle="--", linewidth=1.0, label="limits" if j == 0 else None
            )
    return _finish(ax, "thruster force [N]", title, legend)


def _error_panel(axis: int) -> Callable[..., Any]:
    f = functools.partial(plot_error, axis=axis)
    f.__doc__ = f"Panel ({'cdefgh'[axis]}): plot_error(results, axis={axis}, ax=None, **style)."
    return f


PANELS: dict[str, Panel] = {
    "a": Panel(plot_trajectory_3d, "Trajectories of the AUVs in xyz space"),
    "b": Panel(plot_p_hat, "Upper-bound estimate p_hat of the unknown vector p"),
    "c": Panel(_error_panel(0), "Tracking error x_e [m] with performance bounds"),
    "d": Panel(_error_panel(1), "Tracking error y_e [m] with performance bounds"),
    "e": Panel(_error_panel(2), "Tracking error z_e [m] with performance bounds"),
    "f": Panel(_error_panel(3), "Tracking error phi_e [rad] with performance bounds"),
    "g": Panel(_error_panel(4), "Tracking error theta_e [rad] with performance bounds"),
    "h": Panel(_error_panel(5), "Tracking error psi_e [rad] with performance bounds"),
    "i": Panel(plot_forces, "Input forces [N] with actuator limits"),
    "j": Panel(plot_torques, "Input torques [N m] with actuator limits"),
    "k": Panel(plot_weight_norms, "Frobenius norms of the NN weight matrices"),
    "l": Panel(plot_reinforcement_linear, "Linear reinforcement signals"),
    "m": Panel(plot_reinforcement_angular, "Angular reinforcement signals"),
    "n": Panel(plot_W_weights, "Growth of the W_hat weights"),
    "o": Panel(plot_V_weights, "Growth of the V_hat weights"),
    "p": Panel(plot_observer_error, "HGO estimation errors"),
}
"""The sixteen panels (a)-(p) of the paper's Figures 4 and 5, in order."""

_SHEET_TITLES = {
    "a": "trajectories in xyz space",
    "b": r"upper-bound estimate $\hat p$",
    "c": r"$x_e$ and funnel",
    "d": r"$y_e$ and funnel",
    "e": r"$z_e$ and funnel",
    "f": r"$\phi_e$ and funnel",
    "g": r"$\theta_e$ and funnel",
    "h": r"$\psi_e$ and funnel",
    "i": "input forces",
    "j": "input torques",
    "k": "Frobenius norms of NN weights",
    "l": "linear reinforcement signals",
    "m": "angular reinforcement signals",
    "n": r"growth of $\hat W$ weights",
    "o": r"growth of $\hat V$ weights",
    "p": "HGO estimation errors",
}


# Legend corners of the sheet's panels: where the paper's curves usually leave room.
_SHEET_LEGEND_LOC = {
    "a": "upper left",
    "b": "upper right",
    "c": "upper right",
    "d": "upper right",
    "e": "upper right",
    "f": "upper right",
    "g": "upper right",
    "h": "upper right",
    "i": "upper right",
    "j": "upper right",
    "k": "center right",
    "l": "upper right",
    "m": "upper right",
    "n": "upper left",
    "o": "upper left",
    "p": "lower left",
}


# The sheet's fixed layout (_sheet_geometry): where constrained layout would put the 4x4 axes,
# worked out from the sizes of their decorations without drawing them. Sizes are in points
# for matplotlib's default 10 pt DejaVu Sans, measured at 110 dpi, and scale with
# rcParams["font.size"]. Per panel: the top of its left title above the axes (title pad and
# height; the hats of panels (b), (n), (o) make them taller) and the thickness of its rotated
# y label (the 3-D panel (a) draws its axis labels inside its box).
_SHEET_TITLE_TOP_PT = {
    **dict.fromkeys("aijklmp", 13.60),
    **dict.fromkeys("cdefgh", 13.85),
    "b": 15.82,
    "n": 17.13,
    "o": 17.13,
}
_SHEET_YLABEL_PT = {
    **dict.fromkeys("aijklmp", 10.00),
    **dict.fromkeys("ceg", 10.26),
    **dict.fromkeys("dfh", 10.47),
    "b": 12.44,
    "n": 13.53,
    "o": 13.53,
}
_SHEET_TEXT_HEIGHT_EM = 1.0  # a line of plain text (tick labels, "t [s]")
_SHEET_OFFSET_TEXT_PT = 10.60  # top of a y offset text ("1e6") above the axes: lifts the title
_SHEET_SUPTITLE_PT = 14.59  # height of the x-large suptitle
_SHEET_DPI = 110.0  # tick labels are as wide as at the CLI's default resolution
# Constrained layout's defaults: the padding around each axes (inches) and the space between
# the cells (a fraction of the figure, shared by the cells).
_CL_PAD_IN = 3.0 / 72.0
_CL_SPACE = 0.02


@functools.lru_cache(maxsize=4096)
def _advance_em(fname: str, char: str) -> float:
    """Advance width of ``char`` in the font file ``fname`` [em]; 0.6 where it cannot be read."""
    try:
        from matplotlib import font_manager, ft2font

        flags = getattr(ft2font, "LoadFlags", None)
        no_scale = flags.NO_SCALE if flags is not None else ft2font.LOAD_NO_SCALE
        font = font_manager.get_font(fname)
        index = font.get_char_index(ord(char))
        if index == 0:
            return 0.6  # not in this font: drawn from a fallback font
        return font.load_glyph(index, flags=no_scale).horiAdvance / font.units_per_EM
    except Exception:  # pragma: no cover - depends on the font machinery
        return 0.6


def _text_width_pt(text: str, prop) -> float:
    """Width of one line of plain text (a tick label) in points, without laying it out.

    The sum of its glyphs' advances, each rounded to whole pixels at :data:`_SHEET_DPI` like
    the hinted glyphs the Agg renderer places (exact for the digits, point and minus sign of
    the ScalarFormatter).
    """
    from matplotlib import font_manager

    text = text.replace(r"\mathdefault", "").replace("$", "").replace("{", "").replace("}", "")
    if not text:
        return 0.0
    fname = font_manager.findfont(prop)
    px = prop.get_size_in_points() * _SHEET_DPI / 72.0
    return sum(round(_advance_em(fname, c) * px) for c in text) * 72.0 / _SHEET_DPI


def _drawn_tick_labels(axis) -> tuple[list[tuple[str, float]], str]:
    """``(label, position in axes fraction)`` of the major ticks ``axis`` draws, offset text.

    The same ticks as matplotlib draws: its locator and formatter at the current view, the
    ticks inside the view interval.
    """
    locs = np.asarray(axis.get_majorticklocs(), dtype=float)
    formatter = axis.get_major_formatter()
    labels = formatter.format_ticks(locs)
    offset = formatter.get_offset() if hasattr(formatter, "get_offset") else ""
    transform = axis.get_transform()
    v0, v1 = transform.transform(np.asarray(axis.get_view_interval(), dtype=float))
    lo, hi = min(v0, v1), max(v0, v1)
    if not len(locs) or not np.isfinite([lo, hi]).all() or hi == lo:
        return [], offset
    tol = 1e-10 * (hi - lo)
    at = transform.transform(locs)
    drawn = [(s, (v - v0) / (v1 - v0)) for s, v in zip(labels, at) if lo - tol <= v <= hi + tol]
    return drawn, offset


def _tick_room_pt(axis) -> float:
    """Tick length and label pad of ``axis``'s major ticks [points]."""
    tick = axis.majorTicks[0]
    return tick.get_tick_padding() + tick.get_pad()


class _SheetGeometry(NamedTuple):
    """Cells of the 4x4 sheet in figure fractions: column lefts, row bottoms (top row first)."""

    lefts: list
    width: float
    bottoms: list
    height: float


class _SheetDecorations(NamedTuple):
    """Room the decorations of the sheet's axes take beyond the axes' sides [points].

    Per column: ``left`` (y label and tick labels), ``right`` (x tick labels reaching past
    the side); per row: ``top`` (title, lifted by a y offset text), ``below`` (x tick labels
    and label). ``offsets``: which axes show a y offset text.
    """

    left: list
    right: list
    top: list
    below: list
    offsets: list


def _sheet_decorations(axes: list, letters: str) -> _SheetDecorations:
    """:class:`_SheetDecorations` of the sheet's axes as they are now (their data, size).

    Only few decorations depend on the data: the y tick labels (their widths from their
    glyphs, see :func:`_text_width_pt`), x tick labels that reach past the axes' sides and y
    offset texts, which lift the panel's title. The rest is the same on every sheet (titles,
    axis labels, the height of tick labels): the constants above.
    """
    import matplotlib as mpl

    scale = mpl.rcParams["font.size"] / 10.0
    left, right, top, below = [0.0] * 4, [0.0] * 4, [0.0] * 4, [0.0] * 4
    offsets = []
    x_reach: dict = {}  # the panels share their time axis: its ticks once per view and width
    for k, (ax, letter) in enumerate(zip(axes, letters)):
        row, col = divmod(k, 4)
        flat = ax.name == "rectilinear"  # the 3-D panel draws its decorations inside its box
        y_ticks, y_offset = _drawn_tick_labels(ax.yaxis) if flat else ([], "")
        offsets.append(bool(y_offset))
        lift = _SHEET_OFFSET_TEXT_PT * scale if y_offset else 0.0
        top[row] = max(top[row], _SHEET_TITLE_TOP_PT[letter] * scale + lift)
        if not flat:
            continue
        y_room = 0.0
        if y_ticks:
            font = ax.yaxis.majorTicks[0].label1.get_fontproperties()
            y_room = max(_text_width_pt(s, font) for s, _ in y_ticks) + _tick_room_pt(ax.yaxis)
        if ax.get_ylabel():
            y_room += _SHEET_YLABEL_PT[letter] * scale + ax.yaxis.labelpad
        # x tick labels are centred on their ticks: the outer ones may reach past the sides.
        x_font = ax.xaxis.majorTicks[0].label1.get_fontproperties()
        width = ax.get_position().width * ax.get_figure().get_size_inches()[0] * 72.0
        key = (tuple(ax.get_xlim()), width, ax.get_xscale(), x_font)
        if key not in x_reach:
            x_ticks, _ = _drawn_tick_labels(ax.xaxis)
            reach = [0.0, 0.0, bool(x_ticks)]
            for s, at in x_ticks:
                half = _text_width_pt(s, x_font) / 2
                reach[0] = max(reach[0], half - at * width)
                reach[1] = max(reach[1], half - (1.0 - at) * width)
            x_reach[key] = reach
        reach_left, reach_right, x_labelled = x_reach[key]
        left[col] = max(left[col], y_room, reach_left)
        right[col] = max(right[col], reach_right)
        x_room = 0.0
        if x_labelled:
            x_room += _tick_room_pt(ax.xaxis) + x_font.get_size_in_points() * _SHEET_TEXT_HEIGHT_EM
        if ax.get_xlabel():
            size = ax.xaxis.label.get_fontproperties().get_size_in_points()
            x_room += ax.xaxis.labelpad + size * _SHEET_TEXT_HEIGHT_EM
        below[row] = max(below[row], x_room)
    return _SheetDecorations(left, right, top, below, offsets)


def _sheet_first_guess(letters: str) -> _SheetDecorations:
    """:class:`_SheetDecorations` before the axes exist: rows exact unless an offset text
    lifts a title, columns with room for y tick labels such as "-100"."""
    import matplotlib as mpl
    from matplotlib.font_manager import FontProperties

    rc = mpl.rcParams
    scale = rc["font.size"] / 10.0
    tick = FontProperties(size=rc["xtick.labelsize"]).get_size_in_points()
    label = FontProperties(size=rc["axes.labelsize"]).get_size_in_points()
    room = rc["xtick.major.size"] + rc["xtick.major.pad"]
    below = room + (tick + label) * _SHEET_TEXT_HEIGHT_EM + rc["axes.labelpad"]
    top = [
        max(_SHEET_TITLE_TOP_PT[c] * scale for c in letters[4 * r : 4 * r + 4]) for r in range(4)
    ]
    return _SheetDecorations([49.0 * scale] * 4, [0.0] * 4, top, [below] * 4, [False] * 16)


def _sheet_geometry(fig, decorations: _SheetDecorations, has_title: bool) -> _SheetGeometry:
    """Where constrained layout puts the sheet's cells around these decorations.

    Constrained layout makes the cells of a grid the same size and gives each gap between two
    columns (rows) the room of the decorations on its two sides plus padding: the widest
    (tallest) of each column (row).
    """
    import matplotlib as mpl

    W, H = (float(v) * 72.0 for v in fig.get_size_inches())  # points
    left, right, top, below, _ = decorations
    pad = _CL_PAD_IN * 72.0
    cell_w = max(pad, _CL_SPACE / 2 / 4 * W)  # on each side of an inner gap
    cell_h = max(pad, _CL_SPACE / 2 / 4 * H)
    col_gaps = [pad + left[0]] + [cell_w + right[c - 1] + cell_w + left[c] for c in range(1, 4)]
    width = max(W - sum(col_gaps) - right[3] - pad, 0.2 * W) / 4
    top_margin = pad + top[0]
    if has_title:
        top_margin += _SHEET_SUPTITLE_PT * mpl.rcParams["font.size"] / 10.0 + 2 * pad
    row_gaps = [cell_h + below[r - 1] + cell_h + top[r] for r in range(1, 4)]
    height = max(H - top_margin - sum(row_gaps) - below[3] - pad, 0.2 * H) / 4
    lefts = [(sum(col_gaps[: c + 1]) + c * width) / W for c in range(4)]
    bottoms = [(H - top_margin - sum(row_gaps[:r]) - (r + 1) * height) / H for r in range(4)]
    return _SheetGeometry(lefts, width / W, bottoms, height / H)


def _sheet_gridspec(fig, geometry: _SheetGeometry):
    """A 4x4 GridSpec of the geometry's cell size and mean gaps (its cells' own positions are
    set by :func:`_place_sheet_axes`)."""
    g = geometry
    wspace = (g.lefts[3] - g.lefts[0] - 3 * g.width) / 3 / g.width
    hspace = (g.bottoms[0] - g.bottoms[3] - 3 * g.height) / 3 / g.height
    return fig.add_gridspec(
        4,
        4,
        left=g.lefts[0],
        right=g.lefts[3] + g.width,
        bottom=g.bottoms[3],
        top=g.bottoms[0] + g.height,
        wspace=wspace,
        hspace=hspace,
    )


def _place_sheet_axes(axes: list, geometry: _SheetGeometry) -> None:
    for k, ax in enumerate(axes):
        row, col = divmod(k, 4)
        ax.set_position(
            (geometry.lefts[col], geometry.bottoms[row], geometry.width, geometry.height)
        )


def figure_sheet(
    results: ResultsLike,
    fig: Figure | None = None,
    title: str | None = None,
    *,
    labels: Sequence[str] | None = None,
    figsize: tuple[float, float] = (22.0, 17.0),
    legend: bool | str | None = None,
    decimate: bool = True,
    **style: Any,
) -> Figure:
    """All sixteen panels (a)-(p) of Figure 4/5 on a 4x4 grid, in the paper's order.

    Panel letters are in the axes titles; panel (a) is 3-D. ``fig``: a figure to draw into
    (cleared first); a new one of ``figsize`` otherwise. ``title`` becomes the suptitle.
    ``legend``: None puts each panel's legend at a fixed corner (fast to draw), True lets
    matplotlib pick the 'best' place (slow on long runs), False draws none, a string is the
    location of all of them. ``decimate`` goes to every panel (see the module's notes: False
    draws every sample). The result is ready for ``fig.savefig(path)``.

    The axes are placed once, where matplotlib's constrained layout would put them (the room
    of the tick labels, offset texts and titles is worked out from their text, not drawn),
    and the figure gets no layout engine: ``savefig`` draws it once instead of laying it out
    on a draft drawing first (at 110 dpi the places agree to a fraction of a pixel, at other
    resolutions to a pixel or two). They stay put when limits are changed afterwards (so do
    the titles, which rise above a y offset text only where there was one when the sheet was
    made); ``fig.set_layout_engine("constrained")`` brings matplotlib's layout back.
    """
    return _figure_sheet(results, fig, title, labels, figsize, legend, decimate, style)


def _figure_sheet(
    results: ResultsLike,
    fig: Figure | None,
    title: str | None,
    labels: Sequence[str] | None,
    figsize: tuple[float, float],
    legend: bool | str | None,
    decimate: bool,
    style: dict,
    constrained: bool = False,
) -> Figure:
    """:func:`figure_sheet`; ``constrained=True``: laid out by matplotlib's constrained layout
    at every draw, like before the fixed layout (benchmarks/figure_sheet.py compares the two).
    """
    items, labels = _as_results(results, labels)
    if fig is None:
        plt = _pyplot()
        fig = plt.figure(figsize=figsize, layout="constrained" if constrained else "none")
    else:
        fig.clear()
        if constrained:
            fig.set_layout_engine("constrained")
        elif fig.get_layout_engine() is not None:
            fig.set_layout_engine("none")  # keeps the positions set below
    letters = "".join(PANELS)
    if constrained:
        grid = fig.add_gridspec(4, 4)
    else:
        # Cells of the right height from the start: the y ticks (and so the tick labels whose
        # room is measured below) depend on it.
        geometry = _sheet_geometry(fig, _sheet_first_guess(letters), bool(title))
        grid = _sheet_gridspec(fig, geometry)
    axes = []
    for n, (letter, panel) in enumerate(PANELS.items()):
        ax = fig.add_subplot(grid[divmod(n, 4)], projection="3d" if letter == "a" else None)
        loc = _SHEET_LEGEND_LOC[letter] if legend is None else legend
        panel.function(items, ax=ax, labels=labels, legend=loc, decimate=decimate, **style)
        axes.append(ax)
    if title:
        if constrained:
            fig.suptitle(title, fontsize="x-large")
        else:  # where constrained layout puts it: one pad below the top
            fig.suptitle(title, fontsize="x-large", y=1.0 - _CL_PAD_IN / fig.get_size_inches()[1])
    offsets = [False] * len(axes)
    if not constrained:
        # Offset texts lift their titles, so their rows take more room and all cells get
        # lower, which may change the y ticks: measure again until the height stays.
        for _ in range(3):
            decorations = _sheet_decorations(axes, letters)
            offsets = decorations.offsets
            previous, geometry = geometry, _sheet_geometry(fig, decorations, bool(title))
            _place_sheet_axes(axes, geometry)
            if abs(geometry.height - previous.height) < 1e-9:
                break
    for ax, letter, offset in zip(axes, letters, offsets):
        # A title above no offset text stays where matplotlib's automatic placement (which
        # measures the y axis at every draw) leaves it: on the axes' top.
        where = {} if constrained or offset else {"y": 1.0}
        ax.set_title(f"({letter}) {_SHEET_TITLES[letter]}", loc="left", fontsize="medium", **where)
    return fig


# ------------------------------------------------------------------------------ animation
# Box corner order and a single polyline that runs over all 12 edges.
_BOX_CORNERS = np.array(
    [
        [1, 1, 1],
        [1, -1, 1],
        [-1, -1, 1],
        [-1, 1, 1],
        [1, 1, -1],
        [1, -1, -1],
        [-1, -1, -1],
        [-1, 1, -1],
    ],
    dtype=float,
)
_BOX_PATH = [0, 1, 2, 3, 0, 4, 5, 1, 5, 6, 2, 6, 7, 3, 7, 4]


def vehicle_geometry(q: np.ndarray, size: float) -> tuple[np.ndarray, np.ndarray]:
    """Hull box polyline (16, 3) and body-frame triad tips (3, 3) of the vehicle at pose ``q``.

    The hull is a box of half-sizes ``size * (1, 0.3, 0.3)`` along the body axes, the triad
    has axes of length ``1.6 * size``; both are rotated by J1(q[3:6]) and moved to q[:3].
    Used by :func:`animate_vehicle`.
    """
    q = np.asarray(q, dtype=float)
    R = _core.rotation_matrix(np.asarray(q, dtype=float))  # J1 of Eq. (2), from the core
    half = size * np.array([1.0, 0.3, 0.3])
    hull = (_BOX_CORNERS[_BOX_PATH] * half) @ R.T + q[:3]
    tips = q[:3] + 1.6 * size * R.T  # row k = tip of body axis k
    return hull, tips


def animate_vehicle(
    result: Result,
    interval: int = 50,
    stride: int = 10,
    ax: Axes | None = None,
    *,
    size: float | None = None,
    trail: bool = True,
) -> FuncAnimation:
    """3-D animation of the vehicle moving along its path (companion of panel (a)).

    The vehicle is a box with its body-frame triad (x red, y green, z blue), placed at
    ``q[:3]`` and rotated by the zyx rotation J1(q[3:6]); the desired path is drawn dashed and,
    with ``trail``, the travelled path grows behind the vehicle. One frame every ``stride``
    recorded samples (the last sample always included), ``interval`` ms apart. ``size``: the
    hull half-length [m] (default 6 % of the path's extent). Save with
    ``anim.save("run.gif", writer=matplotlib.animation.PillowWriter(fps=20))`` or show it in a
    notebook with ``IPython.display.HTML(anim.to_jshtml())``.
    """
    from matplotlib.animation import FuncAnimation

    items, labels = _as_results(result, None)
    if len(items) != 1:
        raise ValueError("result: animate_vehicle animates one Result")
    r = items[0]
    q = np.asarray(r.q, dtype=float)
    qd = np.asarray(r.q_desired, dtype=float)
    if len(q) == 0:
        raise ValueError("result: no recorded samples to animate")
    stride = max(1, int(stride))
    frames = list(range(0, len(q), stride))
    if frames[-1] != len(q) - 1:
        frames.append(len(q) - 1)

    ax = _new_axes(ax, projection="3d", figsize=(6.5, 5.5))
    fig = ax.figure
    pts = np.vstack([q[:, :3], qd[:, :3]])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    extent = float(np.max(hi - lo)) or 1.0
    if size is None:
        size = 0.06 * extent
    pad = 0.1 * extent + 1.6 * size
    center = 0.5 * (lo + hi)
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), center):
        setter(c - 0.5 * extent - pad, c + 0.5 * extent + pad)
    ax.set_box_aspect((1, 1, 1))
    ax.plot(qd[:, 0], qd[:, 1], qd[:, 2], color="k", linestyle="--", linewidth=1.0, label="desired")
    trail_line = ax.plot([], [], [], color="C0", linewidth=1.3, label=labels[0])[0]
    hull_line = ax.plot([], [], [], color="0.2", linewidth=1.2)[0]
    triad = [ax.plot([], [], [], color=c, linewidth=2.0)[0] for c in ("r", "g", "b")]
    text = ax.text2D(0.02, 0.95, "", transform=ax.transAxes)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(f"{labels[0]}: vehicle along its path")
    ax.legend(fontsize=_LEGEND_FONTSIZE, loc="upper right")
    t = np.asarray(r.t)

    def update(frame_number: int):
        k = frames[frame_number]
        hull, tips = vehicle_geometry(q[k], size)
        hull_line.set_data_3d(hull[:, 0], hull[:, 1], hull[:, 2])
        for axis_line, tip in zip(triad, tips):
            axis_line.set_data_3d([q[k, 0], tip[0]], [q[k, 1], tip[1]], [q[k, 2], tip[2]])
        if trail:
            trail_line.set_data_3d(q[: k + 1, 0], q[: k + 1, 1], q[: k + 1, 2])
        text.set_text(f"t = {t[k]:.1f} s")
        return [hull_line, trail_line, text, *triad]

    update(0)
    anim = FuncAnimation(fig, update, frames=len(frames), interval=interval, blit=False)
    anim.frame_indices = frames  # recorded sample index of each frame
    return anim
