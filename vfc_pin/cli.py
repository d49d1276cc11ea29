"""The ``vfc-pin`` command line (also ``python -m vfc_pin``).

Errors print one line, ``vfc-pin: error: ...``, and exit with status 2 for
bad usage or input and 1 for other failures (``--debug``: the traceback
instead). A command with ``--out DIR`` writes into a temporary folder beside
DIR and moves its files into DIR only when it succeeds, so a failed or
interrupted run leaves nothing half-written.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from . import __version__
from ._files import folder_argument
from .exceptions import InputError, OutputError, VfcError, VfcWarning

PROG = "vfc-pin"


class _Parser(argparse.ArgumentParser):
    """argparse with one-line usage errors: ``vfc-pin: error: ... (see vfc-pin paper --help)``."""

    def error(self, message: str) -> NoReturn:
        """Print the one line and exit with status 2."""
        self.exit(2, f"{PROG}: error: {message} (see `{self.prog} --help`)\n")


def _demo(args: argparse.Namespace) -> int:
    from .robot import paper_arm

    arm = paper_arm()
    q = np.deg2rad(np.asarray(args.q, dtype=float))
    print(arm)
    print(f"q = {np.rad2deg(q)} deg")
    print(f"y(q) = {arm.task_position(q)} m")
    print(f"g(q) = {arm.gravity_torque(q)} N m")
    print("M(q) =\n", arm.mass_matrix(q))
    print(f"torque limits = {arm.torque_limits} N m")
    return 0


def _paper(args: argparse.Namespace) -> int:
    from .paper import markdown_table, run_paper
    from .paper.setup import SAMPLE_TIME

    if not args.duration >= 2 * SAMPLE_TIME:  # NaN too
        raise InputError(
            f"--duration must be at least two samples, 2 T_s = {2 * SAMPLE_TIME:g} s (the metrics leave "
            f"out the first half of each run), got {args.duration:g} s",
            "duration",
        )
    exp = run_paper(
        args.out,
        duration=args.duration,
        xis=args.xi,
        progress=None if not args.no_progress else False,
        replay=not args.no_replay,
        engine=args.engine,
    )
    print(f"engine: {exp.runs[0].result.info['engine']}")
    print(markdown_table(exp.rows, exp.lemma1))
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with one subcommand per job."""
    from .simulate import ENGINES

    p = _Parser(prog=PROG, description="Velocity field control on Pinocchio.")
    p.add_argument("--debug", action="store_true", help="on an error, show the traceback (anywhere)")
    p.add_argument(
        "--quiet", action="store_true", help="print no warnings (anywhere; a study's JSON still lists them)"
    )
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    # not required=True: argparse would then report a missing command before an unknown option
    # (``vfc-pin --bogus``: "arguments are required: command"); main() asks for the command itself
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    pp = sub.add_parser("paper", help="reproduce the paper's experiment (Sec. VI): table, Figs. 2-4, replay")
    pp.add_argument(
        "--out", default="paper_out", type=folder_argument, help="output folder (default: paper_out)"
    )
    pp.add_argument("--duration", type=float, default=20.0, help="simulated time per run [s] (default 20)")
    pp.add_argument(
        "--xi",
        type=float,
        nargs="+",
        default=[0.025, 0.050, 0.080],
        help="observer constants xi [s] (default: 0.025 0.05 0.08)",
    )
    pp.add_argument("--no-replay", action="store_true", help="do not write replay.html")
    pp.add_argument(
        "--engine",
        choices=ENGINES,
        default="auto",
        help="simulation engine (mujoco: the plant in MuJoCo, needs vfc_pin[mujoco]; default auto)",
    )
    pp.add_argument("--no-progress", action="store_true", help="no progress bar")
    pp.set_defaults(func=_paper)
    d = sub.add_parser("demo", help="print the paper arm's model at a configuration")
    d.add_argument("--q", nargs=2, type=float, default=[45.0, 90.0], metavar=("Q1", "Q2"), help="[deg]")
    d.set_defaults(func=_demo)
    from .paper.studies import register_cli

    register_cli(sub)
    from .paper.compare import register_cli as register_compare

    register_compare(sub)
    from .hardware import register_cli as register_hardware

    register_hardware(sub)
    return p


def _staged(args: argparse.Namespace) -> int:
    """Run a command that writes into ``args.out`` via a temporary folder beside it; move on success."""
    final = Path(args.out).expanduser().resolve()
    if final.exists() and not final.is_dir():
        raise OutputError(f"--out: {str(final)!r} exists and is not a folder", "out")
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.partial-", dir=final.parent))
    except OSError as exc:
        raise OutputError(f"--out: cannot write to {str(final)!r}: {exc}", "out") from exc
    try:
        args.out = tmp
        rc = int(args.func(args))
        if rc == 0:
            moved = []
            try:
                final.mkdir(exist_ok=True)
                for item in sorted(tmp.iterdir()):
                    dest = final / item.name
                    if dest.is_dir() and not dest.is_symlink():
                        shutil.rmtree(dest)
                    os.replace(item, dest)
                    moved.append(item.name)
            except OSError as exc:
                raise OutputError(f"--out: cannot move the outputs to {str(final)!r}: {exc}", "out") from exc
            print(f"wrote {len(moved)} files to {final}/: " + ", ".join(moved))
        return rc
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: Any = None,
    line: str | None = None,
) -> None:
    """The project's warnings as one line, ``vfc-pin: warning: ...``; others as Python prints them.

    A sweep's or study's runs' warnings come here once per kind, with their
    count (``vfc_pin.sweep``'s ``warn``); ``--quiet`` shows none.
    """
    from .paper.studies import StudyWarning
    from .tuning import GainWarning

    if issubclass(category, (StudyWarning, GainWarning, VfcWarning)):
        print(f"vfc-pin: warning: {message}", file=sys.stderr)
    else:
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script: the command's status, 2 for usage errors, 1 for failures."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug, quiet = "--debug" in argv, "--quiet" in argv
    parser = build_parser()
    args = parser.parse_args(
        [a for a in argv if a not in ("--debug", "--quiet")]
    )  # unknown options: one line, exit 2
    if args.command is None:
        commands = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        names = ", ".join(str(c) for a in commands for c in (a.choices or ()))
        parser.error(f"a command is required: one of {names}")
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            if quiet:
                warnings.simplefilter("ignore")
            if getattr(args, "out", None) is not None:
                return _staged(args)
            return int(args.func(args))
    except KeyboardInterrupt:
        if debug:
            raise
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        if debug:
            raise
        known = isinstance(exc, (VfcError, OSError))
        what = str(exc) if known else f"internal error: {type(exc).__name__}: {exc} (--debug shows where)"
        print(f"{PROG}: error: {' '.join(what.split())}", file=sys.stderr)
        return 2 if isinstance(exc, InputError) else 1


if __name__ == "__main__":
    sys.exit(main())
