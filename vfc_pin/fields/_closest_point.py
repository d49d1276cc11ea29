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

from .._compiled import law
from ..exceptions import InputError, NonFiniteError, VfcError
from . import _spline

#: Newton's last correction below this [m] is applied by re-evaluating the cubic (then exact to rounding)
_NEWTON_TOL = 1e-8
_NEWTON_ITERS = 12
#: |y| [m] beyond which the squared distance to a contour (coordinates <= 1e6 m) could overflow
_FAR = 1e150
#: the floats of a foot: u, p (3), p′ (3), p″ (3), c, c′, e, d²
FOOT = 14


@law
def foot_at(
    seg: np.ndarray, lo: float, h: float, ih: float, u: float, y: np.ndarray, held: bool, out: np.ndarray
) -> bool:
    """The foot (u, p, p′, p″, c, c′, e, d²) at u into ``out``; e = 0 if ``held``; False (unwritten) if e < 0.

    ``seg`` (M, 25): each piece's cubic of p(τ) (a, b, c, d rows of 3), 3a,
    2b, 6a and the speed's cubic; τ = u − lo − i h on piece i. y (3,) [m].
    """
    M = seg.shape[0]
    i = int((u - lo) * ih)
    i = min(max(i, 0), M - 1)
    tau = u - lo - i * h
    S = seg[i]
    px = ((S[0] * tau + S[3]) * tau + S[6]) * tau + S[9]
    py = ((S[1] * tau + S[4]) * tau + S[7]) * tau + S[10]
    pz = ((S[2] * tau + S[5]) * tau + S[8]) * tau + S[11]
    tx = (S[12] * tau + S[15]) * tau + S[6]
    ty = (S[13] * tau + S[16]) * tau + S[7]
    tz = (S[14] * tau + S[17]) * tau + S[8]
    qx, qy, qz = S[18] * tau + S[15], S[19] * tau + S[16], S[20] * tau + S[17]
    rx, ry, rz = y[0] - px, y[1] - py, y[2] - pz
    den = tx * tx + ty * ty + tz * tz - (rx * qx + ry * qy + rz * qz)
    if held:
        e = 0.0
    elif den > 0.0:
        e = 1.0 / den
    else:
        return False
    sa, sb, sc, sd = S[21], S[22], S[23], S[24]
    out[0], out[1], out[2], out[3] = u, px, py, pz
    out[4], out[5], out[6], out[7], out[8], out[9] = tx, ty, tz, qx, qy, qz
    out[10] = ((sa * tau + sb) * tau + sc) * tau + sd
    out[11] = (3.0 * sa * tau + 2.0 * sb) * tau + sc
    out[12], out[13] = e, rx * rx + ry * ry + rz * rz
    return True


@law
def newton_foot(
    seg: np.ndarray,
    base: float,
    h: float,
    ih: float,
    span: float,
    closed: bool,
    step: float,
    u: float,
    y: np.ndarray,
    lo: float,
    hi: float,
    out: np.ndarray,
) -> bool:
    """Newton on g(u) = (y − p(u))·p′(u) = 0 from u in [lo, hi] (wrapped if closed); the foot into ``out``.

    Each step is du = g/(|p′|² − r·p″) (the distance's second derivative,
    > 0 at a minimum), at most ``step``; once |du| < 1e-8 m the foot is
    evaluated at u + du (:func:`foot_at`), whose error is then O(du²). An
    open curve's foot may be held at an end (a minimum on the boundary).
    False if it fails (a non-positive second derivative, or no convergence).
    """
    M = seg.shape[0]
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
        S = seg[i]
        px = ((S[0] * tau + S[3]) * tau + S[6]) * tau + S[9]
        py = ((S[1] * tau + S[4]) * tau + S[7]) * tau + S[10]
        pz = ((S[2] * tau + S[5]) * tau + S[8]) * tau + S[11]
        tx = (S[12] * tau + S[15]) * tau + S[6]
        ty = (S[13] * tau + S[16]) * tau + S[7]
        tz = (S[14] * tau + S[17]) * tau + S[8]
        rx, ry, rz = y[0] - px, y[1] - py, y[2] - pz
        den = (
            tx * tx
            + ty * ty
            + tz * tz
            - (rx * (S[18] * tau + S[15]) + ry * (S[19] * tau + S[16]) + rz * (S[20] * tau + S[17]))
        )
        if den <= 0.0:
            return False
        du = (rx * tx + ry * ty + rz * tz) / den
        if not closed and ((u <= lo and du <= 0.0) or (u >= hi and du >= 0.0)):
            return foot_at(seg, base, h, ih, u, y, True, out)
        if -_NEWTON_TOL < du < _NEWTON_TOL:
            u += du
            if not closed:
                u = min(max(u, lo), hi)
            return foot_at(seg, base, h, ih, u, y, False, out)
        if not -step < du < step:
            du = step if du > 0.0 else -step
        u += du
    return False


@law
def warm_foot(
    seg: np.ndarray,
    base: float,
    h: float,
    ih: float,
    span: float,
    closed: bool,
    step: float,
    tube2: float,
    f: np.ndarray,
    y: np.ndarray,
    out: np.ndarray,
) -> bool:
    """The foot of y by Newton from the previous foot f (one step first), if it lands within the tube.

    False when the warm start does not apply (the caller searches globally).
    """
    rx, ry, rz = y[0] - f[1], y[1] - f[2], y[2] - f[3]
    den = f[4] * f[4] + f[5] * f[5] + f[6] * f[6] - (rx * f[7] + ry * f[8] + rz * f[9])
    if not den > 0.0:
        return False
    du = (rx * f[4] + ry * f[5] + rz * f[6]) / den
    if not -step < du < step:
        return False
    lo, hi = base, base + span
    return newton_foot(seg, base, h, ih, span, closed, step, f[0] + du, y, lo, hi, out) and out[13] < tube2


@law
def search_foot(
    seg: np.ndarray,
    nodes: np.ndarray,
    base: float,
    h: float,
    ih: float,
    span: float,
    closed: bool,
    step: float,
    y: np.ndarray,
    lo: float,
    hi: float,
    out: np.ndarray,
) -> bool:
    """The closest point in [lo, hi] by a scan of the nodes and Newton from each candidate, into ``out``.

    Candidates: the local minima of the node distances within one spacing of
    the nearest (near the medial axis, two branches of the curve); the
    closest refined foot wins. False (``out`` unspecified) when a candidate's
    Newton fails or lands farther than its node: the caller then runs
    :meth:`ClosestPoint.search`, which refines such spots by golden section.
    """
    M = seg.shape[0]
    j0 = max(0, int(math.ceil((lo - base) * ih - 1e-9)))
    j1 = min(M, int(math.floor((hi - base) * ih + 1e-9)))
    n = j1 - j0 + 1
    d2 = np.empty(n)
    best = np.inf
    for j in range(n):
        dx = nodes[j0 + j, 0] - y[0]
        dy = nodes[j0 + j, 1] - y[1]
        dz = nodes[j0 + j, 2] - y[2]
        d2[j] = dx * dx + dy * dy + dz * dz
        best = min(best, d2[j])
    wrap = closed and j0 == 0 and j1 == M
    reach = (math.sqrt(best) + h) ** 2
    f = np.empty(FOOT)
    found = False
    for j in range(n):
        left = d2[j - 1] if j > 0 else (d2[n - 1] if wrap else np.inf)
        right = d2[j + 1] if j < n - 1 else (d2[0] if wrap else np.inf)
        if not (d2[j] <= left and d2[j] <= right and d2[j] <= reach):
            continue
        if not newton_foot(seg, base, h, ih, span, closed, step, base + (j0 + j) * h, y, lo, hi, f):
            return False
        if f[13] > d2[j] * (1.0 + 1e-9):
            return False
        if not found or f[13] < out[13]:
            out[:] = f
            found = True
    return found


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
        self.seg = np.ascontiguousarray(np.hstack([a, b, cc1, d, 3 * a, 2 * b, 6 * a, S]))
        self.nodes3 = np.ascontiguousarray(np.hstack([tr.nodes, np.zeros((len(tr.nodes), 3 - dim))]))
        self.lo, self.hi, self.h, self.ih, self.M = tr.lo, tr.hi, tr.h, 1.0 / tr.h, tr.segments
        self.span = tr.hi - tr.lo
        self.tube2 = tube * tube
        self.max_step = max(tube, 4.0 * tr.h)

    def foot(self, cache: np.ndarray | None, y0: float, y1: float, y2: float) -> np.ndarray:
        """The closest point of the curve: Newton from the cached foot (:func:`warm_foot`), else a search.

        ``cache`` is the previous call's foot (None: no warm start, the global search).
        """
        if cache is not None:
            out, y = np.empty(FOOT), np.array((y0, y1, y2))
            if warm_foot(
                self.seg,
                self.lo,
                self.h,
                self.ih,
                self.span,
                self.closed,
                self.max_step,
                self.tube2,
                cache,
                y,
                out,
            ):
                return out
        return np.array(self.search(y0, y1, y2, self.lo, self.hi))

    def at(self, u: float, y0: float, y1: float, y2: float, held: bool) -> tuple[float, ...] | None:
        """(u, p, p′, p″, c, c′, e, d²) at u; e = 0 if ``held`` (s* pinned to an end); None if e < 0."""
        out = np.empty(FOOT)
        if not foot_at(self.seg, self.lo, self.h, self.ih, u, np.array((y0, y1, y2)), held, out):
            return None
        return tuple(out.tolist())

    def newton(
        self, u: float, y0: float, y1: float, y2: float, lo: float, hi: float
    ) -> tuple[float, ...] | None:
        """Newton on (y − p(u))·p′(u) = 0 from u in [lo, hi] (:func:`newton_foot`); None if it fails."""
        out = np.empty(FOOT)
        y = np.array((y0, y1, y2))
        if not newton_foot(
            self.seg, self.lo, self.h, self.ih, self.span, self.closed, self.max_step, u, y, lo, hi, out
        ):
            return None
        return tuple(out.tolist())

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
        out = np.empty(FOOT)
        y = np.array((y0, y1, y2))
        args = (self.seg, self.nodes3, self.lo, self.h, self.ih, self.span, self.closed, self.max_step)
        if search_foot(*args, y, lo, hi, out):  # compiled: every candidate refined by Newton
            return tuple(out.tolist())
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
