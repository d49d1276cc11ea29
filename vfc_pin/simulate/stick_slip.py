"""Stick-slip integration: the event-by-event advancer of the plant, ETDRK4 and the mode problem.

:class:`~vfc_pin.simulate.plant.Plant` holds the arm, its friction and the
step rule; this module integrates the ``"coulomb"`` model over one sample:
RK4 (or ETDRK4, :func:`etd_weights`, where the viscous rates are stiff)
between events, a stuck joint locked, the instant a sliding joint stops found
by regula falsi, and the stick/slip decision at zero speed by the box QP of
:func:`box_qp`. The accuracy and the reasons for this scheme are in
:class:`~vfc_pin.simulate.plant.Plant`'s docstring.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .._checks import FloatArray
from .._linalg import symmetric_from_upper

if TYPE_CHECKING:
    from .plant import Plant

Advance = Callable[[FloatArray, FloatArray, FloatArray], tuple[FloatArray, FloatArray, int]]
#: a stuck set's mode: (free joints as 1.0, holding limits, all stuck, ETDRK4 needed)
Mode = tuple[FloatArray, FloatArray, bool, bool]

#: RK4 steps are chosen so that h · (friction stiffness) stays below this
_STIFF_STEP = 0.5
#: regula falsi iterations allowed to find the instant a joint stops
_LOCATE_ITERATIONS = 12
#: ... and the speed, relative to the joint's speed at the step's start, taken as zero
_LOCATE_TOL = 1e-13


def _phi(x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """φ1..φ4 of x <= 0 elementwise: φ_k(x) = Σ_j x^j / (j + k)! (Taylor for |x| < 1, closed forms beyond)."""
    small = np.abs(x) < 1.0
    xs = np.where(small, x, 0.0)
    xl = np.where(small, -1.0, x)  # |xl| >= 1: the closed forms do not cancel there
    p4 = np.zeros_like(x)
    for j in range(17, -1, -1):  # Horner
        p4 = p4 * xs + 1.0 / math.factorial(j + 4)
    e = np.expm1(xl)
    p4 = np.where(small, p4, (e - xl - xl * xl / 2.0 - xl**3 / 6.0) / xl**4)
    p3 = np.where(small, xs * p4 + 1.0 / 6.0, (e - xl - xl * xl / 2.0) / xl**3)  # φ_k = x φ_{k+1} + 1/k!
    p2 = np.where(small, xs * p3 + 0.5, (e - xl) / xl**2)
    p1 = np.where(small, xs * p2 + 1.0, e / xl)
    return p1, p2, p3, p4


def etd_weights(d: FloatArray, h: float) -> tuple[FloatArray, ...]:
    """The weights of ETDRK4 on the linear part of (q, q̇): q̇ = v, v̇ = −d v + n, over a step h.

    Cox & Matthews' ETDRK4 ("Exponential time differencing for stiff
    systems", J. Comput. Phys. 176, 2002) with the linear operator
    L = [[0, I], [0, −diag(d)]] (d >= 0 per joint); its φ-functions are
    φ_k(hL) = [[1/k!, h φ_{k+1}(z)], [0, φ_k(z)]] at z = −h d. Returns
    (e^{z/2}, (h/2) φ1(z/2), (h/2)² φ2(z/2), e^z, h φ1, the three weights of n
    in q: h²(φ2 − 3φ3 + 4φ4), h²(2φ3 − 4φ4), h²(4φ4 − φ3), and in v:
    h(φ1 − 3φ2 + 4φ3), h(2φ2 − 4φ3), h(4φ3 − φ2)), the φ at z unless marked.
    """
    z = -h * d
    a1, a2, _, _ = _phi(0.5 * z)
    p1, p2, p3, p4 = _phi(z)
    hh = 0.5 * h
    return (
        np.exp(0.5 * z),
        hh * a1,
        hh * hh * a2,
        np.exp(z),
        h * p1,
        h * h * (p2 - 3.0 * p3 + 4.0 * p4),
        h * h * (2.0 * p3 - 4.0 * p4),
        h * h * (4.0 * p4 - p3),
        h * (p1 - 3.0 * p2 + 4.0 * p3),
        h * (2.0 * p2 - 4.0 * p3),
        h * (4.0 * p3 - p2),
    )


def box_qp(A: FloatArray, b: FloatArray, c: FloatArray) -> FloatArray:
    """The exact minimiser of ½ fᵀ A f − bᵀ f subject to |f_i| <= c_i (A symmetric positive definite).

    A primal active-set method (Nocedal & Wright, *Numerical Optimization*,
    Alg. 16.3) started at f = 0: each iteration solves the equality problem
    on the free indices, steps to the first bound in the way, or, at the
    subspace minimum, releases the bound with the most wrong-signed
    multiplier. It ends, in at most a few iterations for the n <= 7 here, at
    the unique solution (exact to rounding, unlike projected Gauss-Seidel).

    Returns:
        f (n,), with f_i = ±c_i exactly where the bound is active.
    """
    n = b.shape[0]
    f = np.zeros(n)
    bound = np.zeros(n)  # −1, +1: f_i at −c_i or +c_i; 0: free
    for _ in range(10 * n + 10):
        free = bound == 0.0
        if free.any():
            F = np.flatnonzero(free)
            target = np.linalg.solve(A[np.ix_(F, F)], b[F] - A[F] @ (f * ~free))
            p = target - f[F]
            with np.errstate(divide="ignore", invalid="ignore"):
                room = np.where(p > 0, (c[F] - f[F]) / p, np.where(p < 0, (-c[F] - f[F]) / p, np.inf))
            k = int(np.argmin(room))
            if room[k] < 1.0:  # a bound is in the way: stop on it
                f[F] += room[k] * p
                j = F[k]
                bound[j] = 1.0 if p[k] > 0 else -1.0
                f[j] = bound[j] * c[j]
                continue
            f[F] = target
        wrong = (A @ f - b) * bound  # > 0: the bound pushes the wrong way (the joint would not slide)
        j = int(np.argmax(wrong))
        if wrong[j] <= 0.0:
            return f
        bound[j] = 0.0
    return f  # not reached for positive definite A (kept finite for safety)


def locate_stop(
    step_to: Callable[[float], tuple[FloatArray, FloatArray]],
    v: FloatArray,
    fc: FloatArray,
    hi: float,
    v_hi: FloatArray,
    q_hi: FloatArray,
) -> tuple[float, FloatArray, FloatArray, int]:
    """The first instant t in (0, hi] where a sliding joint stops, by regula falsi (Illinois).

    ``step_to(t)`` is the state (q, v) after a step of length t from the
    step's start, where the speed is ``v`` and F_c s = ``fc``; (q_hi, v_hi)
    is the state at ``hi``, where some sliding joint's speed has changed
    sign. Each joint's stop is found to a speed of 1e-13 × its speed at the
    start; if another joint stopped earlier, the search moves to it.

    Returns t, the state there (that joint's speed set to 0) and the steps taken.
    """
    count_steps = 0
    while True:
        g_end = v_hi * fc  # < 0: crossed zero (in units of power)
        i = int(np.argmin(g_end / np.where(fc != 0.0, np.abs(v * fc) + 1e-300, 1.0)))
        s = math.copysign(1.0, fc[i])
        lo, glo, ghi = 0.0, s * v[i], s * v_hi[i]
        tol = _LOCATE_TOL * glo
        t, qt, vt, side = hi, q_hi, v_hi, 0
        for _ in range(_LOCATE_ITERATIONS):
            t = lo + (hi - lo) * (glo / (glo - ghi))
            qt, vt = step_to(t)
            count_steps += 1
            g = s * vt[i]
            if abs(g) <= tol:
                break
            if g > 0.0:
                lo, glo = t, g
                if side == 1:
                    ghi *= 0.5
                side = 1
            else:
                hi, ghi = t, g
                if side == -1:
                    glo *= 0.5
                side = -1
        vt = vt.copy()
        vt[i] = 0.0
        earlier = vt * fc < 0.0  # another joint stopped before t: find that one
        if not earlier.any():
            return t, qt, vt, count_steps
        hi, v_hi, q_hi = t, vt, qt


def break_away(
    plant: Plant, q: FloatArray, v: FloatArray, te: FloatArray, fc: FloatArray, zero: NDArray[np.bool_]
) -> NDArray[np.bool_]:
    """The stick/slip decision at rest, when the first guess (all of ``zero`` stick) fails: the stuck joints.

    The mode problem at the acceleration level (see :class:`~vfc_pin.simulate.plant.Plant`):
    q̈_free = ABA(q, v, te − F_v v), and the friction torques on the joints at
    rest Z solve :func:`box_qp` with A = (M⁻¹)_ZZ. A joint whose friction
    reaches ±F_c slides: its F_c s is written into ``fc`` (in place), the
    others stay stuck (0 there).
    """
    model, data, Fv, Fc = plant.model, plant.data, plant.Fv, plant.Fc
    a_free = pin.aba(model, data, q, v, te - Fv * v if plant.has_viscous else te)
    Minv = symmetric_from_upper(pin.computeMinverse(model, data, q))
    Z = np.flatnonzero(zero)
    f = box_qp(Minv[np.ix_(Z, Z)], a_free[Z], Fc[Z])
    slides = np.abs(f) >= Fc[Z]
    fc[Z] = np.where(slides, f, 0.0)
    stuck = zero.copy()
    stuck[Z] = ~slides
    return stuck


def locker(plant: Plant, lk: pin.Model, h_step: float) -> Callable[[NDArray[np.bool_]], Mode]:
    """``hold(stuck)``: lock the ``stuck`` joints in the locked copy ``lk`` (its armature), cached by mode.

    ``hold`` returns (the free joints as 1.0, F_c on the stuck ones and inf
    elsewhere, whether all are stuck, whether the free joints' viscous rates
    need ETDRK4 at the regular step ``h_step``), and sets ``lk.armature`` only
    when the stuck set changes.
    """
    Fc, etd, arm0, lock_arm = plant.Fc, plant.exponential, plant.armature, plant.lock_armature
    rates = plant.Fv * plant.minv_diag  # each joint's viscous rate bound [1/s]
    modes: dict[bytes, tuple[FloatArray, FloatArray, bool, bool, FloatArray]] = {}
    held = [np.zeros(plant.nv, dtype=bool).tobytes()]  # the stuck joints the locked copy holds now

    def hold(stuck: NDArray[np.bool_]) -> Mode:
        key = stuck.tobytes()
        mode = modes.get(key)
        if mode is None:  # plain RK4 suffices if the free joints' viscous rates allow it
            free = (~stuck).astype(float)
            mode = modes[key] = (
                free,
                np.where(stuck, Fc, np.inf),
                bool(stuck.all()),
                etd and h_step * float(rates @ free) > _STIFF_STEP,
                arm0 + np.where(stuck, lock_arm, 0.0),
            )
        if held[0] != key:
            lk.armature = mode[4]
            held[0] = key
        return mode[0], mode[1], mode[2], mode[3]

    return hold


def coulomb_advancer(plant: Plant) -> Advance:
    """The plant's advancer with stick and slip, event by event (see :class:`~vfc_pin.simulate.plant.Plant`).

    The one body of the plant's integration, for every engine: the mode
    decided at each step's start, RK4 (or ETDRK4 where the viscous rates are
    stiff) in a mode, the instant a sliding joint stops found by
    :func:`locate_stop`, the mode problem at rest by :func:`break_away`, an
    event cap with a fallback. Pinocchio's ABA and RNEA are called here; the
    arithmetic between them is the compiled stages of :mod:`._stages`, on one
    preallocated buffer. Without Coulomb friction (none, or viscous only) it
    is plain RK4 or ETDRK4. On a configuration manifold (nq != nv) the
    positions are updated as q ⊕ dq (``pinocchio.integrate``). Binds
    everything once (the hot path of the simulator) and sets
    ``plant._acceleration``, the mode's q̈ that ``Plant.acceleration`` reports.
    """
    from . import _stages as kn

    model, data, aba, rnea, integrate = plant.model, plant.data, pin.aba, pin.rnea, pin.integrate
    Fv, Fc, Ts, n, nv = plant.Fv, plant.Fc, plant.Ts, plant.n_fixed, plant.nv
    viscous, coulomb, etd = plant.has_viscous, plant.has_coulomb, plant.exponential
    vs = plant.vector_space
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
    Bv, vs_, ts, dq = B[kn.V], B[kn.VS], B[kn.TS], B[kn.DQ]
    load, decide_k, rk4_stage, etd_stage, commit = kn.load, kn.decide, kn.rk4_stage, kn.etd_stage, kn.commit
    # the positions: rows of B on a vector space, else the driver's arrays (q, its stage, q_a, the step's end)
    P: dict[str, FloatArray] = {"q": B[kn.Q], "qs": B[kn.QS], "qn": B[kn.QN]}

    def stage_q(base: FloatArray) -> FloatArray:
        """The stage's position: row QS, or base ⊕ DQ off a vector space."""
        if vs:
            return P["qs"]
        P["qs"] = qs = integrate(model, base, dq)
        return qs

    def step(h: float, exp: bool, mdl: pin.Model, dat: pin.Data, a1: FloatArray) -> int:
        """One step of length h from (q, B[V]) in the mode set in B; its end in (qn, VN); the stops."""
        q = P["q"]
        if exp:
            W = W_h if h == h_step else np.array(etd_weights(d0, h))
            etd_stage(B, a1, 0, W, vs)
            qa = stage_q(q)
            etd_stage(B, aba(mdl, dat, qa, vs_, ts), 1, W, vs)
            etd_stage(B, aba(mdl, dat, stage_q(q), vs_, ts), 2, W, vs)
            stops = int(etd_stage(B, aba(mdl, dat, stage_q(qa), vs_, ts), 3, W, vs))
        else:
            rk4_stage(B, a1, 0, h, vs)
            rk4_stage(B, aba(mdl, dat, stage_q(q), vs_, ts), 1, h, vs)
            rk4_stage(B, aba(mdl, dat, stage_q(q), vs_, ts), 2, h, vs)
            stops = int(rk4_stage(B, aba(mdl, dat, stage_q(q), vs_, ts), 3, h, vs))
        if not vs:
            P["qn"] = integrate(model, q, dq)
        return stops

    def done() -> None:
        """The step's end becomes the state."""
        commit(B, vs)
        if not vs:
            P["q"] = P["qn"]

    bits = 1 << np.arange(nv)
    zeros: dict[int, np.ndarray] = {}  # the joints at rest, by decide's bit mask

    def at_rest(key: int, tau: FloatArray) -> tuple[pin.Model, pin.Data, FloatArray, bool, bool]:
        """The mode where the joints of ``key`` (F_c > 0) are at rest: stuck, unless the box QP says not."""
        q = P["q"]
        zero = zeros.get(key)
        if zero is None:
            zero = zeros[key] = (key & bits) != 0
        free, limit, still, exp = hold(zero)  # (locks the copy only if the set changed)
        B[kn.FREE] = free
        a = aba(lk, lkd, q, Bv, ts)  # first guess: every joint at rest sticks
        if not exact:
            a = a * free
        if kn.holds(B, rnea(model, data, q, Bv, a), limit):
            return lk, lkd, a, still, exp
        # Some joint at rest cannot be held: the mode problem at the acceleration level.
        v, fc = Bv.copy(), B[kn.FC].copy()
        stuck = break_away(plant, q.copy(), v, B[kn.TE].copy(), fc, zero)
        te = tau - fc
        B[kn.FC], B[kn.TE] = fc, te
        B[kn.TS] = te - Fv * v if viscous else te
        if not stuck.any():
            B[kn.FREE] = 1.0
            return model, data, aba(model, data, q, Bv, ts), False, etd
        free, _, _, exp = hold(stuck)
        B[kn.FREE] = free
        return lk, lkd, aba(lk, lkd, q, Bv, ts), False, exp

    def mode(key: int, tau: FloatArray) -> tuple[pin.Model, pin.Data, FloatArray, bool, bool]:
        """(model, data, q̈ at the step's start, all stuck, ETDRK4) of the mode ``decide`` found."""
        if key:
            return at_rest(key, tau)
        return model, data, aba(model, data, P["q"], Bv, ts), False, etd

    def step_to(mdl: pin.Model, dat: pin.Data, a1: FloatArray, exp: bool, t: float) -> tuple[Any, Any]:
        """The state after a step of length t from (q, B[V]) in the current mode (for ``locate_stop``)."""
        step(t, exp, mdl, dat, a1)
        return P["qn"].copy(), B[kn.VN].copy()

    def start(q: FloatArray, v: FloatArray, tau: FloatArray) -> int:
        status = load(B, q, v, tau, coulomb, vs)
        if not vs:
            P["q"] = q
        return int(status)

    def first_acceleration(q: FloatArray, v: FloatArray, tau: FloatArray) -> FloatArray:
        return np.array(mode(start(q, v, tau), tau)[2])

    plant._acceleration = first_acceleration

    def advance(q: FloatArray, v: FloatArray, tau: FloatArray) -> tuple[FloatArray, FloatArray, int]:
        status = start(q, v, tau)
        if not coulomb:
            for i in range(n):
                if i:
                    decide_k(B, tau, False)
                step(h_step, etd, model, data, aba(model, data, P["q"], Bv, ts))
                done()
            return P["q"].copy(), Bv.copy(), n
        steps = events = 0
        first = True
        for _ in range(n):
            left = h_step
            while True:
                if not first:
                    status = decide_k(B, tau, True)
                first = False
                mdl, dat, a1, still, exp = mode(status, tau)
                if still:  # every joint stuck: nothing moves until τ changes
                    plant.events += events
                    return P["q"].copy(), Bv.copy(), steps
                stops = step(left, exp, mdl, dat, a1)
                steps += 1
                if not stops:
                    done()
                    break
                events += 1
                stop = B[kn.VN] * B[kn.FC] < 0.0
                if events > cap or np.any(stop & (Bv == 0.0)):  # fallback: stop at the step's end
                    B[kn.VN, stop] = 0.0
                    done()
                    break
                to = partial(step_to, mdl, dat, a1, exp)
                t, qt, B[kn.V], k = locate_stop(
                    to, Bv.copy(), B[kn.FC].copy(), left, B[kn.VN].copy(), P["qn"].copy()
                )
                if vs:
                    B[kn.Q] = qt
                else:
                    P["q"] = qt
                steps += k
                left -= t
                if left <= 0.0:
                    break
        plant.events += events
        return P["q"].copy(), Bv.copy(), steps

    return advance
