"""Joint-space point attractor ϑ(q) = K_ϑ(q_d − q) (Remark 3)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from .._checks import FloatArray, gain_matrix, vector
from .._checks import robot as check_robot
from .._linalg import diagonal_or_none
from .base import JointField, finite_point

if TYPE_CHECKING:
    from ..robot import Robot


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
        self._k = diagonal_or_none(self.K)  # a diagonal K_ϑ (the usual case): elementwise, the same bits
        self._manifold = robot is not None and robot.nq != robot.nv

    def velocity_and_rate(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(ϑ = K_ϑ(q_d − q) [rad/s], β = Dϑ·v = −K_ϑ v [rad/s²]); on a manifold q_d ⊖ q and its Jacobian."""
        finite_point(self, q, "q")
        finite_point(self, v, "v")
        if self._manifold:
            assert self.robot is not None
            model = self.robot.model
            Jq = pin.dDifference(model, q, self.q_d, pin.ArgumentPosition.ARG0)
            return self.K @ pin.difference(model, q, self.q_d), self.K @ (Jq @ v)
        k = self._k
        if k is not None:
            return k * (self.q_d - q), -(k * v)
        return self.K @ (self.q_d - q), -(self.K @ v)

    def __repr__(self) -> str:
        """Target and gain."""
        return (
            f"JointPointAttractor(q_d={np.round(self.q_d, 6).tolist()}, gain={np.round(self.K, 6).tolist()})"
        )
