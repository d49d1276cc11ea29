"""The points of a sweep's grid and their seeds (a point's seed depends on its values only)."""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from .._budget import check_memory
from .._checks import describe
from .._checks import seed as check_seed
from ..exceptions import InputError

#: memory [bytes] a sweep holds per grid point: the point, its job, its saved key, its outcome and
#: its table row (~20 metrics), measured at ~5 KiB on the paper's runs, with room to spare
POINT_BYTES = 8 * 2**10


def check_points(count: int, argument: str = "grid", shown: str | None = None, largest: Any = None) -> None:
    """Raise InputError unless a sweep of ``count`` points fits in memory (:data:`POINT_BYTES` each).

    ``largest`` (budget [bytes] -> text) says what fits in terms of
    ``argument``; by default "N points".
    """
    check_memory(
        argument,
        count,
        count * POINT_BYTES,
        largest or (lambda budget: f"{budget // POINT_BYTES} points fit"),
        f"{count:.4g} runs of a sweep, ~{POINT_BYTES // 1024} KiB each for its point and its row",
        "split the sweep into smaller ones (save= and resume= keep each one's table)",
        shown=shown if shown is not None else f"{argument} of {count:.4g} points",
    )


def grid_points(grid: Mapping[str, Iterable[Any]] | Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The points of a grid, in order.

    Args:
        grid: a mapping name -> list of values (the Cartesian product, the
            first name varying slowest), or a sequence of mappings (explicit
            points, which may name different parameters).

    Returns:
        One dict of keyword arguments per point. NumPy scalars become Python
        scalars (``np.float64(0.1)`` -> ``0.1``); other values are kept.

    Raises:
        InputError: an empty grid, a name that is not a string, a value that
            is not a list (wrap a single value: ``{"xi": [0.025]}``).
    """
    if isinstance(grid, Mapping):
        names = list(grid)
        if not names:
            raise InputError("grid is empty: give at least one parameter with a list of values", "grid")
        axes = []
        for name in names:
            _check_name(name)
            values = grid[name]
            if not _is_list(values):
                raise InputError(
                    f"grid[{name!r}] must be a list of values, got {type(values).__name__} {values!r}; "
                    f"for a single value write {{{name!r}: [{values!r}]}}",
                    "grid",
                )
            vals = [_plain(v) for v in values]
            if not vals:
                raise InputError(f"grid[{name!r}] is empty: the product would have no points", "grid")
            axes.append(vals)
        sizes = [len(a) for a in axes]
        check_points(
            math.prod(sizes), "grid", f"grid of {' x '.join(map(str, sizes))} = {math.prod(sizes):.4g} points"
        )
        return [dict(zip(names, combo, strict=True)) for combo in itertools.product(*axes)]
    if not _is_list(grid):
        raise InputError(
            f"grid must be a dict of lists or a list of dicts, got {type(grid).__name__}", "grid"
        )
    points = []
    for i, p in enumerate(grid):
        if not isinstance(p, Mapping):
            raise InputError(f"grid[{i}] must be a dict of parameters, got {type(p).__name__}", "grid")
        for name in p:
            _check_name(name)
        points.append({k: _plain(v) for k, v in p.items()})
    if not points:
        raise InputError("grid is empty: the list of points has no entries", "grid")
    return points


def _is_list(x: Any) -> bool:
    """Iterable as a list of values: not text, a mapping or a 0-d array."""
    if isinstance(x, (str, bytes, Mapping)) or not isinstance(x, Iterable):
        return False
    return not (isinstance(x, np.ndarray) and x.ndim == 0)


def _check_name(name: Any) -> None:
    if not isinstance(name, str) or not name.isidentifier():
        raise InputError(
            f"grid parameter names must be identifiers (keyword arguments), got {name!r}", "grid"
        )


def _plain(v: Any) -> Any:
    return v.item() if isinstance(v, np.generic) else v


def _canonical(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (list, tuple)):
        return [_canonical(x) for x in v]
    if isinstance(v, Mapping):
        return {str(k): _canonical(x) for k, x in v.items()}
    if isinstance(v, float) and not math.isfinite(v):
        return repr(v)
    if v is None or isinstance(v, (bool, int, float, str)):
        return v
    return repr(v)


def point_seed(point: Mapping[str, Any], seed: int = 0) -> int:
    """The seed of one grid point: a hash of its parameter values and the sweep's ``seed``.

    It depends on the values only (not on the point's position, the grid's
    order or the process), so a point keeps its seed when the grid grows or is
    reordered. Values are compared as written: ``1`` and ``1.0`` differ.

    Args:
        point: the point's parameters.
        seed: the sweep's base seed.

    Returns:
        An integer in [0, 2**31 - 1].
    """
    if not isinstance(point, Mapping):
        raise InputError(f"point must be a dict of parameters, got {describe(point)}", "point")
    text = json.dumps(_canonical(dict(point)), sort_keys=True)
    digest = hashlib.sha256(f"vfc_pin.sweep|{check_seed(seed)}|{text}".encode()).digest()
    return int.from_bytes(digest[:4], "little") & 0x7FFFFFFF


def _key(point: Mapping[str, Any]) -> str:
    return json.dumps(_canonical(dict(point)), sort_keys=True)
