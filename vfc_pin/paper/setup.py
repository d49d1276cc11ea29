"""The paper's setup (Sec. VI), defined once: arm, field, gains, plant, controllers, one closed-loop run.

``vfc-pin paper`` (:func:`vfc_pin.paper.run_paper`), the sweep studies
(:mod:`vfc_pin.paper.studies`), the notebooks and the benchmarks all build
their runs from here, so the experiment they describe is the same one:

- the bundled CICESE arm (:func:`vfc_pin.paper_arm`);
- the field (28) with y_c = (0.318, 0.318) m, r0 = 0.2 m, k0* = c0 = 0.1 m/s,
  μ = 20 m⁻², ε = 0.005 m³ (:data:`CIRCLE`);
- the robust VFC (11)–(12) with M̄ = diag(3.0, 0.2), K_r = 6.6 s⁻¹,
  ξ ∈ {0.025, 0.050, 0.080} s, T_s = 2.5 ms, or the exact controller (4) on
  the same plant (cancelling its friction too) as the reference of Remark 8;
- q(0) = (45°, 90°), q̇(0) = 0;
- a plant with viscous and Coulomb friction and torque limits (200, 15) N m,
  measured by encoders of 1 024 000 and 655 360 counts/rev with velocities by
  backward difference (:func:`plant_options`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._checks import positive_scalar, real
from ..control import InverseDynamicsVFC, RobustVFC
from ..exceptions import InputError
from ..fields import JointField, PaperCircle, task_to_joint
from ..result import SimulationResult
from ..robot import Robot, paper_arm
from ..simulate import simulate

#: constants of the field (28): y_c [m], r0 [m], k0* [m/s], μ [m⁻²], ε [m³], c0 [m/s]
CIRCLE: dict[str, Any] = {
    "center": (0.318, 0.318),
    "radius": 0.2,
    "k0": 0.1,
    "mu": 20.0,
    "eps": 0.005,
    "c0": 0.1,
}
#: M̄ of (11)–(12) [kg m²], the rounded-up diagonal of M(q)
MBAR = np.diag([3.0, 0.2])
#: K_r of (11)–(12) [1/s]
KR = 6.6
#: the three observer time constants ξ [s]
XIS = (0.025, 0.050, 0.080)
#: q(0) [deg] from the downward vertical; q̇(0) = 0
Q0_DEG = (45.0, 90.0)
#: T_s [s] (400 Hz)
SAMPLE_TIME = 0.0025
#: encoder counts per revolution of the shoulder and elbow motors
ENCODER_COUNTS = (1_024_000, 655_360)
#: simulated time of a run [s], as the paper's figures
DURATION = 20.0
#: the residual metrics leave out the samples before this time [s]
TRANSIENT = 10.0


def circle() -> PaperCircle:
    """The task field (28) with the paper's constants (:data:`CIRCLE`)."""
    return PaperCircle(**CIRCLE)


def joint_field(arm: Robot) -> JointField:
    """The field (28) mapped to the joint space of ``arm``: ϑ(q) = J(q)⁻¹ ν(y(q))."""
    return task_to_joint(circle(), arm)


def plant_options(**overrides: Any) -> dict[str, Any]:
    """Keywords of :func:`vfc_pin.simulate` for the paper's plant and measurement.

    Friction on, torque limits on, the paper's encoders, velocities by
    backward difference; ``overrides`` replace or add keywords (e.g.
    ``encoder_counts=(4096, 4096)``, ``noise_std=1e-4``).
    """
    return {
        "friction": True,
        "torque_limits": True,
        "encoder_counts": ENCODER_COUNTS,
        "velocity": "backward_difference",
        **overrides,
    }


def robust_controller(
    arm: Robot,
    xi: float = XIS[0],
    *,
    field: JointField | None = None,
    Kr: Any = KR,
    Mbar: Any = MBAR,
    torque_limits: Any = None,
    anti_windup: bool = True,
) -> RobustVFC:
    """The robust VFC (11)–(12) of the paper: M̄, K_r, T_s as in Sec. VI.

    Args:
        arm: the robot the controller drives (its torque limits by default).
        xi: observer time constant ξ [s].
        field: the joint field; default (28) mapped to ``arm``.
        Kr: K_r [1/s].
        Mbar: M̄ [kg m²].
        torque_limits: saturation [N m]; default ``arm.torque_limits``.
        anti_windup: feed the applied torque to the observer (Sec. V-C).
    """
    return RobustVFC(
        joint_field(arm) if field is None else field,
        Mbar=Mbar,
        Kr=Kr,
        xi=xi,
        sample_time=SAMPLE_TIME,
        torque_limits=arm.torque_limits if torque_limits is None else torque_limits,
        anti_windup=anti_windup,
    )


def exact_controller(arm: Robot, *, field: JointField | None = None, Kr: Any = KR) -> InverseDynamicsVFC:
    """The exact inverse-dynamics VFC (4) with ``arm`` as its model, friction included (Remark 8's reference).

    Args:
        arm: the model the controller cancels (on a mismatched plant, the nominal one).
        field: the joint field; default (28) mapped to ``arm``.
        Kr: K_r [1/s].
    """
    return InverseDynamicsVFC(
        joint_field(arm) if field is None else field,
        arm,
        Kr=Kr,
        sample_time=SAMPLE_TIME,
        torque_limits=arm.torque_limits,
        friction=True,
    )


def simulate_paper(
    plant: Robot, controller: Any, q0: Any = None, *, duration: float = DURATION, **overrides: Any
) -> SimulationResult:
    """:func:`vfc_pin.simulate` of ``controller`` on ``plant`` at T_s with :func:`plant_options`.

    Args:
        plant: the simulated robot.
        controller: any controller (usually :func:`robust_controller` or :func:`exact_controller`).
        q0: initial configuration [rad]; default :data:`Q0_DEG`. q̇(0) = 0.
        duration: simulated time [s].
        overrides: plant or measurement options replacing :func:`plant_options`'s.
    """
    q = np.deg2rad(Q0_DEG) if q0 is None else q0
    options = {"progress": False, **plant_options(**overrides)}  # (progress may be overridden too)
    return simulate(plant, controller, q, duration=duration, sample_time=SAMPLE_TIME, **options)


def paper_run(
    xi: float | None = XIS[0],
    q1_deg: float = Q0_DEG[0],
    q2_deg: float = Q0_DEG[1],
    payload: float = 0.0,
    duration: float = DURATION,
    Kr: float = KR,
    noise_std: float = 0.0,
    seed: int = 0,
    *,
    Mbar: Any = MBAR,
    plant: Robot | None = None,
    encoder_counts: Any = ENCODER_COUNTS,
    engine: str = "auto",
) -> SimulationResult:
    """One closed-loop run of the paper's experiment (module level, so sweeps can pickle it).

    The controller's model is a fresh :func:`vfc_pin.paper_arm` (so a run
    does not depend on what the process ran before); the plant is that arm,
    with ``payload`` at the tip, or ``plant``; the measurement is the paper's
    (:func:`plant_options`).

    Args:
        xi: observer time constant ξ [s] of the robust VFC (11)–(12); None
            runs the exact controller (4) instead.
        q1_deg: initial shoulder angle q1(0) [deg] from the downward vertical.
        q2_deg: initial elbow angle q2(0) [deg].
        payload: mass at the tip [kg] added to the *plant* only (0: none).
        duration: simulated time [s].
        Kr: velocity-loop gain K_r [1/s].
        noise_std: Gaussian noise on the measured positions [rad] (0: none).
        seed: seed of that noise.
        Mbar: M̄ [kg m²] of the robust VFC.
        plant: a plant other than the arm (e.g. ``arm.with_scaled_masses(2)``);
            not together with ``payload``.
        encoder_counts: counts per revolution of the encoders (None: exact positions).
        engine: the engine of :func:`vfc_pin.simulate` (``"mujoco"``: the plant in MuJoCo).

    Returns:
        The :class:`~vfc_pin.SimulationResult` (``summary()`` gives the metrics).

    Raises:
        InputError: ``payload`` and ``plant`` both given, ``payload`` < 0,
            text or NaN where a number belongs (and the checks of the
            controller and :func:`vfc_pin.simulate`).
    """
    payload = positive_scalar(payload, "payload", "kg", allow_zero=True)
    noise_std = positive_scalar(noise_std, "noise_std", "rad", allow_zero=True)
    q0 = np.deg2rad([real(q1_deg, "q1_deg", "deg"), real(q2_deg, "q2_deg", "deg")])
    arm = paper_arm()
    if plant is not None and payload > 0:
        raise InputError(
            f"payload ({payload} kg) and plant ({plant.name!r}) both given: add the payload to that plant",
            "payload",
        )
    if plant is None:
        plant = arm.with_payload(payload) if payload > 0 else arm
    ctrl = exact_controller(arm, Kr=Kr) if xi is None else robust_controller(arm, xi, Kr=Kr, Mbar=Mbar)
    return simulate_paper(
        plant,
        ctrl,
        q0,
        duration=duration,
        noise_std=noise_std if noise_std > 0 else None,
        seed=seed,
        encoder_counts=encoder_counts,
        engine=engine,
    )


__all__ = [
    "CIRCLE",
    "DURATION",
    "ENCODER_COUNTS",
    "KR",
    "MBAR",
    "Q0_DEG",
    "SAMPLE_TIME",
    "TRANSIENT",
    "XIS",
    "circle",
    "exact_controller",
    "joint_field",
    "paper_run",
    "plant_options",
    "robust_controller",
    "simulate_paper",
]
