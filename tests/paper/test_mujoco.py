"""The paper's experiment on MuJoCo: the same trend, and metrics apart by what the friction models differ.

The plants differ only in Coulomb friction: ours (``friction=True``) is dry friction that sticks exactly,
the former smooth model (``friction="smooth"``) is F_c tanh(q̇ / v_s) with v_s = 0.02 rad/s, and MuJoCo's
``frictionloss`` is dry friction as a soft constraint. Measured on the 20 s experiment (T_s = 2.5 ms,
MuJoCo RK4 at 1.25 ms), relative gap of our metrics to MuJoCo's, for ξ = 25, 50, 80 ms:

- viscous friction only: ≤ 1.2e-4 (encoder counts that flip); the rigid body and F_v q̇ are the same;
- stick-slip: rms e1 +1.1 %, +2.1 %, +0.9 %; rms e2 +4 % to +8 %, max and rms distance −1 % to +3 %;
- smooth, v_s = 20 mm/s: rms e1 −8 %, −13 %, −8 %; the others −2 % to −5 %. Sharpening the tanh to
  v_s = 5 mm/s brings rms e1 within 2 % and halves the mean gap of the four metrics.
"""

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin import paper

pytest.importorskip("mujoco")

METRICS = ("rms_velocity_error_1", "rms_velocity_error_2", "max_distance", "rms_distance")


def _metrics(xi, engine="auto", plant=None, **options):
    arm = vfc.paper_arm()
    res = paper.simulate_paper(
        arm if plant is None else plant, paper.robust_controller(arm, xi), engine=engine, **options
    )
    assert res.info["engine"] == ("mujoco" if engine == "mujoco" else "fastn")
    s = res.summary(transient=paper.TRANSIENT)
    return np.array([s[k] for k in METRICS])


@pytest.fixture(scope="module")
def runs():
    """For each ξ of the paper: MuJoCo's metrics, ours (stick-slip), the smooth model, a sharper one."""
    return {
        xi: (
            _metrics(xi, "mujoco"),
            _metrics(xi),
            _metrics(xi, friction="smooth"),
            _metrics(xi, friction="smooth", coulomb_width=0.005),
        )
        for xi in paper.XIS
    }


def test_mujoco_reproduces_the_trend(runs):
    """Smaller ξ, smaller residual error and distance to the circle, on MuJoCo too."""
    mj = np.array([runs[xi][0] for xi in paper.XIS])
    assert np.all(np.diff(mj, axis=0) > 0), mj
    assert mj[0, 2] < 1e-2  # within 1 cm of the circle at ξ = 25 ms


def test_metrics_differ_by_the_coulomb_model(runs):
    """With Coulomb friction the engines' metrics are within 20 %; dry friction (ours, or a sharper tanh)
    brings the shoulder's rms error (F_c = 7.17 N m) to MuJoCo's."""
    for xi in paper.XIS:
        mj, ours, smooth, sharp = runs[xi]
        gap, smooth_gap, sharp_gap = (np.abs(x / mj - 1) for x in (ours, smooth, sharp))
        assert np.all(gap < 0.2) and np.all(smooth_gap < 0.2), (xi, gap, smooth_gap)
        assert gap[0] < smooth_gap[0] / 3, (xi, gap, smooth_gap)  # rms e1
        assert sharp_gap[0] < smooth_gap[0] / 3, (xi, smooth_gap, sharp_gap)
        assert sharp_gap.mean() < 0.6 * smooth_gap.mean(), (xi, smooth_gap, sharp_gap)


def test_without_coulomb_friction_the_engines_agree():
    """Viscous friction only: the same metrics to 1e-3 relative (encoder counts may flip)."""
    viscous = vfc.paper_arm()
    viscous.coulomb_friction = np.zeros(2)
    mj = _metrics(0.05, "mujoco", plant=viscous)
    ours = _metrics(0.05, plant=viscous)
    np.testing.assert_allclose(mj, ours, rtol=1e-3)


def test_exact_controller_breaks_away_only_if_it_cancels_dry_friction():
    """Cancelling friction as F_c tanh(q̇ / v_s) (``friction="smooth"``) gives nothing at rest, so the exact
    controller (4) cannot break away from dry friction, MuJoCo's or ours: its torque beyond gravity stays
    below the shoulder's F_c and the shoulder does not move. The stick-slip compensation
    (``friction=True``, the paper's exact controller) pushes with F_c in the commanded direction at rest:
    the arm breaks away on both engines and, on ours, whose friction it cancels exactly, reaches the
    circle (Remark 8's reference)."""
    arm = vfc.paper_arm()
    moved = {}
    for engine in ("mujoco", "auto"):
        for friction in ("smooth", True):
            ctrl = vfc.control.InverseDynamicsVFC(
                paper.joint_field(arm),
                arm,
                Kr=paper.KR,
                sample_time=paper.SAMPLE_TIME,
                torque_limits=arm.torque_limits,
                friction=friction,
            )
            res = paper.simulate_paper(arm, ctrl, duration=5.0, engine=engine)
            moved[engine, friction] = float(np.ptp(res.q[:, 0]))
            if friction == "smooth":
                g = np.array([arm.gravity_torque(q)[0] for q in res.q])
                assert np.max(np.abs(res.tau[:, 0] - g)) < arm.coulomb_friction[0]
            elif engine == "auto":
                assert res.summary(transient=4.0)["max_distance"] < 2e-3  # measured 1.0 mm
    # measured: held 1.2e-3 rad (MuJoCo, soft) and exactly 0 (ours); broke away 0.62 and 0.73 rad
    assert moved["mujoco", "smooth"] < 0.05 and moved["auto", "smooth"] < 0.05, moved
    assert moved["mujoco", True] > 0.5 and moved["auto", True] > 0.5, moved


def test_cli_paper_engine_mujoco(tmp_path, capsys):
    from vfc_pin.cli import main

    args = ["paper", "--engine", "mujoco", "--out", str(tmp_path), "--duration", "1", "--xi", "0.03"]
    assert main([*args, "--no-replay", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "engine: mujoco" in out and "| xi=0.03 |" in out
    assert (tmp_path / "results.csv").is_file()
    assert vfc.SimulationResult.load(tmp_path / "run_xi_0.03.npz").info["engine"] == "mujoco"
