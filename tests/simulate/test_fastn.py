"""The ``"fastn"`` engine (compiled kernels) against its oracle, the reference loop and plant."""

from __future__ import annotations

import numpy as np
import pytest

import vfc_pin as vfc
from vfc_pin import paper
from vfc_pin.control import PIVFC, InverseDynamicsVFC, PassiveVFC, RobustVFC
from vfc_pin.exceptions import InputError, NonFiniteError
from vfc_pin.fields import JointPointAttractor, PaperCircle, circle_3d, task_to_joint
from vfc_pin.simulate import fastn
from vfc_pin.simulate.plant import Plant

from .. import oracles
from .test_engines import _assert_close

UR5_Q0 = np.array([0.3, -1.2, 1.5, -1.9, -1.57, 0.4])
UR_VISCOUS, UR_COULOMB = (2.0, 2.0, 1.5, 0.5, 0.5, 0.5), (5.0, 5.0, 3.0, 1.0, 1.0, 1.0)
Q_REST = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


@pytest.fixture(scope="module")
def ur5f(ur5):
    return ur5.with_friction(viscous=UR_VISCOUS, coulomb=UR_COULOMB)


@pytest.fixture(scope="module")
def arm3():
    """The UR5 with its wrist locked: three joints for the task xyz, a square mapping."""
    return vfc.Robot.from_example_robot_data(
        "ur5",
        ee_frame="tool0",
        task_axes="xyz",
        locked_joints=("wrist_1_joint", "wrist_2_joint", "wrist_3_joint"),
    )


# ---------------------------------------------------------------------------------- the plant
def _torques(robot, q0, Ts, N, scale):
    """Gravity plus sines of ``scale`` × F_c: every joint sticks, breaks away, slides and stops."""
    t = Ts * np.arange(N)
    freq = 2.0 * (1.0 + 0.37 * np.arange(robot.nv))
    amp = scale * np.maximum(robot.coulomb_friction, 0.5)
    return robot.gravity_torque(q0) + amp * np.sin(2 * np.pi * freq * t[:, None])


PLANTS = {
    # (robot maker, q0, T_s, friction): ETDRK4 (the UR5's light wrists) and plain RK4 (the paper's arm)
    "ur5_coulomb": (lambda ur5: ur5.with_friction(viscous=UR_VISCOUS, coulomb=UR_COULOMB), UR5_Q0, 0.002),
    "ur5_coulomb_only": (lambda ur5: ur5.with_friction(viscous=0.0, coulomb=UR_COULOMB), UR5_Q0, 0.002),
    "ur5_viscous_only": (lambda ur5: ur5.with_friction(viscous=UR_VISCOUS, coulomb=0.0), UR5_Q0, 0.002),
    "paper": (lambda ur5: vfc.paper_arm(), np.deg2rad(paper.Q0_DEG), 0.0025),
    "ur5_none": (lambda ur5: ur5, UR5_Q0, 0.002),  # friction=False: plain RK4
    # continuous joints (nq = 4 != nv = 2): the positions move on the manifold, q ⊕ dq
    "paper_continuous": (lambda ur5: continuous_paper_arm(), None, 0.0025),
    "paper_continuous_stiff": (
        lambda ur5: continuous_paper_arm().with_friction(viscous=(2.288, 30.0)),
        None,
        0.0025,
    ),  # (ETDRK4 on the manifold)
}


def continuous_paper_arm():
    """The paper's arm with both joints continuous (no limits): nq = 4 (cos, sin per joint), nv = 2."""
    xml = vfc.robot.bundled_urdf_path().read_text().replace('type="revolute"', 'type="continuous"')
    return vfc.Robot.from_urdf(xml, ee_frame="tip", task_axes="xz")


@pytest.mark.parametrize("case", sorted(PLANTS))
@pytest.mark.parametrize("substeps", [None, 3])
def test_the_plants_compiled_stages_give_the_oracles_bits(case, substeps, ur5) -> None:
    """Sample by sample against the NumPy oracle (tests/oracles.py): same q, v, steps, events, bit for bit."""
    make, q0, Ts = PLANTS[case]
    robot = make(ur5)
    if q0 is None:
        q0 = robot.configuration(np.deg2rad(paper.Q0_DEG))
        assert robot.nq == 4 and robot.nv == 2
    friction = case != "ur5_none"
    ref, fus = Plant(robot, friction, 0.02), Plant(robot, friction, 0.02)
    ref.plan(Ts, substeps)
    fus.plan(Ts, substeps)
    advance_ref, advance_fus = oracles.coulomb_advancer(ref), fus.advancer()
    q, v = q0.copy(), np.zeros(robot.nv)
    stuck = broke = 0
    for tau in _torques(robot, q0, Ts, 300, 1.5):
        q1, v1, n1 = advance_ref(q, v, tau)
        q2, v2, n2 = advance_fus(q, v, tau)
        np.testing.assert_array_equal(q2, q1)
        np.testing.assert_array_equal(v2, v1)
        assert n1 == n2
        stuck += int(np.count_nonzero((v == 0.0) & (v1 == 0.0)))
        broke += int(np.count_nonzero((v == 0.0) & (v1 != 0.0)))
        q, v = q1, v1
    assert ref.events == fus.events
    if friction and robot.coulomb_friction.any():  # the run went through every branch of the scheme
        assert ref.events > 5 and stuck > 5 and broke > 5, (ref.events, stuck, broke)


# ------------------------------------------------------------------------- the controller kernel
def _fields(name, ur5f, panda, arm3):
    if name == "ur5":
        return ur5f, _ur5_field(ur5f), UR5_Q0
    if name == "panda":
        nullspace = JointPointAttractor(Q_REST, 1.0, robot=panda)
        field = circle_3d(center=(0.45, 0.0, 0.45), radius=0.12, normal=(0.3, -0.2, 1.0))
        return panda, task_to_joint(field, panda, nullspace=nullspace), Q_REST
    q0 = np.array([0.3, -1.2, 1.5])
    return (
        arm3,
        task_to_joint(circle_3d(center=arm3.task_position(q0) + [0.0, 0.05, 0.0], radius=0.05), arm3),
        q0,
    )


@pytest.mark.filterwarnings("ignore::vfc_pin.tuning.GainWarning")  # ξ is the UR5's: random states anyway
@pytest.mark.parametrize("arm_name", ["ur5", "panda", "square"])
@pytest.mark.parametrize(
    "name",
    [
        "robust",
        "robust_full",
        "pi",
        "pi_windup",
        "exact",
        "exact_coulomb",
        "exact_smooth",
        "passive",
        "passive_coulomb",
    ],
)
def test_the_controller_kernel_equals_the_controllers_step(ur5f, panda, arm3, arm_name, name, rng) -> None:
    """Sample by sample at random states: τ_c, τ, ϑ and every internal to 1e-12 relative."""
    robot, jf, q0 = _fields(arm_name, ur5f, panda, arm3)
    make = _controllers(robot, jf)[name]
    ref, mine = make(), make()
    v0 = 0.1 * rng.standard_normal(robot.nv)
    ref.reset(q0, v0)
    mine.reset(q0, v0)
    fused = mine.kernel()
    for _ in range(30):
        q = q0 + 0.3 * rng.standard_normal(robot.nv)
        v = rng.standard_normal(robot.nv)
        tau = ref.step(q, v)
        fused.sample(q, v)
        C = fused.C
        got = {
            "tau": C[fused.tau],
            "tau_command": C[fused.tau_command],
            "desired_velocity": C[fused.theta],
            **{key: _row(C, row) for key, row in zip(fused.names, fused.rows, strict=True)},
        }
        want = {"tau": tau, "tau_command": ref.tau_command, "desired_velocity": ref.desired_velocity}
        want.update(ref.internals())
        assert got.keys() == want.keys()
        for key, val in want.items():
            np.testing.assert_allclose(
                got[key], val, rtol=1e-12, atol=1e-12 * (1 + np.abs(val).max()), err_msg=key
            )


def _row(C, row):
    """A kernel's internal signal in its buffer: a row, or (row, width) its first entries."""
    return C[row[0], : row[1]] if isinstance(row, tuple) else C[row]


# --------------------------------------------------------------------------------- whole runs
def _ur5_field(ur5):
    y0 = ur5.task_position(UR5_Q0)
    return task_to_joint(circle_3d(center=y0 + np.array([0.0, 0.08, 0.0]), radius=0.08), ur5)


def _controllers(robot, jf):
    n = robot.nv
    lim = robot.torque_limits
    # the UR5's shoulder needs ≈ 27 N m: saturates at times
    low = np.array([40.0, 30.0, 18.0, 5.0, 5.0, 5.0]) if n == 6 else 0.3 * lim
    Mbar = vfc.tuning.suggest_mbar(robot).diagonal  # (n, n), diagonal
    d = np.diagonal(Mbar)
    M_full = Mbar + 0.05 * np.min(d) * (np.ones((n, n)) - np.eye(n))  # still positive definite
    return {
        "robust": lambda: RobustVFC(
            jf, Mbar=Mbar, Kr=6.6, xi=0.1, sample_time=0.002, torque_limits=lim, model_estimate=robot
        ),
        "robust_full": lambda: RobustVFC(
            jf,
            Mbar=M_full,
            Kr=np.linspace(5.0, 7.0, n),
            xi=0.1,
            sample_time=0.002,
            torque_limits=low,
            arw_gain=3.0,
            model_estimate=robot,
        ),
        "pi": lambda: PIVFC(jf, Mbar=Mbar, Kr=6.6, xi=0.1, sample_time=0.002, torque_limits=lim),
        "exact": lambda: InverseDynamicsVFC(jf, robot, Kr=np.linspace(5.0, 7.0, n), sample_time=0.002),
        "exact_coulomb": lambda: InverseDynamicsVFC(
            jf, robot, Kr=6.6, sample_time=0.002, torque_limits=low, friction=True
        ),
        "exact_smooth": lambda: InverseDynamicsVFC(
            jf, robot, Kr=6.6, sample_time=0.002, torque_limits=lim, friction="smooth", coulomb_width=0.05
        ),
        "passive": lambda: PassiveVFC(
            jf, robot, energy=50.0, gamma=4.0, sample_time=0.002, torque_limits=lim
        ),
        "passive_coulomb": lambda: PassiveVFC(
            jf, robot, energy=50.0, sample_time=0.002, torque_limits=low, friction=True
        ),
        "pi_windup": lambda: PIVFC(
            jf,
            Mbar=Mbar,
            Kr=6.6,
            xi=0.1,
            sample_time=0.002,
            torque_limits=low,
            arw_gain=2.0,
            anti_windup=False,
            model_estimate=robot,
        ),
    }


def _both(robot, make, q0, duration=1.0, **opts):
    out = []
    for engine in ("fastn", "reference"):
        ctrl = make()
        res = vfc.simulate(robot, ctrl, q0, duration=duration, progress=False, engine=engine, **opts)
        assert res.info["engine"] == engine
        out.append((res, ctrl))
    return out


@pytest.mark.parametrize(
    "name", ["robust", "robust_full", "pi", "pi_windup", "exact_coulomb", "exact_smooth", "passive_coulomb"]
)
@pytest.mark.parametrize(
    "opts",
    [
        dict(friction=True, torque_limits=True, velocity="backward_difference"),
        dict(velocity="backward_difference", noise_std=2e-6, seed=3),
        dict(friction=True, torque_limits=40.0),  # the plant's limits differ from the controller's
    ],
    ids=["friction", "noise", "plant_limits"],
)
def test_fastn_equals_the_reference_loop_on_a_six_joint_arm(ur5f, name, opts) -> None:
    jf = _ur5_field(ur5f)
    (a, ca), (b, cb) = _both(ur5f, _controllers(ur5f, jf)[name], UR5_Q0, **opts)
    _assert_close(a, b)
    assert a.info["friction_events"] == b.info["friction_events"]
    assert a.info["rk4_steps"] == b.info["rk4_steps"]
    # The controller is left in the state the reference loop leaves it in.
    for key, val in cb.internals().items():
        np.testing.assert_allclose(ca.internals()[key], val, rtol=1e-8, atol=1e-10)
    keys = ("tau", "tau_command", "desired_velocity", "e_r", "beta")
    for key in keys + (() if name.startswith(("exact", "passive")) else ("phi_bar",)):
        np.testing.assert_allclose(getattr(ca, key), getattr(cb, key), rtol=1e-8, atol=1e-10, err_msg=key)


def test_fastn_saturates_and_winds_the_observer_as_the_reference(ur5f) -> None:
    jf = _ur5_field(ur5f)
    (a, _), (b, _) = _both(ur5f, _controllers(ur5f, jf)["robust_full"], UR5_Q0, friction=True)
    assert np.mean(np.any(a.tau != a.tau_command, axis=1)) > 0.01  # the controller saturates: ARW runs
    assert np.max(np.abs(a.internals["z_arw"])) > 0.0
    _assert_close(a, b)


def test_fastn_on_panda_with_a_null_space_field(panda) -> None:
    """Seven joints, task xyz: the damped level with a posture attractor in the null space."""
    robot = panda.with_friction(viscous=0.5, coulomb=1.0)
    jf = task_to_joint(
        circle_3d(center=(0.45, 0.0, 0.45), radius=0.1, normal=(0.3, -0.2, 1.0)),
        robot,
        nullspace=JointPointAttractor(Q_REST, 1.0, robot=robot),
    )
    make = lambda: RobustVFC(  # noqa: E731
        jf, Mbar=vfc.tuning.suggest_mbar(robot).diagonal, Kr=6.6, xi=0.2, sample_time=0.001,
        torque_limits=robot.torque_limits, model_estimate=robot,
    )  # fmt: skip
    (a, _), (b, _) = _both(
        robot,
        make,
        Q_REST,
        sample_time=0.001,
        friction=True,
        torque_limits=True,
        velocity="backward_difference",
    )
    _assert_close(a, b)
    assert a.distance[-1] < 0.5 * a.distance[0]  # it converges to the circle (measured 0.12 -> 0.043 m)


def test_fastn_on_a_square_mapping_and_on_the_papers_arm(arm3) -> None:
    """λ = 0: J⁻¹ by the kernel's elimination (3 joints, task xyz) and the 2 × 2 closed form."""
    q0 = np.array([0.3, -1.2, 1.5])
    jf3 = task_to_joint(circle_3d(center=arm3.task_position(q0) + [0.0, 0.05, 0.0], radius=0.05), arm3)
    assert jf3.square and jf3.damping == 0.0
    make3 = lambda: RobustVFC(jf3, Mbar=vfc.tuning.suggest_mbar(arm3).diagonal, xi=0.1, sample_time=0.002)  # noqa: E731
    (a, _), (b, _) = _both(arm3.with_friction(viscous=1.0, coulomb=2.0), make3, q0, friction=True)
    _assert_close(a, b)
    arm = vfc.paper_arm()
    jf = task_to_joint(PaperCircle(), arm)
    make = lambda: PIVFC(jf, Mbar=np.diag([3.0, 0.2]), Kr=6.6, xi=0.025, torque_limits=arm.torque_limits)  # noqa: E731
    (a, _), (b, _) = _both(
        arm, make, np.deg2rad(paper.Q0_DEG), duration=3.0, friction=True, torque_limits=True
    )
    _assert_close(a, b)


@pytest.mark.parametrize("sigma_min", [1e-6, 10.0], ids=["regular", "singular"])
def test_fastn_switches_to_the_singular_damping_as_the_reference(arm3, sigma_min) -> None:
    """Square mapping: below σ_min (here forced by a large one) both engines use the singular damping."""
    q0 = np.array([0.3, -1.2, 1.5])
    field = circle_3d(center=arm3.task_position(q0) + [0.0, 0.05, 0.0], radius=0.05)
    jf = task_to_joint(field, arm3, sigma_min=sigma_min, singular_damping=0.05)
    out = []
    for engine in ("fastn", "reference"):
        ctrl = RobustVFC(jf, Mbar=vfc.tuning.suggest_mbar(arm3).diagonal, xi=0.1, sample_time=0.002)
        res = vfc.simulate(arm3, ctrl, q0, duration=0.2, engine=engine, progress=False)
        out.append((jf.last_singular, res))
    assert out[0][0] is out[1][0] is (sigma_min > 1.0)
    _assert_close(out[0][1], out[1][1])


def test_fastn_reports_divergence_as_the_reference(ur5f) -> None:
    jf = _ur5_field(ur5f)
    Mbar = vfc.tuning.suggest_mbar(ur5f).diagonal
    make = lambda: RobustVFC(jf, Mbar=Mbar, Kr=6.6, xi=1e-5, sample_time=0.002, check_gains=False)  # noqa: E731
    (a, _), (b, _) = _both(ur5f, make, UR5_Q0, friction=True)
    assert a.diverged and b.diverged
    assert a.diverged_reason == b.diverged_reason
    assert a.diverged_time == b.diverged_time
    _assert_close(a, b, rtol=1e-6)


# ----------------------------------------------------------------------- what runs where
def test_auto_picks_fastn_for_the_built_ins_on_n_and_two_joints(ur5f) -> None:
    jf = _ur5_field(ur5f)
    ctrl = _controllers(ur5f, jf)["robust"]
    assert vfc.simulate(ur5f, ctrl(), UR5_Q0, duration=0.01, friction=True).info["engine"] == "fastn"
    arm = vfc.paper_arm()
    robust = RobustVFC(task_to_joint(PaperCircle(), arm), Mbar=np.diag([3.0, 0.2]))
    assert vfc.simulate(arm, robust, np.deg2rad(paper.Q0_DEG), duration=0.01).info["engine"] == "fastn"


def test_what_fastn_does_not_copy_runs_on_the_reference_loop(ur5f) -> None:
    jf = _ur5_field(ur5f)
    Mbar = vfc.tuning.suggest_mbar(ur5f).diagonal

    class Damped(RobustVFC):
        def step(self, q, v):
            return super().step(q, v) - 0.5 * np.asarray(v)

    cases = {
        "Damped": (Damped(jf, Mbar=Mbar, sample_time=0.002), {}),
    }
    why = {
        "Damped": "Damped has no compiled kernel",
    }
    for name, (ctrl, opts) in cases.items():
        res = vfc.simulate(ur5f, ctrl, UR5_Q0, duration=0.01, progress=False, **opts)
        assert res.info["engine"] == "reference", name
    # the smooth friction model and a push run on the compiled loop (they were refused there)
    for opts in (dict(friction="smooth"), dict(disturbance=lambda t: np.zeros(6))):
        make = lambda: RobustVFC(jf, Mbar=Mbar, sample_time=0.002)  # noqa: E731
        (a, _), (b, _) = _both(ur5f, make, UR5_Q0, duration=0.2, **opts)
        _assert_close(a, b)
        with pytest.raises(InputError, match=f"engine 'fastn' cannot run.*{why[name]}"):
            vfc.simulate(ur5f, ctrl, UR5_Q0, duration=0.01, progress=False, engine="fastn", **opts)
    assert fastn.unsupported(RobustVFC(jf, Mbar=Mbar, sample_time=0.002)) is None
    # a callable M̄(q) runs on the compiled loop too, and gives the reference's samples
    make = lambda: RobustVFC(jf, Mbar=lambda q: np.diag(Mbar), sample_time=0.002)  # noqa: E731
    (a, _), (b, _) = _both(ur5f, make, UR5_Q0, duration=0.3, friction=True)
    assert a.info["engine"] == "fastn"
    _assert_close(a, b)


def test_a_task_field_of_the_users_keeps_its_maths_and_its_exceptions(ur5f) -> None:
    base = _ur5_field(ur5f).field

    class Slower(type(base)):
        calls = 0

        def velocity_and_jacobian(self, y):
            Slower.calls += 1
            if Slower.calls == 40:
                raise KeyError("the user's own error")
            nu, D = super().velocity_and_jacobian(y)
            return 0.5 * nu, 0.5 * D

    slow = Slower.__new__(Slower)
    slow.__dict__.update(base.__dict__)
    jf = task_to_joint(slow, ur5f)
    Mbar = vfc.tuning.suggest_mbar(ur5f).diagonal
    ctrl = RobustVFC(jf, Mbar=Mbar, sample_time=0.002, torque_limits=ur5f.torque_limits)
    with pytest.raises(KeyError, match="the user's own error"):
        vfc.simulate(ur5f, ctrl, UR5_Q0, duration=1.0, engine="fastn", progress=False)
    assert np.isfinite(ctrl.w).all() and np.any(ctrl.w != 0.0)  # synced up to the failing sample
    Slower.calls = -(10**9)
    make = lambda: RobustVFC(jf, Mbar=Mbar, sample_time=0.002, torque_limits=ur5f.torque_limits)  # noqa: E731
    (a, _), (b, _) = _both(ur5f, make, UR5_Q0, duration=0.5, friction=True)
    _assert_close(a, b)
    th, _ = jf.velocity_and_rate(a.q[10], a.v[10])
    np.testing.assert_allclose(a.desired_velocity[10], th, rtol=1e-9, atol=1e-12)  # the subclass's law


def test_a_field_that_returns_nan_is_an_error_naming_it_on_both_engines(ur5f) -> None:
    """NaN from the user's field is not a blow-up of the plant: a NonFiniteError that names the field."""
    base = _ur5_field(ur5f).field

    class Broken(type(base)):
        def velocity_and_jacobian(self, y):
            nu, D = super().velocity_and_jacobian(y)
            return (nu * np.nan if y[2] > 10.0 or Broken.now else nu), D

        now = False

    broken = Broken.__new__(Broken)
    broken.__dict__.update(base.__dict__)
    jf = task_to_joint(broken, ur5f)
    Broken.now = True
    make = lambda: RobustVFC(jf, Mbar=vfc.tuning.suggest_mbar(ur5f).diagonal, sample_time=0.002)  # noqa: E731
    for engine in ("fastn", "reference"):
        with pytest.raises(NonFiniteError, match=r"Broken.velocity_and_jacobian\(y\) is not finite at y = "):
            vfc.simulate(ur5f, make(), UR5_Q0, duration=0.1, engine=engine, progress=False)


def test_without_numba_auto_runs_the_reference_loop_and_fastn_says_why(ur5f, monkeypatch) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "numba", None)  # `import numba` raises ImportError
    jf = _ur5_field(ur5f)
    ctrl = _controllers(ur5f, jf)["robust"]
    assert vfc.simulate(ur5f, ctrl(), UR5_Q0, duration=0.01, friction=True).info["engine"] == "reference"
    with pytest.raises(InputError, match=r"engine 'fastn' cannot run this loop: numba cannot be imported"):
        vfc.simulate(ur5f, ctrl(), UR5_Q0, duration=0.01, engine="fastn")


def test_the_papers_table_on_fastn_is_the_one_on_the_reference_loop() -> None:
    """`vfc-pin paper --engine fastn`: the paper's runs, encoders included, give its table (6 s runs)."""
    rows = []
    for engine in ("fastn", "reference"):
        exp = paper.run_paper(
            out=None, duration=6.0, figures=False, replay=False, engine=engine, transient=4.0
        )
        assert {r.result.info["engine"] for r in exp.runs} == {engine}
        rows.append(exp.rows)
    assert [r.keys() for r in rows[0]] == [r.keys() for r in rows[1]]
    for ra, rb in zip(*rows, strict=True):
        for key, va in ra.items():
            if isinstance(va, float):  # an encoder count may flip (the engines agree to 1e-13 rad)
                np.testing.assert_allclose(va, rb[key], rtol=1e-3, err_msg=key)
            else:
                assert va == rb[key], key


@pytest.mark.parametrize("name", ["robust", "pi", "exact"])
def test_fastn_runs_an_arm_with_continuous_joints_as_the_reference(name) -> None:
    """nq = 4 != nv = 2: the compiled loop runs it (it once fell back to the reference loop), to 1e-8 rad."""
    arm = continuous_paper_arm()
    jf = task_to_joint(PaperCircle(), arm)
    lim = arm.torque_limits
    make = {
        "robust": lambda: RobustVFC(jf, Mbar=np.diag([3.0, 0.2]), torque_limits=lim),
        "pi": lambda: PIVFC(jf, Mbar=np.diag([3.0, 0.2]), torque_limits=lim),
        "exact": lambda: InverseDynamicsVFC(jf, arm, sample_time=0.0025, torque_limits=lim, friction=True),
    }[name]
    q0 = arm.configuration(np.deg2rad(paper.Q0_DEG))
    (a, _), (b, _) = _both(arm, make, q0, duration=3.0, friction=True, torque_limits=True)
    assert a.info["engine"] == "fastn" and a.q.shape[1] == 4
    _assert_close(a, b)
    # the same arm with revolute joints: the same motion (cos, sin coordinates, the same dynamics)
    rev = vfc.paper_arm()
    jr = task_to_joint(PaperCircle(), rev)
    ctrl = {
        "robust": lambda: RobustVFC(jr, Mbar=np.diag([3.0, 0.2]), torque_limits=lim),
        "pi": lambda: PIVFC(jr, Mbar=np.diag([3.0, 0.2]), torque_limits=lim),
        "exact": lambda: InverseDynamicsVFC(jr, rev, sample_time=0.0025, torque_limits=lim, friction=True),
    }[name]()
    c = vfc.simulate(rev, ctrl, np.deg2rad(paper.Q0_DEG), duration=3.0, friction=True, torque_limits=True)
    np.testing.assert_allclose(a.task_position, c.task_position, rtol=0, atol=1e-8)
    np.testing.assert_allclose(a.v, c.v, rtol=0, atol=1e-6)
