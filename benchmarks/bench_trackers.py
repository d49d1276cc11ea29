"""The trackers on the compiled loop: the paper's 20 s experiment with each tracker, reference loop vs fastn.

Run: ``python benchmarks/bench_trackers.py`` (``--duration``, ``--repeat``). For each tracker
(``ComputedTorqueTracker``, ``PIDTracker``; fixed clock and re-timed with e0 = 5 mm) on the paper's arm
with its plant options (stick-slip friction, encoders, backward-difference velocities, torque limits):
the CPU time of ``simulate(..., engine="reference")`` and of ``engine="fastn"``, interleaved, the minimum
of ``--repeat`` runs each, and their ratio (both measured in the same process, so comparable across
machines). Both engines give the same run bit for bit (``tests/control/test_tracking.py``).
"""

from __future__ import annotations

import argparse
import os
import platform
import time
import warnings

import numpy as np

import vfc_pin as vfc
from vfc_pin import paper
from vfc_pin.control import ComputedTorqueTracker, PIDTracker, trajectory_for

clock = time.process_time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=3, help="runs per engine, the minimum kept")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    arm = vfc.paper_arm()
    circle = vfc.fields.PaperCircle()
    jf = vfc.fields.task_to_joint(circle, arm)
    q0 = np.deg2rad(paper.Q0_DEG)
    traj = trajectory_for(circle, arm.task_position(q0))
    opts = paper.plant_options()
    lim = arm.torque_limits

    def make(kind: str, retime: float | None):
        if kind == "PIDTracker":
            return PIDTracker(
                traj, arm, jf, np.diag([3.0, 0.2]), sample_time=0.0025, torque_limits=lim, retime=retime
            )
        return ComputedTorqueTracker(traj, arm, jf, sample_time=0.0025, torque_limits=lim, retime=retime)

    print(
        f"# vfc_pin trackers — CPython {platform.python_version()}, {os.cpu_count()} CPUs, CPU time, "
        f"{args.duration:g} s simulated, min of {args.repeat}, 1-min load {os.getloadavg()[0]:.2f}"
    )
    print(f"{'tracker':22s} {'clock':>9s} {'reference s':>12s} {'fastn s':>9s} {'ref/fastn':>10s}")
    for kind in ("ComputedTorqueTracker", "PIDTracker"):
        for retime in (None, 5e-3):
            vfc.simulate(
                arm, make(kind, retime), q0, duration=0.05, **opts
            )  # numba compiles or loads, untimed
            times: dict[str, list[float]] = {"reference": [], "fastn": []}
            for _ in range(args.repeat):
                for engine, ts in times.items():
                    ctrl = make(kind, retime)
                    t0 = clock()
                    res = vfc.simulate(arm, ctrl, q0, duration=args.duration, engine=engine, **opts)
                    ts.append(clock() - t0)
                    assert res.info["engine"] == engine
            ref, fast = min(times["reference"]), min(times["fastn"])
            name = "fixed" if retime is None else "re-timed"
            print(f"{kind:22s} {name:>9s} {ref:12.3f} {fast:9.3f} {ref / fast:10.2f}")


if __name__ == "__main__":
    main()
