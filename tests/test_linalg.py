"""vfc_pin._linalg: the hot path's small inverse is numpy.linalg.inv's result."""

import warnings

import numpy as np
import pytest

from vfc_pin._linalg import diagonal_or_none, spd_inverse
from vfc_pin.exceptions import NonFiniteError


@pytest.mark.parametrize("m", [1, 2, 3, 6])
def test_spd_inverse_is_numpys_inverse(m, rng):
    for _ in range(20):
        X = rng.standard_normal((m, m + 2))
        A = X @ X.T + 1e-6 * np.eye(m)  # JJᵀ + λ²I, as the damped mapping forms it
        inv = spd_inverse(A)
        assert inv.shape == (m, m) and inv.dtype == np.float64
        np.testing.assert_array_equal(inv, np.linalg.inv(A))
        np.testing.assert_allclose(inv @ A, np.eye(m), atol=1e-8 * np.linalg.cond(A))


@pytest.mark.parametrize("m", [1, 3, 7])
def test_cholesky_succeeds_exactly_for_positive_definite_matrices(m, rng):
    from vfc_pin._linalg import cholesky_succeeds

    X = rng.standard_normal((m, m))
    A = X @ X.T + 1e-3 * np.eye(m)
    assert cholesky_succeeds(A)
    assert not cholesky_succeeds(-A)
    if m > 1:
        B = A.copy()
        B[0, 0] = -1.0  # indefinite
        assert not cholesky_succeeds(B)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no floating-point warning on the way
        cholesky_succeeds(-A)


@pytest.mark.parametrize("m", [1, 2, 7])
def test_symmetric_from_upper_is_triu_plus_its_transpose(m, rng):
    from vfc_pin._linalg import symmetric_from_upper

    M = rng.standard_normal((m, m))
    out = symmetric_from_upper(M)
    np.testing.assert_array_equal(out, np.triu(M) + np.triu(M, 1).T)
    assert out is not M and not np.shares_memory(out, M)
    batch = rng.standard_normal((4, m, m))  # a stack of matrices, each mirrored
    np.testing.assert_array_equal(
        symmetric_from_upper(batch), np.triu(batch) + np.swapaxes(np.triu(batch, 1), -1, -2)
    )


def test_mass_matrix_is_crbas_upper_triangle_mirrored(panda):
    import pinocchio as pin

    q = panda.random_configuration(np.random.default_rng(0))
    pin.crba(panda.model, panda.data, q)
    U = np.triu(panda.data.M)
    np.testing.assert_array_equal(panda.mass_matrix(q), U + np.triu(U, 1).T)
    with pytest.raises(NonFiniteError):
        panda.mass_matrix(np.full(panda.nq, np.nan))


def test_diagonal_or_none_gives_the_bits_of_the_matrix_product() -> None:
    rng = np.random.default_rng(4)
    d = rng.uniform(0.1, 10.0, 7)
    A = np.diag(d)
    got = diagonal_or_none(A)
    assert got is not None and np.array_equal(got, d)
    for _ in range(200):
        x = rng.standard_normal(7) * 10.0 ** rng.uniform(-8, 8)
        assert np.array_equal(got * x, A @ x)
    B = A.copy()
    B[0, 3] = 1e-300  # any off-diagonal entry: not diagonal
    assert diagonal_or_none(B) is None and diagonal_or_none(None) is None
