"""What the studies share: their result, the sweep with the metric columns, the stability test, the files."""

from __future__ import annotations

import contextvars
import functools
import json
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..._checks import floats, positive_scalar
from ...exceptions import InputError
from ...sweep import _warn, save_table, sweep
from ..setup import SAMPLE_TIME, TRANSIENT

if TYPE_CHECKING:
    import pandas as pd

#: A run counts as stable if, after the transient, the tip stays this close to the circle [m] (r0 / 2).
STABLE_DISTANCE = 0.1


class StudyWarning(UserWarning):
    """A study's runs cannot tell what it asks, e.g. runs too short to reach the circle."""


class FigureNotDrawn(Exception):
    """Raised by a study's ``draw`` when its data cannot make the figure; the message says why."""


def study_times(duration: Any, transient: Any) -> tuple[float, float]:
    """(duration, transient) [s], checked: the transient defaults to 10 s or half the run, if shorter.

    Raises:
        InputError: a duration shorter than two samples of the paper's T_s, a
            transient not finite and >= 0, or a transient not shorter than the duration.
    """
    d = positive_scalar(duration, "duration", "s")
    if d < 2 * SAMPLE_TIME:
        raise InputError(
            f"duration = {d:g} s is shorter than two samples (2 T_s = {2 * SAMPLE_TIME:g} s): a run "
            "would have no sample to judge it by, and the study's numbers would be made up; give a "
            "longer duration (--duration)",
            "duration",
        )
    if transient is None:
        return d, min(TRANSIENT, d / 2.0)
    t = positive_scalar(transient, "transient", "s", allow_zero=True)
    if t >= d:
        raise InputError(
            f"transient = {t:g} s is not shorter than duration = {d:g} s: no sample would be left for "
            "the residual metrics; give a shorter transient (--transient) or a longer duration (--duration)",
            "transient",
        )
    return d, t


def warn_unreached(table: pd.DataFrame, duration: float) -> int:
    """Warn (:class:`StudyWarning`) about runs that neither reached the circle nor failed; return how many.

    Such a run is too short to tell whether it tracks: it is neither lost
    to an instability (it did not diverge) nor on the circle yet.
    """
    ran = table["ok"].astype(bool).to_numpy()
    ttr = table["time_to_reach"].astype(float).to_numpy()
    short = ran & ~np.isfinite(ttr)
    n = int(short.sum())
    if n:
        warnings.warn(
            f"{n} of {int(ran.sum())} runs did not reach the circle (within 2 mm) in their {duration:g} s "
            "without diverging: too short to tell whether they track it (they count as not stable); "
            "simulate longer (--duration)",
            StudyWarning,
            stacklevel=4,  # the study's caller (through the collects_warnings wrapper)
        )
    return n


def need_positive(values: Any, what: str) -> None:
    """Raise :class:`FigureNotDrawn` unless some of ``values`` are finite and > 0 (a log axis needs one)."""
    v = np.asarray(values, dtype=float)
    if not np.any(np.isfinite(v) & (v > 0)):
        raise FigureNotDrawn(f"no run has a finite, positive {what} to plot (every run diverged or failed?)")


@dataclass
class StudyResult:
    """A study's table, its headline numbers and the files written.

    Attributes:
        name: "xi", "initial" or "payload".
        table: one row per run (:func:`vfc_pin.sweep` columns plus the study's).
        info: the headline numbers (for the ξ study: ``empirical_bound``,
            ``largest_unstable``, ``min_xi``, ...), JSON-serialisable.
        paths: CSV (and Parquet), PNG and JSON summary written, if ``out`` was given.
    """

    name: str
    table: pd.DataFrame
    info: dict[str, Any]
    paths: list[Path] = field(default_factory=list)


_METRICS = (
    "rms_velocity_error",
    "rms_velocity_error_1",
    "rms_velocity_error_2",
    "max_distance",
    "on_curve_fraction",
    "time_to_reach",
    "settle_time",
    "lost",
    "saturation_fraction",
)


#: the tallies of the runs' warnings of the study running now (see :func:`collects_warnings`)
_TALLIES: contextvars.ContextVar[list[Any] | None] = contextvars.ContextVar("study_warnings", default=None)


def collects_warnings(study: Callable[..., StudyResult]) -> Callable[..., StudyResult]:
    """Decorate a study: its sweeps' warnings are shown once per kind, for the whole study.

    Each :func:`sweep_table` call inside records its runs' warnings instead of
    showing them; :func:`write_files` shows each kind once with the number of
    runs that raised it and puts them in the JSON summary (``warnings``).
    """

    @functools.wraps(study)
    def wrapper(*args: Any, **kwargs: Any) -> StudyResult:
        token = _TALLIES.set([])
        try:
            return study(*args, **kwargs)
        finally:
            _TALLIES.reset(token)

    return wrapper


def sweep_table(*args: Any, **kwargs: Any) -> pd.DataFrame:
    """:func:`vfc_pin.sweep`, with the metric columns the studies use present even if every run failed.

    Inside a study decorated with :func:`collects_warnings` the runs' warnings
    are kept for :func:`write_files`; elsewhere the sweep shows them.
    """
    tallies = _TALLIES.get()
    table = sweep(*args, warn=tallies is None, **kwargs)
    if tallies is not None:
        tallies.append(table.attrs["warnings"])
    for col in _METRICS:
        if col not in table:
            table[col] = np.nan
    return table


def is_stable(table: pd.DataFrame, stable_distance: float) -> Any:
    """Not diverged, no error, and within ``stable_distance`` [m] of the circle after the transient."""
    dist = table["max_distance"].astype(float)
    return table["ok"] & np.isfinite(dist) & (dist <= stable_distance)


def with_flag(table: Any, name: str) -> Any:
    """The sweep's table with the boolean column ``name`` False where a run failed (or every run did)."""
    flag = table[name] if name in table else False
    table[name] = np.asarray(_bools(flag, len(table))) & table["ok"].to_numpy(bool)
    return table


def _bools(values: Any, n: int) -> np.ndarray:
    """A column of booleans with missing values as False (or n times ``values`` if it is a scalar)."""
    if np.isscalar(values):
        return np.full(n, bool(values))
    return np.array([bool(v) if v == v and v is not None else False for v in values], dtype=bool)


def write_files(
    name: str,
    table: pd.DataFrame,
    info: dict[str, Any],
    out: str | Path | None,
    draw: Callable[[Path], None],
    figure: bool,
) -> list[Path]:
    """Show the study's warnings, then write its table, figure and JSON summary into ``out`` (if given)."""
    tallies = _TALLIES.get()
    wrapped = int(tallies is not None)  # a collects_warnings study: one more frame to its caller
    if tallies is not None:
        info["warnings"] = _warn.merge(tallies)
        tallies.clear()
        _warn.show(info["warnings"], len(table), stacklevel=4)
    if out is None:
        return []
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = save_table(table, out / f"{name}_study")
    png = out / f"{name}_study.png"
    if figure:
        try:
            draw(png)
        except FigureNotDrawn as exc:
            png.unlink(missing_ok=True)  # not a figure of an earlier run
            info["figure"] = f"not drawn: {exc}"
            warnings.warn(f"{png.name} not drawn: {exc}", StudyWarning, stacklevel=3 + wrapped)
        else:
            info["figure"] = png.name
    js = out / f"{name}_study.json"
    js.write_text(json.dumps(info, indent=2, default=json_default) + "\n")
    paths.append(js)
    if figure and png.is_file() and info["figure"] == png.name:
        paths.append(png)
    return paths


def json_default(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return str(v)


def values(x: Any, name: str, unit: str, minimum: float | None = 0.0, strict: bool = True) -> list[float]:
    """``x`` as a non-empty list of finite numbers > ``minimum`` (>= if not ``strict``), or InputError."""
    a = floats(x, name, f"a list of numbers [{unit}]").reshape(-1)
    ok = True if minimum is None else bool(np.all(a > minimum if strict else a >= minimum))
    if a.size == 0 or not np.all(np.isfinite(a)) or not ok:
        bound = "" if minimum is None else f" {'>' if strict else '>='} {minimum:g}"
        raise InputError(f"{name} must be a non-empty list of finite values{bound} [{unit}], got {x!r}", name)
    return [float(v) for v in a]


def finite_or_none(x: Any) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def new_figure(ncols: int, width: float = 5.2, height: float = 4.0) -> tuple[Any, Any]:
    """A matplotlib Figure without pyplot (no global backend is touched)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width * ncols, height), layout="constrained")
    axes = fig.subplots(1, ncols, squeeze=False)[0]
    return fig, axes
