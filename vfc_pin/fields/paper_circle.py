"""The paper's circle field (28)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._checks import FloatArray, positive_scalar, vector
from ..exceptions import InputError
from .implicit_curve_2d import ImplicitCurve2D


class PaperCircle(ImplicitCurve2D):
    """Field (28): a circle of radius r0 about y_c as a global attracting limit cycle.

    ν(y) = −k(y) f(y) ∇f(y) + c(y) R∇f(y), f(y) = |y − y_c|² − r0²,
    k(y) = k0 / (|f| ‖∇f‖ + ε), c(y) = c0 exp(−μ|f|) / ‖∇f‖, ‖∇f‖ = 2ρ with
    ρ = |y − y_c|. On the circle the speed is c0, tangential; the approach
    speed is below k0 everywhere.

    The paper calls r0 the circle's *diameter*; the zero set of its f has
    radius r0, which is what this class means (DESIGN.md). The centre
    (0.318, 0.318) m is as printed. Dν jumps across the circle (kink of |f|;
    sign(0) = 0) and the field is singular at the centre.

    Args:
        center: y_c [m].
        radius: r0 [m], > 0.
        k0: k0* [m/s] (bound on the approach speed).
        mu: μ [m⁻²].
        eps: ε [m³].
        c0: tangential speed on the circle [m/s].
        clockwise: direction of travel (the paper's (28) is counter-clockwise).
    """

    def __init__(
        self,
        center: Any = (0.318, 0.318),
        radius: float = 0.2,
        k0: float = 0.1,
        mu: float = 20.0,
        eps: float = 0.005,
        c0: float = 0.1,
        clockwise: bool = False,
    ) -> None:
        """Check the constants of (28); defaults are the paper's."""
        self.center = vector(center, 2, "center", "(2,) circle centre [m]")
        self.radius = positive_scalar(radius, "radius", "m")
        cx, cy = float(self.center[0]), float(self.center[1])
        self._c = (cx, cy)
        r2 = self.radius**2

        def f(y: FloatArray) -> float:
            return float((y[0] - cx) ** 2 + (y[1] - cy) ** 2 - r2)

        def grad(y: FloatArray) -> FloatArray:
            return np.array([2.0 * (y[0] - cx), 2.0 * (y[1] - cy)])

        def hess(y: FloatArray) -> FloatArray:
            return 2.0 * np.eye(2)

        super().__init__(
            f, grad, hess, k0=k0, c0=c0, mu=mu, eps=eps, clockwise=clockwise,
            start=(cx + self.radius, cy), name="circle",
        )  # fmt: skip

    def _velocity_and_jacobian(self, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        # not self._nu_jac2: a subclass that redefines this method gets the generic _nu_jac2
        n0, n1, d00, d01, d10, d11 = PaperCircle._nu_jac2(self, float(y[0]), float(y[1]))
        # a flat tuple and a reshape: cheaper than nested lists
        return np.array((n0, n1)), np.array((d00, d01, d10, d11)).reshape(2, 2)

    def _nu_jac2(self, y0: float, y1: float) -> tuple[float, float, float, float, float, float]:
        # Scalar arithmetic: this runs once per controller sample.
        cx, cy = self._c
        d1 = y0 - cx
        d2 = y1 - cy
        f = d1 * d1 + d2 * d2 - self.radius * self.radius
        g1, g2 = 2.0 * d1, 2.0 * d2
        n = max(math.sqrt(g1 * g1 + g2 * g2), 1e-12)
        a = abs(f)
        s = (f > 0) - (f < 0)
        k0, eps, mu = self.k0, self.eps, self.mu
        k = k0 / (a * n + eps)
        # D‖∇f‖ = H g / n = 2 g / n
        dn1, dn2 = 2.0 * g1 / n, 2.0 * g2 / n
        kk = -(k * k / k0)
        dk1 = kk * (n * s * g1 + a * dn1)
        dk2 = kk * (n * s * g2 + a * dn2)
        c = self.c0 * math.exp(-mu * a) / n
        dc1 = c * (-mu * s * g1 - dn1 / n)
        dc2 = c * (-mu * s * g2 - dn2 / n)
        sg = -1.0 if self.clockwise else 1.0
        r1, r2 = -sg * g2, sg * g1  # R∇f
        kf2 = 2.0 * k * f
        return (
            -k * f * g1 + c * r1,
            -k * f * g2 + c * r2,
            -f * g1 * dk1 - k * g1 * g1 - kf2 + r1 * dc1,
            -f * g1 * dk2 - k * g1 * g2 + r1 * dc2 - 2.0 * c * sg,
            -f * g2 * dk1 - k * g2 * g1 + r2 * dc1 + 2.0 * c * sg,
            -f * g2 * dk2 - k * g2 * g2 - kf2 + r2 * dc2,
        )

    def _velocity(self, y: FloatArray) -> FloatArray:
        # ν alone: the same operations as in _velocity_and_jacobian, without Dν.
        cx, cy = self._c
        d1 = float(y[0]) - cx
        d2 = float(y[1]) - cy
        f = d1 * d1 + d2 * d2 - self.radius * self.radius
        g1, g2 = 2.0 * d1, 2.0 * d2
        n = max(math.sqrt(g1 * g1 + g2 * g2), 1e-12)
        a = abs(f)
        k = self.k0 / (a * n + self.eps)
        c = self.c0 * math.exp(-self.mu * a) / n
        sg = -1.0 if self.clockwise else 1.0
        return np.array([-k * f * g1 + c * (-sg * g2), -k * f * g2 + c * (sg * g1)])

    def _velocity_batch(self, Y: FloatArray) -> FloatArray:
        # Vectorised ν of each row (the recorder's pass over a whole run).
        cx, cy = self._c
        d1 = Y[:, 0] - cx
        d2 = Y[:, 1] - cy
        f = d1 * d1 + d2 * d2 - self.radius * self.radius
        g1, g2 = 2.0 * d1, 2.0 * d2
        n = np.maximum(np.sqrt(g1 * g1 + g2 * g2), 1e-12)
        a = np.abs(f)
        k = self.k0 / (a * n + self.eps)
        # math.exp, not np.exp (whose SIMD loop can differ in the last bit): same ν as _velocity
        e = np.fromiter(map(math.exp, (-self.mu * a).tolist()), dtype=float, count=a.shape[0])
        c = self.c0 * e / n
        sg = -1.0 if self.clockwise else 1.0
        out = np.empty((Y.shape[0], 2))
        out[:, 0] = -k * f * g1 + c * (-sg * g2)
        out[:, 1] = -k * f * g2 + c * (sg * g1)
        return out

    def distances(self, Y: Any) -> FloatArray:
        """Exact distance of each row of Y, (n, 2) -> (n,) [m]."""
        Y = np.asarray(Y, dtype=float)
        if Y.ndim != 2 or Y.shape[1] != 2:
            raise InputError(f"Y must be (n, 2), got shape {Y.shape}", "Y")
        return np.abs(np.hypot(Y[:, 0] - self.center[0], Y[:, 1] - self.center[1]) - self.radius)

    def distance(self, y: Any) -> float:
        """Exact distance | |y − y_c| − r0 | [m] to the circle."""
        y = vector(y, 2, "y", "(2,) task position")
        return abs(float(np.hypot(y[0] - self.center[0], y[1] - self.center[1])) - self.radius)

    def curve_points(
        self, n: int = 200, start: Any = None, ds: float = 1e-3, max_length: float = 100.0
    ) -> FloatArray:
        """(n, 2) points on the circle, counter-clockwise from angle 0."""
        th = np.linspace(0.0, 2 * np.pi, int(n), endpoint=False)
        return self.center + self.radius * np.column_stack([np.cos(th), np.sin(th)])

    def __repr__(self) -> str:
        """Every constant of (28)."""
        return (
            f"PaperCircle(center=({self.center[0]:g}, {self.center[1]:g}), radius={self.radius:g}, "
            f"k0={self.k0:g}, mu={self.mu:g}, eps={self.eps:g}, c0={self.c0:g}, clockwise={self.clockwise})"
        )
