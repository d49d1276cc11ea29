"""Analytic obstacles: :class:`Sphere`, :class:`Box` (rounded) and :class:`Capsule`.

Each shape gives its signed distance φ(x) [m] to a point x (negative inside),
the gradient ∇φ(x) (3,) and the Hessian ∇²φ(x) (3, 3) [1/m], which
:func:`~vfc_pin.fields.avoid` needs for an exact β. The three have one body,
:func:`shape_distance` (compiled), called by the shapes' methods and by the
avoidance field alike.

A shape may move: ``motion(t) -> (d(t), ḋ(t))`` gives a displacement d [m] of
the whole shape from where it was given, and its velocity [m/s] (and, as a
third entry, its acceleration d̈ [m/s²], for an exact β while it accelerates);
then φ(x, t) = φ₀(x − d(t)) and ∂φ/∂t = −∇φ·ḋ.

Smoothness, where the avoidance field works (outside the shape):

- :class:`Sphere`: φ = ‖x − c‖ − R, C^∞ away from the centre; the true distance.
- :class:`Capsule`: the distance to the segment a–b minus R, the true distance;
  C¹, its Hessian jumps on the two planes through a and b normal to the axis.
- :class:`Box`: a box with rounded edges and corners whose distance is C²
  outside its core (the exact Euclidean distance to a box is only C¹: its
  Hessian jumps between the face, edge and corner regions). The core is the box
  shrunk by the rounding r; φ(x) = ‖(|u| − b_core)₊‖₃ − r with u = Rᵀ(x − c),
  the L³ norm of the outward excess. The shape {φ ≤ 0} has the given half
  extents along its axes, and contains the Euclidean rounded box of the same
  core and r. φ is 1-Lipschitz, so it is a lower bound of the Euclidean
  distance to the shape (equal along the faces' normals, within a factor
  3^(1/6) ≈ 1.2 off a corner): a clearance measured with it is conservative.
  Inside the core φ = max_i(|u_i| − b_i) − r (continuous only).
"""

from __future__ import annotations

from abc import ABC
from collections.abc import Callable
from typing import Any

import numpy as np

from .._checks import FloatArray, describe, matrix, positive_scalar, real, vector
from .._compiled import inline_law
from ..exceptions import InputError

#: shape codes of :func:`shape_distance`
SPHERE, CAPSULE, BOX = 0, 1, 2
#: length of a shape's parameter vector
NPARAM = 16

Motion = Callable[[float], Any]


@inline_law
def _about_point(x: FloatArray, c0: float, c1: float, c2: float, grad: FloatArray, hess: FloatArray) -> float:
    """ρ = ‖x − c‖, ∇ρ = n, ∇²ρ = (I − nnᵀ)/ρ (n = e_z, ∇²ρ = 0 at ρ = 0); no allocation (per sample)."""
    d0, d1, d2 = x[0] - c0, x[1] - c1, x[2] - c2
    rho = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    if rho < 1e-12:
        grad[0], grad[1], grad[2] = 0.0, 0.0, 1.0
        for i in range(3):
            for j in range(3):
                hess[i, j] = 0.0
        return rho
    grad[0], grad[1], grad[2] = d0 / rho, d1 / rho, d2 / rho
    for i in range(3):
        for j in range(3):
            hess[i, j] = ((1.0 if i == j else 0.0) - grad[i] * grad[j]) / rho
    return rho


@inline_law
def _box_axis(u: float, b: float) -> tuple[float, float]:
    """(sign of u, outward excess (|u| − b)₊) along one box axis."""
    sg = 1.0 if u >= 0.0 else -1.0
    ex = abs(u) - b
    return sg, ex


@inline_law
def shape_distance(kind: int, P: FloatArray, x: FloatArray, grad: FloatArray, hess: FloatArray) -> float:
    """φ(x) [m] of shape ``kind`` with parameters P (:data:`NPARAM`,); writes ∇φ (3,) and ∇²φ (3, 3).

    The one body of the shapes' distances (module docstring). Parameters:
    sphere P = (c, R); capsule P = (a, b, R); box P = (c, b_core, r, R row-major).
    Scalars only (no array is allocated: the field calls it per sample and pair).
    """
    if kind == 0:
        return _about_point(x, P[0], P[1], P[2], grad, hess) - P[3]
    if kind == 1:
        e0, e1, e2 = P[3] - P[0], P[4] - P[1], P[5] - P[2]
        L2 = e0 * e0 + e1 * e1 + e2 * e2
        s = 0.0
        if L2 > 0.0:
            s = ((x[0] - P[0]) * e0 + (x[1] - P[1]) * e1 + (x[2] - P[2]) * e2) / L2
        if s <= 0.0:
            return _about_point(x, P[0], P[1], P[2], grad, hess) - P[6]
        if s >= 1.0:
            return _about_point(x, P[3], P[4], P[5], grad, hess) - P[6]
        rho = _about_point(x, P[0] + s * e0, P[1] + s * e1, P[2] + s * e2, grad, hess)
        if rho >= 1e-12:  # on the cylinder: no curvature along the axis
            inv = 1.0 / (L2 * rho)
            hess[0, 0] -= e0 * e0 * inv
            hess[0, 1] -= e0 * e1 * inv
            hess[0, 2] -= e0 * e2 * inv
            hess[1, 0] -= e1 * e0 * inv
            hess[1, 1] -= e1 * e1 * inv
            hess[1, 2] -= e1 * e2 * inv
            hess[2, 0] -= e2 * e0 * inv
            hess[2, 1] -= e2 * e1 * inv
            hess[2, 2] -= e2 * e2 * inv
        return rho - P[6]
    # box: u = Rᵀ(x − c) in the box's axes (column i of R is P[7 + i], P[10 + i], P[13 + i])
    y0, y1, y2 = x[0] - P[0], x[1] - P[1], x[2] - P[2]
    s0, x0 = _box_axis(P[7] * y0 + P[10] * y1 + P[13] * y2, P[3])
    s1, x1 = _box_axis(P[8] * y0 + P[11] * y1 + P[14] * y2, P[4])
    s2, x2 = _box_axis(P[9] * y0 + P[12] * y1 + P[15] * y2, P[5])
    w0, w1, w2 = max(x0, 0.0), max(x1, 0.0), max(x2, 0.0)
    S3 = w0 * w0 * w0 + w1 * w1 * w1 + w2 * w2 * w2
    if S3 <= 0.0:  # inside the core: the largest excess (a lower bound, continuous only)
        g0 = g1 = g2 = 0.0
        if x0 >= x1 and x0 >= x2:
            phi, g0 = x0, s0
        elif x1 >= x2:
            phi, g1 = x1, s1
        else:
            phi, g2 = x2, s2
        for i in range(3):
            grad[i] = P[7 + 3 * i] * g0 + P[8 + 3 * i] * g1 + P[9 + 3 * i] * g2
            for j in range(3):
                hess[i, j] = 0.0
        return phi - P[6]
    d = S3 ** (1.0 / 3.0)
    d2 = d * d
    g0, g1, g2 = s0 * w0 * w0 / d2, s1 * w1 * w1 / d2, s2 * w2 * w2 / d2  # ∂d/∂u_i
    for i in range(3):
        grad[i] = P[7 + 3 * i] * g0 + P[8 + 3 * i] * g1 + P[9 + 3 * i] * g2
    # ∂²d/∂u_i∂u_j = 2 w_i δ_ij / d² − 2 g_i g_j / d (s_i² = 1); in world axes R (·) Rᵀ
    k0, k1, k2 = 2.0 * w0 / d2, 2.0 * w1 / d2, 2.0 * w2 / d2
    for i in range(3):
        for j in range(3):
            hess[i, j] = (
                P[7 + 3 * i] * k0 * P[7 + 3 * j]
                + P[8 + 3 * i] * k1 * P[8 + 3 * j]
                + P[9 + 3 * i] * k2 * P[9 + 3 * j]
                - 2.0 * grad[i] * grad[j] / d
            )
    return d - P[6]


def lower_bound(kind: int, P: FloatArray) -> FloatArray:
    """(c_b (3), r_b, s, r₀) with φ(x) ≥ s (‖x − c_b‖ − r_b) − r₀ everywhere: to skip far pairs cheaply.

    Sphere and capsule: their bounding sphere (s = 1, r₀ = 0). Box: ‖·‖₃ ≥ 3^(−1/6) ‖·‖₂, and the
    Euclidean distance to the core is at least ‖x − c‖ − ‖b_core‖, so s = 3^(−1/6), r_b = ‖b_core‖, r₀ = r.
    """
    if kind == SPHERE:
        return np.array([P[0], P[1], P[2], P[3], 1.0, 0.0])
    if kind == CAPSULE:
        mid = 0.5 * (P[0:3] + P[3:6])
        return np.array([*mid, 0.5 * float(np.linalg.norm(P[3:6] - P[0:3])) + P[6], 1.0, 0.0])
    return np.array([P[0], P[1], P[2], float(np.linalg.norm(P[3:6])), 3.0 ** (-1.0 / 6.0), P[6]])


def _point(x: Any, name: str) -> FloatArray:
    return vector(x, 3, name, "(3,) point in the world frame [m]")


class Obstacle(ABC):
    """An analytic obstacle: signed distance φ(x, t) [m], its gradient and Hessian in x.

    Attributes:
        kind: the shape code of :func:`shape_distance`.
        motion: None (fixed), or ``motion(t) -> (d, ḋ)`` or ``(d, ḋ, d̈)``: a
            displacement [m] of the whole shape, its velocity [m/s] and optionally
            its acceleration [m/s²], each (3,). The barrier condition counts the
            obstacle's own speed; β is exact when d̈ is given (or is zero).
    """

    kind: int
    motion: Motion | None = None
    _P: FloatArray

    def _set_motion(self, motion: Any) -> None:
        if motion is not None and not callable(motion):
            raise InputError(
                f"motion must be None or a callable t -> (d (3,) [m], ḋ (3,) [m/s][, d̈ (3,) [m/s²]]), "
                f"got {describe(motion)}",
                "motion",
            )
        self.motion = motion

    @property
    def moving(self) -> bool:
        """Whether the shape moves (``motion`` is given)."""
        return self.motion is not None

    def displacement(self, t: float = 0.0) -> tuple[FloatArray, FloatArray]:
        """(d(t) [m], ḋ(t) [m/s]) of ``motion``, checked; zeros for a fixed shape."""
        d, dd, _ = self.motion_state(t)
        return d, dd

    def motion_state(self, t: float = 0.0) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(d(t) [m], ḋ(t) [m/s], d̈(t) [m/s²]) of ``motion``, checked; d̈ = 0 if it returns only (d, ḋ)."""
        if self.motion is None:
            return np.zeros(3), np.zeros(3), np.zeros(3)
        t = real(t, "t", "s")
        out = self.motion(t)
        try:
            parts = tuple(out)
        except TypeError:
            parts = ()
        if len(parts) not in (2, 3):
            raise InputError(
                "motion(t) must return (d (3,) [m], ḋ (3,) [m/s]) or (d, ḋ, d̈ (3,) [m/s²]), "
                f"got {describe(out)}",
                "motion",
            )
        d, dd = _point(parts[0], "motion(t)[0]"), _point(parts[1], "motion(t)[1]")
        ddd = _point(parts[2], "motion(t)[2]") if len(parts) == 3 else np.zeros(3)
        return d, dd, ddd

    #: the slices of the parameter vector that hold points, moved with the shape
    _points: tuple[slice, ...] = (slice(0, 3),)

    def _moved(self, d: FloatArray) -> FloatArray:
        """The parameter vector of the shape displaced by d [m] (its points in :attr:`_points`)."""
        P = self._P.copy()
        for sl in self._points:
            P[sl] += d
        return P

    def parameters(self, t: float = 0.0) -> FloatArray:
        """The parameter vector (:data:`NPARAM`,) of :func:`shape_distance` at time t [s]."""
        if self.motion is None:
            return self._P
        return self._moved(self.displacement(t)[0])

    def distance_and_derivatives(self, x: Any, t: float = 0.0) -> tuple[float, FloatArray, FloatArray]:
        """(φ(x, t) [m], ∇φ (3,), ∇²φ (3, 3) [1/m]) at a world point x [m] and time t [s]."""
        x = _point(x, "x")
        grad, hess = np.empty(3), np.empty((3, 3))
        phi = shape_distance(self.kind, self.parameters(t), x, grad, hess)
        return float(phi), grad, hess

    def distance(self, x: Any, t: float = 0.0) -> float:
        """Signed distance φ(x, t) [m]: > 0 outside, < 0 inside."""
        return self.distance_and_derivatives(x, t)[0]

    def gradient(self, x: Any, t: float = 0.0) -> FloatArray:
        """∇φ(x, t), (3,) (unit length for the sphere and capsule, ≤ 1 for the box)."""
        return self.distance_and_derivatives(x, t)[1]

    def hessian(self, x: Any, t: float = 0.0) -> FloatArray:
        """∇²φ(x, t), (3, 3) [1/m], symmetric."""
        return self.distance_and_derivatives(x, t)[2]

    def time_derivative(self, x: Any, t: float = 0.0) -> float:
        """∂φ/∂t (x, t) = −∇φ·ḋ [m/s] (zero for a fixed shape)."""
        return float(-self.gradient(x, t) @ self.displacement(t)[1])


def _finite_radius(radius: Any, name: str = "radius") -> float:
    return positive_scalar(radius, name, "m")


class Sphere(Obstacle):
    """A sphere of centre c [m] and radius R [m] > 0: φ = ‖x − c‖ − R.

    In a planar task (the paper's arm in the x–z plane) a sphere centred in
    the plane is a disc there.
    """

    kind = SPHERE

    def __init__(self, center: Any, radius: float, motion: Motion | None = None) -> None:
        """Check the centre (3,) [m] and the radius > 0 [m]; ``motion`` as in :class:`Obstacle`."""
        self.center = _point(center, "center")
        self.radius = _finite_radius(radius)
        self._set_motion(motion)
        P = np.zeros(NPARAM)
        P[0:3], P[3] = self.center, self.radius
        self._P = P

    def __repr__(self) -> str:
        """Centre and radius."""
        return f"Sphere(center={self.center.tolist()}, radius={self.radius:g})"


class Capsule(Obstacle):
    """The points within R [m] > 0 of the segment a–b [m]: φ = dist(x, [a, b]) − R (a = b: a sphere)."""

    kind = CAPSULE
    _points = (slice(0, 3), slice(3, 6))  # a and b

    def __init__(self, a: Any, b: Any, radius: float, motion: Motion | None = None) -> None:
        """Check the end points (3,) [m] and the radius > 0 [m]; ``motion`` as in :class:`Obstacle`."""
        self.a, self.b = _point(a, "a"), _point(b, "b")
        self.radius = _finite_radius(radius)
        self._set_motion(motion)
        P = np.zeros(NPARAM)
        P[0:3], P[3:6], P[6] = self.a, self.b, self.radius
        self._P = P

    def __repr__(self) -> str:
        """End points and radius."""
        return f"Capsule(a={self.a.tolist()}, b={self.b.tolist()}, radius={self.radius:g})"


class Box(Obstacle):
    """A box of centre c [m], half extents h [m] (each > 0) along the columns of ``rotation``, rounded.

    The edges and corners are rounded by ``rounding`` r [m] (0 ≤ r ≤ min h;
    default 10 % of the smallest half extent) with an L³ norm, so that φ is C²
    outside the core (module docstring).
    """

    kind = BOX

    def __init__(
        self,
        center: Any,
        half_extents: Any,
        rotation: Any = None,
        rounding: float | None = None,
        motion: Motion | None = None,
    ) -> None:
        """Check centre (3,) [m], half extents (3,) > 0 [m], a rotation matrix (3, 3) and the rounding [m]."""
        self.center = _point(center, "center")
        h = vector(half_extents, 3, "half_extents", "(3,) half extents [m]")
        if np.any(h <= 0.0):
            raise InputError(f"half_extents must all be > 0 [m], got {h.tolist()}", "half_extents")
        self.half_extents = h
        R = np.eye(3) if rotation is None else matrix(rotation, (3, 3), "rotation", "a rotation matrix")
        if not (np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0.0):
            raise InputError(
                f"rotation must be a rotation matrix (RᵀR = I, det R = +1), got {np.round(R, 6).tolist()}",
                "rotation",
            )
        self.rotation = R
        r = 0.1 * float(h.min()) if rounding is None else real(rounding, "rounding", "m")
        if not 0.0 <= r <= float(h.min()):
            raise InputError(
                f"rounding must be in [0, {float(h.min()):g}] m (the smallest half extent), got {rounding!r}",
                "rounding",
            )
        self.rounding = r
        self._set_motion(motion)
        P = np.zeros(NPARAM)
        P[0:3], P[3:6], P[6], P[7:16] = self.center, h - r, r, R.reshape(-1)
        self._P = P

    def __repr__(self) -> str:
        """Centre, half extents and rounding."""
        return (
            f"Box(center={self.center.tolist()}, half_extents={self.half_extents.tolist()}, "
            f"rounding={self.rounding:g})"
        )


def check_obstacles(obstacles: Any) -> tuple[Obstacle, ...]:
    """One obstacle or a sequence of them, as a tuple; InputError naming ``obstacles`` otherwise."""
    if isinstance(obstacles, Obstacle):
        return (obstacles,)
    if isinstance(obstacles, (str, bytes)) or not hasattr(obstacles, "__iter__"):
        raise InputError(
            f"obstacles must be a Sphere, Box, Capsule or a sequence of them, got {describe(obstacles)}",
            "obstacles",
        )
    out = tuple(obstacles)
    for i, o in enumerate(out):
        if not isinstance(o, Obstacle):
            raise InputError(
                f"obstacles[{i}] must be a Sphere, Box or Capsule (vfc_pin.fields), got {describe(o)}",
                "obstacles",
            )
    return out


__all__ = ["Box", "Capsule", "Obstacle", "Sphere", "check_obstacles", "shape_distance"]
