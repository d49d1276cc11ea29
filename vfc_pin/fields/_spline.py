"""A contour's curve: cubic Bézier pieces -> one C² cubic spline in arc length, and its tube.

Every constructor of :class:`~vfc_pin.fields.Contour` ends with a chain of
cubic Bézier pieces, an array (K, 4, dim) of control points: straight sides of
a polyline, circular fillets of its rounded corners (:func:`round_corners`), the
polynomial pieces of a spline through points (:func:`through_points`) or the
segments of an SVG path. :func:`build_track` measures the chain's arc length
(Gauss-Legendre quadrature), samples it at uniform arc length and interpolates
the samples by a C² cubic spline whose parameter u is the arc length s (to the
interpolation error, far below a micrometre). :func:`tube_radius` estimates the
radius around the curve within which the closest point is unique.

Everything here runs once, when a contour is built; the field's per-sample
arithmetic lives in :mod:`vfc_pin.fields.contour` and its closest-point search in
:mod:`vfc_pin.fields._closest_point`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checks import FloatArray
from ..exceptions import InputError, OptionalDependencyError

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_X = 0.5 * (_GL_X + 1.0)  # nodes and weights on [0, 1]
_GL_W = 0.5 * _GL_W
#: turning angle [rad] above which the joint of two pieces counts as a corner
CORNER_ANGLE = 1e-3
#: largest sweep [rad] of one Bézier piece of a fillet (30°: radial error < 1e-7 of the radius)
_ARC_PIECE = math.pi / 6
#: the spline's spacing is at most this many radii of curvature (relative curvature error < 1e-3)
_H_PER_RADIUS = 0.1
#: bounds of the number of spline segments (memory: ~0.8 kB each in the field's table)
MIN_SEGMENTS, MAX_SEGMENTS = 32, 20000
#: the estimated reach is scaled by this factor to give the tube (the estimate is sampled)
TUBE_FACTOR = 0.8


def interpolate() -> Any:
    """``scipy.interpolate``; OptionalDependencyError without scipy (``pip install 'vfc_pin[contour]'``)."""
    try:
        import scipy.interpolate
    except ImportError as exc:
        raise OptionalDependencyError("scipy", "contour", "vfc_pin.fields.Contour") from exc
    return scipy.interpolate


# ---------------------------------------------------------------- Bézier arithmetic (vectorised)
def bezier_point(B: FloatArray, t: FloatArray) -> FloatArray:
    """Points of pieces B (K, 4, d) at parameters t (K, n) -> (K, n, d)."""
    t = t[..., None]
    m = 1.0 - t
    P0, P1, P2, P3 = (B[:, None, i] for i in range(4))
    return np.asarray(m**3 * P0 + 3 * m * m * t * P1 + 3 * m * t * t * P2 + t**3 * P3)


def bezier_derivative(B: FloatArray, t: FloatArray) -> FloatArray:
    """dB/dt of pieces B (K, 4, d) at t (K, n) -> (K, n, d)."""
    t = t[..., None]
    m = 1.0 - t
    D0, D1, D2 = (B[:, None, i + 1] - B[:, None, i] for i in range(3))
    return np.asarray(3.0 * (m * m * D0 + 2.0 * m * t * D1 + t * t * D2))


def bezier_second(B: FloatArray, t: FloatArray) -> FloatArray:
    """d²B/dt² of pieces B (K, 4, d) at t (K, n) -> (K, n, d)."""
    t = t[..., None]
    A0 = B[:, None, 2] - 2 * B[:, None, 1] + B[:, None, 0]
    A1 = B[:, None, 3] - 2 * B[:, None, 2] + B[:, None, 1]
    return np.asarray(6.0 * ((1.0 - t) * A0 + t * A1))


def split(B: FloatArray, t0: float, t1: float) -> FloatArray:
    """The sub-piece of one Bézier B (4, d) on [t0, t1] (de Casteljau, twice)."""

    def left(P: FloatArray, t: float) -> FloatArray:
        a, b, c = P[0] + t * (P[1] - P[0]), P[1] + t * (P[2] - P[1]), P[2] + t * (P[3] - P[2])
        d, e = a + t * (b - a), b + t * (c - b)
        return np.array([P[0], a, d, d + t * (e - d)])

    def right(P: FloatArray, t: float) -> FloatArray:
        return left(P[::-1], 1.0 - t)[::-1]

    R = right(B, t0)
    return left(R, (t1 - t0) / (1.0 - t0)) if t0 < 1.0 else R


def lines(P: FloatArray) -> FloatArray:
    """Straight pieces P[i] -> P[i+1] as cubic Béziers, (len(P) - 1, 4, d)."""
    A, D = P[:-1], P[1:] - P[:-1]
    return np.stack([A, A + D / 3.0, A + 2.0 * D / 3.0, P[1:]], axis=1)


def power_to_bezier(c: FloatArray, dx: FloatArray) -> FloatArray:
    """Bézier pieces (K, 4, d) of a piecewise cubic c (4, K, d): highest power first, variable in [0, dx]."""
    d = dx[:, None]
    a3, a2, a1, a0 = c[0] * d**3, c[1] * d**2, c[2] * d, c[3]
    return np.stack([a0, a0 + a1 / 3.0, a0 + (2.0 * a1 + a2) / 3.0, a0 + a1 + a2 + a3], axis=1)


def end_tangents(B: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Unit tangents at the start and at the end of each piece, (K, d) each.

    A control point may sit on its end point (B'(0) = 0): the direction is then
    that of the next distinct control point, as SVG renderers do.
    """
    start = B[:, 1] - B[:, 0]
    end = B[:, 3] - B[:, 2]
    for k in (2, 3):
        small = np.linalg.norm(start, axis=1) < 1e-12
        start[small] = B[small, k] - B[small, 0]
        small = np.linalg.norm(end, axis=1) < 1e-12
        end[small] = B[small, 3] - B[small, 3 - k]
    return _unit(start), _unit(end)


def _unit(v: FloatArray) -> FloatArray:
    return np.asarray(v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-300))


def _cross_norm(a: FloatArray, b: FloatArray) -> FloatArray:
    """|a × b| row by row, for 2-D or 3-D vectors."""
    if a.shape[-1] == 2:
        return np.asarray(np.abs(a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]))
    return np.asarray(np.linalg.norm(np.cross(a, b), axis=-1))


def _angle(a: FloatArray, b: FloatArray) -> FloatArray:
    """Angle [rad] between unit vectors, row by row (atan2: accurate near 0 and π)."""
    return np.asarray(np.arctan2(_cross_norm(a, b), np.sum(a * b, axis=-1)))


# ---------------------------------------------------------------- arc length
def piece_lengths(B: FloatArray) -> FloatArray:
    """Arc length of each piece [m], (K,): 8-point Gauss-Legendre on each half of [0, 1]."""
    t = np.concatenate([0.5 * _GL_X, 0.5 + 0.5 * _GL_X])
    w = np.concatenate([_GL_W, _GL_W]) * 0.5
    speed = np.linalg.norm(bezier_derivative(B, np.broadcast_to(t, (len(B), t.size))), axis=-1)
    return np.asarray(speed @ w)


def invert_length(B: FloatArray, sigma: FloatArray, length: FloatArray) -> FloatArray:
    """Parameters t (n,) at which pieces B (n, 4, d) have arc length ``sigma`` (n,) from their start.

    Newton on ∫₀ᵗ |B'| dτ − σ (8-point Gauss-Legendre on [0, t]), kept in [0, 1].
    """
    t = np.clip(sigma / np.maximum(length, 1e-300), 0.0, 1.0)
    for _ in range(12):
        tt = t[:, None] * _GL_X[None, :]
        arc = (np.linalg.norm(bezier_derivative(B, tt), axis=-1) @ _GL_W) * t
        speed = np.linalg.norm(bezier_derivative(B, t[:, None])[:, 0], axis=-1)
        step = (arc - sigma) / np.maximum(speed, 1e-12)
        t = np.clip(t - step, 0.0, 1.0)
        if np.max(np.abs(step)) < 1e-14:
            break
    return t


# ---------------------------------------------------------------- curves through points
def through_points(P: FloatArray, closed: bool, smoothing: float) -> FloatArray:
    """Cubic Bézier pieces of a spline through (``smoothing`` = 0) or near the points P (N, d).

    The parameter is the chord length. Interpolation: a C² cubic spline
    (``scipy.interpolate.CubicSpline``), periodic for a closed curve, with zero
    curvature at the ends of an open one. Smoothing: FITPACK's parametric
    smoothing spline (``scipy.interpolate.splprep``, periodic if closed) with
    s = N·smoothing², i.e. an RMS distance of about ``smoothing`` [m] from the points.
    """
    si = interpolate()
    CubicSpline, PPoly, splprep = si.CubicSpline, si.PPoly, si.splprep
    Q = np.vstack([P, P[:1]]) if closed else P
    x = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(Q, axis=0), axis=1))])
    if smoothing == 0.0:
        cs = CubicSpline(x, Q, bc_type="periodic" if closed else "natural")
        return power_to_bezier(np.asarray(cs.c), np.diff(x))
    if len(P) < 4:
        raise InputError(f"smoothing needs at least 4 points, got {len(P)}", "smoothing")
    tck, _ = splprep(list(Q.T), u=x, s=len(P) * smoothing**2, k=3, per=int(closed), quiet=1)
    knots, coefs, k = tck
    pp = [PPoly.from_spline((knots, c, k)) for c in coefs]
    br = pp[0].x
    keep = (br[:-1] >= x[0] - 1e-12) & (br[1:] <= x[-1] + 1e-12) & (np.diff(br) > 1e-12 * x[-1])
    c = np.stack([p.c[:, keep] for p in pp], axis=-1)
    B = power_to_bezier(c, np.diff(br)[keep])
    size = float(np.max(np.ptp(P, axis=0)))
    got = float(np.max(np.ptp(B.reshape(-1, B.shape[2]), axis=0))) if len(B) else 0.0
    if not got > 1e-2 * size:  # NaN too
        raise InputError(
            f"smoothing = {smoothing:g} m is too large for points {size:.3g} m across: the smoothing "
            f"spline shrinks to {got:.3g} m (give an RMS distance well below the points' size)",
            "smoothing",
        )
    return B


# ---------------------------------------------------------------- corners
def _arc_pieces(
    A: FloatArray, d1: FloatArray, d2: FloatArray, radius: float, theta: float
) -> list[FloatArray]:
    """Bézier pieces of the circular arc of ``radius`` leaving A along d1 and turning by theta towards d2."""
    n = _unit(d2 - (d2 @ d1) * d1)
    C = A + radius * n
    e1, e2 = -n, d1  # p(φ) = C + R(cos φ e1 + sin φ e2): p(0) = A, p'(0) ∥ d1
    m = max(1, math.ceil(theta / _ARC_PIECE - 1e-9))
    phi = theta / m
    lam = 4.0 / 3.0 * math.tan(phi / 4.0) * radius
    out = []
    for i in range(m):
        a, b = i * phi, (i + 1) * phi
        p0 = C + radius * (math.cos(a) * e1 + math.sin(a) * e2)
        p3 = C + radius * (math.cos(b) * e1 + math.sin(b) * e2)
        t0 = -math.sin(a) * e1 + math.cos(a) * e2
        t3 = -math.sin(b) * e1 + math.cos(b) * e2
        out.append(np.array([p0, p0 + lam * t0, p3 - lam * t3, p3]))
    return out


def _hermite_fillet(A: FloatArray, tA: FloatArray, B: FloatArray, tB: FloatArray) -> FloatArray:
    """One Bézier from A (tangent tA) to B (tangent tB), shaped like the arc of a symmetric corner."""
    phi = float(_angle(tA[None], tB[None])[0])
    chord = float(np.linalg.norm(B - A))
    if phi < 1e-9:
        return lines(np.array([A, B]))[0]
    lam = 4.0 / 3.0 * math.tan(phi / 4.0) * chord / (2.0 * math.sin(phi / 2.0))
    return np.array([A, A + lam * tA, B - lam * tB, B])


def corner_angles(B: FloatArray, closed: bool) -> FloatArray:
    """Turning angle [rad] from the end of each piece to the next, (K,) (0 at the end of an open chain)."""
    t_start, t_end = end_tangents(B)
    ang = _angle(t_end, np.roll(t_start, -1, axis=0))
    if not closed:
        ang[-1] = 0.0
    return ang


def round_corners(B: FloatArray, is_line: FloatArray, closed: bool, radius: float) -> FloatArray:
    """Replace every corner of the chain by a fillet of ``radius`` [m] tangent to both sides.

    At a corner turning by θ, each side is cut back by a = R tan(θ/2) of arc
    length and the gap bridged by a circular arc of radius R (exact, as
    Béziers of at most 30°) between two straight sides, or by a tangent Bézier
    shaped like that arc where a side is curved.

    Raises:
        InputError: a side is too short for the fillets at its two ends, or a
            corner turns back on itself (180°).
    """
    K = len(B)
    theta = corner_angles(B, closed)
    corner = theta > CORNER_ANGLE
    if np.any(theta[corner] > math.pi - 1e-6):
        k = int(np.flatnonzero(theta > math.pi - 1e-6)[0])
        raise InputError(
            f"the path turns back on itself at the end of piece {k}: a 180° corner cannot be rounded",
            "corner_radius",
        )
    cut = np.where(corner, radius * np.tan(0.5 * theta), 0.0)  # cut[k]: at the end of k and the start of k+1
    before = np.roll(cut, 1) if closed else np.concatenate([[0.0], cut[:-1]])
    length = piece_lengths(B)
    need = before + cut
    bad = need > length * (1.0 + 1e-9)
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        fit = radius * length[k] / need[k]
        raise InputError(
            f"corner_radius = {radius:g} m is too large: rounding the corners at both ends of side {k} "
            f"needs {need[k]:.4g} m of it, and it is {length[k]:.4g} m long (at most {fit:.4g} m fits there)",
            "corner_radius",
        )
    t0 = invert_length(B, before, length)
    t1 = invert_length(B, length - cut, length)
    _, t_end = end_tangents(B)
    t_start, _ = end_tangents(B)
    out: list[FloatArray] = []
    for k in range(K):
        if length[k] - need[k] > 1e-12:  # what is left of the side (nothing if its fillets meet)
            out.append(split(B[k], float(t0[k]), float(t1[k])))
        if not corner[k]:
            continue
        j = (k + 1) % K
        A = bezier_point(B[k : k + 1], t1[k : k + 1, None])[0, 0]
        Bp = bezier_point(B[j : j + 1], t0[j : j + 1, None])[0, 0]
        if is_line[k] and is_line[j]:
            out.extend(_arc_pieces(A, t_end[k], t_start[j], radius, float(theta[k])))
        else:
            dA = _unit(bezier_derivative(B[k : k + 1], t1[k : k + 1, None])[0, 0])
            dB = _unit(bezier_derivative(B[j : j + 1], t0[j : j + 1, None])[0, 0])
            out.append(_hermite_fillet(A, dA, Bp, dB))
    return np.array(out)


# ---------------------------------------------------------------- the arc-length spline
@dataclass
class Track:
    """The curve as a C² cubic spline of arc length on a uniform grid.

    Attributes:
        closed: periodic (closed) or with straight extensions (open).
        length: L, arc length of the contour itself [m].
        lo: arc length at the first grid node [m] (−E for an open contour's
            extension of length E, 0 if closed).
        h: grid spacing [m]; the grid has M = len(coef[0]) segments.
        coef: (4, M, d) power-basis coefficients, highest first, of the local
            variable τ = u − (lo + i h) ∈ [0, h] on segment i.
        nodes: (M + 1, d) the curve at the grid nodes [m].
    """

    closed: bool
    length: float
    lo: float
    h: float
    coef: FloatArray
    nodes: FloatArray

    @property
    def segments(self) -> int:
        """M, the number of spline segments."""
        return int(self.coef.shape[1])

    @property
    def hi(self) -> float:
        """Arc length at the last grid node [m]."""
        return self.lo + self.h * self.segments

    def grid(self) -> FloatArray:
        """The arc length of each node [m], (M + 1,)."""
        return np.asarray(self.lo + self.h * np.arange(self.segments + 1), dtype=float)

    def evaluate(self, u: FloatArray, order: int = 0) -> FloatArray:
        """The ``order``-th derivative with respect to u (0, 1, 2) at arc lengths u (n,) -> (n, d)."""
        u = np.asarray(u, dtype=float)
        i = np.clip(((u - self.lo) / self.h).astype(int), 0, self.segments - 1)
        tau = (u - self.lo - i * self.h)[:, None]
        a, b, c, d = (self.coef[k][i] for k in range(4))
        if order == 0:
            return np.asarray(((a * tau + b) * tau + c) * tau + d)
        if order == 1:
            return np.asarray((3.0 * a * tau + 2.0 * b) * tau + c)
        return np.asarray(6.0 * a * tau + 2.0 * b)


def build_track(B: FloatArray, closed: bool, extension: float) -> Track:
    """Sample the chain B at uniform arc length and interpolate: the :class:`Track`.

    Open chains are extended at both ends by straight lines of ``extension``
    [m] along the end tangents (the field's stop at the end point lives there);
    the spline is clamped to those tangents, so it is exactly straight far out.
    The spacing resolves the tightest curvature of the chain (at most a tenth
    of its smallest radius of curvature, 2 mm, L/32).
    """
    CubicSpline = interpolate().CubicSpline
    length = piece_lengths(B)
    L = float(length.sum())
    tt = np.broadcast_to(_GL_X, (len(B), _GL_X.size))
    d1, d2 = bezier_derivative(B, tt), bezier_second(B, tt)
    kappa = _curvature(d1.reshape(-1, B.shape[2]), d2.reshape(-1, B.shape[2]))
    h_max = min(2e-3, L / MIN_SEGMENTS, _H_PER_RADIUS / max(float(np.max(kappa)), 1e-12))
    lo, span = (0.0, L) if closed else (-extension, L + 2.0 * extension)
    M = int(min(max(math.ceil(span / h_max), MIN_SEGMENTS), MAX_SEGMENTS))
    h = span / M
    u = lo + h * np.arange(M + 1)
    P = np.empty((M + 1, B.shape[2]))
    inside = (u >= 0.0) & (u <= L)
    cum = np.concatenate([[0.0], np.cumsum(length)])
    k = np.clip(np.searchsorted(cum, u[inside], side="right") - 1, 0, len(B) - 1)
    sigma = u[inside] - cum[k]
    t = invert_length(B[k], sigma, length[k])
    P[inside] = bezier_point(B[k], t[:, None])[:, 0]
    t_start, _ = end_tangents(B[:1])
    _, t_end = end_tangents(B[-1:])
    if closed:
        P[-1] = P[0]
        cs = CubicSpline(u, P, bc_type="periodic")
    else:
        before, after = u < 0.0, u > L
        P[before] = B[0, 0] + u[before, None] * t_start[0]
        P[after] = B[-1, 3] + (u[after, None] - L) * t_end[0]
        cs = CubicSpline(u, P, bc_type=((1, t_start[0]), (1, t_end[0])))
    return Track(closed=closed, length=L, lo=lo, h=h, coef=np.asarray(cs.c), nodes=P)


def _curvature(d1: FloatArray, d2: FloatArray) -> FloatArray:
    """|p' × p''| / |p'|³ row by row (2-D or 3-D) [1/m]."""
    return np.asarray(_cross_norm(d1, d2) / np.maximum(np.linalg.norm(d1, axis=1), 1e-300) ** 3)


def track_curvature(track: Track, u: FloatArray) -> FloatArray:
    """Curvature κ [1/m] of the track at arc lengths u (n,)."""
    return _curvature(track.evaluate(u, 1), track.evaluate(u, 2))


def golden_min(f: Callable[[float], float], a: float, b: float, iterations: int = 60) -> float:
    """The minimiser of a unimodal f on [a, b] by golden-section search (to (0.618)^iterations of b − a)."""
    gr = 0.5 * (math.sqrt(5.0) - 1.0)
    x1, x2 = b - gr * (b - a), a + gr * (b - a)
    f1, f2 = f(x1), f(x2)
    for _ in range(iterations):
        if f1 < f2:
            b, x2, f2 = x2, x1, f1
            x1 = b - gr * (b - a)
            f1 = f(x1)
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + gr * (b - a)
            f2 = f(x2)
    return 0.5 * (a + b)


# ---------------------------------------------------------------- the tube and self-intersections
def tube_radius(track: Track, samples: int = 1500) -> float:
    """The tube: TUBE_FACTOR × an estimate of the curve's reach [m].

    The reach is the largest r such that every point closer than r to the
    curve has a unique closest point: the smaller of the smallest radius of
    curvature and half the narrowest gap between two parts of the curve (the
    distance to the medial axis). Estimated with Federer's formula,
    inf |b − a|² / (2 dist(b − a, T_a)) over pairs of points a ≠ b of the
    curve (T_a the tangent line at a; at the free end of an open curve, the
    half-line into it), on ``samples`` points, together with the exact
    curvature of the spline at every node and segment midpoint.
    """
    M = track.segments
    uu = np.asarray(track.lo + 0.5 * track.h * np.arange(2 * M + 1), dtype=float)
    kmax = float(np.max(track_curvature(track, uu)))
    idx = np.unique(np.linspace(0, M, min(samples, M + 1)).round().astype(int))
    if track.closed:
        idx = idx[idx < M]
    u = track.lo + track.h * idx
    A = track.evaluate(u)
    T = _unit(track.evaluate(u, 1))
    best = math.inf
    ends = np.zeros(len(u), dtype=int)
    if not track.closed:
        ends[0], ends[-1] = -1, 1  # outward direction at the free ends is ∓T
    for s in range(0, len(u), 256):
        D = A[None, :, :] - A[s : s + 256, None, :]  # b − a, rows a
        along = np.einsum("ijk,ik->ij", D, T[s : s + 256])
        dist2 = np.einsum("ijk,ijk->ij", D, D)
        perp2 = np.maximum(dist2 - along**2, 0.0)
        e = ends[s : s + 256, None]
        ahead = (e != 0) & (along * e > 0.0)  # b beyond a free end: T_a is a half-line
        perp2 = np.where(ahead, dist2, perp2)
        with np.errstate(divide="ignore", invalid="ignore"):
            r = dist2 / (2.0 * np.sqrt(perp2))
        r[dist2 <= 0.0] = np.inf
        best = min(best, float(np.nanmin(r)))
    return TUBE_FACTOR * min(best, 1.0 / max(kmax, 1e-12))


def crossing(P: FloatArray, closed: bool) -> tuple[int, int] | None:
    """The first pair of non-adjacent segments of the planar polyline P (n, 2) that cross, or None."""
    A, B = P[:-1], P[1:]
    if closed:
        A, B = P, np.roll(P, -1, axis=0)
    n = len(A)
    D = B - A
    for s in range(0, n, 512):
        a, d = A[s : s + 512, None, :], D[s : s + 512, None, :]

        def cross(u: FloatArray, v: FloatArray) -> FloatArray:
            return np.asarray(u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0])

        o1 = cross(d, A[None] - a)
        o2 = cross(d, B[None] - a)
        o3 = cross(D[None], a - A[None])
        o4 = cross(D[None], a + d - A[None])
        hit = (o1 * o2 < 0.0) & (o3 * o4 < 0.0)
        i, j = np.nonzero(hit)
        i = i + s
        gap = np.abs(i - j)
        ok = gap > 1
        if closed:
            ok &= gap < n - 1
        if np.any(ok):
            k = int(np.flatnonzero(ok)[0])
            return int(min(i[k], j[k])), int(max(i[k], j[k]))
    return None
