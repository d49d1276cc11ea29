"""Writing output files: atomically, with errors that name the file and the argument.

A file is written to a temporary file beside it and moved onto its name, so a
reader never sees half a file and a failed write leaves the previous one. The
file gets the mode a plain ``open(path, "w")`` would give it (0666 less the
umask), not the 0600 of the temporary file.
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ._checks import describe
from .exceptions import InputError, OutputError


def output_path(path: Any, argument: str) -> Path:
    """``path`` as a Path whose folder exists and which is not a folder itself; InputError otherwise."""
    try:
        out = Path(os.fspath(path)).expanduser()
    except TypeError as exc:
        what = f"{argument} must be a file path (str or os.PathLike), got {describe(path)}"
        raise InputError(what, argument) from exc
    if not out.parent.is_dir():
        raise InputError(f"{argument}: the folder {str(out.parent)!r} does not exist", argument)
    if out.is_dir():
        raise InputError(f"{argument}: {str(out)!r} is a folder, expected a file name", argument)
    return out


def special_kind(path: Path) -> str | None:
    """What ``path`` is if it is not a regular file ("a character device", "a FIFO", ...), else None.

    Symbolic links are followed: a link to ``/dev/null`` is a character
    device. A path that does not exist (or cannot be inspected) is None.
    """
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        return None
    for test, kind in (
        (stat.S_ISREG, None),
        (stat.S_ISDIR, "a folder"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return kind
    return "not a regular file"


def umask() -> int:
    """The process's file-mode creation mask (read from /proc where it can be, without changing it)."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)  # elsewhere: set and restore (the only portable way to read it)
    os.umask(mask)
    return mask


def atomic_write(path: Path, write: Callable[[Path], Any], argument: str) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then move it onto ``path``.

    A ``path`` that exists and is not a regular file (a device such as
    ``/dev/null``, a FIFO, a socket, a folder; a symbolic link is followed) is
    refused: moving a file onto it would replace the device or pipe itself.
    The file's mode follows the umask, as for any file the user writes
    (``mkstemp`` would leave it 0600).

    Raises:
        OutputError: ``path`` is a special file; the folder is not writable,
            the disk is full, ... (names the file and ``argument``).
    """
    kind = special_kind(path)
    if kind is not None:
        raise OutputError(
            f"{argument}: {str(path)!r} is {kind}, not a regular file: refusing to replace it "
            "with one; give the name of a regular file",
            argument,
        )
    try:
        fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise OutputError(f"{argument}: cannot write {str(path)!r}: {exc.strerror or exc}", argument) from exc
    os.close(fd)
    tmp = Path(name)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~umask())
        os.replace(tmp, path)
    except OSError as exc:
        raise OutputError(f"{argument}: cannot write {str(path)!r}: {exc.strerror or exc}", argument) from exc
    finally:
        tmp.unlink(missing_ok=True)
    return path


def folder_argument(text: str) -> Path:
    """A command line's ``--out FOLDER``: a non-empty path (argparse's ``type=``).

    An empty or blank name would be the current folder, where the command's
    files would land unasked; ``--out .`` says that on purpose.

    Raises:
        argparse.ArgumentTypeError: an empty or blank name (argparse prints it as one line).
    """
    import argparse

    if not text.strip():
        raise argparse.ArgumentTypeError(
            f"expected a folder name, got {text!r} (for the current folder, write --out .)"
        )
    return Path(text)
