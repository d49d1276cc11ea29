"""Passive velocity field control (Li and Horowitz, IEEE Trans. Robot. Automat. 15(4), 1999)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from .._checks import FloatArray, positive_scalar, same_dims
from .._compiled import inverse, law, matvec
from .._linalg import symmetric_from_upper
from ..exceptions import InputError
from ..fields.base import JointField
from ..robot import COULOMB_WIDTH
from ._friction import FRICTION_CODES, compensation, friction_option
from .base import Controller, Kernel, overrides_law
from .saturation import clip_into

#: rows of the passive law's buffer (nv wide): torques, field, e_r, the flywheel's scalars in column 0
TAUC, TAU, THETA, BETA, ER, FLY, ENERGY, SHORT, LIM, TBAR, TBAR_F = range(11)
ROWS = 11


@law
def flywheel(
    theta: FloatArray, beta: FloatArray, M: FloatArray, Cm: FloatArray, E: float, mf: float
) -> tuple[float, float, bool]:
    """(V_f [rad/s], dV_f/dt [rad/s²], short) of :meth:`PassiveVFC.flywheel_velocity`.

    V_f = √(2(Ē − ½ϑᵀMϑ)/m_f), dV_f/dt = −(ϑᵀMβ + ϑᵀCϑ)/(m_f V_f); both 0 and
    ``short`` where ½ϑᵀMϑ >= Ē.
    """
    n = theta.shape[0]
    tMt = 0.0
    dEV = 0.0
    for i in range(n):
        for j in range(n):
            tMt += theta[i] * M[i, j] * theta[j]
            dEV += theta[i] * (M[i, j] * beta[j] + Cm[i, j] * theta[j])
    rest = E - 0.5 * tMt
    if rest <= 0.0:
        return 0.0, 0.0, True
    Vf = np.sqrt(2.0 * rest / mf)
    return Vf, -dEV / (mf * Vf), False


@law
def passive_law(
    v: FloatArray,
    B: FloatArray,
    M: FloatArray,
    Cm: FloatArray,
    g: FloatArray,
    E: float,
    mf: float,
    gamma: float,
    Ts: float,
    friction: int,
    Fv: FloatArray,
    Fc: FloatArray,
    ivs: float,
    has_limits: bool,
) -> int:
    """One sample of :class:`PassiveVFC` on the buffer B (rows :data:`TAUC` …), ϑ, β in B[THETA], B[BETA].

    With p̄ = (Mϑ, m_f V_f), w̄ = (Mβ + Cϑ, m_f V̇_f), P̄ = (Mq̇, m_f q̇_f),
    q̄̇ = (q̇, q̇_f): τ̄ = (w̄ p̄ᵀ − p̄ w̄ᵀ + γ(p̄ P̄ᵀ − P̄ p̄ᵀ)) q̄̇ / (2Ē), V_f =
    √(2(Ē − ½ϑᵀMϑ)/m_f), V̇_f = −(ϑᵀMβ + ϑᵀCϑ)/(m_f V_f) (0 and ``short``
    where ½ϑᵀMϑ >= Ē); τ = τ̄_{1..n} + g (+ the friction of code ``friction``
    at the acceleration M⁻¹τ̄ for Coulomb); q̇_f ← q̇_f + T_s τ̄_{n+1}/m_f into
    B[FLY, 0], the augmented energy ½(q̇ᵀMq̇ + m_f q̇_f²) into B[ENERGY, 0].
    τ̄ into B[TBAR] and B[TBAR_F, 0]. M (n, n) full, C (n, n) Christoffel, g (n,).
    Returns 2 if τ is not finite.
    """
    n = v.shape[0]
    theta, beta = B[THETA], B[BETA]
    wf = B[FLY, 0]
    Mt, Mb, Ct, Mv = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    matvec(M, theta, Mt)
    matvec(M, beta, Mb)
    matvec(Cm, theta, Ct)
    matvec(M, v, Mv)
    vMv = 0.0
    for i in range(n):
        vMv += v[i] * Mv[i]
    Vf, dVf, short = flywheel(theta, beta, M, Cm, E, mf)
    p, w, P, qd = np.empty(n + 1), np.empty(n + 1), np.empty(n + 1), np.empty(n + 1)
    for i in range(n):
        p[i], w[i], P[i], qd[i] = Mt[i], Mb[i] + Ct[i], Mv[i], v[i]
    p[n], w[n], P[n], qd[n] = mf * Vf, mf * dVf, mf * wf, wf
    pq = 0.0
    wq = 0.0
    Pq = 0.0
    for i in range(n + 1):
        pq += p[i] * qd[i]
        wq += w[i] * qd[i]
        Pq += P[i] * qd[i]
    tb = np.empty(n + 1)
    for i in range(n + 1):
        tb[i] = (w[i] * pq - p[i] * wq + gamma * (p[i] * Pq - P[i] * pq)) / (2.0 * E)
    tau = B[TAUC]
    for i in range(n):
        tau[i] = tb[i] + g[i]
        B[ER, i] = theta[i] - v[i]
    if friction != 0:  # at rest, a joint moves as M⁻¹τ̄ (gravity held): the friction it will meet
        a = tb[:n].copy()
        if friction == 1:
            Minv = np.empty((n, n))
            inverse(M, Minv)
            matvec(Minv, tb[:n], a)
        f = compensation(friction, v, a, Fv, Fc, ivs)
        for i in range(n):
            tau[i] += f[i]
    for i in range(n):
        B[TBAR, i] = tb[i]
    B[TBAR_F, 0] = tb[n]
    B[ENERGY, 0] = 0.5 * (vMv + mf * wf * wf)
    B[FLY, 0] = wf + Ts * tb[n] / mf
    B[SHORT, 0] = 1.0 if short else 0.0
    if not clip_into(tau, B[LIM], has_limits, B[TAU]):
        return 2
    return 0


if TYPE_CHECKING:
    from ..robot import Robot


class PassiveVFC(Controller):
    """Passive VFC: τ̄ = G(q̄, q̄̇) q̄̇ + γ R(q̄, q̄̇) q̄̇ on the arm augmented with a fictitious flywheel.

    The arm's state is augmented with a flywheel of inertia m_f that lives in
    the controller: q̄̇ = (q̇, q̇_f), M̄ = diag(M(q), m_f), C̄ = diag(C(q, q̇), 0).
    The field is augmented to V̄ = (ϑ(q), V_f(q)) with V_f chosen so that its
    kinetic energy is a constant Ē, V_f = √(2(Ē − ½ϑᵀMϑ)/m_f). With the
    desired momentum p̄ = M̄V̄, its rate w̄ = M̄ dV̄/dt + C̄V̄ along the motion
    (dϑ/dt = β = Dϑ q̇, dV_f/dt = −(ϑᵀMβ + ½ϑᵀṀϑ)/(m_f V_f), Ṁ = C + Cᵀ) and
    the actual momentum P̄ = M̄q̄̇, the law is

        τ̄ = (w̄ p̄ᵀ − p̄ w̄ᵀ) q̄̇ / (2Ē) + γ (p̄ P̄ᵀ − P̄ p̄ᵀ) q̄̇ / (2Ē),

    two skew-symmetric matrices times q̄̇, so τ̄ᵀq̄̇ = 0: the closed loop is
    passive (it neither injects nor removes energy), and the augmented
    kinetic energy ½q̄̇ᵀM̄q̄̇ stays at its initial value. On q̄̇ = V̄ the first term
    is w̄, the torque that keeps the motion on the field; the second turns q̄̇
    toward V̄ at the rate γ. The arm receives the first n components plus the
    gravity torque g(q) (and, with ``friction``, the model's friction); the
    last drives the flywheel, m_f q̈_f = τ̄_{n+1}, integrated by explicit Euler
    at T_s. :meth:`reset` starts the flywheel so that the augmented energy is
    Ē. Saturated joint torques break the passivity; so do the sampling and
    velocity estimates (the energy then drifts, see ``internals()["energy"]``).

    Args:
        field: the joint-space field ϑ.
        robot: the model (M, C, g; exact if it is the plant).
        energy: Ē [J] > max ½ϑᵀMϑ over the motion (default: 1 J).
        flywheel_inertia: m_f [kg m²] > 0.
        gamma: γ [1/s] > 0, the rate of convergence to the field.
        sample_time: T_s [s] > 0 (the flywheel's integration step).
        torque_limits: optional (nv,) saturation [N m].
        friction: also cancel the robot's friction: True (= "coulomb", the stick-slip plant's:
            F_v v + F_c sign(v), at rest F_c in the direction of M⁻¹τ̄) or "smooth"
            (F_v v + F_c tanh(v / v_s)).
        coulomb_width: v_s [rad/s] of the smooth Coulomb model.

    Where the field's own kinetic energy ½ϑᵀMϑ reaches Ē (far from the
    curve, near a singularity) there is no share left for the flywheel: the
    law then takes V_f = 0 (still skew, so still passive, but no longer on
    an energy level of V̄) and ``internals()["energy_short"]`` is 1.

    Raises:
        InputError: a non-positive parameter; (in ``reset``) the arm's initial
            kinetic energy not below Ē.
    """

    def __init__(
        self,
        field: JointField,
        robot: Robot,
        energy: float = 1.0,
        flywheel_inertia: float = 1.0,
        gamma: float = 6.6,
        sample_time: float = 0.0025,
        torque_limits: Any = None,
        friction: bool | str = False,
        coulomb_width: float = COULOMB_WIDTH,
    ) -> None:
        """Check the model and the constants."""
        if sample_time is None:
            raise InputError("sample_time must be given [s] (the flywheel's step), got None", "sample_time")
        super().__init__(field, sample_time, torque_limits)
        same_dims("robot", "has", (robot.nq, robot.nv), (self.nq, self.nv), "the field")
        self.robot = robot
        self.energy = positive_scalar(energy, "energy", "J")
        self.m_f = positive_scalar(flywheel_inertia, "flywheel_inertia", "kg m^2")
        self.gamma = positive_scalar(gamma, "gamma", "1/s")
        self.friction_model = friction_option(friction)
        self.friction = self.friction_model is not None
        self.coulomb_width = positive_scalar(coulomb_width, "coulomb_width", "rad/s")
        self.flywheel_speed = 0.0
        self.augmented_energy = 0.0
        self.tau_bar = np.zeros(self.nv + 1)
        self.energy_short = False
        self._B = np.zeros((ROWS, self.nv))
        if self.torque_limits is not None:
            self._B[LIM] = self.torque_limits

    def reset(self, q: Any, v: Any) -> None:
        """q̇_f(0) = √(2(Ē − ½vᵀM(q)v)/m_f): the augmented energy starts at Ē (q [rad], v [rad/s])."""
        q, v = self._checked_reset(q, v)
        ke = 0.5 * float(v @ self.robot.mass_matrix(q) @ v)
        if ke >= self.energy:
            raise InputError(
                f"energy Ē = {self.energy:g} J must exceed the arm's initial kinetic energy {ke:.4g} J",
                "energy",
            )
        self.flywheel_speed = math.sqrt(2.0 * (self.energy - ke) / self.m_f)
        self.augmented_energy = self.energy

    def flywheel_velocity(
        self, theta: FloatArray, beta: FloatArray, M: FloatArray, C: FloatArray
    ) -> tuple[float, float, bool]:
        """(V_f [rad/s], dV_f/dt [rad/s²], short): the flywheel's share of the augmented field.

        V_f = √(2(Ē − ½ϑᵀMϑ)/m_f) and, along the motion, dV_f/dt = −(d/dt ½ϑᵀMϑ)/(m_f V_f)
        with d/dt ½ϑᵀMϑ = ϑᵀMβ + ½ϑᵀṀϑ = ϑᵀMβ + ϑᵀCϑ (Ṁ = C + Cᵀ, Christoffel C); ``short``
        (and V_f = dV_f/dt = 0) where ½ϑᵀMϑ >= Ē. Arguments: ϑ, β = Dϑ·q̇, M(q), C(q, q̇).
        """
        return flywheel(theta, beta, M, C, self.energy, self.m_f)  # type: ignore[no-any-return]

    def _sample(self, q: FloatArray, v: FloatArray) -> int:
        """One sample on the buffer: the field, M, C and g from Pinocchio, then :func:`passive_law`."""
        theta, beta = self._field_now(q, v)
        r = self.robot
        B = self._B
        B[THETA], B[BETA] = theta, beta
        M = symmetric_from_upper(pin.crba(r.model, r.data, q))
        Cm = pin.computeCoriolisMatrix(r.model, r.data, q, v)
        g = pin.computeGeneralizedGravity(r.model, r.data, q)
        return passive_law(  # type: ignore[no-any-return]
            v,
            B,
            M,
            Cm,
            g,
            self.energy,
            self.m_f,
            self.gamma,
            self.sample_time,
            FRICTION_CODES[self.friction_model],
            r.viscous_friction,
            r.coulomb_friction,
            1.0 / self.coulomb_width,
            self.torque_limits is not None,
        )

    def _publish(self) -> None:
        """The buffer's signals as the controller's attributes (new arrays)."""
        B = self._B
        self.desired_velocity, self.beta, self.e_r = B[THETA].copy(), B[BETA].copy(), B[ER].copy()
        self.tau_command, self.tau = B[TAUC].copy(), B[TAU].copy()
        self.flywheel_speed, self.augmented_energy = float(B[FLY, 0]), float(B[ENERGY, 0])
        self.energy_short = bool(B[SHORT, 0])
        self.tau_bar = np.append(B[TBAR], B[TBAR_F, 0])

    def step(self, q: Any, v: Any) -> FloatArray:
        """One sample of :func:`passive_law`: τ = τ̄_{1..n} + g(q) (+ τ_f(v)) [N m], the flywheel stepped."""
        q, v = self._checked(q, v)
        self._B[FLY, 0] = self.flywheel_speed
        self._sample(q, v)
        self._publish()
        return self.tau.copy()

    def kernel(self) -> Kernel | None:
        """:func:`passive_law` on this controller's buffer, for the compiled loop (``Controller.kernel``).

        None when a subclass overrides the law (``step``, ``reset`` or ``internals``).
        """
        if overrides_law(self, PassiveVFC):
            return None
        self._B[FLY, 0] = self.flywheel_speed
        names = ("e_r", "beta", "flywheel_speed", "energy", "energy_short")
        rows = (ER, BETA, (FLY, 1), (ENERGY, 1), (SHORT, 1))
        return Kernel.around(self._B, self._sample, self._publish, names, rows, TAUC, TAU, THETA)

    def internals(self) -> dict[str, FloatArray]:
        """e_r, β, the flywheel's speed q̇_f [rad/s] (next step), the augmented energy [J] and energy_short."""
        return {
            "e_r": self.e_r,
            "beta": self.beta,
            "flywheel_speed": np.array([self.flywheel_speed]),
            "energy": np.array([self.augmented_energy]),
            "energy_short": np.array([float(self.energy_short)]),
        }

    def __repr__(self) -> str:
        """Constants and field."""
        return (
            f"PassiveVFC(energy={self.energy:g}, flywheel_inertia={self.m_f:g}, gamma={self.gamma:g}, "
            f"field={self.field!r})"
        )
