"""suggest_gains: the recipe's steps, each checked against an independent computation."""

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin import tuning
from vfc_pin.exceptions import InputError, ShapeError
from vfc_pin.fields import JointPointAttractor, PaperCircle, task_to_joint

TS = 0.0025
Q0 = np.deg2rad([45.0, 90.0])


@pytest.fixture(scope="module")
def paper_field(arm):
    return task_to_joint(PaperCircle(), arm)


@pytest.fixture(scope="module")
def paper_gains(arm, paper_field):
    return tuning.suggest_gains(arm, TS, paper_field, Q0)


def _similar_eigs(arm, Mbar, Qs):
    return np.array([np.sort(np.linalg.eigvals(np.linalg.solve(arm.mass_matrix(q), Mbar)).real) for q in Qs])


# --------------------------------------------------------------------------- the region
def test_flow_region_follows_the_flow(arm):
    """For ϑ = K(q_d − q) the flow is q_d + (q0 − q_d) e^{−Kt}: Euler with h <= 10 ms follows it."""
    q_d, K = np.array([0.2, 0.5]), 2.0
    field = JointPointAttractor(q_d, K, robot=arm)
    reg = tuning.flow_region(arm, field, Q0, horizon=3.0, spread=0.0, points=31)
    assert reg.kind == "flow" and reg.flow_time == pytest.approx(3.0)
    assert reg.path.shape == (31, 2) and reg.samples.shape == (31, 2)
    np.testing.assert_allclose(reg.path[0], Q0)
    exact_end = q_d + (Q0 - q_d) * np.exp(-K * 3.0)
    np.testing.assert_allclose(reg.path[-1], exact_end, atol=0.01 * np.abs(Q0 - q_d).max())
    # evenly spaced in time: the distance to q_d shrinks by the same factor from point to point
    r = np.linalg.norm(reg.path - q_d, axis=1)
    ratios = r[1:] / r[:-1]
    np.testing.assert_allclose(ratios, np.exp(-K * 0.1), rtol=0.02)
    # neighbours: one per point, within ±spread of it
    near = tuning.flow_region(arm, field, Q0, horizon=3.0, spread=0.05, points=31, seed=1)
    assert near.samples.shape == (62, 2)
    assert np.all(np.abs(near.samples[31:] - near.path) <= 0.05 + 1e-12)
    assert "within ±0.05 rad" in near.describe()


def test_flow_region_stops_at_rest_and_sees_the_limits(arm):
    at_rest = tuning.flow_region(arm, JointPointAttractor(Q0, 1.0), Q0, spread=0.0)
    assert at_rest.flow_time == 0.0 and len(at_rest.path) == 1
    far = np.array([2.5, 3.5])  # beyond the elbow's limit of the paper arm
    assert far[1] > arm.model.upperPositionLimit[1]
    reg = tuning.flow_region(arm, JointPointAttractor(far, 3.0), Q0, horizon=5.0, spread=0.0)
    assert reg.outside_limits > 0.3 and "outside the joint limits" in reg.describe()
    g = tuning.suggest_gains(arm, TS, JointPointAttractor(far, 3.0), Q0, horizon=5.0)
    (note,) = [n for n in g.notes if "leaves the joint limits" in n]
    # it names the joint, where and when, and how much of the flow is outside
    name = arm.model.names[2]
    hi = arm.model.upperPositionLimit[1]
    assert f"joint {name!r}" in note and f"limits [{arm.model.lowerPositionLimit[1]:.4g}, {hi:.4g}]" in note
    assert f"{100 * g.region.outside_limits:.0f} % of the flow is outside them" in note
    assert "outside the joint limits" in g.region.describe() and note in str(g)


def test_joint_range_region(arm):
    reg = tuning.joint_range_region(arm, samples=50, seed=3)
    lo, hi = arm.model.lowerPositionLimit, arm.model.upperPositionLimit
    assert reg.samples.shape == (50, 2) and np.all(reg.samples >= lo) and np.all(reg.samples <= hi)
    assert reg.kind == "joint range" and reg.describe() == "50 random configurations within the joint limits"


# --------------------------------------------------------------------------- the gains
def test_mbar_is_the_harmonic_mean_inertia_on_the_flow(arm, paper_field, paper_gains):
    g = paper_gains
    reg = tuning.flow_region(arm, paper_field, Q0, seed=0)
    np.testing.assert_array_equal(g.region.path, reg.path)
    harmonic = np.linalg.inv(np.mean([np.linalg.inv(arm.mass_matrix(q)) for q in reg.path], axis=0))
    np.testing.assert_allclose(g.Mbar, harmonic, rtol=1e-10)
    ev = _similar_eigs(arm, g.Mbar, reg.samples)
    assert float(g.lambda_min) == pytest.approx(ev[:, 0].min(), rel=1e-9)
    assert float(g.lambda_max) == pytest.approx(ev[:, -1].max(), rel=1e-9)
    assert 0.8 < float(g.lambda_min) < 1.0 < float(g.lambda_max) < 1.25  # close to M where the arm goes
    # the flow reaches the circle: the region is where the experiment runs
    circle = PaperCircle()
    assert circle.distance(arm.task_position(reg.path[-1])) < 2e-3


def test_xi_keeps_the_margin_on_the_region(arm, paper_field, paper_gains):
    g = paper_gains
    assert float(g.min_xi) == pytest.approx(TS * float(g.lambda_max) / 2)
    assert g.min_xi_range is None  # judged on the region, not the joint range
    assert g.xi == pytest.approx(2.0 * float(g.min_xi))
    # whole_range=True: also at least the bound over the whole joint range
    wide = tuning.suggest_gains(arm, TS, paper_field, Q0, whole_range=True)
    full = tuning.min_xi(arm, wide.Mbar, TS)
    assert float(wide.min_xi_range) == pytest.approx(float(full))
    assert wide.xi == pytest.approx(max(2.0 * float(wide.min_xi), float(full)))
    # a large margin makes ξ follow it; without the range bound only the margin counts
    big = tuning.suggest_gains(arm, TS, margin=30.0, samples=300)  # no field: the joint range
    assert big.xi == pytest.approx(30.0 * float(big.min_xi))
    assert "no field" in " ".join(big.assumptions)


def test_kr_from_the_sample_rate_and_the_field(arm, paper_gains):
    g = paper_gains
    assert g.Kr == pytest.approx(min(1.0 / (2.0 * g.xi), 10.0 * g.field_rate))
    assert 2.0 < g.field_rate < 5.0  # the circle's normal rate k0 (2 r0)² / ε = 3.2 1/s near the curve
    # a joint attractor K(q_d − q): Dϑ = −K I, so ω_f = K, and K_r <= 10 K
    slow = tuning.suggest_gains(arm, TS, JointPointAttractor([0.3, 0.9], 0.5), Q0, samples=300)
    assert slow.field_rate == pytest.approx(0.5, rel=1e-6)
    assert slow.Kr == pytest.approx(min(1.0 / (2.0 * slow.xi), 10 * 0.5))
    assert slow.Kr == pytest.approx(5.0) and "10 ω_f" in "\n".join(slow.reasons())
    # a separation of 10: K_r halves
    sep = tuning.suggest_gains(
        arm, TS, JointPointAttractor([0.3, 0.9], 50.0), Q0, separation=10.0, samples=300
    )
    assert sep.Kr == pytest.approx(1.0 / (10.0 * sep.xi))


def test_gravity_decides_the_model_estimate(arm, paper_field, paper_gains):
    g = paper_gains
    q = g.gravity_sag.q_worst
    sag = np.linalg.norm(arm.task_jacobian(q) @ np.linalg.solve(g.Mbar, arm.gravity_torque(q))) * g.xi / g.Kr
    assert float(g.gravity_sag) == pytest.approx(sag, rel=1e-12)
    assert float(g.gravity_sag) < g.sag_tolerance and g.model_estimate is None
    # ξ ten times larger and K_r ten times smaller: a hundred times the deflection -> φ̄ from the model
    slow = tuning.suggest_gains(arm, TS, paper_field, Q0, xi=10 * g.xi, Kr=g.Kr / 10)
    assert float(slow.gravity_sag) == pytest.approx(100 * float(g.gravity_sag), rel=1e-9)
    assert slow.model_estimate is arm and "φ̄ = ĝ(q)" in "\n".join(slow.reasons())
    # gravity share of the torque limits, and the note when it exceeds them
    load = max(np.max(np.abs(arm.gravity_torque(q)) / arm.torque_limits) for q in g.region.path)
    assert float(g.gravity_load) == pytest.approx(load)
    weak = tuning.suggest_gains(arm, TS, paper_field, Q0, torque_limits=[10.0, 15.0])
    assert float(weak.gravity_load) > 1 and any("no gains can hold" in n for n in weak.notes)


def test_given_gains_are_kept_and_judged(arm, paper_field):
    g = tuning.suggest_gains(arm, TS, paper_field, Q0, Mbar=np.diag([3.0, 0.2]), xi=0.002, Kr=[6.6, 6.6])
    np.testing.assert_array_equal(g.Mbar, np.diag([3.0, 0.2]))
    np.testing.assert_array_equal(g.Kr, np.diag([6.6, 6.6]))
    assert g.xi == 0.002 and any("below min_xi" in n and "unstable" in n for n in g.notes)
    assert not g.alpha.satisfied  # the paper's M̄ fails Lemma 1 on the region too
    assert float(g.alpha) == pytest.approx(
        max(
            np.linalg.norm(np.linalg.solve(arm.mass_matrix(q), g.Mbar) - np.eye(2), 2)
            for q in g.region.samples
        )
    )


def test_texts(paper_gains):
    g = paper_gains
    line = repr(g)
    assert "\n" not in line and line.startswith("GainSuggestion(Mbar=<2x2, diagonal [")
    assert f"xi={g.xi:.4g}" in line and f"Kr={g.Kr:.4g}" in line and "model_estimate=None" in line
    text = str(g)
    for part in ("Why:", "Assumed:", "Lemma 1", "sufficient, not", "Boundary layer (22)", "2 × min_xi"):
        assert part in text, part
    kw = g.controller_kwargs()
    assert set(kw) == {"Mbar", "Kr", "xi", "sample_time", "model_estimate"} and kw["sample_time"] == TS


def test_suggested_controller_runs(arm, paper_field, paper_gains):
    ctrl = vfc.control.RobustVFC(
        paper_field, **paper_gains.controller_kwargs(), torque_limits=arm.torque_limits
    )
    res = vfc.simulate(arm, ctrl, Q0, duration=6.0, friction=True, torque_limits=True)
    s = res.summary(transient=4.5)
    assert s["lost"] is False and s["max_distance"] < 2e-3


# --------------------------------------------------------------------------- bad input
def test_bad_input(arm, paper_field):
    with pytest.raises(InputError, match="sample_time must be finite and > 0"):
        tuning.suggest_gains(arm, 0.0, paper_field, Q0)
    with pytest.raises(InputError, match=r"margin must be >= 1"):
        tuning.suggest_gains(arm, TS, paper_field, Q0, margin=0.5)
    with pytest.raises(InputError, match="map it first: vfc_pin.fields.task_to_joint"):
        tuning.suggest_gains(arm, TS, PaperCircle(), Q0)
    with pytest.raises(InputError, match=r"field is for \(nq, nv\) = \(3, 3\), but the robot has \(2, 2\)"):
        tuning.suggest_gains(arm, TS, JointPointAttractor(np.zeros(3)), Q0)
    with pytest.raises(ShapeError, match=r"q0 has shape \(3,\)"):
        tuning.suggest_gains(arm, TS, paper_field, np.zeros(3))
    with pytest.raises(ShapeError, match="torque_limits has shape"):
        tuning.suggest_gains(arm, TS, paper_field, Q0, torque_limits=[1.0, 2.0, 3.0])
    with pytest.raises(InputError, match="torque_limits must be > 0"):
        tuning.suggest_gains(arm, TS, paper_field, Q0, torque_limits=[0.0, 2.0])
    with pytest.raises(InputError, match="Mbar must be positive definite"):
        tuning.suggest_gains(arm, TS, paper_field, Q0, Mbar=[1.0, -1.0])
    with pytest.raises(InputError, match="horizon must be finite and > 0"):
        tuning.suggest_gains(arm, TS, paper_field, Q0, horizon=0.0)
    with pytest.raises(InputError, match="robot must be a vfc_pin.Robot"):
        tuning.suggest_gains("arm", TS)
    with pytest.raises(InputError, match="not finite"):
        tuning.flow_region(arm, _NaNField(), Q0)


class _NaNField(vfc.fields.JointField):
    nq = nv = 2

    def velocity_and_rate(self, q, v):
        return np.full(2, np.nan), np.zeros(2)
