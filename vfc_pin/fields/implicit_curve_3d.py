"""A space curve f1(y) = f2(y) = 0 (intersection of two surfaces) as an attracting limit cycle."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .._checks import FloatArray, positive_scalar, vector
from ..exceptions import InputError
from ._trace import trace_closed_curve
from .base import TaskField
from .implicit_curve_2d import _H_GRAD, _H_HESS_FROM_F, _H_HESS_FROM_GRAD, _array, _scalar


def _skew(a: FloatArray) -> FloatArray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


class ImplicitCurve3D(TaskField):
    """Field (28) generalised to a space curve {f1 = 0} ∩ {f2 = 0}.

    ν(y) = −k1 f1 ∇f1 − k2 f2 ∇f2 + c t,  t = ∇f1 × ∇f2 (× −1 if ``reverse``),
    k_i = k0 / (|f_i| ‖∇f_i‖ + ε),  c = c0 exp(−μ(|f1| + |f2|)) / ‖t‖,
    so on the curve the speed is c0 along it and, where ∇f1 ⟂ ∇f2, the
    approach speed towards each surface is below k0. Derivatives as in
    :class:`ImplicitCurve2D` (analytic if given, else central differences with
    the same documented accuracy). Singular where ∇f1 ∥ ∇f2.

    Args:
        f1, f2: surfaces, y -> float.
        grad1, grad2, hess1, hess2: optional analytic derivatives.
        k0, c0, mu, eps: as in (28).
        reverse: travel against ∇f1 × ∇f2.
        start: a point near the curve, for tracing it.
    """

    dim = 3

    def __init__(
        self,
        f1: Callable[[FloatArray], Any],
        f2: Callable[[FloatArray], Any],
        grad1: Callable[[FloatArray], Any] | None = None,
        grad2: Callable[[FloatArray], Any] | None = None,
        hess1: Callable[[FloatArray], Any] | None = None,
        hess2: Callable[[FloatArray], Any] | None = None,
        k0: float = 0.1,
        c0: float = 0.1,
        mu: float = 20.0,
        eps: float = 0.005,
        reverse: bool = False,
        start: Any = None,
        name: str | None = None,
    ) -> None:
        """Check the constants and keep the surfaces."""
        for fn, nm in ((f1, "f1"), (f2, "f2")):
            if not callable(fn):
                raise InputError(f"{nm} must be callable, got {type(fn).__name__}", nm)
        for opt, nm in ((grad1, "grad1"), (grad2, "grad2"), (hess1, "hess1"), (hess2, "hess2")):
            if opt is not None and not callable(opt):
                raise InputError(f"{nm} must be callable, got {type(opt).__name__}", nm)
        self.f1, self.f2 = f1, f2
        self._g = (grad1, grad2)
        self._h = (hess1, hess2)
        self.k0 = positive_scalar(k0, "k0", "m/s")
        self.c0 = positive_scalar(c0, "c0", "m/s")
        self.mu = positive_scalar(mu, "mu", allow_zero=True)
        self.eps = positive_scalar(eps, "eps")
        self.reverse = bool(reverse)
        self.start = None if start is None else vector(start, 3, "start", "(3,) a point near the curve")
        self.name = name

    def _fi(self, i: int, y: FloatArray) -> float:
        return _scalar((self.f1, self.f2)[i](y), f"f{i + 1}")

    def _gradi(self, i: int, y: FloatArray) -> FloatArray:
        g = self._g[i]
        if g is not None:
            return _array(g(y), (3,), f"grad{i + 1}")
        h = _H_GRAD * max(1.0, float(np.max(np.abs(y))))
        e = np.eye(3) * h
        return np.array([(self._fi(i, y + e[j]) - self._fi(i, y - e[j])) / (2 * h) for j in range(3)])

    def _hessi(self, i: int, y: FloatArray) -> FloatArray:
        hf = self._h[i]
        if hf is not None:
            H = _array(hf(y), (3, 3), f"hess{i + 1}")
            return 0.5 * (H + H.T)
        scale = max(1.0, float(np.max(np.abs(y))))
        if self._g[i] is not None:
            h = _H_HESS_FROM_GRAD * scale
            e = np.eye(3) * h
            H = np.column_stack(
                [(self._gradi(i, y + e[j]) - self._gradi(i, y - e[j])) / (2 * h) for j in range(3)]
            )
        else:
            h = _H_HESS_FROM_F * scale
            e = np.eye(3) * h
            f0 = self._fi(i, y)
            H = np.empty((3, 3))
            for a in range(3):
                H[a, a] = (self._fi(i, y + e[a]) - 2 * f0 + self._fi(i, y - e[a])) / h**2
                for b in range(a + 1, 3):
                    H[a, b] = H[b, a] = (
                        self._fi(i, y + e[a] + e[b])
                        - self._fi(i, y + e[a] - e[b])
                        - self._fi(i, y - e[a] + e[b])
                        + self._fi(i, y - e[a] - e[b])
                    ) / (4 * h**2)
        return 0.5 * (H + H.T)

    def _velocity_and_jacobian(self, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        nu = np.zeros(3)
        D = np.zeros((3, 3))
        gs, Hs, fs = [], [], []
        for i in range(2):
            f, g, H = self._fi(i, y), self._gradi(i, y), self._hessi(i, y)
            n = max(float(np.linalg.norm(g)), 1e-12)
            a, s = abs(f), float(np.sign(f))
            dn = (H @ g) / n
            k = self.k0 / (a * n + self.eps)
            dk = -(k * k / self.k0) * (n * s * g + a * dn)
            nu -= k * f * g
            D -= f * np.outer(g, dk) + k * np.outer(g, g) + k * f * H
            gs.append(g)
            Hs.append(H)
            fs.append(f)
        sgn = -1.0 if self.reverse else 1.0
        t = sgn * np.cross(gs[0], gs[1])
        Dt = sgn * (-_skew(gs[1]) @ Hs[0] + _skew(gs[0]) @ Hs[1])
        nt = max(float(np.linalg.norm(t)), 1e-12)
        a = abs(fs[0]) + abs(fs[1])
        c = self.c0 * np.exp(-self.mu * a) / nt
        dc = c * (-self.mu * (np.sign(fs[0]) * gs[0] + np.sign(fs[1]) * gs[1]) - (t @ Dt) / nt**2)
        nu += c * t
        D += np.outer(t, dc) + c * Dt
        return nu, D

    def levels(self, y: Any) -> FloatArray:
        """(f1(y), f2(y))."""
        y = vector(y, 3, "y", "(3,) task position")
        return np.array([self._fi(0, y), self._fi(1, y)])

    def _constraint(self, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        return np.array([self._fi(0, y), self._fi(1, y)]), np.vstack([self._gradi(0, y), self._gradi(1, y)])

    def _tangent(self, y: FloatArray) -> FloatArray:
        t = np.cross(self._gradi(0, y), self._gradi(1, y)) * (-1.0 if self.reverse else 1.0)
        return t / max(float(np.linalg.norm(t)), 1e-300)

    def distance(self, y: Any) -> float:
        """First-order distance [m]: the norm of the Gauss-Newton step onto the curve."""
        y = vector(y, 3, "y", "(3,) task position")
        f, G = self._constraint(y)
        return float(np.linalg.norm(G.T @ np.linalg.lstsq(G @ G.T, f, rcond=None)[0]))

    def curve_points(
        self, n: int = 200, start: Any = None, ds: float = 1e-3, max_length: float = 100.0
    ) -> FloatArray:
        """(n, 3) points along the closed curve through ``start`` (default: the constructor's)."""
        s = self.start if start is None else vector(start, 3, "start", "(3,)")
        if s is None:
            raise InputError("curve_points needs a start point near the curve (give start=...)", "start")
        return trace_closed_curve(self._constraint, self._tangent, s, int(n), ds, max_length)

    def __repr__(self) -> str:
        """Surfaces and constants."""
        nm = self.name or f"{getattr(self.f1, '__name__', 'f1')} ∩ {getattr(self.f2, '__name__', 'f2')}"
        return (
            f"ImplicitCurve3D({nm}, k0={self.k0:g}, c0={self.c0:g}, mu={self.mu:g}, eps={self.eps:g}, "
            f"reverse={self.reverse})"
        )


def _frame(normal: Any, name: str) -> tuple[FloatArray, FloatArray, FloatArray]:
    n = vector(normal, 3, name, "(3,) plane normal")
    nn = float(np.linalg.norm(n))
    if nn < 1e-12:
        raise InputError(f"{name} must be a non-zero vector, got {n.tolist()}", name)
    n = n / nn
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(n, a)
    u /= np.linalg.norm(u)
    return n, u, np.cross(n, u)


def circle_3d(center: Any, radius: float, normal: Any = (0.0, 0.0, 1.0), **kw: Any) -> ImplicitCurve3D:
    """A circle in space as sphere ∩ plane, travelled counter-clockwise about ``normal``.

    f1 = |y − c|² − r² [m²] (sphere), f2 = n̂·(y − c) [m] (plane through c);
    analytic derivatives; ``reverse=True`` for clockwise. With the default
    k0, ε the sphere attracts near the curve at k0 (2r)²/ε [1/s] (as (28)) and
    the plane at k0/ε = 20 1/s.
    """
    c = vector(center, 3, "center", "(3,) [m]")
    r = positive_scalar(radius, "radius", "m")
    n, u, _ = _frame(normal, "normal")
    reverse = bool(kw.pop("reverse", False))

    def sphere(y: FloatArray) -> float:
        d = y - c
        return float(d @ d - r * r)

    def plane(y: FloatArray) -> float:
        return float(n @ (y - c))

    # ∇f1 × ∇f2 = 2(y − c) × n̂ is clockwise about n̂; flip for counter-clockwise.
    kw.setdefault("start", c + r * u)
    kw.setdefault("name", f"circle_3d(center={c.tolist()}, radius={r:g}, normal={np.round(n, 6).tolist()})")
    return ImplicitCurve3D(
        sphere, plane,
        grad1=lambda y: 2.0 * (y - c), grad2=lambda y: n.copy(),
        hess1=lambda y: 2.0 * np.eye(3), hess2=lambda y: np.zeros((3, 3)),
        reverse=not reverse, **kw,
    )  # fmt: skip


def ellipse_3d(
    center: Any, semi_axes: Any, normal: Any = (0.0, 0.0, 1.0), angle: float = 0.0, **kw: Any
) -> ImplicitCurve3D:
    """An ellipse in space: elliptic cylinder ∩ plane, counter-clockwise about ``normal``.

    In the plane's frame (u rotated by ``angle`` about n̂, w = n̂ × u), d = y − c:
    f1 = ab((u·d / a)² + (w·d / b)² − 1) [m²], f2 = n̂·d [m]. The factor ab
    gives the cylinder the units of :func:`circle_3d`'s sphere (for a = b = r
    the same near the curve), so (28)'s μ [m⁻²] and ε [m³] keep their meaning.
    """
    c = vector(center, 3, "center", "(3,) [m]")
    ab = vector(semi_axes, 2, "semi_axes", "(2,) [m]")
    positive_scalar(ab[0], "semi_axes[0]", "m")
    positive_scalar(ab[1], "semi_axes[1]", "m")
    n, u0, w0 = _frame(normal, "normal")
    u = np.cos(angle) * u0 + np.sin(angle) * w0
    w = np.cross(n, u)
    s_ab = float(ab[0] * ab[1])
    W = s_ab * (np.outer(u, u) / ab[0] ** 2 + np.outer(w, w) / ab[1] ** 2)
    reverse = bool(kw.pop("reverse", False))

    def cylinder(y: FloatArray) -> float:
        d = y - c
        return float(d @ W @ d - s_ab)

    def plane(y: FloatArray) -> float:
        return float(n @ (y - c))

    kw.setdefault("start", c + ab[0] * u)
    kw.setdefault(
        "name",
        f"ellipse_3d(center={c.tolist()}, semi_axes={ab.tolist()}, normal={np.round(n, 6).tolist()}, "
        f"angle={angle:g})",
    )
    return ImplicitCurve3D(
        cylinder, plane,
        grad1=lambda y: 2.0 * W @ (y - c), grad2=lambda y: n.copy(),
        hess1=lambda y: 2.0 * W, hess2=lambda y: np.zeros((3, 3)),
        reverse=not reverse, **kw,
    )  # fmt: skip
