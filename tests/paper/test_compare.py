"""The comparison study (``vfc-pin compare``) and the claims studies: radial reduction, the region of
attraction against ξ, e_η against the certified rate, and the smallest stable ξ under an actuator lag.

The numbers in the comments were measured with these settings
(``PYTHONPATH=. python -m pytest -q tests/paper/test_compare.py``).
"""

import numpy as np
import pytest

from vfc_pin import paper
from vfc_pin.cli import main
from vfc_pin.paper import claims, compare
from vfc_pin.result import SimulationResult

R0 = paper.CIRCLE["radius"]


@pytest.fixture(scope="module")
def conds(arm):
    return compare.conditions(arm)


def fake_result(t, Y):
    """A SimulationResult carrying only times and tip positions (the metrics' input)."""
    n = len(t)
    z = np.zeros((n, 2))
    return SimulationResult(
        t=t,
        q=z,
        v=z,
        q_measured=z,
        v_measured=z,
        tau_command=z,
        tau=z,
        desired_velocity=z,
        velocity_error=z,
        task_position=Y,
        distance=np.zeros(n),
        sample_time=float(t[1] - t[0]),
        torque_limits=np.full(2, np.inf),
    )


def test_path_metrics_of_known_paths():
    traj = compare.CircleTrajectory((0.318, 0.318), R0, 0.1, start_angle=-0.5)
    t = np.arange(0.0, 15.0, 0.0025)
    exact = compare.path_metrics(fake_result(t, traj.positions(t)), traj)
    assert exact["max_radial"] < 1e-12 and abs(exact["final_lag"]) < 1e-9
    assert exact["lap_time"] == pytest.approx(traj.period, abs=1e-6)
    assert exact["path_length_error"] == pytest.approx(0.0, abs=1e-6)  # the polygon of 5000 chords per lap
    # a circle 5 mm smaller, run at 90 % of the angular rate: shrunk, lagging, shorter
    slow = compare.CircleTrajectory((0.318, 0.318), R0 - 5e-3, 0.09 * (R0 - 5e-3) / R0, start_angle=-0.5)
    m = compare.path_metrics(fake_result(t, slow.positions(t)), traj)
    assert m["mean_radial"] == pytest.approx(-5e-3) and m["min_radial"] == pytest.approx(-5e-3)
    assert m["final_lag"] == pytest.approx(0.1 * t[-1], rel=1e-6)
    assert m["lap_time"] == pytest.approx(traj.period / 0.9, rel=1e-6)
    assert m["path_length_error"] == pytest.approx(-2 * np.pi * 5e-3, abs=1e-6)


def test_the_feasible_limit_is_above_the_holding_torque_and_the_infeasible_one_below(arm, conds):
    """g₁(q) + F_c,1 at the top of the climb, from the model here: 38.57 + 7.17 = 45.74 N m (measured)."""
    traj, q = compare.reference(arm)
    hold = -np.inf
    for t in np.linspace(0.0, traj.period, 600, endpoint=False):
        for _ in range(30):
            dy = traj.position(t) - arm.task_position(q)
            if np.linalg.norm(dy) < 1e-13:
                break
            q = q + np.linalg.solve(arm.task_jacobian(q), dy)
        g1 = arm.gravity_torque(q)[0]
        rising = np.linalg.solve(arm.task_jacobian(q), traj.velocity(t))[0] * g1 > 0
        if rising:
            hold = max(hold, g1 + arm.coulomb_friction[0])
    assert hold == pytest.approx(45.74, abs=0.01)
    feasible, infeasible = conds["torque_limit"], conds["torque_limit_infeasible"]
    assert feasible.torque_limits[0] > hold > infeasible.torque_limits[0]
    assert feasible.torque_limits[1] == infeasible.torque_limits[1] == 15.0
    # the margin the condition states (0.06 N m) is the one computed here
    assert feasible.holding_margin == pytest.approx(feasible.torque_limits[0] - hold, abs=1e-3)
    assert infeasible.holding_margin == pytest.approx(infeasible.torque_limits[0] - hold, abs=1e-3)
    assert f"{feasible.holding_margin:.2f} N m above" in feasible.text
    assert compare.holding_torque(arm)[0] == pytest.approx(hold, abs=1e-3)


def test_the_retimed_trackers_cut_less_inside_than_the_fixed_clock_ones(arm, conds):
    """The feasible limit (45.8 N m), 7 s runs (the climb is at about 2.8 s). Measured max |ρ − r0|:
    computed torque 19.4 mm fixed, 2.7 mm re-timed; PID 13.3 mm fixed, 7.2 mm re-timed. The re-timed
    ones pay in time (0.9 and 2.1 s behind the nominal clock at 7 s; the fixed ones 0.0)."""
    rows = {
        c: compare.run_one(conds["torque_limit"], c, duration=7.0, arm=arm).metrics
        for c in ("computed_torque", "pid", "computed_torque_retimed", "pid_retimed")
    }
    for c in ("computed_torque", "pid"):
        fixed, retimed = rows[c], rows[f"{c}_retimed"]
        assert retimed["max_radial_mm"] < 0.6 * fixed["max_radial_mm"]
        assert retimed["min_radial_mm"] > fixed["min_radial_mm"]
        assert fixed["saturation_fraction"] > 0.2 and retimed["saturation_fraction"] > 0.2  # the limit binds
        assert retimed["final_lag_s"] > 0.5 > abs(fixed["final_lag_s"])
        assert 0 < retimed["laps"] < fixed["laps"]
    assert rows["computed_torque"]["min_radial_mm"] < -10.0  # the fixed clock still cuts inside here


def test_a_saturated_tracker_shrinks_the_circle_while_vfc_stays_on_it(arm, conds):
    """Radial reduction (Sec. I): the shoulder limited to 45 N m, below the 46.4 N m a nominal lap needs and
    below the 45.74 N m that holding it on the climb needs (``torque_limit_infeasible``).

    Measured over 7 s (the first part of the lap crosses the top of the circle, where the limit binds):
    computed torque mean radius −52.8 mm (146.4 mm inside at most), PID −41.3 mm (148.9 mm), both
    saturated 76–77 % of the samples; the robust VFC +8.7 mm, within 13.7 mm of the circle throughout,
    saturated 72 % of the samples too: it slows down instead (4.9 s behind the clock at 7 s; with dry
    friction the saturated shoulder stops on the climb, see the README).
    """
    lim = conds["torque_limit_infeasible"]
    rows = {
        c: compare.run_one(lim, c, duration=7.0, arm=arm).metrics
        for c in ("computed_torque", "pid", "vfc_robust")
    }
    for c in ("computed_torque", "pid"):
        assert rows[c]["saturation_fraction"] > 0.5
        assert rows[c]["mean_radial_mm"] < -20.0  # the mean radius at least 20 mm inside r0 = 200 mm
        assert rows[c]["min_radial_mm"] < -80.0  # cutting across the circle
        assert rows[c]["final_lag_s"] < 1.0  # it kept (nearly) to the clock
    v = rows["vfc_robust"]
    assert v["saturation_fraction"] > 0.5
    assert abs(v["mean_radial_mm"]) < 10.0 and v["max_radial_mm"] < 15.0
    assert v["final_lag_s"] > 3.0  # the time it traded for the contour


def test_on_the_nominal_plant_no_path_shrinks(arm, conds):
    nom = conds["nominal"]
    for c in ("computed_torque", "vfc_robust"):
        m = compare.run_one(nom, c, duration=5.0, arm=arm).metrics
        assert m["saturation_fraction"] == 0.0
        assert m["mean_radial_mm"] > -2.0 and m["max_radial_mm"] < 10.0


def test_the_cli_writes_the_table_findings_and_figures(tmp_path, capsys):
    assert (
        main(["compare", "--out", str(tmp_path), "--duration", "2", "--conditions", "nominal", "push"]) == 0
    )
    out = capsys.readouterr().out
    assert "| nominal | vfc_exact |" in out and "radial reduction" in out
    for name in ("compare.csv", "compare.md", "compare.json", "compare_paths.png", "compare_errors.png"):
        assert (tmp_path / name).is_file(), name
    lines = (tmp_path / "compare.csv").read_text().splitlines()
    assert len(lines) == 1 + 2 * len(compare.CONTROLLERS)
    header = lines[0].split(",")
    assert {"laps", "saturation_fraction"} <= set(header)
    assert {"pid_retimed", "computed_torque_retimed"} <= {line.split(",")[1] for line in lines[1:]}


def test_the_push_is_a_torque_pulse_that_decelerates_the_tip(arm, conds):
    push = conds["push"].push
    assert push is not None and np.allclose(push(compare.PUSH_TIME - 1e-9), 0.0)
    tau = push(compare.PUSH_TIME)
    traj, _ = compare.reference(arm)
    q = compare.start_configuration(
        arm,
        compare.CircleTrajectory(
            traj.center, traj.radius, traj.speed, traj.start_angle + traj.omega * compare.PUSH_TIME
        ),
    )
    a = arm.task_jacobian(q) @ np.linalg.solve(arm.mass_matrix(q), tau)  # the tip's acceleration it causes
    v = traj.velocity(compare.PUSH_TIME)
    assert a @ v / np.linalg.norm(v) == pytest.approx(-compare.PUSH_DECELERATION, rel=1e-6)


# ------------------------------------------------------------------------------------------ claims
def test_the_region_of_attraction_does_not_shrink_as_xi_decreases():
    """Remark 10: counted on the same cells and the same residual band B (40 mm), for ξ = 200 and 25 ms."""
    res = claims.roa_study(
        2,
        xis=(0.2, 0.025),
        limits=("paper",),
        q1_range=(-180.0, -60.0),
        q2_range=(-180.0, -60.0),
        exact=False,
        executor="serial",
        progress=False,
    )
    c = res.info["captured"]["paper"]
    assert res.info["cells"] == 4 and res.info["errors"] == 0
    # measured: 4 of 4 cells at 25 ms, 1 at 200 ms (the 6 x 6 map of roa_study(): 36, 32, 24 of 36)
    assert c["0.2"] < c["0.025"] == 4
    assert res.info["not_nested"]["paper"]["0.2 not in 0.025"] == []


def test_true_eta_is_the_modelling_error_of_7(arm):
    """η = M̄⁻¹τ − q̈ with the plant's own q̈: the smooth model's M⁻¹(τ − φ); the stick-slip plant's with
    the stuck elbow locked (q̈_2 = 0, the shoulder sliding against F_c sign(q̇_1), the elbow's holding
    torque within its F_c)."""
    Mb_inv = np.linalg.inv(paper.MBAR)
    res = paper.simulate_paper(arm, paper.robust_controller(arm, 0.025), duration=0.2, friction="smooth")
    eta = claims.true_eta(res, arm, paper.MBAR, friction="smooth")
    for k in (0, 17, 80):
        q, v, tau = res.q[k], res.v[k], res.tau[k]
        phi = arm.coriolis_matrix(q, v) @ v + arm.gravity_torque(q) + arm.friction_torque(v)
        expected = Mb_inv @ tau - np.linalg.solve(arm.mass_matrix(q), tau - phi)
        assert np.allclose(eta[k], expected, rtol=1e-9, atol=1e-9)
    res = paper.paper_run(0.025, duration=0.2)  # stick-slip: the elbow is stuck until 0.26 s
    eta = claims.true_eta(res, arm, paper.MBAR)
    Fv, Fc = arm.viscous_friction, arm.coulomb_friction
    for k in (17, 80):
        q, v, tau = res.q[k], res.v[k], res.tau[k]
        assert v[1] == 0.0 and v[0] != 0.0
        M, b = arm.mass_matrix(q), arm.nonlinear_effects(q, v)
        qdd1 = (tau[0] - b[0] - Fv[0] * v[0] - Fc[0] * np.sign(v[0])) / M[0, 0]
        assert abs(tau[1] - b[1] - M[1, 0] * qdd1) <= Fc[1]  # what holds the elbow is within F_c
        np.testing.assert_allclose(eta[k], Mb_inv @ tau - np.array([qdd1, 0.0]), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("xi", [0.025, 0.05])
def test_e_eta_decays_at_no_less_than_the_certified_rate(xi):
    """(22): |M̄^½ e_η| <= |M̄^½ e_η(0)| e^(−λt/ξ) until it reaches the residual (λ = 1.035).

    Measured: 51.1 vs 41.4 s⁻¹ (ξ = 25 ms), 24.8 vs 20.7 s⁻¹ (ξ = 50 ms); the residual it settles at
    is 0.57 (M̄-weighted rad/s²) for both, 2.7 % of the initial 21.1 (the gravity η̄ does not know yet).
    """
    e = claims.eta_study(xi, duration=0.4 if xi < 0.04 else 0.6)  # the smooth plant: (22)'s hypothesis
    assert e.result.info["friction_model"] == "smooth"
    assert e.rate == pytest.approx(1.035 / xi, rel=2e-3)
    assert e.decay_time > 2.0 * xi  # a phase long enough to measure a rate over
    assert e.measured_rate >= 0.95 * e.rate  # tolerance 5 %
    assert e.residual < 0.05 * e.z[0]
    win = e.result.t <= e.decay_time
    assert np.all(e.z[win] <= 1.05 * e.bound()[win])


def test_a_stuck_joint_slows_the_boundary_layer():
    """On the stick-slip plant the elbow is stuck for the first 0.26 s: its q̈ does not answer τ (as if
    M⁻¹ were 0 there), so (22)'s rate is not certified, and e_η decays more slowly: measured 31.1 against
    41.4 s⁻¹ at ξ = 25 ms."""
    e = claims.eta_study(0.025, duration=0.4, friction=True)
    assert e.result.info["friction_model"] == "coulomb"
    assert np.all(e.result.v[1:100, 1] == 0.0)  # the elbow stuck
    assert e.measured_rate < 0.9 * e.rate
    assert e.residual < 0.05 * e.z[0]  # it still settles


def test_the_smallest_stable_xi_grows_with_the_actuator_lag():
    """Sec. V-D: the fast loop's bound (linear, frozen q, μ = 2.20 on the circle) rises from 2.81 ms
    without lag to 5.63 ms at T_a = 10 ms; the simulated loop with a 10 ms lag oscillates below it
    and is quiet above it."""
    mu = claims.circle_mu_range()[1]
    preds = [claims.fast_mode_xi_min(mu, paper.SAMPLE_TIME, ta) for ta in (0.0, 2.5e-3, 1e-2, 5e-2)]
    assert all(b > a for a, b in zip(preds, preds[1:], strict=False))
    p = preds[2]
    assert claims.lag_run(1.15 * p, 1e-2)["stable"]
    off = claims.lag_run(0.85 * p, 1e-2)
    assert not off["stable"] and off["max_jitter"] > claims.LAG_JITTER
