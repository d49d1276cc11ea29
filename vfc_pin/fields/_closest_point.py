"""The closest point of a contour's curve: Newton from the previous foot, a search over the nodes otherwise.

The per-sample geometry of :class:`~vfc_pin.fields.Contour` (whose docstring
says when each is used and why the result is the unique closest point inside
the tube): a table of the arc-length spline's cubic pieces and of the speed
profile c(s) on them, and the queries on it. It holds no state between calls:
the warm start is the field's last foot, passed in.
"""

from __future__ import annotations

import math

import numpy as np

from ..exceptions import InputError, NonFiniteError, VfcError
from . import _spline

#: Newton's last correction below this [m] is applied by re-evaluating the cubic (then exact to rounding)
_NEWTON_TOL = 1e-8
_NEWTON_ITERS = 12
#: |y| [m] beyond which the squared distance to a contour (coordinates <= 1e6 m) could overflow
_FAR = 1e150


class ClosestPoint:
    """The foot point p(s*) of y on an arc-length spline, with the tangent, curvature vector and c(s*) there.

    A foot is the tuple (u, p, p′, p″, c, c′, e, d²) of 14 floats: the spline's
    parameter u (the arc length, beyond [0, L] on an open path's extensions),
    the point p, its first and second derivatives in u (3 each, z = 0 for a
    2-D curve), the speed c(u) [m/s] and c′(u), e = 1/(|p′|² − r·p″) (0 where
    s* is held at an end) and the squared distance d² [m²], r = y − p.

    Args:
        track: the arc-length spline (:class:`vfc_pin.fields._spline.Track`).
        speed_coef: (4, M) cubic coefficients of c(u) on the M pieces of ``track``.
        closed: the curve is a loop.
        tube: the radius [m] within which the closest point is unique.
    """

    def __init__(self, track: _spline.Track, speed_coef: np.ndarray, closed: bool, tube: float) -> None:
        """Flatten the pieces of p(u) and c(u) into rows of floats (the hot path reads them unboxed)."""
        tr = track
        dim = int(tr.nodes.shape[1])
        self.dim = dim
        self.closed = bool(closed)
        C = tr.coef
        if dim == 2:
            C = np.concatenate([C, np.zeros(C.shape[:2] + (1,))], axis=2)
        a, b, cc1, d = C
        S = np.asarray(speed_coef).T
        self.seg = [tuple(row) for row in np.hstack([a, b, cc1, d, 3 * a, 2 * b, 6 * a, S]).tolist()]
        self.nodes3 = np.ascontiguousarray(np.hstack([tr.nodes, np.zeros((len(tr.nodes), 3 - dim))]))
        self.lo, self.hi, self.h, self.ih, self.M = tr.lo, tr.hi, tr.h, 1.0 / tr.h, tr.segments
        self.span = tr.hi - tr.lo
        self.tube2 = tube * tube
        self.max_step = max(tube, 4.0 * tr.h)

    def foot(self, cache: tuple[float, ...] | None, y0: float, y1: float, y2: float) -> tuple[float, ...]:
        """The closest point of the (extended) curve: one Newton step from the cached foot, then Newton.

        ``cache`` is the previous call's foot (None: no warm start, the global search).
        """
        f = cache
        if f is not None:
            u, px, py, pz, tx, ty, tz, qx, qy, qz, _, _, _, _ = f
            rx, ry, rz = y0 - px, y1 - py, y2 - pz
            den = tx * tx + ty * ty + tz * tz - (rx * qx + ry * qy + rz * qz)
            if den > 0.0:
                du = (rx * tx + ry * ty + rz * tz) / den
                if -self.max_step < du < self.max_step:
                    g = self.newton(u + du, y0, y1, y2, self.lo, self.hi)
                    if g is not None and g[13] < self.tube2:
                        return g
        return self.search(y0, y1, y2, self.lo, self.hi)

    def at(self, u: float, y0: float, y1: float, y2: float, held: bool) -> tuple[float, ...] | None:
        """(u, p, p′, p″, c, c′, e, d²) at u; e = 0 if ``held`` (s* pinned to an end); None if e < 0."""
        i = int((u - self.lo) * self.ih)
        i = min(max(i, 0), self.M - 1)
        tau = u - self.lo - i * self.h
        ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, Ax, Ay, Az, Bx, By, Bz, Qx, Qy, Qz, sa, sb, sc, sd = (
            self.seg[i]
        )
        px, py, pz = (
            ((ax * tau + bx) * tau + cx) * tau + dx,
            ((ay * tau + by) * tau + cy) * tau + dy,
            ((az * tau + bz) * tau + cz) * tau + dz,
        )
        tx, ty, tz = (Ax * tau + Bx) * tau + cx, (Ay * tau + By) * tau + cy, (Az * tau + Bz) * tau + cz
        qx, qy, qz = Qx * tau + Bx, Qy * tau + By, Qz * tau + Bz
        rx, ry, rz = y0 - px, y1 - py, y2 - pz
        den = tx * tx + ty * ty + tz * tz - (rx * qx + ry * qy + rz * qz)
        if held:
            e = 0.0
        elif den > 0.0:
            e = 1.0 / den
        else:
            return None
        c = ((sa * tau + sb) * tau + sc) * tau + sd
        cu = (3.0 * sa * tau + 2.0 * sb) * tau + sc
        return (u, px, py, pz, tx, ty, tz, qx, qy, qz, c, cu, e, rx * rx + ry * ry + rz * rz)

    def newton(
        self, u: float, y0: float, y1: float, y2: float, lo: float, hi: float
    ) -> tuple[float, ...] | None:
        """Newton on g(u) = (y − p(u))·p′(u) = 0 from u in [lo, hi] (wrapped if closed); None if it fails.

        Each step is du = g/(|p′|² − r·p″) (the distance's second derivative,
        > 0 at a minimum); once |du| < 1e-8 m the foot is re-evaluated at
        u + du, whose error is then O(du²). An open curve's foot may be held at
        an end (a minimum on the boundary).
        """
        closed, span, seg = self.closed, self.span, self.seg
        base, h, ih, M, step = self.lo, self.h, self.ih, self.M, self.max_step
        for _ in range(_NEWTON_ITERS):
            if closed:
                if u < base or u >= base + span:
                    u = base + (u - base) % span
            elif u <= lo:
                u = lo
            elif u >= hi:
                u = hi
            i = min(int((u - base) * ih), M - 1)
            tau = u - base - i * h
            ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, Ax, Ay, Az, Bx, By, Bz, Qx, Qy, Qz, *_ = seg[i]
            px, py, pz = (
                ((ax * tau + bx) * tau + cx) * tau + dx,
                ((ay * tau + by) * tau + cy) * tau + dy,
                ((az * tau + bz) * tau + cz) * tau + dz,
            )
            tx, ty, tz = (Ax * tau + Bx) * tau + cx, (Ay * tau + By) * tau + cy, (Az * tau + Bz) * tau + cz
            rx, ry, rz = y0 - px, y1 - py, y2 - pz
            den = (
                tx * tx
                + ty * ty
                + tz * tz
                - (rx * (Qx * tau + Bx) + ry * (Qy * tau + By) + rz * (Qz * tau + Bz))
            )
            if den <= 0.0:
                return None
            du = (rx * tx + ry * ty + rz * tz) / den
            if not closed and ((u <= lo and du <= 0.0) or (u >= hi and du >= 0.0)):
                return self.at(u, y0, y1, y2, True)
            if -_NEWTON_TOL < du < _NEWTON_TOL:
                u += du
                if not closed:
                    u = min(max(u, lo), hi)
                return self.at(u, y0, y1, y2, False)
            if not -step < du < step:
                du = step if du > 0.0 else -step
            u += du
        return None

    def search(self, y0: float, y1: float, y2: float, lo: float, hi: float) -> tuple[float, ...]:
        """The closest point by a search over the nodes in [lo, hi], refined by Newton (or golden section).

        Raises:
            NonFiniteError: y contains NaN or infinity.
            InputError: a coordinate of y beyond ±1e150 m (its squared distance would overflow).
        """
        if not (math.isfinite(y0) and math.isfinite(y1) and math.isfinite(y2)):
            raise NonFiniteError(f"y contains NaN or infinity: {[y0, y1, y2][: self.dim]}", "y")
        if max(abs(y0), abs(y1), abs(y2)) > _FAR:
            raise InputError(
                f"y = {[y0, y1, y2][: self.dim]} [m] is too far from the contour (beyond {_FAR:g} m its "
                "squared distance overflows)",
                "y",
            )
        j0 = max(0, math.ceil((lo - self.lo) * self.ih - 1e-9))
        j1 = min(self.M, math.floor((hi - self.lo) * self.ih + 1e-9))
        N = self.nodes3[j0 : j1 + 1]
        dx, dy, dz = N[:, 0] - y0, N[:, 1] - y1, N[:, 2] - y2
        d2 = dx * dx + dy * dy + dz * dz
        # Candidates: the local minima of the node distances within one spacing of the nearest
        # (near the medial axis, two branches of the curve), each refined; the closest wins.
        wrap = self.closed and j0 == 0 and j1 == self.M
        left = np.roll(d2, 1) if wrap else np.r_[np.inf, d2[:-1]]
        right = np.roll(d2, -1) if wrap else np.r_[d2[1:], np.inf]
        reach = (math.sqrt(float(d2.min())) + self.h) ** 2
        best: tuple[float, ...] | None = None
        for j in np.flatnonzero((d2 <= left) & (d2 <= right) & (d2 <= reach)).tolist():
            u0 = self.lo + (j0 + j) * self.h
            f = self.newton(u0, y0, y1, y2, lo, hi)
            if f is None or f[13] > float(d2[j]) * (1.0 + 1e-9):  # not as close as its node: refine safely
                f = self.golden(max(lo, u0 - self.h), min(hi, u0 + self.h), y0, y1, y2, lo, hi)
            if best is None or f[13] < best[13]:
                best = f
        if best is None:  # unreachable: d2 is finite, so its smallest entry is a local minimum
            raise VfcError(f"Contour: no closest point found for y = {[y0, y1, y2][: self.dim]}")
        return best

    def golden(
        self, a: float, b: float, y0: float, y1: float, y2: float, lo: float, hi: float
    ) -> tuple[float, ...]:
        """The foot minimising the distance on [a, b], by golden section (for degenerate spots)."""

        def d2(u: float) -> float:
            return self.held(u, y0, y1, y2)[13]

        u = _spline.golden_min(d2, a, b)
        f = self.at(u, y0, y1, y2, False) if self.closed or lo < u < hi else None
        return f if f is not None else self.held(u, y0, y1, y2)

    def held(self, u: float, y0: float, y1: float, y2: float) -> tuple[float, ...]:
        """:meth:`at` u with s* held there (e = 0): always a foot."""
        f = self.at(u, y0, y1, y2, True)
        if f is None:  # unreachable: at() returns None only for e < 0, and held sets e = 0
            raise VfcError(f"Contour: no foot at u = {u!r}")
        return f
