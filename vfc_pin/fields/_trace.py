"""Tracing a closed implicit curve {y : F(y) = 0} for plots, overlays and metrics."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .._budget import check_memory
from .._checks import FloatArray, integer, positive_scalar
from ..exceptions import InputError

# F(y) -> (values (k,), gradients (k, dim)); tangent(y) -> unit tangent (dim,)
Constraint = Callable[[FloatArray], tuple[FloatArray, FloatArray]]

#: most steps of ``ds`` a trace may take (``max_length / ds``): bounds its time (~50 µs a step)
MAX_STEPS = 1_000_000
#: memory [bytes] per coordinate of one point of ``curve_points(n)``: the (n, dim) result and the
#: ~11 arrays of that size that tracing, resampling or a spline's evaluation hold beside it
POINT_COORD_BYTES = 8 * 12


def point_count(n: object, dim: int = 2) -> int:
    """``n`` of ``curve_points(n)``: an integer >= 1 whose (n, ``dim``) points fit in memory.

    Raises:
        InputError: not an integer >= 1, or more points than the memory
            budget of :mod:`vfc_pin._budget` holds (the message says how many fit).
    """
    k = integer(n, "n", 1, " (points along the curve)")
    per = POINT_COORD_BYTES * dim + 64
    check_memory(
        "n",
        k,
        k * per,
        lambda budget: budget // per,
        f"{k:.4g} points of dimension {dim} and the arrays that compute them, ~{per} bytes each",
        "ask for fewer points (the default is 200)",
    )
    return k


def project(F: Constraint, y: FloatArray, iters: int = 50, tol: float = 1e-13) -> FloatArray:
    """Gauss-Newton projection of y onto F = 0 (minimum-norm steps)."""
    y = np.array(y, dtype=float)
    for _ in range(iters):
        f, G = F(y)
        if np.max(np.abs(f)) < tol:
            break
        y = y - G.T @ np.linalg.lstsq(G @ G.T, f, rcond=None)[0]
    return y


def trace_closed_curve(
    F: Constraint,
    tangent: Callable[[FloatArray], FloatArray],
    start: FloatArray,
    n: int,
    ds: float,
    max_length: float,
) -> FloatArray:
    """(n, dim) points evenly spaced in arc length along the closed curve through ``start``.

    Steps of ``ds`` [m] along the unit tangent (midpoint rule), each projected
    back onto the curve, until the walk returns to its start.

    Raises:
        InputError: ``ds`` or ``max_length`` not > 0 and finite, more than
            :data:`MAX_STEPS` steps, a start that does not project onto the
            curve, a walk that leaves it or does not close.
    """
    ds = positive_scalar(ds, "ds", "m")
    max_length = positive_scalar(max_length, "max_length", "m")
    if max_length / ds > MAX_STEPS:
        raise InputError(
            f"max_length / ds = {max_length:g} / {ds:g} would take more than {MAX_STEPS} steps; "
            "use a larger ds or a smaller max_length",
            "ds",
        )
    y0 = project(F, start)
    f0, _ = F(y0)
    if np.max(np.abs(f0)) > 1e-8:
        raise InputError(f"start {np.asarray(start).tolist()} could not be projected onto the curve", "start")
    pts = [y0]
    y = y0
    length = 0.0
    closed = False
    while length < max_length:
        mid = y + 0.5 * ds * tangent(y)
        y = project(F, y + ds * tangent(mid), iters=8)
        length += ds
        if not np.all(np.isfinite(y)):
            raise InputError(
                f"tracing the curve from {y0.tolist()} left it after {length:g} m (a non-finite point): "
                "is the curve smooth and ∇f non-zero along it?",
                "start",
            )
        pts.append(y)
        if length > 4 * ds and np.linalg.norm(y - y0) < 1.5 * ds:
            closed = True
            break
    if not closed:
        raise InputError(f"the curve through {y0.tolist()} did not close within {max_length} m", "start")
    pts.append(y0)
    P = np.asarray(pts)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    si = np.linspace(0.0, s[-1], n, endpoint=False)
    out = np.column_stack([np.interp(si, s, P[:, k]) for k in range(P.shape[1])])
    return np.array([project(F, p, iters=4) for p in out])
