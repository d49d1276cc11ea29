"""Actuator saturation as a pure function."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._checks import FloatArray, floats, vector
from .._compiled import law
from ..exceptions import InputError, ShapeError


@law
def clip_into(tau: FloatArray, limits: FloatArray, has_limits: bool, out: FloatArray) -> bool:
    """out = sat(τ): each τ_i clipped to [−limit_i, limit_i] [N m] (``has_limits``), else τ; whether finite.

    The one body of the actuator saturation, the controllers' (Sec. V-C) and
    the plant's; NaN stays NaN (and is reported by the return value).
    """
    finite = True
    for i in range(tau.shape[0]):
        t = tau[i]
        if has_limits:  # comparisons, not min/max: NaN stays NaN
            lim = limits[i]
            if t > lim:
                t = lim
            elif t < -lim:
                t = -lim
        out[i] = t
        finite = finite and np.isfinite(t)
    return finite


def saturate(tau: Any, limits: Any) -> FloatArray:
    """sat(τ): each τ_i clipped to [−limit_i, limit_i] [N m]; no limits (None) → τ unchanged.

    Checked: τ a finite vector [N m], the limits a number or one per entry,
    each > 0 (inf for none). The body is :func:`clip_into`.

    Raises:
        InputError: τ not a finite vector, limits not > 0.
        ShapeError: limits of another length than τ.
    """
    t = vector(tau, None, "tau", "(n,) torque [N m]")
    return apply_limits(t, check_limits(limits, t.shape[0], "limits"))


def apply_limits(tau: FloatArray, limits: FloatArray | None) -> FloatArray:
    """sat(τ) of a float (n,) τ at checked limits (or τ itself for None); unchecked, the hot path."""
    if limits is None:
        return tau
    out = np.empty(tau.shape[0])
    clip_into(tau, limits, True, out)
    return out


def check_limits(limits: Any, nv: int, name: str = "torque_limits") -> FloatArray | None:
    """Torque limits as an (nv,) array of values > 0 (inf for none), or None."""
    if limits is None:
        return None
    a = floats(limits, name, "a number or an (nv,) array of limits [N m]")
    if a.ndim == 0:
        a = np.full(nv, float(a))
    if a.shape != (nv,):
        raise ShapeError(name, (nv,), a.shape, "(nv,) torque limits [N m]")
    if np.any(np.isnan(a)) or np.any(a <= 0):
        raise InputError(f"{name} must be > 0 (inf for none), got {a.tolist()}", name)
    return a.copy()
