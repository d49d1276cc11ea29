"""A virtual robot to develop against: the project's plant in a process of its own, at wall-clock rate."""

from __future__ import annotations

import errno
import json
import os
import pickle
import select
import subprocess
import sys
import time
import weakref
from pathlib import Path
from typing import Any

import numpy as np

from .._checks import integer, positive_scalar
from ..exceptions import EngineError, InputError
from ..robot import Robot
from ..simulate import actuator_limits
from ..simulate.plant import FRICTION_MODELS, friction_model
from ..simulate.sensors import Sensors
from ._server import ArmConfig, bind, build_advance
from ._udp import check_host, check_port

#: the share of the period the plant's median sample may take in the arm (the rest waits for the torque)
PLANT_BUDGET = 0.25
#: samples of the plant timed before the arm starts (the rate check)
PROBE_SAMPLES = 20
ENGINES = ("reference", "mujoco")


class VirtualArm:
    """The project's plant served as a robot: a separate process, at wall-clock rate, UDP on loopback.

    The process runs the simulator's plant (:class:`~vfc_pin.simulate.plant.Plant`,
    RK4 on Pinocchio's ABA with the friction model of ``friction``; or MuJoCo
    with ``engine="mujoco"``) and its sensors, one sample per period
    ``sample_time`` on the wall clock (absolute deadlines). A client
    (:class:`~vfc_pin.hardware.UdpArm`) says HELLO; the arm resets to ``q0``
    at rest and holds still (brakes on) until the first torque, then each
    period k: it sends the measured state of t_k, waits up to
    ``reply_window`` of the period for the torque that answers it, and
    integrates the sample under that torque (saturated at
    ``torque_limits``), held over [t_k, t_k+1) as in
    :func:`vfc_pin.simulate`; an answer that comes later is held from the
    next sample and counted (``held``). A client silent for 0.25 s gets zero
    torque; after 2 s its session ends and the arm waits for the next HELLO.

    Use it as a context manager (the process stops at the end); the arm
    also exits when the process that started it does.

    Args:
        plant: the simulated arm (:class:`~vfc_pin.Robot`).
        sample_time: T_s [s] of the arm.
        friction: False, True (= "coulomb", stick and slip) or "smooth", as in ``simulate``.
        torque_limits: None/False, True (the URDF's) or (nv,) actuator limits [N m].
        q0: the configuration each session starts from (nq,) [rad]; default the neutral one.
        host: the address to bind, loopback unless ``allow_remote``.
        port: the UDP port; 0 picks a free one (see :attr:`address`).
        allow_remote: allow a host that is not loopback.
        engine: "reference" (the simulator's plant) or "mujoco".
        encoder_counts: counts per revolution (scalar or (nv,)), as in ``simulate``; None: exact angles.
        velocity: "true" or "backward_difference" of the measured angles, as in ``simulate``.
        reply_window: the share of the period the arm waits for each answer
            (from when it sent the state), in (0, 1).
        realtime: a real-time FIFO priority (1-99) for the arm's process, or
            None (normal priority); refused without the permission
            (``realtime`` says whether it got it).
        start_timeout: how long to wait for the process to listen [s].

    Attributes:
        address: ``(host, port)`` the arm listens on.
        pid: the process id of the arm.
        plant_step_s: the plant's median sample [s], timed before the start.
        realtime: whether the arm's process runs at a real-time priority.

    Raises:
        InputError: a bad argument; a non-loopback host without
            ``allow_remote``; a port in use; a rate this machine cannot hold
            (the plant's median sample, timed here, over a quarter of T_s).
        EngineError: the arm's process did not start.
    """

    def __init__(
        self,
        plant: Robot,
        sample_time: float,
        *,
        friction: bool | str = False,
        torque_limits: Any = None,
        q0: Any = None,
        host: str = "127.0.0.1",
        port: int = 0,
        allow_remote: bool = False,
        engine: str = "reference",
        encoder_counts: Any = None,
        velocity: str = "true",
        reply_window: float = 0.7,
        realtime: int | None = None,
        start_timeout: float = 60.0,
    ) -> None:
        self.cfg, self.plant_step_s = arm_config(
            plant, sample_time, friction=friction, torque_limits=torque_limits, q0=q0, host=host, port=port,
            allow_remote=allow_remote, engine=engine, encoder_counts=encoder_counts, velocity=velocity,
            reply_window=reply_window, parent_pid=os.getpid(),
        )  # fmt: skip
        if realtime is not None:
            self.cfg.realtime = integer(realtime, "realtime", 1, " (a FIFO priority, 1-99)")
        Ts = self.cfg.sample_time
        self.sample_time = Ts
        self._proc = _start(self.cfg, positive_scalar(start_timeout, "start_timeout", "s"))
        self.pid = self._proc.pid
        self.realtime = self.cfg.realtime is not None
        self._finalizer = weakref.finalize(self, _stop, self._proc)

    @property
    def address(self) -> tuple[str, int]:
        """``(host, port)`` the arm listens on."""
        return self.cfg.host, self.cfg.port

    @property
    def running(self) -> bool:
        """Whether the arm's process is alive."""
        return self._proc.poll() is None

    def close(self) -> None:
        """Stop the arm's process."""
        self._finalizer()

    def __enter__(self) -> VirtualArm:
        """The arm, already listening."""
        return self

    def __exit__(self, *exc: Any) -> None:
        """Stop the process."""
        self.close()

    def __repr__(self) -> str:
        """Robot, address, rate."""
        return (
            f"VirtualArm({self.cfg.robot.name!r}, {self.cfg.host}:{self.cfg.port}, "
            f"T_s={self.sample_time:g} s, "
            f"pid={self.pid})"
        )


def arm_config(
    plant: Any,
    sample_time: Any,
    *,
    friction: Any = False,
    torque_limits: Any = None,
    q0: Any = None,
    host: Any = "127.0.0.1",
    port: Any = 0,
    allow_remote: Any = False,
    engine: Any = "reference",
    encoder_counts: Any = None,
    velocity: Any = "true",
    reply_window: Any = 0.7,
    parent_pid: int | None = None,
) -> tuple[ArmConfig, float]:
    """The arm's settings checked (see :class:`VirtualArm`), and the plant's median sample [s] timed here."""
    if not isinstance(plant, Robot):
        raise InputError(f"plant must be a vfc_pin.Robot, got {type(plant).__name__}", "plant")
    Ts = positive_scalar(sample_time, "sample_time", "s")
    if friction_model(friction) == "invalid":
        raise InputError(
            f"friction must be False, True or one of {', '.join(map(repr, FRICTION_MODELS))}, "
            f"got {friction!r}",
            "friction",
        )
    limits = actuator_limits(plant, torque_limits)
    q = plant.neutral() if q0 is None else plant.check_q(q0, "q0").copy()
    plant.check_within_limits(q, "q0")
    host = check_host(host, bool(allow_remote))
    port = check_port(port)
    if engine not in ENGINES:
        raise InputError(f"engine must be one of {', '.join(map(repr, ENGINES))}, got {engine!r}", "engine")
    window = positive_scalar(reply_window, "reply_window")
    if not window < 1.0:
        raise InputError(
            f"reply_window must be in (0, 1) (a share of the period), got {window:g}", "reply_window"
        )
    Sensors(plant, encoder_counts, None, velocity, 0, Ts)  # checks encoder_counts and velocity
    step = _probe_plant(plant, Ts, friction, engine, q)
    if port:
        _check_free(host, port)
    cfg = ArmConfig(
        plant, Ts, friction, limits, q, host, port, engine,
        None if encoder_counts is None else np.asarray(encoder_counts, dtype=float).tolist(),
        velocity, window, parent_pid=parent_pid,
    )  # fmt: skip
    return cfg, step


def _probe_plant(robot: Robot, Ts: float, friction: Any, engine: str, q: Any) -> float:
    """The plant's median sample [s] on this machine; InputError if over ``PLANT_BUDGET`` of T_s."""
    advance = build_advance(robot, Ts, friction, engine)
    g = robot.gravity_torque(q)  # held at rest: a typical sample, not a fall
    v = np.zeros(robot.nv)
    times = []
    for _ in range(PROBE_SAMPLES):
        a = time.perf_counter()
        advance(q, v, g)
        times.append(time.perf_counter() - a)
    p50 = float(np.median(times))
    if p50 > PLANT_BUDGET * Ts:
        raise InputError(
            f"sample_time = {Ts:g} s ({1 / Ts:g} Hz) is a rate this machine cannot hold for this arm: "
            "one plant "
            f"sample takes {1e6 * p50:.3g} µs (median of {PROBE_SAMPLES}), more than {PLANT_BUDGET:g} of the "
            "period (the rest waits for the torque); use a longer sample_time",
            "sample_time",
        )
    return p50


def _check_free(host: str, port: int) -> None:
    """InputError if (host, port) cannot be bound (in use)."""
    try:
        bind(host, port).close()
    except OSError as exc:
        raise _port_error(host, port, exc) from None


def _port_error(host: str, port: int, exc: OSError | None, message: str = "") -> InputError:
    why = (
        "is in use" if exc is None or exc.errno == errno.EADDRINUSE else f"cannot be bound: {exc or message}"
    )
    return InputError(f"port {port} on {host} {why}; pick another or port=0 (any free port)", "port")


def _start(cfg: ArmConfig, timeout: float) -> subprocess.Popen[bytes]:
    """Start the arm's process (``_server.main``) with ``cfg``; wait until it listens (sets cfg.port)."""
    root = str(Path(__file__).resolve().parents[2])  # this vfc_pin, whatever sys.path the child gets
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([root, *filter(None, [os.environ.get("PYTHONPATH")])])}
    proc = subprocess.Popen(
        [sys.executable, "-c", "import sys; from vfc_pin.hardware._server import main; sys.exit(main())"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        env=env,
    )
    assert proc.stdin is not None and proc.stdout is not None
    proc.stdin.write(pickle.dumps(cfg))
    proc.stdin.close()
    end = time.monotonic() + timeout
    line = b""
    while not line.endswith(b"\n"):
        left = end - time.monotonic()
        if left <= 0 or proc.poll() is not None:
            break
        if select.select([proc.stdout], [], [], min(left, 0.5))[0]:
            chunk = os.read(proc.stdout.fileno(), 4096)
            if not chunk:
                break
            line += chunk
    try:
        msg = json.loads(line.decode()) if line.endswith(b"\n") else None
    except ValueError:
        msg = None
    if not isinstance(msg, dict) or not msg.get("ready"):
        _stop(proc)
        if isinstance(msg, dict) and "errno" in msg:
            exc = OSError(msg["errno"], msg.get("message", ""))
            raise _port_error(cfg.host, cfg.port, exc)
        raise EngineError(
            f"the virtual arm's process did not start within {timeout:g} s (exit code {proc.returncode}); "
            "its error, if any, is on stderr above"
        )
    cfg.port = int(msg["port"])
    cfg.realtime = cfg.realtime if msg.get("realtime") else None
    return proc


def _stop(proc: subprocess.Popen[bytes]) -> None:
    """Terminate the arm's process (kill it if it does not stop within 2 s)."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(2.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    for f in (proc.stdout, proc.stdin):
        if f is not None and not f.closed:
            f.close()
