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
