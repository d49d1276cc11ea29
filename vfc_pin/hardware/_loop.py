"""The fixed-rate loop: the same controller object against a robot, at its rate, with safety and a log."""

from __future__ import annotations

import math
import os
import time
from typing import Any

import numpy as np

from .._checks import FloatArray, integer, positive_scalar
from ..control.base import Controller
from ..exceptions import HardwareError, InputError
from ..result import SimulationResult
from ..simulate import check_controller
from ..simulate.loop import Trace
from ..simulate.recorder import assemble
from ._interface import RobotInterface, check_interface
from ._safety import BoundSafety, Safety

#: the spin before each deadline, in ns (sleep until then, busy-wait the rest; the OS wakes late)
SPIN_NS = 100_000
#: controller steps timed on the first state before the run (the rate check)
PROBE_STEPS = 5
#: the share of the period that the controller's median step may take
STEP_BUDGET = 0.5

_now = time.perf_counter_ns


def realtime_priority(priority: int | None) -> Any:
    """Ask for the real-time FIFO scheduler at ``priority`` (1-99) for this thread; the old policy, or None.

    None when not asked (``priority`` None) or refused (no permission, not
    Linux): the loop then runs at the normal priority, as before. Pass the
    returned value to :func:`restore_priority` when done.
    """
    if priority is None or not hasattr(os, "sched_setscheduler"):
        return None
    try:
        old = (os.sched_getscheduler(0), os.sched_getparam(0))
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(int(priority)))
    except (OSError, ValueError):
        return None
    return old


def restore_priority(old: Any) -> None:
    """Undo :func:`realtime_priority` (nothing if it returned None)."""
    if old is not None:
        try:
            os.sched_setscheduler(0, old[0], old[1])
        except OSError:
            pass


def wait_until(deadline_ns: int) -> int:
    """Sleep until ``SPIN_NS`` before the absolute deadline [ns, perf_counter_ns], spin; the wake time."""
    rest = deadline_ns - _now() - SPIN_NS
    if rest > 0:
        time.sleep(rest * 1e-9)
    now = _now()
    while now < deadline_ns:
        now = _now()
    return now


def run(
    interface: RobotInterface,
    controller: Controller,
    duration: float,
    *,
    sample_time: float | None = None,
    safety: Safety | None = None,
    realtime: int | None = None,
) -> SimulationResult:
    """Run ``controller`` on the arm behind ``interface`` at a fixed rate, for ``duration`` seconds.

    The loop, on absolute deadlines t_0 + k T_s (no drift; it sleeps to
    0.2 ms before each and spins the rest):

    1. ``interface.open()``; read the first state, ``controller.reset(q, v)``
       on it, and time ``PROBE_STEPS`` (5) steps on it (then reset again): a
       median step longer than half the period is refused before any torque
       is written;
    2. each period: ``read()`` the newest state; the :class:`~vfc_pin.hardware.Safety` checks
       it (watchdog, speed, joint limits); ``tau = controller.step(q, v)``;
       ``Safety`` clamps τ (or stops on a non-finite one); ``write(tau)``;
    3. at the end, zero torque is written and the interface closed.

    A sample whose torque is written after the next deadline is a deadline
    miss; the loop then skips to the next deadline still ahead (it does not
    run late samples back to back), so the log's ``t`` (the robot's time
    stamps) shows the gap. Stops: a safety violation writes zero torque and
    raises :class:`~vfc_pin.exceptions.HardwareError` with the log so far as
    ``err.result``; an exception from the controller (the user's code)
    writes zero torque and propagates unchanged, and so does Ctrl-C.

    The log is a :class:`~vfc_pin.SimulationResult` like a simulated run's
    (``summary()``, ``save``/``load``, ``vfc_pin.viz.export_html``): q and v
    as measured (the robot's true state is not known: ``q`` and
    ``q_measured`` are the same), ``tau`` as sent (after ``Safety``),
    ``tau_command`` the controller's own command, y(q), ϑ(q), e_r and the
    distance to the field's curve computed from the measured q;
    ``internals`` adds ``loop_step_s`` (read-to-write time of each sample
    [s]) and ``loop_period_s`` (time since the previous wake-up [s]).
    ``info["timing"]`` holds ``step_p50_s``, ``step_p99_s``, ``period_p99_s``,
    ``deadline_misses``, ``stale_reads`` and ``samples`` (plus the
    interface's ``stats()``).

    Args:
        interface: the arm (:class:`~vfc_pin.hardware.RobotInterface`), e.g. a
            :class:`~vfc_pin.hardware.UdpArm` to a :class:`~vfc_pin.hardware.VirtualArm`.
        controller: any :class:`~vfc_pin.control.Controller` for the arm's nq, nv.
        duration: wall time [s] to run, rounded to whole periods.
        sample_time: T_s [s]; default the controller's.
        safety: the checks; default ``Safety()`` (the watchdog alone).
        realtime: a real-time FIFO priority (1-99) for the loop's thread while
            it runs, or None (the default: normal priority). Needs the
            permission (root or ``CAP_SYS_NICE``); refused, the loop runs at
            normal priority and ``info["timing"]["realtime"]`` says False.

    Returns:
        The log, with ``info["engine"] = "hardware"``.

    Raises:
        InputError: a bad argument, or a rate this machine cannot hold
            (measured: the controller's median step over half of T_s).
        HardwareError: a safety stop, the watchdog, or a link that fails.
    """
    check_interface(interface)
    robot = interface.robot
    Ts = check_controller(controller, robot, sample_time, "the interface")
    duration = positive_scalar(duration, "duration", "s")
    N = max(1, round(duration / Ts))
    if safety is None:
        safety = Safety()
    if not isinstance(safety, Safety):
        raise InputError(
            f"safety must be a vfc_pin.hardware.Safety or None, got {type(safety).__name__}", "safety"
        )
    guard = safety.bind(robot)
    log = _Log(N, robot.nq, robot.nv)
    if realtime is not None:
        realtime = integer(realtime, "realtime", 1, " (a FIFO priority, 1-99)")
    interface.open()
    rate = getattr(interface, "sample_time", None)  # optional: the period the robot itself runs at
    if rate and abs(rate - Ts) > 1e-9 * Ts:
        _close(interface)
        raise InputError(
            f"sample_time = {Ts:g} s, but the robot runs at {rate:g} s per sample: the controller would "
            "integrate with the wrong period; use the robot's",
            "sample_time",
        )
    wall0 = time.perf_counter()
    old_policy = realtime_priority(realtime)
    log.realtime = old_policy is not None
    try:
        _loop(interface, controller, guard, log, N, Ts)
    except _Stop as stop:
        _zero(interface, robot.nv)
        result = _result(interface, controller, guard, log, Ts, safety, wall0)
        raise HardwareError(
            f"the run stopped at t = {stop.time:.4f} s: {stop.message}; zero torque was written "
            f"(err.result holds the {log.n} samples logged)",
            stop.reason,
            stop.time,
            result,
        ) from stop.cause
    except BaseException:
        _zero(interface, robot.nv)  # the user's exception (or Ctrl-C) propagates unchanged
        raise
    else:
        _zero(interface, robot.nv)
    finally:
        restore_priority(old_policy)
        _close(interface)
    return _result(interface, controller, guard, log, Ts, safety, wall0)


class _Stop(Exception):
    """A safety stop inside the loop (turned into HardwareError once the log is built)."""

    def __init__(self, reason: str, message: str, time: float, cause: BaseException | None = None) -> None:
        super().__init__(message)
        self.reason, self.message, self.time, self.cause = reason, message, time, cause


class _Log:
    """Preallocated rows of what the loop recorded (measured q, v; τ command and sent; timing)."""

    def __init__(self, N: int, nq: int, nv: int) -> None:
        self.t = np.empty(N)
        self.Q, self.V = np.empty((N, nq)), np.empty((N, nv))
        self.TC, self.TA = np.empty((N, nv)), np.empty((N, nv))
        self.step, self.period = np.empty(N), np.empty(N)
        self.internals: dict[str, FloatArray] = {}
        self.n = 0
        self.misses = self.skipped = self.stale = 0
        self.probe_s = math.nan
        self.realtime = False

    def internal(self, k: int, values: dict[str, Any]) -> None:
        """Record the controller's internals of sample k (buffers made on the first)."""
        if k == 0:
            N = self.t.shape[0]  # NaN until written: a stop may end a sample before its internals
            self.internals = {name: np.full((N,) + np.shape(v), np.nan) for name, v in values.items()}
        for name, buf in self.internals.items():
            if name in values:
                buf[k] = values[name]


def _loop(interface: Any, controller: Controller, guard: BoundSafety, log: _Log, N: int, Ts: float) -> None:
    """The samples: read, check, step, clamp, write, record; raises _Stop on a safety violation."""
    nv = controller.nv
    read, write, step = interface.read, interface.write, controller.step
    t_r, q, v = _state(read(), interface)
    t_first = t_r
    why = guard.check_state(t_r, q, v)
    if why is not None:
        raise _Stop(why[0], why[1], 0.0)
    controller.reset(q, v)
    log.probe_s = _probe(controller, q, v, Ts)
    controller.reset(q, v)
    Ts_ns = round(Ts * 1e9)
    t0 = prev = _now()
    j = 0  # index of the current deadline on the grid t0 + j T_s
    for k in range(N):
        if k:
            wake = wait_until(t0 + j * Ts_ns)
            t_r, q, v = _state(read(), interface)
            if t_r == guard.last_t:
                log.stale += 1
            why = guard.check_state(t_r, q, v)
            if why is not None:
                _record(log, k, t_r - t_first, q, v, np.zeros(nv), np.zeros(nv), 0, wake - prev)
                raise _Stop(why[0], why[1], t_r - t_first)
        else:
            wake = _now()
        got = _now()
        old_command = controller.tau_command
        tau_r = np.asarray(step(q, v), dtype=float)
        if tau_r.shape != (nv,):
            raise InputError(
                f"the controller returned a torque of shape {tau_r.shape}, expected ({nv},)", "controller"
            )
        tau_c = controller.tau_command if controller.tau_command is not old_command else tau_r
        tau, bad = guard.torque(tau_r)
        if bad is not None:
            _record(log, k, t_r - t_first, q, v, tau_c, np.zeros(nv), _now() - got, wake - prev)
            log.internal(k, controller.internals())
            raise _Stop(bad[0], bad[1], t_r - t_first)
        write(tau)
        done = _now()
        _record(log, k, t_r - t_first, q, v, tau_c, tau, done - got, wake - prev)
        log.internal(k, controller.internals())
        prev = wake
        j += 1
        if not k:  # the grid starts when the first torque is out: a robot that waits for it starts then too
            t0 = done
        elif done > t0 + j * Ts_ns:  # written after the next deadline: a miss; skip to the next one ahead
            log.misses += 1
            ahead = (done - t0) // Ts_ns + 1
            log.skipped += int(ahead - j)
            j = int(ahead)


def _state(s: Any, interface: Any) -> tuple[float, FloatArray, FloatArray]:
    """The (t, q, v) that ``read()`` returned, as floats of the interface's sizes."""
    try:
        t, q, v = s
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        t = float(t)
    except (TypeError, ValueError) as exc:
        raise HardwareError(
            f"interface.read() must return (t, q, v), got {type(s).__name__}: {exc}", "state"
        ) from None
    if q.shape != (interface.nq,) or v.shape != (interface.nv,):
        raise HardwareError(
            f"interface.read() returned q of shape {q.shape} and v of shape {v.shape}, expected "
            f"({interface.nq},) and ({interface.nv},)",
            "state",
        )
    return t, q, v


def _record(
    log: _Log,
    k: int,
    t: float,
    q: FloatArray,
    v: FloatArray,
    tc: FloatArray,
    ta: FloatArray,
    step: int,
    period: int,
) -> None:
    log.t[k], log.Q[k], log.V[k], log.TC[k], log.TA[k] = t, q, v, tc, ta
    log.step[k], log.period[k] = step * 1e-9, period * 1e-9 if k else math.nan
    log.n = k + 1


def _probe(controller: Controller, q: FloatArray, v: FloatArray, Ts: float) -> float:
    """The controller's median step time [s] on the first state; InputError if over ``STEP_BUDGET`` T_s."""
    times = []
    for _ in range(PROBE_STEPS):
        a = _now()
        controller.step(q, v)
        times.append(_now() - a)
    p50 = float(np.median(times)) * 1e-9
    if p50 > STEP_BUDGET * Ts:
        raise InputError(
            f"sample_time = {Ts:g} s ({1 / Ts:g} Hz) is a rate this machine cannot hold: the controller's "
            f"step takes {1e3 * p50:.3g} ms (median of {PROBE_STEPS} on the first state), more than "
            f"{STEP_BUDGET:g} of the period; use a longer sample_time or a cheaper controller",
            "sample_time",
        )
    return p50


def _zero(interface: Any, nv: int) -> None:
    """Write zero torque; a link that is already gone is not an error here (the stop is the goal)."""
    try:
        interface.write(np.zeros(nv))
    except Exception:  # noqa: BLE001, S110 - the arm may be unreachable: nothing more to do
        pass


def _close(interface: Any) -> None:
    try:
        interface.close()
    except Exception:  # noqa: BLE001, S110 - closing a dead link
        pass


def _result(
    interface: Any,
    controller: Controller,
    guard: BoundSafety,
    log: _Log,
    Ts: float,
    safety: Safety,
    wall0: float,
) -> SimulationResult:
    """The log as a SimulationResult (via the simulator's recorder), with the timing in ``info``."""
    n = log.n
    Q, V = log.Q[:n], log.V[:n]
    tr = Trace(Q, V, Q, V, log.TC[:n], log.TA[:n], n=n)
    tr.internals = {name: buf[:n] for name, buf in log.internals.items()}
    tr.internals["loop_step_s"] = log.step[:n]
    tr.internals["loop_period_s"] = log.period[:n]
    res = assemble(interface.robot, controller, Ts, tr, guard.torque_limits)
    res.t = log.t[:n].copy()
    step, period = log.step[:n], log.period[1:n]
    timing: dict[str, Any] = {
        "samples": n,
        "sample_time_s": Ts,
        "step_p50_s": float(np.median(step)) if n else math.nan,
        "step_p99_s": float(np.percentile(step, 99)) if n else math.nan,
        "step_max_s": float(np.max(step)) if n else math.nan,
        "period_p50_s": float(np.median(period)) if period.size else math.nan,
        "period_p99_s": float(np.percentile(period, 99)) if period.size else math.nan,
        "deadline_misses": log.misses,
        "skipped_periods": log.skipped,
        "stale_reads": log.stale,
        "probe_step_s": log.probe_s,
        "clamped_samples": guard.clamped,
        "realtime": log.realtime,
    }
    stats = getattr(interface, "stats", None)
    if callable(stats):
        try:
            timing.update({f"interface_{k}": val for k, val in dict(stats()).items()})
        except Exception:  # noqa: BLE001 - optional numbers from a link that may be gone
            pass
    res.info.update(
        engine="hardware",
        controller=repr(controller),
        interface=repr(interface),
        safety=repr(safety),
        timing=timing,
        wall_time=time.perf_counter() - wall0,
    )
    return res
