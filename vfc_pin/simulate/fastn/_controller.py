"""The fastn engine's controllers: the field's mapping and the built-in laws, their arithmetic compiled."""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from ..._checks import FloatArray
from ...control.inverse_dynamics import InverseDynamicsVFC
from ...control.robust import PIVFC, RobustVFC
from ...fields.task_to_joint import TaskToJointField
from . import _kernels as kn


class _Fused:
    """A built-in controller on a ``TaskToJointField`` with its arithmetic compiled, for ``run_fastn``.

    Per sample it makes the reference's own calls: the Pinocchio pass of
    ``Robot.kinematics``, the task field's public ``velocity_and_jacobian``
    (any task field keeps its own body) and the null-space field's
    ``velocity_and_rate``; the mapping ϑ = J⁺ν + Nϑ_N, β and the law run in
    kernels (:mod:`._kernels`), which also saturate the torque at the plant's
    ``limits`` as the loop does. Every signal of a sample is a row of the
    buffer ``C``, so the loop records a sample with one copy; ``names`` and
    ``rows`` are the controller's ``internals()`` in it. :meth:`sync` writes
    the final state back into the controller, where the reference loop leaves it.
    """

    names: tuple[str, ...]
    rows: tuple[int, ...]

    def __init__(self, ctrl: Any, limits: FloatArray | None) -> None:
        f: TaskToJointField = ctrl.field
        self.ctrl, self.field, n = ctrl, f, ctrl.nv
        self.kinematics = f._arm.kinematics
        self.task = f.field.velocity_and_jacobian
        self.nullspace = None if f.nullspace is None else f.nullspace.velocity_and_rate
        C = self.C = np.zeros((kn.C_ROWS, n))
        C[kn.C_LIM] = np.inf if ctrl.torque_limits is None else ctrl.torque_limits
        C[kn.C_PLIM] = np.inf if limits is None else limits
        self.field_opts = [f.damping, f.nullspace is not None, f.sigma_min, f.singular_damping]
        self.zero = np.zeros(n)
        self.code = 0
        self.stepped = False

    def _field_inputs(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, ...]:
        """(J, J̇, ν, Dν, ϑ_N, β_N) at the measured (q, v): the calls the reference mapping makes."""
        y, J, Jd = self.kinematics(q, v)
        nu, Dnu = self.task(y)
        if self.nullspace is None:
            return J, Jd, nu, Dnu, self.zero, self.zero
        tn, bn = self.nullspace(q, v)
        return J, Jd, nu, Dnu, tn, bn

    def _sync_common(self) -> None:
        c, C = self.ctrl, self.C
        c.tau_command, c.tau, c.desired_velocity = (
            C[kn.C_TAUC].copy(),
            C[kn.C_TAU].copy(),
            C[kn.C_THETA].copy(),
        )
        c.e_r, c.beta = C[kn.C_ER].copy(), C[kn.C_BETA].copy()
        self.field.last_singular = bool(self.code & 1)


class FusedObserver(_Fused):
    """RobustVFC (11)–(12) or PIVFC (13)–(15) with a constant M̄, saturation and anti-windup in one kernel.

    φ̄'s ``nonLinearEffects`` on the model estimate is called as the reference calls it.
    """

    def __init__(self, ctrl: RobustVFC | PIVFC, limits: FloatArray | None) -> None:
        super().__init__(ctrl, limits)
        n, C = ctrl.nv, self.C
        me = ctrl.model_estimate
        self.phi = None if me is None else (pin.nonLinearEffects, me.model, me.data)
        self.pi_form = isinstance(ctrl, PIVFC)
        C[kn.C_STATE] = ctrl.integral if isinstance(ctrl, PIVFC) else ctrl.w
        C[kn.C_Z] = ctrl.z_arw
        K = self.K = np.zeros((7, n, n))
        K[kn.K_MBAR], K[kn.K_KR] = ctrl.Mbar, ctrl.Kr
        if ctrl.arw_gain is not None:
            K[kn.K_G] = ctrl.arw_gain
        assert ctrl._Mbar_inv is not None  # constant M̄ (unsupported() checks)
        K[kn.K_MINV] = ctrl._Mbar_inv
        if isinstance(ctrl, PIVFC):
            K[kn.K_KP], K[kn.K_KI], K[kn.K_KRINV] = ctrl.K_P, ctrl.K_I, ctrl._Kr_inv
        law = [self.pi_form, ctrl.xi, ctrl.sample_time, ctrl.arw_gain is not None]
        law += [ctrl.torque_limits is not None, ctrl.anti_windup]
        self.opts = np.array(self.field_opts + law, dtype=float)
        self.names = ("e_r", "beta", "eta_bar", "integral" if self.pi_form else "w")
        self.rows = (kn.C_ER, kn.C_BETA, kn.C_ETA, kn.C_STATE)
        if ctrl.arw_gain is not None:
            self.names, self.rows = self.names + ("z_arw",), self.rows + (kn.C_Z,)

    def step(self, q: FloatArray, v: FloatArray) -> int:
        """One sample into the buffer; returns the kernel's code (1: J singular, + 2: a non-finite torque)."""
        J, Jd, nu, Dnu, tn, bn = self._field_inputs(q, v)
        if self.phi is not None:
            nle, model, data = self.phi
            self.C[kn.C_PHI] = nle(model, data, q, v)
        self.code = code = kn.observer_law(J, Jd, nu, Dnu, v, tn, bn, self.opts, self.C, self.K)
        self.stepped = True
        return code

    def sync(self) -> None:
        """Write the state the reference's ``step`` would have left into the controller."""
        c, C = self.ctrl, self.C
        if self.pi_form:
            c.integral = C[kn.C_STATE].copy()
        else:
            c.w = C[kn.C_STATE].copy()
        c.z_arw = C[kn.C_Z].copy()
        if self.stepped:
            self._sync_common()
            c.eta_bar = C[kn.C_ETA].copy()
            c.phi_bar = C[kn.C_PHI].copy() if self.phi is not None else c._zero


class FusedExact(_Fused):
    """InverseDynamicsVFC (4): τ = RNEA(q, v, β + K_r e_r) + the model's friction, in two kernels.

    The RNEA on the controller's model is called between them, as the reference calls it.
    """

    def __init__(self, ctrl: InverseDynamicsVFC, limits: FloatArray | None) -> None:
        super().__init__(ctrl, limits)
        r = ctrl.robot
        self.rnea = (pin.rnea, r.model, r.data)
        self.C[kn.C_FV], self.C[kn.C_FC] = r.viscous_friction, r.coulomb_friction
        self.Kr = np.array(ctrl.Kr, dtype=float)
        model = {None: 0.0, "coulomb": 1.0, "smooth": 2.0}[ctrl.friction_model]
        self.opts = np.array(
            [*self.field_opts, model, 1.0 / ctrl.coulomb_width, ctrl.torque_limits is not None]
        )
        self.names, self.rows = ("e_r", "beta"), (kn.C_ER, kn.C_BETA)

    def step(self, q: FloatArray, v: FloatArray) -> int:
        """One sample into the buffer; returns the kernels' code (1: J singular, + 2: a non-finite torque)."""
        C = self.C
        J, Jd, nu, Dnu, tn, bn = self._field_inputs(q, v)
        code = kn.exact_acceleration(J, Jd, nu, Dnu, v, tn, bn, self.opts, C, self.Kr)
        rnea, model, data = self.rnea
        self.code = code = code + kn.exact_torque(C, rnea(model, data, q, v, C[kn.C_ACC]), v, self.opts)
        self.stepped = True
        return code

    def sync(self) -> None:
        """Write the signals of the last step into the controller (the law is static)."""
        if self.stepped:
            self._sync_common()


def fused(ctrl: Any, limits: FloatArray | None) -> FusedObserver | FusedExact:
    """The compiled stand-in of a controller that ``fastn.unsupported`` accepts."""
    if isinstance(ctrl, InverseDynamicsVFC):
        return FusedExact(ctrl, limits)
    return FusedObserver(ctrl, limits)
