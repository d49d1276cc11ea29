"""Each law's one compiled body against its readable NumPy oracle (``tests/oracles.py``), at random states.

The bodies are what the public methods and the compiled loop both call; here
each is held to 1e-12 relative against the equations as written with NumPy,
for 2 to 7 joints and every option, compiled and, through ``py_func``, as
the plain Python that runs where numba is missing.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from vfc_pin._compiled import COMPILED, regular_inverse_into, spd_into
from vfc_pin.control import inverse_dynamics as ex
from vfc_pin.control import robust as rb
from vfc_pin.control._friction import FRICTION_CODES
from vfc_pin.control.saturation import clip_into
from vfc_pin.fields.base import damped_level_into
from vfc_pin.fields.contour import contour_field
from vfc_pin.fields.implicit_curve_3d import curve_field_3d
from vfc_pin.fields.joint_point_attractor import joint_attraction
from vfc_pin.fields.task_point_attractor import point_attraction
from vfc_pin.fields.task_to_joint import map_task_velocity
from vfc_pin.simulate.sensors import encoder_reading

from . import oracles

RTOL = 1e-12
SIZES = [2, 3, 6, 7]


def close(got, want, rtol=RTOL):
    """|got − want| <= rtol (1 + max |want|), entrywise."""
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape
    assert np.max(np.abs(got - want), initial=0.0) <= rtol * (1.0 + np.max(np.abs(want), initial=0.0))


def spd(rng, n, scale=1.0):
    A = rng.standard_normal((n, n))
    return scale * (A @ A.T / n + 0.5 * np.eye(n))


def both(fn):
    """The compiled body and the same body as Python (what runs without numba)."""
    return [fn, fn.py_func]


def test_the_laws_are_compiled_here():
    assert COMPILED  # numba is a dependency: these tests are about the compiled bodies


# ------------------------------------------------------------------------------- (11)-(15)
@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("pi_form", [False, True], ids=["robust", "pi"])
@pytest.mark.parametrize("limits", [False, True], ids=["free", "saturated"])
@pytest.mark.parametrize("arw", ["none", "built_in", "G"])
def test_observer_law_is_its_oracle(n, pi_form, limits, arw):
    rng = np.random.default_rng(100 * n + 10 * pi_form + limits)
    for body in both(rb.observer_law):
        for _ in range(20):
            theta, beta, v, phi = (rng.standard_normal(n) for _ in range(4))
            state, z = rng.standard_normal(n), rng.standard_normal(n)
            Mbar, Kr = (
                spd(rng, n, 2.0),
                (spd(rng, n, 6.0) if rng.random() < 0.5 else np.diag(rng.uniform(1, 9, n))),
            )
            G = spd(rng, n) if arw == "G" else None
            lim = rng.uniform(0.5, 3.0, n) if limits else None
            xi, Ts = rng.uniform(0.01, 0.1), 0.0025
            C = np.zeros((rb.C_ROWS, n))
            C[rb.THETA], C[rb.BETA], C[rb.PHI], C[rb.STATE], C[rb.Z] = theta, beta, phi, state, z
            C[rb.LIM] = np.inf if lim is None else lim
            K = np.zeros((7, n, n))
            K[rb.K_MBAR], K[rb.K_KR], K[rb.K_MINV] = Mbar, Kr, np.linalg.inv(Mbar)
            K[rb.K_KP], K[rb.K_KI], K[rb.K_KRINV] = np.eye(n) / xi + Kr, Kr / xi, np.linalg.inv(Kr)
            if G is not None:
                K[rb.K_G] = G
            code = body(v, C, K, pi_form, xi, Ts, G is not None, lim is not None, arw != "none")
            want = oracles.observer(
                theta, beta, v, phi, state, z, Mbar, Kr, xi, Ts, lim, G, arw != "none", pi_form
            )
            assert code == 0
            for row, w in zip((rb.TAUC, rb.TAU, rb.ER, rb.ETA, rb.STATE, rb.Z), want, strict=True):
                close(C[row], w)


def test_observer_law_reports_a_non_finite_torque():
    n = 3
    C, K = np.zeros((rb.C_ROWS, n)), np.zeros((7, n, n))
    K[rb.K_MBAR] = K[rb.K_KR] = K[rb.K_MINV] = np.eye(n)
    C[rb.LIM] = np.inf
    C[rb.BETA, 1] = np.nan
    assert rb.observer_law(np.zeros(n), C, K, False, 0.02, 0.0025, False, True, True) == 2
    assert np.isnan(C[rb.TAU, 1])  # the clip keeps NaN a NaN


# ----------------------------------------------------------------------------------- (4)
@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("model", [None, "coulomb", "smooth"])
@pytest.mark.parametrize("limits", [False, True], ids=["free", "saturated"])
def test_exact_law_is_its_oracle(n, model, limits):
    rng = np.random.default_rng(7 * n + limits)
    M, h = spd(rng, n), rng.standard_normal(n)
    rnea = lambda a: M @ a + h  # noqa: E731 - stands for Pinocchio's RNEA at some (q, v)
    for acc, torque in zip(both(ex.exact_acceleration), both(ex.exact_torque), strict=True):
        for _ in range(20):
            theta, beta, v = (rng.standard_normal(n) for _ in range(3))
            v[rng.random(n) < 0.3] = 0.0  # at rest: the compensation takes sign(a)
            Kr, Fv, Fc = spd(rng, n, 6.0), rng.uniform(0, 3, n), rng.uniform(0, 8, n)
            lim, width = (rng.uniform(0.5, 3.0, n) if limits else None), 0.02
            C = np.zeros((ex.C_ROWS, n))
            C[ex.THETA], C[ex.BETA], C[ex.FV], C[ex.FC] = theta, beta, Fv, Fc
            C[ex.LIM] = np.inf if lim is None else lim
            acc(v, C, Kr)
            code = torque(rnea(C[ex.ACC]), v, C, FRICTION_CODES[model], 1.0 / width, lim is not None)
            want = oracles.exact(theta, beta, v, rnea, Kr, Fv, Fc, model, width, lim)
            assert code == 0
            for row, w in zip((ex.TAUC, ex.TAU, ex.ER, ex.ACC), want, strict=True):
                close(C[row], w)


# --------------------------------------------------------------------- the task-to-joint mapping
@pytest.mark.parametrize(
    ("m", "n", "nullspace"),  # a null-space field needs a redundant arm (m < n)
    [
        (2, 2, False),
        (3, 3, False),
        (6, 6, False),
        (2, 3, False),
        (3, 7, False),
        (2, 3, True),
        (3, 7, True),
        (6, 7, True),
    ],
)
def test_mapping_is_its_oracle(m, n, nullspace):
    rng = np.random.default_rng(m * 10 + n)
    lam = 0.0 if m == n else 1e-3
    for body in both(map_task_velocity):
        for _ in range(30):
            J, Jd, Dnu = rng.standard_normal((m, n)), rng.standard_normal((m, n)), rng.standard_normal((m, m))
            nu, v = rng.standard_normal(m), rng.standard_normal(n)
            tn, bn = (rng.standard_normal(n), rng.standard_normal(n)) if nullspace else (np.zeros(n),) * 2
            theta, beta = np.empty(n), np.empty(n)
            code = body(J, Jd, nu, Dnu, v, tn, bn, lam, nullspace, 1e-6, 1e-3, theta, beta)
            th, be, singular = oracles.task_to_joint(J, Jd, nu, Dnu, v, tn, bn, lam, 1e-6, 1e-3)
            assert code == int(singular)
            close(theta, th, 1e-10)  # J⁻¹ of a random J: its condition number multiplies the rounding
            close(beta, be, 1e-10)


@pytest.mark.parametrize("m", [2, 3, 6])
def test_a_singular_square_mapping_takes_the_damped_level(m):
    rng = np.random.default_rng(m)
    J = rng.standard_normal((m, m))
    J[-1] = J[0]  # rank m - 1
    Jd, Dnu, nu, v = (
        rng.standard_normal((m, m)),
        rng.standard_normal((m, m)),
        rng.standard_normal(m),
        rng.standard_normal(m),
    )
    z = np.zeros(m)
    theta, beta = np.empty(m), np.empty(m)
    assert map_task_velocity(J, Jd, nu, Dnu, v, z, z, 0.0, False, 1e-6, 1e-3, theta, beta) == 1
    th, be = oracles.damped_level(J, Jd, nu, Dnu @ (J @ v), z, z, 1e-3)
    close(theta, th, 1e-9)
    close(beta, be, 1e-9)
    nu[0] = np.nan
    assert map_task_velocity(J, Jd, nu, Dnu, v, z, z, 0.0, False, 1e-6, 1e-3, theta, beta) == 2


@pytest.mark.parametrize(("m", "n"), [(2, 2), (3, 7), (6, 7), (5, 6)])
def test_damped_level_is_its_oracle(m, n):
    rng = np.random.default_rng(m + n)
    for body in both(damped_level_into):
        for lam in (1e-3, 0.1):
            A, Ad = rng.standard_normal((m, n)), rng.standard_normal((m, n))
            r, rd, t0, td0 = (
                rng.standard_normal(m),
                rng.standard_normal(m),
                rng.standard_normal(n),
                rng.standard_normal(n),
            )
            th, thd = np.empty(n), np.empty(n)
            body(A, Ad, r, rd, t0, td0, lam, th, thd)
            want = oracles.damped_level(A, Ad, r, rd, t0, td0, lam)
            close(th, want[0], 1e-11)
            close(thd, want[1], 1e-11)


@pytest.mark.parametrize("m", [2, 3, 6])
def test_regular_inverse_is_numpys_inverse(m):
    rng = np.random.default_rng(m)
    A, out = rng.standard_normal((m, m)), np.empty((m, m))
    assert regular_inverse_into(A, 1e-6, out)
    close(out, np.linalg.inv(A), 1e-11)
    assert not regular_inverse_into(np.ones((m, m)), 1e-6, out)  # singular
    assert not regular_inverse_into(np.full((m, m), np.nan), 1e-6, out)


@pytest.mark.parametrize("body", both(spd_into), ids=["compiled", "python"])
@pytest.mark.parametrize("m", [2, 3, 7])
def test_the_spd_test_is_cholesky_and_its_inverse_numpys(body, m):
    """spd_into accepts exactly the finite symmetric positive-definite matrices, and inverts them."""
    rng = np.random.default_rng(m)
    A, out = spd(rng, m), np.full((m, m), np.nan)
    assert body(A, False, out) and np.isnan(out).all()  # no inverse asked: nothing written
    assert body(A, True, out)
    close(out, np.linalg.inv(A), 1e-10)
    w, V = np.linalg.eigh(A)
    indefinite = (V * np.where(np.arange(m) == 0, -w[0], w)) @ V.T
    bad = [indefinite, np.where(np.eye(m) > 0, A, A + 1e-3 * np.triu(np.ones((m, m)), 1)), A * np.nan]
    for B in bad:
        assert not body(B, True, out)
    if m == 2:  # 2 x 2: symmetric to 1e-10 of the diagonal, as _checks.spd
        B = A.copy()
        B[0, 1] += 1e-12
        assert body(B, False, out)


def test_the_clip_is_numpys_and_keeps_nan():
    rng = np.random.default_rng(0)
    tau, lim, out = 5 * rng.standard_normal(50), rng.uniform(0.5, 3, 50), np.empty(50)
    assert clip_into(tau, lim, True, out)
    np.testing.assert_array_equal(out, np.clip(tau, -lim, lim))
    tau[3] = np.nan
    assert not clip_into(tau, lim, True, out) and np.isnan(out[3])


@pytest.mark.parametrize("body", both(joint_attraction), ids=["compiled", "python"])
@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("diagonal", [False, True], ids=["full", "diagonal"])
def test_the_joint_attractor_is_its_oracle(body, n, diagonal):
    """ϑ = K_ϑ(q_d − q), β = −K_ϑ v (Remark 3), and the NaN codes that name q or v."""
    rng = np.random.default_rng(n)
    K = np.diag(rng.uniform(0.5, 3, n)) if diagonal else spd(rng, n)
    qd, q, v = rng.normal(size=(3, n))
    th, be = np.empty(n), np.empty(n)
    assert body(K, diagonal, qd, q, v, -1.0, th, be) == 0
    close(th, K @ (qd - q))
    close(be, -(K @ v))
    if diagonal:  # elementwise: the same bits as NumPy's k * (q_d − q)
        np.testing.assert_array_equal(th, np.diag(K) * (qd - q))
    q[1] = np.nan
    assert body(K, diagonal, qd, q, v, -1.0, th, be) == 1
    q[1], v[-1] = 0.0, np.inf
    assert body(K, diagonal, qd, q, v, -1.0, th, be) == 2


@pytest.mark.parametrize("body", both(point_attraction), ids=["compiled", "python"])
@pytest.mark.parametrize("m", [2, 3])
@pytest.mark.parametrize("s", [0.0, 0.1, 1e3], ids=["free", "limited", "far_from_the_limit"])
def test_the_task_attractor_is_its_oracle(body, m, s):
    rng = np.random.default_rng(m)
    for K in (np.diag(rng.uniform(0.5, 3, m)), spd(rng, m)):
        for scale in (1e-12, 0.05, 1.0):
            y_d, y = rng.normal(size=m), rng.normal(size=m)
            y = y_d + scale * (y - y_d)
            nu, D = np.empty(m), np.empty((m, m))
            body(K, y_d, y, s, nu, D)
            nu_o, D_o = oracles.point_attractor(K, y_d, y, s)
            close(nu, nu_o)
            close(D, D_o)


@pytest.mark.parametrize("body", both(contour_field), ids=["compiled", "python"])
@pytest.mark.parametrize("m", [2, 3])
def test_the_contour_field_is_its_oracle(body, m):
    rng = np.random.default_rng(m)
    for _ in range(30):
        f = rng.normal(size=14)
        f[10:14] = rng.uniform(0.01, 0.2), rng.normal(), rng.uniform(0, 2), rng.uniform(0, 0.01)
        y = rng.normal(size=3)
        if m == 2:
            f[[3, 6, 9]] = 0.0
            y[2] = 0.0
        nu, D = np.empty(m), np.empty((m, m))
        body(f, *y, 0.1, 1e-6, 25.0, nu, D)
        nu_o, D_o = oracles.contour(f, y, 0.1, 1e-6, 25.0)
        close(nu, nu_o[:m])
        close(D, D_o[:m, :m])


@pytest.mark.parametrize("body", both(curve_field_3d), ids=["compiled", "python"])
def test_the_space_curve_field_is_its_oracle(body):
    """curve_field_3d against the matrix form of its docstring (tests/oracles.py), at random geometries."""
    rng = np.random.default_rng(11)
    for _ in range(50):
        G = rng.normal(size=26)
        G[8:17] = (lambda A: (A + A.T).ravel())(rng.normal(size=(3, 3)))
        G[17:26] = (lambda A: (A + A.T).ravel())(rng.normal(size=(3, 3)))
        k0, eps, mu, c0, sgn = 0.1, 0.005, 20.0 * rng.uniform(), 0.1, rng.choice([-1.0, 1.0])
        nu, D = np.empty(3), np.empty((3, 3))
        body(G, k0, eps, mu, c0, sgn, nu, D)
        nu_o, D_o = oracles.space_curve(G, k0, eps, mu, c0, sgn)
        close(nu, nu_o)
        close(D, D_o)


@pytest.mark.parametrize("body", both(encoder_reading), ids=["compiled", "python"])
@pytest.mark.parametrize("quantize", [False, True], ids=["exact", "encoders"])
@pytest.mark.parametrize("backward", [False, True], ids=["true_v", "backward"])
def test_the_sensors_are_their_oracle(body, quantize, backward):
    """The encoders, noise and backward difference: Δ·round(a/Δ) + n, (q_m − q_prev)/T_s, as NumPy says."""
    rng = np.random.default_rng(3)
    n, Ts = 7, 1e-3
    a, v, prev, noise = (
        rng.uniform(-3, 3, n),
        rng.standard_normal(n),
        rng.uniform(-3, 3, n),
        rng.normal(0, 1e-3, n),
    )
    step = 2 * np.pi / rng.integers(100, 100000, n)
    qm, vm = np.empty(n), np.empty(n)
    body(a, step, 1 / step, quantize, noise, prev, 1 / Ts, backward, v, qm, vm)
    want = (step * np.round(a * (1 / step)) if quantize else a) + noise
    np.testing.assert_array_equal(qm, want)
    np.testing.assert_array_equal(vm, (want - prev) * (1 / Ts) if backward else v)
    half = np.array([0.5, 1.5, -0.5, 2.5, -2.5, 3.5, 0.49999999999999994])  # half to even, as np.round
    body(half, np.ones(n), np.ones(n), True, np.zeros(n), prev, 1.0, False, v, qm, vm)
    np.testing.assert_array_equal(qm, np.round(half))


def test_without_numba_the_same_bodies_run_as_python():
    """Where numba cannot be imported the package imports, and the laws run uncompiled: the same maths."""
    code = """
import sys
sys.modules['numba'] = None
import numpy as np, vfc_pin as vfc
from vfc_pin._compiled import COMPILED, WHY_NOT
from vfc_pin.paper.setup import paper_run
assert not COMPILED and 'numba' in WHY_NOT
r = paper_run(duration=0.05)
print(r.info['engine'], repr(r.q[-1].tolist()))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    engine, q = out.stdout.split(maxsplit=1)
    assert engine == "reference"  # fastn says why it cannot run (numba missing); auto takes the reference
    from vfc_pin.paper.setup import paper_run

    np.testing.assert_allclose(eval(q), paper_run(duration=0.05).q[-1], rtol=1e-12)
