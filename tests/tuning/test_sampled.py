"""The sampled PI loop as a discrete-time linear map (vfc_pin.tuning.sampled): its eigenvalues against ξ on
the paper's circle, the ξ where they leave the unit disc, and that boundary beside min_xi."""

import math

import numpy as np
import pytest

from vfc_pin import paper, tuning
from vfc_pin.exceptions import InputError
from vfc_pin.paper import claims, compare

TS = paper.SAMPLE_TIME


def oracle_loop(mu, xi, Ts, Kr, Ta):
    """The scalar loop with q in the state (q, q_prev, q̇, u_a, w), readable NumPy; keeps q's eigenvalue 1."""
    d = math.exp(-Ts / Ta) if Ta > 0 else 0.0
    m = Ta / Ts * (1.0 - d) if Ta > 0 else 0.0
    I5 = np.eye(5)
    e = np.array([-1.0 / Ts, 1.0 / Ts, 0.0, 0.0, 0.0])  # −v̂ = −(q − q_prev)/T_s
    uc = (I5[4] + e) / xi + Kr * e
    ubar = uc + m * (I5[3] - uc)
    return np.stack(
        [
            I5[0] + Ts * I5[2] + 0.5 * Ts * Ts * mu * ubar,
            I5[0],
            I5[2] + Ts * mu * ubar,
            uc + d * (I5[3] - uc),
            I5[4] + Ts * Kr * e,
        ]
    )


@pytest.mark.parametrize(("xi", "Ta"), [(0.025, 0.0), (0.003, 0.0), (0.01, 0.005)])
def test_the_loop_is_the_oracle_without_q_itself(xi, Ta):
    mu = 2.2
    mine = np.sort_complex(np.linalg.eigvals(tuning.sampled_loop(mu, xi, TS, 6.6, Ta)))
    full = np.linalg.eigvals(oracle_loop(mu, xi, TS, 6.6, Ta))
    full = np.sort_complex(full[np.argsort(np.abs(full - 1.0))][1:])  # without q's eigenvalue 1
    np.testing.assert_allclose(mine, full, atol=1e-9)


def test_a_two_joint_loop_is_its_eigen_directions():
    """With a scalar K_r the blocks commute with A = M⁻¹M̄: the 2-DOF spectrum is the scalar loops' union."""
    rng = np.random.default_rng(3)
    B = rng.standard_normal((2, 2))
    Mbar = np.diag([3.0, 0.2])
    M = B @ B.T + np.eye(2)
    A = np.linalg.solve(M, Mbar)
    both = np.sort_complex(np.linalg.eigvals(tuning.sampled_loop(A, 0.01, TS, 6.6)))
    each = np.concatenate(
        [np.linalg.eigvals(tuning.sampled_loop(mu, 0.01, TS, 6.6)) for mu in np.linalg.eigvals(A).real]
    )
    np.testing.assert_allclose(both, np.sort_complex(each), atol=1e-8)


def test_on_the_circle_the_eigenvalues_leave_the_unit_disc_near_min_xi(arm):
    """Along the circle the boundary is 2.81 ms, 2 % above explicit Euler's T_s μ_max/2 = 2.75 ms there
    (μ_max = 2.20), and 0.86 of min_xi = 3.26 ms, which takes the worst q of the whole joint range (μ = 2.61).
    Stated factor: the boundary is within [0.75, 1.25] x min_xi; at min_xi's own worst q, within 5 %."""
    _, Q = compare.circle_configurations(arm, 90)
    xis = np.array([2.0e-3, 2.7e-3, 2.9e-3, 5e-3, 0.025, 0.08])
    an = tuning.sampled_pi_analysis(arm, paper.MBAR, TS, Q, xis=xis, Kr=paper.KR)
    assert an.eigenvalues.shape == (6, 90, 8)
    assert an.mu_max == pytest.approx(claims.circle_mu_range(arm, points=90)[1], rel=1e-9)
    # outside the disc below the boundary, inside above it
    assert np.all(an.radius[xis < an.boundary] > 1.0) and np.all(an.radius[xis > an.boundary] < 1.0)
    assert an.euler_bound <= an.boundary <= 1.05 * an.euler_bound
    bound = tuning.min_xi(arm, paper.MBAR, TS)
    assert 0.75 * bound <= an.boundary <= 1.25 * bound
    worst = tuning.sampled_pi_analysis(arm, paper.MBAR, TS, [bound.q_worst], xis=[0.025], Kr=paper.KR)
    assert worst.boundary == pytest.approx(float(bound), rel=0.05)
    # a lag pushes the boundary up (Sec. V-D): the lag study's prediction, now the same function
    lagged = tuning.xi_boundary([[[an.mu_max]]], TS, paper.KR, 0.01)
    assert (
        lagged == pytest.approx(claims.fast_mode_xi_min(an.mu_max, TS, 0.01)) and lagged > 1.5 * an.boundary
    )


def test_a_configuration_dependent_mbar_and_bad_input(arm):
    _, Q = compare.circle_configurations(arm, 8)
    an = tuning.sampled_pi_analysis(arm, arm.mass_matrix, TS, Q, xis=[0.01])
    assert an.mu_max == pytest.approx(1.0)  # M̄(q) = M(q): A = I everywhere
    assert an.boundary == pytest.approx(tuning.xi_boundary([np.eye(2)], TS), rel=1e-9)
    with pytest.raises(InputError, match="configurations"):
        tuning.sampled_pi_analysis(arm, paper.MBAR, TS, np.zeros((3, 3)))
    with pytest.raises(InputError, match="xi_range"):
        tuning.xi_boundary([2.0], TS, xi_range=(0.1, 0.01))
    with pytest.raises(InputError, match="As"):
        tuning.xi_boundary([], TS)
    with pytest.raises(InputError, match="xi"):
        tuning.sampled_loop(2.0, -1.0, TS)
    with pytest.raises(InputError, match="A must"):
        tuning.sampled_loop(np.ones((2, 3)), 0.01, TS)
