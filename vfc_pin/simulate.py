"""The closed loop: a sampled controller on a plant that is not its model.

Between samples the controller's torque is held (zero-order hold) and the
plant, a :class:`~vfc_pin.Robot`, is integrated with Pinocchio's forward
dynamics (ABA) by classical RK4 with ``substeps`` steps per sample.
"""

from __future__ import annotations

import math
import sys
import time
from typing import Any

import numpy as np
import pinocchio as pin

from ._checks import FloatArray, positive_scalar, vector
from .control.base import Controller
from .control.saturation import check_limits, saturate
from .exceptions import InputError, SimulationDiverged
from .result import SimulationResult
from .robot import COULOMB_WIDTH, Robot

#: RK4 steps are chosen so that h · (friction stiffness) stays below this
_STIFF_STEP = 0.5


class _Plant:
    """The arm's dynamics M q̈ + C q̇ + g = τ − τ_f(q̇) with optional smooth friction."""

    def __init__(self, robot: Robot, friction: bool, coulomb_width: float) -> None:
        self.model, self.data = robot.model, robot.data
        self.Fv = robot.viscous_friction.copy() if friction else np.zeros(robot.nv)
        self.Fc = robot.coulomb_friction.copy() if friction else np.zeros(robot.nv)
        self.vs = coulomb_width
        self.has_friction = bool(friction and (np.any(self.Fv) or np.any(self.Fc)))
        self.vector_space = robot.nq == robot.nv

    def friction(self, v: FloatArray) -> FloatArray:
        """τ_f = F_v v + F_c tanh(v / v_s) [N m]."""
        return self.Fv * v + self.Fc * np.tanh(v / self.vs)

    def accel(self, q: FloatArray, v: FloatArray, tau: FloatArray) -> FloatArray:
        if self.has_friction:
            tau = tau - self.Fv * v - self.Fc * np.tanh(v / self.vs)
        return pin.aba(self.model, self.data, q, v, tau)

    def rk4(
        self, q: FloatArray, v: FloatArray, tau: FloatArray, h: float, n: int
    ) -> tuple[FloatArray, FloatArray]:
        acc = self.accel
        if self.vector_space:
            for _ in range(n):
                a1 = acc(q, v, tau)
                v2 = v + 0.5 * h * a1
                a2 = acc(q + 0.5 * h * v, v2, tau)
                v3 = v + 0.5 * h * a2
                a3 = acc(q + 0.5 * h * v2, v3, tau)
                v4 = v + h * a3
                a4 = acc(q + h * v3, v4, tau)
                q = q + (h / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4)
                v = v + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
            return q, v
        model = self.model
        for _ in range(n):  # on the configuration manifold: q ⊕ (h · velocity)
            a1 = acc(q, v, tau)
            v2 = v + 0.5 * h * a1
            a2 = acc(pin.integrate(model, q, 0.5 * h * v), v2, tau)
            v3 = v + 0.5 * h * a2
            a3 = acc(pin.integrate(model, q, 0.5 * h * v2), v3, tau)
            v4 = v + h * a3
            a4 = acc(pin.integrate(model, q, h * v3), v4, tau)
            q = pin.integrate(model, q, (h / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4))
            v = v + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        return q, v

    def stiffness(self, robot: Robot) -> float:
        """Upper estimate [1/s] of the friction's rate max λ(M⁻¹ ∂τ_f/∂v) over sampled q."""
        if not self.has_friction:
            return 0.0
        D = self.Fv + self.Fc / self.vs
        rng = np.random.default_rng(0)
        lam = 0.0
        for _ in range(64):
            Minv = np.linalg.inv(robot.mass_matrix(robot.random_configuration(rng)))
            lam = max(lam, float(np.max(np.linalg.eigvals(Minv @ np.diag(D)).real)))
        return 1.2 * lam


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
            self.step = None
        else:
            counts = np.asarray(encoder_counts, dtype=float) * np.ones(nv)
            counts = vector(counts, nv, "encoder_counts", "(nv,) counts per revolution")
            if np.any(counts <= 0):
                raise InputError(f"encoder_counts must be > 0, got {counts.tolist()}", "encoder_counts")
            self.step = 2.0 * np.pi / counts  # [rad/count]
        sd = np.zeros(nv) if noise_std is None else np.asarray(noise_std, dtype=float) * np.ones(nv)
        sd = vector(sd, nv, "noise_std", "(nv,) [rad]")
        if np.any(sd < 0):
            raise InputError(f"noise_std must be >= 0 [rad], got {sd.tolist()}", "noise_std")
        self.noise = sd if np.any(sd > 0) else None
        if velocity not in ("true", "backward_difference"):
            raise InputError(
                f"velocity must be 'true' or 'backward_difference', got {velocity!r}", "velocity"
            )
        self.backward = velocity == "backward_difference"
        self.rng = np.random.default_rng(seed)
        self.robot = robot
        self.Ts = sample_time
        self.neutral = robot.neutral()
        self.vector_space = robot.nq == robot.nv
        self.q_prev: FloatArray | None = None

    def _angles(self, q: FloatArray) -> FloatArray:
        return q if self.vector_space else self.robot.difference(self.neutral, q)

    def measure_q(self, q: FloatArray) -> FloatArray:
        if self.step is None and self.noise is None:
            return q
        a = self._angles(q)
        if self.step is not None:
            a = self.step * np.round(a / self.step)
        if self.noise is not None:
            a = a + self.noise * self.rng.standard_normal(a.shape[0])
        return a if self.vector_space else self.robot.integrate(self.neutral, a)

    def measure_v(self, q_meas: FloatArray, v_true: FloatArray) -> FloatArray:
        if not self.backward:
            return v_true
        assert self.q_prev is not None
        if self.vector_space:
            v = (q_meas - self.q_prev) / self.Ts
        else:
            v = self.robot.difference(self.q_prev, q_meas) / self.Ts
        return v

    def start(self, q_meas: FloatArray, v0: FloatArray) -> None:
        # The sample before t = 0, consistent with the initial velocity v0.
        self.q_prev = self.robot.integrate(q_meas, -self.Ts * v0)


def _auto_substeps(plant: _Plant, robot: Robot, sample_time: float) -> int:
    lam = plant.stiffness(robot)
    # 2 RK4 steps per sample at least; more when smooth Coulomb friction is stiff.
    return max(2, int(math.ceil(sample_time * lam / _STIFF_STEP)))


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
) -> SimulationResult:
    """Simulate the sampled closed loop of ``controller`` on ``plant``.

    At each sample t_k = k T_s the controller sees the measured (q, v) and
    returns τ_k; the plant applies sat(τ_k) (actuator limits) until t_{k+1}.

    Plant options (each off by default):

    - ``friction=True``: viscous and Coulomb friction of the plant's URDF,
      τ_f = F_v q̇ + F_c tanh(q̇ / v_s). The tanh is a smooth Coulomb model: it
      reaches 76 % of F_c at |q̇| = v_s and 96 % at 2 v_s; ``coulomb_width``
      v_s = 0.02 rad/s by default (the arm's speeds on the paper's circle are
      0.1–0.5 rad/s). Stiction (sticking at rest) is not modelled.
    - ``torque_limits``: True for the plant's URDF ``effort`` limits, or an
      (nv,) array [N m]; the torque that acts is the saturated one.
    - ``encoder_counts``: counts per revolution per joint (e.g. the paper's
      (1 024 000, 655 360)); positions are rounded to the encoder step.
    - ``noise_std``: seeded Gaussian noise on measured positions [rad].
    - ``velocity``: "true" (the plant's q̇) or "backward_difference" of the
      measured positions at T_s (the paper's way).

    Model mismatch: pass a plant that differs from the controller's model,
    e.g. ``arm.with_payload(2.0)`` or ``arm.with_scaled_masses(1.2)``.

    Integration: RK4 with ``substeps`` steps per sample; the default picks
    enough steps that h times the friction's stiffness stays below 0.5 (at
    least 2), so halving h changes the metrics by far less than they report.

    A run that blows up (non-finite state, a joint faster than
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
        noise_std: position noise standard deviation [rad], scalar or (nv,).
        velocity: "true" or "backward_difference".
        seed: seed of the measurement noise.
        substeps: RK4 steps per sample (default: automatic).
        divergence_speed: joint speed [rad/s] taken as divergence.
        raise_on_divergence: raise SimulationDiverged instead of marking the result.
        progress: tqdm bar; None shows it when stderr is a terminal and the run
            takes more than 2 s.

    Returns:
        A :class:`~vfc_pin.SimulationResult` with one row per sample.
    """
    if not isinstance(plant, Robot):
        raise InputError(f"plant must be a vfc_pin.Robot, got {type(plant).__name__}", "plant")
    if not isinstance(controller, Controller):
        raise InputError(
            f"controller must be a vfc_pin.control.Controller, got {type(controller).__name__}", "controller"
        )
    if (controller.nq, controller.nv) != (plant.nq, plant.nv):
        raise InputError(
            f"controller is for (nq, nv) = ({controller.nq}, {controller.nv}) but the plant has "
            f"({plant.nq}, {plant.nv})",
            "controller",
        )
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
    model = _Plant(plant, friction, coulomb_width)
    if substeps is None:
        substeps = _auto_substeps(model, plant, Ts)
    elif not isinstance(substeps, (int, np.integer)) or substeps < 1:
        raise InputError(f"substeps must be an integer >= 1, got {substeps!r}", "substeps")
    h = Ts / substeps
    sensor = _Sensor(plant, encoder_counts, noise_std, velocity, seed, Ts)

    N = int(round(duration / Ts)) + 1
    nq, nv = plant.nq, plant.nv
    Q, V = np.empty((N, nq)), np.empty((N, nv))
    Qm, Vm = np.empty((N, nq)), np.empty((N, nv))
    TC, TA = np.empty((N, nv)), np.empty((N, nv))
    internals: dict[str, list[FloatArray]] = {}

    q_meas = sensor.measure_q(q)
    sensor.start(q_meas, v)
    v_meas = sensor.measure_v(q_meas, v)
    controller.reset(q_meas, v_meas)

    bar = _progress_bar(N, progress)
    diverged, t_div, reason = False, float("nan"), ""
    k = n = 0  # n: samples fully recorded
    step = controller._step
    wall0 = time.perf_counter()
    try:
        for k in range(N):
            Q[k], V[k], Qm[k], Vm[k] = q, v, q_meas, v_meas
            tau_c = step(q_meas, v_meas)
            tau = saturate(controller.tau, limits)
            TC[k], TA[k] = controller.tau_command, tau
            for name, val in controller.internals().items():
                internals.setdefault(name, []).append(np.array(val, copy=True))
            n = k + 1
            if not (np.all(np.isfinite(tau_c)) and np.all(np.isfinite(tau))):
                diverged, t_div, reason = True, k * Ts, "the controller returned a non-finite torque"
                break
            if k == N - 1:
                break
            q, v = model.rk4(q, v, tau, h, substeps)
            if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
                diverged, t_div, reason = True, (k + 1) * Ts, "the plant state became non-finite"
                break
            vmax = float(np.max(np.abs(v)))
            if vmax > divergence_speed:
                diverged, t_div = True, (k + 1) * Ts
                reason = f"joint speed {vmax:.3g} rad/s exceeds divergence_speed = {divergence_speed:g} rad/s"
                break
            sensor.q_prev = q_meas
            q_meas = sensor.measure_q(q)
            v_meas = sensor.measure_v(q_meas, v)
            if bar is not None and k % 200 == 0:
                bar.update(min(200, N - bar.n))
    except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:  # Pinocchio/Eigen failures
        diverged, t_div, reason = True, k * Ts, f"{type(exc).__name__}: {exc}"
    finally:
        if bar is not None:
            bar.close()
    result = _assemble(plant, controller, Ts, n, Q, V, Qm, Vm, TC, TA, internals, limits)
    result.info.update(
        controller=repr(controller),
        friction=bool(friction),
        coulomb_width=coulomb_width,
        encoder_counts=None if encoder_counts is None else np.asarray(encoder_counts).tolist(),
        velocity=velocity,
        noise_std=None if noise_std is None else np.asarray(noise_std).tolist(),
        seed=seed,
        substeps=int(substeps),
        wall_time=time.perf_counter() - wall0,
    )
    if diverged:
        result.diverged, result.diverged_time, result.diverged_reason = True, float(t_div), reason
        if raise_on_divergence:
            raise SimulationDiverged(float(t_div), reason)
    return result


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
    internals: dict[str, list[FloatArray]],
    limits: FloatArray | None,
) -> SimulationResult:
    """Cut the arrays to n samples and add ϑ(q), e_r, y and the distance at the true state."""
    field = controller.field
    Q, V = Q[:n], V[:n]
    theta = np.empty_like(V)
    Y = np.empty((n, plant.task_dim))
    tf = field.task_field()
    has_d = tf is not None and tf.has_attractor()
    dist = np.full(n, np.nan)
    model, data, fid, ax = plant.model, plant.data, plant.ee_frame_id, plant._axes
    for i in range(n):
        theta[i] = field._velocity(Q[i])
        pin.framesForwardKinematics(model, data, Q[i])
        Y[i] = data.oMf[fid].translation[ax]
        if has_d:
            assert tf is not None
            dist[i] = tf.distance(Y[i])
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
        internals={k: np.asarray(v[:n]) for k, v in internals.items()},
        robot_name=plant.name,
    )
