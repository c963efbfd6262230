"""Running a scenario: :func:`simulate` and the :class:`Result` it returns."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _core
from .controllers import ControllerLike, fresh_controller

__all__ = [
    "Result",
    "simulate",
    "simulate_batch",
    "load",
    "SIGNALS",
    "THRUSTER_SIGNALS",
    "RESULT_FORMAT_VERSION",
]

RESULT_FORMAT_VERSION = 1
"""Version of the result file format written by :meth:`Result.save`."""
AXES = ("x", "y", "z", "phi", "theta", "psi")

SIGNALS = _core.signal_names()  # the recorder's channels: one list, kept in C++
"""Recorded signals (SPEC 5); rows are samples, columns axes."""
THRUSTER_SIGNALS = ("thruster_demand", "thruster_command", "thruster_force")
"""The per-thruster tables recorded for a thruster-driven vehicle (samples x thrusters)."""


@dataclass
class Result:
    """The outcome of one closed-loop run.

    ``status`` says how it ended (:class:`StatusInfo`: finished, funnel breach, diverged,
    singular attitude, with time, axis and message); every array holds what was recorded up to
    that point. Signals are sampled every ``scenario.record_every`` steps at the start of a step
    (SPEC 3); the weights ``W``, ``V`` every ``scenario.weights.every`` steps at ``t_weights``.
    ``min_margin`` is the minimum normalised funnel margin per axis over *every* step (SPEC 6).
    ``mode`` is ``"continuous"`` (the built-in law evaluated at every RK4 stage, SPEC 3) or
    ``"digital"`` (the controller sampled every ``control_period`` s, tau held in between).
    """

    controller: str
    """Name of the controller that ran (``nfrlc``, ``ppc_mnn``, ``nppofc``, ``pd``)."""
    status: _core.StatusInfo
    """How the run ended: status, time, axis, value and message."""
    scenario: _core.Scenario
    """A copy of the scenario that ran."""
    t: np.ndarray
    """Sample times (n,) [s]."""
    q: np.ndarray
    """Pose q = (x, y, z, φ, θ, ψ) (n, 6) [m, rad]."""
    q_desired: np.ndarray
    """Desired pose q_d (n, 6) [m, rad]."""
    e: np.ndarray
    """Tracking error e = q − q_d (n, 6) [m, rad]."""
    eta_lower: np.ndarray
    """Lower funnel bound η_l (n, 6) [m, rad]."""
    eta_upper: np.ndarray
    """Upper funnel bound η_u (n, 6) [m, rad]."""
    epsilon: np.ndarray
    """Transformed error ε of Eq. (8)-(12) (n, 6) [-]."""
    nu: np.ndarray
    """True body velocity ν (n, 6) [m/s, rad/s]."""
    nu_hat: np.ndarray
    """Velocity estimate ν̂ of the observer (n, 6) [m/s, rad/s]."""
    observer_error: np.ndarray
    """HGO estimation error ℓ2/k_o − ε̇ (n, 6) [1/s]."""
    filtered_error_hat: np.ndarray
    """Filtered error estimate ε̂_f (n, 6) [-]."""
    tau: np.ndarray
    """Commanded τ (n, 6) [N, N m]."""
    tau_applied: np.ndarray
    """Applied (saturated) τ_s (n, 6) [N, N m]."""
    p_hat: np.ndarray
    """Estimate p̂ of Eq. (35) (n, 6)."""
    W_norm: np.ndarray
    """‖Ŵ‖_F (n,)."""
    V_norm: np.ndarray
    """‖V̂‖_F (n,)."""
    F_norm: np.ndarray
    """‖F̂‖_F (n,)."""
    reinforcement: np.ndarray
    """Reinforcement signal Ŝ_x of Eq. (29) (n, 6)."""
    rho: np.ndarray
    """ϱ1..ϱ4 of the control law (30) (n, 4)."""
    disturbance: np.ndarray
    """Disturbance δ(t) acting on the plant (n, 6) [N, N m]."""
    critic_firing: np.ndarray
    """The critic's normalised firing strengths σ_f = [σ̲_f; σ̄_f] of Eq. (25)-(26) (n, 12)."""
    critic_output: np.ndarray
    """The critic's output 0.5 F̂ᵀσ_f of Eq. (26) (n, 6)."""
    critic_input_sum: np.ndarray
    """Σ_i x̂_i over the critic's inputs (n,): with one mean per rule for every input it alone
    sets σ_f (the rule whose mean is nearest to the inputs' average wins)."""
    t_weights: np.ndarray
    """Times of the weight samples (m,) [s]."""
    W: np.ndarray
    """Recorded entries of vec(Ŵ) (column-major) (m, k), every ``scenario.weights.every`` steps."""
    V: np.ndarray
    """Recorded entries of vec(V̂) (column-major) (m, k)."""
    min_margin: np.ndarray
    """Minimum normalised funnel margin per axis over every step (6,) [-]."""
    first_breach_time: float
    """Time of the first funnel breach (-1: none) [s]."""
    wall_time: float
    """Wall time of the C++ loop [s]."""
    mode: str = "continuous"
    """``"continuous"`` (the law at every RK4 stage, SPEC 3) or ``"digital"`` (sampled)."""
    control_period: float = 0.0
    """T_c of the digital loop (0 when continuous) [s]."""
    thruster_demand: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    """Allocated force of each thruster (n, thrusters) [N]; (n, 0)-like empty without
    thrusters."""
    thruster_command: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    """Command sent to each thruster (n, thrusters): normalised u where it has a force curve,
    else N."""
    thruster_force: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    """Force each thruster delivers, after dead band, force curve and dynamics (n, thrusters)
    [N]; ``tau_applied`` is B times it."""
    extra: dict[str, Any] = field(default_factory=dict)
    """Free-form extra data a caller attaches (not saved by :meth:`save`)."""

    @property
    def has_thrusters(self) -> bool:
        """True when the vehicle is driven by thrusters (the thruster arrays are filled)."""
        return self.thruster_force.ndim == 2 and self.thruster_force.shape[1] > 0

    @property
    def finished(self) -> bool:
        """True when the run reached its duration."""
        return self.status.status == _core.Status.finished

    @property
    def status_name(self) -> str:
        """The status as a string ('finished', 'funnel_breach', ...)."""
        return self.status.status.name

    @classmethod
    def from_loop(cls, loop: _core.ClosedLoop) -> Result:
        """Collect the recorded arrays of a :class:`ClosedLoop` (views of its recorder, which
        they keep alive: recorded rows never change, and a long run is not copied again)."""
        signals = loop.signals(copy=False)
        weights = loop.weights(copy=False)
        return cls(
            controller=loop.controller_name,
            status=loop.status,
            scenario=loop.scenario,
            **{name: signals[name] for name in SIGNALS},
            t_weights=weights["t"],
            W=weights["W"],
            V=weights["V"],
            min_margin=np.array(loop.min_margin),
            first_breach_time=float(loop.first_breach_time),
            wall_time=float(loop.wall_time),
            mode="digital" if loop.digital else "continuous",
            control_period=float(loop.control_period),
            **{name: signals[name] for name in THRUSTER_SIGNALS if name in signals},
        )

    def to_dataframe(self):
        """The recorded signals as a pandas DataFrame indexed by time (columns like ``e_x``)."""
        import pandas as pd

        columns: dict[str, np.ndarray] = {}
        for name in SIGNALS[1:]:
            values = getattr(self, name)
            if values.ndim == 1:
                columns[name] = values
            else:
                labels = (
                    AXES if values.shape[1] == 6 else [str(i + 1) for i in range(values.shape[1])]
                )
                for k, label in enumerate(labels):
                    columns[f"{name}_{label}"] = values[:, k]
        frame = pd.DataFrame(columns, index=pd.Index(self.t, name="t"))
        frame.attrs["controller"] = self.controller
        frame.attrs["status"] = self.status_name
        return frame

    def save(self, path) -> None:
        """Write the result to a ``.npz`` file atomically (temp file + rename), with a format
        version, the scenario and the status; :func:`load` reads it back."""
        import io
        import json

        from .scenarios import _atomic_write_bytes, scenario_to_dict

        meta = {
            "format_version": RESULT_FORMAT_VERSION,
            "controller": self.controller,
            "status": {
                "status": self.status_name,
                "time": self.status.time,
                "axis": self.status.axis,
                "value": self.status.value,
                "message": self.status.message,
            },
            "first_breach_time": self.first_breach_time,
            "wall_time": self.wall_time,
            "mode": self.mode,
            "control_period": self.control_period,
            "scenario": scenario_to_dict(self.scenario),
        }
        arrays = {name: getattr(self, name) for name in SIGNALS}
        if self.has_thrusters:
            arrays.update({name: getattr(self, name) for name in THRUSTER_SIGNALS})
        arrays.update(t_weights=self.t_weights, W=self.W, V=self.V, min_margin=self.min_margin)
        buffer = io.BytesIO()
        np.savez_compressed(buffer, meta=np.array(json.dumps(meta)), **arrays)
        _atomic_write_bytes(path, buffer.getvalue())

    def __repr__(self) -> str:
        return (
            f"Result(controller={self.controller!r}, status={self.status_name!r}, "
            f"t=[{self.t[0] if len(self.t) else 0:g}, {self.t[-1] if len(self.t) else 0:g}] s, "
            f"samples={len(self.t)})"
        )


def _want_progress(progress: bool | None) -> bool:
    if progress is not None:
        return bool(progress)
    import sys

    return bool(getattr(sys.stderr, "isatty", lambda: False)())


def simulate(
    scenario: _core.Scenario, controller: ControllerLike = "nfrlc", progress: bool | None = False
) -> Result:
    """Run ``scenario`` in closed loop with ``controller`` and return its :class:`Result`.

    ``controller``: a built-in name (``"nfrlc"``, ``"ppc_mnn"``, ``"nppofc"``, ``"pd"``), a
    :class:`ControllerKind`, a :class:`~auvfunnel.Controller` object (used as given: its states
    after the run are the run's) or a factory of one. The C++ core runs the whole RK4 loop with
    the GIL released (a Python controller takes it back once per control period). Invalid scenarios raise
    ``ValueError`` naming the field; expected outcomes (funnel breach, divergence, singular
    attitude) are reported in ``result.status``, never as NaN. ``progress=True`` (or ``None``:
    only on a terminal) shows a tqdm bar for runs longer than a second.
    """
    if not isinstance(scenario, _core.Scenario):
        raise TypeError(f"scenario: expected an auvfunnel.Scenario, got {type(scenario).__name__}")
    if not isinstance(controller, _core.Controller):
        controller = fresh_controller(controller)
    loop = _core.ClosedLoop(scenario, controller)
    if not _want_progress(progress):
        loop.run()
        return Result.from_loop(loop)
    import time

    from tqdm.auto import tqdm

    chunk = 2000
    started = time.perf_counter()
    bar = None
    while loop.run(chunk) == _core.Status.running:
        if bar is None and time.perf_counter() - started > 1.0:
            bar = tqdm(total=loop.total_steps, unit="step", desc=loop.controller_name)
            bar.update(loop.step_index)
        elif bar is not None:
            bar.update(loop.step_index - bar.n)
    if bar is not None:
        bar.update(loop.step_index - bar.n)
        bar.close()
    return Result.from_loop(loop)


def simulate_batch(
    scenarios,
    controller: ControllerLike | list = "nfrlc",
    threads: int | None = None,
    batch: bool = True,
) -> list[Result]:
    """Run every scenario in closed loop and return their :class:`Result` objects, in order.

    The runs that can (a built-in controller in the continuous mode, no thrusters) go several
    per core in the lanes of the vector units: :func:`auvfunnel.batch_lane_width` cases per
    batch (8 with AVX-512, else 4), grouped by :func:`auvfunnel.batch_compatible` (same
    controller kind and switches, ``dt``, duration, recording intervals, use of noise and current;
    every value may differ), the last batch of a group padded. Each result is bit for bit the
    one :func:`simulate` gives; a case that breaches or diverges stops there while the others of
    its batch go on. The others (digital loop, thrusters, user controllers) run one by one.

    ``controller``: one controller spec for all (as :func:`simulate`; an object is deep-copied
    per run) or a list with one per scenario. ``threads``: worker threads (None: one per CPU;
    1: the calling thread). ``batch=False`` runs every case alone (the reference). The GIL is
    released. ``Result.wall_time`` of a batched case is its share of its batch's time.
    """
    scenarios = list(scenarios)
    for i, scenario in enumerate(scenarios):
        if not isinstance(scenario, _core.Scenario):
            raise TypeError(
                f"scenarios[{i}]: expected an auvfunnel.Scenario, got {type(scenario).__name__}"
            )
    if isinstance(controller, (list, tuple)):
        if len(controller) != len(scenarios):
            raise ValueError(
                f"controller: a list needs one entry per scenario ({len(scenarios)}), "
                f"got {len(controller)}"
            )
        specs = list(controller)
    else:
        specs = [controller] * len(scenarios)
    if threads is not None and (not isinstance(threads, int) or threads < 1):
        raise ValueError(f"threads: must be a positive int or None, got {threads!r}")
    loops = []
    for i, (scenario, spec) in enumerate(zip(scenarios, specs)):
        try:
            loops.append(_core.ClosedLoop(scenario, fresh_controller(spec)))
        except ValueError as error:
            raise ValueError(f"scenarios[{i}]: {error}") from error
    settings = _core.BatchSettings()
    settings.threads = 0 if threads is None else threads
    settings.batch = bool(batch)
    _core.run_batch(loops, settings)
    return [Result.from_loop(loop) for loop in loops]


def load(path) -> Result:
    """Read a result written by :meth:`Result.save`; a truncated, corrupted or foreign file
    raises ``ValueError`` saying so."""
    import json

    from .scenarios import scenario_from_dict

    def broken(why: str) -> ValueError:
        return ValueError(f"{path}: not a readable auvfunnel result file ({why})")

    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            arrays = {name: np.array(data[name]) for name in data.files if name != "meta"}
    except FileNotFoundError:
        raise
    except Exception as error:  # a damaged archive fails in many ways (zlib, zipfile, numpy)
        raise broken(f"truncated or corrupted? {type(error).__name__}: {error}") from None
    if not isinstance(meta, dict):
        raise broken("its metadata is not a table")
    if meta.get("format_version") != RESULT_FORMAT_VERSION:
        raise ValueError(
            f"{path}: result format_version {meta.get('format_version')!r}, this auvfunnel "
            f"reads {RESULT_FORMAT_VERSION}"
        )
    try:
        info = meta["status"]
        status = _core.StatusInfo()
        status.status = _core.Status.__members__[info["status"]]
        status.time = float(info["time"])
        status.axis = int(info["axis"])
        status.value = float(info["value"])
        status.message = str(info["message"])
        controller = meta["controller"]
        if not isinstance(controller, str) or not controller:
            raise ValueError(f"controller: expected a name, got {controller!r}")
        mode = str(meta.get("mode", "continuous"))
        if mode not in ("continuous", "digital"):
            raise ValueError(f"mode: expected 'continuous' or 'digital', got {mode!r}")
        control_period = float(meta.get("control_period", 0.0))
        first_breach_time = float(meta["first_breach_time"])
        wall_time = float(meta["wall_time"])
        scenario = scenario_from_dict(meta["scenario"], partial=False)
    except (KeyError, TypeError, AttributeError, ValueError) as error:
        raise broken(f"bad metadata: {type(error).__name__}: {error}") from None
    missing = [n for n in (*SIGNALS, "t_weights", "W", "V", "min_margin") if n not in arrays]
    if missing:
        raise broken(f"it lacks the arrays {missing}")
    rows = len(arrays["t"])
    for name in SIGNALS:
        if arrays[name].dtype.kind != "f" or arrays[name].shape[:1] != (rows,):
            raise broken(
                f"array {name!r} has dtype {arrays[name].dtype} and shape {arrays[name].shape}"
            )
    return Result(
        controller=controller,
        status=status,
        scenario=scenario,
        first_breach_time=first_breach_time,
        wall_time=wall_time,
        mode=mode,
        control_period=control_period,
        **arrays,
    )
