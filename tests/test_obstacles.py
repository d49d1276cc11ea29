"""The analytic obstacles: signed distances, gradients and Hessians against finite differences; bad input."""

import numpy as np
import pytest

from vfc_pin.exceptions import InputError, NonFiniteError
from vfc_pin.fields import Box, Capsule, Sphere

R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]) @ np.array(
    [[1.0, 0.0, 0.0], [0.0, np.cos(0.4), -np.sin(0.4)], [0.0, np.sin(0.4), np.cos(0.4)]]
)
SHAPES = {
    "sphere": Sphere([0.1, -0.2, 0.3], 0.1),
    "capsule": Capsule([0.0, 0.0, 0.0], [0.3, 0.1, 0.2], 0.05),
    "box": Box([0.2, 0.0, 0.1], [0.1, 0.2, 0.05], rotation=R, rounding=0.01),
    "sharp box": Box([0.2, 0.0, 0.1], [0.1, 0.2, 0.05], rounding=0.0),
}


def _outside_points(shape, rng, n=40):
    pts = []
    while len(pts) < n:
        x = rng.normal(size=3) * 0.3
        if shape.distance(x) > 0.01:
            pts.append(x)
    return pts


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_gradient_and_hessian_against_finite_differences(name):
    shape, rng, h = SHAPES[name], np.random.default_rng(7), 1e-6
    for x in _outside_points(shape, rng):
        phi, g, H = shape.distance_and_derivatives(x)
        g_fd = np.array(
            [(shape.distance(x + h * e) - shape.distance(x - h * e)) / (2 * h) for e in np.eye(3)]
        )
        H_fd = np.array(
            [(shape.gradient(x + h * e) - shape.gradient(x - h * e)) / (2 * h) for e in np.eye(3)]
        )
        assert np.allclose(g, g_fd, atol=1e-7), (x, g, g_fd)
        assert np.allclose(H, H_fd, atol=1e-6 * max(1.0, np.abs(H).max())), (x, H, H_fd)
        assert np.allclose(H, H.T)
        assert np.linalg.norm(g) <= 1.0 + 1e-12  # 1-Lipschitz: a lower bound of the Euclidean distance


def test_distances_are_true_or_conservative():
    s, c = SHAPES["sphere"], SHAPES["capsule"]
    assert s.distance([0.1, -0.2, 0.6]) == pytest.approx(0.2)
    assert s.distance([0.1, -0.2, 0.3]) == pytest.approx(-0.1)  # the centre
    assert c.distance([0.0, 0.0, -0.3]) == pytest.approx(0.25)  # beyond the end a
    mid = np.array([0.15, 0.05, 0.1]) + 0.2 * np.array([0.0, 1.0, -0.5]) / np.linalg.norm([0.0, 1.0, -0.5])
    assert c.distance(mid) == pytest.approx(0.15)  # normal to the axis ((0, 1, -.5) ⊥ (3, 1, 2))
    box = Box([0.0, 0.0, 0.0], [0.1, 0.2, 0.3], rounding=0.02)
    assert box.distance([0.5, 0.0, 0.0]) == pytest.approx(0.4)  # along a face normal: the true distance
    assert box.distance([0.0, 0.0, 0.3]) == pytest.approx(0.0)  # the half extents are kept on the axes
    corner = np.array([0.2, 0.3, 0.4])
    true = np.linalg.norm(corner - np.array([0.08, 0.18, 0.28])) - 0.02  # to the Euclidean rounded box
    assert box.distance(corner) <= true + 1e-12  # the L3 rounding: a lower bound off the faces
    assert box.distance([0.0, 0.0, 0.0]) < 0.0


def test_moving_centre_and_its_time_derivative():
    motion = lambda t: (np.array([0.1 * np.sin(t), 0.0, 0.05 * t]), np.array([0.1 * np.cos(t), 0.0, 0.05]))  # noqa: E731
    x, h = np.array([0.4, 0.1, 0.2]), 1e-6
    for shape in (
        Sphere([0.0, 0.0, 0.0], 0.1, motion=motion),
        Capsule([0.0, 0.0, 0.0], [0.0, 0.1, 0.0], 0.05, motion=motion),
        Box([0.0, 0.0, 0.0], [0.1, 0.1, 0.1], motion=motion),
    ):
        t = 0.7
        assert shape.moving
        fd = (shape.distance(x, t + h) - shape.distance(x, t - h)) / (2 * h)
        assert shape.time_derivative(x, t) == pytest.approx(fd, rel=1e-6, abs=1e-9)
        assert shape.distance(x, 0.0) == pytest.approx(type(shape).distance(shape, x))  # d(0) = 0 here


@pytest.mark.parametrize(
    "make, argument",
    [
        (lambda: Sphere([0, 0, 0], -0.1), "radius"),
        (lambda: Sphere([0, 0, 0], 0.0), "radius"),
        (lambda: Sphere([0, np.nan, 0], 0.1), "center"),
        (lambda: Sphere([0, 0], 0.1), "center"),
        (lambda: Sphere("here", 0.1), "center"),
        (lambda: Capsule([0, 0, 0], [1, 0, 0], -1.0), "radius"),
        (lambda: Capsule([0, 0, np.inf], [1, 0, 0], 0.1), "a"),
        (lambda: Box([0, 0, 0], [0.1, 0.0, 0.1]), "half_extents"),
        (lambda: Box([0, 0, 0], [0.1, -0.1, 0.1]), "half_extents"),
        (lambda: Box([0, 0, 0], [0.1, 0.1, np.nan]), "half_extents"),
        (lambda: Box([0, 0, 0], [0.1, 0.1, 0.1], rotation=2 * np.eye(3)), "rotation"),
        (lambda: Box([0, 0, 0], [0.1, 0.1, 0.1], rounding=0.2), "rounding"),
        (lambda: Sphere([0, 0, 0], 0.1, motion="fast"), "motion"),
    ],
)
def test_bad_shapes_are_refused_naming_the_argument(make, argument):
    with pytest.raises(InputError, match=argument) as err:
        make()
    assert err.value.argument == argument


def test_bad_points_and_motions():
    s = Sphere([0, 0, 0], 0.1, motion=lambda t: (np.zeros(2), np.zeros(3)))
    with pytest.raises(InputError, match=r"motion\(t\)\[0\]"):
        s.distance([1.0, 0.0, 0.0], 1.0)
    with pytest.raises(NonFiniteError, match="x"):
        SHAPES["sphere"].distance([np.nan, 0.0, 0.0])
    with pytest.raises(InputError, match="motion"):
        Sphere([0, 0, 0], 0.1, motion=lambda t: 3.0).distance([1.0, 0.0, 0.0], 0.5)


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_the_cheap_lower_bound_never_exceeds_the_distance(name):
    from vfc_pin.fields.obstacles import lower_bound

    shape, rng = SHAPES[name], np.random.default_rng(4)
    c, rb, s, r0 = np.split(lower_bound(shape.kind, shape.parameters()), [3, 4, 5])
    for x in rng.normal(size=(300, 3)) * 0.5:
        assert s[0] * (np.linalg.norm(x - c) - rb[0]) - r0[0] <= shape.distance(x) + 1e-12
