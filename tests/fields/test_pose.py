"""Pose fields: orientation fields, their derivatives, the 6-D joint mapping and its exact β; bad input."""

import math

import numpy as np
import pinocchio as pin
import pytest

import vfc_pin as vfc
from tests import oracles
from tests.fields.test_task_to_joint import Q_READY, assert_rate_matches_fd
from tests.test_robot import CONTINUOUS
from vfc_pin.exceptions import InputError, NonFiniteError, ShapeError
from vfc_pin.fields import (
    FixedOrientation,
    JointPointAttractor,
    PaperCircle,
    PoseField,
    PoseToJointField,
    TaskPointAttractor,
    ToolAxis,
    circle_3d,
    task_to_joint,
)
from vfc_pin.fields.orientation import rate_gain

UR5_REST = np.array([0.0, -1.2, 1.6, -1.97, -1.57, 0.0])
CENTER = np.array([0.45, 0.1, 0.35])
CIRCLE = dict(center=CENTER, radius=0.1, normal=(0.2, 0.3, 1.0))
DOWN = np.diag([1.0, -1.0, -1.0])  # tool z along −z of the world


def sphere_normal(**kw):
    """The tool axis along the inward normal of a sphere about CENTER: n(y) = c − y, exact derivatives."""
    return ToolAxis(
        direction=lambda y: CENTER - y,
        direction_jacobian=lambda y: -np.eye(3),
        direction_hessian=lambda y: np.zeros((3, 3, 3)),
        **kw,
    )


def curved_normal(**kw):
    """n(y) = (c − y)(1 + |y|²): a direction with non-zero second derivatives, exact derivatives."""

    def n(y):
        return (CENTER - y) * (1.0 + y @ y)

    def Dn(y):
        return -np.eye(3) * (1.0 + y @ y) + 2.0 * np.outer(CENTER - y, y)

    def H(y):
        # ∂²n_i/∂y_j∂y_k = −2(δ_ij y_k + δ_ik y_j) + 2 (c − y)_i δ_jk
        I3 = np.eye(3)
        return -2.0 * (np.einsum("ij,k->ijk", I3, y) + np.einsum("ik,j->ijk", I3, y)) + 2.0 * np.einsum(
            "i,jk->ijk", CENTER - y, I3
        )

    return ToolAxis(direction=n, direction_jacobian=Dn, direction_hessian=H, **kw)


ORIENTATIONS = {
    "R_d": lambda: pin.exp3(np.array([0.3, -0.2, 0.4])) @ DOWN,
    "R_d unbounded": lambda: FixedOrientation(pin.exp3(np.array([0.3, -0.2, 0.4])) @ DOWN, max_rate=None),
    "axis fixed": lambda: ToolAxis(direction=(0.1, 0.2, -1.0), gain=3.0, max_rate=0.5),
    "axis sphere": sphere_normal,
    "axis curved": curved_normal,
    "axis curved, no feed-forward": lambda: curved_normal(feedforward=False),
}


def states(robot, jf, rng, n):
    """Seeded (q, v) away from singular configurations of the pose task."""
    out = []
    while len(out) < n:
        q = robot.random_configuration(rng, margin=0.1)
        if jf.manipulability(q) < 0.05:
            continue
        out.append((q, rng.normal(0.0, 0.7, robot.nv)))
    return out


def twist_error(robot, pose, q, theta):
    """J ϑ − ξ for the pose field at q: linear [m/s] and angular [rad/s] parts."""
    p, R, J, _ = robot.frame_kinematics(q, np.zeros(robot.nv))
    xi = pose.velocity(p, R)
    return J @ theta - xi


# ------------------------------------------------------------------------ the 6-D frame kinematics
def test_frame_kinematics_against_differences(ur5, panda, rng):
    """Robot.frame_kinematics: J v = (ṗ, ω) with Ṙ = [ω]× R and J̇ = dJ/dt along v, against differences."""
    h = 1e-6
    for robot in (ur5, panda):
        for _ in range(3):
            q, v = robot.random_configuration(rng), rng.normal(size=robot.nv)
            p, R, J, Jd = robot.frame_kinematics(q, v)
            qp, qm = robot.integrate(q, h * v), robot.integrate(q, -h * v)
            (pp, Rp, Jp, _), (pm, Rm, Jm, _) = (
                robot.frame_kinematics(x, np.zeros(robot.nv)) for x in (qp, qm)
            )
            twist = np.concatenate([(pp - pm) / (2 * h), pin.log3(Rp @ Rm.T) / (2 * h)])
            np.testing.assert_allclose(J @ v, twist, rtol=0, atol=1e-8 * np.linalg.norm(twist))
            np.testing.assert_allclose(Jd, (Jp - Jm) / (2 * h), rtol=0, atol=1e-7 * np.abs(Jd).max())
            np.testing.assert_allclose(p, robot.task_position(q), atol=1e-15)  # task_axes "xyz"


# ---------------------------------------------------------------- the rate law, the fields' derivatives
def test_rate_gain_bounded_smooth_and_its_derivative():
    k, wmax = 5.0, 0.8
    r = np.concatenate([[0.0, 1e-9, 1e-4], np.linspace(1e-3, 3.0, 400)])
    g = np.array([rate_gain(x, k, wmax)[0] for x in r])
    assert g[0] == k and np.all(g * r < wmax) and np.all(np.diff(g) <= 0) and np.all(np.diff(g[2:]) < 0)
    np.testing.assert_allclose(g[1:] * r[1:], wmax * np.tanh(k * r[1:] / wmax), rtol=1e-12)
    # g'(r)/r against central differences of g, on both sides of the series' threshold x = 1e-2
    for x in (1e-3, 1.5e-3, 1.7e-3, 2.5e-3, 0.05, 0.4, 2.0):
        h = 1e-6 * max(x, 1e-3)
        fd = (rate_gain(x + h, k, wmax)[0] - rate_gain(x - h, k, wmax)[0]) / (2 * h) / x
        assert rate_gain(x, k, wmax)[1] == pytest.approx(fd, rel=1e-6, abs=1e-9)
    assert rate_gain(0.7, k, math.inf) == (k, 0.0)


@pytest.mark.parametrize("name", list(ORIENTATIONS))
def test_orientation_field_jacobian_against_differences(name, rng):
    """Dω_d (3, 6) maps the frame's twist (ẏ, ω) to ω̇_d: against a central difference along a motion."""
    pos = circle_3d(**CIRCLE)
    pose = PoseField(pos, ORIENTATIONS[name]())
    field = pose.orientation
    for _ in range(6):
        y = CENTER + rng.normal(0.0, 0.15, 3)
        R = pin.exp3(rng.normal(0.0, 1.0, 3))
        ydot, w = rng.normal(0.0, 0.3, 3), rng.normal(0.0, 1.0, 3)
        nu, Dnu = pos.velocity_and_jacobian(y)
        omega, D = field.angular_velocity_and_jacobian(R, y, nu, Dnu)
        h = 1e-6

        def at(s, y=y, R=R, ydot=ydot, w=w):
            ys = y + s * ydot
            return field.angular_velocity_and_jacobian(
                pin.exp3(s * w) @ R, ys, *pos.velocity_and_jacobian(ys)
            )[0]

        fd = (at(h) - at(-h)) / (2 * h)
        np.testing.assert_allclose(
            D @ np.concatenate([ydot, w]), fd, rtol=0, atol=1e-6 * (1 + np.linalg.norm(fd))
        )
        # the feedback part is bounded by ω_max (the feed-forward adds the turn of d(y))
        fb = field.angular_velocity_and_jacobian(R, y, np.zeros(3), np.zeros((3, 3)))[0]
        assert np.linalg.norm(fb) < field.max_rate
        # the pose field stacks them: Dξ = [[Dν, 0], Dω_d]
        xi, Dxi = pose.velocity_and_jacobian(y, R)
        np.testing.assert_array_equal(xi, np.concatenate([nu, omega]))
        np.testing.assert_array_equal(Dxi[:3, :3], Dnu)
        np.testing.assert_array_equal(Dxi[:3, 3:], 0.0)


def test_fixed_orientation_law():
    """ω_d = −ω_max tanh(kθ/ω_max) ê with e = log3(R R_dᵀ); zero on the goal; the error is the angle."""
    R_d = pin.exp3(np.array([0.1, 0.7, -0.3]))
    f = FixedOrientation(R_d, gain=4.0, max_rate=0.6)
    e = np.array([0.2, -0.5, 0.9])
    R = pin.exp3(e) @ R_d
    th = np.linalg.norm(e)
    np.testing.assert_allclose(
        f.angular_velocity(R, CENTER), -0.6 * np.tanh(4.0 * th / 0.6) * e / th, rtol=1e-12
    )
    np.testing.assert_allclose(f.angular_velocity(R_d, CENTER), 0.0, atol=1e-15)
    assert f.error(R, CENTER) == pytest.approx(th, rel=1e-12)
    # near the goal ω_d ≈ −k e
    small = pin.exp3(1e-5 * e) @ R_d
    np.testing.assert_allclose(f.angular_velocity(small, CENTER), -4.0e-5 * e, rtol=1e-8)


def test_tool_axis_law_and_free_rotation():
    """ω_d turns z = R a towards d about z × d; a spin about the axis changes neither held rows nor error."""
    axis = ToolAxis(
        axis=(0.0, 1.0, 0.0), direction=(0.0, 0.0, -1.0), gain=2.0, max_rate=None, feedforward=False
    )
    R = pin.exp3(np.array([0.4, 0.0, 0.0]))  # tool y axis tilted about world x
    z = R @ np.array([0.0, 1.0, 0.0])
    d = np.array([0.0, 0.0, -1.0])
    np.testing.assert_allclose(axis.angular_velocity(R, CENTER), 2.0 * np.cross(z, d), rtol=1e-12)
    assert axis.error(R, CENTER) == pytest.approx(math.acos(z @ d), rel=1e-12)
    spun = R @ pin.exp3(np.array([0.0, 1.3, 0.0]))  # about the tool axis itself
    assert axis.error(spun, CENTER) == pytest.approx(axis.error(R, CENTER), rel=1e-12)
    S = axis.directions(R)
    np.testing.assert_allclose(S @ S.T, np.eye(2), atol=1e-15)
    np.testing.assert_allclose(S @ z, 0.0, atol=1e-15)
    # the feed-forward keeps z = d along the position field: ω_ff = d × Dd ν on the goal
    ff = sphere_normal(max_rate=None)
    y = CENTER + np.array([0.0, 0.2, 0.0])
    d = (CENTER - y) / 0.2
    R_on = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), d).toRotationMatrix()
    nu = np.array([0.1, 0.0, 0.03])
    w, _ = ff.angular_velocity_and_jacobian(R_on, y, nu, np.zeros((3, 3)))
    ddot = -(nu - d * (d @ nu)) / 0.2  # how d(y) turns as y moves at ν
    np.testing.assert_allclose(np.cross(w, d), ddot, atol=1e-15)


# ------------------------------------------------------------------------ β against directional differences
@pytest.mark.parametrize("priority", ["position", "weighted"])
@pytest.mark.parametrize("name", list(ORIENTATIONS))
def test_rate_panda(panda, rng, name, priority):
    pose = PoseField(circle_3d(**CIRCLE), ORIENTATIONS[name](), priority=priority, orientation_weight=0.3)
    plain = task_to_joint(pose, panda)
    with_ns = task_to_joint(pose, panda, nullspace=JointPointAttractor(Q_READY, [1, 2, 1, 2, 1, 2, 1], panda))
    assert isinstance(plain, PoseToJointField) and not plain.square and plain.damping == 1e-3
    for q, v in states(panda, plain, rng, 4):
        assert_rate_matches_fd(plain, q, v)
        assert_rate_matches_fd(with_ns, q, v)
        assert not np.allclose(with_ns.velocity(q), plain.velocity(q))  # the posture field does act


@pytest.mark.parametrize("priority", ["position", "weighted"])
@pytest.mark.parametrize("name", ["R_d", "axis fixed", "axis curved"])
def test_rate_ur5(ur5, rng, name, priority):
    pose = PoseField(circle_3d(**CIRCLE), ORIENTATIONS[name](), priority=priority)
    jf = task_to_joint(pose, ur5)
    tool_axis = isinstance(pose.orientation, ToolAxis)
    assert jf.square == (not tool_axis) and jf.rows == (5 if tool_axis else 6)
    fields = [jf, task_to_joint(pose, ur5, damping=0.05)]
    if tool_axis:  # 5 rows on 6 joints: one redundant direction for a posture field
        fields.append(task_to_joint(pose, ur5, nullspace=JointPointAttractor(UR5_REST, 1.0, ur5)))
    for q, v in states(ur5, jf, rng, 4):
        for f in fields:
            assert_rate_matches_fd(f, q, v)


@pytest.mark.parametrize("name", list(ORIENTATIONS))
def test_the_orientation_bodies_are_their_oracles(name, rng):
    """fixed_orientation, tool_axis and the tool axis' directions against tests/oracles.py, 1e-10."""
    field = ORIENTATIONS[name]()
    field = FixedOrientation(field) if isinstance(field, np.ndarray) else field
    for _ in range(10):
        R = pin.exp3(rng.normal(size=3))
        y, nu, Dnu = CENTER + 0.2 * rng.normal(size=3), 0.1 * rng.normal(size=3), rng.normal(size=(3, 3))
        got = field.angular_velocity_and_jacobian(R, y, nu, Dnu)
        if isinstance(field, ToolAxis):
            want = oracles.tool_axis(field, R, y, nu, Dnu)
            omega = rng.normal(size=3)
            S = field.directions(R)
            S_o, Sd_o = oracles.tool_axis_directions(R @ field.axis, omega)
            np.testing.assert_allclose(S, S_o, atol=1e-14)
            np.testing.assert_allclose(field.directions_rate(R, S, omega), Sd_o, atol=1e-14)
        else:
            want = oracles.fixed_orientation(field, R)
        for a, b in zip(got, want, strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-12 * (1 + np.abs(b).max()))


@pytest.mark.parametrize("priority", ["position", "weighted"])
@pytest.mark.parametrize("name", ["R_d", "axis fixed", "axis curved"])
def test_the_compiled_mapping_is_its_oracle(ur5, panda, rng, name, priority):
    """map_pose_velocity (the mapping's one body) against the NumPy composition in tests/oracles.py, 1e-10."""
    pose = PoseField(circle_3d(**CIRCLE), ORIENTATIONS[name](), priority=priority, orientation_weight=0.3)
    fields = [
        task_to_joint(pose, ur5),
        task_to_joint(pose, ur5, damping=0.05),
        task_to_joint(pose, panda),
        task_to_joint(pose, panda, nullspace=JointPointAttractor(Q_READY, [1, 2, 1, 2, 1, 2, 1], panda)),
    ]
    for jf in fields:
        for q, v in states(jf.robot, jf, rng, 3):
            for got, want in zip(jf.velocity_and_rate(q, v), oracles.pose_to_joint(jf, q, v), strict=True):
                np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10 * (1 + np.abs(want).max()))


def test_rate_direction_by_differences(ur5, panda, rng):
    """A direction given without derivatives: central differences of the user's function, β still close."""
    n = ORIENTATIONS["axis curved"]().direction
    pose = PoseField(circle_3d(**CIRCLE), ToolAxis(direction=n))
    exact = PoseField(circle_3d(**CIRCLE), curved_normal())
    for robot in (ur5, panda):
        jf, jf_exact = task_to_joint(pose, robot), task_to_joint(exact, robot)
        for q, v in states(robot, jf, rng, 3):
            th, beta = jf.velocity_and_rate(q, v)
            th_x, beta_x = jf_exact.velocity_and_rate(q, v)
            scale = np.linalg.norm(beta_x) + np.linalg.norm(th_x) * np.linalg.norm(v)
            np.testing.assert_allclose(th, th_x, rtol=0, atol=1e-9 * np.linalg.norm(th_x))
            np.testing.assert_allclose(beta, beta_x, rtol=0, atol=1e-8 * scale)
            assert_rate_matches_fd(jf, q, v, rtol=1e-5)


# ------------------------------------------------------------------------ J ϑ = (ν, ω)
def test_square_full_pose_maps_exactly(ur5, rng):
    """UR5 holding a full pose (position + R_d): 6 rows on 6 joints, J ϑ = (ν, ω_d) to 1e-10."""
    for priority in ("position", "weighted"):
        pose = PoseField(circle_3d(**CIRCLE), ORIENTATIONS["R_d"](), priority=priority)
        jf = task_to_joint(pose, ur5)
        assert jf.square and jf.damping == 0.0
        for q, _ in states(ur5, jf, rng, 12):
            theta = jf.velocity(q)
            assert not jf.last_singular
            np.testing.assert_allclose(twist_error(ur5, pose, q, theta), 0.0, rtol=0, atol=1e-10)
            assert jf.task_field() is pose.position


def test_redundant_maps_within_damping(ur5, panda, rng):
    """Tool axis on UR5, full pose on Panda: held rows are met up to the damping error, the free one not."""
    for robot, orientation in ((ur5, ORIENTATIONS["axis sphere"]()), (panda, ORIENTATIONS["R_d"]())):
        for priority in ("position", "weighted"):
            pose = PoseField(circle_3d(**CIRCLE), orientation, priority=priority)
            jf = task_to_joint(pose, robot)
            for q, _ in states(robot, jf, rng, 5):
                A = jf.stacked_jacobian(q)
                err = twist_error(robot, pose, q, jf.velocity(q))
                p, R, _, _ = robot.frame_kinematics(q, np.zeros(robot.nv))
                S = pose.orientation.directions(R)
                held = np.concatenate([err[:3], S @ err[3:]])
                smin = np.linalg.svd(A, compute_uv=False)[-1]
                scale = np.linalg.norm(pose.velocity(p, R))
                assert np.linalg.norm(held) <= 1e-6 / smin**2 * scale * 4, (robot.name, priority)
    # the ToolAxis leaves the spin about the axis to the null space: a posture field changes it, not held rows
    pose = PoseField(circle_3d(**CIRCLE), ORIENTATIONS["axis fixed"]())
    plain = task_to_joint(pose, ur5)
    spun = task_to_joint(pose, ur5, nullspace=JointPointAttractor(UR5_REST, 2.0, ur5))
    q = states(ur5, plain, rng, 1)[0][0]
    p, R, J, _ = ur5.frame_kinematics(q, np.zeros(6))
    z = R @ pose.orientation.axis
    spin_plain, spin_ns = z @ J[3:] @ plain.velocity(q), z @ J[3:] @ spun.velocity(q)
    assert abs(spin_ns - spin_plain) > 1e-3
    # the held rows: equal up to the damping error λ²(AAᵀ + λ²I)⁻¹(b − Aϑ_N) of each
    A = plain.stacked_jacobian(q)
    smin = np.linalg.svd(A, compute_uv=False)[-1]
    bound = (
        1e-6
        / smin**2
        * (2 * np.linalg.norm(A @ plain.velocity(q)) + np.linalg.norm(A @ spun.nullspace.velocity(q)))
    )
    assert np.linalg.norm(A @ spun.velocity(q) - A @ plain.velocity(q)) <= bound


def test_priorities_differ_where_both_cannot_be_met(ur5):
    """At a UR5 wrist singularity (q5 = 0) the full pose is infeasible.

    "position" keeps the tip's velocity and gives up orientation; "weighted" trades one for the other.
    """
    q = np.array([0.3, -1.2, 1.6, -1.97, 0.0, 0.4])
    out = {}
    for priority in ("position", "weighted"):
        pose = PoseField(circle_3d(**CIRCLE), ORIENTATIONS["R_d"](), priority=priority)
        jf = task_to_joint(pose, ur5)
        assert jf.square and jf.near_singular(q)
        theta = jf.velocity(q)
        assert jf.last_singular  # the square mapping fell back to damped least squares
        out[priority] = twist_error(ur5, pose, q, theta)
        assert np.all(np.isfinite(theta))
        assert_rate_matches_fd(jf, q, np.array([0.2, -0.1, 0.3, 0.1, -0.2, 0.4]), rtol=1e-5)
    pos, wtd = out["position"], out["weighted"]
    assert np.linalg.norm(pos[:3]) < 1e-4 < np.linalg.norm(wtd[:3])
    assert np.linalg.norm(wtd[3:]) < np.linalg.norm(pos[3:])


# ------------------------------------------------------------------------ metrics
def test_orientation_errors_and_axes(ur5, rng):
    pose = PoseField(circle_3d(**CIRCLE), ORIENTATIONS["axis sphere"]())
    jf = task_to_joint(pose, ur5)
    Q = np.array([ur5.random_configuration(rng) for _ in range(4)])
    errs = jf.orientation_errors(Q)
    P, Z, D = jf.tool_axes(Q)
    for i, q in enumerate(Q):
        p, R, _, _ = ur5.frame_kinematics(q, np.zeros(6))
        np.testing.assert_allclose(P[i], p, atol=1e-15)
        np.testing.assert_allclose(Z[i], R[:, 2], atol=1e-15)
        np.testing.assert_allclose(D[i], (CENTER - p) / np.linalg.norm(CENTER - p), atol=1e-15)
        assert errs[i] == pytest.approx(math.acos(np.clip(Z[i] @ D[i], -1, 1)), abs=1e-7)
        assert pose.orientation_error(p, R) == pytest.approx(errs[i], abs=1e-14)


# ------------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    "make, exc, match",
    [
        (
            lambda: PoseField(circle_3d(**CIRCLE), np.ones((3, 3))),
            InputError,
            "orientation must be a rotation matrix",
        ),
        (lambda: PoseField(circle_3d(**CIRCLE), np.diag([1.0, 1.0, -1.0])), InputError, r"det R = -1"),
        (lambda: PoseField(circle_3d(**CIRCLE), np.eye(2)), ShapeError, r"orientation has shape \(2, 2\)"),
        (lambda: PoseField(circle_3d(**CIRCLE), "down"), InputError, "orientation must be a .3, 3. rotation"),
        (lambda: PoseField(circle_3d(**CIRCLE), None), InputError, "orientation must be"),
        (lambda: FixedOrientation(np.full((3, 3), np.nan)), NonFiniteError, "R_d contains NaN"),
        (lambda: FixedOrientation(1.01 * np.eye(3)), InputError, "R_d must be a rotation matrix"),
        (lambda: FixedOrientation(np.eye(3), gain=0.0), InputError, "gain must be finite and > 0"),
        (lambda: FixedOrientation(np.eye(3), max_rate=-1.0), InputError, "max_rate must be finite and > 0"),
        (
            lambda: ToolAxis(axis=(0.0, 0.0, 0.0)),
            InputError,
            r"axis must be a non-zero vector, got \[0.0, 0.0, 0.0\]",
        ),
        (lambda: ToolAxis(axis=(0.0, 1.0)), ShapeError, r"axis has shape \(2,\), expected \(3,\)"),
        (lambda: ToolAxis(direction=(0.0, 0.0, 0.0)), InputError, "direction must be a non-zero vector"),
        (lambda: ToolAxis(direction=(np.nan, 0.0, 1.0)), NonFiniteError, "direction contains NaN"),
        (
            lambda: ToolAxis(direction=lambda y: y, direction_jacobian=np.eye(3)),
            InputError,
            "direction_jacobian must be callable",
        ),
        (lambda: ToolAxis(direction_jacobian=lambda y: np.eye(3)), InputError, "need a callable direction"),
        (lambda: PoseField(PaperCircle(), np.eye(3)), InputError, "position_field must be a 3-D task field"),
        (lambda: PoseField("circle", np.eye(3)), InputError, "position_field must be a TaskField, got str"),
        (
            lambda: PoseField(circle_3d(**CIRCLE), np.eye(3), priority="orientation"),
            InputError,
            "priority must be one of",
        ),
        (
            lambda: PoseField(circle_3d(**CIRCLE), np.eye(3), orientation_weight=0.0),
            InputError,
            "orientation_weight must be",
        ),
    ],
)
def test_bad_fields(make, exc, match):
    with pytest.raises(exc, match=match):
        make()


def test_bad_mappings(arm, ur5, panda):
    pose = PoseField(circle_3d(**CIRCLE), DOWN)
    with pytest.raises(InputError, match=r"needs a robot loaded with task_axes='xyz'.*task_axes='xz'"):
        task_to_joint(pose, arm)  # the paper's planar arm
    two = vfc.Robot.from_urdf(CONTINUOUS, ee_frame="tip", task_axes="xyz")
    with pytest.raises(InputError, match=r"the pose task has 6 rows .* only nv = 2 joints"):
        task_to_joint(pose, two)
    with pytest.raises(InputError, match="nullspace needs a redundant arm"):
        task_to_joint(pose, ur5, nullspace=JointPointAttractor(UR5_REST, 1.0, ur5))
    with pytest.raises(InputError, match=r"damping must be > 0 for a redundant arm \(6 task rows < nv = 7\)"):
        task_to_joint(pose, panda, damping=0.0)
    with pytest.raises(
        InputError, match=r"nullspace field has \(nq, nv\) = \(6, 6\), but the robot has \(7, 7\)"
    ):
        task_to_joint(pose, panda, nullspace=JointPointAttractor(UR5_REST, 1.0, ur5))
    with pytest.raises(InputError, match="field must be a PoseField"):
        PoseToJointField(TaskPointAttractor([0.4, 0.0, 0.4]), panda)
    jf = task_to_joint(pose, panda)
    with pytest.raises(ShapeError, match=r"q has shape \(6,\), expected \(7,\)"):
        jf.velocity(UR5_REST)
    with pytest.raises(InputError, match=r"Q must be \(n, 7\)"):
        jf.orientation_errors(np.zeros(7))
    with pytest.raises(InputError, match="R must be a rotation matrix"):
        pose.velocity(CENTER, 2.0 * np.eye(3))


@pytest.mark.parametrize(
    "direction, extra, match",
    [
        (lambda y: np.zeros(2), {}, r"direction returned shape \(2,\), expected \(3,\)"),
        (lambda y: np.full(3, np.nan), {}, "direction returned non-finite values"),
        (lambda y: np.zeros(3), {}, "direction returned a zero vector"),
        (
            lambda y: y,
            {"direction_jacobian": lambda y: np.eye(2)},
            r"direction_jacobian returned shape \(2, 2\)",
        ),
        (
            lambda y: y,
            {"direction_jacobian": lambda y: np.eye(3), "direction_hessian": lambda y: np.zeros((3, 3))},
            r"direction_hessian returned shape \(3, 3\), expected \(3, 3, 3\)",
        ),
    ],
)
def test_bad_direction_callable(ur5, direction, extra, match):
    jf = task_to_joint(PoseField(circle_3d(**CIRCLE), ToolAxis(direction=direction, **extra)), ur5)
    with pytest.raises(InputError, match=match):
        jf.velocity_rate(UR5_REST, np.full(6, 0.1))


def test_user_exception_propagates(ur5):
    class Mine(Exception):
        pass

    def bad(y):
        raise Mine("from the user's direction")

    jf = task_to_joint(PoseField(circle_3d(**CIRCLE), ToolAxis(direction=bad)), ur5)
    with pytest.raises(Mine, match="from the user's direction"):
        jf.velocity(UR5_REST)
