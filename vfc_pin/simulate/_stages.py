"""The plant's stages, compiled: the arithmetic of one RK4 or ETDRK4 step between Pinocchio's ABA calls.

The one body of the plant's integration (:func:`~vfc_pin.simulate.stick_slip.coulomb_advancer`
drives it, for every engine). A step's state and stages live in one
preallocated buffer ``B`` of (nv,) rows; the kernels return only numbers.
On a vector-space arm (nq = nv) the positions are rows of B too; on a
configuration manifold (continuous joints, nq != nv) a stage writes its
position increment into row DQ and the driver applies q ⊕ dq with
``pinocchio.integrate``.
"""

from __future__ import annotations

import numpy as np

from .._compiled import law

# Rows of the plant's buffer B (each (nv,)): the state, the stages, the friction (see coulomb_advancer).
Q, V, TE, FREE, QS, VS, TS, A1, X2, X3, X4, X5, QN, VN, FC, FV, FCOUL, D0, CMASK, DQ = range(20)
ROWS = 20
# Rows of the ETDRK4 weight table W (etd_weights' 11 arrays, in its order).
E2, WA, WB, E1, WQ, QW1, QW2, QW4, VW1, VW2, VW4 = range(11)


# --------------------------------------------------------------------------------------- the plant
@law
def load(B: np.ndarray, q: np.ndarray, v: np.ndarray, tau: np.ndarray, coulomb: bool, vs: bool) -> int:
    """Start a sample (q, v, τ) and decide its first mode if no joint with Coulomb friction is at rest.

    the mode decision of :func:`~vfc_pin.simulate.stick_slip.coulomb_advancer`:
    F_c s = F_c sign(v), te = τ − F_c s, the stage torque te − F_v v, every
    joint free; see :func:`decide`.
    """
    n = v.shape[0]
    for i in range(n):
        if vs:  # on a manifold the driver holds q (nq != nv)
            B[Q, i] = q[i]
        B[V, i] = v[i]
    return decide(B, tau, coulomb)


@law
def decide(B: np.ndarray, tau: np.ndarray, coulomb: bool) -> int:
    """:func:`load`'s mode decision at the state in B (rows Q, V).

    Sets F_c s = F_c sign(v) (0 at zero speed), te = τ − F_c s and the stage
    torque te − F_v v. Returns 0 if every joint with F_c > 0 slides (then
    FREE = 1: the free mode), else the bit mask Σ 2^i of those
    at rest, whose mode (FREE, the lock) the caller sets; ``coulomb`` False:
    no friction mode at all (returns 0).
    """
    n = tau.shape[0]
    key = 0
    for i in range(n):
        v = B[V, i]
        if coulomb:
            f = B[FCOUL, i] * np.sign(v)
            if v == 0.0 and B[CMASK, i] != 0.0:
                key += 1 << i
        else:
            f = 0.0
        B[FC, i] = f
        B[TE, i] = tau[i] - f
        B[TS, i] = B[TE, i] - B[FV, i] * v
    if key == 0:
        for i in range(n):
            B[FREE, i] = 1.0
    return key


@law
def holds(B: np.ndarray, r: np.ndarray, limit: np.ndarray) -> bool:
    """Whether every joint at rest is held: |te − RNEA(q, v, q̈)| <= the limit (F_c on them, inf elsewhere)."""
    for i in range(r.shape[0]):
        if abs(B[TE, i] - r[i]) > limit[i]:
            return False
    return True


@law
def _rk4_next(
    B: np.ndarray,
    a: np.ndarray,
    n: int,
    keep_a: int,
    keep_v: int,
    hv: float,
    hq: float,
    dq_row: int,
    vs: bool,
) -> None:
    """One inner stage of :func:`rk4_stage`: a (masked by FREE) into row ``keep_a``, then the next stage's.

    v = v + hv a (also into row ``keep_v`` unless it is −1), position
    q + hq B[dq_row] (or that increment in DQ) and torque.
    """
    for i in range(n):
        ai = a[i] * B[FREE, i]
        B[keep_a, i] = ai
        vn = B[V, i] + hv * ai
        if keep_v >= 0:
            B[keep_v, i] = vn
        if vs:
            B[QS, i] = B[Q, i] + hq * B[dq_row, i]
        else:
            B[DQ, i] = hq * B[dq_row, i]
        B[VS, i] = vn
        B[TS, i] = B[TE, i] - B[FV, i] * vn


@law
def rk4_stage(B: np.ndarray, a: np.ndarray, k: int, h: float, vs: bool) -> int:
    """Stage k (0–3) of one classical RK4 step of length h from (B[Q], B[V]), given q̈ = a of stage k.

    v₂ = v + h/2 a₁, v₃ = v + h/2 a₂, v₄ = v + h a₃, q_end = q + h/6 (v + 2v₂ + 2v₃ + v₄),
    v_end = v + h/6 (a₁ + 2a₂ + 2a₃ + a₄) (the oracle: ``tests/oracles.py``). Stages 0–2
    write the next stage's (q, v, torque) into rows QS, VS, TS; stage 3 writes
    the step's end into QN, VN and returns how many sliding joints' speed
    changed sign (v_end F_c s < 0), the others 0.
    The acceleration is masked by FREE (the stuck joints' q̈ = 0). Not
    ``vs``: the positions are increments in row DQ instead (QS: q ⊕ DQ; QN: q ⊕ DQ).
    """
    n = a.shape[0]
    hh = 0.5 * h
    if k == 0:  # a1; v2 = v + h/2 a1 (kept in X2), from q by h/2 v
        _rk4_next(B, a, n, A1, X2, hh, hh, V, vs)
        return 0
    if k == 1:  # a2 (in X4); v3 = v + h/2 a2 (kept in X3), from q by h/2 v2
        _rk4_next(B, a, n, X4, X3, hh, hh, X2, vs)
        return 0
    if k == 2:  # a3 (in X5); v4 = v + h a3, from q by h v3
        _rk4_next(B, a, n, X5, -1, h, h, X3, vs)
        return 0
    h6 = h / 6.0
    stops = 0
    for i in range(n):
        a4 = a[i] * B[FREE, i]
        v4 = B[VS, i]
        dq = h6 * (B[V, i] + v4 + 2.0 * (B[X2, i] + B[X3, i]))
        if vs:
            B[QN, i] = B[Q, i] + dq
        else:
            B[DQ, i] = dq
        vn = B[V, i] + h6 * (B[A1, i] + a4 + 2.0 * (B[X4, i] + B[X5, i]))
        B[VN, i] = vn
        if vn * B[FC, i] < 0.0:
            stops += 1
    return stops


@law
def etd_stage(B: np.ndarray, a: np.ndarray, k: int, W: np.ndarray, vs: bool) -> int:
    """Stage k (0–3) of one ETDRK4 step (weights W: ``etd_weights``) from (B[Q], B[V]); as :func:`rk4_stage`.

    Cox & Matthews' scheme on q̇ = v, v̇ = −d0 v + n (the oracle: ``tests/oracles.py``),
    term by term: n1 = a1 + d0 v, then the stages a, b, c.
    Not ``vs``: increments in row DQ, from q, except stage c's, from q_a
    (the driver keeps q_a = q ⊕ the stage-a increment).
    """
    n = a.shape[0]
    if k == 0:
        for i in range(n):
            d0, v = B[D0, i], B[V, i]
            n1 = a[i] * B[FREE, i] + d0 * v
            B[A1, i] = n1
            Av, ev = W[WA, i] * v, W[E2, i] * v
            va = ev + W[WA, i] * n1
            if vs:
                qa = B[Q, i] + (Av + W[WB, i] * n1)
                B[X2, i] = qa
                B[QS, i] = qa
            else:
                B[DQ, i] = Av + W[WB, i] * n1
            B[X3, i] = va
            B[VS, i] = va
            B[TS, i] = B[TE, i] - B[FV, i] * va
        return 0
    if k == 1:
        for i in range(n):
            d0, v = B[D0, i], B[V, i]
            va = B[X3, i]
            na = a[i] * B[FREE, i] + d0 * va
            B[X4, i] = na
            Av, ev = W[WA, i] * v, W[E2, i] * v
            vb = ev + W[WA, i] * na
            if vs:
                B[QS, i] = B[Q, i] + (Av + W[WB, i] * na)
            else:
                B[DQ, i] = Av + W[WB, i] * na
            B[VS, i] = vb
            B[TS, i] = B[TE, i] - B[FV, i] * vb
        return 0
    if k == 2:
        for i in range(n):
            d0 = B[D0, i]
            vb = B[VS, i]
            nb = a[i] * B[FREE, i] + d0 * vb
            B[X5, i] = nb
            m = 2.0 * nb - B[A1, i]
            va = B[X3, i]
            vc = W[E2, i] * va + W[WA, i] * m
            if vs:
                B[QS, i] = B[X2, i] + (W[WA, i] * va + W[WB, i] * m)
            else:
                B[DQ, i] = W[WA, i] * va + W[WB, i] * m
            B[VS, i] = vc
            B[TS, i] = B[TE, i] - B[FV, i] * vc
        return 0
    stops = 0
    for i in range(n):
        d0, v = B[D0, i], B[V, i]
        nc = a[i] * B[FREE, i] + d0 * B[VS, i]
        n1 = B[A1, i]
        s = B[X4, i] + B[X5, i]
        dq = W[WQ, i] * v + (W[QW1, i] * n1 + W[QW2, i] * s + W[QW4, i] * nc)
        if vs:
            B[QN, i] = B[Q, i] + dq
        else:
            B[DQ, i] = dq
        vn = W[E1, i] * v + (W[VW1, i] * n1 + W[VW2, i] * s + W[VW4, i] * nc)
        B[VN, i] = vn
        if vn * B[FC, i] < 0.0:
            stops += 1
    return stops


@law
def commit(B: np.ndarray, vs: bool) -> None:
    """The step's end becomes the state: rows QN, VN into Q, V (V only, off a vector space)."""
    for i in range(B.shape[1]):
        if vs:
            B[Q, i] = B[QN, i]
        B[V, i] = B[VN, i]
