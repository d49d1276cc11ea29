"""Timed trajectories and the trackers of vfc_pin.control.tracking."""

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin.control import (
    CircleTrajectory,
    ComputedTorqueTracker,
    CurveTrajectory,
    PIDTracker,
    retimed_reference,
    trajectory_for,
)
from vfc_pin.exceptions import ControllerStateError, InputError, SingularityError
from vfc_pin.fields import PaperCircle, ellipse, task_to_joint

MBAR = np.diag([3.0, 0.2])
TS = 0.0025


@pytest.fixture(scope="module")
def jf(arm):
    return task_to_joint(PaperCircle(), arm)


@pytest.fixture(scope="module")
def start(arm):
    """The circle's point nearest the paper's y(q(0)), its trajectory, and q there (Newton on y(q))."""
    traj = trajectory_for(PaperCircle(), arm.task_position(np.deg2rad([45.0, 90.0])))
    q = np.deg2rad([45.0, 90.0])
    for _ in range(50):
        q = q + np.linalg.solve(arm.task_jacobian(q), traj.position(0.0) - arm.task_position(q))
    return traj, q


def fd_check(traj, times, h=1e-5):
    """ẏ and ÿ against central differences of y and ẏ."""
    for t in times:
        y, yd, ydd = traj.state(t)
        assert np.allclose(yd, (traj.position(t + h) - traj.position(t - h)) / (2 * h), atol=1e-7)
        assert np.allclose(ydd, (traj.velocity(t + h) - traj.velocity(t - h)) / (2 * h), atol=1e-5)
        assert np.linalg.norm(yd) == pytest.approx(traj.speed, rel=1e-9)


@pytest.mark.parametrize("clockwise", [False, True])
def test_circle_trajectory_derivatives_speed_and_period(clockwise):
    traj = CircleTrajectory((0.318, 0.318), 0.2, 0.1, start_angle=0.3, clockwise=clockwise)
    fd_check(traj, [0.0, 1.3, 7.7])
    assert traj.period == pytest.approx(2 * np.pi * 0.2 / 0.1)
    assert np.allclose(traj.position(traj.period), traj.position(0.0), atol=1e-12)
    y0 = traj.position(0.0)
    assert np.hypot(*(y0 - traj.center)) == pytest.approx(0.2)
    # the direction: counter-clockwise has a positive angular rate about the centre
    d, v = y0 - traj.center, traj.velocity(0.0)
    assert np.sign(d[0] * v[1] - d[1] * v[0]) == (-1 if clockwise else 1)


def test_curve_trajectory_matches_the_circle_and_has_exact_derivatives():
    circ = CircleTrajectory((0.3, 0.1), 0.2, 0.1)
    points = circ.positions(np.linspace(0.0, circ.period, 120, endpoint=False))
    spline = CurveTrajectory(points, 0.1)
    assert spline.length == pytest.approx(2 * np.pi * 0.2, rel=1e-6)
    fd_check(spline, [0.0, 0.77, 5.0, 11.9])
    times = np.linspace(0.0, circ.period, 37)
    assert np.max(np.abs(spline.positions(times) - circ.positions(times))) < 1e-6
    # an ellipse's field gives a spline trajectory in its direction, from the nearest point
    ell = ellipse((0.3, 0.2), (0.2, 0.1), c0=0.05)
    tr = trajectory_for(ell, (0.5, 0.25))
    assert isinstance(tr, CurveTrajectory) and tr.speed == 0.05
    p0 = tr.position(0.0)
    assert ell.distance(p0) < 1e-6  # on the curve
    pts = ell.curve_points(400)
    assert np.linalg.norm(p0 - (0.5, 0.25)) <= np.min(np.linalg.norm(pts - (0.5, 0.25), axis=1)) + 2e-3
    nu = ell.velocity(tr.position(0.0))
    assert nu @ tr.velocity(0.0) > 0.9 * np.linalg.norm(nu) * 0.05


def test_trajectory_for_the_paper_circle_is_exact(arm):
    tr = trajectory_for(PaperCircle(), (0.636, 0.0))
    assert isinstance(tr, CircleTrajectory)
    assert np.allclose(tr.position(0.0), (0.318 + 0.2 / np.sqrt(2), 0.318 - 0.2 / np.sqrt(2)))
    assert tr.speed == 0.1 and not tr.clockwise


def test_trajectory_bad_input():
    with pytest.raises(InputError, match="radius"):
        CircleTrajectory(radius=0.0)
    with pytest.raises(InputError, match="points"):
        CurveTrajectory(np.zeros((3, 2)), 0.1)
    with pytest.raises(InputError, match="distinct"):
        CurveTrajectory(np.array([[0, 0], [1, 0], [1, 0], [0, 1.0]]), 0.1)
    with pytest.raises(InputError, match="TaskField"):
        trajectory_for("circle", (0, 0))


def test_timed_field_rate_is_its_derivative_along_the_motion(arm, jf, start, rng):
    traj, q0 = start
    ctrl = ComputedTorqueTracker(traj, arm, jf)
    h = 1e-6
    for _ in range(3):
        q = q0 + 0.1 * rng.standard_normal(2)
        v = rng.standard_normal(2)
        t = float(rng.uniform(0, 10))
        theta, beta = ctrl.timed_field(q, v, t)
        tp = ctrl.timed_field(q + h * v, v, t + h)[0]
        tm = ctrl.timed_field(q - h * v, v, t - h)[0]
        assert np.allclose(beta, (tp - tm) / (2 * h), rtol=1e-6, atol=1e-6)
        # J ϑ_t = ẏ_d + K_ϑ (y_d − y)
        y_d, yd_d, _ = traj.state(t)
        assert np.allclose(arm.task_jacobian(q) @ theta, yd_d + 3.2 * (y_d - arm.task_position(q)))


def test_computed_torque_is_the_inverse_dynamics_of_the_timed_field(arm, jf, start, rng):
    traj, q0 = start
    ctrl = ComputedTorqueTracker(traj, arm, jf, K_theta=2.0, Kr=5.0, friction=True)
    q, v = q0 + 0.05 * rng.standard_normal(2), rng.standard_normal(2)
    ctrl.reset(q, v)
    ctrl.step(q, v)  # t = 0
    tau = ctrl.step(q, v)  # t = T_s
    theta, beta = ctrl.timed_field(q, v, TS)
    M, C, g = arm.mass_matrix(q), arm.coriolis_matrix(q, v), arm.gravity_torque(q)
    expected = M @ (beta + 5.0 * (theta - v)) + C @ v + g + arm.friction_torque(v)
    assert np.allclose(tau, expected, rtol=1e-10, atol=1e-10)
    assert np.allclose(ctrl.internals()["y_d"], traj.position(TS))


def test_computed_torque_tracks_the_timed_circle_on_an_exact_plant(arm, jf, start):
    traj, q0 = start
    ctrl = ComputedTorqueTracker(traj, arm, jf, sample_time=TS)
    res = vfc.simulate(arm, ctrl, q0, duration=4.0)
    Yd = traj.positions(res.t)
    err = np.linalg.norm(res.task_position - Yd, axis=1)
    # starts on y_d(0) at rest (ẏ_d(0) = 0.1 m/s): e_r(0) decays at K_r, e_y at K_ϑ, down to the
    # zero-order hold's error (8e-5 m measured), below one sample of travel c0 T_s = 2.5e-4 m
    assert err[res.t >= 3.0].max() < 0.1 * TS
    assert err[0] == pytest.approx(0.0, abs=1e-12) and err.max() < 0.02
    assert res.info["engine"] == "fastn"
    assert (
        np.all(np.isfinite(res.distance)) and res.distance.max() < 2e-3
    )  # the recorder measured the contour


def test_pid_tracker_holds_gravity_with_the_integral_and_reads_the_applied_torque(arm, jf, start):
    traj, q0 = start
    ctrl = PIDTracker(traj, arm, jf, MBAR, torque_limits=arm.torque_limits)
    res = vfc.simulate(arm, ctrl, q0, duration=4.0, friction=True, velocity="backward_difference")
    err = np.linalg.norm(res.task_position - traj.positions(res.t), axis=1)
    # no model of g, C: the integral holds the arm on y_d(t), within the friction reversals' peaks
    # (1e-2 m measured; the robust VFC's residual on this plant is 8.6e-3 m from the circle)
    late = err[res.t >= 2.0]
    assert late.max() < 0.015 and late.mean() < 0.005
    eb = res.internals["eta_bar"]
    assert np.abs(eb[-1]).max() > 1.0  # η̄ carries the unmodelled gravity (M̄⁻¹ g is tens of rad/s²)
    # one step by hand under saturation: w ← w + T_s (K_r e_r + M̄⁻¹(τ_sat − τ_c))
    lim = np.array([1.0, 0.1])
    c = PIDTracker(traj, arm, jf, MBAR, torque_limits=lim)
    c.reset(q0, np.zeros(2))
    w0 = c.w.copy()
    tau = c.step(q0, np.zeros(2))
    assert np.all(np.abs(tau) <= lim) and np.any(np.abs(c.tau_command) > lim)
    e_r = c.e_r
    assert np.allclose(c.w, w0 + TS * (6.6 * e_r + np.linalg.solve(MBAR, tau - c.tau_command)))
    assert np.allclose(c.tau_command, MBAR @ (c.beta + (w0 + e_r) / 0.025 + 6.6 * e_r))


def test_trackers_bad_input_and_state(arm, jf, start, panda):
    traj, q0 = start
    with pytest.raises(InputError, match="trajectory"):
        ComputedTorqueTracker("circle", arm, jf)
    with pytest.raises(InputError, match="square task"):
        ComputedTorqueTracker(
            CircleTrajectory(), panda, task_to_joint(vfc.fields.TaskPointAttractor(np.zeros(3), 1.0), panda)
        )
    with pytest.raises(InputError, match="sample_time"):
        PIDTracker(traj, arm, jf, MBAR, sample_time=None)
    with pytest.raises(InputError, match="K_theta"):
        PIDTracker(traj, arm, jf, MBAR, K_theta=-1.0)
    ctrl = ComputedTorqueTracker(traj, arm, jf)
    with pytest.raises(ControllerStateError):
        ctrl.step(q0, np.zeros(2))
    ctrl.reset(np.zeros(2), np.zeros(2))
    with pytest.raises(SingularityError, match="singular"):
        ctrl.step(np.zeros(2), np.zeros(2))  # stretched arm: J singular


# ------------------------------------------------------------------------------------ re-timed clock
def test_the_retimed_reference_has_exact_rates(rng):
    """ẏ_r = ẏ_d ṡ and ÿ_r = ÿ_d ṡ² + ẏ_d s̈ against central differences of y_d(s(t)) along a motion."""
    traj, e0 = CircleTrajectory((0.318, 0.318), 0.2, 0.1, start_angle=0.4), 5e-3
    y0, vy = np.array([0.52, 0.40]), np.array([0.03, -0.05])  # a tip moving at constant velocity

    def reference(t, s):
        """(y_r, ẏ_r, ÿ_r, ṡ) at time t on the clock value s."""
        y_d, yd, ydd = traj.state(s)
        y = y0 + vy * t
        ydr, yddr, sd = retimed_reference(yd, ydd, y_d - y, vy, e0)
        return y_d, ydr, yddr, sd

    h, t, s = 1e-6, 0.3, 0.7
    _, ydr, yddr, sd = reference(t, s)
    plus, minus = reference(t + h, s + h * sd), reference(t - h, s - h * sd)
    np.testing.assert_allclose(ydr, (plus[0] - minus[0]) / (2 * h), rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(yddr, (plus[1] - minus[1]) / (2 * h), rtol=1e-5, atol=1e-7)
    assert sd == pytest.approx(1.0 / (1.0 + float(np.sum((traj.position(s) - y0 - vy * t) ** 2)) / e0**2))
    on = retimed_reference(traj.velocity(s), traj.acceleration(s), np.zeros(2), traj.velocity(s), e0)
    assert on[2] == 1.0 and np.array_equal(on[0], traj.velocity(s))  # on the reference: the nominal clock


@pytest.mark.parametrize("cls", [ComputedTorqueTracker, PIDTracker])
def test_a_retimed_trackers_rate_is_the_derivative_of_its_timed_field(arm, jf, start, rng, cls):
    traj, q0 = start
    args = (MBAR,) if cls is PIDTracker else ()
    ctrl = cls(traj, arm, jf, *args, retime=5e-3)
    h = 1e-6
    for _ in range(3):
        q, v, s = q0 + 0.02 * rng.standard_normal(2), rng.standard_normal(2), float(rng.uniform(0, 10))
        theta, beta = ctrl.timed_field(q, v, s)
        sd = ctrl.clock_rate
        assert 0.0 < sd < 1.0  # off the reference: the clock slows
        tp = ctrl.timed_field(q + h * v, v, s + h * sd)[0]
        tm = ctrl.timed_field(q - h * v, v, s - h * sd)[0]
        np.testing.assert_allclose(beta, (tp - tm) / (2 * h), rtol=1e-5, atol=1e-5)


def test_the_retimed_clock_advances_by_its_rate_and_the_fixed_one_by_the_sample(arm, jf, start):
    traj, q0 = start
    fixed, retimed = (ComputedTorqueTracker(traj, arm, jf, retime=r) for r in (None, 5e-3))
    q = q0 + np.array([0.01, -0.01])  # a few mm off the reference
    for c in (fixed, retimed):
        c.reset(q, np.zeros(2))
        for _ in range(3):
            c.step(q, np.zeros(2))
    assert fixed.clock == pytest.approx(3 * TS) and fixed.internals()["clock_rate"][0] == 1.0
    rate = retimed.internals()["clock_rate"][0]
    assert 0.0 < rate < 1.0 and TS * rate < retimed.clock < 3 * TS
    assert retimed.internals()["clock"][0] == pytest.approx(retimed.clock - TS * rate)  # the step's own s
    with pytest.raises(InputError, match="retime"):
        PIDTracker(traj, arm, jf, MBAR, retime=0.0)


@pytest.mark.parametrize("cls", ["pid", "ct"])
@pytest.mark.parametrize("retime", [None, 5e-3])
def test_the_trackers_run_on_fastn_bit_for_bit_with_the_reference_loop(arm, jf, start, cls, retime):
    """The trackers' kernels are their step's own bodies: fastn gives the reference loop's run bit for
    bit (internals, clock and the recorder's contour measures included); a subclass that overrides the
    law gets the reference loop."""
    traj, q0 = start
    lim = np.array([45.8, 15.0])

    def make():
        if cls == "pid":
            return PIDTracker(traj, arm, jf, MBAR, torque_limits=lim, retime=retime)
        return ComputedTorqueTracker(traj, arm, jf, sample_time=TS, torque_limits=lim, retime=retime)

    def run(c, engine, **kw):
        return vfc.simulate(arm, c, q0, duration=1.0, friction=True, torque_limits=lim, engine=engine, **kw)

    for kw in ({}, {"velocity": "backward_difference", "encoder_counts": (4096, 4096)}):
        auto, ref = run(make(), "auto", **kw), run(make(), "reference", **kw)
        assert auto.info["engine"] == "fastn" and ref.info["engine"] == "reference"
        for name in ("q", "v", "tau", "tau_command", "desired_velocity", "distance"):
            np.testing.assert_array_equal(getattr(auto, name), getattr(ref, name), err_msg=name)
        assert auto.internals.keys() == ref.internals.keys()
        for name in ref.internals:
            np.testing.assert_array_equal(auto.internals[name], ref.internals[name], err_msg=name)
    clock = ref.internals["clock"][:, 0]
    if retime is None:
        np.testing.assert_allclose(clock, ref.t, rtol=0, atol=1e-12)
    else:
        assert np.all(np.diff(clock) > 0) and clock[-1] < ref.t[-1]  # slower than time, never backwards
    # the recorder measures the contour's field, not the tracker's ϑ_t
    assert np.allclose(ref.desired_velocity, jf.velocities(ref.q))

    class Own(type(make())):
        def step(self, q, v):
            return super().step(q, v)

    own = Own.__new__(Own)
    own.__dict__.update(make().__dict__)
    assert own.kernel() is None
    assert run(own, "auto").info["engine"] == "reference"
