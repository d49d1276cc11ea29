"""simulate(disturbance=, actuator_lag=): a push on the plant and a first-order actuator (reference loop)."""

import math

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin.control import Controller
from vfc_pin.exceptions import InputError
from vfc_pin.fields import PaperCircle, task_to_joint

TS = 0.0025


class Schedule(Controller):
    """A controller that returns a fixed torque schedule τ(k), the plant-side tests' probe."""

    def __init__(self, field, schedule):
        super().__init__(field, TS, None)
        self.schedule = schedule
        self.k = 0

    def reset(self, q, v):
        self._checked_reset(q, v)
        self.k = 0

    def step(self, q, v):
        self._checked(q, v)
        tau = np.asarray(self.schedule(self.k), dtype=float)
        self.k += 1
        return self._saturate(tau).copy()


@pytest.fixture(scope="module")
def jf(arm):
    return task_to_joint(PaperCircle(), arm)


Q0 = np.deg2rad([45.0, 90.0])


def test_a_disturbance_acts_as_an_added_torque_on_the_plant_only(arm, jf):
    g = arm.gravity_torque(Q0)
    push = np.array([3.0, -0.5])

    def pulse(t):
        return push if 0.1 <= t < 0.2 else np.zeros(2)

    with_push = vfc.simulate(arm, Schedule(jf, lambda k: g), Q0, duration=0.5, disturbance=pulse, substeps=2)
    by_hand = vfc.simulate(
        arm, Schedule(jf, lambda k: g + pulse(k * TS)), Q0, duration=0.5, substeps=2, engine="reference"
    )
    assert np.array_equal(with_push.q, by_hand.q)
    assert np.allclose(with_push.tau, g)  # the recorded torque is the actuator's
    assert with_push.info["engine"] == "reference" and "pulse" in with_push.info["disturbance"]


def test_the_disturbance_is_checked_and_its_errors_propagate(arm, jf):
    ctrl = Schedule(jf, lambda k: np.zeros(2))
    with pytest.raises(InputError, match="disturbance must be a function"):
        vfc.simulate(arm, ctrl, Q0, duration=0.1, disturbance=np.ones(2))
    with pytest.raises(InputError, match=r"disturbance\(t\) must return a finite \(2,\) torque"):
        vfc.simulate(arm, ctrl, Q0, duration=0.1, disturbance=lambda t: np.ones(3))
    with pytest.raises(InputError, match="disturbance"):
        vfc.simulate(arm, ctrl, Q0, duration=0.1, disturbance=lambda t: "push")

    def broken(t):
        raise KeyError("user's own")

    with pytest.raises(KeyError, match="user's own"):
        vfc.simulate(arm, ctrl, Q0, duration=0.1, disturbance=broken)
    robust = vfc.control.RobustVFC(jf, np.diag([3.0, 0.2]))
    with pytest.raises(KeyError, match="user's own"):
        vfc.simulate(arm, robust, Q0, duration=0.1, disturbance=broken, engine="fastn")


@pytest.mark.parametrize(
    "opts", [{"actuator_lag": 0.01}, {"disturbance": "push"}, {"actuator_lag": 0.004, "disturbance": "push"}]
)
def test_the_compiled_loop_runs_a_lag_and_a_push_as_the_reference(arm, jf, opts):
    """Both engines: the same lagged torque, the same push, to 1e-8 (they were refused on fastn)."""
    opts = dict(opts)
    if opts.get("disturbance") == "push":
        opts["disturbance"] = lambda t: np.array([15.0, -2.0]) if 0.2 <= t < 0.3 else np.zeros(2)
    runs = []
    for engine in ("fastn", "reference"):
        ctrl = vfc.control.RobustVFC(jf, np.diag([3.0, 0.2]), torque_limits=arm.torque_limits)
        res = vfc.simulate(
            arm, ctrl, Q0, duration=1.0, friction=True, torque_limits=True, engine=engine, **opts
        )
        assert res.info["engine"] == engine
        runs.append(res)
    a, b = runs
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-8)
    np.testing.assert_allclose(a.tau, b.tau, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(a.tau_command, b.tau_command, rtol=1e-8, atol=1e-8)


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, "fast"])
def test_actuator_lag_must_be_a_positive_time(arm, jf, bad):
    with pytest.raises(InputError, match="actuator_lag"):
        vfc.simulate(arm, Schedule(jf, lambda k: np.zeros(2)), Q0, duration=0.1, actuator_lag=bad)


def test_the_lag_follows_the_exact_exponential_of_the_held_command(arm, jf):
    Ta = 0.01
    step = np.array([30.0, 2.0])

    def sched(k):
        return step if k >= 4 else np.zeros(2)

    res = vfc.simulate(
        arm, Schedule(jf, sched), Q0, duration=0.1, actuator_lag=Ta, torque_limits=(20.0, 15.0)
    )
    cmd = np.minimum(step, (20.0, 15.0))  # the lag follows the saturated command
    d, m = math.exp(-TS / Ta), Ta / TS * (1 - math.exp(-TS / Ta))
    k = np.arange(len(res)) - 4  # samples since the step
    a = np.where(k[:, None] >= 0, cmd * (1 - d ** np.maximum(k, 0))[:, None], 0.0)  # τ_a at each t_k
    expected = np.where(k[:, None] >= 0, cmd + (a - cmd) * m, 0.0)  # the sample's mean
    assert np.allclose(res.tau, expected, rtol=1e-12, atol=1e-12)
    assert np.allclose(res.tau_command[-1], step)  # the command itself is recorded unsaturated, unlagged


def test_a_vanishing_lag_is_no_lag(arm, jf):
    robust = vfc.control.RobustVFC(jf, np.diag([3.0, 0.2]))
    a = vfc.simulate(arm, robust, Q0, duration=0.5, actuator_lag=1e-9, friction=True, engine="reference")
    b = vfc.simulate(arm, robust, Q0, duration=0.5, friction=True, engine="reference")
    # the sample's mean differs from the command by (T_a/T_s) × the last change of the command
    bound = 1e-9 / TS * np.abs(np.diff(b.tau, axis=0)).max() * 1.01
    assert np.abs(a.tau - b.tau).max() <= bound and np.allclose(a.q, b.q, rtol=0, atol=1e-9)
