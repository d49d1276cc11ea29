"""The validation matrix: ``suggest_gains`` alone, on every fixed-base arm of example-robot-data.

Run: ``python benchmarks/validation_matrix.py`` (writes the table into ``docs/validation.md``
between its generated markers; ``--arm NAME ...`` re-runs those arms and replaces only their rows;
``--duration`` for shorter runs and ``--no-write`` print only).

Every manipulator of example-robot-data that loads as a fixed-base arm (``ARMS``; the script
refuses to run if example-robot-data holds a robot that is in neither ``ARMS`` nor ``SKIPPED``,
which says why each other robot is not an arm), at 500 Hz and 1 kHz, with two fields:

  circle  a tilted 3-D circle (r = 10 cm, 3 cm from the tool at q0), ``circle_3d``
  axis    the same circle with the tool's z axis held along its direction at q0
          (``PoseField(circle, ToolAxis(direction=...))``)
  pose    the same circle with the tool's whole rotation at q0 held
          (``PoseField(circle, orientation=R0)``: ``FixedOrientation``)

mapped by ``task_to_joint`` with a posture ``JointPointAttractor`` in the null space where the
arm has joints left over. The plant is the arm with stick-slip friction (viscous and Coulomb
friction of 1 % of its torque limits on every joint; the URDFs have none) and its torque limits
(where a URDF gives none, 1 % of the arm's largest), backward-difference velocities, from q0 at
rest. The gains are ``vfc.tuning.suggest_gains(robot, T_s, field, q0)`` and nothing else;
``RobustVFC(field, **g.controller_kwargs(), torque_limits=...)`` is built with warnings recorded
(a ``GainWarning`` from its constructor is a failure of the row). Beside each row: the exact
controller (4), ``InverseDynamicsVFC`` with the true model and the same K_r, on the same plant.

Targets (issue #26): after the transient (the first half of each run) at most 10 mm from the
curve and not lost; with an orientation also at most 3°; no constructor warning.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

import vfc_pin as vfc
from vfc_pin.control import InverseDynamicsVFC, RobustVFC
from vfc_pin.fields import JointPointAttractor, PoseField, ToolAxis, circle_3d, task_to_joint

RATES = (500.0, 1000.0)
FIELDS = ("circle", "axis", "pose")
#: the fields of the docs' table (``--fields`` for others): the circle and the tool axis
DEFAULT_FIELDS = ("circle", "axis")
#: friction as a share of the torque limits
FRICTION = 0.01
DURATION = 8.0
TARGET_MM, TARGET_DEG = 10.0, 3.0
DOC = Path(__file__).resolve().parents[1] / "docs" / "validation.md"
BEGIN, END = "<!-- validation-matrix: begin (generated) -->", "<!-- validation-matrix: end -->"

UR_Q0 = (0.0, -1.2, 1.6, -1.97, -1.57, 0.0)
#: the UR3 reaches less far: from UR_Q0 the tool axis's flow crosses a singular configuration (the
#: stretched elbow on the circle's far side, σ_min of the pose rows 0.000); from here it keeps 0.10
UR3_Q0 = (0.0, -1.4, 2.2, -2.37, -1.57, 0.0)
#: the Bravo 7 is an underwater arm (9 N m joints): in air most postures need more than its limits
#: to hold against gravity (the tuner says so); this one needs under 40 % of them along the flow
BRAVO_Q0 = (0.0, 0.46, 1.59, 0.0, 1.1, 0.0)
# name: (end-effector frame, locked joints, joint angles of q0 [rad])
ARMS: dict[str, tuple[str, tuple[str, ...], tuple[float, ...]]] = {
    # with its gripper the tool axis's flow from BRAVO_Q0 leaves joint 2's limit: a posture whose
    # flows keep clear of the limits and of singular rows (σ_min >= 0.02), gravity under 60 %
    "bravo7_gripper": (
        "grasping_poing",
        ("bravo_finger1_joint", "bravo_finger2_joint"),
        (-1.36, 0.44, 2.2, -1.7, 2.12, 2.51),
    ),
    "bravo7_no_ee": ("end_effector_ball", (), BRAVO_Q0),
    "kinova": ("j2s6s200_end_effector", (), tuple(np.deg2rad((0.0, 200.0, 60.0, 0.0, 120.0, 0.0)))),
    "panda": (
        "panda_hand",
        ("panda_finger_joint1", "panda_finger_joint2"),
        (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785),
    ),
    # a posture whose flows keep clear of the joint limits and of singular rows (σ_min >= 0.05)
    "talos_arm": ("gripper_left_base_link", ("gripper_left_joint",), (0.52, -1.63, -1.55, 0.96, -0.23, 0.29)),
    "ur3": ("tool0", (), UR3_Q0),
    "ur3_gripper": ("tool0", (), UR3_Q0),
    "ur3_limited": ("tool0", (), UR3_Q0),
    "ur5": ("tool0", (), UR_Q0),
    "ur5_gripper": ("tool0", (), UR_Q0),
    "ur5_limited": ("tool0", (), UR_Q0),
    "ur10": ("tool0", (), UR_Q0),
    "ur10_limited": ("tool0", (), UR_Q0),
    "xarm7": ("link_eef", (), (0.0, -0.3, 0.0, 0.9, 0.0, 1.2, 0.0)),
    "z1": ("gripperStator", ("jointGripper",), (0.0, 1.2, -1.2, 0.0, 0.0, 0.0)),
}
_FREE = "a floating base (free-flyer joint): not a fixed-base arm"
SKIPPED: dict[str, str] = {
    **{
        n: _FREE
        for n in (
            "a1 alexander anymal anymal_c anymal_kinova b1 b1_z1 bluevolta_bravo7_gripper "
            "bluevolta_bravo7_no_ee bolt borinot centauro falcon_bravo7_gripper falcon_bravo7_no_ee g1 "
            "g1_with_hands go1 go2 hector hextilt human hyq icub icub_reduced iris laikago pr2 quadruped "
            "romeo simple_humanoid simple_humanoid_classical so100 so101 solo12 solo8 talos talos_box "
            "talos_full talos_full_box talos_legs"
        ).split()
    },
    **{n: "a humanoid upper body with hands (19-39 joints): not one arm" for n in ("alex_nub_hands",)},
    **{n: "a humanoid upper body with hands (19-39 joints): not one arm" for n in ("alex_psyonic_hands",)},
    **{n: "a humanoid upper body with hands (19-39 joints): not one arm" for n in ("alex_sake_hands",)},
    "allegro_left_hand": "a hand (16 joints, four fingers): not one arm",
    "allegro_right_hand": "a hand (16 joints, four fingers): not one arm",
    "asr_twodof": "2 joints: no 3-D circle",
    "baxter": "a two-armed torso (19 joints in one model): not one arm",
    "cassie": "an SDF model (needs pinocchio >= 3): not loaded",
    "double_pendulum": "a 2-joint pendulum: no 3-D circle",
    "double_pendulum_continuous": "a 2-joint pendulum: no 3-D circle",
    "double_pendulum_simple": "a 2-joint pendulum: no 3-D circle",
    "finger_edu": "a 3-joint finger: no tool axis (5 task rows), and not run for the circle either",
    "panda_collision": "the Panda again (the same model with collision meshes): its row is panda's",
    "tiago": "a mobile base (wheels, a planar joint): not a fixed-base arm",
    "tiago_dual": "a mobile base (wheels, a planar joint): not a fixed-base arm",
    "tiago_no_hand": "a mobile base (wheels, a planar joint): not a fixed-base arm",
    "tiago_pro": "a mobile base (wheels, a planar joint): not a fixed-base arm",
}
OPTS = dict(friction=True, torque_limits=True, velocity="backward_difference", progress=False)


def check_coverage() -> None:
    """Refuse to run if example-robot-data has a robot the script does not account for."""
    from example_robot_data.robots_loader import ROBOTS

    unknown = sorted(set(ROBOTS) - set(ARMS) - set(SKIPPED))
    if unknown:
        raise SystemExit(f"example-robot-data has robots neither in ARMS nor in SKIPPED: {unknown}")


def load_arm(name: str) -> tuple[vfc.Robot, np.ndarray]:
    """The arm (task xyz) with friction of 1 % of its torque limits, its limits finite, and q0."""
    ee, locked, angles = ARMS[name]
    robot = vfc.Robot.from_example_robot_data(name, ee_frame=ee, task_axes="xyz", locked_joints=locked)
    lim = np.asarray(robot.torque_limits, dtype=float)
    if not np.all(np.isfinite(lim)):  # a URDF without effort limits on some joints
        lim = np.where(np.isfinite(lim), lim, np.max(lim[np.isfinite(lim)]))
        robot = robot.with_torque_limits(lim) if hasattr(robot, "with_torque_limits") else robot
    robot = robot.with_friction(viscous=FRICTION * lim, coulomb=FRICTION * lim)
    return robot, robot.configuration(np.array(angles))


def plant_limits(robot: vfc.Robot) -> np.ndarray:
    """The torque limits the plant and the controller use [N m] (finite: see :func:`load_arm`)."""
    lim = np.asarray(robot.torque_limits, dtype=float)
    return np.where(np.isfinite(lim), lim, np.max(lim[np.isfinite(lim)]))


def make_field(robot: vfc.Robot, q0: np.ndarray, kind: str):
    """The joint field of ``kind`` ("circle", "axis" or "pose") from q0."""
    y0 = robot.task_position(q0)
    circle = circle_3d(center=y0 + np.array([0.0, 0.13, 0.0]), radius=0.1, normal=(0.0, 0.3, 1.0))
    pin.framesForwardKinematics(robot.model, robot.data, q0)
    R0 = robot.data.oMf[robot.ee_frame_id].rotation.copy()
    if kind == "circle":
        task, rows = circle, 3
    elif kind == "axis":
        task, rows = PoseField(circle, orientation=ToolAxis(direction=R0[:, 2])), 5
    else:
        task, rows = PoseField(circle, orientation=R0), 6
    nullspace = JointPointAttractor(q0, 1.0, robot=robot) if robot.nv > rows else None
    return task_to_joint(task, robot, nullspace=nullspace)


@dataclass
class Row:
    """One arm x rate x field: the suggested gains' run and the exact controller's."""

    arm: str
    nq: int
    nv: int
    rate: float
    field: str
    xi_ms: float
    kr: float
    model: bool
    mm: float
    deg: float
    lost: bool | None
    warnings: list[str]
    exact_mm: float
    exact_deg: float
    seconds: float

    @property
    def met(self) -> bool:
        """The targets: <= 10 mm (and <= 3° with an orientation) after the transient, not lost, no warning."""
        ok = bool(self.mm <= TARGET_MM and self.lost is False and not self.warnings)
        return ok and (self.field == "circle" or self.deg <= TARGET_DEG)


def _metrics(res: vfc.SimulationResult, duration: float) -> tuple[float, float, bool | None]:
    s = res.summary(transient=duration / 2.0)
    deg = float(np.rad2deg(s["max_orientation_error"])) if "max_orientation_error" in s else float("nan")
    return 1e3 * float(s["max_distance"]), deg, s["lost"]


def run_row(arm: str, rate: float, kind: str, duration: float = DURATION, exact: bool = True) -> Row:
    """Suggest gains, build the robust VFC (warnings recorded), run it and the exact controller."""
    t0 = time.perf_counter()
    robot, q0 = load_arm(arm)
    Ts = 1.0 / rate
    field = make_field(robot, q0, kind)
    lim = plant_limits(robot)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        g = vfc.tuning.suggest_gains(robot, Ts, field, q0, torque_limits=lim)
        ctrl = RobustVFC(field, **g.controller_kwargs(), torque_limits=lim)
    told = [f"{w.category.__name__}: {w.message}" for w in caught if issubclass(w.category, Warning)]
    opts = {**OPTS, "torque_limits": lim}
    mm, deg, lost = _metrics(
        vfc.simulate(robot, ctrl, q0, duration=duration, sample_time=Ts, **opts), duration
    )
    ex_mm = ex_deg = float("nan")
    if exact:
        ex = InverseDynamicsVFC(field, robot, Kr=g.Kr, sample_time=Ts, torque_limits=lim)
        ex_mm, ex_deg, _ = _metrics(
            vfc.simulate(robot, ex, q0, duration=duration, sample_time=Ts, **opts), duration
        )
    kr = float(np.min(np.linalg.eigvalsh(np.atleast_2d(g.Kr) * np.eye(robot.nv))))
    return Row(
        arm, robot.nq, robot.nv, rate, kind, 1e3 * g.xi, kr, g.model_estimate is not None,
        mm, deg, lost, told, ex_mm, ex_deg, time.perf_counter() - t0,
    )  # fmt: skip


def _f(x: float, nd: int = 2) -> str:
    return "–" if not np.isfinite(x) else f"{x:.{nd}f}"


def table(rows: list[Row]) -> str:
    """The markdown table of the rows."""
    head = (
        "| arm | nq/nv | rate | field | ξ [ms] | K_r [1/s] | φ̄ model | max dist [mm] | max orient. [°] "
        "| lost | constructor warnings | exact (4): [mm] / [°] | targets |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    )
    lines = [head]
    for r in rows:
        lines.append(
            f"| {r.arm} | {r.nq}/{r.nv} | {r.rate:g} Hz | {r.field} | {r.xi_ms:.3g} | {r.kr:.3g} | "
            f"{'yes' if r.model else 'no'} | {_f(r.mm)} | {_f(r.deg)} | {r.lost} | "
            f"{len(r.warnings) or 'none'} | {_f(r.exact_mm)} / {_f(r.exact_deg)} | "
            f"{'met' if r.met else '**not met**'} |"
        )
    return "\n".join(lines)


def merged(rows: list[Row], path: Path = DOC) -> tuple[list[str], int]:
    """The table's lines with the rows of the re-run arms replaced, and how many lines meet the targets.

    The rows of the other arms are kept as the page has them (they were generated by an earlier run).
    """
    doc = path.read_text()
    old = doc[doc.index(BEGIN) + len(BEGIN) : doc.index(END)].splitlines() if BEGIN in doc else []
    fresh = table(rows).splitlines()[2:]
    by_arm: dict[str, list[str]] = {}
    for line in [ln for ln in old if ln.startswith("| ") and not ln.startswith("| arm ")]:
        by_arm.setdefault(line.split("|")[1].strip(), []).append(line)
    for line in fresh:
        by_arm.pop(line.split("|")[1].strip(), None)
    for line in fresh:
        by_arm.setdefault(line.split("|")[1].strip(), []).append(line)
    lines = [ln for arm in ARMS for ln in by_arm.get(arm, [])]
    return lines, sum(ln.rstrip().endswith("| met |") for ln in lines)


def write_doc(text: str, path: Path = DOC) -> None:
    """Put ``text`` between the generated markers of the docs page."""
    doc = path.read_text()
    if BEGIN not in doc or END not in doc:
        raise SystemExit(f"{path} lacks the markers {BEGIN!r} … {END!r}")
    pattern = re.compile(re.escape(BEGIN) + ".*?" + re.escape(END), re.S)
    path.write_text(pattern.sub(lambda _: f"{BEGIN}\n{text}\n{END}", doc))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arm", nargs="+", default=["all"], help="arms to (re-)run, or all (the default)")
    ap.add_argument("--duration", type=float, default=DURATION, help="simulated seconds per run")
    ap.add_argument("--fields", default=",".join(DEFAULT_FIELDS), help=f"comma-separated, of {FIELDS}")
    ap.add_argument("--no-write", action="store_true", help=f"print only (do not edit {DOC.name})")
    args = ap.parse_args(argv)
    check_coverage()
    every = args.arm == ["all"]
    arms = list(ARMS) if every else args.arm
    if set(arms) - set(ARMS):
        ap.error(f"--arm must name arms of {sorted(ARMS)} (or all), got {args.arm}")
    kinds = [k for k in args.fields.split(",") if k]
    if not kinds or set(kinds) - set(FIELDS):
        ap.error(f"--fields must name some of {FIELDS}, got {args.fields!r}")
    t_start = time.perf_counter()
    rows = []
    for arm in arms:
        for rate in RATES:
            for kind in kinds:
                try:
                    row = run_row(arm, rate, kind, args.duration)
                except Exception as exc:  # a row that cannot run: say why, keep the others
                    print(f"{arm} {rate:g} Hz {kind}: not run: {type(exc).__name__}: {exc}", flush=True)
                    continue
                rows.append(row)
                print(
                    f"{arm} {rate:g} Hz {kind}: {_f(row.mm)} mm {_f(row.deg)}° lost={row.lost} "
                    f"warnings={row.warnings} exact {_f(row.exact_mm)} mm {_f(row.exact_deg)}° "
                    f"({row.seconds:.1f} s)",
                    flush=True,
                )
    missed = [r for r in rows if not r.met]
    spent = time.perf_counter() - t_start
    print(table(rows))
    if args.no_write or tuple(kinds) != DEFAULT_FIELDS or args.duration != DURATION:
        return 0 if not missed else 1
    run = (
        f"Generated by `python benchmarks/validation_matrix.py` ({platform.python_implementation()} "
        f"{platform.python_version()}, pinocchio {pin.__version__}, vfc_pin {vfc.__version__}; "
        f"{args.duration:g} s runs, metrics after {args.duration / 2:g} s; {spent:.0f} s on "
        f"{os.cpu_count()} CPUs)."
    )
    if every:
        lines, met = table(rows).splitlines()[2:], len(rows) - len(missed)
    else:  # keep the full run's line, say which rows were run again
        lines, met = merged(rows)
        names = " ".join(arms)
        kept = [ln for ln in DOC.read_text().splitlines() if ln.startswith("Generated by")]
        first = re.sub(r" \d+ of \d+ rows meet the targets\.$", "", kept[0]) if kept else run
        run = f"{first} The rows of {names} were run again with `--arm {names}` ({spent:.0f} s)."
    header = f"{run} {met} of {len(lines)} rows meet the targets."
    write_doc(header + "\n\n" + "\n".join(table([]).splitlines()[:2] + lines))
    print(f"written to {DOC}")
    return 0 if not missed else 1


if __name__ == "__main__":
    sys.exit(main())
