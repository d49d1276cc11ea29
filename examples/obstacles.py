#!/usr/bin/env python3
# /// script
# dependencies = ["vfc_pin"]
# ///
"""Obstacles in the field: Panda past a ball and a box, round a box to its goal; the paper arm past a disc.

Shows: ``vfc_pin.fields.avoid`` wrapping a task field mapped to joints, so that every link (capsules along
the kinematic chain) keeps a margin from analytic obstacles (``Sphere``, ``Box``, one of them moving) and the
joints stay inside their limits, with the exact β the robust VFC needs; the run's smallest clearance
(``res.info``) against the same run without avoidance; a point attractor whose straight path goes through
a box, taken round it by the defaults for a field that goes to a point (the posture's yield and the
circulation over the obstacle) where the law without them stops in front of the face; the stick-slip plant
with torque limits.

Dependencies: vfc_pin only (example-robot-data, which ships Panda, is a core dependency).

    python examples/obstacles.py                 # 8 s on Panda (6 s round the box), 20 s on the paper's arm
    python examples/obstacles.py --duration 2
"""

import argparse

import numpy as np

import vfc_pin as vfc
from vfc_pin.fields import Box, Sphere, avoid

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--duration", type=float, default=None, help="simulated time [s] of each run")
args = parser.parse_args()


def report(name, field, res, bare, after, past_only):
    """One line: the smallest clearance with and without avoidance, and the curve error after ``after`` [s].

    past_only: count only the samples where every link is out of the obstacles' reach (ϑ = ϑ₀ there).
    """
    clear, clear_bare = field.clearances(res.q), field.clearances(bare.q)
    where = res.t > after
    if past_only:
        where &= clear > field.margin + field.influence + 0.01
    err = 1e3 * res.distance[where].max() if where.any() else float("nan")
    print(
        f"{name}: min clearance {1e3 * res.info['min_clearance']:.1f} mm "
        f"(margin {1e3 * field.margin:.0f} mm; "
        f"without avoidance {1e3 * clear_bare.min():.1f} mm); "
        f"{'past the obstacles' if past_only else f'after {after:g} s'} within {err:.2f} mm of the curve"
    )


# The paper's arm (x-z plane): the circle (28) and a disc beside it (a sphere centred in the plane).
arm = vfc.paper_arm()
plain = vfc.fields.task_to_joint(vfc.fields.PaperCircle(), arm)
field = avoid(plain, arm, Sphere((0.608, 0.0, 0.318), 0.03), margin=0.05)  # [m]
T = 20.0 if args.duration is None else args.duration


def paper_run(f):
    """The paper's experiment (robust VFC, ξ = 10 ms) with field f, stick-slip friction, torque limits."""
    ctrl = vfc.control.RobustVFC(
        f, Mbar=np.diag([3.0, 0.2]), Kr=6.6, xi=0.01, sample_time=0.0025, torque_limits=arm.torque_limits
    )
    return vfc.simulate(arm, ctrl, np.radians([45.0, 90.0]), duration=T, friction=True, torque_limits=True)


report("paper arm, disc", field, paper_run(field), paper_run(plain), after=8.0, past_only=True)

# A disc that moves: it comes in across the circle at 3 cm/s for 8 s, then stays (motion(t) -> (d, ḋ)).
# The controller places the field at each sample's time, so the arm keeps clear of where the disc is now.
u = np.array([1.0, 0.0, 0.0])
moving = Sphere((0.738, 0.0, 0.318), 0.03, motion=lambda t: (-0.03 * min(t, 8.0) * u, -0.03 * u * (t < 8.0)))
field = avoid(plain, arm, moving, margin=0.05)
res, bare = paper_run(field), paper_run(plain)
print(
    f"paper arm, moving disc: min clearance {1e3 * res.info['min_clearance']:.1f} mm "
    f"(margin {1e3 * field.margin:.0f} mm; without avoidance "
    f"{1e3 * field.clearances(bare.q, bare.t).min():.1f} mm) at t = {res.info['min_clearance_time']:.2f} s"
)

# Panda: a circle in the plane x = 0.4 m, a ball and a box beside the path of its wrist.
panda = vfc.Robot.from_example_robot_data(
    "panda",
    ee_frame="panda_hand",
    task_axes="xyz",
    locked_joints=("panda_finger_joint1", "panda_finger_joint2"),
)
q_rest = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
centre = np.array([0.40, 0.0, 0.45])
circle = vfc.fields.circle_3d(center=centre, radius=0.15, normal=(1.0, 0.0, 0.0))
posture = vfc.fields.JointPointAttractor(q_rest, 1.0, robot=panda)
plain = vfc.fields.task_to_joint(circle, panda, nullspace=posture)
obstacles = [Sphere(centre + (0.11, 0.0, 0.15), 0.035), Box(centre + (0.125, 0.15, 0.0), (0.02, 0.03, 0.02))]
field = avoid(plain, panda, obstacles, margin=0.05)
T = 8.0 if args.duration is None else args.duration


def panda_run(f):
    """Robust VFC at 1 kHz with field f, M̄ = M(q_rest), stick-slip friction, torque limits."""
    ctrl = vfc.control.RobustVFC(
        f,
        Mbar=panda.mass_matrix(q_rest),
        Kr=20.0,
        xi=0.02,
        sample_time=0.001,
        torque_limits=panda.torque_limits,
    )
    return vfc.simulate(panda, ctrl, q_rest, duration=T, friction=True, torque_limits=True)


res = panda_run(field)
report("Panda, ball and box", field, res, panda_run(plain), after=3.0, past_only=False)  # null space at work
lo, hi = panda.model.lowerPositionLimit, panda.model.upperPositionLimit
print(f"joints inside their limits: {bool(np.all((res.q >= lo) & (res.q <= hi)))}")

# Panda: a point attractor 0.45 m sideways whose straight path goes through the middle of a cube.
start = panda.task_position(q_rest)
goal = start + [0.0, 0.45, 0.0]
to_goal = vfc.fields.task_to_joint(
    vfc.fields.TaskPointAttractor(goal, 2.0, max_speed=0.25), panda, nullspace=posture
)
cube = Box(0.5 * (start + goal), (0.03, 0.03, 0.03))
T = 6.0 if args.duration is None else args.duration
field = avoid(to_goal, panda, cube)  # for a point attractor: null_yield=1, circulation=0.25
stopped = avoid(to_goal, panda, cube, null_yield=0.0, circulation=0.0)
res, held = panda_run(field), panda_run(stopped)
print(
    f"Panda, attractor round a cube: min clearance {1e3 * res.info['min_clearance']:.1f} mm "
    f"(margin {1e3 * field.margin:.0f} mm; without yield and circulation "
    f"{1e3 * held.info['min_clearance']:.1f} mm); at {T:g} s {1e3 * res.distance[-1]:.1f} mm from the goal "
    f"(without yield and circulation {1e3 * held.distance[-1]:.1f} mm)"
)
