"""The local process pool of a sweep: worker processes that the parent starts, watches and kills."""

from __future__ import annotations

import collections
import contextlib
import multiprocessing as mp
import multiprocessing.connection as mp_connection
import os
import pickle
import signal
import time
import warnings
from collections.abc import Callable, Iterator
from typing import Any

from ..exceptions import WorkerError
from ._run import AutoTimeout, Record, RunArgs, _infra_error, _Job, _run_point, _timed_out

#: Modules the forkserver imports before forking workers (saves each worker ~1 s of imports).
_PRELOAD = ("vfc_pin", "vfc_pin.paper.studies", "yourdfpy", "pandas")


def _worker_main(conn: Any, make_run: Callable[..., Any], args: RunArgs) -> None:
    """A pool worker: say ready, then run (index, kwargs) messages until None or the pipe closes."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's: it kills the workers
    conn.send_bytes(pickle.dumps(("ready", os.getpid())))
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        index, kwargs = msg
        out = _run_point(make_run, kwargs, *args)
        try:
            data = pickle.dumps((index, out))
        except Exception as exc:  # e.g. a metric that cannot be pickled back
            data = pickle.dumps((index, _infra_error(exc, "the point's result could not be returned: ")))
        conn.send_bytes(data)


class _Worker:
    """One worker process of the local pool, its pipe, and the point it runs (if any)."""

    def __init__(self, ctx: Any, make_run: Callable[..., Any], args: RunArgs) -> None:
        self.conn, child = ctx.Pipe(duplex=True)
        self.proc = ctx.Process(
            target=_worker_main, args=(child, make_run, args), daemon=True, name="vfc-sweep-worker"
        )
        try:
            self.proc.start()
        finally:
            child.close()
        self.ready = False
        self.job: _Job | None = None
        self.t0 = 0.0

    def messages(self) -> Iterator[Any]:
        """The messages waiting in the pipe (stops at a closed pipe)."""
        while True:
            try:
                if not self.conn.poll():
                    return
                data = self.conn.recv_bytes()
            except (EOFError, OSError):
                return
            yield data

    def kill(self) -> None:
        if self.proc.is_alive():
            self.proc.kill()
        self.proc.join(5)
        self.conn.close()

    def stop(self) -> None:
        """Ask the worker to exit (it is killed if it does not)."""
        with contextlib.suppress(OSError, ValueError):
            self.conn.send(None)


def _run_pool(
    make_run: Callable[..., Any],
    jobs: list[_Job],
    args: RunArgs,
    record: Record,
    max_workers: int,
    context: str,
    auto: AutoTimeout | None = None,
) -> None:
    """In local worker processes that this function starts, watches and kills.

    Each worker runs one point at a time and the parent knows which, so a
    worker that dies (a crash in compiled code) costs only its point, and a
    point that exceeds ``timeout`` has its worker killed (even if it hangs in
    compiled code) and replaced. Workers are daemons and ignore SIGINT: a
    Ctrl-C reaches the parent, which kills them all. With ``auto``
    (``timeout="auto"``) the limit is asked of it at every turn, so it grows
    as slower runs finish.
    """
    transient, reach_tol, fixed_timeout = args
    ctx = mp.get_context(context)
    if context == "forkserver":
        # Workers fork from a server that has already imported these (once per
        # interpreter: no effect if the server is running already).
        ctx.set_forkserver_preload(["__main__", *_PRELOAD])
    worker_args: RunArgs = (transient, reach_tol, None)  # the parent enforces the timeout by killing
    pending = collections.deque(jobs)
    workers: list[_Worker] = []
    failed_starts = 0  # workers in a row that exited before saying ready

    def give_up(why: BaseException) -> None:
        for job in pending:
            record(job.index, _infra_error(why, ""))
        pending.clear()
        warnings.warn(str(why), RuntimeWarning, stacklevel=4)

    try:
        while pending or any(w.job is not None for w in workers):
            busy = sum(w.job is not None for w in workers)
            while pending and len(workers) < min(max_workers, busy + len(pending)):
                try:
                    workers.append(_Worker(ctx, make_run, worker_args))
                except Exception as exc:  # the start method itself failed
                    if workers:
                        break  # go on with the workers there are
                    raise WorkerError(f"{_STARTUP_FAILURE} ({type(exc).__name__}: {exc})") from exc
            if not workers:
                break
            for w in workers:
                if w.ready and w.job is None and pending:
                    job = pending.popleft()
                    try:
                        w.conn.send((job.index, job.kwargs))
                    except (OSError, ValueError):  # the worker is gone: handled below
                        pending.appendleft(job)
                        continue
                    w.job, w.t0 = job, time.monotonic()
            wait_for = None
            timeout = auto.limit() if auto is not None else fixed_timeout
            if timeout is not None:
                now = time.monotonic()
                left = [w.t0 + timeout - now for w in workers if w.job is not None]
                wait_for = max(0.0, min(left)) if left else None
            mp_connection.wait([w.conn for w in workers] + [w.proc.sentinel for w in workers], wait_for)
            for w in list(workers):
                for data in w.messages():
                    try:
                        msg = pickle.loads(data)
                    except Exception as exc:
                        if w.job is not None:
                            record(w.job.index, _infra_error(exc, "the point's result could not be read: "))
                            w.job = None
                        continue
                    if msg[0] == "ready":
                        w.ready, failed_starts = True, 0
                    else:
                        record(msg[0], msg[1])
                        w.job = None
                if w.proc.is_alive():
                    continue
                code = w.proc.exitcode
                workers.remove(w)
                w.kill()
                if w.job is not None:
                    died = RuntimeError(
                        f"the worker process died (exit code {code}) while running this point"
                    )
                    record(w.job.index, _infra_error(died, ""))
                elif not w.ready:
                    failed_starts += 1
                    if failed_starts >= max(2, min(max_workers, len(pending))):
                        give_up(RuntimeError(_STARTUP_FAILURE))
            timeout = auto.limit() if auto is not None else fixed_timeout
            if timeout is not None:
                now = time.monotonic()
                for w in list(workers):
                    if w.job is not None and now - w.t0 >= timeout:
                        workers.remove(w)
                        w.kill()
                        record(
                            w.job.index, _timed_out(timeout, "; its worker process was killed and replaced")
                        )
    except BaseException:
        for w in workers:
            w.kill()
        raise
    for w in workers:
        w.stop()
    deadline = time.monotonic() + 5.0
    for w in workers:
        w.proc.join(max(0.0, deadline - time.monotonic()))
        w.kill()


_STARTUP_FAILURE = (
    "the sweep's worker processes exited before running any point; if make_run comes from a script, "
    "put the script's code under `if __name__ == '__main__':` (workers import the script), and check "
    "that the workers can import make_run's module; executor='serial' runs without workers"
)
