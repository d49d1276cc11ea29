"""The hardware loop against the virtual arm: the paper's arm at 400 Hz and a Panda at 1 kHz (issue #30).

For each case the robust VFC runs over UDP against :class:`vfc_pin.hardware.VirtualArm` (the simulator's
plant in a process of its own, at wall-clock rate) for ``--duration`` seconds, once at normal priority and
once with a real-time FIFO priority for both processes (``realtime=``; refused without the permission, then
said so). Reported: deadline misses (share of samples), the loop's p50/p99 step (read to write), the period's
p99, the torques the arm had to hold (late answers), and the contour error (distance to the curve after the
transient, rms and max) beside ``simulate`` of the same setup in the same run. The budget figure is the
controller's p50 step over the period, beside the fast engine's (``simulate``'s) cost per sample: how much of
the period is left. Last, the virtual arm's process is killed mid-run: the time until ``HardwareError``.

    python benchmarks/bench_hardware.py                # 10 s per run (the target), about 2 min
    python benchmarks/bench_hardware.py --duration 3   # quicker
"""

from __future__ import annotations

import argparse
import os
import signal
import threading
import time

import numpy as np

import vfc_pin as vfc
from vfc_pin import hardware as hw
from vfc_pin.exceptions import HardwareError

RT = 10  # FIFO priority asked for in the "realtime" rows


def contour(res: vfc.SimulationResult, transient: float) -> tuple[float, float]:
    """(rms, max) distance to the curve [mm] after the transient."""
    d = res.distance[res.t >= transient]
    return 1e3 * float(np.sqrt(np.mean(d**2))), 1e3 * float(np.max(d))


def one(name: str, duration: float, realtime: int | None) -> dict:
    s = hw.demo_setup(name)
    with hw.VirtualArm(s.robot, s.sample_time, q0=s.q0, realtime=realtime, **s.arm_options) as va:
        res = hw.run(
            hw.UdpArm(va.address, s.robot),
            s.controller,
            duration,
            safety=hw.Safety(torque_limits=True, max_speed=10.0, watchdog_periods=50),
            realtime=realtime,
        )
        arm_rt = va.realtime
    t = res.info["timing"]
    ref = hw.demo_setup(name)
    sim = vfc.simulate(ref.robot, ref.controller, ref.q0, duration=duration, **ref.arm_options)
    transient = duration / 2
    return {
        "case": f"{name} {1 / s.sample_time:g} Hz",
        "rt": bool(t["realtime"] and arm_rt),
        "samples": t["samples"],
        "miss_%": 100.0 * t["deadline_misses"] / t["samples"],
        "step_p50_ms": 1e3 * t["step_p50_s"],
        "step_p99_ms": 1e3 * t["step_p99_s"],
        "period_p99_ms": 1e3 * t["period_p99_s"],
        # of the arm's samples (it runs on through the client's skipped periods)
        "held_%": 100.0 * t.get("interface_held", 0) / (round(res.t[-1] / s.sample_time) + 1),
        "hw_mm": contour(res, transient),
        "sim_mm": contour(sim, transient),
        "budget": t["step_p50_s"] / s.sample_time,
        "engine_us": 1e6 * sim.info["wall_time"] / len(sim),
        "engine": sim.info["engine"],
    }


def kill_latency() -> tuple[float, float, int]:
    """(s from SIGKILL to HardwareError, robot time of the last sample [s], samples), paper arm."""
    s = hw.demo_setup("paper")
    killed: list[float] = []
    with hw.VirtualArm(s.robot, s.sample_time, q0=s.q0, realtime=RT, **s.arm_options) as va:

        def kill() -> None:
            killed.append(time.perf_counter())
            os.kill(va.pid, signal.SIGKILL)

        timer = threading.Timer(1.0, kill)
        timer.start()
        try:
            hw.run(hw.UdpArm(va.address, s.robot), s.controller, 5.0, realtime=RT)
        except HardwareError as err:
            return time.perf_counter() - killed[0], float(err.result.t[-1]), len(err.result)
        finally:
            timer.cancel()
    raise RuntimeError("the run ended without HardwareError")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=10.0, help="wall time per run [s] (default 10)")
    p.add_argument("--case", choices=("paper", "panda", "both"), default="both")
    args = p.parse_args()
    cases = ["paper", "panda"] if args.case == "both" else [args.case]
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs; {args.duration:g} s per run")
    head = (
        f"{'case':<15}{'rt':>4}{'samples':>9}{'miss %':>8}{'step p50':>10}{'p99 ms':>8}{'period p99':>12}"
        f"{'held %':>8}{'hw rms/max mm':>16}{'sim rms/max mm':>16}{'step/T_s':>10}{'engine µs':>11}"
    )
    print(head)
    for name in cases:
        for rt in (None, RT):
            r = one(name, args.duration, rt)
            print(
                f"{r['case']:<15}{'yes' if r['rt'] else 'no':>4}{r['samples']:>9}{r['miss_%']:>8.2f}"
                f"{r['step_p50_ms']:>10.3f}{r['step_p99_ms']:>8.3f}{r['period_p99_ms']:>12.3f}{r['held_%']:>8.2f}"
                f"{r['hw_mm'][0]:>9.2f}/{r['hw_mm'][1]:<6.2f}{r['sim_mm'][0]:>9.2f}/{r['sim_mm'][1]:<6.2f}"
                f"{r['budget']:>10.3f}{r['engine_us']:>8.1f} ({r['engine']})"
            )
    latency, t_last, n = kill_latency()
    print(
        f"kill at 1 s: HardwareError after {1e3 * latency:.1f} ms (log: {n} samples, to t = {t_last:.3f} s)"
    )


if __name__ == "__main__":
    main()
