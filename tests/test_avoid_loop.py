"""`avoid` in the closed loop: the stick-slip plant with torque limits and the robust VFC, on two arms.

Targets: clearance >= margin/2 at every sample, the contour regained within 5 mm once past the obstacle, an
attractor reached within 5 mm, joints inside their limits. The runs without avoidance show that each
obstacle is in the way.
"""

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin.exceptions import InputError
from vfc_pin.fields import Box, Capsule, Sphere, avoid

ARM = vfc.paper_arm()
Q0_PAPER = np.radians([45.0, 90.0])
Q_REST = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def _paper_run(field, duration):
    ctrl = vfc.control.RobustVFC(
        field, Mbar=np.diag([3.0, 0.2]), Kr=6.6, xi=0.01, sample_time=0.0025, torque_limits=ARM.torque_limits
    )
    return vfc.simulate(ARM, ctrl, Q0_PAPER, duration=duration, friction=True, torque_limits=True)


def _panda_run(panda, field, q0, duration):
    ctrl = vfc.control.RobustVFC(
        field,
        Mbar=panda.mass_matrix(Q_REST),
        Kr=20.0,
        xi=0.02,
        sample_time=0.001,
        torque_limits=panda.torque_limits,
    )
    return vfc.simulate(panda, ctrl, q0, duration=duration, friction=True, torque_limits=True)


def _inside_limits(robot, Q):
    lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    return bool(np.all((Q >= lo) & (Q <= hi)))


def _past(field, res, after):
    """Samples after ``after`` [s] where every link is out of the obstacles' reach (ϑ = ϑ₀ there)."""
    clear = field.clearances(res.q)
    return (res.t > after) & (clear > field.margin + field.influence + 0.01)


def test_paper_arm_circle_past_a_disc():
    circle = vfc.fields.PaperCircle()
    plain = vfc.fields.task_to_joint(circle, ARM)
    disc = Sphere([0.318 + 0.29, 0.0, 0.318], 0.03)  # beside the circle (28), in the arm's plane
    field = avoid(plain, ARM, disc)
    res = _paper_run(field, 20.0)
    clear = field.clearances(res.q)
    assert clear.min() >= field.margin / 2
    assert res.info["min_clearance"] == pytest.approx(clear.min())
    past = _past(field, res, 8.0)
    assert past.sum() > 1000 and res.distance[past].max() < 5e-3  # the contour regained past the disc
    assert (clear[res.t > 8.0] < field.margin + field.influence).any()  # the disc was met again on the lap
    assert _inside_limits(ARM, res.q)
    bare = field.clearances(_paper_run(plain, 6.0).q)  # the first pass by the disc
    assert bare.min() < field.margin / 2  # without avoidance the arm comes closer than margin/2


def test_paper_arm_attractor_past_a_capsule():
    goal = np.array([0.3, -0.55])
    plain = vfc.fields.task_to_joint(vfc.fields.TaskPointAttractor(goal, 1.0, max_speed=0.15), ARM)
    mid = np.array([0.468, 0.0, -0.275]) + 0.09 * np.array([0.85, 0.0, -0.52])  # beside the straight path
    field = avoid(plain, ARM, Capsule(mid - [0.02, 0.0, 0.03], mid + [0.02, 0.0, 0.03], 0.03))
    res = _paper_run(field, 8.0)
    assert field.clearances(res.q).min() >= field.margin / 2
    assert res.distance[-1] < 5e-3  # the attractor reached
    assert _inside_limits(ARM, res.q)
    assert field.clearances(_paper_run(plain, 8.0).q).min() < 0.0  # the straight path goes through it


@pytest.mark.parametrize("shape", ["sphere", "box"])
def test_panda_circle_past_an_obstacle_by_the_wrist(panda, shape):
    centre = np.array([0.40, 0.0, 0.45])
    circle = vfc.fields.circle_3d(center=centre, radius=0.15, normal=(1.0, 0.0, 0.0))
    posture = vfc.fields.JointPointAttractor(Q_REST, 1.0, robot=panda)
    plain = vfc.fields.task_to_joint(circle, panda, nullspace=posture)
    obstacle = {
        "sphere": Sphere(centre + [0.11, 0.0, 0.15], 0.035),
        "box": Box(centre + [0.125, 0.0, 0.15], [0.02, 0.03, 0.02]),
    }[shape]
    field = avoid(plain, panda, obstacle)
    res = _panda_run(panda, field, Q_REST, 5.0)
    clear = field.clearances(res.q)
    assert clear.min() >= field.margin / 2
    assert (clear < field.margin + field.influence / 2).any()  # the obstacle was in reach (the push acted)
    # the push goes through the task's null space first: the hand stays on its circle throughout
    assert res.distance[res.t > 3.0].max() < 5e-3
    assert _inside_limits(panda, res.q)


@pytest.mark.parametrize("shape", ["sphere", "box", "capsule"])
def test_panda_attractor_past_an_obstacle_beside_the_hand(panda, shape):
    start = panda.task_position(Q_REST)
    goal = start + [0.0, 0.45, 0.0]  # a straight hand path 0.45 m sideways
    attractor = vfc.fields.TaskPointAttractor(goal, 2.0, max_speed=0.25)
    posture = vfc.fields.JointPointAttractor(Q_REST, 1.0, robot=panda)
    plain = vfc.fields.task_to_joint(attractor, panda, nullspace=posture)
    c = 0.5 * (start + goal) + [0.09, 0.0, -0.08]  # in front of the hand's lower half, half way
    obstacle = {
        "sphere": Sphere(c, 0.035),
        "box": Box(c, [0.03, 0.03, 0.03]),
        "capsule": Capsule(c - [0.0, 0.0, 0.03], c + [0.0, 0.0, 0.03], 0.03),
    }[shape]
    for null_yield in (0.0, 1.0):  # the law as before, and with the posture yielding to the obstacle
        field = avoid(plain, panda, obstacle, null_yield=null_yield)
        res = _panda_run(panda, field, Q_REST, 4.0)
        assert field.clearances(res.q).min() >= field.margin / 2
        assert res.distance[-1] < 5e-3  # the attractor reached
        assert _inside_limits(panda, res.q)
    bare = field.clearances(_panda_run(panda, plain, Q_REST, 4.0).q)
    assert bare.min() < field.margin / 2  # without avoidance the hand comes closer than margin/2
    assert min(bare[0], bare[-1]) > field.margin + field.influence  # start and goal out of reach


@pytest.mark.parametrize("shape", ["sphere", "box", "capsule"])
def test_panda_attractor_round_an_obstacle_centred_on_its_straight_path(panda, shape):
    """Head on: the defaults for a point attractor (the yield, the circulation over the top) get it past."""
    start = panda.task_position(Q_REST)
    goal = start + [0.0, 0.45, 0.0]
    attractor = vfc.fields.TaskPointAttractor(goal, 2.0, max_speed=0.25)
    posture = vfc.fields.JointPointAttractor(Q_REST, 1.0, robot=panda)
    plain = vfc.fields.task_to_joint(attractor, panda, nullspace=posture)
    c = 0.5 * (start + goal)  # on the hand's straight path, half way
    obstacle = {
        "sphere": Sphere(c, 0.035),
        "box": Box(c, [0.03, 0.03, 0.03]),
        "capsule": Capsule(c - [0.0, 0.0, 0.03], c + [0.0, 0.0, 0.03], 0.03),
    }[shape]
    field = avoid(plain, panda, obstacle)
    assert (field.null_yield, field.circulation) == (1.0, 0.25)  # chosen for a field that goes to a point
    res = _panda_run(panda, field, Q_REST, 6.0)
    assert field.clearances(res.q).min() >= field.margin / 2
    assert res.distance[-1] < 5e-3  # the attractor reached
    assert _inside_limits(panda, res.q)
    if shape != "sphere":  # the law without them stops in front of a face or a cylinder's side
        bare = avoid(plain, panda, obstacle, null_yield=0.0, circulation=0.0)
        assert _panda_run(panda, bare, Q_REST, 6.0).distance[-1] > 0.1


def test_panda_limit_holds_where_an_obstacles_push_drives_the_joint_into_it(panda):
    """Pushes one after another, the limits last: the obstacle's (with the yield) cannot undo them.

    Pushes each computed on ϑ₀ and summed took joint 5 0.28 rad past its limit here.
    """
    start = panda.task_position(Q_REST)
    goal = start + [0.0, 0.45, 0.0]
    attractor = vfc.fields.TaskPointAttractor(goal, 2.0, max_speed=0.25)
    posture = vfc.fields.JointPointAttractor(Q_REST, 1.0, robot=panda)
    plain = vfc.fields.task_to_joint(attractor, panda, nullspace=posture)
    cube = Box(0.5 * (start + goal) + [0.03, 0.0, 0.03], [0.03, 0.03, 0.03])
    field = avoid(plain, panda, cube, null_yield=1.0, circulation=0.0)
    res = _panda_run(panda, field, Q_REST, 6.0)
    lo, hi = panda.model.lowerPositionLimit, panda.model.upperPositionLimit
    assert np.minimum(res.q - lo, hi - res.q).min() >= field.limit_margin / 2
    assert field.clearances(res.q).min() >= field.margin / 2


def test_panda_joint_target_past_a_limit_stays_inside(panda):
    hi = panda.model.upperPositionLimit[3]
    target = Q_REST.copy()
    target[3] = hi + 0.3  # past joint 4's upper limit
    field = avoid(vfc.fields.JointPointAttractor(target, 2.0, robot=panda), panda, [], limit_margin=0.05)
    res = _panda_run(panda, field, Q_REST, 3.0)
    assert _inside_limits(panda, res.q)
    assert res.q[:, 3].max() <= hi - field.limit_margin / 2
    assert res.q[-1, 3] > hi - 0.1  # it went as far as the limit allows
    assert "min_clearance" not in res.info  # no obstacle, no clearance recorded
    bare = _panda_run(panda, vfc.fields.JointPointAttractor(target, 2.0, robot=panda), Q_REST, 3.0)
    assert bare.q[:, 3].max() > hi  # without it the joint goes past


def test_simulate_refuses_q0_outside_the_limits(panda):
    field = avoid(vfc.fields.JointPointAttractor(Q_REST, 1.0, robot=panda), panda, [])
    q0 = Q_REST.copy()
    q0[3] = 0.2  # above joint 4's upper limit (-0.0698 rad)
    with pytest.raises(InputError, match="panda_joint4"):
        _panda_run(panda, field, q0, 0.01)
