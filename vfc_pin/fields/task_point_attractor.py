"""Task-space point attractor ν(y) = K (y_d − y), optionally speed-limited."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._checks import FloatArray, gain_matrix, positive_scalar, vector
from .._compiled import law
from .base import TaskField, finite_point


@law
def point_attraction(
    K: FloatArray, y_d: FloatArray, y: FloatArray, s: float, nu: FloatArray, D: FloatArray
) -> None:
    """ν = φ(|u|) u and Dν of :class:`TaskPointAttractor`, u = K(y_d − y), into ``nu``, ``D``.

    s = 0: φ = 1 (ν = u [m/s], Dν = −K [1/s]); s > 0 (``max_speed`` [m/s]):
    φ(r) = s tanh(r/s)/r, and D(φu) = φ Du + u φ'(r) ûᵀDu with Du = −K,
    φ' = (1 − tanh²)/r − s tanh/r², û = u/r (φ = 1 within r < 1e-9 s,
    its limit). The field's one (compiled) body.
    """
    m = y.shape[0]
    u = np.empty(m)
    for i in range(m):
        t = 0.0
        for j in range(m):
            t += K[i, j] * (y_d[j] - y[j])
        u[i] = t
    r = 0.0
    for i in range(m):
        r += u[i] * u[i]
    r = np.sqrt(r)
    if s == 0.0 or r < 1e-9 * s:
        for i in range(m):
            nu[i] = u[i]
            for j in range(m):
                D[i, j] = -K[i, j]
        return
    th = np.tanh(r / s)
    phi = s * th / r
    dphi = (1.0 - th * th) / r - s * th / (r * r)
    for j in range(m):  # ûᵀDu = −ûᵀK, times φ'
        g = 0.0
        for i in range(m):
            g -= u[i] * K[i, j]
        g *= dphi / r
        for i in range(m):
            D[i, j] = -phi * K[i, j] + u[i] * g
    for i in range(m):
        nu[i] = phi * u[i]


class TaskPointAttractor(TaskField):
    """ν(y) = K (y_d − y), or with ``max_speed`` s: ν = s·tanh(|u|/s)·u/|u|, u = K(y_d − y).

    The saturated form keeps ν smooth (C^∞ away from y_d, C¹ there) and its
    speed below ``max_speed``, so the joint torques of the transient stay bounded.

    Args:
        y_d: target task position [m], (dim,).
        gain: K [1/s], scalar, vector or positive-definite matrix.
        max_speed: optional speed bound [m/s], > 0.
    """

    def __init__(self, y_d: Any, gain: Any = 1.0, max_speed: float | None = None) -> None:
        """Check the target, gain and speed bound."""
        self.y_d = vector(y_d, None, "y_d")
        self.dim = self.y_d.shape[0]
        self.K = gain_matrix(gain, self.dim, "gain")
        self.max_speed = None if max_speed is None else positive_scalar(max_speed, "max_speed", "m/s")

    def velocity_and_jacobian(self, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(ν [m/s], Dν [1/s]) at y [m] (class docstring): :func:`point_attraction`."""
        finite_point(self, y)
        m = self.dim
        nu, D = np.empty(m), np.empty((m, m))
        point_attraction(self.K, self.y_d, y, 0.0 if self.max_speed is None else self.max_speed, nu, D)
        return nu, D

    def distance(self, y: Any) -> float:
        """Distance |y − y_d| [m] to the target."""
        return float(np.linalg.norm(vector(y, self.dim, "y", "(dim,)") - self.y_d))

    def __repr__(self) -> str:
        """Target, gain and speed bound."""
        return (
            f"TaskPointAttractor(y_d={np.round(self.y_d, 6).tolist()}, gain={np.round(self.K, 6).tolist()}, "
            f"max_speed={self.max_speed})"
        )
