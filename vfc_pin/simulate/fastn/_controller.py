"""The fastn engine's controller: RobustVFC or PIVFC, the field's mapping and the law in one kernel."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..._checks import FloatArray
from ...control.robust import PIVFC, RobustVFC
from ...fields.task_to_joint import TaskToJointField
from . import _kernels as kn


class FusedObserver:
    """A RobustVFC or PIVFC with its arithmetic compiled, for :func:`~._loop.run_fastn`.

    Per sample it makes the reference's own calls: the Pinocchio pass of
    ``Robot.kinematics``, the task field's public ``velocity_and_jacobian``
    (any task field keeps its own body), the null-space field's
    ``velocity_and_rate`` and φ̄'s ``nonLinearEffects``; the mapping ϑ = J⁺ν +
    Nϑ_N, β and the law (11)–(12) or (13)–(15) with saturation and
    anti-windup run in :func:`~._kernels.observer_law`, which also saturates
    the torque at the plant's ``limits`` as the loop does. Every signal of a
    sample is a row of the buffer ``C`` (rows named in :mod:`._kernels`), so
    the loop records a sample with one copy; :meth:`sync` writes the final
    state back into the controller, where the reference loop would leave it.
    """

    def __init__(self, ctrl: RobustVFC | PIVFC, limits: FloatArray | None) -> None:
        f: TaskToJointField = ctrl.field  # type: ignore[assignment]
        self.ctrl, self.field, self.nv = ctrl, f, ctrl.nv
        n = ctrl.nv
        self.kinematics = f._arm.kinematics
        self.task = f.field.velocity_and_jacobian
        self.nullspace = None if f.nullspace is None else f.nullspace.velocity_and_rate
        me = ctrl.model_estimate
        self.phi = None if me is None else (pin.nonLinearEffects, me.model, me.data)
        self.pi_form = isinstance(ctrl, PIVFC)
        plant_limits, limits = limits, ctrl.torque_limits
        C = np.zeros((kn.C_ROWS, n))
        C[kn.C_STATE] = ctrl.integral if self.pi_form else ctrl.w  # type: ignore[union-attr]
        C[kn.C_Z] = ctrl.z_arw
        C[kn.C_LIM] = np.inf if limits is None else limits
        C[kn.C_PLIM] = np.inf if plant_limits is None else plant_limits
        K = np.zeros((7, n, n))
        K[kn.K_MBAR], K[kn.K_KR] = ctrl.Mbar, ctrl.Kr
        if ctrl.arw_gain is not None:
            K[kn.K_G] = ctrl.arw_gain
        assert ctrl._Mbar_inv is not None  # constant M̄ (unsupported() checks)
        K[kn.K_MINV] = ctrl._Mbar_inv
        if isinstance(ctrl, PIVFC):
            K[kn.K_KP], K[kn.K_KI], K[kn.K_KRINV] = ctrl.K_P, ctrl.K_I, ctrl._Kr_inv
        self.C, self.K = C, K
        self.opts = np.array(
            [
                f.damping,
                f.nullspace is not None,
                f.sigma_min,
                f.singular_damping,
                self.pi_form,
                ctrl.xi,
                ctrl.sample_time,
                ctrl.arw_gain is not None,
                limits is not None,
                ctrl.anti_windup,
            ],
            dtype=float,
        )
        self.zero = np.zeros(n)
        self.code = 0
        self.stepped = False
        self.names: tuple[str, ...] = ("e_r", "beta", "eta_bar", "integral" if self.pi_form else "w")
        self.rows: tuple[int, ...] = (kn.C_ER, kn.C_BETA, kn.C_ETA, kn.C_STATE)
        if ctrl.arw_gain is not None:
            self.names, self.rows = self.names + ("z_arw",), self.rows + (kn.C_Z,)

    def step(self, q: FloatArray, v: FloatArray) -> int:
        """One sample into the buffer; returns the kernel's code (1: J singular, + 2: a non-finite torque)."""
        C = self.C
        y, J, Jd = self.kinematics(q, v)
        nu, Dnu = self.task(y)
        if self.nullspace is None:
            tn = bn = self.zero
        else:
            tn, bn = self.nullspace(q, v)
        if self.phi is not None:
            nle, model, data = self.phi
            C[kn.C_PHI] = nle(model, data, q, v)
        self.code = code = kn.observer_law(J, Jd, nu, Dnu, v, tn, bn, self.opts, C, self.K)
        self.stepped = True
        return code

    def sync(self) -> None:
        """Write the state the reference's ``step`` would have left into the controller."""
        c, C = self.ctrl, self.C
        if self.pi_form:
            c.integral = C[kn.C_STATE].copy()  # type: ignore[union-attr]
        else:
            c.w = C[kn.C_STATE].copy()  # type: ignore[union-attr]
        c.z_arw = C[kn.C_Z].copy()
        if not self.stepped:
            return
        c.tau_command, c.tau, c.desired_velocity = (
            C[kn.C_TAUC].copy(),
            C[kn.C_TAU].copy(),
            C[kn.C_THETA].copy(),
        )
        c.e_r, c.beta, c.eta_bar = C[kn.C_ER].copy(), C[kn.C_BETA].copy(), C[kn.C_ETA].copy()
        c.phi_bar = C[kn.C_PHI].copy() if self.phi is not None else c._zero
        self.field.last_singular = bool(self.code & 1)
