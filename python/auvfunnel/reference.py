"""Plain-NumPy reference implementation ("oracle") of the auvfunnel closed loop.

This module is the independent oracle that the tests compare the C++ implementation
against (to about 1e-12 relative). It is written directly from the model specification
(``docs/spec.md``, sections quoted as "docs/spec.md §x.y") and the paper it refers to (Elhaki, Shojaei, Shanahan,
Montazeri, IEEE Access 9, 2021; equation numbers quoted as "Eq. (n)"). It depends on
NumPy only and imports nothing else from the project; readability is preferred over speed.

Contents
--------
* Plant (docs/spec.md §1.1, Eq. 1-4): ``rotation_J1``, ``euler_rate_J2``, ``kinematics_J``, ``skew``,
  ``coriolis``, ``restoring``, ``unmodeled``, ``saturate``, ``saturation_nonlinearity``,
  ``disturbance``, ``plant_derivative``, ``simulate_open_loop``.
* Desired trajectories (docs/spec.md §1.3): ``desired`` (helix / constant / sinusoid / table).
* Controller (docs/spec.md §2, Eq. 5-35) and baselines (docs/spec.md §4): ``funnel``, ``error_transform``,
  ``pack_state``, ``unpack_state``, ``initial_state``, ``controller_evaluate``.
* Closed loop (docs/spec.md §3, 5): ``simulate_closed_loop``; the sampled-data (digital) loop with
  zero-order hold and measurement delay: ``simulate_sampled``.
* Scenarios (docs/spec.md §1.1-1.4, 2): ``default_params``.

Parameters are plain dicts of floats / NumPy arrays (see ``default_params`` for the keys).
The ablation switches of docs/chatter.md are optional keys of ``gains`` (absent: the paper's
law): ``critic_in_reinforcement``, ``critic_in_control``, ``h_term``, ``input_scale`` (79),
``tau_prev_applied``, ``firing_error_only``.

Choices made where the specification is not explicit (also listed in the report of the author):

* ``simulate_closed_loop``: the final sample at t_n is evaluated from the final state with
  the tau_prev a further step would use, i.e. the stage-1 commanded tau of the last step
  (so the sample equals the t_n sample of a longer run).
* A run stops at the first RK4 stage (any of the four) whose state is non-finite, has
  |cos theta| < 1e-6, produces a non-finite evaluation, or (nfrlc / ppc_mnn) has any
  |z_i| >= pi/2; ``status_time`` is that stage's time. The failing evaluation is not
  recorded; every recorded sample comes from a valid step-start evaluation.
* "nppofc" and "pd": the returned ``epsilon`` is e (the signal the controller uses),
  ``z`` is the true transform's z (used for the reported breach only), T = 1, Psi = 0.
  For "pd" every actor / critic intermediate is still computed as for "nppofc" (for the
  record) but tau is the PD law and all adaptive derivatives are 0.
"""

from types import SimpleNamespace

import numpy as np

N_AXES = 6
"""Degrees of freedom (x, y, z, phi, theta, psi)."""
N_HIDDEN = 6
"""N_h, sigmoids of the actor's hidden layer (18)."""
N_INPUT = 79  # length of x_hat (including the leading 1)
"""Length of the networks' input x_hat, the leading 1 included (docs/spec.md §2)."""
N_RULES = 6
"""N, rules of the critic IT2FNN (25)."""
STATE_SIZE = 6 + 6 + 6 + 6 + 7 * 6 + 79 * 6 + 12 * 6 + 6  # = 618
"""Size of the closed-loop state s = [q, nu, l1, l2, vec W, vec V, vec F, p_hat] (docs/spec.md §3)."""
CONTROLLERS = ("nfrlc", "ppc_mnn", "nppofc", "pd")
"""The controllers the reference implements."""
COS_THETA_MIN = 1e-6
"""A state with |cos theta| below this is singular (the run stops)."""

# slices of the packed closed-loop state (docs/spec.md §3)
_SL_Q = slice(0, 6)
_SL_NU = slice(6, 12)
_SL_L1 = slice(12, 18)
_SL_L2 = slice(18, 24)
_SL_W = slice(24, 24 + 42)
_SL_V = slice(66, 66 + 474)
_SL_F = slice(540, 540 + 72)
_SL_P = slice(612, 618)


def _vec(a):
    """Return ``a`` as a float NumPy array (no copy when it already is one)."""
    return np.asarray(a, dtype=float)


# ---------------------------------------------------------------------------
# Plant (docs/spec.md §1.1, paper Eq. 1-4)
# ---------------------------------------------------------------------------


def rotation_J1(q):
    """Body->inertial rotation J1(phi, theta, psi), zyx (roll-pitch-yaw) convention.

    docs/spec.md §1.1 (J = blkdiag(J1, J2)), paper Eq. (1): J1 = Rz(psi) Ry(theta) Rx(phi).
    """
    phi, theta, psi = q[3], q[4], q[5]
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    return np.array(
        [
            [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
            [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
            [-st, ct * sf, ct * cf],
        ]
    )


def euler_rate_J2(q):
    """Euler-angle rate matrix J2 = [[1, sphi tth, cphi tth], [0, cphi, -sphi],
    [0, sphi/cth, cphi/cth]].

    docs/spec.md §1.1, paper Eq. (1). Raises ValueError if |cos theta| < 1e-6 (singular attitude).
    """
    phi, theta = q[3], q[4]
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    if abs(ct) < COS_THETA_MIN:
        raise ValueError(
            "singular attitude: |cos(theta)| = %.3e < %.0e (theta = %.17g rad)"
            % (abs(ct), COS_THETA_MIN, theta)
        )
    tt = st / ct
    return np.array(
        [
            [1.0, sf * tt, cf * tt],
            [0.0, cf, -sf],
            [0.0, sf / ct, cf / ct],
        ]
    )


def kinematics_J(q):
    """J(q) = blkdiag(J1(q), J2(q)) (6,6), so that q_dot = J(q) nu. docs/spec.md §1.1, Eq. (1)."""
    J = np.zeros((6, 6))
    J[:3, :3] = rotation_J1(q)
    J[3:, 3:] = euler_rate_J2(q)
    return J


def skew(a):
    """Cross-product matrix S(a), S(a) b = a x b. docs/spec.md §1.1."""
    return np.array(
        [
            [0.0, -a[2], a[1]],
            [a[2], 0.0, -a[0]],
            [-a[1], a[0], 0.0],
        ]
    )


def coriolis(M, nu):
    """Coriolis/centripetal matrix C(nu) (6,6), general Fossen form for symmetric M.

    With M = [[M11, M12], [M21, M22]] (3x3 blocks), a1 = M11 v1 + M12 v2,
    a2 = M21 v1 + M22 v2: C = [[0, -S(a1)], [-S(a1), -S(a2)]]. For block-diagonal M
    this is docs/spec.md §1.1's C(nu) = [[0, -S(M1 v1)], [-S(M1 v1), -S(M2 v2)]]; paper Eq. (2).
    """
    M = np.asarray(M, dtype=float)
    v1, v2 = nu[:3], nu[3:]
    a1 = M[:3, :3] @ v1 + M[:3, 3:] @ v2
    a2 = M[3:, :3] @ v1 + M[3:, 3:] @ v2
    C = np.zeros((6, 6))
    C[:3, 3:] = -skew(a1)
    C[3:, :3] = -skew(a1)
    C[3:, 3:] = -skew(a2)
    return C


def restoring(q, vehicle):
    """Restoring vector g(q) (6,), general Fossen form for W, B, r_g, r_b.

    g = [(W-B) sth, -(W-B) cth sph, -(W-B) cth cph,
         -(yg W - yb B) cth cph + (zg W - zb B) cth sph,
          (zg W - zb B) sth + (xg W - xb B) cth cph,
         -(xg W - xb B) cth sph - (yg W - yb B) sth].
    Reduces to docs/spec.md §1.1's (0, 0, 0, W BG_z cth sph, W BG_z sth, 0) for W = B,
    r_g - r_b = (0, 0, BG_z); paper Eq. (2).
    """
    W = float(vehicle["weight"])
    B = float(vehicle["buoyancy"])
    xg, yg, zg = _vec(vehicle["center_of_gravity"])
    xb, yb, zb = _vec(vehicle["center_of_buoyancy"])
    phi, theta = q[3], q[4]
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    wb = W - B
    mx = xg * W - xb * B
    my = yg * W - yb * B
    mz = zg * W - zb * B
    return np.array(
        [
            wb * st,
            -wb * ct * sf,
            -wb * ct * cf,
            -my * ct * cf + mz * ct * sf,
            mz * st + mx * ct * cf,
            -mx * ct * sf - my * st,
        ]
    )


def unmodeled(nu, vehicle):
    """Unmodeled dynamics u_d(nu) = c * nu * |nu| (quadratic drag), docs/spec.md §1.1 table."""
    c = _vec(vehicle["quadratic_drag"])
    return c * nu * np.abs(nu)


def saturate(tau, vehicle):
    """Actuator saturation tau_s = clip(r tau, -tau_max, tau_max) elementwise, Eq. (3),
    docs/spec.md §1.1."""
    tau_max = _vec(vehicle["tau_max"])
    r = float(vehicle["saturation_ratio"])
    return np.clip(r * np.asarray(tau, dtype=float), -tau_max, tau_max)


def saturation_nonlinearity(tau, vehicle):
    """Saturation nonlinearity Delta tau = saturate(tau) - tau, Eq. (4)."""
    tau = np.asarray(tau, dtype=float)
    return saturate(tau, vehicle) - tau


def disturbance(t, environment):
    """External disturbance delta_i(t) = A_i sin(omega_i t + phase_i), docs/spec.md §1.2."""
    A = _vec(environment["disturbance_amplitude"])
    w = _vec(environment["disturbance_frequency"])
    ph = _vec(environment["disturbance_phase"])
    return A * np.sin(w * t + ph)


def relative_velocity(q, nu, environment):
    """The body velocity relative to the water, nu_r = nu - [J1(q)^T v_c; 0], for a constant
    inertial current v_c = ``environment["current_mean"]`` (absent or zero: nu_r = nu). The
    reference has no random current: a ``current_std`` above 0 raises ValueError."""
    nu = _vec(nu)
    std = environment.get("current_std")
    if std is not None and np.any(np.asarray(std, dtype=float) > 0.0):
        raise ValueError("current_std: the reference models a constant current only (std = 0)")
    mean = environment.get("current_mean")
    if mean is None or not np.any(np.asarray(mean, dtype=float)):
        return nu
    nu_r = nu.copy()
    nu_r[:3] -= rotation_J1(q).T @ np.asarray(mean, dtype=float)
    return nu_r


def plant_derivative(t, q, nu, tau_s, vehicle, environment):
    """Plant right-hand side, docs/spec.md §1.1, paper Eq. (1)-(2).

    q_dot = J(q) nu;  M nu_dot = -C(nu_r) nu_r - D nu_r - g(q) - u_d(nu_r) + tau_s + delta(t),
    nu_r = nu less the body-frame current (:func:`relative_velocity`; nu_r = nu without one).
    Returns (q_dot, nu_dot). Raises ValueError at a singular attitude (via J2).
    """
    q = _vec(q)
    nu = _vec(nu)
    M = np.asarray(vehicle["inertia"], dtype=float)
    D = np.asarray(vehicle["linear_damping"], dtype=float)
    q_dot = kinematics_J(q) @ nu
    nu_r = relative_velocity(q, nu, environment)
    rhs = (
        -coriolis(M, nu_r) @ nu_r
        - D @ nu_r
        - restoring(q, vehicle)
        - unmodeled(nu_r, vehicle)
        + _vec(tau_s)
        + disturbance(t, environment)
    )
    nu_dot = np.linalg.solve(M, rhs)
    return q_dot, nu_dot


def simulate_open_loop(
    vehicle, environment, q0, nu0, duration, dt, tau=None, tau_times=None, tau_values=None
):
    """Open-loop plant simulation with classical RK4 at fixed step dt (docs/spec.md §1.4).

    n = round(duration / dt) steps, n + 1 samples including t = 0. The input is either a
    constant ``tau`` (6,) or a table (``tau_times`` (m,), ``tau_values`` (m, 6)) linearly
    interpolated per axis at each RK4 stage time (held at the end values outside); in both
    cases it is passed through ``saturate`` (Eq. 3). Returns dict(t, q, nu).
    """
    if tau_times is not None:
        tt = _vec(tau_times)
        tv = np.asarray(tau_values, dtype=float).reshape(len(tt), 6)

        def tau_of(t):
            return saturate(np.array([np.interp(t, tt, tv[:, i]) for i in range(6)]), vehicle)
    else:
        tau_c = np.zeros(6) if tau is None else _vec(tau)
        tau_sat = saturate(tau_c, vehicle)

        def tau_of(t):
            return tau_sat

    def f(t, x):
        qd, nd = plant_derivative(t, x[:6], x[6:], tau_of(t), vehicle, environment)
        return np.concatenate([qd, nd])

    n = int(round(duration / dt))
    h = float(dt)
    x = np.concatenate([_vec(q0), _vec(nu0)])
    ts = np.arange(n + 1) * h
    xs = np.empty((n + 1, 12))
    xs[0] = x
    for k in range(n):
        t = ts[k]
        k1 = f(t, x)
        k2 = f(t + 0.5 * h, x + 0.5 * h * k1)
        k3 = f(t + 0.5 * h, x + 0.5 * h * k2)
        k4 = f(t + h, x + h * k3)
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        xs[k + 1] = x
    return {"t": ts, "q": xs[:, :6].copy(), "nu": xs[:, 6:].copy()}


# ---------------------------------------------------------------------------
# Desired trajectory (docs/spec.md §1.3)
# ---------------------------------------------------------------------------

_SPLINE_CACHE = {}


def _natural_spline_second_derivatives(times, values):
    """Second derivatives m_k of the natural cubic spline through (times, values).

    values is (n, 6) (one spline per column). Natural end conditions m_0 = m_{n-1} = 0;
    interior rows h_{k-1} m_{k-1} + 2 (h_{k-1} + h_k) m_k + h_k m_{k+1}
    = 6 [(y_{k+1} - y_k)/h_k - (y_k - y_{k-1})/h_{k-1}], solved with numpy.
    """
    n = len(times)
    m = np.zeros_like(values)
    if n <= 2:
        return m
    h = np.diff(times)
    slopes = np.diff(values, axis=0) / h[:, None]
    A = np.zeros((n - 2, n - 2))
    idx = np.arange(n - 2)
    A[idx, idx] = 2.0 * (h[:-1] + h[1:])
    A[idx[1:], idx[:-1]] = h[1:-1]
    A[idx[:-1], idx[1:]] = h[1:-1]
    rhs = 6.0 * (slopes[1:] - slopes[:-1])
    m[1:-1] = np.linalg.solve(A, rhs)
    return m


def _table_desired(t, trajectory):
    """Natural cubic spline per axis through trajectory['times'], ['poses'], with linear
    extrapolation using the end slopes outside [t_0, t_{n-1}] (q_d'' = 0 there)."""
    times = _vec(trajectory["times"])
    poses = np.asarray(trajectory["poses"], dtype=float).reshape(len(times), 6)
    if len(times) < 2 or np.any(np.diff(times) <= 0.0):
        raise ValueError("table trajectory needs >= 2 strictly increasing times")
    key = (times.tobytes(), poses.tobytes())
    m = _SPLINE_CACHE.get(key)
    if m is None:
        m = _natural_spline_second_derivatives(times, poses)
        if len(_SPLINE_CACHE) > 64:
            _SPLINE_CACHE.clear()
        _SPLINE_CACHE[key] = m
    n = len(times)

    def piece(k, tau):
        """Value, slope and curvature of interval k at time tau."""
        hk = times[k + 1] - times[k]
        A = (times[k + 1] - tau) / hk
        B = (tau - times[k]) / hk
        y0, y1 = poses[k], poses[k + 1]
        m0, m1 = m[k], m[k + 1]
        val = A * y0 + B * y1 + ((A**3 - A) * m0 + (B**3 - B) * m1) * hk**2 / 6.0
        der = (
            (y1 - y0) / hk - (3.0 * A**2 - 1.0) * hk * m0 / 6.0 + (3.0 * B**2 - 1.0) * hk * m1 / 6.0
        )
        acc = A * m0 + B * m1
        return val, der, acc

    if t < times[0]:
        _, d0, _ = piece(0, times[0])
        return poses[0] + d0 * (t - times[0]), d0, np.zeros(6)
    if t > times[-1]:
        _, d1, _ = piece(n - 2, times[-1])
        return poses[-1] + d1 * (t - times[-1]), d1, np.zeros(6)
    k = int(np.searchsorted(times, t, side="right")) - 1
    k = min(max(k, 0), n - 2)
    return piece(k, t)


def desired(t, trajectory):
    """Desired pose q_d(t) with exact first and second derivatives (docs/spec.md §1.3).

    kinds: "helix" (x = cx + R cos wt, y = cy + R sin wt, z = cz + climb t, phi = roll,
    theta = pitch, psi = yaw_0 + yaw_rate t), "constant" (pose), "sinusoid"
    (offset + amplitude sin(frequency t + phase)), "table" (natural cubic spline per axis,
    linear extrapolation outside the table). Returns (q_d, q_d_dot, q_d_ddot).
    """
    kind = trajectory["kind"]
    if kind == "helix":
        R = float(trajectory["radius"])
        w = float(trajectory["angular_rate"])
        c = _vec(trajectory["center"])
        climb = float(trajectory["climb_rate"])
        yr = float(trajectory["yaw_rate"])
        cw, sw = np.cos(w * t), np.sin(w * t)
        qd = np.array(
            [
                c[0] + R * cw,
                c[1] + R * sw,
                c[2] + climb * t,
                float(trajectory["roll"]),
                float(trajectory["pitch"]),
                float(trajectory["yaw_0"]) + yr * t,
            ]
        )
        qd1 = np.array([-R * w * sw, R * w * cw, climb, 0.0, 0.0, yr])
        qd2 = np.array([-R * w * w * cw, -R * w * w * sw, 0.0, 0.0, 0.0, 0.0])
        return qd, qd1, qd2
    if kind == "constant":
        return _vec(trajectory["pose"]).copy(), np.zeros(6), np.zeros(6)
    if kind == "sinusoid":
        off = _vec(trajectory["offset"])
        amp = _vec(trajectory["amplitude"])
        fr = _vec(trajectory["frequency"])
        ph = _vec(trajectory["phase"])
        arg = fr * t + ph
        return off + amp * np.sin(arg), amp * fr * np.cos(arg), -amp * fr * fr * np.sin(arg)
    if kind == "table":
        return _table_desired(t, trajectory)
    raise ValueError("unknown trajectory kind %r" % (kind,))


# ---------------------------------------------------------------------------
# Funnel and performance transformation (docs/spec.md §2, paper Eq. 5-12)
# ---------------------------------------------------------------------------


def funnel(t, gains):
    """Prescribed-performance funnel, docs/spec.md §2 "Funnel", paper Eq. (5)-(7).

    eta = (eta_0 - eta_inf) exp(-a t) + eta_inf, eta_lower = -alpha eta,
    eta_upper = beta eta, with exact first and second time derivatives.
    """
    eta0 = _vec(gains["eta_0"])
    etainf = _vec(gains["eta_inf"])
    a = _vec(gains["a"])
    alpha = _vec(gains["alpha"])
    beta = _vec(gains["beta"])
    ex = (eta0 - etainf) * np.exp(-a * t)
    eta = ex + etainf
    eta_dot = -a * ex
    eta_ddot = a * a * ex
    return {
        "eta": eta,
        "eta_dot": eta_dot,
        "eta_ddot": eta_ddot,
        "eta_lower": -alpha * eta,
        "eta_lower_dot": -alpha * eta_dot,
        "eta_lower_ddot": -alpha * eta_ddot,
        "eta_upper": beta * eta,
        "eta_upper_dot": beta * eta_dot,
        "eta_upper_ddot": beta * eta_ddot,
    }


def error_transform(e, f):
    """Performance transformation, docs/spec.md §2 "Transformation (8)-(12)", paper Eq. (8)-(12).

    z = (pi/2)(2e - eta_u - eta_l)/(eta_u - eta_l); epsilon = tan z;
    T = pi sec^2 z / (eta_u - eta_l);
    d eps/d eta_u = pi sec^2 z (eta_l - e)/(eta_u - eta_l)^2;
    d eps/d eta_l = pi sec^2 z (e - eta_u)/(eta_u - eta_l)^2;
    Psi = d eps/d eta_u * eta_u_dot + d eps/d eta_l * eta_l_dot.
    ``f`` is the dict returned by ``funnel``.
    """
    e = _vec(e)
    el, eu = f["eta_lower"], f["eta_upper"]
    width = eu - el
    z = 0.5 * np.pi * (2.0 * e - eu - el) / width
    eps = np.tan(z)
    sec2 = 1.0 / np.cos(z) ** 2
    T = np.pi * sec2 / width
    d_up = np.pi * sec2 * (el - e) / width**2
    d_lo = np.pi * sec2 * (e - eu) / width**2
    Psi = d_up * f["eta_upper_dot"] + d_lo * f["eta_lower_dot"]
    return {
        "z": z,
        "epsilon": eps,
        "T": T,
        "d_eps_d_eta_upper": d_up,
        "d_eps_d_eta_lower": d_lo,
        "Psi": Psi,
    }


# ---------------------------------------------------------------------------
# Closed-loop state (docs/spec.md §3)
# ---------------------------------------------------------------------------


def pack_state(q, nu, l1, l2, W, V, F, p_hat):
    """s = [q, nu, l1, l2, vec(W), vec(V), vec(F), p_hat] (618,), vec column-major
    (order='F'); W (7,6), V (79,6), F (12,6). docs/spec.md §3."""
    return np.concatenate(
        [
            _vec(q),
            _vec(nu),
            _vec(l1),
            _vec(l2),
            np.asarray(W, dtype=float).reshape(7, 6).ravel(order="F"),
            np.asarray(V, dtype=float).reshape(79, 6).ravel(order="F"),
            np.asarray(F, dtype=float).reshape(12, 6).ravel(order="F"),
            _vec(p_hat),
        ]
    )


def unpack_state(s):
    """Inverse of ``pack_state``: dict(q, nu, l1, l2, W, V, F, p_hat). docs/spec.md §3."""
    s = np.asarray(s, dtype=float)
    if s.shape != (STATE_SIZE,):
        raise ValueError("closed-loop state must have shape (%d,), got %s" % (STATE_SIZE, s.shape))
    return {
        "q": s[_SL_Q].copy(),
        "nu": s[_SL_NU].copy(),
        "l1": s[_SL_L1].copy(),
        "l2": s[_SL_L2].copy(),
        "W": s[_SL_W].reshape(7, 6, order="F").copy(),
        "V": s[_SL_V].reshape(79, 6, order="F").copy(),
        "F": s[_SL_F].reshape(12, 6, order="F").copy(),
        "p_hat": s[_SL_P].copy(),
    }


def _check_controller(controller):
    if controller not in CONTROLLERS:
        raise ValueError(
            "unknown controller %r (expected one of %s)" % (controller, ", ".join(CONTROLLERS))
        )


def initial_state(params, controller="nfrlc"):
    """Initial closed-loop state, docs/spec.md §2 (Observer "Initial", Actor/Critic "Initial",
    p_hat(0) = p0) and docs/spec.md §4 (l1(0) = e(0) for nppofc / pd).

    W = V = F = 0, p_hat = p0, l2 = 0, l1 = epsilon(0) ("nfrlc", "ppc_mnn") or e(0)
    ("nppofc", "pd"). Raises ValueError naming axis, error and bounds if an initial error
    is not strictly inside its funnel (Assumption 1), for every controller.
    """
    _check_controller(controller)
    gains = params["gains"]
    q0 = _vec(params["q0"])
    nu0 = _vec(params["nu0"])
    qd, _, _ = desired(0.0, params["trajectory"])
    e0 = q0 - qd
    f0 = funnel(0.0, gains)
    el, eu = f0["eta_lower"], f0["eta_upper"]
    for i in range(6):
        if not (el[i] < e0[i] < eu[i]):
            raise ValueError(
                "initial error outside the funnel (Assumption 1) on axis %d: "
                "e = %.17g, bounds (eta_lower, eta_upper) = (%.17g, %.17g)"
                % (i + 1, e0[i], el[i], eu[i])
            )
    if controller in ("nfrlc", "ppc_mnn"):
        l1 = error_transform(e0, f0)["epsilon"]
    else:
        l1 = e0.copy()
    return pack_state(
        q0,
        nu0,
        l1,
        np.zeros(6),
        np.zeros((7, 6)),
        np.zeros((79, 6)),
        np.zeros((12, 6)),
        _vec(gains["p0"]),
    )


# ---------------------------------------------------------------------------
# Controller (docs/spec.md §2 and 4, paper Eq. 13-35)
# ---------------------------------------------------------------------------


def _sigmoid(xi):
    """Overflow-free logistic 1/(1 + exp(-xi)) (docs/spec.md §2 "Actor MNN")."""
    out = np.empty_like(xi)
    pos = xi >= 0.0
    out[pos] = 1.0 / (1.0 + np.exp(-xi[pos]))
    ex = np.exp(xi[~pos])
    out[~pos] = ex / (1.0 + ex)
    return out


def _critic_firing(x_hat, means, width):
    """Normalised firing strengths of the critic's 6 rules for one width, in the log
    domain: log f_j = -0.5 sum_i ((x_i - m_j)/width)^2 over the inputs given (all 79 of
    x_hat in the paper), then a max-shifted softmax (docs/spec.md §2 "Critic IT2FNN", Eq. 25-26)."""
    d = (x_hat[:, None] - means[None, :]) / width
    logf = -0.5 * np.sum(d * d, axis=0)
    w = np.exp(logf - np.max(logf))
    return w / np.sum(w)


def controller_evaluate(t, s, tau_prev, params, controller="nfrlc"):
    """Evaluate the controller, observer, adaptive laws and plant at (t, s).

    docs/spec.md §2 (NFRLC, Eq. 5-35), docs/spec.md §3 (state), docs/spec.md §4 (baselines "ppc_mnn", "nppofc",
    "pd"). ``tau_prev`` is the commanded tau held for the x_hat input (docs/spec.md §2 "Actor MNN").
    Returns a dict with every intermediate (see the module brief) and ``derivative`` (618,),
    the closed-loop state derivative packed like the state.
    """
    _check_controller(controller)
    gains = params["gains"]
    vehicle = params["vehicle"]
    environment = params["environment"]
    st = unpack_state(s)
    q, nu, l1, l2 = st["q"], st["nu"], st["l1"], st["l2"]
    W, V, F, p_hat = st["W"], st["V"], st["F"], st["p_hat"]
    tau_prev = _vec(tau_prev)

    k_o = float(gains["k_o"])
    lam1 = float(gains["lambda_1"])
    Lam = _vec(gains["lambda_epsilon"])

    # desired trajectory, error, funnel, transformation (docs/spec.md §1.3, 2; Eq. 5-12)
    qd, qd1, qd2 = desired(t, params["trajectory"])
    e = q - qd
    f = funnel(t, gains)
    tr = error_transform(e, f)
    z = tr["z"]
    breach = bool(np.any(np.abs(z) >= 0.5 * np.pi))
    J = kinematics_J(q)
    if controller in ("nfrlc", "ppc_mnn"):
        eps = tr["epsilon"]
        T = tr["T"]
        Psi = tr["Psi"]
    else:  # "nppofc", "pd": no performance transformation (docs/spec.md §4)
        eps = e.copy()
        T = np.ones(6)
        Psi = np.zeros(6)
    D_frak = T[:, None] * J  # diag(T) J(q)
    kappa = Psi - T * qd1

    # high-gain observer, order 2 (Eq. 21-22)
    eps_dot_hat = l2 / k_o
    eps_f = eps_dot_hat + Lam * eps / np.sqrt(1.0 + eps @ eps)
    nu_hat = np.linalg.solve(D_frak, eps_dot_hat - kappa)
    l1_dot = l2 / k_o
    l2_dot = (-lam1 * l2 - l1 + eps) / k_o

    # actor MNN (Eq. 18-20, 23)
    x_hat = np.concatenate(
        [
            [1.0],
            eps,
            eps_dot_hat,
            nu_hat,
            saturate(tau_prev, vehicle) if gains.get("tau_prev_applied", False) else tau_prev,
            f["eta_lower"],
            f["eta_lower_dot"],
            f["eta_lower_ddot"],
            f["eta_upper"],
            f["eta_upper_dot"],
            f["eta_upper_ddot"],
            q,
            qd1,
            qd2,
        ]
    )
    # ablation (docs/chatter.md): x_hat scaled entry by entry (default 1, the paper)
    x_hat = x_hat * _vec(gains.get("input_scale", np.ones(79)))
    xi = V.T @ x_hat
    sb = _sigmoid(xi)
    sigma = np.concatenate([[1.0], sb])
    sigma_prime = np.zeros((7, 6))
    sigma_prime[1:, :] = np.diag(sb * (1.0 - sb))
    actor_output = W.T @ sigma

    # critic IT2FNN (Eq. 25-29)
    means = _vec(gains["critic_means"])
    # ablation: memberships over the error block epsilon only (default: all 79 inputs)
    critic_x = x_hat[1:7] if gains.get("firing_error_only", False) else x_hat
    sig_f = np.concatenate(
        [
            _critic_firing(critic_x, means, float(gains["sigma_lower"])),
            _critic_firing(critic_x, means, float(gains["sigma_upper"])),
        ]
    )
    critic_output = 0.5 * (F.T @ sig_f)
    norm_eps_f = np.linalg.norm(eps_f)
    if controller == "nfrlc" and gains.get("critic_in_reinforcement", True):
        S_x = eps_f + norm_eps_f * critic_output  # eps_f + 0.5 ||eps_f|| F^T sigma_f
    else:
        S_x = eps_f.copy()

    # robust terms (Eq. 31)
    sp_xi = sigma_prime @ xi  # sigma' V^T x_hat (7,)
    a_term = np.linalg.norm(sp_xi) + np.linalg.norm(sigma)
    xx = x_hat @ x_hat
    Wt_sp = W.T @ sigma_prime  # (6,6)
    sfF = sig_f @ F  # sigma_f^T F (6,)
    rho4 = a_term**2 + xx * np.sum(Wt_sp * Wt_sp)
    if controller == "nfrlc":
        rho1 = a_term**2 * (sfF @ sfF)
        v2 = sfF @ Wt_sp
        rho2 = xx * (v2 @ v2)
        M3 = np.outer(sig_f, sigma) @ W  # sigma_f sigma^T W (12,6)
        rho3 = np.sum(M3 * M3)
    else:
        rho1 = rho2 = rho3 = 0.0
    rho = np.array([rho1, rho2, rho3, rho4])

    # control law (Eq. 30)
    k_rob = _vec(gains["k_robust"])
    H = np.tanh(eps_f / _vec(gains["c_r"]))
    # ablations: the critic's robust terms rho_1..3 and the -H p_hat term of (30)
    robust = k_rob @ rho if gains.get("critic_in_control", True) else k_rob[3] * rho[3]
    hbar = -robust * eps_f - (H * p_hat if gains.get("h_term", True) else 0.0)
    if controller == "pd":
        tau = J.T @ (-_vec(gains["pd_kp"]) * e - _vec(gains["pd_kd"]) * eps_dot_hat)
    else:
        tau = D_frak.T @ (-_vec(gains["k_p"]) * eps_f - actor_output + hbar)
    tau_s = saturate(tau, vehicle)

    # adaptive laws (Eq. 32-35)
    gw, dw = float(gains["gamma_w"]), float(gains["delta_w"])
    gv, dv = float(gains["gamma_v"]), float(gains["delta_v"])
    gf, df = float(gains["gamma_f"]), float(gains["delta_f"])
    if controller == "pd":
        W_dot = np.zeros((7, 6))
        V_dot = np.zeros((79, 6))
        F_dot = np.zeros((12, 6))
        p_dot = np.zeros(6)
    else:
        W_dot = gw * np.outer(sigma - sp_xi, S_x) - dw * gw * W
        V_dot = gv * np.outer(x_hat, S_x @ Wt_sp) - dv * gv * V
        if controller == "nfrlc":
            F_dot = gf * norm_eps_f * np.outer(sig_f, actor_output) - df * gf * F
        else:
            F_dot = np.zeros((12, 6))
        p_dot = _vec(gains["q_gain"]) * (
            H * eps_f - _vec(gains["theta"]) * (p_hat - _vec(gains["p0"]))
        )

    # plant (Eq. 1-3)
    q_dot, nu_dot = plant_derivative(t, q, nu, tau_s, vehicle, environment)

    eps_dot_true = D_frak @ nu + kappa
    derivative = pack_state(q_dot, nu_dot, l1_dot, l2_dot, W_dot, V_dot, F_dot, p_dot)

    return {
        "q_d": qd,
        "q_d_dot": qd1,
        "q_d_ddot": qd2,
        "e": e,
        "funnel": f,
        "z": z,
        "epsilon": eps,
        "T": T,
        "Psi": Psi,
        "D_frak": D_frak,
        "kappa": kappa,
        "epsilon_dot_hat": eps_dot_hat,
        "filtered_error_hat": eps_f,
        "nu_hat": nu_hat,
        "x_hat": x_hat,
        "xi": xi,
        "sigma": sigma,
        "sigma_prime": sigma_prime,
        "actor_output": actor_output,
        "sigma_f": sig_f,
        "critic_output": critic_output,
        "reinforcement": S_x,
        "rho": rho,
        "H": H,
        "hbar": hbar,
        "tau": tau,
        "tau_s": tau_s,
        "W_dot": W_dot,
        "V_dot": V_dot,
        "F_dot": F_dot,
        "p_dot": p_dot,
        "l1_dot": l1_dot,
        "l2_dot": l2_dot,
        "q_dot": q_dot,
        "nu_dot": nu_dot,
        "epsilon_dot_true": eps_dot_true,
        "observer_error": eps_dot_hat - eps_dot_true,
        "breach": breach,
        "derivative": derivative,
    }


# ---------------------------------------------------------------------------
# Closed-loop simulation (docs/spec.md §3, 5)
# ---------------------------------------------------------------------------

_RECORD_KEYS = (
    "t",
    "q",
    "q_desired",
    "e",
    "eta_lower",
    "eta_upper",
    "epsilon",
    "nu",
    "nu_hat",
    "observer_error",
    "filtered_error_hat",
    "tau",
    "tau_applied",
    "p_hat",
    "W_norm",
    "V_norm",
    "F_norm",
    "reinforcement",
    "rho",
    "W",
    "V",
)


def _record_row(t, s, ev):
    """One recorded sample (docs/spec.md §5) from a step-start state and its evaluation."""
    st = unpack_state(s)
    return {
        "t": t,
        "q": st["q"],
        "q_desired": ev["q_d"],
        "e": ev["e"],
        "eta_lower": ev["funnel"]["eta_lower"],
        "eta_upper": ev["funnel"]["eta_upper"],
        "epsilon": ev["epsilon"],
        "nu": st["nu"],
        "nu_hat": ev["nu_hat"],
        "observer_error": ev["observer_error"],
        "filtered_error_hat": ev["filtered_error_hat"],
        "tau": ev["tau"],
        "tau_applied": ev["tau_s"],
        "p_hat": st["p_hat"],
        "W_norm": np.linalg.norm(st["W"]),
        "V_norm": np.linalg.norm(st["V"]),
        "F_norm": np.linalg.norm(st["F"]),
        "reinforcement": ev["reinforcement"],
        "rho": ev["rho"],
        "W": s[_SL_W].copy(),
        "V": s[_SL_V].copy(),
    }


def simulate_closed_loop(params, controller="nfrlc", duration=None, record_every=1):
    """Closed-loop simulation with classical RK4 over the 618-state (docs/spec.md §3).

    h = params['dt'], n = round(duration / h) steps (duration defaults to
    params['duration']). The controller is evaluated at every RK4 stage from that stage's
    state and time; tau_prev (the x_hat input) is the commanded tau of the first stage of
    the previous step, held for all four stages (zeros in the first step). Samples
    (docs/spec.md §5) are recorded at the start of every ``record_every``-th step (k = 0 included)
    with the stage-1 quantities, plus a final sample at t_n (evaluated from the final state
    with the stage-1 tau of the last step as tau_prev). The run stops early at the first
    stage with a non-finite number ("diverged"), |cos theta| < 1e-6
    ("singular_attitude") or, for "nfrlc" / "ppc_mnn", any |z_i| >= pi/2
    ("funnel_breach", docs/spec.md §2). Returns a dict of stacked arrays plus ``status``,
    ``status_time`` and ``status_detail``.
    """
    _check_controller(controller)
    if duration is None:
        duration = params["duration"]
    h = float(params["dt"])
    n = int(round(float(duration) / h))
    record_every = max(int(record_every), 1)
    enforce_funnel = controller in ("nfrlc", "ppc_mnn")

    rows = []
    status, status_time, status_detail = "finished", float(n * h), ""

    def stage(t, x, tau_hold):
        """Evaluate one stage; return (evaluation, None) or (None, (status, detail))."""
        if not np.all(np.isfinite(x)):
            return None, ("diverged", "non-finite closed-loop state")
        if abs(np.cos(x[4])) < COS_THETA_MIN:
            return None, (
                "singular_attitude",
                "|cos(theta)| < %.0e, theta = %.17g" % (COS_THETA_MIN, x[4]),
            )
        ev = controller_evaluate(t, x, tau_hold, params, controller)
        if enforce_funnel and ev["breach"]:
            z = ev["z"]
            i = int(np.argmax(np.abs(z)))
            return None, (
                "funnel_breach",
                "axis %d: e = %.17g, bounds (%.17g, %.17g), z = %.17g"
                % (
                    i + 1,
                    ev["e"][i],
                    ev["funnel"]["eta_lower"][i],
                    ev["funnel"]["eta_upper"][i],
                    z[i],
                ),
            )
        if not (np.all(np.isfinite(ev["derivative"])) and np.all(np.isfinite(ev["tau"]))):
            return None, ("diverged", "non-finite controller / plant evaluation")
        return ev, None

    s = initial_state(params, controller)
    tau_prev = np.zeros(6)
    for k in range(n + 1):
        t = k * h
        ev1, fail = stage(t, s, tau_prev)
        if fail is not None:
            status, status_detail = fail
            status_time = t
            break
        if k % record_every == 0 or k == n:
            rows.append(_record_row(t, s, ev1))
        if k == n:
            break
        # stages 2-4 of classical RK4, all with the same held tau_prev
        k1 = ev1["derivative"]
        slopes = [k1]
        for c_t, c_x in ((0.5, 0.5), (0.5, 0.5), (1.0, 1.0)):
            ev, fail = stage(t + c_t * h, s + c_x * h * slopes[-1], tau_prev)
            if fail is not None:
                status, status_detail = fail
                status_time = t + c_t * h
                break
            slopes.append(ev["derivative"])
        if fail is not None:
            break
        k1, k2, k3, k4 = slopes
        s = s + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        tau_prev = ev1["tau"]

    out = {}
    for key in _RECORD_KEYS:
        if rows:
            out[key] = np.array([r[key] for r in rows])
        else:
            out[key] = np.zeros((0,))
    out["status"] = status
    out["status_time"] = float(status_time)
    out["status_detail"] = status_detail
    return out


# ---------------------------------------------------------------------------
# Sampled-data (digital) loop
# ---------------------------------------------------------------------------


class SampledMeasurement:
    """What a controller reads at a sample time t_k of :func:`simulate_sampled` (the same
    attribute names as ``auvfunnel.Measurement``)."""

    def __init__(self, t, period, q, nu, q_desired, q_desired_dot, q_desired_ddot, f, tau_prev):
        self.t = t
        """Sample time t_k [s]."""
        self.period = period
        """Control period T_c [s]."""
        self.q = q.copy()
        """Measured pose (delayed) [m, rad]."""
        self.nu = None if nu is None else nu.copy()
        """Measured body velocity, or None."""
        self.has_velocity = nu is not None
        """Whether nu is measured."""
        self.q_desired = q_desired.copy()
        """Q_d(t_k)."""
        self.q_desired_dot = q_desired_dot.copy()
        """Dq_d/dt(t_k)."""
        self.q_desired_ddot = q_desired_ddot.copy()
        """D^2q_d/dt^2(t_k)."""
        self.eta_lower = f["eta_lower"].copy()
        """Lower funnel bound at t_k."""
        self.eta_upper = f["eta_upper"].copy()
        """Upper funnel bound at t_k."""
        self.tau_applied_previous = tau_prev.copy()
        """Tau_s held over the previous period."""
        self.funnel = SimpleNamespace(
            lower=f["eta_lower"].copy(),
            upper=f["eta_upper"].copy(),
            lower_dot=f["eta_lower_dot"].copy(),
            upper_dot=f["eta_upper_dot"].copy(),
        )
        """The funnel bounds and their rates at t_k (``lower``, ``upper``, ``lower_dot``,
        ``upper_dot``; the names of :class:`auvfunnel.FunnelState`)."""


def simulate_sampled(
    params,
    controller,
    control_period,
    measurement_delay=0.0,
    duration=None,
    measure_velocity=False,
):
    """Sampled-data closed loop: the plant by RK4 at h = params['dt'] under a zero-order hold.

    Sample times t_k = k T_c (T_c = ``control_period``, a whole number m of steps h). At t_k
    the controller reads the plant's pose (and, with ``measure_velocity``, its velocity) of
    t_k - ``measurement_delay`` (d whole steps; the pose at t = 0 before that), q_d and the
    funnel of t_k and the tau_s held over the previous period, and returns tau_k; tau_s,k =
    saturate(tau_k) is held over [t_k, t_k+1) while the plant is integrated (disturbance at the
    RK4 stage times). ``controller`` is an object with ``update(t, measurement) -> tau`` (and
    ``reset(params)``, called first) or a built-in name: then the law's own states advance once
    per period by one classical RK4 step of T_c of its ODE, every stage evaluated at t_k with
    the held measurement and tau_prev = tau_k-1 (the true velocity only feeds the diagnostic
    observer error). Samples are taken at every step start, with the controller's signals of
    the last update. The funnel is monitored at every step on the pose of now (enforced, i.e.
    the run stops, for "nfrlc" / "ppc_mnn"). Returns dict(t, q, nu, tau, tau_applied, e,
    status, status_time).
    """
    h = float(params["dt"])
    if duration is None:
        duration = params["duration"]
    n = int(round(float(duration) / h))
    m = int(round(float(control_period) / h))
    d = int(round(float(measurement_delay) / h))
    if m < 1 or abs(m * h - control_period) > 1e-9 * max(control_period, h):
        raise ValueError("control_period must be a whole multiple (>= 1) of dt")
    builtin = isinstance(controller, str)
    if builtin:
        _check_controller(controller)
        enforce = controller in ("nfrlc", "ppc_mnn")
        c = initial_state(params, controller)
    else:
        enforce = False
        controller.reset(params)
    vehicle, environment = params["vehicle"], params["environment"]
    x = np.concatenate([_vec(params["q0"]), _vec(params["nu0"])])
    history = []
    tau_prev = np.zeros(6)
    tau_s = np.zeros(6)
    rows = {k: [] for k in ("t", "q", "nu", "tau", "tau_applied", "e")}
    status, status_time = "finished", n * h
    tau = np.zeros(6)

    def f(t, y):
        qd, nd = plant_derivative(t, y[:6], y[6:], tau_s, vehicle, environment)
        return np.concatenate([qd, nd])

    for k in range(n + 1):
        t = k * h
        if not np.all(np.isfinite(x)) or abs(np.cos(x[4])) < COS_THETA_MIN:
            status, status_time = "diverged_or_singular", t
            break
        history.append(x.copy())
        q_d, q_d_dot, q_d_ddot = desired(t, params["trajectory"])
        fu = funnel(t, params["gains"])
        e = x[:6] - q_d
        if enforce and not np.all((e > fu["eta_lower"]) & (e < fu["eta_upper"])):
            status, status_time = "funnel_breach", t
            break
        if k % m == 0:
            seen = history[max(k - d, 0)]
            meas = SampledMeasurement(
                t,
                m * h,
                seen[:6],
                seen[6:] if measure_velocity else None,
                q_d,
                q_d_dot,
                q_d_ddot,
                fu,
                tau_s,
            )
            if builtin:
                s = c.copy()
                s[_SL_Q] = seen[:6]
                s[_SL_NU] = x[6:]
                ev = controller_evaluate(t, s, tau_prev, params, controller)
                if enforce and ev["breach"]:
                    status, status_time = "funnel_breach", t
                    break

                def held(derivative):
                    out = derivative.copy()
                    out[:12] = 0.0  # the plant blocks of the controller's ODE are held
                    return out

                slopes = [held(ev["derivative"])]
                for a in (0.5, 0.5, 1.0):
                    ev_a = controller_evaluate(
                        t, s + a * m * h * slopes[-1], tau_prev, params, controller
                    )
                    slopes.append(held(ev_a["derivative"]))
                k1, k2, k3, k4 = slopes
                c = s + (m * h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
                tau = ev["tau"]
                tau_prev = tau
            else:
                tau = np.asarray(controller.update(t, meas), dtype=float).reshape(6)
            tau_s = saturate(tau, vehicle)
        for key, value in (
            ("t", t),
            ("q", x[:6].copy()),
            ("nu", x[6:].copy()),
            ("tau", tau.copy()),
            ("tau_applied", tau_s.copy()),
            ("e", e),
        ):
            rows[key].append(value)
        if k == n:
            break
        k1 = f(t, x)
        k2 = f(t + 0.5 * h, x + 0.5 * h * k1)
        k3 = f(t + 0.5 * h, x + 0.5 * h * k2)
        k4 = f(t + h, x + h * k3)
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    out = {key: np.array(value) for key, value in rows.items()}
    out["status"] = status
    out["status_time"] = float(status_time)
    return out


# ---------------------------------------------------------------------------
# Scenarios (docs/spec.md §1.1-1.4, 2)
# ---------------------------------------------------------------------------


def default_params(scenario=1):
    """Benchmark parameters: vehicle "pe1999" (docs/spec.md §1.1), environment (docs/spec.md §1.2), helix
    (docs/spec.md §1.3), initial state and run (docs/spec.md §1.4), NFRLC gains of Scenario 1 or 2 (docs/spec.md §2,
    paper Section IV), PD baseline gains (docs/spec.md §4). The docs/spec.md §1.2 "10 cos 0.1t" terms are
    written as sin(0.1t + pi/2)."""
    if scenario not in (1, 2):
        raise ValueError("scenario must be 1 or 2, got %r" % (scenario,))
    vehicle = {
        "inertia": np.diag([215.0, 265.0, 265.0, 40.0, 80.0, 80.0]),
        "linear_damping": np.diag([70.0, 100.0, 100.0, 30.0, 50.0, 50.0]),
        "quadratic_drag": np.array([100.0, 200.0, 200.0, 50.0, 100.0, 100.0]),
        "weight": 1813.0,
        "buoyancy": 1813.0,
        "center_of_gravity": np.array([0.0, 0.0, 0.02]),
        "center_of_buoyancy": np.array([0.0, 0.0, 0.0]),
        "tau_max": np.array([300.0, 300.0, 300.0, 100.0, 100.0, 100.0]),
        "saturation_ratio": 1.0,
    }
    environment = {
        "disturbance_amplitude": np.array([10.0, 10.0, 10.0, 2.0, 2.0, 2.0]),
        "disturbance_frequency": np.array([0.1, 0.1, 0.2, 0.1, 0.1, 0.2]),
        "disturbance_phase": np.array([0.0, 0.5 * np.pi, 0.0, 0.0, 0.5 * np.pi, 0.0]),
    }
    trajectory = {
        "kind": "helix",
        "radius": 5.0,
        "angular_rate": 0.1,
        "center": np.array([0.0, 5.0, 5.0]),
        "climb_rate": 0.1,
        "yaw_rate": 0.05,
        "yaw_0": 0.0,
        "roll": 0.0,
        "pitch": 0.0,
    }
    gains = {
        "eta_0": np.array([2.0, 2.0, 2.0, 1.0, 1.0, 1.0]),
        "eta_inf": np.array([0.01, 0.01, 0.01, 0.02, 0.02, 0.02]),
        "a": np.array([0.055, 0.055, 0.055, 0.1, 0.1, 0.1]),
        "alpha": np.array([5.0, 5.0, 7.0, 1.0, 1.0, 1.0]),
        "beta": np.array([5.0, 5.0, 7.0, 1.2, 1.2, 1.2]),
        "lambda_epsilon": np.ones(6),
        "k_o": 10.0,
        "lambda_1": 10.0,
        "sigma_upper": 1.0,
        "sigma_lower": 0.1,
        "critic_means": np.array([-10.0, -6.0, -2.0, 2.0, 6.0, 10.0]),
        "gamma_w": 0.01,
        "delta_w": 1.0,
        "gamma_v": 2.0,
        "delta_v": 0.1,
        "gamma_f": 1.0,
        "delta_f": 0.01,
        "q_gain": 2.0 * np.array([0.1, 0.1, 0.1, 1.0, 1.0, 1.0]),
        "theta": 0.1 * np.array([3.0, 1.5, 10.0, 1.0, 1.0, 1.0]),
        "p0": 1.7 * np.ones(6),
        "c_r": 0.5 * np.ones(6),
        "k_robust": 1.5 * np.ones(4),
        "k_p": 8.0 * np.ones(6),
        "pd_kp": np.array([100.0, 100.0, 100.0, 50.0, 50.0, 50.0]),
        "pd_kd": np.array([300.0, 300.0, 300.0, 60.0, 60.0, 60.0]),
    }
    if scenario == 2:
        gains["a"] = np.array([0.1, 0.1, 0.1, 0.1, 0.1, 0.1])
        gains["lambda_epsilon"] = np.array([12.0, 12.0, 12.0, 1.0, 1.0, 1.0])
    return {
        "vehicle": vehicle,
        "environment": environment,
        "trajectory": trajectory,
        "gains": gains,
        "q0": np.array([10.0, 10.0, 10.0, 0.25 * np.pi, 0.25 * np.pi, 0.25 * np.pi]),
        "nu0": np.zeros(6),
        "duration": 100.0,
        "dt": 1e-3,
    }


# ---------------------------------------------------------------------------
# Self-checks and demo
# ---------------------------------------------------------------------------


def _self_check(verbose=True):
    """Consistency checks of the oracle against itself (finite differences etc.)."""
    rng = np.random.default_rng(0)
    p = default_params(1)
    g = p["gains"]

    def report(name, err, tol):
        ok = err <= tol
        if verbose:
            print("  %-55s %.2e (tol %.0e) %s" % (name, err, tol, "ok" if ok else "FAIL"))
        assert ok, name

    # funnel derivatives by central differences
    hh = 1e-5
    for t in (0.0, 3.7, 40.0):
        f0, fp, fm = funnel(t, g), funnel(t + hh, g), funnel(t - hh, g)
        for base in ("eta", "eta_lower", "eta_upper"):
            d1 = (fp[base] - fm[base]) / (2 * hh)
            d2 = (fp[base + "_dot"] - fm[base + "_dot"]) / (2 * hh)
            report("funnel d/dt %s, t=%g" % (base, t), np.max(np.abs(d1 - f0[base + "_dot"])), 1e-8)
            report(
                "funnel d/dt %s_dot, t=%g" % (base, t),
                np.max(np.abs(d2 - f0[base + "_ddot"])),
                1e-8,
            )

    # transformation partial derivatives by central differences
    f = funnel(2.0, g)
    e = 0.5 * (f["eta_lower"] + f["eta_upper"]) + 0.3 * (
        f["eta_upper"] - f["eta_lower"]
    ) * rng.uniform(-1, 1, 6)
    tr = error_transform(e, f)
    he = 1e-7
    dT = (error_transform(e + he, f)["epsilon"] - error_transform(e - he, f)["epsilon"]) / (2 * he)
    report("transform T = d eps/d e", np.max(np.abs(dT - tr["T"]) / np.abs(tr["T"])), 1e-6)
    for side in ("upper", "lower"):
        fp = dict(f)
        fm = dict(f)
        fp["eta_" + side] = f["eta_" + side] + he
        fm["eta_" + side] = f["eta_" + side] - he
        d = (error_transform(e, fp)["epsilon"] - error_transform(e, fm)["epsilon"]) / (2 * he)
        ref = tr["d_eps_d_eta_" + side]
        report(
            "transform d eps/d eta_%s" % side, np.max(np.abs(d - ref)) / np.max(np.abs(ref)), 1e-6
        )

    # trajectory derivatives for every kind
    tab_t = np.array([0.0, 1.0, 2.5, 4.0, 6.0])
    tab_q = rng.normal(size=(5, 6))
    trajs = [
        p["trajectory"],
        {"kind": "constant", "pose": np.arange(6.0)},
        {
            "kind": "sinusoid",
            "offset": rng.normal(size=6),
            "amplitude": rng.normal(size=6),
            "frequency": rng.uniform(0.1, 1, 6),
            "phase": rng.normal(size=6),
        },
        {"kind": "table", "times": tab_t, "poses": tab_q},
    ]
    ht = 1e-6
    for tj in trajs:
        for t in (-1.0, 0.3, 1.7, 3.1, 5.2, 7.0):
            q0_, q1_, q2_ = desired(t, tj)
            qp, qp1, _ = desired(t + ht, tj)
            qm, qm1, _ = desired(t - ht, tj)
            report(
                "desired %s d/dt, t=%g" % (tj["kind"], t),
                np.max(np.abs((qp - qm) / (2 * ht) - q1_)),
                1e-7,
            )
            report(
                "desired %s d2/dt2, t=%g" % (tj["kind"], t),
                np.max(np.abs((qp1 - qm1) / (2 * ht) - q2_)),
                1e-6,
            )
    # spline: interpolates the knots, natural ends, C2 at interior knots
    knot_err = max(
        np.max(np.abs(desired(tk, trajs[3])[0] - tab_q[i])) for i, tk in enumerate(tab_t)
    )
    report("table spline interpolates knots", knot_err, 1e-13)
    report(
        "table spline natural ends",
        max(
            np.max(np.abs(desired(tab_t[0], trajs[3])[2])),
            np.max(np.abs(desired(tab_t[-1], trajs[3])[2])),
        ),
        1e-12,
    )
    c2 = max(
        np.max(np.abs(desired(tk - 1e-9, trajs[3])[2] - desired(tk + 1e-9, trajs[3])[2]))
        for tk in tab_t[1:-1]
    )
    report("table spline C2 at interior knots", c2, 1e-6)

    # plant: Coriolis does no work, restoring reduces to the form of docs/spec.md §1.1
    nu = rng.normal(size=6)
    M = p["vehicle"]["inertia"]
    report("nu^T C(nu) nu = 0", abs(nu @ coriolis(M, nu) @ nu), 1e-10)
    Mfull = M + 0.1 * (lambda A: A + A.T)(rng.normal(size=(6, 6)))
    report("nu^T C(nu) nu = 0 (full symmetric M)", abs(nu @ coriolis(Mfull, nu) @ nu), 1e-10)
    qq = rng.normal(size=6)
    Wb = p["vehicle"]["weight"]
    spec_g = np.array(
        [0, 0, 0, Wb * 0.02 * np.cos(qq[4]) * np.sin(qq[3]), Wb * 0.02 * np.sin(qq[4]), 0]
    )
    report(
        "restoring reduces to docs/spec.md §1.1",
        np.max(np.abs(restoring(qq, p["vehicle"]) - spec_g)),
        1e-12,
    )
    J1 = rotation_J1(qq)
    report("J1 orthonormal", np.max(np.abs(J1 @ J1.T - np.eye(3))), 1e-14)

    # random (inside-funnel) closed-loop state for controller checks
    s0 = initial_state(p, "nfrlc")
    st = unpack_state(s0)
    W = 0.1 * rng.normal(size=(7, 6))
    V = 0.01 * rng.normal(size=(79, 6))
    Fm = 0.1 * rng.normal(size=(12, 6))
    s_rand = pack_state(
        st["q"],
        0.1 * rng.normal(size=6),
        st["l1"],
        0.1 * rng.normal(size=6),
        W,
        V,
        Fm,
        st["p_hat"] + 0.1,
    )
    u = unpack_state(s_rand)
    report("pack/unpack round trip", np.max(np.abs(pack_state(**u) - s_rand)), 0.0)
    tau_prev = 10 * rng.normal(size=6)

    # epsilon_dot_true equals the time derivative of epsilon along the plant motion
    ev = controller_evaluate(0.5, s_rand, tau_prev, p, "nfrlc")
    hs = 1e-6
    qf = u["q"] + hs * ev["q_dot"]
    qb = u["q"] - hs * ev["q_dot"]
    epsf = error_transform(qf - desired(0.5 + hs, p["trajectory"])[0], funnel(0.5 + hs, g))[
        "epsilon"
    ]
    epsb = error_transform(qb - desired(0.5 - hs, p["trajectory"])[0], funnel(0.5 - hs, g))[
        "epsilon"
    ]
    report(
        "epsilon_dot_true vs finite difference",
        np.max(np.abs((epsf - epsb) / (2 * hs) - ev["epsilon_dot_true"])),
        1e-6,
    )
    report(
        "nu_hat consistent with D_frak",
        np.max(np.abs(ev["D_frak"] @ ev["nu_hat"] + ev["kappa"] - ev["epsilon_dot_hat"])),
        1e-12,
    )
    report(
        "softmax firing strengths sum to 1 (each width)",
        max(abs(np.sum(ev["sigma_f"][:6]) - 1), abs(np.sum(ev["sigma_f"][6:]) - 1)),
        1e-14,
    )

    # with F = 0 and k1 = k2 = k3 = 0, nfrlc and ppc_mnn coincide
    p0 = default_params(1)
    p0["gains"]["k_robust"] = np.array([0.0, 0.0, 0.0, 1.5])
    s_F0 = pack_state(u["q"], u["nu"], u["l1"], u["l2"], W, V, np.zeros((12, 6)), u["p_hat"])
    ea = controller_evaluate(0.5, s_F0, tau_prev, p0, "nfrlc")
    eb = controller_evaluate(0.5, s_F0, tau_prev, p0, "ppc_mnn")
    for key in ("tau", "W_dot", "V_dot", "p_dot", "reinforcement"):
        report("F=0, k1..3=0: nfrlc == ppc_mnn (%s)" % key, np.max(np.abs(ea[key] - eb[key])), 0.0)
    report("ppc_mnn F_dot == 0", np.max(np.abs(eb["F_dot"])), 0.0)

    # Assumption 1 check
    pbad = default_params(1)
    pbad["q0"] = pbad["q0"].copy()
    pbad["q0"][2] = 5.0 + 20.0
    try:
        initial_state(pbad)
    except ValueError as exc:
        if verbose:
            print("  initial_state refuses a bad q0:", exc)
    else:
        raise AssertionError("initial_state accepted an error outside its funnel")
    return True


def _main() -> None:
    import time

    print("self-checks:")
    _self_check()

    params = default_params(1)
    for ctrl in CONTROLLERS:
        t0 = time.perf_counter()
        res = simulate_closed_loop(params, ctrl, duration=5.0, record_every=100)
        wall = time.perf_counter() - t0
        margin = np.min(
            np.minimum(res["eta_upper"] - res["e"], res["e"] - res["eta_lower"])
            / (res["eta_upper"] - res["eta_lower"]),
            axis=0,
        )
        print(
            "\n%s, Scenario 1, 5 s: status=%s at t=%.3f s (%s), wall %.1f s"
            % (ctrl, res["status"], res["status_time"], res["status_detail"] or "-", wall)
        )
        print("  final t       =", res["t"][-1])
        print("  final e       =", np.array2string(res["e"][-1], precision=5))
        print("  final tau     =", np.array2string(res["tau"][-1], precision=3))
        print("  min margin    =", np.array2string(margin, precision=4))
        print("  breached      =", bool(np.any(margin <= 0)) or res["status"] == "funnel_breach")


if __name__ == "__main__":
    _main()
