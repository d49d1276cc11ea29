"""The fastn engine's plant: the stick-slip advancer of ``stick_slip.py`` with its stages compiled.

The same scheme, step for step (see :class:`~vfc_pin.simulate.plant.Plant`):
the mode decided at each step's start, RK4 or ETDRK4 in a mode, the instant
a sliding joint stops found by the same regula falsi (the reference's own
:func:`~vfc_pin.simulate.stick_slip.locate_stop`), the same fallback and
event cap. Pinocchio's ABA and RNEA are called exactly as the reference
calls them; what runs compiled (:mod:`._kernels`) is the elementwise
arithmetic between those calls, in the reference's order of operations, on
one preallocated buffer. The rare branches (a joint at rest, a stop within a
step) stay in NumPy, as in the reference, and the mode problem is the
reference's own :func:`~vfc_pin.simulate.stick_slip.box_qp`.
"""

from __future__ import annotations

from functools import partial
from typing import Any

import numpy as np
import pinocchio as pin

from ..._checks import FloatArray
from ..plant import Plant
from ..stick_slip import Advance, break_away, etd_weights, locate_stop, locker
from . import _kernels as kn


def fused_advancer(plant: Plant) -> Advance:
    """The advancer (q, v, τ) -> (q, v, steps) of a vector-space plant without the smooth model."""
    model, data, aba, rnea = plant.model, plant.data, pin.aba, pin.rnea
    Fv, Fc, Ts, n, nv = plant.Fv, plant.Fc, plant.Ts, plant.n_fixed, plant.nv
    viscous, coulomb, etd = plant.has_viscous, plant.has_coulomb, plant.exponential
    h_step = Ts / n
    d0 = plant.d0
    W_h = np.array(plant.etd) if etd else np.zeros((11, nv))
    cmask = Fc > 0.0
    cap = 16 + 4 * nv
    lk, lkd = plant.locked_copy() if coulomb else (model, data)
    exact = plant.exact_lock
    hold = locker(plant, lk, h_step)
    B = np.zeros((kn.ROWS, nv))
    B[kn.FV], B[kn.FCOUL], B[kn.D0], B[kn.CMASK] = Fv, Fc, d0, cmask
    Bq, Bv, qs, vs, ts = B[kn.Q], B[kn.V], B[kn.QS], B[kn.VS], B[kn.TS]
    load, decide_k, rk4_stage, etd_stage, commit = kn.load, kn.decide, kn.rk4_stage, kn.etd_stage, kn.commit

    def step(h: float, exp: bool, mdl: pin.Model, dat: pin.Data, a1: FloatArray) -> int:
        """One step of length h from (B[Q], B[V]) in the mode set in B; its end in QN, VN; the stops."""
        if exp:
            W = W_h if h == h_step else np.array(etd_weights(d0, h))
            etd_stage(B, a1, 0, W)
            etd_stage(B, aba(mdl, dat, qs, vs, ts), 1, W)
            etd_stage(B, aba(mdl, dat, qs, vs, ts), 2, W)
            return int(etd_stage(B, aba(mdl, dat, qs, vs, ts), 3, W))
        rk4_stage(B, a1, 0, h)
        rk4_stage(B, aba(mdl, dat, qs, vs, ts), 1, h)
        rk4_stage(B, aba(mdl, dat, qs, vs, ts), 2, h)
        return int(rk4_stage(B, aba(mdl, dat, qs, vs, ts), 3, h))

    bits = 1 << np.arange(nv)
    zeros: dict[int, np.ndarray] = {}  # the joints at rest, by decide's bit mask

    def at_rest(key: int, tau: FloatArray) -> tuple[pin.Model, pin.Data, FloatArray, bool, bool]:
        """``decide`` of the reference where the joints of ``key`` (F_c > 0) are at rest; sets B's mode."""
        zero = zeros.get(key)
        if zero is None:
            zero = zeros[key] = (key & bits) != 0
        free, limit, still, exp = hold(zero)  # (locks the copy only if the set changed)
        B[kn.FREE] = free
        a = aba(lk, lkd, Bq, Bv, ts)  # first guess: every joint at rest sticks
        if not exact:
            a = a * free
        if kn.holds(B, rnea(model, data, Bq, Bv, a), limit):
            return lk, lkd, a, still, exp
        # Some joint at rest cannot be held: the mode problem at the acceleration level.
        v, fc = Bv.copy(), B[kn.FC].copy()
        stuck = break_away(plant, Bq.copy(), v, B[kn.TE].copy(), fc, zero)
        te = tau - fc
        B[kn.FC], B[kn.TE] = fc, te
        B[kn.TS] = te - Fv * v if viscous else te
        if not stuck.any():
            B[kn.FREE] = 1.0
            return model, data, aba(model, data, Bq, Bv, ts), False, etd
        free, _, _, exp = hold(stuck)
        B[kn.FREE] = free
        return lk, lkd, aba(lk, lkd, Bq, Bv, ts), False, exp

    def mode(key: int, tau: FloatArray) -> tuple[pin.Model, pin.Data, FloatArray, bool, bool]:
        """(model, data, q̈ at the step's start, all stuck, ETDRK4) of the mode ``decide`` found."""
        if key:
            return at_rest(key, tau)
        return model, data, aba(model, data, Bq, Bv, ts), False, etd

    def step_to(mdl: pin.Model, dat: pin.Data, a1: FloatArray, exp: bool, t: float) -> tuple[Any, Any]:
        """The state after a step of length t from (B[Q], B[V]) in the current mode (for ``locate_stop``)."""
        step(t, exp, mdl, dat, a1)
        return B[kn.QN].copy(), B[kn.VN].copy()

    def advance(q: FloatArray, v: FloatArray, tau: FloatArray) -> tuple[FloatArray, FloatArray, int]:
        status = load(B, q, v, tau, coulomb)
        if not coulomb:
            for i in range(n):
                if i:
                    decide_k(B, tau, False)
                step(h_step, etd, model, data, aba(model, data, Bq, Bv, ts))
                commit(B)
            return Bq.copy(), Bv.copy(), n
        steps = events = 0
        first = True
        for _ in range(n):
            left = h_step
            while True:
                if not first:
                    status = decide_k(B, tau, True)
                first = False
                mdl, dat, a1, still, exp = mode(status, tau)
                if still:
                    plant.events += events
                    return Bq.copy(), Bv.copy(), steps
                stops = step(left, exp, mdl, dat, a1)
                steps += 1
                if not stops:
                    commit(B)
                    break
                events += 1
                stop = B[kn.VN] * B[kn.FC] < 0.0
                if events > cap or np.any(stop & (Bv == 0.0)):  # fallback: stop at the step's end
                    B[kn.VN, stop] = 0.0
                    commit(B)
                    break
                to = partial(step_to, mdl, dat, a1, exp)
                t, B[kn.Q], B[kn.V], k = locate_stop(
                    to, Bv.copy(), B[kn.FC].copy(), left, B[kn.VN].copy(), B[kn.QN].copy()
                )
                steps += k
                left -= t
                if left <= 0.0:
                    break
        plant.events += events
        return Bq.copy(), Bv.copy(), steps

    return advance
