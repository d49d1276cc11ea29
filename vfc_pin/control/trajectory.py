"""Timed reference trajectories y_d(t) around a closed curve, for the trajectory trackers.

A velocity field ϑ(q) says where to go from wherever the arm is; a timed
trajectory says where to be *when*. The trackers of
:mod:`vfc_pin.control.tracking` follow one of these around the same contour a
VFC field encodes, at the same nominal speed, so that the two ideas can be
compared on one plant (``vfc-pin compare``).

- :class:`Trajectory`: the base; a subclass implements :meth:`Trajectory.state`
  (y_d, ẏ_d, ÿ_d at t), its one body.
- :class:`CircleTrajectory`: a circle at constant speed, in closed form.
- :class:`CurveTrajectory`: any closed curve through points (a periodic cubic
  spline, re-timed to constant speed along its arc length).
- :func:`trajectory_for`: the trajectory of a task field's contour
  (:class:`~vfc_pin.fields.PaperCircle` exactly, other curves through
  ``curve_points``), starting at the contour point nearest a given position.
- :func:`retimed_reference`: a clock re-timed from the state,
  ṡ = 1/(1 + (|e_y|/e₀)²), and the reference y_d(s(t)) it gives, with its
  exact time derivatives (the trackers' ``retime=e₀`` option).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any

import numpy as np

from .._checks import FloatArray, positive_scalar, vector
from ..exceptions import InputError
from ..fields.base import TaskField


class Trajectory(ABC):
    """A timed reference y_d(t) with its velocity ẏ_d(t) and acceleration ÿ_d(t).

    Subclass and implement :meth:`state`; ``position``, ``velocity`` and
    ``acceleration`` are derived from it.

    Attributes:
        dim: task dimension m.
        period: time of one lap [s] (the curve is closed).
        speed: nominal speed along the curve [m/s].
    """

    dim: int
    period: float
    speed: float

    @abstractmethod
    def state(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(y_d [m], ẏ_d [m/s], ÿ_d [m/s²]) at time t [s], each (dim,): the trajectory's one body."""

    def position(self, t: float) -> FloatArray:
        """y_d(t) [m]."""
        return self.state(float(t))[0]

    def velocity(self, t: float) -> FloatArray:
        """ẏ_d(t) [m/s]."""
        return self.state(float(t))[1]

    def acceleration(self, t: float) -> FloatArray:
        """ÿ_d(t) [m/s²]."""
        return self.state(float(t))[2]

    def positions(self, times: Any) -> FloatArray:
        """y_d at each time of ``times`` [s], (n, dim) [m]."""
        return np.array([self.state(float(t))[0] for t in np.asarray(times, dtype=float).ravel()])


class CircleTrajectory(Trajectory):
    """y_d(t) = y_c + r (cos φ(t), sin φ(t)), φ(t) = φ0 ± (v/r) t: a circle at constant speed v.

    ẏ_d = ±ω r (−sin φ, cos φ) and ÿ_d = −ω² (y_d − y_c), ω = v / r, in
    closed form; counter-clockwise (+) unless ``clockwise``.

    Args:
        center: y_c [m], (2,).
        radius: r [m] > 0.
        speed: v [m/s] > 0 along the circle.
        start_angle: φ0 [rad], the polar angle of y_d(0) about y_c.
        clockwise: direction of travel.
    """

    def __init__(
        self,
        center: Any = (0.318, 0.318),
        radius: float = 0.2,
        speed: float = 0.1,
        start_angle: float = 0.0,
        clockwise: bool = False,
    ) -> None:
        """Check the circle and the speed."""
        self.center = vector(center, 2, "center", "(2,) circle centre [m]")
        self.radius = positive_scalar(radius, "radius", "m")
        self.speed = positive_scalar(speed, "speed", "m/s")
        self.start_angle = float(vector([start_angle], 1, "start_angle", "[rad]")[0])
        self.clockwise = bool(clockwise)
        self.dim = 2
        self.omega = (-1.0 if self.clockwise else 1.0) * self.speed / self.radius  # [rad/s]
        self.period = 2.0 * math.pi * self.radius / self.speed

    def state(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(y_d, ẏ_d, ÿ_d) of the class docstring at t [s]."""
        w, r = self.omega, self.radius
        phi = self.start_angle + w * t
        c, s = math.cos(phi), math.sin(phi)
        rel = np.array([r * c, r * s])
        return self.center + rel, np.array([-w * r * s, w * r * c]), -(w * w) * rel

    def __repr__(self) -> str:
        """Every parameter."""
        return (
            f"CircleTrajectory(center=({self.center[0]:g}, {self.center[1]:g}), radius={self.radius:g}, "
            f"speed={self.speed:g}, start_angle={self.start_angle:g}, clockwise={self.clockwise})"
        )


def _periodic_spline(P: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Knot parameters u (chord length, n + 1) and second derivatives (n, m) of a periodic C² cubic spline."""
    n = P.shape[0]
    h = np.linalg.norm(np.roll(P, -1, axis=0) - P, axis=1)  # h_i = |P_{i+1} − P_i|
    if np.any(h <= 0.0):
        raise InputError("points of a closed curve must be distinct consecutive points", "points")
    u = np.concatenate([[0.0], np.cumsum(h)])
    # p' continuous at every knot (cyclic):
    # h_{i−1} M_{i−1} + 2(h_{i−1} + h_i) M_i + h_i M_{i+1} = 6[(P_{i+1} − P_i)/h_i − (P_i − P_{i−1})/h_{i−1}].
    hp = np.roll(h, 1)
    A = np.zeros((n, n))
    idx = np.arange(n)
    A[idx, idx] = 2.0 * (hp + h)
    A[idx, (idx - 1) % n] += hp
    A[idx, (idx + 1) % n] += h
    d = np.roll(P, -1, axis=0) - P
    rhs = 6.0 * (d / h[:, None] - np.roll(d, 1, axis=0) / hp[:, None])
    return u, np.linalg.solve(A, rhs)


class CurveTrajectory(Trajectory):
    """A closed curve through ``points``, travelled at constant speed v along its arc length.

    The curve p(u) is the periodic C² cubic spline through the points
    (parameter u: chord length). The arc length s(u) = ∫|p'| du is tabulated
    by Gauss–Legendre quadrature on each piece and inverted by Newton's
    method, so that y_d(t) = p(u(s)), s = s0 + v t (mod L), with
    ẏ_d = p' u̇, u̇ = v / |p'|, and ÿ_d = p'' u̇² + p' ü,
    ü = −v² (p'·p'') / |p'|⁴: the exact derivatives of the spline curve at
    constant speed.

    Args:
        points: (n, m) points on the closed curve, in order (n >= 4; the last
            is joined to the first).
        speed: v [m/s] > 0.
        start: optional (m,) position; the trajectory starts at the curve's
            point nearest to it (default: the first point).
    """

    def __init__(self, points: Any, speed: float, start: Any = None) -> None:
        """Fit the spline and tabulate its arc length."""
        P = np.asarray(points, dtype=float)
        if P.ndim != 2 or P.shape[0] < 4 or not np.isfinite(P).all():
            raise InputError(f"points must be a finite (n >= 4, m) array, got shape {P.shape}", "points")
        self.points = P.copy()
        self.dim = int(P.shape[1])
        self.speed = positive_scalar(speed, "speed", "m/s")
        self._u, self._M = _periodic_spline(self.points)
        # arc length at each knot: 5-point Gauss–Legendre per piece
        x, w = np.polynomial.legendre.leggauss(5)
        n = self.points.shape[0]
        seg = np.empty(n)
        for i in range(n):
            a, b = self._u[i], self._u[i + 1]
            us = 0.5 * (b - a) * x + 0.5 * (a + b)
            seg[i] = (
                0.5
                * (b - a)
                * sum(wk * np.linalg.norm(self._eval(uk)[1]) for uk, wk in zip(us, w, strict=True))
            )
        self._s = np.concatenate([[0.0], np.cumsum(seg)])
        self.length = float(self._s[-1])
        self.period = self.length / self.speed
        if start is None:
            self.s0 = 0.0
        else:
            y0 = vector(start, self.dim, "start", "(m,) start position [m]")
            self.s0 = float(self._s[int(np.argmin(np.linalg.norm(self.points - y0, axis=1)))])

    def _eval(self, u: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(p, p', p'') of the spline at parameter u (mod its period)."""
        U = self._u
        u = u % U[-1]
        i = min(int(np.searchsorted(U, u, side="right")) - 1, len(U) - 2)
        h = U[i + 1] - U[i]
        P, M = self.points, self._M
        j = (i + 1) % P.shape[0]
        a, b = (U[i + 1] - u) / h, (u - U[i]) / h
        p = a * P[i] + b * P[j] + ((a**3 - a) * M[i] + (b**3 - b) * M[j]) * h * h / 6.0
        dp = (P[j] - P[i]) / h + ((1.0 - 3.0 * a * a) * M[i] + (3.0 * b * b - 1.0) * M[j]) * h / 6.0
        ddp = a * M[i] + b * M[j]
        return p, dp, ddp

    def _param(self, s: float) -> float:
        """The spline parameter u at arc length s (mod L): Newton from the piece's linear guess."""
        S, U = self._s, self._u
        s = s % self.length
        i = min(int(np.searchsorted(S, s, side="right")) - 1, len(S) - 2)
        u = U[i] + (s - S[i]) * (U[i + 1] - U[i]) / (S[i + 1] - S[i])
        x, w = np.polynomial.legendre.leggauss(5)
        for _ in range(8):
            a = U[i]
            us = 0.5 * (u - a) * x + 0.5 * (u + a)
            si = S[i] + 0.5 * (u - a) * sum(
                wk * np.linalg.norm(self._eval(uk)[1]) for uk, wk in zip(us, w, strict=True)
            )
            step = (si - s) / np.linalg.norm(self._eval(u)[1])
            u -= step
            if abs(step) < 1e-13 * U[-1]:
                break
        return float(u)

    def state(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(y_d, ẏ_d, ÿ_d) of the class docstring at t [s]."""
        v = self.speed
        p, dp, ddp = self._eval(self._param(self.s0 + v * t))
        n2 = float(dp @ dp)
        ud = v / math.sqrt(n2)
        udd = -v * v * float(dp @ ddp) / (n2 * n2)
        return p, dp * ud, ddp * ud * ud + dp * udd

    def __repr__(self) -> str:
        """Size, length and speed."""
        n = self.points.shape[0]
        return f"CurveTrajectory({n} points, length={self.length:.6g} m, speed={self.speed:g})"


def trajectory_for(field: TaskField, start: Any, speed: float | None = None, points: int = 400) -> Trajectory:
    """The timed trajectory around a task field's contour, from the contour point nearest ``start``.

    For a :class:`~vfc_pin.fields.PaperCircle` (28) it is the exact
    :class:`CircleTrajectory` (same centre, radius and direction, speed c0);
    for another field with a curve it is a :class:`CurveTrajectory` through
    ``field.curve_points(points)`` at ``speed`` (default the field's ``c0``).

    Args:
        field: a task field with a closed curve.
        start: (m,) position [m]; the trajectory starts at the nearest contour point.
        speed: nominal speed [m/s]; default the field's c0.
        points: points of the curve for the spline.

    Raises:
        InputError: the field has no curve, or no speed is given and it has no c0.
    """
    from ..fields.paper_circle import PaperCircle

    if not isinstance(field, TaskField):
        raise InputError(f"field must be a TaskField, got {type(field).__name__}", "field")
    if speed is None:
        speed = getattr(field, "c0", None)
        if speed is None:
            raise InputError(f"speed must be given: {type(field).__name__} has no c0", "speed")
    y0 = vector(start, field.dim, "start", "(m,) start position [m]")
    if isinstance(field, PaperCircle):
        d = y0 - field.center
        return CircleTrajectory(
            field.center, field.radius, float(speed), math.atan2(float(d[1]), float(d[0])), field.clockwise
        )
    if not field.has_curve():
        raise InputError(f"{type(field).__name__} has no closed curve to follow", "field")
    return CurveTrajectory(field.curve_points(int(points)), float(speed), start=y0)


def retimed_reference(
    yd_d: FloatArray, ydd_d: FloatArray, e_y: FloatArray, y_rate: FloatArray, e0: float
) -> tuple[FloatArray, FloatArray, float]:
    """The reference on a clock re-timed from the state: (ẏ_r [m/s], ÿ_r [m/s²], ṡ [1]).

    The clock s runs at ṡ = 1/(1 + (|e_y|/e₀)²): at the nominal rate while
    the tip is on its reference (e_y = y_d(s) − y = 0), slower the farther it
    falls behind (half the rate at |e_y| = e₀), so the reference waits for the
    arm instead of running away from it. The reference is y_r(t) = y_d(s(t)),
    whose exact derivatives, with ẏ_d, ÿ_d taken at s, are

        ẏ_r = ẏ_d ṡ,   ÿ_r = ÿ_d ṡ² + ẏ_d s̈,
        s̈ = dṡ/dt = −2 ṡ² (e_y · ė_y) / e₀²,   ė_y = ẏ_d ṡ − ẏ,

    with ẏ = J(q)q̇ the tip's velocity ``y_rate``. The trackers advance the
    clock by explicit Euler, s_{k+1} = s_k + T_s ṡ_k.

    Args:
        yd_d: ẏ_d(s) [m/s], (m,).
        ydd_d: ÿ_d(s) [m/s²], (m,).
        e_y: y_d(s) − y(q) [m], (m,).
        y_rate: ẏ = J(q)q̇ [m/s], (m,).
        e0: e₀ [m] > 0, the error at which the clock runs at half rate (unchecked).
    """
    r = float(e_y @ e_y) / (e0 * e0)
    sd = 1.0 / (1.0 + r)
    ey_rate = yd_d * sd - y_rate
    sdd = -2.0 * sd * sd * float(e_y @ ey_rate) / (e0 * e0)
    return yd_d * sd, ydd_d * (sd * sd) + yd_d * sdd, sd
