"""Controllers: the exact inverse-dynamics VFC (4) and the robust PI/observer VFC (11)–(15).

Beside them, for comparison: the passive VFC of Li and Horowitz (:mod:`.passive`), and trackers of a
timed trajectory y_d(t) on the same inner loop (:mod:`.tracking`) with the references they follow
(:mod:`.trajectory`).
"""

from .base import Controller, Kernel
from .inverse_dynamics import InverseDynamicsVFC
from .passive import PassiveVFC
from .robust import PIVFC, RobustVFC
from .saturation import saturate
from .tracking import ComputedTorqueTracker, PIDTracker
from .trajectory import CircleTrajectory, CurveTrajectory, Trajectory, retimed_reference, trajectory_for

__all__ = [
    "PIVFC",
    "CircleTrajectory",
    "ComputedTorqueTracker",
    "Controller",
    "CurveTrajectory",
    "InverseDynamicsVFC",
    "Kernel",
    "PIDTracker",
    "PassiveVFC",
    "RobustVFC",
    "Trajectory",
    "retimed_reference",
    "saturate",
    "trajectory_for",
]
