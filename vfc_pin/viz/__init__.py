"""Meshcat in the browser: a live viewer, an animated replay, a self-contained HTML export.

- :func:`show` draws any :class:`~vfc_pin.Robot` at a configuration in a live
  meshcat viewer (server on 127.0.0.1, URL printed): the bundled arm with its
  URDF shapes, example-robot-data arms with their meshes.
- :func:`replay` plays a :class:`~vfc_pin.SimulationResult` as a meshcat
  animation (play, pause, scrub under "Animations" in the controls), at real
  speed by default.
- :func:`export_html` writes the same animation as one HTML file that plays
  offline, with no server (three.js, the scene and the meshes inline);
  :func:`notebook_html` puts it in a notebook cell.

Overlays, each optional: the desired curve (zero set of the task field), the
traced end-effector path, velocity-field arrows on a grid around the curve
(task plane, or a slice in 3-D) and, at the end effector, the desired velocity
J(q)ϑ(q) beside the actual J(q)q̇. Their scene-tree paths are in
:mod:`vfc_pin.viz.paths`.

For a planar task (``task_axes`` "xz", ...), task points become world points
on the task axes, the missing world axis taken from the end effector at the
first sample (the plane y = 0 for the paper's arm).

meshcat is imported only when one of these functions runs; without it they
raise :class:`~vfc_pin.exceptions.OptionalDependencyError`.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._checks import FloatArray, positive_scalar
from ..exceptions import InputError, OptionalDependencyError
from .paths import SCENE_PATHS

if TYPE_CHECKING:
    from ..result import SimulationResult
    from ..robot import Robot
    from ._live import LiveViewer, MeshcatServer
    from ._record import SceneRecorder


def _require_meshcat(feature: str) -> None:
    """Raise OptionalDependencyError unless meshcat (and its viewer bundle) can be imported."""
    try:
        with warnings.catch_warnings():  # meshcat 0.3.2 imports pyzmq's deprecated zmq.eventloop.ioloop
            warnings.simplefilter("ignore", DeprecationWarning)
            importlib.import_module("meshcat")
            importlib.import_module("meshcat.geometry")
            importlib.import_module("meshcat.animation")
    except ImportError as exc:
        raise OptionalDependencyError("meshcat", "viz", feature) from exc


def _check_robot(robot: Any) -> Robot:
    from ..robot import Robot

    if not isinstance(robot, Robot):
        raise InputError(f"robot must be a vfc_pin.Robot, got {type(robot).__name__}", "robot")
    return robot


def _rows(result: Any, name: str, n: int, width: int) -> FloatArray | None:
    """result.<name> as (n, width), None if absent or entirely NaN; InputError on a wrong shape."""
    x = getattr(result, name, None)
    if x is None:
        return None
    a = np.asarray(x, dtype=float)
    if a.shape != (n, width):
        raise InputError(
            f"result.{name} has shape {a.shape}, expected ({n}, {width}) for this robot: "
            "is the result from another robot?",
            "result",
        )
    return None if not np.any(np.isfinite(a)) else a


def _check_result(
    result: Any, robot: Robot
) -> tuple[FloatArray, FloatArray, FloatArray | None, FloatArray | None]:
    """(t, q, v, ϑ) of a result, checked against the robot; trailing non-finite samples dropped."""
    if not hasattr(result, "t") or not hasattr(result, "q"):
        raise InputError(
            f"result must be a vfc_pin.SimulationResult (with t and q), got {type(result).__name__}", "result"
        )
    t = np.asarray(result.t, dtype=float).reshape(-1)
    n = len(t)
    if n == 0:
        raise InputError("result is empty (0 samples): there is no motion to show", "result")
    q = np.asarray(result.q, dtype=float)
    if q.ndim != 2 or q.shape[0] != n:
        raise InputError(f"result.q has shape {q.shape}, expected ({n}, nq) with N = len(result.t)", "result")
    if q.shape[1] != robot.nq:
        other = getattr(result, "robot_name", "") or "another robot"
        raise InputError(
            f"result is from a robot with nq = {q.shape[1]} ({other!r}), but robot {robot.name!r} has "
            f"nq = {robot.nq}: pass the robot that produced the result",
            "result",
        )
    v = _rows(result, "v", n, robot.nv)
    theta = _rows(result, "desired_velocity", n, robot.nv)
    finite = np.isfinite(t) & np.all(np.isfinite(q), axis=1)
    if not finite[0]:
        raise InputError("result starts with a non-finite sample (t or q is NaN/inf)", "result")
    if not finite.all():
        k = int(np.argmin(finite))
        warnings.warn(
            f"vfc_pin.viz: result has non-finite samples from t = {t[k - 1]:g} s on (diverged?); "
            f"showing the first {k} samples",
            stacklevel=3,
        )
        t, q = t[:k], q[:k]
        v = None if v is None else v[:k]
        theta = None if theta is None else theta[:k]
    if np.any(np.diff(t) < 0):
        raise InputError("result.t must be non-decreasing", "result")
    return t, q, v, theta


def _overlays(
    curve: bool,
    trace: bool,
    arrows: bool,
    velocities: bool,
    grid: int,
    velocity_scale: float | None,
    colors: Mapping[str, int] | None,
) -> Any:
    from ._scene import DEFAULT_COLORS, Overlays

    if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or grid < 2:
        raise InputError(f"grid must be an integer >= 2 (arrows per side), got {grid!r}", "grid")
    if velocity_scale is not None:
        velocity_scale = positive_scalar(velocity_scale, "velocity_scale", "m per m/s")
    cols = dict(colors or {})
    unknown = sorted(set(cols) - set(DEFAULT_COLORS))
    if unknown:
        raise InputError(
            f"colors: unknown overlay(s) {unknown}; valid names are {sorted(DEFAULT_COLORS)}", "colors"
        )
    return Overlays(
        curve=bool(curve),
        trace=bool(trace),
        arrows=bool(arrows),
        velocities=bool(velocities),
        grid=int(grid),
        velocity_scale=velocity_scale,
        colors={k: int(c) for k, c in cols.items()},
    )


def _rates(speed: Any, fps: Any) -> tuple[float, float]:
    return (
        positive_scalar(speed, "speed", "simulated seconds per second"),
        positive_scalar(fps, "fps", "frames per second"),
    )


def _draw_result(
    vis: Any,
    data: tuple[FloatArray, FloatArray, FloatArray | None, FloatArray | None],
    robot: Robot,
    field: Any,
    overlays: Any,
    speed: float,
    fps: float,
    camera: Any,
    play: bool,
    loop: bool,
) -> Any:
    """Build the scene of checked result arrays (t, q, v, ϑ) on ``vis`` and animate it; returns the Scene."""
    from ._scene import Scene, resample

    t, q, v, theta = data
    sc = Scene(vis, robot, field, overlays)
    frames = resample(robot.model, t, q, v, theta, fps, speed)
    if frames.theta is None and sc.joint_field is not None:  # the result lacks ϑ: evaluate the field
        frames.theta = np.array([sc.joint_field.velocity(qk) for qk in frames.q])
    ee = np.array([sc.ee(qk)[0] for qk in q[:: max(1, len(q) // 3000)]] + [sc.ee(q[-1])[0]])
    speeds = []
    for k in range(0, len(frames.q), max(1, len(frames.q) // 200)):
        J = sc.ee(frames.q[k])[1]
        for x in (frames.v, frames.theta):
            if x is not None:
                speeds.append(float(np.linalg.norm(J @ x[k])))
    bounds = frames.q[:: max(1, len(frames.q) // 60)]
    sc.build(q[0], np.vstack([bounds, q[-1:]]), ee, np.asarray(speeds), camera)
    sc.display(q[0], None if v is None else v[0])
    if len(frames.q) > 1:
        from meshcat.animation import Animation

        anim: Animation = sc.animation(frames, fps)
        vis.set_animation(anim, play=bool(play), repetitions=float("inf") if loop else 1)
    return sc


def record(
    result: SimulationResult,
    robot: Robot,
    field: Any = None,
    *,
    speed: float = 1.0,
    fps: float = 30.0,
    autoplay: bool = True,
    loop: bool = False,
    curve: bool = True,
    trace: bool = True,
    arrows: bool = True,
    velocities: bool = True,
    grid: int = 15,
    velocity_scale: float | None = None,
    colors: Mapping[str, int] | None = None,
    camera: Any = None,
) -> SceneRecorder:
    """The replay's meshcat scene, recorded without a server (what :func:`export_html` writes).

    Returns:
        A :class:`~vfc_pin.viz._record.SceneRecorder`: ``object_paths()``,
        ``animated_paths()``, ``commands()``.
    """
    robot = _check_robot(robot)
    data = _check_result(result, robot)
    speed, fps = _rates(speed, fps)
    _require_meshcat("vfc_pin.viz.export_html")
    import meshcat

    from ._record import SceneRecorder

    ov = _overlays(curve, trace, arrows, velocities, grid, velocity_scale, colors)
    rec = SceneRecorder()
    vis = meshcat.Visualizer(window=rec)
    _draw_result(vis, data, robot, field, ov, speed, fps, camera, autoplay, loop)
    return rec


def export_html(
    result: SimulationResult,
    robot: Robot,
    path: str | Path | None = None,
    field: Any = None,
    *,
    speed: float = 1.0,
    fps: float = 30.0,
    autoplay: bool = True,
    loop: bool = False,
    title: str | None = None,
    compress: bool = True,
    curve: bool = True,
    trace: bool = True,
    arrows: bool = True,
    velocities: bool = True,
    grid: int = 15,
    velocity_scale: float | None = None,
    colors: Mapping[str, int] | None = None,
    camera: Any = None,
) -> Path | str:
    """Write the replay as one self-contained HTML file that plays offline in a browser.

    The file holds meshcat's viewer (three.js) inline, the scene and its
    meshes (gzipped msgpack, base64) and the animation; it fetches nothing.
    In the browser: drag to orbit, "Open Controls" → Animations → play /
    pause / reset / time to scrub. ``file.html#t=2.5`` opens it paused at
    t = 2.5 s (playback time).

    Args:
        result: the run to replay (its ``q``, ``v``, ``desired_velocity``).
        robot: the Robot it ran on (same nq).
        path: file to write; None returns the HTML text instead.
        field: the TaskField or JointField of the run (curve and arrows), or None.
        speed: simulated seconds per second of playback (1 = real time).
        fps: animation frames per second.
        autoplay: start playing when the page opens.
        loop: repeat forever instead of playing once.
        title: the page title (default: robot name and duration).
        compress: gzip the scene (the browser inflates it with ``DecompressionStream``).
        curve: draw the desired curve (or the target point of a point attractor).
        trace: draw the traced end-effector path.
        arrows: draw the field's arrows on a grid around the curve.
        velocities: draw the desired and the actual end-effector velocity.
        grid: field arrows per side of the grid.
        velocity_scale: velocity arrow length per speed [m per m/s] (default: automatic).
        colors: overlay colours 0xRRGGBB by name (see ``_scene.DEFAULT_COLORS``).
        camera: direction from the scene towards the camera, world (3,); default:
            normal to the task plane, or oblique for a 3-D task.

    Returns:
        The path written, or the HTML text if ``path`` is None.

    Raises:
        InputError: empty result, a result of another robot, a field of the
            wrong dimension, bad options.
        OptionalDependencyError: meshcat is not installed.
    """
    rec = record(
        result, robot, field, speed=speed, fps=fps, autoplay=autoplay, loop=loop, curve=curve,
        trace=trace, arrows=arrows, velocities=velocities, grid=grid,
        velocity_scale=velocity_scale, colors=colors, camera=camera,
    )  # fmt: skip
    from ._record import scene_html

    if title is None:
        t = np.asarray(result.t, dtype=float)
        title = f"vfc_pin replay: {robot.name}, {float(t[-1] - t[0]):.3g} s"
    text = scene_html(rec, title=title, compress=compress)
    if path is None:
        return text
    out = Path(path)
    if out.parent and not out.parent.exists():
        raise InputError(f"path: the folder {str(out.parent)!r} does not exist", "path")
    out.write_text(text, encoding="utf-8")
    return out


class NotebookHTML:
    """HTML that Jupyter displays (``_repr_html_``); ``.data`` is the markup."""

    def __init__(self, data: str) -> None:
        """Keep the markup."""
        self.data = data

    def _repr_html_(self) -> str:
        return self.data

    def __len__(self) -> int:
        """Size of the markup in characters."""
        return len(self.data)

    def __repr__(self) -> str:
        """Size."""
        return f"<NotebookHTML: {len(self.data) / 1e6:.2f} MB>"


def notebook_html(
    result: SimulationResult,
    robot: Robot,
    field: Any = None,
    *,
    height: int = 420,
    fps: float = 20.0,
    **options: Any,
) -> NotebookHTML:
    """The exported replay in a notebook cell: an ``<iframe srcdoc=...>``, nothing to serve.

    Size-conscious: the scene is gzipped, floats are single precision and the
    default frame rate is 20 fps; the fixed cost is meshcat's viewer bundle
    (~0.85 MB), and the paper arm's replay with its circle overlay is ~1.5 MB
    in all. Mesh-heavy robots (Panda: ~10 MB of Collada, ~2.5 MB compressed)
    cost more: ~6–7 MB. Keyword ``options`` are those of :func:`export_html`.
    """
    if isinstance(height, bool) or not isinstance(height, (int, np.integer)) or height < 50:
        raise InputError(f"height must be an integer >= 50 [px], got {height!r}", "height")
    from ._record import srcdoc_iframe

    text = export_html(result, robot, None, field, fps=fps, **options)
    assert isinstance(text, str)
    return NotebookHTML(srcdoc_iframe(text, height))


def show(
    robot: Robot,
    q: Any = None,
    *,
    v: Any = None,
    field: Any = None,
    new_server: bool = False,
    open_browser: bool = False,
    curve: bool = True,
    arrows: bool = True,
    velocities: bool = True,
    grid: int = 15,
    velocity_scale: float | None = None,
    colors: Mapping[str, int] | None = None,
    camera: Any = None,
) -> LiveViewer:
    """Draw the robot at q in a live meshcat viewer; prints the URL (http://127.0.0.1:PORT/static/).

    The server listens on 127.0.0.1 only and is shared: a second ``show`` (or
    ``replay``) redraws on the same server and URL; ``new_server=True`` starts
    another one on the next free ports. It stops at interpreter exit, with
    ``viewer.close()`` or :func:`close_all`.

    Args:
        robot: any Robot (bundled arm: URDF shapes; example-robot-data: meshes;
            no visuals: a stick figure).
        q: configuration (nq,), default the neutral one.
        v: joint velocity (nv,) for the actual-velocity arrow.
        field: TaskField or JointField: draws the curve, the field arrows and the
            desired velocity at the end effector.
        new_server: start a new server instead of reusing the shared one.
        open_browser: open the URL in the default browser.
        curve: draw the desired curve (see :func:`export_html`).
        arrows: draw the field's arrows.
        velocities: draw the desired (and, with v, the actual) end-effector velocity.
        grid: field arrows per side of the grid.
        velocity_scale: velocity arrow length per speed [m per m/s] (default: automatic).
        colors: overlay colours 0xRRGGBB by name.
        camera: direction from the scene towards the camera, world (3,).

    Returns:
        A :class:`~vfc_pin.viz._live.LiveViewer`: ``.url``, ``.display(q, v)``,
        ``.vis`` (the ``meshcat.Visualizer``), ``.close()``.
    """
    robot = _check_robot(robot)
    qq = robot.neutral() if q is None else robot.check_q(q)
    vv = None if v is None else robot.check_v(v)
    _require_meshcat("vfc_pin.viz.show")
    from ._live import LiveViewer, server
    from ._scene import Scene, split_field

    ov = _overlays(curve, False, arrows, velocities, grid, velocity_scale, colors)
    split_field(field, robot)  # a bad field fails before a server starts
    srv = server(new=new_server)
    _clear_animation(srv.vis)
    sc = Scene(srv.vis, robot, field, ov)
    speeds = []
    p, J = sc.ee(qq)
    if sc.joint_field is not None:
        speeds.append(float(np.linalg.norm(J @ sc.joint_field.velocity(qq))))
    if vv is not None:
        speeds.append(float(np.linalg.norm(J @ vv)))
    sc.build(qq, qq[None, :], None, np.asarray(speeds), camera)
    sc.display(qq, vv)
    srv.scene = sc
    viewer = LiveViewer(srv, sc)
    if open_browser:
        viewer.open()
    return viewer


def replay(
    result: SimulationResult,
    robot: Robot,
    field: Any = None,
    *,
    speed: float = 1.0,
    fps: float = 30.0,
    play: bool = True,
    loop: bool = False,
    new_server: bool = False,
    open_browser: bool = False,
    curve: bool = True,
    trace: bool = True,
    arrows: bool = True,
    velocities: bool = True,
    grid: int = 15,
    velocity_scale: float | None = None,
    colors: Mapping[str, int] | None = None,
    camera: Any = None,
) -> LiveViewer:
    """Play a result as a meshcat animation in the live viewer (real speed by default).

    Play, pause and scrub in the browser under "Open Controls" → Animations.
    Same server rules and options as :func:`show` and :func:`export_html`.

    Raises:
        InputError: empty result, a result of another robot, bad options.
        OptionalDependencyError: meshcat is not installed.
    """
    robot = _check_robot(robot)
    data = _check_result(result, robot)
    speed, fps = _rates(speed, fps)
    _require_meshcat("vfc_pin.viz.replay")
    from ._live import LiveViewer, server
    from ._scene import split_field

    ov = _overlays(curve, trace, arrows, velocities, grid, velocity_scale, colors)
    split_field(field, robot)  # a bad field fails before a server starts
    srv = server(new=new_server)
    _clear_animation(srv.vis)
    sc = _draw_result(srv.vis, data, robot, field, ov, speed, fps, camera, play, loop)
    srv.scene = sc
    viewer = LiveViewer(srv, sc)
    if open_browser:
        viewer.open()
    return viewer


def _clear_animation(vis: Any) -> None:
    from meshcat.animation import Animation

    vis.set_animation(Animation(), play=False)


def close_all() -> None:
    """Stop every meshcat server that :func:`show` / :func:`replay` started."""
    import sys

    live = sys.modules.get(f"{__name__}._live")
    if live is not None:
        live.close_all()


def servers() -> list[MeshcatServer]:
    """The meshcat servers this process runs (for inspection)."""
    import sys

    live = sys.modules.get(f"{__name__}._live")
    return [] if live is None else list(live._SERVERS)


__all__ = [
    "NotebookHTML",
    "SCENE_PATHS",
    "close_all",
    "export_html",
    "notebook_html",
    "record",
    "replay",
    "servers",
    "show",
]
