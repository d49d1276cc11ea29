"""Readable NumPy versions of the laws, kept only here, as the oracle of their one compiled body.

The package writes each law once, in loop style, compiled by numba
(:mod:`vfc_pin._compiled`). These are the same equations written the way a
reader checks them against the paper, with NumPy's matrix products and
``numpy.linalg``; ``tests/test_one_body.py`` holds each compiled body equal
to its oracle at random states (crocoddyl keeps its Python models in its unit
tests the same way).
"""

from __future__ import annotations

import numpy as np


def observer(theta, beta, v, phi, state, z, Mbar, Kr, xi, Ts, limits, G, anti_windup, pi_form):
    """(11)–(12), or (13)–(15) with ``pi_form``: (τ_c, τ, e_r, η̄, next state, next z_arw)."""
    e = theta - v
    if not pi_form:
        eta = (state + e) / xi  # (12)
        tau_c = phi + Mbar @ (beta + eta + Kr @ e)  # (11)
    else:
        KP, KI = np.eye(len(v)) / xi + Kr, Kr / xi  # (15)
        tau_c = Mbar @ beta + phi + Mbar @ (KP @ e + KI @ state)  # (13)-(14)
        eta = (Kr @ state + e) / xi
    if G is not None:
        tau_c = tau_c + G @ z
    tau = tau_c if limits is None else np.clip(tau_c, -limits, limits)
    d = np.zeros(len(v)) if limits is None or not anti_windup else np.linalg.solve(Mbar, tau - tau_c)
    z_next = z + Ts * (tau - tau_c) if (G is not None and limits is not None) else z
    if not pi_form:
        nxt = state + Ts * (Kr @ e + d)  # ẇ = K_r e_r + M̄⁻¹(τ_sat − τ_c)
    else:
        nxt = state + Ts * (e + np.linalg.solve(Kr, d))
    return tau_c, tau, e, eta, nxt, z_next


def exact(theta, beta, v, rnea, Kr, Fv, Fc, model, width, limits):
    """(4): τ = RNEA(q, v, β + K_r e_r) + the friction it cancels, saturated: (τ_c, τ, e_r, a)."""
    e = theta - v
    a = beta + Kr @ e
    tau_c = rnea(a)
    if model == "coulomb":
        tau_c = tau_c + Fv * v + Fc * np.where(v != 0.0, np.sign(v), np.sign(a))
    elif model == "smooth":
        tau_c = tau_c + Fv * v + Fc * np.tanh(v / width)
    tau = tau_c if limits is None else np.clip(tau_c, -limits, limits)
    return tau_c, tau, e, a


def damped_level(A, Ad, r, rd, th0, thd0, lam):
    """θ = θ0 + A⁺r, A⁺ = Aᵀ(AAᵀ + λ²I)⁻¹, and θ̇ = θ̇0 + d(A⁺)/dt r + A⁺ṙ by the product rule."""
    m = A.shape[0]
    Ginv = A @ A.T + lam**2 * np.eye(m)
    G = np.linalg.inv(Ginv)
    Ap = A.T @ G
    dG = -G @ (Ad @ A.T + A @ Ad.T) @ G
    dAp = Ad.T @ G + A.T @ dG
    return th0 + Ap @ r, thd0 + dAp @ r + Ap @ rd


def task_to_joint(J, Jd, nu, Dnu, v, tn, bn, lam, sigma_min, singular_damping):
    """ϑ = J⁺ν + Nϑ_N and β: J⁻¹ while regular (square, λ = 0), else the damped level; (ϑ, β, singular)."""
    m, n = J.shape
    dnu = Dnu @ (J @ v)
    if lam == 0.0:
        Jinv = np.linalg.inv(J) if np.linalg.det(J) != 0.0 else None
        if Jinv is not None and np.sum(Jinv**2) * sigma_min**2 < 1.0:  # 1/‖J⁻¹‖_F > σ_min
            theta = Jinv @ nu
            return theta, Jinv @ (dnu - Jd @ theta), False
        lam = singular_damping
        singular = True
    else:
        singular = False
    theta, beta = damped_level(J, Jd, nu - J @ tn, dnu - Jd @ tn - J @ bn, tn, bn, lam)
    return theta, beta, singular


# ------------------------------------------------------------------------------------------ the plant
from collections.abc import Callable  # noqa: E402
from functools import partial  # noqa: E402

import pinocchio as pin  # noqa: E402

from vfc_pin._checks import FloatArray  # noqa: E402
from vfc_pin.simulate.stick_slip import break_away, etd_weights, locate_stop, locker  # noqa: E402


def point_attractor(K, y_d, y, s):
    """ν = s tanh(|u|/s) u/|u| (or u), u = K(y_d − y), and its Jacobian, as the NumPy it was."""
    u, Du = K @ (y_d - y), -K
    r = float(np.linalg.norm(u))
    if s == 0.0 or r < 1e-9 * s:
        return u, Du
    th = np.tanh(r / s)
    phi = s * th / r
    dphi_dr = (1.0 - th * th) / r - s * th / (r * r)
    return phi * u, phi * Du + np.outer(u, dphi_dr * ((u / r) @ Du))


def contour(f, y, k0, delta2, il2):
    """ν = −φ r + c w t̂, Dν = −φ I + a p′ᵀ + b rᵀ of Contour from its foot f, in NumPy."""
    p, t, q = f[1:4], f[4:7], f[7:10]
    c, cu, e, d2 = f[10:14]
    r = y - p
    dd = d2 + delta2
    phi, w = k0 / np.sqrt(dd), np.exp(-d2 * il2)
    u = t / np.linalg.norm(t)
    a = e * (phi * t + w * cu * u + (c * w / np.linalg.norm(t)) * (q - (u @ q) * u))
    b = (phi / dd) * r - 2.0 * c * w * il2 * u
    return c * w * u - phi * r, -phi * np.eye(3) + np.outer(a, t) + np.outer(b, r)


def _skew(a):
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def fixed_orientation(field, R):
    """ω_d, Dω_d of FixedOrientation as the NumPy it was written in."""
    import pinocchio as pin

    E = R @ field.R_d.T
    e = pin.log3(E)
    g, gpr = field_rate_gain(float(np.linalg.norm(e)), field.gain, field.max_rate)
    D = np.zeros((3, 6))
    D[:, 3:] = -(g * np.eye(3) + gpr * np.outer(e, e)) @ pin.Jlog3(E) @ E.T
    return -g * e, D


def tool_axis(field, R, y, nu, Dnu):
    """ω_d, Dω_d of ToolAxis (and its S, Ṡ at ω) as the NumPy it was written in."""
    z = R @ field.axis
    D = np.zeros((3, 6))
    if field._fixed is not None:
        d, Dd = field._fixed, None
    else:
        n = field._n(y)
        rho2 = float(n @ n)
        d = n / np.sqrt(rho2)
        Dn = field._Dn(y)
        Dd = (Dn - np.outer(d, d @ Dn)) / np.sqrt(rho2)
    w = np.cross(z, d)
    g, gpr = field_rate_gain(float(np.linalg.norm(w)), field.gain, field.max_rate)
    M = g * np.eye(3) + gpr * np.outer(w, w)
    D[:, 3:] = M @ (_skew(d) @ _skew(z))
    omega = g * w
    if Dd is not None:
        D[:, :3] = M @ (_skew(z) @ Dd)
        if field.feedforward:
            m = Dn @ nu
            w_ff = np.cross(n, m) / rho2
            T = field._dDn(y, nu)
            D[:, :3] += (-_skew(m) @ Dn + _skew(n) @ (T + Dn @ Dnu) - 2.0 * np.outer(w_ff, n @ Dn)) / rho2
            omega = omega + w_ff
    return omega, D


def tool_axis_directions(z, omega):
    """B normal to z from the least |z_k| axis, and Ḃ = −(B (ω × z)) zᵀ."""
    e = np.zeros(3)
    e[int(np.argmin(np.abs(z)))] = 1.0
    b1 = np.cross(z, e)
    b1 /= np.linalg.norm(b1)
    S = np.vstack([b1, np.cross(z, b1)])
    return S, -np.outer(S @ np.cross(omega, z), z)


def field_rate_gain(r, gain, max_rate):
    """g(r) = ω_max tanh(k r/ω_max)/r and g'(r)/r, from tanh directly (no series)."""
    if np.isinf(max_rate):
        return gain, 0.0
    x = gain * r / max_rate
    if x == 0.0:
        return gain, -2.0 / 3.0 * gain * (gain / max_rate) ** 2
    t = np.tanh(x)
    c = gain / max_rate
    return gain * t / x, gain * c * c * (x * (1 - t * t) - t) / x**3


def pose_to_joint(jf, q, v):
    """ϑ, β of a PoseToJointField as the NumPy composition it was written in (its class docstring)."""
    p, R, J, Jd = jf.robot.frame_kinematics(q, v)
    xi, D = jf.field.velocity_and_jacobian(p, R)
    V = J @ v
    dxi = D @ V
    orient = jf.field.orientation
    Jw, Jwd, w, wd = J[3:], Jd[3:], xi[3:], dxi[3:]
    if orient.constraints == 3:
        A2, A2d, b2, b2d = Jw, Jwd, w, wd
    else:
        S = orient.directions(R)
        Sd = orient.directions_rate(R, S, V[3:])
        A2, A2d, b2, b2d = S @ Jw, Sd @ Jw + S @ Jwd, S @ w, Sd @ w + S @ wd
    A1, A1d, b1, b1d = J[:3], Jd[:3], xi[:3], dxi[:3]
    lam = jf.damping
    if lam == 0.0:
        A = np.vstack([A1, A2])
        Ainv = np.linalg.inv(A)
        if np.sum(Ainv * Ainv) * jf.sigma_min**2 < 1.0:
            theta = Ainv @ np.concatenate([b1, b2])
            return theta, Ainv @ (np.concatenate([b1d, b2d]) - np.vstack([A1d, A2d]) @ theta)
        lam = jf.singular_damping
    n = jf.nv
    th0, thd0 = (np.zeros(n), np.zeros(n)) if jf.nullspace is None else jf.nullspace.velocity_and_rate(q, v)
    if jf.field.priority == "weighted":
        wt = jf.field.orientation_weight
        A, Ad = np.vstack([A1, wt * A2]), np.vstack([A1d, wt * A2d])
        b, bd = np.concatenate([b1, wt * b2]), np.concatenate([b1d, wt * b2d])
        return damped_level(A, Ad, b - A @ th0, bd - Ad @ th0 - A @ thd0, th0, thd0, lam)
    th1, thd1 = damped_level(A1, A1d, b1 - A1 @ th0, b1d - A1d @ th0 - A1 @ thd0, th0, thd0, lam)
    H = A1 @ A1.T
    G1 = np.linalg.inv(H)
    if not (np.linalg.det(H) > 0.0 and np.sum(G1 * G1) * jf.sigma_min**2 < 1.0):
        G1 = np.linalg.inv(H + lam * lam * np.eye(3))
    P1 = A1.T @ G1
    P1d = A1d.T @ G1 - P1 @ (A1d @ A1.T + A1 @ A1d.T) @ G1
    N1 = np.eye(n) - P1 @ A1
    N1d = -(P1d @ A1 + P1 @ A1d)
    At, Atd = A2 @ N1, A2d @ N1 + A2 @ N1d
    return damped_level(At, Atd, b2 - A2 @ th1, b2d - A2d @ th1 - A2 @ thd1, th1, thd1, lam)


def space_curve(G, k0, eps, mu, c0, sgn):
    """ν and Dν of a space curve's field (ImplicitCurve3D) from its geometry, in the matrix form."""
    f = G[:2]
    g = [G[2:5], G[5:8]]
    H = [G[8:17].reshape(3, 3), G[17:26].reshape(3, 3)]

    def skew(a):
        return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])

    nrm = [max(np.linalg.norm(gi), 1e-12) for gi in g]
    k = [k0 / (abs(f[i]) * nrm[i] + eps) for i in range(2)]
    t = sgn * np.cross(g[0], g[1])
    nt = max(np.linalg.norm(t), 1e-12)
    c = c0 * np.exp(-mu * (abs(f[0]) + abs(f[1]))) / nt
    nu = c * t - k[0] * f[0] * g[0] - k[1] * f[1] * g[1]
    Dt = sgn * (-skew(g[1]) @ H[0] + skew(g[0]) @ H[1])
    Dc = c * (-mu * (np.sign(f[0]) * g[0] + np.sign(f[1]) * g[1]) - t @ Dt / nt**2)
    D = np.outer(t, Dc) + c * Dt
    for i in range(2):
        w = (k[i] ** 2 / k0) * ((f[i] * abs(f[i]) / nrm[i]) * H[i] @ g[i] - eps * g[i])
        D += np.outer(g[i], w) - k[i] * f[i] * H[i]
    return nu, D


def coulomb_advancer(plant):
    """The stick-slip plant's advancer written with NumPy: the oracle of ``stick_slip.coulomb_advancer``.

    Without Coulomb friction (none, or viscous only) it is plain RK4, or
    ETDRK4 where the viscous rates make that cheaper; q ⊕ dq on a manifold.
    """
    model, data, aba, rnea = plant.model, plant.data, pin.aba, pin.rnea
    Fv, Fc, Ts, n, nv, count = plant.Fv, plant.Fc, plant.Ts, plant.n_fixed, plant.nv, np.count_nonzero
    viscous, coulomb, etd = plant.has_viscous, plant.has_coulomb, plant.exponential
    h = h_step = Ts / n
    d0, W_h = plant.d0, plant.etd
    plus = (lambda q, dq: q + dq) if plant.vector_space else (lambda q, dq: pin.integrate(model, q, dq))
    cmask = Fc > 0.0
    cap = 16 + 4 * nv
    lk, lkd = plant.locked_copy() if coulomb else (model, data)
    exact = plant.exact_lock
    hold = locker(plant, lk, h_step)

    def stage_fn(te: FloatArray, free: FloatArray | None) -> Callable[[FloatArray, FloatArray], FloatArray]:
        """q̈(q, v) in one mode: te = τ − F_c s, the stuck joints (free = 0) locked."""
        if free is not None and exact:  # the locked copy gives q̈ = 0 there itself
            if viscous:
                return lambda q, v: aba(lk, lkd, q, v, te - Fv * v)
            return lambda q, v: aba(lk, lkd, q, v, te)
        if free is None:
            if viscous:
                return lambda q, v: aba(model, data, q, v, te - Fv * v)
            return lambda q, v: aba(model, data, q, v, te)
        if viscous:
            return lambda q, v: aba(lk, lkd, q, v, te - Fv * v) * free
        return lambda q, v: aba(lk, lkd, q, v, te) * free

    def decide(
        q: FloatArray, v: FloatArray, tau: FloatArray
    ) -> tuple[Callable[[FloatArray, FloatArray], FloatArray], FloatArray, FloatArray, bool, bool]:
        """The mode at a step's start: (stage function, its q̈ at (q, v), F_c s, all stuck, ETDRK4)."""
        fc = Fc * np.sign(v)  # 0 at zero speed and on joints without Coulomb friction
        zero = None if count(v) == nv else (v == 0.0) & cmask  # (count_nonzero: the cheapest test)
        if zero is None or not count(zero):
            acc = stage_fn(tau - fc, None)
            return acc, acc(q, v), fc, False, etd
        te = tau - fc
        free, limit, still, exp = hold(zero)  # first guess: every joint at rest sticks
        acc = stage_fn(te, free)
        a = acc(q, v)
        lam = te - rnea(model, data, q, v, a)  # the holding torques on Z (where F_v v = 0)
        if not count(np.abs(lam) > limit):
            return acc, a, fc, still, exp
        # Some joint at rest cannot be held: the mode problem at the acceleration level.
        stuck = break_away(plant, q, v, te, fc, zero)
        te = tau - fc
        if not stuck.any():
            acc = stage_fn(te, None)
            return acc, acc(q, v), fc, False, etd
        free, _, _, exp = hold(stuck)
        acc = stage_fn(te, free)
        return acc, acc(q, v), fc, False, exp

    def rk4(
        acc: Callable[[FloatArray, FloatArray], FloatArray],
        q: FloatArray,
        v: FloatArray,
        a1: FloatArray,
        h: float,
        exp: bool,
    ) -> tuple[FloatArray, FloatArray]:
        """One RK4 step of length h from (q, v) with q̈(q, v) = a1; ETDRK4 (see etd_weights) if ``exp``."""
        hh, h6 = 0.5 * h, h / 6.0
        if not exp:
            v2 = v + hh * a1
            a2 = acc(plus(q, hh * v), v2)
            v3 = v + hh * a2
            a3 = acc(plus(q, hh * v2), v3)
            v4 = v + h * a3
            a4 = acc(plus(q, h * v3), v4)
            return plus(q, h6 * (v + v4 + 2.0 * (v2 + v3))), v + h6 * (a1 + a4 + 2.0 * (a2 + a3))
        W = W_h if h == h_step else etd_weights(d0, h)
        assert W is not None
        e2, A, B, e, Q, qw1, qw2, qw4, vw1, vw2, vw4 = W
        n1 = a1 + d0 * v  # the rest of q̈ once −d0 v is taken out
        Av, ev = A * v, e2 * v
        qa, va = plus(q, Av + B * n1), ev + A * n1
        na = acc(qa, va) + d0 * va
        qb, vb = plus(q, Av + B * na), ev + A * na
        nb = acc(qb, vb) + d0 * vb
        m = 2.0 * nb - n1
        qc, vc = plus(qa, A * va + B * m), e2 * va + A * m
        nc = acc(qc, vc) + d0 * vc
        s = na + nb
        return plus(q, Q * v + (qw1 * n1 + qw2 * s + qw4 * nc)), e * v + (vw1 * n1 + vw2 * s + vw4 * nc)

    def advance(q: FloatArray, v: FloatArray, tau: FloatArray) -> tuple[FloatArray, FloatArray, int]:
        if not coulomb:
            acc = stage_fn(tau, None)
            for _ in range(n):
                q, v = rk4(acc, q, v, acc(q, v), h, etd)
            return q, v, n
        steps = events = 0
        for _ in range(n):
            left = h
            while True:
                acc, a1, fc, still, exp = decide(q, v, tau)
                if still:  # every joint stuck: nothing moves until τ changes
                    plant.events += events
                    return q, v, steps
                q1, v1 = rk4(acc, q, v, a1, left, exp)
                steps += 1
                stop = v1 * fc < 0.0
                if not count(stop):
                    q, v = q1, v1
                    break
                events += 1
                if events > cap or np.any(stop & (v == 0.0)):  # fallback: stop at the step's end
                    v1 = np.where(stop, 0.0, v1)
                    q, v = q1, v1
                    break
                t, q, v, k = locate_stop(partial(rk4, acc, q, v, a1, exp=exp), v, fc, left, v1, q1)
                steps += k
                left -= t
                if left <= 0.0:
                    break
        plant.events += events
        return q, v, steps

    return advance
