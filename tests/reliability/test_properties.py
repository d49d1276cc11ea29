"""Property-based: random types, shapes and values into the public constructors and methods.

For every target below, one argument at a time is replaced by something drawn
from :func:`junk_for` (text, None, bools, complex numbers, ragged lists, arrays
of the wrong shape or dtype, NaN, infinity, zero, negative and huge values,
and near-valid arrays with one bad entry). The only outcomes allowed are a
project error (:class:`vfc_pin.exceptions.VfcError`) or a result that passes
the target's check (finite numbers of the documented shape). Anything else, a
numpy, Pinocchio or Python exception or a NaN result, fails the test and
hypothesis prints the smallest argument that caused it.

Budget: ``max_examples`` per target, derandomized (the same examples on every
run, in CI too), no deadline, no example database.
"""

from __future__ import annotations

import atexit
import functools
import math
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import vfc_pin as vfc
from vfc_pin.control import PIVFC, InverseDynamicsVFC, RobustVFC
from vfc_pin.exceptions import VfcError
from vfc_pin.fields import (
    JointPointAttractor,
    PaperCircle,
    TaskPointAttractor,
    circle_3d,
    ellipse,
    ellipse_3d,
    task_to_joint,
)
from vfc_pin.paper.setup import paper_run
from vfc_pin.sweep import grid_points, point_seed

from ._runs import quick

EXAMPLES = 40

PROPERTY = settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

ARM = vfc.paper_arm()
Q = np.deg2rad([45.0, 90.0])
V = np.array([0.1, -0.2])
JF = task_to_joint(PaperCircle(), ARM)
RESULT = paper_run(duration=0.05)
URDF = vfc.robot.bundled_urdf_path().read_text()
_TMP = tempfile.mkdtemp(prefix="vfc-properties-")
atexit.register(shutil.rmtree, _TMP, True)
SAVED = RESULT.save(Path(_TMP) / "run.npz")


# --------------------------------------------------------------------------- what goes in
SPECIAL = [math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, 1e-300, 1e6, -1e6]
numbers = st.one_of(
    st.sampled_from(SPECIAL),
    st.floats(-1e6, 1e6, allow_nan=False),
    st.integers(-(10**6), 10**6),
)
scalars = st.one_of(
    numbers,
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.complex_numbers(max_magnitude=10),
    st.text(max_size=4),
    st.binary(max_size=3),
    st.just(object()),
    st.just({"a": 1}),
)
shapes = hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4)
arrays = st.one_of(
    hnp.arrays(np.float64, shapes, elements=numbers.map(float)),
    hnp.arrays(np.int64, shapes, elements=st.integers(-5, 5)),
    hnp.arrays(np.bool_, shapes),
    hnp.arrays(np.complex128, shapes, elements=st.complex_numbers(max_magnitude=10)),
    hnp.arrays("U3", shapes),
    hnp.arrays(object, shapes, elements=st.one_of(st.none(), numbers, st.text(max_size=2))),
)
lists = st.one_of(
    st.lists(scalars, max_size=4),
    st.lists(st.lists(numbers, max_size=3), max_size=3),  # often ragged
    st.tuples(numbers, numbers),
)
junk = st.one_of(scalars, arrays, lists)


def near(valid: Any) -> st.SearchStrategy[Any]:
    """Arrays shaped like ``valid`` with values anywhere (NaN, inf, 0, negative, huge)."""
    a = np.asarray(valid, dtype=float)
    same = hnp.arrays(np.float64, a.shape, elements=numbers.map(float))
    one_bad = st.tuples(st.integers(0, max(a.size - 1, 0)), st.sampled_from(SPECIAL)).map(
        lambda ib: _with(a, *ib)
    )
    other = hnp.arrays(
        np.float64, hnp.array_shapes(min_dims=0, max_dims=2, max_side=4), elements=numbers.map(float)
    )
    return st.one_of(same, one_bad, other)


def _with(a: np.ndarray, i: int, x: float) -> np.ndarray:
    b = a.copy().reshape(-1)
    if b.size:
        b[i] = x
    return b.reshape(a.shape)


def junk_for(valid: Any) -> st.SearchStrategy[Any]:
    if isinstance(valid, (bool, str)) or valid is None or callable(valid):
        return junk
    try:
        np.asarray(valid, dtype=float)
    except (TypeError, ValueError):
        return junk
    return st.one_of(junk, near(valid))


# --------------------------------------------------------------------------- what may come out
def finite(*shape: int) -> Callable[[Any], None]:
    def check(out: Any) -> None:
        a = np.asarray(out, dtype=float)
        assert a.shape == shape, f"shape {a.shape}, expected {shape}"
        assert np.all(np.isfinite(a)), f"non-finite result {a}"

    return check


def velocity_check(y: Any) -> Callable[[Any], None]:
    """ν and Dν finite at y (cut or padded to the field's dimension: y_d may set another one)."""

    def check(f: Any) -> None:
        yy = np.resize(np.asarray(y, dtype=float), f.dim)
        finite(f.dim)(f.velocity(yy))
        finite(f.dim, f.dim)(f.velocity_jacobian(yy))

    return check


def one_per_row(d: Any) -> None:
    a = np.asarray(d, dtype=float)
    assert a.ndim == 1 and np.all(np.isfinite(a)) and np.all(a >= 0), a


def points(dim: int) -> Callable[[Any], None]:
    def check(p: Any) -> None:
        a = np.asarray(p, dtype=float)
        assert a.ndim == 2 and a.shape[1] == dim and len(a) >= 1 and np.all(np.isfinite(a)), a

    return check


def steps(ctrl: Any) -> None:
    ctrl.reset(Q, V)
    finite(2)(ctrl.step(Q, V))
    finite(2)(ctrl.step(Q, V))


def table_ok(t: Any) -> None:
    assert len(t) >= 1 and {"error", "ok", "timed_out"} <= set(t.columns)


def nothing(out: Any) -> None:
    return None


@dataclass
class Target:
    """``call(**(defaults | {one argument: junk}))`` must raise a VfcError or pass ``check``."""

    name: str
    call: Callable[..., Any]
    defaults: dict[str, Any]
    check: Callable[[Any], None] = nothing
    examples: int = EXAMPLES
    fixed: dict[str, Any] = field(default_factory=dict)


def _robot_method(name: str) -> Callable[..., Any]:
    return lambda **kw: getattr(ARM, name)(**kw)


TARGETS = [
    # fields: constructors (then evaluated at a point) and methods
    Target(
        "PaperCircle",
        PaperCircle,
        {
            "center": (0.318, 0.318),
            "radius": 0.2,
            "k0": 0.1,
            "mu": 20.0,
            "eps": 0.005,
            "c0": 0.1,
            "clockwise": False,
        },
        velocity_check([0.6, 0.1]),
    ),
    Target(
        "ellipse",
        ellipse,
        {
            "center": (0.0, 0.0),
            "semi_axes": (0.2, 0.1),
            "angle": 0.3,
            "k0": 0.1,
            "c0": 0.1,
            "mu": 20.0,
            "eps": 0.005,
        },
        velocity_check([0.3, 0.05]),
    ),
    Target(
        "circle_3d",
        circle_3d,
        {"center": (0.0, 0.0, 0.5), "radius": 0.1, "normal": (0.0, 0.0, 1.0), "k0": 0.1},
        velocity_check([0.2, 0.0, 0.4]),
    ),
    Target(
        "ellipse_3d",
        ellipse_3d,
        {"center": (0.0, 0.0, 0.5), "semi_axes": (0.2, 0.1), "normal": (1.0, 0.0, 1.0), "angle": 0.2},
        velocity_check([0.2, 0.0, 0.4]),
    ),
    Target(
        "TaskPointAttractor",
        TaskPointAttractor,
        {"y_d": (0.3, 0.2), "gain": 2.0, "max_speed": 0.5},
        velocity_check([0.1, 0.1]),
    ),
    Target(
        "JointPointAttractor",
        JointPointAttractor,
        {"q_d": Q, "gain": 1.0, "robot": ARM},
        lambda f: finite(2)(f.velocity_rate(Q, V)),
    ),
    Target("TaskField.velocity", lambda y: PaperCircle().velocity(y), {"y": [0.6, 0.1]}, finite(2)),
    Target(
        "TaskField.velocity_jacobian",
        lambda y: PaperCircle().velocity_jacobian(y),
        {"y": [0.6, 0.1]},
        finite(2, 2),
    ),
    Target("TaskField.distance", lambda y: ellipse().distance(y), {"y": [0.6, 0.1]}, finite()),
    Target(
        "TaskField.distances",
        lambda Y: PaperCircle().distances(Y),
        {"Y": [[0.6, 0.1], [0.3, 0.2]]},
        one_per_row,
    ),
    Target(
        "ellipse.distances", lambda Y: ellipse().distances(Y), {"Y": [[0.6, 0.1], [0.3, 0.2]]}, one_per_row
    ),
    Target("PaperCircle.curve_points", lambda n: PaperCircle().curve_points(n), {"n": 8}, points(2)),
    Target(
        "ellipse.curve_points",
        lambda **kw: ellipse().curve_points(**kw),
        {"n": 8, "start": (0.25, 0.0), "ds": 0.01, "max_length": 10.0},
        points(2),
        examples=20,
    ),
    Target(
        "task_to_joint",
        lambda **kw: task_to_joint(PaperCircle(), ARM, **kw),
        {"damping": 0.0, "sigma_min": 1e-6, "singular_damping": 1e-3},
        lambda jf: finite(2)(jf.velocity_rate(Q, V)),
    ),
    Target("JointField.velocity", JF.velocity, {"q": Q}, finite(2)),
    Target("JointField.velocity_rate", JF.velocity_rate, {"q": Q, "v": V}, finite(2)),
    Target("JointField.velocity_rate_fd", JF.velocity_rate_fd, {"q": Q, "v": V, "h": 1e-6}, nothing),
    Target("JointField.velocities", JF.velocities, {"Q": [Q, Q]}, nothing),
    # controllers: constructors (then two steps) and the sampled interface
    Target(
        "RobustVFC",
        lambda **kw: RobustVFC(JF, **kw),
        {
            "Mbar": np.diag([3.0, 0.2]),
            "Kr": 6.6,
            "xi": 0.025,
            "sample_time": 0.0025,
            "torque_limits": (200.0, 15.0),
            "arw_gain": None,
            "anti_windup": True,
        },
        steps,
    ),
    Target(
        "PIVFC",
        lambda **kw: PIVFC(JF, **kw),
        {"Mbar": np.diag([3.0, 0.2]), "Kr": 6.6, "xi": 0.025, "sample_time": 0.0025, "torque_limits": None},
        steps,
    ),
    Target(
        "InverseDynamicsVFC",
        lambda **kw: InverseDynamicsVFC(JF, ARM, **kw),
        {"Kr": 6.6, "sample_time": 0.0025, "torque_limits": (200.0, 15.0), "coulomb_width": 0.02},
        steps,
    ),
    Target(
        "Controller.reset+step",
        lambda q, v: steps_at(RobustVFC(JF, np.diag([3.0, 0.2]), 6.6, 0.025, 0.0025), q, v),
        {"q": Q, "v": V},
    ),
    # the robot's dynamics and kinematics
    *(
        Target(f"Robot.{m}", _robot_method(m), args, nothing)
        for m, args in [
            ("mass_matrix", {"q": Q}),
            ("coriolis_matrix", {"q": Q, "v": V}),
            ("gravity_torque", {"q": Q}),
            ("nonlinear_effects", {"q": Q, "v": V}),
            ("forward_dynamics", {"q": Q, "v": V, "tau": [1.0, 2.0]}),
            ("friction_torque", {"v": V, "coulomb_width": 0.02}),
            ("energy", {"q": Q, "v": V}),
            ("task_position", {"q": Q}),
            ("task_jacobian", {"q": Q}),
            ("task_jacobian_dot", {"q": Q, "v": V}),
            ("configuration", {"angles": Q}),
            ("with_scaled_masses", {"scale": 1.2}),
            ("integrate", {"q": Q, "dq": V}),
            ("difference", {"q0": Q, "q1": Q + 0.1}),
            ("with_payload", {"mass": 1.0, "com": (0.0, 0.0, 0.01), "inertia": np.diag([0.01, 0.02, 0.025])}),
        ]
    ),
    # results
    *(
        Target(f"SimulationResult.{m}", lambda m=m, **kw: getattr(RESULT, m)(**kw), args, nothing)
        for m, args in [
            ("summary", {"transient": 0.01, "reach_tol": 1e-3, "lost_distance": 0.05}),
            ("time_to_reach", {"tol": 1e-3}),
            ("settle_time", {"tol": 1e-3}),
            ("after", {"transient": 0.01}),
        ]
    ),
    Target("SimulationResult.load", vfc.SimulationResult.load, {"path": SAVED, "max_bytes": 10**9}, nothing),
    Target(
        "Robot.from_urdf",
        vfc.Robot.from_urdf,
        {
            "path_or_xml": URDF,
            "ee_frame": "tip",
            "task_axes": "xz",
            "locked_joints": (),
            "package_dirs": None,
            "locked_configuration": None,
        },
        lambda r: finite(2)(r.task_position(np.zeros(r.nq))),
        examples=25,
    ),
    # tuning
    Target("tuning.pi_gains", vfc.tuning.pi_gains, {"xi": 0.025, "Kr": 6.6}, nothing),
    Target(
        "tuning.lemma1_alpha",
        lambda Mbar: vfc.tuning.lemma1_alpha(ARM, Mbar, samples=16, refine=0),
        {"Mbar": np.diag([3.0, 0.2])},
        lambda a: finite()(float(a)),
        examples=20,
    ),
    # the closed loop
    Target(
        "simulate",
        lambda **kw: vfc.simulate(ARM, RobustVFC(JF, np.diag([3.0, 0.2]), 6.6, 0.025, 0.0025), **kw),
        {
            "q0": Q,
            "v0": V,
            "sample_time": 0.0025,
            "friction": "smooth",  # coulomb_width is the smooth model's (an error with friction=True)
            "coulomb_width": 0.02,
            "torque_limits": True,
            "encoder_counts": 4096,
            "velocity": "backward_difference",
            "noise_std": 1e-4,
            "seed": 3,
            "divergence_speed": 100.0,
            "engine": "auto",
            "duration": 0.01,
            "substeps": 2,
        },
        lambda r: finite(len(r), 2)(r.q),
        examples=60,
    ),
    Target(
        "paper_run",
        lambda **kw: paper_run(duration=0.01, **kw),
        {
            "xi": 0.025,
            "q1_deg": 45.0,
            "q2_deg": 90.0,
            "payload": 0.5,
            "Kr": 6.6,
            "noise_std": 1e-4,
            "seed": 1,
            "Mbar": np.diag([3.0, 0.2]),
            "encoder_counts": (4096, 4096),
        },
        lambda r: finite(len(r), 2)(r.q),
        examples=25,
    ),
    # sweeps (serially: a junk grid runs quick())
    Target(
        "sweep",
        lambda **kw: vfc.sweep(quick, executor="serial", progress=False, **kw),
        {
            "grid": {"a": [1, 2]},
            "seed": 0,
            "transient": 1.0,
            "reach_tol": 1e-3,
            "timeout": 5.0,
            "resume": False,
        },
        table_ok,
    ),
    Target("grid_points", grid_points, {"grid": {"a": [1, 2], "b": [0.5]}}, nothing),
    Target("point_seed", point_seed, {"point": {"a": 1}, "seed": 0}, nothing),
    # the viewer's options (the scene recorded without a server)
    Target(
        "viz.record",
        lambda **kw: vfc.viz.record(RESULT, ARM, JF, **kw),
        {
            "speed": 1.0,
            "fps": 10.0,
            "grid": 4,
            "velocity_scale": 0.5,
            "colors": {"curve": 0xFF0000},
            "camera": (1.0, 0.0, 0.3),
        },
        nothing,
        examples=15,
    ),
]


def steps_at(ctrl: Any, q: Any, v: Any) -> None:
    ctrl.reset(Q, V)
    finite(2)(ctrl.step(q, v))


# --------------------------------------------------------------------------- the property
def _settings(target: Target) -> settings:
    return settings(PROPERTY, max_examples=target.examples)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # numpy overflow on huge inputs is not the point
@pytest.mark.filterwarnings("ignore::UserWarning")  # the project's warnings on odd but valid values
@pytest.mark.parametrize("target", TARGETS, ids=lambda t: t.name)
def test_junk_in_gives_a_project_error_or_a_correct_result(target):
    if target.name == "viz.record":
        pytest.importorskip("meshcat")

    @_settings(target)
    @given(data=st.data())
    def prop(data: st.DataObject) -> None:
        name = data.draw(st.sampled_from(sorted(target.defaults)), label="argument")
        attempt(target, name, data.draw(junk_for(target.defaults[name]), label=name))

    prop()


def attempt(target: Target, name: str, value: Any) -> None:
    """``target`` with ``name`` replaced by ``value``: a VfcError, or a result that passes the check."""
    kwargs = {**target.defaults, **target.fixed, name: value}
    try:
        out = target.call(**kwargs)
    except VfcError:
        return  # a project error: what bad input should give
    target.check(out)


#: inputs that some Hypothesis version drew and that failed once: kept whatever a version draws, so that
#: the property holds for every version, not for one version's derandomized examples
KNOWN = [
    ("ellipse_3d", "semi_axes", (0.0, 1e-300)),
    ("ellipse_3d", "semi_axes", (1e-300, 0.1)),
    ("ellipse_3d", "semi_axes", (1e-200, 1e-200)),
    ("ellipse", "semi_axes", (0.2, 1e-300)),
    ("ellipse", "semi_axes", (1e-9, 1e6)),
    ("Robot.from_urdf", "package_dirs", math.nan),
    ("Robot.from_urdf", "package_dirs", 3),
    ("Robot.from_urdf", "locked_joints", math.nan),
    ("Robot.from_urdf", "locked_joints", 1.5),
    # found by other seeds (tests/reliability: the property run with derandomize=False, seeds 1-3)
    ("Robot.from_urdf", "package_dirs", np.array(5.0)),
    ("Robot.from_urdf", "locked_joints", np.array("shoulder")),
    ("tuning.pi_gains", "Kr", [1.0, [2.0, 3.0]]),
    ("tuning.pi_gains", "Kr", [[1.0], [2.0, 3.0]]),
    ("PIVFC", "Kr", 2.225073858507203e-309),  # (seed 4) a subnormal gain: K_r⁻¹ = inf
    ("RobustVFC", "xi", 5e-324),
    ("RobustVFC", "Mbar", 1e-310),
]


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize(("name", "argument", "value"), KNOWN, ids=lambda x: repr(x)[:24])
def test_inputs_that_once_failed(name, argument, value):
    attempt(next(t for t in TARGETS if t.name == name), argument, value)


def test_the_defaults_are_valid():
    """The property tests nothing if the valid call itself failed: every target's defaults pass."""
    for target in TARGETS:
        if target.name == "viz.record" and not _has_meshcat():
            continue
        target.check(target.call(**target.defaults, **target.fixed))


@functools.cache
def _has_meshcat() -> bool:
    try:
        import meshcat  # noqa: F401
    except ImportError:
        return False
    return True
