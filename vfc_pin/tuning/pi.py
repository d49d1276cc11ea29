"""The PI form (13)–(15) of the robust controller and the PID it equals for a point attractor."""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from .._checks import FloatArray, floats, gain_matrix, positive_scalar, vector
from ..exceptions import InputError


class PIDGains(NamedTuple):
    """Gains of τ = K_p e + K_i ∫e dt + K_d ė + τ₀ with e = q_d − q (unpacks as three).

    Attributes:
        kp: proportional gain (n, n) [N m/rad].
        ki: integral gain (n, n) [N m/(rad s)].
        kd: derivative gain (n, n) [N m s/rad].
    """

    kp: FloatArray
    ki: FloatArray
    kd: FloatArray


def _gain_dim(n: Any) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or int(n) < 1:
        raise InputError(f"n must be a positive integer (the number of joints), got {n!r}", "n")
    return int(n)


def pi_gains(xi: float, Kr: Any, n: int | None = None) -> tuple[FloatArray, FloatArray]:
    """K_P and K_I of the PI form (13)–(15) of the robust controller.

    K_P = ξ⁻¹ I + K_r and K_I = ξ⁻¹ K_r (15): τ = M̄β + φ̄ + M̄(K_P e_r + K_I ∫e_r dt).

    Args:
        xi: observer time constant ξ > 0 [s].
        Kr: velocity-loop gain K_r [1/s]: a scalar (K_r I), an (n,) vector (a
            diagonal) or a symmetric positive-definite (n, n) matrix.
        n: number of joints. Inferred from a vector or matrix ``Kr`` (and then
            checked against it if given); for a scalar ``Kr`` without ``n`` the
            gains are (1, 1) matrices.

    Returns:
        (K_P, K_I), two (n, n) arrays: K_P [1/s], K_I [1/s^2].

    Raises:
        InputError: ``xi`` <= 0, ``Kr`` not symmetric positive definite, bad ``n``.
        ShapeError: ``Kr`` does not have n entries / shape (n, n).
    """
    xi = positive_scalar(xi, "xi", "s")
    Kr = floats(Kr, "Kr", "a number, an (n,) vector or an (n, n) matrix")  # (np.ndim of a ragged list raises)
    if n is None:
        n = 1 if Kr.ndim == 0 else int(Kr.shape[0])
    n = _gain_dim(n)
    K = gain_matrix(Kr, n, "Kr")
    return np.eye(n) / xi + K, K / xi


def _pid_parts(
    xi: float, Kr: Any, Mbar: Any, K_theta: Any
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, float]:
    xi = positive_scalar(xi, "xi", "s")
    if np.ndim(Mbar) == 2:
        n = int(np.shape(Mbar)[0])
    else:
        sizes = [int(np.shape(x)[0]) for x in (Mbar, Kr, K_theta) if np.ndim(x) >= 1]
        n = sizes[0] if sizes else 1
    Mb = gain_matrix(Mbar, n, "Mbar")
    Kt = gain_matrix(K_theta, n, "K_theta")
    KP, KI = pi_gains(xi, gain_matrix(Kr, n, "Kr"))
    return Mb, Kt, KP, KI, xi


def pid_gains(xi: float, Kr: Any, Mbar: Any, K_theta: Any) -> PIDGains:
    """The PID that the robust VFC equals for a joint point attractor (Remarks 3, 6 and 11).

    With ϑ(q) = K_ϑ(q_d − q) (Remark 3), constant M̄ and φ̄ = 0, the controller
    (11)–(12), i.e. τ = M̄β + M̄(K_P e_r + K_I ∫e_r) of (13)–(15), with
    e = q_d − q, ė = −q̇, e_r = ϑ − q̇ = K_ϑ e + ė and β = Dϑ q̇ = K_ϑ ė, is

        τ = M̄(K_P K_ϑ + K_I) e + M̄ K_I K_ϑ ∫₀ᵗ e dt + M̄(K_P + K_ϑ) ė + τ₀,

    a linear PID plus a constant τ₀ (:func:`pid_offset`) set by the observer's
    initial condition w(0) = −e_r(0), which makes the integral of e_r start at
    −K_r⁻¹ e_r(0).

    The paper's wording "derivative gain K_D = M̄K_ϑ" (Remark 6) names only the
    compensator term M̄β = M̄K_ϑ ė of P(q, q̇) (14); the PI part adds M̄K_P ė,
    so the full derivative gain is M̄(K_P + K_ϑ) (returned as ``kd``).

    Args:
        xi: observer time constant ξ > 0 [s].
        Kr: velocity-loop gain K_r [1/s] (scalar, (n,) or SPD (n, n)).
        Mbar: constant inertia estimate M̄ [kg m^2] (scalar, (n,) or SPD (n, n)).
        K_theta: attractor gain K_ϑ [1/s] (scalar, (n,) or SPD (n, n)).

    Returns:
        PIDGains (kp, ki, kd), (n, n) arrays [N m/rad, N m/(rad s), N m s/rad];
        n is taken from the first non-scalar argument (1 if all are scalars).

    Raises:
        InputError: ``xi`` <= 0 or a gain not symmetric positive definite.
        ShapeError: gains of different sizes.
    """
    Mb, Kt, KP, KI, _ = _pid_parts(xi, Kr, Mbar, K_theta)
    return PIDGains(Mb @ (KP @ Kt + KI), Mb @ KI @ Kt, Mb @ (KP + Kt))


def pid_offset(xi: float, Kr: Any, Mbar: Any, K_theta: Any, e0: Any, v0: Any) -> FloatArray:
    """The constant τ₀ of the PID form of :func:`pid_gains`, from the initial state.

    τ₀ = −M̄(ξ⁻¹ e_r(0) + K_I e(0)) with e(0) = q_d − q(0), e_r(0) = K_ϑ e(0) − q̇(0),
    for the observer initial condition w(0) = −e_r(0) (η̄(0) = 0, Remark 5).

    Args:
        xi: observer time constant ξ > 0 [s].
        Kr: velocity-loop gain K_r [1/s].
        Mbar: constant inertia estimate M̄ [kg m^2].
        K_theta: attractor gain K_ϑ [1/s].
        e0: initial position error q_d − q(0), (n,) [rad].
        v0: initial joint velocity q̇(0), (n,) [rad/s].

    Returns:
        τ₀, (n,) [N m].
    """
    Mb, Kt, _, KI, xi = _pid_parts(xi, Kr, Mbar, K_theta)
    n = Mb.shape[0]
    e = vector(e0, n, "e0", "(n,) initial position error")
    v = vector(v0, n, "v0", "(n,) initial joint velocity")
    er0 = Kt @ e - v
    return np.asarray(-Mb @ (er0 / xi + KI @ e), dtype=float)
