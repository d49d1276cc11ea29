"""The fastn engine's compiled kernels (numba): the arithmetic between Pinocchio's calls, fused.

Each kernel mirrors, operation by operation and in the same order, the
NumPy expressions of the reference it stands for (named in its docstring),
so that the elementwise parts give the same bits; the matrix products and
inverses are written as loops and agree to rounding. Kernels take
preallocated float64 buffers and return only numbers: a numba call costs
about 0.1 µs per array argument, and boxing a returned array more than the
whole kernel.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# Rows of the plant's buffer B (each (nv,)): see _plant.py.
Q, V, TE, FREE, QS, VS, TS, A1, X2, X3, X4, X5, QN, VN, FC, FV, FCOUL, D0, CMASK = range(19)
ROWS = 19
# Rows of the ETDRK4 weight table W (etd_weights' 11 arrays, in its order).
E2, WA, WB, E1, WQ, QW1, QW2, QW4, VW1, VW2, VW4 = range(11)


# --------------------------------------------------------------------------------------- the plant
@njit(cache=True)
def load(B: np.ndarray, q: np.ndarray, v: np.ndarray, tau: np.ndarray, coulomb: bool) -> int:
    """Start a sample (q, v, τ) and decide its first mode if no joint with Coulomb friction is at rest.

    ``decide`` of :func:`~vfc_pin.simulate.stick_slip.coulomb_advancer`:
    F_c s = F_c sign(v), te = τ − F_c s, the stage torque te − F_v v, every
    joint free; see :func:`decide`.
    """
    n = q.shape[0]
    for i in range(n):
        B[Q, i] = q[i]
        B[V, i] = v[i]
    return decide(B, tau, coulomb)


@njit(cache=True)
def decide(B: np.ndarray, tau: np.ndarray, coulomb: bool) -> int:
    """:func:`load`'s mode decision at the state in B (rows Q, V).

    Sets F_c s = F_c sign(v) (0 at zero speed), te = τ − F_c s and the stage
    torque te − F_v v. Returns 0 if every joint with F_c > 0 slides (then
    FREE = 1: the reference's free mode), else the bit mask Σ 2^i of those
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


@njit(cache=True)
def holds(B: np.ndarray, r: np.ndarray, limit: np.ndarray) -> bool:
    """Whether every joint at rest is held: |te − RNEA(q, v, q̈)| <= the limit (F_c on them, inf elsewhere)."""
    for i in range(r.shape[0]):
        if abs(B[TE, i] - r[i]) > limit[i]:
            return False
    return True


@njit(cache=True)
def rk4_stage(B: np.ndarray, a: np.ndarray, k: int, h: float) -> int:
    """Stage k (0–3) of one classical RK4 step of length h from (B[Q], B[V]), given q̈ = a of stage k.

    ``rk4`` of :func:`~vfc_pin.simulate.stick_slip.coulomb_advancer` with
    ``exp`` False: stages 0–2 write the next stage's (q, v, torque) into
    rows QS, VS, TS; stage 3 writes the step's end into QN, VN and returns
    how many sliding joints' speed changed sign (v_end F_c s < 0), the others 0.
    The acceleration is masked by FREE (the stuck joints' q̈ = 0).
    """
    n = a.shape[0]
    hh = 0.5 * h
    if k == 0:
        for i in range(n):
            ai = a[i] * B[FREE, i]
            B[A1, i] = ai
            v2 = B[V, i] + hh * ai
            B[X2, i] = v2
            B[QS, i] = B[Q, i] + hh * B[V, i]
            B[VS, i] = v2
            B[TS, i] = B[TE, i] - B[FV, i] * v2
        return 0
    if k == 1:
        for i in range(n):
            ai = a[i] * B[FREE, i]
            B[X4, i] = ai  # a2
            v3 = B[V, i] + hh * ai
            B[X3, i] = v3
            B[QS, i] = B[Q, i] + hh * B[X2, i]
            B[VS, i] = v3
            B[TS, i] = B[TE, i] - B[FV, i] * v3
        return 0
    if k == 2:
        for i in range(n):
            ai = a[i] * B[FREE, i]
            B[X5, i] = ai  # a3
            v4 = B[V, i] + h * ai
            B[QS, i] = B[Q, i] + h * B[X3, i]
            B[VS, i] = v4
            B[TS, i] = B[TE, i] - B[FV, i] * v4
        return 0
    h6 = h / 6.0
    stops = 0
    for i in range(n):
        a4 = a[i] * B[FREE, i]
        v4 = B[VS, i]
        B[QN, i] = B[Q, i] + h6 * (B[V, i] + v4 + 2.0 * (B[X2, i] + B[X3, i]))
        vn = B[V, i] + h6 * (B[A1, i] + a4 + 2.0 * (B[X4, i] + B[X5, i]))
        B[VN, i] = vn
        if vn * B[FC, i] < 0.0:
            stops += 1
    return stops


@njit(cache=True)
def etd_stage(B: np.ndarray, a: np.ndarray, k: int, W: np.ndarray) -> int:
    """Stage k (0–3) of one ETDRK4 step (weights W: ``etd_weights``) from (B[Q], B[V]); as :func:`rk4_stage`.

    ``rk4`` of :func:`~vfc_pin.simulate.stick_slip.coulomb_advancer` with
    ``exp`` True, term by term: n1 = a1 + d0 v, then the stages a, b, c.
    """
    n = a.shape[0]
    if k == 0:
        for i in range(n):
            d0, v = B[D0, i], B[V, i]
            n1 = a[i] * B[FREE, i] + d0 * v
            B[A1, i] = n1
            Av, ev = W[WA, i] * v, W[E2, i] * v
            qa = B[Q, i] + (Av + W[WB, i] * n1)
            va = ev + W[WA, i] * n1
            B[X2, i] = qa
            B[X3, i] = va
            B[QS, i] = qa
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
            qb = B[Q, i] + (Av + W[WB, i] * na)
            vb = ev + W[WA, i] * na
            B[QS, i] = qb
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
            qa, va = B[X2, i], B[X3, i]
            qc = qa + (W[WA, i] * va + W[WB, i] * m)
            vc = W[E2, i] * va + W[WA, i] * m
            B[QS, i] = qc
            B[VS, i] = vc
            B[TS, i] = B[TE, i] - B[FV, i] * vc
        return 0
    stops = 0
    for i in range(n):
        d0, v = B[D0, i], B[V, i]
        nc = a[i] * B[FREE, i] + d0 * B[VS, i]
        n1 = B[A1, i]
        s = B[X4, i] + B[X5, i]
        B[QN, i] = B[Q, i] + (W[WQ, i] * v + (W[QW1, i] * n1 + W[QW2, i] * s + W[QW4, i] * nc))
        vn = W[E1, i] * v + (W[VW1, i] * n1 + W[VW2, i] * s + W[VW4, i] * nc)
        B[VN, i] = vn
        if vn * B[FC, i] < 0.0:
            stops += 1
    return stops


@njit(cache=True)
def commit(B: np.ndarray) -> None:
    """The step's end becomes the state: rows QN, VN into Q, V."""
    for i in range(B.shape[1]):
        B[Q, i] = B[QN, i]
        B[V, i] = B[VN, i]


# ---------------------------------------------------------------------------------- the controller
@njit(cache=True)
def _inverse(A: np.ndarray, out: np.ndarray) -> bool:
    """A⁻¹ into ``out`` by Gauss–Jordan with partial pivoting; False if a pivot is zero or not finite."""
    m = A.shape[0]
    W = np.empty((m, 2 * m))
    for i in range(m):
        for j in range(m):
            W[i, j] = A[i, j]
            W[i, m + j] = 1.0 if i == j else 0.0
    for c in range(m):
        p, best = c, abs(W[c, c])
        for r in range(c + 1, m):
            if abs(W[r, c]) > best:
                p, best = r, abs(W[r, c])
        if not (best > 0.0) or not np.isfinite(best):
            return False
        if p != c:
            for j in range(2 * m):
                W[c, j], W[p, j] = W[p, j], W[c, j]
        piv = W[c, c]
        for j in range(2 * m):
            W[c, j] /= piv
        for r in range(m):
            if r != c:
                f = W[r, c]
                if f != 0.0:
                    for j in range(2 * m):
                        W[r, j] -= f * W[c, j]
    for i in range(m):
        for j in range(m):
            out[i, j] = W[i, m + j]
    return True


@njit(cache=True)
def _matvec(A: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    for i in range(A.shape[0]):
        s = 0.0
        for j in range(A.shape[1]):
            s += A[i, j] * x[j]
        out[i] = s


@njit(cache=True)
def _tmatvec(A: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """Aᵀ x."""
    for j in range(A.shape[1]):
        s = 0.0
        for i in range(A.shape[0]):
            s += x[i] * A[i, j]
        out[j] = s


@njit(cache=True)
def field_map(
    J: np.ndarray,
    Jd: np.ndarray,
    nu: np.ndarray,
    Dnu: np.ndarray,
    v: np.ndarray,
    tn: np.ndarray,
    bn: np.ndarray,
    opts: np.ndarray,
    theta: np.ndarray,
    beta: np.ndarray,
) -> bool:
    """:meth:`TaskToJointField.velocity_and_rate` after its Pinocchio pass and ν, Dν: (ϑ, β) into buffers.

    opts = (λ, has a null-space field, σ_min, singular damping). λ = 0: J⁻¹
    if regular (``regular_inverse``'s test; the 2 × 2 closed form's for
    m = 2), else the damped level with the singular damping; λ > 0: the
    damped level of ``fields.base.damped_level``, with the null-space field's
    (ϑ_N, β_N) = (tn, bn) as its base. Returns whether J was found singular.
    """
    m, n = J.shape
    lam, has_ns, sigma_min, sing = opts[0], opts[1] != 0.0, opts[2], opts[3]
    Jv = np.empty(m)
    _matvec(J, v, Jv)
    dnu = np.empty(m)
    _matvec(Dnu, Jv, dnu)
    singular = False
    if lam == 0.0:
        Jinv = np.empty((m, m))
        if m == 2:
            a, b, c, d = J[0, 0], J[0, 1], J[1, 0], J[1, 1]
            det = a * d - b * c
            ok = (a * a + b * b + c * c + d * d) * (sigma_min * sigma_min) < det * det
            if ok:
                Jinv[0, 0], Jinv[0, 1], Jinv[1, 0], Jinv[1, 1] = d / det, -b / det, -c / det, a / det
        else:
            ok = _inverse(J, Jinv)
            if ok:
                fro2 = 0.0
                for i in range(m):
                    for j in range(m):
                        fro2 += Jinv[i, j] * Jinv[i, j]
                ok = np.isfinite(fro2) and fro2 * sigma_min**2 < 1.0
        if ok:
            _matvec(Jinv, nu, theta)
            r = np.empty(m)
            _matvec(Jd, theta, r)
            for i in range(m):
                r[i] = dnu[i] - r[i]
            _matvec(Jinv, r, beta)
            return False
        singular = True
        lam = sing
    r = nu.copy()
    rd = dnu.copy()
    if has_ns:
        t1 = np.empty(m)
        _matvec(J, tn, t1)
        t2 = np.empty(m)
        _matvec(Jd, tn, t2)
        t3 = np.empty(m)
        _matvec(J, bn, t3)
        for i in range(m):
            r[i] = nu[i] - t1[i]
            rd[i] = dnu[i] - t2[i] - t3[i]
    # damped_level: G = (JJᵀ + λ²I)⁻¹, u = G r, ϑ = ϑ_N + Jᵀu, β = β_N + J̇ᵀu + Jᵀ G(ṙ − J̇ Jᵀu − J J̇ᵀu)
    AAt = np.empty((m, m))
    for i in range(m):
        for j in range(m):
            s = 0.0
            for k in range(n):
                s += J[i, k] * J[j, k]
            AAt[i, j] = s
        AAt[i, i] += lam * lam
    G = np.empty((m, m))
    _inverse(AAt, G)  # positive definite (λ > 0)
    u = np.empty(m)
    _matvec(G, r, u)
    uA = np.empty(n)
    _tmatvec(J, u, uA)
    uAd = np.empty(n)
    _tmatvec(Jd, u, uAd)
    x1 = np.empty(m)
    _matvec(Jd, uA, x1)
    x2 = np.empty(m)
    _matvec(J, uAd, x2)
    for i in range(m):
        x1[i] = rd[i] - x1[i] - x2[i]
    g = np.empty(m)
    _matvec(G, x1, g)
    tail = np.empty(n)
    _tmatvec(J, g, tail)
    for i in range(n):
        base_t = tn[i] if has_ns else 0.0
        base_b = bn[i] if has_ns else 0.0
        theta[i] = base_t + uA[i]
        beta[i] = base_b + uAd[i] + tail[i]
    return singular


# Rows of the controller's buffer C (each (nv,)).
C_TAUC, C_TAU, C_THETA, C_ER, C_BETA, C_ETA, C_STATE, C_Z, C_PHI, C_APPLIED, C_LIM, C_PLIM = range(12)
C_ROWS = 12
C_ACC = C_ETA  # the exact law's commanded acceleration β + K_r e_r (it has no η̄)
C_FV, C_FC = C_STATE, C_Z  # ... and its model's friction coefficients (it has no observer state)
# The controller's matrices, stacked in K (each (nv, nv)).
K_MBAR, K_KR, K_G, K_MINV, K_KP, K_KI, K_KRINV = range(7)


@njit(cache=True)
def _applied(C: np.ndarray, has_lim: bool) -> int:
    """τ = sat(τ_c) at the controller's limits, then at the plant's; 2 if either torque is not finite."""
    finite = True
    for i in range(C.shape[1]):
        tc = C[C_TAUC, i]
        t = min(max(tc, -C[C_LIM, i]), C[C_LIM, i]) if has_lim else tc
        C[C_TAU, i] = t
        ta = min(max(t, -C[C_PLIM, i]), C[C_PLIM, i])
        C[C_APPLIED, i] = ta
        finite = finite and np.isfinite(tc) and np.isfinite(ta)
    return 0 if finite else 2


@njit(cache=True)
def observer_law(
    J: np.ndarray,
    Jd: np.ndarray,
    nu: np.ndarray,
    Dnu: np.ndarray,
    v: np.ndarray,
    tn: np.ndarray,
    bn: np.ndarray,
    opts: np.ndarray,
    C: np.ndarray,
    K: np.ndarray,
) -> int:
    """One sample of RobustVFC (11)–(12) or PIVFC (13)–(15), with the field's mapping (:func:`field_map`).

    Mirrors ``RobustVFC.step`` / ``PIVFC.step`` and ``_ObserverVFC._finish``.
    ``opts`` = (the field's four options, form (0 robust, 1 PI), ξ [s], T_s [s],
    has G_ARW, has limits, anti-windup); C's row C_PHI holds φ̄ for this
    sample (zero without a model estimate), C_STATE the observer's w (or the
    PI form's ∫e_r) and C_Z z_arw, both advanced in place; the other rows
    receive τ_c, τ, ϑ, e_r, β, η̄, and C_APPLIED the torque the plant gets,
    τ saturated again at the plant's limits (row C_PLIM, inf for none), as
    the reference loop does. Returns 1 if J was found singular, plus 2 if
    τ_c or the applied torque is not finite.
    """
    n = v.shape[0]
    theta, beta = C[C_THETA], C[C_BETA]
    code = 1 if field_map(J, Jd, nu, Dnu, v, tn, bn, opts, theta, beta) else 0
    pi_form, xi, Ts = opts[4] != 0.0, opts[5], opts[6]
    has_g, has_lim, arw = opts[7] != 0.0, opts[8] != 0.0, opts[9] != 0.0
    e = np.empty(n)
    for i in range(n):
        e[i] = theta[i] - v[i]
        C[C_ER, i] = e[i]
    kre = np.empty(n)
    _matvec(K[K_KR], e, kre)
    x = np.empty(n)
    tau_pi = np.empty(n)
    st = C[C_STATE]
    if not pi_form:
        for i in range(n):
            eta = (st[i] + e[i]) / xi  # η̄ (12)
            C[C_ETA, i] = eta
            x[i] = beta[i] + eta + kre[i]
        _matvec(K[K_MBAR], x, tau_pi)  # M̄(β + η̄ + K_r e_r) (11)
        for i in range(n):
            tau_pi[i] = C[C_PHI, i] + tau_pi[i]
    else:
        fp = np.empty(n)
        _matvec(K[K_KP], e, fp)
        fi = np.empty(n)
        _matvec(K[K_KI], st, fi)
        p = np.empty(n)
        _matvec(K[K_MBAR], beta, p)  # P = M̄β + φ̄ (14)
        for i in range(n):
            p[i] = C[C_PHI, i] + p[i]
            x[i] = fp[i] + fi[i]
        _matvec(K[K_MBAR], x, tau_pi)
        for i in range(n):
            tau_pi[i] = p[i] + tau_pi[i]  # + M̄ F_PI (15)
        kri = np.empty(n)
        _matvec(K[K_KR], st, kri)
        for i in range(n):
            C[C_ETA, i] = (kri[i] + e[i]) / xi
    # _finish: + G_ARW z, saturate, the observer's correction M̄⁻¹(τ_sat − τ_c)
    if has_g:
        gz = np.empty(n)
        _matvec(K[K_G], C[C_Z], gz)
        for i in range(n):
            tau_pi[i] = tau_pi[i] + gz[i]
    for i in range(n):
        C[C_TAUC, i] = tau_pi[i]
    code += _applied(C, has_lim)
    diff = np.zeros(n)  # τ_sat − τ_c
    if has_lim:
        for i in range(n):
            diff[i] = C[C_TAU, i] - C[C_TAUC, i]
    if has_lim and has_g:
        for i in range(n):
            C[C_Z, i] = C[C_Z, i] + Ts * diff[i]
    corr = np.empty(n)
    use_corr = has_lim and arw
    if use_corr:
        _matvec(K[K_MINV], diff, corr)
    if not pi_form:  # w ← w + T_s (K_r e_r + corr)
        for i in range(n):
            st[i] = st[i] + Ts * (kre[i] + corr[i] if use_corr else kre[i])
    else:  # ∫e_r ← ∫e_r + T_s (e_r + K_r⁻¹ corr)
        if use_corr:
            c = np.empty(n)
            _matvec(K[K_KRINV], corr, c)
            for i in range(n):
                st[i] = st[i] + Ts * (e[i] + c[i])
        else:
            for i in range(n):
                st[i] = st[i] + Ts * e[i]
    return code


@njit(cache=True)
def exact_acceleration(
    J: np.ndarray,
    Jd: np.ndarray,
    nu: np.ndarray,
    Dnu: np.ndarray,
    v: np.ndarray,
    tn: np.ndarray,
    bn: np.ndarray,
    opts: np.ndarray,
    C: np.ndarray,
    Kr: np.ndarray,
) -> int:
    """The first half of ``InverseDynamicsVFC.step`` (4): ϑ, β (:func:`field_map`), e_r, a = β + K_r e_r.

    Writes rows C_THETA, C_BETA, C_ER and C_ACC; the caller then calls RNEA(q,
    v, a) and :func:`exact_torque`. Returns 1 if J was found singular, else 0.
    """
    n = v.shape[0]
    theta, beta = C[C_THETA], C[C_BETA]
    code = 1 if field_map(J, Jd, nu, Dnu, v, tn, bn, opts, theta, beta) else 0
    e = np.empty(n)
    for i in range(n):
        e[i] = theta[i] - v[i]
        C[C_ER, i] = e[i]
    kre = np.empty(n)
    _matvec(Kr, e, kre)
    for i in range(n):
        C[C_ACC, i] = beta[i] + kre[i]
    return code


@njit(cache=True)
def exact_torque(C: np.ndarray, r: np.ndarray, v: np.ndarray, opts: np.ndarray) -> int:
    """The second half of (4): τ_c = RNEA(q, v, a) + the model's friction, saturated (``_friction.py``).

    ``opts[4]``: the friction the law cancels (0 none, 1 the stick-slip
    model's F_v v + F_c s, s = sign(v), or sign(a) at rest, 2 the smooth
    model's F_v v + F_c tanh(v / v_s), ``opts[5]`` = 1/v_s), ``opts[6]``: has
    limits. Returns 2 if a torque is not finite, else 0.
    """
    model, ivs = opts[4], opts[5]
    for i in range(v.shape[0]):
        fv, fc, vi = C[C_FV, i], C[C_FC, i], v[i]
        if model == 1.0:
            s = np.sign(vi) if vi != 0.0 else np.sign(C[C_ACC, i])
            C[C_TAUC, i] = r[i] + (fv * vi + fc * s)
        elif model == 2.0:
            C[C_TAUC, i] = r[i] + (fv * vi + fc * np.tanh(vi * ivs))
        else:
            C[C_TAUC, i] = r[i] + 0.0
    return _applied(C, opts[6] != 0.0)
