"""The robot interface: what :func:`~vfc_pin.hardware.run` needs from an arm, a simulator or an SDK."""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

from .._checks import FloatArray
from ..exceptions import InputError
from ..robot import Robot


@runtime_checkable
class RobotInterface(Protocol):
    """A torque-controlled arm as the fixed-rate loop sees it: open, read, write, close.

    An adapter for a real arm's SDK implements these four methods and the
    attributes below (see ``examples/hardware_franka_adapter.py`` and the
    docs page "From simulation to your robot"):

    - ``open()``: connect; after it, ``read()`` returns states. Torque need
      not be enabled yet: the loop reads the first state, resets the
      controller on it and times a few of its steps before the first
      ``write`` (a robot that must get a torque within a period of each
      state can start its torque mode on the first ``write``).
    - ``read() -> (t, q, v)``: the newest state: the robot's time stamp t
      [s] of the sample, q (nq,) [rad] and v (nv,) [rad/s] as measured. It
      may wait for the robot's next sample, at most about one period; when
      no new state has come it returns the last one again, with the same t
      (the watchdog counts those).
    - ``write(tau)``: send the (nv,) torque [N m] to hold until the next
      write; answers the last state read.
    - ``close()``: disconnect (the loop has written zero torque before).

    Attributes:
        nq: configuration size.
        nv: number of actuated joints, the size of v and τ.
        joint_names: the joints in the order of q, v and τ.
        robot: the :class:`~vfc_pin.Robot` model of the arm, used to log
            y(q) and for ``Safety(..., True)`` limits.

    An adapter may also have ``stats() -> dict``: numbers about the link
    (late packets, ...) that the loop copies into ``info["timing"]``; and
    ``sample_time``, the robot's own period [s] once open, which the loop
    then requires of the controller.
    """

    nq: int
    nv: int
    joint_names: list[str]
    robot: Robot

    def open(self) -> None:
        """Connect to the arm."""

    def read(self) -> tuple[float, FloatArray, FloatArray]:
        """The newest state (t [s], q [rad], v [rad/s])."""

    def write(self, tau: FloatArray) -> None:
        """Send the torque [N m] to hold until the next write."""

    def close(self) -> None:
        """Disconnect."""


def check_interface(interface: Any) -> None:
    """Raise InputError unless ``interface`` has the methods and attributes of :class:`RobotInterface`."""
    missing = [
        name for name in ("open", "read", "write", "close") if not callable(getattr(interface, name, None))
    ]
    missing += [name for name in ("nq", "nv", "joint_names", "robot") if not hasattr(interface, name)]
    if missing:
        raise InputError(
            f"interface must be a RobotInterface (open, read, write, close, nq, nv, joint_names, robot), "
            f"got {type(interface).__name__} without {', '.join(missing)}",
            "interface",
        )
    if not isinstance(interface.robot, Robot):
        raise InputError(
            f"interface.robot must be the arm's vfc_pin.Robot, got {type(interface.robot).__name__}",
            "interface",
        )
    if (interface.nq, interface.nv) != (interface.robot.nq, interface.robot.nv):
        raise InputError(
            f"interface has (nq, nv) = ({interface.nq}, {interface.nv}), but its robot "
            f"{interface.robot.name!r} has ({interface.robot.nq}, {interface.robot.nv})",
            "interface",
        )
