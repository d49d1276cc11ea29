"""Checks of a robot's inputs: task axes, the end-effector frame, a body's inertia, the hot paths' vectors."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

from ..exceptions import AmbiguousFrameError, InputError

_AXES = {"x": 0, "y": 1, "z": 2}

#: the largest mass [kg], rotational inertia [kg m^2] and mass-matrix entry M_ij [kg m^2] accepted:
#: 1e150 < sqrt(float64 max = 1.8e308), so the products of two entries (M², determinants, Cholesky)
#: stay finite; a bigger body is refused at load (numpy would fail in eigvalsh, LinAlgError)
MAX_INERTIA = 1e150


def _parse_task_axes(task_axes: Any) -> tuple[str, list[int]]:
    if not isinstance(task_axes, str) or not task_axes:
        raise InputError(
            f"task_axes must be a non-empty string of distinct letters from 'xyz' "
            f"(e.g. 'xz' or 'xyz'), got {task_axes!r}",
            "task_axes",
        )
    if any(c not in _AXES for c in task_axes) or len(set(task_axes)) != len(task_axes):
        raise InputError(
            f"task_axes must be distinct letters from 'xyz' (e.g. 'xz' or 'xyz'), got {task_axes!r}",
            "task_axes",
        )
    return task_axes, [_AXES[c] for c in task_axes]


def _inertia_problem(mass: float, inertia: Any) -> str:
    """Why (mass [kg], 3x3 rotational inertia about the COM [kg m^2]) is not a physical body, or ""."""
    if not math.isfinite(mass) or mass < 0:
        return f"mass {mass:g} kg is not finite and >= 0"
    if mass > MAX_INERTIA:
        return (
            f"mass {mass:g} kg is more than MAX_INERTIA = {MAX_INERTIA:g} (products of M(q) would overflow)"
        )
    I3 = np.asarray(inertia, dtype=float)
    if I3.shape != (3, 3) or not np.all(np.isfinite(I3)):
        return f"inertia {I3.tolist()} is not a finite 3x3 matrix"
    if np.max(np.abs(I3)) > MAX_INERTIA:
        return (
            f"inertia has an entry {np.max(np.abs(I3)):g} kg m^2, more than MAX_INERTIA = {MAX_INERTIA:g} "
            "(products of M(q) would overflow)"
        )
    scale = max(float(np.max(np.abs(I3))), 1e-300)
    if not np.allclose(I3, I3.T, rtol=0.0, atol=1e-9 * scale):
        return f"inertia {I3.tolist()} is not symmetric"
    a, b, c = np.linalg.eigvalsh(0.5 * (I3 + I3.T))
    tol = 1e-6 * (abs(a) + abs(b) + abs(c)) + 1e-15
    if a < -tol:
        return f"inertia has a negative principal moment: {a:.6g}, {b:.6g}, {c:.6g} kg m^2"
    if a + b < c - tol:
        return (
            f"principal moments {a:.6g}, {b:.6g}, {c:.6g} kg m^2 violate the triangle inequality "
            f"({a:.6g} + {b:.6g} < {c:.6g}): no rigid body has them"
        )
    return ""


def _is_vec(x: Any, n: int) -> bool:
    """A float64 (n,) ndarray (its values unchecked: the cheap test of the hot paths)."""
    return type(x) is np.ndarray and x.dtype == np.float64 and x.shape == (n,)


def _frame_id(model: pin.Model, name: str) -> int:
    """The frame called ``name``; several (a link and the fixed joint above it, say) only if they coincide.

    Raises:
        AmbiguousFrameError: frames of that name at different places.
    """
    ids = [i for i, f in enumerate(model.frames) if f.name == name]
    if len(ids) == 1:
        return ids[0]
    frames = [model.frames[i] for i in ids]
    same = all(
        f.parentJoint == frames[0].parentJoint and f.placement.isApprox(frames[0].placement, 1e-12)
        for f in frames
    )
    if not same:
        kinds = ", ".join(f"{f.type.name} on joint {model.names[f.parentJoint]!r}" for f in frames)
        raise AmbiguousFrameError(
            f"ee_frame {name!r} names {len(ids)} frames at different places ({kinds}); rename one in the "
            "robot's description",
            "ee_frame",
        )
    bodies = [i for i in ids if model.frames[i].type == pin.FrameType.BODY]
    return bodies[0] if bodies else ids[0]
