"""#31: NaN never passes through a public method, and a user's field of the wrong shape is named."""

from __future__ import annotations

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin.exceptions import InputError, NonFiniteError
from vfc_pin.fields import (
    JointPointAttractor,
    PaperCircle,
    TaskField,
    TaskPointAttractor,
    circle_3d,
    ellipse,
    ellipse_3d,
    task_to_joint,
)

BAD = [np.nan, np.inf, -np.inf]

TASK_FIELDS = {
    "PaperCircle": (PaperCircle(), [0.6, 0.1]),
    "ellipse": (ellipse((0.3, 0.3), (0.2, 0.1)), [0.5, 0.1]),
    "circle_3d": (circle_3d((0.0, 0.0, 0.5), 0.1), [0.2, 0.0, 0.4]),
    "ellipse_3d": (ellipse_3d((0.0, 0.0, 0.5), (0.2, 0.1)), [0.2, 0.0, 0.4]),
    "TaskPointAttractor": (TaskPointAttractor((0.3, 0.2), gain=2.0), [0.1, 0.1]),
}


@pytest.mark.parametrize("name", sorted(TASK_FIELDS))
@pytest.mark.parametrize("bad", BAD)
def test_a_task_fields_body_refuses_a_non_finite_point(name, bad):
    field, y = TASK_FIELDS[name]
    rng = np.random.default_rng(1)
    for i in range(len(y)):
        yy = np.array(y, dtype=float)
        yy[i] = bad
        with pytest.raises(NonFiniteError, match=rf"{type(field).__name__}: y must be finite"):
            field.velocity_and_jacobian(yy)
    for _ in range(20):  # finite points nearby: finite values
        nu, D = field.velocity_and_jacobian(np.array(y) + 0.1 * rng.standard_normal(len(y)))
        assert np.isfinite(nu).all() and np.isfinite(D).all()


@pytest.mark.parametrize("bad", BAD)
def test_a_joint_attractors_body_refuses_a_non_finite_state(bad):
    f = JointPointAttractor([0.1, 0.2], 1.5)
    with pytest.raises(NonFiniteError, match="q must be finite"):
        f.velocity_and_rate(np.array([bad, 0.0]), np.zeros(2))
    with pytest.raises(NonFiniteError, match="v must be finite"):
        f.velocity_and_rate(np.zeros(2), np.array([0.0, bad]))


@pytest.mark.parametrize("bad", BAD)
def test_the_mapping_refuses_a_non_finite_configuration(bad):
    jf = task_to_joint(PaperCircle(), vfc.paper_arm())
    with pytest.raises(NonFiniteError):
        jf.velocity_and_rate(np.array([bad, 0.3]), np.zeros(2))


@pytest.mark.parametrize(
    ("returns", "match"),
    [
        (lambda y: (np.zeros(3), np.zeros((2, 2))), r"returned ν of shape \(3,\) and Dν of shape \(2, 2\)"),
        (lambda y: (np.zeros(2), np.zeros(2)), r"Dν of shape \(2,\), expected \(2,\) and \(2, 2\)"),
        (lambda y: np.zeros(3), r"must return a pair"),
        (lambda y: np.zeros(2), r"returned ν of shape \(\) and Dν of shape \(\)"),
        (lambda y: ("a", "b"), r"field must be"),
        (lambda y: ([0.1, 0.0], [[0.0, 0.0], [0.0, 0.0]]), None),  # lists of numbers: converted, fine
    ],
)
def test_a_users_task_field_of_the_wrong_shape_is_named(returns, match):
    class Mine(TaskField):
        dim = 2

        def velocity_and_jacobian(self, y):
            return returns(y)

    arm = vfc.paper_arm()
    jf = task_to_joint(Mine(), arm)
    q, v = np.deg2rad([45.0, 90.0]), np.zeros(2)
    if match is None:
        theta, beta = jf.velocity_and_rate(q, v)
        assert np.isfinite(theta).all() and np.isfinite(beta).all()
        return
    with pytest.raises(InputError, match=match):
        jf.velocity_and_rate(q, v)


def test_a_users_task_field_that_returns_nan_is_named_with_the_point():
    class Hole(TaskField):
        dim = 2

        def velocity_and_jacobian(self, y):
            return np.array([np.nan, 0.0]), np.zeros((2, 2))

    jf = task_to_joint(Hole(), vfc.paper_arm())
    with pytest.raises(NonFiniteError, match=r"Hole.velocity_and_jacobian\(y\) is not finite at y = \["):
        jf.velocity_and_rate(np.deg2rad([45.0, 90.0]), np.zeros(2))


@pytest.mark.parametrize("tau", [[np.nan, 0.0], [0.0, np.inf]])
def test_saturate_refuses_a_non_finite_torque_and_a_bad_limit(tau):
    with pytest.raises(NonFiniteError, match="tau"):
        vfc.control.saturate(tau, [1.0, 1.0])
    with pytest.raises(InputError, match=r"limits must be > 0"):
        vfc.control.saturate([1.0, 2.0], [1.0, -1.0])
    np.testing.assert_array_equal(vfc.control.saturate([3.0, -3.0], [1.0, 2.0]), [1.0, -2.0])
