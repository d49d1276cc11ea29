"""The ``vfc-pin`` command line (also ``python -m vfc_pin``)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

import numpy as np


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


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with one subcommand per job."""
    p = argparse.ArgumentParser(prog="vfc-pin", description="Velocity field control on Pinocchio.")
    sub = p.add_subparsers(dest="command", required=True)
    d = sub.add_parser("demo", help="print the paper arm's model at a configuration")
    d.add_argument("--q", nargs=2, type=float, default=[45.0, 90.0], metavar=("Q1", "Q2"), help="[deg]")
    d.set_defaults(func=_demo)
    from . import studies

    studies.register_cli(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script."""
    args = build_parser().parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
