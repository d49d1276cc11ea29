"""A planar curve f(y) = 0 as an attracting limit cycle: field (28) generalised."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from .._checks import FloatArray, flag, positive_scalar, real, vector
from .._checks import semi_axes as checked_semi_axes
from .._compiled import law
from ..exceptions import InputError
from ._trace import point_count, trace_closed_curve
from .base import TaskField, finite_point

_R = np.array([[0.0, -1.0], [1.0, 0.0]])  # rotation by +90°: R∇f is tangent, counter-clockwise

# Central differences: steps balance truncation and round-off (docs/design.md, "Derivatives": never
# silently wrong).
_H_GRAD = 6e-6
_H_HESS_FROM_GRAD = 6e-6
_H_HESS_FROM_F = 1e-4


def _scalar(val: Any, name: str) -> float:
    """A user function's finite float value, or InputError naming the function (``name``)."""
    if isinstance(val, float) and math.isfinite(val):  # a float or NumPy float, per sample: no array trip
        return float(val)
    a = np.asarray(val, dtype=float)
    if a.shape != ():
        raise InputError(f"{name} returned shape {a.shape}, expected a scalar ()", name)
    x = float(a)
    if not np.isfinite(x):
        raise InputError(f"{name} returned a non-finite value {x}", name)
    return x


def _array(val: Any, shape: tuple[int, ...], name: str) -> FloatArray:
    """A user function's finite float array of ``shape``, or InputError naming the function (``name``)."""
    if type(val) is np.ndarray and val.dtype == np.float64 and val.shape == shape and np.isfinite(val).all():
        return val
    a = np.asarray(val, dtype=float)
    if a.shape != shape:
        raise InputError(f"{name} returned shape {a.shape}, expected {shape}", name)
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} returned non-finite values {a.tolist()}", name)
    return a


@law
def curve_field_2d(
    f: float,
    g1: float,
    g2: float,
    h11: float,
    h12: float,
    h22: float,
    k0: float,
    eps: float,
    mu: float,
    c0: float,
    clockwise: bool,
    nu: FloatArray,
    D: FloatArray,
) -> None:
    """The field (28) of a planar curve f = 0 from its geometry at y: ν (2,) [m/s] and Dν (2, 2) [1/s].

    ν = −k f ∇f + c R∇f, k = k0/(|f| ‖∇f‖ + ε), c = c0 e^{−μ|f|}/‖∇f‖;
    Dν = −f ∇f Dkᵀ − k ∇f∇fᵀ − k f H + R∇f Dcᵀ + c R H with H = ∇²f,
    Dk = −(k²/k0)(‖∇f‖ sign(f) ∇f + |f| D‖∇f‖), Dc = c(−μ sign(f) ∇f −
    D‖∇f‖/‖∇f‖), D‖∇f‖ = H∇f/‖∇f‖ and sign(0) = 0 (the kink of |f|);
    R turns by +90° (−90° if ``clockwise``). (f, ∇f = (g1, g2), H = [[h11, h12],
    [h12, h22]]) at y. The one (compiled) body of every planar curve's field.
    """
    n = max(math.sqrt(g1 * g1 + g2 * g2), 1e-12)
    a = abs(f)
    s = (f > 0.0) - (f < 0.0)
    dn1, dn2 = (h11 * g1 + h12 * g2) / n, (h12 * g1 + h22 * g2) / n  # D‖∇f‖
    k = k0 / (a * n + eps)
    kk = -(k * k / k0)
    dk1, dk2 = kk * (n * s * g1 + a * dn1), kk * (n * s * g2 + a * dn2)
    c = c0 * math.exp(-mu * a) / n
    dc1, dc2 = c * (-mu * s * g1 - dn1 / n), c * (-mu * s * g2 - dn2 / n)
    sg = -1.0 if clockwise else 1.0  # R = sg [[0, −1], [1, 0]]
    r1, r2 = -sg * g2, sg * g1  # R∇f
    kf, cs = k * f, c * sg
    nu[0] = -kf * g1 + c * r1
    nu[1] = -kf * g2 + c * r2
    D[0, 0] = -f * g1 * dk1 - k * g1 * g1 - kf * h11 + r1 * dc1 - cs * h12
    D[0, 1] = -f * g1 * dk2 - k * g1 * g2 - kf * h12 + r1 * dc2 - cs * h22
    D[1, 0] = -f * g2 * dk1 - k * g2 * g1 - kf * h12 + r2 * dc1 + cs * h11
    D[1, 1] = -f * g2 * dk2 - k * g2 * g2 - kf * h22 + r2 * dc2 + cs * h12


class ImplicitCurve2D(TaskField):
    """Field (28) for any planar curve f(y) = 0 (ellipse, rounded square, any level set).

    ν(y) = −k(y) f(y) ∇f(y) + c(y) R∇f(y), with
    k(y) = k0 / (|f| ‖∇f‖ + ε) and c(y) = c0 exp(−μ|f|) / ‖∇f‖,
    R the rotation by +90° (counter-clockwise travel) or −90° (``clockwise``).
    On the curve the tangential speed is exactly c0 and the normal speed is
    bounded by k0 everywhere. Units: with f in m², μ is in m⁻² and ε in m³ (28).

    Derivatives: give ``grad`` (∇f, shape (2,)) and ``hess`` (∇²f, (2, 2)) for
    exact results. Without them, central differences are used: ∇f with step
    6e-6 (error ≈ 1e-10 relative to the scale of f), ∇²f from an analytic ∇f
    with step 6e-6 (≈ 1e-10) or from f alone with step 1e-4 (≈ 1e-7).
    Dν is only piecewise smooth: |f| has a kink at f = 0 (sign(0) = 0 there).
    The field is singular where ∇f = 0 (the circle's centre): finite there,
    not differentiable.

    Args:
        f: f(y) -> float, the curve is its zero set.
        grad, hess: optional analytic derivatives.
        k0: bound on the normal (approach) speed [m/s], > 0.
        c0: tangential speed on the curve [m/s], > 0.
        mu: decay of the circulation away from the curve [1/units of f], >= 0.
        eps: regularisation of k [units of f · units of ∇f], > 0.
        clockwise: travel direction.
        start: a point on or near the curve, used to trace it for plots.
    """

    dim = 2

    def __init__(
        self,
        f: Callable[[FloatArray], Any],
        grad: Callable[[FloatArray], Any] | None = None,
        hess: Callable[[FloatArray], Any] | None = None,
        k0: float = 0.1,
        c0: float = 0.1,
        mu: float = 20.0,
        eps: float = 0.005,
        clockwise: bool = False,
        start: Any = None,
        name: str | None = None,
    ) -> None:
        """Check the constants and keep the user's functions."""
        for fn, nm in ((f, "f"), (grad, "grad"), (hess, "hess")):
            if fn is not None and not callable(fn):
                raise InputError(f"{nm} must be callable, got {type(fn).__name__}", nm)
        self.f = f
        self.grad = grad
        self.hess = hess
        self.k0 = positive_scalar(k0, "k0", "m/s")
        self.c0 = positive_scalar(c0, "c0", "m/s")
        self.mu = positive_scalar(mu, "mu", allow_zero=True)
        self.eps = positive_scalar(eps, "eps")
        self.clockwise = flag(clockwise, "clockwise")
        self.start = None if start is None else vector(start, 2, "start", "(2,) a point near the curve")
        self.name = name
        self._Rs = -_R if self.clockwise else _R

    # ------------------------------------------------------------ f and derivatives
    def _f(self, y: FloatArray) -> float:
        return _scalar(self.f(y), "f")

    def _grad(self, y: FloatArray) -> FloatArray:
        if self.grad is not None:
            return _array(self.grad(y), (2,), "grad")
        h = _H_GRAD * max(1.0, float(np.max(np.abs(y))))
        e = np.eye(2) * h
        return np.array([(self._f(y + e[i]) - self._f(y - e[i])) / (2 * h) for i in range(2)])

    def _hess(self, y: FloatArray) -> FloatArray:
        if self.hess is not None:
            H = _array(self.hess(y), (2, 2), "hess")
            return 0.5 * (H + H.T)
        scale = max(1.0, float(np.max(np.abs(y))))
        if self.grad is not None:
            h = _H_HESS_FROM_GRAD * scale
            e = np.eye(2) * h
            H = np.column_stack([(self._grad(y + e[i]) - self._grad(y - e[i])) / (2 * h) for i in range(2)])
        else:
            h = _H_HESS_FROM_F * scale
            e = np.eye(2) * h
            f0 = self._f(y)
            H = np.empty((2, 2))
            for i in range(2):
                H[i, i] = (self._f(y + e[i]) - 2 * f0 + self._f(y - e[i])) / h**2
            H[0, 1] = H[1, 0] = (
                self._f(y + e[0] + e[1])
                - self._f(y + e[0] - e[1])
                - self._f(y - e[0] + e[1])
                + self._f(y - e[0] - e[1])
            ) / (4 * h**2)
        return 0.5 * (H + H.T)

    def level(self, y: Any) -> float:
        """f(y), the curve's implicit function."""
        return self._f(vector(y, 2, "y", "(2,) task position"))

    def surface(self, y0: float, y1: float) -> tuple[float, float, float, float, float, float]:
        """(f, ∂f/∂y1, ∂f/∂y2, ∂²f/∂y1², ∂²f/∂y1∂y2, ∂²f/∂y2²) at y = (y0, y1) [m], as floats.

        The curve's geometry, from the user's f, ∇f, ∇²f (or the documented
        central differences); a subclass with a closed form (the circle)
        overrides this, never the field law below.
        """
        y = np.array((y0, y1))
        f = self._f(y)
        g1, g2 = self._grad(y).tolist()
        (h11, h12), (_, h22) = self._hess(y).tolist()
        return f, g1, g2, h11, h12, h22

    # ------------------------------------------------------------ the field
    def velocity_and_jacobian(self, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(ν [m/s], Dν [1/s]) of (28) for the curve f = 0 at y [m] (:func:`curve_field_2d`)."""
        finite_point(self, y)
        f, g1, g2, h11, h12, h22 = self.surface(float(y[0]), float(y[1]))
        nu, D = np.empty(2), np.empty((2, 2))
        curve_field_2d(f, g1, g2, h11, h12, h22, self.k0, self.eps, self.mu, self.c0, self.clockwise, nu, D)
        return nu, D

    def velocity_and_jacobian2(self, y0: float, y1: float) -> tuple[float, float, float, float, float, float]:
        """(ν0, ν1 [m/s], Dν00, Dν01, Dν10, Dν11 [1/s]) at y = (y0, y1) [m] as floats: the same body."""
        nu, D = self.velocity_and_jacobian(np.array((y0, y1)))
        return nu[0], nu[1], D[0, 0], D[0, 1], D[1, 0], D[1, 1]

    # ------------------------------------------------------------ geometry
    def distance(self, y: Any) -> float:
        """First-order distance |f| / ‖∇f‖ [m] (exact for a signed-distance f)."""
        y = vector(y, 2, "y", "(2,) task position")
        return abs(self._f(y)) / max(float(np.linalg.norm(self._grad(y))), 1e-12)

    def _constraint(self, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        return np.array([self._f(y)]), self._grad(y)[None, :]

    def _tangent(self, y: FloatArray) -> FloatArray:
        t = self._Rs @ self._grad(y)
        return t / max(float(np.linalg.norm(t)), 1e-300)

    def curve_points(
        self, n: int = 200, start: Any = None, ds: float = 1e-3, max_length: float = 100.0
    ) -> FloatArray:
        """(n, 2) points along the closed curve through ``start`` (default: the constructor's)."""
        s = self.start if start is None else vector(start, 2, "start", "(2,)")
        if s is None:
            raise InputError("curve_points needs a start point near the curve (give start=...)", "start")
        return trace_closed_curve(self._constraint, self._tangent, s, point_count(n), ds, max_length)

    def __repr__(self) -> str:
        """The curve and its constants."""
        nm = self.name or getattr(self.f, "__name__", "f")
        return (
            f"{type(self).__name__}(f={nm}, k0={self.k0:g}, c0={self.c0:g}, mu={self.mu:g}, "
            f"eps={self.eps:g}, clockwise={self.clockwise})"
        )


def ellipse(
    center: Any = (0.0, 0.0), semi_axes: Any = (0.2, 0.1), angle: float = 0.0, **kw: Any
) -> ImplicitCurve2D:
    """An ellipse (analytic f, ∇f, ∇²f): f = ab((u/a)² + (w/b)² − 1) in the rotated frame.

    The factor ab gives f the circle's units (m²; for a = b = r it is exactly
    the f of (28)), so the paper's μ [m⁻²] and ε [m³] keep their meaning.
    """
    c = vector(center, 2, "center", "(2,)")
    ab = checked_semi_axes(semi_axes)
    angle = real(angle, "angle", "rad")
    ca, sa = np.cos(angle), np.sin(angle)
    Q = np.array([[ca, sa], [-sa, ca]])  # world -> ellipse frame
    s_ab = float(ab[0] * ab[1])
    W = s_ab * (Q.T @ np.diag(1.0 / ab**2) @ Q)  # f = (y−c)ᵀ W (y−c) − ab

    def f(y: FloatArray) -> float:
        d = y - c
        return float(d @ W @ d - s_ab)

    def grad(y: FloatArray) -> FloatArray:
        return 2.0 * W @ (y - c)

    def hess(y: FloatArray) -> FloatArray:
        return 2.0 * W

    kw.setdefault("start", c + Q.T @ np.array([ab[0], 0.0]))
    kw.setdefault("name", f"ellipse(center={c.tolist()}, semi_axes={ab.tolist()}, angle={angle:g})")
    return ImplicitCurve2D(f, grad, hess, **kw)
