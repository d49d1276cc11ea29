"""The public extension points: whatever a user overrides is what ``simulate`` runs.

Each case subclasses a built-in field or controller and changes its *public*
law (``TaskField.velocity_and_jacobian``, ``JointField.velocity_and_rate``,
``Controller.step``; also a Robot whose kinematics differ). ``simulate`` with its
default engine must then equal a plain loop written here: ``reset``, then
``step`` at every sample, integrated by this file's own RK4 on Pinocchio's ABA.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import vfc_pin as vfc
from vfc_pin.control import PIVFC, InverseDynamicsVFC, RobustVFC
from vfc_pin.fields import (
    ImplicitCurve2D,
    JointField,
    JointPointAttractor,
    PaperCircle,
    TaskField,
    TaskPointAttractor,
    TaskToJointField,
    circle_3d,
    ellipse,
    task_to_joint,
)
from vfc_pin.fields.implicit_curve_3d import Circle3D

TS = 0.0025
STEPS = 2  # RK4 steps per sample, here and in simulate(substeps=STEPS)
Q0 = np.deg2rad([45.0, 90.0])
MBAR = np.diag([3.0, 0.2])


def hand_loop(robot: vfc.Robot, ctrl, q0, duration: float) -> np.ndarray:
    """reset, then step each sample; classical RK4 under the held torque (no friction, exact sensors)."""
    model, data = robot.model, robot.data
    q, v = np.array(q0, dtype=float), np.zeros(robot.nv)
    n = int(round(duration / TS)) + 1
    Q = np.empty((n, robot.nq))
    ctrl.reset(q, v)
    h = TS / STEPS

    def acc(q, v, tau):
        return pin.aba(model, data, q, v, tau)

    for k in range(n):
        Q[k] = q
        if k == n - 1:
            break
        tau = np.array(ctrl.step(q, v), dtype=float)
        for _ in range(STEPS):
            a1 = acc(q, v, tau)
            v2 = v + 0.5 * h * a1
            a2 = acc(pin.integrate(model, q, 0.5 * h * v), v2, tau)
            v3 = v + 0.5 * h * a2
            a3 = acc(pin.integrate(model, q, 0.5 * h * v2), v3, tau)
            v4 = v + h * a3
            a4 = acc(pin.integrate(model, q, h * v3), v4, tau)
            q = pin.integrate(model, q, h / 6.0 * (v + v4 + 2.0 * (v2 + v3)))
            v = v + h / 6.0 * (a1 + a4 + 2.0 * (a2 + a3))
    return Q


def assert_simulated_with_its_own_law(robot, make, parent_make, q0, duration=1.0):
    """simulate(default engine) == the hand loop to 1e-8 rad, and differs from the parent's law."""
    res = vfc.simulate(robot, make(), q0, duration=duration, substeps=STEPS, progress=False)
    Q = hand_loop(robot, make(), q0, duration)
    assert len(res) == len(Q)
    assert np.max(np.abs(res.q - Q)) <= 1e-8
    parent = vfc.simulate(robot, parent_make(), q0, duration=duration, substeps=STEPS, progress=False)
    assert np.max(np.abs(parent.q - res.q)) > 1e-4  # the override mattered: the test can fail
    return res


# ------------------------------------------------------------------------------------ task fields
class HalfSpeedCircle(PaperCircle):
    def velocity_and_jacobian(self, y):
        nu, D = super().velocity_and_jacobian(y)
        return 0.5 * nu, 0.5 * D


class TurnedEllipse(ImplicitCurve2D):
    def velocity_and_jacobian(self, y):
        nu, D = super().velocity_and_jacobian(y)
        R = np.array([[0.0, -1.0], [1.0, 0.0]]) * 0.3 + np.eye(2)
        return R @ nu, R @ D


class SlowPoint(TaskPointAttractor):
    def velocity_and_jacobian(self, y):
        nu, D = super().velocity_and_jacobian(y)
        return 0.25 * nu, 0.25 * D


def _ellipse_parent():
    e = ellipse(center=(0.35, 0.3), semi_axes=(0.15, 0.08), angle=0.3)
    return e, TurnedEllipse(e.f, e.grad, e.hess, start=e.start)


@pytest.mark.parametrize("which", ["paper_circle", "ellipse", "point"])
def test_a_planar_task_field_subclass_is_simulated_with_its_law(arm, which):
    if which == "paper_circle":
        parent, child = PaperCircle(), HalfSpeedCircle()
    elif which == "ellipse":
        parent, child = _ellipse_parent()
    else:
        parent, child = TaskPointAttractor((0.3, 0.4), 2.0), SlowPoint((0.3, 0.4), 2.0)

    def make_for(field):
        return lambda: RobustVFC(task_to_joint(field, arm), Mbar=MBAR, Kr=6.6, xi=0.025, sample_time=TS)

    assert_simulated_with_its_own_law(arm, make_for(child), make_for(parent), Q0)


class TiltedCircle3D(Circle3D):
    def velocity_and_jacobian(self, y):
        nu, D = super().velocity_and_jacobian(y)
        return nu + np.array([0.0, 0.0, 0.02]), D


def test_a_space_curve_subclass_is_simulated_with_its_law(ur5):
    q_rest = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
    y0 = ur5.task_position(q_rest)
    args = dict(center=y0 + np.array([0.05, 0.0, 0.0]), radius=0.05, normal=(0.0, 0.0, 1.0))

    def make_for(field):
        jf = task_to_joint(field, ur5, nullspace=JointPointAttractor(q_rest, 1.0, robot=ur5))
        return lambda: RobustVFC(jf, Mbar=ur5.mass_matrix(q_rest), Kr=6.6, xi=0.025, sample_time=TS)

    assert_simulated_with_its_own_law(
        ur5, make_for(TiltedCircle3D(**args)), make_for(circle_3d(**args)), q_rest, duration=0.5
    )


# ----------------------------------------------------------------------------------- joint fields
class FasterPosture(JointPointAttractor):
    def velocity_and_rate(self, q, v):
        th, beta = super().velocity_and_rate(q, v)
        return 3.0 * th, 3.0 * beta


class PseudoInverse(TaskToJointField):
    """Changes only how J is inverted: damped least squares with a large λ, on the square arm."""

    def velocity_and_rate(self, q, v):
        th, beta = super().velocity_and_rate(q, v)
        return 0.9 * th, 0.9 * beta


def test_joint_field_subclasses_are_simulated_with_their_law(arm):
    q_d = np.array([0.3, 1.2])
    assert_simulated_with_its_own_law(
        arm,
        lambda: RobustVFC(FasterPosture(q_d, 1.0), Mbar=MBAR, Kr=6.6, xi=0.025, sample_time=TS),
        lambda: RobustVFC(JointPointAttractor(q_d, 1.0), Mbar=MBAR, Kr=6.6, xi=0.025, sample_time=TS),
        Q0,
    )
    assert_simulated_with_its_own_law(
        arm,
        lambda: RobustVFC(PseudoInverse(PaperCircle(), arm), Mbar=MBAR, Kr=6.6, xi=0.025, sample_time=TS),
        lambda: RobustVFC(task_to_joint(PaperCircle(), arm), Mbar=MBAR, Kr=6.6, xi=0.025, sample_time=TS),
        Q0,
    )


class MyJointField(JointField):
    """A user's joint field written from scratch: ϑ = −K sin(q − q_d), β = −K cos(q − q_d) v."""

    def __init__(self, q_d):
        self.nq = self.nv = 2
        self.q_d = np.asarray(q_d, dtype=float)

    def velocity_and_rate(self, q, v):
        return -2.0 * np.sin(q - self.q_d), -2.0 * np.cos(q - self.q_d) * v


def test_a_joint_field_from_scratch(arm):
    f = MyJointField([0.3, 1.2])
    q = np.array([0.5, 0.9])
    np.testing.assert_allclose(f.velocity_rate(q, [0.2, -0.1]), f.velocity_rate_fd(q, [0.2, -0.1]), rtol=1e-7)
    res = vfc.simulate(
        arm,
        RobustVFC(f, Mbar=MBAR, Kr=6.6, xi=0.025, sample_time=TS),
        Q0,
        duration=1.0,
        substeps=STEPS,
        progress=False,
    )
    Q = hand_loop(arm, RobustVFC(f, Mbar=MBAR, Kr=6.6, xi=0.025, sample_time=TS), Q0, 1.0)
    assert np.max(np.abs(res.q - Q)) <= 1e-8
    np.testing.assert_allclose(res.desired_velocity, f.velocities(res.q), rtol=1e-12, atol=1e-15)


# ------------------------------------------------------------------------------------- controllers
def _damped(cls):
    class Damped(cls):
        def step(self, q, v):
            return super().step(q, v) - 2.0 * np.asarray(v)

    return Damped


@pytest.mark.parametrize("cls", [RobustVFC, PIVFC, InverseDynamicsVFC], ids=lambda c: c.__name__)
def test_a_controller_subclass_is_simulated_with_its_step(arm, cls):
    jf = task_to_joint(PaperCircle(), arm)

    def make_for(k):
        if k is InverseDynamicsVFC or issubclass(k, InverseDynamicsVFC):
            return lambda: k(jf, arm, Kr=6.6, sample_time=TS)
        return lambda: k(jf, Mbar=MBAR, Kr=6.6, xi=0.025, sample_time=TS)

    res = assert_simulated_with_its_own_law(arm, make_for(_damped(cls)), make_for(cls), Q0)
    assert res.info["engine"] == "reference"


def test_a_robot_subclass_with_other_kinematics_is_honoured(arm):
    class Shifted(vfc.Robot):
        """The task point 5 cm along y1 from the tip (the field sees a shifted arm)."""

        def kinematics(self, q, v):
            y, J, Jd = super().kinematics(q, v)
            return y + np.array([0.05, 0.0]), J, Jd

    model = Shifted.from_urdf(vfc.bundled_urdf_path(), ee_frame="tip", task_axes="xz")

    def make_for(robot):
        return lambda: RobustVFC(
            task_to_joint(PaperCircle(), robot), Mbar=MBAR, Kr=6.6, xi=0.025, sample_time=TS
        )

    res = assert_simulated_with_its_own_law(arm, make_for(model), make_for(arm), Q0)
    # the compiled loop runs it: the field calls its robot's own kinematics, whatever the robot's class
    assert res.info["engine"] == "fastn"


# ------------------------------------------------------------------------ a user's own task field
class MyCircle(TaskField):
    """The paper's circle (28) written by a user with only the public method (numpy, no helpers)."""

    dim = 2

    def __init__(self, center=(0.318, 0.318), r0=0.2, k0=0.1, mu=20.0, eps=0.005, c0=0.1):
        self.yc, self.r0, self.k0, self.mu, self.eps, self.c0 = np.asarray(center), r0, k0, mu, eps, c0

    def velocity_and_jacobian(self, y):
        d = y - self.yc
        f = d @ d - self.r0**2
        g = 2.0 * d
        n = np.linalg.norm(g)
        s = np.sign(f)
        R = np.array([[0.0, -1.0], [1.0, 0.0]])
        k = self.k0 / (abs(f) * n + self.eps)
        c = self.c0 * np.exp(-self.mu * abs(f)) / n
        dn = 2.0 * g / n
        dk = -(k**2 / self.k0) * (n * s * g + abs(f) * dn)
        dc = c * (-self.mu * s * g - dn / n)
        nu = -k * f * g + c * R @ g
        D = (
            -f * np.outer(g, dk)
            - k * np.outer(g, g)
            - 2.0 * k * f * np.eye(2)
            + np.outer(R @ g, dc)
            + 2.0 * c * R
        )
        return nu, D

    def distance(self, y):
        return abs(float(np.linalg.norm(np.asarray(y) - self.yc)) - self.r0)


def test_a_users_task_field_tracks_the_circle_like_paper_circle(arm):
    opts = dict(duration=8.0, friction=True, torque_limits=True, progress=False)

    def run(field):
        ctrl = RobustVFC(
            task_to_joint(field, arm),
            Mbar=MBAR,
            Kr=6.6,
            xi=0.025,
            sample_time=TS,
            torque_limits=arm.torque_limits,
        )
        return vfc.simulate(arm, ctrl, Q0, **opts).summary(transient=5.0)

    mine, paper = run(MyCircle()), run(PaperCircle())
    assert mine["max_distance"] < 0.01  # on the circle within 1 cm after the transient
    np.testing.assert_allclose(mine["max_distance"], paper["max_distance"], rtol=1e-6)
    np.testing.assert_allclose(mine["rms_velocity_error"], paper["rms_velocity_error"], rtol=1e-6)
