"""Building the meshcat scene: the robot (pinocchio's ``MeshcatVisualizer``), overlays, camera, animation.

The options of the overlays are in :mod:`._overlays`, their pure-numpy geometry
(and the camera's framing) in :mod:`._geometry`, the animation's timeline in
:mod:`._animation`, the stand-in for a robot without visuals in :mod:`._stick_figure`.

Imports meshcat: only reached through the functions of :mod:`vfc_pin.viz`,
after they checked that meshcat is installed.
"""

from __future__ import annotations

import itertools
import warnings
from typing import TYPE_CHECKING, Any

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation, AnimationClip
from pinocchio.visualize import MeshcatVisualizer

from .._checks import FloatArray, floats
from ..exceptions import InputError
from ..fields.joint_point_attractor import JointPointAttractor
from ..fields.pose_to_joint import PoseToJointField
from ..fields.task_point_attractor import TaskPointAttractor
from . import _geometry as geo
from . import _obstacles
from ._animation import clip
from ._overlays import BACKGROUND, Overlays, split_field
from ._stick_figure import stick_geometry
from .paths import (
    ACTUAL_VELOCITY,
    ARROWS,
    CURVE,
    DESIRED_AXIS,
    DESIRED_VELOCITY,
    ROBOT,
    ROBOT_ROOT,
    ROOT,
    TOOL_AXIS_TRACE,
    TRACE,
)

if TYPE_CHECKING:
    from ..robot import Robot
    from ._animation import Frames

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class Scene:
    """The robot and the overlays in one meshcat visualizer.

    Args:
        vis: a ``meshcat.Visualizer`` (live, or on a :class:`SceneRecorder`).
        robot: the Robot to draw.
        field: TaskField, JointField or None.
        overlays: what to draw.
    """

    def __init__(self, vis: meshcat.Visualizer, robot: Robot, field: Any, overlays: Overlays) -> None:
        """Load the robot's visuals into ``vis``."""
        self.vis = vis
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.task_field, self.joint_field = split_field(field, robot)
        jf = self.joint_field
        self.pose = jf if isinstance(jf, PoseToJointField) and overlays.tool_axis else None
        self.overlays = overlays
        self.avoid = _obstacles.avoid_field(jf)  # obstacles, margins and closest-point segments to draw
        visual = robot.visual_model
        if visual is None or visual.ngeoms == 0:
            visual = stick_geometry(robot.model)
        self.viz = MeshcatVisualizer(robot.model, None, visual)
        self.viz.initViewer(viewer=vis)
        vis[ROOT].delete()
        self.viz.loadViewerModel(rootNodeName=ROBOT_ROOT.split("/")[-1])
        self.visual = visual
        self.size = 1.0
        self.fill = np.zeros(3)
        self.velocity_scale = 1.0
        self.axis_length = 0.08  # [m], set from the scene's size in build()

    # ------------------------------------------------------------ kinematics
    def ee(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """World position (3,) and linear Jacobian (3, nv) of the end-effector frame."""
        fid = self.robot.ee_frame_id
        J = pin.computeFrameJacobian(self.model, self.data, q, fid, _LWA)
        return np.array(self.data.oMf[fid].translation), np.array(J[:3, :])

    def points(self, q: FloatArray) -> FloatArray:
        """Joint origins, geometry origins and the end effector at q, (k, 3) [m]."""
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateGeometryPlacements(self.model, self.data, self.visual, self.viz.visual_data)
        pin.updateFramePlacement(self.model, self.data, self.robot.ee_frame_id)
        pts = [self.data.oMi[j].translation for j in range(self.model.njoints)]
        pts += [m.translation for m in self.viz.visual_data.oMg]
        pts.append(self.data.oMf[self.robot.ee_frame_id].translation)
        return np.array(pts)

    def robot_box(self, qs: FloatArray) -> FloatArray:
        """Corners of every visual geometry's bounding box, and the joint origins, at each q of ``qs`` [m].

        The geometries' own boxes (meshes and primitives alike), not only their origins: a long link or a
        wide mesh is framed whole.
        """
        if not hasattr(self, "_local_boxes"):
            boxes = []
            for g in self.visual.geometryObjects:
                try:
                    g.geometry.computeLocalAABB()
                    lo, hi = np.array(g.geometry.aabb_local.min_), np.array(g.geometry.aabb_local.max_)
                except Exception:  # a geometry without a box: its origin stands for it
                    lo = hi = np.zeros(3)
                ok = np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(hi >= lo)
                lo, hi = (lo, hi) if ok else (np.zeros(3), np.zeros(3))
                boxes.append(np.array(list(itertools.product(*zip(lo, hi, strict=True)))))  # 8 corners
            self._local_boxes = boxes
        out = []
        gdata = self.viz.visual_data
        for q in np.atleast_2d(qs):
            out.append(self.points(q))  # joint origins, geometry origins, end effector
            for corners, M in zip(self._local_boxes, gdata.oMg, strict=True):
                out.append(corners @ np.asarray(M.rotation).T + np.asarray(M.translation))
        return np.vstack(out)

    def to_world(self, y: FloatArray) -> FloatArray:
        """Task points (n, m) -> world points (n, 3), missing axes from ``self.fill``."""
        return geo.task_to_world(y, self.robot._axes, self.fill)

    def vec_to_world(self, v: FloatArray) -> FloatArray:
        """Task vectors (n, m) -> world vectors (n, 3), zero on the missing axes."""
        return geo.task_to_world(v, self.robot._axes, np.zeros(3))

    # ------------------------------------------------------------ building
    def build(
        self,
        q_show: FloatArray,
        q_bounds: FloatArray,
        ee_path: FloatArray | None,
        speeds: FloatArray | None,
        camera: Any = None,
        q_path: FloatArray | None = None,
    ) -> None:
        """Display q_show, draw the static overlays, frame the camera.

        Args:
            q_show: configuration shown before any animation.
            q_bounds: (K, nq) configurations the view must contain.
            ee_path: (n, 3) traced end-effector path [m], or None.
            speeds: end-effector speeds [m/s] that the velocity arrows will show.
            camera: direction from the scene towards the camera (world), or None.
            q_path: (n, nq) configurations along the traced path, for the tool axes.
        """
        ov = self.overlays
        self.fill = self.ee(q_show)[0] if ee_path is None else np.asarray(ee_path[0], dtype=float)
        robot_pts = np.vstack([self.points(q) for q in q_bounds])
        lo, hi = robot_pts.min(axis=0), robot_pts.max(axis=0)
        self.size = max(float(np.linalg.norm(hi - lo)), 0.2)
        extra: list[FloatArray | None] = []
        radius = max(0.005 * self.size, 0.001)
        if ov.curve:
            extra.append(self._draw_curve(radius))
        framed = [self.robot_box(q_bounds)] + [e for e in extra if e is not None]  # robot + curve (+ trace)
        if ov.trace and ee_path is not None and len(ee_path) >= 2:
            step = max(1, len(ee_path) // 3000)
            pts = ee_path[::step]
            try:
                v, f = geo.tube_mesh(pts, 0.35 * radius, closed=False)
            except ValueError:
                pass  # the end effector did not move
            else:
                # Thinner than the curve and drawn on top (no depth test): where the arm
                # tracks the curve, a green core runs inside the magenta tube.
                mat = mg.MeshBasicMaterial(
                    color=ov.color("trace"), transparent=True, opacity=1.0, depthTest=False
                )
                self.vis[TRACE].set_object(mg.TriangularMeshGeometry(v, f), mat)
                extra.append(pts)
                framed.append(pts)
        if ov.arrows:
            extra.append(self._draw_arrows())
        if self.pose is not None:
            extra.append(self._draw_tool_axes(q_path if ov.trace else None))
        if ov.velocities:
            sp = np.asarray(speeds if speeds is not None else [], dtype=float)
            sp = sp[np.isfinite(sp)]
            ref = float(np.percentile(sp, 95)) if sp.size else 0.0
            if ov.velocity_scale is not None:
                self.velocity_scale = float(ov.velocity_scale)
            else:
                self.velocity_scale = 0.15 * self.size / ref if ref > 1e-9 else 0.0
            # The desired arrow is wider; the actual one is drawn on top of everything
            # (transparent objects render last, no depth test): where they agree the
            # actual (yellow) arrow shows inside a red sleeve.
            for path, name, wide in (
                (DESIRED_VELOCITY, "desired_velocity", 1.8),
                (ACTUAL_VELOCITY, "actual_velocity", 1.0),
            ):
                av, af = geo.arrow_mesh(width=wide)
                if wide > 1.0:
                    mat = mg.MeshBasicMaterial(color=ov.color(name))
                else:
                    mat = mg.MeshBasicMaterial(
                        color=ov.color(name), transparent=True, opacity=1.0, depthTest=False
                    )
                self.vis[path].set_object(mg.TriangularMeshGeometry(av, af), mat)
                self.vis[path].set_transform(self._arrow_matrix(self.fill, np.zeros(3)))
        if self.avoid is not None:
            _obstacles.draw(self.vis, self.avoid, self.size)
            _obstacles.place(self.vis, self.avoid, q_show)
        self.viz.display(q_show)
        # The camera frames the robot's and the curve's bounding box; the field's arrows may run off the view.
        self._camera(np.vstack([e for e in framed if len(e)]), camera)

    def _mesh(self, path: str, verts: FloatArray, faces: np.ndarray, color: int) -> None:
        self.vis[path].set_object(mg.TriangularMeshGeometry(verts, faces), mg.MeshBasicMaterial(color=color))

    def _draw_curve(self, radius: float) -> FloatArray | None:
        tf, jf, ov = self.task_field, self.joint_field, self.overlays
        color = ov.color("curve")
        target: FloatArray | None = None
        if tf is not None and tf.has_curve():
            try:
                y = np.asarray(tf.curve_points(ov.curve_samples), dtype=float)
            except Exception as exc:  # tracing can fail far from the curve: the overlay is optional
                warnings.warn(f"vfc_pin.viz: the curve overlay is left out: {exc}", stacklevel=3)
                return None
            pts = self.to_world(y)
            v, f = geo.tube_mesh(pts, radius, closed=bool(getattr(tf, "closed", True)))  # open contours
            self._mesh(CURVE, v, f, color)
            return pts
        if isinstance(tf, TaskPointAttractor):
            target = self.to_world(tf.y_d)[0]
        elif isinstance(jf, JointPointAttractor):
            target = self.ee(jf.q_d)[0]
        if target is None:
            return None
        self.vis[CURVE].set_object(mg.Sphere(3.0 * radius), mg.MeshBasicMaterial(color=color))
        T = np.eye(4)
        T[:3, 3] = target
        self.vis[CURVE].set_transform(T)
        return np.asarray(target)[None, :]

    def _grid(self) -> tuple[FloatArray, FloatArray, FloatArray] | None:
        """Task-space grid points (n, m), their world points (n, 3) and the plane normal (3,)."""
        tf, n = self.task_field, max(int(self.overlays.grid), 2)
        assert tf is not None
        m = tf.dim
        if tf.has_curve():
            try:
                ref = np.asarray(tf.curve_points(min(self.overlays.curve_samples, 200)), dtype=float)
            except Exception:
                ref = np.asarray(self.fill[self.robot._axes])[None, :]
        elif isinstance(tf, TaskPointAttractor):
            ref = np.vstack([tf.y_d, self.fill[self.robot._axes]])
        else:
            ref = np.asarray(self.fill[self.robot._axes])[None, :]
        if m == 2:
            lo, hi = ref.min(axis=0), ref.max(axis=0)
            c = 0.5 * (lo + hi)
            half = np.maximum(0.5 * (hi - lo) * 1.4, 0.05)
            half[:] = half.max()
            a = np.linspace(c[0] - half[0], c[0] + half[0], n)
            b = np.linspace(c[1] - half[1], c[1] + half[1], n)
            A, B = np.meshgrid(a, b, indexing="ij")
            y = np.column_stack([A.ravel(), B.ravel()])
            missing = [i for i in range(3) if i not in self.robot._axes]
            normal = np.zeros(3)
            normal[missing[0]] = 1.0
            return y, self.to_world(y), normal
        if m == 3:
            if len(ref) >= 3:
                c, e1, e2, normal = geo.principal_plane(ref)
                h1 = float(np.max(np.abs((ref - c) @ e1)))
                h2 = float(np.max(np.abs((ref - c) @ e2)))
            else:
                c, e1, e2, normal = ref.mean(axis=0), np.eye(3)[0], np.eye(3)[1], np.eye(3)[2]
                h1 = h2 = float(np.max(np.abs(ref - c))) if len(ref) > 1 else 0.0
            h = max(1.4 * max(h1, h2), 0.05)
            y = geo.plane_grid(c, e1, e2, h, h, n)
            return y, y, normal
        return None

    def _draw_arrows(self) -> FloatArray | None:
        tf = self.task_field
        if tf is None:
            return None
        g = self._grid()
        if g is None:
            return None
        y, starts, normal = g
        nu = np.full(y.shape, np.nan)
        for i, yi in enumerate(y):
            try:
                nu[i] = tf.velocity(yi)
            except Exception:  # singular points (e.g. the circle's centre) are left out
                continue
        speed = np.linalg.norm(nu, axis=1)
        ok = np.isfinite(speed)
        if not ok.any():
            return None
        spacing = float(np.linalg.norm(starts[1] - starts[0])) if len(starts) > 1 else 0.05
        ref = float(np.percentile(speed[ok], 95))
        scale = 0.85 * spacing / ref if ref > 1e-12 else 0.0
        vec = self.vec_to_world(nu) * scale
        long = np.linalg.norm(vec, axis=1) > 0.85 * spacing
        vec[long] *= (0.85 * spacing / np.linalg.norm(vec[long], axis=1))[:, None]
        segs = geo.arrow_segments(starts[ok], vec[ok], normal)
        if len(segs) == 0:
            return None
        pos = segs.reshape(-1, 3).T.astype(np.float32)
        self.vis[ARROWS].set_object(
            mg.LineSegments(mg.PointsGeometry(pos), mg.LineBasicMaterial(color=self.overlays.color("arrows")))
        )
        return np.asarray(starts)

    def _draw_tool_axes(self, q_path: FloatArray | None) -> FloatArray | None:
        """The tool axis at ~40 points along the path (line segments), and the desired-direction arrow."""
        assert self.pose is not None
        self.axis_length = 0.08 * self.size
        av, af = geo.arrow_mesh(width=1.4)
        mat = mg.MeshBasicMaterial(color=self.overlays.color("desired_axis"))
        self.vis[DESIRED_AXIS].set_object(mg.TriangularMeshGeometry(av, af), mat)
        self.vis[DESIRED_AXIS].set_transform(self._axis_matrix(self.fill, np.array([0.0, 0.0, 1.0])))
        if q_path is None or len(q_path) < 2:
            return None
        P, Z, _ = self.pose.tool_axes(q_path[:: max(1, len(q_path) // 40)])
        segs = np.stack([P, P + self.axis_length * Z], axis=1)
        pos = segs.reshape(-1, 3).T.astype(np.float32)
        mat_axis = mg.LineBasicMaterial(color=self.overlays.color("tool_axis"))
        self.vis[TOOL_AXIS_TRACE].set_object(mg.LineSegments(mg.PointsGeometry(pos), mat_axis))
        return np.asarray(segs.reshape(-1, 3))

    def _axis_matrix(self, origin: FloatArray, direction: FloatArray) -> FloatArray:
        """Transform of the unit +x arrow to ``axis_length`` along ``direction`` from ``origin``."""
        x, y, z, w = geo.rotation_to(direction)
        T = np.eye(4)
        T[:3, :3] = pin.Quaternion(w, x, y, z).toRotationMatrix() * self.axis_length
        T[:3, 3] = origin
        return T

    def _arrow_matrix(self, origin: FloatArray, vector: FloatArray) -> FloatArray:
        length = float(np.linalg.norm(vector)) * self.velocity_scale
        if not np.isfinite(length) or length < 1e-6:
            R, length = np.eye(3), 1e-6
        else:
            x, y, z, w = geo.rotation_to(vector)
            R = pin.Quaternion(w, x, y, z).toRotationMatrix()
        T = np.eye(4)
        T[:3, :3] = R * length
        T[:3, 3] = origin
        return T

    def _camera(self, pts: FloatArray, camera: Any) -> None:
        if camera is None:
            axes = self.robot._axes
            if len(axes) == 2:
                missing = next(i for i in range(3) if i not in axes)
                camera = {0: (1.0, 0.0, 0.0), 1: (0.0, -1.0, 0.0), 2: (0.0, -0.05, 1.0)}[missing]
            else:
                camera = (1.0, 0.8, 0.6)
        d = floats(camera, "camera", "a (3,) direction towards the camera")
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) < 1e-9:
            raise InputError(f"camera must be a non-zero direction (3,), got {camera!r}", "camera")
        c, offset = geo.frame_camera(pts, d)
        T = np.eye(4)
        T[:3, 3] = -c
        # Centre the scene on the orbit target (meshcat orbits about the world origin).
        for p in (ROOT, "/Grid", "/Axes"):
            self.vis[p].set_transform(T)
        self.vis["/Cameras/default/rotated/<object>"].set_property(
            "position", geo.meshcat_camera_position(offset)
        )
        self.vis["/Background"].set_property("top_color", BACKGROUND[0])
        self.vis["/Background"].set_property("bottom_color", BACKGROUND[1])

    # ------------------------------------------------------------ live updates
    def display(self, q: FloatArray, v: FloatArray | None = None) -> None:
        """Move the robot (and the velocity arrows) to q, with joint velocity v."""
        self.viz.display(q)
        if self.avoid is not None:
            _obstacles.place(self.vis, self.avoid, q)
        if self.pose is not None:
            P, _, D = self.pose.tool_axes(q[None, :])
            self.vis[DESIRED_AXIS].set_transform(self._axis_matrix(P[0], D[0]))
        if not self.overlays.velocities:
            return
        p, J = self.ee(q)
        if self.joint_field is not None:
            self.vis[DESIRED_VELOCITY].set_transform(self._arrow_matrix(p, J @ self.joint_field.velocity(q)))
        vv = np.zeros(self.robot.nv) if v is None else v
        self.vis[ACTUAL_VELOCITY].set_transform(self._arrow_matrix(p, J @ vv))

    # ------------------------------------------------------------ animation
    def animation(self, frames: Frames, fps: float) -> Animation:
        """meshcat Animation of the robot and the velocity arrows over ``frames``."""
        clips: dict[Any, AnimationClip] = {}
        nf = len(frames.q)
        keys = list(range(nf))
        geoms = self.visual.geometryObjects
        pos = np.empty((len(geoms), nf, 3))
        quat = np.empty((len(geoms), nf, 4))
        ee = np.empty((nf, 3))
        vd = np.full((nf, 3), np.nan)
        va = np.full((nf, 3), np.nan)
        gdata = self.viz.visual_data
        for k, q in enumerate(frames.q):
            p, J = self.ee(q)
            pin.updateGeometryPlacements(self.model, self.data, self.visual, gdata)
            for i in range(len(geoms)):
                M = gdata.oMg[i]
                pos[i, k] = M.translation
                quat[i, k] = pin.Quaternion(M.rotation).coeffs()  # x, y, z, w
            ee[k] = p
            if frames.theta is not None:
                vd[k] = J @ frames.theta[k]
            if frames.v is not None:
                va[k] = J @ frames.v[k]
        for i, g in enumerate(geoms):
            path = self.vis[f"{ROBOT}/{g.name}"].path
            clips[path] = clip(keys, fps, position=pos[i], quaternion=quat[i])
        if self.overlays.velocities:
            for path, vec in ((DESIRED_VELOCITY, vd), (ACTUAL_VELOCITY, va)):
                if np.all(np.isnan(vec)):
                    continue
                L = np.linalg.norm(vec, axis=1) * self.velocity_scale
                bad = ~np.isfinite(L) | (L < 1e-6)
                L[bad] = 1e-6
                q4 = np.array(
                    [[0.0, 0.0, 0.0, 1.0] if b else geo.rotation_to(x) for x, b in zip(vec, bad, strict=True)]
                )
                clips[self.vis[path].path] = clip(
                    keys, fps, position=ee, quaternion=q4, scale=np.repeat(L[:, None], 3, axis=1)
                )
        if self.pose is not None:
            P, _, D = self.pose.tool_axes(frames.q)
            clips[self.vis[DESIRED_AXIS].path] = clip(
                keys,
                fps,
                position=P,
                quaternion=np.array([geo.rotation_to(d) for d in D]),
                scale=np.full((nf, 3), self.axis_length),
            )
        if self.avoid is not None:
            clips.update(_obstacles.clips(self.vis, self.avoid, frames.q, frames.time, keys, fps))
        return Animation(clips=clips, default_framerate=fps)
