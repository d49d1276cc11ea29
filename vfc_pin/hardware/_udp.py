"""The UDP link to a (virtual) arm: the wire format, the address checks, and :class:`UdpArm`.

Wire format (little-endian; one datagram per message, float64 arrays):

==========  ==========================  ===========================================
message     layout                      meaning
==========  ==========================  ===========================================
HELLO       ``b"VFCH"`` + JSON           client → arm: start a session (resets the arm)
INFO        ``b"VFCI"`` + JSON           arm → client: nq, nv, sample_time, robot, hash, session
STATE       ``<4sIQdI`` + q + v          arm → client: session, seq k, t_k [s], held count
TORQUE      ``<4sIQ`` + τ                client → arm: session, the seq it answers, τ [N m]
BYE         ``<4sI``                     client → arm: end the session
==========  ==========================  ===========================================

The arm sends STATE k at its sample t_k and applies the TORQUE that answers
k if it comes in time (see :class:`~vfc_pin.hardware.VirtualArm`); ``held``
counts the samples where it had to hold an older torque instead.
"""

from __future__ import annotations

import ipaddress
import json
import math
import select
import socket
import struct
import time
from typing import Any

import numpy as np

from .._checks import FloatArray, positive_scalar
from .._identity import kinematic_hash
from ..exceptions import HardwareError, InputError
from ..robot import Robot

HELLO, INFO, STATE, TORQUE, BYE = b"VFCH", b"VFCI", b"VFCS", b"VFCT", b"VFCB"
VERSION = 1
STATE_HEAD = struct.Struct("<4sIQdI")
TORQUE_HEAD = struct.Struct("<4sIQ")
BYE_HEAD = struct.Struct("<4sI")
#: how much the clock-offset estimate of :class:`UdpArm` relaxes per read [ns] (a drift of 1e-4 at 1 kHz)
_LEAK_NS = 100


def pack_state(session: int, seq: int, t: float, held: int, q: FloatArray, v: FloatArray) -> bytes:
    """A STATE datagram."""
    return STATE_HEAD.pack(STATE, session, seq, t, held) + q.tobytes() + v.tobytes()


def unpack_state(data: bytes, nq: int, nv: int) -> tuple[int, int, float, int, FloatArray, FloatArray] | None:
    """(session, seq, t, held, q, v) of a STATE datagram of this size, or None."""
    if len(data) != STATE_HEAD.size + 8 * (nq + nv) or data[:4] != STATE:
        return None
    _, session, seq, t, held = STATE_HEAD.unpack_from(data)
    x = np.frombuffer(data, dtype="<f8", offset=STATE_HEAD.size)
    return session, seq, t, held, x[:nq].copy(), x[nq:].copy()


def pack_torque(session: int, seq: int, tau: FloatArray) -> bytes:
    """A TORQUE datagram."""
    return TORQUE_HEAD.pack(TORQUE, session, seq) + np.ascontiguousarray(tau, dtype="<f8").tobytes()


def unpack_torque(data: bytes, nv: int) -> tuple[int, int, FloatArray] | None:
    """(session, seq, τ) of a TORQUE datagram of this size, or None."""
    if len(data) != TORQUE_HEAD.size + 8 * nv or data[:4] != TORQUE:
        return None
    _, session, seq = TORQUE_HEAD.unpack_from(data)
    return session, seq, np.frombuffer(data, dtype="<f8", offset=TORQUE_HEAD.size).copy()


def pack_json(magic: bytes, payload: dict[str, Any]) -> bytes:
    """A HELLO or INFO datagram."""
    return magic + json.dumps(payload).encode()


def unpack_json(data: bytes, magic: bytes) -> dict[str, Any] | None:
    """The JSON payload of a HELLO or INFO datagram, or None."""
    if data[:4] != magic:
        return None
    try:
        out = json.loads(data[4:].decode())
    except (UnicodeDecodeError, ValueError):
        return None
    return out if isinstance(out, dict) else None


def check_host(host: Any, allow_remote: bool, name: str = "host") -> str:
    """The host as an IP address; InputError if not loopback and not ``allow_remote``."""
    if not isinstance(host, str) or not host:
        raise InputError(f"{name} must be an IP address or host name (text), got {host!r}", name)
    try:
        ip = ipaddress.ip_address("127.0.0.1" if host == "localhost" else host)
    except ValueError:
        try:
            ip = ipaddress.ip_address(socket.gethostbyname(host))
        except OSError as exc:
            raise InputError(
                f"{name} = {host!r} is not an IP address and does not resolve: {exc}", name
            ) from None
    if ip.version != 4:
        raise InputError(f"{name} = {host!r}: only IPv4 is supported (e.g. 127.0.0.1)", name)
    if not ip.is_loopback and not allow_remote:
        raise InputError(
            f"{name} = {host!r} is not a loopback address: torque over a network reaches a real machine; "
            "pass allow_remote=True if that is what you mean (the virtual arm binds 127.0.0.1 by default)",
            name,
        )
    return str(ip)


def check_port(port: Any, name: str = "port", allow_zero: bool = True) -> int:
    """A UDP port number (0: any free port, if allowed)."""
    lo = 0 if allow_zero else 1
    if isinstance(port, bool) or not isinstance(port, (int, np.integer)) or not lo <= int(port) <= 65535:
        raise InputError(f"{name} must be an integer in [{lo}, 65535], got {port!r}", name)
    return int(port)


def parse_address(address: Any, allow_remote: bool = False) -> tuple[str, int]:
    """``(host, port)`` from a tuple or ``"host:port"``, checked (loopback unless ``allow_remote``)."""
    if isinstance(address, str):
        host, sep, port_text = address.rpartition(":")
        if not sep or not port_text.isdigit():
            raise InputError(f"address must be (host, port) or 'host:port', got {address!r}", "address")
        address = (host, int(port_text))
    if not (isinstance(address, (tuple, list)) and len(address) == 2):
        raise InputError(f"address must be (host, port) or 'host:port', got {address!r}", "address")
    host = check_host(address[0], allow_remote, "address")
    return host, check_port(address[1], "address", allow_zero=False)


class UdpArm:
    """The :class:`~vfc_pin.hardware.RobotInterface` of an arm served over UDP (a ``VirtualArm``).

    ``open()`` sends HELLO and waits for the arm's INFO (its nq, nv, sample
    time and kinematic hash must match ``robot``), which starts a session:
    the arm resets to its q0 and holds still until the first torque.
    ``read()`` returns the newest STATE, waiting up to one of the arm's
    periods for one newer than the last returned; ``write(tau)`` answers the
    last state read. A dead arm (its process killed) shows as states that
    stop coming: the loop's watchdog stops the run.

    Args:
        address: ``(host, port)`` or ``"host:port"`` of the arm (``VirtualArm.address``).
        robot: the arm's model (:class:`~vfc_pin.Robot`), as the controller's.
        allow_remote: allow an address that is not loopback.
        connect_timeout: how long ``open()`` waits for the arm [s].

    Raises:
        InputError: a bad or non-loopback address, a robot that is not the arm's.
        HardwareError: (in ``open``) no arm answers at the address.
    """

    def __init__(
        self, address: Any, robot: Robot, *, allow_remote: bool = False, connect_timeout: float = 5.0
    ) -> None:
        if not isinstance(robot, Robot):
            raise InputError(f"robot must be a vfc_pin.Robot, got {type(robot).__name__}", "robot")
        self.address = parse_address(address, allow_remote)
        self.robot = robot
        self.nq, self.nv = robot.nq, robot.nv
        self.joint_names = list(robot.joint_names)
        self.connect_timeout = positive_scalar(connect_timeout, "connect_timeout", "s")
        self.sock: socket.socket | None = None
        self.session = 0
        self.arm_sample_time = 0.0
        self._last: tuple[int, float, FloatArray, FloatArray] | None = None  # seq, t, q, v
        self._newest: tuple[int, float, FloatArray, FloatArray] | None = None
        self._seq_read = -1
        self.held = 0
        self.refused = 0
        self._offset = math.inf  # perf_counter_ns − the arm's time stamp [ns], at least (see _drain)

    def open(self) -> None:
        """Connect: HELLO, the arm's INFO checked against the robot, a new session."""
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind(("127.0.0.1" if ipaddress.ip_address(self.address[0]).is_loopback else "0.0.0.0", 0))
        sock.connect(self.address)  # only the arm's datagrams; a closed port shows as ECONNREFUSED
        sock.setblocking(False)
        self.sock = sock
        hello = pack_json(HELLO, {"version": VERSION, "nq": self.nq, "nv": self.nv})
        end = time.monotonic() + self.connect_timeout
        info = None
        while info is None and time.monotonic() < end:
            try:
                sock.send(hello)
            except OSError:
                pass
            info = self._wait_info(min(0.2, max(0.0, end - time.monotonic())))
        if info is None:
            self.close()
            raise HardwareError(
                f"no arm answered at {self.address[0]}:{self.address[1]} within {self.connect_timeout:g} s "
                "(is `vfc-pin virtual-arm` running there, or a VirtualArm open?)",
                "link",
            )
        expected = {"nq": self.nq, "nv": self.nv, "hash": kinematic_hash(self.robot.model)}
        got = {k: info.get(k) for k in expected}
        if got != expected:
            self.close()
            raise InputError(
                f"robot {self.robot.name!r} is not the arm at {self.address[0]}:{self.address[1]}: it serves "
                f"{info.get('robot')!r} with {got}, the robot given has {expected}",
                "robot",
            )
        self.session = int(info["session"])
        self.arm_sample_time = float(info["sample_time"])
        self._last = self._newest = None
        self._seq_read = -1
        self._offset = math.inf

    @property
    def sample_time(self) -> float:
        """The arm's period T_s [s] (0 before ``open``): the loop refuses another."""
        return self.arm_sample_time

    def _wait_info(self, timeout: float) -> dict[str, Any] | None:
        assert self.sock is not None
        end = time.monotonic() + timeout
        while True:
            left = end - time.monotonic()
            if left <= 0 or not select.select([self.sock], [], [], left)[0]:
                return None
            try:
                data = self.sock.recv(65536)
            except OSError:  # nothing listens there (yet)
                time.sleep(min(0.05, max(0.0, end - time.monotonic())))
                continue
            info = unpack_json(data, INFO)
            if info is not None:
                return info

    def _drain(self) -> None:
        """Take every datagram waiting; keep the newest STATE of this session.

        Each state of the running session (seq >= 1) also bounds the arm's
        clock: it was sent before now, so now − t_k >= the offset between the
        arm's time stamps and this clock; the smallest such value (from
        states that arrived while we waited) is the offset.
        """
        assert self.sock is not None
        now = time.perf_counter_ns()
        while True:
            try:
                data = self.sock.recv(65536)
            except BlockingIOError:
                return
            except OSError:  # ECONNREFUSED: the arm's port is closed (its process is gone)
                self.refused += 1
                return
            s = unpack_state(data, self.nq, self.nv)
            if s is None or s[0] != self.session:
                continue
            if s[1] >= 1:
                self._offset = min(self._offset, now - round(s[2] * 1e9))
            if (
                self._newest is None
                or s[1] > self._newest[0]
                or (s[1] == self._newest[0] and s[2] > self._newest[1])
            ):
                self._newest = (s[1], s[2], s[4], s[5])
                self.held = s[3]

    def read(self) -> tuple[float, FloatArray, FloatArray]:
        """The newest state (t [s], q [rad], v [rad/s]); the last one again if none newer came in a period."""
        if self.sock is None:
            raise HardwareError("UdpArm.read() before open()", "link")
        self._offset += _LEAK_NS  # lets the estimate follow a clock that drifts
        self._drain()
        if not self._fresh():
            # nothing unread: wait up to a period; an older state unread: up to half a period for the next
            unread = self._newest is not None and self._newest is not self._last
            wait = (
                self.arm_sample_time * (0.5 if unread else 1.0)
                if self._last is not None
                else self.connect_timeout
            )
            end = time.perf_counter() + wait
            while not self._fresh():
                left = end - time.perf_counter()
                if left <= 0:
                    break
                if select.select([self.sock], [], [], left)[0]:
                    self._drain()
        if self._newest is None:
            raise HardwareError(
                f"the arm at {self.address[0]}:{self.address[1]} sent no state within "
                f"{self.connect_timeout:g} s",
                "link",
            )
        self._last = self._newest
        seq, t, q, v = self._last
        self._seq_read = seq
        return t, q, v

    def _fresh(self) -> bool:
        """Whether the newest state is unread and the arm's latest: not older than half a period on its clock.

        Without the second test a loop that once read a state late would go
        on reading each state a period late (the previous one is always
        there, unread, when it wakes).
        """
        new = self._newest
        if new is None or new is self._last:
            return False
        expected = time.perf_counter_ns() - self._offset  # the arm's time now [ns]
        return new[1] * 1e9 >= expected - 0.5 * self.arm_sample_time * 1e9

    def write(self, tau: FloatArray) -> None:
        """Send τ [N m] as the answer to the last state read."""
        if self.sock is None:
            raise HardwareError("UdpArm.write() before open()", "link")
        if self._seq_read == 0 and self._offset == math.inf:
            # the arm starts its clock (t = 0) when this first torque comes: the offset's first bound
            self._offset = time.perf_counter_ns()
        try:
            self.sock.send(pack_torque(self.session, max(self._seq_read, 0), tau))
        except OSError:  # ECONNREFUSED after the arm died: the watchdog will notice the silence
            self.refused += 1

    def close(self) -> None:
        """End the session (BYE) and close the socket."""
        if self.sock is None:
            return
        try:
            self.sock.send(BYE_HEAD.pack(BYE, self.session))
        except OSError:
            pass
        self.sock.close()
        self.sock = None

    def stats(self) -> dict[str, int]:
        """``held``: samples where the arm held an older torque (the answer came late); ``refused`` sends."""
        return {"held": int(self.held), "refused": int(self.refused)}

    def __repr__(self) -> str:
        """Address and robot."""
        return f"UdpArm({self.address[0]}:{self.address[1]}, {self.robot.name!r})"
