"""The two ready-made chains of ``vfc-pin virtual-arm`` / ``run-controller``: the paper's arm and a Panda."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._checks import FloatArray, positive_scalar
from ..control import RobustVFC
from ..exceptions import InputError
from ..robot import Robot, paper_arm

#: the robots of :func:`demo_setup`
ROBOTS = ("paper", "panda")
#: Panda's usual rest posture [rad]
PANDA_REST = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)


@dataclass
class DemoSetup:
    """A robot, a controller for it, where it starts, and the virtual arm's plant options.

    Attributes:
        robot: the arm (the controller's model and the plant).
        controller: the robust VFC on it.
        q0: the start [rad].
        sample_time: T_s [s].
        arm_options: keywords of :class:`~vfc_pin.hardware.VirtualArm` (friction, limits, sensors),
            the same as ``simulate``'s for the comparison.
    """

    robot: Robot
    controller: RobustVFC
    q0: FloatArray
    sample_time: float
    arm_options: dict[str, Any] = field(default_factory=dict)


def demo_setup(name: str = "paper", sample_time: float | None = None, xi: float | None = None) -> DemoSetup:
    """The paper's experiment, or a Panda on a circle in space, ready to run over a virtual arm.

    - ``"paper"``: the CICESE arm, field (28), the robust VFC with the paper's
      M̄, K_r and ξ = 25 ms at 400 Hz, from q(0) = (45°, 90°), on the paper's
      plant (friction, torque limits, encoders, backward-difference
      velocities: :func:`vfc_pin.paper.setup.plant_options`);
    - ``"panda"``: example-robot-data's Panda (fingers locked), a tilted
      circle of 10 cm with a posture field in the null space, the robust VFC
      with M̄ = M(q_rest), K_r = 20 s⁻¹, ξ = 20 ms at 1 kHz, on a plant with
      its URDF friction and torque limits.

    Args:
        name: "paper" or "panda".
        sample_time: T_s [s]; default 2.5 ms (paper) or 1 ms (panda).
        xi: the observer's ξ [s]; default as above.
    """
    if name not in ROBOTS:
        raise InputError(f"robot must be one of {', '.join(map(repr, ROBOTS))}, got {name!r}", "robot")
    if name == "paper":
        from ..paper import setup as paper

        arm = paper_arm()
        Ts = paper.SAMPLE_TIME if sample_time is None else positive_scalar(sample_time, "sample_time", "s")
        ctrl = RobustVFC(
            paper.joint_field(arm),
            Mbar=paper.MBAR,
            Kr=paper.KR,
            xi=paper.XIS[0] if xi is None else xi,
            sample_time=Ts,
            torque_limits=arm.torque_limits,
        )
        return DemoSetup(arm, ctrl, np.deg2rad(paper.Q0_DEG), Ts, paper.plant_options())
    from .. import fields

    panda = Robot.from_example_robot_data(
        "panda",
        ee_frame="panda_hand",
        task_axes="xyz",
        locked_joints=("panda_finger_joint1", "panda_finger_joint2"),
    )
    q_rest = np.array(PANDA_REST)
    circle = fields.circle_3d(center=(0.35, 0.0, 0.50), radius=0.10, normal=(1.0, 0.0, 0.3))  # [m]
    posture = fields.JointPointAttractor(q_rest, 1.0, robot=panda)
    jf = fields.task_to_joint(circle, panda, nullspace=posture)
    Ts = 0.001 if sample_time is None else positive_scalar(sample_time, "sample_time", "s")
    ctrl = RobustVFC(
        jf,
        Mbar=panda.mass_matrix(q_rest),
        Kr=20.0,
        xi=0.02 if xi is None else xi,
        sample_time=Ts,
        torque_limits=panda.torque_limits,
    )
    q0 = q_rest + np.array([0.3, 0.0, -0.3, 0.0, 0.4, 0.0, -0.5])
    return DemoSetup(panda, ctrl, q0, Ts, {"friction": True, "torque_limits": True})
