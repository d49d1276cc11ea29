"""The compiled loop on the paper's two-joint arm against its oracle, the reference loop.

The two-joint arm once had an engine of its own (``fast2``, floats); the compiled loop of the laws' one
bodies now runs it as fast, and ``engine="fast2"`` warns and runs ``"fastn"``.
"""

from __future__ import annotations

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin.control import PIVFC, InverseDynamicsVFC, RobustVFC
from vfc_pin.exceptions import InputError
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
        ),  # (saturated about half the time; with [20, 1] the loop is chaotic: a 1e-15 rad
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
        ),
        "exact": lambda: InverseDynamicsVFC(
            jf, arm, Kr=6.6, sample_time=0.0025, torque_limits=lim, friction=True
        ),
    }


def _both(arm, make, duration=3.0, **opts):
    out = []
    for engine in ("fastn", "reference"):
        ctrl = make()
        res = vfc.simulate(arm, ctrl, Q0, duration=duration, progress=False, engine=engine, **opts)
        assert res.info["engine"] == engine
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
def test_fastn_equals_the_reference_loop(arm, jf, name, opts) -> None:
    (a, ca), (b, cb) = _both(arm, _controllers(arm, jf)[name], **opts)
    _assert_close(a, b)
    # The controller is left in the state the reference loop leaves it in.
    for key, val in cb.internals().items():
        np.testing.assert_allclose(ca.internals()[key], val, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(ca.tau, cb.tau, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(ca.desired_velocity, cb.desired_velocity, rtol=1e-8, atol=1e-10)


def test_fastn_saturates_and_winds_the_observer_as_the_reference(arm, jf) -> None:
    make = _controllers(arm, jf)["robust_full"]
    (a, _), (b, _) = _both(arm, make, friction=True)
    assert np.mean(np.any(a.tau != a.tau_command, axis=1)) > 0.01  # the controller saturates: ARW runs
    _assert_close(a, b)
    np.testing.assert_allclose(a.internals["z_arw"], b.internals["z_arw"], rtol=1e-8, atol=1e-12)


def test_fastn_with_the_papers_encoders_gives_the_same_metrics(arm, jf) -> None:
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


def test_fastn_reports_divergence_as_the_reference(arm, jf) -> None:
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
def test_other_planar_fields_run_on_fastn(arm, field) -> None:
    jf = task_to_joint(field, arm)
    make = lambda: RobustVFC(jf, Mbar=np.diag([3.0, 0.2]), Kr=6.6, xi=0.025, torque_limits=arm.torque_limits)  # noqa: E731
    (a, _), (b, _) = _both(arm, make, friction=True, torque_limits=True)
    _assert_close(a, b)


def test_a_subclass_that_changes_the_law_gets_the_reference_loop(arm, jf) -> None:
    class Damped(RobustVFC):
        def step(self, q, v):
            return super().step(q, v) - 0.5 * np.asarray(v)

    res = vfc.simulate(arm, Damped(jf, Mbar=np.diag([3.0, 0.2])), Q0, duration=0.5, progress=False)
    assert res.info["engine"] == "reference"
    with pytest.raises(InputError, match="engine 'fastn' cannot run.*Damped has no compiled kernel"):
        vfc.simulate(arm, Damped(jf, Mbar=np.diag([3.0, 0.2])), Q0, duration=0.5, engine="fastn")
    assert Damped(jf, Mbar=np.diag([3.0, 0.2])).kernel() is None
    assert RobustVFC(jf, Mbar=np.diag([3.0, 0.2])).kernel() is not None


def test_a_subclass_that_overrides_only_repr_keeps_the_engine_bit_for_bit(arm, jf) -> None:
    class Named(RobustVFC):
        def __repr__(self):
            return "Named()"

    a = vfc.simulate(
        arm, Named(jf, Mbar=np.diag([3.0, 0.2])), Q0, duration=1.0, friction=True, progress=False
    )
    b = vfc.simulate(
        arm, RobustVFC(jf, Mbar=np.diag([3.0, 0.2])), Q0, duration=1.0, friction=True, progress=False
    )
    assert a.info["engine"] == b.info["engine"] == "fastn"
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.tau, b.tau)


def test_the_retired_fast2_name_warns_and_runs_the_compiled_loop(arm, jf) -> None:
    ctrl = RobustVFC(jf, Mbar=np.diag([3.0, 0.2]))
    with pytest.warns(FutureWarning, match="engine='fast2' is retired"):
        res = vfc.simulate(arm, ctrl, Q0, duration=0.1, engine="fast2", progress=False)
    assert res.info["engine"] == "fastn"


def test_unknown_engine_is_refused(arm, jf) -> None:
    with pytest.raises(InputError, match="engine must be one of 'auto', 'reference', 'fastn'.*'warp'"):
        vfc.simulate(arm, RobustVFC(jf, Mbar=np.diag([3.0, 0.2])), Q0, duration=0.1, engine="warp")


def test_a_task_field_subclass_keeps_its_own_maths_on_fastn(arm) -> None:
    class Slower(PaperCircle):
        def velocity_and_jacobian(self, y):
            nu, D = super().velocity_and_jacobian(y)
            return 0.5 * nu, 0.5 * D

    jf2 = task_to_joint(Slower(), arm)
    make = lambda: RobustVFC(jf2, Mbar=np.diag([3.0, 0.2]), torque_limits=arm.torque_limits)  # noqa: E731
    (a, _), (b, _) = _both(arm, make, friction=True)
    _assert_close(a, b)
    assert a.info["engine"] == "fastn"
    q, v = np.array([0.7, 1.4]), np.array([0.2, -0.1])
    th, beta = jf2.velocity_and_rate(q, v)
    th0 = task_to_joint(PaperCircle(), arm).velocity_and_rate(q, v)[0]
    np.testing.assert_allclose(th, 0.5 * th0, rtol=1e-12)  # the subclass's law, not PaperCircle's


@pytest.mark.parametrize("name", ["robust", "robust_full", "pi", "pi_windup", "exact"])
def test_the_kernel_sample_is_the_step(arm, jf, name) -> None:
    """What the compiled loop runs (``kernel().sample``) is what ``step`` runs: the same body, bit for bit."""
    make = _controllers(arm, jf)[name]
    ca, cb = make(), make()
    rng = np.random.default_rng(2)
    Q, V = rng.uniform(0.3, 1.5, (60, 2)), rng.standard_normal((60, 2))
    ca.reset(Q[0], V[0])
    cb.reset(Q[0], V[0])
    kernel = cb.kernel()
    assert kernel is not None and kernel.names == tuple(ca.internals())
    for q, v in zip(Q, V, strict=True):
        tau = ca.step(q, v)
        kernel.sample(q, v)
        np.testing.assert_array_equal(kernel.C[kernel.tau], tau)
        np.testing.assert_array_equal(kernel.C[kernel.tau_command], ca.tau_command)
        np.testing.assert_array_equal(kernel.C[kernel.theta], ca.desired_velocity)
        for key, row in zip(kernel.names, kernel.rows, strict=True):
            np.testing.assert_array_equal(kernel.C[row], ca.internals()[key])
    kernel.sync()
    for key, val in ca.internals().items():
        np.testing.assert_array_equal(cb.internals()[key], val)
