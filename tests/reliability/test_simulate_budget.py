"""Issue #21, simulate: a run that cannot fit is refused before it starts; durations are rounded aloud."""

import time
import warnings

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin.exceptions import InputError, VfcWarning
from vfc_pin.fields import JointPointAttractor
from vfc_pin.simulate import budget

Q0 = np.deg2rad([45.0, 90.0])
TS = 0.0025


@pytest.fixture
def ctrl():
    return vfc.control.InverseDynamicsVFC(JointPointAttractor(Q0, 1.0), vfc.paper_arm(), sample_time=TS)


@pytest.mark.parametrize("engine", ["auto", "reference"])
def test_a_run_too_long_to_record_is_refused_at_once(arm, ctrl, engine):
    t0 = time.perf_counter()
    with pytest.raises(
        InputError, match=r"duration = 1e\+09 s .* more than vfc_pin.simulate.budget.MAX_RUN_BYTES"
    ):
        vfc.simulate(arm, ctrl, Q0, duration=1e9, engine=engine)  # before: unbounded growth or 5.7 PiB asked
    assert time.perf_counter() - t0 < 1.0
    fit = budget.MAX_RUN_BYTES // budget.record_bytes(arm.nq, arm.nv, arm.task_dim) - 1
    with pytest.raises(InputError, match=f"at most {fit} samples"):
        vfc.simulate(arm, ctrl, Q0, duration=(fit + 10) * TS, engine=engine)


def test_the_record_estimate_covers_the_measured_memory(arm):
    import tracemalloc

    from vfc_pin.paper.setup import robust_controller

    # fastn records a whole signal buffer per sample
    for engine in ("fastn", "reference"):
        # warm up: numba's import and compilation (fastn) and the controller's construction are not the record
        vfc.simulate(arm, robust_controller(arm), Q0, duration=0.01, engine=engine)
        tracemalloc.start()
        r = vfc.simulate(arm, robust_controller(arm), Q0, duration=0.5, engine=engine)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert peak <= len(r) * budget.record_bytes(arm.nq, arm.nv, arm.task_dim), (engine, peak / len(r))


def test_substeps_are_bounded(arm, ctrl):
    t0 = time.perf_counter()
    with pytest.raises(
        InputError, match="substeps = 100000000 RK4 steps per sample .* more than MAX_SUBSTEPS"
    ):
        vfc.simulate(arm, ctrl, Q0, duration=0.01, substeps=10**8)  # before: never returned
    with pytest.raises(InputError, match="RK4 steps, more than vfc_pin.simulate.budget.MAX_RK4_STEPS"):
        vfc.simulate(arm, ctrl, Q0, duration=300.0, substeps=10_000)
    assert time.perf_counter() - t0 < 1.0


def test_a_duration_below_one_sample_is_refused(arm, ctrl):
    with pytest.raises(
        InputError, match=r"duration = 0.001 s is shorter than one sample \(sample_time = 0.0025 s\)"
    ):
        vfc.simulate(arm, ctrl, Q0, duration=0.001)  # before: one sample, silently


def test_a_duration_that_is_not_a_multiple_of_the_sample_time_warns(arm, ctrl):
    with pytest.warns(
        VfcWarning, match=r"duration = 0.0101 s is not a multiple .* simulating 0.01 s \(4 samples"
    ):
        r = vfc.simulate(arm, ctrl, Q0, duration=0.0101)
    assert len(r) == 5 and r.t[-1] == pytest.approx(0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a multiple (to rounding) is silent
        assert len(vfc.simulate(arm, ctrl, Q0, duration=0.1)) == 41
