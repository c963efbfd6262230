"""The controller interface and the digital loop (docs/guide/own-controller.md).

* user controllers (Python subclasses of ``auvfunnel.Controller``) close the loop, once per
  control period, with tau held in between;
* the digital loop against the independent NumPy sampled-data loop of ``auvfunnel.reference``
  (same plant, same zero-order hold and delay semantics);
* a Python controller written to equal the built-in PD gives its digital-mode numbers;
* the built-in laws in digital mode against the reference (one RK4 step of T_c per update);
* faults of a user controller end the run with ``controller_error`` and keep what was recorded;
* bad periods and delays are refused naming the field.
"""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

import auvfunnel as af
from auvfunnel import reference as ref
from auvfunnel.scenarios import reference_params


class FiniteDifferencePD(af.Controller):
    """A 10-line PD on a finite-difference rate (the benchmark's controller)."""

    def __init__(self, kp=100.0, kd=300.0):
        super().__init__()
        self.kp, self.kd = kp, kd

    def reset(self, scenario):
        self.previous = None

    def update(self, t, m):
        e = m.q - m.q_desired
        rate = np.zeros(6) if self.previous is None else (e - self.previous) / m.period
        self.previous = e
        return -self.kp * e - self.kd * rate


class ObserverPD(af.Controller):
    """The built-in PD written in Python: tau = J(q)^T(-K_P e - K_D l2/k_o), its HGO (21)-(22)
    fed with e and advanced by one RK4 step of T_c with e held (the built-in's digital mode)."""

    def reset(self, scenario):
        gains = scenario.gains
        self.kp, self.kd = np.array(gains.pd.pd_kp), np.array(gains.pd.pd_kd)
        self.k_o, self.lambda_1 = gains.observer.k_o, gains.observer.lambda_1
        self.l1 = None

    def derivative(self, l1, l2, e):
        return l2 / self.k_o, (-self.lambda_1 * l2 - l1 + e) / self.k_o

    def update(self, t, m):
        e = m.q - m.q_desired
        if self.l1 is None:
            self.l1, self.l2 = e.copy(), np.zeros(6)
        tau = af.kinematics_matrix(m.q).T @ (-self.kp * e - self.kd * self.l2 / self.k_o)
        h, (l1, l2) = m.period, (self.l1, self.l2)
        a1, b1 = self.derivative(l1, l2, e)
        a2, b2 = self.derivative(l1 + 0.5 * h * a1, l2 + 0.5 * h * b1, e)
        a3, b3 = self.derivative(l1 + 0.5 * h * a2, l2 + 0.5 * h * b2, e)
        a4, b4 = self.derivative(l1 + h * a3, l2 + h * b3, e)
        self.l1 = l1 + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        self.l2 = l2 + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        return tau


def digital(number=1, period=0.01, delay=0.0, duration=2.0, record_every=1):
    s = af.paper_scenario(number)
    s.control_period = period
    s.measurement_delay = delay
    s.duration = duration
    s.record_every = record_every
    return s


def relative(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(np.asarray(b))))


@pytest.mark.slow  # a long run of the NumPy reference: the full suite runs it, not the fast tier
@pytest.mark.parametrize("delay", [0.0, 0.01])
def test_python_pd_against_the_numpy_sampled_data_loop(delay):
    """T_c = 10 ms over 8 s (800 periods), with and without one period of delay: point by
    point <= 1e-9."""
    scenario = digital(period=0.01, delay=delay, duration=8.0)
    result = af.simulate(scenario, FiniteDifferencePD())
    oracle = ref.simulate_sampled(reference_params(scenario), FiniteDifferencePD(), 0.01, delay)
    assert result.finished and oracle["status"] == "finished"
    assert result.mode == "digital" and result.control_period == pytest.approx(0.01)
    np.testing.assert_array_equal(result.t, oracle["t"])
    for name in ("q", "nu", "tau", "tau_applied", "e"):
        assert relative(getattr(result, name), oracle[name]) <= 1e-9, name


def test_delay_shifts_what_the_controller_sees():
    """The pose the controller reads at t_k is the recorded pose of t_k - delay."""
    seen = []

    class Recorder(FiniteDifferencePD):
        def update(self, t, m):
            seen.append((t, m.q.copy(), m.nu))
            return super().update(t, m)

    scenario = digital(period=0.005, delay=0.003, duration=0.5)
    result = af.simulate(scenario, Recorder())
    assert len(seen) == 101
    for t, q, nu in seen:
        k = int(round(max(t - 0.003, 0.0) / scenario.dt))
        np.testing.assert_array_equal(q, result.q[k])
        assert nu is None  # output feedback by default
    scenario.measure_velocity = True
    seen.clear()
    result = af.simulate(scenario, Recorder())
    t, _, nu = seen[40]
    np.testing.assert_array_equal(nu, result.nu[int(round((t - 0.003) / scenario.dt))])


def test_tau_is_held_between_samples():
    result = af.simulate(digital(period=0.02, duration=1.0), FiniteDifferencePD())
    tau = result.tau[:1000].reshape(50, 20, 6)
    assert np.all(tau == tau[:, :1, :])  # constant over each period
    assert not np.all(tau[1:, 0] == tau[:-1, 0])  # and changing between periods


@pytest.mark.parametrize("number", [1, 2])
def test_python_pd_equals_the_builtin_pd_in_digital_mode(number):
    scenario = digital(number, period=0.01, duration=10.0)
    builtin = af.simulate(scenario, "pd")
    python = af.simulate(scenario, ObserverPD())
    assert builtin.finished and python.finished
    for name in ("q", "nu", "tau", "tau_applied"):
        assert relative(getattr(python, name), getattr(builtin, name)) <= 1e-12, name


@pytest.mark.parametrize("controller", ["nfrlc", "ppc_mnn", "nppofc", "pd"])
def test_builtin_laws_in_digital_mode_against_the_reference(controller):
    """One RK4 step of T_c of the law's ODE per update with the measurement held."""
    scenario = digital(2 if controller == "ppc_mnn" else 1, period=0.01, delay=0.02, duration=3.0)
    result = af.simulate(scenario, controller)
    oracle = ref.simulate_sampled(reference_params(scenario), controller, 0.01, 0.02)
    assert result.finished and oracle["status"] == "finished"
    for name in ("q", "nu", "tau", "tau_applied", "e"):
        assert relative(getattr(result, name), oracle[name]) <= 1e-9, (controller, name)


def test_continuous_mode_stays_the_default_and_differs_from_digital():
    scenario = af.paper_scenario(1)
    scenario.duration = 1.0
    continuous = af.simulate(scenario, "nfrlc")
    assert continuous.mode == "continuous" and continuous.control_period == 0.0
    scenario.control_period = scenario.dt
    sampled = af.simulate(scenario, "nfrlc")
    assert sampled.mode == "digital"
    # at T_c = h the two are close (same law, tau held over one step instead of per stage)
    assert relative(sampled.q, continuous.q) < 1e-3
    assert not np.array_equal(sampled.q, continuous.q)


def test_builtin_controller_objects_run_like_names():
    scenario = af.paper_scenario(1)
    scenario.duration = 1.0
    by_name = af.simulate(scenario, "nfrlc")
    by_object = af.simulate(scenario, af.NfrlcController())
    np.testing.assert_array_equal(by_name.q, by_object.q)
    assert by_object.controller == "nfrlc"
    clone = pickle.loads(pickle.dumps(af.PpcMnnController()))
    assert isinstance(clone, af.PpcMnnController) and clone.kind == af.ControllerKind.ppc_mnn
    assert isinstance(copy.deepcopy(af.PdController()), af.PdController)
    with pytest.raises(ValueError, match="PdController"):
        af.FunnelController(af.ControllerKind.pd)


def test_user_controller_funnel_is_monitored_not_enforced_unless_asked():
    scenario = digital(period=0.01, duration=5.0)

    class Lazy(af.Controller):  # pushes the vehicle out of its x funnel
        def update(self, t, m):
            return np.array([300.0, 0.0, 0.0, 0.0, 0.0, 0.0])

    monitored = af.simulate(scenario, Lazy())
    assert monitored.finished and monitored.first_breach_time >= 0.0
    assert monitored.min_margin.min() <= 0.0

    class Strict(Lazy):
        def enforces_funnel(self):
            return True

    strict = af.simulate(scenario, Strict())
    assert strict.status_name == "funnel_breach"
    assert strict.status.time == pytest.approx(monitored.first_breach_time)


class Faulty(af.Controller):
    def __init__(self, kind, at=0.5):
        super().__init__()
        self.kind, self.at = kind, at

    def update(self, t, m):
        if t < self.at:
            return np.zeros(6)
        if self.kind == "raise":
            raise RuntimeError("sensor cable cut")
        return {
            "nan": [np.nan] * 6,
            "inf": [0.0, np.inf, 0.0, 0.0, 0.0, 0.0],
            "shape": np.zeros(5),
            "type": "six numbers",
        }[self.kind]


@pytest.mark.parametrize(
    "kind, words",
    [
        ("raise", "RuntimeError: sensor cable cut"),
        ("nan", "non-finite tau"),
        ("inf", "non-finite tau"),
        ("shape", "shape (5,)"),
        ("type", "returned str"),
    ],
)
def test_controller_faults_end_the_run_with_a_status(kind, words):
    scenario = digital(period=0.01, duration=2.0)
    result = af.simulate(scenario, Faulty(kind))
    assert result.status_name == "controller_error"
    assert result.status.time == pytest.approx(0.5)
    assert words in result.status.message and "t = 0.5 s" in result.status.message
    # every sample before the fault is kept, none after, no NaN row
    assert len(result.t) == 500 and result.t[-1] == pytest.approx(0.499)
    assert np.isfinite(result.tau).all() and np.isfinite(result.q).all()


@pytest.mark.parametrize("field", ["control_period", "measurement_delay"])
@pytest.mark.parametrize(
    "value, words", [(-0.01, ">= 0"), (float("nan"), "finite"), (0.0105, "whole multiple of dt")]
)
def test_bad_period_and_delay_are_refused_naming_the_field(field, value, words):
    scenario = af.paper_scenario(1)
    setattr(scenario, field, value)
    with pytest.raises(ValueError, match=rf"^{field}: .*{words}"):
        scenario.validate()
    with pytest.raises(ValueError, match=field):
        af.simulate(scenario, FiniteDifferencePD())


def test_builtin_limits_of_the_digital_mode():
    scenario = af.paper_scenario(1)
    scenario.measurement_delay = 0.01  # no period: the continuous law cannot take a delay
    with pytest.raises(ValueError, match="^measurement_delay: needs control_period > 0"):
        af.simulate(scenario, "nfrlc")
    af.ClosedLoop(scenario, FiniteDifferencePD())  # a user controller can (sampled every dt)
    scenario.measurement_delay = 0.0
    scenario.gains.observer.k_o = 0.01  # fastest pole ~ 1000 rad/s
    scenario.dt = 1e-3
    scenario.control_period = 0.005  # 5 rad > 2.5 under one RK4 step of T_c
    with pytest.raises(ValueError, match=r"^control_period: .*need control_period <= 0\.0025"):
        af.ClosedLoop(scenario, "pd")
    scenario.control_period = 0.002
    af.ClosedLoop(scenario, "pd")  # just inside the bound


def test_sweep_and_compare_take_controller_objects_and_factories():
    scenario = digital(period=0.01, duration=1.0, record_every=10)
    comparison = af.compare(scenario, ["pd", FiniteDifferencePD(), ObserverPD])
    table, results = comparison.table, comparison.results
    assert list(table.index) == ["pd", "FiniteDifferencePD", "ObserverPD"]
    assert relative(results["ObserverPD"].q, results["pd"].q) <= 1e-12
    rows = af.sweep(
        scenario,
        controllers=[FiniteDifferencePD(), "pd"],
        samples=2,
        uncertainty=af.Uncertainty(),
        backend="threads",
    )
    assert sorted(rows["controller"].unique()) == ["FiniteDifferencePD", "pd"]
    assert (rows["status"] == "finished").all()
    with pytest.raises(ValueError, match="share a name"):
        af.compare(scenario, [FiniteDifferencePD(), FiniteDifferencePD(kp=50.0)])


class Unpicklable(FiniteDifferencePD):
    def __init__(self):
        super().__init__()
        self.hook = lambda x: x


def test_an_unpicklable_controller_is_refused_before_any_case_runs():
    scenario = digital(period=0.01, duration=1.0)
    with pytest.raises(TypeError, match="cannot be pickled for the 'processes' backend"):
        af.sweep(scenario, controllers=[Unpicklable()], backend="processes")


def test_user_controllers_pickle_and_copy_with_their_state():
    pd = FiniteDifferencePD(kp=42.0)
    assert pickle.loads(pickle.dumps(pd)).kp == 42.0
    clone = copy.deepcopy(pd)
    assert clone.kp == 42.0 and clone is not pd and clone.name() == "FiniteDifferencePD"
    result = af.simulate(digital(duration=0.5), clone)
    assert result.finished


def test_result_of_a_user_controller_saves_and_loads(tmp_path):
    result = af.simulate(digital(duration=0.5), FiniteDifferencePD())
    path = tmp_path / "r.npz"
    result.save(path)
    back = af.load(path)
    assert back.controller == "FiniteDifferencePD" and back.mode == "digital"
    assert back.control_period == pytest.approx(0.01)
    np.testing.assert_array_equal(back.q, result.q)


@pytest.mark.slow  # a subprocess of the CLI; the full suite runs it
def test_cli_runs_a_user_controller_class_at_a_control_rate(tmp_path):
    import os
    import subprocess
    import sys

    (tmp_path / "my_controllers.py").write_text(
        "import numpy as np\n"
        "import auvfunnel as af\n\n"
        "class Gentle(af.Controller):\n"
        "    def update(self, t, m):\n"
        "        return -50.0 * (m.q - m.q_desired)\n"
    )
    env = dict(os.environ, PYTHONPATH=str(tmp_path), MPLBACKEND="Agg")
    out = tmp_path / "out"

    def cli(*args):
        return subprocess.run(
            [sys.executable, "-m", "auvfunnel", "run", "paper1", *args, "--out", str(out)],
            capture_output=True,
            text=True,
            env=env,
            timeout=300,
        )

    done = cli(
        "--controller",
        "my_controllers:Gentle",
        "--control-period",
        "0.02",
        "--delay",
        "0.02",
        "--duration",
        "1",
    )
    assert done.returncode == 0, done.stdout + done.stderr
    result = af.load(out / "result.npz")
    assert result.controller == "Gentle" and result.mode == "digital"
    assert result.scenario.measurement_delay == pytest.approx(0.02)
    assert result.control_period == pytest.approx(0.02)
    bad = cli("--controller", "nfrlc", "--control-period", "0.0015")
    assert bad.returncode == 1 and "control_period" in bad.stderr


def test_a_picklable_controller_runs_on_the_processes_backend_like_on_threads():
    scenario = digital(period=0.01, duration=1.0, record_every=10)
    kwargs = dict(
        controllers=[FiniteDifferencePD(kp=80.0)], samples=2, uncertainty=af.Uncertainty()
    )
    threads = af.sweep(scenario, backend="threads", **kwargs)
    processes = af.sweep(scenario, backend="processes", workers=2, **kwargs)
    columns = ["controller", "status", "min_margin", "rms_error", "control_energy"]
    assert threads[columns].equals(processes[columns])
