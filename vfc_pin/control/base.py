"""The sampled-controller interface shared by every VFC controller."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checks import FloatArray, fast_vector, positive_scalar
from ..exceptions import ControllerStateError, InputError
from ..fields.base import JointField, joint_velocity
from .saturation import apply_limits, check_limits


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
    #: whether ``desired_velocity`` after a step is the field's ϑ at the measured q (a tracker's ϑ_t is
    #: not): with exact sensors the simulator then records it instead of evaluating the field again
    desired_velocity_is_field: bool = True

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
        self._timed = field.is_timed()
        if self._timed and sample_time is None:
            raise InputError(
                f"sample_time must be given [s]: the field {type(field).__name__} depends on time (a moving "
                "obstacle), and the controller places it at t = k sample_time",
                "sample_time",
            )
        #: samples stepped since reset: the field's time is k T_s at the next step
        self.k = 0
        self.torque_limits = check_limits(torque_limits, self.nv)
        self._ready = False
        z = np.zeros(self.nv)
        self.e_r, self.beta, self.desired_velocity = z.copy(), z.copy(), z.copy()
        self.tau_command, self.tau = z.copy(), z.copy()

    def _checked(self, q: Any, v: Any) -> tuple[FloatArray, FloatArray]:
        """Check a measurement: called first by every ``step`` (and ``reset``) of the built-ins."""
        if not self._ready:
            raise ControllerStateError(f"{type(self).__name__}.step called before reset(q, v)")
        return fast_vector(q, self.nq, "q", "(nq,)"), fast_vector(v, self.nv, "v", "(nv,)")

    def _checked_reset(self, q: Any, v: Any) -> tuple[FloatArray, FloatArray]:
        """Check the first measurement, mark the controller ready, restart the clock (timed field: t = 0)."""
        q, v = fast_vector(q, self.nq, "q", "(nq,)"), fast_vector(v, self.nv, "v", "(nv,)")
        self._ready = True
        self.k = 0
        if self._timed:
            self.field.set_time(0.0)
        return q, v

    def _field_now(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(ϑ, β) of the field at this sample, checked: a timed field placed at t = k T_s first; k ← k + 1."""
        if self._timed:
            self.field.set_time(self.k * self.sample_time)
        self.k += 1
        return joint_velocity(self.field, q, v)

    @abstractmethod
    def reset(self, q: Any, v: Any) -> None:
        """Initialise the internal state from the first measured (q, v).

        Args:
            q: measured configuration, (nq,) [rad].
            v: measured joint velocity, (nv,) [rad/s].

        Raises:
            ShapeError: q or v has the wrong shape.
            NonFiniteError: q or v contains NaN or infinity.
        """

    @abstractmethod
    def step(self, q: Any, v: Any) -> FloatArray:
        """One sample: the torque to apply now [N m], (nv,); advances the state by T_s.

        The controller's law: the simulator calls exactly this, so a subclass
        that overrides it is simulated with its own maths.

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

    def _saturate(self, tau_c: FloatArray) -> FloatArray:
        """Store τ_c and sat(τ_c) (see :func:`~vfc_pin.control.saturate`) and return the latter."""
        self.tau_command = tau_c
        self.tau = apply_limits(tau_c, self.torque_limits)
        return self.tau

    def internals(self) -> dict[str, FloatArray]:
        """The internal signals after the last step, each (nv,)."""
        return {"e_r": self.e_r, "beta": self.beta}

    def kernel(self) -> Kernel | None:
        """How the compiled loop (``simulate(engine="fastn")``) runs this law without calling ``step``.

        The public protocol of the fast path: None (the default) means the
        loop calls :meth:`step` itself, every sample, so any controller runs
        there with its own law. The built-in controllers return a
        :class:`Kernel` around the same compiled body their ``step`` calls, and
        None as soon as a subclass overrides ``step``, ``reset`` or
        ``internals``: a user's law is never silently replaced.
        """
        return None


@dataclass(frozen=True)
class Kernel:
    """A controller's law as the compiled loop runs it: one sample into a signal buffer.

    ``sample(q, v)`` runs one sample of the controller's law (the field's
    public ``velocity_and_rate``, then the law's compiled body) on the
    measured (q, v), writing every signal into rows of ``C`` (rows, nv),
    and returns a status code (2: a non-finite torque). The loop records a
    sample with one copy of ``C``; ``names`` and ``rows`` (a row, or (row, width) for
    a signal of ``width`` entries in its first columns) say where the
    controller's :meth:`Controller.internals` are, ``tau_command``, ``tau`` and
    ``theta`` where τ_c, sat(τ_c) and ϑ are (``theta`` −1: the law's velocity is not its
    field's ϑ(q), as a tracker's ϑ_t; the recorder computes ϑ). ``sync()`` writes the state the
    controller's own ``step`` would have left back into it (called once,
    after the run, also when the user's code raised).
    """

    C: FloatArray
    sample: Callable[[FloatArray, FloatArray], int]
    sync: Callable[[], None]
    names: tuple[str, ...]
    rows: tuple[int | tuple[int, int], ...]
    tau_command: int
    tau: int
    theta: int

    @classmethod
    def around(
        cls,
        C: FloatArray,
        sample: Callable[[FloatArray, FloatArray], int],
        publish: Callable[[], None],
        names: tuple[str, ...],
        rows: tuple[int | tuple[int, int], ...],
        tau_command: int,
        tau: int,
        theta: int,
    ) -> Kernel:
        """A kernel whose ``sync`` calls ``publish`` (the buffer into the controller) once a sample ran."""
        stepped: list[bool] = []

        def run(q: FloatArray, v: FloatArray) -> int:
            code = sample(q, v)
            if not stepped:
                stepped.append(True)
            return code

        def sync() -> None:
            if stepped:
                publish()

        return cls(C, run, sync, names, rows, tau_command, tau, theta)


def overrides_law(controller: Controller, base: type) -> bool:
    """Whether ``controller`` is not a ``base`` or its class replaces ``step``, ``reset`` or ``internals``.

    What a built-in's :meth:`Controller.kernel` asks before it offers its compiled body.
    """
    cls = type(controller)
    return not isinstance(controller, base) or any(
        getattr(cls, m) is not getattr(base, m) for m in ("step", "reset", "internals")
    )
