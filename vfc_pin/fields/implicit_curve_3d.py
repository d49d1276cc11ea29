"""A space curve f1(y) = f2(y) = 0 (intersection of two surfaces) as an attracting limit cycle."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from .._checks import FloatArray, flag, positive_scalar, real, rows, vector
from .._checks import semi_axes as checked_semi_axes
from .._compiled import law
from ..exceptions import InputError
from ._trace import point_count, trace_closed_curve
from .base import TaskField, finite_point
from .implicit_curve_2d import _H_GRAD, _H_HESS_FROM_F, _H_HESS_FROM_GRAD, _array, _scalar


@law
def _sign(x: float) -> float:
    """sign(x) with sign(0) = 0, as a float."""
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]


#: the geometry vector of :func:`curve_field_3d`: f1, f2, ∇f1 (3), ∇f2 (3), ∇²f1 and ∇²f2 by rows (9 each)
GEOMETRY = 26


@law
def curve_field_3d(
    G: FloatArray, k0: float, eps: float, mu: float, c0: float, sgn: float, nu: FloatArray, D: FloatArray
) -> None:
    """The field of a space curve f1 = f2 = 0 from its geometry G at y: ν (3,) [m/s], Dν (3, 3) [1/s].

    ν = c t − k1 f1 ∇f1 − k2 f2 ∇f2, t = σ ∇f1 × ∇f2 (σ = ``sgn`` = ±1),
    k_i = k0 / (|f_i| ‖∇f_i‖ + ε), c = c0 exp(−μ(|f1| + |f2|)) / ‖t‖
    (:class:`ImplicitCurve3D`). With f sign(f) = |f|,
    D(−k f ∇f) = ∇f wᵀ − k f H, w = (k²/k0)((f|f|/‖∇f‖) H∇f − ε∇f);
    Dt = σ(−[∇f2]× H1 + [∇f1]× H2), tᵀ[a]× = (t × a)ᵀ;
    Dc = c(−μ(sign(f1)∇f1 + sign(f2)∇f2) − tᵀDt/‖t‖²) with sign(0) = 0 (the
    kink of |f_i| on each whole surface, not only on the curve). So
    Dν = ∇f1 w1ᵀ + ∇f2 w2ᵀ + t Dcᵀ + (−k1 f1 I − cσ[∇f2]×) H1 + (−k2 f2 I + cσ[∇f1]×) H2.
    G (:data:`GEOMETRY`,) = (f1, f2, ∇f1, ∇f2, ∇²f1, ∇²f2 by rows). The one
    (compiled) body of every space curve's field.
    """
    f1, f2 = G[0], G[1]
    ax, ay, az, bx, by, bz = G[2], G[3], G[4], G[5], G[6], G[7]  # a = ∇f1, b = ∇f2
    A00, A01, A02, A10, A11, A12, A20, A21, A22 = G[8], G[9], G[10], G[11], G[12], G[13], G[14], G[15], G[16]
    B00, B01, B02 = G[17], G[18], G[19]
    B10, B11, B12 = G[20], G[21], G[22]
    B20, B21, B22 = G[23], G[24], G[25]
    n1 = max(math.sqrt(ax * ax + ay * ay + az * az), 1e-12)
    n2 = max(math.sqrt(bx * bx + by * by + bz * bz), 1e-12)
    a1, a2 = abs(f1), abs(f2)
    k1 = k0 / (a1 * n1 + eps)
    k2 = k0 / (a2 * n2 + eps)
    # w_i = p_i H_i ∇f_i − q_i ∇f_i
    p1, q1 = (k1 * k1 / k0) * (f1 * a1 / n1), (k1 * k1 / k0) * eps
    p2, q2 = (k2 * k2 / k0) * (f2 * a2 / n2), (k2 * k2 / k0) * eps
    w1x = p1 * (A00 * ax + A01 * ay + A02 * az) - q1 * ax
    w1y = p1 * (A10 * ax + A11 * ay + A12 * az) - q1 * ay
    w1z = p1 * (A20 * ax + A21 * ay + A22 * az) - q1 * az
    w2x = p2 * (B00 * bx + B01 * by + B02 * bz) - q2 * bx
    w2y = p2 * (B10 * bx + B11 * by + B12 * bz) - q2 * by
    w2z = p2 * (B20 * bx + B21 * by + B22 * bz) - q2 * bz
    tx, ty, tz = sgn * (ay * bz - az * by), sgn * (az * bx - ax * bz), sgn * (ax * by - ay * bx)
    nt = max(math.sqrt(tx * tx + ty * ty + tz * tz), 1e-12)
    c = c0 * math.exp(-mu * (a1 + a2)) / nt
    # tᵀDt = σ(H1 (∇f2 × t) + H2 (t × ∇f1)), the Hessians symmetric
    ux, uy, uz = sgn * (by * tz - bz * ty), sgn * (bz * tx - bx * tz), sgn * (bx * ty - by * tx)
    vx, vy, vz = sgn * (ty * az - tz * ay), sgn * (tz * ax - tx * az), sgn * (tx * ay - ty * ax)
    s1, s2, it2 = mu * _sign(f1), mu * _sign(f2), 1.0 / (nt * nt)
    dcx = c * (-(s1 * ax + s2 * bx) - (A00 * ux + A01 * uy + A02 * uz + B00 * vx + B01 * vy + B02 * vz) * it2)
    dcy = c * (-(s1 * ay + s2 * by) - (A10 * ux + A11 * uy + A12 * uz + B10 * vx + B11 * vy + B12 * vz) * it2)
    dcz = c * (-(s1 * az + s2 * bz) - (A20 * ux + A21 * uy + A22 * uz + B20 * vx + B21 * vy + B22 * vz) * it2)
    e1, e2, cs = k1 * f1, k2 * f2, c * sgn
    nu[0], nu[1], nu[2] = c * tx - e1 * ax - e2 * bx, c * ty - e1 * ay - e2 * by, c * tz - e1 * az - e2 * bz
    # column j of −cσ[∇f2]× H1 + cσ[∇f1]× H2 is cσ(H1_j × ∇f2 + ∇f1 × H2_j) (H_j its j-th column)
    Cx0 = cs * ((A10 * bz - A20 * by) + (ay * B20 - az * B10))
    Cy0 = cs * ((A20 * bx - A00 * bz) + (az * B00 - ax * B20))
    Cz0 = cs * ((A00 * by - A10 * bx) + (ax * B10 - ay * B00))
    Cx1 = cs * ((A11 * bz - A21 * by) + (ay * B21 - az * B11))
    Cy1 = cs * ((A21 * bx - A01 * bz) + (az * B01 - ax * B21))
    Cz1 = cs * ((A01 * by - A11 * bx) + (ax * B11 - ay * B01))
    Cx2 = cs * ((A12 * bz - A22 * by) + (ay * B22 - az * B12))
    Cy2 = cs * ((A22 * bx - A02 * bz) + (az * B02 - ax * B22))
    Cz2 = cs * ((A02 * by - A12 * bx) + (ax * B12 - ay * B02))
    D[0, 0] = ax * w1x + bx * w2x + tx * dcx - e1 * A00 - e2 * B00 + Cx0
    D[0, 1] = ax * w1y + bx * w2y + tx * dcy - e1 * A01 - e2 * B01 + Cx1
    D[0, 2] = ax * w1z + bx * w2z + tx * dcz - e1 * A02 - e2 * B02 + Cx2
    D[1, 0] = ay * w1x + by * w2x + ty * dcx - e1 * A10 - e2 * B10 + Cy0
    D[1, 1] = ay * w1y + by * w2y + ty * dcy - e1 * A11 - e2 * B11 + Cy1
    D[1, 2] = ay * w1z + by * w2z + ty * dcz - e1 * A12 - e2 * B12 + Cy2
    D[2, 0] = az * w1x + bz * w2x + tz * dcx - e1 * A20 - e2 * B20 + Cz0
    D[2, 1] = az * w1y + bz * w2y + tz * dcy - e1 * A21 - e2 * B21 + Cz1
    D[2, 2] = az * w1z + bz * w2z + tz * dcz - e1 * A22 - e2 * B22 + Cz2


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
        self.reverse = flag(reverse, "reverse")
        self._sgn = -1.0 if self.reverse else 1.0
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

    def surfaces(self, y: FloatArray) -> tuple[float, float, Vec3, Vec3, Mat3, Mat3]:
        """(f1, f2, ∇f1, ∇f2, ∇²f1, ∇²f2) at y as floats and tuples (rows of the Hessians).

        The curve's geometry, from the user's functions (or the documented
        central differences); a subclass with a closed form (the circle)
        overrides this, never the field law.
        """
        g1, g2 = self._gradi(0, y).tolist(), self._gradi(1, y).tolist()
        H1, H2 = self._hessi(0, y).tolist(), self._hessi(1, y).tolist()
        return (
            self._fi(0, y),
            self._fi(1, y),
            (g1[0], g1[1], g1[2]),
            (g2[0], g2[1], g2[2]),
            (tuple(H1[0]), tuple(H1[1]), tuple(H1[2])),  # type: ignore[arg-type]
            (tuple(H2[0]), tuple(H2[1]), tuple(H2[2])),  # type: ignore[arg-type]
        )

    def velocity_and_jacobian(self, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(ν [m/s], Dν [1/s]) of the space curve at y [m]: :func:`curve_field_3d` on :meth:`surfaces`."""
        finite_point(self, y)
        nu, D = np.empty(3), np.empty((3, 3))
        curve_field_3d(self._geometry(y), self.k0, self.eps, self.mu, self.c0, self._sgn, nu, D)
        return nu, D

    def _geometry(self, y: FloatArray) -> FloatArray:
        """:meth:`surfaces` at y packed as :func:`curve_field_3d`'s G (:data:`GEOMETRY`,)."""
        f1, f2, g1, g2, H1, H2 = self.surfaces(y)
        return np.array((f1, f2, *g1, *g2, *H1[0], *H1[1], *H1[2], *H2[0], *H2[1], *H2[2]), dtype=float)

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
        """First-order distance [m]: the norm of the Gauss-Newton step onto the curve (:meth:`distances`)."""
        y = vector(y, 3, "y", "(3,) task position")
        return float(self.distances(y[None, :])[0])

    def distances(self, Y: Any) -> FloatArray:
        """:meth:`distance` of each row of Y, (n, 3) -> (n,) [m]: ‖Gᵀ(GGᵀ)⁻¹f‖ = √(fᵀ(GGᵀ)⁻¹f).

        f = (f1, f2) and G = [∇f1; ∇f2] at each row (:meth:`_constraints`);
        the 2 × 2 solve in closed form, and by least squares where GGᵀ is
        singular (∇f1 ∥ ∇f2).
        """
        Y = rows(Y, 3, "Y", "task positions")
        F, G = self._constraints(Y)
        A = np.einsum("nij,nkj->nik", G, G)
        det = A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
        regular = det > 1e-12 * np.maximum(A[:, 0, 0] * A[:, 1, 1], 1e-300)
        out = np.empty(Y.shape[0])
        f1, f2 = F[regular, 0], F[regular, 1]
        a, b, d = A[regular, 0, 0], A[regular, 0, 1], A[regular, 1, 1]
        out[regular] = np.sqrt(
            np.maximum(f1 * (d * f1 - b * f2) + f2 * (a * f2 - b * f1), 0.0) / det[regular]
        )
        for i in np.flatnonzero(~regular):
            out[i] = float(np.linalg.norm(G[i].T @ np.linalg.lstsq(A[i], F[i], rcond=None)[0]))
        return out

    def _constraints(self, Y: FloatArray) -> tuple[FloatArray, FloatArray]:
        """f (n, 2) and G (n, 2, 3) at the rows of Y, from the surfaces' functions."""
        F, G = np.empty((Y.shape[0], 2)), np.empty((Y.shape[0], 2, 3))
        for i in range(Y.shape[0]):
            F[i], G[i] = self._constraint(Y[i])
        return F, G

    def curve_points(
        self, n: int = 200, start: Any = None, ds: float = 1e-3, max_length: float = 100.0
    ) -> FloatArray:
        """(n, 3) points along the closed curve through ``start`` (default: the constructor's)."""
        s = self.start if start is None else vector(start, 3, "start", "(3,)")
        if s is None:
            raise InputError("curve_points needs a start point near the curve (give start=...)", "start")
        return trace_closed_curve(self._constraint, self._tangent, s, point_count(n, 3), ds, max_length)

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


_ZERO3: Mat3 = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


@law
def quadric_and_plane(
    y: FloatArray, c: FloatArray, W: FloatArray, s: float, n: FloatArray, G: FloatArray
) -> None:
    """G of :func:`curve_field_3d` for the quadric dᵀWd = s and the plane n̂·d = 0 (d = y − c [m]).

    f1 = dᵀWd − s [m²], ∇f1 = 2Wd, ∇²f1 = 2W (W symmetric); f2 = n̂·d [m],
    ∇f2 = n̂, ∇²f2 = 0. W = I, s = r² is :class:`Circle3D`'s sphere, and an
    elliptic cylinder :func:`ellipse_3d`'s.
    """
    d0, d1, d2 = y[0] - c[0], y[1] - c[1], y[2] - c[2]
    f = 0.0
    for i in range(3):
        wd = W[i, 0] * d0 + W[i, 1] * d1 + W[i, 2] * d2
        G[2 + i] = 2.0 * wd
        f += (d0 if i == 0 else (d1 if i == 1 else d2)) * wd
    G[0] = f - s
    G[1] = n[0] * d0 + n[1] * d1 + n[2] * d2
    G[5], G[6], G[7] = n[0], n[1], n[2]
    for i in range(3):
        for j in range(3):
            G[8 + 3 * i + j] = 2.0 * W[i, j]
            G[17 + 3 * i + j] = 0.0


class _QuadricAndPlane(ImplicitCurve3D):
    """A space curve quadric ∩ plane whose surfaces are :func:`quadric_and_plane` (compiled).

    Subclasses set ``_quadric = (c, W, s, n̂)``; one that overrides
    :meth:`surfaces` is evaluated on its own surfaces.
    """

    _quadric: tuple[FloatArray, FloatArray, float, FloatArray]

    def surfaces(self, y: FloatArray) -> tuple[float, float, Vec3, Vec3, Mat3, Mat3]:
        """(f1, f2, ∇f1, ∇f2, ∇²f1, ∇²f2) of the quadric and the plane (:func:`quadric_and_plane`)."""
        g = self._quadric_geometry(y).tolist()
        H1: Mat3 = ((g[8], g[9], g[10]), (g[11], g[12], g[13]), (g[14], g[15], g[16]))
        return g[0], g[1], (g[2], g[3], g[4]), (g[5], g[6], g[7]), H1, _ZERO3

    def _quadric_geometry(self, y: FloatArray) -> FloatArray:
        G = np.empty(GEOMETRY)
        c, W, s, n = self._quadric
        quadric_and_plane(y, c, W, s, n, G)
        return G

    def _constraints(self, Y: FloatArray) -> tuple[FloatArray, FloatArray]:
        """f (n, 2) and G (n, 2, 3) of the quadric and the plane at the rows of Y, vectorised."""
        c, W, s, n = self._quadric
        D = Y - c
        WD = D @ W  # W symmetric: the rows are (W d)ᵀ
        F = np.column_stack([np.einsum("ij,ij->i", D, WD) - s, D @ n])
        G = np.stack([2.0 * WD, np.broadcast_to(n, D.shape)], axis=1)
        return F, G

    def _geometry(self, y: FloatArray) -> FloatArray:
        """G of :func:`curve_field_3d`, unless a subclass has its own :meth:`surfaces`."""
        if type(self).surfaces is not _QuadricAndPlane.surfaces:
            return super()._geometry(y)
        return self._quadric_geometry(y)


class Circle3D(_QuadricAndPlane):
    """A circle in space as sphere ∩ plane, travelled counter-clockwise about ``normal``.

    The field of :class:`ImplicitCurve3D` for f1 = |y − c|² − r² [m²] (sphere) and
    f2 = n̂·(y − c) [m] (plane through c). It only supplies the two surfaces and
    their derivatives in closed form (:meth:`surfaces`); ν and Dν are the generic
    class's. :meth:`distance` is the exact distance to the circle (the generic
    class's is first-order).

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
        reverse = flag(kw.pop("reverse", False), "reverse")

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
            sphere,
            plane,
            grad1=lambda y: 2.0 * (y - c),
            grad2=lambda y: n.copy(),
            hess1=lambda y: 2.0 * np.eye(3),
            hess2=lambda y: np.zeros((3, 3)),
            reverse=not reverse,
            **kw,
        )
        self.center, self.radius, self.normal = c, r, n
        self._quadric = (c, np.eye(3), r * r, n)

    def distance(self, y: Any) -> float:
        """Exact distance [m] to the circle: √(h² + (ρ − r)²), h = n̂·(y − c), ρ = ‖y − c − h n̂‖."""
        y = vector(y, 3, "y", "(3,) task position")
        return float(self.distances(y[None, :])[0])

    def distances(self, Y: Any) -> FloatArray:
        """:meth:`distance` of each row of Y, (n, 3) -> (n,) [m], vectorised (the recorder's pass)."""
        Y = rows(Y, 3, "Y", "task positions")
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


class Ellipse3D(_QuadricAndPlane):
    """An ellipse in space: elliptic cylinder ∩ plane, counter-clockwise about ``normal``.

    In the plane's frame (u rotated by ``angle`` about n̂, w = n̂ × u), d = y − c:
    f1 = ab((u·d / a)² + (w·d / b)² − 1) [m²], f2 = n̂·d [m]: the quadric
    dᵀWd = ab with W = ab(uuᵀ/a² + wwᵀ/b²), in closed form
    (:func:`quadric_and_plane`). The factor ab gives the cylinder the units of
    :func:`circle_3d`'s sphere (for a = b = r the same near the curve), so
    (28)'s μ [m⁻²] and ε [m³] keep their meaning. Args as :func:`ellipse_3d`.
    """

    def __init__(
        self, center: Any, semi_axes: Any, normal: Any = (0.0, 0.0, 1.0), angle: float = 0.0, **kw: Any
    ) -> None:
        """Check the ellipse and the constants of (28)."""
        c = vector(center, 3, "center", "(3,) [m]")
        ab = checked_semi_axes(semi_axes)
        n, u0, w0 = _frame(normal, "normal")
        angle = real(angle, "angle", "rad")
        u = np.cos(angle) * u0 + np.sin(angle) * w0
        w = np.cross(n, u)
        s_ab = float(ab[0] * ab[1])
        W = s_ab * (np.outer(u, u) / ab[0] ** 2 + np.outer(w, w) / ab[1] ** 2)
        reverse = flag(kw.pop("reverse", False), "reverse")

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
        super().__init__(
            cylinder,
            plane,
            grad1=lambda y: 2.0 * W @ (y - c),
            grad2=lambda y: n.copy(),
            hess1=lambda y: 2.0 * W,
            hess2=lambda y: np.zeros((3, 3)),
            reverse=not reverse,
            **kw,
        )
        self.center, self.semi_axes, self.normal = c, ab, n
        self._quadric = (c, W, s_ab, n)


def ellipse_3d(
    center: Any, semi_axes: Any, normal: Any = (0.0, 0.0, 1.0), angle: float = 0.0, **kw: Any
) -> Ellipse3D:
    """An ellipse in space (an :class:`Ellipse3D`): elliptic cylinder ∩ plane, counter-clockwise.

    In the plane's frame (u rotated by ``angle`` about n̂, w = n̂ × u), d = y − c:
    f1 = ab((u·d / a)² + (w·d / b)² − 1) [m²], f2 = n̂·d [m]. The factor ab
    gives the cylinder the units of :func:`circle_3d`'s sphere (for a = b = r
    the same near the curve), so (28)'s μ [m⁻²] and ε [m³] keep their meaning.
    """
    return Ellipse3D(center, semi_axes, normal, angle, **kw)
