"""Speed of the closed-loop simulator as a real-time factor and against the bare Pinocchio calls.

Run: ``python benchmarks/bench_simulate.py`` (``--quick`` for a 5 s smoke run).

Cases:
  paper   the paper's experiment: the CICESE arm, field (28), RobustVFC with
          M̄ = diag(3.0, 0.2), K_r = 6.6, ξ = 0.025 s, T_s = 2.5 ms, 20 s; plant
          with friction, torque limits, the paper's encoders, backward-difference
          velocity.
  panda   Panda (7 DOF, fingers locked), a 3-D circle (circle_3d) with a posture
          null-space field, RobustVFC with φ̄ = g + C v from the model, T_s = 1 ms
          (1 kHz), 20 s; friction, torque limits, backward-difference velocity.

Figures (each the minimum over ``--repeat`` runs; times are the process's CPU time,
``time.process_time``, which on a busy machine is much steadier than wall time; on an
idle machine they agree since the simulator is single-threaded; ``--wall`` uses wall time):
  RTF        simulated time / time.
  per sample wall time / number of samples.
  bare       the Pinocchio calls one closed-loop sample needs, timed in the same run
             with the same Python call overhead but nothing else: the controller's
             kinematics pass (computeJointJacobiansTimeVariation, updateFramePlacement,
             getFrameJacobian, getFrameJacobianTimeVariation), 4 ABA calls per RK4
             step (the run's mean number of RK4 steps per sample), and the
             recorder's computeFrameJacobian at the true state.
  ratio      per sample / bare: how much the simulator costs over its Pinocchio floor.
  controller the controller alone per sample (replayed on the run's measured
             states) as the engine that ran calls it: ``controller.kernel().sample``
             (the field's ``velocity_and_rate`` and the law's compiled body) for "fastn",
             else the controller's own ``step``; to show which part dominates.
  engine     which engine ran (``res.info["engine"]``): "fastn" (a vector configuration,
             a built-in controller: the laws' compiled bodies and the fused plant) or
             "reference".
  ref RTF    the same run with ``engine="reference"`` (the reference loop, which calls
             the controller's own ``step``), timed in the same repeats: the speed-up of
             the engine is RTF / ref RTF.
  sim        per sample − controller: what the simulator itself adds (plant
             integration, sensors, recording, ϑ(q) and distance at the true state).
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np
import pinocchio as pin
from _cases import Q_REST, panda_circle

import vfc_pin as vfc
from vfc_pin import paper

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: CPU time of this process: on a shared machine it is far steadier than wall time,
#: and on an idle one the two agree (the simulator is single-threaded)
clock = time.process_time


def paper_case(duration: float):
    """The paper's setup, from its one definition (vfc_pin.paper.setup), at ξ = 0.025 s."""
    arm = vfc.paper_arm()
    ctrl = paper.robust_controller(arm, 0.025)
    return arm, ctrl, np.deg2rad(paper.Q0_DEG), duration, paper.plant_options()


def panda_case(duration: float):
    panda, jf = panda_circle()
    q_rest = Q_REST
    Mbar = vfc.tuning.suggest_mbar(panda).diagonal
    ctrl = vfc.control.RobustVFC(
        jf,
        Mbar=Mbar,
        Kr=6.6,
        xi=0.2,
        sample_time=0.001,
        torque_limits=panda.torque_limits,
        model_estimate=panda,
    )
    opts = dict(friction=True, torque_limits=True, velocity="backward_difference")
    return panda, ctrl, q_rest, duration, opts


def selected_cases(which: str, duration: float) -> list[tuple[str, object]]:
    """(name, case) of ``--case`` ("paper", "panda" or "all"), in that order."""
    makers = (("paper", paper_case), ("panda", panda_case))
    return [(name, make(duration)) for name, make in makers if which in (name, "all")]


def bare_per_sample(robot: vfc.Robot, q: np.ndarray, v: np.ndarray, rk4_per_sample: float, n: int) -> float:
    """Seconds per sample of the Pinocchio calls alone (same Python call overhead)."""
    model, data, fid = robot.model, robot.data, robot.ee_frame_id
    tau = np.zeros(robot.nv)
    n_aba = int(round(4 * rk4_per_sample * n))
    aba, jtv, ufp, gfj, gfjtv, cfj = (
        pin.aba,
        pin.computeJointJacobiansTimeVariation,
        pin.updateFramePlacement,
        pin.getFrameJacobian,
        pin.getFrameJacobianTimeVariation,
        pin.computeFrameJacobian,
    )
    t0 = clock()
    for _ in range(n):
        jtv(model, data, q, v)
        ufp(model, data, fid)
        gfj(model, data, fid, LWA)
        gfjtv(model, data, fid, LWA)
        cfj(model, data, q, fid, LWA)
    for _ in range(n_aba):
        aba(model, data, q, v, tau)
    return (clock() - t0) / n


def controller_per_sample(ctrl, res: vfc.SimulationResult) -> float:
    """The controller alone, replayed on the run's measured states, as the run called it."""
    qm, vm = res.q_measured, res.v_measured
    ctrl.reset(qm[0], vm[0])
    kernel = ctrl.kernel() if res.info["engine"] == "fastn" else None
    # fastn: the controller's kernel (its field and its law's compiled body), as the engine calls it
    step = ctrl.step if kernel is None else kernel.sample
    t0 = clock()
    for k in range(len(res)):
        step(qm[k], vm[k])
    return (clock() - t0) / len(res)


def run(name: str, case, repeat: int) -> dict:
    robot, ctrl, q0, duration, opts = case
    walls, walls_array = [], []
    res = None
    # untimed warm-up: numba compiles (or loads from its cache) the kernels at the first run
    vfc.simulate(robot, ctrl, q0, duration=0.05, progress=False, **opts)
    for _ in range(repeat):  # interleaved, so that load bursts hit both loops alike
        t0 = clock()
        res = vfc.simulate(robot, ctrl, q0, duration=duration, progress=False, **opts)
        walls.append(clock() - t0)
        t0 = clock()  # the reference loop of the same run
        vfc.simulate(robot, ctrl, q0, duration=duration, progress=False, engine="reference", **opts)
        walls_array.append(clock() - t0)
    assert res is not None and not res.diverged, res
    n = len(res)
    wall = min(walls)
    rk4 = float(res.info.get("rk4_steps", res.info["substeps"] * (n - 1))) / max(n - 1, 1)
    k = n // 2
    bare = min(bare_per_sample(robot, res.q[k], res.v[k], rk4, n) for _ in range(repeat))
    ctl = min(controller_per_sample(ctrl, res) for _ in range(repeat))
    per = wall / n
    return dict(
        case=name,
        nv=robot.nv,
        Ts=res.sample_time,
        duration=duration,
        wall=wall,
        rtf=duration / wall,
        per_sample_us=per * 1e6,
        rk4_per_sample=rk4,
        bare_us=bare * 1e6,
        ratio=per / bare,
        controller_us=ctl * 1e6,
        engine=res.info["engine"],
        rtf_array=duration / min(walls_array) if walls_array else float("nan"),
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per case (the minimum is reported)")
    ap.add_argument("--quick", action="store_true", help="5 s of simulated time instead of 20 s")
    ap.add_argument("--case", choices=("paper", "panda", "all"), default="all")
    ap.add_argument("--wall", action="store_true", help="wall time instead of CPU time")
    args = ap.parse_args()
    if args.wall:
        global clock
        clock = time.perf_counter
    duration = 5.0 if args.quick else 20.0
    print(
        f"# {platform.python_implementation()} {platform.python_version()}, pinocchio {pin.__version__}, "
        f"numpy {np.__version__}, {platform.machine()}, {os.cpu_count()} CPUs, "
        f"{'wall' if args.wall else 'CPU'} time, min of {args.repeat}"
    )
    hdr = (
        f"{'case':6s} {'nv':>2s} {'T_s':>7s} {'sim s':>5s} {'time s':>7s} {'RTF':>7s} {'us/sample':>9s} "
        f"{'RK4/smp':>7s} {'bare us':>7s} {'ratio':>6s} {'ctrl us':>7s} {'sim us':>6s} {'sim/bare':>8s} "
        f"{'engine':>9s} {'ref RTF':>9s}"
    )
    print(hdr)
    cases = selected_cases(args.case, duration)
    for name, case in cases:
        r = run(name, case, args.repeat)
        print(
            f"{r['case']:6s} {r['nv']:2d} {r['Ts']:7.4f} {r['duration']:5.1f} {r['wall']:7.3f} "
            f"{r['rtf']:7.1f} {r['per_sample_us']:9.1f} {r['rk4_per_sample']:7.2f} {r['bare_us']:7.1f} "
            f"{r['ratio']:6.2f} {r['controller_us']:7.1f} {r['per_sample_us'] - r['controller_us']:6.1f} "
            f"{(r['per_sample_us'] - r['controller_us']) / r['bare_us']:8.2f} "
            f"{r['engine']:>9s} {r['rtf_array']:9.1f}"
        )


if __name__ == "__main__":
    main()
