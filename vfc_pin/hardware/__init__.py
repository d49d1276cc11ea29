"""From simulation to a robot: the same controller object behind a process boundary, at its rate.

- :class:`RobotInterface`: the protocol an arm (or its SDK's adapter) meets: open, read, write, close;
- :func:`run`: the fixed-rate loop (absolute deadlines, sleep then spin), its timing and a
  :class:`~vfc_pin.SimulationResult` log;
- :class:`Safety`: torque clamp, speed and joint-limit stops, the watchdog;
- :class:`VirtualArm`: the simulator's plant in a process of its own, at wall-clock rate, UDP on loopback;
- :class:`UdpArm`: the interface to it (the wire format is in :mod:`vfc_pin.hardware._udp`);
- ``vfc-pin virtual-arm`` and ``vfc-pin run-controller``: the two ends in two terminals.
"""

from ._cli import register_cli
from ._interface import RobotInterface, check_interface
from ._loop import run, wait_until
from ._safety import Safety
from ._setups import DemoSetup, demo_setup
from ._udp import UdpArm
from ._virtual import VirtualArm

__all__ = [
    "DemoSetup",
    "RobotInterface",
    "Safety",
    "UdpArm",
    "VirtualArm",
    "check_interface",
    "demo_setup",
    "register_cli",
    "run",
    "wait_until",
]
