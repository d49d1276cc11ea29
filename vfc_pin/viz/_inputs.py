"""Checks shared by the viewers and the export: the robot, the result's arrays, the overlay options.

meshcat is not imported here; :func:`require_meshcat` only tries to.
"""

from __future__ import annotations

import importlib
import math
import warnings
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from .._budget import check_memory, check_time
from .._checks import FloatArray, describe, flag, floats, integer, positive_scalar
from .._identity import kinematic_hash
from ..exceptions import InputError, OptionalDependencyError

if TYPE_CHECKING:
    from ..robot import Robot


def require_meshcat(feature: str) -> None:
    """Raise OptionalDependencyError unless meshcat (and its viewer bundle) can be imported."""
    try:
        with warnings.catch_warnings():  # meshcat 0.3.2 imports pyzmq's deprecated zmq.eventloop.ioloop
            warnings.simplefilter("ignore", DeprecationWarning)
            importlib.import_module("meshcat")
            importlib.import_module("meshcat.geometry")
            importlib.import_module("meshcat.animation")
    except ImportError as exc:
        raise OptionalDependencyError("meshcat", "viz", feature) from exc


def check_robot(robot: Any) -> Robot:
    from ..robot import Robot

    if not isinstance(robot, Robot):
        raise InputError(f"robot must be a vfc_pin.Robot, got {type(robot).__name__}", "robot")
    return robot


def _rows(result: Any, name: str, n: int, width: int) -> FloatArray | None:
    """result.<name> as (n, width), None if absent or entirely NaN; InputError on a wrong shape."""
    x = getattr(result, name, None)
    if x is None:
        return None
    a = floats(x, f"result.{name}", "an array of numbers")
    if a.shape != (n, width):
        raise InputError(
            f"result.{name} has shape {a.shape}, expected ({n}, {width}) for this robot: "
            "is the result from another robot?",
            "result",
        )
    return None if not np.any(np.isfinite(a)) else a


def check_result(
    result: Any, robot: Robot
) -> tuple[FloatArray, FloatArray, FloatArray | None, FloatArray | None]:
    """(t, q, v, ϑ) of a result, checked against the robot; trailing non-finite samples dropped."""
    if not hasattr(result, "t") or not hasattr(result, "q"):
        raise InputError(
            f"result must be a vfc_pin.SimulationResult (with t and q), got {type(result).__name__}", "result"
        )
    t = floats(result.t, "result.t", "an array of times [s]").reshape(-1)
    n = len(t)
    if n == 0:
        raise InputError("result is empty (0 samples): there is no motion to show", "result")
    q = floats(result.q, "result.q", "an array of configurations")
    if q.ndim != 2 or q.shape[0] != n:
        raise InputError(f"result.q has shape {q.shape}, expected ({n}, nq) with N = len(result.t)", "result")
    if q.shape[1] != robot.nq:
        other = getattr(result, "robot_name", "") or "another robot"
        raise InputError(
            f"result is from a robot with nq = {q.shape[1]} ({other!r}), but robot {robot.name!r} has "
            f"nq = {robot.nq}: pass the robot that produced the result",
            "result",
        )
    made_by = getattr(result, "robot_hash", "")
    if made_by and made_by != kinematic_hash(robot.model):
        raise InputError(
            f"result is from robot {getattr(result, 'robot_name', '')!r} (kinematics {made_by}), but robot "
            f"{robot.name!r} has other kinematics ({kinematic_hash(robot.model)}): pass the robot that "
            "produced the result (or one with the same joints)",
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


def overlays(
    curve: bool,
    trace: bool,
    arrows: bool,
    velocities: bool,
    grid: int,
    velocity_scale: float | None,
    colors: Mapping[str, int] | None,
    tool_axis: bool = True,
) -> Any:
    from ._overlays import DEFAULT_COLORS, Overlays

    if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or grid < 2:
        raise InputError(f"grid must be an integer >= 2 (arrows per side), got {grid!r}", "grid")
    if flag(arrows, "arrows"):
        g = int(grid)
        check_memory(
            "grid",
            g,
            g * g * ARROW_BYTES,
            lambda budget: math.isqrt(budget // ARROW_BYTES),
            f"{g} x {g} = {g * g:.4g} field arrows, ~{ARROW_BYTES // 1024} KiB each in the scene",
            "use a smaller grid (the default is 15), or arrows=False",
        )
        check_time(
            "grid",
            g,
            g * g * ARROW_SECONDS,
            lambda seconds: math.isqrt(int(seconds / ARROW_SECONDS)),
            f"{g} x {g} = {g * g:.4g} field arrows, ~{ARROW_SECONDS * 1e3:g} ms each",
            "use a smaller grid (the default is 15), or arrows=False",
        )
    if velocity_scale is not None:
        velocity_scale = positive_scalar(velocity_scale, "velocity_scale", "m per m/s")
    if colors is not None and not isinstance(colors, Mapping):
        raise InputError(f"colors must be a dict: overlay name -> 0xRRGGBB, got {describe(colors)}", "colors")
    cols = dict(colors or {})
    unknown = sorted((k for k in cols if k not in DEFAULT_COLORS), key=repr)
    if unknown:
        raise InputError(
            f"colors: unknown overlay(s) {unknown}; valid names are {sorted(DEFAULT_COLORS)}", "colors"
        )
    for k, c in cols.items():
        if integer(c, f"colors[{k!r}]", 0, " (0xRRGGBB)") > 0xFFFFFF:
            raise InputError(f"colors[{k!r}] must be a colour 0xRRGGBB <= 0xFFFFFF, got {c!r}", "colors")
    return Overlays(
        curve=flag(curve, "curve"),
        trace=flag(trace, "trace"),
        arrows=flag(arrows, "arrows"),
        velocities=flag(velocities, "velocities"),
        grid=int(grid),
        velocity_scale=velocity_scale,
        colors={k: int(c) for k, c in cols.items()},
        tool_axis=bool(tool_axis),
    )


#: memory [bytes] of one field arrow of the scene: its geometry, commands and text (~1.4 KiB measured)
ARROW_BYTES = 2 * 2**10
#: time [s] to build one field arrow (the field at its point, its geometry; ~1 ms measured)
ARROW_SECONDS = 1e-3
#: memory [bytes] of one animation frame, per animated node (a link or an overlay): its
#: position, rotation and scale keys as Python objects, and their text (~2.2 KiB measured)
FRAME_NODE_BYTES = 3 * 2**10
#: time [s] of one animation frame per animated node (~0.27 ms measured)
FRAME_NODE_SECONDS = 3e-4
#: animated nodes besides the robot's joints: the trace, the velocity arrows, the tool axis, ...
EXTRA_NODES = 8


def check_frames(t: FloatArray, robot: Robot, speed: float, fps: float) -> int:
    """The number of frames of an animation at ``fps``, after checking their memory and time.

    Raises:
        InputError: the frames need more memory than the budget of
            :mod:`vfc_pin._budget`, or more time than its ``TIME_BUDGET``; the
            message gives the largest ``fps`` that fits.
    """
    duration = float(t[-1] - t[0])
    nodes = robot.model.njoints + EXTRA_NODES
    per = 256 + 16 * robot.nq + nodes * FRAME_NODE_BYTES
    per_s = nodes * FRAME_NODE_SECONDS
    frames = math.floor(min(duration / speed * fps, 1e300) + 1e-9) + 1

    def largest(most: float) -> str:
        if duration <= 0:
            return f"{int(most)} frames fit"
        return f"fps = {max(most - 1, 0) * speed / duration:.4g} fits ({int(most)} frames)"

    what = f"{frames:.4g} frames of a {duration:g} s run at speed = {speed:g}"
    hint = "use a lower fps (the default is 30) or a higher speed"
    check_memory(
        "fps", fps, frames * per, lambda b: largest(b // per), f"{what}, ~{per / 1024:.3g} KiB each", hint
    )
    check_time(
        "fps", fps, frames * per_s, lambda s: largest(s // per_s), f"{what}, ~{per_s * 1e3:.2g} ms each", hint
    )
    return int(frames)


def rates(speed: Any, fps: Any) -> tuple[float, float]:
    return (
        positive_scalar(speed, "speed", "simulated seconds per second"),
        positive_scalar(fps, "fps", "frames per second"),
    )
