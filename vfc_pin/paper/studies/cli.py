"""``vfc-pin sweep {xi,initial,payload}``: the studies on the command line."""

from __future__ import annotations

import argparse
import json
from typing import Any

from ..._files import folder_argument
from ..setup import DURATION, TRANSIENT, XIS
from ._shared import StudyResult, json_default
from .initial import initial_study
from .payload import payload_study
from .xi import xi_study


def _common_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """The study keywords from the options that :func:`_common` adds."""
    if args.scheduler:
        executor, workers = args.scheduler, None
    elif args.workers == 1:
        executor, workers = "serial", None
    else:
        executor, workers = None, args.workers
    return dict(
        duration=args.duration,
        transient=args.transient,
        executor=executor,
        max_workers=workers,
        out=args.out,
        figure=not args.no_figure,
    )


def _common(p: argparse.ArgumentParser, duration: float) -> None:
    p.add_argument("--out", required=True, type=folder_argument, help="folder for the CSV, PNG and JSON")
    p.add_argument(
        "--duration", type=float, default=duration, help="simulated time per run [s] (default: %(default)g)"
    )
    p.add_argument(
        "--transient",
        type=float,
        default=None,
        help=f"left out of the residual metrics [s], shorter than --duration "
        f"(default: {TRANSIENT:g}, or half of --duration if shorter)",
    )
    p.add_argument(
        "--workers", type=int, default=None, help="local processes (default: all cores; 1: serial)"
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="Dask scheduler, e.g. tcp://host:8786 (default: none, local processes)",
    )
    p.add_argument("--no-figure", action="store_true", help="skip the PNG (default: draw it)")


def _print(res: StudyResult) -> int:
    print(json.dumps(res.info, indent=2, default=json_default))  # the CLI lists the files it moved
    return 0


#: the columns every study prints, after its own: whether each run reached, stayed on or lost the circle
_REACH_COLUMNS = ["time_to_reach", "settle_time", "on_curve_fraction", "lost"]


def _cli_xi(args: argparse.Namespace) -> int:
    res = xi_study(
        args.xi,
        n=args.n,
        xi_range=(args.xi_min, args.xi_max),
        refine=args.refine,
        **_common_kwargs(args),
    )
    cols = [
        "xi",
        "stage",
        "stable",
        "diverged",
        "rms_velocity_error_1",
        "rms_velocity_error_2",
        "max_distance",
        *_REACH_COLUMNS,
    ]
    print(res.table[cols].to_string(index=False, float_format=lambda v: f"{v:.5g}"))
    return _print(res)


def _cli_initial(args: argparse.Namespace) -> int:
    res = initial_study(
        args.n,
        xi=args.xi,
        **_common_kwargs(args),
    )
    return _print(res)


def _cli_payload(args: argparse.Namespace) -> int:
    res = payload_study(
        args.masses,
        xi=args.xi,
        **_common_kwargs(args),
    )
    cols = [
        "xi",
        "payload",
        "stable",
        "rms_velocity_error_1",
        "rms_velocity_error_2",
        "max_distance",
        "saturation_fraction",
        *_REACH_COLUMNS,
    ]
    print(res.table[cols].to_string(index=False, float_format=lambda v: f"{v:.5g}"))
    return _print(res)


def register_cli(sub: Any) -> None:
    """Add ``vfc-pin sweep {xi,initial,payload}`` (``sub``: the ``vfc-pin`` parser's ``add_subparsers``)."""
    sp = sub.add_parser(
        "sweep", help="sweep studies on the paper's arm (CSV + PNG); every --help shows the defaults"
    )
    studies = sp.add_subparsers(dest="study", required=True)

    x = studies.add_parser("xi", help="residual error vs ξ and the empirical ξ bound beside tuning.min_xi")
    _common(x, DURATION)
    x.add_argument(
        "--xi", type=float, nargs="+", default=None, help="explicit ξ values [s] (default: a scan)"
    )
    x.add_argument("--n", type=int, default=17, help="log-spaced ξ values (default: %(default)s)")
    x.add_argument("--xi-min", type=float, default=5e-4, help="[s] (default: %(default)g)")
    x.add_argument("--xi-max", type=float, default=0.1, help="[s] (default: %(default)g)")
    x.add_argument(
        "--refine", type=int, default=2, help="refinement rounds of the bound (default: %(default)s)"
    )
    x.set_defaults(func=_cli_xi)

    i = studies.add_parser("initial", help="map over q(0) of the time to reach the circle")
    _common(i, DURATION)
    i.add_argument("--n", type=int, default=12, help="grid points per joint (default: %(default)s)")
    i.add_argument("--xi", type=float, default=XIS[0], help="[s] (default: %(default)g)")
    i.set_defaults(func=_cli_initial)

    p = studies.add_parser("payload", help="tracking error vs payload mass at the tip")
    _common(p, DURATION)
    p.add_argument("--masses", type=float, nargs="+", default=None, help="[kg] (default: 0, 0.5, ..., 5)")
    p.add_argument(
        "--xi", type=float, nargs="+", default=list(XIS), help="[s] (default: %(default)s, the paper's)"
    )
    p.set_defaults(func=_cli_payload)
