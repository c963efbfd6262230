"""The vehicle plant (docs/spec.md §1.1, Eq. 1-4): C++ against the NumPy reference and physics checks."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ref, relative_error

import auvfunnel as af


def _vehicle_dict(v: af.VehicleParameters) -> dict:
    return {
        "inertia": np.array(v.inertia),
        "linear_damping": np.array(v.linear_damping),
        "quadratic_drag": np.array(v.quadratic_drag),
        "weight": v.weight,
        "buoyancy": v.buoyancy,
        "center_of_gravity": np.array(v.center_of_gravity),
        "center_of_buoyancy": np.array(v.center_of_buoyancy),
        "tau_max": np.array(v.tau_max),
        "saturation_ratio": v.saturation_ratio,
    }


def _env_dict(e: af.EnvironmentParameters) -> dict:
    return {
        "disturbance_amplitude": np.array(e.disturbance_amplitude),
        "disturbance_frequency": np.array(e.disturbance_frequency),
        "disturbance_phase": np.array(e.disturbance_phase),
    }


def _general_vehicle(rng) -> af.VehicleParameters:
    """A vehicle with a full symmetric M, off-centre r_g, r_b and W != B."""
    v = af.VehicleParameters()
    a = rng.normal(size=(6, 6))
    v.inertia = np.array(v.inertia) + 5.0 * (a @ a.T)
    d = rng.normal(size=(6, 6))
    v.linear_damping = np.array(v.linear_damping) + d @ d.T
    v.center_of_gravity = rng.normal(0, 0.05, 3)
    v.center_of_buoyancy = rng.normal(0, 0.05, 3)
    v.weight = 1850.0
    v.buoyancy = 1813.0
    return v


@pytest.mark.parametrize("general", [False, True])
def test_accelerations_match_reference(rng, general):
    v = _general_vehicle(rng) if general else af.VehicleParameters()
    plant = af.Vehicle(v)
    vd = _vehicle_dict(v)
    env = _env_dict(af.EnvironmentParameters())
    worst = 0.0
    for _ in range(1000):
        q = np.concatenate([rng.normal(0, 10, 3), rng.uniform(-1.4, 1.4, 3)])
        nu = rng.normal(0, 2, 6)
        tau_s = plant.saturate(rng.normal(0, 400, 6))
        t = rng.uniform(0, 100)
        delta = af.Environment().disturbance(t)
        nu_dot = plant.acceleration(q, nu, tau_s, delta)
        q_dot_ref, nu_dot_ref = ref.plant_derivative(t, q, nu, tau_s, vd, env)
        worst = max(worst, relative_error(nu_dot, nu_dot_ref))
        assert relative_error(af.kinematics_matrix(q) @ nu, q_dot_ref) < 1e-14
        assert relative_error(delta, ref.disturbance(t, env)) < 1e-14
    assert worst < 1e-12, worst


@pytest.mark.slow  # a long run of the NumPy reference: the full suite runs it, not the fast tier
def test_open_loop_run_matches_reference(rng):
    """8 s (8,000 RK4 steps) of the open loop against the NumPy reference, constant and tabulated
    input (20 s took 40 s of the fast tier for the same per-step check)."""
    v = af.VehicleParameters()
    env = af.EnvironmentParameters()
    q0 = np.array([1.0, -2.0, 3.0, 0.3, -0.2, 0.5])
    nu0 = np.array([0.2, 0.1, -0.1, 0.05, -0.05, 0.1])
    tau = np.array([50.0, -30.0, 20.0, 5.0, -4.0, 3.0])
    ours = af.simulate_open_loop(v, env, q0, nu0, 8.0, 1e-3, tau=tau)
    theirs = ref.simulate_open_loop(_vehicle_dict(v), _env_dict(env), q0, nu0, 8.0, 1e-3, tau=tau)
    assert ours["status"].status == af.Status.finished
    assert ours["q"].shape == (8001, 6)
    assert relative_error(ours["q"], theirs["q"]) < 1e-9
    assert relative_error(ours["nu"], theirs["nu"]) < 1e-9
    # a tabulated input, interpolated linearly at each stage time
    times = np.linspace(0.0, 8.0, 11)
    values = rng.normal(0, 200, (11, 6))
    ours = af.simulate_open_loop(v, env, q0, nu0, 8.0, 1e-3, tau_times=times, tau_values=values)
    theirs = ref.simulate_open_loop(
        _vehicle_dict(v), _env_dict(env), q0, nu0, 8.0, 1e-3, tau_times=times, tau_values=values
    )
    assert relative_error(ours["q"], theirs["q"]) < 1e-9
    assert relative_error(ours["nu"], theirs["nu"]) < 1e-9


def test_open_loop_honours_the_current():
    """The open loop sees the ocean current as the closed loop does: a vehicle at rest in a
    0.5 m/s current is carried along (the damping acts on the velocity relative to the water),
    and the run equals the reference's plant with the same constant current."""
    v = af.VehicleParameters()
    env = af.EnvironmentParameters()
    env.disturbance_amplitude = np.zeros(6)
    env.current_mean = np.array([0.5, 0.0, 0.0])
    q0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.4])
    ours = af.simulate_open_loop(v, env, q0, np.zeros(6), 30.0, 2e-2, tau=np.zeros(6))
    assert ours["status"].status == af.Status.finished
    # carried along: the inertial velocity approaches the current, the position drifts with it
    inertial = ref.rotation_J1(ours["q"][-1]) @ ours["nu"][-1, :3]
    assert abs(inertial[0] - 0.5) < 0.02 and abs(inertial[1]) < 0.02, inertial
    assert ours["q"][-1, 0] > 10.0
    envd = dict(_env_dict(env), current_mean=np.array(env.current_mean))
    theirs = ref.simulate_open_loop(
        _vehicle_dict(v), envd, q0, np.zeros(6), 30.0, 2e-2, tau=np.zeros(6)
    )
    assert relative_error(ours["q"], theirs["q"]) < 1e-9
    assert relative_error(ours["nu"], theirs["nu"]) < 1e-9


def test_coriolis_is_skew_symmetric(rng):
    for general in (False, True):
        m = np.array(_general_vehicle(rng).inertia if general else af.VehicleParameters().inertia)
        for _ in range(50):
            c = af.coriolis_matrix(m, rng.normal(0, 3, 6))
            assert np.allclose(c, -c.T, atol=1e-12 * np.abs(c).max())
            assert np.abs(c).max() > 0


def test_rotation_is_orthonormal(rng):
    for _ in range(200):
        q = np.concatenate([np.zeros(3), rng.uniform(-np.pi, np.pi, 3)])
        r = af.rotation_matrix(q)
        assert np.allclose(r.T @ r, np.eye(3), atol=1e-14)
        assert abs(np.linalg.det(r) - 1.0) < 1e-14
    # zyx convention: a pure yaw of 90 deg maps body x to inertial y
    r = af.rotation_matrix(np.array([0, 0, 0, 0, 0, np.pi / 2]))
    assert np.allclose(r @ [1, 0, 0], [0, 1, 0], atol=1e-15)


def test_euler_rate_matrix_matches_spec(rng):
    phi, theta = 0.3, -0.4
    q = np.array([0, 0, 0, phi, theta, 1.0])
    s, c, t = np.sin, np.cos, np.tan
    expected = np.array(
        [
            [1, s(phi) * t(theta), c(phi) * t(theta)],
            [0, c(phi), -s(phi)],
            [0, s(phi) / c(theta), c(phi) / c(theta)],
        ]
    )
    assert np.allclose(af.euler_rate_matrix(q), expected, atol=1e-15)
    with pytest.raises(ValueError, match="cos"):
        af.euler_rate_matrix(np.array([0, 0, 0, 0, np.pi / 2, 0]))


def _energy_run(v: af.VehicleParameters, q0, nu0, duration=20.0, dt=1e-3):
    env = af.EnvironmentParameters()
    env.disturbance_amplitude = np.zeros(6)
    return af.simulate_open_loop(v, env, q0, nu0, duration, dt, tau=np.zeros(6))


def test_energy_never_increases_without_input():
    # No restoring moment (r_g = r_b): kinetic energy alone must decay.
    v = af.VehicleParameters()
    v.center_of_gravity = np.zeros(3)
    run = _energy_run(
        v, np.array([0, 0, 0, 0.2, 0.1, 0.3]), np.array([1.0, -0.5, 0.3, 0.4, -0.3, 0.2])
    )
    plant = af.Vehicle(v)
    ke = np.array([plant.kinetic_energy(nu) for nu in run["nu"]])
    assert ke[0] > 0 and ke[-1] < 0.5 * ke[0]
    assert np.all(np.diff(ke) <= 1e-12 * ke[0])
    # With the restoring moment of r_g, total energy KE + W BG_z (1 - cos phi cos theta) decays.
    v = af.VehicleParameters()
    run = _energy_run(
        v, np.array([0, 0, 0, 0.4, -0.3, 0.3]), np.array([0.5, -0.5, 0.3, 0.4, -0.3, 0.2])
    )
    plant = af.Vehicle(v)
    bg = v.center_of_gravity[2] - v.center_of_buoyancy[2]
    q = run["q"]
    total = np.array([plant.kinetic_energy(nu) for nu in run["nu"]]) + v.weight * bg * (
        1.0 - np.cos(q[:, 3]) * np.cos(q[:, 4])
    )
    assert np.all(np.diff(total) <= 1e-10 * total[0])
    assert total[-1] < total[0]


def test_neutral_vehicle_at_rest_stays_at_rest():
    env = af.EnvironmentParameters()
    env.disturbance_amplitude = np.zeros(6)
    q0 = np.array([1.0, 2.0, 3.0, 0.0, 0.0, 0.7])
    run = af.simulate_open_loop(
        af.VehicleParameters(), env, q0, np.zeros(6), 10.0, 1e-2, tau=np.zeros(6)
    )
    assert np.array_equal(run["q"][-1], q0)
    assert np.array_equal(run["nu"][-1], np.zeros(6))


def test_saturation_and_nonlinearity_match_eq_3_4():
    v = af.VehicleParameters()
    v.saturation_ratio = 0.8
    plant = af.Vehicle(v)
    tau_max = np.array(v.tau_max)
    for scale in (-2.0, -1.25, -1.0, -0.5, 0.0, 0.5, 1.0, 1.25, 2.0):
        tau = scale * tau_max
        r_tau = 0.8 * tau
        expected = np.where(r_tau >= tau_max, tau_max, np.where(r_tau <= -tau_max, -tau_max, r_tau))
        assert np.array_equal(plant.saturate(tau), expected)
        d_expected = np.where(
            r_tau >= tau_max,
            tau_max - tau,
            np.where(r_tau <= -tau_max, -tau_max - tau, (0.8 - 1) * tau),
        )
        assert np.allclose(plant.saturation_nonlinearity(tau), d_expected, rtol=0, atol=1e-12)
    # exactly at the limit: r tau = tau_max gives tau_max
    tau = tau_max / 0.8
    assert np.allclose(plant.saturate(tau), tau_max, rtol=1e-15)


def test_restoring_reduces_to_spec(rng):
    v = af.VehicleParameters()
    plant = af.Vehicle(v)
    for _ in range(20):
        q = np.concatenate([np.zeros(3), rng.uniform(-1, 1, 3)])
        phi, theta = q[3], q[4]
        bg = 0.02
        expected = [
            0,
            0,
            0,
            v.weight * bg * np.cos(theta) * np.sin(phi),
            v.weight * bg * np.sin(theta),
            0,
        ]
        assert np.allclose(plant.restoring(q), expected, atol=1e-12)


def test_open_loop_singular_attitude_is_a_status():
    env = af.EnvironmentParameters()
    env.disturbance_amplitude = np.zeros(6)
    v = af.VehicleParameters()
    v.center_of_gravity = np.zeros(3)
    v.linear_damping = np.zeros((6, 6))
    v.quadratic_drag = np.zeros(6)
    # pitch rate carries theta through 90 deg
    run = af.simulate_open_loop(
        v,
        env,
        np.array([0, 0, 0, 0, 1.5, 0]),
        np.array([0, 0, 0, 0, 1.0, 0]),
        1.0,
        1e-3,
        tau=np.zeros(6),
    )
    assert run["status"].status == af.Status.singular_attitude
    assert "cos" in run["status"].message
    assert np.all(np.isfinite(run["q"])) and np.all(np.isfinite(run["nu"]))
    assert run["t"][-1] < 1.0
