"""Claims of docs/reliability.md and docs/spec.md that no other test checks: the ocean current, the
measurement noise, the weight-norm and observer-rate monitors, the attitude check on the noisy
measured pose, and the desired trajectories (values, velocities and accelerations) against the
NumPy reference, with the table's natural C2 spline and linear extrapolation. Short runs only.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import ref

import auvfunnel as af
from auvfunnel.scenarios import _trajectory_dict

# ------------------------------------------------------------------------------ ocean current


def _current_samples(mean, std, time_constant, h, n, seed=5):
    p = af.EnvironmentParameters()
    p.current_mean, p.current_std = mean, std
    p.current_time_constant, p.seed = time_constant, seed
    env = af.Environment(p)
    out = np.empty((n, 3))
    for k in range(n):
        env.advance(h)
        out[k] = env.current
    return out


def test_current_is_a_gauss_markov_process_with_the_given_statistics():
    """dv = -(v - mean)/T dt + sqrt(2/T) std dW, discretised exactly: stationary mean and std,
    lag-1 correlation exp(-h/T); an axis with std 0 stays at its mean; the first step is the
    mean."""
    mean, std, tc, h, n = np.array([0.3, -0.2, 0.1]), np.array([0.2, 0.05, 0.0]), 0.5, 0.05, 40000
    v = _current_samples(mean, std, tc, h, n)
    assert np.array_equal(v[0], mean)
    assert np.all(v[:, 2] == mean[2])
    rho = math.exp(-h / tc)
    effective = n * (1 - rho) / (1 + rho)  # independent samples' worth
    for i in (0, 1):
        x = v[:, i]
        assert abs(x.mean() - mean[i]) < 4 * std[i] / math.sqrt(effective), i
        assert x.std() == pytest.approx(std[i], rel=0.08), i
        lag1 = np.corrcoef(x[:-1], x[1:])[0, 1]
        assert lag1 == pytest.approx(rho, abs=0.01), i
    # the same seed gives the same current, another seed another
    assert np.array_equal(v, _current_samples(mean, std, tc, h, n))
    assert not np.array_equal(v[:100], _current_samples(mean, std, tc, h, 100, seed=6))


def _drifting_scenario(current):
    """A neutral vehicle with no thrust (PD, zero gains) and no disturbance, moving with the
    water: at rest relative to a constant current."""
    s = af.paper_scenario(1)
    s.duration, s.record_every = 1.0, 10
    v = s.vehicle
    v.inertia = np.diag([215.0, 265.0, 265.0, 40.0, 80.0, 80.0])  # unequal: C(nu) nu != 0
    v.buoyancy = v.weight
    v.center_of_buoyancy = v.center_of_gravity
    s.environment.disturbance_amplitude = np.zeros(6)
    s.environment.current_mean = current
    s.gains.pd.pd_kp = np.zeros(6)
    s.gains.pd.pd_kd = np.zeros(6)
    s.trajectory = af.ConstantTrajectory(np.zeros(6))
    s.q0 = np.array([0.1, -0.2, 0.3, 0.0, 0.0, 0.4])
    rotation = np.asarray(af.rotation_matrix(s.q0))
    s.nu0 = np.concatenate([rotation.T @ current, np.zeros(3)])  # body velocity = the current
    return s


def test_current_enters_coriolis_damping_and_drag_as_relative_velocity():
    current = np.array([0.5, -0.3, 0.1])
    s = _drifting_scenario(current)
    r = af.simulate(s, "pd")
    assert r.finished
    # no relative motion: C(nu_r), D nu_r and u_d(nu_r) all vanish, so the vehicle drifts
    np.testing.assert_allclose(r.nu, np.tile(s.nu0, (len(r.t), 1)), atol=1e-12)
    np.testing.assert_allclose(r.q[:, :3], s.q0[:3] + np.outer(r.t, current), atol=1e-12)
    # without the current the same vehicle is braked by the water
    s.environment.current_mean = np.zeros(3)
    still = af.simulate(s, "pd")
    assert np.linalg.norm(still.nu[-1, :3]) < 0.9 * np.linalg.norm(s.nu0[:3])


# ------------------------------------------------------------------------- measurement noise


def test_measurement_noise_std_per_axis_pose_only_and_seeded():
    p = af.EnvironmentParameters()
    std = np.array([0.1, 0.0, 0.02, 0.0, 0.005, 0.3])
    p.measurement_noise_std, p.seed = std, 11
    env = af.Environment(p)
    draws = []
    for _ in range(20000):
        env.advance(1e-3)
        draws.append(np.array(env.measurement_noise))
    draws = np.array(draws)
    assert draws.shape == (20000, 6)  # the pose (q), six numbers: no velocity is measured
    np.testing.assert_array_equal(draws[:, std == 0], 0.0)
    np.testing.assert_allclose(draws.std(axis=0)[std > 0], std[std > 0], rtol=0.03)
    np.testing.assert_allclose(draws.mean(axis=0), 0.0, atol=0.03 * std.max())
    env.reset()
    env.advance(1e-3)
    assert np.array_equal(env.measurement_noise, draws[0])


def _noisy(std, seed=3):
    s = af.paper_scenario(1)
    s.duration, s.record_every = 0.3, 5
    s.environment.measurement_noise_std = np.full(6, std)
    s.environment.seed = seed
    return s


def test_noise_changes_the_control_not_the_plant_law_and_is_seeded():
    quiet = af.simulate(_noisy(0.0), "nfrlc")
    a, b = af.simulate(_noisy(1e-3), "nfrlc"), af.simulate(_noisy(1e-3), "nfrlc")
    other = af.simulate(_noisy(1e-3, seed=4), "nfrlc")
    assert np.array_equal(a.q, b.q) and np.array_equal(a.tau, b.tau)  # same seed, same run
    assert not np.array_equal(a.tau, other.tau)
    assert not np.array_equal(a.tau, quiet.tau)
    # the noise is on the measured pose: the true pose starts where q0 says
    assert np.array_equal(a.q[0], quiet.q[0])
    # a zero std is the noiseless run, bit for bit, whatever the seed
    assert np.array_equal(af.simulate(_noisy(0.0, seed=99), "nfrlc").tau, quiet.tau)


def test_attitude_check_on_the_noisy_measured_pose():
    """theta(0) 5e-6 below 90 deg is valid (|cos| >= 1e-6), but noise of std 1e-5 on the
    measured pitch soon lands within 1e-6 of it: the run ends singular_attitude, saying it was
    the measured pose."""
    s = _drifting_scenario(np.zeros(3))  # neutral, no thrust: the true pitch stays put
    s.duration = 0.2
    s.q0 = np.array([0.1, 0.1, 0.1, 0.0, math.pi / 2 - 5e-6, 0.0])
    s.nu0 = np.zeros(6)
    s.trajectory = af.ConstantTrajectory(s.q0)
    noise = np.zeros(6)
    noise[4] = 1e-5
    s.environment.measurement_noise_std = noise
    r = af.simulate(s, "pd")
    assert r.status_name == "singular_attitude", r.status.message
    assert "measured" in r.status.message
    s.environment.measurement_noise_std = np.zeros(6)
    assert "measured" not in af.simulate(s, "pd").status.message


# ---------------------------------------------------------------------------------- monitors


def _short(controller_duration=0.5):
    s = af.paper_scenario(1)
    s.duration, s.record_every = controller_duration, 10
    return s


def test_weight_norm_monitor_ends_the_run_and_inf_switches_it_off():
    free = af.simulate(_short(), "nfrlc")
    assert free.finished
    norms = {n: np.max(getattr(free, n)) for n in ("W_norm", "V_norm", "F_norm")}
    s = _short()
    s.monitors.max_weight_norm = 0.5 * max(norms.values())
    r = af.simulate(s, "nfrlc")
    assert r.status_name == "diverged" and "above max_weight_norm" in r.status.message
    assert r.status.value > s.monitors.max_weight_norm
    assert r.t[-1] < free.t[-1]
    # a bound above every norm reached changes nothing; +inf is the default and is off
    s.monitors.max_weight_norm = 2.0 * max(norms.values()) + 1.0
    assert np.array_equal(af.simulate(s, "nfrlc").tau, free.tau)
    assert _short().monitors.max_weight_norm == math.inf


def test_observer_rate_monitor_ends_the_run_and_inf_switches_it_off():
    free = af.simulate(_short(), "nppofc")
    assert free.finished
    s = _short()
    s.monitors.max_observer_rate = 1e-9  # |l2/k_o| is the estimated error rate: far above
    r = af.simulate(s, "nppofc")
    assert r.status_name == "diverged" and "observer peaking" in r.status.message
    assert r.status.value > s.monitors.max_observer_rate
    s.monitors.max_observer_rate = 1e12
    assert np.array_equal(af.simulate(s, "nppofc").tau, free.tau)
    assert _short().monitors.max_observer_rate == math.inf


# ---------------------------------------------------------------------- trajectories vs reference


def _trajectories(rng):
    helix = af.HelixTrajectory()
    helix.radius, helix.angular_rate, helix.center = 2.5, 0.3, np.array([1.0, -2.0, 3.0])
    helix.climb_rate, helix.yaw_rate, helix.yaw_0 = 0.1, -0.2, 0.4
    helix.roll, helix.pitch = 0.05, -0.1
    sinusoid = af.SinusoidTrajectory()
    sinusoid.offset = rng.normal(size=6)
    sinusoid.amplitude = rng.uniform(0.1, 2.0, 6)
    sinusoid.frequency = rng.uniform(-1.0, 2.0, 6)  # a negative frequency is accepted
    sinusoid.phase = rng.uniform(-3.0, 3.0, 6)
    times = np.array([-0.5, 0.2, 1.0, 1.1, 2.5, 4.0])
    table = af.TableTrajectory(times, rng.normal(size=(6, 6)))
    return {
        "helix": helix,
        "constant": af.ConstantTrajectory(rng.normal(size=6)),
        "sinusoid": sinusoid,
        "table": table,
    }


@pytest.mark.parametrize("kind", ["helix", "constant", "sinusoid", "table"])
def test_trajectory_pose_velocity_and_acceleration_match_the_reference(kind):
    rng = np.random.default_rng(7)
    trajectory = _trajectories(rng)[kind]
    spec = _trajectory_dict(trajectory)
    for t in np.concatenate([rng.uniform(-3.0, 8.0, 60), [-0.5, 0.2, 1.1, 4.0]]):
        d = trajectory.evaluate(float(t))
        qd, qd1, qd2 = ref.desired(float(t), spec)
        for ours, theirs, what in ((d.pose, qd, "pose"), (d.velocity, qd1, "velocity")):
            np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-12, err_msg=what)
        np.testing.assert_allclose(d.acceleration, qd2, rtol=1e-11, atol=1e-11)


def test_table_spline_is_natural_c2_and_extrapolates_linearly():
    rng = np.random.default_rng(8)
    times = np.array([0.0, 0.4, 1.5, 2.0, 3.2])
    poses = rng.normal(size=(5, 6))
    table = af.TableTrajectory(times, poses)
    ev = table.evaluate
    for k, t in enumerate(times):
        np.testing.assert_allclose(ev(float(t)).pose, poses[k], atol=1e-14)
    # C2 at the inner knots: value, slope and curvature continuous
    for t in times[1:-1]:
        below, above = ev(float(t) - 1e-9), ev(float(t) + 1e-9)
        np.testing.assert_allclose(below.velocity, above.velocity, atol=1e-6)
        np.testing.assert_allclose(below.acceleration, above.acceleration, atol=1e-6)
    # natural: no curvature at the ends; outside, a straight line with the end slope of the
    # spline (taken just inside the table: at the end itself the line is evaluated)
    for k, inward, outside in ((0, 1.0, times[0] - 2.0), (-1, -1.0, times[-1] + 2.0)):
        end = float(times[k])
        inside = ev(end + inward * 1e-9)
        np.testing.assert_allclose(inside.acceleration, 0.0, atol=1e-6)
        out = ev(float(outside))
        np.testing.assert_allclose(out.acceleration, 0.0, atol=1e-14)
        np.testing.assert_allclose(out.velocity, inside.velocity, atol=1e-6)
        np.testing.assert_allclose(
            out.pose, poses[k] + (outside - end) * np.asarray(inside.velocity), atol=1e-5
        )
    # finite differences of the spline inside agree with its derivatives
    for t in rng.uniform(0.05, 3.15, 20):
        h = 1e-6
        fd_v = (np.asarray(ev(t + h).pose) - np.asarray(ev(t - h).pose)) / (2 * h)
        fd_a = (np.asarray(ev(t + h).velocity) - np.asarray(ev(t - h).velocity)) / (2 * h)
        np.testing.assert_allclose(ev(t).velocity, fd_v, atol=1e-6)
        np.testing.assert_allclose(ev(t).acceleration, fd_a, atol=1e-5)
