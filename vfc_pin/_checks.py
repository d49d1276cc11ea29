"""The one central place where arguments are checked.

Messages name the argument, the expected shape and what came, as in
python-control's ``_ssmatrix``: "q has shape (3,), expected (2,) = (nq,)".
Every public numeric argument goes through :func:`floats` (arrays) or
:func:`real` / :func:`positive_scalar` / :func:`integer` (scalars), so text,
``None``, complex or ragged input where a number belongs is an
:class:`~vfc_pin.exceptions.InputError` naming the argument, never numpy's
``could not convert string to float``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ._linalg import cholesky_succeeds
from .exceptions import InputError, NonFiniteError, ShapeError

if TYPE_CHECKING:
    from .robot import Robot

FloatArray = NDArray[np.float64]

_NUMERIC_KINDS = "fiub"  # float, int, unsigned, bool: converted as numpy does


def describe(x: Any, limit: int = 60) -> str:
    """``repr(x)`` cut to ``limit`` characters, with its type: "'heavy' (str)"."""
    r = repr(x)
    if len(r) > limit:
        r = r[: limit - 3] + "..."
    return f"{r} ({type(x).__name__})"


def floats(x: Any, name: str, what: str = "a number or an array of numbers") -> FloatArray:
    """``x`` as a float64 array of any shape, or InputError naming ``name``.

    Refused: ``None``, text (even "1.5": a string is not a number here),
    complex values, ragged nested lists and objects that are not real
    numbers. NaN and infinity pass (callers that need finite values check).
    """
    if isinstance(x, np.ndarray) and x.dtype.kind in _NUMERIC_KINDS:
        return x.astype(np.float64, copy=False)
    if x is None:
        raise InputError(f"{name} must be {what}, got None", name)
    if isinstance(x, (str, bytes)):
        raise InputError(f"{name} must be {what}, got the text {describe(x)}", name)
    try:
        raw = np.asarray(x)
    except (TypeError, ValueError) as exc:  # ragged nested sequences
        raise InputError(f"{name} must be {what}, got {describe(x)}: {exc}", name) from exc
    kind = raw.dtype.kind
    if kind in "US":
        raise InputError(f"{name} must be {what}, got text in {describe(x)}", name)
    if kind == "c":
        raise InputError(f"{name} must be real, got complex values {describe(x)}", name)
    if kind == "O":
        for e in raw.flat:
            if e is None or isinstance(e, (str, bytes, complex)):
                raise InputError(f"{name} must be {what}, got {describe(e)} in {describe(x)}", name)
    elif kind not in _NUMERIC_KINDS:
        raise InputError(f"{name} must be {what}, got {describe(x)} of dtype {raw.dtype}", name)
    try:
        return np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InputError(f"{name} must be {what}, got {describe(x)}", name) from exc


def real(x: Any, name: str, unit: str = "", *, finite: bool = True) -> float:
    """``x`` as one real number (finite unless ``finite=False``), or InputError naming ``name``."""
    if isinstance(x, float):
        val = x
    elif isinstance(x, bool):
        raise InputError(f"{name} must be a number, got {x!r} (bool)", name)
    else:
        a = floats(x, name, "a number")
        if a.shape != ():
            raise InputError(f"{name} must be a single number, got an array of shape {a.shape}", name)
        val = float(a)
    if finite and not math.isfinite(val):
        u = f" [{unit}]" if unit else ""
        raise NonFiniteError(f"{name} must be a finite number{u}, got {x!r}", name)
    return val


def integer(x: Any, name: str, minimum: int | None = None, meaning: str = "") -> int:
    """``x`` as an int (an integral float such as 12.0 is accepted), ``>= minimum`` if given."""
    what = f"{name} must be an integer{'' if minimum is None else f' >= {minimum}'}{meaning}"
    if isinstance(x, (bool, np.bool_)):
        raise InputError(f"{what}, got {x!r} (bool)", name)
    if isinstance(x, (int, np.integer)):
        val = int(x)
    else:
        try:
            f = real(x, name)
        except InputError:
            raise InputError(f"{what}, got {describe(x)}", name) from None
        if not f.is_integer():
            raise InputError(f"{what}, got {x!r}", name)
        val = int(f)
    if minimum is not None and val < minimum:
        raise InputError(f"{what}, got {x!r}", name)
    return val


def seed(x: Any, name: str = "seed") -> int | None:
    """A random seed: None or an integer >= 0."""
    return None if x is None else integer(x, name, 0, " (a random seed) or None")


def vector(x: Any, n: int | None, name: str, meaning: str = "") -> FloatArray:
    """Return ``x`` as a finite float vector of length ``n`` (any length if None)."""
    a = floats(x, name, "an array of numbers")
    if a.ndim != 1 or (n is not None and a.shape[0] != n):
        raise ShapeError(name, (n,) if n is not None else ("n",), a.shape, meaning)  # type: ignore[arg-type]
    if n is None and a.shape[0] == 0:
        raise InputError(f"{name} is empty: give at least one value", name)
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name} contains NaN or infinity: {a}", name)
    return a


_F64 = np.dtype(np.float64)


def fast_vector(x: Any, n: int, name: str, meaning: str) -> FloatArray:
    """``vector(x, n, name)`` with a cheap path for a finite float64 (n,) ndarray.

    The correctly rounded sum ``math.fsum`` is finite exactly when every entry
    is finite, unless the sum overflows (it then raises, as it does for
    +inf + −inf); NaN, infinity and overflow all fall through to the full
    check, which raises or accepts as :func:`vfc_pin._checks.vector` does.
    No floating-point warnings either way.
    """
    if type(x) is np.ndarray and x.dtype is _F64 and x.ndim == 1 and x.shape[0] == n:
        try:
            if math.isfinite(math.fsum(x)):
                return x
        except (OverflowError, ValueError):
            pass
    return vector(x, n, name, meaning)


def rows(x: Any, width: int, name: str, meaning: str = "") -> FloatArray:
    """A finite (n, width) float array: one point per row (n >= 0)."""
    a = floats(x, name, f"an (n, {width}) array of numbers")
    if a.ndim != 2 or a.shape[1] != width:
        what = f" ({meaning})" if meaning else ""
        raise InputError(f"{name} must be (n, {width}){what}, got shape {a.shape}", name)
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name} contains NaN or infinity", name)
    return a


def flag(x: Any, name: str) -> bool:
    """A yes/no argument: True or False (numpy's too, and the integers 0 and 1), nothing else."""
    if isinstance(x, (bool, np.bool_)) or (isinstance(x, (int, np.integer)) and x in (0, 1)):
        return bool(x)
    raise InputError(f"{name} must be True or False, got {describe(x)}", name)


def robot(x: Any, name: str = "robot") -> Robot:
    """A :class:`vfc_pin.Robot`; InputError naming ``name`` otherwise."""
    from .robot import Robot

    if not isinstance(x, Robot):
        raise InputError(f"{name} must be a vfc_pin.Robot, got {describe(x)}", name)
    return x


def choice(x: Any, options: tuple[str, ...], name: str) -> str:
    """One of the strings ``options``; InputError listing them otherwise."""
    if not isinstance(x, str) or x not in options:
        names = [repr(o) for o in options]
        listed = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " or " + names[-1]
        raise InputError(f"{name} must be {listed}, got {describe(x)}", name)
    return x


def per_joint(x: Any, n: int, name: str, what: str) -> FloatArray:
    """A scalar (the same for every joint) or an (n,) vector, as a finite (n,) float array.

    ``what`` says what one entry is, e.g. "counts per revolution" or "[rad]".
    """
    a = floats(x, name, f"a scalar or ({n},) {what}")
    if a.ndim == 0:
        a = np.full(n, float(a))
    elif a.shape != (n,):
        raise InputError(f"{name} must be a scalar or ({n},) {what}, got shape {a.shape}", name)
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name} contains NaN or infinity: {a.tolist()}", name)
    return a


def matrix(x: Any, shape: tuple[int, int], name: str, meaning: str = "") -> FloatArray:
    """Return ``x`` as a finite float matrix of the given shape."""
    a = floats(x, name, "an array of numbers")
    if a.shape != shape:
        raise ShapeError(name, shape, a.shape, meaning)
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name} contains NaN or infinity", name)
    return a


def positive_scalar(x: Any, name: str, unit: str = "", allow_zero: bool = False) -> float:
    """Return ``x`` as a finite float > 0 (>= 0 if ``allow_zero``)."""
    val = real(x, name, unit, finite=False)
    ok = val >= 0.0 if allow_zero else val > 0.0
    if not np.isfinite(val) or not ok:
        bound = ">= 0" if allow_zero else "> 0"
        u = f" [{unit}]" if unit else ""
        raise InputError(f"{name} must be finite and {bound}{u}, got {x!r}", name)
    return val


#: the shortest and longest semi-axis [m] of an ellipse field, and the largest ratio of the two:
#: beyond these f = ab((u/a)² + (w/b)² − 1) over- or underflows in float64, or the curve is a segment
SEMI_AXIS_RANGE = (1e-9, 1e6)
SEMI_AXIS_RATIO = 1e6


def semi_axes(x: Any, name: str = "semi_axes") -> FloatArray:
    """An ellipse's two semi-axes (a, b) [m], each in :data:`SEMI_AXIS_RANGE`, b/a within 1/ratio..ratio."""
    ab = vector(x, 2, name, "(2,) semi-axes (a, b) [m]")
    lo, hi = SEMI_AXIS_RANGE
    for i in range(2):
        positive_scalar(float(ab[i]), f"{name}[{i}]", "m")
        if not lo <= ab[i] <= hi:
            raise InputError(
                f"{name}[{i}] must be between {lo:g} and {hi:g} m, got {float(ab[i])!r} "
                "(the field's f = ab((u/a)² + (w/b)² − 1) over- or underflows outside it)",
                name,
            )
    if max(ab) / min(ab) > SEMI_AXIS_RATIO:
        raise InputError(
            f"{name} = {ab.tolist()} is thinner than 1:{SEMI_AXIS_RATIO:g}: such an ellipse is a segment "
            "to rounding (its field's gradient would be rounding error); use a curve through the segment",
            name,
        )
    return ab


_TINY = float(np.finfo(np.float64).tiny)


def gain_matrix(x: Any, n: int, name: str, symmetric_pd: bool = True) -> FloatArray:
    """Return a gain as an (n, n) matrix: scalar -> s I, vector -> diag, matrix as is.

    Raises InputError unless the result is symmetric positive definite.
    """
    a = floats(x, name, "a number, an (n,) vector or an (n, n) matrix")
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
        if eig[0] < _TINY:  # a subnormal gain: its inverse (the laws use K_r⁻¹, M̄⁻¹) overflows
            raise InputError(
                f"{name} has an eigenvalue {eig[0]:.6g}, below the smallest normal float64 {_TINY:.6g}: "
                "its inverse overflows",
                name,
            )
    return a


def spd(x: Any, n: int, name: str, where: Callable[[], str] | None = None) -> FloatArray:
    """A symmetric positive-definite (n, n) matrix, checked cheaply (per sample): one Cholesky.

    ``where()`` (called only to build a message) says where, e.g. " at q = [0.1, 0.2]".
    """
    a = x if type(x) is np.ndarray and x.dtype == np.float64 else floats(x, name, "an (n, n) matrix")
    if a.shape == (n, n):
        if n == 2:  # the planar arms: in closed form, ~0.5 µs
            (p, q), (r, t) = a.tolist()
            if math.isfinite(p + q + r + t) and abs(q - r) <= 1e-10 * (abs(p) + abs(t)) and p > 0.0:
                if p * t - q * r > 0.0:
                    return a
        elif math.isfinite(float(a.sum())) and (a == a.T).all() and cholesky_succeeds(a):
            return a
    at = where() if where is not None else ""
    if a.shape != (n, n):
        raise InputError(f"{name} has shape {a.shape}, expected {(n, n)}{at}", name)
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name} contains NaN or infinity{at}", name)
    if not np.allclose(a, a.T, rtol=1e-10, atol=1e-12):
        raise InputError(f"{name} must be symmetric{at}, got {a.tolist()}", name)
    eig = np.linalg.eigvalsh(0.5 * (a + a.T))
    if eig[0] > 0.0:  # symmetric to rounding and positive definite: accepted, symmetrised
        return 0.5 * (a + a.T)
    raise InputError(f"{name} must be positive definite{at}, its smallest eigenvalue is {eig[0]:.6g}", name)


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


# ------------------------------------------------------------------ names: one string or a sequence of them
def names(x: Any, name: str, what: str = "name", *, paths: bool = False) -> tuple[str, ...]:
    """One string (a single ``what``) or a sequence of strings, as a tuple; InputError naming ``name``.

    A str is one entry, never split into letters. With ``paths=True`` the
    entries may also be ``os.PathLike`` (e.g. ``pathlib.Path``), returned as str.
    Refused: None, numbers, bytes, mappings, sets (no order) and entries that are not strings.
    """
    import os
    from collections.abc import Mapping, Sequence, Set

    ok = (str, os.PathLike) if paths else (str,)
    kind = f"a {what} or a sequence of {what}s"
    if isinstance(x, ok):
        x = [x]
    elif (
        isinstance(x, (bytes, Mapping, Set))
        or not isinstance(x, (Sequence, np.ndarray))
        or (isinstance(x, np.ndarray) and x.ndim != 1)  # a 0-d or 2-d array is not a list of names
    ):
        raise InputError(f"{name} must be {kind} (str), got {describe(x)}", name)
    out: list[str] = []
    for e in list(x):
        s = os.fspath(e) if isinstance(e, ok) else None
        if not isinstance(s, str):
            raise InputError(f"{name} must be {kind} (str), got {describe(e)} in {describe(x)}", name)
        out.append(s)
    return tuple(out)
