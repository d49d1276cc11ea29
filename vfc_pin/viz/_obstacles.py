"""Drawing an avoidance field's obstacles: the shapes, their margins and the closest-point segments.

When the scene's joint field is an :class:`~vfc_pin.fields.AvoidField`, the scene draws under
:data:`OBSTACLES` each obstacle (solid), its margin (a translucent shell, the shape grown by the margin)
and, per obstacle, a bar from the closest point of the links to the closest point of the obstacle, moved
with the robot in the live viewer and in the replay's animation. Moving obstacles are drawn where they are
at the field's ``time`` in the live viewer, and move with the frames' times in the replay. Imports
meshcat: reached only through :mod:`._scene`.
"""

from __future__ import annotations

from typing import Any

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from meshcat.animation import AnimationClip

from .._checks import FloatArray
from ..fields.avoid import AvoidField
from ..fields.obstacles import Box, Capsule, Obstacle, Sphere
from . import _geometry as geo
from ._animation import clip

#: the scene path of the obstacles' overlay
OBSTACLES = "/meshcat/vfc/obstacles"
#: colours (0xRRGGBB): the obstacles, their margins, the closest-point segments
COLORS = {"obstacle": 0xD05010, "margin": 0xFFA040, "segment": 0x101010}


def avoid_field(field: Any) -> AvoidField | None:
    """The field if it is an avoidance field (something to draw), else None."""
    return field if isinstance(field, AvoidField) else None


def _pose(R: FloatArray, p: FloatArray) -> FloatArray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def _y_to(d: FloatArray) -> FloatArray:
    """A rotation taking +y (meshcat's cylinder axis) to the direction d."""
    x, y, z, w = geo.rotation_to(d)  # takes +x to d
    R = pin.Quaternion(w, x, y, z).toRotationMatrix()
    return np.asarray(R @ np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]))  # +y -> +x -> d


def _anchor(shape: Obstacle, t: float) -> FloatArray:
    """The shape's scene node at time t [s]: its centre (sphere, box) or displacement (capsule) [m]."""
    d = shape.displacement(t)[0]
    if isinstance(shape, (Sphere, Box)):
        return np.asarray(shape.center + d)
    return d


def _draw_shape(vis: meshcat.Visualizer, path: str, shape: Obstacle, grow: float, mat: Any, t: float) -> None:
    """``shape`` grown by ``grow`` [m] at ``path`` (a box: half extents grown, rounding drawn square).

    The node at ``path`` carries the shape's motion (:func:`_anchor`), so that the replay moves a moving
    obstacle with one position track.
    """
    p = _anchor(shape, t)
    if isinstance(shape, Sphere):
        vis[path].set_object(mg.Sphere(shape.radius + grow), mat)
        vis[path].set_transform(_pose(np.eye(3), p))
    elif isinstance(shape, Box):
        vis[path].set_object(mg.Box(2.0 * (shape.half_extents + grow)), mat)
        vis[path].set_transform(_pose(shape.rotation, p))
    elif isinstance(shape, Capsule):
        a, b, r = shape.a, shape.b, shape.radius + grow
        vis[path].set_transform(_pose(np.eye(3), p))
        L = float(np.linalg.norm(b - a))
        if L > 0.0:
            vis[f"{path}/body"].set_object(mg.Cylinder(L, r), mat)
            vis[f"{path}/body"].set_transform(_pose(_y_to(b - a), 0.5 * (a + b)))
        for name, c in (("a", a), ("b", b)):
            vis[f"{path}/{name}"].set_object(mg.Sphere(r), mat)
            vis[f"{path}/{name}"].set_transform(_pose(np.eye(3), c))


def draw(vis: meshcat.Visualizer, field: AvoidField, size: float) -> None:
    """Draw the obstacles, their margins and one (hidden until placed) segment per obstacle."""
    solid = mg.MeshLambertMaterial(color=COLORS["obstacle"])
    shell = mg.MeshBasicMaterial(color=COLORS["margin"], transparent=True, opacity=0.18, depthWrite=False)
    bar = mg.MeshBasicMaterial(color=COLORS["segment"])
    v, f = geo.tube_mesh(
        np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]), max(0.002 * size, 0.0015), closed=False
    )
    for j, shape in enumerate(field.obstacles):
        _draw_shape(vis, f"{OBSTACLES}/{j}/shape", shape, 0.0, solid, field.time)
        _draw_shape(vis, f"{OBSTACLES}/{j}/margin", shape, field.margin, shell, field.time)
        vis[f"{OBSTACLES}/{j}/closest"].set_object(mg.TriangularMeshGeometry(v, f), bar)


def _bar(a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray, float]:
    """(position, quaternion [x, y, z, w], length) of the unit bar along +x stretched from a to b."""
    L = float(np.linalg.norm(b - a))
    if not np.isfinite(L) or L < 1e-6:
        return a, np.array([0.0, 0.0, 0.0, 1.0]), 1e-6
    return a, geo.rotation_to(b - a), L


def place(vis: meshcat.Visualizer, field: AvoidField, q: FloatArray) -> None:
    """Move the closest-point segments to configuration q (the live viewer)."""
    for j, (a, b, _) in enumerate(field.closest_points(q)):
        p, (x, y, z, w), L = _bar(a, b)
        T = _pose(pin.Quaternion(w, x, y, z).toRotationMatrix() @ np.diag([L, 1.0, 1.0]), p)
        vis[f"{OBSTACLES}/{j}/closest"].set_transform(T)


def clips(
    vis: meshcat.Visualizer, field: AvoidField, qs: FloatArray, ts: FloatArray, keys: list[int], fps: float
) -> dict[Any, AnimationClip]:
    """The animation tracks over the frames (configurations ``qs`` at times ``ts`` [s]).

    The closest-point segments, and the shapes and margins of moving obstacles; the field's time is
    restored after.
    """
    nf, m = len(qs), len(field.obstacles)
    pos, quat, scale = np.empty((m, nf, 3)), np.empty((m, nf, 4)), np.ones((m, nf, 3))
    timed, keep = field.is_timed(), field.time
    try:
        for k, q in enumerate(qs):
            if timed:
                field.set_time(float(ts[k]))
            for j, (a, b, _) in enumerate(field.closest_points(q)):
                pos[j, k], quat[j, k], scale[j, k, 0] = _bar(a, b)
    finally:
        if timed:
            field.set_time(keep)
    out = {
        vis[f"{OBSTACLES}/{j}/closest"].path: clip(
            keys, fps, position=pos[j], quaternion=quat[j], scale=scale[j]
        )
        for j in range(m)
    }
    for j, shape in enumerate(field.obstacles):
        if shape.moving:
            track = np.array([_anchor(shape, float(t)) for t in ts])
            for part in ("shape", "margin"):
                out[vis[f"{OBSTACLES}/{j}/{part}"].path] = clip(keys, fps, position=track)
    return out
