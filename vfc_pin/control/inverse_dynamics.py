"""The exact inverse-dynamics VFC (4)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from .._checks import FloatArray, gain_matrix, positive_scalar, same_dims
from ..fields.base import JointField
from ..robot import COULOMB_WIDTH
from .base import Controller, Kernel2, matrix2, stock

if TYPE_CHECKING:
    from ..robot import Robot


class InverseDynamicsVFC(Controller):
    """Implements (4): τ = φ(q, e_r) + M(q)[β(q, e_r) + K_r e_r], the exact VFC.

    φ = g(q) + C(q, v) v (since ϑ(q) − e_r = v), β = Dϑ(q)·v, so the whole law
    is one call of Pinocchio's RNEA: τ = RNEA(q, v, β + K_r e_r). On an exact
    plant it gives ė_r = −K_r e_r (5): exponential convergence at rate K_r.
    The paper's model (1) has no friction; on a plant with friction the law
    is exact only if it also cancels it (``friction=True`` adds the robot's
    τ_f(v) = F_v v + F_c tanh(v / v_s), the simulator's friction model).

    Args:
        field: the joint-space field ϑ.
        robot: the model used (exact if it is the plant).
        Kr: K_r [1/s], scalar, (nv,) or (nv, nv) positive definite.
        sample_time: T_s [s] (informational; the law is static).
        torque_limits: optional (nv,) saturation [N m].
        friction: also cancel the robot's URDF friction.
        coulomb_width: v_s [rad/s] of the smooth Coulomb model.
    """

    def __init__(
        self,
        field: JointField,
        robot: Robot,
        Kr: Any = 6.6,
        sample_time: float | None = None,
        torque_limits: Any = None,
        friction: bool = False,
        coulomb_width: float = COULOMB_WIDTH,
    ) -> None:
        """Check the robot against the field and the gain."""
        super().__init__(field, sample_time, torque_limits)
        same_dims("robot", "has", (robot.nq, robot.nv), (self.nq, self.nv), "the field")
        self.robot = robot
        self.Kr = gain_matrix(Kr, self.nv, "Kr")
        self.friction = bool(friction)
        self.coulomb_width = positive_scalar(coulomb_width, "coulomb_width", "rad/s")

    def _reset(self, q: FloatArray, v: FloatArray) -> None:
        pass

    def _step(self, q: FloatArray, v: FloatArray) -> FloatArray:
        theta, beta = self.field.velocity_and_rate(q, v)
        e_r = theta - v
        self.desired_velocity, self.beta, self.e_r = theta, beta, e_r
        tau = pin.rnea(self.robot.model, self.robot.data, q, v, beta + self.Kr @ e_r).copy()
        if self.friction:
            r = self.robot
            tau += r.viscous_friction * v + r.coulomb_friction * np.tanh(v / self.coulomb_width)
        return self._saturate(tau)

    def _kernel2(self) -> Kernel2 | None:
        """:meth:`_step` on floats for two joints (one RNEA, as the array code; see :class:`Kernel2`)."""
        names = ("_step", "_saturate", "internals", "_kernel2")
        if self.nq != 2 or self.nv != 2 or not stock(self, InverseDynamicsVFC, names):
            return None
        fk = self.field._floats2()
        if fk is None:
            return None
        r = self.robot
        model, data, rnea = r.model, r.data, pin.rnea
        K00, K01, K10, K11 = matrix2(self.Kr)
        Fv0, Fv1 = r.viscous_friction.tolist()
        Fc0, Fc1 = r.coulomb_friction.tolist()
        friction, vs, tanh, sat2 = self.friction, self.coulomb_width, math.tanh, self._sat2()
        qa, va, aa = np.empty(2), np.empty(2), np.empty(2)

        def step(q0: float, q1: float, v0: float, v1: float) -> tuple[float, ...]:
            th0, th1, b0, b1 = fk(q0, q1, v0, v1)
            e0, e1 = th0 - v0, th1 - v1
            qa[0], qa[1], va[0], va[1] = q0, q1, v0, v1
            aa[0] = b0 + (K00 * e0 + K01 * e1)  # β + K_r e_r
            aa[1] = b1 + (K10 * e0 + K11 * e1)
            c0, c1 = rnea(model, data, qa, va, aa).tolist()
            if friction:
                c0 = c0 + (Fv0 * v0 + Fc0 * tanh(v0 / vs))
                c1 = c1 + (Fv1 * v1 + Fc1 * tanh(v1 / vs))
            t0, t1 = (c0, c1) if sat2 is None else sat2(c0, c1)
            return c0, c1, t0, t1, th0, th1, e0, e1, b0, b1

        return Kernel2(step, ("e_r", "beta"), self._sync_common)

    def __repr__(self) -> str:
        """Gains and field."""
        return f"InverseDynamicsVFC(Kr={self.Kr.diagonal().tolist()}, field={self.field!r})"
