"""The sampled PI loop of the robust VFC (11)–(15) as a discrete-time linear map: eigenvalues, ξ bound.

:func:`~vfc_pin.tuning.min_xi` bounds ξ from the fast mode of (20) under
explicit Euler alone, ξ > T_s λ_max(M⁻¹M̄)/2. The loop that runs also
measures the velocity by a backward difference (one more sample of delay),
holds the torque over the sample and may have an actuator lag. This module
writes that loop, linearised at a configuration q with the field frozen (its
rates, ≈ K_ϑ ≈ 3 s⁻¹, are two orders below the fast loop's), as a linear map
x_{k+1} = Φ x_k and asks where its eigenvalues are:

- the plant q̈ = A u_a, A = M(q)⁻¹M̄, u = M̄⁻¹τ (the torque in M̄'s units);
- the controller at t_k: v̂_k = (q_k − q_{k−1})/T_s, e_k = −v̂_k (the field's
  velocity frozen), u_c,k = (w_k + e_k)/ξ + K_r e_k, w_{k+1} = w_k + T_s K_r e_k
  ((11)–(12) by explicit Euler, the PI form (15));
- the actuator of ``simulate(..., actuator_lag=T_a)``: u_a,k+1 = u_c,k +
  (u_a,k − u_c,k)e^(−T_s/T_a), the plant driven by the sample's mean
  ū_k = u_c,k + (u_a,k − u_c,k)(T_a/T_s)(1 − e^(−T_s/T_a)) (T_a = 0: ū_k = u_c,k);
- the plant over the sample, q̇_{k+1} = q̇_k + T_s A ū_k and
  Δ_{k+1} = q_{k+1} − q_k = T_s q̇_k + ½T_s² A ū_k.

The state x = (Δ, q̇, u_a, w) (4n numbers) leaves out q itself: only its
differences are measured, so q's own eigenvalue 1 is not part of the loop.
The loop is stable where every eigenvalue of Φ lies inside the unit circle.

- :func:`sampled_loop`: Φ for one A = M(q)⁻¹M̄;
- :func:`xi_boundary`: the smallest ξ for which Φ is stable at every given A;
- :func:`sampled_pi_analysis`: the eigenvalues against ξ at configurations
  (e.g. along a contour), the boundary, and Euler's T_s λ_max/2 beside it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checks import FloatArray, gain_matrix, positive_scalar, rows
from ..exceptions import InputError
from ..robot import Robot
from ._search import MbarLike, _check_robot


def sampled_loop(
    A: Any, xi: float, sample_time: float, Kr: Any = 6.6, actuator_lag: float = 0.0
) -> FloatArray:
    """Φ of the linearised sampled PI loop (module docstring), (4n, 4n), for A = M(q)⁻¹M̄.

    Args:
        A: M(q)⁻¹M̄ at the configuration (n, n) (a scalar: n = 1).
        xi: ξ [s] > 0.
        sample_time: T_s [s] > 0.
        Kr: K_r [1/s], scalar, (n,) or SPD (n, n).
        actuator_lag: T_a [s] >= 0 (0: none).

    Returns:
        Φ, acting on the state (Δ, q̇, u_a, w), blocks of n.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    if A.shape != (n, n) or not np.isfinite(A).all():
        raise InputError(f"A must be a finite (n, n) matrix, got shape {A.shape}", "A")
    xi = positive_scalar(xi, "xi", "s")
    Ts = positive_scalar(sample_time, "sample_time", "s")
    Ta = positive_scalar(actuator_lag, "actuator_lag", "s", allow_zero=True)
    return _loops(A[None], xi, Ts, gain_matrix(Kr, n, "Kr"), Ta)[0]


def _loops(A: np.ndarray, xi: float, Ts: float, K: FloatArray, Ta: float) -> np.ndarray:
    """Φ for a stack of A (c, n, n), checked arguments: (c, 4n, 4n); the one body of :func:`sampled_loop`."""
    c, n = A.shape[0], A.shape[1]
    d = math.exp(-Ts / Ta) if Ta > 0 else 0.0
    m = Ta / Ts * (1.0 - d) if Ta > 0 else 0.0
    I, Z = np.eye(n), np.zeros((n, n))
    # linear forms of x = (Δ, q̇, u_a, w), one block row of n each
    e = np.hstack([-I / Ts, Z, Z, Z])
    u_a, w = np.hstack([Z, Z, I, Z]), np.hstack([Z, Z, Z, I])
    u_c = (w + e) / xi + K @ e
    u_bar = u_c + m * (u_a - u_c)
    qdot = np.hstack([Z, I, Z, Z])
    Au = A @ u_bar  # (c, n, 4n)
    top = [Ts * qdot + 0.5 * Ts * Ts * Au, qdot + Ts * Au]
    rest = np.vstack([u_c + d * (u_a - u_c), w + Ts * K @ e])
    return np.concatenate(top + [np.broadcast_to(rest, (c, 2 * n, 4 * n))], axis=1)


def _radius(As: np.ndarray, xi: float, Ts: float, K: FloatArray, Ta: float) -> float:
    """The largest |eigenvalue| of Φ over the stack of matrices A."""
    return float(np.max(np.abs(np.linalg.eigvals(_loops(As, xi, Ts, K, Ta)))))


def xi_boundary(
    As: Sequence[Any],
    sample_time: float,
    Kr: Any = 6.6,
    actuator_lag: float = 0.0,
    xi_range: tuple[float, float] = (1e-4, 1.0),
) -> float:
    """The smallest ξ [s] of ``xi_range`` above which the sampled loop is stable at every A of ``As``.

    Stable: every eigenvalue of :func:`sampled_loop` strictly inside the unit
    circle. Found on a geometric grid of 200 ξ, then by bisection in log ξ to
    1e-4 relative between the largest unstable grid point and the next.
    Returns ``xi_range[1]`` if even that ξ is unstable, ``xi_range[0]`` if
    every ξ of the grid is stable.

    Args:
        As: the matrices M(q)⁻¹M̄ (n, n) (or scalars μ) at the configurations considered.
        sample_time: T_s [s] > 0.
        Kr: K_r [1/s].
        actuator_lag: T_a [s] >= 0.
        xi_range: (lowest, highest) ξ [s] searched, 0 < lowest < highest.
    """
    mats = np.array([np.atleast_2d(np.asarray(A, dtype=float)) for A in As])
    if mats.ndim != 3 or mats.shape[0] == 0 or mats.shape[1] != mats.shape[2] or not np.isfinite(mats).all():
        raise InputError(
            f"As must hold at least one finite (n, n) matrix M(q)⁻¹M̄, got shape {mats.shape}", "As"
        )
    lo, hi = (float(x) for x in xi_range)
    if not 0.0 < lo < hi:
        raise InputError(f"xi_range must be 0 < lowest < highest [s], got {xi_range!r}", "xi_range")
    Ts = positive_scalar(sample_time, "sample_time", "s")
    Ta = positive_scalar(actuator_lag, "actuator_lag", "s", allow_zero=True)
    K = gain_matrix(Kr, mats.shape[1], "Kr")

    def stable(x: float) -> bool:
        return _radius(mats, x, Ts, K, Ta) < 1.0

    grid = np.geomspace(lo, hi, 200)
    flags = [stable(float(x)) for x in grid]
    if not flags[-1]:
        return hi
    k = max((i for i, f in enumerate(flags) if not f), default=-1)
    if k < 0:
        return lo
    a, b = float(grid[k]), float(grid[k + 1])
    while b / a > 1.0 + 1e-4:
        c = math.sqrt(a * b)
        a, b = (a, c) if stable(c) else (c, b)
    return b


@dataclass(frozen=True)
class SampledAnalysis:
    """The sampled PI loop at a set of configurations, against ξ (:func:`sampled_pi_analysis`).

    Attributes:
        xis: the ξ analysed [s], (k,).
        eigenvalues: the eigenvalues of Φ, (k, c, 4n) complex: per ξ, per configuration.
        radius: the largest |eigenvalue| over the configurations, per ξ, (k,).
        boundary: the smallest ξ [s] above which the loop is stable at every
            configuration (:func:`xi_boundary`): where the eigenvalues leave the unit disc.
        euler_bound: T_s max λ(M⁻¹M̄)/2 [s] over the same configurations, the
            explicit-Euler bound of :func:`~vfc_pin.tuning.min_xi` there.
        mu_max: the largest eigenvalue of M(q)⁻¹M̄ over the configurations.
    """

    xis: FloatArray
    eigenvalues: np.ndarray
    radius: FloatArray
    boundary: float
    euler_bound: float
    mu_max: float


def sampled_pi_analysis(
    robot: Robot,
    Mbar: MbarLike,
    sample_time: float,
    configurations: Any,
    xis: Any = None,
    Kr: Any = 6.6,
    actuator_lag: float = 0.0,
) -> SampledAnalysis:
    """The eigenvalues of the linearised sampled PI loop at ``configurations`` against ξ, and its ξ bound.

    At each configuration q, A = M(q)⁻¹M̄ with the robot's true M(q); Φ is
    :func:`sampled_loop`. On the paper's arm along its circle, with its
    M̄, K_r and T_s, the boundary is 2.81 ms, 2 % above Euler's T_s μ_max/2
    = 2.75 ms: the backward-difference delay moves the bound little; an
    actuator lag moves it more (tests/tuning/test_sampled.py).

    Args:
        robot: the arm.
        Mbar: M̄ [kg m²], constant (scalar, (n,) or SPD (n, n)) or a callable q -> M̄(q).
        sample_time: T_s [s] > 0.
        configurations: (c, nq) configurations [rad] (e.g. along a contour).
        xis: the ξ [s] to tabulate the eigenvalues at (default: 40 values from 1 to 100 ms).
        Kr: K_r [1/s].
        actuator_lag: T_a [s] >= 0.

    Returns:
        A :class:`SampledAnalysis`.

    Raises:
        InputError: a bad M̄, T_s, ξ or lag, or configurations not (c, nq).
    """
    robot = _check_robot(robot)
    Q = rows(configurations, robot.nq, "configurations", "(c, nq) configurations [rad]")
    if len(Q) == 0:
        raise InputError("configurations must hold at least one configuration", "configurations")
    n = robot.nv
    As = []
    for q in Q:
        Mb = Mbar(q) if callable(Mbar) else Mbar
        As.append(np.linalg.solve(robot.mass_matrix(q), gain_matrix(Mb, n, "Mbar")))
    Ts = positive_scalar(sample_time, "sample_time", "s")
    grid = np.geomspace(1e-3, 0.1, 40) if xis is None else np.asarray(xis, dtype=float).ravel()
    for x in grid:
        positive_scalar(x, "xis", "s")
    Ta = positive_scalar(actuator_lag, "actuator_lag", "s", allow_zero=True)
    stack, K = np.array(As), gain_matrix(Kr, n, "Kr")
    ev = np.array([np.linalg.eigvals(_loops(stack, float(x), Ts, K, Ta)) for x in grid])
    mu = float(np.max(np.linalg.eigvals(stack).real))
    return SampledAnalysis(
        xis=grid,
        eigenvalues=ev,
        radius=np.max(np.abs(ev), axis=(1, 2)),
        boundary=xi_boundary(As, Ts, Kr, actuator_lag),
        euler_bound=Ts * mu / 2.0,
        mu_max=mu,
    )
