"""A contour from data (points, a polyline with rounded corners, an SVG path) as a task field.

The field follows (28) with the closest point of the curve in place of the
level set f(y) = 0: with s* the arc length of the point p(s*) of the curve
closest to y, r = y − p(s*), d = |r| and t the unit tangent there,

    ν(y) = −k(d) r + c(s*) w(d) t,   k(d) = k0 / √(d² + δ²),   w(d) = exp(−d²/ℓ²),

so the approach speed k(d) d stays below k0 (as the k0* of (28)), the gain near
the curve is k0/δ (``gain``), the speed along the curve is the profile c(s)
[m/s] the user gives (the task and the speed at which it is performed are
decoupled, as the paper's introduction says), and the circulation fades away
from the curve over ℓ (``decay``).

Dν is exact: the closest point moves with y as ds*/dy = p′ / (|p′|² − r·p″),
from differentiating the optimality condition (y − p(s*))·p′(s*) = 0, so
β = Dϑ·q̇ of (3) for a mapped contour needs no finite differences. The curve
itself is a C² cubic spline of arc length (:mod:`vfc_pin.fields._spline`, with
scipy's ``CubicSpline``, ``splprep`` and ``PchipInterpolator``).

SVG files are read with svgelements rather than svgpathtools
(:mod:`vfc_pin.fields._svg` compares them): both parse path data, but
svgelements is a dependency-free module that reads whole documents as a
renderer does (group and element transforms applied, ``<use>``, styles, the
basic shapes as paths, arcs as exact-enough cubic Béziers), while
svgpathtools' ``svg2paths`` ignores group transforms and brings scipy and
svgwrite for analysis tools a contour does not need.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._checks import FloatArray, choice, flag, positive_scalar, vector
from .._compiled import law
from ..exceptions import InputError, NonFiniteError, ShapeError
from . import _contour_inputs as _inputs
from . import _spline
from ._closest_point import ClosestPoint
from ._contour_inputs import Speed
from ._trace import point_count
from .base import TaskField


@law
def contour_field(
    f: FloatArray,
    y0: float,
    y1: float,
    y2: float,
    k0: float,
    delta2: float,
    il2: float,
    nu: FloatArray,
    D: FloatArray,
) -> None:
    """ν [m/s] and Dν [1/s] of :class:`Contour` at y from its foot f (14 floats), into nu, D.

    r = y − p, t̂ = p′/|p′|, e = f's 1/(|p′|² − r·p″), φ = k0/√(d² + δ²)
    (δ² = ``delta2``), ψ = φ/(d² + δ²), w = exp(−d²/ℓ²) (1/ℓ² = ``il2``):
    ν = −φ r + c w t̂ and Dν = −φ I + a p′ᵀ + b rᵀ with
    a = e (φ p′ + w c′ t̂ + (c w/|p′|)(p″ − (t̂·p″) t̂)), b = ψ r − (2 c w/ℓ²) t̂.
    2-D (nu of size 2) or 3-D. The field's one (compiled) body.
    """
    px, py, pz, tx, ty, tz, qx, qy, qz = f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[8], f[9]
    c, cu, e, d2 = f[10], f[11], f[12], f[13]
    rx, ry, rz = y0 - px, y1 - py, y2 - pz
    dd = d2 + delta2
    phi = k0 / np.sqrt(dd)
    psi = phi / dd
    w = np.exp(-d2 * il2)
    na = 1.0 / np.sqrt(tx * tx + ty * ty + tz * tz)
    ux, uy, uz = tx * na, ty * na, tz * na
    cw = c * w
    tq = ux * qx + uy * qy + uz * qz
    g1, g2, g3 = phi * e, w * cu * e, cw * e * na
    a = (
        g1 * tx + g2 * ux + g3 * (qx - tq * ux),
        g1 * ty + g2 * uy + g3 * (qy - tq * uy),
        g1 * tz + g2 * uz + g3 * (qz - tq * uz),
    )
    k = 2.0 * cw * il2
    b = (psi * rx - k * ux, psi * ry - k * uy, psi * rz - k * uz)
    t, r, u = (tx, ty, tz), (rx, ry, rz), (ux, uy, uz)
    m = nu.shape[0]
    for i in range(m):
        nu[i] = cw * u[i] - phi * r[i]
        for j in range(m):
            D[i, j] = a[i] * t[j] + b[i] * r[j] - (phi if i == j else 0.0)


class Contour(TaskField):
    """A curve from data as an attracting path: approach it, follow it at c(s), stop at the end if open.

    ν(y) = −k(d) (y − p(s*)) + c(s*) w(d) t(s*) with k(d) = k0/√(d² + δ²),
    δ = k0/gain, w(d) = exp(−d²/decay²) (module docstring), and its exact
    Jacobian Dν (ds*/dy = p′/(|p′|² − r·p″)). Build one with
    :meth:`from_points` or :meth:`from_svg`, or from cubic Bézier pieces.

    **The closest point** s* is found by Newton's method on
    (y − p(s))·p′(s) = 0, warm-started from the previous call's s*: O(1) per
    controller sample however long the contour. Where the result lies inside
    the *tube* (d < :attr:`tube`, 0.8 × the curve's reach: its smallest radius
    of curvature and half its narrowest gap, estimated when it is built) it is
    the unique closest point, so the field does not depend on the history of
    calls. Outside the tube, or when Newton fails or the point jumped, a global
    search over the spline's nodes (O(M)) finds it.

    **The medial axis.** Points equidistant from two parts of the curve (the
    centre of a circle, the bisector inside a corner) have two closest points:
    there s* jumps, ν jumps from one foot point to the other and Dν is not
    defined. Inside the tube s*, ν and Dν are continuous (C² spline, k and w
    smooth in d²), on the curve itself too (no kink, unlike |f| in (28)).

    **Open paths** approach, follow and stop: over the last ``stop_distance``
    the profile is multiplied by sin(π/2 · (L − s)/stop_distance), which brings
    c to 0 at the end point s = L linearly (so the arc length converges
    exponentially, time constant 2·stop_distance/(π c(L))); the path goes on
    past both ends as straight lines of 2·stop_distance where c stays c(0)
    before the start and turns negative after the end (down to −c(L)), so the
    end point is an attractor of the field, blended smoothly (C¹ profile).
    :meth:`distance` measures to the path itself, without these lines.

    Args:
        beziers: (K, 4, dim) control points of a chain of cubic Bézier pieces
            [m], dim 2 or 3, each starting where the previous one ends.
        closed: the chain is a loop (its end is its start).
        speed: c [m/s] along the curve, > 0: a number or a callable of arc
            length s [m] (called with an array, or a float if that fails);
            sampled at the spline's nodes and interpolated (PCHIP: C¹, never
            overshooting). Closed contours need c(0) = c(L).
        k0: bound on the approach speed [m/s].
        gain: k0/δ, the normal gain on the curve [1/s].
        decay: ℓ, distance over which the circulation fades [m].
        stop_distance: open paths: length of the final slow-down [m]
            (default min(0.02, L/4)); at most L/2.
        reverse: travel the chain backwards.
        name: shown by ``repr``.

    Attributes:
        dim: 2 or 3.
        closed: loop or open path.
        length: L, arc length [m].
        tube: radius of the tube of validity [m].
        track: the arc-length spline (:class:`vfc_pin.fields._spline.Track`).

    Example:
        A square with rounded corners, travelled at 5 cm/s::

            square = vfc.fields.Contour.from_points(
                [(0.2, 0.2), (0.4, 0.2), (0.4, 0.4), (0.2, 0.4)], corner_radius=0.03, speed=0.05)
            nu, Dnu = square.velocity_and_jacobian(np.array([0.3, 0.19]))
    """

    def __init__(
        self,
        beziers: Any,
        closed: bool = True,
        *,
        speed: Speed = 0.05,
        k0: float = 0.1,
        gain: float = 5.0,
        decay: float = 0.05,
        stop_distance: float | None = None,
        reverse: bool = False,
        name: str | None = None,
    ) -> None:
        """Check the pieces and constants, build the arc-length spline, its tube and the speed profile."""
        closed = flag(closed, "closed")
        B = _inputs.check_beziers(beziers, closed)
        if flag(reverse, "reverse"):
            B = np.ascontiguousarray(B[::-1, ::-1])
        self.closed = closed
        self.dim = int(B.shape[2])
        self.k0 = positive_scalar(k0, "k0", "m/s")
        self.gain = positive_scalar(gain, "gain", "1/s")
        self.decay = positive_scalar(decay, "decay", "m")
        self.name = name
        L = float(np.sum(_spline.piece_lengths(B)))
        if self.closed:
            self.stop_distance = 0.0
        else:
            stop = (
                min(0.02, L / 4.0)
                if stop_distance is None
                else positive_scalar(stop_distance, "stop_distance", "m")
            )
            if stop > L / 2.0:
                raise InputError(
                    f"stop_distance must be at most half the path's length ({L / 2:.4g} m), got {stop:g} m",
                    "stop_distance",
                )
            self.stop_distance = stop
        self.track = _spline.build_track(B, self.closed, 2.0 * self.stop_distance)
        self.length = self.track.length
        _inputs.check_simple(self.track, self.dim)
        self.tube = _spline.tube_radius(self.track)
        size = float(np.max(np.ptp(self.track.nodes, axis=0)))
        if self.tube < 1e-6 * size:
            what, arg = _inputs.blamed()
            raise InputError(
                f"{what}: the contour's tube is only {self.tube:.3g} m for a contour {size:.3g} m across: "
                "it has a cusp or comes back onto itself",
                arg,
            )
        self.beziers = B
        self._set_speed(speed)

    # ------------------------------------------------------------ constructors
    @classmethod
    def from_points(
        cls,
        points: Any,
        closed: bool = True,
        speed: Speed = 0.05,
        corner_radius: float = 0.0,
        smoothing: float = 0.0,
        *,
        plane: Any = None,
        **kw: Any,
    ) -> Contour:
        """A contour through or near points (N, 2) or (N, 3) [m]: a CAD polyline, a demonstration, a CSV file.

        For a CSV file, read it first: ``Contour.from_points(np.loadtxt("path.csv", delimiter=","))``.

        Arc length s = 0 is at the first point (with ``corner_radius``, where
        the first side leaves the first corner's rounding).

        Args:
            points: the points in order; for a closed contour the first need
                not be repeated at the end (a repeated one is dropped).
            closed: a loop (at least 3 points) or an open path (at least 2).
            speed: c [m/s], a number or a callable of arc length (class docstring).
            corner_radius: > 0: the points are the vertices of a polygon whose
                corners are rounded by circular arcs of this radius [m], the
                sides kept straight. 0: a C² cubic spline through the points.
            smoothing: > 0: a smoothing spline that passes within about this
                RMS distance [m] of the points (noisy data); not together with
                ``corner_radius``.
            plane: place planar (N, 2) points in 3-D: ``(origin, normal)`` or
                ``(origin, axis_1, axis_2)``; the point (a, b) goes to
                origin + a·e1 + b·e2. With a normal only, e2 is the projection
                of the world z axis onto the plane (world y if the plane is
                horizontal) and e1 = e2 × normal, so a drawing stays upright.
            **kw: ``k0``, ``gain``, ``decay``, ``stop_distance``, ``reverse``,
                ``name`` of the class.

        Raises:
            InputError: too few points, NaN, repeated consecutive points, a
                path that crosses itself, a corner radius that does not fit,
                bad speed or constants.
        """
        closed = flag(closed, "closed")
        P = _inputs.check_points(points, closed, plane is not None)
        R = positive_scalar(corner_radius, "corner_radius", "m", allow_zero=True)
        sm = positive_scalar(smoothing, "smoothing", "m", allow_zero=True)
        if R > 0.0 and sm > 0.0:
            raise InputError(
                "give corner_radius (a polygon with rounded corners) or smoothing (a spline near the "
                "points), not both",
                "smoothing",
            )
        if R > 0.0:
            B = _spline.lines(np.vstack([P, P[:1]]) if closed else P)
            B = _spline.round_corners(B, np.ones(len(B), dtype=bool), closed, R)
            label = f"points (with corner_radius = {R:g} m)"
        else:
            B = _spline.through_points(P, closed, sm)
            label = f"points (smoothed with smoothing = {sm:g} m)" if sm > 0.0 else "points"
        with _inputs.source("points", label):
            return cls(_inputs.place(B, plane), closed, speed=speed, **kw)

    @classmethod
    def from_svg(
        cls,
        path_or_text: Any,
        scale: float = 0.001,
        plane: Any = None,
        *,
        units: str = "user",
        id: str | None = None,
        subpath: int | None = None,
        center: Any = None,
        closed: bool | None = None,
        corner_radius: float = 0.0,
        smoothing: float = 0.0,
        speed: Speed = 0.05,
        **kw: Any,
    ) -> Contour:
        """A contour from an SVG path or shape (a file path or the SVG text), read with svgelements.

        ``scale`` is metres per user unit of the document, the numbers in its
        path data and in its ``viewBox``: on a page that a drawing program saved
        in millimetres (``width="210mm" viewBox="0 0 210 297"``), a 50 mm shape
        with ``scale=0.004`` is 0.2 m, and ``scale=0.001`` gives the drawn size.
        With ``units="mm"`` (or ``"cm"``, ``"in"``, ``"pt"``, ``"px"``, ``"m"``)
        ``scale`` is metres per that unit of the printed page instead, from the
        root's ``width``/``height`` and ``viewBox`` at 96 px per inch
        (``units="m", scale=1`` is the size as printed). The y axis is turned up:
        the SVG point (x, y) is (scale·x, −scale·y) in the contour's plane, then
        placed by ``plane`` as in :meth:`from_points`. Transforms of groups and
        elements, relative commands, arcs and the basic shapes (``<rect rx>``,
        ``<circle>``, ``<ellipse>``, ``<polygon>``, ...) are read as a renderer
        reads them.

        A cusp, where the path reverses on the spot (a 180° turn, as at the dip
        of a heart drawn from two arcs), is refused with its point and what to
        change in the drawing: a contour is followed at speed.

        Args:
            path_or_text: an ``.svg`` file, or the document's text.
            scale: metres per user unit (per ``units``), > 0.
            plane: None (a 2-D contour) or ``(origin, normal)`` /
                ``(origin, axis_1, axis_2)``: the plane in 3-D.
            units: "user" (default: the document's user units), or a unit of the
                printed page: "px" (CSS pixels, 1/96 in), "pt", "mm", "cm", "in", "m".
            id: the ``id`` of the path, shape or group to read (a group: the
                shapes in it); None: the whole document.
            subpath: which subpath (in document order, within ``id``) when there are several.
            center: translate the drawing so that the centre of its bounding
                box is here, (2,) [m] in the plane's coordinates (None: keep
                the SVG's own origin at the plane's origin).
            closed: default: closed if the subpath ends with ``Z`` or at its start.
            corner_radius: round the path's corners (where its tangent jumps)
                with arcs of this radius [m]; a path with corners needs it.
            smoothing: > 0: smooth the path (an RMS deviation [m]).
            speed: c [m/s] (class docstring).
            **kw: the class's other keywords.

        Raises:
            OptionalDependencyError: svgelements is missing (``pip install 'vfc_pin[contour]'``).
            InputError: no such file, not SVG, no path in it, no element with that
                ``id`` (the ids are listed), several subpaths and no ``subpath``,
                a cusp, corners without ``corner_radius``, bad scale or units;
                ``<!ENTITY>`` declarations, elements nested deeper than
                ``vfc_pin.fields._svg.MAX_DEPTH``, radii or sizes <= 0, non-finite or
                overflowing numbers or malformed transforms (the element and attribute
                named), scaled coordinates beyond ±1e6 m, what svgelements cannot read.
        """
        from ._svg import UNITS, chain, read_svg

        scale = positive_scalar(scale, "scale", "m per SVG unit")
        units = choice(units, UNITS, "units")
        closed = None if closed is None else flag(closed, "closed")
        drawing = read_svg(path_or_text, id)
        B, loop, label = chain(drawing, subpath, scale, units, center, closed, corner_radius, smoothing)
        with _inputs.source("path_or_text", label):
            return cls(_inputs.place(B, plane), loop, speed=speed, **kw)

    # ------------------------------------------------------------ construction helpers
    def _set_speed(self, speed: Speed) -> None:
        """Sample c(s) at the nodes, add the open path's stop, and build the hot-path table."""
        PchipInterpolator = _spline.interpolate().PchipInterpolator
        tr, L = self.track, self.length
        u = tr.grid()
        c = _inputs.speed_values(speed, np.clip(u, 0.0, L))
        if self.closed:
            if abs(c[0] - c[-1]) > 1e-6 * float(np.max(c)):
                raise InputError(
                    f"speed must be periodic on a closed contour: speed(0) = {c[0]:.6g}, "
                    f"speed(L = {L:.6g} m) = {c[-1]:.6g} m/s",
                    "speed",
                )
            c[-1] = c[0]
            uu = np.concatenate([u[-3:-1] - L, u, u[1:3] + L])
            cc = np.concatenate([c[-3:-1], c, c[1:3]])
            coef = PchipInterpolator(uu, cc).c[:, 2:-2]
        else:
            x = np.clip((L - u) / self.stop_distance, -1.0, 1.0)
            coef = PchipInterpolator(u, c * np.sin(0.5 * math.pi * x)).c
        self._speed_coef = np.asarray(coef)
        self._closest = ClosestPoint(tr, self._speed_coef, self.closed, self.tube)
        self._delta2 = (self.k0 / self.gain) ** 2
        self._il2 = 1.0 / self.decay**2
        self._cache: np.ndarray | None = None

    def with_speed(self, speed: Speed) -> Contour:
        """The same curve with another speed profile c(s) [m/s] (e.g. one that uses :meth:`curvature`)."""
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__)
        new._set_speed(speed)
        return new

    # ------------------------------------------------------------ the field
    def velocity_and_jacobian(self, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(ν [m/s], Dν [1/s]) at y [m] (class docstring), the closest point warm-started.

        With r = y − p, t̂ = p′/|p′|, e = 1/(|p′|² − r·p″) (0 where s* is
        held at an end of an open path's extension), φ = k0/√(d² + δ²),
        ψ = φ/(d² + δ²), w = exp(−d²/ℓ²):
        ν = −φ r + c w t̂ and Dν = −φ I + a p′ᵀ + b rᵀ, with
        a = e (φ p′ + w c′ t̂ + (c w/|p′|)(p″ − (t̂·p″) t̂)) and
        b = ψ r − (2 c w/ℓ²) t̂ (from D(−φ r) = −φ(I − e p′p′ᵀ) + ψ r rᵀ,
        Dw = −(2w/ℓ²) r, ds*/dy = e p′ and Dt̂ = (p″ − (t̂·p″)t̂) e p′ᵀ/|p′|).
        """
        if self.dim == 2:  # (a NaN or absurd y: refused by the closest-point search, naming y)
            y0, y1 = y.tolist()
            y2 = 0.0
        else:
            y0, y1, y2 = y.tolist()
        f = self._closest.foot(self._cache, y0, y1, y2)
        self._cache = f
        m = self.dim
        nu, D = np.empty(m), np.empty((m, m))
        contour_field(f, y0, y1, y2, self.k0, self._delta2, self._il2, nu, D)
        return nu, D

    # ------------------------------------------------------------ geometry for users, plots and metrics
    def project(self, Y: Any) -> tuple[FloatArray, FloatArray]:
        """(s*, d) of each row of Y (n, dim): arc length [m] of the closest point and distance [m].

        On the contour itself (an open path's straight extensions excluded). On
        a closed contour each row starts Newton from the previous row's foot
        (a global search where that does not land inside the tube); it does
        not change the field's own warm start.
        """
        Y = np.asarray(Y, dtype=float)
        if Y.ndim != 2 or Y.shape[1] != self.dim:
            raise ShapeError(
                "Y", (Y.shape[0] if Y.ndim == 2 else -1, self.dim), Y.shape, "(n, dim) task positions"
            )
        if not np.all(np.isfinite(Y)):
            raise NonFiniteError("Y contains NaN or infinity", "Y")
        s, d = np.empty(len(Y)), np.empty(len(Y))
        Y3 = np.hstack([Y, np.zeros((len(Y), 3 - self.dim))])
        cp, prev = self._closest, None
        f: Any
        for i, (y0, y1, y2) in enumerate(Y3.tolist()):
            if self.closed:  # row after row from the last foot, as the field: exact within the tube
                prev = f = cp.foot(prev, y0, y1, y2)
            else:  # (the field's foot may lie on the straight extensions beyond the ends)
                f = cp.search(y0, y1, y2, 0.0, self.length)
            s[i] = f[0] % self.length if self.closed else f[0]
            d[i] = math.sqrt(f[13])
        return s, d

    def distance(self, y: Any) -> float:
        """Distance [m] from y to the contour (the exact closest point)."""
        y = vector(y, self.dim, "y", "(dim,) task position")
        return float(self.project(y[None, :])[1][0])

    def distances(self, Y: Any) -> FloatArray:
        """:meth:`distance` of each row of Y, (n, dim) -> (n,) [m]."""
        return self.project(Y)[1]

    def _arc(self, s: Any) -> FloatArray:
        s = np.atleast_1d(np.asarray(s, dtype=float))
        if not np.all(np.isfinite(s)):
            raise NonFiniteError("s contains NaN or infinity", "s")
        return np.asarray(s % self.length if self.closed else np.clip(s, 0.0, self.length))

    def point(self, s: Any) -> FloatArray:
        """p(s) [m], (n, dim), at arc lengths s [m] (wrapped if closed, clipped to [0, L] if open)."""
        return self.track.evaluate(self._arc(s))

    def tangent(self, s: Any) -> FloatArray:
        """Unit tangent t(s), (n, dim), in the direction of travel."""
        d = self.track.evaluate(self._arc(s), 1)
        return np.asarray(d / np.linalg.norm(d, axis=1, keepdims=True))

    def curvature(self, s: Any) -> FloatArray:
        """κ(s) [1/m], (n,), of the spline (1/radius; 0 on straight sides)."""
        return _spline.track_curvature(self.track, self._arc(s))

    def speed_profile(self, s: Any) -> FloatArray:
        """c(s) [m/s], (n,): the speed the field gives on the curve (an open path's stop included)."""
        u = self._arc(s)
        cp = self._closest
        i = np.clip(((u - cp.lo) * cp.ih).astype(int), 0, cp.M - 1)
        tau = u - cp.lo - i * cp.h
        a, b, c, d = self._speed_coef[:, i]
        return np.asarray(((a * tau + b) * tau + c) * tau + d)

    def curve_points(self, n: int = 200) -> FloatArray:
        """(n, dim) points evenly spaced in arc length: [0, L) if closed, [0, L] if open."""
        n = point_count(n, self.dim)
        if n < 2:
            raise InputError(f"n must be at least 2, got {n}", "n")
        return self.track.evaluate(np.linspace(0.0, self.length, n, endpoint=not self.closed))

    def __repr__(self) -> str:
        """Shape, size and constants."""
        kind = "closed" if self.closed else "open"
        nm = f"{self.name!r}, " if self.name else ""
        return (
            f"Contour({nm}{kind}, dim={self.dim}, length={self.length:.4g} m, tube={self.tube:.3g} m, "
            f"k0={self.k0:g}, gain={self.gain:g}, decay={self.decay:g}, segments={self.track.segments})"
        )
