"""The simulator's two-joint float paths give the bits of the array code."""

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
    for _ in range(300):
        q = rng.uniform(-np.pi, np.pi, 2)
        v = rng.choice([0.03, 0.3, 3.0]) * rng.standard_normal(2)
        tau = 5.0 * rng.standard_normal(2)
        q1, v1, n1 = fast(q, v, tau)
        q2, v2, n2 = generic(q, v, tau)
        assert n1 == n2
        np.testing.assert_array_equal(q1, q2)
        np.testing.assert_array_equal(v1, v2)


def test_sensor_measure_equals_array_code() -> None:
    arm = vfc.paper_arm()
    s = _Sensor(arm, (1024000, 655360), None, "backward_difference", 0, 0.0025)
    assert s.fast2
    rng = np.random.default_rng(5)
    Q = np.vstack([rng.uniform(-4, 4, (500, 2)), [[-1e-9, 1e-9], [-0.0, 0.0]]])
    s.q_prev = Q[0]
    for q in Q:
        v = rng.standard_normal(2)
        qm, vm = s.measure(q, v)
        qm2 = s.measure_q(q)
        vm2 = s.measure_v(qm2, v)
        np.testing.assert_array_equal(qm, qm2)
        np.testing.assert_array_equal(vm, vm2)
        np.testing.assert_array_equal(np.signbit(qm), np.signbit(qm2))
        s.q_prev = qm
