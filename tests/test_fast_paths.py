"""The simulator's two-joint float paths compute what the array code computes."""

from __future__ import annotations

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin.simulate import _Plant, _Sensor


@pytest.mark.parametrize("friction", [True, False])
@pytest.mark.parametrize("substeps", [None, 3])
def test_advancer_2_equals_array_code(friction: bool, substeps: int | None) -> None:
    arm = vfc.paper_arm()
    plant = _Plant(arm, friction, 0.02)
    plant.plan(0.0025, substeps)
    fast, generic = plant.advancer(), plant.advancer(generic=True)
    assert fast is not generic
    rng = np.random.default_rng(4)
    steps = set()
    for _ in range(300):
        q = rng.uniform(-np.pi, np.pi, 2)
        v = rng.choice([0.03, 0.3, 3.0]) * rng.standard_normal(2)
        tau = 5.0 * rng.standard_normal(2)
        q1, v1, n1 = fast(q, v, tau)
        q2, v2, n2 = generic(q, v, tau)
        assert n1 == n2
        steps.add(n1)
        if friction:  # math.tanh for np.tanh: the last bit may differ
            np.testing.assert_allclose(q1, q2, rtol=1e-13, atol=1e-15)
            np.testing.assert_allclose(v1, v2, rtol=1e-12, atol=1e-14)
        else:  # the same operations in the same order: the same bits
            np.testing.assert_array_equal(q1, q2)
            np.testing.assert_array_equal(v1, v2)
    if friction and substeps is None:
        assert len(steps) > 2  # the adaptive step rule (on floats) was exercised


@pytest.mark.parametrize("counts", [None, (1024000, 655360)])
@pytest.mark.parametrize("noise", [None, 1e-5])
@pytest.mark.parametrize("velocity", ["true", "backward_difference"])
def test_sensor_floats_equal_array_code(counts, noise, velocity) -> None:
    """The float sensor gives the array sensor's bits, noise draws included (same seed)."""
    arm = vfc.paper_arm()
    a = _Sensor(arm, counts, noise, velocity, 7, 0.0025)
    b = _Sensor(arm, counts, noise, velocity, 7, 0.0025)
    rng = np.random.default_rng(5)
    Q = np.vstack([rng.uniform(-4, 4, (500, 2)), [[-1e-9, 1e-9], [-0.0, 0.0]]])
    V = rng.standard_normal(Q.shape)
    a.q_prev = Q[0].copy()
    measure2 = b.floats2(Q[0].copy(), len(Q))
    for q, v in zip(Q, V, strict=True):
        qm, vm = a.measure(q, v)
        a.q_prev = qm
        m0, m1, u0, u1 = measure2(*q.tolist(), *v.tolist())
        np.testing.assert_array_equal(qm, [m0, m1])
        np.testing.assert_array_equal(vm, [u0, u1])
        np.testing.assert_array_equal(np.signbit(qm), np.signbit([m0, m1]))
    if counts is not None and noise is None:  # on the encoder grid
        step = 2 * np.pi / np.array(counts)
        np.testing.assert_allclose(np.round(qm / step) * step, qm, rtol=0, atol=1e-15)
