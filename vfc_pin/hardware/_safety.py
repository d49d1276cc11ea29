"""Safety between the law and the actuators: clamp τ, stop on speed, joint limits, bad τ or a silent robot."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._checks import FloatArray, floats, integer, per_joint
from ..control.saturation import apply_limits, check_limits
from ..exceptions import InputError, ShapeError
from ..robot import Robot


class Safety:
    """The checks the loop makes on every sample, before the torque reaches the arm.

    Each period :func:`~vfc_pin.hardware.run` asks it about the state it
    read and the torque the controller returned:

    - the torque is clamped to ±``torque_limits`` (what is sent, and logged,
      is the clamped torque);
    - the run *stops* on a joint speed |v_i| > ``max_speed``_i, on q beyond
      ``joint_limits``, on a non-finite q, v or τ, and when no new state has
      come for ``watchdog_periods`` periods in a row: the loop writes zero
      torque and raises :class:`~vfc_pin.exceptions.HardwareError`, whose
      ``result`` is the log so far.

    Zero torque is the stop: on an arm that gravity pulls down, that means
    it falls unless its brakes engage (or a drive's own safe stop acts);
    check what your arm does before enabling torque.

    Args:
        torque_limits: None (no clamp), True (the robot's URDF ``effort``
            limits) or a scalar or (nv,) array [N m].
        max_speed: None (no check), or a scalar or (nv,) array [rad/s].
        joint_limits: None (no check), True (the robot's URDF position
            limits) or a pair (lower, upper) of (nq,) arrays [rad].
        watchdog_periods: periods without a new state that stop the run
            (an integer >= 1).

    Raises:
        InputError: a limit that is not positive, of the wrong shape, or text.
    """

    def __init__(
        self,
        torque_limits: Any = None,
        max_speed: Any = None,
        joint_limits: Any = None,
        watchdog_periods: int = 3,
    ) -> None:
        if not (torque_limits is None or torque_limits is True):
            floats(torque_limits, "torque_limits", "True, None or limits [N m]")
        if max_speed is not None:
            a = floats(max_speed, "max_speed", "a speed [rad/s] per joint")
            if np.any(~(a > 0)):
                raise InputError(f"max_speed must be > 0 [rad/s], got {a.tolist()}", "max_speed")
        if not (joint_limits is None or joint_limits is True):
            if not (isinstance(joint_limits, (tuple, list)) and len(joint_limits) == 2):
                raise InputError(
                    f"joint_limits must be None, True or a pair (lower, upper) of (nq,) arrays [rad], "
                    f"got {joint_limits!r}",
                    "joint_limits",
                )
            lo = floats(joint_limits[0], "joint_limits", "(lower, upper) [rad]")
            hi = floats(joint_limits[1], "joint_limits", "(lower, upper) [rad]")
            if lo.shape != hi.shape or np.any(~(lo < hi)):
                raise InputError(
                    f"joint_limits must have lower < upper, of the same shape, got {lo.tolist()} and "
                    f"{hi.tolist()}",
                    "joint_limits",
                )
        self.torque_limits = torque_limits
        self.max_speed = max_speed
        self.joint_limits = joint_limits
        self.watchdog_periods = integer(watchdog_periods, "watchdog_periods", 1)

    def bind(self, robot: Robot) -> BoundSafety:
        """The checks for this robot's nq and nv, with True resolved to its URDF limits."""
        return BoundSafety(self, robot)

    def __repr__(self) -> str:
        """The settings."""
        return (
            f"Safety(torque_limits={_show(self.torque_limits)}, max_speed={_show(self.max_speed)}, "
            f"joint_limits={_show(self.joint_limits)}, watchdog_periods={self.watchdog_periods})"
        )


def _show(x: Any) -> str:
    return repr(np.asarray(x).tolist()) if isinstance(x, np.ndarray) else repr(x)


class BoundSafety:
    """A :class:`Safety` for one robot: the limits as arrays, and the per-sample checks (the hot path)."""

    def __init__(self, safety: Safety, robot: Robot) -> None:
        nq, nv = robot.nq, robot.nv
        tl = safety.torque_limits
        self.torque_limits: FloatArray | None = check_limits(
            robot.torque_limits if tl is True else tl, nv, "torque_limits"
        )
        self.max_speed = (
            None if safety.max_speed is None else per_joint(safety.max_speed, nv, "max_speed", "[rad/s]")
        )
        self.lower: FloatArray | None = None
        self.upper: FloatArray | None = None
        jl = safety.joint_limits
        if jl is True:
            self.lower = np.array(robot.model.lowerPositionLimit, dtype=float)
            self.upper = np.array(robot.model.upperPositionLimit, dtype=float)
        elif jl is not None:
            self.lower, self.upper = np.asarray(jl[0], dtype=float), np.asarray(jl[1], dtype=float)
            if self.lower.shape != (nq,):
                raise ShapeError(
                    "joint_limits", (nq,), self.lower.shape, "(nq,) lower and upper limits [rad]"
                )
        self.watchdog_periods = safety.watchdog_periods
        self.stale = 0  # periods in a row without a new state
        self.clamped = 0  # samples whose torque was clamped
        self.last_t = float("nan")

    def check_state(self, t: float, q: FloatArray, v: FloatArray) -> tuple[str, str] | None:
        """(reason, message) if the state read at robot time t [s] must stop the run, else None."""
        if t == self.last_t:
            self.stale += 1
            if self.stale >= self.watchdog_periods:
                return "watchdog", (
                    f"no new state from the robot for {self.stale} periods (watchdog_periods = "
                    f"{self.watchdog_periods}); the last came at t = {t:.4f} s"
                )
            return None
        self.stale = 0
        self.last_t = t
        if not (np.isfinite(q).all() and np.isfinite(v).all()):
            return "state", f"the robot sent a non-finite state: q = {q.tolist()}, v = {v.tolist()}"
        if self.max_speed is not None:
            over = np.flatnonzero(np.abs(v) > self.max_speed)
            if over.size:
                i = int(over[0])
                return "speed", (
                    f"joint {i} moves at {v[i]:.4g} rad/s, beyond max_speed = {self.max_speed[i]:g} rad/s"
                )
        if self.lower is not None and self.upper is not None:
            out = np.flatnonzero((q < self.lower) | (q > self.upper))
            if out.size:
                i = int(out[0])
                return "joint_limit", (
                    f"q[{i}] = {q[i]:.4g} rad is beyond the joint limits "
                    f"[{self.lower[i]:g}, {self.upper[i]:g}]"
                )
        return None

    def torque(self, tau: FloatArray) -> tuple[FloatArray, tuple[str, str] | None]:
        """(the torque to send [N m], or (reason, message) if τ is not finite and the run must stop)."""
        if not np.isfinite(tau).all():
            return tau, ("torque", f"the controller returned a non-finite torque {tau.tolist()}")
        out = apply_limits(tau, self.torque_limits)
        if self.torque_limits is not None and np.any(out != tau):
            self.clamped += 1
        return out, None
