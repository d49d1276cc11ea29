"""Soak test of vfc.sweep (issue #31): 1,000 runs on 2 processes, 5 % failures, 2 % hung runs.

The sweep runs under the default timeout (``timeout="auto"``) with ``save=``;
it is killed with SIGKILL half-way (the sweep process alone, as the OOM killer
would), resumed with ``resume=True``, and its table is compared with that of
an unbroken serial sweep of the points that do not hang. It prints the rows by
status, the wall times and the peak memory (RSS) of the sweep process and of
its worker processes, sampled every 0.2 s, with the sweep process's RSS as the
runs go (flat: the table grows by a few KiB a run).

Each run is 0.25 s of the paper's experiment (~0.06 s of CPU). Run::

    python benchmarks/soak_sweep.py            # ~5 minutes on 2 cores
    python benchmarks/soak_sweep.py --n 200    # a shorter one
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

FAIL_EVERY = 20  # i % 20 == 7 raises: 5 %
HANG_EVERY = 50  # i % 50 == 23 hangs: 2 %
DURATION = 0.25  # [s] simulated per run


def soak_run(i: int, duration: float = DURATION) -> object:
    """Point i: hangs (2 %), raises (5 %) or runs ``duration`` s of the paper's experiment."""
    if i % HANG_EVERY == 23:
        time.sleep(10**6)
    if i % FAIL_EVERY == 7:
        raise RuntimeError(f"injected failure at point {i}")
    from vfc_pin.paper.setup import paper_run

    return paper_run(xi=0.02 + 0.001 * (i % 40), duration=duration)


class _Memory:
    """Samples the RSS [bytes] of this process and of its descendants (the workers) every ``every`` s."""

    def __init__(self, every: float = 0.2) -> None:
        import psutil

        self.me = psutil.Process()
        self.peak_self = self.peak_workers = 0
        self.trace: list[tuple[float, int]] = []  # (time, this process's RSS)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, args=(every,), daemon=True)
        self._t0 = time.monotonic()
        self._thread.start()

    def _loop(self, every: float) -> None:
        import psutil

        while not self._stop.is_set():
            rss = self.me.memory_info().rss
            self.peak_self = max(self.peak_self, rss)
            self.trace.append((time.monotonic() - self._t0, rss))
            for child in self.me.children(recursive=True):
                try:
                    if child.name().startswith("python") or "vfc" in " ".join(child.cmdline()):
                        self.peak_workers = max(self.peak_workers, child.memory_info().rss)
                except psutil.Error:
                    pass
            self._stop.wait(every)

    def stop(self) -> dict[str, object]:
        self._stop.set()
        self._thread.join()
        n = len(self.trace)
        marks = {f"{p}%": round(self.trace[min(n - 1, n * p // 100)][1] / 2**20, 1) for p in (10, 50, 90)}
        return {
            "peak_rss_sweep_MiB": round(self.peak_self / 2**20, 1),
            "peak_rss_worker_MiB": round(self.peak_workers / 2**20, 1),
            "rss_sweep_MiB_at": marks,
        }


def child(n: int, stem: str, resume: bool) -> None:
    """One sweep (the process the soak kills, or the one that resumes); prints its figures as JSON."""
    import vfc_pin as vfc

    mem = _Memory()
    t0 = time.monotonic()
    table = vfc.sweep(
        soak_run, {"i": list(range(n))}, max_workers=2, save=stem, resume=resume, progress=False
    )
    wall = time.monotonic() - t0
    figures = mem.stop()
    table.to_pickle(stem + ".pkl")
    figures.update(wall_s=round(wall, 1), resumed=int(table.attrs["resumed"]), rows=len(table))
    print("FIGURES " + json.dumps(figures), flush=True)


def _rows(journal: Path) -> int:
    return max(0, len(journal.read_text().splitlines()) - 1) if journal.exists() else 0


def _status(table: object) -> dict[str, int]:
    t = table  # a DataFrame
    timed = t["timed_out"].astype(bool)  # type: ignore[index]
    ok = t["ok"].astype(bool)  # type: ignore[index]
    return {"ok": int(ok.sum()), "error": int((~ok & ~timed).sum()), "timed out": int(timed.sum())}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=1000, help="runs (default 1000)")
    p.add_argument("--child", default=None, help=argparse.SUPPRESS)
    p.add_argument("--resume", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.child:
        child(args.n, args.child, args.resume)
        return 0

    import pandas as pd

    import vfc_pin as vfc

    here = Path(__file__).resolve()
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(here.parents[1]), os.environ.get("PYTHONPATH", "")]),
    }
    with tempfile.TemporaryDirectory(prefix="vfc-soak-") as tmp:
        stem = str(Path(tmp) / "soak")
        journal = Path(stem + ".jsonl")
        cmd = [sys.executable, str(here), "--n", str(args.n), "--child", stem]
        t0 = time.monotonic()
        first = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, text=True, start_new_session=True)
        while _rows(journal) < args.n // 2 and first.poll() is None:
            time.sleep(0.05)
        killed_at = _rows(journal)
        os.kill(first.pid, signal.SIGKILL)  # the sweep process alone
        first.wait()
        t_kill = time.monotonic() - t0
        try:
            os.killpg(first.pid, signal.SIGKILL)  # then what it left: its forkserver, a hung worker
        except ProcessLookupError:
            pass
        print(f"phase 1: killed with SIGKILL after {killed_at} of {args.n} runs, {t_kill:.1f} s")

        second = subprocess.run(
            [*cmd, "--resume"], env=env, stdout=subprocess.PIPE, text=True, check=True, start_new_session=True
        )
        figures = json.loads(second.stdout.split("FIGURES ", 1)[1])
        total = time.monotonic() - t0
        table = pd.read_pickle(stem + ".pkl")  # the resumed sweep's table, exactly
        print(
            f"phase 2: resumed {figures['resumed']} rows, ran {args.n - figures['resumed']}, "
            f"{figures['wall_s']} s"
        )
        print(f"rows: {len(table)} of {args.n}; by status: {_status(table)}")
        print(f"wall time: {total:.1f} s in all (kill at {t_kill:.1f} s)")
        print(
            f"peak RSS (resumed sweep): sweep process {figures['peak_rss_sweep_MiB']} MiB, "
            f"largest worker {figures['peak_rss_worker_MiB']} MiB; sweep process at 10/50/90 % of its "
            f"run: {figures['rss_sweep_MiB_at']} MiB"
        )
        expected = {
            "ok": sum(1 for i in range(args.n) if i % HANG_EVERY != 23 and i % FAIL_EVERY != 7),
            "error": sum(1 for i in range(args.n) if i % HANG_EVERY != 23 and i % FAIL_EVERY == 7),
            "timed out": sum(1 for i in range(args.n) if i % HANG_EVERY == 23),
        }
        assert _status(table) == expected, (_status(table), expected)
        t1 = time.monotonic()
        fresh = vfc.sweep(
            soak_run,
            {"i": [i for i in range(args.n) if i % HANG_EVERY != 23]},
            "serial",
            progress=False,
            timeout=None,
        )
        ours = table[~table["timed_out"].astype(bool)].reset_index(drop=True)
        cols = [c for c in fresh.columns if c not in ("wall_time", "error")]
        try:
            pd.testing.assert_frame_equal(ours[cols], fresh[cols], check_dtype=False)
            same = ours["error"].tolist() == fresh["error"].tolist()
        except AssertionError as exc:
            print(exc)
            same = False
        print(
            f"same table as an unbroken serial sweep of the {len(fresh)} points that do not hang: {same} "
            f"({time.monotonic() - t1:.1f} s)"
        )
        return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
