"""The friction a model-based law cancels: the simulator's two models, as a controller's feedforward.

``friction=True`` (or ``"coulomb"``) cancels the stick-slip plant of
``simulate(friction=True)``; ``friction="smooth"`` cancels ``friction="smooth"``'s
F_v v + F_c tanh(v / v_s) (:func:`~vfc_pin.robot.smooth_friction`). One body
for every controller that cancels friction (the exact VFC (4), the passive
VFC, the computed-torque tracker).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .._checks import FloatArray
from .._compiled import law
from ..exceptions import InputError
from ..robot import smooth_friction

if TYPE_CHECKING:
    from ..robot import Robot


def friction_option(friction: Any) -> str | None:
    """The model a controller's ``friction`` argument names: None, "coulomb" (True) or "smooth"."""
    if isinstance(friction, (bool, np.bool_)):
        return "coulomb" if friction else None
    if friction is None or friction in ("coulomb", "smooth"):
        return friction  # type: ignore[no-any-return]
    raise InputError(f"friction must be False, True, 'coulomb' or 'smooth', got {friction!r}", "friction")


@law
def coulomb_compensation(v: FloatArray, a: FloatArray, Fv: FloatArray, Fc: FloatArray) -> FloatArray:
    """F_v v + F_c s [N m]: s = sign(v) where v != 0, else sign(a), the commanded acceleration's.

    The friction of the stick-slip plant (``simulate(friction=True)``) as an
    exact law cancels it: sliding, τ_f = F_v v + F_c sign(v); at rest, the
    friction the joint will meet once it moves as commanded (the plant then
    breaks away with q̈ = a exactly; where a_i = 0 it stays, as commanded).
    A compensation with tanh(v / v_s) gives nothing at rest, and there a
    stick-slip plant stays stuck whenever the law's torque is below F_c.
    The one (compiled) body; float (nv,) arrays in, a new (nv,) array out.
    """
    out = np.empty(v.shape[0])
    for i in range(v.shape[0]):
        s = np.sign(v[i]) if v[i] != 0.0 else np.sign(a[i])
        out[i] = Fv[i] * v[i] + Fc[i] * s
    return out


#: the codes of the friction models a law cancels, for the compiled bodies
FRICTION_CODES = {None: 0, "coulomb": 1, "smooth": 2}


@law
def compensation(model: int, v: FloatArray, a: FloatArray, Fv: FloatArray, Fc: FloatArray, ivs: float) -> Any:
    """The torque [N m] that cancels friction model ``model`` (:data:`FRICTION_CODES`), a new (nv,) array."""
    if model == 1:
        return coulomb_compensation(v, a, Fv, Fc)
    if model == 2:
        return smooth_friction(v, Fv, Fc, ivs)
    return np.zeros(v.shape[0])


def friction_compensation(model: str | None, robot: Robot, v: FloatArray, a: FloatArray, width: float) -> Any:
    """The torque [N m] that cancels ``model``'s friction of ``robot`` at speed v [rad/s].

    ``a`` [rad/s²] is the acceleration the law commands (the direction a joint
    at rest will take), ``width`` the smooth model's v_s [rad/s]; 0 without friction.
    """
    if model is None:
        return 0.0
    return compensation(
        FRICTION_CODES[model], v, a, robot.viscous_friction, robot.coulomb_friction, 1.0 / width
    )
