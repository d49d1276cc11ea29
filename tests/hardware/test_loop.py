"""The fixed-rate loop and Safety against an in-process arm (no process, no network): fast and exact."""

import math

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin import hardware as hw
from vfc_pin.exceptions import HardwareError, InputError

from .local_arm import LocalArm, Scripted

TS = 0.0025  # [s] the paper's 400 Hz
Q0 = np.deg2rad([45.0, 90.0])


@pytest.fixture
def field(arm):
    return vfc.fields.JointPointAttractor(Q0, 1.0)


def _ctrl(field, fn):
    return Scripted(field, TS, fn)


def test_clamps_the_torque_to_the_limits_and_logs_what_was_sent(arm, field):
    dev = LocalArm(arm, TS, Q0)
    ctrl = _ctrl(field, lambda k, q, v: np.array([50.0, -50.0]))
    res = hw.run(dev, ctrl, 0.05, safety=hw.Safety(torque_limits=[10.0, 5.0]))
    assert len(res) == 20 and res.info["engine"] == "hardware"
    sent = np.array(dev.written[:-1])  # the last write is the stop's zero torque
    assert np.array_equal(sent, np.tile([10.0, -5.0], (20, 1)))
    assert np.array_equal(res.tau, sent) and np.all(res.tau_command == [50.0, -50.0])
    assert np.array_equal(dev.written[-1], [0.0, 0.0]) and dev.closed
    t = res.info["timing"]
    assert t["samples"] == 20 and t["clamped_samples"] == 20
    for key in ("step_p50_s", "step_p99_s", "period_p99_s"):
        assert 0 < t[key] < 1.0, (key, t)
    assert t["deadline_misses"] <= 20
    # periods: absolute deadlines, T_s apart (within a loaded machine's wake-up jitter)
    assert abs(t["period_p50_s"] - TS) < 1e-3


def test_the_log_is_a_result_that_summarises_saves_and_loads(arm, field, tmp_path):
    ctrl = vfc.control.RobustVFC(
        vfc.fields.task_to_joint(vfc.fields.PaperCircle(), arm),
        Mbar=np.diag([3.0, 0.2]),
        Kr=6.6,
        xi=0.025,
        sample_time=TS,
        torque_limits=arm.torque_limits,
    )
    res = hw.run(LocalArm(arm, TS, Q0), ctrl, 0.1, safety=hw.Safety(torque_limits=True))
    s = res.summary(transient=0.05)
    assert s["samples"] == 40 and math.isfinite(s["max_distance"]) and not s["diverged"]
    assert np.allclose(res.t, np.arange(40) * TS)  # the robot's time stamps
    assert np.allclose(res.task_position[0], arm.task_position(Q0))
    assert "eta_bar" in res.internals and res.internals["loop_step_s"].shape == (40,)
    back = vfc.SimulationResult.load(res.save(tmp_path / "run"))
    assert np.array_equal(back.q, res.q) and back.info["timing"]["samples"] == 40


def test_speed_stop_writes_zero_and_carries_the_log(arm, field):
    dev = LocalArm(arm, TS, Q0)
    ctrl = _ctrl(field, lambda k, q, v: np.array([0.0, 15.0]))  # the elbow spins up
    with pytest.raises(HardwareError, match="max_speed") as info:
        hw.run(dev, ctrl, 2.0, safety=hw.Safety(max_speed=1.0))
    err = info.value
    assert err.reason == "speed" and 0 < err.time < 2.0
    res = err.result
    assert isinstance(res, vfc.SimulationResult) and len(res) > 2
    assert np.abs(res.v[-1, 1]) > 1.0 and np.all(np.abs(res.v[:-1]) <= 1.0)  # stopped at the first too fast
    assert np.array_equal(res.tau[-1], [0.0, 0.0]) and np.array_equal(dev.written[-1], [0.0, 0.0])


def test_joint_limit_stop(arm, field):
    ctrl = _ctrl(field, lambda k, q, v: np.array([0.0, 15.0]))
    lo, hi = Q0 - 0.01, Q0 + 0.01
    with pytest.raises(HardwareError, match="joint limits") as info:
        hw.run(LocalArm(arm, TS, Q0), ctrl, 2.0, safety=hw.Safety(joint_limits=(lo, hi)))
    assert info.value.reason == "joint_limit" and info.value.result.q[-1, 1] > hi[1]


def test_watchdog_stops_a_silent_robot(arm, field):
    dev = LocalArm(arm, TS, Q0, freeze_after=10)  # after 10 torques the state stops changing
    g = arm.gravity_torque(Q0)
    with pytest.raises(HardwareError, match="no new state") as info:
        hw.run(dev, _ctrl(field, lambda k, q, v: g), 2.0, safety=hw.Safety(watchdog_periods=4))
    err = info.value
    assert err.reason == "watchdog"
    assert len(err.result) == 11 + 4  # 11 fresh states (t = 0 ... 10 T_s), then the 4th stale one stops it
    assert err.result.info["timing"]["stale_reads"] == 4
    assert np.array_equal(dev.written[-1], [0.0, 0.0])


def test_non_finite_torque_stops(arm, field):
    dev = LocalArm(arm, TS, Q0)
    ctrl = _ctrl(field, lambda k, q, v: np.array([np.nan, 0.0]) if k == 5 else np.zeros(2))
    with pytest.raises(HardwareError, match="non-finite torque") as info:
        hw.run(dev, ctrl, 1.0)
    err = info.value
    assert err.reason == "torque" and len(err.result) == 5
    assert np.isnan(err.result.tau_command[-1, 0]) and np.array_equal(err.result.tau[-1], [0.0, 0.0])
    assert all(np.isfinite(w).all() for w in dev.written) and np.array_equal(dev.written[-1], [0.0, 0.0])


class Boom(Exception):
    pass


def test_a_controller_that_raises_propagates_after_zero_torque(arm, field):
    dev = LocalArm(arm, TS, Q0)
    boom = Boom("the user's bug")

    def fn(k, q, v):
        if k == 7:
            raise boom
        return np.array([1.0, 2.0])

    with pytest.raises(Boom) as info:
        hw.run(dev, _ctrl(field, fn), 1.0)
    assert info.value is boom  # unchanged: the same object, not wrapped
    assert len(dev.written) == 6 + 1 and np.array_equal(dev.written[-1], [0.0, 0.0]) and dev.closed


def test_bad_input_errors(arm, field):
    ctrl = _ctrl(field, lambda k, q, v: np.zeros(2))
    with pytest.raises(InputError, match="RobotInterface.*without"):
        hw.run(object(), ctrl, 1.0)
    with pytest.raises(InputError, match="differs from the controller"):
        hw.run(LocalArm(arm, TS, Q0), ctrl, 1.0, sample_time=0.001)
    with pytest.raises(InputError, match="controller must be"):
        hw.run(LocalArm(arm, TS, Q0), "pid", 1.0)
    with pytest.raises(InputError, match="duration"):
        hw.run(LocalArm(arm, TS, Q0), ctrl, -1.0)
    with pytest.raises(InputError, match="max_speed"):
        hw.Safety(max_speed=0.0)
    with pytest.raises(InputError, match="watchdog_periods"):
        hw.Safety(watchdog_periods=0)
    with pytest.raises(InputError, match="joint_limits"):
        hw.Safety(joint_limits=([1.0, 1.0], [0.0, 2.0]))
    with pytest.raises(InputError, match="torque_limits"):
        hw.run(LocalArm(arm, TS, Q0), ctrl, 1.0, safety=hw.Safety(torque_limits=[1.0, 2.0, 3.0]))


def test_a_rate_the_machine_cannot_hold_is_refused(arm, field):
    # 10 MHz: the controller's measured step (tens of µs) is far over half of 0.1 µs on any machine
    ctrl = Scripted(field, 1e-7, lambda k, q, v: np.zeros(2))
    dev = LocalArm(arm, 1e-7, Q0)
    with pytest.raises(InputError, match="cannot hold") as info:
        hw.run(dev, ctrl, 1e-5)
    assert info.value.argument == "sample_time"
    assert np.array_equal(dev.written[-1], [0.0, 0.0])  # nothing but the stop's zero was written


def test_wait_until_does_not_drift():
    import time

    t0 = time.perf_counter_ns()
    wakes = [hw.wait_until(t0 + k * 2_500_000) for k in range(1, 41)]
    late = np.array(wakes) - t0 - np.arange(1, 41) * 2_500_000
    assert np.all(late >= 0)  # never early
    assert np.median(late) < 1_000_000  # a shared machine wakes late, but not by a period; no accumulation
