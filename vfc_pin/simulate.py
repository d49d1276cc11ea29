"""The closed loop: a sampled controller on a plant that is not its model.

Between samples the controller's torque is held (zero-order hold) and the
plant, a :class:`~vfc_pin.Robot`, is integrated with Pinocchio's forward
dynamics (ABA) by classical RK4, with a number of steps per sample chosen
from the plant's local friction stiffness (or fixed by ``substeps``).

Two loops run the samples: the general one on NumPy arrays, and for two-joint
arms with a built-in controller a fused one (``_Loop2``) in which the
controller's float kernel (``Controller._kernel2``), the RK4 stages and the
sensors all work on Python floats — the same maths without a dozen (2,) arrays
per sample, about twice as fast (``benchmarks/bench_simulate.py``).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from ._checks import FloatArray, float_view, positive_scalar, same_dims, vector
from .control.base import Controller, Kernel2
from .control.inverse_dynamics import InverseDynamicsVFC
from .control.robust import PIVFC, RobustVFC
from .control.saturation import check_limits
from .exceptions import InputError, SimulationDiverged, VfcError
from .fields.task_to_joint import TaskToJointField
from .result import SimulationResult
from .robot import COULOMB_WIDTH, Robot

#: RK4 steps are chosen so that h · (friction stiffness) stays below this
_STIFF_STEP = 0.5
#: longest RK4 step [s] outside the friction's stiff band
_MAX_STEP = 2.5e-3
#: margin on M(q)⁻¹ taken at the start of a sample, for q's motion within it
_Q_DRIFT = 1.05
#: controllers whose ``_step`` stores ϑ(q) of the q it was given in ``desired_velocity``
_STORES_THETA = (RobustVFC._step, PIVFC._step, InverseDynamicsVFC._step)


class _Plant:
    """The arm's dynamics M q̈ + C q̇ + g = τ − τ_f(q̇) with optional smooth friction.

    Step-size control: the friction Jacobian ∂τ_f/∂q̇ = D(q̇) = diag(F_v +
    (F_c / v_s) sech²(q̇ / v_s)) makes q̈ = M⁻¹(…) stiff near q̇_i = 0, with
    rates the eigenvalues of D^½ M⁻¹ D^½, at most its trace
    λ = Σ d_i (M⁻¹)_ii. Each sample gets n = max(n_min, ⌈T_s λ / 0.5⌉) RK4
    steps (h λ ≤ 0.5 keeps RK4's damping of the fast mode within 5e-4 of
    exp(−h λ)), with d taken at the smallest speed each joint can reach
    within the sample, |q̇_i| − 2 T_s |q̈_i|, and M⁻¹ at the sample's start
    (× 1.05). Where every joint is far from q̇ = 0 — beyond the speed at which
    even the global bound m_i = 1.2 max_q (M⁻¹)_ii (sampled) gives n_min —
    M⁻¹ is not needed and n = n_min: one step per 2.5 ms.
    """

    def __init__(self, robot: Robot, friction: bool, coulomb_width: float) -> None:
        self.model, self.data = robot.model, robot.data
        nv = robot.nv
        self.Fv = robot.viscous_friction.copy() if friction else np.zeros(nv)
        self.Fc = robot.coulomb_friction.copy() if friction else np.zeros(nv)
        self.vs = coulomb_width
        self.ivs = 1.0 / coulomb_width
        self.has_friction = bool(friction and (np.any(self.Fv) or np.any(self.Fc)))
        self.has_coulomb = bool(friction and np.any(self.Fc))
        self.vector_space = robot.nq == robot.nv
        self.minv_diag = self._minv_diag(robot) if self.has_friction else np.zeros(nv)
        self.lam_viscous = float(self.Fv @ self.minv_diag)  # [1/s]
        self.coulomb_rate = self.Fc * self.ivs * self.minv_diag  # m_i F_c,i / v_s [1/s]

    @staticmethod
    def _minv_diag(robot: Robot) -> FloatArray:
        """1.2 × the largest diagonal of M(q)⁻¹ over 64 seeded configurations within the limits."""
        rng = np.random.default_rng(0)
        m = np.zeros(robot.nv)
        for _ in range(64):
            Minv = pin.computeMinverse(robot.model, robot.data, robot.random_configuration(rng))
            m = np.maximum(m, np.diag(Minv))
        return 1.2 * m

    def plan(self, sample_time: float, substeps: int | None) -> None:
        """Fix the step rule for samples of ``sample_time`` [s]: ``substeps`` or adaptive (None)."""
        Ts = sample_time
        self.Ts = Ts
        self.n_min = max(
            1, math.ceil(Ts / _MAX_STEP - 1e-9), math.ceil(Ts * self.lam_viscous / _STIFF_STEP - 1e-9)
        )
        self.n_fixed = self.n_min if substeps is None else int(substeps)
        self.adaptive = substeps is None and self.has_coulomb
        self.reach_gain = 2.0 * Ts
        self.Ts_stiff = Ts / _STIFF_STEP
        # Every joint at least this far from zero speed [rad/s] keeps n_min steps:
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
        """RK4 steps for the next sample from the state (q, v) and acceleration a at its start."""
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

    def advancer(
        self, generic: bool = False
    ) -> Callable[[FloatArray, FloatArray, FloatArray], tuple[FloatArray, FloatArray, int]]:
        """The function (q, v, τ) -> (q, v, steps) that integrates one sample under the held τ.

        Classical RK4 on (q, q̇), ``steps()`` steps of h = T_s / steps; on a
        configuration manifold (nq != nv) the position updates are q ⊕ (h · velocity).
        Everything the stages need is bound here once (the hot path of the simulator).
        Two joints use ``_advancer_2`` (the same maths on floats) unless ``generic``.
        """
        model, data, aba, integrate, tanh = self.model, self.data, pin.aba, pin.integrate, np.tanh
        Fv, Fc, ivs, Ts, steps = self.Fv, self.Fc, self.ivs, self.Ts, self.steps
        acc: Callable[[FloatArray, FloatArray, FloatArray], FloatArray]
        if self.has_friction:

            def acc(q: FloatArray, v: FloatArray, tau: FloatArray) -> FloatArray:
                return aba(model, data, q, v, tau - Fv * v - Fc * tanh(v * ivs))

        else:

            def acc(q: FloatArray, v: FloatArray, tau: FloatArray) -> FloatArray:
                return aba(model, data, q, v, tau)

        plus: Callable[[FloatArray, FloatArray], FloatArray]
        if self.vector_space:

            def plus(q: FloatArray, dq: FloatArray) -> FloatArray:
                return q + dq

        else:

            def plus(q: FloatArray, dq: FloatArray) -> FloatArray:
                return integrate(model, q, dq)  # q ⊕ dq on the configuration manifold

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

        if self.vector_space and self.model.nv == 2 and not generic:
            return self._advancer_2()
        return advance

    def _advancer_2(
        self,
    ) -> Callable[[FloatArray, FloatArray, FloatArray], tuple[FloatArray, FloatArray, int]]:
        """:meth:`advancer` for two joints, through :meth:`floats2` (arrays in and out)."""
        adv, arr = self.floats2(), np.array

        def advance_2(q: FloatArray, v: FloatArray, tau: FloatArray) -> tuple[FloatArray, FloatArray, int]:
            (q0, q1), (v0, v1), (t0, t1) = q.tolist(), v.tolist(), tau.tolist()
            q0, q1, v0, v1, n = adv(q0, q1, v0, v1, t0, t1)
            return arr((q0, q1)), arr((v0, v1)), n

        return advance_2

    def floats2(
        self,
    ) -> Callable[[float, float, float, float, float, float], tuple[float, float, float, float, int]]:
        """:meth:`advancer` for two joints on floats: (q0, q1, v0, v1, τ0, τ1) -> (q0, q1, v0, v1, steps).

        The same RK4 and step rule; each stage fills the (2,) arrays that ABA
        takes, and the sums and products of RK4 and of the friction are float
        arithmetic in the order of the array code (math.tanh for np.tanh: the
        two can differ in the last bit).
        """
        model, data, aba, minverse, tanh = self.model, self.data, pin.aba, pin.computeMinverse, math.tanh
        Fv0, Fv1 = self.Fv.tolist()
        Fc0, Fc1 = self.Fc.tolist()
        ivs, Ts, friction = self.ivs, self.Ts, self.has_friction
        adaptive, u_flat, n_min, n_fixed = self.adaptive, self.u_flat, self.n_min, self.n_fixed
        rg, Ts_stiff = self.reach_gain, self.Ts_stiff
        qa, va, ta = np.empty(2), np.empty(2), np.empty(2)  # the stages' ABA inputs (ABA copies them)
        mq, mv, mt = float_view(qa), float_view(va), float_view(ta)

        def advance2(
            q0: float, q1: float, v0: float, v1: float, t0: float, t1: float
        ) -> tuple[float, float, float, float, int]:
            def acc(x0: float, x1: float, u0: float, u1: float) -> list[float]:
                mq[0] = x0
                mq[1] = x1
                mv[0] = u0
                mv[1] = u1
                if friction:
                    mt[0] = t0 - Fv0 * u0 - Fc0 * tanh(u0 * ivs)
                    mt[1] = t1 - Fv1 * u1 - Fc1 * tanh(u1 * ivs)
                else:
                    mt[0] = t0
                    mt[1] = t1
                r: list[float] = aba(model, data, qa, va, ta).tolist()
                return r

            a10, a11 = acc(q0, q1, v0, v1)
            if not adaptive:
                n = n_fixed
            elif abs(v0) - rg * abs(a10) >= u_flat and abs(v1) - rg * abs(a11) >= u_flat:
                n = n_min  # every joint on the flat part of tanh (as in steps(); NaN goes there)
            else:  # steps() on floats
                w0 = abs(v0) - rg * abs(a10)
                w1 = abs(v1) - rg * abs(a11)
                c0 = tanh(max(w0, 0.0) * ivs)
                c1 = tanh(max(w1, 0.0) * ivs)
                mq[0] = q0
                mq[1] = q1
                (m00, _), (_, m11) = minverse(model, data, qa).tolist()
                lam = _Q_DRIFT * (
                    (Fv0 + Fc0 * ivs * (1.0 - c0 * c0)) * m00 + (Fv1 + Fc1 * ivs * (1.0 - c1 * c1)) * m11
                )
                n = max(n_min, math.ceil(lam * Ts_stiff - 1e-9))
            h = Ts / n
            hh, h6 = 0.5 * h, h / 6.0
            for i in range(n):
                if i:
                    a10, a11 = acc(q0, q1, v0, v1)
                v20, v21 = v0 + hh * a10, v1 + hh * a11
                a20, a21 = acc(q0 + hh * v0, q1 + hh * v1, v20, v21)
                v30, v31 = v0 + hh * a20, v1 + hh * a21
                a30, a31 = acc(q0 + hh * v20, q1 + hh * v21, v30, v31)
                v40, v41 = v0 + h * a30, v1 + h * a31
                a40, a41 = acc(q0 + h * v30, q1 + h * v31, v40, v41)
                q0 = q0 + h6 * (v0 + v40 + 2.0 * (v20 + v30))
                q1 = q1 + h6 * (v1 + v41 + 2.0 * (v21 + v31))
                v0 = v0 + h6 * (a10 + a40 + 2.0 * (a20 + a30))
                v1 = v1 + h6 * (a11 + a41 + 2.0 * (a21 + a31))
            return q0, q1, v0, v1, n

        return advance2


class _Sensor:
    """Encoders (quantization), seeded Gaussian noise, and the velocity estimate."""

    def __init__(
        self,
        robot: Robot,
        encoder_counts: Any,
        noise_std: Any,
        velocity: str,
        seed: int | None,
        sample_time: float,
    ) -> None:
        nv = robot.nv
        if encoder_counts is None:
            self.step: FloatArray | None = None
        else:
            try:
                counts = np.asarray(encoder_counts, dtype=float) * np.ones(nv)
            except ValueError as exc:
                raise InputError(
                    f"encoder_counts must be a scalar or ({nv},) counts per revolution, "
                    f"got {encoder_counts!r}",
                    "encoder_counts",
                ) from exc
            counts = vector(counts, nv, "encoder_counts", "(nv,) counts per revolution")
            if np.any(counts <= 0):
                raise InputError(f"encoder_counts must be > 0, got {counts.tolist()}", "encoder_counts")
            self.step = 2.0 * np.pi / counts  # [rad/count]
            self.inv_step = counts / (2.0 * np.pi)
        try:
            sd = np.zeros(nv) if noise_std is None else np.asarray(noise_std, dtype=float) * np.ones(nv)
        except ValueError as exc:
            raise InputError(
                f"noise_std must be a scalar or ({nv},) [rad], got {noise_std!r}", "noise_std"
            ) from exc
        sd = vector(sd, nv, "noise_std", "(nv,) [rad]")
        if np.any(sd < 0):
            raise InputError(f"noise_std must be >= 0 [rad], got {sd.tolist()}", "noise_std")
        self.noise = sd if np.any(sd > 0) else None
        if velocity not in ("true", "backward_difference"):
            raise InputError(
                f"velocity must be 'true' or 'backward_difference', got {velocity!r}", "velocity"
            )
        self.backward = velocity == "backward_difference"
        self.exact = self.step is None and self.noise is None
        self.rng = np.random.default_rng(seed)
        self.robot = robot
        self.Ts = sample_time
        self.inv_Ts = 1.0 / sample_time
        self.neutral = robot.neutral()
        self.vector_space = robot.nq == robot.nv
        self.q_prev: FloatArray | None = None

    def measure(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(measure_q(q), measure_v(·, v))."""
        q_meas = self.measure_q(q)
        return q_meas, self.measure_v(q_meas, v)

    def floats2(
        self, q_meas: FloatArray, samples: int
    ) -> Callable[[float, float, float, float], tuple[float, float, float, float]]:
        """:meth:`measure` for two joints on floats: (q0, q1, v0, v1) -> (q_meas0, q_meas1, v_meas0, v_meas1).

        Starts from the measurement ``q_meas`` (the previous sample of the
        backward difference) and draws the noise of the next ``samples``
        measurements at once: the same numbers, in the same order, as one
        draw per sample.
        """
        assert self.vector_space and self.robot.nv == 2
        p0, p1 = q_meas.tolist()
        enc = self.step is not None
        (s0, s1), (i0, i1) = (1.0, 1.0), (1.0, 1.0)
        if self.step is not None:
            (s0, s1), (i0, i1) = self.step.tolist(), self.inv_step.tolist()
        Z = None if self.noise is None else (self.noise * self.rng.standard_normal((samples, 2))).tolist()
        k = 0
        backward, iT, copysign = self.backward, self.inv_Ts, math.copysign

        def measure2(q0: float, q1: float, v0: float, v1: float) -> tuple[float, float, float, float]:
            nonlocal p0, p1, k
            if enc:  # round() is half-to-even as np.round; copysign keeps np.round's −0.0
                x0, x1 = q0 * i0, q1 * i1
                q0, q1 = s0 * copysign(round(x0), x0), s1 * copysign(round(x1), x1)
            if Z is not None:
                z = Z[k]
                k += 1
                q0, q1 = q0 + z[0], q1 + z[1]
            if backward:
                v0, v1 = (q0 - p0) * iT, (q1 - p1) * iT
                p0, p1 = q0, q1
            return q0, q1, v0, v1

        return measure2

    def measure_q(self, q: FloatArray) -> FloatArray:
        """Encoder angles (rounded to the count) plus noise; q itself with ideal sensors."""
        if self.exact:
            return q
        a = q if self.vector_space else self.robot.difference(self.neutral, q)
        if self.step is not None:
            a = self.step * np.round(a * self.inv_step)
        if self.noise is not None:
            a = a + self.noise * self.rng.standard_normal(a.shape[0])
        return a if self.vector_space else self.robot.integrate(self.neutral, a)

    def measure_v(self, q_meas: FloatArray, v_true: FloatArray) -> FloatArray:
        """The true velocity, or (q_k − q_{k−1}) / T_s of the measured positions."""
        if not self.backward:
            return v_true
        assert self.q_prev is not None
        if self.vector_space:
            return (q_meas - self.q_prev) * self.inv_Ts
        return self.robot.difference(self.q_prev, q_meas) * self.inv_Ts

    def start(self, q_meas: FloatArray, v0: FloatArray) -> None:
        """The sample before t = 0, consistent with the initial velocity v0."""
        self.q_prev = self.robot.integrate(q_meas, -self.Ts * v0)


def simulate(
    plant: Robot,
    controller: Controller,
    q0: Any,
    v0: Any = None,
    duration: float = 10.0,
    sample_time: float | None = None,
    *,
    friction: bool = False,
    coulomb_width: float = COULOMB_WIDTH,
    torque_limits: Any = None,
    encoder_counts: Any = None,
    velocity: str = "true",
    noise_std: Any = None,
    seed: int | None = 0,
    substeps: int | None = None,
    divergence_speed: float = 100.0,
    raise_on_divergence: bool = False,
    progress: bool | None = None,
    fast_path: bool = True,
) -> SimulationResult:
    """Simulate the sampled closed loop of ``controller`` on ``plant``.

    At each sample t_k = k T_s the controller sees the measured (q, v) and
    returns τ_k; the plant applies sat(τ_k) (actuator limits) until t_{k+1}.

    Plant options (each off by default):

    - ``friction=True``: viscous and Coulomb friction of the plant's URDF
      (``<dynamics damping friction>``), τ_f = F_v q̇ + F_c tanh(q̇ / v_s).
      The tanh is a smooth Coulomb model: it reaches 76 % of F_c at
      |q̇| = v_s and 96 % at 2 v_s; ``coulomb_width`` v_s = 0.02 rad/s by
      default, small against the arm's speeds on the paper's circle
      (0.1–0.5 rad/s) yet wide enough to integrate. Stiction (sticking at
      rest) is not modelled: near q̇ = 0 the arm creeps against a torque that
      grows as F_c q̇ / v_s.
    - ``torque_limits``: True for the plant's URDF ``effort`` limits, or an
      (nv,) array [N m]; the torque that acts is the saturated one.
    - ``encoder_counts``: counts per revolution per joint (e.g. the paper's
      (1 024 000, 655 360)); measured angles are rounded to the encoder step.
    - ``noise_std``: seeded Gaussian noise on measured positions [rad]; the
      same ``seed`` gives the identical run.
    - ``velocity``: "true" (the plant's q̇) or "backward_difference" of the
      measured positions at T_s, (q_k − q_{k−1}) / T_s (the paper's way).

    Model mismatch: pass a plant that differs from the controller's model,
    e.g. ``arm.with_payload(2.0)`` or ``arm.with_scaled_masses(1.2)``.

    Integration: classical RK4 on Pinocchio's ABA under the held torque.
    By default the number of steps per sample adapts to the friction's
    local stiffness (see ``_Plant``): one step per 2.5 ms where the smooth
    Coulomb term is flat, and enough that h · stiffness <= 0.5 where some
    joint's speed is near zero. On the paper's arm this agrees with a
    tight solve_ivp integration to ~4e-11 rad (no friction) and ~4e-8 rad
    (friction) over 5 s, and halving the step changes the summary metrics by
    < 1e-6 relative (tests/test_simulate.py). ``substeps=n`` fixes n steps
    per sample instead. With encoder quantization a state change of 1e-10 rad
    can flip a count, so per-sample maxima of two such runs differ at the
    percent level whatever the integrator: that is the quantized
    measurement's resolution, not the integration's.

    A run that blows up (non-finite torque or state, a joint faster than
    ``divergence_speed`` [rad/s], or a Pinocchio failure) stops, and the
    result is marked ``diverged`` with the time and reason (or
    :class:`~vfc_pin.exceptions.SimulationDiverged` is raised if asked).

    Args:
        plant: the simulated arm.
        controller: any :class:`~vfc_pin.control.Controller`.
        q0: initial configuration (nq,) [rad].
        v0: initial velocity (nv,) [rad/s], default 0.
        duration: simulated time [s].
        sample_time: T_s [s]; default the controller's.
        friction: add the plant's URDF friction (see above).
        coulomb_width: v_s [rad/s] of the smooth Coulomb model.
        torque_limits: True, None/False, or (nv,) actuator limits [N m].
        encoder_counts: counts per revolution, scalar or (nv,).
        velocity: "true" or "backward_difference".
        noise_std: position noise standard deviation [rad], scalar or (nv,).
        seed: seed of the measurement noise.
        substeps: fixed RK4 steps per sample (default: adaptive, see above).
        divergence_speed: joint speed [rad/s] taken as divergence.
        raise_on_divergence: raise SimulationDiverged instead of marking the result.
        progress: tqdm bar; None shows it when stderr is a terminal and the run
            takes more than 2 s of wall time.
        fast_path: for a two-joint arm (nq = nv = 2) with a built-in controller,
            run the fused loop on Python floats (``Controller._kernel2``): the
            same maths as the array code, about twice as fast; results agree
            with ``fast_path=False`` to rounding (≈1e-12 rad without encoders;
            with encoders a count can flip, see above). ``info["fast_path"]``
            says which loop ran.

    Returns:
        A :class:`~vfc_pin.SimulationResult` with one row per sample; its
        ``info`` records the options, the RK4 steps taken and the wall time.
    """
    if not isinstance(plant, Robot):
        raise InputError(f"plant must be a vfc_pin.Robot, got {type(plant).__name__}", "plant")
    if not isinstance(controller, Controller):
        raise InputError(
            f"controller must be a vfc_pin.control.Controller, got {type(controller).__name__}", "controller"
        )
    same_dims("controller", "is for", (controller.nq, controller.nv), (plant.nq, plant.nv), "the plant")
    if sample_time is None:
        if not controller.sample_time:
            raise InputError("sample_time must be given [s] (the controller has none)", "sample_time")
        sample_time = controller.sample_time
    Ts = positive_scalar(sample_time, "sample_time", "s")
    if controller.sample_time and abs(controller.sample_time - Ts) > 1e-12 * Ts:
        raise InputError(
            f"sample_time = {Ts:g} s differs from the controller's {controller.sample_time:g} s",
            "sample_time",
        )
    duration = positive_scalar(duration, "duration", "s")
    q = plant.check_q(q0, "q0").copy()
    v = np.zeros(plant.nv) if v0 is None else plant.check_v(v0, "v0").copy()
    coulomb_width = positive_scalar(coulomb_width, "coulomb_width", "rad/s")
    divergence_speed = positive_scalar(divergence_speed, "divergence_speed", "rad/s")
    if torque_limits is True:
        limits = check_limits(plant.torque_limits, plant.nv, "torque_limits")
    elif torque_limits is False or torque_limits is None:
        limits = None
    else:
        limits = check_limits(torque_limits, plant.nv)
    if substeps is not None and (
        isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or substeps < 1
    ):
        raise InputError(f"substeps must be an integer >= 1 or None, got {substeps!r}", "substeps")
    model = _Plant(plant, friction, coulomb_width)
    sensor = _Sensor(plant, encoder_counts, noise_std, velocity, seed, Ts)

    model.plan(Ts, substeps)

    N = int(round(duration / Ts)) + 1
    nq, nv = plant.nq, plant.nv
    TH: FloatArray | None = None  # ϑ(q) at the true q, when the controller computed it there
    internals: dict[str, FloatArray] = {}

    q_meas = sensor.measure_q(q)
    sensor.start(q_meas, v)
    v_meas = sensor.measure_v(q_meas, v)
    controller.reset(q_meas, v_meas)
    reuse_theta = sensor.exact and type(controller)._step in _STORES_THETA

    bar = _progress_bar(N, progress)
    diverged, t_div, reason = False, float("nan"), ""
    k = n = 0  # n: samples fully recorded
    rk4_steps = n_max = 0
    # A built-in controller returns its own sat(τ_c) (``_saturate``): with the plant's limits
    # equal to the controller's, saturating it again is the identity.
    ctrl_limits = controller.torque_limits
    presaturated = bool(
        type(controller)._step in _STORES_THETA
        and type(controller)._saturate is Controller._saturate
        and (
            (limits is None and ctrl_limits is None)
            or (limits is not None and ctrl_limits is not None and np.array_equal(limits, ctrl_limits))
        )
    )
    isfinite = math.isfinite
    speed2 = divergence_speed**2
    wall0 = time.perf_counter()
    kernel = controller._kernel2() if fast_path and nq == nv == 2 and sensor.vector_space else None
    if kernel is not None:
        fused = _Loop2(kernel, model.floats2(), sensor.floats2(q_meas, N), limits, presaturated, speed2)
        try:
            fused.run(q, v, q_meas, v_meas, N, Ts, divergence_speed, bar)
        finally:
            if bar is not None:
                bar.close()
        n, rk4_steps, n_max = fused.n, fused.rk4_steps, fused.n_max
        diverged, t_div, reason = fused.diverged, fused.t_div, fused.reason
        Q, V, Qm, Vm, TC, TA, TH, internals = fused.arrays(n, reuse_theta)
    else:
        Q, V = np.empty((N, nq)), np.empty((N, nv))
        Qm, Vm = np.empty((N, nq)), np.empty((N, nv))
        TC, TA = np.empty((N, nv)), np.empty((N, nv))
        step, advance, measure = controller._step, model.advancer(), sensor.measure
        neg_limits = None if limits is None else -limits
        try:
            for k in range(N):
                Q[k], V[k], Qm[k], Vm[k] = q, v, q_meas, v_meas
                tau_r = np.asarray(step(q_meas, v_meas), dtype=float)
                if k == 0 and tau_r.shape != (nv,):
                    raise InputError(
                        f"the controller returned a torque of shape {tau_r.shape}, expected ({nv},)",
                        "controller",
                    )
                # The commanded torque: the controller's own before saturation, if it saturated.
                tau_c = controller.tau_command if controller.tau is tau_r else tau_r
                if tau_r is controller.tau and presaturated:
                    tau = tau_r  # sat(·) with the same limits again would give the same bits
                elif neg_limits is None or limits is None:
                    tau = tau_r
                else:
                    tau = np.minimum(np.maximum(tau_r, neg_limits), limits)  # saturate(tau_r, limits)
                TC[k], TA[k] = tau_c, tau
                if k == 0:
                    internals = {
                        name: np.empty((N,) + np.shape(val)) for name, val in controller.internals().items()
                    }
                    if reuse_theta:
                        th0 = np.asarray(controller.desired_velocity, dtype=float)
                        reuse_theta = th0.shape == (nv,) and bool(
                            np.allclose(th0, controller.field._velocity(q), rtol=1e-9, atol=1e-12)
                        )
                        TH = np.empty((N, nv)) if reuse_theta else None
                for name, val in controller.internals().items():
                    internals[name][k] = val
                if TH is not None:
                    TH[k] = controller.desired_velocity
                n = k + 1
                if not (isfinite(tau_c.dot(tau_c)) and isfinite(tau.dot(tau))) and not (
                    np.isfinite(tau_c).all() and np.isfinite(tau).all()
                ):
                    diverged, t_div, reason = True, k * Ts, "the controller returned a non-finite torque"
                    break
                if k == N - 1:
                    break
                q, v, ns = advance(q, v, tau)
                rk4_steps += ns
                n_max = max(n_max, ns)
                # Fast path: |v|² <= speed² implies max |v_i| <= speed (and finite).
                if not (v.dot(v) <= speed2 and isfinite(q.dot(q))):
                    vmax = float(np.max(np.abs(v)))
                    if not (np.isfinite(q).all() and np.isfinite(v).all()):
                        diverged, t_div, reason = True, (k + 1) * Ts, "the plant state became non-finite"
                        break
                    if vmax > divergence_speed:
                        diverged, t_div = True, (k + 1) * Ts
                        reason = _too_fast(vmax, divergence_speed)
                        break
                sensor.q_prev = q_meas
                q_meas, v_meas = measure(q, v)
                if bar is not None and k % 200 == 0:
                    bar.update(min(200, N - bar.n))
        except VfcError:  # the project's own errors (bad input, misuse) are not divergence
            raise
        except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:  # Pinocchio/Eigen failures
            diverged, t_div, reason = True, k * Ts, f"{type(exc).__name__}: {exc}"
        finally:
            if bar is not None:
                bar.close()

    result = _assemble(plant, controller, Ts, n, Q, V, Qm, Vm, TC, TA, TH, internals, limits)
    result.info.update(
        controller=repr(controller),
        friction=bool(friction),
        coulomb_width=coulomb_width,
        encoder_counts=None if encoder_counts is None else np.asarray(encoder_counts).tolist(),
        velocity=velocity,
        noise_std=None if noise_std is None else np.asarray(noise_std).tolist(),
        seed=seed,
        substeps="auto" if substeps is None else int(substeps),
        fast_path=kernel is not None,
        rk4_steps=int(rk4_steps),
        max_substeps=int(n_max),
        wall_time=time.perf_counter() - wall0,
    )
    if diverged:
        result.diverged, result.diverged_time, result.diverged_reason = True, float(t_div), reason
        if raise_on_divergence:
            raise SimulationDiverged(float(t_div), reason)
    return result


def _too_fast(vmax: float, divergence_speed: float) -> str:
    return f"joint speed {vmax:.3g} rad/s exceeds divergence_speed = {divergence_speed:g} rad/s"


class _Loop2:
    """The fused two-joint loop: controller kernel, plant and sensors on floats, rows in lists."""

    def __init__(
        self,
        kernel: Kernel2,
        advance: Callable[[float, float, float, float, float, float], tuple[float, float, float, float, int]],
        measure: Callable[[float, float, float, float], tuple[float, float, float, float]],
        limits: FloatArray | None,
        presaturated: bool,
        speed2: float,
    ) -> None:
        self.kernel, self.advance, self.measure, self.speed2 = kernel, advance, measure, speed2
        self.clip = None if limits is None or presaturated else tuple(limits.tolist())
        self.states: list[tuple[float, ...]] = []  # q, v, q_meas, v_meas
        self.rows: list[tuple[float, ...]] = []  # the kernel's rows
        self.applied: list[tuple[float, float]] = []  # sat(τ) when the plant's limits differ
        self.n = self.rk4_steps = self.n_max = 0
        self.diverged, self.t_div, self.reason = False, math.nan, ""

    def run(
        self,
        q: FloatArray,
        v: FloatArray,
        q_meas: FloatArray,
        v_meas: FloatArray,
        N: int,
        Ts: float,
        divergence_speed: float,
        bar: Any,
    ) -> None:
        """The samples k = 0 … N − 1, as the array loop of :func:`simulate` (same divergence rules)."""
        (q0, q1), (v0, v1) = q.tolist(), v.tolist()
        (m0, m1), (u0, u1) = q_meas.tolist(), v_meas.tolist()
        step, advance, measure, clip, speed2 = (
            self.kernel.step,
            self.advance,
            self.measure,
            self.clip,
            self.speed2,
        )
        save, record, apply = self.states.append, self.rows.append, self.applied.append
        isfinite = math.isfinite
        rk4 = n_max = k = 0
        try:
            for k in range(N):
                save((q0, q1, v0, v1, m0, m1, u0, u1))
                row = step(m0, m1, u0, u1)
                record(row)
                t0, t1 = row[2], row[3]
                if clip is not None:
                    t0, t1 = min(max(t0, -clip[0]), clip[0]), min(max(t1, -clip[1]), clip[1])
                    apply((t0, t1))
                if not (isfinite(row[0]) and isfinite(row[1]) and isfinite(t0) and isfinite(t1)):
                    self._stop(k * Ts, "the controller returned a non-finite torque")
                    break
                if k == N - 1:
                    break
                q0, q1, v0, v1, ns = advance(q0, q1, v0, v1, t0, t1)
                rk4 += ns
                if ns > n_max:
                    n_max = ns
                if not (v0 * v0 + v1 * v1 <= speed2 and isfinite(q0) and isfinite(q1)):
                    if not (isfinite(q0) and isfinite(q1) and isfinite(v0) and isfinite(v1)):
                        self._stop((k + 1) * Ts, "the plant state became non-finite")
                        break
                    vmax = max(abs(v0), abs(v1))
                    if vmax > divergence_speed:
                        self._stop((k + 1) * Ts, _too_fast(vmax, divergence_speed))
                        break
                m0, m1, u0, u1 = measure(q0, q1, v0, v1)
                if bar is not None and k % 200 == 0:
                    bar.update(min(200, N - bar.n))
        except VfcError:  # the project's own errors (bad input, misuse) are not divergence
            raise
        except (RuntimeError, ValueError, OverflowError, np.linalg.LinAlgError) as exc:  # Pinocchio/Eigen
            self._stop(k * Ts, f"{type(exc).__name__}: {exc}")
        self.n = len(self.rows)
        self.rk4_steps, self.n_max = rk4, n_max
        if self.n:
            self.kernel.sync(self.rows[-1])

    def _stop(self, t: float, reason: str) -> None:
        self.diverged, self.t_div, self.reason = True, t, reason

    def arrays(self, n: int, reuse_theta: bool) -> tuple[Any, ...]:
        """(Q, V, Qm, Vm, TC, TA, TH, internals) of the first n samples, as the array loop fills them."""
        S = np.array(self.states[:n], dtype=float).reshape(n, 8)
        R = np.array(self.rows[:n], dtype=float).reshape(n, 6 + 2 * len(self.kernel.names))
        TA = R[:, 2:4] if self.clip is None else np.array(self.applied[:n], dtype=float).reshape(n, 2)
        internals = {name: R[:, 6 + 2 * i : 8 + 2 * i] for i, name in enumerate(self.kernel.names)}
        TH = R[:, 4:6] if reuse_theta else None  # ϑ at q_meas = q (exact sensors)
        return S[:, 0:2], S[:, 2:4], S[:, 4:6], S[:, 6:8], R[:, 0:2], TA, TH, internals


def _progress_bar(total: int, progress: bool | None) -> Any:
    if progress is False:
        return None
    if progress is None and not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="sample", delay=0.0 if progress else 2.0, leave=False, mininterval=0.5)


def _assemble(
    plant: Robot,
    controller: Controller,
    Ts: float,
    n: int,
    Q: FloatArray,
    V: FloatArray,
    Qm: FloatArray,
    Vm: FloatArray,
    TC: FloatArray,
    TA: FloatArray,
    TH: FloatArray | None,
    internals: dict[str, FloatArray],
    limits: FloatArray | None,
) -> SimulationResult:
    """Cut the arrays to n samples and add ϑ(q), e_r, y and the distance at the true state."""
    field = controller.field
    Q, V = Q[:n], V[:n]
    tf = field.task_field()
    has_d = tf is not None and tf.has_attractor()
    dist = np.full(n, np.nan)
    Y3 = np.empty((n, 3))
    model, data, fid = plant.model, plant.data, plant.ee_frame_id
    # The planar field on the plant itself: one pass gives y and the J that ϑ(q) needs.
    planar = (
        TH is None
        and isinstance(field, TaskToJointField)
        and type(field).velocities is TaskToJointField.velocities
        and field.robot is plant
        and field.square
        and field.damping == 0.0
        and plant.nq == plant.nv == 2
    )
    if planar:
        Js = np.empty((n, 6, 2))
        cfj, lwa = pin.computeFrameJacobian, pin.LOCAL_WORLD_ALIGNED
        for i in range(n):
            Js[i] = cfj(model, data, Q[i], fid, lwa)
            Y3[i] = data.oMf[fid].translation
    else:
        fk, ufp = pin.forwardKinematics, pin.updateFramePlacement
        for i in range(n):
            fk(model, data, Q[i])
            Y3[i] = ufp(model, data, fid).translation
    Y = np.ascontiguousarray(Y3[:, plant._axes])
    if has_d and n:
        assert tf is not None
        dist = np.asarray(tf.distances(Y), dtype=float)
    if TH is not None:
        theta = TH[:n].copy()
    elif planar and n:
        assert isinstance(field, TaskToJointField)
        theta = field._velocities_from(Q, Y, np.ascontiguousarray(Js[:, plant._axes, :]))
    elif n:
        theta = np.asarray(field.velocities(Q), dtype=float)
    else:
        theta = np.empty_like(V)
    return SimulationResult(
        t=np.arange(n, dtype=float) * Ts,
        q=Q.copy(),
        v=V.copy(),
        q_measured=Qm[:n].copy(),
        v_measured=Vm[:n].copy(),
        tau_command=TC[:n].copy(),
        tau=TA[:n].copy(),
        desired_velocity=theta,
        velocity_error=theta - V,
        task_position=Y,
        distance=dist,
        sample_time=Ts,
        torque_limits=np.full(plant.nv, np.inf) if limits is None else limits.copy(),
        internals={k: v[:n].copy() for k, v in internals.items()},
        robot_name=plant.name,
    )
