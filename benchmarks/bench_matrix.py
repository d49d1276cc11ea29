"""The #25 speed matrix: every built-in field × every VFC controller, per sample, over bare Pinocchio.

Run: ``python benchmarks/bench_matrix.py`` (``--quick`` for shorter runs and fewer repeats;
``--arm panda|ur5|kinova``, ``--field NAME``, ``--controller NAME`` to select a part).

Arms, each at T_s = 1 ms (1 kHz) with the stick-slip friction plant (``simulate(..., friction=True)``,
viscous and Coulomb friction of 1 % of the URDF torque limits on every joint, 0.1 % on the Kinova:
the URDFs have none),
torque limits and backward-difference velocities:
  panda   Panda of example-robot-data, fingers locked (nq = nv = 7)
  ur5     UR5 of example-robot-data (nq = nv = 6)
  kinova  Kinova Jaco 2 (j2s6s200) of example-robot-data: joints 1, 4 and 6 are continuous
          (nq = 9, nv = 6; fastn integrates them on the configuration manifold)

Fields (task fields mapped by ``task_to_joint`` with a posture ``JointPointAttractor`` in the null
space when the arm has joints left over):
  joint point      JointPointAttractor to a posture 0.2 rad away
  task point       TaskPointAttractor 5 cm away (max speed 0.1 m/s)
  PaperCircle xz   the paper's field (28) in the x-z plane (the arm loaded with task_axes="xz")
  circle_3d        a tilted 3-D circle (r = 10 cm)
  ellipse_3d       a tilted 3-D ellipse (12 × 8 cm)
  ImplicitCurve3D  cylinder ∩ tilted plane, Python callables with analytic gradients and Hessians
  Contour 3-D      ``Contour.from_points`` of a rounded square (2-D points placed with plane=)
  pose fixed       PoseField(circle_3d, the tool's rotation at q0 held: FixedOrientation)
  pose ToolAxis    PoseField(circle_3d, ToolAxis: the tool z axis held along its direction at q0)
Controllers (gains from ``vfc.tuning.suggest_gains`` on the arm's circle_3d field, once per arm):
  InvDyn           InverseDynamicsVFC (4), K_r suggested
  Robust M̄         RobustVFC, the suggested constant M̄ (and φ̄ from the model when suggested)
  Robust M̄(q)      RobustVFC, M̄ = the model's M(q) (a callable) and model_estimate = the robot
  PIVFC            PIVFC, the suggested gains
  Passive          PassiveVFC (Li and Horowitz), Ē = 20 J (its compiled law passive_law, on fastn)

Each cell: the closed loop's CPU time per sample (``time.process_time``) divided by the bare
Pinocchio calls of the same sample, timed in the same repeats (interleaved with the runs). The time
per sample is marginal: (t(run) − t(short run)) / (their difference in samples), with a 0.05 s short
run beside every run and the minimum of each over ``--repeat`` rounds, after an untimed warm-up that
lets numba compile or load its kernels; so the fixed cost of a ``simulate`` call (its setup, a few
ms, printed as "setup ms" in the list) does not count against the samples. The bare calls are
4 ABA per RK4 step (the run's ``info["rk4_steps"]``) plus one kinematics pass
(computeJointJacobiansTimeVariation + updateFramePlacement + getFrameJacobian +
getFrameJacobianTimeVariation) per sample, at the run's middle state. The engine that ran the cell
(``res.info["engine"]``) is printed beside it; cells over the target (≤ 3×) are marked ``*``.
A ratio is a ratio of two times measured in the same run, so it is comparable across machines
(within the noise of a shared machine); no absolute speed is claimed. A run that diverges or loses
its curve still gets its time (``div`` marks a diverged run; ``rest`` a run in which the stick-slip
plant never took an RK4 step, every joint stuck throughout, so the bare figure is the kinematics
pass alone and the ratio is not comparable); a cell that cannot be built or raises says why.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
import warnings
from collections.abc import Callable

import numpy as np
import pinocchio as pin

import vfc_pin as vfc
from vfc_pin.control import PIVFC, InverseDynamicsVFC, PassiveVFC, RobustVFC
from vfc_pin.fields import (
    Contour,
    ImplicitCurve3D,
    JointPointAttractor,
    PaperCircle,
    PoseField,
    TaskPointAttractor,
    ToolAxis,
    circle_3d,
    ellipse_3d,
    task_to_joint,
)

clock = time.process_time
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
TS = 0.001
TARGET = 3.0
#: the short run of each cell [s]: the fixed cost of a simulate call plus SHORT / T_s samples
SHORT = 0.05

ARMS = {
    # name: (example-robot-data name, end-effector frame, locked joints, joint angles of q0 [rad],
    #        friction as a fraction of the torque limits)
    "panda": (
        "panda",
        "panda_hand",
        ("panda_finger_joint1", "panda_finger_joint2"),
        (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785),
        0.01,
    ),
    "ur5": ("ur5", "tool0", (), (0.0, -1.2, 1.6, -1.97, -1.57, 0.0), 0.01),
    # 0.1 %: with the gains the tuner once suggested here (ξ ≈ 0.16 s, K_r ≈ 1.2 1/s) 1 % Coulomb friction
    # stuck every joint (no RK4 step taken); kept so that the figures stay comparable across rounds
    "kinova": (
        "kinova",
        "j2s6s200_end_effector",
        (),
        tuple(np.deg2rad((0.0, 200.0, 60.0, 0.0, 120.0, 0.0))),
        0.001,
    ),
}


def load_arm(name: str, task_axes: str = "xyz") -> tuple[vfc.Robot, np.ndarray]:
    """The arm with friction of a share of its torque limits, and q0 (nq,)."""
    erd_name, ee, locked, angles, share = ARMS[name]
    robot = vfc.Robot.from_example_robot_data(
        erd_name, ee_frame=ee, task_axes=task_axes, locked_joints=locked
    )
    robot = robot.with_friction(viscous=share * robot.torque_limits, coulomb=share * robot.torque_limits)
    return robot, robot.configuration(np.array(angles))


def posture(robot: vfc.Robot, q0: np.ndarray) -> JointPointAttractor:
    return JointPointAttractor(q0, 1.0, robot=robot)


def mapped(task_field, robot: vfc.Robot, q0: np.ndarray):
    """task_to_joint with the posture field in the null space when joints are left over."""
    left = robot.nv > task_field.dim
    return task_to_joint(task_field, robot, nullspace=posture(robot, q0) if left else None)


def tilted_circle(y0: np.ndarray):
    return circle_3d(center=y0 + np.array([0.0, 0.13, 0.0]), radius=0.1, normal=(0.0, 0.3, 1.0))


def implicit_curve(y0: np.ndarray) -> ImplicitCurve3D:
    """Cylinder (x − cx)² + (y − cy)² = r² ∩ plane z = cz + 0.2 (x − cx): Python callables, analytic."""
    c, r = y0 + np.array([0.0, 0.1, 0.0]), 0.1
    h1 = np.diag([2.0, 2.0, 0.0])
    h2 = np.zeros((3, 3))
    return ImplicitCurve3D(
        lambda y: (y[0] - c[0]) ** 2 + (y[1] - c[1]) ** 2 - r * r,
        lambda y: y[2] - c[2] - 0.2 * (y[0] - c[0]),
        grad1=lambda y: np.array([2.0 * (y[0] - c[0]), 2.0 * (y[1] - c[1]), 0.0]),
        grad2=lambda y: np.array([-0.2, 0.0, 1.0]),
        hess1=lambda y: h1,
        hess2=lambda y: h2,
        start=c + np.array([r, 0.0, 0.0]),
    )


def contour(y0: np.ndarray) -> Contour:
    square = 0.08 * np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    return Contour.from_points(
        square, corner_radius=0.02, plane=(y0 + np.array([0.0, 0.1, 0.0]), (0.0, 0.3, 1.0))
    )


def tool_rotation(robot: vfc.Robot, q: np.ndarray) -> np.ndarray:
    pin.framesForwardKinematics(robot.model, robot.data, q)
    return robot.data.oMf[robot.ee_frame_id].rotation.copy()


# name: (robot, q0) -> (plant robot, joint field, q0); the plant is the field's robot
def f_joint_point(robot, q0):
    dq = np.full(robot.nv, 0.2)
    return robot, JointPointAttractor(robot.integrate(q0, dq), 1.0, robot=robot), q0


def f_task_point(robot, q0):
    y0 = robot.task_position(q0)
    return robot, mapped(TaskPointAttractor(y0 + [0.05, 0.05, -0.05], 1.0, max_speed=0.1), robot, q0), q0


def f_paper_circle(robot, q0, arm: str):
    planar, q0 = load_arm(arm, task_axes="xz")  # the same arm, its task the tool's x and z
    x, z = planar.task_position(q0)
    return planar, mapped(PaperCircle(center=(x + 0.13, z), radius=0.1), planar, q0), q0


def f_circle(robot, q0):
    return robot, mapped(tilted_circle(robot.task_position(q0)), robot, q0), q0


def f_ellipse(robot, q0):
    y0 = robot.task_position(q0)
    e = ellipse_3d(y0 + np.array([0.0, 0.13, 0.0]), semi_axes=(0.12, 0.08), normal=(0.0, 0.3, 1.0))
    return robot, mapped(e, robot, q0), q0


def f_implicit(robot, q0):
    return robot, mapped(implicit_curve(robot.task_position(q0)), robot, q0), q0


def f_contour(robot, q0):
    return robot, mapped(contour(robot.task_position(q0)), robot, q0), q0


def f_pose_fixed(robot, q0):
    pose = PoseField(tilted_circle(robot.task_position(q0)), orientation=tool_rotation(robot, q0))
    return robot, mapped(pose, robot, q0), q0


def f_pose_axis(robot, q0):
    z = tool_rotation(robot, q0)[:, 2]
    pose = PoseField(tilted_circle(robot.task_position(q0)), orientation=ToolAxis(direction=z))
    return robot, mapped(pose, robot, q0), q0


FIELDS: dict[str, Callable] = {
    "joint point": f_joint_point,
    "task point": f_task_point,
    "PaperCircle xz": f_paper_circle,
    "circle_3d": f_circle,
    "ellipse_3d": f_ellipse,
    "ImplicitCurve3D": f_implicit,
    "Contour 3-D": f_contour,
    "pose fixed": f_pose_fixed,
    "pose ToolAxis": f_pose_axis,
}

CONTROLLERS: dict[str, Callable] = {
    "InvDyn": lambda jf, r, g: InverseDynamicsVFC(
        jf, r, Kr=g.Kr, sample_time=TS, torque_limits=r.torque_limits
    ),
    "Robust M̄": lambda jf, r, g: RobustVFC(jf, **g.controller_kwargs(), torque_limits=r.torque_limits),
    "Robust M̄(q)": lambda jf, r, g: RobustVFC(
        jf,
        **{**g.controller_kwargs(), "Mbar": r.mass_matrix, "model_estimate": r},
        torque_limits=r.torque_limits,
    ),
    "PIVFC": lambda jf, r, g: PIVFC(jf, **g.controller_kwargs(), torque_limits=r.torque_limits),
    "Passive": lambda jf, r, g: PassiveVFC(jf, r, energy=20.0, sample_time=TS, torque_limits=r.torque_limits),
}

OPTS = dict(friction=True, torque_limits=True, velocity="backward_difference", progress=False)


def bare_per_sample(robot: vfc.Robot, q: np.ndarray, v: np.ndarray, n: int, n_rk4: int) -> float:
    """Seconds per sample of the bare Pinocchio calls: n kinematics passes and 4 n_rk4 ABA."""
    model, data, fid = robot.model, robot.data, robot.ee_frame_id
    tau = np.zeros(robot.nv)
    aba, jtv, ufp, gfj, gfjtv = (
        pin.aba,
        pin.computeJointJacobiansTimeVariation,
        pin.updateFramePlacement,
        pin.getFrameJacobian,
        pin.getFrameJacobianTimeVariation,
    )
    t0 = clock()
    for _ in range(n):
        jtv(model, data, q, v)
        ufp(model, data, fid)
        gfj(model, data, fid, LWA)
        gfjtv(model, data, fid, LWA)
    for _ in range(4 * n_rk4):
        aba(model, data, q, v, tau)
    return (clock() - t0) / n


def run_cell(robot, jf, q0, make_ctrl, gains, duration: float, repeat: int) -> dict:
    """Time one cell: the closed loop (marginal per sample) and its bare Pinocchio calls, interleaved."""
    warm = make_ctrl(jf, robot, gains)
    vfc.simulate(robot, warm, q0, duration=SHORT, **OPTS)  # numba's compile or cache load, untimed
    times: dict[float, list[float]] = {SHORT: [], duration: []}
    lengths: dict[float, int] = {}
    bares = []
    res = None
    for _ in range(repeat):
        for d in times:
            ctrl = make_ctrl(jf, robot, gains)
            t0 = clock()
            res = vfc.simulate(robot, ctrl, q0, duration=d, **OPTS)
            times[d].append(clock() - t0)
            lengths[d] = len(res)
        assert res is not None  # the long run, the last of the round
        k = len(res) // 2
        bares.append(bare_per_sample(robot, res.q[k], res.v[k], len(res), int(res.info["rk4_steps"])))
    assert res is not None
    n = len(res)
    t_short, t_long = min(times[SHORT]), min(times[duration])
    per = (t_long - t_short) / (lengths[duration] - lengths[SHORT])  # the run's fixed cost cancels
    return dict(
        us=per * 1e6,
        bare_us=min(bares) * 1e6,
        ratio=per / min(bares),
        setup_ms=(t_short - per * lengths[SHORT]) * 1e3,
        engine=res.info["engine"],
        rk4=res.info["rk4_steps"] / max(n - 1, 1),
        diverged=bool(res.diverged),
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="0.2 s runs, 2 repeats")
    ap.add_argument("--duration", type=float, default=None, help="simulated seconds per run (default 0.5)")
    ap.add_argument("--repeat", type=int, default=None, help="runs per cell, the minimum kept (default 3)")
    ap.add_argument("--arm", choices=(*ARMS, "all"), default="all")
    ap.add_argument("--field", choices=(*FIELDS, "all"), default="all")
    ap.add_argument("--controller", choices=(*CONTROLLERS, "all"), default="all")
    args = ap.parse_args()
    duration = args.duration or (0.2 if args.quick else 0.5)
    repeat = args.repeat or (2 if args.quick else 3)
    arms = list(ARMS) if args.arm == "all" else [args.arm]
    fields = list(FIELDS) if args.field == "all" else [args.field]
    ctrls = list(CONTROLLERS) if args.controller == "all" else [args.controller]
    warnings.simplefilter("ignore")  # GainWarning etc.: a benchmark's cells, not a tuning session
    print(
        f"# vfc_pin speed matrix — {platform.python_implementation()} {platform.python_version()}, "
        f"pinocchio {pin.__version__}, numpy {np.__version__}, {os.cpu_count()} CPUs, CPU time, "
        f"{duration:g} s runs at {1 / TS:g} Hz, min of {repeat}, 1-min load {os.getloadavg()[0]:.2f}"
    )
    print(f"# cell: per sample / bare Pinocchio calls (target ≤ {TARGET:g}×, * over it), engine")
    t_start = time.perf_counter()
    rows = []
    for arm in arms:
        robot, q0 = load_arm(arm)
        gains = vfc.tuning.suggest_gains(robot, TS, f_circle(robot, q0)[1], q0)
        print(
            f"\n{arm}: nq = {robot.nq}, nv = {robot.nv}; suggested ξ = {gains.xi:.4g} s, "
            f"φ̄ from the model: {gains.model_estimate is not None}"
        )
        print(f"{'field':<16s}" + "".join(f"{c:>20s}" for c in ctrls))
        for fname in fields:
            line = f"{fname:<16s}"
            try:
                plant, jf, q = (
                    FIELDS[fname](robot, q0, arm) if fname == "PaperCircle xz" else FIELDS[fname](robot, q0)
                )
            except Exception as exc:  # a field that cannot be built on this arm: say why
                print(f"{line}  not built: {type(exc).__name__}: {exc}")
                continue
            for cname in ctrls:
                try:
                    r = run_cell(plant, jf, q, CONTROLLERS[cname], gains, duration, repeat)
                except Exception as exc:
                    line += f"{'error ' + type(exc).__name__:>20s}"
                    rows.append(dict(arm=arm, field=fname, ctrl=cname, error=f"{type(exc).__name__}: {exc}"))
                    continue
                mark = "*" if r["ratio"] > TARGET else " "
                engine = {"reference": "ref"}.get(r["engine"], r["engine"])
                flag = " div" if r["diverged"] else " rest" if r["rk4"] == 0 else ""
                cell = f"{r['ratio']:.2f}{mark} {engine}{flag}"
                line += f"{cell:>20s}"
                rows.append(dict(arm=arm, field=fname, ctrl=cname, **r))
            print(line, flush=True)
    done = [r for r in rows if "error" not in r]
    print(
        "\n# worst cells first: arm, field, controller, engine, µs/sample, bare µs, RK4/sample, "
        "setup ms, ratio"
    )
    for r in sorted(done, key=lambda r: -r["ratio"]):
        print(
            f"{r['arm']:<7s} {r['field']:<16s} {r['ctrl']:<12s} {r['engine']:<9s} {r['us']:9.1f} "
            f"{r['bare_us']:8.1f} {r['rk4']:6.2f} {r['setup_ms']:6.1f} {r['ratio']:7.2f}"
            f"{' *' if r['ratio'] > TARGET else ''}"
            f"{' (diverged)' if r['diverged'] else ''}"
            f"{' (no RK4 step: the arm stayed stuck)' if r['rk4'] == 0 else ''}"
        )
    over = sum(r["ratio"] > TARGET for r in done)
    print(f"# {over} of {len(done)} cells over the {TARGET:g}× target")
    for r in rows:
        if "error" in r:
            print(f"# error: {r['arm']} {r['field']} {r['ctrl']}: {r['error']}")
    print(f"# {time.perf_counter() - t_start:.0f} s wall, 1-min load after {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
