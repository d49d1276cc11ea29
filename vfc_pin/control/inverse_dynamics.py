"""The exact inverse-dynamics VFC (4)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from .._checks import FloatArray, gain_matrix, positive_scalar, same_dims
from .._checks import robot as check_robot
from .._compiled import law, matvec
from ..fields.base import JointField
from ..robot import COULOMB_WIDTH
from ._friction import FRICTION_CODES, compensation, friction_option
from .base import Controller, Kernel, overrides_law
from .saturation import clip_into

if TYPE_CHECKING:
    from ..robot import Robot


#: rows of the exact law's signal buffer ``C`` (each (nv,))
TAUC, TAU, THETA, ER, BETA, ACC, FV, FC, LIM = range(9)
C_ROWS = 9


@law
def exact_acceleration(v: FloatArray, C: FloatArray, Kr: FloatArray) -> None:
    """The first half of (4): e_r = ϑ − v, a = β + K_r e_r (rows ER and ACC, from THETA and BETA)."""
    n = v.shape[0]
    e = np.empty(n)
    for i in range(n):
        e[i] = C[THETA, i] - v[i]
        C[ER, i] = e[i]
    kre = np.empty(n)
    matvec(Kr, e, kre)
    for i in range(n):
        C[ACC, i] = C[BETA, i] + kre[i]


@law
def exact_torque(
    r: FloatArray, v: FloatArray, C: FloatArray, model: int, ivs: float, has_limits: bool
) -> int:
    """The second half of (4): τ_c = RNEA(q, v, a) + the model's friction, τ = sat(τ_c); 2 if not finite.

    ``r`` is RNEA(q, v, a) on the controller's model; ``model`` the friction
    it cancels (:data:`~vfc_pin.control._friction.FRICTION_CODES`), with the
    coefficients in rows FV and FC and 1/v_s = ``ivs``.
    """
    comp = compensation(model, v, C[ACC], C[FV], C[FC], ivs)
    for i in range(v.shape[0]):
        C[TAUC, i] = r[i] + comp[i]
    return 0 if clip_into(C[TAUC], C[LIM], has_limits, C[TAU]) else 2


class InverseDynamicsVFC(Controller):
    """Implements (4): τ = φ(q, e_r) + M(q)[β(q, e_r) + K_r e_r], the exact VFC.

    φ = g(q) + C(q, v) v (since ϑ(q) − e_r = v), β = Dϑ(q)·v, so the whole law
    is one call of Pinocchio's RNEA: τ = RNEA(q, v, β + K_r e_r). On an exact
    plant it gives ė_r = −K_r e_r (5): exponential convergence at rate K_r.
    The paper's model (1) has no friction; on a plant with friction the law
    is exact only if it also cancels it, with the simulator's model:
    ``friction=True`` (or "coulomb") adds :func:`~vfc_pin.control._friction.coulomb_compensation`,
    F_v v + F_c sign(v), and at rest F_c sign(β + K_r e_r), exact on the
    stick-slip plant of ``simulate(friction=True)`` (a compensation with
    tanh(v / v_s) gives nothing at rest, and there the arm stays stuck);
    ``friction="smooth"`` adds F_v v + F_c tanh(v / v_s), exact on
    ``simulate(friction="smooth")``.

    Args:
        field: the joint-space field ϑ.
        robot: the model used (exact if it is the plant).
        Kr: K_r [1/s], scalar, (nv,) or (nv, nv) positive definite.
        sample_time: T_s [s] (informational; the law is static).
        torque_limits: optional (nv,) saturation [N m].
        friction: also cancel the robot's friction: False, True (= "coulomb") or "smooth".
        coulomb_width: v_s [rad/s] of the smooth Coulomb model.
    """

    def __init__(
        self,
        field: JointField,
        robot: Robot,
        Kr: Any = 6.6,
        sample_time: float | None = None,
        torque_limits: Any = None,
        friction: bool | str = False,
        coulomb_width: float = COULOMB_WIDTH,
    ) -> None:
        """Check the robot against the field and the gain."""
        super().__init__(field, sample_time, torque_limits)
        check_robot(robot)
        same_dims("robot", "has", (robot.nq, robot.nv), (self.nq, self.nv), "the field")
        self.robot = robot
        self.Kr = gain_matrix(Kr, self.nv, "Kr")
        #: None, "coulomb" or "smooth": the friction model the law cancels
        self.friction_model = friction_option(friction)
        self.friction = self.friction_model is not None
        self.coulomb_width = positive_scalar(coulomb_width, "coulomb_width", "rad/s")
        C = self._C = np.zeros((C_ROWS, self.nv))
        C[FV], C[FC] = robot.viscous_friction, robot.coulomb_friction
        C[LIM] = np.inf if self.torque_limits is None else self.torque_limits

    def reset(self, q: Any, v: Any) -> None:
        """The law is static: only checks the first measurement (q [rad], v [rad/s])."""
        self._checked_reset(q, v)

    def _sample(self, q: FloatArray, v: FloatArray) -> int:
        """(4) on the buffer: the field, :func:`exact_acceleration`, RNEA, :func:`exact_torque`."""
        C, r = self._C, self.robot
        C[THETA], C[BETA] = self._field_now(q, v)
        exact_acceleration(v, C, self.Kr)
        tau = pin.rnea(r.model, r.data, q, v, C[ACC])
        return exact_torque(  # type: ignore[no-any-return]
            tau,
            v,
            C,
            FRICTION_CODES[self.friction_model],
            1.0 / self.coulomb_width,
            self.torque_limits is not None,
        )

    def _publish(self) -> None:
        C = self._C
        self.desired_velocity, self.beta, self.e_r = C[THETA].copy(), C[BETA].copy(), C[ER].copy()
        self.tau_command, self.tau = C[TAUC].copy(), C[TAU].copy()

    def step(self, q: Any, v: Any) -> FloatArray:
        """(4) for one sample: τ = RNEA(q, v, β + K_r e_r) (+ the friction with ``friction``) [N m].

        The arithmetic is :func:`exact_acceleration` and :func:`exact_torque`
        (compiled), around Pinocchio's RNEA.
        """
        q, v = self._checked(q, v)
        self._sample(q, v)
        self._publish()
        return self.tau.copy()

    def kernel(self) -> Kernel | None:
        """(4)'s bodies on this controller's buffer, for the compiled loop (``Controller.kernel``).

        None when a subclass overrides ``step``, ``reset`` or ``internals``.
        """
        if overrides_law(self, InverseDynamicsVFC):
            return None
        return Kernel.around(
            self._C, self._sample, self._publish, ("e_r", "beta"), (ER, BETA), TAUC, TAU, THETA
        )

    def __repr__(self) -> str:
        """Gains and field."""
        return f"InverseDynamicsVFC(Kr={self.Kr.diagonal().tolist()}, field={self.field!r})"
