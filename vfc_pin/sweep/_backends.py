"""Where a sweep runs: the choice of backend, the pickling check, and the serial, executor and Dask runners.

The local process pool, the default, has a module of its own (``_pool.py``).
Dask is imported only when a Dask client or address is given.
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import multiprocessing as mp
import os
import pickle
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from .._checks import describe
from ..exceptions import InputError, OptionalDependencyError
from ._run import AutoTimeout, Record, RunArgs, _infra_error, _Job, _run_point

_DASK_SCHEMES = ("tcp://", "tls://", "inproc://", "ucx://", "ws://", "wss://")


def _backend(executor: Any, max_workers: Any, mp_context: Any, n_jobs: int) -> tuple[str, str, int, str]:
    """(backend, label, workers, start method) for ``executor``; InputError for anything else."""
    if isinstance(executor, str) and executor.startswith(_DASK_SCHEMES):
        try:
            import distributed  # noqa: F401
        except ImportError as exc:
            raise OptionalDependencyError("distributed", "dask", "a sweep on a Dask cluster") from exc
        return "dask", f"dask({executor})", 0, ""
    if executor is None or (isinstance(executor, str) and executor == "processes"):
        workers = max_workers if max_workers is not None else (os.cpu_count() or 1)
        if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
            raise InputError(f"max_workers must be an integer >= 1, got {max_workers!r}", "max_workers")
        context = mp_context or _default_context()
        if not isinstance(context, str) or context not in mp.get_all_start_methods():
            raise InputError(
                f"mp_context must be one of {mp.get_all_start_methods()}, got {context!r}", "mp_context"
            )
        return "processes", f"processes({min(int(workers), n_jobs)}, {context})", int(workers), context
    if isinstance(executor, str) and executor == "serial":
        return "serial", "serial", 1, ""
    if _is_dask_client(executor):
        return "dask", f"dask({executor.scheduler.address})", 0, ""
    if isinstance(executor, cf.Executor):
        return "executor", type(executor).__name__, 0, ""
    raise InputError(
        "executor must be None/'processes', 'serial', a dask.distributed.Client, a scheduler "
        f"address 'tcp://host:port' or a concurrent.futures.Executor, got {describe(executor)}",
        "executor",
    )


def _is_dask_client(obj: Any) -> bool:
    mod = type(obj).__module__ or ""
    if not mod.startswith("distributed"):
        return False
    distributed = sys.modules.get("distributed")
    return distributed is not None and isinstance(obj, distributed.Client)


def _default_context() -> str:
    methods = mp.get_all_start_methods()
    return "forkserver" if "forkserver" in methods else "spawn"


def _check_picklable(make_run: Callable[..., Any], points: list[dict[str, Any]], backend: str) -> None:
    name = getattr(make_run, "__qualname__", type(make_run).__name__)
    hint = (
        "define make_run as a module-level function (not a lambda, a nested function or a bound "
        "method of an unpicklable object) in a module the workers can import; "
        "functools.partial of such a function is fine; or use executor='serial'"
    )
    if backend == "dask":
        try:
            import cloudpickle

            dumps: Callable[[Any], bytes] = cloudpickle.dumps
        except ImportError:  # pragma: no cover - distributed depends on cloudpickle
            dumps = pickle.dumps
    else:
        dumps = pickle.dumps
        if getattr(make_run, "__module__", None) == "__main__":
            main = sys.modules.get("__main__")
            if main is not None and not getattr(main, "__file__", None):
                raise InputError(
                    f"make_run {name!r} is defined in an interactive __main__ (a notebook or the REPL), "
                    f"which worker processes cannot import; {hint}, or pass a Dask client",
                    "make_run",
                )
    try:
        dumps(make_run)
    except Exception as exc:
        raise InputError(
            f"make_run {name!r} cannot be pickled for the {backend} executor ({type(exc).__name__}: {exc}); "
            f"{hint}",
            "make_run",
        ) from exc
    for i, p in enumerate(points):
        try:
            dumps(p)
        except Exception as exc:
            raise InputError(
                f"grid point {i} {p!r} cannot be pickled for the {backend} executor "
                f"({type(exc).__name__}: {exc})",
                "grid",
            ) from exc


def _run_serial(
    make_run: Callable[..., Any],
    jobs: list[_Job],
    args: RunArgs,
    record: Record,
    auto: AutoTimeout | None = None,
) -> None:
    transient, reach_tol, timeout = args
    for job in jobs:
        limit = auto.limit() if auto is not None else timeout
        record(job.index, _run_point(make_run, job.kwargs, transient, reach_tol, limit))


def _run_executor(
    ex: cf.Executor, make_run: Callable[..., Any], jobs: list[_Job], args: RunArgs, record: Record
) -> None:
    """On a caller's executor (not shut down here)."""
    futs = {ex.submit(_run_point, make_run, job.kwargs, *args): job for job in jobs}
    try:
        for fut in cf.as_completed(futs):
            job = futs[fut]
            try:
                out = fut.result()
            except Exception as exc:
                out = _infra_error(exc, "the executor failed to run this point: ")
            record(job.index, out)
    except BaseException:
        for fut in futs:
            fut.cancel()
        raise


def _run_dask(
    client: Any, make_run: Callable[..., Any], jobs: list[_Job], args: RunArgs, record: Record
) -> None:
    from distributed import as_completed

    token = hashlib.sha256(f"{time.time_ns()}|{os.getpid()}|{id(jobs)}".encode()).hexdigest()[:12]
    futs = {}
    for job in jobs:
        fut = client.submit(
            _run_point, make_run, job.kwargs, *args, key=f"vfc-sweep-{token}-{job.index}", pure=False
        )
        futs[fut.key] = (fut, job)
    try:
        for fut in as_completed([f for f, _ in futs.values()]):
            _, job = futs[fut.key]
            if fut.status == "error":
                exc = fut.exception()
                out = _infra_error(exc, "the Dask cluster failed to run this point: ")
            elif fut.status == "cancelled":
                out = _infra_error(RuntimeError("cancelled"), "the Dask task was ")
            else:
                out = fut.result()
            record(job.index, out)
    except BaseException:
        client.cancel([f for f, _ in futs.values()])
        raise
