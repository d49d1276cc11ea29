"""One judgement of gains: the tuner's region is the constructor's, warnings name it, runs that leave it."""

import warnings

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin import tuning
from vfc_pin.control import RobustVFC
from vfc_pin.exceptions import InputError
from vfc_pin.fields import PaperCircle, circle_3d, task_to_joint
from vfc_pin.tuning import GainWarning

TS = 0.0025
Q0 = np.deg2rad([45.0, 90.0])


@pytest.fixture(scope="module")
def xarm7():
    robot = vfc.Robot.from_example_robot_data("xarm7", ee_frame="link_eef", task_axes="xyz")
    return robot, robot.configuration(np.array([0.0, -0.3, 0.0, 0.9, 0.0, 1.2, 0.0]))


def xarm_circle(robot, q0):
    y0 = robot.task_position(q0)
    circle = circle_3d(center=y0 + np.array([0.0, 0.13, 0.0]), radius=0.1, normal=(0.0, 0.3, 1.0))
    return task_to_joint(circle, robot, nullspace=vfc.fields.JointPointAttractor(q0, 1.0, robot=robot))


def test_the_tuners_gains_never_warn_and_the_joint_box_would(xarm7):
    robot, q0 = xarm7
    field = xarm_circle(robot, q0)
    g = tuning.suggest_gains(robot, 0.002, field, q0)
    assert g.min_xi_range is None and g.xi == pytest.approx(2.0 * float(g.min_xi))
    with warnings.catch_warnings():
        warnings.simplefilter("error", GainWarning)
        RobustVFC(field, **g.controller_kwargs(), torque_limits=robot.torque_limits)
    # the constructor judged the tuner's region, with the tuner's criteria: nothing to say
    c = tuning.check_gains(RobustVFC(field, **g.controller_kwargs(), check_gains=False))
    assert c.ok and c.region == g.region.describe()
    # judged over the whole joint box, the same gains fail: ξ is far below the box's bound
    other = xarm_circle(robot, q0)  # the same field, built again: the tuner never judged it
    with pytest.warns(GainWarning, match=r"over the joint range \(256 random configurations") as rec:
        RobustVFC(other, **g.controller_kwargs())
    box = tuning.check_gains(RobustVFC(other, **g.controller_kwargs(), check_gains=False), warn=False)
    assert float(box.min_xi) > 5 * g.xi and len(rec) >= 1


def test_a_warning_names_the_region_it_judged(arm):
    field = task_to_joint(PaperCircle(), arm)
    g = tuning.suggest_gains(arm, TS, field, Q0, xi=0.0005)  # a given ξ below the sampling bound
    (note,) = [n for n in g.notes if "constructor will warn the same" in n]
    assert "below the sampling bound" in note and "on the region (the flow of the field from q0" in note
    with pytest.warns(GainWarning) as rec:
        RobustVFC(field, **g.controller_kwargs())
    msg = str(rec[0].message)
    assert "xi = 0.5 ms is below the sampling bound" in msg
    assert "on the region suggest_gains judged for this field: the flow of the field from q0 over 20 s" in msg
    assert rec[0].filename == __file__


def _short_region_gains(arm, field, **kw):
    # a region of the first 0.5 s of flow only: the closed loop goes on around the circle, out of it
    return tuning.suggest_gains(arm, TS, field, Q0, horizon=0.5, spread=0.0, **kw)


def test_check_region_names_the_state_where_the_arm_left(arm):
    field = task_to_joint(PaperCircle(), arm)
    g = _short_region_gains(arm, field)
    ctrl = RobustVFC(field, **g.controller_kwargs(), torque_limits=arm.torque_limits)
    res = vfc.simulate(arm, ctrl, Q0, duration=4.0, friction=True, torque_limits=True, progress=False)
    with pytest.warns(GainWarning, match=r"the arm left the region its gains were judged on at t = ") as rec:
        seen = tuning.check_region(res, g)
    assert len(rec) == 1 and not seen.ok  # once
    k = int(np.argmin(np.abs(res.t - seen.left_time)))
    np.testing.assert_allclose(seen.left_q, res.q[k])
    assert seen.offset > 1e-3 and f"q = {np.round(seen.left_q, 3).tolist()}" in str(rec[0].message)
    assert g.region.distance(arm, seen.left_q) == pytest.approx(seen.offset)
    # the default region (20 s of flow, ±0.1 rad) holds the same run: quiet
    full = tuning.suggest_gains(arm, TS, field, Q0)
    ctrl = RobustVFC(field, **full.controller_kwargs(), torque_limits=arm.torque_limits)
    res = vfc.simulate(arm, ctrl, Q0, duration=4.0, friction=True, torque_limits=True, progress=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error", GainWarning)
        assert tuning.check_region(res, full).ok
    with pytest.raises(InputError, match="gains must be a vfc_pin.tuning.GainSuggestion"):
        tuning.check_region(res, ctrl)
    with pytest.raises(InputError, match="result must be a vfc_pin.SimulationResult"):
        tuning.check_region(full, full)


def test_check_true_rejudges_where_the_closed_loop_went(arm):
    field = task_to_joint(PaperCircle(), arm)
    plain = _short_region_gains(arm, field)
    g = _short_region_gains(arm, field, check=True, check_duration=3.0)
    text = "\n".join(g.refinement)
    assert "3 s on the model" in text and "left the region" in text and "re-derived with those states" in text
    assert g.region.visited > 0 and "the closed-loop check visited" in g.region.describe()
    assert len(g.region.samples) > len(plain.region.samples)
    assert float(g.min_xi) >= float(plain.min_xi)  # the bound over more states can only grow
    assert "Closed-loop check:" in str(g)
    with warnings.catch_warnings():  # and the constructor judges the enlarged region
        warnings.simplefilter("error", GainWarning)
        RobustVFC(field, **g.controller_kwargs())
    with pytest.raises(InputError, match="check=True needs a field"):
        tuning.suggest_gains(arm, TS, check=True)


def test_pose_field_rates_count_toward_kr(xarm7):
    robot, q0 = xarm7
    y0 = robot.task_position(q0)
    circle = circle_3d(center=y0 + np.array([0.0, 0.13, 0.0]), radius=0.1, normal=(0.0, 0.3, 1.0))
    axis = vfc.fields.ToolAxis(direction=(0.0, 0.0, -1.0), gain=40.0)  # a fast orientation field
    pose = task_to_joint(vfc.fields.PoseField(circle, orientation=axis), robot)
    g = tuning.suggest_gains(robot, 0.001, pose, q0, horizon=2.0)
    plain = tuning.suggest_gains(robot, 0.001, xarm_circle(robot, q0), q0, horizon=2.0)
    assert g.field_rate > plain.field_rate  # the orientation's rates are in Dϑ
    assert "its orientation rates included" in "\n".join(g.reasons())
