"""Keeping the whole arm clear of obstacles and inside its joint limits: :func:`avoid`.

The law (docs page ``docs/obstacles.md``). Each obstacle j has one clearance
h_j(q) = softmin_k (φ_j(p_k) − r_k) − margin over the cover spheres k of every
link (a lower bound of the smallest), each bounded joint two (q − lower − δ,
upper − q − δ); a = ∇h (nv,). The barrier condition of a control barrier
function is ḣ = a·ϑ ≥ −γh, and the field pushes the wrapped ϑ₀ by one
closed-form step per constraint, one after another (the obstacles, then the
joint limits), each on the ϑ̂ the previous ones left (ϑ̂ = ϑ₀ for the first)::

    a_N = a − J⁺J a, y = a_N·ϑ̂      (the null-space motion along the constraint)
    ϑ₁ = ϑ̂ − σ g(h) Y/n_N² a_N, Y = (y − √(y² + ε² n_N²)) / 2, n_N² = a·a_N + μ²  (the posture yields)
    x = −γ h − a·ϑ₁                 (how much ϑ₁ violates the condition)
    S = (x + √(x² + ε²)) / 2         (a smooth max(x, 0), S ≥ max(x, 0))
    u = W a, n² = a·u + μ²           (W = I − (1 − ρ) J⁺J: the task's null space first)
    t = s − (a·s / n²) u             (s = ϑ₁ + ψ ‖ϑ₁‖_ε ω̂ along the boundary), T = √(‖t‖² + ε_t²)
    ϑ̂ ← ϑ₁ + g(h) (S/n² u + κ S/(n T) t)

with g a C² gate: 1 for h ≤ D/2, 0 for h ≥ D (D the influence distance); σ = 0 and
J = 0 on a square arm (no null space). So
ϑ = ϑ₀ exactly (the same arrays) when every h ≥ D; ϑ is C¹ wherever the
distances are C², and β = Dϑ·v is its exact derivative (:func:`avoid_correction`),
from ḣ = a·v (+ ∂h/∂t for a moving obstacle), ȧ (the shape's Hessian, the
points' J̇), J̇ of the task frame and β₀ of the wrapped field.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from .._checks import FloatArray, describe, flag, positive_scalar, real, rows, vector
from .._checks import robot as check_robot
from .._compiled import inline_law, law
from ..exceptions import InputError, JointNotFoundError
from .base import JointField, TaskField, damped_level_into, finite_point, joint_velocity
from .obstacles import NPARAM, Obstacle, check_obstacles, lower_bound, shape_distance
from .pose import PoseField
from .task_point_attractor import TaskPointAttractor
from .task_to_joint import task_to_joint

if TYPE_CHECKING:
    from ..robot import Robot

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class LinkCapsule:
    """A capsule fixed to the body moved by ``joint``: the points within ``radius`` of the segment a–b.

    Attributes:
        joint: name of the joint whose body carries it.
        a: first end (3,) [m], in that joint's frame.
        b: second end (3,) [m], in that joint's frame (a = b: a sphere).
        radius: [m], > 0.
    """

    joint: str
    a: tuple[float, float, float]
    b: tuple[float, float, float]
    radius: float


def link_capsules(robot: Robot, radius: Any = 0.05, joints: Sequence[str] | None = None) -> list[LinkCapsule]:
    """Capsules along the kinematic chain: one per moving joint and child, of the given radius [m].

    The body moved by joint j is the segment from j's origin to each child
    joint's origin; a joint without a child reaches to the frame attached to
    it farthest from its origin (the tool's frame). These are the default
    ``links`` of :func:`avoid`; give your own :class:`LinkCapsule` list for a
    closer fit.

    Args:
        robot: the Robot.
        radius: [m] > 0, one for every capsule, or a dict joint name -> radius.
        joints: the joints whose bodies to cover (default: every moving joint).

    Raises:
        JointNotFoundError: a name in ``joints`` is not a joint of the robot.
    """
    check_robot(robot)
    model = robot.model
    names = [model.names[j] for j in range(1, model.njoints)]
    chosen = names if joints is None else list(joints)
    for n in chosen:
        if n not in names:
            raise JointNotFoundError("joint", str(n), names, "links")
    out: list[LinkCapsule] = []
    for name in chosen:
        j = model.getJointId(name)
        r = radius.get(name, 0.05) if isinstance(radius, dict) else radius
        r = positive_scalar(r, "link_radius", "m")
        a = (0.0, 0.0, 0.0)
        ends = [
            tuple(model.jointPlacements[c].translation)
            for c in range(1, model.njoints)
            if model.parents[c] == j
        ]
        if not ends:
            far = max(
                (f.placement.translation for f in model.frames if f.parentJoint == j),
                key=lambda t: float(np.linalg.norm(t)),
                default=np.zeros(3),
            )
            ends = [tuple(far)]
        out.extend(LinkCapsule(name, a, tuple(float(x) for x in b), r) for b in ends)  # type: ignore[arg-type]
    return out


def _check_links(robot: Robot, links: Any, radius: Any) -> list[LinkCapsule]:
    if links is None:
        return link_capsules(robot, radius)
    if isinstance(links, (str, LinkCapsule)):
        links = [links]
    try:
        items = list(links)
    except TypeError:
        raise InputError(
            f"links must be None, joint names or LinkCapsule objects, got {describe(links)}", "links"
        ) from None
    if not items:
        raise InputError("links is empty: give at least one joint name or LinkCapsule", "links")
    if all(isinstance(x, str) for x in items):
        return link_capsules(robot, radius, items)
    out = []
    names = [robot.model.names[j] for j in range(1, robot.model.njoints)]
    for i, c in enumerate(items):
        if not isinstance(c, LinkCapsule):
            raise InputError(
                f"links[{i}] must be a joint name or a LinkCapsule (all of one kind), got {describe(c)}",
                "links",
            )
        if c.joint not in names:
            raise JointNotFoundError("joint", c.joint, names, "links")
        a = vector(c.a, 3, f"links[{i}].a", "(3,) in the joint frame [m]")
        b = vector(c.b, 3, f"links[{i}].b", "(3,) in the joint frame [m]")
        r = positive_scalar(c.radius, f"links[{i}].radius", "m")
        out.append(LinkCapsule(c.joint, tuple(a), tuple(b), r))  # type: ignore[arg-type]
    return out


def sphere_cover(a: FloatArray, b: FloatArray, radius: float) -> tuple[FloatArray, float]:
    """Centres (n, 3) every Δ ≤ r along a–b, and the radius √(r² + (Δ/2)²) of spheres covering the capsule.

    A point within r of the axis lies within Δ/2 (along the axis) of a centre,
    hence within √(r² + (Δ/2)²) of it: the union of the spheres contains the
    capsule (a conservative cover, at most 12 % wider).
    """
    L = float(np.linalg.norm(b - a))
    n = max(1, math.ceil(L / radius - 1e-9)) if L > 0.0 else 0
    if n == 0:
        return a[None, :].copy(), radius
    s = np.linspace(0.0, 1.0, n + 1)[:, None]
    return a + s * (b - a), math.sqrt(radius**2 + (0.5 * L / n) ** 2)


@inline_law
def gate(h: float, D: float) -> tuple[float, float]:
    """(g(h), g'(h)): 1 for h ≤ D/2, 0 for h ≥ D, the quintic smoothstep (C²) between."""
    s = 2.0 * (D - h) / D
    if s <= 0.0:
        return 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s), -30.0 * s * s * (1.0 - s) * (1.0 - s) * 2.0 / D


@law
def avoid_clearances(
    Ms: FloatArray,
    owner: Any,
    local: FloatArray,
    radii: FloatArray,
    kinds: Any,
    params: FloatArray,
    margin: float,
    tau: float,
    bounds: FloatArray,
    cut: float,
    P: FloatArray,
    H: FloatArray,
    HC: FloatArray,
) -> float:
    """Cover points, their clearances H and each obstacle's soft-min clearance HC; returns min HC.

    An obstacle whose cheap lower bound (``bounds``, :func:`~vfc_pin.fields.obstacles.lower_bound`)
    already puts HC at or beyond ``cut`` gets that bound as HC and H[:, j] is left unwritten (the
    push is exactly zero there); ``cut = inf`` computes every pair.

    P[k] = R_o local_k + t_o; H[k, j] = φ_j(P[k]) − r_k − margin [m];
    HC[j] = −τ log Σ_k exp(−H[k, j]/τ) ≤ min_k H[k, j] (conservative by at
    most τ log K). Ms (nb, 4, 4): the bodies' world placements (homogeneous);
    owner (K,) the body of each cover sphere, local (K, 3) its centre in the
    body [m], radii (K,) its radius [m]; kinds (M,), params (M, NPARAM) the obstacles.
    """
    grad = np.empty(3)
    hess = np.empty((3, 3))
    K, M = P.shape[0], kinds.shape[0]
    for k in range(K):
        o = owner[k]
        for i in range(3):
            P[k, i] = (
                Ms[o, i, 3]
                + Ms[o, i, 0] * local[k, 0]
                + Ms[o, i, 1] * local[k, 1]
                + Ms[o, i, 2] * local[k, 2]
            )
    lo = np.inf
    slack = tau * np.log(K)  # HC ≥ min_k H − τ log K
    for j in range(M):
        if cut < np.inf:
            b = np.inf
            for k in range(K):
                d0, d1, d2 = P[k, 0] - bounds[j, 0], P[k, 1] - bounds[j, 1], P[k, 2] - bounds[j, 2]
                lb = bounds[j, 4] * (np.sqrt(d0 * d0 + d1 * d1 + d2 * d2) - bounds[j, 3]) - bounds[j, 5]
                b = min(b, lb - radii[k] - margin)
            if b - slack >= cut:
                HC[j] = b - slack
                lo = min(lo, HC[j])
                continue
        m = np.inf
        for k in range(K):
            h = shape_distance(kinds[j], params[j], P[k], grad, hess) - radii[k] - margin
            H[k, j] = h
            m = min(m, h)
        z = 0.0
        for k in range(K):
            e = (H[k, j] - m) / tau
            if e < 37.0:  # e^-37 < 1e-16: below the rounding of the sum (as in avoid_correction)
                z += np.exp(-e)
        HC[j] = m - tau * np.log(z)
        lo = min(lo, HC[j])
    return lo


@law
def limit_clearances(
    q: FloatArray, qi: Any, lo: FloatArray, hi: FloatArray, delta: float, HL: FloatArray
) -> float:
    """HL = (q_i − lo_i − δ, hi_i − q_i − δ) [rad] of the bounded joints, (2L,); returns min HL (or inf)."""
    L = qi.shape[0]
    m = np.inf
    for i in range(L):
        a = q[qi[i]] - lo[i] - delta
        b = hi[i] - q[qi[i]] - delta
        HL[i], HL[L + i] = a, b
        m = min(m, a, b)
    return m


@law
def reach_moved(q: FloatArray, qa: FloatArray, W: FloatArray, disp: FloatArray, disp_a: FloatArray) -> float:
    """An upper bound [m] of how far any cover point or obstacle has moved since the anchor (qa, disp_a).

    max_b Σ_i W[b, i] |q_i − qa_i| + max_j ‖disp_j − disp_a,j‖: W (nb, nq) from
    :func:`reach_weights`, disp (m, 3) the obstacles' displacements. Every φ is
    1-Lipschitz and the soft-min shifts by at most its arguments' largest shift, so
    each clearance h_j(q) ≥ h_j(qa) − this bound.
    """
    m = 0.0
    for b in range(W.shape[0]):
        s = 0.0
        for i in range(W.shape[1]):
            s += W[b, i] * abs(q[i] - qa[i])
        m = max(m, s)
    o = 0.0
    for j in range(disp.shape[0]):
        d0, d1, d2 = disp[j, 0] - disp_a[j, 0], disp[j, 1] - disp_a[j, 1], disp[j, 2] - disp_a[j, 2]
        o = max(o, np.sqrt(d0 * d0 + d1 * d1 + d2 * d2))
    return m + o


_REVOLUTE = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")
_CONTINUOUS = ("JointModelRUBX", "JointModelRUBY", "JointModelRUBZ", "JointModelRevoluteUnboundedUnaligned")


def reach_weights(model: Any, bodies: Sequence[int], reach: Sequence[float]) -> FloatArray | None:
    """W (nb, nq) with ‖p(q) − p(qa)‖ ≤ Σ_i W[b, i] |q_i − qa_i| for every cover centre p of body b.

    A revolute joint i turns p about an axis through its origin o_i, at most
    ‖p − o_i‖ |Δq_i| away, and ‖p − o_i‖ is at most the joint placements' offsets
    from i down to b plus the centre's distance ``reach[b]`` from b's origin (a bound
    that holds in every configuration). A continuous joint (cos, sin): its angle
    moves at most (π/2) ‖Δ(cos, sin)‖ ≤ (π/2)(|Δc| + |Δs|). None when a joint
    moving a covered body is neither (prismatic, spherical, free, mimic): no bound.
    """
    W = np.zeros((len(bodies), model.nq))
    for b, jb in enumerate(bodies):
        j, below = jb, 0.0  # below: offsets from j's origin down to jb's
        while j > 0:
            kind = model.joints[j].shortname()
            r = below + reach[b]
            if kind in _REVOLUTE:
                W[b, model.idx_qs[j]] = r
            elif kind in _CONTINUOUS:
                W[b, model.idx_qs[j] : model.idx_qs[j] + 2] = 0.5 * math.pi * r
            else:
                return None
            below += float(np.linalg.norm(model.jointPlacements[j].translation))
            j = model.parents[j]
    return W


@law
def _push(
    a: FloatArray,
    ad: FloatArray,
    u: FloatArray,
    ud: FloatArray,
    h: float,
    hd: float,
    ht: float,
    htd: float,
    D: float,
    gamma: float,
    eps: float,
    mu2: float,
    kappa: float,
    eps_t: float,
    aN: FloatArray,
    aNd: FloatArray,
    sigma: float,
    om: FloatArray,
    omd: FloatArray,
    psi: float,
    th0: FloatArray,
    be0: FloatArray,
    theta: FloatArray,
    beta: FloatArray,
) -> None:
    """One constraint's yield e a_N and push λu + (b/T) t added to ϑ, their exact rates to β (module doc).

    a_N = a − J⁺J a is the constraint's gradient in the task's null space (ȧ_N
    its rate): with σ > 0, ϑ₀'s null-space motion against the constraint,
    the smooth min Y of y = a_N·ϑ₀ and 0, is taken out first, e = −σ g Y / n_N²,
    n_N² = a·a_N + μ², so the push acts on ϑ₁ = ϑ₀ + e a_N (σ = 0: ϑ₁ = ϑ₀).
    u = W a is the push direction in the metric W (u̇ its rate); λ = g S / n²,
    n² = a·u + μ²; t = ϑ₁ − (a·ϑ₁/n²) u is ϑ₁'s part along the boundary,
    T = √(‖t‖² + ε_t²) and b = κ g S / n: the speed taken out along u is given
    back along t (κ = 0: none). With ψ > 0 the circulation ω (ω̇ its rate) joins
    ϑ₁ in t: t = s − (a·s/n²) u, s = ϑ₁ + ψ ‖ϑ₁‖_ε ω/√(‖ω‖² + ε_ω²)
    (‖ϑ₁‖_ε = √(‖ϑ₁‖² + ε²)), so that where ϑ₁ points straight at the obstacle
    (t = 0: a stall) the speed is given back along ω. ht = ∂h/∂t is the constraint's own rate (a
    moving obstacle's; htd its rate along the motion), so the push makes
    a·ϑ + ∂h/∂t ≥ −γh, not only a·ϑ ≥ −γh. Here ϑ₀, β₀ (``th0``, ``be0``) are the
    field this push acts on: the wrapped field with the pushes of the constraints
    before this one (:func:`avoid_correction` applies them in turn).
    """
    G, Gp = gate(h, D)
    if G == 0.0:
        return
    n = a.shape[0]
    Gd = Gp * hd
    e = ed = 0.0
    if sigma > 0.0:
        y = yd = nN2 = nN2d = 0.0
        for i in range(n):
            y += aN[i] * th0[i]
            yd += aNd[i] * th0[i] + aN[i] * be0[i]
            nN2 += a[i] * aN[i]
            nN2d += ad[i] * aN[i] + a[i] * aNd[i]
        nN2 += mu2
        # a smooth min(y, 0) over ε of speed along a_N/|a_N| (ε² n_N² in y's units): the yield's offset
        # at y = 0, ε |a_N|/2 along a_N/|a_N|, stays ε/2 however small a_N is
        ry = np.sqrt(y * y + eps * eps * nN2)
        Y = 0.5 * (y - ry)
        Yd = 0.5 * (yd - (y * yd + 0.5 * eps * eps * nN2d) / ry)
        e = -sigma * G * Y / nN2
        ed = -sigma * (Gd * Y + G * Yd) / nN2 - e * nN2d / nN2
        for i in range(n):
            theta[i] += e * aN[i]
            beta[i] += ed * aN[i] + e * aNd[i]
    th1 = np.empty(n)
    be1 = np.empty(n)
    for i in range(n):
        th1[i] = th0[i] + e * aN[i]
        be1[i] = be0[i] + ed * aN[i] + e * aNd[i]
    c = cd = au = aud = 0.0
    for i in range(n):
        c += a[i] * th1[i]
        cd += ad[i] * th1[i] + a[i] * be1[i]  # d/dt (a·ϑ₁)
        au += a[i] * u[i]
        aud += ad[i] * u[i] + a[i] * ud[i]
    x = -gamma * h - ht - c  # the barrier condition a·ϑ + ∂h/∂t ≥ −γh, violated by x
    xd = -gamma * hd - htd - cd
    r = np.sqrt(x * x + eps * eps)
    S = 0.5 * (x + r)
    Sd = 0.5 * (1.0 + x / r) * xd
    n2 = au + mu2
    lam = G * S / n2
    lamd = (Gd * S + G * Sd) / n2 - lam * aud / n2
    for i in range(n):
        theta[i] += lam * u[i]
        beta[i] += lamd * u[i] + lam * ud[i]
    if kappa == 0.0:
        return
    if psi > 0.0:  # the tangent's source s = ϑ₁ + ψ ‖ϑ₁‖_ε ω̂ (in th1, be1 from here on)
        oo = ood = q1 = q1d = 0.0
        for i in range(n):
            oo += om[i] * om[i]
            ood += 2.0 * om[i] * omd[i]
            q1 += th1[i] * th1[i]
            q1d += 2.0 * th1[i] * be1[i]
        ro = np.sqrt(oo + 1e-6)  # ε_ω = 1e-3 m
        rod = 0.5 * ood / ro
        sp = np.sqrt(q1 + eps * eps)
        fo = psi * sp / ro
        fod = psi * 0.5 * q1d / (sp * ro) - fo * rod / ro
        c = cd = 0.0
        for i in range(n):
            th1[i] += fo * om[i]
            be1[i] += fod * om[i] + fo * omd[i]
            c += a[i] * th1[i]
            cd += ad[i] * th1[i] + a[i] * be1[i]
    k = c / n2
    kd = cd / n2 - c * aud / (n2 * n2)
    tt = ttd = 0.0
    for i in range(n):
        ti = th1[i] - k * u[i]
        tdi = be1[i] - kd * u[i] - k * ud[i]
        tt += ti * ti
        ttd += 2.0 * ti * tdi
    T = np.sqrt(tt + eps_t * eps_t)
    Td = 0.5 * ttd / T
    rn = np.sqrt(n2)
    b = kappa * G * S / rn
    bd = kappa * (Gd * S + G * Sd) / rn - 0.5 * b * aud / n2
    f = b / T
    fd = bd / T - b * Td / (T * T)
    for i in range(n):
        ti = th1[i] - k * u[i]
        tdi = be1[i] - kd * u[i] - k * ud[i]
        theta[i] += f * ti
        beta[i] += fd * ti + f * tdi


@law
def avoid_correction(
    th0: FloatArray,
    be0: FloatArray,
    v: FloatArray,
    P: FloatArray,
    owner: Any,
    J: FloatArray,
    dJ: FloatArray,
    support: FloatArray,
    H: FloatArray,
    HC: FloatArray,
    kinds: Any,
    params: FloatArray,
    mot: FloatArray,
    Jt: FloatArray,
    dJt: FloatArray,
    vi: Any,
    HL: FloatArray,
    opts: FloatArray,
    theta: FloatArray,
    beta: FloatArray,
) -> int:
    """ϑ = ϑ₀ + Σ λ_i a_i and its exact β into ``theta``, ``beta``; returns the number of active constraints.

    The one body of :meth:`AvoidField.velocity_and_rate` after its Pinocchio
    pass: J, dJ (6, nv) the joints' world-frame Jacobian columns and their
    time variation along v (``computeJointJacobiansTimeVariation``), support
    (nb, nv) 1 where a dof moves body b. A cover point p has
    J_p = J_v + J_ω × p (column-wise), ṗ = J_p v and J̇_p = J̇_v + J̇_ω × p + J_ω × ṗ;
    against obstacle j: h = φ_j(p) − r − margin, a = J_pᵀ∇φ,
    ḣ = ∇φ·(ṗ − ḋ_j), ȧ = J̇_pᵀ∇φ + J_pᵀ∇²φ (ṗ − ḋ_j), and the obstacle's own
    rate ∂h/∂t = −∇φ·ḋ_j with d/dt ∂h/∂t = −(∇²φ(ṗ − ḋ_j))·ḋ_j − ∇φ·d̈_j (soft-min
    weights' rates included); mot (m, 6) holds each obstacle's (ḋ, d̈). A joint limit: a = ±e_i.
    opts = (τ, D, γ, ε, μ², κ, ε_t, λ of J⁺, ρ, D of the limits, σ), the scalars in one array. Jt, dJt
    (m, nv): the task frame's Jacobian and its rate (m = 0 on a square arm: W = I, no null space).
    """
    tau, D, gamma, eps, mu2, kappa, eps_t, lam_t, rho, DL, sigma = (
        opts[0],
        opts[1],
        opts[2],
        opts[3],
        opts[4],
        opts[5],
        opts[6],
        opts[7],
        opts[8],
        opts[9],
        opts[10],
    )
    psi = opts[11]  # the circulation's weight, and its axis e = opts[12:15]
    n = th0.shape[0]
    for i in range(n):
        theta[i] = th0[i]
        beta[i] = be0[i]
    grad = np.empty(3)
    hess = np.empty((3, 3))
    Jp = np.empty((3, n))
    Jpd = np.empty((3, n))
    a = np.empty(n)
    ad = np.empty(n)
    pd = np.empty(3)
    rel = np.empty(3)
    Hr = np.empty(3)
    m = Jt.shape[0]
    u = np.empty(n)
    ud = np.empty(n)
    ra = np.empty(m)
    rad = np.empty(m)
    pa = np.empty(n)
    pad = np.empty(n)
    aN = np.empty(n)
    aNd = np.empty(n)
    zero = np.zeros(n)
    active = 0
    K = P.shape[0]
    A = np.empty((K, n))
    Ad = np.empty((K, n))
    hds = np.empty(K)
    gv = np.empty(K)  # ∇φ·ḋ of each sphere: ∂h/∂t = −Σ w ∇φ·ḋ
    gvd = np.empty(K)  # its rate, (∇²φ (ṗ − ḋ))·ḋ + ∇φ·d̈
    w = np.empty(K)
    Kc = K if psi > 0.0 else 1  # each sphere's circulation J_pᵀ r_t, r_t = e − (ĝ·e) ĝ, and its rate
    Om = np.zeros((Kc, n))
    Omd = np.zeros((Kc, n))
    om = np.zeros(n)
    omd = np.zeros(n)
    cur = np.empty(n)  # the field so far (ϑ₀ and the pushes before this constraint) and its rate
    curd = np.empty(n)
    for j in range(kinds.shape[0]):
        h = HC[j]
        if h >= D:
            continue
        active += 1
        hmin = np.inf
        for k in range(K):
            hmin = min(hmin, H[k, j])
        z = 0.0
        for k in range(K):
            e = (H[k, j] - hmin) / tau
            w[k] = np.exp(-e) if e < 37.0 else 0.0  # e^-37 < 1e-16: below the rounding of the sums
            z += w[k]
        hd = 0.0
        for k in range(K):
            w[k] /= z
            if w[k] == 0.0:
                continue  # a sphere farther than 37 τ beyond the closest adds nothing
            p = P[k]
            b = owner[k]
            for d in range(n):
                mk = support[b, d]
                if mk == 0.0:  # a dof that does not move this body
                    Jp[0, d] = Jp[1, d] = Jp[2, d] = 0.0
                    continue
                w0, w1, w2 = J[3, d] * mk, J[4, d] * mk, J[5, d] * mk
                Jp[0, d] = J[0, d] * mk + w1 * p[2] - w2 * p[1]
                Jp[1, d] = J[1, d] * mk + w2 * p[0] - w0 * p[2]
                Jp[2, d] = J[2, d] * mk + w0 * p[1] - w1 * p[0]
            for i in range(3):
                sv = 0.0
                for d in range(n):
                    sv += Jp[i, d] * v[d]
                pd[i] = sv
            for d in range(n):
                mk = support[b, d]
                if mk == 0.0:
                    Jpd[0, d] = Jpd[1, d] = Jpd[2, d] = 0.0
                    continue
                w0, w1, w2 = J[3, d] * mk, J[4, d] * mk, J[5, d] * mk
                u0, u1, u2 = dJ[3, d] * mk, dJ[4, d] * mk, dJ[5, d] * mk
                Jpd[0, d] = dJ[0, d] * mk + u1 * p[2] - u2 * p[1] + w1 * pd[2] - w2 * pd[1]
                Jpd[1, d] = dJ[1, d] * mk + u2 * p[0] - u0 * p[2] + w2 * pd[0] - w0 * pd[2]
                Jpd[2, d] = dJ[2, d] * mk + u0 * p[1] - u1 * p[0] + w0 * pd[1] - w1 * pd[0]
            shape_distance(kinds[j], params[j], p, grad, hess)
            for i in range(3):
                rel[i] = pd[i] - mot[j, i]
            hds[k] = grad[0] * rel[0] + grad[1] * rel[1] + grad[2] * rel[2]
            hd += w[k] * hds[k]
            for i in range(3):
                Hr[i] = hess[i, 0] * rel[0] + hess[i, 1] * rel[1] + hess[i, 2] * rel[2]
            gv[k] = grad[0] * mot[j, 0] + grad[1] * mot[j, 1] + grad[2] * mot[j, 2]
            gvd[k] = (
                Hr[0] * mot[j, 0]
                + Hr[1] * mot[j, 1]
                + Hr[2] * mot[j, 2]
                + grad[0] * mot[j, 3]
                + grad[1] * mot[j, 4]
                + grad[2] * mot[j, 5]
            )
            if psi > 0.0:
                gn = np.sqrt(grad[0] * grad[0] + grad[1] * grad[1] + grad[2] * grad[2])
                g0, g1, g2 = grad[0] / gn, grad[1] / gn, grad[2] / gn  # ĝ, and ĝ̇ = (I − ĝĝᵀ) ∇²φ rel / |∇φ|
                gh = g0 * Hr[0] + g1 * Hr[1] + g2 * Hr[2]
                n0, n1, n2_ = (Hr[0] - g0 * gh) / gn, (Hr[1] - g1 * gh) / gn, (Hr[2] - g2 * gh) / gn
                ce = g0 * opts[12] + g1 * opts[13] + g2 * opts[14]
                cde = n0 * opts[12] + n1 * opts[13] + n2_ * opts[14]
                r0, r1, r2 = opts[12] - ce * g0, opts[13] - ce * g1, opts[14] - ce * g2
                s0, s1, s2 = -cde * g0 - ce * n0, -cde * g1 - ce * n1, -cde * g2 - ce * n2_
                for d in range(n):
                    Om[k, d] = Jp[0, d] * r0 + Jp[1, d] * r1 + Jp[2, d] * r2
                    Omd[k, d] = (
                        Jpd[0, d] * r0
                        + Jpd[1, d] * r1
                        + Jpd[2, d] * r2
                        + Jp[0, d] * s0
                        + Jp[1, d] * s1
                        + Jp[2, d] * s2
                    )
            for d in range(n):
                A[k, d] = Jp[0, d] * grad[0] + Jp[1, d] * grad[1] + Jp[2, d] * grad[2]
                Ad[k, d] = (
                    Jpd[0, d] * grad[0]
                    + Jpd[1, d] * grad[1]
                    + Jpd[2, d] * grad[2]
                    + Jp[0, d] * Hr[0]
                    + Jp[1, d] * Hr[1]
                    + Jp[2, d] * Hr[2]
                )
        for d in range(n):
            a[d] = 0.0
            ad[d] = 0.0
            om[d] = 0.0
            omd[d] = 0.0
        ht = htd = 0.0
        for k in range(K):
            if w[k] == 0.0:
                continue
            wd = w[k] * (hd - hds[k]) / tau  # the soft-min weights' rate
            for d in range(n):
                a[d] += w[k] * A[k, d]
                ad[d] += wd * A[k, d] + w[k] * Ad[k, d]
            if psi > 0.0:
                for d in range(n):
                    om[d] += w[k] * Om[k, d]
                    omd[d] += wd * Om[k, d] + w[k] * Omd[k, d]
            ht -= w[k] * gv[k]
            htd -= wd * gv[k] + w[k] * gvd[k]
        if m > 0:  # J⁺J a: the task's part of a (u = W a, W = I − (1 − ρ) J⁺J; a_N = a − J⁺J a)
            for i in range(m):
                sv = svd = 0.0
                for d in range(n):
                    sv += Jt[i, d] * a[d]
                    svd += dJt[i, d] * a[d] + Jt[i, d] * ad[d]
                ra[i] = sv
                rad[i] = svd
            damped_level_into(Jt, dJt, ra, rad, zero, zero, lam_t, pa, pad)
            for d in range(n):
                u[d] = a[d] - (1.0 - rho) * pa[d]
                ud[d] = ad[d] - (1.0 - rho) * pad[d]
                aN[d] = a[d] - pa[d]
                aNd[d] = ad[d] - pad[d]
            sig = sigma
        else:  # a square arm: W = I, no null space to yield in
            for d in range(n):
                u[d] = a[d]
                ud[d] = ad[d]
                aN[d] = 0.0
                aNd[d] = 0.0
            sig = 0.0
        cur[:] = theta  # the constraints one after another: each pushes the field as the last left it
        curd[:] = beta
        _push(
            a,
            ad,
            u,
            ud,
            h,
            hd,
            ht,
            htd,
            D,
            gamma,
            eps,
            mu2,
            kappa,
            eps_t,
            aN,
            aNd,
            sig,
            om,
            omd,
            psi,
            cur,
            curd,
            theta,
            beta,
        )
    L = vi.shape[0]
    for i in range(2 * L):
        h = HL[i]
        if h >= DL:
            continue
        active += 1
        d = vi[i % L]
        sgn = 1.0 if i < L else -1.0
        for e in range(n):
            a[e] = 0.0
            ad[e] = 0.0
        a[d] = sgn
        cur[:] = theta  # the limits last: what the obstacles' pushes left is kept inside them
        curd[:] = beta
        _push(
            a,
            ad,
            a,
            ad,
            h,
            sgn * v[d],
            0.0,
            0.0,
            DL,
            gamma,
            eps,
            0.0,
            0.0,
            0.0,
            zero,
            zero,
            0.0,
            zero,
            zero,
            0.0,
            cur,
            curd,
            theta,
            beta,
        )
    return active


class AvoidField(JointField):
    """ϑ = ϑ₀ + Σ_i λ_i a_i: a joint field kept clear of obstacles and inside its joint limits.

    See :func:`avoid` (arguments) and the module docstring (the law). Links
    are capsules (:class:`LinkCapsule`), each covered by spheres
    (:func:`sphere_cover`) so that every link–obstacle distance is a smooth
    point–shape distance. ``time`` [s] is where moving obstacles are
    evaluated (:meth:`set_time`); β then includes ∂ϑ/∂t.

    Attributes:
        field: the wrapped joint field ϑ₀.
        obstacles: the obstacles, a tuple.
        links: the link capsules, a list of :class:`LinkCapsule`.
        margin, influence, rate, smoothing, tangent: see :func:`avoid`.
        time: the time [s] at which moving obstacles are placed.
    """

    def __init__(
        self,
        field: JointField,
        robot: Robot,
        obstacles: tuple[Obstacle, ...],
        margin: float,
        links: list[LinkCapsule],
        joint_limits: bool,
        influence: float,
        rate: float,
        smoothing: float,
        tangent: float,
        task_weight: float,
        limit_margin: float,
        limit_influence: float,
        null_yield: float = 0.0,
        circulation: float = 0.0,
        circulation_axis: Any = (0.0, 0.0, 1.0),
    ) -> None:
        """Use :func:`avoid`."""
        self.field, self.robot, self._arm = field, robot, robot
        self.nq, self.nv = robot.nq, robot.nv
        self.obstacles, self.links = obstacles, links
        self.margin, self.influence, self.rate, self.smoothing = margin, influence, rate, smoothing
        self.tangent = tangent
        self.task_weight = task_weight if robot.task_dim < robot.nv else 1.0
        self.null_yield = null_yield if robot.task_dim < robot.nv else 0.0
        self.circulation = circulation
        self.circulation_axis = np.asarray(circulation_axis, dtype=float) / np.linalg.norm(circulation_axis)
        self._noJ = np.zeros((0, robot.nv))
        self.softness = 0.01  # τ [m] of the soft-min over the cover spheres
        self.joint_limits, self.limit_margin, self.limit_influence = (
            joint_limits,
            limit_margin,
            limit_influence,
        )
        self._time = 0.0  # obstacles as given (the parameters below are at t = 0)
        model = robot.model
        self._model, self._data = (
            model,
            model.createData(),
        )  # its own Data: the wrapped field's is not touched
        bodies = sorted({model.getJointId(c.joint) for c in links})
        self._bodies = bodies
        owner, local, radii = [], [], []
        for c in links:
            centres, r = sphere_cover(np.array(c.a), np.array(c.b), c.radius)
            owner += [bodies.index(model.getJointId(c.joint))] * len(centres)
            local.append(centres)
            radii += [r] * len(centres)
        self._owner = np.array(owner, dtype=np.int64)
        self._local = np.ascontiguousarray(np.vstack(local))
        self._radii = np.array(radii)
        support = np.zeros((len(bodies), robot.nv))
        for b, j in enumerate(bodies):
            for s in model.supports[j]:
                if s > 0:
                    support[b, model.idx_vs[s] : model.idx_vs[s] + model.nvs[s]] = 1.0
        self._support = support
        self._kinds = np.array([o.kind for o in obstacles], dtype=np.int64)
        self._params = np.ascontiguousarray(
            np.array([o.parameters(0.0) for o in obstacles]).reshape(-1, NPARAM)
        )
        self._vel = np.zeros((len(obstacles), 6))  # each obstacle's (ḋ, d̈)
        self._bounds = np.array(
            [lower_bound(o.kind, p) for o, p in zip(obstacles, self._params, strict=True)]
        )
        self._bounds = self._bounds.reshape(-1, 6)
        self._moving = [i for i, o in enumerate(obstacles) if o.moving]
        K = self._owner.shape[0]
        self._P, self._H = np.empty((K, 3)), np.empty((K, len(obstacles)))
        self._HC = np.empty(len(obstacles))
        qi, vi, lo, hi = [], [], [], []
        if joint_limits:
            for j in range(1, model.njoints):
                if model.nqs[j] != model.nvs[j]:
                    continue  # continuous or free joints: no position limits
                for e in range(model.nqs[j]):
                    i = model.idx_qs[j] + e
                    if np.isfinite(model.lowerPositionLimit[i]) and np.isfinite(model.upperPositionLimit[i]):
                        qi.append(i)
                        vi.append(model.idx_vs[j] + e)
                        lo.append(model.lowerPositionLimit[i])
                        hi.append(model.upperPositionLimit[i])
        self._qi, self._vi = np.array(qi, dtype=np.int64), np.array(vi, dtype=np.int64)
        self._lo, self._hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
        for i in range(len(lo)):
            if hi[i] - lo[i] <= 2.0 * limit_margin:
                raise InputError(
                    f"limit_margin = {limit_margin:g} rad leaves no room in joint coordinate q[{qi[i]}] "
                    f"(limits [{lo[i]:g}, {hi[i]:g}]): expected less than half its range",
                    "limit_margin",
                )
        self._HL = np.empty(2 * len(lo))
        self.last_active = 0
        # the reach bound: where the last full check left every clearance beyond the influence distance
        # by `_slack`, a configuration that has moved less than that needs no kinematics (ϑ = ϑ₀ there)
        reach = [
            max(float(np.linalg.norm(self._local[k])) for k in np.flatnonzero(self._owner == b))
            for b in range(len(bodies))
        ]
        self._reach = reach_weights(model, bodies, reach)
        self._disp = np.zeros((len(obstacles), 3))  # each obstacle's displacement d(time) [m]
        self._anchor_q, self._anchor_disp = np.zeros(robot.nq), np.zeros((len(obstacles), 3))
        self._slack = -1.0  # [m]; ≤ 0: no anchor
        # τ, D, γ, ε, μ², κ, ε_t, λ of J⁺, ρ, D of the limits, σ, ψ, e: the push's scalars, one array
        self._opts = np.array(
            [
                self.softness,
                influence,
                rate,
                smoothing,
                1e-6,
                tangent,
                0.01,
                1e-3,
                self.task_weight,
                limit_influence,
                self.null_yield,
                circulation,
                *self.circulation_axis,
            ]
        )

    # ------------------------------------------------------------------ time
    def is_timed(self) -> bool:
        """Whether an obstacle moves (or the wrapped field depends on time): controllers then set the time."""
        return bool(self._moving) or super().is_timed()

    @property
    def time(self) -> float:
        """The time [s] at which moving obstacles are placed; setting it places them."""
        return self._time

    @time.setter
    def time(self, t: float) -> None:
        self._time = real(t, "t", "s")
        self._place()

    def set_time(self, t: float) -> None:
        """Place moving obstacles at time t [s] (no effect on fixed ones), and the wrapped field at t."""
        self.time = t
        super().set_time(self.time)

    def _wrapped_fields(self) -> tuple[JointField, ...]:
        return (self.field,)

    def _place(self) -> None:
        for i in self._moving:
            o = self.obstacles[i]
            d, dd, ddd = o.motion_state(self.time)
            self._params[i] = o._moved(d)
            self._disp[i] = d
            self._bounds[i] = lower_bound(o.kind, self._params[i])
            self._vel[i, :3], self._vel[i, 3:] = dd, ddd

    def task_field(self) -> TaskField | None:
        """The wrapped field's task field (the contour or point it follows), if any."""
        return self.field.task_field()

    # ------------------------------------------------------------------ the law
    def _clearances(self, q: FloatArray, fast: bool = False) -> tuple[float, float]:
        data = self._data
        pin.forwardKinematics(self._model, data, q)
        oMi = data.oMi.tolist()  # one list, then a 4x4 array per body: the cheapest reading measured
        Ms = np.array([oMi[j].homogeneous for j in self._bodies])
        h = avoid_clearances(
            Ms,
            self._owner,
            self._local,
            self._radii,
            self._kinds,
            self._params,
            self.margin,
            self.softness,
            self._bounds,
            self.influence if fast else np.inf,
            self._P,
            self._H,
            self._HC,
        )
        hl = limit_clearances(q, self._qi, self._lo, self._hi, self.limit_margin, self._HL)
        return h, hl

    def velocity_and_rate(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(ϑ [rad/s], β [rad/s²]): ϑ₀, β₀ of the wrapped field, pushed by every constraint within reach.

        Returns the wrapped field's own arrays (bit for bit) when every link is
        farther than margin + influence from every obstacle and every joint
        farther than limit_margin + limit_influence from its limits. Between
        samples the check is skipped while :func:`reach_moved` proves that no
        link or obstacle has moved enough, since the last full check, to come
        within reach (arms of revolute and continuous joints): the same result,
        no kinematics.
        """
        if not math.isfinite(q.dot(q) + v.dot(v)):  # one cheap test; the named error otherwise
            finite_point(self, q, "q")
            finite_point(self, v, "v")
        th0, be0 = joint_velocity(self.field, q, v)
        if (
            self._slack > 0.0
            and self._reach is not None
            and reach_moved(q, self._anchor_q, self._reach, self._disp, self._anchor_disp) < self._slack
            and limit_clearances(q, self._qi, self._lo, self._hi, self.limit_margin, self._HL)
            >= self.limit_influence
        ):  # every h_j > D still (reach_moved): the result the full check would give, without it
            self.last_active = 0
            return th0, be0
        h, hl = self._clearances(q, fast=True)
        self._slack = h - self.influence
        if self._slack > 0.0 and self._reach is not None:
            self._anchor_q[:], self._anchor_disp[:] = q, self._disp
        if h >= self.influence and hl >= self.limit_influence:
            self.last_active = 0
            return th0, be0
        data = self._data
        pin.computeJointJacobiansTimeVariation(self._model, data, q, v)
        if self.task_weight < 1.0 or self.null_yield > 0.0:
            fid, ax = self._arm.ee_frame_id, self._arm._ax
            pin.updateFramePlacement(self._model, data, fid)
            Jt = pin.getFrameJacobian(self._model, data, fid, _LWA)[ax]
            dJt = pin.getFrameJacobianTimeVariation(self._model, data, fid, _LWA)[ax]
        else:
            Jt = dJt = self._noJ
        n = self.nv
        theta, beta = np.empty(n), np.empty(n)
        self.last_active = avoid_correction(
            th0,
            be0,
            v,
            self._P,
            self._owner,
            data.J,
            data.dJ,
            self._support,
            self._H,
            self._HC,
            self._kinds,
            self._params,
            self._vel,
            Jt,
            dJt,
            self._vi,
            self._HL,
            self._opts,
            theta,
            beta,
        )
        return theta, beta

    # ------------------------------------------------------------------ measures
    def clearances(self, Q: Any, t: Any = None) -> FloatArray:
        """Smallest link–obstacle clearance [m] of each row of Q (n, nq): min φ(p_k) − r_k over the covers.

        A lower bound of the true distance between the link capsules and the
        obstacles (the covers contain the capsules; the box's φ is a lower
        bound). t: None (obstacles at :attr:`time`) or the time [s] of each row.
        """
        Q = rows(Q, self.nq, "Q", "configurations")
        ts = None if t is None else vector(t, Q.shape[0], "t", "(n,) times [s]")
        out = np.empty(Q.shape[0])
        keep = self.time
        try:
            for i in range(Q.shape[0]):
                if ts is not None and self._moving:
                    self.time = float(ts[i])
                out[i] = self._clearances(Q[i])[0] + self.margin
        finally:
            self.time = keep
        return out

    def closest_points(self, q: Any) -> list[tuple[FloatArray, FloatArray, float]]:
        """For each obstacle, (point on the link surface [m], point on the obstacle [m], clearance [m]) at q.

        The closest cover sphere to each obstacle; the obstacle's point is
        x − φ∇φ (exact for the sphere and capsule, close for the box). For
        the viewer's segments.
        """
        q = vector(q, self.nq, "q", "(nq,)")
        self._clearances(q)
        out = []
        grad, hess = np.empty(3), np.empty((3, 3))
        for j, o in enumerate(self.obstacles):
            k = int(np.argmin(self._H[:, j]))
            p = self._P[k].copy()
            phi = shape_distance(o.kind, self._params[j], p, grad, hess)
            g = grad / max(float(np.linalg.norm(grad)), 1e-12)
            out.append((p - self._radii[k] * g, p - phi * g, float(phi - self._radii[k])))
        return out

    def cover(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(joint ids (K,), centres (K, 3) in their joint frames [m], radii (K,) [m]) of the link covers."""
        return np.array(self._bodies)[self._owner], self._local.copy(), self._radii.copy()

    def __repr__(self) -> str:
        """Wrapped field, obstacles and margin."""
        return f"AvoidField({self.field!r}, obstacles={list(self.obstacles)!r}, margin={self.margin:g})"


def _fraction(x: Any, name: str) -> float:
    val = positive_scalar(x, name)
    if val > 1.0:
        raise InputError(f"{name} must be in (0, 1], got {x!r}", name)
    return val


def _unit(x: Any, name: str) -> float:
    val = positive_scalar(x, name, allow_zero=True)
    if val > 1.0:
        raise InputError(f"{name} must be in [0, 1], got {x!r}", name)
    return val


def avoid(
    field: JointField | TaskField | PoseField,
    robot: Robot,
    obstacles: Any,
    margin: float = 0.05,
    links: Any = None,
    joint_limits: bool = True,
    *,
    influence: float = 0.05,
    rate: float = 4.0,
    smoothing: float = 0.01,
    tangent: float = 1.0,
    task_weight: float = 0.1,
    null_yield: float | None = None,
    circulation: float | None = None,
    circulation_axis: Any = (0.0, 0.0, 1.0),
    link_radius: Any = 0.05,
    limit_margin: float = 0.05,
    limit_influence: float = 0.2,
) -> AvoidField:
    """Wrap a field so that every listed link keeps ``margin`` from every obstacle and joints stay in limits.

    The law (a closed-form barrier push per constraint, module docstring):
    ϑ = ϑ₀ + Σ_i g(h_i) S(−γh_i − a_i·ϑ₀) a_i / (‖a_i‖² + μ²), μ = 1e-3 m/rad,
    in the metric W, with a tangential part, after the posture's yield.
    Beyond ``influence`` (every link farther than margin + influence from
    every obstacle, every joint farther than limit_margin + limit_influence
    from its limits) ϑ = ϑ₀ exactly. β = Dϑ·v is exact (analytic).

    Args:
        field: a JointField, or a TaskField / PoseField (mapped with
            :func:`~vfc_pin.fields.task_to_joint` first).
        robot: the Robot the field drives.
        obstacles: a :class:`~vfc_pin.fields.Sphere`, :class:`~vfc_pin.fields.Box`,
            :class:`~vfc_pin.fields.Capsule`, or a sequence of them (may be empty:
            joint limits only).
        margin: clearance [m] > 0 kept between the links' capsules and the obstacles.
        links: None (every moving link, :func:`link_capsules` with ``link_radius``),
            joint names (those links only), or :class:`LinkCapsule` objects.
        joint_limits: also keep every bounded joint ``limit_margin`` inside its limits.
        influence: D [m] > 0: the push starts where the clearance minus margin
            falls below D and is full below D/2.
        rate: γ [1/s] > 0 of the barrier condition ḣ ≥ −γh.
        smoothing: ε [m/s] > 0 of the smooth max S.
        tangent: κ ≥ 0: how much of the speed taken out towards an obstacle is
            given back along its boundary (ϑ₀'s tangential part); 0: none.
        task_weight: ρ in (0, 1] on a redundant arm: the push's metric is
            W = I − (1 − ρ) J⁺J, so it moves the links through the task's null
            space first and the task point ρ times as readily; 1: the Euclidean
            metric (always, on a square arm).
        null_yield: σ in [0, 1] on a redundant arm: how much of ϑ₀'s motion in the
            task's null space against a constraint in reach (a posture field pulling
            the links back towards an obstacle) is taken out before the push, so the
            posture yields while the push moves the links through the null space;
            0: none, the posture and the push can balance at a spurious equilibrium;
            1 removes those, but the links then drift through the null space while in
            reach, which costs a contour its tracking. None (the default): 1 when the
            wrapped field goes to a point (a :class:`~vfc_pin.fields.TaskPointAttractor`),
            0 otherwise (docs/obstacles.md: measured both ways).
        circulation: ψ ≥ 0: where ϑ₀ points straight at an obstacle (its part along
            the boundary, which κ gives the speed back along, is zero: a stall in
            front of a face), give the speed back along the boundary towards
            ``circulation_axis`` instead: the closest points' joint motion
            J_pᵀ (e − (ĝ·e) ĝ), ĝ the obstacle's outward normal, weighed ψ against ϑ₀'s
            own tangential part. 0: none. None (the default): 0.25 for a field that
            goes to a point, 0 otherwise (a contour is better left to its own
            tangential part). Needs ``tangent`` > 0.
        circulation_axis: e (3,), the world direction to go round obstacles
            towards (normalised; default +z, over them). No circulation where the
            normal is along e (the obstacle's top and bottom), and none on an arm
            whose tool cannot move along e (a planar arm in the x–y plane: give
            an axis in its plane).
        link_radius: [m] of the default capsules: a number, or a dict joint name -> radius.
        limit_margin: [rad] > 0 kept from each joint limit.
        limit_influence: [rad] > 0, the influence distance of the limits.

    Raises:
        InputError: a bad argument (named), e.g. an obstacle that is not a shape
            or a margin ≤ 0.
    """
    check_robot(robot)
    if isinstance(field, (TaskField, PoseField)):
        field = task_to_joint(field, robot)
    if not isinstance(field, JointField):
        raise InputError(
            f"field must be a JointField, a TaskField or a PoseField, got {describe(field)}", "field"
        )
    if (field.nq, field.nv) != (robot.nq, robot.nv):
        raise InputError(
            f"field is for (nq, nv) = {(field.nq, field.nv)}, but the robot has {(robot.nq, robot.nv)}",
            "field",
        )
    obs = check_obstacles(obstacles)
    margin = positive_scalar(margin, "margin", "m")
    to_point = isinstance(field.task_field(), TaskPointAttractor)  # it must get past: yield, circulate
    if null_yield is None:
        null_yield = 1.0 if to_point else 0.0
    if circulation is None:
        circulation = 0.25 if to_point else 0.0
    axis = vector(circulation_axis, 3, "circulation_axis", "(3,) world direction")
    if not np.linalg.norm(axis) > 0.0:
        raise InputError("circulation_axis must be a non-zero (3,) direction, got zeros", "circulation_axis")
    caps = _check_links(robot, links, link_radius)
    return AvoidField(
        field,
        robot,
        obs,
        margin,
        caps,
        flag(joint_limits, "joint_limits"),
        positive_scalar(influence, "influence", "m"),
        positive_scalar(rate, "rate", "1/s"),
        positive_scalar(smoothing, "smoothing", "m/s"),
        positive_scalar(tangent, "tangent", allow_zero=True),
        _fraction(task_weight, "task_weight"),
        positive_scalar(limit_margin, "limit_margin", "rad"),
        positive_scalar(limit_influence, "limit_influence", "rad"),
        _unit(null_yield, "null_yield"),
        positive_scalar(circulation, "circulation", allow_zero=True),
        axis,
    )


__all__ = ["AvoidField", "LinkCapsule", "avoid", "link_capsules", "sphere_cover"]
