"""The sampled-controller interface shared by every VFC controller."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import numpy as np

from .._checks import FloatArray, positive_scalar, vector
from ..exceptions import ControllerStateError, InputError
from ..fields.base import JointField
from .saturation import check_limits

_F64 = np.dtype(np.float64)


def _fast_vector(x: Any, n: int, name: str, meaning: str) -> FloatArray:
    """``vector(x, n, name)`` with a cheap path for a finite float64 (n,) ndarray.

    The correctly rounded sum ``math.fsum`` is finite exactly when every entry
    is finite, unless the sum overflows (it then raises, as it does for
    +inf + −inf); NaN, infinity and overflow all fall through to the full
    check, which raises or accepts as :func:`vfc_pin._checks.vector` does.
    No floating-point warnings either way.
    """
    if type(x) is np.ndarray and x.dtype is _F64 and x.ndim == 1 and x.shape[0] == n:
        try:
            if math.isfinite(math.fsum(x)):
                return x
        except (OverflowError, ValueError):
            pass
    return vector(x, n, name, meaning)


class Kernel2(NamedTuple):
    """A two-joint controller as float functions: the simulator's fused hot path.

    ``step(q0, q1, v0, v1)`` is one :meth:`Controller._step` on the measured
    state [rad, rad/s] and returns the row (τ_c0, τ_c1, τ0, τ1 [N m], ϑ0, ϑ1 [rad/s], then two floats per
    name in ``names``: the values of :meth:`Controller.internals` after the
    step); ``sync(row)`` writes the last row back into the controller's
    attributes, so that after a run it is in the state ``_step`` would leave.
    """

    step: Callable[[float, float, float, float], tuple[float, ...]]
    names: tuple[str, ...]
    sync: Callable[[Sequence[float]], None]


def stock(obj: object, cls: type, names: Sequence[str]) -> bool:
    """Whether ``obj``'s class uses ``cls``'s own version of every method in ``names``."""
    t = type(obj)
    return all(getattr(t, n) is getattr(cls, n) for n in names)


def matrix2(A: FloatArray) -> tuple[float, float, float, float]:
    """A (2, 2) matrix as (a00, a01, a10, a11) floats."""
    (a, b), (c, d) = np.asarray(A, dtype=float).tolist()
    return a, b, c, d


class Controller(ABC):
    """A sampled VFC controller for a real or simulated arm.

    Use: ``reset(q, v)`` once with the first measurement, then ``tau =
    step(q, v)`` every ``sample_time`` seconds; the torque is meant to be
    held until the next sample. ``step`` returns the saturated torque and
    advances the internal state by one sample. The same object runs inside
    :func:`vfc_pin.simulate` or in a user's own real-time loop; ``reset``
    may be called again at any time to restart it.

    After each step the last values are readable: ``e_r`` (velocity-field
    error ϑ(q) − v [rad/s]), ``tau_command`` (before saturation [N m]),
    ``tau`` (after), ``desired_velocity`` ϑ(q) and ``beta`` = Dϑ(q)·v;
    :meth:`internals` gathers the controller's signals and states (η̄ and
    the integrator state for the robust controllers).

    Attributes:
        field: the joint-space field ϑ being tracked.
        sample_time: T_s [s] (0 for a static law constructed without one).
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
        self._neg_limits: FloatArray | None = None if self.torque_limits is None else -self.torque_limits
        self._ready = False
        z = np.zeros(self.nv)
        self.e_r, self.beta, self.desired_velocity = z.copy(), z.copy(), z.copy()
        self.tau_command, self.tau = z.copy(), z.copy()

    def _checked(self, q: Any, v: Any) -> tuple[FloatArray, FloatArray]:
        return _fast_vector(q, self.nq, "q", "(nq,)"), _fast_vector(v, self.nv, "v", "(nv,)")

    def reset(self, q: Any, v: Any) -> None:
        """Initialise the internal state from the first measured (q, v).

        Args:
            q: measured configuration, (nq,) [rad].
            v: measured joint velocity, (nv,) [rad/s].

        Raises:
            ShapeError: q or v has the wrong shape.
            NonFiniteError: q or v contains NaN or infinity.
        """
        q, v = self._checked(q, v)
        self._reset(q, v)
        self._ready = True

    def step(self, q: Any, v: Any) -> FloatArray:
        """One sample: the torque to apply now [N m], (nv,); advances the state by T_s.

        Args:
            q: measured configuration, (nq,) [rad].
            v: measured joint velocity, (nv,) [rad/s].

        Returns:
            The (saturated) torque, a new (nv,) array.

        Raises:
            ControllerStateError: called before :meth:`reset`.
            ShapeError: q or v has the wrong shape.
            NonFiniteError: q or v contains NaN or infinity.
        """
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
        """Store τ_c and sat(τ_c) (see :func:`~vfc_pin.control.saturate`) and return the latter."""
        self.tau_command = tau_c
        lim, neg = self.torque_limits, self._neg_limits
        if lim is None or neg is None:
            self.tau = tau_c
        else:
            self.tau = np.minimum(np.maximum(tau_c, neg), lim)
        return self.tau

    def internals(self) -> dict[str, FloatArray]:
        """The internal signals after the last step, each (nv,)."""
        return {"e_r": self.e_r, "beta": self.beta}

    def _kernel2(self) -> Kernel2 | None:
        """The controller, from its current state, as float functions for two joints, or None.

        Built-in controllers return one when nq = nv = 2 and they can (see
        :class:`Kernel2`); the simulator then runs its fused two-joint loop.
        Subclasses that change the law get None unless they provide their own.
        """
        return None

    def _sat2(self) -> Callable[[float, float], tuple[float, float]] | None:
        """sat(·) of :meth:`_saturate` on two floats, or None without limits."""
        if self.torque_limits is None:
            return None
        l0, l1 = self.torque_limits.tolist()
        n0, n1 = -l0, -l1

        def sat2(t0: float, t1: float) -> tuple[float, float]:
            return min(max(t0, n0), l0), min(max(t1, n1), l1)

        return sat2

    def _sync_common(self, row: Sequence[float]) -> None:
        """Set τ_c, τ, ϑ, e_r, β from a kernel row (e_r, β being the first internals)."""
        a = np.array
        self.tau_command, self.tau, self.desired_velocity = a(row[0:2]), a(row[2:4]), a(row[4:6])
        self.e_r, self.beta = a(row[6:8]), a(row[8:10])
