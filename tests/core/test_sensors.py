"""Tests of the sensor models of docs/spec.md §14 (IMU, AHRS, DVL, depth, USBL) in the C++ core,
through ``auvfunnel.simulate`` and ``Result.sensor_samples``.

Most tests hold the paper's vehicle at rest (neutrally buoyant and level, no disturbance, a
user controller returning zeros): the truth is then exact (omega = 0, nu = 0, specific force
(0, 0, -g) in the body frame) and a sensor's samples are its noise and bias processes alone, so
their statistics can be compared with the settings. A moving vehicle (the PD controller on
paper scenario 1) checks the noiseless models against the NumPy reference of
:mod:`auvfunnel.reference_navigation` and the plant derivative of :mod:`auvfunnel.reference`.

Statistical tolerances: every statistic is taken over >= 10^4 samples; a std within +-3 % of
its setting (at >= 4 of its standard errors), a mean within 3 sigma / sqrt(n) of the truth, a
fraction within about 4-5 of its standard errors. Several tests also assert that a plausible
wrong model (another period, a missing term) lies outside their tolerance, so that the
test is known to be able to fail.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import names_field, require

import auvfunnel as af
from auvfunnel import reference as ref
from auvfunnel import reference_navigation as nav
from auvfunnel.scenarios import reference_params

DT = 1e-3
REST = np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.0])
"""The pose at rest: 10 m deep, level (the paper's vehicle stays there without a wrench)."""
SENSORS = ("imu", "ahrs", "dvl", "depth", "usbl")
FIELDS = ("t", "values", "valid", "arrival")
MOUNT_ROTATION = ref.rotation_J1([0.0, 0.0, 0.0, 0.2, -0.3, 0.4])
"""A sensor-to-body rotation R_s that mixes all three axes."""
STD_TOLERANCE = 0.03


class Hold(af.Controller):
    """A user controller returning no wrench (user controllers always run the digital loop)."""

    def update(self, t, m):
        return np.zeros(6)


def rest_scenario(duration, dt=DT, pose=REST):
    """The paper's vehicle held at ``pose`` (level; any depth and heading) for ``duration``."""
    s = af.paper_scenario(1)
    s.dt = dt
    s.q0 = pose
    s.nu0 = np.zeros(6)
    s.trajectory = af.ConstantTrajectory(list(pose))
    s.environment.disturbance_amplitude[:] = 0.0
    s.duration = duration
    return s


def run_at_rest(s):
    """Simulate a rest scenario; check that the truth stayed exact (the tests' premise)."""
    r = af.simulate(s, Hold())
    assert r.finished, r.status
    assert np.array_equal(r.q, np.tile(np.asarray(s.q0), (len(r.t), 1)))
    assert not np.any(r.nu)
    return r


def steps_of(rate, dt=DT):
    return round(1.0 / (rate * dt))


def lag_one(x, mean=None):
    """Lag-one autocorrelation of the columns of ``x`` pooled (about ``mean``, else the sample
    mean of each column)."""
    x = np.asarray(x, dtype=float)
    x = x.reshape(len(x), -1)
    x = x - (x.mean(axis=0) if mean is None else mean)
    return float(np.sum(x[1:] * x[:-1]) / np.sum(x * x))


def assert_white(values, truth, sigma, label):
    """Columns of ``values`` are truth + N(0, sigma^2) white noise: std within +-3 %, mean within
    3 sigma / sqrt(n), lag-one autocorrelation within 4 / sqrt(n) of 0."""
    values = np.asarray(values, dtype=float).reshape(len(values), -1)
    n = len(values)
    assert n >= 10_000, f"{label}: only {n} samples"
    sigma = np.broadcast_to(np.asarray(sigma, dtype=float), values.shape[1:])
    ratio = values.std(axis=0, ddof=1) / sigma
    assert np.all(np.abs(ratio - 1.0) < STD_TOLERANCE), f"{label}: std / sigma = {ratio}"
    offset = values.mean(axis=0) - truth
    assert np.all(np.abs(offset) < 3.0 * sigma / math.sqrt(n)), (
        f"{label}: mean - truth = {offset} (3 sigma / sqrt(n) = {3.0 * sigma / math.sqrt(n)})"
    )
    for c in range(values.shape[1]):
        rho = lag_one(values[:, c] - truth[c], mean=0.0) if sigma[c] > 0 else 0.0
        assert abs(rho) < 4.0 / math.sqrt(n), f"{label}[{c}]: lag-one autocorrelation {rho}"
    return ratio


# ---------------------------------------------------------------------------------------------
# 1. White noise of every sensor at rest (docs/spec.md §14.1-14.5)

IMU_RATE = 1000.0
GYRO_N, ACCEL_N = 0.002, 0.005  # rad/s/sqrt(Hz), m/s^2/sqrt(Hz)
GYRO_SCALE = np.array([0.01, -0.02, 0.03])
ACCEL_SCALE = np.array([-0.01, 0.02, 0.005])
AHRS_STD = np.array([0.01, 0.02, 0.03])
DVL_STD, DVL_PROPORTIONAL = 0.02, 0.5
DEPTH_STD, DEPTH_OFFSET = 0.05, 0.3
DEPTH_MOUNT = np.array([0.2, 0.0, 0.4])
USBL_STD, USBL_FRACTION = 0.2, 0.01
USBL_MOUNT = np.array([0.5, -0.3, 0.2])
USBL_TRANSCEIVER = np.array([-59.5, 79.7, 10.2])  # 100 m from the transponder at rest


def noisy_suite(s):
    """All five sensors on with white noise only (no biases, dropouts or outliers)."""
    imu, ahrs, dvl, depth, usbl = (getattr(s.sensors, n) for n in SENSORS)
    imu.rate = IMU_RATE
    imu.position = [0.2, 0.1, -0.3]
    imu.rotation = MOUNT_ROTATION
    imu.gyro_noise_density = GYRO_N
    imu.accel_noise_density = ACCEL_N
    imu.gyro_scale_error = GYRO_SCALE
    imu.accel_scale_error = ACCEL_SCALE
    ahrs.rate = 500.0
    ahrs.attitude_noise_std = AHRS_STD
    dvl.rate = 500.0
    dvl.position = [-0.3, 0.1, 0.4]
    dvl.rotation = MOUNT_ROTATION.T
    dvl.noise_std = DVL_STD
    dvl.noise_proportional = DVL_PROPORTIONAL  # |v_s| = 0 at rest: sigma = noise_std
    dvl.scale_error = [0.1, 0.1, 0.1]
    dvl.min_altitude = 0.5
    dvl.max_altitude = 100.0
    s.environment.seabed_depth = 30.0
    depth.rate = 500.0
    depth.position = DEPTH_MOUNT
    depth.noise_std = DEPTH_STD
    depth.offset = DEPTH_OFFSET
    usbl.rate = 500.0
    usbl.position = USBL_MOUNT
    usbl.transceiver_position = USBL_TRANSCEIVER
    usbl.noise_std = USBL_STD
    usbl.noise_range_fraction = USBL_FRACTION
    s.sensors.seed = 20261213


@pytest.fixture(scope="module")
def rest_run():
    s = rest_scenario(30.0)
    noisy_suite(s)
    return s, run_at_rest(s)


def test_imu_white_noise(rest_run):
    s, r = rest_run
    imu = s.sensors.imu
    x = r.sensor_samples("imu")
    assert x.valid.all()
    omega_s, f_s = nav.imu_true(REST, np.zeros(6), np.zeros(6), imu)
    assert np.allclose(f_s, MOUNT_ROTATION.T @ [0.0, 0.0, -9.81], rtol=0, atol=1e-14)
    sigma_g, sigma_a = GYRO_N * math.sqrt(IMU_RATE), ACCEL_N * math.sqrt(IMU_RATE)
    assert_white(x.values[:, :3], (1 + GYRO_SCALE) * omega_s, sigma_g, "gyro")
    assert_white(x.values[:, 3:], (1 + ACCEL_SCALE) * f_s, sigma_a, "accel")
    # the test can fail: sigma = N (no sqrt(f)); the truth without the scale error
    assert abs(np.std(x.values[:, 0]) / GYRO_N - 1) > STD_TOLERANCE
    offset = np.abs(x.values[:, 3:].mean(axis=0) - f_s)
    assert np.max(offset * math.sqrt(len(x.t)) / sigma_a) > 3.0


def test_ahrs_white_noise(rest_run):
    _, r = rest_run
    x = r.sensor_samples("ahrs")
    assert x.valid.all()
    assert_white(x.values, nav.ahrs_true(REST), AHRS_STD, "ahrs")


def test_dvl_white_noise_at_rest(rest_run):
    s, r = rest_run
    x = r.sensor_samples("dvl")
    assert x.valid.all()  # altitude 30 - 10.4 m inside [0.5, 100]
    assert_white(x.values, np.zeros(3), DVL_STD, "dvl")


def test_depth_noise_and_offset(rest_run):
    _, r = rest_run
    x = r.sensor_samples("depth")
    assert x.valid.all()
    truth = REST[2] + DEPTH_MOUNT[2] + DEPTH_OFFSET  # z_m + d_0 (level: R r = r)
    assert_white(x.values, np.array([truth]), DEPTH_STD, "depth")
    # the test can fail: the mean without the mount or without the offset
    for wrong in (REST[2] + DEPTH_OFFSET, REST[2] + DEPTH_MOUNT[2]):
        assert abs(x.values.mean() - wrong) > 3 * DEPTH_STD / math.sqrt(len(x.t))


def test_usbl_range_dependent_noise(rest_run):
    s, r = rest_run
    x = r.sensor_samples("usbl")
    assert x.valid.all()
    p_m = REST[:3] + USBL_MOUNT
    rho = float(np.linalg.norm(p_m - USBL_TRANSCEIVER))
    assert abs(rho - 100.0) < 1e-9
    sigma = USBL_STD + USBL_FRACTION * rho  # 1.2 m
    assert_white(x.values, p_m, sigma, "usbl")
    # the test can fail: sigma without the range term
    assert np.all(np.abs(x.values.std(axis=0) / USBL_STD - 1) > STD_TOLERANCE)


def test_ahrs_heading_is_wrapped():
    """Heading wrap(psi + noise) in (-pi, pi] at a heading next to pi (docs/spec.md §14.2)."""
    psi = math.pi - 0.005
    s = rest_scenario(2.0, pose=[0.0, 0.0, 10.0, 0.0, 0.0, psi])
    s.sensors.ahrs.rate = 1000.0
    s.sensors.ahrs.attitude_noise_std = [0.0, 0.0, 0.01]
    y = run_at_rest(s).sensor_samples("ahrs").values[:, 2]
    assert np.all(y > -math.pi) and np.all(y <= math.pi)
    assert 0.2 < np.mean(y < 0) < 0.5  # P(w > 0.5) = 0.31 of the readings wrapped
    error = np.angle(np.exp(1j * (y - psi)))
    assert abs(error.std() / 0.01 - 1) < 0.1 and abs(error.mean()) < 4 * 0.01 / math.sqrt(len(y))


# ---------------------------------------------------------------------------------------------
# 2. Sample times and delivery (docs/spec.md §14 "Sample times", §14.5)


def test_sample_times_and_latencies():
    s = rest_scenario(4.0)
    rates = {"imu": 200.0, "ahrs": 40.0, "dvl": 10.0, "depth": 8.0, "usbl": 2.0}
    latencies = {"imu": 0.003, "ahrs": 0.02, "dvl": 0.1, "depth": 0.0, "usbl": 0.1}
    for name in SENSORS:
        getattr(s.sensors, name).rate = rates[name]
        getattr(s.sensors, name).latency = latencies[name]
    s.environment.seabed_depth = 30.0
    s.sensors.usbl.transceiver_position = [0.0, 0.0, -290.0]  # range 300 m
    r = run_at_rest(s)
    for name in SENSORS:
        x = r.sensor_samples(name)
        n = steps_of(rates[name])
        k = np.arange(len(x.t)) * n
        assert np.array_equal(x.t, k * DT), name  # t_k = k h at k = 0, n, 2n, ...
        assert x.t[-1] > s.duration - n * DT - 1e-12 and x.t[-1] <= s.duration + 1e-12, name
        if name == "usbl":
            continue
        assert np.allclose(x.arrival - x.t, latencies[name], rtol=0, atol=1e-12), name
        assert np.allclose(x.arrival / DT, np.rint(x.arrival / DT), rtol=0, atol=1e-9), name
    x = r.sensor_samples("usbl")
    # (300 / 1500 + 0.1) / h = 300.00000000000006 in floating point: 300 steps (301 without
    # the 1e-9 of docs/spec.md §14.5)
    delay = math.ceil((300.0 / 1500.0 + 0.1) / DT - 1e-9)
    assert delay == 300 and math.ceil((300.0 / 1500.0 + 0.1) / DT) == 301
    assert np.allclose(x.arrival - x.t, delay * DT, rtol=0, atol=1e-12)


def test_usbl_delay_rounds_up():
    """A delay of (100 / 1480 + 0.25) / h = 317.57 steps is delivered after 318
    (docs/spec.md §14.5)."""
    s = rest_scenario(3.0)
    usbl = s.sensors.usbl
    usbl.rate, usbl.latency, usbl.sound_speed = 5.0, 0.25, 1480.0
    usbl.transceiver_position = [60.0, -80.0, 10.0]  # range 100 m
    x = run_at_rest(s).sensor_samples("usbl")
    delay = math.ceil((100.0 / 1480.0 + 0.25) / DT - 1e-9)
    assert delay == 318
    assert np.allclose(x.arrival - x.t, delay * DT, rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------------------------
# 3. Bias processes (docs/spec.md §14.1, §14.2)

BIAS_RATE = 200.0  # T = 5 ms = 5 steps (so that T and h differ)


def bias_run(duration, **imu_fields):
    s = rest_scenario(duration)
    imu = s.sensors.imu
    imu.rate = BIAS_RATE
    for key, value in imu_fields.items():
        setattr(imu, key, value)
    s.sensors.seed = 7
    r = run_at_rest(s)
    values = r.sensor_samples("imu").values
    truth = np.concatenate(nav.imu_true(REST, np.zeros(6), np.zeros(6), imu))
    return s, r, values - truth


def test_gauss_markov_bias():
    """b_gm: stationary std sigma_b from the first sample on, lag-one autocorrelation
    exp(-T/tau_b) with T = 1/f (no white noise, no turn-on: the samples are the bias)."""
    sigma = {"gyro": 0.02, "accel": 0.05}
    tau = 0.01  # phi = exp(-0.5): about 9000 independent samples per axis in 100 s
    _, _, b = bias_run(
        100.0,
        gyro_bias_instability=sigma["gyro"],
        gyro_bias_correlation_time=tau,
        accel_bias_instability=sigma["accel"],
        accel_bias_correlation_time=tau,
    )
    assert len(b) >= 10_000
    phi = math.exp(-1.0 / BIAS_RATE / tau)
    for i, triad in enumerate(("gyro", "accel")):
        x = b[:, 3 * i : 3 * i + 3]
        ratio = math.sqrt(np.mean(x**2)) / sigma[triad]  # mean 0
        assert abs(ratio - 1) < STD_TOLERANCE, f"{triad}: std / sigma_b = {ratio}"
        assert abs(x.mean()) < 4 * sigma[triad] * math.sqrt((1 + phi) / (1 - phi) / x.size)
        rho = lag_one(x, mean=0.0)
        assert abs(rho - phi) < 0.015, f"{triad}: lag-one {rho}, exp(-T/tau) = {phi}"
        rho2 = float(np.sum(x[2:] * x[:-2]) / np.sum(x * x))
        assert abs(rho2 - phi**2) < 0.02, f"{triad}: lag-two {rho2}, phi^2 = {phi**2}"
        # the test can fail: exp(-h/tau) (the step instead of the sample period)
        assert abs(rho - math.exp(-DT / tau)) > 0.015


def test_random_walk_bias():
    """b_rw,0 = 0 and white increments of std K sqrt(T); the AHRS heading walk likewise."""
    K = {"gyro": 0.01, "accel": 0.02}
    s = rest_scenario(100.0)
    imu = s.sensors.imu
    imu.rate = BIAS_RATE
    imu.gyro_bias_random_walk = K["gyro"]
    imu.accel_bias_random_walk = K["accel"]
    s.sensors.ahrs.rate = 100.0
    s.sensors.ahrs.heading_random_walk = 0.003
    r = run_at_rest(s)
    truth = np.concatenate(nav.imu_true(REST, np.zeros(6), np.zeros(6), imu))
    b = r.sensor_samples("imu").values - truth
    assert np.array_equal(b[0], np.zeros(6))  # b_rw,0 = 0
    T = 1.0 / BIAS_RATE
    for i, triad in enumerate(("gyro", "accel")):
        d = np.diff(b[:, 3 * i : 3 * i + 3], axis=0)
        assert len(d) >= 10_000
        step = K[triad] * math.sqrt(T)
        assert_white(d, np.zeros(3), step, f"{triad} random-walk increments")
        # the test can fail: K sqrt(h)
        assert abs(d.std() / (K[triad] * math.sqrt(DT)) - 1) > STD_TOLERANCE
    heading = r.sensor_samples("ahrs").values[:, 2]  # wrap(psi + b_psi), psi = 0, |b_psi| << pi
    assert heading[0] == 0.0 and np.max(np.abs(heading)) < 3.0
    assert_white(np.diff(heading), np.zeros(1), 0.003 * math.sqrt(0.01), "heading walk")


def test_turn_on_bias_is_constant_over_a_run():
    _, _, b = bias_run(1.0, gyro_bias_turn_on=0.01, accel_bias_turn_on=0.03)
    assert np.all(b[:, :3] == b[0, :3]) and np.all(np.abs(b[:, 3:] - b[0, 3:]) < 1e-12)
    assert np.all(b[0] != 0.0)


def test_turn_on_and_initial_gauss_markov_spread_over_seeds():
    """Over 4000 seeds the first sample's bias has the spread of its draw: gyro b_on (turn-on
    only), accel b_gm,0 = sigma_b w (Gauss-Markov only, tau_b long); 12000 values per triad."""
    sigma_on, sigma_b = 0.01, 0.04
    s = rest_scenario(0.002)
    imu = s.sensors.imu
    imu.rate = 1000.0
    imu.gyro_bias_turn_on = sigma_on
    imu.accel_bias_instability = sigma_b
    imu.accel_bias_correlation_time = 1000.0
    truth = np.concatenate(nav.imu_true(REST, np.zeros(6), np.zeros(6), imu))
    first = []
    for seed in range(1, 4001):
        s.sensors.seed = seed
        loop = af.ClosedLoop(s, Hold())
        loop.run()
        first.append(loop.sensor_samples("imu")[2][0] - truth)
    first = np.array(first)
    assert len(np.unique(first[:, 0])) == len(first)  # every seed its own bias
    for values, sigma, label in (
        (first[:, :3], sigma_on, "turn-on"),
        (first[:, 3:], sigma_b, "gm0"),
    ):
        ratio = math.sqrt(np.mean(values**2)) / sigma
        assert abs(ratio - 1) < STD_TOLERANCE, f"{label}: spread / sigma = {ratio}"
        assert abs(values.mean()) < 3 * sigma / math.sqrt(values.size), label
        assert abs(np.corrcoef(values[:, 0], values[:, 1])[0, 1]) < 4 / math.sqrt(len(values))


# ---------------------------------------------------------------------------------------------
# 4. Allan deviation of the gyro (white noise only)


def test_gyro_allan_deviation_at_one_second():
    """White rate noise of density N: ADEV(tau) = N / sqrt(tau), so ADEV(1 s) = N. dt = 10 ms
    (a 2000 s run, 2000 clusters of 1 s: about 2 % standard error per axis)."""
    allantools = require("allantools")
    density = 0.01
    s = rest_scenario(2000.0, dt=0.01)
    s.sensors.imu.rate = 100.0
    s.sensors.imu.gyro_noise_density = density
    gyro = run_at_rest(s).sensor_samples("imu").values[:, :3]
    for c in range(3):
        taus, adev, _, _ = allantools.oadev(gyro[:, c], rate=100.0, data_type="freq", taus=[1.0])
        assert taus[0] == 1.0
        assert abs(adev[0] / density - 1) < 0.10, f"axis {c}: ADEV(1 s) / N = {adev[0] / density}"


# ---------------------------------------------------------------------------------------------
# 5. Noiseless models of a moving vehicle against the NumPy reference

IMU_MOUNT = np.array([0.3, -0.2, 0.1])
DVL_MOUNT = np.array([-0.4, 0.1, 0.3])
SEABED = 25.0


def moving_scenario(scale_errors=False):
    s = af.paper_scenario(1)
    s.control_period = 0.05
    s.record_every = 1
    s.duration = 3.0
    s.environment.seabed_depth = SEABED
    imu, ahrs, dvl, depth, usbl = (getattr(s.sensors, n) for n in SENSORS)
    imu.rate, imu.latency = 1000.0, 0.002
    imu.position, imu.rotation = IMU_MOUNT, MOUNT_ROTATION
    ahrs.rate = 100.0
    dvl.rate, dvl.min_rate, dvl.rate_altitude = 50.0, 5.0, 30.0
    dvl.position, dvl.rotation = DVL_MOUNT, MOUNT_ROTATION.T
    dvl.min_altitude, dvl.max_altitude = 0.5, 15.5  # the altitude grows through 15.5 m
    depth.rate, depth.position, depth.offset = 100.0, [0.2, -0.1, 0.3], 0.25
    usbl.rate, usbl.latency = 20.0, 0.1
    usbl.position, usbl.transceiver_position = [0.1, 0.2, -0.3], [50.0, -20.0, 0.0]
    if scale_errors:
        imu.gyro_scale_error, imu.accel_scale_error = GYRO_SCALE, ACCEL_SCALE
        dvl.scale_error = [0.02, -0.01, 0.03]
    return s


@pytest.fixture(scope="module")
def moving_run():
    s = moving_scenario()
    r = af.simulate(s, "pd")
    assert r.finished, r.status
    assert len(r.t) == round(s.duration / s.dt) + 1
    return s, r


def accelerations(s, r, shift=1):
    """nu_dot of t_k^- at every row: the plant derivative at x_k under the wrench applied over
    the step that ends at t_k (r.tau_applied row k - 1, zero at k = 0) and delta(t_k)
    (r.disturbance row k); ``shift=0`` takes the wrench of row k instead (t_k^+, wrong)."""
    p = reference_params(s)
    environment = dict(p["environment"], disturbance_amplitude=np.zeros(6))
    rows = []
    for k in range(len(r.t)):
        tau = r.tau_applied[k - shift] if k - shift >= 0 else np.zeros(6)
        _, nu_dot = ref.plant_derivative(
            r.t[k], r.q[k], r.nu[k], tau + r.disturbance[k], p["vehicle"], environment
        )
        rows.append(nu_dot)
    return np.array(rows)


def imu_expected(s, r, nu_dot, lever_arm=True, scale=True):
    """(1 + s) o imu_true of every row (the noiseless IMU of docs/spec.md §14.1)."""
    imu = s.sensors.imu
    if not lever_arm:  # the same mount without its position (a deliberately wrong model)
        imu = af.ImuParameters()
        imu.rotation = s.sensors.imu.rotation
    rows = []
    for k in range(len(r.t)):
        omega_s, f_s = nav.imu_true(r.q[k], r.nu[k], nu_dot[k], imu)
        if scale:
            omega_s = (1 + s.sensors.imu.gyro_scale_error) * omega_s
            f_s = (1 + s.sensors.imu.accel_scale_error) * f_s
        rows.append(np.concatenate([omega_s, f_s]))
    return np.array(rows)


def test_moving_imu_equals_reference(moving_run):
    s, r = moving_run
    x = r.sensor_samples("imu")
    assert np.array_equal(x.t, r.t)
    assert np.allclose(x.arrival - x.t, 0.002, rtol=0, atol=1e-12)
    nu_dot = accelerations(s, r)
    error = np.max(np.abs(x.values - imu_expected(s, r, nu_dot)))
    assert error < 1e-9, error
    # the test can fail: without the lever-arm terms; with the wrench of t_k^+ (row k)
    assert np.max(np.abs(x.values - imu_expected(s, r, nu_dot, lever_arm=False))) > 1e-3
    assert np.max(np.abs(x.values - imu_expected(s, r, accelerations(s, r, shift=0)))) > 1e-3
    # the truth moved: omega, omega_dot and the lever arm matter
    assert np.max(np.abs(r.nu[:, 3:])) > 0.3


def test_moving_imu_scale_errors():
    s = moving_scenario(scale_errors=True)
    r = af.simulate(s, "pd")
    assert r.finished, r.status
    x = r.sensor_samples("imu")
    nu_dot = accelerations(s, r)
    assert np.max(np.abs(x.values - imu_expected(s, r, nu_dot))) < 1e-9
    assert np.max(np.abs(x.values - imu_expected(s, r, nu_dot, scale=False))) > 1e-3
    y = r.sensor_samples("dvl")
    k = np.rint(y.t / s.dt).astype(int)
    v = [nav.dvl_true(r.q[j], r.nu[j], s.sensors.dvl) for j in k]
    expected = np.where(y.valid[:, None], (1 + s.sensors.dvl.scale_error) * np.array(v), 0.0)
    assert np.max(np.abs(y.values - expected)) < 1e-9
    assert np.max(np.abs(y.values - np.where(y.valid[:, None], v, 0.0))) > 1e-4


def test_moving_imu_interval_average():
    """interval_average: every sample but the first (a point sample: no interval ends at t_0)
    reads the mean of the true rate and specific force over the interval that ends at it
    (docs/spec.md §14.1), here 10 steps of a moving, rotating vehicle with a lever arm."""
    s = moving_scenario(scale_errors=True)
    s.sensors.imu.rate = 100.0
    s.sensors.imu.interval_average = True
    r = af.simulate(s, "pd")
    assert r.finished, r.status
    x = r.sensor_samples("imu")
    n, period = 10, 0.01
    k = np.rint(x.t / s.dt).astype(int)
    assert np.array_equal(k, np.arange(0, len(r.t), n))
    point = imu_expected(s, r, accelerations(s, r))[k]
    scale = np.concatenate(
        [1 + s.sensors.imu.gyro_scale_error, 1 + s.sensors.imu.accel_scale_error]
    )
    expected = [point[0]]
    for j in k[1:]:
        omega_s, f_s = nav.imu_interval_average(
            r.q[j - n : j + 1], r.nu[j - n : j + 1], period, s.sensors.imu
        )
        expected.append(scale * np.concatenate([omega_s, f_s]))
    error = np.max(np.abs(x.values - np.array(expected)))
    assert error < 1e-9, error
    # the test can fail: the point samples are not the means
    assert np.max(np.abs(x.values[1:] - point[1:])) > 1e-3


def test_moving_dvl_lock_period_and_value(moving_run):
    """Bottom-track velocity with a lever arm and a rotation; lock in [min, max] altitude of the
    mount (a = d_sea - z - (R r)_3); the next sample ceil(T(a)/h - 1e-9) steps later."""
    s, r = moving_run
    dvl = s.sensors.dvl
    x = r.sensor_samples("dvl")
    k = np.rint(x.t / s.dt).astype(int)
    assert k[0] == 0 and np.allclose(x.t, k * s.dt, rtol=0, atol=1e-12)
    altitude = np.array([SEABED - r.q[j, 2] - (ref.rotation_J1(r.q[j]) @ DVL_MOUNT)[2] for j in k])
    lock = (altitude >= dvl.min_altitude) & (altitude <= dvl.max_altitude)
    assert lock.any() and not lock.all()  # the run crosses max_altitude
    assert np.array_equal(x.valid, lock)
    assert not np.any(x.values[~x.valid])
    v = np.array([nav.dvl_true(r.q[j], r.nu[j], dvl) for j in k[x.valid]])
    assert np.max(np.abs(x.values[x.valid] - v)) < 1e-12
    no_lever = np.array([MOUNT_ROTATION @ r.nu[j, :3] for j in k[x.valid]])  # R_s^T = MOUNT
    assert np.max(np.abs(x.values[x.valid] - no_lever)) > 1e-3  # the test can fail
    T = 1 / dvl.rate + (1 / dvl.min_rate - 1 / dvl.rate) * np.clip(altitude / 30.0, 0, 1)
    period = np.ceil(T / s.dt - 1e-9).astype(int)
    assert np.array_equal(np.diff(k), period[:-1])
    assert len(np.unique(period)) > 3  # the period follows the changing altitude


def test_moving_usbl_depth_ahrs_equal_reference(moving_run):
    s, r = moving_run
    usbl, depth = s.sensors.usbl, s.sensors.depth
    x = r.sensor_samples("usbl")
    k = np.rint(x.t / s.dt).astype(int)
    assert np.array_equal(k, np.arange(len(k)) * 50)
    for j, value, arrival, t in zip(k, x.values, x.arrival, x.t):
        p_m, rho = nav.usbl_true(r.q[j], usbl)
        assert np.max(np.abs(value - p_m)) < 1e-12
        p = r.q[j, :3] + ref.rotation_J1(r.q[j]) @ np.asarray(usbl.position)
        rho_direct = np.linalg.norm(p - usbl.transceiver_position)
        assert abs(rho - rho_direct) < 1e-12
        delay = math.ceil((rho_direct / usbl.sound_speed + usbl.latency) / s.dt - 1e-9)
        assert abs(arrival - t - delay * s.dt) < 1e-12
    assert np.max(np.abs(x.values - r.q[k, :3])) > 1e-2  # the mount's lever arm matters
    y = r.sensor_samples("depth")
    k = np.rint(y.t / s.dt).astype(int)
    expected = [nav.depth_true(r.q[j], depth) for j in k]
    assert np.max(np.abs(y.values[:, 0] - expected)) < 1e-12
    z = r.sensor_samples("ahrs")
    k = np.rint(z.t / s.dt).astype(int)
    assert np.max(np.abs(z.values - [nav.ahrs_true(r.q[j]) for j in k])) < 1e-12


def test_sensors_leave_a_truth_run_unchanged(moving_run):
    s, r = moving_run
    plain = moving_scenario()
    plain.sensors = af.SensorSuite()
    r0 = af.simulate(plain, "pd")
    for name in ("q", "nu", "tau", "tau_applied"):
        assert np.array_equal(getattr(r, name), getattr(r0, name)), name


# ---------------------------------------------------------------------------------------------
# 6-7. DVL bottom lock, period, dropouts, outliers; USBL invalid fixes


@pytest.mark.parametrize(
    "seabed, lock",
    [
        (math.inf, False),  # no bottom
        (11.0, False),  # a = 0.5 < min_altitude
        (11.5, True),  # a = min_altitude
        (20.0, True),
        (30.5, True),  # a = max_altitude
        (31.0, False),  # a = 20.5 > max_altitude
    ],
)
def test_dvl_bottom_lock_window(seabed, lock):
    s = rest_scenario(1.0)
    dvl = s.sensors.dvl
    dvl.rate, dvl.position, dvl.noise_std = 100.0, [0.0, 0.0, 0.5], 0.01  # z_m = 10.5
    dvl.min_altitude, dvl.max_altitude = 1.0, 20.0
    s.environment.seabed_depth = seabed
    x = run_at_rest(s).sensor_samples("dvl")
    assert len(x.t) == 101
    assert np.all(x.valid == lock)
    if lock:
        assert np.all(x.values != 0.0)
    else:
        assert not np.any(x.values)


@pytest.mark.parametrize("seabed", [10.5, 11.0, 25.0, 30.5, 60.5, 80.0, math.inf])
@pytest.mark.parametrize("min_rate", [0.0, 2.0])
def test_dvl_altitude_dependent_period(seabed, min_rate):
    """T(a) = 1/f + (1/f_min - 1/f) clamp(a/a_r, 0, 1) (no bottom: 1/f_min), rounded up to
    ceil(T/h - 1e-9) steps (docs/spec.md §14.3): at a = 20 m, T/h = 230.00000000000003 gives
    230 steps (231 without the 1e-9); a = 0.5 and 14.5 m give 54.5 -> 55 and 180.5 -> 181."""
    rate, rate_altitude = 20.0, 50.0
    s = rest_scenario(5.0)
    dvl = s.sensors.dvl
    dvl.rate, dvl.min_rate, dvl.rate_altitude = rate, min_rate, rate_altitude
    dvl.position = [0.0, 0.0, 0.5]  # z_m = 10.5, a = seabed - 10.5
    dvl.min_altitude = 1.0
    s.environment.seabed_depth = seabed
    x = run_at_rest(s).sensor_samples("dvl")
    a = seabed - 10.5
    if min_rate == 0.0:
        expected = 50
    elif math.isinf(a):
        expected = 500
    else:
        T = 1 / rate + (1 / min_rate - 1 / rate) * min(max(a / rate_altitude, 0.0), 1.0)
        expected = math.ceil(T / DT - 1e-9)
    k = np.rint(x.t / DT).astype(int)
    assert k[0] == 0
    assert np.all(np.diff(k) == expected), (np.unique(np.diff(k)), expected)
    assert np.array_equal(x.valid, np.full(len(k), 1.0 <= a))


@pytest.fixture(scope="module")
def dropout_run():
    """DVL at 50 Hz (T = 20 ms = 2 steps) with dropouts (5/s, 70 ms) and outliers; USBL at
    50 Hz with invalid fixes and outliers; 400 s at dt = 10 ms (20001 samples each)."""
    s = rest_scenario(400.0, dt=0.01)
    s.environment.seabed_depth = 30.0
    dvl, usbl = s.sensors.dvl, s.sensors.usbl
    dvl.rate, dvl.noise_std = 50.0, 0.01
    dvl.dropout_rate, dvl.dropout_duration = 5.0, 0.07
    dvl.outlier_probability, dvl.outlier_std = 0.05, 5.0
    usbl.rate, usbl.noise_std = 50.0, 0.05
    usbl.transceiver_position = [0.0, 0.0, 0.0]
    usbl.dropout_probability = 0.2
    usbl.outlier_probability, usbl.outlier_std = 0.1, 20.0
    s.sensors.seed = 99
    return s, run_at_rest(s)


def runs_of(flags):
    """Lengths of the runs of True in a boolean array."""
    padded = np.concatenate([[False], flags, [False]]).astype(int)
    edges = np.flatnonzero(np.diff(padded))
    return edges[1::2] - edges[::2]


def test_dvl_dropout_fraction(dropout_run):
    """Outside a dropout a sample starts one with p = 1 - exp(-lambda T_k), T_k = 20 ms; it
    makes this and the samples before t + duration invalid: m = ceil(0.07 / 0.02) = 4 samples.
    Invalid fraction m p / (m p + 1 - p) = 0.296 (standard error 0.0054 over 20001 samples)."""
    _, r = dropout_run
    x = r.sensor_samples("dvl")
    invalid = ~x.valid
    assert len(invalid) >= 10_000
    assert not np.any(x.values[invalid])
    lengths = runs_of(invalid)
    assert np.all(lengths[:-1] % 4 == 0), np.unique(lengths)  # back-to-back dropouts: 8, 12, ...
    p, m = 1 - math.exp(-5.0 * 0.02), 4
    expected = m * p / (m * p + 1 - p)
    fraction = invalid.mean()
    assert abs(fraction - expected) < 0.025, (fraction, expected)
    # the test can fail: 3 or 5 samples a dropout; the step h = 10 ms in place of T_k
    p_h = 1 - math.exp(-5.0 * 0.01)
    for wrong in (3 * p / (3 * p + 1 - p), 5 * p / (5 * p + 1 - p), m * p_h / (m * p_h + 1 - p_h)):
        assert abs(fraction - wrong) > 0.025


def test_dvl_outlier_fraction(dropout_run):
    _, r = dropout_run
    x = r.sensor_samples("dvl")
    y = x.values[x.valid]
    outlier = np.max(np.abs(y), axis=1) > 0.1  # 10 sigma of the noise; |o| < 0.1 on 3 axes: 1e-6
    n = len(y)
    assert n >= 10_000
    fraction = outlier.mean()
    assert abs(fraction - 0.05) < 4 * math.sqrt(0.05 * 0.95 / n), fraction
    assert abs(y[~outlier].std() / 0.01 - 1) < STD_TOLERANCE
    assert abs(y[outlier].std() / math.hypot(5.0, 0.01) - 1) < 0.1  # about 950 x 3 values


def test_usbl_invalid_and_outlier_fractions(dropout_run):
    _, r = dropout_run
    x = r.sensor_samples("usbl")
    n = len(x.t)
    assert n >= 10_000
    invalid = ~x.valid
    assert not np.any(x.values[invalid])
    assert abs(invalid.mean() - 0.2) < 4 * math.sqrt(0.2 * 0.8 / n), invalid.mean()
    y = x.values[x.valid] - REST[:3]
    sigma = 0.05  # noise_range_fraction 0
    outlier = np.max(np.abs(y), axis=1) > 10 * sigma
    m = len(y)
    assert abs(outlier.mean() - 0.1) < 4 * math.sqrt(0.1 * 0.9 / m), outlier.mean()
    assert abs(y[~outlier].std() / sigma - 1) < STD_TOLERANCE
    # the invalid fixes are independent of the outliers: runs of invalid fixes are geometric
    assert abs(np.mean(runs_of(invalid)) - 1 / 0.8) < 0.05


# ---------------------------------------------------------------------------------------------
# 8. Reproducibility and per-sensor generators (docs/spec.md §14 "Generators")


def full_suite(s):
    noisy_suite(s)
    imu, ahrs, dvl, usbl = s.sensors.imu, s.sensors.ahrs, s.sensors.dvl, s.sensors.usbl
    imu.rate = 200.0
    imu.gyro_bias_turn_on, imu.gyro_bias_instability = 0.01, 0.002
    imu.gyro_bias_correlation_time, imu.gyro_bias_random_walk = 10.0, 0.001
    imu.accel_bias_turn_on, imu.accel_bias_instability = 0.02, 0.003
    imu.accel_bias_correlation_time, imu.accel_bias_random_walk = 5.0, 0.002
    ahrs.rate, ahrs.heading_random_walk = 50.0, 0.01
    dvl.rate, dvl.min_rate = 20.0, 4.0
    dvl.dropout_rate, dvl.dropout_duration = 1.0, 0.3
    dvl.outlier_probability, dvl.outlier_std = 0.1, 1.0
    s.sensors.depth.rate = 10.0
    usbl.rate, usbl.dropout_probability = 4.0, 0.2
    usbl.outlier_probability, usbl.outlier_std = 0.2, 5.0


def all_samples(r, names=SENSORS):
    return {n: r.sensor_samples(n) for n in names}


def same(a, b):
    return all(np.array_equal(getattr(a, f), getattr(b, f)) for f in FIELDS)


@pytest.fixture(scope="module")
def seeded():
    s = rest_scenario(5.0)
    full_suite(s)
    return s, all_samples(run_at_rest(s))


def test_seeded_runs_are_bit_identical(seeded):
    s, first = seeded
    again = all_samples(run_at_rest(s))
    for name in SENSORS:
        assert same(first[name], again[name]), name
        assert first[name].valid.any() and first[name].values.any(), name
    loop = af.ClosedLoop(s, Hold())
    loop.run()
    for name in SENSORS:
        t, arrival, values, valid = loop.sensor_samples(name)
        x = first[name]
        assert np.array_equal(t, x.t) and np.array_equal(arrival, x.arrival), name
        assert np.array_equal(values, x.values) and np.array_equal(valid, x.valid), name


def test_another_seed_changes_every_sensor(seeded):
    s, first = seeded
    other = rest_scenario(5.0)
    full_suite(other)
    other.sensors.seed = s.sensors.seed + 1
    second = all_samples(run_at_rest(other))
    for name in SENSORS:
        a, b = first[name], second[name]
        assert np.array_equal(a.t, b.t), name  # the schedule is the same (same altitude)
        differs = np.any(a.values != b.values, axis=1)
        assert differs.mean() > 0.5, (name, differs.mean())


@pytest.mark.parametrize("off", SENSORS)
def test_switching_a_sensor_off_leaves_the_others_unchanged(seeded, off):
    s, first = seeded
    s2 = rest_scenario(5.0)
    full_suite(s2)
    getattr(s2.sensors, off).rate = 0.0
    r = run_at_rest(s2)
    for name in SENSORS:
        if name == off:
            with pytest.raises(ValueError):
                r.sensor_samples(name)
            continue
        assert same(first[name], r.sensor_samples(name)), (off, name)


def test_another_rate_of_one_sensor_leaves_the_others_unchanged(seeded):
    _, first = seeded
    s2 = rest_scenario(5.0)
    full_suite(s2)
    s2.sensors.ahrs.rate = 100.0
    s2.sensors.imu.latency = 0.01
    r = run_at_rest(s2)
    for name in ("dvl", "depth", "usbl"):
        assert same(first[name], r.sensor_samples(name)), name
    imu = r.sensor_samples("imu")
    assert np.array_equal(imu.values, first["imu"].values)
    assert np.allclose(imu.arrival - first["imu"].arrival, 0.01, rtol=0, atol=1e-12)


def test_sensor_noises_are_independent_of_each_other():
    # (each generator is seeded with splitmix64's output for seed + j * gamma, docs/spec.md §14:
    # seeded with the sum itself, generator j + 1 repeated generator j one draw later and the
    # USBL's x noise equalled the DVL's z noise exactly)
    s = rest_scenario(20.0)
    s.environment.seabed_depth = 30.0
    s.sensors.dvl.rate, s.sensors.dvl.noise_std = 500.0, 1.0
    s.sensors.usbl.rate, s.sensors.usbl.noise_std = 500.0, 1.0
    r = run_at_rest(s)
    dvl = r.sensor_samples("dvl").values
    usbl = r.sensor_samples("usbl").values - REST[:3]
    n = len(dvl)
    assert n >= 10_000
    correlation = np.corrcoef(dvl.T, usbl.T)[:3, 3:]
    assert np.max(np.abs(correlation)) < 4 / math.sqrt(n), correlation


# ---------------------------------------------------------------------------------------------
# 9. Validation (docs/spec.md §14)


def rotation_about_z(angle):
    return ref.rotation_J1([0.0, 0.0, 0.0, 0.0, 0.0, angle])


BAD = [
    ("imu", "gyro_noise_density", -0.1),
    ("imu", "accel_noise_density", -0.1),
    ("imu", "gyro_bias_turn_on", -0.1),
    ("imu", "accel_bias_instability", -0.1),
    ("imu", "gyro_bias_correlation_time", -1.0),
    ("imu", "accel_bias_random_walk", -0.1),
    ("ahrs", "attitude_noise_std", [0.0, -0.1, 0.0]),
    ("ahrs", "heading_random_walk", -0.1),
    ("dvl", "noise_std", -0.01),
    ("dvl", "noise_proportional", -0.01),
    ("dvl", "outlier_std", -1.0),
    ("dvl", "dropout_rate", -1.0),
    ("depth", "noise_std", -0.01),
    ("usbl", "noise_std", -0.1),
    ("usbl", "noise_range_fraction", -0.01),
    ("dvl", "min_rate", -1.0),
    ("dvl", "outlier_probability", 1.5),
    ("usbl", "dropout_probability", 1.01),
    ("usbl", "outlier_probability", 2.0),
    ("imu", "rotation", np.diag([1.0, 1.0, -1.0])),  # a reflection
    ("dvl", "rotation", -np.eye(3)),  # a reflection (det -1)
    ("imu", "rotation", np.array([[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])),
    ("dvl", "rotation", 1.001 * rotation_about_z(0.3)),  # not orthogonal
    ("imu", "rotation", rotation_about_z(0.3) + 1e-7),  # R^T R - I of 1e-7 > 1e-9
]
BAD += [(name, "rate", -10.0) for name in SENSORS]
BAD += [(name, "rate", 300.0) for name in SENSORS]  # 1 / (300 h) = 3.33 steps
BAD += [(name, "latency", 0.0015) for name in SENSORS]  # 1.5 steps
BAD += [(name, "latency", -0.001) for name in SENSORS]


@pytest.mark.parametrize("sensor, field, value", BAD, ids=lambda v: str(v)[:12])
def test_bad_setting_is_refused_naming_the_field(sensor, field, value):
    s = rest_scenario(0.1)
    getattr(s.sensors, sensor).rate = 100.0
    setattr(getattr(s.sensors, sensor), field, value)
    name = f"sensors.{sensor}.{field}"
    with pytest.raises(ValueError) as error:
        af.simulate(s, Hold())
    assert names_field(str(error.value), name), str(error.value)
    with pytest.raises(ValueError) as error:
        s.sensors.validate(DT)
    assert names_field(str(error.value), name), str(error.value)


def test_rate_must_give_a_whole_number_within_1e_9():
    """docs/spec.md §14 "Sample times": n = 1/(f h) must be a whole number within 1e-9, else
    ValueError naming the rate (as auvfunnel.reference_navigation.sample_period_steps reads
    it). Here n = 100 + 5e-8: off by 5e-8 > 1e-9, but within the relative 1e-9 * max(1, n)."""
    s = rest_scenario(0.1)
    s.sensors.imu.rate = 1.0 / ((100.0 + 5e-8) * DT)
    assert abs(1.0 / (s.sensors.imu.rate * DT) - 100.0) > 1e-8
    with pytest.raises(ValueError) as error:
        s.sensors.validate(DT)
    assert names_field(str(error.value), "sensors.imu.rate"), str(error.value)


def test_whole_settings_within_rounding_are_accepted():
    s = rest_scenario(0.1)
    s.sensors.imu.rate, s.sensors.imu.latency = 1.0 / 0.003, 0.003  # 3 steps, 3 steps
    s.sensors.usbl.rate, s.sensors.usbl.latency = 1.0 / 0.007, 0.007
    s.sensors.imu.rotation = rotation_about_z(1.0) @ MOUNT_ROTATION
    s.sensors.validate(DT)
    r = run_at_rest(s)
    assert np.array_equal(r.sensor_samples("imu").t, np.arange(34) * 3 * DT)


def test_sensors_refuse_the_continuous_mode():
    s = af.paper_scenario(1)
    s.duration = 0.1
    assert s.control_period == 0.0
    s.sensors.depth.rate = 10.0
    with pytest.raises(ValueError) as error:
        af.simulate(s, "pd")
    assert "control_period" in str(error.value) and "sensors" in str(error.value)
    s.control_period = 0.05
    assert af.simulate(s, "pd").finished
    s.control_period = 0.0
    s.sensors = af.SensorSuite()
    assert af.simulate(s, "pd").finished  # no sensor on: the continuous mode is fine


# ---------------------------------------------------------------------------------------------
# 10. Presets


def test_presets_validate_and_have_their_rates():
    """The presets' values of the tables of docs/navigation.md "The presets"."""
    deg = math.pi / 180.0
    blue, work = af.SensorSuite.bluerov2(), af.SensorSuite.work_class()
    for suite in (blue, work):
        suite.validate(DT)
        assert suite.any()
    assert af.SensorSuite().any() is False
    assert (blue.imu.rate, blue.ahrs.rate, blue.depth.rate, blue.usbl.rate) == (100, 50, 20, 1)
    assert steps_of(blue.dvl.rate) == 67  # 15 Hz near the bottom as 67 ms on the 1 ms grid
    assert (blue.dvl.min_rate, blue.dvl.rate_altitude) == (2.0, 50.0)
    assert (blue.dvl.min_altitude, blue.dvl.max_altitude) == (0.05, 50.0)
    assert (blue.dvl.noise_std, blue.dvl.noise_proportional) == (0.002, 0.01)
    assert np.array_equal(blue.dvl.position, [-0.1, 0.0, 0.15])
    assert blue.depth.noise_std == 0.01
    assert blue.imu.gyro_noise_density == pytest.approx(0.004 * deg)
    assert blue.imu.accel_noise_density == pytest.approx(100e-6 * 9.81)
    assert np.allclose(blue.ahrs.attitude_noise_std, np.array([0.1, 0.1, 2.0]) * deg)
    assert (blue.usbl.noise_std, blue.usbl.noise_range_fraction) == (0.1, 0.01)
    assert (blue.usbl.latency, blue.usbl.dropout_probability) == (0.1, 0.05)
    assert (work.imu.rate, work.ahrs.rate, work.depth.rate, work.usbl.rate) == (200, 50, 10, 1)
    assert (work.dvl.rate, work.dvl.min_rate, work.dvl.rate_altitude) == (5.0, 1.0, 90.0)
    assert (work.dvl.min_altitude, work.dvl.max_altitude) == (0.7, 90.0)
    assert (work.dvl.noise_std, work.dvl.noise_proportional) == (0.001, 0.002)
    assert work.imu.gyro_noise_density == pytest.approx(0.005 * deg / 60.0)  # 0.005 deg/sqrt(h)
    assert (work.usbl.noise_std, work.usbl.noise_range_fraction) == (0.05, 0.002)
    assert (work.usbl.latency, work.usbl.dropout_probability) == (0.2, 0.02)
    for suite in (blue, work):
        for name in ("imu", "dvl"):
            assert np.array_equal(getattr(suite, name).rotation, np.eye(3)), name


@pytest.mark.parametrize("preset", ["bluerov2", "work_class"])
def test_presets_run_at_their_rates(preset):
    s = rest_scenario(4.0)
    s.sensors = getattr(af.SensorSuite, preset)()
    s.environment.seabed_depth = 20.0
    r = run_at_rest(s)
    suite = s.sensors
    for name in ("imu", "ahrs", "depth", "usbl"):
        k = np.rint(r.sensor_samples(name).t / DT).astype(int)
        assert np.all(np.diff(k) == steps_of(getattr(suite, name).rate)), name
    dvl = suite.dvl
    x = r.sensor_samples("dvl")
    a = 20.0 - REST[2] - dvl.position[2]
    T = 1 / dvl.rate + (1 / dvl.min_rate - 1 / dvl.rate) * min(a / dvl.rate_altitude, 1.0)
    assert np.all(np.diff(np.rint(x.t / DT)) == math.ceil(T / DT - 1e-9))
    assert x.valid.all()
