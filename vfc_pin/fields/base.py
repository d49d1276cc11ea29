"""The two field interfaces: joint-space ϑ(q) and task-space ν(y).

A :class:`JointField` is what a controller tracks: ϑ(q) and its rate
β = Dϑ(q)·v of (3) (with q̇ = v). A :class:`TaskField` is what a user usually
designs: ν(y) on the task coordinates y and its Jacobian Dν(y);
:func:`~vfc_pin.fields.task_to_joint` turns one into the other.

Subclasses fill two methods; the shared helpers live here (pink's ``Task``).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from .._checks import FloatArray, vector
from ..exceptions import InputError

if TYPE_CHECKING:
    from ..robot import Robot


class JointField(ABC):
    """A joint-space velocity field ϑ: q ↦ ϑ(q) ∈ T_q (length ``nv``).

    Subclasses implement :meth:`velocity` and, where they can, an analytic
    :meth:`velocity_rate`; the default rate is a central directional
    difference along v on the configuration manifold (``pinocchio.integrate``),
    O(h²) accurate, the fallback of DESIGN.md.

    Attributes:
        nq: configuration size expected by ``velocity(q)``.
        nv: tangent size of ϑ and v.
        robot: the Robot it is defined for, or None for a plain R^n field.
    """

    nq: int
    nv: int
    robot: Robot | None = None
    #: step [rad] of the directional-difference fallback
    fd_step: float = 1e-6

    @abstractmethod
    def _velocity(self, q: FloatArray) -> FloatArray:
        """ϑ(q), q already checked."""

    def _velocity_rate(self, q: FloatArray, v: FloatArray) -> FloatArray:
        """Dϑ(q)·v, default: central directional difference (fallback)."""
        h = self.fd_step
        if self.robot is not None:
            qp, qm = self.robot.integrate(q, h * v), self.robot.integrate(q, -h * v)
        else:
            qp, qm = q + h * v, q - h * v
        return (self._velocity(qp) - self._velocity(qm)) / (2.0 * h)

    def velocity_and_rate(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(ϑ(q), Dϑ(q)·v) with unchecked inputs; controllers call this once per sample."""
        return self._velocity(q), self._velocity_rate(q, v)

    def velocity(self, q: Any) -> FloatArray:
        """ϑ(q), (nv,) [rad/s]; q is Pinocchio's configuration, (nq,)."""
        return np.array(self._velocity(vector(q, self.nq, "q", "(nq,)")), dtype=float)

    def velocity_rate(self, q: Any, v: Any) -> FloatArray:
        """β = Dϑ(q)·v of (3) with q̇ = v, (nv,) [rad/s²]."""
        q = vector(q, self.nq, "q", "(nq,)")
        v = vector(v, self.nv, "v", "(nv,)")
        return np.array(self._velocity_rate(q, v), dtype=float)

    def velocity_rate_fd(self, q: Any, v: Any, h: float = 1e-6) -> FloatArray:
        """Dϑ(q)·v by central directional difference with step h (for checks)."""
        q = vector(q, self.nq, "q", "(nq,)")
        v = vector(v, self.nv, "v", "(nv,)")
        old, self.fd_step = self.fd_step, h
        try:
            return np.array(JointField._velocity_rate(self, q, v), dtype=float)
        finally:
            self.fd_step = old

    def velocities(self, Q: Any) -> FloatArray:
        """ϑ(q) of each row of Q, (n, nq) -> (n, nv); rows unchecked beyond the shape.

        The default loops over ``_velocity``; subclasses override it with a
        vectorised pass (the simulator's recorder calls it once per run).
        """
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self.nq:
            raise InputError(f"Q must be (n, {self.nq}), got shape {Q.shape}", "Q")
        out = np.empty((Q.shape[0], self.nv))
        velocity = self._velocity
        for i in range(Q.shape[0]):
            out[i] = velocity(Q[i])
        return out

    def _floats2(self) -> Callable[[float, float, float, float], tuple[float, float, float, float]] | None:
        """Two joints (nq = nv = 2): (q0, q1 [rad], v0, v1 [rad/s]) -> (ϑ0, ϑ1 [rad/s], β0, β1 [rad/s²]).

        The simulator's fused two-joint path calls it once per sample. The
        default wraps :meth:`velocity_and_rate`; fields with a float kernel
        (the square planar ``task_to_joint``) override it. None if nq, nv != 2.
        """
        if self.nq != 2 or self.nv != 2:
            return None
        var, arr = self.velocity_and_rate, np.array

        def rate2(q0: float, q1: float, v0: float, v1: float) -> tuple[float, float, float, float]:
            th, b = var(arr((q0, q1)), arr((v0, v1)))
            (t0, t1), (b0, b1) = th.tolist(), b.tolist()
            return t0, t1, b0, b1

        return rate2

    # Curve information, when the field is the image of a task field.
    def task_field(self) -> TaskField | None:
        """The task-space field this joint field was mapped from, if any."""
        return None


class TaskField(ABC):
    """A task-space velocity field ν: y ↦ ν(y) ∈ R^dim with Jacobian Dν(y).

    Subclasses implement :meth:`_velocity_and_jacobian`. Fields with an
    attractor set (a point, a curve) also give :meth:`distance`.

    Attributes:
        dim: task dimension (2 for planar, 3 for spatial).
    """

    dim: int

    def __init_subclass__(cls, **kw: Any) -> None:
        # A subclass that redefines the maths but not its cheaper shortcuts (ν alone, batch,
        # floats) gets the generic shortcuts, which go through its _velocity_and_jacobian.
        super().__init_subclass__(**kw)
        if "_velocity_and_jacobian" in vars(cls):
            for name in ("_velocity", "_velocity_batch", "_nu_jac2"):
                if name not in vars(cls):
                    setattr(cls, name, getattr(TaskField, name))

    @abstractmethod
    def _velocity_and_jacobian(self, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(ν(y), Dν(y)) with y already checked."""

    def _velocity(self, y: FloatArray) -> FloatArray:
        return self._velocity_and_jacobian(y)[0]

    def _nu_jac2(self, y0: float, y1: float) -> tuple[float, float, float, float, float, float]:
        """A planar field's (ν0, ν1 [m/s], Dν00, Dν01, Dν10, Dν11 [1/s]) at y = (y0, y1) [m] on floats.

        Default: :meth:`_velocity_and_jacobian` on arrays. A field with scalar
        maths overrides both (the fused two-joint simulator calls this one).
        """
        nu, D = self._velocity_and_jacobian(np.array((y0, y1)))
        (n0, n1), ((d00, d01), (d10, d11)) = nu.tolist(), D.tolist()
        return n0, n1, d00, d01, d10, d11

    def _velocity_batch(self, Y: FloatArray) -> FloatArray:
        """ν of each row of Y, (n, dim), unchecked; default: a loop over ``_velocity``."""
        out = np.empty((Y.shape[0], self.dim))
        velocity = self._velocity
        for i in range(Y.shape[0]):
            out[i] = velocity(Y[i])
        return out

    def velocity(self, y: Any) -> FloatArray:
        """ν(y), (dim,) [m/s]."""
        return np.array(self._velocity(vector(y, self.dim, "y", "(dim,) task position")), dtype=float)

    def velocity_jacobian(self, y: Any) -> FloatArray:
        """Dν(y), (dim, dim) [1/s]."""
        y = vector(y, self.dim, "y", "(dim,) task position")
        return np.array(self._velocity_and_jacobian(y)[1], dtype=float)

    def distance(self, y: Any) -> float:
        """Distance [m] from y to the field's attractor set (point or curve)."""
        raise NotImplementedError(f"{type(self).__name__} has no attractor set to measure against")

    def distances(self, Y: Any) -> FloatArray:
        """:meth:`distance` of each row of Y, (n, dim) -> (n,) [m]; default: a loop."""
        Y = np.asarray(Y, dtype=float)
        if Y.ndim != 2 or Y.shape[1] != self.dim:
            raise InputError(f"Y must be (n, {self.dim}), got shape {Y.shape}", "Y")
        out = np.empty(Y.shape[0])
        distance = self.distance
        for i in range(Y.shape[0]):
            out[i] = distance(Y[i])
        return out

    def has_attractor(self) -> bool:
        """Whether :meth:`distance` is available."""
        return type(self).distance is not TaskField.distance

    def curve_points(self, n: int = 200) -> FloatArray:
        """(n, dim) points along the attracting curve, for plots and overlays."""
        raise NotImplementedError(f"{type(self).__name__} has no attracting curve")

    def has_curve(self) -> bool:
        """Whether :meth:`curve_points` is available."""
        return type(self).curve_points is not TaskField.curve_points


def check_dim(field: TaskField, robot: Robot) -> None:
    """Raise InputError unless the field's dimension equals the robot's task dimension."""
    if field.dim != robot.task_dim:
        raise InputError(
            f"field has dimension {field.dim}, but the robot's task {robot.task_axes!r} has "
            f"dimension {robot.task_dim}",
            "field",
        )
