"""Why velocity fields: timed-trajectory tracking against VFC on the paper's circle (``vfc-pin compare``).

The paper's first argument for VFC (Sec. I) is *radial reduction*: a
controller that tracks a timed trajectory and falls behind (under saturation,
a payload, a push) tries to catch up and leaves the contour, so the path it
traces on a circle shrinks inside the desired one; a velocity field trades
time keeping for staying on the contour. This study runs seven controllers on
the paper's arm and plant (:func:`vfc_pin.paper.setup.plant_options`:
friction, encoders, backward-difference velocities) around the same circle
(28) at the same nominal speed c0 = 0.1 m/s, from the same start on the
circle, under the same conditions:

- ``vfc_exact``: the exact VFC (4) (:func:`~vfc_pin.paper.setup.exact_controller`);
- ``vfc_robust``: the robust VFC (11)–(12), ξ = 25 ms (:func:`~vfc_pin.paper.setup.robust_controller`);
- ``vfc_passive``: the passive VFC of Li and Horowitz (:class:`~vfc_pin.control.PassiveVFC`) on the
  exact model, friction cancelled, Ē = 1 J, m_f = 1 kg m², γ = K_r;
- ``computed_torque``: :class:`~vfc_pin.control.ComputedTorqueTracker` on the
  exact (nominal) model, friction cancelled, the counterpart of ``vfc_exact``;
- ``pid``: :class:`~vfc_pin.control.PIDTracker` with the same M̄, K_r and ξ as
  ``vfc_robust`` and no model of g or C, its counterpart;
- ``computed_torque_retimed`` and ``pid_retimed``: the same two trackers on a
  clock re-timed from the state, ṡ = 1/(1 + (|e_y|/e₀)²), e₀ = 5 mm
  (:data:`RETIME_E0`; the trackers' ``retime`` option): the reference waits
  for the arm when it falls behind. They are the baseline a fair comparison
  needs: they separate what the fixed clock does from what tracking does.

The trackers follow the :class:`~vfc_pin.control.CircleTrajectory` y_d(t)
that starts where the arm starts and runs at c0. Their position gain
K_ϑ = 4 k0* r0² / ε = 3.2 s⁻¹ is the field's own normal gain near the circle
(linearising (28): the normal speed is k0* |f| ‖∇f‖ / (|f| ‖∇f‖ + ε) ≈
(4 k0* r0² / ε) × the radial offset), so both kinds pull back onto the
contour alike; K_r = 6.6 s⁻¹ (and γ = K_r for the passive VFC) for all.

Conditions (:func:`conditions`): ``nominal``; ``torque_limit`` (the
shoulder limited to 45.8 N m, below the ≈ 46.4 N m peak that a nominal lap
needs, so that a part of the lap cannot be flown at c0, but 0.06 N m above
the 45.74 N m that holding the shoulder on the climb needs, g₁ + F_c,
:func:`holding_torque`: the arm can climb, slowly); ``torque_limit_infeasible``
(45 N m, below that holding torque: a controller that stays on the circle
stalls on the climb, and radial error alone would reward it); ``payload``
(0.5 kg at the tip of the plant only); ``push`` (a torque pulse,
:class:`TorquePulse`); ``all`` (the feasible limit, the payload and the push).
The metrics (:func:`path_metrics`) are the radial error ρ − r0
(ρ = |y − y_c|), beside the fraction of samples saturated and the laps
completed (radial error rewards stalling, so these stand beside it), the time
lag behind the nominal clock, the first lap's time and its path-length error.

The study's setup (the reference, the conditions, the controllers) is in
:mod:`.conditions`, the metrics and findings in :mod:`.metrics`, the runs, the
files and ``vfc-pin compare`` in :mod:`.study`, the figures in :mod:`.figures`.
"""

from ...control import CircleTrajectory
from .conditions import (
    CONTROLLERS,
    INFEASIBLE_LIMITS,
    K_THETA,
    PASSIVE_ENERGY,
    PAYLOAD,
    PUSH_DECELERATION,
    PUSH_TIME,
    PUSH_WIDTH,
    RETIME_E0,
    TIGHT_LIMITS,
    Condition,
    TorquePulse,
    circle_configurations,
    conditions,
    holding_torque,
    make_controller,
    push_torque,
    reference,
    start_configuration,
)
from .figures import LABELS, errors_figure, paths_figure
from .metrics import CUT, SHRINK, findings, path_metrics, unwrapped_angle
from .study import DURATION, Comparison, ComparisonRun, compare_study, register_cli, run_one, write_outputs

__all__ = [
    "CONTROLLERS",
    "CUT",
    "CircleTrajectory",
    "Comparison",
    "ComparisonRun",
    "Condition",
    "DURATION",
    "INFEASIBLE_LIMITS",
    "K_THETA",
    "LABELS",
    "PASSIVE_ENERGY",
    "PAYLOAD",
    "PUSH_DECELERATION",
    "PUSH_TIME",
    "PUSH_WIDTH",
    "RETIME_E0",
    "SHRINK",
    "TIGHT_LIMITS",
    "TorquePulse",
    "circle_configurations",
    "compare_study",
    "conditions",
    "errors_figure",
    "findings",
    "holding_torque",
    "make_controller",
    "path_metrics",
    "paths_figure",
    "push_torque",
    "reference",
    "register_cli",
    "run_one",
    "start_configuration",
    "unwrapped_angle",
    "write_outputs",
]
