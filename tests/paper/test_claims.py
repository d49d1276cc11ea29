"""The paper's claims that had no test: eq. (6), Remark 11, Proposition 1 with φ̄ ≠ 0 and with M̄(q), the
region of attraction over initial velocity errors, and encoder noise against the smallest ξ.

The numbers in the comments were measured with these settings
(``PYTHONPATH=. python -m pytest -q tests/paper/test_claims.py``).
"""

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin import paper
from vfc_pin.paper import claims

ENCODER_STEP = 2 * np.pi / np.array(paper.ENCODER_COUNTS)  # [rad]


def test_eq6_the_exact_vfc_of_a_joint_point_attractor_is_computed_torque(arm, rng):
    """Remark 3, (6): ϑ = K_ϑ(q_d − q) makes (4) τ = φ − M[−K_1(q_d − q) + K_2 v],
    K_1 = K_rK_ϑ, K_2 = K_r + K_ϑ."""
    qd = np.array([0.7, 1.1])
    Kt, Kr = np.diag([2.0, 3.0]), np.diag([6.6, 4.0])
    ctrl = vfc.control.InverseDynamicsVFC(vfc.fields.JointPointAttractor(qd, Kt), arm, Kr=Kr)
    ctrl.reset(qd, np.zeros(2))
    K1, K2 = Kr @ Kt, Kr + Kt
    for _ in range(4):
        q, v = qd + 0.5 * rng.standard_normal(2), rng.standard_normal(2)
        phi = arm.gravity_torque(q) + arm.coriolis_matrix(q, v) @ v
        expected = phi - arm.mass_matrix(q) @ (-K1 @ (qd - q) + K2 @ v)
        np.testing.assert_allclose(ctrl.step(q, v), expected, rtol=1e-10, atol=1e-10)
    # ... which stabilises q_d on the exact plant: each e_i = (q − q_d)_i obeys ë + K_2 ė + K_1 e = 0,
    # roots s = −2, −6.6 (shoulder) and −3, −4 (elbow); from rest
    # e(t) = e(0)(s_b e^(s_a t) − s_a e^(s_b t))/(s_b − s_a)
    e0 = np.array([0.3, -0.4])
    res = vfc.simulate(arm, ctrl, qd + e0, duration=4.0, sample_time=paper.SAMPLE_TIME)
    for k in (400, 800):  # t = 1 and 2 s, where both joints' errors are of a size (the hold couples them)
        t = res.t[k]
        for i in range(2):
            sa, sb = np.sort(np.roots([1.0, K2[i, i], K1[i, i]]).real)[::-1]
            expected = e0[i] * (sb * np.exp(sa * t) - sa * np.exp(sb * t)) / (sb - sa)
            # the sampled (zero-order hold) loop: within 5 % of the continuous one
            assert res.q[k, i] - qd[i] == pytest.approx(expected, rel=0.05)
    assert np.abs(res.q[-1] - qd).max() < 1e-3 * np.abs(e0).max()


def test_remark11_the_pid_regulates_a_point_asymptotically_on_the_paper_plant(arm):
    """Remark 11: for ϑ = K_ϑ(q_d − q), constant M̄ and φ̄ = 0, the robust VFC is a linear PID and q → q_d,
    not only into a residual set: with stick-slip friction and the paper's encoders the error falls below one
    encoder count (measured: from 5 s on at most 7.4e-6 rad, 1.68e-6 rad at 6 s, for K_ϑ = 3 s⁻¹), where the
    controller sees no error left to integrate."""
    qd = np.deg2rad([60.0, 60.0])
    field = vfc.fields.JointPointAttractor(qd, 3.0)
    ctrl = vfc.control.RobustVFC(
        field, paper.MBAR, paper.KR, 0.025, paper.SAMPLE_TIME, torque_limits=arm.torque_limits
    )
    res = paper.simulate_paper(arm, ctrl, duration=6.0)  # from q(0) = (45°, 90°), 0.52 rad away
    assert res.info["friction_model"] == "coulomb"
    late = np.abs(res.q[res.t >= 5.0] - qd)
    assert np.all(late < ENCODER_STEP)  # below one count on each joint: nothing is left to correct
    assert np.abs(res.q[-1] - qd).max() < 1e-5 * np.abs(res.q[0] - qd).max()  # 3.2e-6 of the start


@pytest.mark.parametrize("variant", ["phi_bar", "mbar_q"])
def test_proposition1_holds_with_phi_bar_and_with_a_configuration_dependent_mbar(arm, variant):
    """Prop. 1 holds for φ̄ ≠ 0 and M̄(q) too (the paper says so after its proof): practical stability,
    the residual shrinking with ξ. φ̄ = ĝ + Ĉq̇ of a model with a 0.3 kg payload the plant does not have;
    M̄(q) the inertia of a model with masses 1.3 times the plant's. Measured after 4 s of 8 s runs: rms e_r
    0.087 -> 0.036 rad/s (φ̄) and 0.143 -> 0.049 rad/s (M̄(q)) from ξ = 80 to 25 ms."""
    jf = paper.joint_field(arm)
    if variant == "phi_bar":
        kw = {"Mbar": paper.MBAR, "model_estimate": arm.with_payload(0.3)}
    else:
        heavy = arm.with_scaled_masses(1.3)
        kw = {"Mbar": heavy.mass_matrix}
    rms, dist = {}, {}
    for xi in (0.08, 0.025):
        ctrl = vfc.control.RobustVFC(
            jf, Kr=paper.KR, xi=xi, sample_time=paper.SAMPLE_TIME, torque_limits=arm.torque_limits, **kw
        )
        s = paper.simulate_paper(arm, ctrl, duration=8.0).summary(transient=4.0)
        rms[xi], dist[xi] = s["rms_velocity_error"], s["max_distance"]
    assert rms[0.025] < 0.7 * rms[0.08] and dist[0.025] < dist[0.08]
    assert dist[0.025] < 0.02  # captured by the residual set


def test_captured_fraction_does_not_grow_with_the_initial_speed_error():
    """Prop. 1 over e_r(0): from q(0) = (45°, 90°), ξ = 80 ms, four directions of 20 rad/s, 12 s runs;
    measured 1 (at rest: one run) and 0.5 (the full study, 20 s runs and 8 directions: 1, 1, 1, 1, 0.75 for
    0, 2, 5, 10, 20 rad/s)."""
    res = claims.velocity_roa_study(
        (0.0, 20.0), xis=(0.08,), directions=4, duration=12.0, executor="serial", progress=False
    )
    rows = res.info["captured_fraction"]
    assert [r["speed"] for r in rows] == [0.0, 20.0] and res.info["errors"] == 0
    assert len(res.table) == 1 + 4  # speed 0 has no direction: one run
    frac = [r["captured_fraction"] for r in rows]
    assert frac[1] <= frac[0] == 1.0
    assert frac[1] < 1.0  # the grid reaches errors that are not all captured: the comparison has teeth


def test_the_smallest_stable_xi_grows_with_the_encoder_noise():
    """Sec. V-D: position noise σ reaches the command as ≈ M̄(1/ξ)√2σ/T_s. Three bisections on 3 s runs
    measured the brackets σ = 1e-4 rad -> (2.66, 4.34) ms, σ = 1e-3 rad -> (18.8, 30.7) ms (the full study:
    ξ_min 2.39, 3.46, 7.00, 23.2 ms for σ = 0, 1e-4, 3e-4, 1e-3 rad)."""
    res = claims.noise_study(
        (1e-4, 1e-3), xi_bracket=(1e-3, 0.05), bisections=3, duration=3.0, executor="serial", progress=False
    )
    rows = {r["noise_std"]: r for r in res.info["xi_min"]}
    lo, hi = rows[1e-4], rows[1e-3]
    assert np.isfinite([lo["xi_min"], hi["xi_min"], lo["largest_unstable"], hi["largest_unstable"]]).all()
    assert hi["largest_unstable"] >= lo["xi_min"]  # the brackets are ordered: they do not overlap
    assert hi["xi_min"] > 2.0 * lo["xi_min"]
