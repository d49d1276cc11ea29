"""MuJoCo's real-time factor beside ours, on the same closed loops, in the same run.

Run: ``python benchmarks/bench_mujoco.py`` (``--quick`` for 5 s runs; needs ``vfc_pin[mujoco]``).

Cases (those of bench_simulate.py): **paper**, the paper's experiment (CICESE arm, field (28),
RobustVFC ξ = 0.025 s, T_s = 2.5 ms, friction, torque limits, the paper's encoders, backward
difference); **panda**, Panda (fingers locked) on a 3-D circle with a posture field, RobustVFC
with φ̄ = g + C v, T_s = 1 ms, friction (its URDF has viscous friction only), torque limits,
backward difference. Each is simulated with ``engine="auto"`` (ours: RK4 on Pinocchio's ABA;
fastn on both arms) and ``engine="mujoco"`` (the reference loop on MuJoCo's RK4 at its
default step, ≤ 2 ms), the repeats interleaved so that load bursts hit both alike. Times are CPU
time (``time.process_time``), the minimum over ``--repeat`` runs.

Columns:
  RTF ours / RTF mujoco   simulated time / time of the whole closed loop on each engine.
  ref RTF                 ours with engine="reference" (the loop the MuJoCo engine uses), so
                          that mujoco / ref compares the plants under the same loop.
  plant us ours / mujoco  the plant alone per sample: the run's (q, v, τ) replayed through our
                          array RK4 advancer (the reference engine's plant; fastn
                          integrates the same RK4 with its stages compiled, cheaper) and
                          through ``MujocoPlant.advance``.
  steps ours / mujoco     integration steps per sample (ours adapt to the friction's stiffness).
  mj_step us              MuJoCo's ``mj_step`` alone per sample (its substeps, state already
                          set): the floor of the MuJoCo plant; advance − mj_step is our
                          copying of q, v, τ in and out.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import mujoco
import numpy as np
import pinocchio as pin
from bench_simulate import selected_cases

import vfc_pin as vfc
from vfc_pin.simulate.mujoco import MujocoPlant
from vfc_pin.simulate.plant import Plant

clock = time.process_time


def plant_per_sample(advance, res: vfc.SimulationResult) -> float:
    """Seconds per sample of ``advance`` replayed on the run's true states and applied torques."""
    Q, V, T = res.q, res.v, res.tau
    t0 = clock()
    for k in range(len(res) - 1):
        advance(Q[k], V[k], T[k])
    return (clock() - t0) / (len(res) - 1)


def mj_step_per_sample(mj: MujocoPlant, res: vfc.SimulationResult) -> float:
    """Seconds per sample of mj_step alone (the state written beforehand, outside the timing)."""
    m, d, n = mj.model, mj.data, mj.substeps
    total = 0.0
    for k in range(len(res) - 1):
        d.qpos[:], d.qvel[:], d.qfrc_applied[:] = res.q[k], res.v[k], res.tau[k]
        t0 = clock()
        mujoco.mj_step(m, d, n)
        total += clock() - t0
    return total / (len(res) - 1)


def run(name: str, case, repeat: int) -> dict:
    robot, ctrl, q0, duration, opts = case
    times: dict[str, list[float]] = {"auto": [], "reference": [], "mujoco": []}
    results = {}
    # untimed warm-up: numba compiles (or loads from its cache) the kernels at the first run
    vfc.simulate(robot, ctrl, q0, duration=0.05, progress=False, **opts)
    for _ in range(repeat):
        for engine in times:
            t0 = clock()
            results[engine] = vfc.simulate(
                robot, ctrl, q0, duration=duration, progress=False, engine=engine, **opts
            )
            times[engine].append(clock() - t0)
    for engine, res in results.items():
        assert not res.diverged, (name, engine, res.diverged_reason)
    ours, mj_res = results["auto"], results["mujoco"]
    n = len(ours)
    plant = Plant(robot, opts.get("friction", False), vfc.robot.COULOMB_WIDTH)
    plant.plan(ours.sample_time, None)
    mj = MujocoPlant(robot, ours.sample_time, friction=opts.get("friction", False))
    plant_ours = min(plant_per_sample(plant.advancer(), ours) for _ in range(repeat))
    plant_mj = min(plant_per_sample(mj.advance, ours) for _ in range(repeat))
    step_mj = min(mj_step_per_sample(mj, ours) for _ in range(repeat))
    return dict(
        case=name,
        nv=robot.nv,
        Ts=ours.sample_time,
        duration=duration,
        rtf_ours=duration / min(times["auto"]),
        engine_ours=ours.info["engine"],
        rtf_ref=duration / min(times["reference"]),
        rtf_mj=duration / min(times["mujoco"]),
        plant_ours_us=plant_ours * 1e6,
        plant_mj_us=plant_mj * 1e6,
        steps_ours=ours.info["rk4_steps"] / max(n - 1, 1),
        steps_mj=mj_res.info["mujoco"]["substeps"],
        mj_step_us=step_mj * 1e6,
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--repeat", type=int, default=3, help="runs per case and engine (the minimum is reported)"
    )
    ap.add_argument("--quick", action="store_true", help="5 s of simulated time instead of 20 s")
    ap.add_argument("--case", choices=("paper", "panda", "all"), default="all")
    args = ap.parse_args()
    duration = 5.0 if args.quick else 20.0
    print(
        f"# {platform.python_implementation()} {platform.python_version()}, pinocchio {pin.__version__}, "
        f"mujoco {mujoco.__version__}, numpy {np.__version__}, {os.cpu_count()} CPUs, CPU time, "
        f"min of {args.repeat}, 1-min load {os.getloadavg()[0]:.2f}"
    )
    print(
        f"{'case':6s} {'nv':>2s} {'T_s':>7s} {'RTF ours':>9s} {'(engine)':>9s} {'ref RTF':>8s} "
        f"{'RTF mujoco':>10s} {'mj/ours':>7s} {'mj/ref':>6s} {'plant us ours':>13s} {'mujoco':>7s} "
        f"{'steps ours':>10s} {'mujoco':>6s} {'mj_step us':>10s}"
    )
    cases = selected_cases(args.case, duration)
    for name, case in cases:
        r = run(name, case, args.repeat)
        print(
            f"{r['case']:6s} {r['nv']:2d} {r['Ts']:7.4f} {r['rtf_ours']:9.1f} {r['engine_ours']:>9s} "
            f"{r['rtf_ref']:8.1f} {r['rtf_mj']:10.1f} {r['rtf_mj'] / r['rtf_ours']:7.2f} "
            f"{r['rtf_mj'] / r['rtf_ref']:6.2f} {r['plant_ours_us']:13.1f} {r['plant_mj_us']:7.1f} "
            f"{r['steps_ours']:10.2f} {r['steps_mj']:6d} {r['mj_step_us']:10.1f}"
        )
    print(f"# 1-min load after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
