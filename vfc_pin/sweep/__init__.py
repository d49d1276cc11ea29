"""Sweeps: one closed-loop run per grid point, serially, in local processes or on a Dask cluster.

:func:`sweep` calls ``make_run(**point)`` for every point of a grid and
collects one row per run into a tidy :class:`pandas.DataFrame`: the point's
parameters, then the run's metrics (:meth:`SimulationResult.summary
<vfc_pin.SimulationResult.summary>`), then ``error``, ``ok`` and
``wall_time``. The same call runs

- in local processes (the default: a :class:`concurrent.futures.ProcessPoolExecutor`
  with one worker per core, started by ``forkserver`` where the platform has it,
  else ``spawn``; never ``fork``, see below),
- serially in this process (``executor="serial"``, the reference and the
  debugger's friend),
- on any :class:`concurrent.futures.Executor` you pass,
- on a Dask cluster: a :class:`distributed.Client` (of a ``LocalCluster`` or of
  a real cluster) or a scheduler address ``"tcp://host:8786"``. Dask is an
  optional extra (``pip install 'vfc_pin[dask]'``); this module never imports
  it unless asked to.

Results do not depend on the executor or on the order of the points: each
point gets its own seed, a hash of its parameter values (and of ``seed``), and
the rows are sorted by the point's position in the grid.

A run that raises is a row whose ``error`` names the exception (its traceback
is kept in ``table.attrs["tracebacks"]``); a run that diverges is a row with
``diverged`` True; a run that exceeds ``timeout`` is a row with ``timed_out``
True (in local processes its worker is killed and replaced); a worker process
that dies (a crash in compiled code) costs only the point that killed it. The
sweep itself is never lost: with ``save=`` every finished run is appended to
``stem.jsonl`` as it finishes, Ctrl-C raises :class:`~vfc_pin.exceptions.SweepInterrupted`
carrying the finished rows (and saves them), and ``resume=True`` runs only
the points that the saved table lacks.

Why not ``fork``: the parent may hold threads (tqdm's monitor, a Dask client,
BLAS or OpenMP pools of Pinocchio's dependencies), and a forked child inherits
their locks in whatever state they were. ``forkserver`` forks workers from a
clean single-threaded server process, ``spawn`` starts fresh interpreters;
both need ``make_run`` to be importable by name (see :func:`sweep`).
"""

# One module per part: _grid (points and seeds), _run (one run: timeout, metrics, its outcome),
# _backends (choosing one; serial, executor and Dask runners), _pool (the local process pool),
# _save (the table, the journal, the saved files). sweep() itself is below.

from __future__ import annotations

import concurrent.futures as cf
import inspect
import os
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .._checks import describe, positive_scalar
from .._checks import seed as check_seed
from ..exceptions import InputError, SweepInterrupted
from . import _run, _warn
from ._backends import _backend, _check_picklable, _run_dask, _run_executor, _run_serial
from ._grid import _key, grid_points, point_seed
from ._pool import _run_pool
from ._run import RunArgs, _Job
from ._save import COLLISION_SUFFIX as COLLISION_SUFFIX
from ._save import JOURNAL_SUFFIX as JOURNAL_SUFFIX
from ._save import TRAILING_COLUMNS as TRAILING_COLUMNS
from ._save import _Journal, _stem, _tabulate, save_table

if TYPE_CHECKING:
    import pandas as pd

#: Metric names (shell patterns) whose NaN means "did not happen" or "does not apply", so a row
#: with such a NaN stays ``ok``: event times (``time_to_reach`` of a run that never reached the
#: curve, ``diverged_time`` of one that did not diverge) and distances to a curve a field lacks.
NAN_MEANS_NONE = _run.NAN_MEANS_NONE

#: ``timeout="auto"``: a run may take this many times the slowest finished run of the sweep,
AUTO_TIMEOUT_FACTOR = _run.AUTO_TIMEOUT_FACTOR
#: and at least this long [s],
AUTO_TIMEOUT_MIN = _run.AUTO_TIMEOUT_MIN
#: and, until a run has finished, this long [s].
AUTO_TIMEOUT_FIRST = _run.AUTO_TIMEOUT_FIRST


def _accepts_seed(make_run: Callable[..., Any]) -> bool:
    try:
        sig = inspect.signature(make_run)
    except (TypeError, ValueError):
        return False
    p = sig.parameters.get("seed")
    return p is not None and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)


def _check_signature(make_run: Callable[..., Any], jobs: list[_Job]) -> None:
    try:
        sig = inspect.signature(make_run)
    except (TypeError, ValueError):
        return
    for job in jobs:
        try:
            sig.bind(**job.kwargs)
        except TypeError as exc:
            raise InputError(
                f"make_run{sig} cannot be called with grid point {job.index} {job.kwargs!r}: {exc}",
                "grid",
            ) from exc


class _Progress:
    def __init__(self, total: int, progress: bool | None, desc: str) -> None:
        self.bar = None
        if progress is False or (progress is None and not sys.stderr.isatty()):
            return
        from tqdm import tqdm

        self.bar = tqdm(total=total, unit="run", desc=desc, leave=True, mininterval=0.5)

    def update(self, failed: bool) -> None:
        if self.bar is not None:
            self.bar.update(1)
            if failed:
                self.bar.set_postfix_str("some runs failed or diverged", refresh=False)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


# --------------------------------------------------------------------------- the sweep
def sweep(
    make_run: Callable[..., Any],
    grid: Mapping[str, Iterable[Any]] | Sequence[Mapping[str, Any]],
    executor: Any = None,
    *,
    max_workers: int | None = None,
    mp_context: str | None = None,
    seed: int | None = 0,
    transient: float | None = None,
    reach_tol: float = 2e-3,
    progress: bool | None = None,
    save: str | os.PathLike[str] | None = None,
    timeout: float | str | None = "auto",
    resume: bool = False,
    warn: bool = True,
) -> pd.DataFrame:
    """Run ``make_run(**point)`` for every point of ``grid`` and tabulate the results.

    Args:
        make_run: builds and runs one closed loop: ``make_run(**point)``
            returns a :class:`~vfc_pin.SimulationResult` (its ``summary()``
            becomes the row) or a dict of metrics. If it has a ``seed``
            parameter and the point does not set one, it receives
            :func:`point_seed` of the point. For processes and Dask it must be
            picklable: a module-level function (or a ``functools.partial`` of
            one) in a module that the workers can import -- not a lambda, a
            nested function, or a function typed into a notebook (use
            ``executor="serial"`` or Dask for those; Dask pickles
            interactively defined functions by value).
        grid: a dict of lists (their Cartesian product) or a list of dicts
            (explicit points), see :func:`grid_points`.
        executor: where to run:

            - ``None`` or ``"processes"``: local processes, ``max_workers``
              (default ``os.cpu_count()``) at a time;
            - ``"serial"``: one after the other in this process;
            - a :class:`distributed.Client` (``LocalCluster`` or a real cluster);
            - a scheduler address such as ``"tcp://10.0.0.5:8786"`` (a client
              is opened and closed around the sweep);
            - any :class:`concurrent.futures.Executor` (left open).
        max_workers: processes for the local pool (default: all cores).
        mp_context: start method of the local pool, "forkserver" (the default
            where available) or "spawn"; "fork" is accepted but unsafe with a
            threaded parent.
        seed: base seed mixed into every point's seed; None passes no seed.
        transient: [s] passed to ``summary()``: the residual-error metrics
            leave out the samples before it (default: 5 s, or half of each
            run if that is shorter; a transient not shorter than a run is an
            error of that run).
        reach_tol: [m] passed to ``summary()``: the distance that counts as
            having reached the curve (``time_to_reach``).
        progress: tqdm progress bar (None: when stderr is a terminal).
        save: a path stem: each run is appended to ``stem.jsonl`` as it
            finishes, and the table is written to ``stem.csv`` (and
            ``stem.parquet`` when pyarrow is installed, see
            :func:`save_table`) at the end, or when the sweep is interrupted.
            The folder is created and checked writable before any run.
        timeout: [s] per run, ``"auto"`` (the default) or None (no limit: a
            run that hangs holds the sweep for ever). ``"auto"`` derives the
            limit from the sweep's own runs: a run may take
            :data:`AUTO_TIMEOUT_FACTOR` (10) times the slowest run finished so
            far (resumed ones included), and at least :data:`AUTO_TIMEOUT_MIN`
            (10 s); until a run has finished, :data:`AUTO_TIMEOUT_FIRST`
            (1 h). On Dask or your own executor, whose runs are all handed out
            at once, ``"auto"`` is that first limit. A run that exceeds its
            limit becomes a row with ``timed_out`` True and an ``error``
            saying so (``resume=True`` runs it again). In local processes
            its worker is killed (even inside compiled code) and replaced;
            serially, in this process's main thread, SIGALRM interrupts it
            (Python code; a call into compiled code is interrupted when it
            returns); on Dask or your own executor the row is written at
            the deadline but the run's thread cannot be killed.
        resume: with ``save``, keep the runs that ``stem.jsonl`` holds (those
            whose ``make_run`` returned or diverged, matched by the point's
            values) and run only the others (missing, raised, timed out or
            interrupted). The sweep's ``seed``, ``transient`` and
            ``reach_tol`` must be the saved ones; ``make_run`` is assumed to
            be the same. Without a saved table every point runs.
        warn: show the runs' warnings, each kind once (messages that differ
            only in their numbers are one kind) with the number of runs that
            raised it, in its own category, after the sweep. False: only
            record them in ``table.attrs["warnings"]``. The runs' warnings
            are caught where the run executes in a main thread (serially,
            in local processes); on Dask's or an executor's threads they are
            shown as Python shows them.

    Returns:
        A DataFrame with one row per point in grid order: the parameters,
        ``seed`` (when passed), the metrics (a metric named like a parameter
        gets the suffix ``_result``, e.g. ``duration_result``), then
        ``diverged`` (if the metrics lack it), ``timed_out``, ``error`` (""
        or "ExceptionType: message", or why a finished run is not ok) and
        ``ok`` and ``wall_time`` (seconds spent in the run). ``ok`` means no
        error, not diverged, and real numbers: a NaN or infinite metric makes
        the row not ok (its ``error`` names it) except the metrics whose NaN
        means "did not happen" or "does not apply" (:data:`NAN_MEANS_NONE`:
        ``time_to_reach`` of a run that never reached the curve, the distance
        metrics of a field without one, ...). Metrics of a failed run are NaN.
        ``table.attrs`` holds ``executor``, ``seed``, ``timeout``, ``resumed``
        (rows taken from the saved table), ``tracebacks`` (point index ->
        traceback of the runs that raised) and ``warnings`` (one dict per
        kind: ``category``, ``message``, ``runs``, ``messages``).

    Raises:
        InputError: a bad grid, a point that ``make_run`` cannot accept,
            ``make_run`` or a point that cannot be pickled for the chosen
            executor, an unknown executor, a saved table that cannot be
            resumed.
        OutputError: ``save`` cannot be written (checked before any run).
        WorkerError: the local worker processes cannot be started.
        OptionalDependencyError: a Dask address without dask installed.
        SweepInterrupted: Ctrl-C (a ``KeyboardInterrupt``); its ``table``
            holds the finished rows (the others say "not run"), also saved
            with ``save``.

    Example:
        Stop a long sweep with Ctrl-C and continue it later::

            vfc.sweep(run, grid, save="out/table", timeout=120.0)                # interrupted
            table = vfc.sweep(run, grid, save="out/table", timeout=120.0, resume=True)
    """
    import pandas as pd

    if not callable(make_run):
        raise InputError(f"make_run must be callable, got {type(make_run).__name__}", "make_run")
    points = grid_points(grid)
    names: list[str] = []
    for p in points:
        names.extend(k for k in p if k not in names)
    seed = check_seed(seed)
    transient = None if transient is None else positive_scalar(transient, "transient", "s", allow_zero=True)
    reach_tol = positive_scalar(reach_tol, "reach_tol", "m")
    auto: _run.AutoTimeout | None = None
    if isinstance(timeout, str):
        if timeout != "auto":
            raise InputError(
                f"timeout must be a number of seconds, 'auto' or None, got {timeout!r}", "timeout"
            )
    elif timeout is not None:
        timeout = positive_scalar(timeout, "timeout", "s")
    if not isinstance(resume, (bool, np.bool_)):
        raise InputError(f"resume must be True or False, got {describe(resume)}", "resume")
    if not isinstance(warn, (bool, np.bool_)):
        raise InputError(f"warn must be True or False, got {describe(warn)}", "warn")
    if resume and save is None:
        raise InputError("resume=True needs save=: the path of the table to continue", "resume")
    pass_seed = seed is not None and _accepts_seed(make_run)
    jobs, seeds = [], []
    for i, p in enumerate(points):
        kwargs = dict(p)
        if pass_seed and "seed" not in p:
            assert seed is not None
            kwargs["seed"] = point_seed(p, seed)
            seeds.append(kwargs["seed"])
        else:
            seeds.append(None)
        jobs.append(_Job(i, kwargs))
    _check_signature(make_run, jobs)
    fixed = None if isinstance(timeout, str) else timeout  # "auto": chosen per run below

    backend, label, workers, context = _backend(executor, max_workers, mp_context, len(jobs))
    if backend in ("processes", "dask") or (
        backend == "executor" and isinstance(executor, cf.ProcessPoolExecutor)
    ):
        _check_picklable(make_run, points, "dask" if backend == "dask" else "process")

    stem = None if save is None else _stem(save)
    header = {"vfc_pin_sweep": 1, "seed": seed, "transient": transient, "reach_tol": reach_tol}
    journal = None if stem is None else _Journal(stem, header, bool(resume))
    keys = [_key(p) for p in points]
    results: dict[int, dict[str, Any]] = {}
    if journal is not None:
        for i, k in enumerate(keys):
            if k in journal.kept:
                results[i] = journal.kept[k]
    resumed = len(results)
    todo = [job for job in jobs if job.index not in results]
    if timeout == "auto":
        auto = _run.AutoTimeout(list(results.values()))
        if backend in ("dask", "executor"):  # every run is handed out at once: the first limit
            fixed, auto = _run.AUTO_TIMEOUT_FIRST, None
    args: RunArgs = (transient, reach_tol, fixed)

    bar = _Progress(len(todo), progress, "sweep")

    def record(index: int, out: dict[str, Any]) -> None:
        if auto is not None:
            if out.get("timed_out"):
                out = {**out, "error": out["error"] + auto.explain()}
            auto.observe(out)
        results[index] = out
        if journal is not None:
            journal.add(keys[index], out)
        bar.update(bool(out["error"]) or bool(out["metrics"].get("diverged", False)))

    owned_client = None
    interrupted: KeyboardInterrupt | None = None
    try:
        if backend == "dask" and isinstance(executor, str):
            from distributed import Client

            owned_client = executor = Client(executor)
            label = f"dask({executor.scheduler.address})"
        if not todo:
            pass
        elif backend == "serial":
            _run_serial(make_run, todo, args, record, auto)
        elif backend == "processes":
            _run_pool(make_run, todo, args, record, min(workers, len(todo)), context, auto)
        elif backend == "dask":
            _run_dask(executor, make_run, todo, args, record)
        else:
            _run_executor(executor, make_run, todo, args, record)
    except KeyboardInterrupt as exc:
        interrupted = exc
    finally:
        bar.close()
        if owned_client is not None:
            owned_client.close()
        if journal is not None:
            journal.close()

    not_run = {
        "metrics": {},
        "error": "KeyboardInterrupt: not run, the sweep was interrupted",
        "traceback": "",
        "wall_time": float("nan"),
        "timed_out": False,
        "ran": False,
    }
    for job in jobs:
        results.setdefault(job.index, not_run)
    table = _tabulate(pd, points, names, seeds, results)
    table.attrs["executor"] = label
    table.attrs["seed"] = seed
    table.attrs["timeout"] = timeout
    table.attrs["resumed"] = resumed
    table.attrs["tracebacks"] = {i: r["traceback"] for i, r in sorted(results.items()) if r["traceback"]}
    table.attrs["warnings"] = _warn.tally(r for _, r in sorted(results.items()))
    if warn:
        _warn.show(table.attrs["warnings"], len(jobs))
    paths = [] if stem is None else save_table(table, stem, argument="save")
    if interrupted is not None:
        done = sum(1 for r in results.values() if r is not not_run)
        raise SweepInterrupted(table, done, len(jobs), paths) from interrupted
    return table


__all__ = [
    "AUTO_TIMEOUT_FACTOR",
    "AUTO_TIMEOUT_FIRST",
    "AUTO_TIMEOUT_MIN",
    "NAN_MEANS_NONE",
    "grid_points",
    "point_seed",
    "save_table",
    "sweep",
]
