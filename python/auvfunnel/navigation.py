"""Whether a funnel survives the navigation filter (docs/navigation.md, docs/spec.md §14-15).

:func:`navigation_study` runs each controller on a task under four kinds of measurement, the
truth, white noise on the truth (today's ``measurement_noise_std``), the navigation filter on
nominal sensors and on degraded ones, and tabulates the true-error margin (what counts), the
estimated-error margin (what the controller saw), whether the true error left the funnel, and
the RMS of the true tracking error and of the navigation error. :func:`funnel_width_rule` states
how wide a funnel must be for a given navigation error. :func:`run_filter` runs the loop's
navigation filter (:class:`auvfunnel.NavigationFilter`) over logged sensor samples.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from . import _core

__all__ = [
    "MEASUREMENTS",
    "TASKS",
    "degrade",
    "funnel_width_rule",
    "navigation_scenario",
    "navigation_row",
    "navigation_study",
    "run_filter",
]

MEASUREMENTS = ("truth", "white_noise", "filter", "filter_degraded")
"""The measurements of the study: the true pose; the true pose with white noise of about the
filter's own error (``WHITE_NOISE_STD``); the filter on the task's nominal sensors; the filter on
degraded sensors (:func:`degrade`)."""

TASKS = ("paper1_work_class", "bluerov2")
"""Scenario 1 with the work-class suite over a 30 m seabed; the BlueROV2 Heavy's task with its
own suite 10 m above the seabed. Both at 100 Hz control (the NFRLC's gains need it)."""

WHITE_NOISE_STD = np.array([0.05, 0.05, 0.01, 0.002, 0.002, 0.005])
"""The white pose noise of the ``white_noise`` measurement [m, rad] (docs/navigation.md)."""


def degrade(sensors: _core.SensorSuite) -> _core.SensorSuite:
    """Degraded sensors: DVL dropouts of 30 s started about once a minute (no bottom lock for
    30 s), DVL outliers (2 % of samples, 0.5 m/s), USBL outliers (10 % of fixes, 5 m) and
    invalid fixes (20 %)."""
    s = sensors.copy()
    s.dvl.dropout_rate = 1.0 / 60.0
    s.dvl.dropout_duration = 30.0
    s.dvl.outlier_probability = 0.02
    s.dvl.outlier_std = 0.5
    s.usbl.outlier_probability = 0.1
    s.usbl.outlier_std = 5.0
    s.usbl.dropout_probability = 0.2
    return s


def navigation_scenario(
    task: str, measurement: str, duration: float | None = None, seed: int = 0
) -> _core.Scenario:
    """The scenario of one ``task`` (:data:`TASKS`) under one ``measurement``
    (:data:`MEASUREMENTS`)."""
    from .scenarios import paper_scenario, vehicle_scenario

    if task == "paper1_work_class":
        s = paper_scenario(1)
        suite = _core.SensorSuite.work_class()
        s.environment.seabed_depth = 30.0
    elif task == "bluerov2":
        s = vehicle_scenario("bluerov2_heavy")
        suite = _core.SensorSuite.bluerov2()
        s.environment.seabed_depth = float(s.q0[2]) + 10.0
    else:
        raise ValueError(f"task: expected one of {', '.join(TASKS)}, got {task!r}")
    if measurement not in MEASUREMENTS:
        raise ValueError(
            f"measurement: expected one of {', '.join(MEASUREMENTS)}, got {measurement!r}"
        )
    s.control_period = 0.01
    s.weights.enabled = False
    # a vehicle that starts from a known fix (5 cm, 0.3 deg): the filter's default 0.5 m would
    # put the estimated error outside a tight funnel at t = 0 for some seeds
    s.filter.initial_position_std = np.full(3, 0.05)
    s.filter.initial_attitude_std = np.full(3, 0.005)
    s.record_every = 10
    if duration is not None:
        s.duration = float(duration)
    suite.seed = seed
    if measurement == "white_noise":
        s.environment.measurement_noise_std = WHITE_NOISE_STD
        s.environment.seed = seed
    elif measurement.startswith("filter"):
        s.sensors = degrade(suite) if measurement == "filter_degraded" else suite
        s.navigation = "filter"
    return s


def navigation_row(result: Any) -> dict[str, Any]:
    """One row of the study from a :class:`~auvfunnel.Result`: status, true and estimated
    minimum margins (over the axes), whether the true error left the funnel, RMS of the true
    position and attitude errors and, with the filter, of the navigation errors."""
    e = np.asarray(result.e)
    row: dict[str, Any] = {
        "status": result.status_name,
        "time": float(result.status.time),
        "true_margin": float(np.min(result.min_margin)),
        "true_breach": bool(result.first_breach_time >= 0.0),
        "rms_position_error": float(np.sqrt(np.mean(np.sum(e[:, :3] ** 2, axis=1)))),
        "rms_attitude_error": float(np.sqrt(np.mean(np.sum(e[:, 3:] ** 2, axis=1)))),
    }
    if result.navigation == "filter":
        # the navigation error after the first tenth of the run (the initial error drawn from
        # P_0 has been corrected by then)
        settled = np.asarray(result.t) >= 0.1 * float(result.scenario.duration)
        n = np.asarray(result.navigation_error)
        n = n[settled] if settled.any() else n
        if len(n) == 0:  # the run stopped before its first sample was recorded
            n = np.full((1, _core._navigation_error_size()), np.nan)
        row["estimated_margin"] = float(np.min(result.min_margin_estimated))
        row["rms_navigation_position"] = float(np.sqrt(np.mean(np.sum(n[:, :3] ** 2, axis=1))))
        row["rms_navigation_attitude"] = float(np.sqrt(np.mean(np.sum(n[:, 6:9] ** 2, axis=1))))
        row["max_navigation_position"] = float(np.max(np.linalg.norm(n[:, :3], axis=1)))
    else:
        row["estimated_margin"] = row["true_margin"]
        row["rms_navigation_position"] = 0.0
        row["rms_navigation_attitude"] = 0.0
        row["max_navigation_position"] = 0.0
    return row


def navigation_study(
    controllers: Sequence[str] = ("nfrlc", "ppc_mnn", "pd"),
    tasks: Sequence[str] = TASKS,
    measurements: Sequence[str] = MEASUREMENTS,
    duration: float | None = None,
    seed: int = 0,
    workers: int | None = None,
):
    """The table of docs/navigation.md: every controller on every task under every
    measurement (runs on threads, the GIL released). Returns a pandas DataFrame, one row per
    (task, measurement, controller)."""
    import pandas as pd

    from .simulation import simulate_batch

    keys, scenarios = [], []
    for task in tasks:
        for measurement in measurements:
            for controller in controllers:
                keys.append((task, measurement, controller))
                scenarios.append(navigation_scenario(task, measurement, duration, seed))
    results = simulate_batch(scenarios, [k[2] for k in keys], workers=workers, batch=False)
    rows = [
        {"task": t, "measurement": m, "controller": c, **navigation_row(r)}
        for (t, m, c), r in zip(keys, results)
    ]
    return pd.DataFrame(rows)


def funnel_width_rule(navigation_error: float, estimated_margin: float) -> float:
    """The smallest funnel width (eta_upper - eta_lower) on an axis for which the true error
    stays inside when the law keeps the estimated error at a normalised margin of at least
    ``estimated_margin`` and the navigation error on that axis stays below
    ``navigation_error``.

    With e = e_hat - delta (delta = q_estimate - q) the margin definition of docs/spec.md §6
    gives margin_true >= margin_estimated - |delta| / width, so the true error is inside
    whenever width > |delta| / margin_estimated (docs/navigation.md)."""
    if not navigation_error >= 0:
        raise ValueError(f"navigation_error: must be >= 0, got {navigation_error!r}")
    if not 0 < estimated_margin <= 0.5:
        raise ValueError(
            f"estimated_margin: must be in (0, 0.5] (a normalised margin), got {estimated_margin!r}"
        )
    return float(navigation_error / estimated_margin)


def run_filter(
    sensors: _core.SensorSuite,
    samples: dict[str, Any],
    dt: float,
    initial_state: Any,
    psi0: float = 0.0,
    parameters: _core.NavigationFilterParameters | None = None,
    output_steps: Any = None,
) -> dict[str, Any]:
    """Run the navigation filter of docs/spec.md §15 over logged sensor samples, as the loop
    does: the same C++ filter (:class:`auvfunnel.NavigationFilter`), fed in the loop's order.

    ``samples`` maps a sensor name ('imu', 'ahrs', 'dvl', 'depth', 'usbl') to ``(t, arrival,
    values, valid)``: validity times, arrival times (validity plus latency), values (n x width,
    in the sensor's frame; the IMU's are gyro then accel) and validity flags, e.g. what
    ``ClosedLoop.sensor_samples(name)`` returns. A sample arriving at a is delivered at step
    round(a / dt); within a step the sensors come in the order imu, ahrs, dvl, depth, usbl and
    each sensor's samples in their order. ``initial_state`` is the filter's nominal state at
    t = 0 (17: p, v, quaternion w x y z, b_a, b_g, b_psi; or 16 without b_psi), e.g.
    ``NavigationFilter.initial_estimate`` or the loop's ``navigation()["initial_state"]``;
    ``psi0`` starts the unwrapped heading.

    Returns a dict: 'steps' (every step with a delivery, or ``output_steps``), 't', 'pose'
    (n x 6), 'body_velocity' (n x 6), 'std' (n x 16), 'filter_time' (n), 'innovations' and
    'rejected' per aiding sensor, 'status' ('ok' or 'navigation_failed'), 'failure' (the
    filter's message, '' if none), 'failure_time' (the step's time, or None) and 'filter' (the
    :class:`auvfunnel.NavigationFilter` at the end: its state, covariance, ...). On a failure
    the rows stop at the last step before it.
    """
    names = _core.sensor_names()
    unknown = set(samples) - set(names)
    if unknown:
        raise ValueError(f"samples: unknown sensor(s) {sorted(unknown)} (known: {list(names)})")
    if "imu" not in samples:
        raise ValueError("samples: the filter propagates on the IMU: 'imu' samples are needed")
    events = []
    last = 0
    for rank, name in enumerate(names):
        if name not in samples:
            continue
        t, arrival, values, valid = samples[name]
        t = np.asarray(t, dtype=float)
        arrival = np.asarray(arrival, dtype=float)
        values = np.asarray(values, dtype=float).reshape(len(t), -1)
        valid = np.asarray(valid, dtype=bool)
        if not (len(arrival) == len(values) == len(valid) == len(t)):
            raise ValueError(f"samples[{name!r}]: t, arrival, values and valid differ in length")
        steps = np.rint(arrival / dt).astype(np.int64)
        if len(steps) and np.any(np.diff(steps) < 0):
            raise ValueError(f"samples[{name!r}]: arrival times must not decrease")
        for i in range(len(t)):
            events.append((int(steps[i]), rank, i, name, float(t[i]), values[i], bool(valid[i])))
        if len(steps):
            last = max(last, int(steps[-1]))
    events.sort(key=lambda e: (e[0], e[1], e[2]))
    duration = (last + 2) * dt
    nav = _core.NavigationFilter(
        sensors,
        dt,
        duration,
        parameters if parameters is not None else _core.NavigationFilterParameters(),
    )
    nav.start(np.asarray(initial_state, dtype=float), float(psi0))
    wanted = None if output_steps is None else np.asarray(output_steps, dtype=np.int64)
    if wanted is not None and np.any(np.diff(wanted) < 0):
        raise ValueError("output_steps must be sorted")
    rows: dict[str, list] = {"steps": [], "pose": [], "body_velocity": [], "std": [], "time": []}
    status, failure_time = "ok", None

    def report(step):
        rows["steps"].append(step)
        rows["pose"].append(nav.pose)
        rows["body_velocity"].append(nav.body_velocity)
        rows["std"].append(nav.standard_deviation)
        rows["time"].append(nav.time)

    e, w = 0, 0
    while e < len(events):
        step = events[e][0]
        if wanted is not None:  # the outputs of the steps before this one's deliveries
            while w < len(wanted) and wanted[w] < step:
                report(int(wanted[w]))
                w += 1
        ok = True
        while e < len(events) and events[e][0] == step:
            _, _, _, name, t, value, valid = events[e]
            e += 1
            if not nav.deliver(name, t, value, valid):
                ok = False
                break
        if not ok:
            status, failure_time = "navigation_failed", step * dt
            break
        nav.end_step()
        if wanted is None:
            report(step)
        elif w < len(wanted) and wanted[w] == step:
            report(step)
            w += 1
    if status == "ok" and wanted is not None:
        while w < len(wanted):
            report(int(wanted[w]))
            w += 1
    result: dict[str, Any] = {
        "steps": np.asarray(rows["steps"], dtype=np.int64),
        "pose": np.asarray(rows["pose"], dtype=float).reshape(-1, 6),
        "body_velocity": np.asarray(rows["body_velocity"], dtype=float).reshape(-1, 6),
        "std": np.asarray(rows["std"], dtype=float).reshape(-1, _core._navigation_error_size()),
        "filter_time": np.asarray(rows["time"], dtype=float),
    }
    result["t"] = result["steps"] * dt
    result["innovations"] = {n: nav.innovations(n) for n in names[1:]}
    result["rejected"] = {n: nav.rejected(n) for n in names[1:]}
    result["status"], result["failure"], result["failure_time"] = status, nav.failure, failure_time
    result["filter"] = nav
    return result
