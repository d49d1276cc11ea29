"""The fused two-joint simulator loop (``fast_path``) against the array loop it replaces."""

from __future__ import annotations

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin.control import PIVFC, InverseDynamicsVFC, RobustVFC
from vfc_pin.fields import PaperCircle, TaskPointAttractor, ellipse, task_to_joint

Q0 = np.deg2rad([45.0, 90.0])


@pytest.fixture(scope="module")
def arm():
    return vfc.paper_arm()


@pytest.fixture(scope="module")
def jf(arm):
    return task_to_joint(PaperCircle(), arm)


def _controllers(arm, jf):
    lim = arm.torque_limits
    return {
        "robust": lambda: RobustVFC(jf, Mbar=np.diag([3.0, 0.2]), Kr=6.6, xi=0.025, torque_limits=lim),
        "robust_full": lambda: RobustVFC(
            jf,
            Mbar=[[3.0, 0.1], [0.1, 0.2]],
            Kr=[6.6, 5.0],
            xi=0.02,
            torque_limits=[25.0, 2.0],
            arw_gain=3.0,
            model_estimate=arm,
        ),  # fmt: skip  (saturated about half the time; with [20, 1] the loop is chaotic: a 1e-15 rad
        # change of q0 moves q by 3e-3 rad within 3 s in the array loop itself, so no comparison holds)
        "robust_nolimits": lambda: RobustVFC(jf, Mbar=np.diag([3.0, 0.2]), Kr=6.6, xi=0.025),
        "pi": lambda: PIVFC(jf, Mbar=np.diag([3.0, 0.2]), Kr=6.6, xi=0.025, torque_limits=[40.0, 2.0]),
        "pi_windup": lambda: PIVFC(
            jf,
            Mbar=np.diag([3.0, 0.2]),
            Kr=6.6,
            xi=0.025,
            torque_limits=[40.0, 2.0],
            arw_gain=2.0,
            anti_windup=False,
        ),  # fmt: skip
        "exact": lambda: InverseDynamicsVFC(
            jf, arm, Kr=6.6, sample_time=0.0025, torque_limits=lim, friction=True
        ),
    }


def _both(arm, make, duration=3.0, **opts):
    out = []
    for fast in (True, False):
        ctrl = make()
        res = vfc.simulate(arm, ctrl, Q0, duration=duration, progress=False, fast_path=fast, **opts)
        assert res.info["fast_path"] is fast
        out.append((res, ctrl))
    return out


def _assert_close(a: vfc.SimulationResult, b: vfc.SimulationResult, rtol: float = 1e-8) -> None:
    assert len(a) == len(b) and a.diverged == b.diverged
    for name in (
        "q",
        "v",
        "q_measured",
        "v_measured",
        "tau",
        "tau_command",
        "desired_velocity",
        "task_position",
    ):
        x, y = getattr(a, name), getattr(b, name)
        scale = 1.0 + float(np.max(np.abs(y)))
        assert np.max(np.abs(x - y)) <= rtol * scale, name
    assert a.internals.keys() == b.internals.keys()
    for name in a.internals:
        x, y = a.internals[name], b.internals[name]
        assert x.shape == y.shape
        assert np.max(np.abs(x - y)) <= rtol * (1.0 + float(np.max(np.abs(y)))), name
    np.testing.assert_allclose(a.distance, b.distance, rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", ["robust", "robust_full", "robust_nolimits", "pi", "pi_windup", "exact"])
@pytest.mark.parametrize(
    "opts",
    [
        dict(friction=True, torque_limits=True),
        dict(velocity="backward_difference", noise_std=2e-6, seed=3),
        dict(friction=True, torque_limits=[30.0, 1.5]),  # the plant's limits differ from the controller's
    ],
    ids=["friction", "noise", "plant_limits"],
)
def test_fused_loop_equals_array_loop(arm, jf, name, opts) -> None:
    (a, ca), (b, cb) = _both(arm, _controllers(arm, jf)[name], **opts)
    _assert_close(a, b)
    # The controller is left in the state the array loop leaves it in.
    for key, val in cb.internals().items():
        np.testing.assert_allclose(ca.internals()[key], val, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(ca.tau, cb.tau, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(ca.desired_velocity, cb.desired_velocity, rtol=1e-8, atol=1e-10)


def test_fused_loop_saturates_and_winds_the_observer_as_the_array_loop(arm, jf) -> None:
    make = _controllers(arm, jf)["robust_full"]
    (a, _), (b, _) = _both(arm, make, friction=True)
    assert np.mean(np.any(a.tau != a.tau_command, axis=1)) > 0.01  # the controller saturates: ARW runs
    _assert_close(a, b)
    np.testing.assert_allclose(a.internals["z_arw"], b.internals["z_arw"], rtol=1e-8, atol=1e-12)


def test_fused_loop_with_the_papers_encoders_gives_the_same_metrics(arm, jf) -> None:
    """With encoders a 1e-13 rad difference can flip a count: the metrics agree, the samples nearly."""
    opts = dict(
        friction=True, torque_limits=True, encoder_counts=(1024000, 655360), velocity="backward_difference"
    )
    (a, _), (b, _) = _both(arm, _controllers(arm, jf)["robust"], duration=6.0, **opts)
    step = 2 * np.pi / np.array([1024000, 655360])
    for res in (a, b):  # measured on the encoder grid
        np.testing.assert_allclose(np.round(res.q_measured / step) * step, res.q_measured, rtol=0, atol=1e-15)
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-4)
    sa, sb = a.summary(transient=4.0), b.summary(transient=4.0)
    for key in ("rms_velocity_error", "max_distance", "time_to_reach"):
        assert np.isfinite(sa[key]) and np.isfinite(sb[key])
        np.testing.assert_allclose(sa[key], sb[key], rtol=0.05)


def test_fused_loop_reports_divergence_as_the_array_loop(arm, jf) -> None:
    make = lambda: RobustVFC(jf, Mbar=np.diag([3.0, 0.2]), Kr=6.6, xi=1e-4)  # far below min_xi  # noqa: E731
    (a, _), (b, _) = _both(arm, make, friction=True)
    assert a.diverged and b.diverged
    assert a.diverged_reason == b.diverged_reason
    assert abs(a.diverged_time - b.diverged_time) <= 0.0025 + 1e-12
    assert np.isfinite(a.q).all() and np.isfinite(a.v).all()
    assert a.summary()["diverged"] is True and a.summary()["diverged_reason"] == a.diverged_reason


@pytest.mark.parametrize(
    "field",
    [ellipse((0.35, 0.3), (0.15, 0.08), angle=0.3), TaskPointAttractor((0.3, 0.4), gain=2.0)],
    ids=["ellipse", "point"],
)
def test_other_planar_fields_use_the_fused_loop(arm, field) -> None:
    jf = task_to_joint(field, arm)
    make = lambda: RobustVFC(jf, Mbar=np.diag([3.0, 0.2]), Kr=6.6, xi=0.025, torque_limits=arm.torque_limits)  # noqa: E731
    (a, _), (b, _) = _both(arm, make, friction=True, torque_limits=True)
    _assert_close(a, b)


def test_a_subclass_that_changes_the_law_gets_the_array_loop(arm, jf) -> None:
    class Damped(RobustVFC):
        def _step(self, q, v):
            return super()._step(q, v) - 0.5 * v

    res = vfc.simulate(arm, Damped(jf, Mbar=np.diag([3.0, 0.2])), Q0, duration=0.5, progress=False)
    assert res.info["fast_path"] is False
    assert RobustVFC(jf, Mbar=np.diag([3.0, 0.2]))._kernel2() is not None


def test_a_field_subclass_overriding_only_the_array_maths_is_honoured(arm) -> None:
    class Slower(PaperCircle):
        def _velocity_and_jacobian(self, y):
            nu, D = super()._velocity_and_jacobian(y)
            return 0.5 * nu, 0.5 * D

    jf2 = task_to_joint(Slower(), arm)
    make = lambda: RobustVFC(jf2, Mbar=np.diag([3.0, 0.2]), torque_limits=arm.torque_limits)  # noqa: E731
    (a, _), (b, _) = _both(arm, make, friction=True)
    assert a.info["fast_path"]
    _assert_close(a, b)
    q, v = np.array([0.7, 1.4]), np.array([0.2, -0.1])
    th, beta = jf2.velocity_and_rate(q, v)
    np.testing.assert_allclose(jf2._floats2()(0.7, 1.4, 0.2, -0.1), np.r_[th, beta], rtol=1e-12)


def test_planar_field_kernel_equals_velocity_and_rate_and_falls_back_near_singular(arm, jf) -> None:
    rate2 = jf._floats2()
    rng = np.random.default_rng(11)
    for _ in range(200):
        q, v = rng.uniform(-2.5, 2.5, 2), rng.standard_normal(2)
        th, beta = jf.velocity_and_rate(q, v)
        flag = jf.last_singular
        got = rate2(*q.tolist(), *v.tolist())
        np.testing.assert_allclose(got, np.r_[th, beta], rtol=1e-12, atol=1e-12)
        assert jf.last_singular == flag
    q = np.array([0.4, 1e-9])  # elbow straight: J singular, the damped mapping
    got = rate2(0.4, 1e-9, 0.1, 0.1)
    assert jf.last_singular and np.all(np.isfinite(got))
    th, beta = jf.velocity_and_rate(q, np.array([0.1, 0.1]))
    np.testing.assert_allclose(got, np.r_[th, beta], rtol=1e-12)


@pytest.mark.parametrize("name", ["robust", "robust_full", "pi", "pi_windup", "exact"])
def test_controller_kernel_step_equals_step(arm, jf, name) -> None:
    make = _controllers(arm, jf)[name]
    ca, cb = make(), make()
    rng = np.random.default_rng(2)
    Q, V = rng.uniform(0.3, 1.5, (60, 2)), rng.standard_normal((60, 2))
    ca.reset(Q[0], V[0])
    cb.reset(Q[0], V[0])
    kernel = cb._kernel2()
    assert kernel is not None and kernel.names == tuple(ca.internals())
    for q, v in zip(Q, V, strict=True):
        tau = ca._step(q, v).copy()
        row = kernel.step(*q.tolist(), *v.tolist())
        inner = [ca.internals()[k] for k in kernel.names]
        want = np.concatenate([ca.tau_command, tau, ca.desired_velocity, *inner])
        np.testing.assert_allclose(row, want, rtol=1e-12, atol=1e-12)


def test_recorder_planar_pass_matches_the_field(arm, jf) -> None:
    res = vfc.simulate(
        arm, _controllers(arm, jf)["robust"](), Q0, duration=1.0, encoder_counts=(1024000, 655360),
        velocity="backward_difference", progress=False,
    )  # fmt: skip
    np.testing.assert_array_equal(res.desired_velocity, jf.velocities(res.q))
    np.testing.assert_allclose(res.task_position, [arm.task_position(q) for q in res.q], rtol=0, atol=1e-15)
