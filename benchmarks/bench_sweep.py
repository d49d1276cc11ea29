"""Sweep benchmark: parallel efficiency of vfc.sweep and the per-run overhead of Dask vs the local pool.

    python benchmarks/bench_sweep.py                 # 32 full 20 s runs of the paper experiment
    python benchmarks/bench_sweep.py --duration 5    # shorter runs (say so when quoting)

Measured in one process, one after the other:

1. The same 32 runs of the paper experiment (vfc_pin.paper.studies.paper_run: field (28), robust VFC,
   friction, encoders, backward difference, torque limits; ξ log-spaced 10-100 ms so that every
   run is stable and costs about the same) serially, on the local process pool (all cores) and on a
   Dask LocalCluster (one single-threaded worker process per core). Speed-up = serial wall time /
   parallel wall time; efficiency = speed-up / cores. The pool's time includes starting its
   workers; the Dask time excludes starting the cluster (reported apart).
2. Overhead per run: N trivial runs (make_run returns a dict at once) through each executor; the
   wall time per run is the executor's cost of one grid point (submission, pickling, result,
   bookkeeping). The local pool is measured cold (a fresh pool, as every sweep() call makes) and
   the tables of all executors are checked equal (wall_time aside).

Each figure is the minimum over ``--repeats`` repeats (serial and pool interleaved, then Dask: a
LocalCluster's scheduler runs in this process and its threads would slow the serial runs), the
least-disturbed run; the machine may be shared, so the 1-minute load average before and after and
the CPU time / wall time of the runs (1.00 = each run had a core to itself) are printed beside them.
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import json
import os
import time
from pathlib import Path

import numpy as np
import pandas as pd

import vfc_pin as vfc
from vfc_pin.paper.studies import TRANSIENT, paper_run


def paper_metrics(xi: float, duration: float) -> dict[str, float]:
    """paper_run's summary plus the CPU time the run got (wall / CPU shows how contended the cores were)."""
    c0, w0 = time.process_time(), time.perf_counter()
    # the paper's transient, or half a shorter run (summary() refuses a transient as long as the run)
    s = paper_run(xi=xi, duration=duration).summary(transient=min(TRANSIENT, duration / 2))
    s["cpu_time"], s["own_wall"] = time.process_time() - c0, time.perf_counter() - w0
    return s


def trivial(i: int) -> dict[str, float]:
    """A run that costs nothing: what remains is the executor's overhead."""
    return {"y": float(i)}


def _warm() -> None:
    import vfc_pin.paper.studies  # noqa: F401


def _timed(fn, *args, **kwargs):
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t0


def _sources_digest() -> str:
    root = Path(vfc.__file__).parent
    h = hashlib.sha256()
    for p in sorted(root.rglob("*.py")):
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def _cpu_share(t: pd.DataFrame) -> float:
    """Mean CPU time / wall time of the runs: 1.0 = each run had a core to itself."""
    return float((t["cpu_time"] / t["own_wall"]).mean())


def _same(a: pd.DataFrame, b: pd.DataFrame) -> bool:
    timing = [c for c in ("wall_time", "cpu_time", "own_wall") if c in a]
    try:
        pd.testing.assert_frame_equal(a.drop(columns=timing), b.drop(columns=timing))
    except AssertionError:
        return False
    return True


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=32, help="paper-experiment runs")
    ap.add_argument("--duration", type=float, default=20.0, help="simulated time per run [s]")
    ap.add_argument("--repeats", type=int, default=3, help="interleaved repeats; the minimum counts")
    ap.add_argument("--trivial", type=int, default=400, help="trivial runs for the overhead figure")
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--json", default=None, help="also write the numbers here")
    args = ap.parse_args()

    cores = os.cpu_count() or 1
    load0 = os.getloadavg()[0]
    digest = _sources_digest()
    run = functools.partial(paper_metrics, duration=args.duration)
    grid = {"xi": [float(x) for x in np.geomspace(0.01, 0.1, args.runs)]}
    triv_grid = {"i": list(range(args.trivial))}
    res: dict[str, object] = {
        "cores": cores,
        "runs": args.runs,
        "duration": args.duration,
        "repeats": args.repeats,
    }
    print(
        f"{args.runs} runs of the paper experiment, {args.duration:g} s each; {cores} cores; "
        f"min of {args.repeats} interleaved repeats"
    )
    # This process's one-off imports (the URDF reader) stay out of the serial time.
    paper_run(xi=0.025, duration=0.01)

    executors: dict[str, object] = {"serial": "serial", "pool": None}
    if not args.no_dask:
        executors["dask"] = None  # filled once the local executors are done
    walls: dict[str, list[float]] = {k: [] for k in executors}
    shares: dict[str, list[float]] = {k: [] for k in executors}
    overhead: dict[str, list[float]] = {k: [] for k in executors}
    tables: dict[str, pd.DataFrame] = {}
    triv: dict[str, pd.DataFrame] = {}

    def measure(name: str, ex: object) -> None:
        tables[name], t = _timed(vfc.sweep, run, grid, ex)
        walls[name].append(t)
        shares[name].append(_cpu_share(tables[name]))
        triv[name], t = _timed(vfc.sweep, trivial, triv_grid, ex)
        overhead[name].append(1e3 * t / args.trivial)

    # Serial and pool first, interleaved, with no Dask in this process: a LocalCluster runs its
    # scheduler in this process, and its threads would slow the serial runs (the GIL).
    for _ in range(args.repeats):
        measure("serial", "serial")
        measure("pool", None)
    if not args.no_dask:
        from dask.distributed import Client, LocalCluster

        cluster, t_start = _timed(
            LocalCluster,
            n_workers=cores,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            host="127.0.0.1",
        )
        res["dask_start_s"] = t_start
        try:
            with Client(cluster) as client:
                client.run(_warm)  # the imports, as the pool's forkserver preload does them
                for _ in range(args.repeats):
                    measure("dask", client)
        finally:
            cluster.close()

    t_serial = min(walls["serial"])
    print(f"serial        {t_serial:7.2f} s  ({t_serial / args.runs:.3f} s/run)")
    res["serial_s"] = t_serial
    for name, label in (("pool", "process pool"), ("dask", "Dask")):
        if name not in walls:
            continue
        t = min(walls[name])
        sp = t_serial / t
        extra = (
            f"  [{tables[name].attrs['executor']}]" if name == "pool" else "  (cluster start not included)"
        )
        print(f"{label:13s} {t:7.2f} s  speed-up {sp:.2f}, efficiency {sp / cores:.2f}{extra}")
        res.update({f"{name}_s": t, f"{name}_speedup": sp, f"{name}_efficiency": sp / cores})
        res[f"{name}_table_equal"] = _same(tables["serial"], tables[name])
        res[f"trivial_{name}_equal"] = _same(triv["serial"], triv[name])
    for name in walls:
        res[f"cpu_share_{name}"] = max(shares[name])
        res[f"trivial_{name}_ms"] = min(overhead[name])
        res[f"all_walls_{name}_s"] = [round(w, 2) for w in walls[name]]
    print(
        "CPU time / wall time per run (1.00 = a core of its own): "
        + ", ".join(f"{k} {max(v):.2f}" for k, v in shares.items())
    )
    if "dask_start_s" in res:
        print(f"Dask LocalCluster start: {res['dask_start_s']:.2f} s")
    print(
        f"overhead per run ({args.trivial} trivial runs): "
        + ", ".join(f"{k} {min(v):.3f} ms" for k, v in overhead.items())
        + "  (pool: a fresh pool per sweep() call, start-up included)"
    )
    res["load_before"], res["load_after"] = load0, os.getloadavg()[0]
    print(
        "tables equal across executors: "
        + ", ".join(f"{k[:-6]}={v}" for k, v in res.items() if k.endswith("_equal"))
    )
    print(f"1-min load average: {res['load_before']:.2f} before, {res['load_after']:.2f} after")
    if _sources_digest() != digest:
        res["sources_changed"] = True
        print("WARNING: vfc_pin's sources changed during the run (workers may have run other code)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(res, f, indent=2)


if __name__ == "__main__":
    main()
