"""The live meshcat viewers: :func:`show` a configuration, :func:`replay` a result, and their servers."""

from __future__ import annotations

import sys
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from ._export import draw_result
from ._inputs import check_frames, check_result, check_robot, overlays, rates, require_meshcat

if TYPE_CHECKING:
    from ..result import SimulationResult
    from ..robot import Robot
    from ._live import LiveViewer, MeshcatServer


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

    Raises:
        ViewerError: the server does not start, or does not answer a request,
            within 30 s (``vfc_pin.viz._live.TIMEOUT``); a server that stopped
            answering is closed, so the next call starts a new one.
    """
    robot = check_robot(robot)
    qq = robot.neutral() if q is None else robot.check_q(q)
    vv = None if v is None else robot.check_v(v)
    require_meshcat("vfc_pin.viz.show")
    from ._live import LiveViewer, server
    from ._overlays import split_field
    from ._scene import Scene

    ov = overlays(curve, False, arrows, velocities, grid, velocity_scale, colors)
    split_field(field, robot)  # a bad field fails before a server starts
    srv = server(new=new_server)
    with srv.answering():  # an unresponsive server: ViewerError after its timeout, not a hang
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
        ViewerError: the server does not start, or does not answer, within 30 s.
    """
    robot = check_robot(robot)
    data = check_result(result, robot)
    speed, fps = rates(speed, fps)
    check_frames(data[0], robot, speed, fps)
    require_meshcat("vfc_pin.viz.replay")
    from ._live import LiveViewer, server
    from ._overlays import split_field

    ov = overlays(curve, trace, arrows, velocities, grid, velocity_scale, colors)
    split_field(field, robot)  # a bad field fails before a server starts
    srv = server(new=new_server)
    with srv.answering():
        _clear_animation(srv.vis)
        sc = draw_result(srv.vis, data, robot, field, ov, speed, fps, camera, play, loop)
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
    live = sys.modules.get(f"{__package__}._live")
    if live is not None:
        live.close_all()


def servers() -> list[MeshcatServer]:
    """The meshcat servers this process runs (for inspection)."""
    live = sys.modules.get(f"{__package__}._live")
    return [] if live is None else list(live._SERVERS)
