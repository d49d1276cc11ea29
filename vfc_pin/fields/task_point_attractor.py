"""Task-space point attractor ν(y) = K (y_d − y), optionally speed-limited."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._checks import FloatArray, gain_matrix, positive_scalar, vector
from .base import TaskField, finite_point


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
        """(ν [m/s], Dν [1/s]) at y [m] (class docstring)."""
        finite_point(self, y)
        u = self.K @ (self.y_d - y)
        Du = -self.K
        if self.max_speed is None:
            return u, Du
        s = self.max_speed
        r = float(np.linalg.norm(u))
        if r < 1e-9 * s:
            return u, Du  # tanh(r/s)/(r/s) -> 1
        x = r / s
        th = np.tanh(x)
        phi = s * th / r  # ν = phi(r) u
        dphi_dr = (1.0 - th * th) / r - s * th / (r * r)
        uhat = u / r
        # D(phi u) = phi Du + u (dphi/dr)(uhat^T Du)
        return phi * u, phi * Du + np.outer(u, dphi_dr * (uhat @ Du))

    def distance(self, y: Any) -> float:
        """Distance |y − y_d| [m] to the target."""
        return float(np.linalg.norm(vector(y, self.dim, "y", "(dim,)") - self.y_d))

    def __repr__(self) -> str:
        """Target, gain and speed bound."""
        return (
            f"TaskPointAttractor(y_d={np.round(self.y_d, 6).tolist()}, gain={np.round(self.K, 6).tolist()}, "
            f"max_speed={self.max_speed})"
        )
