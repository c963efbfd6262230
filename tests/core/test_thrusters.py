"""Thrusters, control allocation and the BlueROV2 Heavy / RexROV2 presets (docs/vehicles.md).

Independent references: the allocation matrix is rebuilt here from the published geometry with
NumPy, the constrained allocation is checked against quadprog (Goldfarb-Idnani dual active
set), the largest pure wrenches against scipy's linear programming, the thruster dynamics
against scipy.signal's ZOH discretisation, and the RexROV2 conversion against the thruster
allocation matrix its own package publishes (rexrov2_control/config/TAM.yaml, ROS frame).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import quadprog  # noqa: E402  (the test extra installs the references: a missing one fails)
import scipy.optimize as scipy_optimize  # noqa: E402
import scipy.signal as scipy_signal  # noqa: E402

import auvfunnel as af


def rz(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def bluerov2_geometry():
    """Positions and directions of von Benzon et al. (2022), Table A1 (beta_3 = 3 pi / 2)."""
    horizontal = np.array([0.156, 0.111, 0.085])
    vertical = np.array([0.120, 0.218, 0.0])
    heading = np.array([1.0, -1.0, 0.0]) / math.sqrt(2.0)
    alpha, beta = (0.0, 5.05, 1.91, math.pi), (0.0, math.pi / 2, 3 * math.pi / 2, math.pi)
    gamma = (0.0, 4.15, 1.01, math.pi)
    positions = [rz(a) @ horizontal for a in alpha] + [rz(g) @ vertical for g in gamma]
    directions = [rz(b) @ heading for b in beta] + [np.array([0.0, 0.0, -1.0])] * 4
    return positions, directions


def largest_pure_wrench(matrix, lower, upper):
    """max t such that B f = t e_i within the limits (a linear program per axis)."""
    n = matrix.shape[1]
    out = []
    for i in range(6):
        cost = np.zeros(n + 1)
        cost[-1] = -1.0
        equality = np.hstack([matrix, -np.eye(6)[:, [i]]])
        bounds = [(lo, up) for lo, up in zip(lower, upper)] + [(0, None)]
        solution = scipy_optimize.linprog(cost, A_eq=equality, b_eq=np.zeros(6), bounds=bounds)
        assert solution.success
        out.append(solution.x[-1])
    return np.array(out)


def qp_reference(matrix, tau, lower, upper, regularization):
    """min |B f - tau|^2 + lambda |f|^2 subject to lower <= f <= upper, by quadprog."""
    n = matrix.shape[1]
    hessian = matrix.T @ matrix + regularization * np.eye(n)
    constraints = np.hstack([np.eye(n), -np.eye(n)])
    limits = np.concatenate([lower, -upper])
    return quadprog.solve_qp(hessian, matrix.T @ tau, constraints, limits)[0]


# ------------------------------------------------------------------------- geometry, input


def test_bluerov2_allocation_matrix_from_the_published_geometry():
    vehicle = af.VehicleParameters.bluerov2_heavy()
    positions, directions = bluerov2_geometry()
    expected = np.array([np.r_[d, np.cross(r, d)] for r, d in zip(positions, directions)]).T
    np.testing.assert_allclose(af.allocation_matrix(vehicle.thrusters), expected, atol=1e-15)
    for t, r, d in zip(vehicle.thrusters, positions, directions):
        np.testing.assert_allclose(t.position, r, atol=1e-15)
        np.testing.assert_allclose(t.direction, d, atol=1e-15)


def _thruster(**fields):
    t = af.ThrusterParameters()
    t.max_forward, t.max_reverse = 10.0, -10.0
    for key, value in fields.items():
        setattr(t, key, value)
    return t


@pytest.mark.parametrize(
    "fields, field",
    [
        ({"direction": [1.0, 1e-4, 0.0]}, "direction"),
        ({"max_reverse": 5.0}, "max_reverse"),
        ({"max_forward": 0.0}, "max_forward"),
        ({"max_forward": -3.0}, "max_forward"),
        ({"force_curve": [1.0, float("nan")]}, "force_curve[1]"),
        ({"position": [0.0, float("inf"), 0.0]}, "position[1]"),
        ({"dynamics": af.ThrusterDynamics.first_order, "time_constant": 0.0}, "time_constant"),
        (
            {
                "dynamics": af.ThrusterDynamics.transfer_function,
                "numerator": [2.0],
                "denominator": [1.0, 1.0],
            },
            "numerator",
        ),
        (
            {
                "dynamics": af.ThrusterDynamics.transfer_function,
                "numerator": [1.0],
                "denominator": [1.0, -1.0, 1.0],
            },
            "denominator",
        ),
        ({"force_curve": [10.0], "max_forward": 12.0}, "max_forward"),
        ({"dead_band": -1.0}, "dead_band"),
    ],
)
def test_a_bad_thruster_is_refused_naming_it_and_its_field(fields, field):
    good = af.VehicleParameters.bluerov2_heavy().thrusters
    bad = _thruster(name="port", **fields)
    import re

    with pytest.raises(ValueError, match=re.escape(f"thrusters[3] (port).{field}")):
        af.allocation_matrix(good[:3] + [bad] + good[4:])


def test_a_transfer_function_is_refused_exactly_when_a_pole_is_not_in_the_left_half_plane():
    """The Routh-Hurwitz test of the denominator against numpy's roots, degrees 1 to 4, with
    random (and marginal) polynomials: refused iff some root has a real part >= 0."""
    rng = np.random.default_rng(5)
    cases = [[1.0, 1.0, 1.0, 1.0], [1.0, 0.0, 1.0], [2.0, 4.0, 2.0], [1.0, 2.0, 3.0, 4.0, 1.0]]
    for degree in (1, 2, 3, 4):
        for _ in range(60):
            roots = rng.normal(-0.3, 1.0, degree) + 0j
            for k in range(0, degree - 1, 2):  # some complex pairs
                if rng.random() < 0.5:
                    roots[k], roots[k + 1] = (
                        complex(roots[k].real, 1.5),
                        complex(roots[k].real, -1.5),
                    )
            cases.append(list(np.real(np.poly(roots)) * rng.uniform(0.5, 3.0)))
    refused = accepted = 0
    for denominator in cases:
        if abs(denominator[-1]) < 1e-6:
            continue
        stable = bool(np.all(np.roots(denominator).real < -1e-9))
        t = _thruster(
            dynamics=af.ThrusterDynamics.transfer_function,
            numerator=[denominator[-1]],
            denominator=denominator,
        )
        try:
            t.validate()
        except ValueError as error:
            assert "denominator" in str(error) and "stable" in str(error)
            assert not stable, denominator
            refused += 1
        else:
            assert stable, denominator
            accepted += 1
    assert refused > 20 and accepted > 20


def test_a_set_of_rank_below_six_names_what_it_cannot_actuate():
    horizontal = af.VehicleParameters.bluerov2_heavy().thrusters[:4]
    with pytest.raises(ValueError, match=r"rank < 6: the set cannot actuate .*heave") as error:
        af.allocation_matrix(horizontal)
    assert "roll" in str(error.value) and "pitch" in str(error.value)
    vehicle = af.VehicleParameters.bluerov2_heavy()
    vehicle.thrusters = horizontal
    with pytest.raises(ValueError, match="rank < 6"):
        vehicle.validate()


# ------------------------------------------------------------------------------ BlueROV2


def test_bluerov2_largest_pure_wrench_against_table_4():
    """Table 4 of von Benzon et al.: 85, 85, 120 N; 26, 14, 22 N m. The geometry of their Table
    A1 with +-30.4 N gives 86.0, 86.0, 121.5 N and 26.4, 14.6, 22.9 N m (the linear program's
    optimum, which the pseudo-inverse reaches too): within 2 % for the forces and roll, 4.4 %
    above the table for pitch and yaw (a discrepancy of the source, reported in
    docs/vehicles.md)."""
    vehicle = af.VehicleParameters.bluerov2_heavy()
    allocator = af.ControlAllocator(vehicle.thrusters)
    best = largest_pure_wrench(allocator.matrix, allocator.lower, allocator.upper)
    table = np.array([85.0, 85.0, 120.0, 26.0, 14.0, 22.0])
    np.testing.assert_array_less(np.abs(best[:4] / table[:4] - 1.0), 0.02)
    np.testing.assert_array_less(np.abs(best[4:] / table[4:] - 1.0), 0.045)
    # the preset's tau_max is that wrench
    np.testing.assert_allclose(vehicle.tau_max, best, rtol=1e-7)
    # and the scaled pseudo-inverse delivers it exactly along each axis (no thruster beyond)
    scaled = af.AllocationSettings()
    scaled.method = af.AllocationMethod.pseudo_inverse_scaled
    allocator = af.ControlAllocator(vehicle.thrusters, scaled)
    for i in range(6):
        command = np.zeros(6)
        command[i] = 10 * best[i]
        wrench = allocator.matrix @ allocator.allocate(command)
        np.testing.assert_allclose(wrench, np.eye(6)[i] * best[i], rtol=2e-3, atol=1e-9)


def test_bluerov2_surge_damping_gives_the_published_top_speed():
    vehicle = af.VehicleParameters.bluerov2_heavy()
    d, c = vehicle.linear_damping[0, 0], vehicle.quadratic_drag[0]
    speed = (-d + math.sqrt(d * d + 4 * c * 85.0)) / (2 * c)  # 13.7 u + 141 u |u| = 85
    assert speed == pytest.approx(0.72, rel=0.015)


def test_bluerov2_mass_damping_and_restoring_values():
    v = af.VehicleParameters.bluerov2_heavy()
    np.testing.assert_allclose(
        np.diag(v.inertia), [19.86, 20.62, 32.18, 0.449, 0.365, 0.592], rtol=1e-12
    )
    np.testing.assert_allclose(np.diag(v.linear_damping), [13.7, 0, 33.0, 0, 0.8, 0])
    np.testing.assert_allclose(v.quadratic_drag, [141, 217, 190, 1.19, 0.47, 1.5])
    assert v.weight == pytest.approx(13.5 * 9.82)
    assert v.buoyancy == pytest.approx(1000 * 9.82 * 0.0134)
    np.testing.assert_allclose(v.center_of_buoyancy, [0, 0, -0.01])


def _steady(linear, quadratic, force):
    """x with linear x + quadratic x |x| = force."""
    if quadratic == 0:
        return force / linear
    root = (-linear + math.sqrt(linear * linear + 4 * quadratic * abs(force))) / (2 * quadratic)
    return math.copysign(root, force)


def test_bluerov2_open_loop_heave_and_yaw_settle_to_their_damping_speeds():
    vehicle = af.VehicleParameters.bluerov2_heavy()
    environment = af.EnvironmentParameters()
    environment.disturbance_amplitude = np.zeros(6)
    heave = 20.0
    run = af.simulate_open_loop(
        vehicle,
        environment,
        np.zeros(6),
        np.zeros(6),
        20.0,
        0.002,
        np.array([0, 0, heave, 0, 0, 0.0]),
    )
    nu = np.asarray(run["nu"])[-1]
    net = vehicle.weight - vehicle.buoyancy  # 0.98 N heavy: sinks a little faster
    expected = _steady(vehicle.linear_damping[2, 2], vehicle.quadratic_drag[2], heave + net)
    assert nu[2] == pytest.approx(expected, rel=1e-6)
    np.testing.assert_allclose(np.asarray(run["q"])[-1][3:5], 0.0, atol=1e-9)
    moment = 5.0
    run = af.simulate_open_loop(
        vehicle,
        environment,
        np.zeros(6),
        np.zeros(6),
        60.0,
        0.002,
        np.array([0, 0, 0, 0, 0, moment]),
    )
    nu = np.asarray(run["nu"])[-1]
    assert nu[5] == pytest.approx(_steady(0.0, vehicle.quadratic_drag[5], moment), rel=1e-6)
    assert nu[2] == pytest.approx(
        _steady(vehicle.linear_damping[2, 2], vehicle.quadratic_drag[2], net), rel=1e-6
    )


class HoldAttitude(af.Controller):
    """Constant surge (or sway) force with the attitude, depth and the other horizontal axis held
    by a PD on the measured pose and velocity (body frame)."""

    def __init__(self, axis, force):
        super().__init__()
        self.axis, self.force = axis, force

    def update(self, t, m):
        q, nu = np.asarray(m.q), np.asarray(m.nu)
        tau = np.zeros(6)
        tau[self.axis] = self.force
        other = 1 - self.axis
        tau[other] = -20.0 * nu[other]
        tau[2] = -40.0 * (q[2] - 1.0) - 40.0 * nu[2]
        tau[3:6] = -np.array([4.0, 4.0, 2.0]) * (q[3:6] - [0, 0, q[5]]) - 2.0 * nu[3:6]
        tau[5] = -2.0 * nu[5]
        return tau


@pytest.mark.parametrize("axis", [0, 1])
def test_bluerov2_surge_and_sway_speeds_with_the_attitude_held(axis):
    """Through the thrusters (constrained allocation, force curve, thruster dynamics)."""
    scenario = af.vehicle_scenario("bluerov2_heavy")
    scenario.trajectory = af.ConstantTrajectory(np.array([0, 0, 1.0, 0, 0, 0]))
    scenario.q0 = np.array([0, 0, 1.0, 0, 0, 0])
    scenario.environment.disturbance_amplitude = np.zeros(6)
    funnel = scenario.gains.funnel
    funnel.eta_0, funnel.eta_inf = np.full(6, 2e3), np.full(6, 1e3)
    scenario.measure_velocity = True
    scenario.duration = 30.0
    force = 40.0
    result = af.simulate(scenario, HoldAttitude(axis, force))
    assert result.finished
    nu = result.nu[-1]
    linear, quadratic = (
        scenario.vehicle.linear_damping[axis, axis],
        scenario.vehicle.quadratic_drag[axis],
    )
    assert nu[axis] == pytest.approx(_steady(linear, quadratic, force), rel=0.01)
    assert np.max(np.abs(result.q[-1][3:5])) < 0.05
    np.testing.assert_allclose(result.tau_applied[-1][axis], force, rtol=1e-3)


@pytest.mark.filterwarnings("ignore::scipy.signal.BadCoefficients")
def test_bluerov2_thruster_dynamics_unity_dc_gain_and_scipy_zoh():
    vehicle = af.VehicleParameters.bluerov2_heavy()
    h = 1e-3
    actuator = af.ThrusterActuator(vehicle.thrusters, af.AllocationSettings(), h)
    demand = np.full(8, 12.0)
    actuator.set_demand(demand)
    forces = np.array([actuator.step()[2] for _ in range(3000)])  # heave: -(sum of 5..8)
    system = scipy_signal.cont2discrete(([6136.0, 108700.0], [1.0, 89.0, 9258.0, 108700.0]), h)
    _, response = scipy_signal.dlsim((system[0], system[1], h), np.ones(3000))
    np.testing.assert_allclose(np.asarray(actuator.force), demand, rtol=1e-9)  # K(0) = 1
    np.testing.assert_allclose(forces, -4 * 12.0 * response[:, 0], rtol=1e-9, atol=1e-9)


def test_force_curve_inverse_and_dead_band():
    vehicle = af.VehicleParameters.bluerov2_heavy()
    thrusters = vehicle.thrusters
    t = thrusters[0]
    t.dead_band = 0.05
    thrusters[0] = t
    actuator = af.ThrusterActuator(thrusters, af.AllocationSettings(), 1e-3)
    curve = np.polynomial.Polynomial([0, 8.9, 0, 176.0, 0, -404.1, 0, 389.9, 0, -140.3])
    for force in (-30.4, -12.0, 0.7, 5.0, 30.4):
        u = actuator.command_for(1, force)
        assert abs(u) <= 1.0
        assert curve(u) == pytest.approx(force, rel=1e-12)
    assert actuator.static_force(0, 0.04) == 0.0  # inside the dead band
    assert actuator.static_force(0, 0.5) == pytest.approx(curve(0.5), rel=1e-14)


# ------------------------------------------------------------------------------- RexROV2

# rexrov2_control/config/TAM.yaml (uuvsimulator/rexrov2), ROS body frame, rows = wrench.
REXROV2_TAM_ROS = np.array(
    [
        [0.0, 0.2588192276583895, 0.0, 0.0, 0.9063078136609996, 0.9063078136609996],
        [1.0, 0.0, 0.3826835895134471, 0.3826835895134471, 0.4226182046445928, -0.4226182046445928],
        [0.0, 0.9659257773733522, 0.9238794674182862, -0.9238794674182862, 0.0, 0.0],
        [
            -0.2373,
            0.0,
            -0.6957355424885819,
            -0.6957355424885819,
            -0.10159741639656011,
            0.10159741639656011,
        ],
        [
            0.0,
            0.946145736358475,
            -0.7995252448269914,
            0.7995253373805782,
            0.2178763984041043,
            0.2178763984041043,
        ],
        [
            0.4878,
            0.0,
            0.3311744245549398,
            0.33117433217493447,
            -0.7638899192332406,
            0.7638899192332406,
        ],
    ]
)


def test_rexrov2_allocation_matrix_is_its_published_tam_in_ned():
    vehicle = af.VehicleParameters.rexrov2()
    matrix = af.allocation_matrix(vehicle.thrusters)
    flip = np.diag([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])  # ROS -> NED on forces and moments
    np.testing.assert_allclose(matrix, flip @ REXROV2_TAM_ROS, atol=1e-6)
    assert np.linalg.matrix_rank(matrix) == 6


def test_rexrov2_mass_matrix_and_buoyancy():
    v = af.VehicleParameters.rexrov2()
    m = np.asarray(v.inertia)
    np.testing.assert_allclose(m, m.T, atol=0)
    assert np.linalg.eigvalsh(m).min() > 0
    assert m[0, 0] == pytest.approx(1862.87 + 779.79)
    assert m[3, 5] == pytest.approx(-(33.41 + 21.019))  # product of inertia flips sign in NED
    assert v.buoyancy == pytest.approx(1028 * 9.81 * 1.83826)
    # near-neutral: 1.4 % positive (the UUV Simulator's sea water, 1028 kg/m^3)
    assert 0 < (v.buoyancy - v.weight) / v.weight < 0.02
    np.testing.assert_allclose(v.center_of_buoyancy, [0, 0, -0.3])  # above the CG (z down)
    run = af.simulate_open_loop(v, _calm(), np.zeros(6), np.zeros(6), 200.0, 0.01, np.zeros(6))
    # it rises at the speed its heave damping gives the net buoyancy, upright
    expected = _steady(v.linear_damping[2, 2], v.quadratic_drag[2], v.weight - v.buoyancy)
    assert np.asarray(run["nu"])[-1][2] == pytest.approx(expected, rel=1e-3)
    assert np.max(np.abs(np.asarray(run["q"])[-1][3:5])) < 1e-3


def _calm():
    environment = af.EnvironmentParameters()
    environment.disturbance_amplitude = np.zeros(6)
    return environment


# ---------------------------------------------------------------------------- allocation


@pytest.mark.parametrize("preset", ["bluerov2_heavy", "rexrov2"])
def test_constrained_allocation_matches_quadprog_on_1000_commands(preset):
    vehicle = getattr(af.VehicleParameters, preset)()
    allocator = af.ControlAllocator(vehicle.thrusters)
    rng = np.random.default_rng(14)
    active = 0
    for _ in range(1000):
        tau = rng.normal(size=6) * np.asarray(vehicle.tau_max) * 0.7
        f = allocator.allocate(tau)
        reference = qp_reference(
            allocator.matrix,
            tau,
            allocator.lower,
            allocator.upper,
            allocator.settings.regularization,
        )
        np.testing.assert_allclose(f, reference, atol=1e-8, rtol=0)
        active += np.any((f <= allocator.lower) | (f >= allocator.upper))
    assert active > 100  # limits were active in a good share of the commands


def test_the_three_methods_agree_where_no_limit_is_active():
    vehicle = af.VehicleParameters.bluerov2_heavy()
    rng = np.random.default_rng(3)
    results = {}
    for method in af.AllocationMethod.__members__.values():
        settings = af.AllocationSettings()
        settings.method = method
        allocator = af.ControlAllocator(vehicle.thrusters, settings)
        results[method.name] = [allocator.allocate(t) for t in rng.normal(size=(50, 6)) * 2.0]
        rng = np.random.default_rng(3)
    for name in ("pseudo_inverse_scaled", "constrained_least_squares"):
        np.testing.assert_allclose(
            results[name], results["pseudo_inverse_clipped"], rtol=1e-3, atol=1e-6
        )
    np.testing.assert_array_equal(
        results["pseudo_inverse_scaled"], results["pseudo_inverse_clipped"]
    )


def test_scaled_keeps_the_direction_and_clipped_clips():
    vehicle = af.VehicleParameters.bluerov2_heavy()
    tau = np.array([200.0, -50.0, 300.0, 10.0, -20.0, 5.0])  # far beyond the limits
    scaled, clipped = af.AllocationSettings(), af.AllocationSettings()
    scaled.method = af.AllocationMethod.pseudo_inverse_scaled
    clipped.method = af.AllocationMethod.pseudo_inverse_clipped
    a = af.ControlAllocator(vehicle.thrusters, scaled)
    f = a.allocate(tau)
    wrench = a.matrix @ f
    assert np.max(np.abs(f)) == pytest.approx(30.4, rel=1e-12)
    np.testing.assert_allclose(
        wrench / np.linalg.norm(wrench), tau / np.linalg.norm(tau), atol=1e-12
    )
    c = af.ControlAllocator(vehicle.thrusters, clipped)
    np.testing.assert_allclose(c.allocate(tau), np.clip(c.pseudo_inverse @ tau, -30.4, 30.4))


# ---------------------------------------------------------------------- closed loop, files


@pytest.mark.parametrize("controller", ["nfrlc", "pd"])
def test_closed_loop_applies_b_times_the_thruster_forces(controller):
    scenario = af.vehicle_scenario("bluerov2_heavy")
    scenario.duration = 5.0
    result = af.simulate(scenario, controller)
    assert result.has_thrusters and result.thruster_force.shape == (len(result.t), 8)
    matrix = af.allocation_matrix(scenario.vehicle.thrusters)
    np.testing.assert_allclose(result.tau_applied, result.thruster_force @ matrix.T, atol=1e-9)
    assert np.all(np.abs(result.thruster_demand) <= 30.4 * (1 + 1e-12))
    # the delivered force lags the demand through K(s): equal in steady state only
    assert not np.allclose(result.thruster_force, result.thruster_demand)
    table = af.metrics(result)
    assert 0.0 <= table.loc["overall", "thruster_saturation_fraction"] <= 1.0


def test_thruster_saturation_fraction_counts_samples_at_a_limit():
    from auvfunnel.metrics import thruster_saturated

    demand = np.array([[0.0, 1.0], [10.0, 0.0], [0.0, -8.0], [9.9, -7.9]])
    mask = thruster_saturated(demand, np.array([-8.0, -8.0]), np.array([10.0, 10.0]))
    np.testing.assert_array_equal(mask, [[0, 0], [1, 0], [0, 1], [0, 0]])
    scenario = af.paper_scenario(1)
    scenario.duration = 1.0
    assert math.isnan(
        af.metrics(af.simulate(scenario, "pd")).loc["overall", "thruster_saturation_fraction"]
    )


def test_digital_loop_and_external_thruster_forces():
    scenario = af.vehicle_scenario("rexrov2")
    scenario.duration = 2.0
    scenario.control_period = 0.05
    loop = af.ClosedLoop(scenario, af.ControllerKind.pd)
    loop.start_external()
    with pytest.raises(ValueError, match="one entry per thruster"):
        loop.apply_thrusters(np.zeros(5))
    with pytest.raises(ValueError, match="finite"):
        loop.apply_thrusters(np.array([np.nan, 0, 0, 0, 0, 0]))
    loop.apply_thrusters(np.array([5000.0, 0, 0, 0, 0, 0]))  # clipped to 1540 N
    signals = loop.signals()
    np.testing.assert_allclose(signals["thruster_demand"][-1], [1540.0, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(signals["tau"][-1], loop.thruster_allocation_matrix[:, 0] * 1540.0)
    # first-order lag T = 0.05 s from rest at t = 0 (the force recorded at a step's start)
    t = signals["t"][-1]
    assert 0.0 < t < 0.05
    assert signals["thruster_force"][-1][0] == pytest.approx(
        1540.0 * (1 - math.exp(-t / 0.05)), rel=1e-9
    )
    paper = af.ClosedLoop(af.paper_scenario(1), af.ControllerKind.pd)
    with pytest.raises(ValueError, match="no thrusters"):
        paper.apply_thrusters(np.zeros(6))


def test_presets_by_name_and_scenario_files_round_trip(tmp_path):
    scenario = af.vehicle_scenario("bluerov2_heavy")
    scenario.allocation.method = af.AllocationMethod.pseudo_inverse_scaled
    path = tmp_path / "bluerov2.toml"
    af.save_scenario(scenario, path)
    loaded = af.load_scenario(path)
    assert af.scenarios.scenario_to_dict(loaded) == af.scenarios.scenario_to_dict(scenario)
    assert len(loaded.vehicle.thrusters) == 8
    assert loaded.vehicle.thrusters[3].dynamics == af.ThrusterDynamics.transfer_function
    assert loaded.allocation.method == af.AllocationMethod.pseudo_inverse_scaled
    partial = tmp_path / "partial.toml"
    partial.write_text(
        '[vehicle]\npreset = "rexrov2"\n[allocation]\nmethod = "pseudo_inverse_clipped"\n'
    )
    from_preset = af.load_scenario(partial, partial=True)
    assert len(from_preset.vehicle.thrusters) == 6
    assert from_preset.vehicle.inertia[0, 0] == pytest.approx(1862.87 + 779.79)
    partial.write_text('[vehicle]\npreset = "nautilus"\n')
    with pytest.raises(ValueError, match="vehicle.preset"):
        af.load_scenario(partial, partial=True)
    assert af.vehicle_preset("pe1999").weight == af.VehicleParameters().weight
    with pytest.raises(ValueError, match="vehicle scenario"):
        af.vehicle_scenario("pe1999")
