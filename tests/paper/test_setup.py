"""The paper's setup is defined once: `vfc-pin paper`, the studies and the notebooks run `paper_run`."""

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin import paper
from vfc_pin.exceptions import InputError
from vfc_pin.paper import studies


def test_the_field_is_28_with_the_papers_constants():
    c = paper.circle()
    assert c.center == pytest.approx((0.318, 0.318)) and c.radius == 0.2
    assert (c.k0, c.mu, c.eps, c.c0) == (0.1, 20.0, 0.005, 0.1)
    # the same field as the library's PaperCircle defaults, which are documented as the paper's
    y = np.array([0.5, 0.1])
    np.testing.assert_array_equal(c.velocity(y), vfc.fields.PaperCircle().velocity(y))


def test_controllers_carry_the_papers_gains(arm):
    ctrl = paper.robust_controller(arm, 0.05)
    np.testing.assert_array_equal(ctrl.Mbar, paper.MBAR)
    np.testing.assert_array_equal(ctrl.Kr, np.diag([6.6, 6.6]))
    assert ctrl.xi == 0.05 and ctrl.sample_time == paper.SAMPLE_TIME
    np.testing.assert_array_equal(ctrl.torque_limits, [200.0, 15.0])
    exact = paper.exact_controller(arm)
    assert isinstance(exact, vfc.control.InverseDynamicsVFC) and exact.sample_time == paper.SAMPLE_TIME


def test_plant_options_are_the_papers_and_take_overrides():
    opts = paper.plant_options()
    assert opts == {
        "friction": True,
        "torque_limits": True,
        "encoder_counts": (1_024_000, 655_360),
        "velocity": "backward_difference",
    }
    assert paper.plant_options(noise_std=1e-4, encoder_counts=None)["encoder_counts"] is None


def test_run_paper_runs_paper_run():
    exp = paper.run_paper(out=None, duration=0.5, xis=(0.03,), progress=False)
    assert [r.label for r in exp.runs] == ["xi=0.03", "exact"]
    for r, xi in zip(exp.runs, (0.03, None), strict=True):
        np.testing.assert_array_equal(r.result.q, paper.paper_run(xi, duration=0.5).q)
    assert "InverseDynamicsVFC" in exp.run("exact").result.info["controller"]
    assert "RobustVFC" in exp.run("xi=0.03").result.info["controller"]


def test_the_studies_run_the_same_paper_run():
    assert studies.paper_run is paper.paper_run
    assert studies.TRANSIENT == paper.TRANSIENT == 10.0


def test_paper_run_payload_is_on_the_plant():
    a = paper.paper_run(duration=0.2)
    b = paper.paper_run(duration=0.2, payload=3.0)
    assert "payload" in b.robot_name and "payload" not in a.robot_name
    assert not np.array_equal(a.q, b.q)


def test_paper_run_on_a_mismatched_plant_keeps_the_nominal_controller(arm):
    heavy = arm.with_scaled_masses(2.0)
    res = paper.paper_run(None, duration=0.2, plant=heavy)
    nominal = paper.paper_run(None, duration=0.2)
    assert res.robot_name == heavy.name and not np.array_equal(res.q, nominal.q)
    with pytest.raises(InputError, match="payload .* and plant .* both given"):
        paper.paper_run(payload=1.0, plant=heavy)


def test_paper_run_measurement_options():
    exact = paper.paper_run(duration=0.2, encoder_counts=None)
    quantised = paper.paper_run(duration=0.2)
    step = 2 * np.pi / np.array(paper.ENCODER_COUNTS)  # one count [rad]

    def off_grid(q):  # largest distance of a measured position to a whole number of counts [counts]
        return np.max(np.abs(q / step - np.round(q / step)))

    assert off_grid(quantised.q_measured) < 1e-6 and off_grid(exact.q_measured) > 0.1
    assert exact.info["encoder_counts"] is None
    noisy = paper.paper_run(duration=0.2, noise_std=1e-4, seed=1)
    assert noisy.info["noise_std"] == 1e-4 and noisy.info["seed"] == 1


def test_simulate_paper_takes_progress_as_an_override():
    arm = vfc.paper_arm()
    res = paper.simulate_paper(arm, paper.robust_controller(arm), duration=0.01, progress=False)
    assert len(res) == 5
