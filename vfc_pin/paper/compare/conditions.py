"""The comparison's setup: the trackers' reference on the circle, the five conditions and the controllers.

Part of :mod:`vfc_pin.paper.compare` (its docstring describes the study).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...control import (
    CircleTrajectory,
    ComputedTorqueTracker,
    Controller,
    InverseDynamicsVFC,
    PassiveVFC,
    PIDTracker,
)
from ...exceptions import InputError
from ...robot import Robot, paper_arm
from ..setup import (
    CIRCLE,
    KR,
    MBAR,
    Q0_DEG,
    SAMPLE_TIME,
    XIS,
    circle,
    joint_field,
    robust_controller,
)

#: the controllers compared, in table order
CONTROLLERS = (
    "vfc_exact",
    "vfc_robust",
    "vfc_passive",
    "computed_torque",
    "pid",
    "computed_torque_retimed",
    "pid_retimed",
)
#: e₀ [m] of the re-timed trackers' clock ṡ = 1/(1 + (|e_y|/e₀)²): half the nominal rate 5 mm behind
RETIME_E0 = 5e-3
#: K_ϑ of the trackers [1/s]: the field's normal gain near the circle, 4 k0* r0² / ε
K_THETA = 4.0 * CIRCLE["k0"] * CIRCLE["radius"] ** 2 / CIRCLE["eps"]
#: Ē of the passive VFC [J]: five times the field's largest kinetic energy on the circle (0.19 J)
PASSIVE_ENERGY = 1.0
#: the tightened torque limits [N m] of ``torque_limit``: the shoulder below the ≈ 46.4 N m peak of a
#: nominal lap, but above the 45.74 N m that holding it on the climb needs (:func:`holding_torque`)
TIGHT_LIMITS = (45.8, 15.0)
#: the limits of ``torque_limit_infeasible`` [N m]: the shoulder below that holding torque, so that
#: a controller that stays on the circle stalls on the climb
INFEASIBLE_LIMITS = (45.0, 15.0)
#: the payload [kg] at the tip of the plant (the controllers keep the nominal model)
PAYLOAD = 0.5
#: the push: at this time [s], for this long [s], decelerating the tip along the circle by this much [m/s²]
PUSH_TIME, PUSH_WIDTH, PUSH_DECELERATION = 4.0, 0.25, 15.0


@dataclass(frozen=True)
class TorquePulse:
    """A push: the joint torque ``torque`` [N m] on the plant for t in [start, start + width) [s], else 0.

    Pass it as ``simulate(..., disturbance=TorquePulse(...))``: the plant feels
    it, the controller does not know it (it is not part of its model or of
    the recorded actuator torque).
    """

    start: float
    width: float
    torque: tuple[float, ...]

    def __call__(self, t: float) -> np.ndarray:
        """The torque at time t [s], (nv,) [N m]."""
        on = self.start <= t < self.start + self.width
        return np.asarray(self.torque, dtype=float) * (1.0 if on else 0.0)


@dataclass(frozen=True)
class Condition:
    """One test condition: the actuator limits, a payload on the plant, and an optional push.

    Attributes:
        name: its key.
        torque_limits: (nv,) limits [N m] of the plant and of every controller.
        payload: mass at the tip of the plant [kg] (0: none).
        push: the disturbance, or None.
        text: one line saying what it is.
        holding_margin: for a tightened shoulder limit, the limit minus the
            torque that holding the arm on the climb needs [N m]
            (:func:`holding_torque`; < 0: a controller that stays on the circle stalls); else None.
    """

    name: str
    torque_limits: tuple[float, ...]
    payload: float = 0.0
    push: TorquePulse | None = None
    text: str = ""
    holding_margin: float | None = None


def start_configuration(arm: Robot, trajectory: CircleTrajectory) -> np.ndarray:
    """q with y(q) = y_d(0), on the elbow branch of the paper's q(0) (Newton's method on y(q), J(q)) [rad]."""
    q = np.deg2rad(Q0_DEG)
    y = trajectory.position(0.0)
    for _ in range(50):
        dy = y - arm.task_position(q)
        q = q + np.linalg.solve(arm.task_jacobian(q), dy)
        if float(np.linalg.norm(dy)) < 1e-13:
            break
    return q


def reference(arm: Robot | None = None) -> tuple[CircleTrajectory, np.ndarray]:
    """The timed trajectory on the circle (28) and the arm's start q(0) on it.

    The trajectory starts at the point of the circle nearest the paper's
    y(q(0)) = (0.636, 0) m, i.e. (0.4595, 0.1767) m, and runs counter-clockwise
    at c0 = 0.1 m/s; q(0) puts the tip there, at rest.
    """
    from ...control import trajectory_for

    arm = paper_arm() if arm is None else arm
    traj = trajectory_for(circle(), arm.task_position(np.deg2rad(Q0_DEG)))
    assert isinstance(traj, CircleTrajectory)
    return traj, start_configuration(arm, traj)


def push_torque(
    arm: Robot, trajectory: CircleTrajectory, t: float = PUSH_TIME, deceleration: float = PUSH_DECELERATION
) -> np.ndarray:
    """The joint torque that decelerates the tip along the circle by ``deceleration`` [m/s²] at y_d(t).

    τ = M(q*) J(q*)⁻¹ (−a t̂), with q* the configuration at y_d(t) and t̂ the
    unit tangent of the motion there; it is held constant over the pulse (the
    arm moves, so it then also pushes the tip off the circle).
    """
    q = np.deg2rad(Q0_DEG)
    y = trajectory.position(t)
    for _ in range(50):
        q = q + np.linalg.solve(arm.task_jacobian(q), y - arm.task_position(q))
    v = trajectory.velocity(t)
    tangent = v / np.linalg.norm(v)
    return np.asarray(arm.mass_matrix(q) @ np.linalg.solve(arm.task_jacobian(q), -deceleration * tangent))


def circle_configurations(arm: Robot | None = None, points: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    """The trackers' reference sampled over one lap, and q at each point on the study's elbow branch.

    Newton's method on y(q) = y_d(t) from one point to the next, starting at
    :func:`reference`'s q(0).

    Returns:
        (times t (points,) [s], configurations (points, nq) [rad]).
    """
    arm = paper_arm() if arm is None else arm
    traj, q = reference(arm)
    times = np.linspace(0.0, traj.period, int(points), endpoint=False)
    Q = np.empty((len(times), arm.nq))
    for i, t in enumerate(times):
        y = traj.position(float(t))
        for _ in range(30):
            dy = y - arm.task_position(q)
            if float(np.linalg.norm(dy)) < 1e-13:
                break
            q = q + np.linalg.solve(arm.task_jacobian(q), dy)
        Q[i] = q
    return times, Q


def holding_torque(arm: Robot | None = None, points: int = 2000) -> tuple[float, np.ndarray]:
    """The shoulder torque that holding the arm on the circle's climb needs, and where [N m], [rad].

    The largest g₁(q) + F_c,1 over the points of the circle
    (:func:`circle_configurations`) where the nominal motion raises the
    shoulder against gravity (q̇₁ g₁ > 0, q̇ = J⁻¹ẏ_d): to move on there at
    all, the shoulder must beat its gravity torque and its dry friction. A
    torque limit below it stalls any controller that stays on the circle;
    above it, the arm can climb, slower than c0 if the limit is below the
    nominal lap's peak (≈ 46.4 N m).

    Returns:
        (the torque [N m], the configuration q where it is needed [rad]).
    """
    arm = paper_arm() if arm is None else arm
    traj, _ = reference(arm)
    fc = float(arm.coulomb_friction[0])
    best, where = -np.inf, np.zeros(arm.nq)
    for t, q in zip(*circle_configurations(arm, points), strict=True):
        g1 = float(arm.gravity_torque(q)[0])
        v1 = float(np.linalg.solve(arm.task_jacobian(q), traj.velocity(float(t)))[0])
        if v1 * g1 > 0.0 and g1 + fc > best:
            best, where = g1 + fc, q.copy()
    return best, where


def conditions(arm: Robot | None = None) -> dict[str, Condition]:
    """The six conditions of the study (:mod:`vfc_pin.paper.compare`), by name."""
    arm = paper_arm() if arm is None else arm
    traj, _ = reference(arm)
    hold = holding_torque(arm)[0]
    paper_limits = tuple(float(x) for x in arm.torque_limits)
    tau = push_torque(arm, traj)
    push = TorquePulse(PUSH_TIME, PUSH_WIDTH, tuple(float(x) for x in tau))
    ptext = (
        f"a push of ({tau[0]:.1f}, {tau[1]:.1f}) N m for {PUSH_WIDTH:g} s at t = {PUSH_TIME:g} s "
        f"(it decelerates the tip by {PUSH_DECELERATION:g} m/s² along the circle)"
    )
    ltext = (
        f"torque limits ({TIGHT_LIMITS[0]:g}, {TIGHT_LIMITS[1]:g}) N m, the shoulder's "
        f"{TIGHT_LIMITS[0] - hold:.2f} N m above the {hold:.2f} N m that holding it on the climb needs"
    )
    itext = (
        f"torque limits ({INFEASIBLE_LIMITS[0]:g}, {INFEASIBLE_LIMITS[1]:g}) N m, the shoulder's "
        f"{hold - INFEASIBLE_LIMITS[0]:.2f} N m below the {hold:.2f} N m that holding it on the climb needs"
    )
    return {
        "nominal": Condition("nominal", paper_limits, text=f"the paper's limits {paper_limits} N m"),
        "torque_limit": Condition(
            "torque_limit", TIGHT_LIMITS, text=ltext, holding_margin=TIGHT_LIMITS[0] - hold
        ),
        "torque_limit_infeasible": Condition(
            "torque_limit_infeasible",
            INFEASIBLE_LIMITS,
            text=itext,
            holding_margin=INFEASIBLE_LIMITS[0] - hold,
        ),
        "payload": Condition(
            "payload", paper_limits, PAYLOAD, text=f"{PAYLOAD:g} kg at the tip of the plant"
        ),
        "push": Condition("push", paper_limits, push=push, text=ptext),
        "all": Condition("all", TIGHT_LIMITS, PAYLOAD, push, text=f"{ltext}, {PAYLOAD:g} kg, and {ptext}"),
    }


def make_controller(name: str, arm: Robot, trajectory: CircleTrajectory, torque_limits: Any) -> Controller:
    """One of :data:`CONTROLLERS` on the nominal model ``arm`` with these limits [N m]."""
    jf = joint_field(arm)
    if name == "vfc_exact":
        return InverseDynamicsVFC(
            jf, arm, Kr=KR, sample_time=SAMPLE_TIME, torque_limits=torque_limits, friction=True
        )
    if name == "vfc_robust":
        return robust_controller(arm, XIS[0], field=jf, torque_limits=torque_limits)
    if name == "vfc_passive":
        return PassiveVFC(
            jf,
            arm,
            energy=PASSIVE_ENERGY,
            flywheel_inertia=1.0,
            gamma=KR,
            sample_time=SAMPLE_TIME,
            torque_limits=torque_limits,
            friction=True,
        )
    if name in ("computed_torque", "computed_torque_retimed"):
        return ComputedTorqueTracker(
            trajectory,
            arm,
            jf,
            K_theta=K_THETA,
            Kr=KR,
            sample_time=SAMPLE_TIME,
            torque_limits=torque_limits,
            friction=True,
            retime=RETIME_E0 if name.endswith("_retimed") else None,
        )
    if name in ("pid", "pid_retimed"):
        return PIDTracker(
            trajectory,
            arm,
            jf,
            MBAR,
            K_theta=K_THETA,
            Kr=KR,
            xi=XIS[0],
            sample_time=SAMPLE_TIME,
            torque_limits=torque_limits,
            retime=RETIME_E0 if name.endswith("_retimed") else None,
        )
    raise InputError(f"controller must be one of {', '.join(CONTROLLERS)}, got {name!r}", "controller")
