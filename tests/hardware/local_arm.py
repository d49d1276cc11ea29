"""An in-process RobotInterface for the loop's tests: the simulator's plant, one sample per write."""

import numpy as np

from vfc_pin.control.base import Controller
from vfc_pin.robot import COULOMB_WIDTH
from vfc_pin.simulate.plant import Plant


class LocalArm:
    """write(tau) integrates one sample of the plant; read() returns (k T_s, q, v).

    ``freeze_after``: from that many writes on, the plant stops (the robot goes silent, same t).
    """

    def __init__(self, robot, sample_time, q0, v0=None, freeze_after=None):
        self.robot = robot
        self.nq, self.nv = robot.nq, robot.nv
        self.joint_names = list(robot.joint_names)
        plant = Plant(robot, False, COULOMB_WIDTH)
        plant.plan(sample_time, None)
        self.advance = plant.advancer()
        self.advance(
            np.array(q0, dtype=float), np.zeros(robot.nv), np.zeros(robot.nv)
        )  # compile before timing
        self.Ts = sample_time
        self.q = np.array(q0, dtype=float)
        self.v = np.zeros(robot.nv) if v0 is None else np.array(v0, dtype=float)
        self.k = 0
        self.freeze_after = freeze_after
        self.written = []
        self.opened = self.closed = False

    def open(self):
        self.opened = True

    def read(self):
        return self.k * self.Ts, self.q.copy(), self.v.copy()

    def write(self, tau):
        self.written.append(np.array(tau, dtype=float))
        if self.freeze_after is not None and len(self.written) > self.freeze_after:
            return
        self.q, self.v, _ = self.advance(self.q, self.v, np.asarray(tau, dtype=float))
        self.k += 1

    def close(self):
        self.closed = True


class Scripted(Controller):
    """A controller whose torque is fn(k, q, v), k = 1, 2, ... the steps since the last reset."""

    def __init__(self, field, sample_time, fn):
        super().__init__(field, sample_time, None)
        self.fn = fn
        self.k = 0

    def reset(self, q, v):
        self._checked_reset(q, v)
        self.k = 0

    def step(self, q, v):
        q, v = self._checked(q, v)
        self.k += 1
        self.tau = np.asarray(self.fn(self.k, q, v), dtype=float)
        return self.tau
