"""A space curve f1(y) = f2(y) = 0 (intersection of two surfaces) as an attracting limit cycle."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .._checks import FloatArray, positive_scalar, vector
from ..exceptions import InputError
from ._trace import trace_closed_curve
from .base import TaskField
from .implicit_curve_2d import _H_GRAD, _H_HESS_FROM_F, _H_HESS_FROM_GRAD, _array, _scalar


def _sign(x: float) -> float:
    """sign(x) with sign(0) = 0, as a Python float."""
    return float((x > 0.0) - (x < 0.0))


def _norm(a: Sequence[float]) -> float:
    """‖a‖ of a 3-vector of floats, at least 1e-12 (the fields' floor for ‖∇f‖ and ‖t‖)."""
    return max(math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]), 1e-12)


def _cross(a: Sequence[float], b: Sequence[float], s: float) -> tuple[float, float, float]:
    """s (a × b) for 3-vectors of floats."""
    return (
        s * (a[1] * b[2] - a[2] * b[1]),
        s * (a[2] * b[0] - a[0] * b[2]),
        s * (a[0] * b[1] - a[1] * b[0]),
    )


def _diag_skew(d: float, s: float, a: Sequence[float]) -> FloatArray:
    """d I + s [a]×, (3, 3), where [a]× b = a × b."""
    x, y, z = s * a[0], s * a[1], s * a[2]
    return np.array((d, -z, y, z, d, -x, -y, x, d)).reshape(3, 3)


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
        f1, f2 = self._fi(0, y), self._fi(1, y)
        g1, g2 = self._gradi(0, y), self._gradi(1, y)
        H1, H2 = self._hessi(0, y), self._hessi(1, y)
        u1, u2 = g1.tolist(), g2.tolist()
        k0, eps, mu = self.k0, self.eps, self.mu
        n1, n2 = _norm(u1), _norm(u2)
        k1 = k0 / (abs(f1) * n1 + eps)
        k2 = k0 / (abs(f2) * n2 + eps)
        # D(−k f ∇f) = −f ∇f Dkᵀ − k ∇f ∇fᵀ − k f H = ∇f wᵀ − k f H with, since f sign(f) = |f|,
        # w = (k² / k0)((f |f| / ‖∇f‖) H∇f − ε∇f); sign(f) is left only in Dc, the kink.
        w1 = (k1 * k1 / k0) * ((f1 * abs(f1) / n1) * (H1 @ g1) - eps * g1)
        w2 = (k2 * k2 / k0) * ((f2 * abs(f2) / n2) * (H2 @ g2) - eps * g2)
        sgn = -1.0 if self.reverse else 1.0
        t = _cross(u1, u2, sgn)
        nt = _norm(t)
        c = self.c0 * math.exp(-mu * (abs(f1) + abs(f2))) / nt
        # Dt = sgn(−[∇f2]× H1 + [∇f1]× H2) and tᵀ[a]× = (t × a)ᵀ
        tDt = np.array(_cross(u2, t, sgn)) @ H1 + np.array(_cross(t, u1, sgn)) @ H2
        dc = c * (-mu * (_sign(f1) * g1 + _sign(f2) * g2) - tDt / (nt * nt))
        tv = np.array(t)
        nu = c * tv - (k1 * f1) * g1 - (k2 * f2) * g2
        # −k1 f1 H1 − k2 f2 H2 + c Dt = (−k1 f1 I − c sgn [∇f2]×) H1 + (−k2 f2 I + c sgn [∇f1]×) H2
        cs = c * sgn
        D = (
            np.array((g1, g2, tv)).T @ np.array((w1, w2, dc))  # ∇f1 w1ᵀ + ∇f2 w2ᵀ + t Dcᵀ
            + _diag_skew(-k1 * f1, -cs, u2) @ H1 + _diag_skew(-k2 * f2, cs, u1) @ H2
        )  # fmt: skip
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


class Circle3D(ImplicitCurve3D):
    """A circle in space as sphere ∩ plane, travelled counter-clockwise about ``normal``.

    The field of :class:`ImplicitCurve3D` for f1 = |y − c|² − r² [m²] (sphere) and
    f2 = n̂·(y − c) [m] (plane through c), with ν and Dν of (28) in scalar arithmetic:
    with d = y − c, ∇f1 = 2d, ∇²f1 = 2I, ∇f2 = n̂, ∇²f2 = 0, the generic terms reduce to
    Dν = p d dᵀ − q n̂ n̂ᵀ − 2 k1 f1 I + t Dcᵀ − c σ [n̂]× with t = σ d × n̂,
    σ = ±2 the orientation, p = 4 (k1²/k0)(2 f1 |f1| / ‖∇f1‖ − ε), q = ε k2²/k0;
    sign(0) = 0 at the kinks of |f1|, |f2| as in the generic code. The same ν and Dν as
    the generic class on these surfaces up to rounding, in a few µs instead of tens
    (the controller evaluates it once per sample). The surfaces and their analytic
    derivatives are kept for :meth:`levels` and :meth:`curve_points`; :meth:`distance` is the
    exact distance to the circle (the generic class's is first-order).

    Args:
        center: c [m], (3,).
        radius: r [m], > 0.
        normal: the plane's normal (any non-zero length).
        **kw: ``k0``, ``c0``, ``mu``, ``eps``, ``start``, ``name`` of :class:`ImplicitCurve3D`
            (default start c + r u, u ⟂ n̂), and ``reverse=True`` for clockwise.

    Attributes:
        center: c [m].
        radius: r [m].
        normal: n̂, unit.
        reverse: as in :class:`ImplicitCurve3D` (against ∇f1 × ∇f2): True for counter-clockwise.
    """

    def __init__(self, center: Any, radius: float, normal: Any = (0.0, 0.0, 1.0), **kw: Any) -> None:
        """Check the circle and the constants of (28)."""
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
        kw.setdefault(
            "name", f"circle_3d(center={c.tolist()}, radius={r:g}, normal={np.round(n, 6).tolist()})"
        )
        super().__init__(
            sphere, plane,
            grad1=lambda y: 2.0 * (y - c), grad2=lambda y: n.copy(),
            hess1=lambda y: 2.0 * np.eye(3), hess2=lambda y: np.zeros((3, 3)),
            reverse=not reverse, **kw,
        )  # fmt: skip
        self.center, self.radius, self.normal = c, r, n
        cx, cy, cz = c.tolist()
        nx, ny, nz = n.tolist()
        self._c, self._n = (cx, cy, cz), (nx, ny, nz)
        self._n2 = _norm(self._n)  # ‖∇f2‖ = 1 up to rounding

    def _scalars(
        self, y: FloatArray
    ) -> tuple[float, float, float, float, float, float, float, float, float, float, float, float, float]:
        """(d, f1, f2, ‖∇f1‖, k1, k2, t, ‖t‖, c) of (28) as floats, d = y − c, t oriented."""
        cx, cy, cz = self._c
        nx, ny, nz = self._n
        yx, yy, yz = y.tolist()
        dx, dy, dz = yx - cx, yy - cy, yz - cz
        rho2 = dx * dx + dy * dy + dz * dz
        f1 = rho2 - self.radius * self.radius
        f2 = nx * dx + ny * dy + nz * dz
        n1 = max(2.0 * math.sqrt(rho2), 1e-12)  # ‖∇f1‖ = 2|y − c|
        k0, eps = self.k0, self.eps
        k1 = k0 / (abs(f1) * n1 + eps)
        k2 = k0 / (abs(f2) * self._n2 + eps)
        sg = -2.0 if self.reverse else 2.0  # t = ±∇f1 × ∇f2 = sg d × n̂
        tx, ty, tz = sg * (dy * nz - dz * ny), sg * (dz * nx - dx * nz), sg * (dx * ny - dy * nx)
        nt = max(math.sqrt(tx * tx + ty * ty + tz * tz), 1e-12)
        c = self.c0 * math.exp(-self.mu * (abs(f1) + abs(f2))) / nt
        return dx, dy, dz, f1, f2, n1, k1, k2, tx, ty, tz, nt, c

    def _velocity_and_jacobian(self, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        # Scalar arithmetic: this runs once per controller sample.
        dx, dy, dz, f1, f2, n1, k1, k2, tx, ty, tz, nt, c = self._scalars(y)
        nx, ny, nz = self._n
        k0, eps, mu = self.k0, self.eps, self.mu
        a1, b2 = 2.0 * k1 * f1, k2 * f2  # ν = −a1 d − b2 n̂ + c t, as in _velocity
        # ∇f w1ᵀ − k f H of ImplicitCurve3D: w1 = (k1²/k0)(2 f1 |f1| / n1 − ε) 2d, w2 = −(ε k2²/k0) n̂
        p = 4.0 * (k1 * k1 / k0) * (2.0 * f1 * abs(f1) / n1 - eps)
        q = eps * k2 * k2 / k0
        sg = -2.0 if self.reverse else 2.0
        # Dc = c(−μ(sign(f1) 2d + sign(f2) n̂) − tᵀDt / ‖t‖²), Dt = −sg [n̂]×, tᵀDt = sg (n̂ × t)ᵀ
        h = sg / (nt * nt)
        m1, m2 = 2.0 * mu * _sign(f1), mu * _sign(f2)
        dcx = -c * (m1 * dx + m2 * nx + h * (ny * tz - nz * ty))
        dcy = -c * (m1 * dy + m2 * ny + h * (nz * tx - nx * tz))
        dcz = -c * (m1 * dz + m2 * nz + h * (nx * ty - ny * tx))
        w = c * sg  # c Dt = −w [n̂]×
        px, py, pz = p * dx, p * dy, p * dz
        qx, qy, qz = q * nx, q * ny, q * nz
        nu = np.array((-a1 * dx - b2 * nx + c * tx, -a1 * dy - b2 * ny + c * ty, -a1 * dz - b2 * nz + c * tz))
        D = np.array(
            (
                px * dx - qx * nx - a1 + tx * dcx,
                px * dy - qx * ny + tx * dcy + w * nz,
                px * dz - qx * nz + tx * dcz - w * ny,
                py * dx - qy * nx + ty * dcx - w * nz,
                py * dy - qy * ny - a1 + ty * dcy,
                py * dz - qy * nz + ty * dcz + w * nx,
                pz * dx - qz * nx + tz * dcx + w * ny,
                pz * dy - qz * ny + tz * dcy - w * nx,
                pz * dz - qz * nz - a1 + tz * dcz,
            )
        ).reshape(3, 3)  # a flat tuple and a reshape: cheaper than nested lists
        return nu, D

    def _velocity(self, y: FloatArray) -> FloatArray:
        # ν alone: the same operations as in _velocity_and_jacobian, without Dν.
        dx, dy, dz, f1, f2, _, k1, k2, tx, ty, tz, _, c = self._scalars(y)
        nx, ny, nz = self._n
        a1, b2 = 2.0 * k1 * f1, k2 * f2
        return np.array(
            (-a1 * dx - b2 * nx + c * tx, -a1 * dy - b2 * ny + c * ty, -a1 * dz - b2 * nz + c * tz)
        )

    def distance(self, y: Any) -> float:
        """Exact distance [m] to the circle: √(h² + (ρ − r)²), h = n̂·(y − c), ρ = ‖y − c − h n̂‖."""
        y = vector(y, 3, "y", "(3,) task position")
        return float(self.distances(y[None, :])[0])

    def distances(self, Y: Any) -> FloatArray:
        """:meth:`distance` of each row of Y, (n, 3) -> (n,) [m], vectorised (the recorder's pass)."""
        Y = np.asarray(Y, dtype=float)
        if Y.ndim != 2 or Y.shape[1] != 3:
            raise InputError(f"Y must be (n, 3), got shape {Y.shape}", "Y")
        D = Y - self.center
        h = D @ self.normal  # height above the plane
        rho = np.linalg.norm(D - h[:, None] * self.normal, axis=1)  # distance from the axis
        return np.asarray(np.hypot(h, rho - self.radius), dtype=float)


def circle_3d(center: Any, radius: float, normal: Any = (0.0, 0.0, 1.0), **kw: Any) -> Circle3D:
    """A circle in space as sphere ∩ plane, travelled counter-clockwise about ``normal``.

    f1 = |y − c|² − r² [m²] (sphere), f2 = n̂·(y − c) [m] (plane through c);
    analytic derivatives; ``reverse=True`` for clockwise. With the default
    k0, ε the sphere attracts near the curve at k0 (2r)²/ε [1/s] (as (28)) and
    the plane at k0/ε = 20 1/s. A :class:`Circle3D` (ν, Dν in scalar arithmetic).
    """
    return Circle3D(center, radius, normal, **kw)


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
