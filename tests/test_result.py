"""SimulationResult: metrics (reach, settle, lost), divergence in the summary, and .npz round trips."""

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin.exceptions import InputError
from vfc_pin.fields import PaperCircle, task_to_joint

Q0 = np.deg2rad([45.0, 90.0])


def synthetic(n=11, Ts=0.1, nv=2, distance=None, diverged=False):
    t = np.arange(n) * Ts
    e = np.zeros((n, nv))
    e[:, 0] = np.linspace(-1.0, 1.0, n)  # e_1 from −1 to 1
    e[:, 1] = 0.5
    tau_c = np.zeros((n, nv))
    tau_c[3, 1] = 20.0  # one sample beyond the 15 N m limit
    limits = np.array([200.0, 15.0])
    return vfc.SimulationResult(
        t=t,
        q=np.zeros((n, nv)),
        v=-e,
        q_measured=np.zeros((n, nv)),
        v_measured=-e,
        tau_command=tau_c,
        tau=np.clip(tau_c, -limits, limits),
        desired_velocity=np.zeros((n, nv)),
        velocity_error=e,
        task_position=np.zeros((n, 2)),
        distance=np.full(n, np.nan) if distance is None else distance,
        sample_time=Ts,
        torque_limits=limits,
        internals={"w": np.arange(n * nv, dtype=float).reshape(n, nv)},
        robot_name="toy",
        diverged=diverged,
        diverged_time=0.5 if diverged else float("nan"),
        diverged_reason="joint speed 200 rad/s exceeds divergence_speed = 100 rad/s" if diverged else "",
    )


def test_summary_metrics_after_transient():
    res = synthetic(distance=np.array([0.3, 0.2, 0.1, 0.01, 0.001, 0.0015, 0.002, 0.001, 0.0, 0.0, 0.003]))
    s = res.summary(transient=0.5)
    # t >= 0.5: samples 5..10, e_1 = 0, 0.2, …, 1.0
    e1 = np.linspace(-1.0, 1.0, 11)[5:]
    assert s["rms_velocity_error_1"] == pytest.approx(np.sqrt(np.mean(e1**2)))
    assert s["max_velocity_error_1"] == pytest.approx(1.0)
    assert s["rms_velocity_error_2"] == pytest.approx(0.5)
    assert s["rms_velocity_error"] == pytest.approx(np.sqrt(np.mean(e1**2 + 0.25)))
    assert s["max_distance"] == pytest.approx(0.003)
    assert s["rms_distance"] == pytest.approx(
        np.sqrt(np.mean(np.array([0.0015, 0.002, 0.001, 0, 0, 0.003]) ** 2))
    )
    assert s["time_to_reach"] == pytest.approx(0.4)  # first sample below 2 mm
    assert np.isnan(s["settle_time"])  # the last sample, 3 mm, is off the curve
    assert s["on_curve_fraction"] == pytest.approx(4 / 6)  # 2 mm and 3 mm are not below 2 mm
    assert s["lost"] is False
    assert res.time_to_reach(tol=0.05) == pytest.approx(0.3)
    assert res.time_to_reach(tol=1e-9) == pytest.approx(0.8)  # d = 0 at sample 8
    assert np.isnan(res.time_to_reach(tol=0.0))
    assert s["saturation_fraction"] == pytest.approx(1 / 11)
    assert s["peak_torque_2"] == 15.0
    assert s["samples"] == 11 and s["duration"] == pytest.approx(1.0)
    assert s["diverged"] is False and np.isnan(s["diverged_time"]) and s["diverged_reason"] == ""


def test_summary_without_curve():
    res = synthetic()
    s = res.summary(transient=0.0)
    assert np.isnan(s["max_distance"]) and np.isnan(s["rms_distance"]) and np.isnan(s["time_to_reach"])
    assert np.isnan(s["settle_time"]) and np.isnan(s["on_curve_fraction"]) and s["lost"] is None
    assert res.lost() is None and np.isnan(res.settle_time())


def test_summary_rejects_a_transient_the_run_cannot_have():
    res = synthetic(distance=np.zeros(11))  # 1 s
    for bad in (float("nan"), float("inf"), -0.1, "soon"):
        with pytest.raises(InputError, match="transient must be") as err:
            res.summary(transient=bad)
        assert err.value.argument == "transient"
    for late in (1.0, 5.0):  # not shorter than the 1 s run
        with pytest.raises(InputError, match=r"transient = \S+ s is not shorter than the run \(1 s\)"):
            res.summary(transient=late)
    # default: 5 s, or half the run if shorter
    assert res.summary() == pytest.approx(res.summary(transient=0.5), nan_ok=True)
    # a diverged run is cut short: a transient beyond its end leaves NaN residuals, not an error
    cut = synthetic(distance=np.zeros(11), diverged=True)
    s = cut.summary(transient=5.0)
    assert np.isnan(s["rms_velocity_error"]) and np.isnan(s["max_distance"]) and s["lost"] is True


def test_summary_rejects_bad_tolerances():
    res = synthetic(distance=np.zeros(11))
    with pytest.raises(InputError, match=r"reach_tol must be finite and > 0 \[m\]"):
        res.summary(0.5, reach_tol=0.0)
    with pytest.raises(InputError, match="lost_distance = 0.001 m must be >= reach_tol = 0.002 m"):
        res.summary(0.5, lost_distance=1e-3)
    with pytest.raises(InputError, match="tol must be finite and >= 0"):
        res.settle_time(tol=-1.0)


# t = 0.0  0.1  ...  1.0
REACH_LEAVE_RETURN = [0.3, 0.1, 0.001, 0.0015, 0.005, 0.06, 0.004, 0.001, 0.0, 0.0005, 0.001]
REACH_STAY = [0.3, 0.1, 0.001, 0.0015, 0.005, 0.04, 0.004, 0.001, 0.0, 0.0005, 0.001]
NEVER = [0.3, 0.2, 0.1, 0.05, 0.03, 0.02, 0.01, 0.008, 0.006, 0.004, 0.003]


def test_reach_settle_and_lost():
    res = synthetic(distance=np.array(REACH_LEAVE_RETURN))
    assert res.time_to_reach() == pytest.approx(0.2)  # first entry
    assert res.settle_time() == pytest.approx(0.7)  # within 2 mm from 0.7 s to the end
    assert res.settle_time(tol=0.1) == pytest.approx(0.2)
    assert res.lost() is True  # reached at 0.2 s, then 60 mm > 50 mm away at 0.5 s
    assert res.lost(lost_distance=0.07) is False
    assert synthetic(distance=np.array(REACH_STAY)).lost(lost_distance=0.01) is True
    s = res.summary(transient=0.5)
    assert s["lost"] is True and s["settle_time"] == pytest.approx(0.7)
    assert s["on_curve_fraction"] == pytest.approx(4 / 6)  # t = 0.5 … 1.0: 0.7, 0.8, 0.9, 1.0
    stay = synthetic(distance=np.array(REACH_STAY)).summary(transient=0.5)
    assert stay["lost"] is False and stay["time_to_reach"] == pytest.approx(0.2)
    never = synthetic(distance=np.array(NEVER))  # never within 2 mm, but within 5 cm from 0.4 s on
    assert never.lost() is False and np.isnan(never.time_to_reach()) and np.isnan(never.settle_time())
    assert never.lost(lost_distance=0.002) is True  # never within 2 mm
    assert never.summary(0.5)["on_curve_fraction"] == 0.0
    # ends off the curve: reached once, no settle time
    ends_off = synthetic(distance=np.array(REACH_STAY[:-1] + [0.003]))
    assert ends_off.time_to_reach() == pytest.approx(0.2) and np.isnan(ends_off.settle_time())
    # on the curve from the first sample
    assert synthetic(distance=np.zeros(11)).settle_time() == 0.0
    # a diverged run with a curve has lost it, even if it was close when it stopped
    assert synthetic(distance=np.array(REACH_STAY), diverged=True).lost() is True


def test_summary_says_diverged():
    s = synthetic(diverged=True).summary()
    assert s["diverged"] is True and s["diverged_time"] == 0.5
    assert "divergence_speed" in s["diverged_reason"]
    assert "diverged at 0.500 s" in repr(synthetic(diverged=True))


def test_masks_and_sizes():
    res = synthetic()
    assert len(res) == 11 and res.nq == 2 and res.nv == 2
    assert res.after(0.55).sum() == 5  # t = 0.6 … 1.0
    sat = res.saturated()
    assert sat.shape == (11, 2) and sat.sum() == 1 and sat[3, 1]


def test_save_load_round_trip(tmp_path):
    res = synthetic(distance=np.linspace(0.1, 0.0, 11), diverged=True)
    res.info.update(friction=True, encoder_counts=[1024000, 655360], seed=3)
    path = res.save(tmp_path / "run")
    assert path.suffix == ".npz" and path.is_file()
    back = vfc.SimulationResult.load(path)
    for name in vfc.SimulationResult._ARRAYS:
        np.testing.assert_array_equal(getattr(back, name), getattr(res, name), err_msg=name)
    np.testing.assert_array_equal(back.internals["w"], res.internals["w"])
    assert back.info == res.info
    assert (back.sample_time, back.robot_name, back.diverged) == (0.1, "toy", True)
    assert back.diverged_time == 0.5 and back.diverged_reason == res.diverged_reason
    assert back.summary() == pytest.approx(res.summary(), nan_ok=True)


def test_save_load_of_a_simulation(tmp_path, arm):
    ctrl = vfc.control.RobustVFC(
        task_to_joint(PaperCircle(), arm), Mbar=np.diag([3.0, 0.2]), Kr=6.6, xi=0.025, sample_time=0.0025
    )
    res = vfc.simulate(arm, ctrl, Q0, duration=0.5, friction=True, encoder_counts=(1024000, 655360))
    back = vfc.SimulationResult.load(res.save(tmp_path / "sim.npz"))
    assert set(back.internals) == set(res.internals)
    np.testing.assert_array_equal(back.q, res.q)
    assert back.info["friction"] is True and back.info["encoder_counts"] == [1024000, 655360]
    s, b = res.summary(0.1), back.summary(0.1)
    assert s == pytest.approx(b, nan_ok=True)


def test_load_missing_file(tmp_path):
    with pytest.raises(InputError, match="no result file at"):
        vfc.SimulationResult.load(tmp_path / "missing.npz")
