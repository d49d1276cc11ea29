"""Joint-space point attractor ϑ(q) = K_ϑ(q_d − q) (Remark 3)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from .._checks import FloatArray, gain_matrix, vector
from .._checks import robot as check_robot
from .._compiled import law
from .._linalg import diagonal_or_none
from .base import JointField, finite_point

if TYPE_CHECKING:
    from ..robot import Robot


@law
def joint_attraction(
    K: FloatArray,
    diagonal: bool,
    a: FloatArray,
    b: FloatArray,
    w: FloatArray,
    s: float,
    theta: FloatArray,
    beta: FloatArray,
) -> int:
    """ϑ = K_ϑ (a − b) [rad/s] and β = s K_ϑ w [rad/s²] (Remark 3), into ``theta`` and ``beta``.

    The one body of :meth:`JointPointAttractor.velocity_and_rate`: on a vector
    space a = q_d, b = q, w = v and s = −1 (Dϑ = −K_ϑ); on a manifold
    a = q_d ⊖ q, b = 0, w = J_⊖ v and s = 1. A diagonal K_ϑ is applied
    elementwise. Returns 1 if b (q) has a NaN or infinity, 2 if w (v) has,
    else 0 (then nothing is written).
    """
    n = theta.shape[0]
    for i in range(n):
        if not np.isfinite(b[i]):
            return 1
        if not np.isfinite(w[i]):
            return 2
    if diagonal:
        for i in range(n):
            theta[i] = K[i, i] * (a[i] - b[i])
            beta[i] = s * (K[i, i] * w[i])
        return 0
    for i in range(n):
        t = 0.0
        r = 0.0
        for j in range(n):
            t += K[i, j] * (a[j] - b[j])
            r += K[i, j] * w[j]
        theta[i] = t
        beta[i] = s * r
    return 0


class JointPointAttractor(JointField):
    """ϑ(q) = K_ϑ (q_d − q), Dϑ = −K_ϑ (Remark 3); its ω-limit set is q_d.

    With a ``robot`` whose nq != nv (continuous joints) q_d − q means
    ``pinocchio.difference(q, q_d)`` and Dϑ·v uses its exact Jacobian
    (``pinocchio.dDifference``).

    Args:
        q_d: desired configuration, (nq,) [rad].
        gain: K_ϑ [1/s], scalar, (nv,) diagonal or (nv, nv) positive definite.
        robot: optional Robot (needed when nq != nv).
    """

    def __init__(self, q_d: Any, gain: Any = 1.0, robot: Robot | None = None) -> None:
        """Check q_d against the robot (if any) and the gain."""
        if robot is not None:
            check_robot(robot)
            self.nq, self.nv = robot.nq, robot.nv
            self.q_d = vector(q_d, robot.nq, "q_d", "(nq,) of the robot")
        else:
            self.q_d = vector(q_d, None, "q_d")
            self.nq = self.nv = self.q_d.shape[0]
        self.robot = robot
        self.K = gain_matrix(gain, self.nv, "gain")
        self._diagonal = diagonal_or_none(self.K) is not None  # the usual case: elementwise
        self._manifold = robot is not None and robot.nq != robot.nv
        self._zero = np.zeros(self.nv)

    def velocity_and_rate(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(ϑ = K_ϑ(q_d − q) [rad/s], β = Dϑ·v = −K_ϑ v [rad/s²]); on a manifold q_d ⊖ q and its Jacobian.

        The arithmetic is :func:`joint_attraction`, the field's one (compiled) body.
        """
        theta, beta = np.empty(self.nv), np.empty(self.nv)
        if self._manifold:
            finite_point(self, q, "q")
            finite_point(self, v, "v")
            assert self.robot is not None
            model = self.robot.model
            Jq = pin.dDifference(model, q, self.q_d, pin.ArgumentPosition.ARG0)
            e = pin.difference(model, q, self.q_d)
            code = joint_attraction(self.K, self._diagonal, e, self._zero, Jq @ v, 1.0, theta, beta)
        else:
            code = joint_attraction(self.K, self._diagonal, self.q_d, q, v, -1.0, theta, beta)
        if code:
            finite_point(self, q, "q")  # the error that names the argument
            finite_point(self, v, "v")
        return theta, beta

    def __repr__(self) -> str:
        """Target and gain."""
        return (
            f"JointPointAttractor(q_d={np.round(self.q_d, 6).tolist()}, gain={np.round(self.K, 6).tolist()})"
        )
