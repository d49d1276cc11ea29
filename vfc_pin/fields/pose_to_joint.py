"""Mapping a pose field (ν, ω_d) to a joint-space field ϑ(q) with the frame's 6-D Jacobian, with exact β."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from .._checks import FloatArray
from .._compiled import inverse, law, matmul, matvec
from ..exceptions import InputError
from .base import (
    JointField,
    TaskField,
    damped_level_into,
    mapping_options,
    regular_inverse,
    square_level_into,
)
from .pose import PoseField

if TYPE_CHECKING:
    from ..robot import Robot


@law
def pose_rows(
    J: FloatArray,
    Jd: FloatArray,
    xi: FloatArray,
    dxi: FloatArray,
    S: FloatArray,
    Sd: FloatArray,
    full: bool,
    A: FloatArray,
    Ad: FloatArray,
    b: FloatArray,
    bd: FloatArray,
) -> None:
    """The rows A = [J_v; S J_ω], Ȧ, and targets b = [ν; S ω_d], ḃ of :class:`PoseToJointField`, into A … bd.

    ``full`` (a fixed rotation, S = I): the ω rows as they are; else S (k, 3)
    and its rate Ṡ: Ȧ2 = Ṡ J_ω + S J̇_ω, ḃ2 = Ṡ ω_d + S ω̇_d. xi = (ν, ω_d),
    dxi = Dξ J v its rate.
    """
    n = J.shape[1]
    for i in range(3):
        for j in range(n):
            A[i, j], Ad[i, j] = J[i, j], Jd[i, j]
        b[i], bd[i] = xi[i], dxi[i]
    k = 3 if full else S.shape[0]
    for r in range(k):
        if full:
            for j in range(n):
                A[3 + r, j], Ad[3 + r, j] = J[3 + r, j], Jd[3 + r, j]
            b[3 + r], bd[3 + r] = xi[3 + r], dxi[3 + r]
            continue
        for j in range(n):
            a = 0.0
            ad = 0.0
            for c in range(3):
                a += S[r, c] * J[3 + c, j]
                ad += Sd[r, c] * J[3 + c, j] + S[r, c] * Jd[3 + c, j]
            A[3 + r, j], Ad[3 + r, j] = a, ad
        t = 0.0
        td = 0.0
        for c in range(3):
            t += S[r, c] * xi[3 + c]
            td += Sd[r, c] * xi[3 + c] + S[r, c] * dxi[3 + c]
        b[3 + r], bd[3 + r] = t, td


@law
def map_pose_velocity(
    J: FloatArray,
    Jd: FloatArray,
    xi: FloatArray,
    Dxi: FloatArray,
    v: FloatArray,
    S: FloatArray,
    Sd: FloatArray,
    full: bool,
    tn: FloatArray,
    bn: FloatArray,
    lam: float,
    weighted: bool,
    wt: float,
    sigma_min: float,
    singular_damping: float,
    theta: FloatArray,
    beta: FloatArray,
) -> int:
    """ϑ and its exact β of :class:`PoseToJointField` (class docstring), into ``theta``, ``beta``.

    The one body of :meth:`PoseToJointField.velocity_and_rate`, after its
    Pinocchio pass (J, J̇ (6, nv) at q, v), the pose field's ξ (6,), Dξ (6, 6)
    and the orientation's S, Ṡ (:func:`pose_rows`); (tn, bn) = (ϑ_N, β_N) of
    the null-space field (zero without one). λ = 0: A⁻¹b, β = A⁻¹(ḃ − Ȧϑ)
    while 1/‖A⁻¹‖_F >= σ_min, else λ = ``singular_damping``; then one damped
    level on [A1; w A2] (``weighted``), or position first and the orientation
    through N1 = I − P1A1, P1 = A1ᵀG1, G1 = (A1A1ᵀ)⁻¹ (damped, (A1A1ᵀ + λ²I)⁻¹,
    only where 1/‖G1‖_F < σ_min²), Ṗ1 = Ȧ1ᵀG1 − P1(Ȧ1A1ᵀ + A1Ȧ1ᵀ)G1,
    Ṅ1 = −(Ṗ1A1 + P1Ȧ1). Returns 1 if the square A was found singular, else 0.
    """
    n = J.shape[1]
    m = 3 + (3 if full else S.shape[0])
    V, dxi = np.empty(6), np.empty(6)
    matvec(J, v, V)
    matvec(Dxi, V, dxi)  # ξ̇ = Dξ (J v)
    A, Ad, b, bd = np.empty((m, n)), np.empty((m, n)), np.empty(m), np.empty(m)
    pose_rows(J, Jd, xi, dxi, S, Sd, full, A, Ad, b, bd)
    singular = 0
    if lam == 0.0:
        if square_level_into(A, Ad, b, bd, sigma_min, theta, beta):
            return 0
        singular = 1
        lam = singular_damping
    if weighted:
        for i in range(3, m):
            for j in range(n):
                A[i, j] *= wt
                Ad[i, j] *= wt
            b[i] *= wt
            bd[i] *= wt
        _level(A, Ad, b, bd, tn, bn, lam, A, Ad, theta, beta)
        return singular
    A1, A1d, A2, A2d = A[:3], Ad[:3], A[3:], Ad[3:]
    th1, thd1 = np.empty(n), np.empty(n)
    _level(A1, A1d, b[:3], bd[:3], tn, bn, lam, A1, A1d, th1, thd1)
    # N1: the exact projector while A1 is regular (a damped one would let the orientation step, up
    # to ~1/λ² large in directions A1N1 nearly kills, leak into the position)
    H, G1 = np.empty((3, 3)), np.empty((3, 3))
    A1t, A1dt = A1.T.copy(), A1d.T.copy()
    matmul(A1, A1t, H)
    det = (
        H[0, 0] * (H[1, 1] * H[2, 2] - H[1, 2] * H[2, 1])
        - H[0, 1] * (H[1, 0] * H[2, 2] - H[1, 2] * H[2, 0])
        + H[0, 2] * (H[1, 0] * H[2, 1] - H[1, 1] * H[2, 0])
    )
    regular = False
    if det > 0.0 and inverse(H, G1):
        fro = 0.0
        for i in range(3):
            for j in range(3):
                fro += G1[i, j] * G1[i, j]
        regular = fro * sigma_min * sigma_min < 1.0
    if not regular:
        for i in range(3):
            H[i, i] += lam * lam
        inverse(H, G1)
    P1, P1d, X, XG = np.empty((n, 3)), np.empty((n, 3)), np.empty((3, 3)), np.empty((3, 3))
    matmul(A1t, G1, P1)
    T1, T2 = np.empty((3, 3)), np.empty((3, 3))
    matmul(A1d, A1t, T1)
    matmul(A1, A1dt, T2)
    for i in range(3):
        for j in range(3):
            X[i, j] = T1[i, j] + T2[i, j]
    matmul(X, G1, XG)
    T3 = np.empty((n, 3))
    matmul(A1dt, G1, P1d)
    matmul(P1, XG, T3)
    for i in range(n):
        for j in range(3):
            P1d[i, j] -= T3[i, j]
    N1, N1d, T4 = np.empty((n, n)), np.empty((n, n)), np.empty((n, n))
    matmul(P1, A1, N1)
    matmul(P1d, A1, N1d)
    matmul(P1, A1d, T4)
    for i in range(n):
        for j in range(n):
            N1[i, j] = (1.0 if i == j else 0.0) - N1[i, j]
            N1d[i, j] = -(N1d[i, j] + T4[i, j])
    k = m - 3
    At, Atd, T5 = np.empty((k, n)), np.empty((k, n)), np.empty((k, n))
    matmul(A2, N1, At)
    matmul(A2d, N1, Atd)
    matmul(A2, N1d, T5)
    for i in range(k):
        for j in range(n):
            Atd[i, j] += T5[i, j]
    _level(A2, A2d, b[3:], bd[3:], th1, thd1, lam, At, Atd, theta, beta)
    return singular


@law
def _level(
    A: FloatArray,
    Ad: FloatArray,
    b: FloatArray,
    bd: FloatArray,
    t0: FloatArray,
    td0: FloatArray,
    lam: float,
    B: FloatArray,
    Bd: FloatArray,
    theta: FloatArray,
    beta: FloatArray,
) -> None:
    """One damped level through (B, Ḃ) on r = b − A t0, ṙ = ḃ − Ȧ t0 − A ṫ0 (:func:`damped_level_into`)."""
    m = A.shape[0]
    r, rd, u, ud, w = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    matvec(A, t0, u)
    matvec(Ad, t0, ud)
    matvec(A, td0, w)
    for i in range(m):
        r[i] = b[i] - u[i]
        rd[i] = bd[i] - ud[i] - w[i]
    damped_level_into(B, Bd, r, rd, t0, td0, lam, theta, beta)


class PoseToJointField(JointField):
    """ϑ(q) from a :class:`~vfc_pin.fields.PoseField`: the tip follows ν, the tool turns at ω_d.

    The rows are those of the frame's ``LOCAL_WORLD_ALIGNED`` Jacobian
    J = [J_v; J_ω] (``Robot.frame_kinematics``): position A1 = J_v with target
    b1 = ν(y), orientation A2 = S J_ω with b2 = S ω_d(R, y), where S (k × 3)
    holds the k constrained angular directions (I for a fixed rotation; two
    rows normal to the tool axis for :class:`~vfc_pin.fields.ToolAxis`).

    - Square (3 + k = nv) and ``damping = 0``: ϑ = A⁻¹b, β = A⁻¹(ḃ − Ȧϑ) with
      A = [A1; A2] (a 6-joint arm holding a full pose); near a singularity
      (1/‖A⁻¹‖_F < ``sigma_min``) it switches to the damped mapping below with
      ``singular_damping`` and sets ``last_singular``.
    - ``priority="weighted"``: one damped least-squares level,
      ϑ = ϑ_N + A⁺(b − Aϑ_N), A = [A1; w A2], b = [b1; w b2],
      A⁺ = Aᵀ(AAᵀ + λ²I)⁻¹.
    - ``priority="position"``: position first, then the orientation in its
      null space N1 = I − A1ᵀ(A1A1ᵀ)⁻¹A1 (Siciliano–Slotine):
      ϑ1 = ϑ_N + A1⁺(b1 − A1ϑ_N), ϑ = ϑ1 + (A2N1)⁺(b2 − A2ϑ1); the ``nullspace``
      joint field ϑ_N acts only where neither task does. N1 is the exact
      projector (damped only where σ_min(A1)² < ``sigma_min``), so that the
      orientation step never moves the tip.

    β = Dϑ·v is exact in every case: J̇ from Pinocchio
    (``computeJointJacobiansTimeVariation``, ``getFrameJacobianTimeVariation``),
    ḃ = S Dξ (J v) + Ṡ ξ from the pose field's own Dξ, Ṡ from the orientation
    field, and the derivatives of every damped inverse and of N1; no finite
    differences.
    """

    def __init__(
        self,
        field: PoseField,
        robot: Robot,
        damping: float | None = None,
        nullspace: JointField | None = None,
        sigma_min: float = 1e-6,
        singular_damping: float = 1e-3,
    ) -> None:
        """See :func:`~vfc_pin.fields.task_to_joint`."""
        if not isinstance(field, PoseField):
            raise InputError(f"field must be a PoseField, got {type(field).__name__}", "field")
        if robot.task_axes != "xyz":
            raise InputError(
                f"an orientation field needs a robot loaded with task_axes='xyz' (the tool's full "
                f"position), but the robot {robot.name!r} has task_axes={robot.task_axes!r}",
                "robot",
            )
        self.field = field
        self.robot = robot
        self._arm = robot
        self.nq, self.nv = robot.nq, robot.nv
        self.rows = 3 + field.orientation.constraints
        if self.rows > robot.nv:
            raise InputError(
                f"the pose task has {self.rows} rows (3 position + {field.orientation.constraints} "
                f"orientation) but the robot has only nv = {robot.nv} joints",
                "field",
            )
        self.square = self.rows == robot.nv
        self.damping, self.nullspace, self.sigma_min, self.singular_damping = mapping_options(
            self.square,
            robot,
            damping,
            nullspace,
            sigma_min,
            singular_damping,
            f"{self.rows} task rows < nv = {robot.nv}",
            f"task rows < nv; {self.rows} rows, nv = {robot.nv}",
        )
        self.last_singular = False
        self._zero, self._I3 = np.zeros(robot.nv), np.eye(3)

    def _wrapped_fields(self) -> tuple[JointField, ...]:
        return () if self.nullspace is None else (self.nullspace,)

    def task_field(self) -> TaskField:
        """The position part ν (for distances to its curve and the viewer's overlays)."""
        return self.field.position

    def _directions(self, R: FloatArray, J: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(S, Ṡ) (k, 3) of the orientation at R and ω = J_ω v; I (unused) for a full rotation."""
        orient = self.field.orientation
        if orient.constraints == 3:
            return self._I3, self._I3
        S = orient.directions(R)
        return S, orient.directions_rate(R, S, J[3:] @ v)

    def velocity_and_rate(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(ϑ [rad/s], β [rad/s²]) of the mapping (class docstring); q (nq,), v (nv,) unchecked.

        One Pinocchio pass (p, R, J, J̇), the pose field's (ξ, Dξ), the
        orientation's (S, Ṡ) and the null-space field, then the mapping's one
        (compiled) body :func:`map_pose_velocity`.
        """
        p, R, J, Jd = self._arm.frame_kinematics(q, v)
        xi, D = self.field.velocity_and_jacobian(p, R)
        S, Sd = self._directions(R, J, v)
        ns = self.nullspace
        tn, bn = (self._zero, self._zero) if ns is None else ns.velocity_and_rate(q, v)
        theta, beta = np.empty(self.nv), np.empty(self.nv)
        code = map_pose_velocity(
            J,
            Jd,
            xi,
            D,
            v,
            S,
            Sd,
            self.field.orientation.constraints == 3,
            tn,
            bn,
            self.damping,
            self.field.priority == "weighted",
            self.field.orientation_weight,
            self.sigma_min,
            self.singular_damping,
            theta,
            beta,
        )
        self.last_singular = code == 1
        return theta, beta

    # ------------------------------------------------------------ diagnostics, metrics and overlays
    def stacked_jacobian(self, q: Any) -> FloatArray:
        """A(q) = [J_v; S J_ω], (3 + k, nv): the rows the mapping inverts (:func:`pose_rows`)."""
        q = self._arm.check_q(q)
        zero, n, m = self._zero, self.nv, self.rows
        _, R, J, Jd = self._arm.frame_kinematics(q, zero)
        S, Sd = self._directions(R, J, zero)
        A, Ad, b, bd, six = np.empty((m, n)), np.empty((m, n)), np.empty(m), np.empty(m), np.zeros(6)
        pose_rows(J, Jd, six, six, S, Sd, self.field.orientation.constraints == 3, A, Ad, b, bd)
        return A

    def manipulability(self, q: Any) -> float:
        """Smallest singular value of the stacked rows A(q): how far from a singularity of the pose task."""
        return float(np.linalg.svd(self.stacked_jacobian(q), compute_uv=False)[-1])

    def near_singular(self, q: Any) -> bool:
        """Whether the square, undamped mapping switches to damping at q (else: σ_min(A) < ``sigma_min``)."""
        A = self.stacked_jacobian(q)
        if not self.square or self.damping > 0.0:
            return bool(np.linalg.svd(A, compute_uv=False)[-1] < self.sigma_min)
        return regular_inverse(A, self.sigma_min) is None

    def placements(self, Q: Any) -> tuple[FloatArray, FloatArray]:
        """Tip positions (n, 3) [m] and tool rotations (n, 3, 3) of each row of Q (n, nq)."""
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self.nq:
            raise InputError(f"Q must be (n, {self.nq}), got shape {Q.shape}", "Q")
        arm = self._arm
        model, data, fid = arm.model, arm.data, arm.ee_frame_id
        P, Rs = np.empty((len(Q), 3)), np.empty((len(Q), 3, 3))
        for i, q in enumerate(Q):
            pin.forwardKinematics(model, data, q)
            pl = pin.updateFramePlacement(model, data, fid)
            P[i], Rs[i] = pl.translation, pl.rotation
        return P, Rs

    def orientation_errors(self, Q: Any) -> FloatArray:
        """The orientation part's error [rad] at each row of Q (n, nq): the recorder's metric."""
        P, Rs = self.placements(Q)
        err = self.field.orientation.error
        return np.array([err(R, p) for p, R in zip(P, Rs, strict=True)])

    def tool_axes(self, Q: Any) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(tip positions, tool axes, desired directions), each (n, 3), at the rows of Q (for the viewer)."""
        P, Rs = self.placements(Q)
        axes = self.field.orientation.axes
        Z, D = np.empty_like(P), np.empty_like(P)
        for i in range(len(P)):
            Z[i], D[i] = axes(Rs[i], P[i])
        return P, Z, D

    def __repr__(self) -> str:
        """Pose field, robot, damping and null-space field."""
        return (
            f"PoseToJointField({self.field!r}, robot={self._arm.name!r}, damping={self.damping:g}, "
            f"nullspace={self.nullspace!r})"
        )
