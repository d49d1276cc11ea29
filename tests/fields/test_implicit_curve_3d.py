"""Circle3D (the generic ImplicitCurve3D on closed-form surfaces) against the generic class and an oracle.

The oracle is the field's formula written out once more, with NumPy and the product rule:
ν = −Σ k_i f_i ∇f_i + c t, t = ±∇f1 × ∇f2, k_i = k0 / (|f_i| ‖∇f_i‖ + ε),
c = c0 exp(−μ(|f1| + |f2|)) / ‖t‖, sign(0) = 0. It checks the generic class too (also
on surfaces with a non-zero second Hessian, which the circle's plane does not have).
"""

import numpy as np
import pytest

from vfc_pin.exceptions import InputError, ShapeError
from vfc_pin.fields import Circle3D, ImplicitCurve3D, circle_3d, ellipse_3d
from vfc_pin.fields import implicit_curve_3d as ic3

RTOL = 1e-12

NORMALS = {
    "z": (0.0, 0.0, 1.0),
    "x": (1.0, 0.0, 0.0),
    "minus_y": (0.0, -2.0, 0.0),
    "diag_xy": (1.0, 1.0, 0.0),
    "tilted_yz": (0.0, 0.6, 0.8),
    "panda": (0.3, -0.2, 1.0),
    "tilted_all": (-0.7, 0.2, -0.4),
}
CIRCLES = [
    dict(center=(0.45, 0.0, 0.45), radius=0.12),
    dict(center=(-0.2, 0.3, 0.1), radius=0.4, k0=0.3, c0=0.05, mu=5.0, eps=0.01),
    dict(center=(0.5, 0.25, 0.5), radius=0.375, mu=0.0),
]


def unit(v):
    v = np.asarray(v, dtype=float)
    return v / float(np.linalg.norm(v))  # the same operations as circle_3d's frame


def oracle(fs, gs, Hs, k0, c0, mu, eps, sgn):
    """(ν, Dν) of the field from f_i, ∇f_i, ∇²f_i; sgn = −1 travels against ∇f1 × ∇f2."""
    nu, D = np.zeros(3), np.zeros((3, 3))
    for f, g, H in zip(fs, gs, Hs, strict=True):
        n = max(np.linalg.norm(g), 1e-12)
        k = k0 / (abs(f) * n + eps)
        dk = -(k**2 / k0) * (np.sign(f) * n * g + abs(f) * (H @ g) / n)  # D of k0 / (|f| ‖∇f‖ + ε)
        nu -= k * f * g
        D -= f * np.outer(g, dk) + k * np.outer(g, g) + k * f * H
    t = sgn * np.cross(gs[0], gs[1])
    # D(a × b) = [a]× Db − [b]× Da, with [a]× M the cross product of a with each column of M
    Dt = sgn * (np.cross(gs[0], Hs[1], axis=0) - np.cross(gs[1], Hs[0], axis=0))
    nt = max(np.linalg.norm(t), 1e-12)
    c = c0 * np.exp(-mu * (abs(fs[0]) + abs(fs[1]))) / nt
    dc = c * (-mu * (np.sign(fs[0]) * gs[0] + np.sign(fs[1]) * gs[1]) - Dt.T @ t / nt**2)
    return nu + c * t, D + np.outer(t, dc) + c * Dt


def circle_parts(center, radius, normal):
    """The sphere and plane with analytic derivatives, written independently of the package."""
    c, r, n = np.asarray(center, dtype=float), float(radius), unit(normal)
    return dict(
        f1=lambda y: (y - c) @ (y - c) - r * r,
        f2=lambda y: n @ (y - c),
        grad1=lambda y: 2.0 * (y - c),
        grad2=lambda y: n,
        hess1=lambda y: 2.0 * np.eye(3),
        hess2=lambda y: np.zeros((3, 3)),
    )


def make_pair(normal, reverse, center, radius, **kw):
    """(Circle3D from circle_3d, generic ImplicitCurve3D on the same surfaces, oracle at y)."""
    fast = circle_3d(center, radius, normal, reverse=reverse, **kw)
    parts = circle_parts(center, radius, normal)
    generic = ImplicitCurve3D(**parts, reverse=not reverse, **kw)  # circle_3d's orientation flip

    def ref(y):
        fs = (parts["f1"](y), parts["f2"](y))
        gs = (parts["grad1"](y), parts["grad2"](y))
        Hs = (parts["hess1"](y), parts["hess2"](y))
        return oracle(
            fs, gs, Hs, generic.k0, generic.c0, generic.mu, generic.eps, -1.0 if generic.reverse else 1.0
        )

    return fast, generic, ref


def assert_close(a, b, what):
    scale = float(np.max(np.abs(b)))
    np.testing.assert_allclose(a, b, rtol=RTOL, atol=RTOL * scale, err_msg=what)


def assert_same_field(fast, generic, ref, y):
    nu_f, D_f = fast.velocity_and_jacobian(y)
    nu_g, D_g = generic.velocity_and_jacobian(y)
    nu_r, D_r = ref(y)
    assert_close(nu_f, nu_g, f"ν fast vs generic at {y}")
    assert_close(D_f, D_g, f"Dν fast vs generic at {y}")
    assert_close(nu_g, nu_r, f"ν generic vs oracle at {y}")
    assert_close(D_g, D_r, f"Dν generic vs oracle at {y}")
    np.testing.assert_array_equal(fast.velocity(y), nu_f)  # the checked ν is the one body's


def random_points(rng, center, radius, normal, n=40):
    """Points off, near (1e-9 relative) and roughly on each surface, and generic ones."""
    c, n_hat = np.asarray(center, dtype=float), unit(normal)
    out = []
    for scale in (0.01, 0.1, 1.0):
        out += [c + scale * rng.normal(size=3) for _ in range(n // 4)]
    for _ in range(n // 4):
        d = rng.normal(size=3)
        d -= (d @ n_hat) * n_hat
        on_curve = c + radius * d / np.linalg.norm(d)
        for s1 in (0.0, 1e-9, -1e-9, 0.05):  # along the sphere's normal
            for s2 in (0.0, 1e-9, -1e-9, 0.03):  # along the plane's normal
                out.append(on_curve + s1 * (on_curve - c) / radius + s2 * n_hat)
    return out


@pytest.mark.parametrize("reverse", [False, True], ids=["ccw", "cw"])
@pytest.mark.parametrize("normal", list(NORMALS.values()), ids=list(NORMALS))
@pytest.mark.parametrize("circle", CIRCLES, ids=["panda", "params", "mu0"])
def test_fast_equals_generic_and_oracle(circle, normal, reverse, rng):
    fast, generic, ref = make_pair(normal, reverse, **circle)
    assert type(fast) is Circle3D and fast.reverse == generic.reverse
    checked = 0
    for y in random_points(rng, circle["center"], circle["radius"], normal):
        if np.min(np.abs(fast.levels(y))) < 1e-14:
            continue  # within rounding of a kink, sign(f) may differ: exact zeros are tested below
        assert_same_field(fast, generic, ref, y)
        checked += 1
    assert checked >= 100


def exact_points():
    """(circle kwargs, normal, y, which f_i are exactly 0) from binary-exact data."""
    c, r = (0.5, 0.25, 0.5), 0.375
    a, z = 0.25, 0.125  # 2a² + z² = r²: on the sphere
    cen = np.array(c)
    return [
        ("z_curve", c, r, (0.0, 0.0, 1.0), cen + [r, 0.0, 0.0], (True, True)),
        ("z_curve_y", c, r, (0.0, 0.0, 1.0), cen + [0.0, -r, 0.0], (True, True)),
        ("x_curve", c, r, (1.0, 0.0, 0.0), cen + [0.0, 0.0, r], (True, True)),
        ("diag_curve", c, r, (1.0, 1.0, 0.0), cen + [a, -a, z], (True, True)),
        ("tilted_curve", c, r, (0.0, 0.6, 0.8), cen + [-r, 0.0, 0.0], (True, True)),
        ("z_sphere_only", c, r, (0.0, 0.0, 1.0), cen + [0.0, 0.0, r], (True, False)),
        ("panda_sphere_only", c, r, (0.3, -0.2, 1.0), cen + [a, a, z], (True, False)),
        ("diag_plane_only", c, r, (1.0, 1.0, 0.0), cen + [0.5, -0.5, 0.25], (False, True)),
        ("tilted_plane_only", c, r, (0.0, 0.6, 0.8), cen + [0.125, 0.0, 0.0], (False, True)),
        ("centre", c, r, (0.3, -0.2, 1.0), cen, (False, True)),
    ]


EXACT = exact_points()


@pytest.mark.parametrize("reverse", [False, True], ids=["ccw", "cw"])
@pytest.mark.parametrize("name, c, r, normal, y, zero", EXACT, ids=[e[0] for e in EXACT])
def test_exactly_on_a_surface(name, c, r, normal, y, zero, reverse):
    """At f_i = 0 exactly (sign(0) = 0): the same ν, Dν as the generic class and the oracle."""
    fast, generic, ref = make_pair(normal, reverse, center=c, radius=r)
    levels = fast.levels(y)
    assert tuple(levels == 0.0) == zero, levels
    assert_same_field(fast, generic, ref, y)


@pytest.mark.parametrize("reverse", [False, True], ids=["ccw", "cw"])
@pytest.mark.parametrize("name, c, r, normal, y, zero", EXACT[:5], ids=[e[0] for e in EXACT[:5]])
def test_kink_is_the_mean_of_the_one_sided_limits(name, c, r, normal, y, zero, reverse, rng):
    """On the curve Dν is the mean of the limits from either side (sign(0) = 0), which differ."""
    fast = circle_3d(c, r, normal, reverse=reverse)
    D0 = fast.velocity_jacobian(y)
    scale = np.max(np.abs(D0))
    for _ in range(3):
        delta = rng.normal(size=3)
        delta /= np.linalg.norm(delta)
        Dp, Dm = fast.velocity_jacobian(y + 1e-9 * delta), fast.velocity_jacobian(y - 1e-9 * delta)
        np.testing.assert_allclose((Dp + Dm) / 2, D0, rtol=0, atol=1e-6 * scale)
        assert np.max(np.abs(Dp - Dm)) > 0.02 * scale


@pytest.mark.parametrize("reverse", [False, True], ids=["ccw", "cw"])
@pytest.mark.parametrize("normal", list(NORMALS.values()), ids=list(NORMALS))
def test_jacobian_matches_finite_differences(normal, reverse, rng):
    fast = circle_3d((0.45, 0.0, 0.45), 0.12, normal, reverse=reverse, mu=5.0)
    h = 1e-6
    checked = 0
    for y in random_points(rng, (0.45, 0.0, 0.45), 0.12, normal):
        if np.min(np.abs(fast.levels(y))) < 1e-4:  # a step of h must not cross a kink
            continue
        if np.linalg.norm(np.cross(y - fast.center, fast.normal)) < 0.03:
            continue  # near the axis (∇f1 ∥ ∇f2, singular) the FD truncation error grows as ρ⊥⁻³
        D = fast.velocity_jacobian(y)
        E = np.eye(3) * h
        fd = np.column_stack(
            [(fast.velocity(y + E[j]) - fast.velocity(y - E[j])) / (2 * h) for j in range(3)]
        )
        np.testing.assert_allclose(D, fd, rtol=0, atol=1e-7 * np.max(np.abs(D)))
        checked += 1
    assert checked >= 10


def test_direction_and_speed_on_the_curve():
    """Counter-clockwise about the normal unless reverse; speed c0 along the curve."""
    c, n = np.array([0.45, 0.0, 0.45]), unit((0.3, -0.2, 1.0))
    for reverse, sense in ((False, 1.0), (True, -1.0)):
        f = circle_3d(c, 0.12, (0.3, -0.2, 1.0), reverse=reverse, c0=0.07)
        for p in f.curve_points(16):
            nu = f.velocity(p)
            assert sense * n @ np.cross(p - c, nu) > 0
            assert abs(np.linalg.norm(nu) - 0.07) < 1e-6


# --------------------------------------------------------------------------- the generic class alone
UC = np.array([0.4, 0.0, 0.5])
A = np.diag([1 / 0.04, 1 / 0.01, 1 / 0.09])


def test_generic_matches_oracle_with_curved_second_surface(rng):
    """Ellipsoid ∩ parabolic sheet: both Hessians non-zero, so every term of the generic Dν is used."""
    parts = dict(
        f1=lambda y: (y - UC) @ A @ (y - UC) - 1.0,
        f2=lambda y: (y - UC)[2] - 0.3 * (y - UC)[0] ** 2 - 0.2 * (y - UC)[1] * (y - UC)[0],
        grad1=lambda y: 2.0 * A @ (y - UC),
        grad2=lambda y: np.array([-0.6 * (y - UC)[0] - 0.2 * (y - UC)[1], -0.2 * (y - UC)[0], 1.0]),
        hess1=lambda y: 2.0 * A,
        hess2=lambda y: np.array([[-0.6, -0.2, 0.0], [-0.2, 0.0, 0.0], [0.0, 0.0, 0.0]]),
    )
    for reverse in (False, True):
        field = ImplicitCurve3D(**parts, mu=5.0, eps=0.5, reverse=reverse)
        for _ in range(60):
            y = UC + rng.choice([0.02, 0.2, 1.0]) * rng.normal(size=3)
            fs = (parts["f1"](y), parts["f2"](y))
            gs = (parts["grad1"](y), parts["grad2"](y))
            Hs = (parts["hess1"](y), parts["hess2"](y))
            nu_r, D_r = oracle(fs, gs, Hs, field.k0, field.c0, field.mu, field.eps, -1.0 if reverse else 1.0)
            nu, D = field.velocity_and_jacobian(y)
            assert_close(nu, nu_r, f"ν at {y}")
            assert_close(D, D_r, f"Dν at {y}")


def test_helpers():
    for sign in (ic3._sign, ic3._sign.py_func):  # compiled, and as the Python that runs without numba
        assert (sign(0.0), sign(-0.0), sign(1e-300), sign(-2.0)) == (0.0, 0.0, 1.0, -1.0)


def test_the_quadric_geometry_is_its_surfaces():
    """quadric_and_plane's G against f1 = dᵀWd − s, ∇f1 = 2Wd, ∇²f1 = 2W, f2 = n̂·d (d = y − c)."""
    rng = np.random.default_rng(4)
    c, n, s = rng.normal(size=3), rng.normal(size=3), 0.09
    n /= np.linalg.norm(n)
    A = rng.normal(size=(3, 3))
    for W in (np.eye(3), A @ A.T):
        for body in (ic3.quadric_and_plane, ic3.quadric_and_plane.py_func):
            y, G = rng.normal(size=3), np.full(ic3.GEOMETRY, np.nan)
            body(y, c, W, s, n, G)
            d = y - c
            want = np.concatenate([[d @ W @ d - s, n @ d], 2 * W @ d, n, (2 * W).ravel(), np.zeros(9)])
            np.testing.assert_allclose(G, want, rtol=1e-14, atol=1e-15)


def test_the_ellipse_keeps_its_field():
    """ellipse_3d's compiled geometry gives the field its callables give (the generic path), to 1e-12."""
    e = ellipse_3d(center=(0.4, 0.0, 0.5), semi_axes=(0.12, 0.08), normal=(0.3, -0.2, 1.0), angle=0.4)
    generic = ImplicitCurve3D(e.f1, e.f2, *e._g, *e._h, reverse=e.reverse)
    rng = np.random.default_rng(5)
    for _ in range(20):
        y = np.array([0.4, 0.0, 0.5]) + 0.1 * rng.normal(size=3)
        for got, want in zip(e.velocity_and_jacobian(y), generic.velocity_and_jacobian(y), strict=True):
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-13)


def test_a_subclass_with_its_own_surfaces_gets_them():
    """A Circle3D subclass overriding surfaces() gets its own geometry, not the compiled circle's."""
    base = circle_3d(center=(0.0, 0.0, 0.0), radius=0.5)

    class Shifted(type(base)):
        def surfaces(self, y):
            return super().surfaces(y - np.array([0.1, 0.0, 0.0]))

    shifted = Shifted(center=(0.0, 0.0, 0.0), radius=0.5)
    y = np.array([0.3, 0.2, 0.05])
    np.testing.assert_array_equal(
        shifted.velocity_and_jacobian(y)[0], base.velocity_and_jacobian(y - [0.1, 0, 0])[0]
    )
    assert not np.allclose(shifted.velocity_and_jacobian(y)[0], base.velocity_and_jacobian(y)[0])


# --------------------------------------------------------------------------- public behaviour of circle_3d
def test_circle_3d_public_behaviour():
    f = circle_3d((0.4, 0.0, 0.5), 0.15, (0.0, 0.0, 2.0), c0=0.05)
    assert isinstance(f, Circle3D) and isinstance(f, ImplicitCurve3D)
    assert Circle3D.velocity_and_jacobian is ImplicitCurve3D.velocity_and_jacobian  # one body: the generic
    assert repr(f) == (
        "ImplicitCurve3D(circle_3d(center=[0.4, 0.0, 0.5], radius=0.15, normal=[0.0, 0.0, 1.0]), "
        "k0=0.1, c0=0.05, mu=20, eps=0.005, reverse=True)"
    )
    assert f.name == "circle_3d(center=[0.4, 0.0, 0.5], radius=0.15, normal=[0.0, 0.0, 1.0])"
    np.testing.assert_allclose(f.start, [0.4, 0.15, 0.5], atol=1e-15)  # c + r (n̂ × x̂)
    P = f.curve_points(32)
    np.testing.assert_allclose(np.linalg.norm(P - f.center, axis=1), 0.15, rtol=1e-9)
    np.testing.assert_allclose(P[:, 2], 0.5, atol=1e-9)
    assert f.distance([0.4, 0.15, 0.5]) == 0.0
    assert f.distance([0.6, 0.0, 0.5]) == pytest.approx(0.05, rel=1e-12)  # in the plane: |ρ − r|
    assert f.distance([0.4, 0.0, 0.9]) == pytest.approx(np.hypot(0.4, 0.15), rel=1e-12)  # on the axis
    g = circle_3d((0.4, 0.0, 0.5), 0.15, (0.0, 0.0, 2.0), start=(0.55, 0.0, 0.5), name="ring")
    assert g.name == "ring" and "ring" in repr(g)
    np.testing.assert_array_equal(g.start, [0.55, 0.0, 0.5])


@pytest.mark.parametrize(
    "kw, exc, match",
    [
        (dict(center=(0, 0, 0), radius=0.0), InputError, "radius must be finite and > 0"),
        (
            dict(center=(0, 0, 0), radius=0.1, normal=(0, 0, 0)),
            InputError,
            "normal must be a non-zero vector",
        ),
        (dict(center=(0, 0), radius=0.1), ShapeError, r"center has shape \(2,\), expected \(3,\)"),
        (dict(center=(0, 0, 0), radius=0.1, k0=0.0), InputError, "k0 must be finite and > 0"),
        (dict(center=(0, 0, 0), radius=0.1, eps=-1.0), InputError, "eps must be finite and > 0"),
        (dict(center=(0, 0, 0), radius=0.1, start=(0, 0)), ShapeError, r"start has shape \(2,\)"),
    ],
    ids=["radius", "normal", "center", "k0", "eps", "start"],
)
def test_errors_unchanged(kw, exc, match):
    for make in (circle_3d, Circle3D):
        with pytest.raises(exc, match=match):
            make(**kw)


def test_circle3d_distance_is_exact_against_a_dense_sampling_of_the_circle() -> None:
    """The closed-form distance equals the minimum over 200 000 points of the circle (tilted plane)."""
    f = circle_3d((0.45, 0.0, 0.45), 0.12, (0.3, -0.2, 1.0))
    n = f.normal
    u = np.cross(n, [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    w = np.cross(n, u)
    th = np.linspace(0.0, 2 * np.pi, 200_000, endpoint=False)
    P = f.center + 0.12 * (np.cos(th)[:, None] * u + np.sin(th)[:, None] * w)
    Y = f.center + np.random.default_rng(3).uniform(-0.3, 0.3, (40, 3))
    brute = np.array([np.min(np.linalg.norm(P - y, axis=1)) for y in Y])
    got = f.distances(Y)
    np.testing.assert_allclose(got, brute, rtol=0, atol=1e-8)  # the sampling's own error ~ (r Δθ)² / 8r
    np.testing.assert_allclose(got, [f.distance(y) for y in Y], rtol=1e-15)
    with pytest.raises(InputError, match=r"Y must be \(n, 3\)"):
        f.distances(np.zeros((4, 2)))


def test_distances_are_the_gauss_newton_step():
    """distances = ‖Gᵀ(GGᵀ)⁺f‖, the first-order distance (closed-form ellipse; the generic class)."""
    e = ellipse_3d(center=(0.4, 0.0, 0.5), semi_axes=(0.12, 0.08), normal=(0.3, -0.2, 1.0), angle=0.3)
    generic = ImplicitCurve3D(e.f1, e.f2, *e._g, *e._h)
    rng = np.random.default_rng(6)
    Y = np.array([0.4, 0.0, 0.5]) + 0.2 * rng.normal(size=(50, 3))
    Y[0] = [0.4, 0.0, 0.5]  # the axis: ∇f1 = 0, GGᵀ singular (least squares)

    def step(y):
        f, G = generic._constraint(y)
        return float(np.linalg.norm(G.T @ np.linalg.lstsq(G @ G.T, f, rcond=None)[0]))

    want = np.array([step(y) for y in Y])
    for field in (e, generic):
        np.testing.assert_allclose(field.distances(Y), want, rtol=1e-12)
        assert field.distance(Y[3]) == field.distances(Y[3:4])[0]
