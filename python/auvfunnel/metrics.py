"""Metrics of one closed-loop run (docs/spec.md §6): funnel margins, errors, control effort, smoothness.

Two layers:

* pure functions on plain arrays (:func:`funnel_margin`, :func:`integrate`, :func:`rms`,
  :func:`total_variation`, :func:`saturated`, :func:`convergence_time`, ...), testable on
  hand-made signals;
* :func:`metrics` (a :class:`pandas.DataFrame`, one row per axis plus ``"overall"``) and
  :func:`summary` (the overall row as a plain dict) for a :class:`~auvfunnel.Result` or any
  object with the same attributes.

Conventions (also stored in ``df.attrs``):

* All time integrals (IAE, control energy) use the **trapezoidal rule on the recorded samples**
  (every ``scenario.record_every`` steps of ``scenario.dt``); they are exact for piecewise-linear
  signals and converge to the step-level integrals as the stride shrinks.
* RMS error and the saturation fraction are **means over the recorded samples** (the samples are
  uniform in time, so each one stands for one recording period).
* The **total variation** Σ_k |τ_s,k+1 − τ_s,k| is taken over consecutive *recorded* samples, so
  it depends on the recording stride (a coarser stride can only lower it, by the triangle
  inequality). Compare total variations only between runs with the same stride; the stride and
  sampling period are in ``df.attrs["record_every"]`` and ``df.attrs["sample_period"]``.
* ``min_margin`` comes from ``result.min_margin``, which the core updates at **every** step;
  ``min_margin_sampled`` is the same quantity on the recorded samples only (≥ ``min_margin`` up
  to the breach correction below). When a run stopped with a ``funnel_breach`` status (the
  funnel-enforcing controllers stop at the first breach), the breaching state is not part of
  ``result.min_margin``; the margin at the breach is then computed from ``status.value`` (the
  error at the breach) and the docs/spec.md §2 funnel at ``status.time``, and the axis is counted as
  breached. ``min_margin <= 0`` means a breach.
* **Default settling time** (``settling_time=None``): per axis, the time at which the funnel's
  decaying part has shrunk to 5 % of its initial size, (η_i0 − η_i∞) e^(−a_i t) = 0.05
  (η_i0 − η_i∞), i.e. t_s,i = ln(20)/a_i ≈ 3/a_i. For the paper's gains that is 54.5 s for
  x, y, z and 30.0 s for φ, θ, ψ in Scenario 1, and 30.0 s on every axis in Scenario 2 (a_i =
  0.1). ``settling_time`` may instead be one number (all axes) or six numbers. Errors "after the
  settling time" use the samples with t ≥ t_s,i; if there are none (a run that ended earlier),
  ``rms_error`` and ``max_abs_error`` are NaN.

The ``overall`` row aggregates the axes as described in ``df.attrs["overall"]``; mixing metres
and radians in it is deliberate (it ranks controllers, it is not a physical quantity).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = [
    "AXES",
    "COLUMNS",
    "UNITS",
    "OVERALL",
    "funnel_margin",
    "funnel_bounds",
    "integrate",
    "rms",
    "total_variation",
    "total_variation_norm",
    "saturated",
    "thruster_saturated",
    "thruster_limits",
    "time_fraction",
    "sign_change_rate",
    "high_frequency_fraction",
    "HIGH_FREQUENCY_CUTOFF",
    "funnel_settling_time",
    "convergence_time",
    "metrics",
    "summary",
]

AXES = ("x", "y", "z", "phi", "theta", "psi")
"""Row labels of the per-axis rows."""

SATURATION_RTOL = 1e-9
"""Relative tolerance of the saturation test |τ_s,i| ≥ τ_max,i (1 − SATURATION_RTOL)."""

SETTLING_FRACTION = 0.05
"""Fraction of the funnel's initial decaying part left at the default settling time."""

HIGH_FREQUENCY_CUTOFF = 5.0
"""Default cutoff [Hz] of :func:`high_frequency_fraction` (column ``high_frequency_fraction``)."""

_AXIS_UNIT = "m (x, y, z); rad (phi, theta, psi)"
_TAU_UNIT = "N (x, y, z); N m (phi, theta, psi)"

UNITS: dict[str, str] = {
    "settling_time": "s",
    "min_margin": "1 (fraction of funnel width; <= 0 is a breach)",
    "min_margin_sampled": "1 (fraction of funnel width; <= 0 is a breach)",
    "breached": "bool",
    "breach_time": "s (NaN: never)",
    "rms_error": _AXIS_UNIT,
    "max_abs_error": _AXIS_UNIT,
    "iae": _AXIS_UNIT + " x s",
    "final_abs_error": _AXIS_UNIT,
    "control_energy": "N^2 s (x, y, z); N^2 m^2 s (phi, theta, psi)",
    "saturation_fraction": "1 (fraction of time)",
    "total_variation": _TAU_UNIT,
    "thruster_saturation_fraction": "1 (fraction of time; NaN without thrusters)",
    "sign_change_rate": "1/s (sign changes of the increments of tau_s per second)",
    "high_frequency_fraction": "1 (fraction of the power of tau_s - mean above the cutoff)",
    "wall_time": "s",
    "end_time": "s",
    "status": "-",
}
"""Column -> unit (also ``df.attrs["units"]``)."""

COLUMNS = tuple(UNITS)
"""Column order of :func:`metrics`."""

OVERALL: dict[str, str] = {
    "settling_time": "max over axes",
    "min_margin": "min over axes",
    "min_margin_sampled": "min over axes",
    "breached": "any axis",
    "breach_time": "earliest breach (every step, result.first_breach_time) or earliest axis",
    "rms_error": "root-sum-square of the per-axis RMS errors",
    "max_abs_error": "max over axes (mixed units)",
    "iae": "sum over axes (mixed units)",
    "final_abs_error": "Euclidean norm of the last error vector (mixed units)",
    "control_energy": "sum over axes: integral of norm(tau_s)^2 dt",
    "saturation_fraction": "fraction of time any axis is saturated",
    "total_variation": "sum_k norm(tau_s,k+1 - tau_s,k) (Euclidean, over the 6 axes)",
    "thruster_saturation_fraction": "fraction of time any thruster's allocated force is at its "
    "limit (per-axis rows: NaN)",
    "sign_change_rate": "mean over axes",
    "high_frequency_fraction": "power above the cutoff summed over axes / total power summed over axes",
    "wall_time": "the run's C++ loop time (per-axis rows: NaN)",
    "end_time": "time the run ended (status.time; else the last sample's time)",
    "status": "the run's status",
}
"""How the ``overall`` row aggregates the axes (also ``df.attrs["overall"]``)."""


# --------------------------------------------------------------------------------------------
# Pure functions
# --------------------------------------------------------------------------------------------


def funnel_margin(e: Any, lower: Any, upper: Any) -> np.ndarray:
    """Normalised funnel margin min(upper − e, e − lower) / (upper − lower), elementwise.

    1/2 at the funnel's centre, 0 on a bound, negative outside (a breach).
    """
    e = np.asarray(e, dtype=float)
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.minimum(upper - e, e - lower) / (upper - lower)


def funnel_bounds(
    t: Any, eta_0: Any, eta_inf: Any, a: Any, alpha: Any, beta: Any
) -> tuple[np.ndarray, np.ndarray]:
    """The docs/spec.md §2 funnel at time(s) ``t``: (η_l, η_u) = (−α∘η, β∘η), η = (η0−η∞)e^(−at)+η∞."""
    t = np.asarray(t, dtype=float)[..., None]
    eta = (np.asarray(eta_0, float) - np.asarray(eta_inf, float)) * np.exp(
        -np.asarray(a, float) * t
    ) + np.asarray(eta_inf, float)
    return -np.asarray(alpha, float) * eta, np.asarray(beta, float) * eta


def integrate(t: Any, y: Any) -> float | np.ndarray:
    """Trapezoidal ∫ y dt over the samples ``t`` (along axis 0); 0 for fewer than 2 samples."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.shape[0] < 2:
        out = np.zeros(y.shape[1:])
        return float(out) if out.ndim == 0 else out
    dt = np.diff(t).reshape((-1,) + (1,) * (y.ndim - 1))
    out = np.sum(0.5 * (y[1:] + y[:-1]) * dt, axis=0)
    return float(out) if np.ndim(out) == 0 else out


def rms(y: Any) -> float | np.ndarray:
    """Root mean square over samples (axis 0); NaN for no samples."""
    y = np.asarray(y, dtype=float)
    if y.shape[0] == 0:
        out = np.full(y.shape[1:], np.nan)
    else:
        out = np.sqrt(np.mean(y * y, axis=0))
    return float(out) if np.ndim(out) == 0 else out


def total_variation(y: Any) -> float | np.ndarray:
    """Σ_k |y_k+1 − y_k| along axis 0 (per column); 0 for fewer than 2 samples."""
    y = np.asarray(y, dtype=float)
    if y.shape[0] < 2:
        out = np.zeros(y.shape[1:])
    else:
        out = np.sum(np.abs(np.diff(y, axis=0)), axis=0)
    return float(out) if np.ndim(out) == 0 else out


def total_variation_norm(y: Any) -> float:
    """Σ_k ‖y_k+1 − y_k‖ (Euclidean norm over the columns of each sample)."""
    y = np.asarray(y, dtype=float)
    if y.ndim == 1:
        y = y[:, None]
    if y.shape[0] < 2:
        return 0.0
    return float(np.sum(np.linalg.norm(np.diff(y, axis=0), axis=1)))


def saturated(tau_applied: Any, tau_max: Any, rtol: float = SATURATION_RTOL) -> np.ndarray:
    """Boolean array: |τ_s,i| ≥ τ_max,i (1 − rtol)."""
    tau_applied = np.asarray(tau_applied, dtype=float)
    tau_max = np.asarray(tau_max, dtype=float)
    return np.abs(tau_applied) >= tau_max * (1.0 - rtol)


def thruster_limits(vehicle: Any) -> tuple[np.ndarray, np.ndarray]:
    """(reverse limits, forward limits) of the vehicle's thrusters [N] (empty without)."""
    thrusters = list(getattr(vehicle, "thrusters", []))
    return (
        np.array([t.max_reverse for t in thrusters], dtype=float),
        np.array([t.max_forward for t in thrusters], dtype=float),
    )


def thruster_saturated(
    demand: Any, lower: Any, upper: Any, rtol: float = SATURATION_RTOL
) -> np.ndarray:
    """Boolean (n, thrusters): the allocated force is at a limit, f_i >= upper_i (1 - rtol) or
    f_i <= lower_i (1 - rtol)."""
    f = np.asarray(demand, dtype=float)
    lo = np.asarray(lower, dtype=float)
    up = np.asarray(upper, dtype=float)
    return (f >= up * (1.0 - rtol)) | (f <= lo * (1.0 - rtol))


def time_fraction(mask: Any) -> float | np.ndarray:
    """Fraction of (uniformly spaced) samples where ``mask`` is true, along axis 0; NaN if empty."""
    mask = np.asarray(mask, dtype=bool)
    if mask.shape[0] == 0:
        out = np.full(mask.shape[1:], np.nan)
    else:
        out = np.mean(mask, axis=0)
    return float(out) if np.ndim(out) == 0 else out


def sign_change_rate(t: Any, y: Any) -> float | np.ndarray:
    """Sign changes of the increments Δy_k = y_k+1 − y_k per second, per column (chatter).

    Zero increments (e.g. a signal resting on its limit) are skipped: a change of direction is
    counted between consecutive non-zero increments of opposite sign. Divided by the time span
    t[-1] − t[0] of the samples; 0 for fewer than three samples. A smooth signal changes
    direction a few times per period of its motion, a bang-bang one at every switch.
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    y = np.asarray(y, dtype=float)
    column = y.ndim == 1
    y = y.reshape(len(t), -1)
    out = np.zeros(y.shape[1])
    span = float(t[-1] - t[0]) if len(t) else 0.0
    if len(t) >= 3 and span > 0:
        for j in range(y.shape[1]):
            d = np.diff(y[:, j])
            d = d[d != 0.0]
            out[j] = np.count_nonzero(d[1:] * d[:-1] < 0.0) / span
    return float(out[0]) if column else out


def _spectral_powers(t: Any, y: Any, cutoff: float) -> tuple[np.ndarray, np.ndarray]:
    """Per column: (power above ``cutoff`` Hz, total power) of y − mean(y) (periodogram)."""
    t = np.asarray(t, dtype=float).reshape(-1)
    y = np.asarray(y, dtype=float).reshape(len(t), -1)
    if len(t) < 2:
        return np.zeros(y.shape[1]), np.zeros(y.shape[1])
    period = (t[-1] - t[0]) / (len(t) - 1)
    spectrum = np.abs(np.fft.rfft(y - y.mean(axis=0), axis=0)) ** 2
    frequency = np.fft.rfftfreq(len(t), period)
    return spectrum[frequency > cutoff].sum(axis=0), spectrum.sum(axis=0)


def high_frequency_fraction(
    t: Any, y: Any, cutoff: float = HIGH_FREQUENCY_CUTOFF
) -> float | np.ndarray:
    """Fraction of the power of y − mean(y) at frequencies above ``cutoff`` [Hz], per column.

    Periodogram of the uniformly sampled signal (sample period (t[-1] − t[0])/(n − 1)); the
    frequencies run up to the Nyquist frequency 1/(2 period) (50 Hz for the default recording
    of 0.01 s). 0 for a constant signal or fewer than two samples.
    """
    if not (cutoff >= 0 and math.isfinite(cutoff)):
        raise ValueError(f"cutoff: must be a finite frequency >= 0 [Hz], got {cutoff!r}")
    column = np.asarray(y).ndim == 1
    high, total = _spectral_powers(t, y, cutoff)
    out = np.divide(high, total, out=np.zeros_like(high), where=total > 0)
    return float(out[0]) if column else out


def funnel_settling_time(a: Any, fraction: float = SETTLING_FRACTION) -> np.ndarray:
    """ln(1/fraction)/a_i: when (η0−η∞)e^(−a t) is ``fraction`` of η0−η∞ (0 where a_i ≤ 0)."""
    a = np.asarray(a, dtype=float)
    with np.errstate(divide="ignore"):
        ts = np.where(a > 0, math.log(1.0 / fraction) / np.where(a > 0, a, 1.0), 0.0)
    return ts


def convergence_time(t: Any, e: Any, threshold: Any) -> float | np.ndarray:
    """First sample time after which |e| stays ≤ ``threshold`` until the last sample.

    Per column of ``e`` (axis 0 is time). NaN where the last sample is above the threshold
    (never converged within the run) or there are no samples; ``t[0]`` if it holds throughout.
    """
    t = np.asarray(t, dtype=float)
    e = np.asarray(e, dtype=float)
    one_d = e.ndim == 1
    if one_d:
        e = e[:, None]
    thr = np.broadcast_to(np.asarray(threshold, dtype=float), e.shape[1:])
    out = np.full(e.shape[1:], np.nan)
    for j in range(e.shape[1]):
        above = ~(np.abs(e[:, j]) <= thr[j])  # NaN counts as above
        if e.shape[0] == 0 or above[-1]:
            continue
        idx = np.flatnonzero(above)
        out[j] = t[0] if idx.size == 0 else t[idx[-1] + 1]
    return float(out[0]) if one_d else out


# --------------------------------------------------------------------------------------------
# Metrics of a result
# --------------------------------------------------------------------------------------------


def _status_name(result: Any) -> str:
    name = getattr(result, "status_name", None)
    if name is not None:
        return str(name)
    status = getattr(result, "status", None)
    inner = getattr(status, "status", status)
    return str(getattr(inner, "name", inner))


def _settling_times(result: Any, settling_time: Any) -> np.ndarray:
    if settling_time is None:
        try:
            a = np.asarray(result.scenario.gains.funnel.a, dtype=float)
        except AttributeError as exc:
            raise ValueError(
                "settling_time: the default needs result.scenario.gains.funnel.a; pass a number"
            ) from exc
        return funnel_settling_time(a)
    ts = np.asarray(settling_time, dtype=float)
    if ts.ndim == 0:
        ts = np.full(6, float(ts))
    if ts.shape != (6,):
        raise ValueError(f"settling_time: expected None, a number or 6 numbers, got {ts.shape}")
    return ts


def _nanmin(x: np.ndarray) -> float:
    x = np.asarray(x, dtype=float)
    return float(np.nanmin(x)) if np.any(~np.isnan(x)) else math.nan


def _metric_rows(
    result: Any,
    settling_time: float | Sequence[float] | None,
    cutoff: float = HIGH_FREQUENCY_CUTOFF,
):
    """The rows of :func:`metrics` as plain dicts (NumPy only: :func:`summary` and sweeps use
    them without building a DataFrame)."""
    t = np.asarray(result.t, dtype=float).reshape(-1)
    n = t.shape[0]

    def arr(name: str) -> np.ndarray:
        return np.asarray(getattr(result, name), dtype=float).reshape(n, 6)

    e, lo, up, tau_s = arr("e"), arr("eta_lower"), arr("eta_upper"), arr("tau_applied")
    scenario = getattr(result, "scenario", None)
    tau_max = np.asarray(scenario.vehicle.tau_max, dtype=float).reshape(6)
    ts = _settling_times(result, settling_time)

    # Funnel margins: every step (core) and sampled.
    margins = funnel_margin(e, lo, up)
    sampled = np.min(margins, axis=0) if n else np.full(6, np.nan)
    every = np.asarray(getattr(result, "min_margin", np.full(6, np.nan)), dtype=float).reshape(6)
    # (the core's min_margin includes the stage at which an enforced funnel was breached)
    min_margin = np.fmin(every, sampled)
    breached = ~(min_margin > 0)  # NaN (nothing known) counts as not breached below
    breached &= ~np.isnan(min_margin)
    breach_time = np.full(6, np.nan)
    for i in range(6):
        hit = np.flatnonzero(~(margins[:, i] > 0) & ~np.isnan(margins[:, i]))
        if hit.size:
            breach_time[i] = t[hit[0]]
    if _status_name(result) == "funnel_breach" and 0 <= int(result.status.axis) < 6:
        axis = int(result.status.axis)
        breach_time[axis] = np.fmin(breach_time[axis], float(result.status.time))
    first = float(getattr(result, "first_breach_time", -1.0))
    overall_breach_time = _nanmin(np.append(breach_time, first if first >= 0 else np.nan))

    # Errors.
    abs_e = np.abs(e)
    rms_e = np.full(6, np.nan)
    max_e = np.full(6, np.nan)
    for i in range(6):
        window = abs_e[t >= ts[i], i]
        if window.size:
            rms_e[i] = rms(window)
            max_e[i] = float(np.max(window))
    iae = integrate(t, abs_e) if n else np.full(6, np.nan)
    final = abs_e[-1] if n else np.full(6, np.nan)

    # Control effort and smoothness.
    energy = integrate(t, tau_s * tau_s) if n else np.full(6, np.nan)
    sat = saturated(tau_s, tau_max)
    sat_frac = time_fraction(sat)
    tv = total_variation(tau_s)
    demand = np.asarray(getattr(result, "thruster_demand", np.zeros((0, 0))), dtype=float)
    if scenario is not None and demand.ndim == 2 and demand.shape[1] > 0 and n:
        lower, upper = thruster_limits(scenario.vehicle)
        thruster_fraction = time_fraction(np.any(thruster_saturated(demand, lower, upper), axis=1))
    else:
        thruster_fraction = math.nan
    switches = sign_change_rate(t, tau_s) if n else np.zeros(6)
    high, power = _spectral_powers(t, tau_s, cutoff) if n else (np.zeros(6), np.zeros(6))
    high_fraction = np.divide(high, power, out=np.zeros(6), where=power > 0)
    high_overall = float(high.sum() / power.sum()) if power.sum() > 0 else 0.0

    status = _status_name(result)
    end_time = float(getattr(getattr(result, "status", None), "time", math.nan))
    if not math.isfinite(end_time):
        end_time = float(t[-1]) if n else math.nan
    wall = float(getattr(result, "wall_time", math.nan))

    rows = {}
    for i, axis in enumerate(AXES):
        rows[axis] = {
            "settling_time": float(ts[i]),
            "min_margin": float(min_margin[i]),
            "min_margin_sampled": float(sampled[i]),
            "breached": bool(breached[i]),
            "breach_time": float(breach_time[i]),
            "rms_error": float(rms_e[i]),
            "max_abs_error": float(max_e[i]),
            "iae": float(iae[i]),
            "final_abs_error": float(final[i]),
            "control_energy": float(energy[i]),
            "saturation_fraction": float(sat_frac[i]),
            "total_variation": float(tv[i]),
            "thruster_saturation_fraction": math.nan,
            "sign_change_rate": float(switches[i]),
            "high_frequency_fraction": float(high_fraction[i]),
            "wall_time": math.nan,
            "end_time": end_time,
            "status": status,
        }
    rows["overall"] = {
        "settling_time": float(np.max(ts)),
        "min_margin": _nanmin(min_margin),
        "min_margin_sampled": float(np.min(sampled)) if n else math.nan,
        "breached": bool(np.any(breached)),
        "breach_time": float(overall_breach_time),
        # NaN if any axis has no after-settling sample (the overall value would be partial).
        "rms_error": float(np.sqrt(np.sum(rms_e * rms_e))),
        "max_abs_error": float(np.max(max_e)),
        "iae": float(np.sum(iae)),
        "final_abs_error": float(np.linalg.norm(final)),
        "control_energy": float(np.sum(energy)),
        "saturation_fraction": time_fraction(np.any(sat, axis=1)) if n else math.nan,
        "total_variation": total_variation_norm(tau_s),
        "thruster_saturation_fraction": float(thruster_fraction),
        "sign_change_rate": float(np.mean(switches)),
        "high_frequency_fraction": high_overall,
        "wall_time": wall,
        "end_time": end_time,
        "status": status,
    }
    return rows, ts, scenario, status


def metrics(
    result: Any,
    settling_time: float | Sequence[float] | None = None,
    cutoff: float = HIGH_FREQUENCY_CUTOFF,
):
    """All docs/spec.md §6 metrics of one run: a DataFrame with rows x..psi and ``overall``.

    ``result`` is an :class:`auvfunnel.Result` or any object with its attributes ``t``, ``e``,
    ``eta_lower``, ``eta_upper``, ``tau_applied``, ``min_margin``, ``first_breach_time``,
    ``wall_time``, ``status`` (or ``status_name``) and ``scenario`` (``vehicle.tau_max``,
    ``gains.funnel``, ``dt``, ``record_every``). ``settling_time``: None for the funnel-based
    default (module docstring), one number, or six. Columns are :data:`COLUMNS`; units in
    ``df.attrs["units"]``, the overall-row rules in ``df.attrs["overall"]``, the conventions
    (trapezoidal integrals, recording stride of the total variation, settling rule) in
    ``df.attrs``. Works for runs that ended early and for a single sample (integrals and total
    variation 0, after-settling errors NaN when no sample lies after the settling time).
    Chatter (docs/chatter.md): ``sign_change_rate`` (:func:`sign_change_rate` of τ_s) and
    ``high_frequency_fraction`` (:func:`high_frequency_fraction` of τ_s above ``cutoff`` Hz).
    """
    import pandas as pd

    if not (cutoff >= 0 and math.isfinite(cutoff)):
        raise ValueError(f"cutoff: must be a finite frequency >= 0 [Hz], got {cutoff!r}")
    rows, ts, scenario, status = _metric_rows(result, settling_time, cutoff)
    n = int(np.asarray(result.t).size)
    df = pd.DataFrame.from_dict(rows, orient="index")[list(COLUMNS)]
    df.index.name = "axis"

    dt = float(getattr(scenario, "dt", math.nan))
    stride = int(getattr(scenario, "record_every", 1))
    df.attrs.update(
        {
            "units": dict(UNITS),
            "overall": dict(OVERALL),
            "controller": str(getattr(result, "controller", "")),
            "status": status,
            "integration": "trapezoidal rule on the recorded samples",
            "rms_and_fractions": "means over the recorded (uniform) samples",
            "settling_rule": (
                "given by the caller"
                if settling_time is not None
                else "per axis ln(1/0.05)/a_i: funnel's decaying part at 5 % of its initial size"
            ),
            "settling_time": [float(x) for x in ts],
            "saturation_test": f"|tau_s,i| >= tau_max,i * (1 - {SATURATION_RTOL:g})",
            "record_every": stride,
            "dt": dt,
            "sample_period": stride * dt,
            "total_variation_note": (
                "sum over consecutive recorded samples: depends on the recording stride "
                "(record_every); compare only runs with the same stride"
            ),
            "samples": n,
            "high_frequency_cutoff": float(cutoff),
        }
    )
    return df


def summary(
    result: Any,
    settling_time: float | Sequence[float] | None = None,
    cutoff: float = HIGH_FREQUENCY_CUTOFF,
) -> dict:
    """The ``overall`` row of :func:`metrics` as a plain dict.

    Numbers are Python floats (NaN where undefined), ``breached`` a bool, ``status`` a str; the
    key ``controller`` names the run's controller.
    """
    if not (cutoff >= 0 and math.isfinite(cutoff)):
        raise ValueError(f"cutoff: must be a finite frequency >= 0 [Hz], got {cutoff!r}")
    rows, _, _, _ = _metric_rows(result, settling_time, cutoff)
    row = rows["overall"]
    out: dict[str, Any] = {"controller": str(getattr(result, "controller", ""))}
    for key in COLUMNS:
        value = row[key]
        if key == "status":
            out[key] = str(value)
        elif key == "breached":
            out[key] = bool(value)
        else:
            out[key] = float(value)
    return out
