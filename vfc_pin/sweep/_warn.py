"""The warnings of a sweep's runs: caught in each run, counted over the sweep, shown once each.

A study scans values on purpose that warn (ξ below the sampling bound, say):
printed per run, the same warning would come dozens of times, from worker
processes, before the table. Each run records its warnings instead (in its
outcome, so they travel back from a worker process and into the journal),
and the sweep shows each *kind* once with the number of runs that raised it.
Two messages are of one kind when they differ only in their numbers.
"""

from __future__ import annotations

import contextlib
import importlib
import re
import threading
import warnings
from collections.abc import Iterable, Iterator, Mapping
from typing import Any

_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


@contextlib.contextmanager
def caught(into: list[list[str]]) -> Iterator[None]:
    """Record the warnings raised inside into ``into`` as ``[category path, message]`` pairs.

    The filters stay the caller's ("ignore" and "error" still act);
    :func:`warnings.catch_warnings` resets the once-per-location registry, so
    each run reports its own. Only in the main thread: ``catch_warnings``
    swaps process-wide state, which concurrent threads (Dask's, an executor's)
    would leave crossed, so there the warnings are shown as Python shows them.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    with warnings.catch_warnings(record=True) as got:
        yield
    seen = set()
    for w in got:
        pair = (f"{w.category.__module__}.{w.category.__qualname__}", str(w.message))
        if pair not in seen:  # a run counts once per message
            seen.add(pair)
            into.append(list(pair))


def tally(outcomes: Iterable[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The runs' warnings by kind, in order of first appearance.

    Returns:
        One dict per kind: ``category`` (its import path), ``message`` (the
        first run's), ``runs`` (how many runs raised it) and ``messages``
        (its distinct texts, which differ in their numbers).
    """
    return merge(
        [
            [{"category": c, "message": m, "runs": 1, "messages": [m]}]
            for out in outcomes
            for c, m in out.get("warnings") or ()
        ]
    )


def merge(tallies: Iterable[Iterable[Mapping[str, Any]]]) -> list[dict[str, Any]]:
    """Several tallies (one per sweep of a study) as one: the counts of a kind added up."""
    kinds: dict[tuple[str, str], dict[str, Any]] = {}
    for t in tallies:
        for w in t:
            key = (w["category"], _NUMBER.sub("#", w["message"]))
            k = kinds.setdefault(
                key, {"category": w["category"], "message": w["message"], "runs": 0, "messages": []}
            )
            k["runs"] += int(w["runs"])
            k["messages"] += [m for m in w["messages"] if m not in k["messages"]]
    return list(kinds.values())


def _category(path: str) -> type[Warning]:
    module, _, name = path.rpartition(".")
    try:
        cls = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError, ValueError):
        return UserWarning
    return cls if isinstance(cls, type) and issubclass(cls, Warning) else UserWarning


def show(kinds: Iterable[Mapping[str, Any]], total: int, stacklevel: int = 2) -> None:
    """Warn once per kind, in its own category, with how many of the ``total`` runs raised it."""
    for w in kinds:
        n = w["runs"]
        note = f"{n} of {total} runs" if total > 1 else "the run"
        if len(w["messages"]) > 1:
            note += f", with {len(w['messages'])} sets of numbers: the first's shown"
        warnings.warn(f"{w['message']} [{note}]", _category(w["category"]), stacklevel=stacklevel + 1)
