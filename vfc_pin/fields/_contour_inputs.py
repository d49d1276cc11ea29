"""The checks and conversions of :class:`~vfc_pin.fields.Contour`'s inputs: points, pieces, planes, speeds.

Each raises the project's errors naming the argument, what was expected and
what came (too few points, NaN, repeated points, a path that crosses itself,
a bad plane or speed profile).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from typing import Any

import numpy as np

from .._checks import FloatArray, floats, positive_scalar, vector
from ..exceptions import InputError, NonFiniteError, ShapeError
from . import _spline

Speed = float | Callable[[Any], Any]

#: most points ``from_points`` takes (a 200 s demonstration at 1 kHz; memory grows ~5 kB a point)
MAX_POINTS = 200_000
#: largest |coordinate| [m] of a contour's points or control points (beyond it, squared distances
#: and curvatures lose all precision or overflow)
MAX_COORDINATE = 1e6


def _numbers(x: Any, name: str) -> FloatArray:
    """x as a float array (text, None, complex or ragged input refused), or InputError naming the argument."""
    return floats(x, name, "an array of numbers [m]")


def bounded(P: FloatArray, label: str, argument: str | None = None) -> None:
    """NonFiniteError / InputError unless every coordinate is finite and within ±MAX_COORDINATE."""
    arg = argument or label
    if not np.all(np.isfinite(P)):
        raise NonFiniteError(f"{label} contains NaN or infinity", arg)
    big = float(np.max(np.abs(P))) if P.size else 0.0
    if big > MAX_COORDINATE:
        raise InputError(
            f"{label} has a coordinate of {big:.3g} m; at most {MAX_COORDINATE:g} m is supported "
            "(is a scale or a unit wrong?)",
            arg,
        )


#: gaps between consecutive pieces up to this fraction of the curve's size are closed (rounding of
#: fillets, arcs and transforms); larger ones are an error. Up to CHAIN_EXACT they are left as they are.
CHAIN_SNAP, CHAIN_EXACT = 1e-6, 1e-9

_SOURCE: ContextVar[tuple[str, str]] = ContextVar("vfc_pin_contour_source", default=("beziers", "beziers"))


@contextmanager
def source(argument: str, label: str | None = None) -> Iterator[None]:
    """Inside, errors about the curve name ``argument`` (what the user passed: "points", "path_or_text").

    :class:`~vfc_pin.fields.Contour`'s constructors build Bézier pieces from the user's input and
    pass them to the class; without this, its checks would name the internal ``beziers``.
    ``label`` (default: the argument) starts the messages, e.g. "points (smoothed, smoothing = 0.1 m)".
    """
    token = _SOURCE.set((label or argument, argument))
    try:
        yield
    finally:
        _SOURCE.reset(token)


def blamed() -> tuple[str, str]:
    """(label, argument) that errors about the curve name (:func:`source`; "beziers" outside it)."""
    return _SOURCE.get()


def check_beziers(beziers: Any, closed: bool) -> FloatArray:
    """The pieces as a float (K, 4, dim) array: finite, chained end to start, zero-length pieces dropped.

    Tolerances are relative to the curve's size (its largest extent): a gap between the end of a
    piece and the start of the next up to :data:`CHAIN_SNAP` × size is closed by moving the next
    piece's start (and its first control point, keeping its tangent) onto the end; a larger gap is an
    error naming the argument the user passed (:func:`source`).
    """
    what, arg = blamed()
    B = _numbers(beziers, arg)
    if B.ndim != 3 or B.shape[1] != 4 or B.shape[2] not in (2, 3) or len(B) == 0:
        raise ShapeError(arg, (-1, 4, 2), B.shape, "(K, 4, dim) control points, dim 2 or 3")
    bounded(B, what, arg)
    size = float(np.max(np.ptp(B.reshape(-1, B.shape[2]), axis=0)))
    if size <= 0.0:
        raise InputError(f"{what}: all the points of the curve are the same point", arg)
    gap = np.linalg.norm(B[1:, 0] - B[:-1, 3], axis=1)
    end = float(np.linalg.norm(B[-1, 3] - B[0, 0])) if closed else 0.0
    if np.any(gap > CHAIN_SNAP * size):
        k = int(np.argmax(gap))
        raise InputError(
            f"{what}: piece {k + 1} does not start where piece {k} ends (gap {gap[k]:.3g} m, "
            f"{gap[k] / size:.2g} of the curve's size {size:.3g} m)",
            arg,
        )
    if end > CHAIN_SNAP * size:
        raise InputError(
            f"{what}: a closed chain must end where it starts (gap {end:.3g} m, "
            f"{end / size:.2g} of the curve's size {size:.3g} m)",
            arg,
        )
    if np.any(gap > CHAIN_EXACT * size) or end > CHAIN_EXACT * size:
        B = B.copy()
        for k in np.flatnonzero(gap > CHAIN_EXACT * size).tolist():
            B[k + 1, :2] += B[k, 3] - B[k + 1, 0]
        if end > CHAIN_EXACT * size:
            B[-1, 2:] += B[0, 0] - B[-1, 3]
    keep = np.linalg.norm(np.ptp(B, axis=1), axis=1) > 1e-12 * size  # drop zero-length pieces
    return np.ascontiguousarray(B[keep])


def check_simple(track: _spline.Track, dim: int) -> None:
    """Raise InputError if the contour folds back onto itself, has a cusp, or (if planar) crosses itself.

    A fold or a cusp shows as a point where the arc-length spline's speed |p′| (1 by construction)
    drops towards 0: the samples on both sides of it are closer than their arc lengths say.
    """
    what, arg = blamed()
    u = track.grid()
    inside = (u >= -1e-12) & (u <= track.length + 1e-12)
    mid = np.r_[u[inside], u[inside][:-1] + 0.5 * track.h]
    speed = np.linalg.norm(track.evaluate(mid, 1), axis=1)
    if np.any(np.abs(speed - 1.0) > 0.5):
        s = float(mid[np.argmax(np.abs(speed - 1.0))])
        raise InputError(
            f"{what}: the path turns back on itself or has a cusp near arc length s = {s:.4g} m", arg
        )
    P = track.nodes
    P = P[inside]
    if track.closed:
        P = P[:-1]
    step = max(1, len(P) // 2000)
    idx = np.unique(np.r_[np.arange(0, len(P), step), len(P) - 1])
    P = P[idx]
    if dim == 3:
        c = P.mean(axis=0)
        _, sv, Vt = np.linalg.svd(P - c, full_matrices=False)
        if sv[-1] > 1e-9 * sv[0]:
            return  # a space curve: a crossing is not generic; near contacts shrink the tube instead
        P = (P - c) @ Vt[:2].T
    hit = _spline.crossing(P, track.closed)
    if hit is not None:
        s = float(u[inside][idx[hit[0]]])
        raise InputError(
            f"{what}: the path crosses itself (near arc length s = {s:.4g} m): a contour must be simple", arg
        )


def speed_values(speed: Speed, s: FloatArray) -> FloatArray:
    """The profile at arc lengths s [m] as a checked array: finite and > 0, one value per arc length.

    A callable is called with the array s (a NumPy-aware function), or once per float if that raises
    TypeError or ValueError (a function of ``math``); what it returns must be numbers (text, None,
    complex are refused, never converted), a scalar or one per arc length. Its own other exceptions
    propagate (a user's bug is not an input error).
    """
    if not callable(speed):
        return np.full(s.shape, positive_scalar(speed, "speed", "m/s"))
    what = "a number or an array of numbers [m/s], one per arc length"
    try:
        out = speed(s)
    except (TypeError, ValueError):
        vals = []
        for x in s.tolist():
            a = floats(speed(x), "speed", what)
            if a.shape != ():
                raise InputError(
                    f"speed(s) must return one number [m/s] for a float s; speed({x:.6g}) returned shape "
                    f"{a.shape}",
                    "speed",
                ) from None
            vals.append(float(a))
        v = np.array(vals)
    else:
        v = floats(out, "speed", what)
        if v.shape == ():
            v = np.full(s.shape, float(v))
    if v.shape != s.shape:
        raise ShapeError("speed", s.shape, v.shape, "speed(s) must return one value per arc length")
    bad = ~(np.isfinite(v) & (v > 0.0))
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise InputError(
            f"speed must be finite and > 0 [m/s] along the contour; speed({s[i]:.6g}) = {float(v[i])!r}",
            "speed",
        )
    return v


def check_points(points: Any, closed: bool, planar: bool) -> FloatArray:
    """The points as a float (N, 2|3) array: finite, bounded, enough of them and not too many, no repeats."""
    P = _numbers(points, "points")
    if P.ndim != 2 or P.shape[1] not in (2, 3):
        raise ShapeError("points", (-1, 2), P.shape, "(N, 2) or (N, 3) points [m]")
    if planar and P.shape[1] != 2:
        raise InputError("plane= places planar (N, 2) points in 3-D; these points are (N, 3)", "plane")
    if len(P) > MAX_POINTS:
        raise InputError(
            f"points has {len(P)} rows; at most {MAX_POINTS} are taken (subsample them, e.g. points[::k])",
            "points",
        )
    bad = ~np.all(np.isfinite(P), axis=1)
    if np.any(bad):
        raise NonFiniteError(f"points[{int(np.flatnonzero(bad)[0])}] contains NaN or infinity", "points")
    bounded(P, "points")
    size = float(np.max(np.ptp(P, axis=0))) if len(P) else 0.0
    if len(P) > 1 and size == 0.0:
        raise InputError(f"points: all {len(P)} points are the same point {P[0].tolist()}", "points")
    if closed and len(P) > 1 and np.linalg.norm(P[-1] - P[0]) <= 1e-12 * max(size, 1e-300):
        P = P[:-1]  # the first point repeated at the end
    need = 3 if closed else 2
    if len(P) < need:
        kind = "closed contour" if closed else "open path"
        raise InputError(f"a {kind} needs at least {need} points, got {len(P)}", "points")
    step = np.linalg.norm(np.diff(P, axis=0), axis=1)
    if np.any(step <= 1e-12 * size):
        i = int(np.flatnonzero(step <= 1e-12 * size)[0])
        raise InputError(
            f"points[{i}] and points[{i + 1}] are the same point {P[i].tolist()}: remove repeated points",
            "points",
        )
    return P


def plane_axes(plane: Any) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(origin, e1, e2) of ``(origin, normal)`` or ``(origin, axis_1, axis_2)`` (from_points docstring)."""
    try:
        parts = list(plane)
    except TypeError as exc:
        raise InputError(
            f"plane must be (origin, normal) or (origin, axis_1, axis_2), got {plane!r}", "plane"
        ) from exc
    if len(parts) not in (2, 3):
        raise InputError(
            f"plane must be (origin, normal) or (origin, axis_1, axis_2), got {len(parts)} items", "plane"
        )
    o = vector(parts[0], 3, "plane origin", "(3,) [m]")
    if len(parts) == 2:
        n = vector(parts[1], 3, "plane normal", "(3,)")
        if np.linalg.norm(n) < 1e-12:
            raise InputError("plane normal must be non-zero", "plane")
        n = n / np.linalg.norm(n)
        up = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.99 else np.array([0.0, 1.0, 0.0])
        e2 = up - (up @ n) * n
        e2 /= np.linalg.norm(e2)
        return o, np.cross(e2, n), e2
    a1 = vector(parts[1], 3, "plane axis_1", "(3,)")
    a2 = vector(parts[2], 3, "plane axis_2", "(3,)")
    if np.linalg.norm(a1) < 1e-12:
        raise InputError("plane axis_1 must be non-zero", "plane")
    e1 = a1 / np.linalg.norm(a1)
    w = a2 - (a2 @ e1) * e1
    if np.linalg.norm(w) < 1e-9 * max(float(np.linalg.norm(a2)), 1e-300):
        raise InputError("plane axis_1 and axis_2 must not be parallel", "plane")
    return o, e1, w / np.linalg.norm(w)


def place(B: FloatArray, plane: Any) -> FloatArray:
    """Planar pieces (K, 4, 2) placed in the plane (K, 4, 3); unchanged if ``plane`` is None."""
    if plane is None:
        return B
    o, e1, e2 = plane_axes(plane)
    return np.asarray(o + B[..., :1] * e1 + B[..., 1:2] * e2)
