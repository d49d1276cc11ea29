"""Trackers of a timed trajectory y_d(t): the controllers VFC is compared against.

A timed trajectory prescribes where the tip must be at each time. Both
trackers here first turn it into a *timed* joint velocity, the counterpart of
the VFC field ϑ(q):

    ϑ_t(q, t) = J(q)⁻¹ [ẏ_d(t) + K_ϑ (y_d(t) − y(q))],

whose flow converges to the trajectory at rate K_ϑ in task space, with its
exact rate along the motion (differentiate J ϑ_t = ẏ_d + K_ϑ(y_d − y)):

    β_t = J⁻¹ [ÿ_d + K_ϑ (ẏ_d − J v) − J̇ ϑ_t].

They then close the same inner loop as the VFC controllers, on the error
e_r = ϑ_t − v:

- :class:`ComputedTorqueTracker`: (4) with ϑ_t on the exact model,
  τ = M(q)(β_t + K_r e_r) + C(q, v)v + g(q) (+ friction). Expanded, it is
  the classical resolved-acceleration computed torque
  q̈* = J⁻¹(ÿ_d + K_D ė_y + K_P e_y − J̇ϑ_t), K_D = K_ϑ + K_r, K_P = K_r K_ϑ
  (the relation of Remark 3).
- :class:`PIDTracker`: (11)–(12) with ϑ_t and the same constant M̄, K_r, ξ
  as the robust VFC, no model of g or C: τ = M̄(β_t + η̄ + K_r e_r). For a
  constant J it is a task-space PID with acceleration feed-forward
  (the gains of Remark 6, :func:`vfc_pin.tuning.pid_gains`).

So the only difference with VFC is the timing: the reference moves on at
the nominal speed whatever the arm does. Time is t = k T_s, counted from
:meth:`~vfc_pin.control.Controller.reset`.

With ``retime=e₀`` [m] the clock is re-timed from the state instead: the
reference is y_d(s), and s runs at ṡ = 1/(1 + (|e_y|/e₀)²)
(:func:`~vfc_pin.control.trajectory.retimed_reference`, with the exact
ẏ_r, ÿ_r in ϑ_t and β_t), s_{k+1} = s_k + T_s ṡ_k: a tracker whose reference
waits for the arm when it falls behind, the fair baseline for VFC's claim
that the fixed clock, not tracking as such, makes a path cut inside. The
clock s [s] and its rate ṡ are ``internals()["clock"]`` and ``["clock_rate"]``
(each (1,); t and 1 on the fixed clock).

The ``field`` a tracker is given (the contour's joint field, e.g.
``task_to_joint(PaperCircle(...), arm)``) is *not* used for control: it is
there so that the recorder's ``distance``, ``desired_velocity`` and
``velocity_error`` of a run measure the same contour as for VFC. The
trackers' own desired velocity ϑ_t is their ``desired_velocity`` attribute
and ``internals()["y_d"]`` the reference they were at.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from .._checks import FloatArray, flag, gain_matrix, positive_scalar, same_dims
from .._linalg import spd_inverse
from ..exceptions import InputError, SingularityError
from ..fields.base import JointField, square_level_into
from ..robot import COULOMB_WIDTH
from . import inverse_dynamics as ex
from . import robust as rb
from ._friction import FRICTION_CODES, friction_option
from .base import Controller, Kernel, overrides_law
from .trajectory import Trajectory, retimed_reference

if TYPE_CHECKING:
    from ..robot import Robot


#: a tracker's J is singular where 1/‖J⁻¹‖_F < this [m/rad] (the VFC mapping's default sigma_min)
SIGMA_MIN = 1e-6
# The trackers' own rows after their law's buffer rows: y_d, e_y (task_dim = nv), the clock s and ṡ.
_YD, _EY, _CLOCK, _RATE = range(4)
_EXTRA = 4


class _TimedTracker(Controller):
    """What both trackers share: the trajectory, the kinematic model, K_ϑ, K_r, the clock and ϑ_t."""

    desired_velocity_is_field = False  # ϑ_t, not the recording field's ϑ(q)

    def __init__(
        self,
        trajectory: Trajectory,
        robot: Robot,
        field: JointField,
        K_theta: Any,
        Kr: Any,
        sample_time: float,
        torque_limits: Any,
        retime: float | None,
    ) -> None:
        if sample_time is None:
            raise InputError(
                "sample_time must be given [s] (the trajectory's clock), got None", "sample_time"
            )
        super().__init__(field, sample_time, torque_limits)
        if not isinstance(trajectory, Trajectory):
            raise InputError(
                f"trajectory must be a vfc_pin.control.Trajectory, got {type(trajectory).__name__}",
                "trajectory",
            )
        same_dims("robot", "has", (robot.nq, robot.nv), (self.nq, self.nv), "the field")
        if robot.task_dim != robot.nv or trajectory.dim != robot.task_dim:
            raise InputError(
                f"a tracker needs a square task (task_dim = nv) of the trajectory's dimension; the robot has "
                f"task_dim {robot.task_dim}, nv {robot.nv}, the trajectory dim {trajectory.dim}",
                "trajectory",
            )
        self.trajectory = trajectory
        self.robot = robot
        self.K_theta = gain_matrix(K_theta, robot.task_dim, "K_theta")
        self.Kr = gain_matrix(Kr, self.nv, "Kr")
        self.k = 0
        #: e₀ [m] of the re-timed clock, or None for the fixed clock t = k T_s
        self.retime = None if retime is None else positive_scalar(retime, "retime", "m")
        #: the clock s [s] of the next step and its rate ṡ at the last one
        self.clock, self.clock_rate, self._step_clock = 0.0, 1.0, 0.0
        m = robot.task_dim
        self.y_d, self.e_y = np.zeros(m), np.zeros(m)
        self._er_row = self._beta_row = 0  # the law's rows of e_r and β in its buffer (each tracker's)

    def timed_field(self, q: FloatArray, v: FloatArray, t: float) -> tuple[FloatArray, FloatArray]:
        """(ϑ_t [rad/s], β_t [rad/s²]) at (q, v) and time t [s]: the timed joint velocity and its rate.

        ϑ_t = J⁻¹[ẏ_d + K_ϑ(y_d − y)], β_t = J⁻¹[ÿ_d + K_ϑ(ẏ_d − J v) − J̇ ϑ_t]
        (module docstring): the exact level Jϑ_t = b of the VFC mapping
        (:func:`~vfc_pin.fields.base.square_level_into`, its singularity test
        included), with b = ẏ_d + K_ϑ e_y; q, v unchecked float arrays.
        Also stores y_d(t) and the task error e_y = y_d − y(q) [m].
        With ``retime``, t is the clock s and ẏ_d, ÿ_d are replaced by the
        re-timed reference's ẏ_r, ÿ_r (exact derivatives along the motion,
        :func:`~vfc_pin.control.trajectory.retimed_reference`); ṡ is stored
        in ``clock_rate``.
        """
        y_d, yd_d, ydd_d = self.trajectory.state(t)
        y, J, Jd = self.robot.kinematics(q, v)
        e_y = y_d - y
        y_rate = J @ v
        if self.retime is not None:  # y_d(s(t)): its rates on the re-timed clock
            yd_d, ydd_d, self.clock_rate = retimed_reference(yd_d, ydd_d, e_y, y_rate, self.retime)
        Kt = self.K_theta
        # J ϑ_t = b = ẏ_d + K_ϑ e_y, ḃ = ÿ_d + K_ϑ (ẏ_d − J v): the VFC mapping's square level, its one body
        n = self.nv
        theta, beta = np.empty(n), np.empty(n)
        if not square_level_into(
            J, Jd, yd_d + Kt @ e_y, ydd_d + Kt @ (yd_d - y_rate), SIGMA_MIN, theta, beta
        ):
            raise SingularityError(
                f"the task Jacobian is singular at q = {np.asarray(q).tolist()} (1/‖J⁻¹‖_F < {SIGMA_MIN:g})"
            )
        self.y_d, self.e_y = y_d, e_y
        return theta, beta

    def _record(self, C: FloatArray, rows: int) -> None:
        """The tracker's own signals into the buffer's rows from ``rows`` on: y_d, e_y, the clock s and ṡ."""
        C[rows + _YD], C[rows + _EY] = self.y_d, self.e_y
        C[rows + _CLOCK, 0], C[rows + _RATE, 0] = self.clock, self.clock_rate

    def _tracker_rows(self, rows: int) -> tuple[tuple[str, ...], tuple[int | tuple[int, int], ...]]:
        """The names and buffer rows of the internals both trackers share (their order in ``internals``)."""
        return (
            ("e_r", "beta", "y_d", "e_y", "clock", "clock_rate"),
            (self._er_row, self._beta_row, rows + _YD, rows + _EY, (rows + _CLOCK, 1), (rows + _RATE, 1)),
        )

    def _common_internals(self) -> dict[str, FloatArray]:
        return {
            "e_r": self.e_r,
            "beta": self.beta,
            "y_d": self.y_d,
            "e_y": self.e_y,
            "clock": np.array([self._step_clock]),
            "clock_rate": np.array([self.clock_rate]),
        }

    def _restart_clock(self) -> None:
        """t = s = 0 (``reset``)."""
        self.k = 0
        self.clock, self.clock_rate, self._step_clock = 0.0, 1.0, 0.0

    def _advance_clock(self) -> None:
        """After a step: k ← k + 1 and s ← k T_s (fixed) or s + T_s ṡ (re-timed, explicit Euler)."""
        self._step_clock = self.clock
        self.k += 1
        if self.retime is None:
            self.clock = self.k * self.sample_time
        else:
            self.clock += self.sample_time * self.clock_rate


class ComputedTorqueTracker(_TimedTracker):
    """Computed torque on a timed trajectory: τ = M(q)(β_t + K_r e_r) + C(q, v)v + g(q) (+ τ_f(v)).

    The exact inverse-dynamics law (4) with the timed velocity ϑ_t of
    :mod:`vfc_pin.control.tracking` in place of the field ϑ(q), e_r = ϑ_t − v;
    one RNEA call, τ = RNEA(q, v, β_t + K_r e_r). On an exact plant it gives
    ė_r = −K_r e_r and then ė_y = −K_ϑ e_y: the resolved-acceleration computed
    torque q̈* = J⁻¹(ÿ_d + (K_ϑ + K_r) ė_y + K_r K_ϑ e_y − J̇ϑ_t).

    Args:
        trajectory: the timed reference y_d(t) (e.g. :class:`~vfc_pin.control.CircleTrajectory`).
        robot: the model (exact if it is the plant); its task must be square.
        field: the contour's joint field, for the recorder only (not used for control).
        K_theta: K_ϑ [1/s], the task-space position gain (scalar, (m,) or SPD (m, m)).
        Kr: K_r [1/s], the velocity-loop gain.
        sample_time: T_s [s] > 0, the clock of the trajectory (t = k T_s).
        torque_limits: optional (nv,) saturation [N m].
        friction: also cancel the robot's friction (as the simulator's model): True (= "coulomb",
            stick-slip: F_v v + F_c sign(v), at rest F_c in the commanded direction) or "smooth"
            (F_v v + F_c tanh(v / v_s)); see :class:`~vfc_pin.control.InverseDynamicsVFC`.
        coulomb_width: v_s [rad/s] of the smooth Coulomb model.
        retime: e₀ [m] > 0 of a clock re-timed from the state, ṡ = 1/(1 + (|e_y|/e₀)²)
            (module docstring); None (default): the fixed clock t = k T_s.

    Raises:
        InputError: a gain not SPD, T_s not > 0, a trajectory of another
            dimension or a non-square task.
        SingularityError: (in ``step``) J(q) singular.
    """

    def __init__(
        self,
        trajectory: Trajectory,
        robot: Robot,
        field: JointField,
        K_theta: Any = 3.2,
        Kr: Any = 6.6,
        sample_time: float = 0.0025,
        torque_limits: Any = None,
        friction: bool | str = False,
        coulomb_width: float = COULOMB_WIDTH,
        retime: float | None = None,
    ) -> None:
        """Check the trajectory, model and gains."""
        super().__init__(trajectory, robot, field, K_theta, Kr, sample_time, torque_limits, retime)
        self.friction_model = friction_option(friction)
        self.friction = self.friction_model is not None
        self.coulomb_width = positive_scalar(coulomb_width, "coulomb_width", "rad/s")
        C = self._C = np.zeros((ex.C_ROWS + _EXTRA, self.nv))
        C[ex.FV], C[ex.FC] = robot.viscous_friction, robot.coulomb_friction
        C[ex.LIM] = np.inf if self.torque_limits is None else self.torque_limits
        self._er_row, self._beta_row = ex.ER, ex.BETA

    def reset(self, q: Any, v: Any) -> None:
        """Restart the clock at t = 0 (q [rad], v [rad/s] the first measurement, checked)."""
        self._checked_reset(q, v)
        self._restart_clock()

    def _sample(self, q: FloatArray, v: FloatArray) -> int:
        """One sample on the buffer at the clock s: ϑ_t, β_t, then (4)'s bodies; the clock advances."""
        C, r = self._C, self.robot
        C[ex.THETA], C[ex.BETA] = self.timed_field(q, v, self.clock)
        self._record(C, ex.C_ROWS)
        ex.exact_acceleration(v, C, self.Kr)
        code = ex.exact_torque(
            pin.rnea(r.model, r.data, q, v, C[ex.ACC]),
            v,
            C,
            FRICTION_CODES[self.friction_model],
            1.0 / self.coulomb_width,
            self.torque_limits is not None,
        )
        self._advance_clock()
        return int(code)

    def _publish(self) -> None:
        C = self._C
        self.desired_velocity, self.beta, self.e_r = C[ex.THETA].copy(), C[ex.BETA].copy(), C[ex.ER].copy()
        self.tau_command, self.tau = C[ex.TAUC].copy(), C[ex.TAU].copy()

    def step(self, q: Any, v: Any) -> FloatArray:
        """One sample at the clock s (t = k T_s, or re-timed): τ = RNEA(q, v, β_t + K_r e_r) (+ τ_f(v)) [N m].

        The law is (4)'s own bodies (:func:`~vfc_pin.control.inverse_dynamics.exact_acceleration`,
        :func:`~vfc_pin.control.inverse_dynamics.exact_torque`) on ϑ_t.
        """
        q, v = self._checked(q, v)
        self._sample(q, v)
        self._publish()
        return self.tau.copy()

    def internals(self) -> dict[str, FloatArray]:
        """e_r, β_t, y_d, e_y, the clock s [s] and its rate ṡ of the last step."""
        return self._common_internals()

    def kernel(self) -> Kernel | None:
        """(4)'s bodies on ϑ_t, on this tracker's buffer, for the compiled loop (``Controller.kernel``).

        None when a subclass overrides ``step``, ``reset`` or ``internals``. Its ϑ_t is not the
        recording field's ϑ(q): the recorder computes that (``theta`` −1).
        """
        if overrides_law(self, ComputedTorqueTracker):
            return None
        names, rows = self._tracker_rows(ex.C_ROWS)
        return Kernel.around(self._C, self._sample, self._publish, names, rows, ex.TAUC, ex.TAU, -1)

    def __repr__(self) -> str:
        """Gains and trajectory."""
        return (
            f"ComputedTorqueTracker(K_theta={self.K_theta.diagonal().tolist()}, "
            f"Kr={self.Kr.diagonal().tolist()}, retime={self.retime}, trajectory={self.trajectory!r})"
        )


class PIDTracker(_TimedTracker):
    """The robust VFC's law (11)–(12) on a timed trajectory: τ = M̄(β_t + η̄ + K_r e_r), a PID with M̄.

    With the timed velocity ϑ_t of :mod:`vfc_pin.control.tracking`,
    e_r = ϑ_t − v, and the observer of (12) sampled by explicit Euler:
    η̄_k = (w_k + e_r,k)/ξ, w_{k+1} = w_k + T_s[K_r e_r,k + M̄⁻¹(τ_k − τ_c,k)],
    w(0) = −e_r(0), where τ_c is the command and τ the applied (saturated)
    torque: the same built-in anti-windup as :class:`~vfc_pin.control.RobustVFC`
    (``anti_windup=False`` feeds the command instead). It knows only M̄: no g,
    no C, no friction; the integral action holds gravity. In the PI form
    (13)–(15), τ = M̄(β_t + K_P e_r + K_I ∫e_r), K_P = I/ξ + K_r, K_I = K_r/ξ;
    for a constant J and e_r = J⁻¹(ė_y + K_ϑ e_y) that is the task-space PID
    τ = M̄J⁻¹(ÿ_d + K_d ė_y + K_p e_y + K_i ∫e_y) with K_d = K_ϑ + K_P,
    K_p = K_P K_ϑ + K_I, K_i = K_I K_ϑ (Remark 6).

    Args:
        trajectory: the timed reference y_d(t).
        robot: used for its kinematics y(q), J(q), J̇(q, v) only (not its dynamics).
        field: the contour's joint field, for the recorder only (not used for control).
        Mbar: M̄ [kg m²], constant SPD (scalar, (n,) diagonal or (n, n)).
        K_theta: K_ϑ [1/s], the task-space position gain.
        Kr: K_r [1/s].
        xi: ξ [s] > 0, the observer's time constant.
        sample_time: T_s [s] > 0.
        torque_limits: optional (nv,) saturation [N m].
        anti_windup: feed the applied torque to the observer (default True).
        retime: e₀ [m] > 0 of a clock re-timed from the state, ṡ = 1/(1 + (|e_y|/e₀)²)
            (module docstring); None (default): the fixed clock t = k T_s.

    Raises:
        InputError: a gain not SPD, ξ or T_s not > 0, a trajectory of another
            dimension or a non-square task.
        SingularityError: (in ``step``) J(q) singular.
    """

    def __init__(
        self,
        trajectory: Trajectory,
        robot: Robot,
        field: JointField,
        Mbar: Any,
        K_theta: Any = 3.2,
        Kr: Any = 6.6,
        xi: float = 0.025,
        sample_time: float = 0.0025,
        torque_limits: Any = None,
        anti_windup: bool = True,
        retime: float | None = None,
    ) -> None:
        """Check the trajectory, model and gains."""
        super().__init__(trajectory, robot, field, K_theta, Kr, sample_time, torque_limits, retime)
        self.Mbar = gain_matrix(Mbar, self.nv, "Mbar")
        self.xi = positive_scalar(xi, "xi", "s")
        self.anti_windup = flag(anti_windup, "anti_windup")
        self.w = np.zeros(self.nv)
        self.eta_bar = np.zeros(self.nv)
        K = self._K = np.zeros((7, self.nv, self.nv))
        K[rb.K_MBAR], K[rb.K_KR], K[rb.K_MINV] = self.Mbar, self.Kr, spd_inverse(self.Mbar)
        C = self._C = np.zeros((rb.C_ROWS + _EXTRA, self.nv))  # φ̄ = 0: no model of g or C
        C[rb.LIM] = np.inf if self.torque_limits is None else self.torque_limits
        self._er_row, self._beta_row = rb.ER, rb.BETA

    def reset(self, q: Any, v: Any) -> None:
        """t = 0 and w(0) = −e_r(0), so that η̄(0) = 0 (q [rad], v [rad/s] the first measurement)."""
        q, v = self._checked_reset(q, v)
        self._restart_clock()
        theta = self.timed_field(q, v, 0.0)[0]
        self.clock_rate = 1.0
        self.w = -(theta - v)
        self.eta_bar = np.zeros(self.nv)

    def step(self, q: Any, v: Any) -> FloatArray:
        """One sample at the clock s: τ = M̄(β_t + η̄ + K_r e_r) [N m], then w ← w + T_s ẇ, and s advances.

        The law is the robust VFC's own body, :func:`~vfc_pin.control.robust.observer_law`, on ϑ_t.
        """
        q, v = self._checked(q, v)
        self._C[rb.STATE] = self.w
        self._sample(q, v)
        self._publish()
        return self.tau.copy()

    def _sample(self, q: FloatArray, v: FloatArray) -> int:
        """One sample on the buffer (w in its row STATE) at the clock s: ϑ_t, β_t, the observer's law."""
        C = self._C
        C[rb.THETA], C[rb.BETA] = self.timed_field(q, v, self.clock)
        self._record(C, rb.C_ROWS)
        code = rb.observer_law(
            v,
            C,
            self._K,
            False,
            self.xi,
            self.sample_time,
            False,
            self.torque_limits is not None,
            self.anti_windup,
        )
        self._advance_clock()
        return int(code)

    def _publish(self) -> None:
        C = self._C
        self.desired_velocity, self.beta = C[rb.THETA].copy(), C[rb.BETA].copy()
        self.e_r, self.eta_bar, self.w = C[rb.ER].copy(), C[rb.ETA].copy(), C[rb.STATE].copy()
        self.tau_command, self.tau = C[rb.TAUC].copy(), C[rb.TAU].copy()

    def internals(self) -> dict[str, FloatArray]:
        """e_r, β_t, y_d, e_y, clock, clock_rate, η̄ (of the last step) and w (for the next)."""
        out = self._common_internals()
        out.update(eta_bar=self.eta_bar, w=self.w)
        return out

    def kernel(self) -> Kernel | None:
        """The robust law's body on ϑ_t, on this tracker's buffer, for the compiled loop.

        None when a subclass overrides ``step``, ``reset`` or ``internals``; ``theta`` −1 as for
        :meth:`ComputedTorqueTracker.kernel`.
        """
        if overrides_law(self, PIDTracker):
            return None
        self._C[rb.STATE] = self.w
        names, rows = self._tracker_rows(rb.C_ROWS)
        names, rows = names + ("eta_bar", "w"), rows + (rb.ETA, rb.STATE)
        return Kernel.around(self._C, self._sample, self._publish, names, rows, rb.TAUC, rb.TAU, -1)

    def __repr__(self) -> str:
        """Gains and trajectory."""
        return (
            f"PIDTracker(Mbar={np.round(self.Mbar, 6).tolist()}, K_theta={self.K_theta.diagonal().tolist()}, "
            f"Kr={self.Kr.diagonal().tolist()}, xi={self.xi:g}, retime={self.retime}, "
            f"trajectory={self.trajectory!r}"
            ")"
        )
