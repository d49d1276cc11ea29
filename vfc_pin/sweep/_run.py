"""One run of a sweep, in whichever process runs it: the call with its timeout, its metrics, its row.

A run's outcome is a plain dict (``metrics``, ``error``, ``traceback``,
``wall_time``, ``timed_out``, ``ran``), the same whatever executor ran it, so
that it pickles back from a worker process or a Dask worker.
"""

from __future__ import annotations

import contextlib
import fnmatch
import math
import signal
import threading
import time
import traceback
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..exceptions import SimulationDiverged
from ..result import SimulationResult
from ._grid import _plain
from ._warn import caught

# Metric names whose NaN leaves a row ok (documented as vfc_pin.sweep.NAN_MEANS_NONE, in __init__.py).
NAN_MEANS_NONE = ("time_to_*", "*_time", "*distance*", "*on_curve*")


@dataclass
class _Job:
    index: int
    kwargs: dict[str, Any]


Record = Callable[[int, dict[str, Any]], None]
RunArgs = tuple[float | None, float, float | None]  # transient, reach_tol, timeout


class _RunTimeout(BaseException):
    """Raised into a run that exceeded its ``timeout`` (a BaseException: ``except Exception`` lets it by)."""


@contextlib.contextmanager
def _alarm(timeout: float) -> Iterator[None]:
    """SIGALRM after ``timeout`` [s] raises _RunTimeout in the main thread (interrupts Python code)."""
    state = {"armed": True}

    def handler(signum: int, frame: Any) -> None:
        if state["armed"]:
            raise _RunTimeout

    old = signal.signal(signal.SIGALRM, handler)
    signal.setitimer(signal.ITIMER_REAL, timeout)
    try:
        yield
    finally:
        state["armed"] = False  # first: an alarm landing now must not escape
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, old)


def _call(make_run: Callable[..., Any], kwargs: dict[str, Any], timeout: float | None) -> Any:
    """``make_run(**kwargs)``, raising _RunTimeout after ``timeout`` seconds.

    In the main thread (serial sweeps, process workers) SIGALRM interrupts the
    run; elsewhere (Dask or your executor's threads) the run goes on in a
    daemon thread that is abandoned: its row says it timed out, but the
    thread cannot be killed and keeps its worker busy until it returns.
    """
    if timeout is None:
        return make_run(**kwargs)
    if threading.current_thread() is threading.main_thread() and hasattr(signal, "setitimer"):
        with _alarm(timeout):
            return make_run(**kwargs)
    box: dict[str, Any] = {}

    def target() -> None:
        try:
            box["value"] = make_run(**kwargs)
        except BaseException as exc:  # re-raised in the caller's thread below
            box["error"] = exc

    th = threading.Thread(target=target, daemon=True, name="vfc-sweep-run")
    th.start()
    th.join(timeout)
    if th.is_alive():
        raise _RunTimeout
    if "error" in box:
        raise box["error"]
    return box["value"]


def _metrics(out: Any, transient: float | None, reach_tol: float) -> dict[str, Any]:
    if isinstance(out, SimulationResult):
        return out.summary(transient=transient, reach_tol=reach_tol)
    if isinstance(out, Mapping):
        return {str(k): _plain(v) for k, v in out.items()}
    raise TypeError(
        f"make_run returned {type(out).__name__}; expected a SimulationResult or a dict of metrics"
    )


def _nan_allowed(name: str) -> bool:
    return any(fnmatch.fnmatchcase(name, pat) for pat in NAN_MEANS_NONE)


def _not_ok(metrics: dict[str, Any]) -> str:
    """Why a finished, not diverged run is still not ok ("" if it is ok): its numbers are not real."""
    bad = [
        k for k, v in metrics.items() if isinstance(v, float) and not math.isfinite(v) and not _nan_allowed(k)
    ]
    if bad:
        shown = ", ".join(f"{k} = {metrics[k]}" for k in bad[:5]) + (", ..." if len(bad) > 5 else "")
        return f"non-finite metric(s): {shown}"
    return ""


#: ``timeout="auto"``: a run may take this many times the slowest finished run of the sweep ...
AUTO_TIMEOUT_FACTOR = 10.0
#: ... and at least this long [s] (runs of a few ms jitter by more than 10x) ...
AUTO_TIMEOUT_MIN = 10.0
#: ... and, until a run has finished (nothing to compare with), this long [s]
AUTO_TIMEOUT_FIRST = 3600.0


class AutoTimeout:
    """``timeout="auto"``: the limit of a run, from the wall times of the runs finished so far.

    ``max(AUTO_TIMEOUT_MIN, AUTO_TIMEOUT_FACTOR * slowest)``, where slowest is
    the longest wall time [s] of the runs that returned (or diverged), those
    resumed from a saved table included; :data:`AUTO_TIMEOUT_FIRST` until one
    has. A run that raises, or times out, does not move the limit.
    """

    def __init__(self, finished: list[dict[str, Any]]) -> None:
        self.slowest: float | None = None
        for out in finished:
            self.observe(out)

    def observe(self, out: Mapping[str, Any]) -> None:
        """Take a finished run's wall time into account."""
        wall = out.get("wall_time")
        if out.get("ran") and isinstance(wall, float) and math.isfinite(wall):
            self.slowest = wall if self.slowest is None else max(self.slowest, wall)

    def limit(self) -> float:
        """The limit [s] of a run that starts now."""
        if self.slowest is None:
            return AUTO_TIMEOUT_FIRST
        return max(AUTO_TIMEOUT_MIN, AUTO_TIMEOUT_FACTOR * self.slowest)

    def explain(self) -> str:
        """What the error of a run that timed out adds: where its limit came from."""
        rule = (
            f"no run had finished yet (then the limit is {AUTO_TIMEOUT_FIRST:g} s)"
            if self.slowest is None
            else f"{AUTO_TIMEOUT_FACTOR:g} x the slowest finished run, {self.slowest:.3g} s, and at least "
            f"{AUTO_TIMEOUT_MIN:g} s"
        )
        return f" (timeout='auto': {rule}; pass timeout=seconds to set it, or None for no limit)"


def _timed_out(timeout: float, how: str) -> dict[str, Any]:
    return {
        "metrics": {},
        "error": f"TimeoutError: the run did not finish within timeout = {timeout:g} s{how}",
        "traceback": "",
        "wall_time": float(timeout),
        "timed_out": True,
        "ran": False,
    }


def _run_point(
    make_run: Callable[..., Any],
    kwargs: dict[str, Any],
    transient: float | None,
    reach_tol: float,
    timeout: float | None = None,
) -> dict[str, Any]:
    """Run one point and return its metrics, error and wall time (never raises an ``Exception``).

    ``ran`` says whether ``make_run`` returned (or diverged): a resumed sweep
    keeps those rows and runs the others again. ``warnings`` lists the
    warnings the run raised, ``[category path, message]`` (see ``_warn.py``).
    """
    t0 = time.perf_counter()
    error, tb, ran = "", "", False
    metrics: dict[str, Any] = {}
    raised: list[list[str]] = []
    try:
        with caught(raised), np.errstate(all="ignore"):  # a diverging run overflows; the table says so
            out = _call(make_run, kwargs, timeout)
            ran = True
            metrics = _metrics(out, transient, reach_tol)
            if not metrics.get("diverged", False):  # a divergence is reason enough
                error = _not_ok(metrics)
    except SimulationDiverged as exc:  # raise_on_divergence=True: a divergence, not an error
        ran = True
        metrics = {"diverged": True, "diverged_time": float(exc.time), "diverged_reason": exc.reason}
    except _RunTimeout:
        assert timeout is not None
        return _timed_out(timeout, " (interrupted)")
    except (Exception, SystemExit) as exc:
        metrics = {}
        error = f"{type(exc).__name__}: {exc}"
        tb = traceback.format_exc()
    wall = time.perf_counter() - t0
    return {
        "metrics": metrics,
        "error": error,
        "traceback": tb,
        "wall_time": wall,
        "timed_out": False,
        "ran": ran,
        "warnings": raised,
    }


def _infra_error(exc: BaseException, what: str) -> dict[str, Any]:
    return {
        "metrics": {},
        "error": f"{type(exc).__name__}: {what}{exc}",
        "traceback": "".join(traceback.format_exception(type(exc), exc, exc.__traceback__)),
        "wall_time": float("nan"),
        "timed_out": False,
        "ran": False,
    }
