"""Mapping a task-space field ν(y) to a joint-space field ϑ(q), with exact β."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from .._checks import FloatArray, float_view, positive_scalar, same_dims
from ..exceptions import InputError
from .base import JointField, TaskField, check_dim

if TYPE_CHECKING:
    from ..robot import Robot


def _regular2(a: Any, b: Any, c: Any, d: Any, det: Any, s2: float) -> Any:
    """Whether J = [[a, b], [c, d]] (det = ad − bc) has 1/‖J⁻¹‖_F > σ_min (s2 = σ_min²); floats or arrays.

    For 2 x 2, ‖J⁻¹‖_F = ‖J‖_F / |det|, so no inverse is needed; NaN gives False.
    """
    return (a * a + b * b + c * c + d * d) * s2 < det * det


class TaskToJointField(JointField):
    """ϑ(q) = J(q)⁺ ν(y(q)) + N(q) ϑ_N(q), with its analytic rate β = Dϑ(q)·v.

    Square task Jacobian and ``damping = 0``: J⁺ = J⁻¹, as in Sec. VI
    (ϑ = J⁻¹ν); differentiating J ϑ = ν gives β = J⁻¹(Dν J v − J̇ ϑ), with J̇
    from Pinocchio (``computeJointJacobiansTimeVariation``), so no finite
    differences. Near a singularity (1/‖J⁻¹‖_F < ``sigma_min``, a cheap lower
    bound of σ_min(J) within a factor √m) the mapping switches to damped least
    squares with ``singular_damping`` and :meth:`near_singular` reports it:
    never NaN.

    Otherwise (redundant arm, or ``damping`` > 0): J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹ and
    N = I − J⁺J, the null-space projector for the optional joint field ϑ_N
    (e.g. a posture attractor). β then adds the exact derivative of J⁺:
    d(J⁺) = J̇ᵀA⁻¹ − JᵀA⁻¹(J̇Jᵀ + JJ̇ᵀ)A⁻¹ with A = JJᵀ + λ²I, and
    Ṅ = −(J̇⁺J + J⁺J̇). With λ > 0, J ϑ = ν holds up to the damping error
    λ²(JJᵀ + λ²I)⁻¹ν.
    """

    def __init__(
        self,
        field: TaskField,
        robot: Robot,
        damping: float | None = None,
        nullspace: JointField | None = None,
        sigma_min: float = 1e-6,
        singular_damping: float = 1e-3,
    ) -> None:
        """See :func:`task_to_joint`."""
        if not isinstance(field, TaskField):
            raise InputError(f"field must be a TaskField, got {type(field).__name__}", "field")
        check_dim(field, robot)
        self.field = field
        self.robot = robot
        self._arm = robot  # typed alias: never None here
        self.nq, self.nv = robot.nq, robot.nv
        m = robot.task_dim
        if m > robot.nv:
            raise InputError(
                f"the task has dimension {m} but the robot has only nv = {robot.nv} joints", "field"
            )
        self.square = m == robot.nv
        if damping is None:
            damping = 0.0 if self.square else 1e-3
        self.damping = positive_scalar(damping, "damping", "m", allow_zero=True)
        if not self.square and self.damping == 0.0:
            raise InputError("damping must be > 0 for a redundant arm (task_dim < nv)", "damping")
        if nullspace is not None:
            if not isinstance(nullspace, JointField):
                raise InputError(
                    f"nullspace must be a JointField, got {type(nullspace).__name__}", "nullspace"
                )
            same_dims(
                "nullspace", "field has", (nullspace.nq, nullspace.nv), (robot.nq, robot.nv), "the robot"
            )
            if self.square:
                raise InputError(
                    "nullspace needs a redundant arm (task_dim < nv); this one is square", "nullspace"
                )
        self.nullspace = nullspace
        self.sigma_min = positive_scalar(sigma_min, "sigma_min")
        self.singular_damping = positive_scalar(singular_damping, "singular_damping", "m")
        self.last_singular = False
        self._Im = np.eye(m)

    def task_field(self) -> TaskField:
        """The task field ν."""
        return self.field

    def _square_inverse(self, J: FloatArray) -> FloatArray | None:
        """J⁻¹, or None (and ``last_singular``) when J is too close to singular."""
        if J.shape == (2, 2):  # closed form: the planar arm's hot path
            (a, b), (c, d) = J.tolist()
            det = a * d - b * c
            self.last_singular = not _regular2(a, b, c, d, det, self.sigma_min**2)
            if self.last_singular:
                return None
            return np.array((d / det, -b / det, -c / det, a / det)).reshape(2, 2)
        try:
            Jinv = np.linalg.inv(J)
        except np.linalg.LinAlgError:
            self.last_singular = True
            return None
        fro2 = float(np.einsum("ij,ij->", Jinv, Jinv))
        self.last_singular = not (np.isfinite(fro2) and fro2 * self.sigma_min**2 < 1.0)
        return None if self.last_singular else np.asarray(Jinv, dtype=float)

    def _velocity(self, q: FloatArray) -> FloatArray:
        y, J = self._arm.position_and_jacobian(q)
        nu = self.field._velocity(y)
        lam = self.damping
        if lam == 0.0:
            Jinv = self._square_inverse(J)
            if Jinv is not None:
                return np.asarray(Jinv @ nu, dtype=float)
            lam = self.singular_damping
        A = J @ J.T + lam * lam * self._Im
        if self.nullspace is None:
            return np.asarray(J.T @ np.linalg.solve(A, nu), dtype=float)
        tn = self.nullspace._velocity(q)
        return np.asarray(tn + J.T @ np.linalg.solve(A, nu - J @ tn), dtype=float)  # θ_N + J⁺(ν − J θ_N)

    def velocities(self, Q: Any) -> FloatArray:
        """ϑ(q) of each row of Q, (n, nq) -> (n, nv), as :meth:`velocity` row by row.

        One Pinocchio pass per row for y and J, then the rest for all rows at
        once: ν of every row, and either the closed-form J⁻¹ν (square 2 x 2
        undamped, the planar arm; rows near a singularity go through
        ``_velocity``) or damped least squares θ_N + Jᵀ(JJᵀ + λ²I)⁻¹(ν − J θ_N)
        by stacked solves (damped or redundant arms). Other square undamped
        arms loop over ``_velocity``.
        """
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self.nq:
            raise InputError(f"Q must be (n, {self.nq}), got shape {Q.shape}", "Q")
        planar = self.square and self.damping == 0.0 and self.nv == 2
        if not (planar or self.damping > 0.0) or Q.shape[0] == 0:
            return super().velocities(Q)
        n, m = Q.shape[0], self._arm.task_dim
        Y = np.empty((n, m))
        Js = np.empty((n, m, self.nv))
        pj = self._arm.position_and_jacobian
        for i in range(n):
            Y[i], Js[i] = pj(Q[i])
        if planar:
            return self._velocities_from(Q, Y, Js)
        r = self.field._velocity_batch(Y)
        tn = None if self.nullspace is None else np.asarray(self.nullspace.velocities(Q), dtype=float)
        if tn is not None:
            r = r - np.matmul(Js, tn[:, :, None])[:, :, 0]
        JT = np.swapaxes(Js, 1, 2)
        A = np.matmul(Js, JT) + (self.damping**2) * self._Im
        theta = np.matmul(JT, np.linalg.solve(A, r[:, :, None]))[:, :, 0]
        return theta if tn is None else tn + theta

    def _velocities_from(self, Q: FloatArray, Y: FloatArray, Js: FloatArray) -> FloatArray:
        """:meth:`velocities` (square 2 x 2 case) from y(q) (n, 2) and J(q) (n, 2, 2) of each row."""
        n = Q.shape[0]
        nu = self.field._velocity_batch(Y)
        a, b, c, d = Js[:, 0, 0], Js[:, 0, 1], Js[:, 1, 0], Js[:, 1, 1]
        det = a * d - b * c
        regular = _regular2(a, b, c, d, det, self.sigma_min**2)
        Jinv = np.empty((n, 2, 2))
        with np.errstate(divide="ignore", invalid="ignore"):  # singular rows are redone below
            Jinv[:, 0, 0], Jinv[:, 0, 1], Jinv[:, 1, 0], Jinv[:, 1, 1] = d / det, -b / det, -c / det, a / det
            # a stacked matmul: the same products, in the same order, as Jinv @ nu row by row
            out = np.matmul(Jinv, nu[:, :, None])[:, :, 0]
        for j in np.flatnonzero(~regular).tolist():
            out[j] = self._velocity(Q[j])
        self.last_singular = not bool(regular[-1])
        return out

    def velocity_and_rate(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(ϑ, β) in one Pinocchio pass (y, J, J̇), inputs unchecked."""
        y, J, Jd = self._arm.kinematics(q, v)
        nu, Dnu = self.field._velocity_and_jacobian(y)
        dnu = Dnu @ (J @ v)
        lam = self.damping
        if lam == 0.0:
            Jinv = self._square_inverse(J)
            if Jinv is not None:
                theta = Jinv @ nu
                return theta, Jinv @ (dnu - Jd @ theta)
            lam = self.singular_damping
        # θ = J⁺ν + N θ_N = θ_N + J⁺ r with r = ν − J θ_N, so β = β_N + J̇⁺r + J⁺(ṙ), all as
        # matrix-vector products: J⁺x = Jᵀ A⁻¹x, J̇⁺x = J̇ᵀA⁻¹x − JᵀA⁻¹(J̇Jᵀ + JJ̇ᵀ)A⁻¹x.
        Ainv = np.linalg.inv(J @ J.T + lam * lam * self._Im)
        if self.nullspace is not None:
            tn, bn = self.nullspace.velocity_and_rate(q, v)
            ur = Ainv @ (nu - J @ tn)
            theta = tn + J.T @ ur
            s = bn + Jd.T @ ur
        else:
            ur = Ainv @ nu
            theta = J.T @ ur
            s = Jd.T @ ur
        beta = s + J.T @ (Ainv @ (dnu - Jd @ theta - J @ s))
        return theta, beta

    def _velocity_rate(self, q: FloatArray, v: FloatArray) -> FloatArray:
        return self.velocity_and_rate(q, v)[1]

    def _floats2(self) -> Callable[[float, float, float, float], tuple[float, float, float, float]] | None:
        """(q0, q1, v0, v1) -> (ϑ0, ϑ1, β0, β1): :meth:`velocity_and_rate` of the planar arm on floats.

        Square, undamped, two joints (the paper's case): the same Pinocchio
        pass for y, J, J̇ and the same closed-form J⁻¹ as the array code, with
        the products written out; near a singularity it falls back to the
        array code (damped). Other cases: the default wrapper.
        """
        if not (self.square and self.damping == 0.0 and self.nq == 2 and self.nv == 2):
            return super()._floats2()
        if type(self).velocity_and_rate is not TaskToJointField.velocity_and_rate:
            return super()._floats2()  # a subclass changed the maths: use it as it is
        nu_jac = self.field._nu_jac2
        arm = self._arm
        model, data, fid, (i, j) = arm.model, arm.data, arm.ee_frame_id, arm._axes
        jtv, ufp = pin.computeJointJacobiansTimeVariation, pin.updateFramePlacement
        gfj, gfjtv, lwa = pin.getFrameJacobian, pin.getFrameJacobianTimeVariation, pin.LOCAL_WORLD_ALIGNED
        s2 = self.sigma_min**2
        qa, va = np.empty(2), np.empty(2)  # Pinocchio copies its inputs: reuse two buffers
        mq, mv = float_view(qa), float_view(va)
        damped = super()._floats2()
        assert damped is not None

        def rate2(q0: float, q1: float, v0: float, v1: float) -> tuple[float, float, float, float]:
            mq[0] = q0
            mq[1] = q1
            mv[0] = v0
            mv[1] = v1
            jtv(model, data, qa, va)
            p = ufp(model, data, fid).translation.tolist()
            Jl = gfj(model, data, fid, lwa).tolist()
            Dl = gfjtv(model, data, fid, lwa).tolist()
            (a, b), (c, d) = Jl[i], Jl[j]
            det = a * d - b * c
            if not _regular2(a, b, c, d, det, s2):
                return damped(q0, q1, v0, v1)
            self.last_singular = False
            n0, n1, d00, d01, d10, d11 = nu_jac(p[i], p[j])
            ia, ib, ic, id_ = d / det, -b / det, -c / det, a / det
            t0 = ia * n0 + ib * n1
            t1 = ic * n0 + id_ * n1
            y0 = a * v0 + b * v1  # ẏ = J v
            y1 = c * v0 + d * v1
            (e, f), (g, h) = Dl[i], Dl[j]
            u0 = d00 * y0 + d01 * y1 - (e * t0 + f * t1)  # Dν ẏ − J̇ ϑ
            u1 = d10 * y0 + d11 * y1 - (g * t0 + h * t1)
            return t0, t1, ia * u0 + ib * u1, ic * u0 + id_ * u1

        return rate2

    def near_singular(self, q: Any) -> bool:
        """Whether J(q) is singular enough that the square, undamped mapping is damped at q."""
        J = self._arm.task_jacobian(q)
        if not self.square or self.damping > 0.0:
            return bool(np.linalg.svd(J, compute_uv=False)[-1] < self.sigma_min)
        return self._square_inverse(J) is None

    def manipulability(self, q: Any) -> float:
        """Smallest singular value of J(q) [m/rad]: how far from a kinematic singularity."""
        return float(np.linalg.svd(self._arm.task_jacobian(q), compute_uv=False)[-1])

    def __repr__(self) -> str:
        """Field, robot, damping and null-space field."""
        return (
            f"TaskToJointField({self.field!r}, robot={self._arm.name!r}, damping={self.damping:g}, "
            f"nullspace={self.nullspace!r})"
        )


def task_to_joint(
    field: TaskField,
    robot: Robot,
    damping: float | None = None,
    nullspace: JointField | None = None,
    **kw: Any,
) -> TaskToJointField:
    """Map a task field ν(y) to the joint field ϑ(q) = J⁺ν + Nϑ_N of the robot.

    Args:
        field: the task-space field; its ``dim`` must equal ``robot.task_dim``.
        robot: the Robot whose y(q), J(q), J̇(q, v) are used.
        damping: λ [m] of damped least squares; default 0 (exact inverse, as in
            the paper) for a square Jacobian, 1e-3 for a redundant arm.
        nullspace: optional joint field projected into the null space of J
            (redundant arms only), e.g. ``JointPointAttractor(q_rest, 1.0, robot)``.
        **kw: ``sigma_min`` and ``singular_damping`` of the square case.
    """
    return TaskToJointField(field, robot, damping=damping, nullspace=nullspace, **kw)
