"""The reference closed loop: the controller's own ``step``, the plant, the sensors, sample by sample.

This is the loop every other engine is tested against. It asks the
controller only for its public interface: ``step(q, v)`` (the law), and,
after each step, the declared attributes ``tau_command`` (the torque before
saturation) and ``desired_velocity`` (ϑ at the measured q) and
``internals()``. An attribute that a controller does not refresh is not
used: the torque it returned stands for the command.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._checks import FloatArray
from ..control.base import Controller
from ..control.saturation import apply_limits
from ..exceptions import InputError
from .sensors import Sensors

Advance = Callable[[FloatArray, FloatArray, FloatArray], tuple[FloatArray, FloatArray, int]]


@dataclass
class Trace:
    """What a loop recorded: the first ``n`` rows of each array, and how the run ended.

    Attributes:
        Q, V: true state at each sample, (N, nq) [rad], (N, nv) [rad/s].
        Qm, Vm: what the controller saw.
        TC, TA: commanded and applied torque [N m].
        TH: ϑ at the true q [rad/s] when the loop has it (exact sensors), else None.
        Y: y(q) at the true q [m] when the loop has it, else None (the recorder computes both).
        internals: the controller's internals per sample.
        n: samples fully recorded.
    """

    Q: FloatArray
    V: FloatArray
    Qm: FloatArray
    Vm: FloatArray
    TC: FloatArray
    TA: FloatArray
    TH: FloatArray | None = None
    Y: FloatArray | None = None
    internals: dict[str, FloatArray] = field(default_factory=dict)
    n: int = 0
    diverged: bool = False
    t_div: float = math.nan
    reason: str = ""
    rk4_steps: int = 0
    max_substeps: int = 0

    def stop(self, t: float, reason: str) -> None:
        """Mark the run as blown up at time t [s]."""
        self.diverged, self.t_div, self.reason = True, t, reason


def too_fast(vmax: float, divergence_speed: float) -> str:
    """The divergence reason for a joint speed above the threshold."""
    return f"joint speed {vmax:.3g} rad/s exceeds divergence_speed = {divergence_speed:g} rad/s"


def blown_up(q: FloatArray, v: FloatArray, divergence_speed: float) -> str | None:
    """Why the plant's state (q [rad], v [rad/s]) is a blow-up (non-finite, or a joint too fast), or None."""
    if not (np.isfinite(q).all() and np.isfinite(v).all()):
        return "the plant state became non-finite"
    vmax = float(np.max(np.abs(v)))
    if vmax > divergence_speed:
        return too_fast(vmax, divergence_speed)
    return None


def saturation(limits: FloatArray | None) -> Callable[[FloatArray], FloatArray]:
    """The plant's actuator limits as a function τ ↦ sat(τ) (identity without limits)."""
    return lambda tau: apply_limits(tau, limits)


def actuator_lag(T_a: float, Ts: float) -> Callable[[FloatArray], FloatArray]:
    """A first-order actuator T_a τ̇_a = τ − τ_a as a function τ_k ↦ the torque that acts over sample k.

    Under the command τ_k held over [t_k, t_k + T_s) the lag is solved
    exactly, τ_a(t_k + s) = τ_k + (τ_a,k − τ_k) e^(−s/T_a), and its state
    advances to τ_a,k+1 = τ_k + (τ_a,k − τ_k) e^(−T_s/T_a). The plant's RK4
    holds one torque per sample, so it gets the sample's mean of that
    exponential, τ_k + (τ_a,k − τ_k) (T_a/T_s)(1 − e^(−T_s/T_a)), which
    carries exactly its impulse over the sample. The first call starts the
    state at τ_0 (the actuator already delivers the first command).
    """
    decay = math.exp(-Ts / T_a)
    mean = T_a / Ts * (1.0 - decay)
    state: list[FloatArray] = []

    def lag(tau: FloatArray) -> FloatArray:
        if not state:
            state.append(tau)
        d = state[0] - tau
        state[0] = tau + decay * d
        return tau + mean * d

    return lag


def run_reference(
    controller: Controller,
    advance: Advance,
    sensors: Sensors,
    q: FloatArray,
    v: FloatArray,
    q_meas: FloatArray,
    v_meas: FloatArray,
    N: int,
    Ts: float,
    limits: FloatArray | None,
    divergence_speed: float,
    reuse_theta: bool,
    bar: Any,
    disturbance: Callable[[float], Any] | None = None,
    lag: Callable[[FloatArray], FloatArray] | None = None,
) -> Trace:
    """Run the samples k = 0 … N − 1 of a reset controller from the true (q, v) and first measurement.

    The plant blowing up (a non-finite state, a joint faster than
    ``divergence_speed``, or Pinocchio failing inside the plant's integration)
    stops the run and is recorded; an exception raised by the controller (the
    user's code) propagates unchanged, and so does one raised by
    ``disturbance``. ``lag`` (:func:`actuator_lag`) turns the saturated command
    into the torque that acts; ``disturbance(t_k)``, an external (nv,) torque
    [N m] held over the sample, is added to it on the plant only (the recorded
    ``tau`` is the actuator's).
    """
    nq, nv = q.shape[0], v.shape[0]
    tr = Trace(
        np.empty((N, nq)),
        np.empty((N, nv)),
        np.empty((N, nq)),
        np.empty((N, nv)),
        np.empty((N, nv)),
        np.empty((N, nv)),
    )
    TH = np.empty((N, nv)) if reuse_theta else None
    sat, measure, step = saturation(limits), sensors.measure, controller.step
    isfinite, speed2 = math.isfinite, divergence_speed**2
    Q, V, QM, VM, TC, TA = tr.Q, tr.V, tr.Qm, tr.Vm, tr.TC, tr.TA
    internals: dict[str, FloatArray] = {}
    rows: list[tuple[FloatArray, Any]] = []  # (buffer, name) of each internal signal
    rk4_steps = max_substeps = 0
    for k in range(N):
        Q[k], V[k], QM[k], VM[k] = q, v, q_meas, v_meas
        old_command, old_theta = controller.tau_command, controller.desired_velocity
        tau_r = np.asarray(step(q_meas, v_meas), dtype=float)
        if tau_r.shape != (nv,):
            raise InputError(
                f"the controller returned a torque of shape {tau_r.shape} at t = {k * Ts:g} s, "
                f"expected ({nv},)",
                "controller",
            )
        tau_c = controller.tau_command if controller.tau_command is not old_command else tau_r
        tau = sat(tau_r)
        if lag is not None:
            tau = lag(tau)
        TC[k], TA[k] = tau_c, tau
        values = controller.internals()
        if k == 0:
            internals = {name: np.empty((N,) + np.shape(val)) for name, val in values.items()}
            rows = [(buf, name) for name, buf in internals.items()]
            if TH is not None:
                TH = _theta_buffer(controller, old_theta, q, N)
        try:
            if len(values) != len(rows):
                raise KeyError
            for buf, name in rows:
                buf[k] = values[name]
        except (KeyError, ValueError, TypeError):
            raise InputError(
                f"controller.internals() changed at t = {k * Ts:g} s: it returned "
                f"{ {name: np.shape(val) for name, val in values.items()} }, expected the names and shapes "
                f"of the first sample, { {name: buf.shape[1:] for name, buf in internals.items()} }",
                "controller",
            ) from None
        if TH is not None:
            if controller.desired_velocity is old_theta:
                TH = None  # the controller did not refresh ϑ: the recorder computes it
            else:
                TH[k] = controller.desired_velocity
        tr.n = k + 1
        # x·x is finite exactly when x is (its terms are >= 0, so no inf − inf), short of overflow
        tc, ta = TC[k], TA[k]
        if not isfinite(tc.dot(tc) + ta.dot(ta)) and not (np.isfinite(tc).all() and np.isfinite(ta).all()):
            tr.stop(k * Ts, "the controller returned a non-finite torque")
            break
        if k == N - 1:
            break
        if disturbance is not None:
            tau = tau + disturbance_torque(disturbance, k * Ts, nv)
        try:
            q, v, ns = advance(q, v, tau)
        except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:  # Pinocchio failing on the plant
            tr.stop((k + 1) * Ts, f"the plant's integration failed: {type(exc).__name__}: {exc}")
            break
        rk4_steps += ns
        if ns > max_substeps:
            max_substeps = ns
        if not (v.dot(v) <= speed2 and isfinite(q.dot(q))):  # |v|² <= speed² implies all finite
            why = blown_up(q, v, divergence_speed)
            if why is not None:
                tr.stop((k + 1) * Ts, why)
                break
        sensors.q_prev = q_meas
        q_meas, v_meas = measure(q, v)
        if bar is not None and k % 200 == 0:
            bar.update(min(200, N - bar.n))
    tr.rk4_steps, tr.max_substeps = rk4_steps, max_substeps
    tr.TH, tr.internals = TH, internals
    return tr


def disturbance_torque(disturbance: Callable[[float], Any], t: float, nv: int) -> FloatArray:
    """disturbance(t) checked: a finite (nv,) torque [N m]."""
    out = disturbance(t)
    try:
        d = np.asarray(out, dtype=float)
    except (TypeError, ValueError):
        d = np.full(0, np.nan)
    if d.shape != (nv,) or not np.isfinite(d).all():
        raise InputError(
            f"disturbance(t) must return a finite ({nv},) torque [N m], got {out!r} at t = {t:g} s",
            "disturbance",
        )
    return d


def _theta_buffer(controller: Controller, old: Any, q: FloatArray, N: int) -> FloatArray | None:
    """A buffer for ϑ(q) if the controller's ``desired_velocity`` after its first step is ϑ(q), else None.

    With exact sensors the controller saw the true q, so its declared
    ``desired_velocity`` is the recorder's ϑ(q) and need not be recomputed; it
    is checked once against the field itself.
    """
    th = controller.desired_velocity
    if (
        not getattr(controller, "desired_velocity_is_field", True)
        or th is old
        or np.shape(th) != (controller.nv,)
    ):
        return None
    th = np.asarray(th, dtype=float)
    if not np.allclose(th, controller.field.velocity(q), rtol=1e-9, atol=1e-12):
        return None
    return np.empty((N, controller.nv))
