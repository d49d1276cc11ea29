"""The ``"fastn"`` engine: the closed loop of the compiled laws, for any arm.

Every law of the package has one body, compiled by numba
(:mod:`vfc_pin._compiled`): the class's public method calls it, and so
does this loop, and both engines integrate the plant with the same advancer
(:func:`~vfc_pin.simulate.stick_slip.coulomb_advancer`, compiled stages
between Pinocchio's calls). What this loop leaves out is everything around
the controller's body that a reference sample pays for: the input checks and
attribute copies of ``step`` (the law runs on its
:meth:`~vfc_pin.control.Controller.kernel`'s buffer, recorded with one copy
per sample).

It runs what the public protocol allows, and nothing else:

- the controller's law through ``controller.kernel()``: the built-ins return
  one, a subclass that overrides ``step``, ``reset`` or ``internals`` does not
  (it runs the reference loop with its own law), and so does any
  controller of a user's;
- the field through its public ``velocity_and_rate``: any joint field, built-in
  or the user's, is evaluated with its own body (the built-ins' bodies are
  compiled; a user's Python field runs as Python, the rest of the sample
  stays compiled).

``simulate(..., engine="auto")`` picks it when it can run; ``engine="fastn"``
asks for it and raises an error saying why when it cannot. numba compiles on
first use and caches on disk, so only the first run on a machine pays the
compile time.
"""

from __future__ import annotations

from typing import Any

from ..._checks import FloatArray
from ...control.base import Controller, Kernel
from ..loop import Trace
from ..plant import Plant
from ..sensors import Sensors

__all__ = ["run_fastn", "unsupported"]


def unsupported(controller: Controller) -> str | None:
    """Why this engine cannot run the loop, or None if it can (the public protocol only; see the module)."""
    why = _numba_missing()
    if why is not None:
        return why
    if controller.kernel() is None:
        return (
            f"the controller {type(controller).__name__} has no compiled kernel (its kernel() is None: "
            "a controller of your own, or a subclass that overrides step, reset or internals, runs the "
            "reference loop with its own law)"
        )
    return None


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
    disturbance: Any = None,
    lag: Any = None,
) -> Trace:
    """:func:`~vfc_pin.simulate.loop.run_reference` on the controller's kernel and the fused plant.

    The controller is left in the state the reference loop leaves it, also
    when the user's code (a field) raises.
    """
    from ._loop import run_fastn as run

    kernel: Kernel | None = controller.kernel()
    assert kernel is not None  # unsupported() checked
    try:
        return run(
            kernel,
            model.advancer(),
            sensors,
            q,
            v,
            q_meas,
            v_meas,
            N,
            Ts,
            limits,
            divergence_speed,
            bar,
            disturbance,
            lag,
        )
    finally:
        kernel.sync()
