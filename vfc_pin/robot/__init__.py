"""`Robot`: one wrapper around a ``pinocchio.Model`` and its ``Data``.

Pinocchio supplies the true dynamics of (1), M(q) q̈ + C(q, q̇) q̇ + g(q) = τ, and
the kinematics of the task coordinates y(q). The wrapper keeps one
``pinocchio.Data`` per model and never rebuilds it (design page of the docs,
``docs/design.md``, "Speed").

Configuration q is Pinocchio's: a vector of length ``nq``. For revolute and
prismatic joints that is the joint angle [rad] or displacement [m]; a
continuous joint (unbounded revolute) takes two entries (cos θ, sin θ), which
is why ``nq`` may exceed ``nv``. Velocities v, accelerations and torques live
in the tangent space, length ``nv``. Use :meth:`Robot.configuration` to turn
joint angles (length ``nv``) into q, and ``pinocchio.integrate`` (via
:meth:`Robot.integrate`) rather than ``q + v dt``.
"""

from __future__ import annotations

import math
import pickle
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .._checks import (
    FloatArray,
    describe,
    fast_vector,
    floats,
    matrix,
    names,
    per_joint,
    positive_scalar,
    real,
    vector,
)
from .._compiled import law
from .._description import RobotDescription
from .._linalg import symmetric_from_upper
from ..exceptions import FrameNotFoundError, InputError, NonFiniteError, URDFError, URDFNotFoundError
from ._inputs import MAX_INERTIA, _frame_id, _inertia_problem, _is_vec, _parse_task_axes
from ._loaders import RobotLoaders

# The package: the Robot class and the friction law here; its constructors in _loaders.py (the base
# RobotLoaders), the reading and checks of a URDF in _urdf.py, the checks of its other inputs in _inputs.py.

#: default width v_s [rad/s] of the smooth Coulomb model F_c tanh(v / v_s)
COULOMB_WIDTH = 0.02
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@law
def smooth_friction(v: FloatArray, Fv: FloatArray, Fc: FloatArray, inv_width: float) -> FloatArray:
    """τ_f = F_v v + F_c tanh(v / v_s) [N m] for v [rad/s], F_v [N m s/rad], F_c [N m], 1/v_s [s/rad].

    The smooth Coulomb model's one body (compiled; the plant, the exact
    controller's friction cancellation and :meth:`Robot.friction_torque`
    call it); v, F_v, F_c float (nv,) arrays, a new (nv,) array.
    """
    out = np.empty(v.shape[0])
    for i in range(v.shape[0]):
        out[i] = Fv[i] * v[i] + Fc[i] * np.tanh(v[i] * inv_width)
    return out


def bundled_urdf_path(name: str = "cicese_2dof.urdf") -> Path:
    """Path of a URDF shipped with vfc_pin (works installed or from a checkout).

    Args:
        name: the file name of a bundled URDF, e.g. "cicese_2dof.urdf"; nothing
            else (no folders, no ``..``).

    Raises:
        URDFNotFoundError: ``name`` is not a bundled file's name (the message lists them).
    """
    here = Path(__file__).resolve().parents[1]  # vfc_pin/
    folders = [d for d in (here / "urdf", here.parent / "urdf") if d.is_dir()]
    bundled = sorted({f.name for d in folders for f in d.iterdir() if f.suffix == ".urdf" and f.is_file()})
    if not isinstance(name, str) or name not in bundled:
        raise URDFNotFoundError(
            f"name: {describe(name)} is not a bundled URDF; the bundled ones are: {', '.join(bundled)}",
            "name",
        )
    for d in folders:
        if (d / name).is_file():
            return d / name
    raise URDFNotFoundError(f"bundled URDF {name!r} not found beside {here}", "name")  # pragma: no cover


#: the most memory [bytes] Pinocchio's ``Data`` of a model may take (about 33 nv³ bytes: 2 GB at
#: nv ≈ 390); a bigger model is refused before ``createData`` instead of exhausting the machine
MAX_DATA_BYTES = 2 * 2**30


def _data_bytes(nv: int) -> int:
    """Pinocchio's ``Data`` size estimate [bytes]: measured ~33 nv³ (nv = 100: 39 MB, 400: 2.1 GB)."""
    return 40 * nv**3 + 100_000 * nv


class Robot(RobotLoaders):
    """A fixed-base arm: Pinocchio model, one Data, an end-effector frame and task axes.

    The task coordinates are the end-effector frame's origin, in the world frame,
    restricted to ``task_axes`` ("xz" for the paper's planar arm: y1 = x, y2 = z;
    "xyz" for a spatial arm). ``task_dim = len(task_axes)``.

    Attributes:
        model: the ``pinocchio.Model`` (do not attach attributes to it).
        data: the one ``pinocchio.Data`` used by every method.
        visual_model: ``pinocchio.GeometryModel`` for viewers, or None.
        nq, nv: configuration and tangent dimensions.
        task_dim: number of task coordinates.
        joint_names: names of the moving joints, in model order.
        torque_limits: (nv,) [N m or N], from ``<limit effort>``.
        viscous_friction: (nv,) [N m s/rad], from ``<dynamics damping>``.
        coulomb_friction: (nv,) [N m], from ``<dynamics friction>``.
        ee_frame: name of the end-effector frame.
        task_axes: the task axes string.
        description: the URDF or MJCF the robot was loaded from
            (:class:`~vfc_pin.robot.RobotDescription`), or None for a bare model;
            a second engine (MuJoCo) builds its model of the arm from it.
    """

    def __init__(
        self,
        model: pin.Model,
        ee_frame: str | None = None,
        task_axes: str = "xyz",
        visual_model: pin.GeometryModel | None = None,
        name: str | None = None,
        urdf_path: Path | None = None,
        package_dirs: Sequence[str] = (),
        description: RobotDescription | None = None,
    ) -> None:
        """Wrap an existing Pinocchio model (prefer the ``from_*`` constructors)."""
        if not isinstance(model, pin.Model):
            raise InputError(f"model must be a pinocchio.Model, got {type(model).__name__}", "model")
        if model.nv == 0:
            raise URDFError("model has no moving joint (nv = 0)", "model")
        if _data_bytes(model.nv) > MAX_DATA_BYTES:  # before createData, which would take it all
            raise URDFError(
                f"model has nv = {model.nv} joints: Pinocchio's Data would take about "
                f"{_data_bytes(model.nv) / 1e9:.3g} GB (about 40 nv^3 bytes), more than "
                f"vfc_pin.robot.MAX_DATA_BYTES = {MAX_DATA_BYTES / 1e9:.3g} GB; lock the joints the "
                "controller does not drive (locked_joints=...) or raise the limit",
                "model",
            )
        self.model = model
        self.data = model.createData()
        self.visual_model = visual_model
        self.name = name or model.name
        self.urdf_path = urdf_path
        self.package_dirs = list(names(package_dirs, "package_dirs", "folder", paths=True))
        self.description = description
        self.task_axes, self._axes = _parse_task_axes(task_axes)
        # A slice where possible: basic indexing returns views, cheaper on the hot path.
        ax = self._axes
        step = ax[1] - ax[0] if len(ax) > 1 else 1
        regular = step > 0 and all(b - a == step for a, b in zip(ax, ax[1:], strict=False))
        self._ax: slice | list[int] = slice(ax[0], ax[-1] + 1, step) if regular else ax
        self.task_dim = len(self._axes)
        self.nq = model.nq
        self.nv = model.nv
        self.joint_names = [model.names[i] for i in range(1, model.njoints)]
        if ee_frame is None:
            ee_frame = model.frames[len(model.frames) - 1].name
        body_frames = [f.name for f in model.frames if f.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME)]
        if not isinstance(ee_frame, str) or not model.existFrame(ee_frame):
            raise FrameNotFoundError("frame", str(ee_frame), body_frames, "ee_frame")
        self.ee_frame = ee_frame
        self.ee_frame_id = _frame_id(model, ee_frame)
        self.torque_limits = np.array(model.upperEffortLimit, dtype=float).copy()
        self.viscous_friction = np.array(model.damping, dtype=float).copy()
        self.coulomb_friction = np.array(model.friction, dtype=float).copy()
        self._check_friction()
        self._check_inertia()

    # ---------------------------------------------------------------- constructors
    # from_urdf, from_example_robot_data, from_mjcf (and _finish, their common end): class methods of the
    # base RobotLoaders, in _loaders.py

    # ---------------------------------------------------------------- checks
    def _check_inertia(self) -> None:
        """Raise URDFError naming the links of an unphysical body, then the joints that move no inertia.

        Each joint's body (its links, rigidly attached ones merged) must have a
        finite mass >= 0 and a symmetric positive semi-definite inertia whose
        principal moments satisfy the triangle inequality (to 1e-6 relative).
        """
        model = self.model
        for j in range(1, model.njoints):
            I = model.inertias[j]
            why = _inertia_problem(float(I.mass), np.array(I.inertia))
            if why:
                links = [f.name for f in model.frames if f.parentJoint == j and f.type == pin.FrameType.BODY]
                raise URDFError(
                    f"path_or_xml: link(s) {', '.join(map(repr, links)) or '?'} moved by joint "
                    f"{model.names[j]!r}: {why}",
                    "path_or_xml",
                )
        rng = np.random.default_rng(0)
        for _ in range(3):
            q = self.random_configuration(rng)
            M = self.mass_matrix(q)
            big = float(np.max(np.abs(M))) if np.all(np.isfinite(M)) else math.inf
            if big > MAX_INERTIA:
                raise URDFError(
                    f"path_or_xml: the mass matrix M(q) has an entry {big:g} kg m^2 at a sampled "
                    f"configuration, more than MAX_INERTIA = {MAX_INERTIA:g} (sqrt of float64's max, "
                    "1.8e308, with a margin: products of M would overflow); check the masses and lengths",
                    "path_or_xml",
                )
            d = np.diag(M)
            scale = max(float(d.max()), 1e-300)
            bad = [self._dof_joint_name(i) for i in range(self.nv) if d[i] <= 1e-12 * scale]
            if bad:
                raise URDFError(
                    f"path_or_xml: joint(s) {', '.join(sorted(set(bad)))} move no mass or inertia "
                    "(a moving link without <inertial>), so the mass matrix M(q) is singular",
                    "path_or_xml",
                )
            if np.linalg.eigvalsh(M)[0] <= 1e-12 * scale:
                raise URDFError(
                    "path_or_xml: the mass matrix M(q) is singular at a sampled configuration "
                    f"(eigenvalues {np.linalg.eigvalsh(M)}); check the links' <inertial>",
                    "path_or_xml",
                )

    def _check_friction(self) -> None:
        """Raise URDFError naming the joint whose friction coefficient is not finite and >= 0."""
        for values, what, unit in (
            (self.viscous_friction, "viscous friction (damping)", "N m s/rad"),
            (self.coulomb_friction, "Coulomb friction", "N m"),
        ):
            bad = [k for k in range(self.nv) if not (np.isfinite(values[k]) and values[k] >= 0.0)]
            if bad:
                k = bad[0]
                raise URDFError(
                    f"path_or_xml: joint {self._dof_joint_name(k)!r} has {what} {values[k]:g} {unit}, "
                    "expected a finite number >= 0 (<dynamics damping/friction> of a URDF, "
                    "damping/frictionloss of an MJCF)",
                    "path_or_xml",
                )

    def _dof_joint_name(self, k: int) -> str:
        for j in range(1, self.model.njoints):
            jm = self.model.joints[j]
            if jm.idx_v <= k < jm.idx_v + jm.nv:
                return str(self.model.names[j])
        return f"dof {k}"

    def check_q(self, q: Any, name: str = "q") -> FloatArray:
        """Return q as a checked (nq,) float array."""
        return vector(q, self.nq, name, "(nq,)")

    def check_within_limits(self, q: FloatArray, name: str = "q0") -> None:
        """Raise InputError naming the joint if a coordinate of q lies beyond the model's position limits.

        The limits are the URDF's ``<limit lower upper>`` (Pinocchio's
        ``lowerPositionLimit`` / ``upperPositionLimit``); a small tolerance
        (1e-9 of the range) lets a configuration on a limit pass.
        """
        lo, hi = self.model.lowerPositionLimit, self.model.upperPositionLimit
        tol = 1e-9 * np.where(np.isfinite(hi - lo), hi - lo, 1.0)
        bad = np.flatnonzero((q < lo - tol) | (q > hi + tol))
        if bad.size:
            i = int(bad[0])
            joint = next(
                (
                    self.model.names[j]
                    for j in range(1, self.model.njoints)
                    if self.model.idx_qs[j] <= i < self.model.idx_qs[j] + self.model.nqs[j]
                ),
                "?",
            )
            raise InputError(
                f"{name}[{i}] = {q[i]:g} is beyond joint {joint!r}'s limits [{lo[i]:g}, {hi[i]:g}] (the "
                "URDF's <limit lower upper>); the simulated arm has no joint stops",
                name,
            )

    def check_v(self, v: Any, name: str = "v") -> FloatArray:
        """Return v as a checked (nv,) float array."""
        return vector(v, self.nv, name, "(nv,)")

    # ---------------------------------------------------------------- dynamics (1)
    def mass_matrix(self, q: Any) -> FloatArray:
        """M(q) of (1), full symmetric (nv, nv) [kg m^2]."""
        q = fast_vector(q, self.nq, "q", "(nq,)")  # the tuning and a callable M̄(q) call it per sample
        pin.crba(self.model, self.data, q)
        return symmetric_from_upper(self.data.M)

    def coriolis_matrix(self, q: Any, v: Any) -> FloatArray:
        """C(q, v) of (1) in Christoffel form (Ṁ − 2C skew-symmetric), (nv, nv) [N m s]."""
        q, v = self.check_q(q), self.check_v(v)
        return np.array(pin.computeCoriolisMatrix(self.model, self.data, q, v), copy=True)

    def gravity_torque(self, q: Any) -> FloatArray:
        """g(q) of (1), (nv,) [N m]."""
        q = self.check_q(q)
        return np.array(pin.computeGeneralizedGravity(self.model, self.data, q), copy=True)

    def nonlinear_effects(self, q: Any, v: Any) -> FloatArray:
        """C(q, v) v + g(q), (nv,) [N m]."""
        q, v = self.check_q(q), self.check_v(v)
        return np.array(pin.nonLinearEffects(self.model, self.data, q, v), copy=True)

    def forward_dynamics(self, q: Any, v: Any, tau: Any) -> FloatArray:
        """q̈ = M⁻¹(τ − C v − g) by Pinocchio's ABA, (nv,) [rad/s^2].

        Raises:
            NonFiniteError: q̈ overflows (a torque or speed beyond what float64 carries through ABA).
        """
        q, v = self.check_q(q), self.check_v(v)
        tau = vector(tau, self.nv, "tau", "(nv,)")
        a = np.array(pin.aba(self.model, self.data, q, v, tau), copy=True)
        if not np.isfinite(a).all():
            raise NonFiniteError(
                f"forward_dynamics overflows at q = {q.tolist()}, v = {v.tolist()}, tau = {tau.tolist()}: "
                f"q̈ = {a.tolist()}",
                "tau",
            )
        return a

    def friction_torque(self, v: Any, coulomb_width: float = COULOMB_WIDTH) -> FloatArray:
        """Joint friction τ_f = F_v v + F_c tanh(v / v_s) from the URDF, (nv,) [N m].

        A smooth Coulomb model: 76 % of F_c at |v| = v_s, 96 % at 2 v_s.
        """
        v = self.check_v(v)
        vs = positive_scalar(coulomb_width, "coulomb_width", "rad/s")
        return smooth_friction(v, self.viscous_friction, self.coulomb_friction, 1.0 / vs)

    def energy(self, q: Any, v: Any) -> float:
        """Kinetic plus potential energy [J]."""
        q, v = self.check_q(q), self.check_v(v)
        ke = pin.computeKineticEnergy(self.model, self.data, q, v)
        pe = pin.computePotentialEnergy(self.model, self.data, q)
        return float(ke + pe)

    # ---------------------------------------------------------------- task kinematics
    def task_position(self, q: Any) -> FloatArray:
        """y(q): the end-effector frame origin on ``task_axes``, (task_dim,) [m]."""
        q = self.check_q(q)
        pin.forwardKinematics(self.model, self.data, q)
        pl = pin.updateFramePlacement(self.model, self.data, self.ee_frame_id)
        return np.array(pl.translation[self._axes], copy=True)

    def task_jacobian(self, q: Any) -> FloatArray:
        """J(q) = ∂y/∂q mapping v to ẏ, (task_dim, nv) [m/rad]; (29) for the paper arm."""
        q = self.check_q(q)
        J = pin.computeFrameJacobian(self.model, self.data, q, self.ee_frame_id, _LWA)
        return np.array(J[self._axes, :], copy=True)

    def task_jacobian_dot(self, q: Any, v: Any) -> FloatArray:
        """J̇(q, v) = d/dt J(q(t)) along q̇ = v, (task_dim, nv) [m/(rad s)]."""
        q, v = self.check_q(q), self.check_v(v)
        return self.kinematics(q, v)[2]

    def kinematics(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(y, J, J̇) in one Pinocchio pass; q, v unchecked (the hot path)."""
        model, data, fid = self.model, self.data, self.ee_frame_id
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        pl = pin.updateFramePlacement(model, data, fid)
        J = pin.getFrameJacobian(model, data, fid, _LWA)
        dJ = pin.getFrameJacobianTimeVariation(model, data, fid, _LWA)
        ax = self._ax
        return pl.translation[ax], J[ax], dJ[ax]

    def frame_kinematics(
        self, q: FloatArray, v: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """(p, R, J, J̇) of the end-effector frame in one Pinocchio pass; q, v unchecked (the hot path).

        p (3,) [m] and R (3, 3) are its world position and rotation; J (6, nv)
        the full frame Jacobian in ``LOCAL_WORLD_ALIGNED`` (rows ṗ [m/s] then
        ω [rad/s], world axes, Ṙ = [ω]× R) and J̇ (6, nv) its time derivative
        along q̇ = v, whatever ``task_axes`` is.
        """
        model, data, fid = self.model, self.data, self.ee_frame_id
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        pl = pin.updateFramePlacement(model, data, fid)
        J = pin.getFrameJacobian(model, data, fid, _LWA)
        dJ = pin.getFrameJacobianTimeVariation(model, data, fid, _LWA)
        return np.array(pl.translation), np.array(pl.rotation), J, dJ

    def position_and_jacobian(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(y, J) in one Pinocchio pass; q unchecked (the hot path)."""
        model, data, fid = self.model, self.data, self.ee_frame_id
        J = pin.computeFrameJacobian(model, data, q, fid, _LWA)
        return data.oMf[fid].translation[self._ax], J[self._ax]

    # ---------------------------------------------------------------- configuration helpers
    def neutral(self) -> FloatArray:
        """Pinocchio's neutral configuration, (nq,)."""
        return np.array(pin.neutral(self.model))

    def configuration(self, angles: Any) -> FloatArray:
        """q (nq,) from joint angles/displacements (nv,) [rad or m], for any joint type."""
        a = vector(angles, self.nv, "angles", "(nv,) joint angles")
        return np.array(pin.integrate(self.model, pin.neutral(self.model), a))

    def integrate(self, q: FloatArray, dq: FloatArray) -> FloatArray:
        """q ⊕ dq on the configuration manifold (``pinocchio.integrate``); q (nq,), dq (nv,)."""
        if not (_is_vec(q, self.nq) and _is_vec(dq, self.nv)):  # the sensors call it per sample
            q, dq = self.check_q(q), self.check_v(dq, "dq")
        return np.array(pin.integrate(self.model, q, dq))

    def difference(self, q0: FloatArray, q1: FloatArray) -> FloatArray:
        """q1 ⊖ q0 in the tangent space (``pinocchio.difference``), (nv,); q0, q1 (nq,)."""
        if not (_is_vec(q0, self.nq) and _is_vec(q1, self.nq)):
            q0, q1 = self.check_q(q0, "q0"), self.check_q(q1, "q1")
        return np.array(pin.difference(self.model, q0, q1))

    def random_configuration(self, rng: np.random.Generator, margin: float = 0.0) -> FloatArray:
        """A seeded random q within the joint limits (±π where unbounded), shrunk by ``margin`` [rad].

        Args:
            rng: a ``numpy.random.Generator``, e.g. ``np.random.default_rng(42)`` (not a seed).
            margin: how far [rad or m] to stay inside each limit, finite, >= 0 and
                less than half of every joint's range.

        Raises:
            InputError: naming ``rng`` or ``margin``.
        """
        if not isinstance(rng, np.random.Generator):
            raise InputError(
                f"rng must be a numpy.random.Generator (e.g. np.random.default_rng(42)), got {describe(rng)}",
                "rng",
            )
        if margin != 0.0:  # the default skips the checks (the plant and the tuning call it per sample)
            margin = real(margin, "margin", "rad")
            if margin < 0.0:
                raise InputError(f"margin must be >= 0 [rad], got {margin!r}", "margin")
        lo = np.where(np.isfinite(self.model.lowerPositionLimit), self.model.lowerPositionLimit, -np.pi)
        hi = np.where(np.isfinite(self.model.upperPositionLimit), self.model.upperPositionLimit, np.pi)
        lo = np.maximum(lo, -np.pi)
        hi = np.minimum(hi, np.pi)
        vec, idx = self._angle_layout()
        a = np.where(vec, lo[idx] + margin, -np.pi + margin)
        b = np.where(vec, hi[idx] - margin, np.pi - margin)
        if margin != 0.0 and np.any(a >= b):
            k = int(np.argmax(a >= b))
            raise InputError(
                f"margin = {margin:g} rad leaves no room in joint {self._dof_joint_name(k)!r} "
                f"(range [{a[k] - margin:.6g}, {b[k] + margin:.6g}]): expected less than half its width",
                "margin",
            )
        angles = rng.uniform(a, b)  # one draw per coordinate, in order (as scalar draws would give)
        return self.configuration(angles)

    def _angle_layout(self) -> tuple[NDArray[np.bool_], NDArray[np.intp]]:
        """For each tangent coordinate: whether its joint is a vector space (nq = nv), and its q index."""
        layout = getattr(self, "_layout", None)  # computed on first use (the joint structure is fixed)
        if layout is None:
            vec, idx = [], []
            for j in range(1, self.model.njoints):
                jm = self.model.joints[j]
                for i in range(jm.nv):
                    vec.append(jm.nq == jm.nv)
                    idx.append(jm.idx_q + i if jm.nq == jm.nv else 0)
            layout = self._layout = (np.array(vec, dtype=bool), np.array(idx, dtype=np.intp))
        return layout

    # ---------------------------------------------------------------- variants (plants)
    def copy(self) -> Robot:
        """An independent copy (own model and data); the visual geometry (meshes) is shared, read-only.

        The meshes are only drawn by the viewer, never changed, and pickling
        them costs seconds on an example-robot-data arm (hundreds of MB).
        """
        state = self.__dict__.copy()
        state.pop("data")
        visual = state.pop("visual_model", None)
        other = type(self).__new__(type(self))
        other.__setstate__(pickle.loads(pickle.dumps(state)))
        if "visual_model" in self.__dict__:
            other.visual_model = visual
        return other

    def with_payload(self, mass: float, com: Any = (0.0, 0.0, 0.0), inertia: Any = None) -> Robot:
        """A copy carrying an extra point (or rigid) mass at the end-effector frame.

        Args:
            mass: payload mass [kg], > 0.
            com: its centre of mass in the end-effector frame [m].
            inertia: optional (3, 3) rotational inertia about the COM [kg m^2];
                default: a point mass.
        """
        mass = positive_scalar(mass, "mass", "kg")
        c = vector(com, 3, "com", "(3,) in the end-effector frame")
        I3 = (
            np.zeros((3, 3))
            if inertia is None
            else matrix(inertia, (3, 3), "inertia", "[kg m^2] about the COM")
        )
        why = _inertia_problem(mass, I3)
        if why:
            raise InputError(f"inertia: {why}", "inertia")
        other = self.copy()
        frame = other.model.frames[other.ee_frame_id]
        payload = frame.placement.act(pin.Inertia(mass, c, I3))
        other.model.inertias[frame.parentJoint] = other.model.inertias[frame.parentJoint] + payload
        other.data = other.model.createData()
        other.name = f"{self.name}+payload({mass:g} kg)"
        return other

    def with_friction(self, viscous: Any = None, coulomb: Any = None) -> Robot:
        """A copy with these joint friction coefficients (the simulator's ``friction=True`` uses them).

        The coefficients of a robot come from its URDF's ``<dynamics
        damping="F_v" friction="F_c">`` when it is loaded; many URDFs (the
        UR arms of example-robot-data, for one) have none. This gives them.
        Changing ``model.damping`` or ``model.friction`` of the Pinocchio model
        afterwards has no effect: the simulator reads ``viscous_friction`` and
        ``coulomb_friction`` (the copy's model gets the same values).

        Args:
            viscous: F_v [N m s/rad] (N s/m for a prismatic joint), a scalar for
                every joint or (nv,); None keeps the current values.
            coulomb: F_c [N m] (N), a scalar or (nv,); None keeps the current values.

        Raises:
            ShapeError: a vector of the wrong length.
            NonFiniteError, InputError: NaN, infinity or a negative value.

        Example: ``ur10.with_friction(viscous=(2, 2, 1.5, 0.5, 0.5, 0.5), coulomb=(5, 5, 3, 1, 1, 1))``.
        """
        values = {}
        for name, given, current in (
            ("viscous", viscous, self.viscous_friction),
            ("coulomb", coulomb, self.coulomb_friction),
        ):
            if given is None:
                values[name] = current.copy()
                continue
            a = floats(given, name, "a number or an (nv,) array")  # text or complex: refused, never coerced
            a = np.full(self.nv, float(a)) if a.ndim == 0 else a
            x = vector(a, self.nv, name, "(nv,), one per joint")
            if np.any(x < 0.0):
                raise InputError(f"{name} must be >= 0 (a friction coefficient), got {x.tolist()}", name)
            values[name] = x
        other = self.copy()
        other.viscous_friction, other.coulomb_friction = values["viscous"], values["coulomb"]
        other.model.damping, other.model.friction = values["viscous"].copy(), values["coulomb"].copy()
        other.name = f"{self.name}+friction"
        return other

    def with_scaled_masses(self, scale: Any) -> Robot:
        """A copy whose link masses and inertias are multiplied by ``scale`` (scalar or per joint)."""
        n = self.model.njoints - 1
        s = per_joint(scale, n, "scale", "factors, one per joint")
        if np.any(s <= 0) or not np.all(np.isfinite(s)):
            raise InputError(f"scale must be finite and > 0, got {np.asarray(scale).tolist()}", "scale")
        other = self.copy()
        for j in range(1, other.model.njoints):
            I = other.model.inertias[j]
            other.model.inertias[j] = pin.Inertia(I.mass * s[j - 1], I.lever, I.inertia * s[j - 1])
        other.data = other.model.createData()
        other.name = f"{self.name}*mass"
        return other

    # ---------------------------------------------------------------- plumbing
    def __getstate__(self) -> dict[str, Any]:
        """Pickle without ``data`` (rebuilt on load)."""
        state = self.__dict__.copy()
        state.pop("data")
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Rebuild ``data`` after unpickling."""
        self.__dict__.update(state)
        self.data = self.model.createData()

    def __deepcopy__(self, memo: dict[int, Any]) -> Robot:
        """Deep copies go through pickling (Pinocchio objects are picklable)."""
        return self.copy()

    def __repr__(self) -> str:
        """Name, dimensions, end-effector frame and task axes."""
        return (
            f"Robot({self.name!r}, nq={self.nq}, nv={self.nv}, ee_frame={self.ee_frame!r}, "
            f"task_axes={self.task_axes!r})"
        )


def paper_arm() -> Robot:
    """The paper's CICESE 2-DOF direct-drive arm (bundled URDF), task (y1, y2) = (x, z).

    q = (q1, q2) [rad] from the downward vertical; y(45°, 90°) = (0.636, 0) m.
    """
    return Robot.from_urdf(bundled_urdf_path(), ee_frame="tip", task_axes="xz")


__all__ = ["Robot", "bundled_urdf_path", "paper_arm"]
