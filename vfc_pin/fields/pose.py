"""`PoseField`: a field over the tool's pose, a position field ν(y) with an orientation field ω_d(R, y)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._checks import FloatArray, positive_scalar, vector
from ..exceptions import InputError
from .base import TaskField, finite_point
from .orientation import FixedOrientation, OrientationField, rotation_matrix

#: the priorities :class:`PoseField` accepts
PRIORITIES = ("position", "weighted")


class PoseField:
    """ξ(y, R) = (ν(y), ω_d(R, y)): the desired twist of the tool frame, world axes.

    The position part is any 3-D :class:`~vfc_pin.fields.TaskField` (a circle,
    a space curve, a point); the orientation part an
    :class:`~vfc_pin.fields.OrientationField`: a rotation matrix R_d to hold
    (:class:`~vfc_pin.fields.FixedOrientation` with its default gains), or a
    :class:`~vfc_pin.fields.ToolAxis`. :func:`~vfc_pin.fields.task_to_joint`
    maps it to joint space with the end-effector frame's 6-D Jacobian
    (``LOCAL_WORLD_ALIGNED``: ẏ = J_v q̇, ω = J_ω q̇).

    Priorities, when the two parts cannot both be met (near singularities, or
    an arm with too few joints):

    - ``"position"`` (default): the position field first, the orientation in
      its null space (task priority, Siciliano and Slotine), then the
      ``nullspace`` joint field of the mapping in what is left;
    - ``"weighted"``: one damped least-squares stack of both, the angular
      rows weighted by ``orientation_weight`` [m/rad] (1 rad/s of angular
      error costs as much as ``orientation_weight`` m/s of linear error).

    Where both can be met (a 6-joint arm away from singularities for a full
    pose, or a 7-joint one), the two give the same ϑ up to the damping.

    Args:
        position_field: the 3-D task field ν(y) [m/s].
        orientation: a (3, 3) rotation matrix R_d or an OrientationField.
        priority: ``"position"`` or ``"weighted"``.
        orientation_weight: w [m/rad] > 0 of the ``"weighted"`` stack.

    Example:
        A 3-D circle traced with the tool's z axis held normal to its plane::

            circle = vfc.fields.circle_3d(center=(0.4, 0.0, 0.4), radius=0.1, normal=(0, 0.3, 1))
            pose = vfc.fields.PoseField(circle, orientation=vfc.fields.ToolAxis(direction=-circle.normal))
            field = vfc.fields.task_to_joint(pose, robot)      # robot loaded with task_axes="xyz"
    """

    dim = 6

    def __init__(
        self,
        position_field: TaskField,
        orientation: Any,
        priority: str = "position",
        orientation_weight: float = 1.0,
    ) -> None:
        """Check both parts and the priority."""
        if not isinstance(position_field, TaskField):
            raise InputError(
                f"position_field must be a TaskField, got {type(position_field).__name__}", "position_field"
            )
        if position_field.dim != 3:
            raise InputError(
                f"position_field must be a 3-D task field (dim 3), got dim {position_field.dim}: an "
                "orientation needs the tool's full position, on a robot loaded with task_axes='xyz'",
                "position_field",
            )
        if not isinstance(orientation, OrientationField):
            if isinstance(orientation, (str, bytes)) or orientation is None:
                raise InputError(
                    "orientation must be a (3, 3) rotation matrix or an OrientationField (e.g. ToolAxis), "
                    f"got {orientation!r}",
                    "orientation",
                )
            orientation = FixedOrientation(rotation_matrix(orientation, "orientation"))
        if priority not in PRIORITIES:
            raise InputError(f"priority must be one of {PRIORITIES}, got {priority!r}", "priority")
        self.position = position_field
        self.orientation: OrientationField = orientation
        self.priority = priority
        self.orientation_weight = positive_scalar(orientation_weight, "orientation_weight", "m/rad")

    def velocity_and_jacobian(self, y: FloatArray, R: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(ξ (6,), Dξ (6, 6)) at the tip position y [m] and tool rotation R: ξ = (ν [m/s], ω_d [rad/s]).

        Dξ maps the frame's twist (ẏ, ω) to ξ̇: [[Dν, 0], Dω_d]. The field's
        one body; inputs unchecked (the mapping calls it once per sample).
        """
        finite_point(self, y)
        finite_point(self, R, "R")
        nu, Dnu = self.position.velocity_and_jacobian(y)
        omega, Domega = self.orientation.angular_velocity_and_jacobian(R, y, nu, Dnu)
        xi = np.concatenate([nu, omega])
        D = np.zeros((6, 6))
        D[:3, :3] = Dnu
        D[3:] = Domega
        return xi, D

    def velocity(self, y: Any, R: Any) -> FloatArray:
        """ξ(y, R) = (ν, ω_d), (6,) [m/s, rad/s], checked."""
        y = vector(y, 3, "y", "(3,) tip position")
        R = rotation_matrix(R, "R")
        return np.array(self.velocity_and_jacobian(y, R)[0], dtype=float)

    def orientation_error(self, y: Any, R: Any) -> float:
        """The orientation part's error [rad] at (y, R) (the angle to R_d, or between the axis and d)."""
        y = vector(y, 3, "y", "(3,) tip position")
        return self.orientation.error(rotation_matrix(R, "R"), y)

    def __repr__(self) -> str:
        """Both parts and the priority."""
        return f"PoseField({self.position!r}, orientation={self.orientation!r}, priority={self.priority!r})"
