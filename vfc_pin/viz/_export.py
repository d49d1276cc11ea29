"""The replay as one self-contained HTML page: :func:`record`, :func:`export_html`, :func:`notebook_html`."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._checks import FloatArray
from .._files import atomic_write, output_path
from ..exceptions import InputError
from ._inputs import check_frames, check_result, check_robot, overlays, rates, require_meshcat

if TYPE_CHECKING:
    from ..result import SimulationResult
    from ..robot import Robot
    from ._record import SceneRecorder


def draw_result(
    vis: Any,
    data: tuple[FloatArray, FloatArray, FloatArray | None, FloatArray | None],
    robot: Robot,
    field: Any,
    ov: Any,
    speed: float,
    fps: float,
    camera: Any,
    play: bool,
    loop: bool,
) -> Any:
    """Build the scene of checked result arrays (t, q, v, ϑ) on ``vis`` and animate it; returns the Scene."""
    from ._animation import resample
    from ._scene import Scene

    t, q, v, theta = data
    sc = Scene(vis, robot, field, ov)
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
    sc.build(q[0], np.vstack([bounds, q[-1:]]), ee, np.asarray(speeds), camera, q_path=q)
    sc.display(q[0], None if v is None else v[0])
    if len(frames.q) > 1:
        from meshcat.animation import Animation

        anim: Animation = sc.animation(frames, fps)
        vis.set_animation(anim, play=bool(play), repetitions=float("inf") if loop else 1)
    return sc


#: The in-page legend's text for each overlay of :data:`vfc_pin.viz.paths.SCENE_PATHS` (others: their name).
LEGEND_TEXT: dict[str, str] = {
    "curve": "desired curve (the field's attracting set)",
    "trace": "traced end-effector path",
    "arrows": "velocity field ν(y) on a grid",
    "desired_velocity": "desired velocity J(q)ϑ(q) at the end effector",
    "actual_velocity": "actual velocity J(q)q̇ at the end effector",
}


def legend_html(rec: SceneRecorder, colors: Mapping[str, int] | None = None) -> str:
    """A ``<div id="vfc-legend">`` naming the colour of each overlay the scene holds (the robot excluded)."""
    import html

    from ._overlays import DEFAULT_COLORS
    from .paths import SCENE_PATHS

    drawn = set(rec.object_paths())
    rows = []
    for name, path in SCENE_PATHS.items():
        if name == "robot" or path not in drawn or name not in DEFAULT_COLORS:
            continue
        color = int(dict(colors or {}).get(name, DEFAULT_COLORS[name]))
        text = LEGEND_TEXT.get(name, name.replace("_", " "))
        geometry = ((rec.object(path) or {}).get("object", {}).get("geometries") or [{}])[0]
        if name == "curve" and geometry.get("type") == "SphereGeometry":
            text = "target point of the field"
        rows.append(
            f'<div class="vfc-legend-row" data-overlay="{name}"><span style="display:inline-block;width:18px;'
            f'height:6px;margin-right:7px;vertical-align:middle;border-radius:2px;background:#{color:06x}">'
            f"</span>{html.escape(text)}</div>"
        )
    if not rows:
        return ""
    style = (
        "position:fixed;left:10px;top:10px;z-index:10;pointer-events:none;padding:6px 10px;"
        "border-radius:5px;background:rgba(24,26,30,0.72);color:#f0f0f0;font:12px/1.55 sans-serif"
    )
    return f'<div id="vfc-legend" style="{style}">' + "".join(rows) + "</div>"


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
    tool_axis: bool = True,
) -> SceneRecorder:
    """The replay's meshcat scene, recorded without a server (what :func:`export_html` writes).

    Returns:
        A :class:`~vfc_pin.viz._record.SceneRecorder`: ``object_paths()``,
        ``animated_paths()``, ``commands()``.
    """
    robot = check_robot(robot)
    data = check_result(result, robot)
    speed, fps = rates(speed, fps)
    check_frames(data[0], robot, speed, fps)
    require_meshcat("vfc_pin.viz.export_html")
    import meshcat

    from ._record import SceneRecorder

    ov = overlays(curve, trace, arrows, velocities, grid, velocity_scale, colors, tool_axis)
    rec = SceneRecorder()
    vis = meshcat.Visualizer(window=rec)
    draw_result(vis, data, robot, field, ov, speed, fps, camera, autoplay, loop)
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
    tool_axis: bool = True,
) -> Path | str:
    """Write the replay as one self-contained HTML file that plays offline in a browser.

    The file holds meshcat's viewer (three.js) inline, the scene and its
    meshes (gzipped msgpack, base64) and the animation; it fetches nothing.
    In the browser: drag to orbit, "Open Controls" → Animations → play /
    pause / reset / time to scrub. ``file.html#t=2.5`` opens it paused at
    t = 2.5 s (playback time). A legend at the top left names the colour of
    each overlay drawn; the camera frames the robot (its geometries' bounding
    boxes over the run) and the curve.

    Args:
        result: the run to replay (its ``q``, ``v``, ``desired_velocity``).
        robot: the Robot it ran on (same nq).
        path: file to write; None returns the HTML text instead.
        field: the TaskField, PoseField or JointField of the run (curve, arrows, tool axis), or None.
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
        colors: overlay colours 0xRRGGBB by name (see ``_overlays.DEFAULT_COLORS``).
        camera: direction from the scene towards the camera, world (3,); default:
            normal to the task plane, or oblique for a 3-D task.
        tool_axis: with a pose field, draw the tool axis along the traced path
            and the desired direction at the end effector.

    Returns:
        The path written, or the HTML text if ``path`` is None.

    Raises:
        InputError: empty result, a result of another robot, a field of the
            wrong dimension, bad options.
        OptionalDependencyError: meshcat is not installed.
        OutputError: ``path`` cannot be written.
    """
    out = None if path is None else output_path(path, "path")  # before the work, not after
    rec = record(
        result,
        robot,
        field,
        speed=speed,
        fps=fps,
        autoplay=autoplay,
        loop=loop,
        curve=curve,
        trace=trace,
        arrows=arrows,
        velocities=velocities,
        grid=grid,
        velocity_scale=velocity_scale,
        colors=colors,
        camera=camera,
        tool_axis=tool_axis,
    )
    from ._record import scene_html

    if title is None:
        t = np.asarray(result.t, dtype=float)
        title = f"vfc_pin replay: {robot.name}, {float(t[-1] - t[0]):.3g} s"
    text = scene_html(rec, title=title, compress=compress)
    head, sep, tail = text.rpartition("</body>")
    text = head + legend_html(rec, colors) + "\n" + sep + tail  # the overlays' colours, in the page
    if out is None:
        return text
    return atomic_write(out, lambda tmp: tmp.write_text(text, encoding="utf-8"), "path")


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
