"""Cost of the stick-slip friction plant, as ratios measured in the same run.

Run: ``python benchmarks/bench_friction.py`` (``--quick`` for shorter runs; ``--case ur10|panda|paper``).

Cases (RobustVFC on a 3-D circle, φ̄ = g + C v from the model, M̄ from ``suggest_mbar``,
K_r = 6.6, ξ = 0.2 s, torque limits, backward-difference velocities), at T_s = 1 ms and 2 ms:
  ur10   UR10 of example-robot-data (its URDF has no friction), given with ``with_friction``:
         F_v = (2, 2, 1.5, 0.5, 0.5, 0.5) N m s/rad, F_c = (5, 5, 3, 1, 1, 1) N m. Its last wrist
         is light (≈ 5e-4 kg m²): F_v / inertia ≈ 1000 1/s, F_c / (v_s · inertia) ≈ 1e5 1/s.
  panda  Panda (fingers locked), the circle and posture null-space field of ``_cases.py``;
         F_v = (2, 2, 1.5, 1.5, 0.5, 0.5, 0.5), F_c = (5, 5, 3, 3, 1, 1, 1).
  paper  the paper's experiment (``vfc_pin.paper``, 20 s, ``engine="auto"`` (fastn) and the reference loop).

For each: the frictionless run of the same arm ("none"), ``friction=True`` (stick-slip, "coulomb"),
the same on the reference loop ("coulomb/r", ``engine="reference"``: what the fastn engine gains)
and, on a shorter run, ``friction="smooth"`` (tanh, v_s = 0.02 rad/s: the former model).
``engine`` is the engine ``simulate`` ran (``auto`` picks fastn for these arms).

Figures (CPU time, ``time.process_time``, the minimum over ``--repeat`` interleaved runs):
  RTF        simulated time / time.
  us/smp     time per sample.
  RK4/smp    RK4 steps per sample (the run's ``info["rk4_steps"]``); events/s: friction events
             (stops, fallbacks) per simulated second.
  x none     this run's time per sample / the frictionless run's (same arm, same T_s, same run).
  bare us    the Pinocchio calls a sample needs, timed alone in the same run: the controller's
             kinematics pass (4 calls), nonLinearEffects (φ̄), 4 ABA per RK4 step (this run's mean),
             the recorder's computeFrameJacobian.  ratio = us/smp / bare us.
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
from vfc_pin.fields import circle_3d, task_to_joint

clock = time.process_time
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
UR10_Q0 = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
FRICTION = {
    "ur10": ((2.0, 2.0, 1.5, 0.5, 0.5, 0.5), (5.0, 5.0, 3.0, 1.0, 1.0, 1.0)),
    "panda": ((2.0, 2.0, 1.5, 1.5, 0.5, 0.5, 0.5), (5.0, 5.0, 3.0, 3.0, 1.0, 1.0, 1.0)),
}


def arm_case(name: str):
    """(robot with friction, joint field, q0) of a case."""
    viscous, coulomb = FRICTION[name]
    if name == "ur10":
        robot = vfc.Robot.from_example_robot_data("ur10", ee_frame="tool0", task_axes="xyz")
        q0 = robot.neutral() + UR10_Q0
        y0 = robot.task_position(q0)
        jf = task_to_joint(
            circle_3d(center=y0 + np.array([0.0, 0.1, 0.0]), radius=0.1, normal=(0, 0, 1)), robot
        )
    else:
        robot, jf = panda_circle()
        q0 = Q_REST
    return robot.with_friction(viscous=viscous, coulomb=coulomb), jf, q0


def controller(robot, jf, Ts, Mbar):
    return vfc.control.RobustVFC(
        jf, Mbar=Mbar, Kr=6.6, xi=0.2, sample_time=Ts, torque_limits=robot.torque_limits, model_estimate=robot
    )


def bare_per_sample(robot, q, v, rk4_per_sample: float, n: int) -> float:
    """Seconds per sample of the Pinocchio calls a sample needs, alone (same Python call overhead)."""
    model, data, fid = robot.model, robot.data, robot.ee_frame_id
    tau = np.zeros(robot.nv)
    n_aba = int(round(4 * rk4_per_sample * n))
    jtv, ufp, gfj, gfjtv = (
        pin.computeJointJacobiansTimeVariation,
        pin.updateFramePlacement,
        pin.getFrameJacobian,
        pin.getFrameJacobianTimeVariation,
    )
    cfj, nle, aba = pin.computeFrameJacobian, pin.nonLinearEffects, pin.aba
    t0 = clock()
    for _ in range(n):
        jtv(model, data, q, v)
        ufp(model, data, fid)
        gfj(model, data, fid, LWA)
        gfjtv(model, data, fid, LWA)
        nle(model, data, q, v)
        cfj(model, data, q, fid, LWA)
    for _ in range(n_aba):
        aba(model, data, q, v, tau)
    return (clock() - t0) / n


def run_arm(name: str, Ts: float, duration: float, smooth_duration: float, repeat: int) -> list[dict]:
    robot, jf, q0 = arm_case(name)
    Mbar = vfc.tuning.suggest_mbar(robot).diagonal
    opts = dict(torque_limits=True, velocity="backward_difference", progress=False)
    plans = [
        ("none", False, duration, "auto"),
        ("coulomb", True, duration, "auto"),
        ("coulomb/r", True, duration, "reference"),  # the same run on the reference loop
    ]
    if smooth_duration > 0:
        plans.append(("smooth", "smooth", smooth_duration, "auto"))
    # untimed warm-up: numba compiles (or loads from its cache) the kernels at the first run
    vfc.simulate(
        robot, controller(robot, jf, Ts, Mbar), q0, duration=0.05, sample_time=Ts, friction=True, **opts
    )
    times: dict[str, list[float]] = {p[0]: [] for p in plans}
    results = {}
    for _ in range(repeat):  # interleaved, so that load bursts hit every run alike
        for label, friction, dur, engine in plans:
            ctrl = controller(robot, jf, Ts, Mbar)
            t0 = clock()
            res = vfc.simulate(
                robot, ctrl, q0, duration=dur, sample_time=Ts, friction=friction, engine=engine, **opts
            )
            times[label].append((clock() - t0) / len(res))
            results[label] = res
    rows = []
    per_none = min(times["none"])
    for label, _, dur, _ in plans:
        res = results[label]
        assert not res.diverged, (name, label, res.diverged_reason)
        n = len(res)
        rk4 = res.info["rk4_steps"] / max(n - 1, 1)
        k = n // 2
        bare = min(bare_per_sample(robot, res.q[k], res.v[k], rk4, min(n, 2000)) for _ in range(repeat))
        per = min(times[label])
        rows.append(
            dict(
                case=name,
                Ts=Ts,
                friction=label,
                engine=res.info["engine"],
                sim=dur,
                rtf=Ts / per,
                us=per * 1e6,
                rk4=rk4,
                events=res.info.get("friction_events", 0) / dur,
                x_none=per / per_none,
                bare=bare * 1e6,
                ratio=per / bare,
                dist=res.summary(transient=min(1.0, dur / 2))["max_distance"],
            )
        )
    return rows


def run_paper(duration: float, repeat: int) -> list[dict]:
    arm = vfc.paper_arm()
    q0 = np.deg2rad(paper.Q0_DEG)
    plans = [(f, e) for f in (True, "smooth") for e in ("auto", "reference")]
    warm = paper.robust_controller(arm, 0.025)  # untimed warm-up (numba's first compile or cache load)
    vfc.simulate(arm, warm, q0, duration=0.05, progress=False, **paper.plant_options())
    times: dict[tuple, list[float]] = {p: [] for p in plans}
    results = {}
    for _ in range(repeat):
        for friction, engine in plans:
            ctrl = paper.robust_controller(arm, 0.025)
            opts = paper.plant_options(friction=friction)
            t0 = clock()
            res = vfc.simulate(arm, ctrl, q0, duration=duration, progress=False, engine=engine, **opts)
            times[friction, engine].append(clock() - t0)
            results[friction, engine] = res
    rows = []
    base = min(times["smooth", "auto"])
    for friction, engine in plans:
        res = results[friction, engine]
        n, wall = len(res), min(times[friction, engine])
        rms = res.summary(transient=min(paper.TRANSIENT, duration / 2))["rms_velocity_error"]
        rows.append(
            dict(
                friction="coulomb" if friction is True else friction,
                engine=res.info["engine"],
                rtf=duration / wall,
                us=wall / n * 1e6,
                rk4=res.info["rk4_steps"] / (n - 1),
                events=res.info["friction_events"] / duration,
                x_smooth=wall / base,
                rms=rms,
            )
        )
    return rows


ARM_HEAD = (
    "case      T_s  friction    engine sim s    RTF  us/smp RK4/smp events/s x none bare us ratio max dist mm"
)
ARM_ROW = (
    "{case:6s} {Ts:6.3f} {friction:>9s} {engine:>9s} {sim:5.1f} {rtf:6.1f} {us:7.1f} {rk4:7.2f} "
    "{events:8.1f} {x_none:6.2f} {bare:7.1f} {ratio:5.2f} {dist_mm:11.2f}"
)
PAPER_HEAD = "friction    engine    RTF  us/smp RK4/smp events/s x smooth  rms e_r"
PAPER_ROW = (
    "{friction:>8s} {engine:>9s} {rtf:6.1f} {us:7.1f} {rk4:7.2f} {events:8.2f} {x_smooth:8.2f} {rms:8.5f}"
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--repeat", type=int, default=3, help="interleaved runs per figure (the minimum is reported)"
    )
    ap.add_argument("--quick", action="store_true", help="shorter runs")
    ap.add_argument("--case", choices=("ur10", "panda", "paper", "all"), default="all")
    args = ap.parse_args()
    duration, smooth = (1.0, 0.1) if args.quick else (4.0, 0.4)
    print(
        f"# {platform.python_implementation()} {platform.python_version()}, pinocchio {pin.__version__}, "
        f"numpy {np.__version__}, {platform.machine()}, {os.cpu_count()} CPUs, CPU time, "
        f"min of {args.repeat}, load {os.getloadavg()[0]:.2f}"
    )
    if args.case in ("ur10", "panda", "all"):
        print(ARM_HEAD)
        for name in ("ur10", "panda") if args.case == "all" else (args.case,):
            for Ts in (0.001, 0.002):
                for r in run_arm(name, Ts, duration, smooth, args.repeat):
                    print(ARM_ROW.format(dist_mm=1e3 * r["dist"], **r))
    if args.case in ("paper", "all"):
        d = 5.0 if args.quick else paper.DURATION
        print(
            f"\npaper experiment, {d:g} s, ξ = 0.025 s (x smooth: the time / the smooth model's, engine auto)"
        )
        print(PAPER_HEAD)
        for r in run_paper(d, args.repeat):
            print(PAPER_ROW.format(**r))


if __name__ == "__main__":
    main()
