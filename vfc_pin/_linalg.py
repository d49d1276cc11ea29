"""Small dense linear algebra on the controller's hot path.

``numpy.linalg.inv`` spends about 5 µs per call on a 3 x 3 matrix checking
types and setting floating-point error modes, and 1 µs in LAPACK. The
controller inverts one small positive definite matrix per sample
(A = JJᵀ + λ²I of damped least squares), which cannot be singular, so it
calls the same LAPACK routine (``gesv``, through NumPy's own ``inv``
ufunc) without the checks: the result is bitwise that of
``numpy.linalg.inv``. Likewise the per-sample check that a callable M̄(q)
is positive definite factorises it by NumPy's Cholesky ufunc. If NumPy ever
drops those ufuncs, ``numpy.linalg`` is used instead. Also here: mirroring
the upper triangle that Pinocchio's CRBA and computeMinverse fill, and the
diagonal of a diagonal gain (applied as an elementwise product).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]  # as vfc_pin._checks (which imports this module)

_inv_ufunc: Any
_cholesky_ufunc: Any
try:  # NumPy's gufunc behind numpy.linalg.inv (same LAPACK call, no checks)
    from numpy.linalg import _umath_linalg

    _inv_ufunc = _umath_linalg.inv
    _cholesky_ufunc = _umath_linalg.cholesky_lo
    _inv_ufunc(np.eye(2), signature="d->d")
    _cholesky_ufunc(np.eye(2), signature="d->d")
except (ImportError, AttributeError, TypeError):  # pragma: no cover - another NumPy
    _inv_ufunc = _cholesky_ufunc = None


def diagonal_or_none(A: FloatArray | None) -> FloatArray | None:
    """The diagonal of A if A is diagonal (then d * x == A @ x bit for bit, at half the cost), else None."""
    if A is None or np.count_nonzero(A - np.diag(np.diagonal(A))):
        return None
    return np.array(np.diagonal(A))


def spd_inverse(A: FloatArray) -> FloatArray:
    """A⁻¹ of a small float64 symmetric positive definite (m, m) matrix; unchecked (the hot path)."""
    if _inv_ufunc is None:  # pragma: no cover - another NumPy
        return np.asarray(np.linalg.inv(A), dtype=float)
    return _inv_ufunc(A, signature="d->d")


_LOWER: dict[int, tuple[Any, Any]] = {}


def symmetric_from_upper(M: FloatArray) -> FloatArray:
    """A new array: each (n, n) matrix of M (..., n, n) with its upper triangle mirrored into the lower one.

    Pinocchio's CRBA and computeMinverse fill only the upper triangle. The
    result is bitwise ``np.triu(M) + np.triu(M, 1)ᵀ`` (per matrix) at a
    fifth of its cost.
    """
    n = M.shape[-1]
    lower = _LOWER.get(n)
    if lower is None:
        lower = _LOWER[n] = np.tril_indices(n, -1)
    i, j = lower
    out = np.array(M, dtype=float)
    out[..., i, j] = out[..., j, i]
    return out


def cholesky_succeeds(A: FloatArray) -> bool:
    """Whether the Cholesky factorisation of the symmetric float64 (n, n) A succeeds (A positive definite).

    NumPy's ufunc fills the factor with NaN where ``numpy.linalg.cholesky``
    would raise; it is called without that function's per-call checks.
    """
    if _cholesky_ufunc is None:  # pragma: no cover - another NumPy
        try:
            np.linalg.cholesky(A)
        except np.linalg.LinAlgError:
            return False
        return True
    with np.errstate(invalid="ignore"):
        L = _cholesky_ufunc(A, signature="d->d")
    return bool(np.isfinite(L[-1, -1]))
