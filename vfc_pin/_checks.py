"""The one central place where array arguments are checked.

Messages name the argument, the expected shape and what came, as in
python-control's ``_ssmatrix``: "q has shape (3,), expected (2,) = (nq,)".
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .exceptions import InputError, NonFiniteError, ShapeError

FloatArray = NDArray[np.float64]


def vector(x: Any, n: int | None, name: str, meaning: str = "") -> FloatArray:
    """Return ``x`` as a finite float vector of length ``n`` (any length if None)."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be an array of numbers, got {type(x).__name__}", name) from exc
    if a.ndim != 1 or (n is not None and a.shape[0] != n):
        raise ShapeError(name, (n,) if n is not None else ("n",), a.shape, meaning)  # type: ignore[arg-type]
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name} contains NaN or infinity: {a}", name)
    return a


def matrix(x: Any, shape: tuple[int, int], name: str, meaning: str = "") -> FloatArray:
    """Return ``x`` as a finite float matrix of the given shape."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be an array of numbers, got {type(x).__name__}", name) from exc
    if a.shape != shape:
        raise ShapeError(name, shape, a.shape, meaning)
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name} contains NaN or infinity", name)
    return a


def positive_scalar(x: Any, name: str, unit: str = "", allow_zero: bool = False) -> float:
    """Return ``x`` as a finite float > 0 (>= 0 if ``allow_zero``)."""
    try:
        val = float(x)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a number, got {x!r}", name) from exc
    ok = val >= 0.0 if allow_zero else val > 0.0
    if not np.isfinite(val) or not ok:
        bound = ">= 0" if allow_zero else "> 0"
        u = f" [{unit}]" if unit else ""
        raise InputError(f"{name} must be finite and {bound}{u}, got {x!r}", name)
    return val


def gain_matrix(x: Any, n: int, name: str, symmetric_pd: bool = True) -> FloatArray:
    """Return a gain as an (n, n) matrix: scalar -> s I, vector -> diag, matrix as is.

    Raises InputError unless the result is symmetric positive definite.
    """
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        a = np.diag(np.full(n, float(a)))  # not s * eye: inf * 0 would warn
    elif a.ndim == 1:
        if a.shape != (n,):
            raise ShapeError(name, (n,), a.shape, "one gain per coordinate")
        a = np.diag(a)
    elif a.shape != (n, n):
        raise ShapeError(name, (n, n), a.shape, "a scalar, an (n,) vector or an (n, n) matrix")
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name} contains NaN or infinity", name)
    if symmetric_pd:
        if not np.allclose(a, a.T, rtol=1e-10, atol=1e-12):
            raise InputError(f"{name} must be symmetric, got {a.tolist()}", name)
        eig = np.linalg.eigvalsh(0.5 * (a + a.T))
        if eig[0] <= 0.0:
            raise InputError(
                f"{name} must be positive definite, its smallest eigenvalue is {eig[0]:.6g}", name
            )
    return a


def same_dims(argument: str, what: str, dims: tuple[int, int], expected: tuple[int, int], other: str) -> None:
    """Raise InputError unless two objects share (nq, nv).

    The message reads "<argument> <what> (nq, nv) = dims, but <other> has expected",
    e.g. "controller is for (nq, nv) = (2, 2), but the plant has (7, 7)".
    """
    if tuple(dims) != tuple(expected):
        raise InputError(
            f"{argument} {what} (nq, nv) = {tuple(dims)}, but {other} has {tuple(expected)}", argument
        )


def float_view(a: FloatArray) -> Any:
    """A memoryview of a float64 array: item writes through it are cheaper than ``a[i] = x``.

    Typed Any: typeshed's memoryview takes only ints (the hot loops write floats).
    """
    return memoryview(a)  # type: ignore[arg-type]
