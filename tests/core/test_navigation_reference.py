"""Tests of the plain-NumPy reference of the sensors and the navigation filter
(``auvfunnel.reference_navigation``, docs/spec.md §14-15).

Independent checks: rotations against ``auvfunnel.reference.rotation_J1``; the IMU's specific
force against a finite difference of the mount's NED position along an integrated trajectory;
the Jacobians of the update table and the propagation's F against central finite differences
of the models through the error-state injection; the filter's consistency by the average NEES
of Monte Carlo runs against its chi-square bounds; the handling of delayed USBL fixes against
the same fixes delivered without delay.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import scipy.integrate
import scipy.stats

from auvfunnel import reference as ref
from auvfunnel import reference_navigation as nav

# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------


def rot(vector):
    """Rotation matrix of a rotation vector."""
    return nav.rodrigues(np.asarray(vector, dtype=float))


def suite(dt):
    """A plausible sensor suite with all five sensors on and its filter settings (NEES-friendly:
    no scale errors, offsets, outliers, dropouts, heading random walk or Gauss-Markov biases,
    which the filter does not model)."""
    sensors, settings = nav.default_test_parameters()  # every sensor off: the template
    on = {
        "imu": dict(
            rate=1.0 / dt,
            position=np.array([0.3, 0.05, 0.1]),
            rotation=rot([0.0, 0.0, math.pi / 2]),
            gyro_noise_density=2e-4,
            gyro_bias_turn_on=5e-4,
            gyro_bias_random_walk=2e-5,
            accel_noise_density=2e-3,
            accel_bias_turn_on=0.02,
            accel_bias_random_walk=2e-4,
        ),
        "ahrs": dict(rate=5.0, attitude_noise_std=np.array([0.01, 0.01, 0.02])),
        "dvl": dict(
            rate=5.0,
            rate_altitude=50.0,
            position=np.array([0.5, 0.0, 0.3]),
            rotation=rot([0.0, 0.0, math.pi / 4]),
            noise_std=0.01,
            min_altitude=0.5,
            max_altitude=200.0,
        ),
        "depth": dict(rate=5.0, position=np.array([-0.2, 0.0, 0.0]), noise_std=0.05),
        "usbl": dict(
            rate=1.0,
            latency=0.2,
            position=np.array([0.0, 0.0, -0.3]),
            noise_std=0.2,
            noise_range_fraction=0.002,
        ),
    }
    for name, fields in on.items():
        vars(getattr(sensors, name)).update(fields)
    sensors.seed = 1
    settings.initial_position_std = np.array([1.0, 1.0, 0.3])
    settings.initial_attitude_std = np.array([0.02, 0.02, 0.05])
    return sensors, settings


class TurningTruth:
    """Level vehicle at constant body velocity nu1 with constant yaw rate r (exact pose)."""

    def __init__(self, dt, p0=(50.0, 30.0, 20.0), psi0=0.3, nu1=(1.0, 0.1, 0.0), r=0.02):
        self.dt, self.p0, self.psi0 = dt, np.array(p0), psi0
        self.nu1, self.r = np.array(nu1), r

    def __call__(self, k):
        t = k * self.dt
        psi = self.psi0 + self.r * t
        ds, dc = math.sin(psi) - math.sin(self.psi0), math.cos(psi) - math.cos(self.psi0)
        integral = np.array([[ds, dc], [-dc, ds]]) / self.r  # int_0^t Rz(psi(s)) ds (2x2)
        xy = self.p0[:2] + integral @ self.nu1[:2]
        q = np.array([xy[0], xy[1], self.p0[2] + self.nu1[2] * t, 0.0, 0.0, psi])
        return q, np.r_[self.nu1, 0.0, 0.0, self.r], np.zeros(6)


def true_state(truth, k, imu_bias):
    """The 17-vector state of the truth at step k (imu_bias: gyro 3, accel 3 of that sample; the
    suites here have no heading random walk: b_psi = 0)."""
    q, nu, _ = truth(k)
    R = ref.rotation_J1(q)
    return nav.make_state(q[:3], R @ nu[:3], nav.quat_from_euler(q[3:]), imu_bias[3:], imu_bias[:3])


def initial_filter_state(truth, sensors, settings, rng):
    """The true initial state plus an error drawn from P0 (p, v, theta; biases start at 0)."""
    x_true = true_state(truth, 0, np.zeros(6))
    std = np.sqrt(np.diag(nav.initial_covariance(settings, sensors.imu)))
    return nav.inject(x_true, np.r_[std[:9] * rng.standard_normal(9), np.zeros(7)])


def nees_series(result, truth, samples):
    """NEES e^T P^-1 e of each output (e the error state of the truth w.r.t. the estimate)."""
    values = []
    for i, k in enumerate(result["steps"]):
        x_est = nav.make_state(
            result["p"][i],
            result["v"][i],
            result["quaternion"][i],
            result["bias_accel"][i],
            result["bias_gyro"][i],
            result["heading_bias"][i],
        )
        e = nav.error_state(true_state(truth, k, samples["imu"]["bias"][k]), x_est)
        # b_psi is the known 0 here (no heading random walk): the other 15 states
        values.append(float(e[:15] @ np.linalg.solve(result["P"][i][:15, :15], e[:15])))
    return np.array(values)


def random_state(rng):
    x = nav.make_state(
        rng.normal(size=3) * 10,
        rng.normal(size=3),
        nav.quat_from_euler([0.3, -0.4, 2.0] + 0.1 * rng.normal(size=3)),
        0.05 * rng.normal(size=3),
        0.01 * rng.normal(size=3),
    )
    return x


def numerical_jacobian(fun, x, size=nav.ERROR_SIZE, step=1e-6):
    """Central finite difference of fun(x (+) dx) w.r.t. the error state dx."""
    columns = []
    for i in range(size):
        dx = np.zeros(nav.ERROR_SIZE)
        dx[i] = step
        columns.append((fun(nav.inject(x, dx)) - fun(nav.inject(x, -dx))) / (2 * step))
    return np.array(columns).T


# ---------------------------------------------------------------------------
# quaternions
# ---------------------------------------------------------------------------


def test_quaternion_euler_round_trip_and_rotation_J1():
    rng = np.random.default_rng(0)
    for _ in range(200):
        euler = np.array(
            [rng.uniform(-math.pi, math.pi), rng.uniform(-1.5, 1.5), rng.uniform(-math.pi, math.pi)]
        )
        quat = nav.quat_from_euler(euler)
        assert abs(np.linalg.norm(quat) - 1.0) < 1e-15
        R = nav.quat_to_rotation(quat)
        np.testing.assert_allclose(R, ref.rotation_J1(np.r_[0, 0, 0, euler]), atol=1e-14)
        np.testing.assert_allclose(nav.quat_to_euler(quat), euler, atol=1e-12)
        np.testing.assert_allclose(nav.rotation_to_euler(R), euler, atol=1e-12)
        # product <-> matrix product; Exp <-> Rodrigues; Log inverts Exp
        other = nav.quat_from_euler(rng.uniform(-1, 1, 3))
        np.testing.assert_allclose(
            nav.quat_to_rotation(nav.quat_multiply(quat, other)),
            R @ nav.quat_to_rotation(other),
            atol=1e-14,
        )
        phi = rng.normal(size=3)
        np.testing.assert_allclose(
            nav.quat_to_rotation(nav.quat_exp(phi)), nav.rodrigues(phi), atol=1e-14
        )
        phi_short = phi / np.linalg.norm(phi) * rng.uniform(0, 3.1)  # Log: angle in [0, pi]
        np.testing.assert_allclose(nav.quat_log(nav.quat_exp(phi_short)), phi_short, atol=1e-12)
    # the local perturbation q (x) Exp(dtheta) rotates about body axes: R Exp(dtheta)
    quat = nav.quat_from_euler([0.1, 0.2, 0.3])
    dtheta = np.array([0.0, 0.0, 0.5])
    np.testing.assert_allclose(
        nav.quat_to_rotation(nav.quat_multiply(quat, nav.quat_exp(dtheta))),
        nav.quat_to_rotation(quat) @ nav.rodrigues(dtheta),
        atol=1e-14,
    )
    # first-order forms below |phi| < 1e-12 (docs/spec.md §15)
    tiny = np.array([3e-13, -2e-13, 1e-13])
    np.testing.assert_array_equal(nav.quat_exp(tiny), np.r_[1.0, tiny / 2])
    np.testing.assert_array_equal(nav.rodrigues(tiny), np.eye(3) + ref.skew(tiny))
    # wrap to (-pi, pi]
    assert nav.wrap_angle(math.pi) == math.pi
    assert nav.wrap_angle(-math.pi) == math.pi
    assert abs(nav.wrap_angle(3 * math.pi / 2) + math.pi / 2) < 1e-15


# ---------------------------------------------------------------------------
# sensor models (docs/spec.md §14)
# ---------------------------------------------------------------------------


def test_imu_at_rest_level_reads_minus_g():
    sensors, _ = suite(0.02)
    imu = sensors.imu
    omega_s, f_s = nav.imu_true(np.r_[1, 2, 3, 0, 0, 0.7], np.zeros(6), np.zeros(6), imu)
    np.testing.assert_allclose(omega_s, 0.0, atol=0)
    np.testing.assert_allclose(imu.rotation @ f_s, [0, 0, -9.81], atol=1e-15)
    identity = copy.copy(imu)
    identity.rotation = np.eye(3)
    _, f_s = nav.imu_true(np.r_[1, 2, 3, 0, 0, 0.7], np.zeros(6), np.zeros(6), identity)
    np.testing.assert_allclose(f_s, [0, 0, -9.81], atol=1e-15)


def test_imu_rotating_vehicle_shows_centripetal_lever_arm_term():
    sensors, _ = suite(0.02)
    imu = copy.copy(sensors.imu)
    imu.rotation, imu.position = np.eye(3), np.array([1.5, 0.0, 0.0])
    r = 0.4
    omega_s, f_s = nav.imu_true(np.zeros(6), np.r_[0, 0, 0, 0, 0, r], np.zeros(6), imu)
    np.testing.assert_allclose(omega_s, [0, 0, r], atol=1e-15)
    np.testing.assert_allclose(f_s, [-(r**2) * 1.5, 0.0, -9.81], atol=1e-14)


def test_imu_specific_force_against_finite_difference_of_the_mount():
    """f_s = R_s^T R^T (d^2/dt^2 (p + R r) - g_n) along an integrated trajectory with every
    term of docs/spec.md §14.1 nonzero (omega x nu1, omega_dot x r, the centripetal term)."""
    sensors, _ = suite(0.02)
    imu = sensors.imu

    def nu_of(t):
        return np.array(
            [
                1 + 0.1 * math.sin(t),
                0.2 * math.cos(t),
                0.1,
                0.05 * math.sin(2 * t),
                0.04 * math.cos(t),
                0.1 + 0.02 * t,
            ]
        )

    def nu_dot_of(t):
        return np.array(
            [
                0.1 * math.cos(t),
                -0.2 * math.sin(t),
                0,
                0.1 * math.cos(2 * t),
                -0.04 * math.sin(t),
                0.02,
            ]
        )

    q0 = np.array([1.0, 2.0, 3.0, 0.1, -0.2, 0.5])
    sol = scipy.integrate.solve_ivp(
        lambda t, q: ref.kinematics_J(q) @ nu_of(t),
        (0.0, 2.5),
        q0,
        method="DOP853",
        rtol=1e-13,
        atol=1e-13,
        dense_output=True,
    )

    def mount(t):
        q = sol.sol(t)
        return q[:3] + ref.rotation_J1(q) @ imu.position

    t, h = 2.0, 1e-3
    accel = (mount(t + h) - 2 * mount(t) + mount(t - h)) / h**2
    q = sol.sol(t)
    R = ref.rotation_J1(q)
    expected = imu.rotation.T @ R.T @ (accel - np.array([0, 0, imu.gravity]))
    omega_s, f_s = nav.imu_true(q, nu_of(t), nu_dot_of(t), imu)
    np.testing.assert_allclose(f_s, expected, atol=2e-6)
    np.testing.assert_allclose(omega_s, imu.rotation.T @ nu_of(t)[3:], atol=1e-15)


def test_sensor_models_and_generator_rules():
    dt = 0.02
    sensors, _ = suite(dt)
    dvl, usbl = sensors.dvl, sensors.usbl
    q = np.array([10.0, -5.0, 20.0, 0.1, -0.05, 1.0])
    nu = np.array([1.0, 0.2, 0.1, 0.01, 0.02, 0.05])
    np.testing.assert_allclose(
        nav.dvl_true(q, nu, dvl), dvl.rotation.T @ (nu[:3] + np.cross(nu[3:], dvl.position))
    )
    z_m = 20.0 + (ref.rotation_J1(q) @ dvl.position)[2]
    assert nav.dvl_altitude(q, dvl, 100.0) == pytest.approx(100.0 - z_m, abs=1e-13)
    p_m, rho = nav.usbl_true(q, usbl)
    np.testing.assert_allclose(p_m, q[:3] + ref.rotation_J1(q) @ usbl.position)
    assert rho == pytest.approx(np.linalg.norm(p_m))
    assert nav.usbl_delay_steps(rho, usbl, dt) == math.ceil((rho / 1500 + 0.2) / dt - 1e-9)
    assert nav.usbl_delay_steps(0.0, usbl, dt) == 10  # 0.2 s exactly: no extra step
    np.testing.assert_allclose(
        nav.ahrs_true(np.r_[0, 0, 0, 0.1, 0.2, 4.0]), [0.1, 0.2, 4.0 - 2 * math.pi]
    )
    # altitude-dependent DVL period: 1/f at a = 0, 1/f_min above a_r, 1/f_min without bottom
    slow = copy.copy(dvl)
    slow.min_rate, slow.rate_altitude = 1.0, 50.0
    assert nav.dvl_period(0.0, slow, dt) == 10
    assert nav.dvl_period(25.0, slow, dt) == 30  # (0.2 + 0.8 / 2) s = 30 steps
    assert nav.dvl_period(80.0, slow, dt) == 50
    assert nav.dvl_period(math.inf, slow, dt) == 50
    assert nav.dvl_period(0.0, dvl, dt) == 10
    with pytest.raises(ValueError, match="rate"):
        nav.sample_period_steps(3.0, dt, "ahrs.rate")

    # generator: rates, latencies, the DVL lock window, the USBL delay, invalid values 0
    truth = TurningTruth(dt, p0=(50.0, 30.0, 20.0))
    sensors.ahrs.latency = 0.04
    sensors.usbl.dropout_probability = 0.3
    samples = nav.generate_samples(truth, sensors, 100.0, dt, 10.0, np.random.default_rng(3))
    assert len(samples["imu"]["t"]) == 500 and len(samples["ahrs"]["t"]) == 50
    np.testing.assert_allclose(samples["ahrs"]["arrival"] - samples["ahrs"]["t"], 0.04, atol=1e-12)
    assert len(samples["dvl"]["t"]) == 50 and samples["dvl"]["valid"].all()
    u = samples["usbl"]
    assert len(u["t"]) == 10 and 0 < u["valid"].sum() < 10
    assert np.all(u["value"][~u["valid"]] == 0.0)
    for i, t in enumerate(u["t"]):
        _, rho = nav.usbl_true(truth(round(t / dt))[0], usbl)
        assert u["arrival"][i] == pytest.approx(t + nav.usbl_delay_steps(rho, usbl, dt) * dt)
    # no lock below min_altitude (seabed 20.5 m: altitude of the mount about 0.2 m)
    samples = nav.generate_samples(truth, sensors, 20.5, dt, 2.0, np.random.default_rng(3))
    assert not samples["dvl"]["valid"].any() and np.all(samples["dvl"]["value"] == 0.0)
    # a dropout starts at the first sample (rate huge) and lasts 1 s: 5 invalid samples, then
    # a new one starts at once
    drop = copy.deepcopy(sensors)
    drop.dvl.dropout_rate, drop.dvl.dropout_duration = 1e9, 1.0
    valid = nav.generate_samples(truth, drop, 100.0, dt, 2.0, np.random.default_rng(3))["dvl"][
        "valid"
    ]
    assert not valid.any()
    drop.dvl.dropout_rate = 0.0
    # the altitude-dependent period in the generator
    slow_suite = copy.deepcopy(sensors)
    slow_suite.dvl.min_rate, slow_suite.dvl.rate_altitude = 1.0, 50.0
    t_dvl = nav.generate_samples(truth, slow_suite, 45.0, dt, 5.0, np.random.default_rng(3))["dvl"][
        "t"
    ]
    altitude = 45.0 - (20.0 + (ref.rotation_J1(truth(0)[0]) @ slow_suite.dvl.position)[2])
    assert round((t_dvl[1] - t_dvl[0]) / dt) == nav.dvl_period(altitude, slow_suite.dvl, dt)


# ---------------------------------------------------------------------------
# Jacobians (docs/spec.md §15)
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("sensor", ["depth", "dvl", "ahrs", "usbl"])
def test_update_jacobians_against_finite_differences(sensor):
    """Each H of the update table against a central difference of h(x (+) dx)."""
    rng = np.random.default_rng(5)
    sensors, _ = suite(0.02)
    for name in ("depth", "dvl", "usbl"):
        getattr(sensors, name).position = rng.normal(size=3)
    sensors.imu.rotation = rot(rng.normal(size=3))
    sensors.imu.position = rng.normal(size=3)
    sensors.dvl.rotation = rot(rng.normal(size=3))
    imu_sample = np.r_[0.3, -0.2, 0.5, 0.1, 0.2, -9.7]
    y = np.array([0.5, 0.1, -0.2])
    for _ in range(5):
        x = random_state(rng)
        if sensor == "depth":
            model = lambda x: nav.depth_model(x, sensors.depth)  # noqa: E731
        elif sensor == "dvl":
            model = lambda x: nav.dvl_model(x, y, imu_sample, sensors.imu, sensors.dvl)  # noqa: E731
        elif sensor == "ahrs":
            # with a heading random walk: the heading offset's column is 1 (else the known 0)
            sensors.ahrs.heading_random_walk = 0.002
            model = lambda x: nav.ahrs_model(x, sensors.ahrs)  # noqa: E731
        else:
            model = lambda x: nav.usbl_model(x, sensors.usbl)  # noqa: E731
        _h, H, N = model(x)
        numerical = numerical_jacobian(lambda x: model(x)[0], x)  # noqa: B023
        np.testing.assert_allclose(H, numerical, rtol=0, atol=1e-7 * max(1.0, np.abs(H).max()))
        assert N.shape == (len(_h), len(_h))


def exact_transition(x, imu_sample, dt, imu):
    """The exact first-order error transition of the nominal propagation of docs/spec.md §15
    (what the printed F approximates): F plus the dt^2 terms of the position row, the lever-arm
    term of f' in the velocity row and the right Jacobian of Exp in the attitude row."""
    Rs, r = imu.rotation, imu.position
    omega = nav.imu_omega(x, imu_sample, imu)
    f_prime = Rs @ (imu_sample[3:] - x[nav.SL_BA]) - np.cross(omega, np.cross(omega, r))
    R = nav.quat_to_rotation(x[nav.SL_Q])
    # d f' / d b_g, with omega = R_s (omega_tilde - b_g)
    dfp_dbg = -(ref.skew(np.cross(omega, r)) + ref.skew(omega) @ ref.skew(r)) @ Rs
    phi = omega * dt
    a = np.linalg.norm(phi)
    S = ref.skew(phi)
    right_jacobian = np.eye(3) - (1 - math.cos(a)) / a**2 * S + (a - math.sin(a)) / a**3 * S @ S
    # the specific force is rotated with the attitude of the interval's middle, R Exp(omega dt/2)
    M = nav.rodrigues(0.5 * phi)
    F = nav.propagation_jacobian(x, imu_sample, dt, imu)
    F[0:3, 6:9] = -0.5 * R @ ref.skew(M @ f_prime) * dt**2
    F[0:3, 9:12] = -0.5 * R @ M @ Rs * dt**2
    F[0:3, 12:15] = 0.5 * R @ M @ dfp_dbg * dt**2
    F[3:6, 6:9] = -R @ ref.skew(M @ f_prime) * dt
    F[3:6, 9:12] = -R @ M @ Rs * dt
    F[3:6, 12:15] = R @ M @ dfp_dbg * dt
    F[6:9, 12:15] = -right_jacobian @ Rs * dt
    return F


# blocks of F (rows, columns) where the printed F differs from the exact linearisation
P_ROWS, V_ROWS, TH_ROWS = slice(0, 3), slice(3, 6), slice(6, 9)
TH_COLS, BA_COLS, BG_COLS = slice(6, 9), slice(9, 12), slice(12, 15)
APPROXIMATE_BLOCKS = [
    (V_ROWS, TH_COLS),  # -R S(f') dt for -R S(Exp(omega dt/2) f') dt (second order)
    (V_ROWS, BA_COLS),  # -R R_s dt for -R Exp(omega dt/2) R_s dt (second order)
    (P_ROWS, TH_COLS),  # -R S(f') dt^2/2 dropped (second order)
    (P_ROWS, BA_COLS),  # -R R_s dt^2/2 dropped (second order)
    (P_ROWS, BG_COLS),  # R df'/db_g dt^2/2 dropped (second order)
    (V_ROWS, BG_COLS),  # R df'/db_g dt dropped: first order, where r != 0 (the lever arm)
    (TH_ROWS, BG_COLS),  # -J_r(omega dt) R_s dt approximated by -R_s dt
]


def test_propagation_F_against_finite_differences():
    """F of docs/spec.md §15 against a central difference of the nominal propagation through the
    injection. Outside APPROXIMATE_BLOCKS it matches to round-off. The printed F (reported)
    drops the dt^2/2 terms of the position row, the dependence of f' = f - omega x (omega x r)
    on b_g (first order in dt where the IMU has a lever arm) and the right Jacobian of
    Exp(omega dt) in the attitude row; with them (``exact_transition``) F matches everywhere."""
    rng = np.random.default_rng(7)
    sensors, _ = suite(0.02)
    imu = sensors.imu
    imu.position = np.array([0.8, -0.4, 0.3])
    imu.rotation = rot([0.2, -0.3, 1.0])
    dt = 0.05
    for _ in range(4):
        x = random_state(rng)
        imu_sample = np.r_[rng.normal(size=3) * 0.5, rng.normal(size=3) + [0, 0, -9.81]]
        x_next = nav.propagate_nominal(x, imu_sample, dt, imu)
        numerical = numerical_jacobian(
            lambda x: nav.error_state(nav.propagate_nominal(x, imu_sample, dt, imu), x_next),  # noqa: B023
            x,
        )
        exact = exact_transition(x, imu_sample, dt, imu)
        # (the b_g columns of the p and v rows also depend on omega through Exp(omega dt/2),
        # which exact_transition leaves out: second order, compared by size below)
        exact_mask = np.ones((nav.ERROR_SIZE, nav.ERROR_SIZE), dtype=bool)
        exact_mask[0:6, 12:15] = False
        np.testing.assert_allclose(exact[exact_mask], numerical[exact_mask], rtol=0, atol=2e-8)
        F = nav.propagation_jacobian(x, imu_sample, dt, imu)
        mask = np.ones((nav.ERROR_SIZE, nav.ERROR_SIZE), dtype=bool)
        for rs, cs in APPROXIMATE_BLOCKS:
            mask[rs, cs] = False
        np.testing.assert_allclose(F[mask], numerical[mask], rtol=0, atol=2e-8)
        # position row: the printed zeros against terms of order dt^2
        omega = nav.imu_omega(x, imu_sample, imu)
        assert np.abs(numerical[P_ROWS, 6:15]).max() < dt**2 * 12.0
        assert np.abs(numerical[P_ROWS, TH_COLS]).max() > 1e-3  # |f'| dt^2 / 2 ~ 0.01
        # velocity row, b_g: the printed 0 against R df'/db_g dt (|omega| |r| dt)
        assert np.all(F[V_ROWS, BG_COLS] == 0.0)
        size = np.abs(numerical[V_ROWS, BG_COLS]).max()
        assert 0.05 * dt * np.linalg.norm(omega) < size < 4 * dt * np.linalg.norm(omega)
        # attitude row, b_g: agrees to first order (relative difference of order |omega| dt)
        block = numerical[TH_ROWS, BG_COLS]
        relative = np.linalg.norm(F[TH_ROWS, BG_COLS] - block) / np.linalg.norm(block)
        assert relative < np.linalg.norm(omega) * dt


def test_update_injection_reset_and_gate():
    """One update by hand: Joseph form then symmetrised, injection, reset G P G^T; the gate."""
    rng = np.random.default_rng(11)
    sensors, _ = suite(0.02)
    x = random_state(rng)
    n = nav.ERROR_SIZE
    A = rng.normal(size=(n, n))
    P = A @ A.T * 1e-3 + np.eye(n) * 1e-3
    h, H, N = nav.usbl_model(x, sensors.usbl)
    y = h + np.array([0.3, -0.2, 0.1])
    x_new, P_new, eps, nis, accepted = nav.ekf_update(x, P, y, h, H, N, math.inf)
    S = H @ P @ H.T + N
    K = P @ H.T @ np.linalg.inv(S)
    dx = K @ (y - h)
    joseph = (np.eye(n) - K @ H) @ P @ (np.eye(n) - K @ H).T + K @ N @ K.T
    G = np.eye(n)
    G[6:9, 6:9] = np.eye(3) - ref.skew(dx[6:9] / 2)
    np.testing.assert_allclose(P_new, G @ ((joseph + joseph.T) / 2) @ G.T, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(x_new, nav.inject(x, dx), rtol=1e-12, atol=1e-15)
    assert accepted and nis == pytest.approx((y - h) @ np.linalg.solve(S, y - h), rel=1e-12)
    np.testing.assert_allclose(eps, y - h)
    threshold = nav.gate_threshold(0.999, 3)
    assert threshold == pytest.approx(scipy.stats.chi2.ppf(0.999, 3))
    assert nav.gate_threshold(1.0, 3) == math.inf
    x_same, P_same, _, nis, accepted = nav.ekf_update(x, P, y, h, H, N, nis * 0.999)
    assert not accepted and x_same is x and P_same is P
    # the heading innovation is wrapped
    h, H, N = nav.ahrs_model(x, sensors.ahrs)
    y = h + np.array([0.0, 0.0, 2 * math.pi - 0.01])
    _, _, eps, _, _ = nav.ekf_update(x, P, y, h, H, N, math.inf, heading_index=2)
    assert eps[2] == pytest.approx(-0.01, abs=1e-12)


# ---------------------------------------------------------------------------
# filter runs
# ---------------------------------------------------------------------------

NEES_RUNS = 20
NEES_DT = 0.04
NEES_DURATION = 20.0


def nees_monte_carlo(runs=NEES_RUNS, dt=NEES_DT, duration=NEES_DURATION):
    """Average NEES over Monte Carlo runs at the output steps (every 0.4 s from 2 s)."""
    sensors, settings = suite(dt)
    truth = TurningTruth(dt)
    steps = np.arange(int(round(2.0 / dt)), int(round(duration / dt)), 10)
    nees = []
    for run in range(runs):
        rng = np.random.default_rng(1000 + run)
        samples = nav.generate_samples(truth, sensors, 100.0, dt, duration, rng)
        x0 = initial_filter_state(truth, sensors, settings, rng)
        result = nav.run_navigation_filter(
            sensors, settings, dt, x0, truth.psi0, samples, steps, _return_covariance=True
        )
        assert result["status"] == "ok"
        nees.append(nees_series(result, truth, samples))
    return np.array(nees)


@pytest.mark.slow
def test_filter_nees_within_chi_square_bounds():
    """Average NEES (15 dof) over 20 Monte Carlo runs of a turning vehicle with all five sensors
    on: within the two-sided 95 % bounds chi2_{15 N}(0.025, 0.975) / N at most output times,
    and its time average within them too."""
    nees = nees_monte_carlo()
    average = nees.mean(axis=0)
    lower = scipy.stats.chi2.ppf(0.025, 15 * NEES_RUNS) / NEES_RUNS
    upper = scipy.stats.chi2.ppf(0.975, 15 * NEES_RUNS) / NEES_RUNS
    inside = np.mean((average >= lower) & (average <= upper))
    print(
        "NEES: mean %.2f, min %.2f, max %.2f, bounds [%.2f, %.2f], inside %.0f %%"
        % (average.mean(), average.min(), average.max(), lower, upper, 100 * inside)
    )
    assert lower <= average.mean() <= upper
    assert inside >= 0.85


def delayed_usbl_case(latency, duration=24.0, dt=0.04):
    """A fast vehicle with a precise, delayed USBL; the other sensors have no latency."""
    sensors, settings = suite(dt)
    sensors.usbl.latency = latency
    sensors.usbl.noise_std, sensors.usbl.noise_range_fraction = 0.05, 0.0
    settings.history_duration = 2.0
    truth = TurningTruth(dt, nu1=(2.0, 0.0, 0.0), r=0.05)
    rng = np.random.default_rng(21)
    samples = nav.generate_samples(truth, sensors, 100.0, dt, duration, rng)
    x0 = initial_filter_state(truth, sensors, settings, rng)
    return sensors, settings, truth, samples, x0


def position_rms(result, truth):
    errors = [result["p"][i] - truth(k)[0][:3] for i, k in enumerate(result["steps"])]
    return float(np.sqrt(np.mean(np.sum(np.square(errors), axis=1))))


def test_delayed_usbl_replay():
    """A USBL fix delayed by ~0.65 s fused at its checkpoint with the replay gives, once it is
    processed, the state of the same fixes delivered without delay; with the replay disabled
    (private switch) the estimate differs, and fusing at the latest state is worse."""
    dt = 0.04
    sensors, settings, truth, samples, x0 = delayed_usbl_case(latency=0.6, dt=dt)
    undelayed = copy.deepcopy(samples)
    undelayed["usbl"]["arrival"] = undelayed["usbl"]["t"].copy()
    delay = samples["usbl"]["arrival"] - samples["usbl"]["t"]
    assert np.all((delay > 0.6) & (delay < 0.7))
    # compare at t = 22.8 s: the fix of 22 s has arrived, the undelayed one of 23 s not yet
    last = int(round(22.8 / dt))
    steps = np.arange(0, last + 1, 5)
    args = (sensors, settings, dt, x0, truth.psi0)
    reference = nav.run_navigation_filter(*args, undelayed, steps)
    delayed = nav.run_navigation_filter(*args, samples, steps)
    for key in ("p", "v", "quaternion", "bias_accel", "bias_gyro", "std"):
        np.testing.assert_allclose(delayed[key][-1], reference[key][-1], rtol=1e-9, atol=1e-12)
    # the fix's innovation at its first fusion is the undelayed one (same prior at its t_m)
    np.testing.assert_allclose(
        delayed["innovations"]["usbl"]["innovation"],
        reference["innovations"]["usbl"]["innovation"],
        rtol=1e-9,
        atol=1e-12,
    )
    no_replay = nav.run_navigation_filter(*args, samples, steps, _delay_mode="no_replay")
    assert np.abs(no_replay["p"][-1] - reference["p"][-1]).max() > 1e-3
    latest = nav.run_navigation_filter(*args, samples, steps, _delay_mode="latest")
    rms_replay, rms_latest = position_rms(delayed, truth), position_rms(latest, truth)
    print(
        "position RMS: replay %.3f m, fused at the latest state %.3f m" % (rms_replay, rms_latest)
    )
    assert rms_latest > 1.5 * rms_replay
    assert delayed["rejected"]["usbl"] == {"gate": 0, "too_old": 0}


def test_too_old_and_not_started():
    """A fix older than the history is rejected as too_old (recorded, not fused); so is a sample
    delivered before the first IMU sample."""
    dt = 0.04
    sensors, settings, truth, samples, x0 = delayed_usbl_case(latency=0.96, duration=8.0, dt=dt)
    settings.history_duration = 0.8
    steps = np.arange(0, int(round(8.0 / dt)))
    result = nav.run_navigation_filter(sensors, settings, dt, x0, truth.psi0, samples, steps)
    rec = result["innovations"]["usbl"]
    n = int(np.sum(samples["usbl"]["arrival"] <= steps[-1] * dt + 1e-9))
    assert len(rec["t"]) == n > 0 and np.all(rec["reason"] == "too_old")
    assert result["rejected"]["usbl"]["too_old"] == n and not rec["accepted"].any()
    assert np.isnan(rec["innovation"]).all()
    late_imu = copy.deepcopy(samples)
    late_imu["imu"]["arrival"] = late_imu["imu"]["arrival"] + 0.2
    result = nav.run_navigation_filter(sensors, settings, dt, x0, truth.psi0, late_imu, steps)
    assert result["innovations"]["ahrs"]["reason"][0] == "too_old"  # before the filter starts
    assert result["innovations"]["ahrs"]["reason"][-1] == "accepted"


def test_dvl_dropout_no_jump_when_lock_returns():
    """A 30 s DVL dropout (invalid samples: neither fused nor recorded) with the other four
    sensors on: when the lock returns its first sample passes the gate and the estimate moves by
    less than 3 sigma of its prior in every component."""
    dt = 0.04
    sensors, settings = suite(dt)
    truth = TurningTruth(dt, nu1=(1.0, 0.2, 0.0), r=0.03)
    rng = np.random.default_rng(31)
    duration = 42.0
    samples = nav.generate_samples(truth, sensors, 100.0, dt, duration, rng)
    dvl = samples["dvl"]
    outage = (dvl["t"] >= 10.0 - 1e-9) & (dvl["t"] < 40.0 - 1e-9)
    dvl["valid"][outage] = False
    dvl["value"][outage] = 0.0
    x0 = initial_filter_state(truth, sensors, settings, rng)
    k_return = int(round(40.0 / dt))
    steps = np.arange(k_return - 1, k_return + 1)
    result = nav.run_navigation_filter(sensors, settings, dt, x0, truth.psi0, samples, steps)
    assert result["status"] == "ok"
    innovations = result["innovations"]["dvl"]
    assert len(innovations["t"]) == int(np.sum(dvl["valid"] & (dvl["t"] <= 40.0 + 1e-9)))
    x_before, x_after = (
        nav.make_state(
            result["p"][i],
            result["v"][i],
            result["quaternion"][i],
            result["bias_accel"][i],
            result["bias_gyro"][i],
        )
        for i in (0, 1)
    )
    sigma = result["std"][0]
    # the velocity has drifted during the outage: its prior std grew well above the DVL's noise
    assert sigma[3:5].min() > 5 * sensors.dvl.noise_std
    # the first sample after the outage is fused
    first = int(np.argmin(np.abs(innovations["t"] - 40.0)))
    assert innovations["t"][first] == pytest.approx(40.0) and innovations["accepted"][first]
    ratio = np.abs(nav.error_state(x_after, x_before)) / sigma
    print(
        "largest jump at the lock's return: %.2f sigma (component %d)"
        % (ratio.max(), ratio.argmax())
    )
    assert ratio.max() < 3.0


def test_navigation_failed_status():
    """A covariance that stops being positive definite ends the run with navigation_failed."""
    dt = 0.04
    sensors, settings = suite(dt)
    truth = TurningTruth(dt)
    samples = nav.generate_samples(truth, sensors, 100.0, dt, 1.0, np.random.default_rng(0))
    x0 = true_state(truth, 0, np.zeros(6))
    args = (dt, x0, truth.psi0, samples, np.arange(20))
    assert nav.run_navigation_filter(sensors, settings, *args)["status"] == "ok"
    # a non-finite Q: the first propagation (step 1) fails
    broken = copy.deepcopy(sensors)
    broken.imu.gyro_noise_density = math.nan
    result = nav.run_navigation_filter(broken, settings, *args)
    assert result["status"] == "navigation_failed"
    assert result["status_time"] == pytest.approx(dt) and result[
        "failure_filter_time"
    ] == pytest.approx(dt)
    assert len(result["p"]) == 1
    # a singular P0 (no position and velocity uncertainty, Q_p = 0): the first accepted update
    # of step 0 fails the Cholesky factorisation
    singular = copy.deepcopy(settings)
    singular.initial_position_std = np.zeros(3)
    singular.initial_velocity_std = np.zeros(3)
    result = nav.run_navigation_filter(sensors, singular, *args)
    assert result["status"] == "navigation_failed" and result["status_time"] == 0.0
    assert len(result["p"]) == 0


def test_output_heading_unwrapped_and_nu():
    """The reported heading is unwrapped from psi0 and nu = (R^T v, omega of the last IMU
    sample)."""
    dt = 0.04
    sensors, settings = suite(dt)
    truth = TurningTruth(dt, psi0=3.0, r=0.3)
    samples = nav.generate_samples(truth, sensors, 100.0, dt, 6.0, np.random.default_rng(2))
    x0 = initial_filter_state(truth, sensors, settings, np.random.default_rng(2))
    steps = np.arange(0, 150)
    result = nav.run_navigation_filter(sensors, settings, dt, x0, truth.psi0, samples, steps)
    psi = result["euler"][:, 2]
    assert psi[-1] > math.pi + 1.0  # passed +pi without a jump
    assert np.abs(np.diff(psi)).max() < 0.1
    np.testing.assert_allclose(psi, 3.0 + 0.3 * steps * dt, atol=0.15)
    np.testing.assert_allclose(result["nu"][:, 5], 0.3, atol=0.01)
    np.testing.assert_allclose(result["nu"][-1, :3], truth.nu1, atol=0.05)


def test_generator_bias_processes_and_imu_only_run():
    """The IMU's Gauss-Markov bias (std sigma_b, lag-1 correlation exp(-T/tau_b)), its random
    walk (variance K^2 t), the scale error and the noise of docs/spec.md §14.1; a filter with the
    IMU alone (the template of ``default_test_parameters``) dead-reckons a vehicle at rest."""
    dt = 0.1
    sensors, settings = nav.default_test_parameters()
    imu = sensors.imu
    imu.rate, imu.gyro_bias_instability, imu.gyro_bias_correlation_time = 10.0, 0.01, 2.0
    imu.accel_bias_random_walk, imu.accel_scale_error = 0.003, np.array([0.0, 0.0, 0.01])
    for name in ("ahrs", "dvl", "depth", "usbl"):
        assert getattr(sensors, name).rate == 0.0

    def at_rest(k):
        return np.array([0.0, 0.0, 5.0, 0.0, 0.0, 0.0]), np.zeros(6), np.zeros(6)

    runs = [
        nav.generate_samples(at_rest, sensors, math.inf, dt, 100.0, np.random.default_rng(seed))
        for seed in range(20)
    ]
    for name in ("ahrs", "dvl", "depth", "usbl"):
        assert len(runs[0][name]["t"]) == 0
    gyro = np.concatenate([run["imu"]["bias"][:, :3] for run in runs])
    assert np.std(gyro) == pytest.approx(0.01, rel=0.1)
    series = runs[0]["imu"]["bias"][:, 0]
    lag1 = np.corrcoef(series[:-1], series[1:])[0, 1]
    assert lag1 == pytest.approx(math.exp(-0.1 / 2.0), abs=0.02)
    accel_final = np.array([run["imu"]["bias"][-1, 3:] for run in runs])
    assert np.std(accel_final) == pytest.approx(0.003 * math.sqrt(99.9), rel=0.2)
    # noiseless here: the readings are (1 + s) f + b exactly
    run = runs[0]["imu"]
    np.testing.assert_allclose(run["value"][:, :3], run["bias"][:, :3], atol=1e-15)
    np.testing.assert_allclose(
        run["value"][:, 3:], [0.0, 0.0, -9.81 * 1.01] + run["bias"][:, 3:], atol=1e-12
    )
    # IMU-only filter from the truth with the true biases: stays near rest (the gyro bias wanders
    # by ~0.01 rad/s: about 0.1 m in 2 s) while its std grows
    x0 = nav.make_state(
        [0, 0, 5.0], np.zeros(3), [1.0, 0, 0, 0], run["bias"][0, 3:], run["bias"][0, :3]
    )
    result = nav.run_navigation_filter(
        sensors, settings, dt, x0, 0.0, {"imu": run}, np.array([0, 10, 20])
    )
    assert result["status"] == "ok" and np.abs(result["p"][-1] - [0, 0, 5.0]).max() < 0.3
    assert np.all(np.diff(result["std"][:, 3:6], axis=0) > 0)
    assert all(len(result["innovations"][name]["t"]) == 0 for name in nav.AIDING_SENSORS)


def test_the_heading_offset_enters_the_ahrs_model_only_with_a_random_walk():
    """h_psi = psi + b_psi with a dpsi/db_psi of 1 where the AHRS has a heading random walk; with
    none b_psi is the known 0 and its column of H is 0 (docs/spec.md §15)."""
    rng = np.random.default_rng(5)
    sensors, _ = suite(0.02)
    x = random_state(rng)
    x[nav.SL_BPSI] = 0.1
    euler = nav.quat_to_euler(x[nav.SL_Q])
    sensors.ahrs.heading_random_walk = 0.002
    h, H, _ = nav.ahrs_model(x, sensors.ahrs)
    assert h[2] == pytest.approx(euler[2] + 0.1, abs=1e-15)
    assert H[2, nav.E_BPSI] == 1.0 and not H[:2, nav.E_BPSI].any()
    sensors.ahrs.heading_random_walk = 0.0
    _, H, _ = nav.ahrs_model(x, sensors.ahrs)
    assert not H[:, nav.E_BPSI].any()
    Q = nav.process_noise(sensors.imu, 0.01, 1.0, sensors.ahrs)
    assert Q[nav.E_BPSI, nav.E_BPSI] == 0.0
    sensors.ahrs.heading_random_walk = 0.002
    Q = nav.process_noise(sensors.imu, 0.01, 1.0, sensors.ahrs)
    assert Q[nav.E_BPSI, nav.E_BPSI] == pytest.approx(0.002**2 * 0.01, rel=1e-12)
