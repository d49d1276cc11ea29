"""The viewer draws an avoidance field's obstacles, margins and closest-point segments (live and replay)."""

import numpy as np
import pytest

import vfc_pin as vfc

pytest.importorskip("meshcat")

from vfc_pin import viz  # noqa: E402
from vfc_pin.fields import Box, Capsule, Sphere, avoid  # noqa: E402
from vfc_pin.viz._obstacles import OBSTACLES  # noqa: E402


def test_obstacles_margins_and_segments_are_drawn_and_animated():
    arm = vfc.paper_arm()
    shapes = [
        Sphere((0.608, 0.0, 0.318), 0.03),
        Box((0.3, 0.0, -0.5), (0.05, 0.05, 0.05)),
        Capsule((-0.3, 0.0, 0.2), (-0.3, 0.0, 0.4), 0.02),
    ]
    field = avoid(vfc.fields.PaperCircle(), arm, shapes)
    ctrl = vfc.control.RobustVFC(field, Mbar=np.diag([3.0, 0.2]), Kr=6.6, xi=0.01, sample_time=0.0025)
    res = vfc.simulate(arm, ctrl, np.radians([45.0, 90.0]), duration=0.5)
    rec = viz.record(res, arm, field)
    objs = set(rec.object_paths())
    for j in range(3):
        assert any(p.startswith(f"{OBSTACLES}/{j}/shape") for p in objs), j
        assert any(p.startswith(f"{OBSTACLES}/{j}/margin") for p in objs), j
        assert f"{OBSTACLES}/{j}/closest" in objs
    animated = set(rec.animated_paths())
    assert {f"{OBSTACLES}/{j}/closest" for j in range(3)} <= animated  # the segments follow the arm
    page = viz.export_html(res, arm, field=field)
    assert "<html" in page[:2000].lower()
