"""The plant: the arm's rigid-body dynamics with friction, integrated sample by sample.

Between samples the controller's torque is held (zero-order hold) and the
plant, a :class:`~vfc_pin.Robot`, is integrated with Pinocchio's forward
dynamics (ABA) by classical RK4.

Two friction models (see :class:`Plant`):

- ``"coulomb"`` (``friction=True``): τ_f = F_v q̇ + F_c sign(q̇) with stick and
  slip, integrated event by event: RK4 between events, a stuck joint locked,
  the instants where a joint stops found by root finding, and the stick/slip
  decision at zero speed solved exactly;
- ``"smooth"``: τ_f = F_v q̇ + F_c tanh(q̇ / v_s), with RK4 steps chosen from
  the local stiffness of the tanh (or fixed by ``substeps``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from .._checks import FloatArray
from .._linalg import symmetric_from_upper
from ..robot import Robot, smooth_friction
from .stick_slip import _STIFF_STEP, Advance, coulomb_advancer, etd_weights

#: longest RK4 step [s] outside the friction's stiff band
_MAX_STEP = 2.5e-3
#: margin on M(q)⁻¹ taken at the start of a sample, for q's motion within it
_Q_DRIFT = 1.05
#: a stuck joint's armature in the locked copy, relative to the largest M_ii, where inf is not exact
_LOCK = 1e12

#: the friction models of :class:`Plant` (``friction=True`` is ``"coulomb"``)
FRICTION_MODELS = ("coulomb", "smooth")


def friction_model(friction: Any) -> str | None:
    """The friction model that a ``simulate(friction=...)`` value names: None, "coulomb" or "smooth"."""
    if friction is None or (isinstance(friction, (bool, np.bool_)) and not friction):
        return None
    if isinstance(friction, (bool, np.bool_)):
        return "coulomb"
    if isinstance(friction, str) and friction in FRICTION_MODELS:
        return friction
    return "invalid"


class Plant:
    """The arm's dynamics M q̈ + C q̇ + g = τ − τ_f under a held τ, integrated over one sample.

    **Coulomb friction with stick and slip** (``"coulomb"``, what
    ``friction=True`` means): τ_f,i = F_v,i q̇_i + F_c,i sign(q̇_i) while joint
    i slides; at rest it sticks while the torque needed to hold it stays
    within ±F_c,i. Integrated event by event (the classical treatment of
    joint friction as a hybrid system: Otter, Elmqvist & Mattsson, "Hybrid
    modeling in Modelica based on the synchronous data flow principle",
    CACSD 1999; Pfeiffer & Glocker, *Multibody Dynamics with Unilateral
    Contacts*, 1996):

    - between events every joint is in a fixed mode: sliding with
      τ_f,i = F_v,i q̇_i ± F_c,i, or stuck (q̇_i = q̈_i = 0). The dynamics in a
      mode are smooth, and RK4 integrates them (4th order). A stuck joint is
      a locked joint: in the plant's own copy of the model it gets an
      infinite armature, so Pinocchio's ABA returns the others' locked-joint
      dynamics (to rounding) and exactly q̈_i = 0 for it: it does not creep
      (see ``_infinite_lock_is_exact``);
    - a sliding joint whose speed would change sign within a step has
      stopped: the instant is found by regula falsi (Illinois) on the RK4
      step length, to a speed of 1e-13 × its speed at the step's start, and
      the state is taken there with that speed set to exactly 0;
    - at each step's start, for the joints at exactly zero speed Z, the mode
      is decided at the acceleration level: q̈ = argmin ½‖q̈ − q̈_free‖²_M +
      Σ_{i∈Z} F_c,i |q̈_i|, a small strictly convex problem whose dual is the
      box QP of :func:`box_qp` for the friction torques (A = (M⁻¹)_ZZ). A
      joint with q̈_i = 0 sticks, the others start to slide with sign(q̈_i).
      The guess "all of Z stick" is tried first: it costs one ABA and one
      RNEA, and holds whenever each holding torque is within ±F_c.

    Why this and not a velocity-level time-stepping scheme (MuJoCo's
    ``frictionloss``, Moreau/Stewart–Trinkle, Drake's TAMSI/SAP): those take
    one friction impulse per step and are first order, and the paper's
    2.5 ms sample is long. Measured on the paper's arm under the torques of
    its first 3 s (from rest; joints stick and break away): such a step
    (RK4 for the rest, the impulse from the same box QP) ends 0.14 rad from
    this plant, and still 0.047 rad with 16 steps per sample, while this
    plant agrees with the smooth model's limit (solve_ivp, v_s → 0) to
    7e-5 rad at v_s = 1e-5 rad/s, the gap shrinking in proportion to v_s
    (tests/simulate/test_friction.py). Event by event, the cost is that of
    the frictionless arm (its RK4 steps) plus a few steps per stop, for any
    joint inertia and with no smoothing width; nv <= 7 keeps the mode
    problem tiny.

    Accuracy and what it gets wrong: 4th order between events (one vs eight
    steps per sample: 6e-12 rad on the paper's arm over 1 s, 2e-9 rad on a
    UR5 over 0.5 s, every joint sticking and sliding); a
    stop is located to 1e-13 relative speed (the speed then set to zero is
    the only jump). A stuck joint breaking away *within* a step (its holding
    torque drifting past F_c as the other joints move) is noticed at the
    next step's start, at most h = T_s / n later; since the net torque on it
    starts from zero there, that costs O(h²) in its speed. Breaking away
    because the controller's torque changed, at a sample, is exact. A
    sliding joint whose speed changes sign and back within one step is not
    seen. A joint that starts to slide and reverses within the same step,
    or more than 16 + 4 nv events within one sample, fall back to setting
    the speed to zero at the step's end (first order; ``events`` counts
    every event). Static and sliding friction are equal (no Stribeck effect).

    Stiff viscous friction: F_v / (joint inertia) can be large on a light
    joint (a UR10's last wrist: ≈ 1000 1/s; plain RK4 would need h <= 0.5 ms).
    Where plain RK4 would need more steps for it, the steps are ETDRK4 (see
    :func:`etd_weights`) on the linear part q̇ = v, v̇ = −D0 v, with D0 the
    middle of each F_v,i (M⁻¹)_ii's range over sampled configurations: exact
    for a slider under a constant force, 4th order (classical) otherwise,
    and the step count follows only what stays stiff (the coupling, and how
    far (M⁻¹)_ii moves). On a UR10 (F_v up to 2, F_c up to 5) at 500 Hz, one
    such step per sample is 1.5e-6 rad from sixteen.

    **Smooth Coulomb** (``"smooth"``): τ_f = F_v q̇ + F_c tanh(q̇ / v_s), as
    :func:`~vfc_pin.robot.smooth_friction`. Step-size control: the friction
    Jacobian D(q̇) = diag(F_v + (F_c / v_s) sech²(q̇ / v_s)) makes q̈ stiff near
    q̇_i = 0, with rates the eigenvalues of D^½ M⁻¹ D^½, at most its trace
    λ = Σ d_i (M⁻¹)_ii. Each sample gets n = max(n_min, ⌈T_s λ / 0.5⌉) RK4
    steps (h λ <= 0.5 keeps RK4's damping of the fast mode within 5e-4 of
    exp(−h λ)), with d taken at the smallest speed each joint can reach
    within the sample, |q̇_i| − 2 T_s |q̈_i|, and M⁻¹ at the sample's start
    (× 1.05). Where every joint is far from q̇ = 0 — beyond the speed at which
    even the global bound m_i = 1.2 max_q (M⁻¹)_ii (sampled) gives n_min —
    M⁻¹ is not needed and n = n_min: one step per 2.5 ms. The cost grows as
    F_c / (v_s · inertia): thousands of steps per second on a light joint.

    Args:
        robot: the simulated arm (its ``viscous_friction`` and ``coulomb_friction``).
        friction: False/None (none), True or "coulomb", or "smooth".
        coulomb_width: v_s [rad/s] of the smooth model.
    """

    def __init__(self, robot: Robot, friction: Any, coulomb_width: float) -> None:
        self.model, self.data = robot.model, robot.data
        nv = robot.nv
        self.nv = nv
        self.friction = friction_model(friction)
        on = self.friction is not None
        self.Fv = robot.viscous_friction.copy() if on else np.zeros(nv)
        self.Fc = robot.coulomb_friction.copy() if on else np.zeros(nv)
        self.vs = coulomb_width
        self.ivs = 1.0 / coulomb_width
        self.smooth = self.friction == "smooth"
        self.has_friction = bool(on and (np.any(self.Fv) or np.any(self.Fc)))
        self.has_viscous = bool(on and np.any(self.Fv))
        self.has_coulomb = bool(on and np.any(self.Fc))
        self.vector_space = robot.nq == robot.nv
        self.events = 0
        self._acceleration: Callable[..., Any] | None = None  # the last coulomb advancer's mode q̈
        # Worst cases over sampled configurations (only what the friction needs).
        self.minv_diag, self.d0 = np.zeros(nv), np.zeros(nv)
        self.lam_viscous_max = self.lam_rest_max = 0.0
        if self.has_friction:
            self._sample_inertia(robot)
        self.lam_viscous = float(self.Fv @ self.minv_diag)  # [1/s], trace bound
        self.coulomb_rate = self.Fc * self.ivs * self.minv_diag  # m_i F_c,i / v_s [1/s]
        self.armature = np.array(robot.model.armature, dtype=float)
        self.exact_lock = self.has_coulomb and not self.smooth and self._infinite_lock_is_exact(robot)
        self.lock_armature = math.inf
        if self.has_coulomb and not self.exact_lock:  # the finite lock: 10¹² × the largest M_ii
            rng = np.random.default_rng(0)
            m_max = max(
                float(np.max(np.diag(robot.mass_matrix(robot.random_configuration(rng))))) for _ in range(8)
            )
            self.lock_armature = _LOCK * m_max

    def _sample_inertia(self, robot: Robot) -> None:
        """Worst cases of M(q)⁻¹ over 64 seeded configurations within the limits (× 1.2 margin).

        ``minv_diag``: the largest diagonal of M⁻¹; ``lam_viscous_max``: the
        largest eigenvalue of S = F_v^½ M⁻¹ F_v^½ (the viscous rates); ``d0``:
        the middle of each diagonal rate F_v,i (M⁻¹)_ii's range, the constant
        rates that the exponential step takes exactly; ``lam_rest_max``: the
        spectral radius of S − diag(d0), the stiffness that remains for RK4
        then (the coupling, and how far each (M⁻¹)_ii moves).
        """
        rng = np.random.default_rng(0)
        Minv = np.array(
            [pin.computeMinverse(robot.model, robot.data, robot.random_configuration(rng)) for _ in range(64)]
        )
        Minv = symmetric_from_upper(Minv)
        sq = np.sqrt(self.Fv)
        S = sq[:, None] * Minv * sq[None, :]
        diag = np.diagonal(S, axis1=1, axis2=2)
        self.d0 = 0.5 * (diag.min(axis=0) + diag.max(axis=0))
        self.minv_diag = 1.2 * np.diagonal(Minv, axis1=1, axis2=2).max(axis=0)
        self.lam_viscous_max = 1.2 * float(np.linalg.eigvalsh(S)[:, -1].max())
        self.lam_rest_max = 1.2 * float(np.abs(np.linalg.eigvalsh(S - self.d0 * np.eye(self.nv))).max())

    def _infinite_lock_is_exact(self, robot: Robot) -> bool:
        """Whether ABA with an infinite armature on a joint gives exactly q̈_i = 0 there, finite elsewhere.

        In Pinocchio's ABA the joint's D = SᵀU + armature is inverted: with an
        infinite armature D⁻¹ = 0, so the joint transmits its child's whole
        inertia (locked) and q̈_i = D⁻¹(…) = 0 exactly. Checked once per plant
        (on every joint), since it relies on that arithmetic; if not, the lock
        is a finite armature (10¹² × the largest M_ii sampled) and q̈_i is set to 0.
        """
        model = pin.Model(robot.model)
        data = model.createData()
        q = robot.random_configuration(np.random.default_rng(1))
        ones = np.ones(robot.nv)
        for i in range(robot.nv):
            stuck = np.zeros(robot.nv)
            stuck[i] = math.inf
            model.armature = self.armature + stuck
            a = np.array(pin.aba(model, data, q, ones, ones))
            if a[i] != 0.0 or not np.isfinite(a).all():
                return False
        return True

    def locked_copy(self) -> tuple[pin.Model, pin.Data]:
        """A copy of the model (and its data) whose armature an advancer changes to lock stuck joints."""
        model = pin.Model(self.model)
        return model, model.createData()

    # ------------------------------------------------------------------ the step rule
    def plan(self, sample_time: float, substeps: int | None) -> None:
        """Fix the step rule for samples of ``sample_time`` [s]: ``substeps`` or adaptive (None).

        Sets ``needed``: the fewest RK4 steps per sample that keep h · λ <= 0.5
        for the plant's stiffest friction rate λ (for the smooth model, at zero
        speed); a fixed ``substeps`` below it draws a warning from ``simulate``.
        """
        Ts = sample_time
        self.Ts = Ts
        n_base = max(1, math.ceil(Ts / _MAX_STEP - 1e-9))
        if self.smooth:
            self.exponential = False
            self.n_min = max(n_base, math.ceil(Ts * self.lam_viscous / _STIFF_STEP - 1e-9))
            lam0 = self.lam_viscous_max + float(np.sum(self.coulomb_rate))
            self.needed = max(n_base, math.ceil(Ts * lam0 / _STIFF_STEP - 1e-9))
        else:
            plain = max(n_base, math.ceil(Ts * self.lam_viscous / _STIFF_STEP - 1e-9))
            etd = max(n_base, math.ceil(Ts * self.lam_rest_max / _STIFF_STEP - 1e-9))
            self.exponential = etd < plain
            self.n_min = min(plain, etd)
            lam = self.lam_rest_max if self.exponential else self.lam_viscous_max
            self.needed = max(n_base, math.ceil(Ts * lam / _STIFF_STEP - 1e-9))
        self.n_fixed = self.n_min if substeps is None else int(substeps)
        #: the ETDRK4 weights of the regular step T_s / n_fixed (None: plain RK4)
        self.etd = etd_weights(self.d0, Ts / self.n_fixed) if self.exponential else None
        self.adaptive = substeps is None and self.smooth and self.has_coulomb
        self.reach_gain = 2.0 * Ts
        self.Ts_stiff = Ts / _STIFF_STEP
        # Smooth model: every joint at least this far from zero speed [rad/s] keeps n_min steps:
        # Σ m_i F_c,i / v_s · sech²(u / v_s) <= budget.
        budget = self.n_min * _STIFF_STEP / Ts - self.lam_viscous
        total = float(np.sum(self.coulomb_rate))
        if self.adaptive and budget >= total:
            self.adaptive = False
        if not self.adaptive:
            self.u_flat = 0.0
        elif budget > 0.0:
            self.u_flat = self.vs * math.acosh(math.sqrt(total / budget))
        else:
            self.u_flat = math.inf

    def steps(self, q: FloatArray, v: FloatArray, a: FloatArray) -> int:
        """Smooth model: RK4 steps for the next sample from (q, v) and the acceleration a at its start."""
        if not self.adaptive:
            return self.n_fixed
        reach = self.reach_gain * np.abs(a)  # how far q̇ can move within the sample, with margin 2
        u = np.abs(v) - reach
        if float(u.min()) >= self.u_flat:  # every joint on the flat part of tanh
            return self.n_min
        t = np.tanh(np.maximum(u, 0.0) * self.ivs)
        d = self.Fv + self.Fc * self.ivs * (1.0 - t * t)  # worst ∂τ_f/∂q̇ within the sample
        minv = np.diag(pin.computeMinverse(self.model, self.data, q))
        lam = _Q_DRIFT * float(d @ minv)  # trace of D^½ M⁻¹ D^½ >= its largest eigenvalue
        return max(self.n_min, math.ceil(lam * self.Ts_stiff - 1e-9))

    def acceleration(self, q: FloatArray, v: FloatArray, tau: FloatArray) -> FloatArray:
        """The plant's q̈ [rad/s²] at (q [rad], v [rad/s]) under τ [N m], friction included (after ``plan``).

        With stick-slip friction it is the acceleration of the mode the plant
        takes there (a stuck joint's is 0, a joint at rest that breaks away
        slides against F_c): the first RK4 stage of a step from (q, v).
        """
        if self.smooth:
            return np.array(
                pin.aba(self.model, self.data, q, v, tau - smooth_friction(v, self.Fv, self.Fc, self.ivs))
            )
        if not self.has_coulomb:
            return np.array(pin.aba(self.model, self.data, q, v, tau - self.Fv * v))
        if self._acceleration is None:
            self._coulomb_advancer()
        assert self._acceleration is not None
        return np.array(self._acceleration(q, v, tau))

    # ------------------------------------------------------------------ integration
    def advancer(self) -> Advance:
        """The function (q, v, τ) -> (q, v, steps) that integrates one sample under the held τ.

        RK4 on (q, q̇) (see the class); on a configuration manifold (nq != nv)
        the position updates are q ⊕ (h · velocity). Everything the stages
        need is bound here once (the hot path of the simulator).
        """
        if self.smooth:
            return self._smooth_advancer()
        return self._coulomb_advancer()

    def _plus(self) -> Callable[[FloatArray, FloatArray], FloatArray]:
        if self.vector_space:
            return lambda q, dq: q + dq
        model, integrate = self.model, pin.integrate
        return lambda q, dq: integrate(model, q, dq)  # q ⊕ dq on the configuration manifold

    def _smooth_advancer(self) -> Advance:
        model, data, aba = self.model, self.data, pin.aba
        Fv, Fc, ivs, Ts, steps = self.Fv, self.Fc, self.ivs, self.Ts, self.steps
        plus = self._plus()

        def acc(q: FloatArray, v: FloatArray, tau: FloatArray) -> FloatArray:
            return aba(model, data, q, v, tau - smooth_friction(v, Fv, Fc, ivs))

        def advance(q: FloatArray, v: FloatArray, tau: FloatArray) -> tuple[FloatArray, FloatArray, int]:
            a1 = acc(q, v, tau)
            n = steps(q, v, a1)
            h = Ts / n
            hh, h6 = 0.5 * h, h / 6.0
            for i in range(n):
                if i:
                    a1 = acc(q, v, tau)
                v2 = v + hh * a1
                a2 = acc(plus(q, hh * v), v2, tau)
                v3 = v + hh * a2
                a3 = acc(plus(q, hh * v2), v3, tau)
                v4 = v + h * a3
                a4 = acc(plus(q, h * v3), v4, tau)
                q = plus(q, h6 * (v + v4 + 2.0 * (v2 + v3)))
                v = v + h6 * (a1 + a4 + 2.0 * (a2 + a3))
            return q, v, n

        return advance

    def _coulomb_advancer(self) -> Advance:
        """Stick and slip, event by event: :func:`~vfc_pin.simulate.stick_slip.coulomb_advancer`."""
        return coulomb_advancer(self)
