"""Mapping a task-space field ν(y) to a joint-space field ϑ(q), with exact β."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .._checks import FloatArray, rows
from .._compiled import law, matvec
from ..exceptions import InputError
from .base import (
    JointField,
    TaskField,
    check_dim,
    damped_level_into,
    mapping_options,
    not_finite,
    regular_inverse,
    square_level_into,
    task_velocity,
)
from .pose import PoseField
from .pose_to_joint import PoseToJointField

if TYPE_CHECKING:
    from ..robot import Robot


@law
def map_task_velocity(
    J: FloatArray,
    Jd: FloatArray,
    nu: FloatArray,
    Dnu: FloatArray,
    v: FloatArray,
    tn: FloatArray,
    bn: FloatArray,
    lam: float,
    has_nullspace: bool,
    sigma_min: float,
    singular_damping: float,
    theta: FloatArray,
    beta: FloatArray,
) -> int:
    """The mapping ϑ = J⁺ν + Nϑ_N and its exact β (:class:`TaskToJointField`), into ``theta``, ``beta``.

    The one body of :meth:`TaskToJointField.velocity_and_rate`, after its
    Pinocchio pass (J, J̇ at q, v) and the task field's ν, Dν at y(q).
    λ = 0 (square): ϑ = J⁻¹ν, β = J⁻¹(Dν J v − J̇ ϑ) when J is regular
    (1/‖J⁻¹‖_F > σ_min), else the damped level with λ = ``singular_damping``;
    λ > 0: one damped level (:func:`~vfc_pin.fields.base.damped_level_into`)
    on r = ν − J ϑ_N, ṙ = Dν J v − J̇ ϑ_N − J β_N from the null-space field's
    (ϑ_N, β_N) = (tn, bn) (zero without one).

    Returns 0, or 1 if J was found singular, or 2 if ν or Dν is not finite
    (then ϑ and β are left unwritten).
    """
    m, n = J.shape
    for i in range(m):
        if not np.isfinite(nu[i]):
            return 2
        for j in range(m):
            if not np.isfinite(Dnu[i, j]):
                return 2
    Jv = np.empty(m)
    matvec(J, v, Jv)
    dnu = np.empty(m)
    matvec(Dnu, Jv, dnu)  # ẏ-derivative of ν: Dν J v
    singular = 0
    if lam == 0.0:
        if square_level_into(J, Jd, nu, dnu, sigma_min, theta, beta):
            return 0
        singular = 1
        lam = singular_damping
    r = nu.copy()
    rd = dnu.copy()
    if has_nullspace:
        t1 = np.empty(m)
        matvec(J, tn, t1)
        t2 = np.empty(m)
        matvec(Jd, tn, t2)
        t3 = np.empty(m)
        matvec(J, bn, t3)
        for i in range(m):
            r[i] = nu[i] - t1[i]
            rd[i] = dnu[i] - t2[i] - t3[i]
    damped_level_into(J, Jd, r, rd, tn, bn, lam, theta, beta)
    return singular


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
        self.damping, self.nullspace, self.sigma_min, self.singular_damping = mapping_options(
            self.square,
            robot,
            damping,
            nullspace,
            sigma_min,
            singular_damping,
            "task_dim < nv",
            "task_dim < nv",
        )
        self.last_singular = False
        self._zero = np.zeros(robot.nv)

    def _wrapped_fields(self) -> tuple[JointField, ...]:
        return () if self.nullspace is None else (self.nullspace,)

    def task_field(self) -> TaskField:
        """The task field ν."""
        return self.field

    def velocity_and_rate(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(ϑ [rad/s], β [rad/s²]) of the mapping (class docstring) in one Pinocchio pass (y, J, J̇).

        q (nq,) and v (nv,) float arrays, unchecked. The arithmetic is
        :func:`map_task_velocity`, the mapping's one (compiled) body.

        Raises:
            InputError: the task field returned ν or Dν of the wrong shape or
                type, or not finite (naming the field and y).
        """
        y, J, Jd = self._arm.kinematics(q, v)
        nu, Dnu = task_velocity(self.field, y)
        ns = self.nullspace
        if ns is None:
            tn = bn = self._zero
        else:
            tn, bn = ns.velocity_and_rate(q, v)
        n = self.nv
        theta, beta = np.empty(n), np.empty(n)
        code = map_task_velocity(
            J,
            Jd,
            nu,
            Dnu,
            v,
            tn,
            bn,
            self.damping,
            ns is not None,
            self.sigma_min,
            self.singular_damping,
            theta,
            beta,
        )
        if code == 2:
            raise not_finite(self.field, y, nu, Dnu)
        self.last_singular = code == 1
        return theta, beta

    def velocities(self, Q: Any) -> FloatArray:
        """ϑ(q) of each row of Q, (n, nq) -> (n, nv) [rad/s]: the recorder's pass at the true states.

        The same body (:func:`map_task_velocity`) at v = 0, after the cheaper
        Pinocchio pass of y and J alone (no J̇: β is not needed here).
        """
        Q = rows(Q, self.nq, "Q", "configurations")
        n, m = self.nv, self.field.dim
        out, beta = np.empty((Q.shape[0], n)), np.empty(n)
        zero, Jd = self._zero, np.zeros((m, n))
        arm, ns, field = self._arm, self.nullspace, self.field
        opts = (self.damping, ns is not None, self.sigma_min, self.singular_damping)
        for i in range(Q.shape[0]):
            q = Q[i]
            y, J = arm.position_and_jacobian(q)
            nu, Dnu = task_velocity(field, y)
            tn = zero if ns is None else ns.velocity_and_rate(q, zero)[0]
            if map_task_velocity(J, Jd, nu, Dnu, zero, tn, zero, *opts, out[i], beta) == 2:
                raise not_finite(field, y, nu, Dnu)
        return out

    def near_singular(self, q: Any) -> bool:
        """Whether J(q) is singular enough that the square, undamped mapping is damped at q."""
        J = self._arm.task_jacobian(q)
        if not self.square or self.damping > 0.0:
            return bool(np.linalg.svd(J, compute_uv=False)[-1] < self.sigma_min)
        return regular_inverse(J, self.sigma_min) is None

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
    field: TaskField | PoseField,
    robot: Robot,
    damping: float | None = None,
    nullspace: JointField | None = None,
    **kw: Any,
) -> TaskToJointField | PoseToJointField:
    """Map a task field ν(y) to the joint field ϑ(q) = J⁺ν + Nϑ_N of the robot.

    A :class:`~vfc_pin.fields.PoseField` (position and orientation) maps with
    the frame's 6-D Jacobian instead: a
    :class:`~vfc_pin.fields.PoseToJointField`, same arguments.

    Args:
        field: the task-space field; its ``dim`` must equal ``robot.task_dim``.
        robot: the Robot whose y(q), J(q), J̇(q, v) are used.
        damping: λ [m] of damped least squares; default 0 (exact inverse, as in
            the paper) for a square Jacobian, 1e-3 for a redundant arm.
        nullspace: optional joint field projected into the null space of J
            (redundant arms only), e.g. ``JointPointAttractor(q_rest, 1.0, robot)``.
        **kw: ``sigma_min`` and ``singular_damping`` of the square case.
    """
    if isinstance(field, PoseField):
        return PoseToJointField(field, robot, damping=damping, nullspace=nullspace, **kw)
    return TaskToJointField(field, robot, damping=damping, nullspace=nullspace, **kw)
