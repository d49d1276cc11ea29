"""The ``"fastn"`` engine: the reference loop for n-joint arms, with the arithmetic compiled by numba.

On a 6- or 7-joint arm at 1 kHz, NumPy's per-call cost on (6,) and (7,)
arrays and the interpreter take more than 80 % of a reference-loop sample,
Pinocchio's own arithmetic about 11 % (``benchmarks/sample_instructions.py``).
This engine keeps every Pinocchio call, the sensors and the loop's records and
divergence rules (:func:`~vfc_pin.simulate.loop.run_reference`), and replaces
the NumPy arithmetic around those calls by compiled kernels
(``_kernels.py``):

- the controller (``_controller.py``): ``RobustVFC`` or ``PIVFC`` with a
  constant M̄, or ``InverseDynamicsVFC``, on a ``TaskToJointField`` — the
  mapping ϑ = J⁺ν + Nϑ_N with its exact β, the law, saturation and
  anti-windup in one kernel (the exact law in two, around its RNEA). The
  task field ν, Dν and the null-space field are called through their
  public methods, so any of them, built-in or the user's, keeps its own
  body;
- the plant (``_plant.fused_advancer``): the stick-slip scheme of
  :mod:`~vfc_pin.simulate.stick_slip` (or plain RK4/ETDRK4 without Coulomb
  friction), its stages fused between Pinocchio's ABA calls.

It is a second implementation for speed, so it is confined here and kept
honest as ``fast2`` is:

- it runs only the exact built-in types it copies (:func:`unsupported`); any
  subclass — a user's law — runs the reference loop with its own maths;
- the kernels follow the reference's order of operations; the plant's
  stages give the same bits (``tests/simulate/test_fastn.py`` checks
  ``advance`` for bitwise equality on stick, slip and stops), and whole runs
  agree with the reference loop to rounding (the mapping's inverses are
  written as loops);
- after a run the controller holds the state the reference loop leaves.

``simulate(..., engine="auto")`` picks it when it can run and ``fast2``
cannot; ``engine="fastn"`` asks for it and raises an error saying why when it
cannot. numba compiles the kernels on first use and caches them on disk
(``__pycache__``), so only the first run on a machine pays the compile time.
"""

from __future__ import annotations

from typing import Any

from ..._checks import FloatArray
from ...control.base import Controller
from ...control.inverse_dynamics import InverseDynamicsVFC
from ...control.robust import PIVFC, RobustVFC
from ...fields.task_to_joint import TaskToJointField
from ...robot import Robot
from ..loop import Trace
from ..plant import Plant
from ..sensors import Sensors

__all__ = ["run_fastn", "unsupported"]


def unsupported(
    plant: Robot,
    controller: Controller,
    sensors: Sensors,
    model: Plant,
    *,
    disturbance: Any = None,
    actuator_lag: Any = None,
) -> str | None:
    """Why this engine cannot run the loop, or None if it can (exact types only; see the module)."""
    if disturbance is not None or actuator_lag is not None:
        return "a disturbance or an actuator lag runs on the reference loop only"
    if type(plant) is not Robot or plant.nq != plant.nv:
        return "the plant is not a vfc_pin.Robot (exact type) whose configuration is a vector space (nq = nv)"
    if model.smooth:
        return "friction='smooth' (the tanh model, kept for validation) runs on the reference loop only"
    if type(controller) not in (RobustVFC, PIVFC, InverseDynamicsVFC):
        return (
            f"the controller is a {type(controller).__name__}; the engine copies only RobustVFC, PIVFC "
            "and InverseDynamicsVFC themselves (a subclass runs the reference loop, with its own law)"
        )
    f = controller.field
    if type(f) is not TaskToJointField or type(f.robot) is not Robot:
        return f"the field is a {type(f).__name__}, not a TaskToJointField on an exact vfc_pin.Robot"
    if isinstance(controller, InverseDynamicsVFC):
        if type(controller.robot) is not Robot:
            return "the inverse-dynamics model is not an exact vfc_pin.Robot"
    else:
        assert isinstance(controller, (RobustVFC, PIVFC))
        if controller.Mbar_fn is not None:
            return "M̄ is a callable M̄(q)"
        me = controller.model_estimate
        if me is not None and type(me) is not Robot:
            return "the model estimate is not an exact vfc_pin.Robot"
    if not sensors.vector_space:
        return "the configuration is not a vector space"
    return _numba_missing()


def _numba_missing() -> str | None:
    """Why numba cannot be used (not installed, or its import fails), or None; imported once per process."""
    try:
        import numba  # noqa: F401
    except Exception as exc:  # an ImportError, or a broken install's own error
        return f"numba cannot be imported ({type(exc).__name__}: {exc}; pip install numba)"
    return None


def run_fastn(
    controller: Controller,
    model: Plant,
    sensors: Sensors,
    q: FloatArray,
    v: FloatArray,
    q_meas: FloatArray,
    v_meas: FloatArray,
    N: int,
    Ts: float,
    limits: FloatArray | None,
    divergence_speed: float,
    bar: Any,
) -> Trace:
    """:func:`~vfc_pin.simulate.loop.run_reference` with the compiled controller and plant (see the module).

    The controller is left in the state the reference loop leaves it, also
    when the user's code (a task or null-space field) raises.
    """
    from ._controller import fused
    from ._loop import run_fastn as run
    from ._plant import fused_advancer

    ctrl = fused(controller, limits)
    try:
        return run(ctrl, fused_advancer(model), sensors, q, v, q_meas, v_meas, N, Ts, divergence_speed, bar)
    finally:
        ctrl.sync()
