"""The FMI 2.0 units (auvfunnel.fmi, docs/fmi.md), judged by importers the project did not write:
fmpy (validation, simulation, its FMU2Slave) and libcosimpy (DNV's libcosim). The references are
the library's own digital runs (docs/digital.md) at the same control period."""

from __future__ import annotations

import ctypes
import shutil
import subprocess
import tempfile
import zipfile

import numpy as np
import pytest

import auvfunnel as af

fmpy = pytest.importorskip("fmpy")
pytest.importorskip("libcosimpy")
from fmpy import read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from auvfunnel import fmi  # noqa: E402

try:
    fmi.fmu_binary()
except FileNotFoundError as error:  # built without fmpy's headers
    pytest.skip(str(error), allow_module_level=True)

STEP = 0.01  # the communication step of every run [s]
DURATION = 100.0

FMI2_FUNCTIONS = """GetTypesPlatform GetVersion SetDebugLogging Instantiate FreeInstance
SetupExperiment EnterInitializationMode ExitInitializationMode Terminate Reset GetReal GetInteger
GetBoolean GetString SetReal SetInteger SetBoolean SetString GetFMUstate SetFMUstate FreeFMUstate
SerializedFMUstateSize SerializeFMUstate DeSerializeFMUstate GetDirectionalDerivative
EnterEventMode NewDiscreteStates EnterContinuousTimeMode CompletedIntegratorStep SetTime
SetContinuousStates GetDerivatives GetEventIndicators GetContinuousStates
GetNominalsOfContinuousStates SetRealInputDerivatives GetRealOutputDerivatives DoStep CancelStep
GetStatus GetRealStatus GetIntegerStatus GetBooleanStatus GetStringStatus""".split()


def rel(a, b) -> float:
    """Largest relative deviation of a from b over the run (per sample, norm-wise)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, (a.shape, b.shape)
    scale = np.maximum(np.linalg.norm(b, axis=-1), 1e-300)
    return float(np.max(np.linalg.norm(a - b, axis=-1) / scale))


def bluerov2(control_period: float) -> af.Scenario:
    s = af.vehicle_scenario("bluerov2_heavy")
    s.duration = DURATION
    s.control_period = control_period
    s.record_every = 10  # every 10 ms, the communication points
    return s


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    """The BlueROV2 plant (inputs tau), its NFRLC loop at T_c = 5 ms and 10 ms, and its PD as
    a controller FMU (T_c = 10 ms)."""
    d = tmp_path_factory.mktemp("fmu")
    return {
        "plant": fmi.export_fmu("bluerov2_heavy", "plant", d / "plant.fmu", step=STEP),
        "loop": fmi.export_fmu("bluerov2_heavy", "loop", d / "loop.fmu", step=0.005),
        "loop10": fmi.export_fmu("bluerov2_heavy", "loop", d / "loop10.fmu", step=STEP),
        "pd": fmi.export_fmu(
            "bluerov2_heavy", "controller", d / "pd.fmu", controller="pd", step=STEP
        ),
    }


def refs(path, prefix: str, n: int = 6) -> list[int]:
    by_name = {v.name: v.valueReference for v in read_model_description(str(path)).modelVariables}
    return [by_name[f"{prefix}[{i}]"] for i in range(1, n + 1)]


class Slave:
    """An fmpy FMU2Slave with the unit's log messages collected."""

    def __init__(self, path, tmp_path, stop=DURATION, parameters=None, initialize=True, start=0.0):
        from fmpy import extract

        self.md = read_model_description(str(path))
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=extract(str(path), unzipdir=tempfile.mkdtemp(dir=tmp_path)),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName="test",
            fmiCallLogger=None,
        )
        self.messages: list[str] = []
        self.fmu.instantiate(callbacks=self._callbacks())
        self.fmu.setupExperiment(startTime=start, stopTime=stop)
        self.fmu.enterInitializationMode()
        if parameters:
            self.fmu.setReal(list(parameters), list(parameters.values()))
        if initialize:
            self.fmu.exitInitializationMode()

    def _callbacks(self):
        from fmpy.fmi2 import (
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )

        libc = ctypes.CDLL(None)
        libc.calloc.restype = ctypes.c_void_p
        libc.free.argtypes = [ctypes.c_void_p]
        callbacks = fmi2CallbackFunctions()
        # the unit passes its message as the format itself (no printf arguments)
        callbacks.logger = fmi2CallbackLoggerTYPE(
            lambda env, name, status, category, message: self.messages.append(message.decode())
        )
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(libc.calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(libc.free)
        self._keep = callbacks  # alive as long as the instance
        return callbacks

    @property
    def log(self) -> str:
        return "\n".join(self.messages)


# --------------------------------------------------------------------------------------------
# What the importers check


def test_fmpy_validate_finds_no_problem(fmus):
    # (fmpy's check of the structured names costs about 1 s per 100 variables: the plant and
    # the loop here; the controller FMU, checked the same way, reported no problem either)
    for path in (fmus["plant"], fmus["loop"]):
        assert validate_fmu(str(path)) == [], path.name
    for path in fmus.values():
        with zipfile.ZipFile(path) as archive:
            names = set(archive.namelist())
        assert {
            "modelDescription.xml",
            "binaries/linux64/auvfunnel_fmu.so",
            "resources/scenario.txt",
            "resources/variables.txt",
            "OspModelDescription.xml",
        } <= names
        assert path.with_name(path.stem + "_OspModelDescription.xml").is_file()


@pytest.mark.skipif(shutil.which("nm") is None, reason="needs nm (binutils)")
def test_nm_shows_every_fmi2_function_and_nothing_else():
    out = subprocess.run(
        ["nm", "-D", "--defined-only", str(fmi.fmu_binary())],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    exported = {line.split()[-1] for line in out.splitlines() if line.strip()}
    assert {f"fmi2{f}" for f in FMI2_FUNCTIONS} <= exported
    assert len(FMI2_FUNCTIONS) == 44
    assert {s for s in exported if not s.startswith("fmi2")} == set()


def test_model_description_is_complete(fmus):
    md = read_model_description(str(fmus["loop"]))
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert float(md.defaultExperiment.stepSize) == 0.005
    params = {v.name: v for v in md.modelVariables if v.causality == "parameter"}
    assert params["q0[1]"].unit == "m" and params["q0[4]"].unit == "rad"
    assert params["q0[1]"].variability == "fixed" and params["q0[1]"].initial == "exact"
    assert float(params["control_period"].start) == 0.005
    assert params["vehicle.inertia[1,1]"].start == "19.86"
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    assert [u.variable for u in md.outputs] == outputs
    assert {v.name for v in outputs} >= {"q[1]", "q_d[6]", "tau[3]", "margin[2]", "status"}


# --------------------------------------------------------------------------------------------
# The loop: the library's digital loop, through fmpy and libcosimpy


def library_loop(control_period: float):
    return af.simulate(bluerov2(control_period), controller="nfrlc")


def fmpy_loop(path, names):
    return simulate_fmu(
        str(path),
        stop_time=DURATION,
        step_size=STEP,
        output_interval=STEP,
        output=names,
        fmi_call_logger=None,
    )


def libcosim_run(paths, steps, connect=None, drive=None):
    """Runs the FMUs in libcosim (fixed step STEP) for ``steps`` steps; ``drive(k, observe,
    override)`` may set inputs before each step. Returns the observer."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_step_size(step_size=int(round(STEP * 1e9)))
    index = {
        name: execution.add_local_slave(CosimLocalSlave(fmu_path=str(p), instance_name=name))
        for name, p in paths.items()
    }
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    manipulator = CosimManipulator.create_override()
    execution.add_manipulator(manipulator)
    rows = []

    def observe(name, vrs):
        return np.array(observer.last_real_values(slave_index=index[name], variable_references=vrs))

    def override(name, vrs, values):
        manipulator.slave_real_values(index[name], vrs, [float(x) for x in values])

    for k in range(steps + 1):
        rows.append(drive(k, observe, override) if drive else None)
        if k < steps:
            assert execution.step(), f"libcosim step {k} failed"
    return rows


def test_loop_fmu_in_fmpy_and_libcosimpy_equals_the_library(fmus):
    """The NFRLC loop at T_c = 5 ms, 100 s at a 10 ms communication step (two control periods
    per step), in both importers: the library's digital run to <= 1e-9 (measured: 0)."""
    reference = library_loop(0.005)
    assert reference.status_name == "finished"
    q_names = [f"q[{i}]" for i in range(1, 7)]
    tau_names = [f"tau[{i}]" for i in range(1, 7)]
    result = fmpy_loop(fmus["loop"], q_names + tau_names + ["status"])
    assert len(result) == len(reference.t) == 10001
    np.testing.assert_allclose(result["time"], reference.t, rtol=0, atol=1e-9)
    q = np.column_stack([result[n] for n in q_names])
    tau = np.column_stack([result[n] for n in tau_names])
    assert rel(q, reference.q) <= 1e-9
    # tau at t_k is the command held over the last control period (the library records each
    # command at its period's start, here the second 5 ms period of every step)
    assert np.all(np.isfinite(tau)) and np.abs(tau).max() > 0
    assert result["status"][-1] == 1  # finished

    q_vr = refs(fmus["loop"], "q")
    rows = libcosim_run(
        {"loop": fmus["loop"]}, 10000, drive=lambda k, observe, override: observe("loop", q_vr)
    )
    assert rel(np.array(rows[1:]), reference.q[1:]) <= 1e-9


def test_loop_fmu_reports_the_breach_as_discard(fmus):
    """At T_c = 10 ms the NFRLC loses its funnel on the BlueROV2 (docs/digital.md): the unit
    returns fmi2Discard at the library's breach time with the library's message, and the
    trajectory up to it is the library's."""
    reference = library_loop(STEP)
    assert reference.status_name == "funnel_breach"
    messages = []
    result = simulate_fmu(
        str(fmus["loop10"]),
        stop_time=DURATION,
        step_size=STEP,
        output_interval=STEP,
        output=[f"{p}[{i}]" for p in ("q", "tau") for i in range(1, 7)],
        logger=lambda *args: messages.append(args[-1].decode() if args[-1] else ""),
    )
    assert any("funnel breach" in m for m in messages), messages
    n = len(reference.t)
    q = np.column_stack([result[f"q[{i}]"] for i in range(1, 7)])
    tau = np.column_stack([result[f"tau[{i}]"] for i in range(1, 7)])
    assert result["time"][-1] == pytest.approx(reference.status.time, abs=1e-12)
    # the rows up to the breach are the library's: the pose, and tau at t_k + T_c the command
    # the library recorded at t_k (held over [t_k, t_k+1))
    assert rel(q[: n - 1], reference.q[: n - 1]) <= 1e-9
    assert rel(tau[1 : n - 1], reference.tau[: n - 2]) <= 1e-9


# --------------------------------------------------------------------------------------------
# The plant: closed in Python around the unit with a PD law, against the library running the
# same law as a user controller at the same control period


class PosePD(af.Controller):
    """A PD on the measured pose and body velocity towards the helix."""

    def __init__(self, trajectory, kp, kd):
        super().__init__()
        self.trajectory, self.kp, self.kd = trajectory, np.asarray(kp), np.asarray(kd)

    def law(self, t, q, nu):
        q_d = np.asarray(self.trajectory.evaluate(t).pose)
        return self.kp * (q_d - q) - self.kd * nu

    def update(self, t, m):
        return self.law(t, np.asarray(m.q), np.asarray(m.nu))


def pose_pd(scenario):
    return PosePD(scenario.trajectory, scenario.gains.pd.pd_kp, scenario.gains.pd.pd_kd)


def test_plant_fmu_in_fmpy_and_libcosimpy_equals_the_library(fmus, tmp_path):
    s = bluerov2(STEP)
    s.measure_velocity = True
    law = pose_pd(s)
    reference = af.simulate(s, controller=law)
    assert reference.status_name == "finished"
    times = reference.t

    # fmpy's FMU2Slave, the loop closed here
    slave = Slave(fmus["plant"], tmp_path)
    fmu = slave.fmu
    q_vr, nu_vr, tau_vr = (refs(fmus["plant"], p) for p in ("q", "nu", "tau"))
    q = np.empty((len(times), 6))
    nu = np.empty((len(times), 6))
    for k, t in enumerate(times):
        q[k], nu[k] = fmu.getReal(q_vr), fmu.getReal(nu_vr)
        if k + 1 < len(times):
            fmu.setReal(tau_vr, list(law.law(t, q[k], nu[k])))
            fmu.doStep(t, STEP)
    fmu.terminate()
    fmu.freeInstance()
    assert rel(q, reference.q) <= 1e-9
    assert rel(nu[1:], reference.nu[1:]) <= 1e-9

    # libcosim: the same law through its observer and override manipulator
    def drive(k, observe, override):
        # libcosim initialises the units at its first step: its observer shows their start
        # values (the scenario's q0, nu0: the plant's initial outputs) only after it
        both = observe("plant", q_vr + nu_vr)  # (one call: libcosimpy's cost is per call)
        qk, nuk = both[:6], both[6:]
        if k == 0:
            qk, nuk = np.array(s.q0), np.array(s.nu0)
        override("plant", tau_vr, law.law(k * STEP, qk, nuk))
        return qk

    rows = libcosim_run({"plant": fmus["plant"]}, len(times) - 1, drive=drive)
    assert rel(np.array(rows), reference.q) <= 1e-9


def test_plant_step_of_several_periods_holds_the_input(fmus, tmp_path):
    """A 30 ms step of the plant (control period 10 ms) is three periods under the same tau."""
    q_vr, tau_vr = refs(fmus["plant"], "q"), refs(fmus["plant"], "tau")
    tau = [20.0, -10.0, 30.0, 1.0, -0.5, 0.8]
    one = Slave(fmus["plant"], tmp_path).fmu
    one.setReal(tau_vr, tau)
    one.doStep(0.0, 3 * STEP)
    three = Slave(fmus["plant"], tmp_path).fmu
    three.setReal(tau_vr, tau)
    for k in range(3):
        three.doStep(k * STEP, STEP)
    assert one.getReal(q_vr) == three.getReal(q_vr)
    assert one.getReal(q_vr) != Slave(fmus["plant"], tmp_path).fmu.getReal(q_vr)


# --------------------------------------------------------------------------------------------
# Rollback


def test_rollback_replays_identical_outputs(fmus, tmp_path):
    slave = Slave(fmus["loop"], tmp_path)
    fmu = slave.fmu
    vrs = refs(fmus["loop"], "q") + refs(fmus["loop"], "tau")
    t = 0.0
    for _ in range(50):
        fmu.doStep(t, STEP)
        t += STEP
    state = fmu.getFMUstate()
    first = []
    for k in range(20):
        fmu.doStep(t + k * STEP, STEP)
        first.append(fmu.getReal(vrs))
    fmu.setFMUstate(state)
    second = []
    for k in range(20):
        fmu.doStep(t + k * STEP, STEP)
        second.append(fmu.getReal(vrs))
    fmu.freeFMUstate(state)
    assert np.array_equal(first, second)
    fmu.terminate()
    fmu.freeInstance()


def _plant_steps(fmu, vrs_tau, vrs_out, t0, steps):
    """Steps of the plant FMU with a tau input that changes every step; the outputs after each."""
    out = []
    for k in range(steps):
        fmu.setReal(vrs_tau, [5.0 * np.sin(0.3 * (t0 + k * STEP) + i) for i in range(6)])
        fmu.doStep(t0 + k * STEP, STEP)
        out.append(fmu.getReal(vrs_out))
    return out


def _loop_steps(fmu, vrs_out, t0, steps):
    out = []
    for k in range(steps):
        fmu.doStep(t0 + k * STEP, STEP)
        out.append(fmu.getReal(vrs_out))
    return out


@pytest.mark.parametrize("kind", ["plant", "loop10"])
def test_a_serialized_state_is_set_in_another_instance(fmus, tmp_path, kind):
    """canSerializeFMUstate: a state taken after 50 steps, serialized to bytes and deserialized
    in a fresh instance of the same unit, continues exactly as the first instance does (the
    plant with an input that changes every step: the inputs travel with the state)."""
    path = fmus[kind]
    tau = refs(path, "tau")
    out = refs(path, "q") + refs(path, "nu" if kind == "plant" else "tau")

    def steps(fmu, t0, n):
        if kind == "plant":
            return _plant_steps(fmu, tau, out, t0, n)
        return _loop_steps(fmu, out, t0, n)

    first = Slave(path, tmp_path).fmu
    steps(first, 0.0, 50)
    t = 50 * STEP
    state = first.getFMUstate()
    data = first.serializeFMUstate(state)
    first.freeFMUstate(state)
    expected = steps(first, t, 20)
    second = Slave(path, tmp_path).fmu
    restored = second.deSerializeFMUstate(data)
    second.setFMUstate(restored)
    second.freeFMUstate(restored)
    assert np.array_equal(steps(second, t, 20), expected)
    for fmu in (first, second):
        fmu.terminate()
        fmu.freeInstance()


def test_bytes_that_are_not_a_state_of_the_unit_are_refused(fmus, tmp_path):
    loop = Slave(fmus["loop10"], tmp_path)
    _loop_steps(loop.fmu, [], 0.0, 3)
    state = loop.fmu.getFMUstate()
    data = loop.fmu.serializeFMUstate(state)
    plant = Slave(fmus["plant"], tmp_path)
    with pytest.raises(FMICallException):
        plant.fmu.deSerializeFMUstate(data)  # another unit's state
    assert "the state is of the unit" in plant.log
    with pytest.raises(FMICallException):
        loop.fmu.deSerializeFMUstate(data[:-5])
    assert "the state is truncated" in loop.log
    with pytest.raises(FMICallException):
        loop.fmu.deSerializeFMUstate(b"x" * 40)
    assert "not a serialized state of this unit" in loop.log


@pytest.mark.parametrize("kind", ["loop10", "pd"])
def test_an_experiment_that_starts_later_runs_the_scenario_from_its_start(fmus, tmp_path, kind):
    """startTime = 7.5 s: the scenario's t = 0 is the experiment's start, so every output equals
    that of the run started at 0, step for step (the loop exactly: its time is its own; the
    controller to rounding: its time is the importer's communication point minus 7.5 s), and
    the run lasts stopTime - startTime."""
    path = fmus[kind]
    inputs = refs(path, "q") if kind == "pd" else []
    out = refs(path, "tau") if kind == "pd" else refs(path, "q") + refs(path, "margin")
    runs = []
    for start in (0.0, 7.5):
        slave = Slave(path, tmp_path, start=start, stop=start + 2.0)
        fmu, rows = slave.fmu, []
        for k in range(200):
            if inputs:
                fmu.setReal(inputs, [0.1 * np.cos(0.05 * k + i) for i in range(6)])
            fmu.doStep(start + k * STEP, STEP)
            rows.append(fmu.getReal(out))
        if kind == "loop10":  # the run ends at stopTime: one step more is past its end
            with pytest.raises(FMICallException):
                fmu.doStep(start + 200 * STEP, STEP)
            assert "goes past the end of the run" in slave.log
        runs.append(np.array(rows))
        fmu.freeInstance()
    if kind == "loop10":
        assert np.array_equal(runs[0], runs[1])
    else:
        np.testing.assert_allclose(runs[1], runs[0], rtol=1e-12, atol=1e-12)


def test_loop_fmu_with_the_sensors_and_the_filter_equals_the_library(tmp_path):
    """The BlueROV2 with its sensor suite, the PD on the navigation filter's estimate: the loop
    FMU in fmpy gives the library's pose bit for bit, and its q_estimate and sensor outputs are
    the library's filter estimate and samples as of the last simulation step it has taken
    (t - h inside the run, t at its end)."""
    s = af.vehicle_scenario("bluerov2_heavy")
    s.duration = 10.0
    s.sensors = af.SensorSuite.bluerov2()
    s.environment.seabed_depth = 30.0
    s.navigation = af.Navigation.filter
    s.control_period = STEP
    path = fmi.export_fmu(s, "loop", tmp_path / "navigation.fmu", controller="pd", step=STEP)
    names = [v.name for v in read_model_description(str(path)).modelVariables]
    for name in ("q_estimate[6]", "min_margin_estimated[1]", "sensor_imu[6]", "sensor_usbl_time"):
        assert name in names
    outputs = ["q[1]", "q[6]", "q_estimate[1]", "q_estimate[5]", "min_margin_estimated[3]"]
    outputs += ["sensor_depth[1]", "sensor_depth_valid", "sensor_usbl[2]", "sensor_usbl_time"]
    r = simulate_fmu(str(path), stop_time=10.0, output_interval=STEP, output=outputs)
    s.record_every = 1
    lib = af.simulate(s, "pd")
    assert lib.status.status == af.Status.finished
    rows = np.arange(len(r)) * 10  # the FMU's samples in the library's steps
    assert np.array_equal(r["q[1]"], lib.q[rows, 0])
    assert np.array_equal(r["q[6]"], lib.q[rows, 5])
    before = np.maximum(rows - 1, 0)  # the last step taken
    before[-1] = rows[-1]  # the run's final sample at its end
    for i, name in ((0, "q_estimate[1]"), (4, "q_estimate[5]")):
        assert np.array_equal(r[name][1:], lib.q_estimate[before[1:], i])
    assert r["min_margin_estimated[3]"][-1] == lib.min_margin_estimated[2]
    for sensor, name, column in (("depth", "sensor_depth[1]", 0), ("usbl", "sensor_usbl[2]", 1)):
        samples = lib.sensor_samples(sensor)
        for k in range(1, len(r)):
            now = r["time"][k] - (s.dt if k < len(r) - 1 else 0.0)
            delivered = np.nonzero(samples.arrival <= now + 0.5 * s.dt)[0]
            expected = samples.values[delivered[-1], column] if len(delivered) else 0.0
            assert r[name][k] == expected, (sensor, k)
    usbl = lib.sensor_samples("usbl")
    assert set(r["sensor_usbl_time"][150:]) <= set(usbl.t)  # validity times of fixes
    assert r["sensor_depth_valid"][-1] == 1


def test_plant_fmu_outputs_the_sensor_samples(tmp_path):
    """The plant FMU with the BlueROV2 suite, driven at a constant tau: each sensor's outputs
    are its latest sample delivered by the unit's time (the externally driven loop samples at
    the end of each period, as for an agent), equal to the library's own external loop."""
    s = af.vehicle_scenario("bluerov2_heavy")
    s.duration = 2.0
    s.sensors = af.SensorSuite.bluerov2()
    s.environment.seabed_depth = 30.0
    s.control_period = STEP
    path = fmi.export_fmu(s, "plant", tmp_path / "plant_sensors.fmu", step=STEP)
    slave = Slave(path, tmp_path, stop=2.0)
    tau = refs(path, "tau")
    imu = refs(path, "sensor_imu")
    by_name = {v.name: v.valueReference for v in read_model_description(str(path)).modelVariables}
    dvl_valid = by_name["sensor_dvl_valid"]
    got, valid = [], []
    for k in range(100):
        slave.fmu.setReal(tau, [20.0, 0.0, 5.0, 0.0, 0.0, 1.0])
        slave.fmu.doStep(k * STEP, STEP)
        got.append(slave.fmu.getReal(imu))
        valid.append(slave.fmu.getInteger([dvl_valid])[0])
    loop = af.ClosedLoop(s, af.ExternalController())
    loop.start_external()
    expected = []
    for _ in range(100):
        loop.apply(np.array([20.0, 0.0, 5.0, 0.0, 0.0, 1.0]))  # one control period
        _, arrival, values, _ = loop.sensor_samples("imu")
        last = np.nonzero(arrival <= loop.time + 0.5 * s.dt)[0][-1]
        expected.append(values[last])
    assert np.array_equal(np.array(got), np.array(expected))
    assert set(valid) == {1}  # bottom lock at 30 m
    slave.fmu.freeInstance()


# --------------------------------------------------------------------------------------------
# Import: a controller FMU flying an auvfunnel vehicle


def test_fmu_controller_equals_the_builtin_digital_pd(fmus):
    s = bluerov2(STEP)
    reference = af.simulate(s, controller="pd")
    flown = af.simulate(s, controller=fmi.FmuController(fmus["pd"]))
    assert flown.status_name == reference.status_name == "finished"
    assert rel(flown.q, reference.q) <= 1e-12
    assert rel(flown.tau, reference.tau) <= 1e-12


def test_fmu_controller_refuses_wrong_variables_and_period(fmus):
    with pytest.raises(ValueError, match=r"q\[1\] is a Real output, expected a Real input"):
        fmi.FmuController(fmus["plant"])
    s = bluerov2(0.005)
    with pytest.raises(ValueError, match="control_period"):
        af.simulate(s, controller=fmi.FmuController(fmus["pd"]))


# --------------------------------------------------------------------------------------------
# Errors: fmi2Error / fmi2Discard with the library's message, never a crash


def error_message(function, *args):
    with pytest.raises(FMICallException) as caught:
        function(*args)
    return caught.value


def test_a_step_that_is_not_a_multiple_of_h_is_an_error(fmus, tmp_path):
    slave = Slave(fmus["loop"], tmp_path)
    error = error_message(slave.fmu.doStep, 0.0, 0.0015)
    assert error.status == 3  # fmi2Error
    assert "not a whole multiple of the scenario's h = dt = 0.001 s" in slave.log
    slave = Slave(fmus["plant"], tmp_path)
    error_message(slave.fmu.doStep, 0.0, 0.005)  # half the plant's control period
    assert "not a whole multiple of the unit's control_period 0.01" in slave.log


def test_a_non_finite_input_is_an_error(fmus, tmp_path):
    slave = Slave(fmus["plant"], tmp_path)
    error = error_message(slave.fmu.setReal, refs(fmus["plant"], "tau")[:1], [float("nan")])
    assert error.status == 3
    assert "the input tau[1] = nan is not finite" in slave.log


def test_a_singular_measurement_is_a_discard_of_the_controller(fmus, tmp_path):
    slave = Slave(fmus["pd"], tmp_path)
    q_vr = refs(fmus["pd"], "q")
    slave.fmu.setReal(q_vr, [0.0, 0.0, 0.0, 0.0, np.pi / 2, 0.0])
    error = error_message(slave.fmu.doStep, 0.0, STEP)
    assert error.status == 2  # fmi2Discard
    assert "attitude singularity" in slave.log


def test_export_refuses_what_cannot_run(tmp_path):
    with pytest.raises(ValueError, match="control_period"):
        fmi.export_fmu("bluerov2_heavy", "loop", tmp_path / "x.fmu", step=0.0015)
    with pytest.raises(ValueError, match="what"):
        fmi.export_fmu("bluerov2_heavy", "vehicle", tmp_path / "x.fmu")
    with pytest.raises(ValueError, match="thrusters"):
        fmi.export_fmu("paper1", "plant", tmp_path / "x.fmu", inputs="thrusters")


# --------------------------------------------------------------------------------------------
# A deliberate breakage: a value reference shifted in modelDescription.xml is seen


def test_a_shifted_value_reference_is_seen(fmus, tmp_path):
    broken = tmp_path / "broken.fmu"
    with zipfile.ZipFile(fmus["loop"]) as source, zipfile.ZipFile(broken, "w") as target:
        for item in source.namelist():
            data = source.read(item)
            if item == "modelDescription.xml":  # q[1] reads the output of q[2]
                data = data.replace(
                    b'name="q[1]" valueReference="0"', b'name="q[1]" valueReference="1"'
                )
            target.writestr(item, data)
    reference = library_loop(0.005)
    result = simulate_fmu(
        str(broken), stop_time=1.0, step_size=STEP, output_interval=STEP, output=["q[1]"]
    )
    assert rel(result["q[1]"][:, None], reference.q[: len(result), :1]) > 1e-3


def test_add_cli_adds_export_fmu(tmp_path, capsys):
    """``add_cli`` (wired into ``auvfunnel``'s parser by cli.py) parses and runs export-fmu."""
    import argparse

    parser = argparse.ArgumentParser(prog="auvfunnel")
    fmi.add_cli(parser.add_subparsers(dest="command", required=True))
    out = tmp_path / "bluerov2_nfrlc.fmu"
    args = parser.parse_args(
        ["export-fmu", "bluerov2_heavy", "--what", "loop", "--step", "0.005", "--out", str(out)]
    )
    assert args.func(args) == 0
    assert "wrote" in capsys.readouterr().out
    md = read_model_description(str(out))
    assert md.modelName == "bluerov2_nfrlc" and float(md.defaultExperiment.stepSize) == 0.005
    with pytest.raises(SystemExit):
        parser.parse_args(["export-fmu", "paper1", "--what", "vehicle", "--out", "x.fmu"])


OSP_SYSTEM = """<?xml version="1.0" encoding="utf-8" ?>
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0.0</StartTime>
  <BaseStepSize>0.01</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="plant" source="bluerov2_plant.fmu"/>
    <Simulator name="pd" source="bluerov2_pd.fmu"/>
  </Simulators>
  <Connections>
    <VariableGroupConnection>
      <VariableGroup simulator="plant" name="pose_output"/>
      <VariableGroup simulator="pd" name="pose_input"/>
    </VariableGroupConnection>
    <VariableGroupConnection>
      <VariableGroup simulator="pd" name="tau_output"/>
      <VariableGroup simulator="plant" name="tau_input"/>
    </VariableGroupConnection>
  </Connections>
</OspSystemStructure>
"""


def test_osp_system_of_plant_and_controller_runs_in_libcosim(tmp_path):
    """The OSP route: libcosim reads an OspSystemStructure that connects the units by the
    variable groups of their OspModelDescription sidecars, and the PD flies the plant for 100 s
    (with the one-period delay of a fixed-step master, so not compared with the library)."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    plant = fmi.export_fmu("bluerov2_heavy", "plant", tmp_path / "bluerov2_plant.fmu")
    fmi.export_fmu("bluerov2_heavy", "controller", tmp_path / "bluerov2_pd.fmu", controller="pd")
    (tmp_path / "OspSystemStructure.xml").write_text(OSP_SYSTEM)
    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_osp_config_file(osp_path=str(tmp_path))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    assert execution.simulate_until(target_time=int(DURATION * 1e9))
    q = observer.last_real_values(
        slave_index=execution.slave_index_from_instance_name("plant"),
        variable_references=refs(plant, "q"),
    )
    q_d = af.vehicle_scenario("bluerov2_heavy").trajectory.evaluate(DURATION).pose
    assert np.all(np.isfinite(q)) and np.max(np.abs(np.array(q) - q_d)) < 0.5, (q, q_d)


# --------------------------------------------------------------------------------------------
# More of the same: parameters, thruster inputs, the NFRLC as a controller FMU, renamed variables


def parameter_refs(path) -> dict[str, int]:
    md = read_model_description(str(path))
    return {v.name: v.valueReference for v in md.modelVariables if v.causality == "parameter"}


def test_parameters_reach_the_scenario(fmus, tmp_path):
    """q0 set as FMU parameters gives the library's run from that q0; one outside the funnel is
    refused at fmi2ExitInitializationMode with the library's message."""
    p = parameter_refs(fmus["loop"])
    s = bluerov2(0.005)
    s.duration = 2.0
    s.q0 = np.array(s.q0) + np.array([0.1, -0.1, 0.05, 0.02, -0.02, 0.03])
    reference = af.simulate(s, controller="nfrlc")
    slave = Slave(
        fmus["loop"],
        tmp_path,
        stop=2.0,
        parameters={p[f"q0[{i + 1}]"]: float(x) for i, x in enumerate(s.q0)},
    )
    q_vr = refs(fmus["loop"], "q")
    q = [slave.fmu.getReal(q_vr)]
    for k in range(200):
        slave.fmu.doStep(k * STEP, STEP)
        q.append(slave.fmu.getReal(q_vr))
    assert rel(q, reference.q) <= 1e-9

    bad = Slave(fmus["loop"], tmp_path, parameters={p["q0[1]"]: 100.0}, initialize=False)
    error = error_message(bad.fmu.exitInitializationMode)
    assert error.status == 3
    assert "q0: the initial error on axis 0 (x) is e = 99, outside the funnel" in bad.log


def test_plant_fmu_with_thruster_inputs_equals_the_library(tmp_path):
    """Thruster force demands held over each 10 ms step: the library's loop driven from outside
    (ClosedLoop.apply_thrusters) with the same demands."""
    path = fmi.export_fmu("bluerov2_heavy", "plant", tmp_path / "t.fmu", inputs="thrusters")
    s = bluerov2(STEP)
    s.duration = 5.0
    loop = af.ClosedLoop(s, af.ExternalController())
    loop.start_external()
    slave = Slave(path, tmp_path, stop=5.0)
    demand_vr = refs(path, "thrust_demand", 8)
    q_vr = refs(path, "q")
    rng = np.random.default_rng(3)
    for k in range(500):
        f = rng.uniform(-20.0, 20.0, 8)
        slave.fmu.setReal(demand_vr, list(f))
        slave.fmu.doStep(k * STEP, STEP)
        loop.apply_thrusters(f)
    assert rel(slave.fmu.getReal(q_vr), np.array(loop.state[:6])) <= 1e-9
    thrust = slave.fmu.getReal(refs(path, "thrust", 8))
    assert np.all(np.isfinite(thrust)) and np.abs(thrust).max() > 0


def test_fmu_controller_equals_the_builtin_digital_nfrlc(tmp_path):
    s = bluerov2(0.005)
    s.duration = 20.0
    path = fmi.export_fmu(s, "controller", tmp_path / "nfrlc.fmu", controller="nfrlc")
    reference = af.simulate(s, controller="nfrlc")
    flown = af.simulate(s, controller=fmi.FmuController(path))
    assert flown.status_name == reference.status_name == "finished"
    assert rel(flown.q, reference.q) <= 1e-12
    assert rel(flown.tau, reference.tau) <= 1e-12


def test_fmu_controller_maps_other_names(fmus, tmp_path):
    """A controller FMU built elsewhere with its own names (eta, tau_cmd) flies through the
    variables mapping; without it, it is refused naming what is missing."""
    renamed = tmp_path / "renamed.fmu"
    with zipfile.ZipFile(fmus["pd"]) as source, zipfile.ZipFile(renamed, "w") as target:
        for item in source.namelist():
            data = source.read(item)
            if item == "modelDescription.xml":
                data = data.replace(b'name="q[', b'name="eta[').replace(
                    b'name="tau[', b'name="tau_cmd['
                )
            target.writestr(item, data)
    with pytest.raises(ValueError, match=r"q\[1\] is missing"):
        fmi.FmuController(renamed)
    s = bluerov2(STEP)
    s.duration = 10.0
    reference = af.simulate(s, controller="pd")
    flown = af.simulate(
        s, controller=fmi.FmuController(renamed, variables={"q": "eta", "tau": "tau_cmd"})
    )
    assert rel(flown.q, reference.q) <= 1e-12
