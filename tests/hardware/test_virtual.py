"""The virtual arm over UDP at the paper's rate: the targets, the kill, and the errors before it starts.

The loop and the arm ask for a real-time priority (``realtime=``): on this shared 2-core machine other
jobs otherwise delay the two processes by milliseconds (measured: 20 % of the samples at 400 Hz late at
a load of 6, none with the priority). Where the OS refuses it (no permission), the targets are checked
with a tolerance for an unscheduled loop instead, and the test says so.
"""

import os
import signal
import socket
import threading
import time

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin import hardware as hw
from vfc_pin.exceptions import HardwareError, InputError
from vfc_pin.hardware._setups import demo_setup

RT = 10  # the FIFO priority asked for (the loop sleeps most of each period: it does not starve others)


@pytest.fixture(scope="module")
def paper():
    s = demo_setup("paper")
    with hw.VirtualArm(s.robot, s.sample_time, q0=s.q0, realtime=RT, **s.arm_options) as va:
        yield s, va


def test_paper_targets_at_400_hz(paper, tmp_path):
    s, va = paper
    duration = 2.5  # [s]; the benchmark runs the 10 s of the target
    res = hw.run(
        hw.UdpArm(va.address, s.robot),
        s.controller,
        duration,
        # a lax watchdog (0.25 s): this test is about the targets, and without the priority a loaded
        # machine can hold a process off for tens of milliseconds
        safety=hw.Safety(torque_limits=True, max_speed=10.0, watchdog_periods=100),
        realtime=RT,
    )
    timing = res.info["timing"]
    assert timing["samples"] == len(res) == round(duration / s.sample_time)
    assert 0 < timing["step_p50_s"] <= timing["step_p99_s"] < s.sample_time
    # the same setup in simulate, compared at the robot's time stamps (skipped periods leave gaps)
    ref = demo_setup("paper")
    sim = vfc.simulate(ref.robot, ref.controller, ref.q0, duration=res.t[-1] + 0.01, **ref.arm_options)
    d_sim = np.interp(res.t, sim.t, sim.distance)
    rms_hw, rms_sim = np.sqrt(np.mean(res.distance**2)), np.sqrt(np.mean(d_sim**2))
    if va.realtime and timing["realtime"]:
        assert timing["deadline_misses"] <= 0.02 * len(res), timing
        assert abs(rms_hw - rms_sim) <= max(0.5 * rms_sim, 5e-3), (rms_hw, rms_sim)
        assert np.max(np.abs(res.distance - d_sim)) <= 5e-3
    else:  # no real-time priority: a loaded machine may miss a fifth of the deadlines; the arm still tracks
        assert timing["deadline_misses"] <= 0.4 * len(res), timing
        assert abs(rms_hw - rms_sim) <= max(0.5 * rms_sim, 2e-2), (rms_hw, rms_sim)
    # it replays like a simulated run
    page = vfc.viz.export_html(res, s.robot, tmp_path / "replay.html", fps=10)
    assert page.stat().st_size > 10_000


def test_the_arm_waits_braked_for_a_controller_whose_first_step_takes_seconds(paper):
    """A cold numba cache: the first step compiles for seconds before the first torque (past idle_timeout)."""
    s, va = paper

    class Cold(type(s.controller)):
        def step(self, q, v):
            if not getattr(self, "compiled", False):
                time.sleep(2.5)  # longer than the arm's idle timeout (2 s)
                self.compiled = True
            return super().step(q, v)

    ctrl = Cold.__new__(Cold)
    ctrl.__dict__.update(s.controller.__dict__)
    res = hw.run(
        hw.UdpArm(va.address, s.robot),
        ctrl,
        0.5,
        safety=hw.Safety(torque_limits=True, max_speed=10.0, watchdog_periods=100),
    )
    assert len(res) == round(0.5 / s.sample_time) and res.t[-1] > 0.4  # the arm moved on after the wait


def test_mujoco_engine_serves_the_same_chain():
    pytest.importorskip("mujoco")
    s = demo_setup("paper")
    with hw.VirtualArm(s.robot, s.sample_time, q0=s.q0, engine="mujoco", realtime=RT, **s.arm_options) as va:
        res = hw.run(
            hw.UdpArm(va.address, s.robot),
            s.controller,
            0.5,
            safety=hw.Safety(watchdog_periods=20),
            realtime=RT,
        )
    rt = va.realtime and res.info["timing"]["realtime"]
    ref = demo_setup("paper")
    sim = vfc.simulate(ref.robot, ref.controller, ref.q0, duration=0.6, engine="mujoco", **ref.arm_options)
    gap = np.max(np.abs(np.interp(res.t, sim.t, sim.distance) - res.distance))
    assert len(res) == 200 and gap < (1e-3 if rt else 2e-2), gap  # [m]; loose without the priority


def test_udp_arm_refuses_a_robot_that_is_not_the_arm_and_another_rate(paper, panda):
    s, va = paper
    with pytest.raises(InputError, match="is not the arm"):
        hw.UdpArm(va.address, panda).open()
    other = demo_setup("paper", sample_time=0.005)  # 200 Hz against the arm's 400 Hz
    with pytest.raises(InputError, match="robot runs at 0.0025 s") as info:
        hw.run(hw.UdpArm(va.address, s.robot), other.controller, 0.1)
    assert info.value.argument == "sample_time"


def test_no_arm_at_the_address_is_a_hardware_error(arm):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # bound, silent
        dev = hw.UdpArm(("127.0.0.1", port), arm, connect_timeout=0.3)
        with pytest.raises(HardwareError, match="no arm answered"):
            dev.open()


def test_bad_input_before_anything_starts(arm):
    with pytest.raises(InputError, match="not a loopback address.*allow_remote"):
        hw.VirtualArm(arm, 0.0025, host="192.0.2.1")
    with pytest.raises(InputError, match="not a loopback address"):
        hw.UdpArm("10.1.2.3:5005", arm)
    with pytest.raises(InputError, match="address must be"):
        hw.UdpArm("nowhere", arm)
    with pytest.raises(InputError, match="cannot hold"):  # 1 MHz: one plant sample takes longer than that
        hw.VirtualArm(arm, 1e-6)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        with pytest.raises(InputError, match="in use") as info:
            hw.VirtualArm(arm, 0.0025, port=s.getsockname()[1])
        assert info.value.argument == "port"
    with pytest.raises(InputError, match="engine"):
        hw.VirtualArm(arm, 0.0025, engine="drake")


def test_killing_the_arm_gives_hardware_error_within_half_a_second(paper):
    s, va = paper  # the last test of the module: the arm does not survive it
    s = demo_setup("paper")
    killed = []

    def kill():
        killed.append(time.perf_counter())
        os.kill(va.pid, signal.SIGKILL)

    timer = threading.Timer(0.6, kill)
    timer.start()
    try:
        with pytest.raises(HardwareError) as info:
            hw.run(
                hw.UdpArm(va.address, s.robot),
                s.controller,
                5.0,
                safety=hw.Safety(watchdog_periods=40),  # 0.1 s: no false stop before the kill, under load
                realtime=RT,
            )
        caught = time.perf_counter()
    finally:
        timer.cancel()
    err = info.value
    assert killed, "the run stopped before the arm was killed: " + str(err)
    assert err.reason == "watchdog"
    assert caught - killed[0] < 0.5, caught - killed[0]
    assert isinstance(err.result, vfc.SimulationResult) and 0.3 < err.result.t[-1] < 1.2
    for _ in range(100):  # the OS reaps it within moments
        if not va.running:
            break
        time.sleep(0.02)
    assert not va.running
