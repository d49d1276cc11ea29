"""Orientation fields: a desired angular velocity ω_d of the tool frame, as an attractor with a bounded rate.

An :class:`OrientationField` is the rotational half of a
:class:`~vfc_pin.fields.PoseField`. It gives, at the tool's rotation R (world
from tool) and tip position y, the desired angular velocity ω_d [rad/s] in
world axes, the axes of Pinocchio's ``LOCAL_WORLD_ALIGNED`` frame Jacobian,
whose angular rows give ω = J_ω q̇ with Ṙ = [ω]× R. With it comes its
derivative along the frame's motion, ω̇_d = Dω_d (ẏ, ω) (a (3, 6) matrix), so
that the joint mapping's rate β is exact.

Two fields are built in:

- :class:`FixedOrientation` holds a rotation R_d (3 constraints), with
  Pinocchio's ``log3`` and ``Jlog3``;
- :class:`ToolAxis` holds a tool axis a (in the tool frame) along a world
  direction d, constant or a function of y (e.g. a surface normal); rotation
  about the axis is left free (2 constraints).

Both use the same smooth, bounded rate law: for an error vector e (a rotation
vector, |e| = angle for small angles), ω = −g(|e|) e with
g(r) = ω_max tanh(k r / ω_max) / r, so ω ≈ −k e near the goal and |ω| < ω_max.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from .._checks import FloatArray, matrix, positive_scalar, vector
from .._compiled import law
from ..exceptions import InputError
from .implicit_curve_2d import _H_GRAD, _H_HESS_FROM_F, _H_HESS_FROM_GRAD, _array

#: largest deviation of RᵀR from I (and of det R from 1) accepted as a rotation
ROTATION_TOL = 1e-6


def rotation_matrix(R: Any, name: str) -> FloatArray:
    """R as a checked (3, 3) rotation matrix (RᵀR = I, det R = +1 within 1e-6), re-orthonormalised."""
    R = matrix(R, (3, 3), name, "a rotation matrix")
    err = float(np.max(np.abs(R.T @ R - np.eye(3))))
    det = float(np.linalg.det(R))
    if err > ROTATION_TOL or abs(det - 1.0) > ROTATION_TOL:
        raise InputError(
            f"{name} must be a rotation matrix (RᵀR = I, det R = +1), got max|RᵀR − I| = {err:.3g}, "
            f"det R = {det:.6g}",
            name,
        )
    U, _, Vt = np.linalg.svd(R)
    return np.asarray(U @ Vt, dtype=float)


def unit_vector(x: Any, name: str) -> FloatArray:
    """x / |x| for a finite non-zero (3,) vector; InputError naming ``name`` otherwise."""
    a = vector(x, 3, name, "(3,) direction")
    n = float(np.linalg.norm(a))
    if n < 1e-12:
        raise InputError(f"{name} must be a non-zero vector, got {a.tolist()}", name)
    return np.asarray(a / n, dtype=float)


@law
def rate_gain(r: float, gain: float, max_rate: float) -> tuple[float, float]:
    """(g(r), g'(r)/r) of the bounded rate law g(r) = ω_max tanh(k r / ω_max) / r [1/s], r >= 0 [rad].

    g(0) = k and |g(r) r| < ω_max; g'(r)/r is finite at r = 0 (series below
    x = k r / ω_max = 1e-2, error < 1e-12 relative). ω_max = inf gives g = k.
    """
    if math.isinf(max_rate):
        return gain, 0.0
    c = gain / max_rate
    x = c * r
    if x < 1e-2:
        x2 = x * x
        return gain * (1.0 - x2 / 3.0 + 2.0 * x2 * x2 / 15.0), gain * c * c * (
            -2.0 / 3.0 + 8.0 * x2 / 15.0 - 34.0 * x2 * x2 / 105.0
        )
    t = math.tanh(x)
    sech2 = 1.0 - t * t
    return gain * t / x, gain * c * c * (x * sech2 - t) / (x * x * x)


@law
def _skew_into(a: FloatArray, out: FloatArray) -> None:
    """[a]×, the matrix of a × (·), into ``out`` (3, 3)."""
    out[0, 0], out[0, 1], out[0, 2] = 0.0, -a[2], a[1]
    out[1, 0], out[1, 1], out[1, 2] = a[2], 0.0, -a[0]
    out[2, 0], out[2, 1], out[2, 2] = -a[1], a[0], 0.0


@law
def _cross_into(a: FloatArray, b: FloatArray, out: FloatArray) -> None:
    """a × b for (3,) arrays, into ``out``."""
    x = a[1] * b[2] - a[2] * b[1]
    y = a[2] * b[0] - a[0] * b[2]
    z = a[0] * b[1] - a[1] * b[0]
    out[0], out[1], out[2] = x, y, z


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """a × b for (3,) arrays (numpy's cross costs ~10 times more on 3-vectors)."""
    out = np.empty(3)
    _cross_into(a, b, out)
    return out


@law
def fixed_orientation(
    e: FloatArray,
    Jlog: FloatArray,
    E: FloatArray,
    gain: float,
    max_rate: float,
    omega: FloatArray,
    D: FloatArray,
) -> None:
    """ω_d = −g e and Dω_d = [0, −(g I + (g'/|e|) e eᵀ) Jlog3(E) Eᵀ] (3, 6) of :class:`FixedOrientation`.

    e = log3(E) [rad] and Jlog = Jlog3(E) from Pinocchio, E = R R_dᵀ; g by
    :func:`rate_gain`. Into ``omega`` [rad/s] and ``D``. The field's one
    (compiled) body.
    """
    g, gpr = rate_gain(np.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]), gain, max_rate)
    X = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            t = 0.0
            for k in range(3):
                t += ((g if i == k else 0.0) + gpr * e[i] * e[k]) * Jlog[k, j]
            X[i, j] = t
    for i in range(3):
        omega[i] = -g * e[i]
        for j in range(3):
            t = 0.0
            for k in range(3):
                t += X[i, k] * E[j, k]  # (X Eᵀ)_ij
            D[i, j] = 0.0
            D[i, 3 + j] = -t


@law
def tool_axis(
    z: FloatArray,
    n: FloatArray,
    moving: bool,
    Dn: FloatArray,
    nu: FloatArray,
    Dnu: FloatArray,
    T: FloatArray,
    feedforward: bool,
    gain: float,
    max_rate: float,
    omega: FloatArray,
    D: FloatArray,
) -> None:
    """(ω_d, Dω_d (3, 6)) of :class:`ToolAxis` at the tool axis z = R a and direction n, into omega, D.

    ``moving`` False: n = d, a fixed unit direction (Dn, nu, Dnu, T unread).
    Else n = n(y) with Dn (3, 3), T = Σ_k ν_k ∂Dn/∂y_k, and the position
    field's ν, Dν for the feed-forward. With w = z × d, M = g I + (g'/|w|) w wᵀ:
    ω_d = g w (+ ω_ff = n × (Dn ν) / |n|²), Dω = M [[z]× Dd, [d]×[z]×],
    Dd = (I − d dᵀ) Dn / |n|, and the feed-forward's
    ((−[m]× Dn + [n]× (T + Dn Dν)) − 2 ω_ff nᵀDn) / |n|² on ẏ (m = Dn ν).
    The field's one (compiled) body.
    """
    d, rho2 = np.empty(3), 1.0
    if moving:
        rho2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2]
        rho = np.sqrt(rho2)
        for i in range(3):
            d[i] = n[i] / rho
    else:
        rho = 1.0
        for i in range(3):
            d[i] = n[i]
    w = np.empty(3)
    _cross_into(z, d, w)
    g, gpr = rate_gain(np.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]), gain, max_rate)
    M = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            M[i, j] = (g if i == j else 0.0) + gpr * w[i] * w[j]
    zx, dx = np.empty((3, 3)), np.empty((3, 3))
    _skew_into(z, zx)
    _skew_into(d, dx)
    DZ = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            t = 0.0
            for k in range(3):
                t += dx[i, k] * zx[k, j]
            DZ[i, j] = t
    for i in range(3):
        omega[i] = g * w[i]
        for j in range(3):
            t = 0.0
            for k in range(3):
                t += M[i, k] * DZ[k, j]
            D[i, 3 + j] = t
            D[i, j] = 0.0
    if not moving:
        return
    # Dd = (Dn − d (dᵀ Dn)) / |n|, then D[:, :3] = M [z]× Dd
    dDn = np.empty(3)
    for j in range(3):
        dDn[j] = d[0] * Dn[0, j] + d[1] * Dn[1, j] + d[2] * Dn[2, j]
    Dd = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            Dd[i, j] = (Dn[i, j] - d[i] * dDn[j]) / rho
    ZD = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            t = 0.0
            for k in range(3):
                t += zx[i, k] * Dd[k, j]
            ZD[i, j] = t
    for i in range(3):
        for j in range(3):
            t = 0.0
            for k in range(3):
                t += M[i, k] * ZD[k, j]
            D[i, j] = t
    if not feedforward:
        return
    m, wff, nDn = np.empty(3), np.empty(3), np.empty(3)
    for i in range(3):
        m[i] = Dn[i, 0] * nu[0] + Dn[i, 1] * nu[1] + Dn[i, 2] * nu[2]
    _cross_into(n, m, wff)
    for i in range(3):
        wff[i] /= rho2
    for j in range(3):
        nDn[j] = n[0] * Dn[0, j] + n[1] * Dn[1, j] + n[2] * Dn[2, j]
    mx, nx = np.empty((3, 3)), np.empty((3, 3))
    _skew_into(m, mx)
    _skew_into(n, nx)
    U = np.empty((3, 3))  # T + Dn Dν
    for i in range(3):
        for j in range(3):
            t = T[i, j]
            for k in range(3):
                t += Dn[i, k] * Dnu[k, j]
            U[i, j] = t
    for i in range(3):
        for j in range(3):
            t = 0.0
            for k in range(3):
                t += -mx[i, k] * Dn[k, j] + nx[i, k] * U[k, j]
            D[i, j] += (t - 2.0 * wff[i] * nDn[j]) / rho2
        omega[i] += wff[i]


@law
def tool_axis_directions(z: FloatArray, S: FloatArray) -> None:
    """B (2, 3): orthonormal rows normal to the unit z (from the axis e_k where |z_k| is least), into S."""
    k = 0
    for i in range(1, 3):
        if abs(z[i]) < abs(z[k]):
            k = i
    e = np.zeros(3)
    e[k] = 1.0
    b1, b2 = np.empty(3), np.empty(3)
    _cross_into(z, e, b1)
    nb = np.sqrt(b1[0] * b1[0] + b1[1] * b1[1] + b1[2] * b1[2])
    for i in range(3):
        b1[i] /= nb
    _cross_into(z, b1, b2)
    for j in range(3):
        S[0, j], S[1, j] = b1[j], b2[j]


@law
def tool_axis_directions_rate(z: FloatArray, omega: FloatArray, S: FloatArray, Sd: FloatArray) -> None:
    """Ḃ = −(B ż) zᵀ, ż = ω × z [1/s] of the rows S = B (k, 3), into Sd."""
    zd = np.empty(3)
    _cross_into(omega, z, zd)
    for r in range(S.shape[0]):
        t = S[r, 0] * zd[0] + S[r, 1] * zd[1] + S[r, 2] * zd[2]
        for j in range(3):
            Sd[r, j] = -t * z[j]


class OrientationField(ABC):
    """A desired angular velocity ω_d(R, y) of the tool frame [rad/s], in world axes.

    The extension point of orientation tasks: a subclass implements
    :meth:`angular_velocity_and_jacobian` (the field's one body), and, if it
    constrains fewer than 3 directions, :meth:`directions` and
    :meth:`directions_rate`; :meth:`error` and :meth:`axes` give the metric
    and the viewer's overlay.

    Attributes:
        constraints: number of constrained angular directions (3 or 2).
        gain: k [1/s], the rate law's slope at the goal.
        max_rate: ω_max [rad/s], its bound (inf: none).
    """

    constraints: int = 3
    gain: float
    max_rate: float

    @abstractmethod
    def angular_velocity_and_jacobian(
        self, R: FloatArray, y: FloatArray, nu: FloatArray, Dnu: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """(ω_d (3,) [rad/s], Dω_d (3, 6)) at the tool's rotation R and tip position y [m].

        Dω_d maps the frame's velocity (ẏ [m/s], ω [rad/s]) (world axes, the
        ``LOCAL_WORLD_ALIGNED`` twist) to ω̇_d. ``nu`` (3,) [m/s] and ``Dnu``
        (3, 3) [1/s] are the position field's ν(y) and Dν(y), for fields that
        follow the motion the position field asks for (feed-forward). Inputs
        unchecked (the controller calls it once per sample).
        """

    def directions(self, R: FloatArray) -> FloatArray:
        """S (constraints, 3): orthonormal rows of the angular-velocity directions held; default I."""
        return np.eye(3)

    def directions_rate(self, R: FloatArray, S: FloatArray, omega: FloatArray) -> FloatArray:
        """Ṡ of :meth:`directions` when the frame turns at ω [rad/s] (world); default 0."""
        return np.zeros((3, 3))

    @abstractmethod
    def error(self, R: FloatArray, y: FloatArray) -> float:
        """The orientation error [rad] at (R, y): 0 on the goal."""

    @abstractmethod
    def axes(self, R: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(the tool axis now, the desired direction), unit (3,) world vectors, for the viewer."""

    def check(self, R: Any, y: Any) -> tuple[FloatArray, FloatArray]:
        """(R, y) as a checked rotation matrix and a (3,) position [m]."""
        return rotation_matrix(R, "R"), vector(y, 3, "y", "(3,) tip position")

    def angular_velocity(self, R: Any, y: Any) -> FloatArray:
        """ω_d(R, y) [rad/s], checked (no position field: ν = 0)."""
        R, y = self.check(R, y)
        return np.array(self.angular_velocity_and_jacobian(R, y, np.zeros(3), np.zeros((3, 3)))[0])


class FixedOrientation(OrientationField):
    """Hold the tool's rotation at R_d: ω_d = −g(|e|) e, e = log3(R R_dᵀ) (3 constraints).

    e is the rotation vector of R R_dᵀ in world axes (Pinocchio's ``log3``);
    along the frame's motion ė = Jlog3(E) Eᵀ ω with E = R R_dᵀ (``Jlog3``
    maps the tangent at E to the tangent at I in E's local axes, hence Eᵀ
    for a world ω). Since J_l(e)⁻¹ e = e, the field alone gives ė = −g e:
    the error decays along the geodesic, at rate k near the goal and at
    most ω_max far from it. Defined for angles below π (``log3`` picks an
    axis at π).

    Args:
        R_d: the rotation to hold (world from tool), (3, 3).
        gain: k [1/s] > 0.
        max_rate: ω_max [rad/s] > 0, or None for no bound.

    Example:
        Hold the tool pointing down (its z axis along −z of the world)::

            R_d = np.diag([1.0, -1.0, -1.0])
            pose = vfc.fields.PoseField(circle, orientation=vfc.fields.FixedOrientation(R_d, gain=4.0))
    """

    constraints = 3

    def __init__(self, R_d: Any, gain: float = 5.0, max_rate: float | None = 1.0) -> None:
        """Check R_d and the rate law."""
        self.R_d = rotation_matrix(R_d, "R_d")
        self.gain = positive_scalar(gain, "gain", "1/s")
        self.max_rate = math.inf if max_rate is None else positive_scalar(max_rate, "max_rate", "rad/s")

    def angular_velocity_and_jacobian(
        self, R: FloatArray, y: FloatArray, nu: FloatArray, Dnu: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """(ω_d, Dω_d): ω_d = −g e, ω̇_d = −(g I + (g'/|e|) e eᵀ) Jlog3(E) Eᵀ ω (:func:`fixed_orientation`)."""
        E = R @ self.R_d.T
        omega, D = np.empty(3), np.empty((3, 6))
        fixed_orientation(pin.log3(E), pin.Jlog3(E), E, self.gain, self.max_rate, omega, D)
        return omega, D

    def error(self, R: FloatArray, y: FloatArray) -> float:
        """The angle of R R_dᵀ [rad], in [0, π]."""
        return float(np.linalg.norm(pin.log3(R @ self.R_d.T)))

    def axes(self, R: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(the tool's z axis, R_d's z axis), world."""
        return np.array(R[:, 2]), np.array(self.R_d[:, 2])

    def __repr__(self) -> str:
        """R_d and the rate law."""
        return (
            f"FixedOrientation(R_d={np.round(self.R_d, 6).tolist()}, gain={self.gain:g}, "
            f"max_rate={self.max_rate:g})"
        )


Direction = Callable[[FloatArray], Any]
_Z33 = np.zeros((3, 3))


class ToolAxis(OrientationField):
    """Hold the tool axis a (tool frame) along a world direction d(y); rotation about the axis is free.

    With z = R a and w = z × d (|w| = sin of the angle between them), the
    field is ω_d = g(|w|) w + ω_ff: it turns z towards d about their common
    normal, at rate k near the goal and below ω_max (the cross product, not
    the angle, keeps the law smooth everywhere; z = −d is an unstable rest).
    Only the two components of ω normal to z are held (:meth:`directions`),
    so a 6-joint arm keeps one redundant direction.

    The direction may depend on the tip position, d = n(y) / |n(y)|, e.g. a
    surface normal n = ∇f. Then ω_ff = d × (Dd ν) = n × (Dn ν) / |n|² turns d
    as fast as the tip moves along the position field ν, so that z = d is kept
    along the contour (set ``feedforward=False`` to drop it); ω_max bounds the
    feedback part, ω_ff adds the turn of d itself. Its rate needs
    Dn and the second derivative of n along ν: give ``direction_jacobian``
    (y -> (3, 3), Dn[i, j] = ∂n_i/∂y_j) and ``direction_hessian`` (y -> (3, 3, 3),
    H[i, j, k] = ∂²n_i/∂y_j∂y_k); otherwise they are central differences of your
    function with the steps of :class:`~vfc_pin.fields.ImplicitCurve2D` (for a
    smooth direction, ϑ and β then agree with the exact ones to ~1e-10 relative).

    Args:
        axis: a, the tool axis in the tool (end-effector) frame, (3,), non-zero.
        direction: d, a world direction (3,), or a callable y -> (3,) (any
            non-zero length; it is normalised).
        gain: k [1/s] > 0.
        max_rate: ω_max [rad/s] > 0, or None for no bound.
        direction_jacobian: optional y -> Dn(y), (3, 3).
        direction_hessian: optional y -> the (3, 3, 3) second derivatives of n.
        feedforward: add ω_ff (for a direction that depends on y).

    Example:
        A tool that stays normal to a sphere of centre c while tracing a circle on it::

            axis = vfc.fields.ToolAxis(axis=(0, 0, 1), direction=lambda y: c - y,
                                       direction_jacobian=lambda y: -np.eye(3),
                                       direction_hessian=lambda y: np.zeros((3, 3, 3)))
    """

    constraints = 2

    def __init__(
        self,
        axis: Any = (0.0, 0.0, 1.0),
        direction: Any = (0.0, 0.0, -1.0),
        gain: float = 5.0,
        max_rate: float | None = 1.0,
        direction_jacobian: Direction | None = None,
        direction_hessian: Direction | None = None,
        feedforward: bool = True,
    ) -> None:
        """Check the axis, the direction and the rate law."""
        self.axis = unit_vector(axis, "axis")
        self.gain = positive_scalar(gain, "gain", "1/s")
        self.max_rate = math.inf if max_rate is None else positive_scalar(max_rate, "max_rate", "rad/s")
        for fn, nm in ((direction_jacobian, "direction_jacobian"), (direction_hessian, "direction_hessian")):
            if fn is not None and not callable(fn):
                raise InputError(f"{nm} must be callable or None, got {type(fn).__name__}", nm)
        self.direction: FloatArray | Direction
        if callable(direction):
            self.direction = direction
            self._fixed: FloatArray | None = None
        else:
            self._fixed = unit_vector(direction, "direction")
            self.direction = self._fixed
            if direction_jacobian is not None or direction_hessian is not None:
                raise InputError(
                    "direction_jacobian and direction_hessian need a callable direction", "direction_jacobian"
                )
        self.direction_jacobian = direction_jacobian
        self.direction_hessian = direction_hessian
        self.feedforward = bool(feedforward)

    # ------------------------------------------------------------ the direction n(y) and its derivatives
    def _n(self, y: FloatArray) -> FloatArray:
        """n(y), checked: (3,), finite, non-zero."""
        assert callable(self.direction)
        n = _array(self.direction(y), (3,), "direction")
        if float(n @ n) < 1e-24:
            raise InputError(f"direction returned a zero vector at y = {y.tolist()}", "direction")
        return n

    def _Dn(self, y: FloatArray) -> FloatArray:
        """Dn(y) (3, 3): the user's, or central differences of n."""
        if self.direction_jacobian is not None:
            return _array(self.direction_jacobian(y), (3, 3), "direction_jacobian")
        h = _H_GRAD * max(1.0, float(np.max(np.abs(y))))
        e = np.eye(3) * h
        return np.column_stack([(self._n(y + e[j]) - self._n(y - e[j])) / (2 * h) for j in range(3)])

    def _dDn(self, y: FloatArray, u: FloatArray) -> FloatArray:
        """Σ_j u_j ∂Dn/∂y_j (3, 3): the derivative of Dn along u (the user's Hessian, or differences)."""
        if self.direction_hessian is not None:
            H = _array(self.direction_hessian(y), (3, 3, 3), "direction_hessian")
            return np.asarray(np.einsum("ijk,k->ij", H, u), dtype=float)
        un = float(np.linalg.norm(u))
        if un == 0.0:
            return np.zeros((3, 3))
        scale = max(1.0, float(np.max(np.abs(y))))
        if self.direction_jacobian is not None:
            h = _H_HESS_FROM_GRAD * scale
            s = u * (h / un)
            return (self._Dn(y + s) - self._Dn(y - s)) * (un / (2 * h))
        # Dn itself by differences: the second derivative along u from n at y ± h e_j ± h u
        h = _H_HESS_FROM_F * scale
        s, e = u * (h / un), np.eye(3) * h
        cols = [
            (self._n(y + e[j] + s) - self._n(y + e[j] - s) - self._n(y - e[j] + s) + self._n(y - e[j] - s))
            / (4 * h * h)
            for j in range(3)
        ]
        return np.column_stack(cols) * un

    # ------------------------------------------------------------ the field
    def angular_velocity_and_jacobian(
        self, R: FloatArray, y: FloatArray, nu: FloatArray, Dnu: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """(ω_d, Dω_d) of the class docstring, with z = R a, w = z × d, M = g I + (g'/|w|) w wᵀ.

        Feedback: ẇ = [d]×[z]× ω + [z]× Dd ẏ, so Dω = M [[z]× Dd, [d]×[z]×], with
        Dd = (I − d dᵀ) Dn / |n|. Feed-forward ω_ff = n × m / |n|² (m = Dn ν):
        ω̇_ff = ((−[m]× Dn + [n]× (T + Dn Dν)) − 2 ω_ff nᵀDn) ẏ / |n|², with T the
        derivative of Dn along ν (its second derivatives contracted with ν).
        """
        z = R @ self.axis
        omega, D = np.empty(3), np.empty((3, 6))
        if self._fixed is not None:
            tool_axis(z, self._fixed, False, _Z33, nu, Dnu, _Z33, False, self.gain, self.max_rate, omega, D)
            return omega, D
        n, Dn = self._n(y), self._Dn(y)
        T = self._dDn(y, nu) if self.feedforward else _Z33
        tool_axis(z, n, True, Dn, nu, Dnu, T, self.feedforward, self.gain, self.max_rate, omega, D)
        return omega, D

    def directions(self, R: FloatArray) -> FloatArray:
        """B (2, 3): orthonormal rows normal to the tool axis z = R a (any pair: the mapping is the same)."""
        S = np.empty((2, 3))
        tool_axis_directions(R @ self.axis, S)
        return S

    def directions_rate(self, R: FloatArray, S: FloatArray, omega: FloatArray) -> FloatArray:
        """Ḃ = −(B ż) zᵀ, ż = ω × z: B transported with z (keeps B z = 0 and B Bᵀ = I)."""
        Sd = np.empty_like(S)
        tool_axis_directions_rate(R @ self.axis, omega, S, Sd)
        return Sd

    def desired_direction(self, y: Any) -> FloatArray:
        """d(y), unit (3,), world."""
        if self._fixed is not None:
            return self._fixed.copy()
        y = vector(y, 3, "y", "(3,) tip position")
        n = self._n(y)
        return np.asarray(n / np.linalg.norm(n), dtype=float)

    def error(self, R: FloatArray, y: FloatArray) -> float:
        """The angle between the tool axis R a and d(y) [rad], in [0, π]."""
        z, d = self.axes(R, y)
        return float(math.atan2(float(np.linalg.norm(_cross(z, d))), float(z @ d)))

    def axes(self, R: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(R a, d(y)), world unit vectors."""
        return np.asarray(R @ self.axis, dtype=float), self.desired_direction(y)

    def __repr__(self) -> str:
        """Axis, direction and rate law."""
        d = (
            np.round(self._fixed, 6).tolist()
            if self._fixed is not None
            else getattr(self.direction, "__name__", "callable")
        )
        return (
            f"ToolAxis(axis={np.round(self.axis, 6).tolist()}, direction={d}, gain={self.gain:g}, "
            f"max_rate={self.max_rate:g})"
        )
