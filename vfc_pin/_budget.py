"""Size guards: what a request will cost, estimated before it allocates, against this machine's memory.

The approach of :mod:`vfc_pin.simulate.budget`, shared by the calls whose
size an argument sets (``suggest_gains(samples=)``, a sweep's grid,
``export_html(fps=)``, the viewer's arrow ``grid``, ``curve_points(n)``):
estimate the bytes the request needs from the argument, compare them with a
budget, and refuse with an InputError that gives the estimate, the budget
and the largest value that fits -- at once, not after the machine has
started to swap.

The budget is :data:`MEMORY_SHARE` of the memory available now (psutil's
``virtual_memory().available``, else the operating system's count of free
pages, else :data:`FALLBACK_AVAILABLE_BYTES`). Requests whose cost is mostly
time (an animation's frames, the viewer's arrows) are also checked against
:data:`TIME_BUDGET`.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from .exceptions import InputError

#: the share of the available memory that one request may take
MEMORY_SHARE = 0.5
#: the available memory [bytes] assumed where it cannot be read (no psutil, no sysconf)
FALLBACK_AVAILABLE_BYTES = 4 * 2**30
#: the longest [s] that one request may be estimated to take (from per-item costs measured on a
#: 2-core machine) before it is refused: a request past it is more likely a typo than a plan
TIME_BUDGET = 1800.0


@dataclass(frozen=True)
class MemoryBudget:
    """The memory one request may take.

    Attributes:
        bytes: the budget [bytes]: ``MEMORY_SHARE`` x ``available``.
        available: the memory available [bytes] when it was read.
        source: where ``available`` comes from ("psutil", "sysconf" or "fallback").
    """

    bytes: int
    available: int
    source: str

    def describe(self) -> str:
        """'10.5 GiB (half of the 21 GiB available, psutil)'."""
        share = "half" if MEMORY_SHARE == 0.5 else f"{MEMORY_SHARE:.0%}"
        where = {
            "psutil": "available now",
            "sysconf": "free now",
            "fallback": "assumed: the available memory could not be read",
        }[self.source]
        return f"{gib(self.bytes)} ({share} of {gib(self.available)} {where})"


def available_memory() -> tuple[int, str]:
    """(bytes of memory available now, where that number comes from)."""
    try:
        import psutil

        return int(psutil.virtual_memory().available), "psutil"
    except Exception:  # not installed, or no /proc: the next source
        pass
    try:
        pages, size = os.sysconf("SC_AVPHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
        if pages > 0 and size > 0:
            return int(pages * size), "sysconf"
    except (AttributeError, ValueError, OSError):
        pass
    return FALLBACK_AVAILABLE_BYTES, "fallback"


def memory_budget() -> MemoryBudget:
    """The memory [bytes] one request may take now (see the module's docstring)."""
    avail, source = available_memory()
    return MemoryBudget(int(MEMORY_SHARE * avail), avail, source)


def gib(n: float) -> str:
    """A byte count as '3.7 GiB' (or MiB, KiB)."""
    for unit, size in (("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if abs(n) >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} bytes"


def check_memory(
    argument: str,
    value: Any,
    need: float,
    largest: Callable[[int], Any],
    what: str,
    hint: str = "",
    *,
    shown: str | None = None,
) -> None:
    """Raise InputError if a request needs more than the memory budget.

    Args:
        argument: the argument that sets the size, named in the message.
        value: its value.
        need: the estimated memory [bytes] of the request.
        largest: budget [bytes] -> the largest value of ``argument`` that
            fits (shown as "at most argument = ... fits"); a ``str`` is shown
            as it is ("at most 12000 points fit").
        what: what the memory holds, e.g. "300000 frames of 2 joint angles".
        hint: what else to do, appended to the message.
        shown: the request as the message shows it (default ``argument = value``).

    Raises:
        InputError: ``need`` is more than :func:`memory_budget`.
    """
    budget = memory_budget()
    if need <= budget.bytes:
        return
    raise _over(
        argument,
        value,
        shown,
        f"needs about {gib(need)} of memory ({what})",
        budget.describe(),
        largest(budget.bytes),
        hint,
    )


def _over(
    argument: str, value: Any, shown: str | None, need: str, budget: str, fit: Any, hint: str
) -> InputError:
    """The error of :func:`check_memory` and :func:`check_time`: the request, its need, budget, what fits."""
    at_most = fit if isinstance(fit, str) else f"{argument} = {fit!r} fits"
    more = f"; {hint}" if hint else ""
    subject = shown if shown is not None else f"{argument} = {value!r}"
    return InputError(
        f"{subject} {need}, more than the budget of {budget}: at most {at_most}{more}", argument
    )


def duration_text(seconds: float) -> str:
    """A duration as '45 s', '12 min' or '3.2 h'."""
    if seconds < 120:
        return f"{seconds:.3g} s"
    if seconds < 7200:
        return f"{seconds / 60:.3g} min"
    return f"{seconds / 3600:.3g} h"


def check_time(
    argument: str,
    value: Any,
    seconds: float,
    largest: Callable[[float], Any],
    what: str,
    hint: str = "",
    *,
    shown: str | None = None,
) -> None:
    """Raise InputError if a request is estimated to take longer than :data:`TIME_BUDGET`.

    Args:
        argument: the argument that sets the size, named in the message.
        value: its value.
        seconds: the estimated time [s] of the request.
        largest: budget [s] -> the largest value of ``argument`` that fits
            (as in :func:`check_memory`).
        what: what takes the time, e.g. "300000 frames, ~3 ms each".
        hint: what else to do, appended to the message.
        shown: the request as the message shows it (default ``argument = value``).

    Raises:
        InputError: ``seconds`` is more than :data:`TIME_BUDGET`.
    """
    if seconds <= TIME_BUDGET:
        return
    raise _over(
        argument,
        value,
        shown,
        f"would take about {duration_text(seconds)} ({what})",
        f"{duration_text(TIME_BUDGET)} (vfc_pin._budget.TIME_BUDGET)",
        largest(TIME_BUDGET),
        hint,
    )
