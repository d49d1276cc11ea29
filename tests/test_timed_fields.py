"""Fields that depend on time: every controller places them at t = k T_s, in every engine and the recorder.

A moving obstacle is the built-in case (``avoid`` with ``motion=``); a user's own timed joint field
(``is_timed`` / ``set_time``) is placed the same way.
"""

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin.exceptions import InputError
from vfc_pin.fields import JointField, Sphere, avoid

ARM = vfc.paper_arm()
Q0 = np.radians([45.0, 90.0])
TS = 0.0025


class MovingTarget(JointField):
    """ϑ = q̇_d + K (q_d − q), q_d(t) = q0 + A sin(ω t) s: β = q̈_d + K (q̇_d − v) (∂ϑ/∂t included)."""

    def __init__(self, q0, amp=0.2, omega=2.0, gain=3.0):
        self.nq = self.nv = 2
        self.q0, self.amp, self.omega, self.gain = np.asarray(q0, float), amp, omega, gain
        self.t, self.times = 0.0, []

    def is_timed(self):
        return True

    def set_time(self, t):
        self.t = t
        self.times.append(t)

    def velocity_and_rate(self, q, v):
        w = self.omega * self.t
        qd = self.q0 + self.amp * np.sin(w) * np.array([1.0, -1.0])
        qd_dot = self.amp * self.omega * np.cos(w) * np.array([1.0, -1.0])
        qd_ddot = -self.amp * self.omega**2 * np.sin(w) * np.array([1.0, -1.0])
        return qd_dot + self.gain * (qd - q), qd_ddot + self.gain * (qd_dot - v)


def _robust(field, **kw):
    return vfc.control.RobustVFC(field, Mbar=np.diag([3.0, 0.2]), Kr=6.6, xi=0.01, sample_time=TS, **kw)


@pytest.mark.parametrize("engine", ["reference", "fastn"])
def test_a_users_timed_field_is_placed_at_each_samples_time(engine):
    field = MovingTarget(Q0)
    res = vfc.simulate(ARM, _robust(field), Q0, duration=0.1, engine=engine)
    n = len(res)
    # reset at 0, then one set_time per step at k T_s (the recorder needs no second pass: exact sensors)
    assert field.times == pytest.approx([0.0] + [k * TS for k in range(n)], abs=1e-15)
    # the recorded ϑ is the field at (q_k, t_k): the target moved
    k = n - 1
    field.set_time(k * TS)
    assert res.desired_velocity[k] == pytest.approx(field.velocity_and_rate(res.q[k], res.v[k])[0], rel=1e-12)


def test_the_engines_agree_and_the_recorder_places_a_timed_field_at_each_row():
    runs = {}
    for engine in ("reference", "fastn"):
        field = MovingTarget(Q0)
        runs[engine] = vfc.simulate(
            ARM, _robust(field), Q0, duration=1.0, engine=engine, encoder_counts=(4096, 4096), friction=True
        )
    ref, fast = runs["reference"], runs["fastn"]
    assert np.abs(ref.q - fast.q).max() <= 1e-8
    # with encoders ϑ is recomputed at the true q: at each sample's own time
    probe = MovingTarget(Q0)
    for k in (0, 100, len(ref) - 1):
        probe.set_time(k * TS)
        assert ref.desired_velocity[k] == pytest.approx(
            probe.velocity_and_rate(ref.q[k], np.zeros(2))[0], rel=1e-12
        )
    # ... and the arm followed the moving target (its own time), not the target at t = 0
    target = Q0[0] + 0.2 * np.sin(2.0 * ref.t)
    late = ref.t > 0.5
    assert np.abs(ref.q[late, 0] - target[late]).max() < 0.05 < np.abs(ref.q[late, 0] - Q0[0]).max()


def test_a_timed_field_needs_a_sample_time():
    with pytest.raises(InputError, match="sample_time") as err:
        vfc.control.InverseDynamicsVFC(MovingTarget(Q0), ARM, Kr=6.6)
    assert err.value.argument == "sample_time"
    # a field that does not depend on time needs none
    vfc.control.InverseDynamicsVFC(vfc.fields.task_to_joint(vfc.fields.PaperCircle(), ARM), ARM, Kr=6.6)


def _moving_disc(speed):
    """A disc (r 30 mm) coming in along x towards the circle (28) at ``speed`` [m/s] for 8 s, then still."""
    c, u = np.array([0.318, 0.0, 0.318]), np.array([1.0, 0.0, 0.0])

    def motion(t):
        moving = t < 8.0
        return -speed * min(t, 8.0) * u, (-speed * u if moving else np.zeros(3))

    return Sphere(c + 0.42 * u, 0.03, motion=motion)


def test_a_moving_obstacle_moves_in_the_closed_loop_and_is_kept_clear():
    disc = _moving_disc(0.03)
    plain = vfc.fields.task_to_joint(vfc.fields.PaperCircle(), ARM)
    field = avoid(plain, ARM, disc)
    assert field.is_timed() and not plain.is_timed()
    opts = dict(duration=12.0, friction=True, torque_limits=True)
    res = vfc.simulate(ARM, _robust(field, torque_limits=ARM.torque_limits), Q0, **opts)
    clear = field.clearances(res.q, res.t)  # against the disc where it was at each sample
    assert clear.min() >= field.margin / 2  # the target
    # the barrier counts the disc's own approach (∂h/∂t): the margin itself is kept, within the plant's
    # error (measured 50.6 mm; counting only the arm's approach it was 43.4 mm, h settling at −s/γ)
    assert clear.min() >= 0.95 * field.margin
    assert res.info["min_clearance"] == pytest.approx(clear.min())
    assert res.distance[res.t > 10.0].max() < 5e-3  # the disc at rest outside the circle: back on it
    # without avoidance the arm's path crosses where the disc comes
    bare = vfc.simulate(ARM, _robust(plain, torque_limits=ARM.torque_limits), Q0, **opts)
    assert field.clearances(bare.q, bare.t).min() < field.margin / 2
    # the static disc at its start (the time not advanced) would not be in the way at all
    still = Sphere(disc.center, disc.radius)
    assert avoid(plain, ARM, still).clearances(bare.q).min() > field.margin


def test_the_replay_moves_a_moving_obstacle():
    pytest.importorskip("meshcat")
    from vfc_pin import viz
    from vfc_pin.viz._obstacles import OBSTACLES

    field = avoid(vfc.fields.task_to_joint(vfc.fields.PaperCircle(), ARM), ARM, _moving_disc(0.05))
    res = vfc.simulate(ARM, _robust(field), Q0, duration=1.0)
    rec = viz.record(res, ARM, field)
    animated = set(rec.animated_paths())
    assert {f"{OBSTACLES}/0/shape", f"{OBSTACLES}/0/margin", f"{OBSTACLES}/0/closest"} <= animated
    assert field.time == pytest.approx((len(res) - 1) * TS)  # the replay put the field's time back
