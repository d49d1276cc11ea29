"""The recorder: a loop's trace as a :class:`~vfc_pin.SimulationResult`, with y(q), ϑ(q) and distances."""

from __future__ import annotations

import sys
from typing import Any

import numpy as np
import pinocchio as pin

from .._checks import FloatArray
from .._identity import kinematic_hash
from ..control.base import Controller
from ..fields.avoid import AvoidField
from ..fields.pose_to_joint import PoseToJointField
from ..result import SimulationResult
from ..robot import Robot
from .loop import Trace


def progress_bar(total: int, progress: bool | None) -> Any:
    """A tqdm bar over the samples, or None (progress False, or None without a terminal)."""
    if progress is False:
        return None
    if progress is None and not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="sample", delay=0.0 if progress else 2.0, leave=False, mininterval=0.5)


def _velocities(field: Any, Q: FloatArray, Ts: float) -> FloatArray:
    """ϑ at each row of Q; a timed field at each sample's time k T_s, left at the last (as the run was)."""
    if not field.is_timed():
        return np.asarray(field.velocities(Q), dtype=float)
    out = np.empty((Q.shape[0], field.nv))
    for k in range(Q.shape[0]):
        field.set_time(k * Ts)
        out[k] = field.velocities(Q[k : k + 1])[0]
    return out


def assemble(
    plant: Robot, controller: Controller, Ts: float, tr: Trace, limits: FloatArray | None
) -> SimulationResult:
    """The trace's first ``tr.n`` samples as a result: y(q), ϑ(q), e_r, distances and orientation errors.

    y(q) is the plant's; ϑ(q) the controller's field at the plant's true q
    (its own ``desired_velocity`` when the loop has it, see :class:`Trace`).
    """
    field, n = controller.field, tr.n
    Q, V = tr.Q[:n], tr.V[:n]
    tf = field.task_field()
    if tr.Y is not None:
        Y = np.ascontiguousarray(tr.Y[:n])
    else:
        Y3 = np.empty((n, 3))
        model, data, fid = plant.model, plant.data, plant.ee_frame_id
        fk, ufp = pin.forwardKinematics, pin.updateFramePlacement
        for i in range(n):
            fk(model, data, Q[i])
            Y3[i] = ufp(model, data, fid).translation
        Y = np.ascontiguousarray(Y3[:, plant._axes])
    dist = np.full(n, np.nan)
    if tf is not None and tf.has_attractor() and n:
        dist = np.asarray(tf.distances(Y), dtype=float)
    orient = np.full(n, np.nan)
    if isinstance(field, PoseToJointField) and n:
        orient = field.orientation_errors(Q)
    if tr.TH is not None:
        theta = tr.TH[:n].copy()
    elif n:
        theta = _velocities(field, Q, Ts)
    else:
        theta = np.empty_like(V)
    info: dict[str, Any] = {}
    if isinstance(field, AvoidField) and field.obstacles and n:  # the smallest link-obstacle clearance [m]
        clear = field.clearances(Q, np.arange(n, dtype=float) * Ts)
        k = int(np.argmin(clear))
        info.update(min_clearance=float(clear[k]), min_clearance_time=k * Ts)
    return SimulationResult(
        t=np.arange(n, dtype=float) * Ts,
        q=Q.copy(),
        v=V.copy(),
        q_measured=tr.Qm[:n].copy(),
        v_measured=tr.Vm[:n].copy(),
        tau_command=tr.TC[:n].copy(),
        tau=tr.TA[:n].copy(),
        desired_velocity=theta,
        velocity_error=theta - V,
        task_position=Y,
        distance=dist,
        sample_time=Ts,
        torque_limits=np.full(plant.nv, np.inf) if limits is None else limits.copy(),
        internals={k: v[:n].copy() for k, v in tr.internals.items()},
        robot_name=plant.name,
        orientation_error=orient,
        robot_hash=kinematic_hash(plant.model),
        info=info,
    )
