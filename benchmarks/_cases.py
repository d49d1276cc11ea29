"""The benchmark cases shared by the bench_*.py scripts (run as scripts: this folder is on sys.path)."""

from __future__ import annotations

import numpy as np

import vfc_pin as vfc
from vfc_pin.fields import JointPointAttractor, TaskToJointField, circle_3d, task_to_joint

PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
#: Panda's rest posture, the null-space attractor's target [rad]
Q_REST = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def panda_circle() -> tuple[vfc.Robot, TaskToJointField]:
    """Panda (fingers locked, task xyz) on a tilted circle_3d with a posture field in the null space."""
    panda = vfc.Robot.from_example_robot_data(
        "panda", ee_frame="panda_hand", task_axes="xyz", locked_joints=PANDA_FINGERS
    )
    field = circle_3d(center=(0.45, 0.0, 0.45), radius=0.12, normal=(0.3, -0.2, 1.0))
    jf = task_to_joint(field, panda, nullspace=JointPointAttractor(Q_REST, 1.0, robot=panda))
    return panda, jf
