"""The stick-slip friction plant: the slider, stiction, the smooth model's limit, warnings, with_friction."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

import vfc_pin as vfc
from vfc_pin import paper
from vfc_pin.control.base import Controller
from vfc_pin.exceptions import InputError, NonFiniteError, ShapeError, VfcWarning
from vfc_pin.fields import JointPointAttractor
from vfc_pin.simulate.plant import Plant
from vfc_pin.simulate.stick_slip import box_qp

TS = 0.0025
Q0 = np.deg2rad(paper.Q0_DEG)
UR5_Q0 = np.array([0.3, -1.2, 1.5, -1.9, -1.57, 0.4])
UR_VISCOUS, UR_COULOMB = (2.0, 2.0, 1.5, 0.5, 0.5, 0.5), (5.0, 5.0, 3.0, 1.0, 1.0, 1.0)


def slider_urdf(mass: float, damping: float, friction: float) -> str:
    """A horizontal slider: one prismatic joint along x carrying ``mass`` [kg]."""
    return f"""<robot name="slider">
  <link name="base"/>
  <link name="cart">
    <inertial>
      <mass value="{mass}"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="x" type="prismatic">
    <parent link="base"/><child link="cart"/><axis xyz="1 0 0"/>
    <limit lower="-100" upper="100" effort="1000" velocity="100"/>
    <dynamics damping="{damping}" friction="{friction}"/>
  </joint>
</robot>"""


class Schedule(Controller):
    """τ_k = u(t_k): a torque (force) schedule, whatever the state."""

    def __init__(self, field, u, sample_time):
        super().__init__(field, sample_time, None)
        self.u, self.k = u, 0

    def reset(self, q, v):
        self._checked_reset(q, v)
        self.k = 0

    def step(self, q, v):
        tau = np.atleast_1d(np.asarray(self.u(self.k * self.sample_time), dtype=float))
        self.k += 1
        return tau


def schedule(robot, u, q0, Ts=TS):
    return Schedule(JointPointAttractor(q0, 1.0, robot=robot), u, Ts)


def exact_slider(x, v, u, m, Fv, Fc, T):
    """The slider m ẍ = u − F_v ẋ − F_c sign(ẋ), with stiction, over T [s] under a constant u: closed form."""
    t = 0.0
    while t < T:
        if v == 0.0:
            if abs(u) <= Fc:
                return x, 0.0  # stuck until u changes
            s = math.copysign(1.0, u)
        else:
            s = math.copysign(1.0, v)
        left = T - t
        if Fv == 0.0:
            a = (u - Fc * s) / m
            stop = -v / a if a * s < 0 else math.inf
            dt = min(left, stop)
            x, v = x + v * dt + 0.5 * a * dt * dt, (0.0 if dt == stop else v + a * dt)
        else:
            tau, w = m / Fv, (u - Fc * s) / Fv  # time constant, terminal speed of this mode
            stop = tau * math.log((v - w) / -w) if w * s < 0 and v != 0.0 else math.inf
            dt = min(left, stop)
            e = math.exp(-dt / tau)
            x, v = x + w * dt + tau * (v - w) * (1.0 - e), (0.0 if dt == stop else w + (v - w) * e)
        t += dt
    return x, v


# ---------------------------------------------------------------- slip: the analytic slider
@pytest.mark.parametrize(
    "Fv, u, v0",
    [
        (0.0, lambda t: 0.0, 1.0),  # slides to a stop at t = m v0 / F_c, then stays
        (1.5, lambda t: 1.0, 1.0),  # viscous too, a force below F_c: stops and sticks
        (1.5, lambda t: 4.0 * math.sin(2.0 * math.pi * 1.3 * t) + 0.5, 0.0),  # stick, slip, reverse, stick
    ],
    ids=["coulomb", "viscous", "stick_slip"],
)
def test_slider_matches_its_analytic_solution(Fv, u, v0):
    m, Fc = 2.0, 3.0
    robot = vfc.Robot.from_urdf(slider_urdf(m, Fv, Fc), ee_frame="cart", task_axes="x")
    res = vfc.simulate(robot, schedule(robot, u, [0.0]), [0.0], [v0], duration=2.0, friction=True)
    x, v = 0.0, v0
    X, V = [x], [v]
    for k in range(len(res) - 1):
        x, v = exact_slider(x, v, u(k * TS), m, Fv, Fc, TS)
        X.append(x)
        V.append(v)
    X, V = np.array(X), np.array(V)
    assert res.info["friction_events"] >= 1
    # One RK4 step per 2.5 ms sample, the stops found by regula falsi: measured 2.3e-15, 8.7e-14 and
    # 1.1e-14 m (4e-19, 6.7e-14 and 8.9e-15 m/s).
    np.testing.assert_allclose(res.q[:, 0], X, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.v[:, 0], V, rtol=0, atol=1e-12)
    # where the exact solution is at rest, the slider is exactly at rest
    np.testing.assert_array_equal(res.v[V == 0.0, 0], 0.0)
    if v0 and Fv == 0.0:
        t_stop = m * v0 / Fc
        assert np.all(res.v[res.t > t_stop] == 0.0) and np.all(res.v[res.t < t_stop] > 0.0)
        assert res.q[-1, 0] == pytest.approx(m * v0**2 / (2 * Fc), abs=1e-14)


def test_stiff_viscous_joint_is_exact_in_one_step_per_sample():
    """A light joint with viscous friction (F_v / m = 1000 1/s): the integrating factor keeps one step."""
    m, Fv = 1e-3, 1.0
    robot = vfc.Robot.from_urdf(slider_urdf(m, Fv, 0.0), ee_frame="cart", task_axes="x")
    plant = Plant(robot, True, 0.02)
    plant.plan(TS, None)
    assert plant.exponential and plant.n_min == 1  # plain RK4 would need ⌈2.5 ms · 1200 / 0.5⌉ = 6
    u = lambda t: 2.0 if t < 0.1 else -1.0  # noqa: E731
    res = vfc.simulate(robot, schedule(robot, u, [0.0]), [0.0], duration=0.2, friction=True)
    assert res.info["rk4_steps"] == len(res) - 1
    X = [0.0]
    x, v = 0.0, 0.0
    for k in range(len(res) - 1):
        x, v = exact_slider(x, v, u(k * TS), m, Fv, 0.0, TS)
        X.append(x)
    np.testing.assert_allclose(
        res.q[:, 0], X, rtol=0, atol=1e-12
    )  # measured 2.8e-17 m (ETDRK4 is exact here)


# ---------------------------------------------------------------- stick
def test_arm_at_rest_held_by_friction_does_not_creep(arm):
    """F_c above the gravity torques (28.5, 1.3) N m: the arm stays where it is, exactly."""
    held = arm.with_friction(coulomb=(40.0, 2.0))
    zero = lambda t: np.zeros(2)  # noqa: E731
    res = vfc.simulate(held, schedule(held, zero, Q0), Q0, duration=2.0, friction=True)
    np.testing.assert_array_equal(res.q, np.tile(Q0, (len(res), 1)))
    np.testing.assert_array_equal(res.v, 0.0)
    assert res.info["rk4_steps"] == 0  # nothing moves, nothing to integrate
    # the smooth model creeps at ≈ v_s atanh(g / F_c) ≈ 0.02 rad/s
    smooth = vfc.simulate(held, schedule(held, zero, Q0), Q0, duration=2.0, friction="smooth")
    assert np.max(np.abs(smooth.q[-1] - Q0)) > 1e-2
    # joint 2 held by less than its gravity torque slides; joint 1 stays locked while it does
    slip = arm.with_friction(coulomb=(40.0, 1.0))
    res = vfc.simulate(slip, schedule(slip, zero, Q0), Q0, duration=0.5, friction=True)
    assert abs(res.q[-1, 1] - Q0[1]) > 1e-2
    np.testing.assert_array_equal(res.q[:, 0], Q0[0])


def test_six_joint_arm_at_rest_does_not_creep(ur5):
    g = ur5.gravity_torque(UR5_Q0)
    held = ur5.with_friction(viscous=UR_VISCOUS, coulomb=1.2 * np.abs(g) + 1.0)
    res = vfc.simulate(
        held, schedule(held, lambda t: np.zeros(6), UR5_Q0, 0.002), UR5_Q0, duration=1.0, friction=True
    )
    np.testing.assert_array_equal(res.q, np.tile(UR5_Q0, (len(res), 1)))
    np.testing.assert_array_equal(res.v, 0.0)


def test_a_joint_that_reverses_while_tracking_sticks_briefly(arm):
    """The paper's run: where a joint reverses on the circle it stops, stays (exactly) and goes back."""
    res = paper.paper_run(xi=0.025, duration=8.0)
    assert res.summary(transient=5.0)["max_distance"] < 0.015  # it tracks the circle
    found = []
    for j in range(2):
        z = np.concatenate([[0], (res.v[:, j] == 0.0).astype(int), [0]])
        starts, ends = np.flatnonzero(np.diff(z) == 1), np.flatnonzero(np.diff(z) == -1)
        for a, b in zip(starts, ends, strict=True):
            if res.t[a] > 1.0 and b - a >= 2 and b < len(res):
                assert np.all(res.q[a:b, j] == res.q[a, j])  # no creep while stuck
                if np.sign(res.v[a - 1, j]) == -np.sign(res.v[b, j]) != 0:
                    found.append((j, res.t[a], (b - a) * TS))
    # measured: joint 2 stuck for 0.62 s from 2.65 s and for 0.77 s from 5.95 s, then back
    assert found, "no joint stuck at a reversal"
    assert all(0.01 < d < 1.5 for _, _, d in found), found


# ---------------------------------------------------------------- the smooth model's limit
def smooth_reference(robot, q0, taus, Ts, vs):
    """solve_ivp (LSODA, rtol 1e-8, analytic Jacobian) on F_v v + F_c tanh(v / v_s), restarted per sample."""
    m, d, nv = robot.model, robot.model.createData(), robot.nv
    Fv, Fc = robot.viscous_friction, robot.coulomb_friction

    def f(t, y, tau):
        q, v = y[:nv], y[nv:]
        return np.concatenate([v, pin.aba(m, d, q, v, tau - Fv * v - Fc * np.tanh(v / vs))])

    def jac(t, y, tau):
        q, v = y[:nv], y[nv:]
        pin.computeABADerivatives(m, d, q, v, tau - Fv * v - Fc * np.tanh(v / vs))
        Minv = np.triu(d.Minv) + np.triu(d.Minv, 1).T
        th = np.tanh(v / vs)
        J = np.zeros((2 * nv, 2 * nv))
        J[:nv, nv:] = np.eye(nv)
        J[nv:, :nv] = d.ddq_dq
        J[nv:, nv:] = d.ddq_dv - Minv * (Fv + Fc / vs * (1.0 - th * th))[None, :]
        return J

    y, Q = np.concatenate([q0, np.zeros(nv)]), [q0]
    for tau in taus:
        y = solve_ivp(f, (0.0, Ts), y, "LSODA", jac=jac, args=(tau,), rtol=1e-8, atol=1e-11).y[:, -1]
        Q.append(y[:nv])
    return np.array(Q)


def replay(robot, q0, taus, Ts, substeps=None):
    """The stick-slip plant under the torques ``taus`` (one per sample) from rest: q per sample, events."""
    plant = Plant(robot, True, 0.02)
    plant.plan(Ts, substeps)
    advance, q, v = plant.advancer(), np.array(q0, dtype=float), np.zeros(robot.nv)
    Q = [q]
    for tau in taus:
        q, v, _ = advance(q, v, tau)
        Q.append(q)
    return np.array(Q), plant.events


def _paper_torques():
    res = paper.paper_run(xi=0.025, duration=1.0)  # starts at rest: joint 2 stuck for 0.26 s, then moves
    return vfc.paper_arm(), res.tau[:-1], TS


def _ur5_torques(ur5):
    robot = ur5.with_friction(viscous=UR_VISCOUS, coulomb=UR_COULOMB)
    t = 0.002 * np.arange(250)
    freq = 2.0 * np.array([1.0, 1.3, 1.7, 2.1, 2.9, 3.7])
    taus = robot.gravity_torque(UR5_Q0) + 1.5 * np.asarray(UR_COULOMB) * np.sin(2 * np.pi * freq * t[:, None])
    return robot, taus, 0.002


@pytest.mark.parametrize("case", ["paper", "ur5"])
def test_the_smooth_model_converges_to_the_plant_as_its_width_shrinks(case, ur5):
    """Same torques: the tanh model with v_s = 1e-4 and 1e-5 rad/s, integrated tightly, against the plant.

    The gap is the smooth model's own error (creep while the plant sticks, O(v_s)): it shrinks
    tenfold with v_s. Measured max |Δq|: paper arm (1 s) 4.0e-4 and 4.3e-5 rad; UR5 (0.5 s,
    F_c = (5, 5, 3, 1, 1, 1), every joint sticks and slips) 5.6e-5 and 6.0e-6 rad.
    """
    robot, taus, Ts = _paper_torques() if case == "paper" else _ur5_torques(ur5)
    q0 = Q0 if case == "paper" else UR5_Q0
    Q, events = replay(robot, q0, taus, Ts)
    assert events >= 1
    e4 = np.max(np.abs(smooth_reference(robot, q0, taus, Ts, 1e-4) - Q))
    e5 = np.max(np.abs(smooth_reference(robot, q0, taus, Ts, 1e-5) - Q))
    assert e5 < 5e-5, e5
    assert 5.0 < e4 / e5 < 20.0, (e4, e5)  # first order in v_s, towards the plant


@pytest.mark.parametrize("case", ["paper", "ur5"])
def test_one_step_per_sample_against_eight(case, ur5):
    """Step halving: 4th order between the events, the stops located: 1 vs 8 RK4 steps per sample."""
    robot, taus, Ts = _paper_torques() if case == "paper" else _ur5_torques(ur5)
    q0 = Q0 if case == "paper" else UR5_Q0
    (Q1, e1), (Q8, e8) = replay(robot, q0, taus, Ts, 1), replay(robot, q0, taus, Ts, 8)
    assert e1 == e8 >= 1
    assert np.max(np.abs(Q1 - Q8)) < 1e-8  # measured 6.1e-12 rad (paper), 2.1e-9 rad (UR5)


# ---------------------------------------------------------------- the mode problem
def test_box_qp_solves_its_kkt_conditions(rng):
    for n in (1, 2, 3, 5, 7):
        for _ in range(40):
            B = rng.standard_normal((n, n))
            A = B @ B.T + 0.1 * np.eye(n)
            b, c = 3.0 * rng.standard_normal(n), rng.uniform(0.1, 2.0, n)
            f = box_qp(A, b, c)
            a = b - A @ f  # the accelerations
            assert np.all(np.abs(f) <= c * (1 + 1e-14))
            inside = np.abs(f) < c
            np.testing.assert_allclose(a[inside], 0.0, atol=1e-10)  # stuck
            assert np.all(a[~inside] * np.sign(f[~inside]) >= -1e-10)  # sliding against its friction


# ---------------------------------------------------------------- warnings
def test_warns_when_friction_is_asked_of_a_plant_without_any(ur5, arm):
    ctrl = schedule(ur5, lambda t: np.zeros(6), UR5_Q0, 0.002)
    with pytest.warns(VfcWarning, match=r"has no friction.*with_friction\(viscous=\.\.\., coulomb=\.\.\.\)"):
        vfc.simulate(ur5, ctrl, UR5_Q0, duration=0.01, friction=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        vfc.simulate(ur5, ctrl, UR5_Q0, duration=0.01)  # no friction asked
        rubbed = ur5.with_friction(viscous=UR_VISCOUS, coulomb=UR_COULOMB)
        vfc.simulate(rubbed, ctrl, UR5_Q0, duration=0.01, friction=True)
        vfc.simulate(arm, schedule(arm, lambda t: np.zeros(2), Q0), Q0, duration=0.01, friction=True)


def test_warns_when_fixed_substeps_are_too_coarse(ur5):
    rubbed = ur5.with_friction(viscous=UR_VISCOUS, coulomb=UR_COULOMB)
    ctrl = schedule(rubbed, lambda t: np.zeros(6), UR5_Q0, 0.002)
    plant = Plant(rubbed, "smooth", 0.02)
    plant.plan(0.002, 4)
    assert plant.needed > 4
    with pytest.warns(VfcWarning, match=rf"substeps=4 is too coarse.*substeps={plant.needed} or more"):
        vfc.simulate(rubbed, ctrl, UR5_Q0, duration=0.01, friction="smooth", substeps=4)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        vfc.simulate(rubbed, ctrl, UR5_Q0, duration=0.01, friction="smooth", substeps=plant.needed)
        vfc.simulate(rubbed, ctrl, UR5_Q0, duration=0.01, friction=True, substeps=1)  # no smoothing width
        vfc.simulate(rubbed, ctrl, UR5_Q0, duration=0.01, friction=True)


# ---------------------------------------------------------------- with_friction and the options
def test_with_friction_is_a_copy_the_simulator_uses(arm):
    other = arm.with_friction(viscous=0.5, coulomb=[3.0, 1.0])
    np.testing.assert_array_equal(other.viscous_friction, [0.5, 0.5])
    np.testing.assert_array_equal(other.coulomb_friction, [3.0, 1.0])
    np.testing.assert_array_equal(arm.viscous_friction, [2.288, 0.175])  # the original is unchanged
    np.testing.assert_array_equal(arm.coulomb_friction, [7.17, 1.734])
    assert other.name.endswith("+friction") and other.model is not arm.model
    np.testing.assert_array_equal(arm.with_friction(coulomb=0.0).viscous_friction, arm.viscous_friction)
    ctrl = lambda r: schedule(r, lambda t: np.array([40.0, 2.0]), Q0)  # noqa: E731
    a = vfc.simulate(arm, ctrl(arm), Q0, duration=0.2, friction=True)
    b = vfc.simulate(other, ctrl(other), Q0, duration=0.2, friction=True)
    assert np.max(np.abs(a.q - b.q)) > 1e-3


@pytest.mark.parametrize(
    "kw, exc, match",
    [
        (dict(viscous=-1.0), InputError, r"viscous must be >= 0"),
        (dict(coulomb=[1.0, -0.5]), InputError, r"coulomb must be >= 0"),
        (dict(coulomb=[1.0, np.nan]), NonFiniteError, r"coulomb contains NaN"),
        (dict(viscous=np.inf), NonFiniteError, r"viscous contains NaN or infinity"),
        (dict(viscous=[1.0, 2.0, 3.0]), ShapeError, r"viscous has shape \(3,\), expected \(2,\)"),
        (dict(coulomb="much"), InputError, r"coulomb must be a number or an \(nv,\) array"),
    ],
)
def test_with_friction_rejects_bad_coefficients(arm, kw, exc, match):
    with pytest.raises(exc, match=match) as info:
        arm.with_friction(**kw)
    assert info.value.argument == next(iter(kw))


def test_friction_option_is_checked(arm):
    ctrl = schedule(arm, lambda t: np.zeros(2), Q0)
    with pytest.raises(InputError, match=r"friction must be False, True .* got 'tanh'"):
        vfc.simulate(arm, ctrl, Q0, friction="tanh")
    with pytest.raises(InputError, match=r"coulomb_width .* needs friction='smooth'"):
        vfc.simulate(arm, ctrl, Q0, friction=True, coulomb_width=0.01)
    res = vfc.simulate(arm, ctrl, Q0, duration=0.05, friction="smooth", coulomb_width=0.01)
    assert res.info["friction_model"] == "smooth" and res.info["coulomb_width"] == 0.01
    res = vfc.simulate(arm, ctrl, Q0, duration=0.05, friction=True)
    assert res.info["friction"] is True and res.info["friction_model"] == "coulomb"
