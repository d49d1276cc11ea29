#!/usr/bin/env python3
# /// script
# dependencies = ["vfc_pin"]   # and, for the real arm only, pylibfranka (libfranka's Python bindings)
# ///
"""An adapter for a real arm's SDK (a Franka through pylibfranka), developed against the virtual arm.

Shows: how to write a :class:`vfc_pin.hardware.RobotInterface` for an SDK (``open``, ``read``, ``write``,
``close``), here libfranka's torque control; and the development path without the arm: the same controller
object, the same loop and the same Safety over UDP against :class:`vfc_pin.hardware.VirtualArm` (a Panda in
a process of its own at 1 kHz), with the timing and the contour error it gets.

UNTESTED WITHOUT THE ARM: ``FrankaArm`` follows pylibfranka's documented API (``Robot``, ``read_once``,
``start_torque_control``, ``readOnce``, ``writeOnce(Torques(...))``) but has not been run on a robot. Read
"From simulation to your robot" in the docs, and check each item there, before ``--robot-ip``.

Dependencies: vfc_pin only for the virtual arm (the default); pylibfranka and a Franka arm with FCI for
``--robot-ip``.

    python examples/hardware_franka_adapter.py --duration 5                  # the virtual Panda, 1 kHz
    python examples/hardware_franka_adapter.py --robot-ip 172.16.0.2 --duration 5   # the real arm (untested)
"""

import argparse

import numpy as np

import vfc_pin as vfc
from vfc_pin import hardware as hw

try:  # the SDK is optional: without it this file still imports, and runs against the virtual arm
    import pylibfranka
except ImportError:
    pylibfranka = None


class FrankaArm:
    """The RobotInterface of a Franka arm through pylibfranka, in torque control at 1 kHz (untested).

    libfranka's rules shape it: torque mode starts on the first ``write`` (the loop reads the first state
    and times its controller before that, and libfranka wants a torque within each 1 ms cycle once torque
    control runs); each ``read`` is one ``readOnce`` (it blocks until the robot's next cycle); each
    ``write`` is one ``writeOnce``. libfranka adds gravity compensation itself, so by default the model's
    g(q) is subtracted from the controller's torque: the arm then gets, in all, what the controller asked.
    """

    def __init__(self, ip, robot, subtract_gravity=True):
        if pylibfranka is None:
            raise vfc.exceptions.OptionalDependencyError("pylibfranka", "franka", "FrankaArm")
        self.ip, self.robot = ip, robot
        self.nq, self.nv = robot.nq, robot.nv
        self.joint_names = list(robot.joint_names)
        self.subtract_gravity = subtract_gravity
        self._robot = self._control = None
        self._t = 0.0
        self._q = None

    def open(self):
        """Connect (no torque yet)."""
        self._robot = pylibfranka.Robot(self.ip)

    def read(self):
        """(t [s], q [rad], v [rad/s]): one readOnce (it waits for the robot's next 1 ms cycle)."""
        if self._control is None:  # before torque control: a plain read
            state = self._robot.read_once()
        else:
            state, period = self._control.readOnce()
            self._t += period.to_sec()
        self._q = np.array(state.q, dtype=float)
        return self._t, self._q, np.array(state.dq, dtype=float)

    def write(self, tau):
        """One writeOnce of τ [N m] (less the model's g(q): libfranka adds its own); starts the control."""
        tau = np.asarray(tau, dtype=float)
        if self._control is None:
            if not np.any(tau):  # a stop before torque control ever started: nothing to send
                return
            self._control = self._robot.start_torque_control()
            self.read()  # libfranka: each writeOnce answers a readOnce
        if self.subtract_gravity:
            tau = tau - self.robot.gravity_torque(self._q)
        self._control.writeOnce(pylibfranka.Torques(tau.tolist()))

    def close(self):
        """Stop the robot's control and disconnect."""
        if self._robot is not None:
            self._robot.stop()
        self._robot = self._control = None


def main():
    """Run the Panda's robust VFC on the virtual arm (default) or, untested, on a real Franka."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0, help="wall time to run [s]")
    parser.add_argument(
        "--robot-ip", default=None, help="the Franka's FCI address (UNTESTED); default: virtual"
    )
    parser.add_argument("--realtime", type=int, default=10, help="FIFO priority asked for (refused: normal)")
    args = parser.parse_args()

    setup = hw.demo_setup("panda")  # Panda, a circle in space, robust VFC at 1 kHz
    panda, ctrl = setup.robot, setup.controller
    # 3 ms without a state stops the real arm; the virtual one, on a shared machine, gets 50 ms
    watchdog = 3 if args.robot_ip else 50
    safety = hw.Safety(torque_limits=True, max_speed=2.0, joint_limits=True, watchdog_periods=watchdog)
    methods = all(callable(getattr(FrankaArm, m, None)) for m in ("open", "read", "write", "close"))
    print(f"FrankaArm has open, read, write, close: {methods}")
    print(f"pylibfranka installed: {pylibfranka is not None}")
    if args.robot_ip is not None:  # the real arm: UNTESTED
        res = hw.run(
            FrankaArm(args.robot_ip, panda), ctrl, args.duration, safety=safety, realtime=args.realtime
        )
    else:
        with hw.VirtualArm(
            panda, setup.sample_time, q0=setup.q0, realtime=args.realtime, **setup.arm_options
        ) as va:
            res = hw.run(
                hw.UdpArm(va.address, panda), ctrl, args.duration, safety=safety, realtime=args.realtime
            )
    t = res.info["timing"]
    print(
        f"{'real' if args.robot_ip else 'virtual'} Panda: {t['samples']} samples at 1000 Hz, "
        f"deadline misses {t['deadline_misses']}, step p50 {1e3 * t['step_p50_s']:.3f} ms, "
        f"p99 {1e3 * t['step_p99_s']:.3f} ms, "
        f"period p99 {1e3 * t['period_p99_s']:.3f} ms, real-time priority {t['realtime']}"
    )
    d = res.distance[res.t >= res.t[-1] / 2]
    print(f"distance to the circle over the second half: max {1e3 * d.max():.2f} mm")


if __name__ == "__main__":
    main()
