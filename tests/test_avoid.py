"""`avoid`: exact β against finite differences, the field unchanged far away (bit for bit), bad input."""

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin.exceptions import InputError, JointNotFoundError, NonFiniteError
from vfc_pin.fields import Box, Capsule, LinkCapsule, Sphere, avoid, link_capsules

from .simulate.test_fastn import continuous_paper_arm

ARM = vfc.paper_arm()
JF = vfc.fields.task_to_joint(vfc.fields.PaperCircle(), ARM)


Q_REST = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def _near(field, robot, rng, want, n=6, spread=0.6, q_ref=None):
    """n seeded configurations whose clearance minus margin lies in (0, influence): the push acts."""
    out, q_ref = [], robot.neutral() if q_ref is None else q_ref
    for _ in range(4000):
        q = q_ref + rng.uniform(-spread, spread, robot.nv)
        h = field.clearances(q[None])[0] - field.margin
        if want(h):
            field.velocity_and_rate(q, np.zeros(robot.nv))
            if field.last_active:
                out.append(q)
        if len(out) == n:
            return out
    raise AssertionError("no configuration near the obstacle")


def _fd_close(field, q, v, t=None):
    """β against the central difference of ϑ along (v, and time 1 when t is given): relative error."""
    if t is None:
        beta = field.velocity_rate(q, v)
        fd = field.velocity_rate_fd(q, v, h=1e-6)
    else:
        field.set_time(t)
        beta = field.velocity_rate(q, v)
        h = 1e-6
        field.set_time(t + h)
        up = field.velocity(field.robot.integrate(q, h * v))
        field.set_time(t - h)
        down = field.velocity(field.robot.integrate(q, -h * v))
        field.set_time(t)
        fd = (up - down) / (2 * h)
    return np.abs(beta - fd).max() / max(1.0, np.abs(fd).max())


SHAPES_2D = {
    "sphere": Sphere([0.45, 0.0, 0.2], 0.04),
    "capsule": Capsule([0.4, 0.0, -0.1], [0.5, 0.0, 0.2], 0.03),
    "box": Box([0.45, 0.0, 0.15], [0.05, 0.05, 0.08]),
}


@pytest.mark.parametrize("name", sorted(SHAPES_2D))
def test_beta_against_finite_differences_near_each_shape_paper_arm(name):
    field = avoid(JF, ARM, SHAPES_2D[name])
    rng = np.random.default_rng(3)
    for q in _near(field, ARM, rng, lambda h: 0.0 < h < field.influence, spread=2.5):
        v = rng.normal(size=2)
        assert _fd_close(field, q, v) < 1e-6


@pytest.mark.parametrize("null_yield, circulation", [(1.0, 0.0), (0.0, 0.0), (1.0, 0.5), (0.0, 0.5)])
@pytest.mark.parametrize("name", ["sphere", "capsule", "box"])
def test_beta_against_finite_differences_near_each_shape_panda(panda, name, null_yield, circulation):
    shape = {
        "sphere": Sphere([0.4, 0.1, 0.5], 0.05),
        "capsule": Capsule([0.4, -0.2, 0.45], [0.4, 0.2, 0.45], 0.03),
        "box": Box([0.45, 0.0, 0.45], [0.03, 0.1, 0.05], rotation=np.eye(3)),
    }[name]
    posture = vfc.fields.JointPointAttractor(Q_REST, 1.0, robot=panda)
    circle = vfc.fields.circle_3d(center=(0.4, 0.0, 0.45), radius=0.15, normal=(1.0, 0.0, 0.0))
    plain = vfc.fields.task_to_joint(circle, panda, nullspace=posture)
    field = avoid(plain, panda, shape, joint_limits=False, null_yield=null_yield, circulation=circulation)
    # the other option: the yield (without circulation), or the circulation (with the same yield)
    other = (
        avoid(plain, panda, shape, joint_limits=False, null_yield=1.0 - null_yield, circulation=0.0)
        if circulation == 0.0
        else avoid(plain, panda, shape, joint_limits=False, null_yield=null_yield, circulation=0.0)
    )
    rng = np.random.default_rng(5)
    moved = 0.0
    for q in _near(field, panda, rng, lambda h: 0.0 < h < field.influence, n=4, spread=0.5, q_ref=Q_REST):
        assert _fd_close(field, q, rng.normal(size=7)) < 1e-6
        moved = max(moved, float(np.abs(field.velocity(q) - other.velocity(q)).max()))
    assert moved > 1e-3  # the yield or the circulation acts at these configurations (its β is checked)


def test_beta_against_finite_differences_near_a_joint_limit(panda):
    target = vfc.fields.JointPointAttractor(Q_REST + [0, 0, 0, 0.5, 0, 0, 0], 1.0, robot=panda)
    field = avoid(target, panda, [], limit_margin=0.05, limit_influence=0.2)
    hi = panda.model.upperPositionLimit[3]
    rng = np.random.default_rng(11)
    for gap in (0.06, 0.1, 0.18, 0.24):  # in the full band, the gate, and beyond it
        q = Q_REST.copy()
        q[3] = hi - gap
        v = rng.normal(size=7)
        assert _fd_close(field, q, v) < 1e-6
        field.velocity_and_rate(q, v)
        assert (field.last_active > 0) == (gap - 0.05 < 0.2)


def _swaying(t):
    """An accelerating motion: (d, ḋ, d̈)."""
    return (
        np.array([0.05 * np.sin(2 * t), 0.0, 0.02 * t]),
        np.array([0.1 * np.cos(2 * t), 0.0, 0.02]),
        np.array([-0.2 * np.sin(2 * t), 0.0, 0.0]),
    )


@pytest.mark.parametrize("motion", ["accelerating", "steady"])
def test_beta_with_a_moving_obstacle_includes_the_time_derivative(motion):
    """β = dϑ/dt along (v, t): the push's ∂h/∂t term and its rate (d̈ given, or zero for a steady motion)."""
    move = (
        _swaying
        if motion == "accelerating"
        else lambda t: (np.array([0.03 * t, 0.0, -0.02 * t]), [0.03, 0.0, -0.02])
    )
    field = avoid(JF, ARM, Sphere([0.45, 0.0, 0.2], 0.04, motion=move))
    rng = np.random.default_rng(2)
    for q in _near(field, ARM, rng, lambda h: 0.0 < h < field.influence, n=4, spread=2.5):
        assert _fd_close(field, q, rng.normal(size=2), t=0.3) < 1e-6


def test_push_keeps_the_barrier_condition_for_a_moving_obstacle():
    """ḣ = a·ϑ + ∂h/∂t ≥ −γh on the ideal loop (h ≤ D/2), with the obstacle's own motion counted."""
    field = avoid(JF, ARM, Sphere([0.45, 0.0, 0.2], 0.04, motion=_swaying), joint_limits=False)
    rng = np.random.default_rng(4)
    checked = 0
    for t in (0.3, 1.1, 2.0):  # the obstacle coming in, going out, at its turn
        field.set_time(t)
        for q in _near(field, ARM, rng, lambda h: 0.0 < h < field.influence / 2, n=4, spread=2.5):
            field.set_time(t)
            th = field.velocity(q)
            dt = 1e-7
            h0 = field.clearances(q[None], [t])[0]
            h1 = field.clearances(ARM.integrate(q, dt * th)[None], [t + dt])[0]
            hdot = (h1 - h0) / dt
            assert hdot >= -field.rate * (h0 - field.margin) - 1e-3
            checked += 1
    assert checked == 12


def test_unchanged_bit_for_bit_far_from_every_obstacle_and_limit():
    field = avoid(JF, ARM, [Sphere([2.0, 0.0, 2.0], 0.1), Box([-2.0, 0.0, 2.0], [0.1, 0.1, 0.1])])
    rng = np.random.default_rng(0)
    for _ in range(50):
        q, v = rng.uniform(-2.5, 2.5, 2), rng.normal(size=2)
        th, be = field.velocity_and_rate(q, v)
        th0, be0 = JF.velocity_and_rate(q, v)
        assert field.last_active == 0
        assert th.tobytes() == th0.tobytes() and be.tobytes() == be0.tobytes()


def test_continuous_across_the_influence_distance():
    field = avoid(JF, ARM, Sphere([0.45, 0.0, 0.2], 0.04))
    q0 = np.radians([40.0, 80.0])
    qs = q0 + np.linspace(0.0, 1.2, 4001)[:, None] * np.array([0.3, 1.0])
    th = np.array([field.velocity(q) for q in qs])
    assert np.abs(np.diff(th, axis=0)).max() < 0.05  # steps of 3e-4 rad: no jump where the push starts
    h = field.clearances(qs) - field.margin
    assert h.min() < field.influence < h.max()  # the line crosses the influence distance


def test_push_keeps_the_barrier_condition_on_the_ideal_loop():
    """One obstacle, h ≤ D/2: ḣ = a·ϑ ≥ −γh (the proof's inequality), measured by finite differences."""
    field = avoid(JF, ARM, Sphere([0.45, 0.0, 0.2], 0.04), joint_limits=False)
    rng = np.random.default_rng(9)
    checked = 0
    for q in _near(field, ARM, rng, lambda h: 0.0 < h < field.influence / 2, n=10, spread=2.5):
        th = field.velocity(q)
        dt = 1e-7
        h0 = field.clearances(q[None])[0]
        h1 = field.clearances(ARM.integrate(q, dt * th)[None])[0]
        hdot = (h1 - h0) / dt
        # the soft-min clearance is within τ log K of the measured min: allow that slack in h
        assert hdot >= -field.rate * (h0 - field.margin) - 1e-3
        checked += 1
    assert checked == 10


def test_default_links_follow_the_chain(panda):
    caps = link_capsules(panda, 0.06)
    assert {c.joint for c in caps} == {f"panda_joint{i}" for i in range(1, 8)}
    last = next(c for c in caps if c.joint == "panda_joint7")
    assert last.b == pytest.approx((0.0, 0.0, 0.2104))  # to the hand's TCP frame
    field = avoid(vfc.fields.JointPointAttractor(Q_REST, 1.0, robot=panda), panda, [], links=["panda_joint7"])
    assert {c.joint for c in field.links} == {"panda_joint7"}


@pytest.mark.parametrize(
    "kwargs, argument, error",
    [
        ({"margin": 0.0}, "margin", InputError),
        ({"margin": -0.1}, "margin", InputError),
        ({"margin": np.nan}, "margin", InputError),
        ({"obstacles": [Sphere([0, 0, 0], 0.1), "sphere"]}, "obstacles", InputError),
        ({"obstacles": 3.0}, "obstacles", InputError),
        ({"influence": 0.0}, "influence", InputError),
        ({"rate": -1.0}, "rate", InputError),
        ({"task_weight": 1.5}, "task_weight", InputError),
        ({"null_yield": 1.5}, "null_yield", InputError),
        ({"null_yield": -0.1}, "null_yield", InputError),
        ({"circulation": -0.5}, "circulation", InputError),
        ({"circulation": np.inf}, "circulation", InputError),
        ({"circulation_axis": [0.0, 0.0, 0.0]}, "circulation_axis", InputError),
        ({"circulation_axis": [0.0, np.nan, 1.0]}, "circulation_axis", InputError),
        ({"circulation_axis": [0.0, 1.0]}, "circulation_axis", InputError),
        ({"links": ["no_such_joint"]}, "links", JointNotFoundError),
        ({"links": [LinkCapsule("elbow", (0, 0, 0), (0, 0, -0.45), -0.1)]}, "links", InputError),
        ({"links": [42]}, "links", InputError),
        ({"link_radius": 0.0}, "link_radius", InputError),
        ({"joint_limits": "yes"}, "joint_limits", InputError),
        ({"limit_margin": 4.0}, "limit_margin", InputError),
        ({"field": "circle"}, "field", InputError),
    ],
)
def test_bad_input_is_refused_naming_the_argument(kwargs, argument, error):
    args = {"field": JF, "robot": ARM, "obstacles": [Sphere([0.4, 0.0, 0.2], 0.05)], **kwargs}
    with pytest.raises(error, match=argument) as err:
        avoid(**args)
    assert err.value.argument.startswith(argument)


def test_nan_state_is_refused():
    field = avoid(JF, ARM, Sphere([0.4, 0.0, 0.2], 0.05))
    with pytest.raises(NonFiniteError, match="q"):
        field.velocity([np.nan, 0.0])
    with pytest.raises(NonFiniteError, match="v"):
        field.velocity_and_rate(np.zeros(2), np.array([0.0, np.inf]))


def test_a_task_field_is_mapped_first_and_keeps_its_curve():
    field = avoid(vfc.fields.PaperCircle(), ARM, Sphere([0.4, 0.0, 0.2], 0.05))
    assert isinstance(field.task_field(), vfc.fields.PaperCircle)
    seg = field.closest_points(np.radians([45.0, 90.0]))
    (link_pt, obs_pt, clearance) = seg[0]
    assert clearance == pytest.approx(np.linalg.norm(link_pt - obs_pt), abs=1e-9)


def _cover_centres(field, q):
    """World positions (K, 3) of the field's cover-sphere centres at q (Pinocchio, independent of the law)."""
    import pinocchio as pin

    model = field.robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    joints, local, _ = field.cover()
    return np.array([data.oMi[int(j)].act(c) for j, c in zip(joints, local, strict=True)])


@pytest.mark.parametrize("arm_name", ["panda", "continuous paper arm"])
def test_the_reach_bound_holds_between_configurations(panda, arm_name):
    """reach_moved bounds how far every cover centre moves between two configurations (q, q + Δ)."""
    from vfc_pin.fields.avoid import reach_moved

    robot = panda if arm_name == "panda" else continuous_paper_arm()
    jf = vfc.fields.JointPointAttractor(robot.neutral(), 1.0, robot=robot)
    field = avoid(jf, robot, Sphere([0.0, 0.0, 5.0], 0.05), joint_limits=False)
    assert field._reach is not None
    rng = np.random.default_rng(11)
    none = np.zeros((1, 3))
    ratios = []
    for step in (1e-3, 0.05, 0.5):
        for _ in range(40):
            qa = robot.random_configuration(rng)
            qb = robot.integrate(qa, step * rng.normal(size=robot.nv))
            moved = np.linalg.norm(_cover_centres(field, qb) - _cover_centres(field, qa), axis=1).max()
            bound = reach_moved(qb, qa, field._reach, none, none)
            assert moved <= bound * (1 + 1e-12) + 1e-15, (step, moved, bound)
            ratios.append(moved / bound)
    assert max(ratios) > 0.2  # not vacuous: the bound is within a factor of 5 somewhere


def test_the_reach_bound_is_refused_for_a_prismatic_joint():
    xml = vfc.robot.bundled_urdf_path().read_text().replace('type="revolute"', 'type="prismatic"', 1)
    robot = vfc.Robot.from_urdf(xml, ee_frame="tip", task_axes="xz")
    jf = vfc.fields.JointPointAttractor(robot.neutral(), 1.0, robot=robot)
    assert avoid(jf, robot, Sphere([0.0, 0.0, 5.0], 0.05), joint_limits=False)._reach is None


def _no_skip(field):
    """A twin of ``field`` that runs the full clearance check at every call."""
    twin = avoid(field.field, field.robot, list(field.obstacles), margin=field.margin)
    twin._reach = None
    return twin


@pytest.mark.parametrize("moving", [False, True])
def test_skipping_the_check_gives_the_full_checks_result_bit_for_bit(panda, moving):
    """A path into and out of an obstacle's reach (arm or obstacle moving): same bits, fewer checks."""
    posture = vfc.fields.JointPointAttractor(Q_REST, 1.0, robot=panda)
    circle = vfc.fields.circle_3d(center=(0.4, 0.0, 0.45), radius=0.15, normal=(1.0, 0.0, 0.0))
    plain = vfc.fields.task_to_joint(circle, panda, nullspace=posture)
    hand = panda.task_position(Q_REST)
    if moving:  # a ball passing the resting arm's hand at 0.5 m/s, from 0.5 m away to 0.5 m beyond
        ball = Sphere(hand + [0.0, -0.5, 0.12], 0.04, motion=lambda t: ([0.0, 0.5 * t, 0.0], [0.0, 0.5, 0.0]))
    else:
        ball = Sphere(hand + [0.25, 0.0, -0.2], 0.04)
    field = avoid(plain, panda, ball, joint_limits=False)
    twin = _no_skip(field)
    calls = [0]
    inner = field._clearances

    def counted(*a, **k):
        calls[0] += 1
        return inner(*a, **k)

    field._clearances = counted
    active = 0
    n = 2000
    for i in range(n):
        t = i * 1e-3
        if moving:
            q = Q_REST
            field.set_time(t)
            twin.set_time(t)
        else:  # the arm leans its shoulder towards the ball and back
            q = Q_REST + np.array([0.0, 0.35 * np.sin(np.pi * i / n), 0.0, 0.0, 0.0, 0.0, 0.0])
        v = np.full(7, 0.1)
        th, be = field.velocity_and_rate(q, v)
        th2, be2 = twin.velocity_and_rate(q, v)
        assert th.tobytes() == th2.tobytes() and be.tobytes() == be2.tobytes(), i
        active += field.last_active > 0
    assert 0 < active < n, active  # the path enters the obstacle's reach and leaves it
    assert calls[0] < n - 200, calls  # and the bound spared the check on part of it
