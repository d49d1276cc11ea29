"""The two field interfaces: joint-space ϑ(q) and task-space ν(y).

A :class:`JointField` is what a controller tracks: ϑ(q) and its rate
β = Dϑ(q)·v of (3) (with q̇ = v). A :class:`TaskField` is what a user usually
designs: ν(y) on the task coordinates y and its Jacobian Dν(y);
:func:`~vfc_pin.fields.task_to_joint` turns one into the other.

Subclasses fill two methods; the shared helpers live here (pink's ``Task``).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any

import numpy as np

from .._checks import FloatArray, describe, floats, positive_scalar, rows, same_dims, vector
from .._checks import robot as check_robot
from .._compiled import inverse, law, matvec, regular_inverse_into, tmatvec
from ..exceptions import InputError, NonFiniteError

if TYPE_CHECKING:
    from ..robot import Robot


class JointField(ABC):
    """A joint-space velocity field ϑ: q ↦ ϑ(q) ∈ T_q (length ``nv``).

    The extension point: a subclass implements :meth:`velocity_and_rate`,
    the field's one body, which returns ϑ(q) and its rate β = Dϑ(q)·v of (3)
    (with q̇ = v) together. Everything else (the checked :meth:`velocity` and
    :meth:`velocity_rate`, the recorder's :meth:`velocities`, the controllers
    and the simulator) goes through it, so a subclass that overrides it gets
    its own maths everywhere. :meth:`velocity_rate_fd` differentiates ϑ
    numerically (central directional difference on the configuration
    manifold, ``pinocchio.integrate``), for checking an analytic β.

    Attributes:
        nq: configuration size expected by ``velocity(q)``.
        nv: tangent size of ϑ and v.
        robot: the Robot it is defined for, or None for a plain R^n field.
    """

    nq: int
    nv: int
    robot: Robot | None = None

    @abstractmethod
    def velocity_and_rate(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(ϑ(q) [rad/s], β = Dϑ(q)·v [rad/s²]), each (nv,), for float arrays q (nq,) and v (nv,).

        The field's one body. Inputs are not checked here (controllers call it
        once per sample); the public :meth:`velocity` and :meth:`velocity_rate`
        check them first.
        """

    # Time: a field may depend on t as well as q (a moving obstacle). The controllers place it.
    def is_timed(self) -> bool:
        """Whether ϑ depends on time t [s] as well as on q (False here; e.g. an obstacle that moves).

        For a timed field every controller calls :meth:`set_time` with its
        sample's time t = k T_s (k counted from ``reset``) before it evaluates
        the field, in every engine and in :func:`vfc_pin.hardware.run`; β then
        includes ∂ϑ/∂t. A subclass that depends on time overrides both methods.
        A field built on other joint fields (a mapping's null-space field, a
        wrapped field) is timed when one of them is, and passes the time on.
        """
        return any(f.is_timed() for f in self._wrapped_fields())

    def set_time(self, t: float) -> None:
        """Evaluate the field at time t [s] from now on (passed on to the joint fields it is built on)."""
        for f in self._wrapped_fields():
            f.set_time(t)

    def _wrapped_fields(self) -> tuple[JointField, ...]:
        """The joint fields this one is built on (none here; a mapping's null-space field, a wrapped one)."""
        return ()

    def velocity(self, q: Any) -> FloatArray:
        """ϑ(q), (nv,) [rad/s]; q is Pinocchio's configuration, (nq,)."""
        q = vector(q, self.nq, "q", "(nq,)")
        return np.array(self.velocity_and_rate(q, np.zeros(self.nv))[0], dtype=float)

    def velocity_rate(self, q: Any, v: Any) -> FloatArray:
        """β = Dϑ(q)·v of (3) with q̇ = v, (nv,) [rad/s²]."""
        q = vector(q, self.nq, "q", "(nq,)")
        v = vector(v, self.nv, "v", "(nv,)")
        return np.array(self.velocity_and_rate(q, v)[1], dtype=float)

    def velocity_rate_fd(self, q: Any, v: Any, h: float = 1e-6) -> FloatArray:
        """Dϑ(q)·v by central directional difference of ϑ with step h (for checks), O(h²)."""
        q = vector(q, self.nq, "q", "(nq,)")
        v = vector(v, self.nv, "v", "(nv,)")
        h = positive_scalar(h, "h")
        if self.robot is not None:
            qp, qm = self.robot.integrate(q, h * v), self.robot.integrate(q, -h * v)
        else:
            qp, qm = q + h * v, q - h * v
        return np.asarray((self.velocity(qp) - self.velocity(qm)) / (2.0 * h), dtype=float)

    def velocities(self, Q: Any) -> FloatArray:
        """ϑ(q) of each row of Q, (n, nq) -> (n, nv) [rad/s]; rows unchecked beyond the shape.

        A loop over :meth:`velocity_and_rate` at v = 0 (the simulator's
        recorder calls it once per run, when it needs ϑ at the true q).
        """
        Q = rows(Q, self.nq, "Q", "configurations")
        out = np.empty((Q.shape[0], self.nv))
        var, zero = self.velocity_and_rate, np.zeros(self.nv)
        for i in range(Q.shape[0]):
            out[i] = var(Q[i], zero)[0]
        return out

    # Curve information, when the field is the image of a task field.
    def task_field(self) -> TaskField | None:
        """The task-space field this joint field was mapped from, if any."""
        return None


class TaskField(ABC):
    """A task-space velocity field ν: y ↦ ν(y) ∈ R^dim with Jacobian Dν(y).

    The extension point: a subclass implements :meth:`velocity_and_jacobian`,
    the field's one body; :func:`~vfc_pin.fields.task_to_joint`, the checked
    :meth:`velocity` and :meth:`velocity_jacobian`, the viewer and the
    simulator all call it. Fields with an attractor set (a point, a curve)
    also give :meth:`distance`, and curves :meth:`curve_points`.

    Example:
        A field of your own, here a constant drift along y1 [m/s]::

            class Drift(vfc_pin.fields.TaskField):
                dim = 2

                def velocity_and_jacobian(self, y):
                    return np.array([0.05, 0.0]), np.zeros((2, 2))

    Attributes:
        dim: task dimension (2 for planar, 3 for spatial).
    """

    dim: int

    @abstractmethod
    def velocity_and_jacobian(self, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(ν(y) (dim,) [m/s], Dν(y) (dim, dim) [1/s]) at a float (dim,) task position y [m].

        The field's one body; y is not checked here (the simulator calls it
        once per sample); the public :meth:`velocity` checks it first.
        """

    def velocity(self, y: Any) -> FloatArray:
        """ν(y), (dim,) [m/s]."""
        y = vector(y, self.dim, "y", "(dim,) task position")
        return np.array(self.velocity_and_jacobian(y)[0], dtype=float)

    def velocity_jacobian(self, y: Any) -> FloatArray:
        """Dν(y), (dim, dim) [1/s]."""
        y = vector(y, self.dim, "y", "(dim,) task position")
        return np.array(self.velocity_and_jacobian(y)[1], dtype=float)

    def distance(self, y: Any) -> float:
        """Distance [m] from y to the field's attractor set (point or curve)."""
        raise NotImplementedError(f"{type(self).__name__} has no attractor set to measure against")

    def distances(self, Y: Any) -> FloatArray:
        """:meth:`distance` of each row of Y, (n, dim) -> (n,) [m]; default: a loop."""
        Y = rows(Y, self.dim, "Y", "task positions")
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


_F64 = np.dtype(np.float64)


def task_velocity(field: TaskField, y: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``field.velocity_and_jacobian(y)``, checked: float64 arrays ν (m,) and Dν (m, m), m = ``field.dim``.

    The cheap test (two exact types and shapes) passes the built-ins and any
    field returning float64 arrays; anything else is converted, or refused
    with an InputError naming the field, what it returned and the shapes
    expected, never a broadcast error deep in the mapping. Finiteness is
    checked by the mapping's body, which reports it (:func:`not_finite`).
    """
    out = field.velocity_and_jacobian(y)
    m = field.dim
    if _float_pair(out, (m,), (m, m)):
        return out  # type: ignore[no-any-return]
    return _converted_task_velocity(field, out, m)


def _float_pair(out: Any, shape_a: tuple[int, ...], shape_b: tuple[int, ...]) -> bool:
    """Whether ``out`` is a tuple of two float64 ndarrays of these shapes (the fields' cheap output test)."""
    if type(out) is not tuple or len(out) != 2:
        return False
    a, b = out
    return (
        type(a) is np.ndarray
        and type(b) is np.ndarray
        and a.dtype is _F64
        and b.dtype is _F64
        and a.shape == shape_a
        and b.shape == shape_b
    )


def _unpacked(out: Any, who: str, expected: str) -> tuple[Any, Any]:
    """The two parts of a field's output, or InputError naming the field's method and the pair expected."""
    try:
        a, b = out
    except (TypeError, ValueError):
        raise InputError(f"{who} must return a pair ({expected}), got {describe(out)}", "field") from None
    return a, b


def _converted_task_velocity(field: TaskField, out: Any, m: int) -> tuple[FloatArray, FloatArray]:
    who = f"{type(field).__name__}.velocity_and_jacobian(y)"
    nu, Dnu = _unpacked(out, who, f"ν ({m},), Dν ({m}, {m})")
    a = floats(nu, "field", f"ν, an ({m},) array [m/s]")
    D = floats(Dnu, "field", f"Dν, an ({m}, {m}) array [1/s]")
    if a.shape != (m,) or D.shape != (m, m):
        raise InputError(
            f"{who} returned ν of shape {a.shape} and Dν of shape {D.shape}, expected ({m},) and ({m}, {m}) "
            f"(m = the field's dim = {m})",
            "field",
        )
    return np.ascontiguousarray(a), np.ascontiguousarray(D)


def joint_velocity(field: JointField, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``field.velocity_and_rate(q, v)``, checked: finite float64 arrays ϑ and β, each (nv,).

    What every controller calls once per sample. The cheap test passes
    float64 arrays of the right shape with finite entries; anything else is
    converted, or refused with an error naming the field, what it returned
    and where (never a broadcast error inside a law, nor a NaN torque
    reported as a blow-up of the plant).
    """
    out = field.velocity_and_rate(q, v)
    n = field.nv
    if _float_pair(out, (n,), (n,)):
        th, be = out
        if math.isfinite(th.dot(th) + be.dot(be)):
            return th, be
    return _converted_joint_velocity(field, out, n, q, v)


def _converted_joint_velocity(
    field: JointField, out: Any, n: int, q: FloatArray, v: FloatArray
) -> tuple[FloatArray, FloatArray]:
    who = f"{type(field).__name__}.velocity_and_rate(q, v)"
    th, be = _unpacked(out, who, f"ϑ ({n},), β ({n},)")
    a = floats(th, "field", f"ϑ, an ({n},) array [rad/s]")
    b = floats(be, "field", f"β, an ({n},) array [rad/s²]")
    if a.shape != (n,) or b.shape != (n,):
        raise InputError(
            f"{who} returned ϑ of shape {a.shape} and β of shape {b.shape}, expected ({n},) each (nv = {n})",
            "field",
        )
    if not (np.isfinite(a).all() and np.isfinite(b).all()):
        raise NonFiniteError(
            f"{who} is not finite at q = {np.asarray(q).tolist()}, v = {np.asarray(v).tolist()}: "
            f"ϑ = {a.tolist()}, β = {b.tolist()}",
            "field",
        )
    return np.ascontiguousarray(a), np.ascontiguousarray(b)


def finite_point(field: Any, x: Any, name: str = "y") -> None:
    """Raise NonFiniteError naming the field if the point x (a float array) has NaN or infinity in it.

    The built-in fields' bodies call it first, so that a NaN never passes
    through their public ``velocity_and_jacobian`` / ``velocity_and_rate``.
    One dot product (x·x is finite exactly when every entry is, short of
    overflow beyond 1e154, which no arm reaches): well under a µs.
    """
    if type(x) is np.ndarray and x.dtype is _F64:
        a = x if x.ndim == 1 else x.reshape(-1)
        ok = math.isfinite(a.dot(a))
    else:
        a = np.asarray(x, dtype=float).reshape(-1)
        ok = bool(np.isfinite(a).all())
    if not ok:
        raise NonFiniteError(
            f"{type(field).__name__}: {name} must be finite, got {np.asarray(x).tolist()}", name
        )


def not_finite(field: TaskField, y: FloatArray, nu: FloatArray, Dnu: FloatArray) -> NonFiniteError:
    """The error for a task field whose ν or Dν at y is not finite (raised by the mappings)."""
    return NonFiniteError(
        f"{type(field).__name__}.velocity_and_jacobian(y) is not finite at y = {np.asarray(y).tolist()}: "
        f"ν = {np.asarray(nu).tolist()}, Dν = {np.asarray(Dnu).tolist()}",
        "field",
    )


def mapping_options(
    square: bool,
    robot: Robot,
    damping: float | None,
    nullspace: JointField | None,
    sigma_min: float,
    singular_damping: float,
    redundant: str,
    square_detail: str,
) -> tuple[float, JointField | None, float, float]:
    """Checked options of a task-to-joint mapping: (damping, nullspace, sigma_min, singular_damping).

    ``damping`` defaults to 0 (the exact inverse) on a square Jacobian and to
    1e-3 m otherwise, and must be > 0 when the arm is redundant; a ``nullspace``
    joint field needs a redundant arm of the robot's size. ``redundant`` and
    ``square_detail`` say, in the errors, what "redundant" means for the mapping.
    """
    if damping is None:
        damping = 0.0 if square else 1e-3
    damping = positive_scalar(damping, "damping", "m", allow_zero=True)
    if not square and damping == 0.0:
        raise InputError(f"damping must be > 0 for a redundant arm ({redundant})", "damping")
    if nullspace is not None:
        if not isinstance(nullspace, JointField):
            raise InputError(f"nullspace must be a JointField, got {type(nullspace).__name__}", "nullspace")
        same_dims("nullspace", "field has", (nullspace.nq, nullspace.nv), (robot.nq, robot.nv), "the robot")
        if square:
            raise InputError(
                f"nullspace needs a redundant arm ({square_detail}); this one is square", "nullspace"
            )
    return (
        damping,
        nullspace,
        positive_scalar(sigma_min, "sigma_min"),
        positive_scalar(singular_damping, "singular_damping", "m"),
    )


def check_dim(field: TaskField, robot: Robot) -> None:
    """Raise InputError unless the field's dimension equals the robot's task dimension."""
    check_robot(robot)
    if field.dim != robot.task_dim:
        raise InputError(
            f"field has dimension {field.dim}, but the robot's task {robot.task_axes!r} has "
            f"dimension {robot.task_dim}",
            "field",
        )


def regular_inverse(A: FloatArray, sigma_min: float) -> FloatArray | None:
    """A⁻¹ of a square mapping, or None when 1/‖A⁻¹‖_F < ``sigma_min`` (≤ σ_min(A) ≤ √m × it).

    The body is :func:`vfc_pin._compiled.regular_inverse_into` (compiled).
    """
    out = np.empty(A.shape)
    return out if regular_inverse_into(A, sigma_min, out) else None


@law
def square_level_into(
    A: FloatArray,
    Ad: FloatArray,
    b: FloatArray,
    bd: FloatArray,
    sigma_min: float,
    theta: FloatArray,
    beta: FloatArray,
) -> bool:
    """θ = A⁻¹b and θ̇ = A⁻¹(ḃ − Ȧθ) of a square A, if 1/‖A⁻¹‖_F >= σ_min; False (nothing written) if not.

    The exact level of the square mappings (differentiating Aθ = b), shared
    by :func:`~vfc_pin.fields.task_to_joint.map_task_velocity` and
    :func:`~vfc_pin.fields.pose_to_joint.map_pose_velocity`.
    """
    m = A.shape[0]
    Ainv = np.empty((m, m))
    if not regular_inverse_into(A, sigma_min, Ainv):
        return False
    matvec(Ainv, b, theta)
    r = np.empty(m)
    matvec(Ad, theta, r)
    for i in range(m):
        r[i] = bd[i] - r[i]
    matvec(Ainv, r, beta)
    return True


@law
def damped_level_into(
    A: FloatArray,
    Ad: FloatArray,
    r: FloatArray,
    rd: FloatArray,
    th0: FloatArray,
    thd0: FloatArray,
    lam: float,
    theta: FloatArray,
    thetad: FloatArray,
) -> None:
    """θ = θ0 + A⁺ r with A⁺ = Aᵀ(AAᵀ + λ²I)⁻¹, and θ̇ from (Ȧ, ṙ, θ̇0): one damped least-squares level.

    The one body of every damped level (:class:`~vfc_pin.fields.TaskToJointField`,
    :class:`~vfc_pin.fields.PoseToJointField`). With G = (AAᵀ + λ²I)⁻¹ and
    u = G r: u̇ = G(ṙ − (ȦAᵀ + AȦᵀ)u), so θ̇ = θ̇0 + Ȧᵀu + Aᵀu̇, all as
    matrix-vector products. λ > 0, so AAᵀ + λ²I is positive definite.
    Writes (θ, θ̇) into ``theta`` and ``thetad``, (n,) each.
    """
    m, n = A.shape
    AAt = np.empty((m, m))
    for i in range(m):
        for j in range(m):
            s = 0.0
            for k in range(n):
                s += A[i, k] * A[j, k]
            AAt[i, j] = s
        AAt[i, i] += lam * lam
    G = np.empty((m, m))
    inverse(AAt, G)  # positive definite (λ > 0)
    u = np.empty(m)
    matvec(G, r, u)
    uA = np.empty(n)
    tmatvec(A, u, uA)  # Aᵀu
    uAd = np.empty(n)
    tmatvec(Ad, u, uAd)  # Ȧᵀu
    x1 = np.empty(m)
    matvec(Ad, uA, x1)
    x2 = np.empty(m)
    matvec(A, uAd, x2)
    for i in range(m):
        x1[i] = rd[i] - x1[i] - x2[i]
    g = np.empty(m)
    matvec(G, x1, g)  # u̇
    tail = np.empty(n)
    tmatvec(A, g, tail)
    for i in range(n):
        theta[i] = th0[i] + uA[i]
        thetad[i] = thd0[i] + uAd[i] + tail[i]


def damped_level(
    A: FloatArray,
    Ad: FloatArray,
    r: FloatArray,
    rd: FloatArray,
    th0: FloatArray | None,
    thd0: FloatArray | None,
    lam: float,
) -> tuple[FloatArray, FloatArray]:
    """(θ, θ̇) of :func:`damped_level_into` as new (n,) arrays; θ0 = θ̇0 = 0 when None."""
    n = A.shape[1]
    theta, thetad = np.empty(n), np.empty(n)
    zero = np.zeros(n)
    damped_level_into(
        A,
        Ad,
        r,
        rd,
        zero if th0 is None else th0,
        zero if thd0 is None else thd0,
        lam,
        theta,
        thetad,
    )
    return theta, thetad
