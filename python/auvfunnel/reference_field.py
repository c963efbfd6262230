"""Plain NumPy reference of the field's controllers (docs/controllers.md): the same equations as
``cpp/src/control/field_controllers.cpp``, written again without the C++ core, for the tests.

Each law is an object with ``reset(anything)`` and ``update(t, m) -> tau`` that reads a
measurement by the attribute names of :class:`auvfunnel.Measurement` (``t``, ``period``, ``q``,
``nu``, ``has_velocity``, ``q_desired``, ``q_desired_dot``, ``q_desired_ddot``, ``eta_lower``,
``eta_upper`` and ``funnel.lower_dot`` / ``funnel.upper_dot``), so the same object runs in
:func:`auvfunnel.reference.simulate_sampled` and, wrapped in an :class:`auvfunnel.Controller`,
in the C++ loop. Gains are dicts keyed by the C++ field names (:func:`gains_of` reads them off a
bound parameter struct); ``uses_observer`` is the resolved velocity source.
"""

from __future__ import annotations

import numpy as np

from .reference import coriolis, euler_rate_J2, kinematics_J, restoring

__all__ = [
    "ErrorRate",
    "LcPpc",
    "FunnelDerivative",
    "Backstepping",
    "kinematics_derivative_times",
    "gains_of",
]


def gains_of(parameters) -> dict:
    """The fields of a bound parameter struct (LcPpcParameters ...) as a dict of plain values
    (arrays as float arrays, the observer as a dict, the velocity source by name)."""
    out = {}
    for name in dir(type(parameters)):
        attr = getattr(type(parameters), name)
        if name.startswith("_") or not isinstance(attr, property):
            continue
        value = getattr(parameters, name)
        if name == "observer":
            value = {"k_o": value.k_o, "lambda_1": value.lambda_1}
        elif name == "velocity_source":
            value = value.name
        elif isinstance(value, np.ndarray):
            value = np.array(value, dtype=float)
        out[name] = value
    return out


def _transform(xi):
    """T(xi) = ln((1 + xi)/(1 - xi))."""
    return np.log((1.0 + xi) / (1.0 - xi))


def _exponential(initial, final, rate, t):
    return (initial - final) * np.exp(-rate * t) + final


class ErrorRate:
    """e_dot = J(q) nu - q_d_dot from the measured nu, or l2/k_o of the observer k_o l1' = l2,
    k_o l2' = -lambda_1 l2 - l1 + e, advanced by one RK4 step of the period with e held
    (l1(0) = e(t_0), l2(0) = 0)."""

    def __init__(self, source: str, observer: dict, velocity_measured: bool):
        if source == "measured" and not velocity_measured:
            raise ValueError("velocity_source 'measured' needs a measured velocity")
        self.uses_observer = source == "observer" or (
            source == "automatic" and not velocity_measured
        )
        """True when e_dot comes from the observer."""
        self._k_o = float(observer["k_o"])
        self._lambda_1 = float(observer["lambda_1"])
        self.l1 = None
        """The observer's l1 (None before the first update)."""
        self.l2 = None
        """The observer's l2 (None before the first update)."""

    def _derivative(self, l1, l2, e):
        return l2 / self._k_o, (-self._lambda_1 * l2 - l1 + e) / self._k_o

    def update(self, m, J, e):
        """e_dot at the sample (the observer's estimate before its RK4 step of m.period)."""
        if not self.uses_observer:
            return J @ np.asarray(m.nu, dtype=float) - np.asarray(m.q_desired_dot, dtype=float)
        if self.l1 is None:
            self.l1, self.l2 = e.copy(), np.zeros(6)
        rate = self.l2 / self._k_o
        h = float(m.period)
        l1, l2 = self.l1, self.l2
        a1, b1 = self._derivative(l1, l2, e)
        a2, b2 = self._derivative(l1 + 0.5 * h * a1, l2 + 0.5 * h * b1, e)
        a3, b3 = self._derivative(l1 + 0.5 * h * a2, l2 + 0.5 * h * b2, e)
        a4, b4 = self._derivative(l1 + h * a3, l2 + h * b3, e)
        self.l1 = l1 + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        self.l2 = l2 + (h / 6.0) * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        return rate


def _centre_and_width(m):
    lower = np.asarray(m.eta_lower, dtype=float)
    upper = np.asarray(m.eta_upper, dtype=float)
    return 0.5 * (upper + lower), 0.5 * (upper - lower)


class _FieldLaw:
    """What the three laws share: the gains, the velocity source and the error rate."""

    name = ""
    """The name of the law."""

    def __init__(self, gains: dict, velocity_measured: bool):
        self.g = gains
        """The gains (a dict keyed by the C++ field names, :func:`gains_of`)."""
        self.velocity_measured = velocity_measured
        """Whether the scenario measures the body velocity."""
        self.reset(None)

    def reset(self, _scenario=None):
        """Clears the observer (a new run)."""
        self.rate = ErrorRate(self.g["velocity_source"], self.g["observer"], self.velocity_measured)


class LcPpc(_FieldLaw):
    """Low-complexity prescribed-performance control (Bechlioulis & Rovithakis 2014):
    xi_1 = (e - c)/w, alpha = -k_1 T(xi_1), xi_2 = (e_dot - alpha)/rho_v(t), u = -k_2 T(xi_2),
    tau = J^T u."""

    name = "lc_ppc"
    """The name of the law."""

    def update(self, t, m):
        """Tau at the sample of ``m`` (before the saturation (3))."""
        q = np.asarray(m.q, dtype=float)
        J = kinematics_J(q)
        e = q - np.asarray(m.q_desired, dtype=float)
        e_dot = self.rate.update(m, J, e)
        c, w = _centre_and_width(m)
        xi_1 = (e - c) / w
        if np.any(np.abs(xi_1) >= 1.0):
            raise RuntimeError("lc_ppc: the error left its funnel")
        alpha = -self.g["k_position"] * _transform(xi_1)
        rho = _exponential(
            self.g["velocity_funnel_initial"],
            self.g["velocity_funnel_final"],
            self.g["velocity_funnel_rate"],
            float(m.t),
        )
        xi_2 = (e_dot - alpha) / rho
        if np.any(np.abs(xi_2) >= 1.0):
            raise RuntimeError("lc_ppc: the velocity error left its funnel")
        u = -self.g["k_velocity"] * _transform(xi_2)
        return J.T @ u


class FunnelDerivative(_FieldLaw):
    """Funnel control for relative degree two (Hackl et al. 2013) on the centred error:
    k_0 = 1/(1 - |e~|/w), k_1 = 1/(1 - |e~_dot|/psi_1(t)), u = -g_0 k_0^2 e~ - g_1 k_1 e~_dot,
    tau = J^T u."""

    name = "funnel"
    """The name of the law."""

    def reset(self, _scenario=None):
        """Clears the observer and the gains k_0, k_1 (a new run)."""
        super().reset(_scenario)
        self.k0 = np.ones(6)
        self.k1 = np.ones(6)

    def update(self, t, m):
        """Tau at the sample of ``m`` (before the saturation (3))."""
        q = np.asarray(m.q, dtype=float)
        J = kinematics_J(q)
        e = q - np.asarray(m.q_desired, dtype=float)
        e_dot = self.rate.update(m, J, e)
        c, w = _centre_and_width(m)
        c_dot = 0.5 * (np.asarray(m.funnel.upper_dot) + np.asarray(m.funnel.lower_dot))
        centred, centred_dot = e - c, e_dot - c_dot
        if np.any(np.abs(centred) >= w):
            raise RuntimeError("funnel: the error left its funnel")
        psi = _exponential(
            self.g["rate_funnel_initial"],
            self.g["rate_funnel_final"],
            self.g["rate_funnel_rate"],
            float(m.t),
        )
        if np.any(np.abs(centred_dot) >= psi):
            raise RuntimeError("funnel: the error rate left its funnel")
        self.k0 = 1.0 / (1.0 - np.abs(centred) / w)
        self.k1 = 1.0 / (1.0 - np.abs(centred_dot) / psi)
        u = (
            -self.g["gain_position"] * self.k0**2 * centred
            - self.g["gain_rate"] * self.k1 * centred_dot
        )
        return J.T @ u


def _skew(a):
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def kinematics_derivative_times(q, nu, nu_r):
    """J_dot(q, nu) nu_r: J_1_dot = J_1 S(omega); J_2_dot = dJ_2/dphi phi_dot + dJ_2/dtheta
    theta_dot with (phi_dot, theta_dot, psi_dot) = J_2 omega."""
    q = np.asarray(q, dtype=float)
    nu = np.asarray(nu, dtype=float)
    nu_r = np.asarray(nu_r, dtype=float)
    J = kinematics_J(q)
    omega = nu[3:]
    out = np.zeros(6)
    out[:3] = J[:3, :3] @ (_skew(omega) @ nu_r[:3])
    sp, cp, st, ct = np.sin(q[3]), np.cos(q[3]), np.sin(q[4]), np.cos(q[4])
    euler_dot = euler_rate_J2(q) @ omega
    tt, sec2 = st / ct, 1.0 / (ct * ct)
    d_phi = np.array([[0.0, cp * tt, -sp * tt], [0.0, -sp, -cp], [0.0, cp / ct, -sp / ct]])
    d_theta = np.array(
        [[0.0, sp * sec2, cp * sec2], [0.0, 0.0, 0.0], [0.0, sp * st * sec2, cp * st * sec2]]
    )
    out[3:] = (euler_dot[0] * d_phi + euler_dot[1] * d_theta) @ nu_r[3:]
    return out


class Backstepping(_FieldLaw):
    """Nonlinear backstepping on the nominal model (Fossen 2011, Ch. 13.3): nu_r = J^-1(q_d_dot
    - Lambda e), nu_r_dot = J^-1(q_d_ddot - Lambda e_dot - J_dot nu_r), z_2 = nu - nu_r,
    tau = M nu_r_dot + C(nu) nu_r + D nu_r + g(q) - J^T K_p e - K_d z_2. ``vehicle``: the model
    as the dict of :func:`auvfunnel.reference.default_params` (``inertia``, ``linear_damping``,
    ``weight`` ...)."""

    name = "backstepping"
    """The name of the law."""

    def __init__(self, gains: dict, vehicle: dict, velocity_measured: bool):
        self.vehicle = vehicle
        """The model (a vehicle dict of :func:`auvfunnel.reference.default_params`)."""
        super().__init__(gains, velocity_measured)

    def update(self, t, m):
        """Tau at the sample of ``m`` (before the saturation (3))."""
        q = np.asarray(m.q, dtype=float)
        J = kinematics_J(q)
        J_inv = np.linalg.inv(J)
        e = q - np.asarray(m.q_desired, dtype=float)
        e_dot = self.rate.update(m, J, e)
        qd_dot = np.asarray(m.q_desired_dot, dtype=float)
        nu = J_inv @ (qd_dot + e_dot) if self.rate.uses_observer else np.asarray(m.nu, dtype=float)
        lam = self.g["lambda_error"]
        nu_r = J_inv @ (qd_dot - lam * e)
        q_r_ddot = np.asarray(m.q_desired_ddot, dtype=float) - lam * e_dot
        nu_r_dot = J_inv @ (q_r_ddot - kinematics_derivative_times(q, nu, nu_r))
        z_2 = nu - nu_r
        M = np.asarray(self.vehicle["inertia"], dtype=float)
        D = np.asarray(self.vehicle["linear_damping"], dtype=float)
        return (
            M @ nu_r_dot
            + coriolis(M, nu) @ nu_r
            + D @ nu_r
            + restoring(q, self.vehicle)
            - J.T @ (self.g["k_p"] * e)
            - self.g["k_d"] * z_2
        )
