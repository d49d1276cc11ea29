"""``vfc-pin virtual-arm`` and ``vfc-pin run-controller``: the two ends of the chain, in two terminals."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

from .._checks import integer
from .._files import folder_argument
from ..exceptions import InputError
from ._setups import ROBOTS, demo_setup

_RT = "ask for the real-time FIFO scheduler at this priority (1-99; needs the permission)"


def register_cli(sub: Any) -> None:
    """Add ``vfc-pin virtual-arm`` and ``vfc-pin run-controller`` (``sub``: ``add_subparsers()``)."""
    va = sub.add_parser(
        "virtual-arm", help="serve a simulated arm over UDP at wall-clock rate (for run-controller)"
    )
    va.add_argument("--robot", choices=ROBOTS, default="paper", help="paper (400 Hz) or panda (1 kHz)")
    va.add_argument("--port", type=int, default=5005, help="UDP port (0: any free one; default 5005)")
    va.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    va.add_argument("--allow-remote", action="store_true", help="allow a host that is not loopback")
    va.add_argument("--rate", type=float, default=None, help="[Hz]; default 400 (paper) or 1000 (panda)")
    va.add_argument(
        "--engine", choices=("reference", "mujoco"), default="reference", help="the plant's engine"
    )
    va.add_argument("--realtime", type=int, default=None, metavar="PRIORITY", help=_RT)
    va.set_defaults(func=_virtual_arm)
    rc = sub.add_parser(
        "run-controller", help="run the robust VFC against a virtual arm (or any UDP arm) at its rate"
    )
    rc.add_argument(
        "--address", default="127.0.0.1:5005", help="HOST:PORT of the arm (default 127.0.0.1:5005)"
    )
    rc.add_argument("--robot", choices=ROBOTS, default="paper", help="the arm's model (as virtual-arm's)")
    rc.add_argument("--duration", type=float, default=10.0, help="wall time to run [s] (default 10)")
    rc.add_argument("--rate", type=float, default=None, help="[Hz]; default 400 (paper) or 1000 (panda)")
    rc.add_argument("--xi", type=float, default=None, help="observer constant xi [s] (default 0.025 / 0.02)")
    rc.add_argument("--max-speed", type=float, default=10.0, help="stop above this joint speed [rad/s]")
    rc.add_argument(
        "--watchdog-periods", type=int, default=3, help="stop after this many periods without state"
    )
    rc.add_argument("--allow-remote", action="store_true", help="allow an address that is not loopback")
    rc.add_argument("--out", default=None, type=folder_argument, help="folder for run.npz and summary.json")
    rc.add_argument("--realtime", type=int, default=None, metavar="PRIORITY", help=_RT)
    rc.set_defaults(func=_run_controller)


def _sample_time(rate: float | None) -> float | None:
    if rate is None:
        return None
    if not (math.isfinite(rate) and rate > 0):
        raise InputError(f"--rate must be a positive number of Hz, got {rate:g}", "rate")
    return 1.0 / rate


def _virtual_arm(args: Any) -> int:
    from ._server import serve
    from ._virtual import arm_config

    s = demo_setup(args.robot, _sample_time(args.rate))
    cfg, step = arm_config(
        s.robot,
        s.sample_time,
        q0=s.q0,
        host=args.host,
        port=args.port,
        allow_remote=args.allow_remote,
        engine=args.engine,
        **s.arm_options,
    )
    if args.realtime is not None:
        cfg.realtime = integer(args.realtime, "realtime", 1, " (a FIFO priority, 1-99)")

    def ready(msg: dict[str, Any]) -> None:
        print(
            f"virtual arm {s.robot.name!r} at {1 / s.sample_time:g} Hz listening on {cfg.host}:{msg['port']} "
            f"(pid {msg['pid']}; plant sample {1e6 * step:.0f} µs; real-time priority: "
            f"{'yes' if msg.get('realtime') else 'no'}); Ctrl-C stops",
            flush=True,
        )

    try:
        serve(cfg, ready)
    except OSError as exc:
        raise InputError(f"--port {args.port} on {cfg.host} cannot be bound: {exc}", "port") from exc
    return 0


def _run_controller(args: Any) -> int:
    from ._loop import run
    from ._safety import Safety
    from ._udp import UdpArm

    s = demo_setup(args.robot, _sample_time(args.rate), args.xi)
    arm = UdpArm(args.address, s.robot, allow_remote=args.allow_remote)
    safety = Safety(torque_limits=True, max_speed=args.max_speed, watchdog_periods=args.watchdog_periods)
    res = run(
        arm, s.controller, args.duration, sample_time=s.sample_time, safety=safety, realtime=args.realtime
    )
    timing = res.info["timing"]
    summary = res.summary(transient=min(5.0, res.duration / 2))
    print(
        f"{timing['samples']} samples at {1 / s.sample_time:g} Hz: "
        f"step p50 {1e3 * timing['step_p50_s']:.3f} ms, "
        f"p99 {1e3 * timing['step_p99_s']:.3f} ms; period p99 {1e3 * timing['period_p99_s']:.3f} ms; "
        f"deadline misses {timing['deadline_misses']}; torques the arm held {timing.get('interface_held', 0)}"
    )
    print(
        f"distance to the curve after {min(5.0, res.duration / 2):g} s: "
        f"max {1e3 * summary['max_distance']:.2f} mm, "
        f"rms {1e3 * summary['rms_distance']:.2f} mm"
    )
    if args.out is not None:
        out = Path(args.out)
        res.save(out / "run.npz")
        (out / "summary.json").write_text(
            json.dumps({"summary": summary, "timing": timing}, indent=2, default=str) + "\n", encoding="utf-8"
        )
    sys.stdout.flush()
    return 0
