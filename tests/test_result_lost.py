"""`lost`, `settle_time` and `time_to_reach` on runs that sit at a constant distance from their curve."""

import numpy as np
import pytest

from tests.test_result import synthetic


def constant_off(offset, n=201, Ts=0.01):
    """A 2 s run whose distance to its curve is ``offset`` [m] at every sample (after a 3 cm approach)."""
    d = np.full(n, float(offset))
    d[:20] = np.linspace(offset + 0.03, offset, 20)  # the approach, 0.2 s
    return synthetic(n=n, Ts=Ts, distance=d)


def test_a_run_a_metre_off_is_lost():
    s = constant_off(1.0).summary(transient=0.5)
    assert s["lost"] is True
    assert np.isnan(s["time_to_reach"]) and np.isnan(s["settle_time"]) and s["on_curve_fraction"] == 0.0


def test_a_run_a_centimetre_off_is_not_lost_nor_settled():
    res = constant_off(0.01)
    s = res.summary(transient=0.5)
    assert s["lost"] is False  # it follows its curve within a centimetre
    assert np.isnan(s["settle_time"]) and np.isnan(s["time_to_reach"])  # but never within 2 mm
    assert s["on_curve_fraction"] == 0.0 and s["max_distance"] == pytest.approx(0.01)
    # at a 2 cm reach tolerance it reached (at the first sample: 4 cm > 2 cm, ... ) and settled
    assert res.settle_time(0.02) == pytest.approx(res.time_to_reach(0.02))
    # judged at 5 mm, a centimetre is lost: never within it
    assert res.lost(lost_distance=0.005) is True


def test_came_within_and_left_beyond_is_lost():
    res = constant_off(0.01)
    res.distance[150:] = 0.08  # drifts 8 cm off at 1.5 s
    assert res.lost() is True and res.lost(lost_distance=0.09) is False
