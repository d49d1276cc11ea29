"""SimulationResult: metrics, divergence in the summary, and .npz round trips."""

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
    assert res.time_to_reach(tol=0.05) == pytest.approx(0.3)
    assert res.time_to_reach(tol=1e-9) == pytest.approx(0.8)  # d = 0 at sample 8
    assert np.isnan(res.time_to_reach(tol=0.0))
    assert s["saturation_fraction"] == pytest.approx(1 / 11)
    assert s["peak_torque_2"] == 15.0
    assert s["samples"] == 11 and s["duration"] == pytest.approx(1.0)
    assert s["diverged"] is False and np.isnan(s["diverged_time"]) and s["diverged_reason"] == ""


def test_summary_without_curve_and_after_the_end():
    res = synthetic()
    s = res.summary(transient=0.0)
    assert np.isnan(s["max_distance"]) and np.isnan(s["rms_distance"]) and np.isnan(s["time_to_reach"])
    late = res.summary(transient=5.0)  # nothing after the transient
    assert np.isnan(late["rms_velocity_error"]) and np.isnan(late["max_velocity_error_1"])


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
