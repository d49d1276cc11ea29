"""The project's exception hierarchy.

Every error that vfc_pin raises derives from :class:`VfcError`. Errors caused
by bad input also derive from the matching built-in (``ValueError``,
``KeyError``, ``FileNotFoundError``), so ``except ValueError`` keeps working.
Errors keep their data as attributes, as pink's ``FrameNotFound`` does.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any


class VfcError(Exception):
    """Base class of every exception raised by vfc_pin."""


class InputError(VfcError, ValueError):
    """An argument has the wrong value, type or shape."""

    def __init__(self, message: str, argument: str | None = None) -> None:
        """Store the name of the offending argument beside the message."""
        super().__init__(message)
        self.argument = argument


class ShapeError(InputError):
    """An array argument has the wrong shape.

    Attributes:
        argument: the argument's name.
        expected: the expected shape.
        actual: the shape that came.
    """

    def __init__(
        self, argument: str, expected: tuple[int, ...], actual: tuple[int, ...], meaning: str = ""
    ) -> None:
        """Build the message "q has shape (3,), expected (2,) = (nq,)"."""
        what = f" = {meaning}" if meaning else ""
        super().__init__(f"{argument} has shape {actual}, expected {expected}{what}", argument=argument)
        self.expected = expected
        self.actual = actual


class NonFiniteError(InputError):
    """An argument contains NaN or infinity."""


class URDFError(InputError):
    """A URDF could not be read, parsed or turned into a usable model."""


class URDFNotFoundError(URDFError, FileNotFoundError):
    """The URDF file does not exist."""


class MJCFError(InputError):
    """An MJCF (MuJoCo XML) model could not be read or turned into a usable arm."""


class MJCFNotFoundError(MJCFError, FileNotFoundError):
    """The MJCF file does not exist."""


class NameNotFoundError(InputError, KeyError):
    """A name (frame, joint, robot) is unknown; the message lists the valid ones.

    Attributes:
        kind: what was looked up ("frame", "joint", "robot").
        name: the name that was asked for.
        valid: the names that exist.
    """

    def __init__(self, kind: str, name: str, valid: Iterable[str], argument: str) -> None:
        """Build the message listing the valid names."""
        self.kind = kind
        self.name = name
        self.valid = list(valid)
        super().__init__(
            f"{argument}: unknown {kind} {name!r}; valid {kind}s are: {', '.join(self.valid)}",
            argument=argument,
        )

    def __str__(self) -> str:
        """Plain message (``KeyError`` would quote it)."""
        return str(self.args[0])


class FrameNotFoundError(NameNotFoundError):
    """The end-effector frame is not in the model."""


class AmbiguousFrameError(InputError):
    """A frame name (e.g. ``ee_frame``) matches several frames at different places."""


class JointNotFoundError(NameNotFoundError):
    """A joint named (for example in ``locked_joints``) is not in the model."""


class RobotNotFoundError(NameNotFoundError):
    """No example-robot-data robot has this name."""


class SingularityError(VfcError):
    """A task Jacobian is singular where no damping was allowed."""


class SimulationDiverged(VfcError):
    """A closed-loop simulation blew up (raised only when asked to raise)."""

    def __init__(self, time: float, reason: str) -> None:
        """Keep the time [s] and the reason."""
        super().__init__(f"simulation diverged at t = {time:.4f} s: {reason}")
        self.time = time
        self.reason = reason


class ControllerStateError(VfcError, RuntimeError):
    """A controller was used out of order (e.g. ``step`` before ``reset``)."""


class OptionalDependencyError(VfcError, ImportError):
    """An optional package (meshcat, matplotlib, dask) is needed and missing."""

    def __init__(self, package: str, extra: str, feature: str) -> None:
        """Say which package, for what, and how to install it."""
        super().__init__(
            f"{feature} needs the package {package!r}, which is not installed; "
            f"install it with: pip install 'vfc_pin[{extra}]'"
        )
        self.package = package


class EngineError(VfcError, RuntimeError):
    """A simulation engine (MuJoCo) could not build or run a plant of this robot."""


class HardwareError(VfcError, RuntimeError):
    """A run on a robot (:func:`vfc_pin.hardware.run`) stopped: a safety limit, the watchdog or a lost link.

    Zero torque was written before it was raised.

    Attributes:
        reason: what stopped it ("speed", "joint_limit", "torque", "watchdog", "state", "link").
        time: when [s], on the robot's clock from the run's first sample (NaN before it).
        result: the log so far, a :class:`~vfc_pin.SimulationResult` (None before the first sample).
    """

    def __init__(self, message: str, reason: str, time: float = float("nan"), result: Any = None) -> None:
        """Keep the reason, the time and the log so far."""
        super().__init__(message)
        self.reason = reason
        self.time = time
        self.result = result


class ViewerError(VfcError, RuntimeError):
    """The meshcat viewer could not be started or reached."""


class VfcWarning(UserWarning):
    """A warning from vfc_pin: the call runs, but probably not as intended (the message says what to do)."""


class ResultFileError(InputError):
    """A result file (``.npz``) is not one: malformed, inconsistent or too large; the message names it."""


class WorkerError(VfcError, RuntimeError):
    """Worker processes (of :func:`vfc_pin.sweep`) could not be started."""


class OutputError(VfcError, OSError):
    """A file or folder could not be written; the message names the path and the argument.

    Attributes:
        argument: the argument that gave the path.
    """

    def __init__(self, message: str, argument: str | None = None) -> None:
        """Store the name of the argument beside the message."""
        super().__init__(message)
        self.argument = argument

    def __str__(self) -> str:
        """The message alone (OSError would prefix an errno)."""
        return str(self.args[0])


class SweepInterrupted(KeyboardInterrupt):
    """A sweep stopped by Ctrl-C; :attr:`table` holds the rows it finished.

    A ``KeyboardInterrupt`` (not a :class:`VfcError`): code that stops on
    Ctrl-C still stops, and ``except Exception`` does not swallow it.

    Attributes:
        table: the sweep's DataFrame: finished rows, the others with
            ``error`` "KeyboardInterrupt: not run, ...".
        done: runs finished (resumed ones included).
        total: points in the grid.
        paths: the files it was saved to (empty without ``save=``).
    """

    def __init__(self, table: Any, done: int, total: int, paths: list[Any]) -> None:
        """Keep the partial table and say where it went."""
        where = f"; saved to {', '.join(map(str, paths))} (resume=True continues)" if paths else ""
        super().__init__(
            f"sweep interrupted after {done} of {total} runs: the finished rows are in .table{where}"
        )
        self.table = table
        self.done = done
        self.total = total
        self.paths = list(paths)
