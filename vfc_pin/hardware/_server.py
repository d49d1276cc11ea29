"""The virtual arm's own loop: the project's plant at wall-clock rate, state and torque over UDP.

Run in a process of its own by :class:`~vfc_pin.hardware.VirtualArm`
(:func:`main`, its settings pickled on stdin, one
JSON line on stdout when it listens) or in the foreground by ``vfc-pin
virtual-arm``. The plant is the simulator's (:class:`~vfc_pin.simulate.plant.Plant`,
or MuJoCo's with ``engine="mujoco"``), measured by its
:class:`~vfc_pin.simulate.sensors.Sensors`; nothing here integrates dynamics itself.
"""

from __future__ import annotations

import json
import os
import pickle
import select
import socket
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checks import FloatArray
from .._identity import kinematic_hash
from ..robot import COULOMB_WIDTH, Robot
from ..simulate.loop import saturation
from ..simulate.plant import Plant
from ..simulate.sensors import Sensors
from ._loop import realtime_priority, wait_until
from ._udp import (
    BYE,
    BYE_HEAD,
    HELLO,
    INFO,
    TORQUE,
    VERSION,
    pack_json,
    pack_state,
    unpack_json,
    unpack_torque,
)

Advance = Callable[[FloatArray, FloatArray, FloatArray], tuple[FloatArray, FloatArray, int]]

_now = time.perf_counter_ns


@dataclass
class ArmConfig:
    """What the arm's process needs (checked by :class:`~vfc_pin.hardware.VirtualArm` before it starts)."""

    robot: Robot
    sample_time: float
    friction: Any
    torque_limits: FloatArray | None
    q0: FloatArray
    host: str
    port: int
    engine: str = "reference"
    encoder_counts: Any = None
    velocity: str = "true"
    reply_window: float = 0.7
    #: a client silent this long [s] gets zero torque (the arm's own watchdog)
    torque_timeout: float = 0.25
    #: a client silent this long [s] ends its session (the arm resets and waits for a HELLO)
    idle_timeout: float = 2.0
    #: a client that sends no first torque this long [s] after its HELLO ends its session; the arm holds
    #: still meanwhile (brakes on), and a controller compiling its laws on a cold cache takes seconds
    hold_timeout: float = 120.0
    parent_pid: int | None = None
    #: a real-time FIFO priority for the arm's process, or None
    realtime: int | None = None


def build_advance(robot: Robot, Ts: float, friction: Any, engine: str) -> Advance:
    """The plant's one-sample step (q, v, τ) -> (q, v, steps): the simulator's RK4 plant or MuJoCo's."""
    if engine == "mujoco":
        from ..simulate.mujoco import MujocoPlant

        return MujocoPlant(robot, Ts, friction=bool(friction)).advance
    plant = Plant(robot, friction, COULOMB_WIDTH)
    plant.plan(Ts, None)
    return plant.advancer()


class _Arm:
    """One arm: its plant, sensors and socket; sessions one client at a time."""

    def __init__(self, cfg: ArmConfig, sock: socket.socket) -> None:
        self.cfg, self.sock = cfg, sock
        self.robot = cfg.robot
        self.Ts = cfg.sample_time
        self.Ts_ns = round(cfg.sample_time * 1e9)
        self.window_ns = round(cfg.reply_window * self.Ts_ns)
        self.advance = build_advance(cfg.robot, cfg.sample_time, cfg.friction, cfg.engine)
        self.sat = saturation(cfg.torque_limits)
        self._warm_up()
        self.session = 0
        self.hash = kinematic_hash(cfg.robot.model)
        self.pending: tuple[bytes, Any] | None = None  # a HELLO that arrived during a session
        self.info = b""  # the INFO of the current session

    def _warm_up(self) -> None:
        """Run every path of the plant once (numba compiles each on its first call) before anyone waits on it.

        Held at rest, pushed to break away and slide, then let go to stop again; saturated and measured.
        """
        robot, q0 = self.robot, self.cfg.q0
        g, z = robot.gravity_torque(q0), np.zeros(robot.nv)
        push = g + 0.3 * np.where(np.isfinite(robot.torque_limits), robot.torque_limits, 10.0)
        q, v = q0.copy(), z.copy()
        sensors = Sensors(robot, self.cfg.encoder_counts, None, self.cfg.velocity, 0, self.Ts)
        sensors.start(sensors.measure_q(q), v)
        for tau in [g, g, push, push, push, -push, z, z, g, g]:
            q, v, _ = self.advance(q, v, self.sat(tau))  # the saturation compiles too
            sensors.measure(q, v)
            if not (np.isfinite(q).all() and np.isfinite(v).all()):
                q, v = q0.copy(), z.copy()

    def alive(self) -> bool:
        """False once the process that started the arm is gone (the arm then exits)."""
        return self.cfg.parent_pid is None or os.getppid() == self.cfg.parent_pid

    def serve(self) -> None:
        """Wait for HELLOs and run their sessions, until the parent process is gone."""
        while self.alive():
            if self.pending is not None:
                data, addr = self.pending
                self.pending = None
            else:
                if not select.select([self.sock], [], [], 0.2)[0]:
                    continue
                try:
                    data, addr = self.sock.recvfrom(65536)
                except OSError:
                    continue
            hello = unpack_json(data, HELLO)
            if hello is None:
                continue
            self.session += 1
            info = {
                "version": VERSION,
                "session": self.session,
                "nq": self.robot.nq,
                "nv": self.robot.nv,
                "sample_time": self.Ts,
                "robot": self.robot.name,
                "hash": self.hash,
                "joint_names": list(self.robot.joint_names),
            }
            self.info = pack_json(INFO, info)
            self.sock.sendto(self.info, addr)
            if hello.get("nq") == self.robot.nq and hello.get("nv") == self.robot.nv:
                self.run_session(addr)

    def _receive(self, addr: Any, until_ns: int, seq: int) -> tuple[str, FloatArray | None, int]:
        """Take datagrams until ``until_ns`` or the torque answering ``seq``: (event, newest τ, its seq).

        event: "answer" (the torque for ``seq`` came), "timeout", "bye" or "hello".
        """
        tau, tau_seq = None, -1
        sock, nv, session = self.sock, self.robot.nv, self.session
        while True:
            left = until_ns - _now()
            if left <= 0:
                return "timeout", tau, tau_seq
            if not select.select([sock], [], [], left * 1e-9)[0]:
                return "timeout", tau, tau_seq
            try:
                data, src = sock.recvfrom(65536)
            except OSError:
                continue
            head = data[:4]
            if head == TORQUE and src == addr:
                got = unpack_torque(data, nv)
                if got is not None and got[0] == session and got[1] >= tau_seq:
                    tau, tau_seq = got[2], got[1]
                    if got[1] >= seq:
                        return "answer", tau, tau_seq
            elif head == BYE and src == addr and len(data) == BYE_HEAD.size:
                if BYE_HEAD.unpack(data)[1] == session:
                    return "bye", tau, tau_seq
            elif head == HELLO:
                self.pending = (data, src)
                return "hello", tau, tau_seq

    def run_session(self, addr: Any) -> None:
        """Reset to q0, hold still until the first torque, then step the plant each period (wall clock)."""
        cfg, robot, Ts, Ts_ns = self.cfg, self.robot, self.Ts, self.Ts_ns
        sensors = Sensors(robot, cfg.encoder_counts, None, cfg.velocity, 0, Ts)
        q, v = cfg.q0.copy(), np.zeros(robot.nv)
        q_meas = sensors.measure_q(q)
        sensors.start(q_meas, v)
        v_meas = sensors.measure_v(q_meas, v)
        send, session = self.sock.sendto, self.session
        # brakes on: state 0 each period until the first torque answers it
        deadline = _now()
        last_heard = deadline
        tau = None
        while tau is None:
            send(pack_state(session, 0, 0.0, 0, q_meas, v_meas), addr)
            deadline += Ts_ns
            event, tau, _ = self._receive(addr, deadline, 0)
            if event == "hello" and self.pending is not None and self.pending[1] == addr:
                self.pending = None  # the client asked again before our INFO reached it: the same session
                send(self.info, addr)
                continue
            if event in ("bye", "hello") or not self.alive():
                return
            if tau is None and _now() - last_heard > cfg.hold_timeout * 1e9:
                return
        t0 = last_heard = _now()
        held = 0
        k = 0
        while True:
            u = self.sat(tau)
            q, v, _ = self.advance(q, v, u)
            if not (np.isfinite(q).all() and np.isfinite(v).all()):
                print(
                    f"virtual arm: the plant blew up at t = {(k + 1) * Ts:.4f} s; session ended",
                    file=sys.stderr,
                )
                return  # a broken arm stops talking: the client's watchdog notices
            sensors.q_prev = q_meas
            q_meas, v_meas = sensors.measure(q, v)
            k += 1
            start = t0 + k * Ts_ns
            wait_until(start)
            send(pack_state(session, k, k * Ts, held, q_meas, v_meas), addr)
            # the window counts from the send (an arm woken a little late still gives the client all of it)
            # but ends at the next sample: an arm that fell behind catches up instead of waiting
            event, new, new_seq = self._receive(addr, min(_now() + self.window_ns, start + Ts_ns), k)
            if event in ("bye", "hello"):
                return
            now = _now()
            if new is not None:
                tau, last_heard = new, now
            if event != "answer":
                held += 1
            if now - last_heard > cfg.torque_timeout * 1e9:
                tau = np.zeros(robot.nv)  # the client went silent: no torque (the arm's own watchdog)
                if now - last_heard > cfg.idle_timeout * 1e9 or not self.alive():
                    return


def bind(host: str, port: int) -> socket.socket:
    """A UDP socket bound to (host, port) (OSError if the port is taken)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.bind((host, port))
    except OSError:
        sock.close()
        raise
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
    return sock


def serve(cfg: ArmConfig, ready: Callable[[dict[str, Any]], None]) -> None:
    """Bind, call ``ready({"port": ..., "pid": ...})``, and serve sessions until the parent is gone."""
    sock = bind(cfg.host, cfg.port)
    try:
        arm = _Arm(cfg, sock)
        got_rt = realtime_priority(cfg.realtime) is not None
        ready({"port": sock.getsockname()[1], "pid": os.getpid(), "realtime": got_rt})
        arm.serve()
    finally:
        sock.close()


def main() -> int:
    """The arm's process: settings from stdin (pickled), one JSON line on stdout, then serve."""
    cfg = pickle.loads(sys.stdin.buffer.read())  # noqa: S301 - written by our own parent process

    def ready(msg: dict[str, Any]) -> None:
        sys.stdout.write(json.dumps({"ready": True, **msg}) + "\n")
        sys.stdout.flush()

    try:
        serve(cfg, ready)
    except OSError as exc:
        sys.stdout.write(json.dumps({"ready": False, "errno": exc.errno, "message": str(exc)}) + "\n")
        sys.stdout.flush()
        return 1
    except KeyboardInterrupt:
        return 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
