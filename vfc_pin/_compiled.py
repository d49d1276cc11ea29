"""Compiling a law's one body, and the small dense algebra those bodies share.

Every law of the package (a field's mapping, a controller's update, the
plant's stages) is written once, as a plain function on float64 arrays in
loop style, and decorated with :func:`law`. The class's public method calls
it, and the compiled loop of ``simulate(engine="fastn")`` calls the same
function (or a function that calls it): there is no second copy to keep in
step. numba compiles it on first use and caches the machine code on disk
(``__pycache__``, or ``NUMBA_CACHE_DIR``), so a fresh process loads it in
milliseconds; each cache is stamped with the whole package
(:func:`package_stamp`), so an edit of any law recompiles its callers too.

Without a working numba the decorator returns the function itself: the same
body runs as Python, slower but with the same maths (:data:`COMPILED` says
which). Bodies therefore use only what both numba and Python accept: loops,
NumPy's array creation and elementwise functions, ``math``-like scalars.

Conventions of a body: inputs and outputs are preallocated float64 arrays
(a numba call costs about 0.1 µs per argument, boxing a returned array more
than a small body), and a body returns only numbers (a status code).
"""

from __future__ import annotations

import functools
import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

F = TypeVar("F", bound=Callable[..., Any])

try:  # a broken install raises other errors than ImportError
    from numba import njit

    _njit: Any = njit

    #: whether the laws are compiled by numba (False: they run as Python)
    COMPILED = True
    #: why they are not (the import's error), or None
    WHY_NOT: str | None = None
except Exception as exc:  # pragma: no cover - exercised in a subprocess by the tests
    _njit = None  # type: ignore[no-redef]
    COMPILED = False
    WHY_NOT = f"numba cannot be imported ({type(exc).__name__}: {exc}); pip install numba"


_PACKAGE = Path(__file__).resolve().parent
_LAW_FILES: set[str] = set()  # the source files of every law: their caches carry the package's stamp


@functools.lru_cache(maxsize=1)
def package_stamp() -> str:
    """SHA-256 of every ``.py`` file of the installed package (paths and contents), once per process.

    numba validates a cached function by its own source file only, yet the
    machine code it caches includes every compiled function it calls (from other
    files too). So an edited callee (``shape_distance`` in ``obstacles.py``) would
    leave its callers' caches (``avoid.py``) running the old body. Every law's
    cache index carries this stamp beside numba's: any change to the package, an
    upgrade or an edit, recompiles them.
    """
    h = hashlib.sha256()
    for path in sorted(_PACKAGE.rglob("*.py")):
        h.update(str(path.relative_to(_PACKAGE)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _install_locators() -> bool:
    """Put the stamped cache locators first in numba's list (its private API); False if it has changed."""
    try:
        from numba.core import caching

        impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl")  # noqa: B009
        names = ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator")
        bases = [getattr(caching, n, None) or getattr(caching, "_" + n) for n in names]
        classes = impl._locator_classes
    except Exception:  # pragma: no cover - a numba without these names: its own validation only
        return False
    made = []
    for base in bases:

        class Stamped(base):  # type: ignore[misc, valid-type]
            def get_source_stamp(self) -> Any:
                return (super().get_source_stamp(), package_stamp())

            @classmethod
            def from_function(cls, py_func: Any, py_file: str) -> Any:
                if os.path.abspath(py_file) not in _LAW_FILES:
                    return None  # not a law: numba's own locators
                return super().from_function(py_func, py_file)

        Stamped.__name__ = f"Stamped{base.__name__}"
        made.append(Stamped)
    classes[0:0] = made
    return True


#: whether every law's cache is validated against the whole package (:func:`package_stamp`)
STAMPED = _njit is not None and _install_locators()


def law(fn: F, *, inline: bool = False) -> F:
    """Compile ``fn`` (nopython, cached on disk); without numba, ``fn`` itself.

    The returned object is what every caller uses; ``py_func`` (numba's
    attribute, set here too without numba) is the undecorated body.
    ``inline``: inlined into the compiled bodies that call it (numba's
    ``inline="always"``; see :func:`inline_law`).
    """
    if _njit is None:  # pragma: no cover - without numba
        fn.py_func = fn  # type: ignore[attr-defined]
        return fn
    _LAW_FILES.add(os.path.abspath(fn.__code__.co_filename))
    options = {"inline": "always"} if inline else {}
    return _njit(cache=True, nogil=True, **options)(fn)  # type: ignore[no-any-return]


def inline_law(fn: F) -> F:
    """:func:`law`, inlined into the compiled bodies that call it (numba's ``inline="always"``).

    For small bodies called per point in a loop: a call between compiled
    functions passes each array with its reference counts (~20-50 ns), more
    than a point distance costs. From Python it is called like any law.
    """
    return law(fn, inline=True)


# ------------------------------------------------------------------------- small dense algebra
@law
def matvec(A: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """out = A x, (m, n) (n,) -> (m,), summed in index order."""
    for i in range(A.shape[0]):
        s = 0.0
        for j in range(A.shape[1]):
            s += A[i, j] * x[j]
        out[i] = s


@law
def tmatvec(A: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """out = Aᵀ x, (m, n) (m,) -> (n,)."""
    for j in range(A.shape[1]):
        s = 0.0
        for i in range(A.shape[0]):
            s += x[i] * A[i, j]
        out[j] = s


@law
def matmul(A: np.ndarray, B: np.ndarray, out: np.ndarray) -> None:
    """out = A B, (m, k) (k, n) -> (m, n), summed in index order."""
    for i in range(A.shape[0]):
        for j in range(B.shape[1]):
            s = 0.0
            for k in range(A.shape[1]):
                s += A[i, k] * B[k, j]
            out[i, j] = s


@law
def inverse(A: np.ndarray, out: np.ndarray) -> bool:
    """A⁻¹ into ``out`` by Gauss–Jordan with partial pivoting; False if a pivot is zero or not finite."""
    m = A.shape[0]
    W = np.empty((m, 2 * m))
    for i in range(m):
        for j in range(m):
            W[i, j] = A[i, j]
            W[i, m + j] = 1.0 if i == j else 0.0
    for c in range(m):
        p, best = c, abs(W[c, c])
        for r in range(c + 1, m):
            if abs(W[r, c]) > best:
                p, best = r, abs(W[r, c])
        if not (best > 0.0) or not np.isfinite(best):
            return False
        if p != c:
            for j in range(2 * m):
                t = W[c, j]
                W[c, j] = W[p, j]
                W[p, j] = t
        piv = W[c, c]
        for j in range(2 * m):
            W[c, j] /= piv
        for r in range(m):
            if r != c:
                f = W[r, c]
                if f != 0.0:
                    for j in range(2 * m):
                        W[r, j] -= f * W[c, j]
    for i in range(m):
        for j in range(m):
            out[i, j] = W[i, m + j]
    return True


@law
def spd_into(A: np.ndarray, invert: bool, out: np.ndarray) -> bool:
    """Whether the square A is symmetric positive definite (a per-sample M̄(q)'s test); A⁻¹ into ``out``.

    Finite, and positive definite by Cholesky; symmetric exactly, or for
    2 × 2 to 1e-10 of its diagonal (as :func:`vfc_pin._checks.spd`). With
    ``invert``, A⁻¹ (Gauss–Jordan, :func:`inverse`) is written into ``out``.
    False leaves ``out`` unwritten; the caller's full check then names what
    is wrong.
    """
    m = A.shape[0]
    for i in range(m):
        for j in range(m):
            if not np.isfinite(A[i, j]):
                return False
    if m == 2:
        if not (abs(A[0, 1] - A[1, 0]) <= 1e-10 * (abs(A[0, 0]) + abs(A[1, 1]))):
            return False
        if not (A[0, 0] > 0.0 and A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0] > 0.0):
            return False
    else:
        L = np.zeros((m, m))
        for j in range(m):
            for i in range(j + 1, m):
                if A[i, j] != A[j, i]:
                    return False
            d = A[j, j]
            for k in range(j):
                d -= L[j, k] * L[j, k]
            if not (d > 0.0):
                return False
            L[j, j] = np.sqrt(d)
            for i in range(j + 1, m):
                t = A[i, j]
                for k in range(j):
                    t -= L[i, k] * L[j, k]
                L[i, j] = t / L[j, j]
    if invert:
        return inverse(A, out)
    return True


@law
def regular_inverse_into(A: np.ndarray, sigma_min: float, out: np.ndarray) -> bool:
    """A⁻¹ of a square A into ``out`` if 1/‖A⁻¹‖_F >= σ_min (≤ σ_min(A) ≤ √m × it); False otherwise.

    2 × 2 in closed form: ‖A⁻¹‖_F = ‖A‖_F / |det|, so the test needs no
    inverse. NaN or infinity anywhere gives False.
    """
    m = A.shape[0]
    s2 = sigma_min * sigma_min
    if m == 2:
        a, b, c, d = A[0, 0], A[0, 1], A[1, 0], A[1, 1]
        det = a * d - b * c
        if not ((a * a + b * b + c * c + d * d) * s2 < det * det):
            return False
        out[0, 0], out[0, 1], out[1, 0], out[1, 1] = d / det, -b / det, -c / det, a / det
        return True
    if not inverse(A, out):
        return False
    fro2 = 0.0
    for i in range(m):
        for j in range(m):
            fro2 += out[i, j] * out[i, j]
    return bool(np.isfinite(fro2) and fro2 * s2 < 1.0)
