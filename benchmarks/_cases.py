"""The benchmark cases shared by the bench_*.py scripts (run as scripts: this folder is on sys.path)."""

from __future__ import annotations

import numpy as np

import vfc_pin as vfc
from vfc_pin.fields import Box, JointPointAttractor, Sphere, TaskToJointField, circle_3d, task_to_joint

PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
#: Panda's rest posture, the null-space attractor's target [rad]
Q_REST = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def load_panda() -> vfc.Robot:
    """Panda, fingers locked, task xyz at its hand."""
    return vfc.Robot.from_example_robot_data(
        "panda", ee_frame="panda_hand", task_axes="xyz", locked_joints=PANDA_FINGERS
    )


def panda_circle() -> tuple[vfc.Robot, TaskToJointField]:
    """Panda (fingers locked, task xyz) on a tilted circle_3d with a posture field in the null space."""
    panda = load_panda()
    field = circle_3d(center=(0.45, 0.0, 0.45), radius=0.12, normal=(0.3, -0.2, 1.0))
    jf = task_to_joint(field, panda, nullspace=JointPointAttractor(Q_REST, 1.0, robot=panda))
    return panda, jf


def panda_obstacle_contour(panda: vfc.Robot) -> tuple[TaskToJointField, list]:
    """The obstacles notebook's Panda contour: a circle at x = 0.4 m (posture in the null space), a ball
    and a box beside its wrist's path."""
    centre = np.array([0.40, 0.0, 0.45])
    circle = circle_3d(center=centre, radius=0.15, normal=(1.0, 0.0, 0.0))
    plain = task_to_joint(circle, panda, nullspace=JointPointAttractor(Q_REST, 1.0, robot=panda))
    shapes = [Sphere(centre + (0.11, 0.0, 0.15), 0.035), Box(centre + (0.125, 0.15, 0.0), (0.02, 0.03, 0.02))]
    return plain, shapes


def panda_hand_gains(panda: vfc.Robot) -> dict:
    """The hand gains of the obstacle tests and notebook: M̄ = M(q_rest), K_r = 20, ξ = 20 ms, at 1 kHz."""
    return dict(
        Mbar=panda.mass_matrix(Q_REST), Kr=20.0, xi=0.02, sample_time=0.001, torque_limits=panda.torque_limits
    )
