"""The fastn engine's loop: :func:`~vfc_pin.simulate.loop.run_reference` for the fused controller."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..._checks import FloatArray
from ...control.base import Kernel
from ...control.saturation import clip_into
from ..loop import Advance, Trace, blown_up, disturbance_torque
from ..sensors import Sensors


def run_fastn(
    ctrl: Kernel,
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
    bar: Any,
    disturbance: Callable[[float], Any] | None = None,
    lag: Callable[[FloatArray], FloatArray] | None = None,
) -> Trace:
    """The samples k = 0 … N − 1, as the reference loop runs them (same records and divergence rules).

    The controller's whole sample is its kernel's buffer, recorded with one
    copy; its torque saturated at the plant's ``limits`` is the one applied.
    An exception from the user's code (a field, ``disturbance``) propagates,
    as in the reference loop; ``lag`` and ``disturbance`` act as there
    (:func:`~vfc_pin.simulate.loop.run_reference`).
    """
    nq, nv = q.shape[0], v.shape[0]
    C = ctrl.C
    Q, V, QM, VM = np.empty((N, nq)), np.empty((N, nv)), np.empty((N, nq)), np.empty((N, nv))
    R, TA = np.empty((N,) + C.shape), np.empty((N, nv))
    tr = Trace(Q, V, QM, VM, Q, TA)  # TC set below from R
    measure, step, tau = sensors.measure, ctrl.sample, C[ctrl.tau]
    has_limits, lim = limits is not None, np.full(nv, np.inf) if limits is None else limits
    isfinite, speed2 = math.isfinite, divergence_speed**2
    rk4_steps = max_substeps = 0
    n = 0
    for k in range(N):
        Q[k], V[k], QM[k], VM[k] = q, v, q_meas, v_meas
        code = step(q_meas, v_meas)
        R[k] = C
        applied = TA[k]
        finite = clip_into(tau, lim, has_limits, applied)
        if lag is not None:
            applied[:] = lag(applied.copy())  # (the lag keeps its argument: a copy, not the record's row)
            finite = finite and bool(np.isfinite(applied).all())
        n = k + 1
        if code & 2 or not finite:
            tr.stop(k * Ts, "the controller returned a non-finite torque")
            break
        if k == N - 1:
            break
        acting = applied if disturbance is None else applied + disturbance_torque(disturbance, k * Ts, nv)
        try:
            q, v, ns = advance(q, v, acting)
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
    tr.n = n
    tr.Q, tr.V, tr.Qm, tr.Vm = Q[:n], V[:n], QM[:n], VM[:n]
    tr.TC, tr.TA = R[:n, ctrl.tau_command], TA[:n]
    # ϑ at the true q only if the controller saw it, and its ϑ is its field's (not a tracker's ϑ_t: −1)
    tr.TH = R[:n, ctrl.theta] if sensors.exact and ctrl.theta >= 0 else None
    tr.internals = {name: _column(R[:n], row) for name, row in zip(ctrl.names, ctrl.rows, strict=True)}
    tr.rk4_steps, tr.max_substeps = rk4_steps, max_substeps
    return tr


def _column(R: FloatArray, row: int | tuple[int, int]) -> FloatArray:
    """The records of one internal signal: a whole row of the buffer, or (row, width) its first entries."""
    if isinstance(row, tuple):
        return R[:, row[0], : row[1]]
    return R[:, row]
