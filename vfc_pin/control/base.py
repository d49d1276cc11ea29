"""The sampled-controller interface shared by every VFC controller."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np

from .._checks import FloatArray, positive_scalar, vector
from ..exceptions import ControllerStateError, InputError
from ..fields.base import JointField
from .saturation import check_limits, saturate


class Controller(ABC):
    """A sampled VFC controller for a real or simulated arm.

    Use: ``reset(q, v)`` once with the first measurement, then ``tau =
    step(q, v)`` every ``sample_time`` seconds; the torque is meant to be
    held until the next sample. ``step`` returns the saturated torque and
    advances the internal state by one sample. The same object runs inside
    :func:`vfc_pin.simulate` or in a user's own real-time loop.

    After each step the last values are readable: ``e_r`` (velocity-field
    error ϑ(q) − v [rad/s]), ``tau_command`` (before saturation [N m]),
    ``tau`` (after), ``desired_velocity`` ϑ(q) and ``beta`` = Dϑ(q)·v.

    Attributes:
        field: the joint-space field ϑ being tracked.
        sample_time: T_s [s].
        torque_limits: (nv,) saturation [N m], or None.
    """

    field: JointField
    sample_time: float
    torque_limits: FloatArray | None

    def __init__(self, field: JointField, sample_time: float | None, torque_limits: Any) -> None:
        """Check the field, sample time and limits common to every controller."""
        if not isinstance(field, JointField):
            raise InputError(
                f"field must be a joint-space field (JointField; map task fields with "
                f"vfc_pin.fields.task_to_joint), got {type(field).__name__}",
                "field",
            )
        self.field = field
        self.nq, self.nv = field.nq, field.nv
        self.sample_time = 0.0 if sample_time is None else positive_scalar(sample_time, "sample_time", "s")
        self.torque_limits = check_limits(torque_limits, self.nv)
        self._ready = False
        z = np.zeros(self.nv)
        self.e_r, self.beta, self.desired_velocity = z.copy(), z.copy(), z.copy()
        self.tau_command, self.tau = z.copy(), z.copy()

    def _checked(self, q: Any, v: Any) -> tuple[FloatArray, FloatArray]:
        return vector(q, self.nq, "q", "(nq,)"), vector(v, self.nv, "v", "(nv,)")

    def reset(self, q: Any, v: Any) -> None:
        """Initialise the internal state from the first measured (q, v)."""
        q, v = self._checked(q, v)
        self._reset(q, v)
        self._ready = True

    def step(self, q: Any, v: Any) -> FloatArray:
        """One sample: the torque to apply now [N m], (nv,); advances the state by T_s."""
        if not self._ready:
            raise ControllerStateError(f"{type(self).__name__}.step called before reset(q, v)")
        q, v = self._checked(q, v)
        return self._step(q, v).copy()

    @abstractmethod
    def _reset(self, q: FloatArray, v: FloatArray) -> None:
        """Reset with checked inputs."""

    @abstractmethod
    def _step(self, q: FloatArray, v: FloatArray) -> FloatArray:
        """Step with checked inputs (the simulator's hot path)."""

    def _saturate(self, tau_c: FloatArray) -> FloatArray:
        self.tau_command = tau_c
        self.tau = saturate(tau_c, self.torque_limits)
        return self.tau

    def internals(self) -> dict[str, FloatArray]:
        """The internal signals after the last step, each (nv,)."""
        return {"e_r": self.e_r, "beta": self.beta}
