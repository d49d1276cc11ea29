"""The robust PI/observer VFC (11)–(12) and its PI form (13)–(15)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from .._checks import FloatArray, gain_matrix, positive_scalar
from ..exceptions import InputError
from ..fields.base import JointField
from .base import Controller

if TYPE_CHECKING:
    from ..robot import Robot

MbarLike = Any  # constant SPD matrix (scalar, (n,) diagonal, (n, n)) or callable q -> (n, n)


class _ObserverVFC(Controller):
    """Shared parts of RobustVFC and PIVFC: M̄, K_r, ξ, φ̄, saturation and ARW."""

    def __init__(
        self,
        field: JointField,
        Mbar: MbarLike,
        Kr: Any,
        xi: float,
        sample_time: float,
        torque_limits: Any = None,
        model_estimate: Robot | None = None,
        arw_gain: Any = None,
        anti_windup: bool = True,
    ) -> None:
        if sample_time is None:
            raise InputError("sample_time must be given [s], got None", "sample_time")
        super().__init__(field, sample_time, torque_limits)
        n = self.nv
        self.Kr = gain_matrix(Kr, n, "Kr")
        self.xi = positive_scalar(xi, "xi", "s")
        self._Mbar_fn: Callable[[FloatArray], Any] | None = None
        if callable(Mbar):
            self._Mbar_fn = Mbar
            self.Mbar: FloatArray = np.eye(n)
            self._Mbar_inv: FloatArray = np.eye(n)
            self._Mbar_checked = False
        else:
            self.Mbar = gain_matrix(Mbar, n, "Mbar")
            self._Mbar_inv = np.asarray(np.linalg.inv(self.Mbar), dtype=float)
        if model_estimate is not None and (model_estimate.nq, model_estimate.nv) != (self.nq, self.nv):
            raise InputError(
                f"model_estimate has (nq, nv) = ({model_estimate.nq}, {model_estimate.nv}), "
                f"expected ({self.nq}, {self.nv})",
                "model_estimate",
            )
        self.model_estimate = model_estimate
        self.arw_gain = None if arw_gain is None else gain_matrix(arw_gain, n, "arw_gain")
        if self.arw_gain is not None and self.torque_limits is None:
            raise InputError("arw_gain needs torque_limits (it acts on τ_sat − τ_c)", "arw_gain")
        self.anti_windup = bool(anti_windup)
        self._zero = np.zeros(n)
        self.z_arw = np.zeros(n)  # ∫(τ_sat − τ_c) of Sec. V-C
        self.phi_bar = np.zeros(n)

    def _mbar(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        if self._Mbar_fn is None:
            return self.Mbar, self._Mbar_inv
        M = np.asarray(self._Mbar_fn(q), dtype=float)
        if not self._Mbar_checked:
            M = gain_matrix(M, self.nv, "Mbar(q)")
            self._Mbar_checked = True
        self.Mbar = M
        return M, np.linalg.inv(M)

    def _phi_bar(self, q: FloatArray, v: FloatArray) -> FloatArray:
        """φ̄ = ḡ(q) + C̄(q, v) v from the model estimate, or 0 (the paper's analysis)."""
        if self.model_estimate is None:
            return self._zero
        r = self.model_estimate
        return np.array(pin.nonLinearEffects(r.model, r.data, q, v))

    def _finish(self, tau_pi: FloatArray, Mbinv: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Add the G_ARW term, saturate, and return (τ, correction M̄⁻¹(τ_obs − τ_pi)) for the observer."""
        tau_c = tau_pi if self.arw_gain is None else tau_pi + self.arw_gain @ self.z_arw
        tau = self._saturate(tau_c)
        if self.arw_gain is not None:
            self.z_arw = self.z_arw + self.sample_time * (tau - tau_c)
        if self.anti_windup and self.torque_limits is not None:
            # The observer sees the applied torque: built-in anti-reset windup (Sec. V-C).
            return tau, Mbinv @ (tau - tau_c)
        return tau, self._zero

    def _common_reset(self) -> None:
        self.z_arw = np.zeros(self.nv)
        if self._Mbar_fn is not None:
            self._Mbar_checked = False


class RobustVFC(_ObserverVFC):
    """Implements (11)–(12): τ = φ̄ + M̄(β + η̄ + K_r e_r), the robust PI/observer VFC.

    The modelling-error estimator (12), sampled by explicit Euler:
    η̄ = (w + e_r)/ξ, ẇ = −β + M̄⁻¹(τ − φ̄) − η̄, w(0) = −e_r(0) (η̄(0) = 0).
    Substituting τ gives ẇ = K_r e_r: the PI form (13)–(15). With
    ``torque_limits`` the *applied* (saturated) torque drives the observer,
    ẇ = K_r e_r + M̄⁻¹(τ_sat − τ_c): the built-in anti-reset windup of
    Sec. V-C (set ``anti_windup=False`` to feed the commanded torque instead).
    ``arw_gain`` adds the explicit term G_ARW ∫(τ_sat − τ_c) of Sec. V-C.

    The Euler observer converges to the continuous law as T_s → 0; its fast
    mode is stable for ξ > T_s λ_max(M⁻¹M̄)/2 (:func:`vfc_pin.tuning.min_xi`).

    Args:
        field: joint-space field ϑ (e.g. ``task_to_joint(PaperCircle(), arm)``).
        Mbar: M̄ [kg m²], constant SPD (scalar, (n,) diagonal, (n, n)) or callable q -> (n, n).
        Kr: K_r [1/s], positive definite.
        xi: ξ [s] > 0, the observer's time constant (ξ⁻¹ is its gain).
        sample_time: T_s [s].
        torque_limits: optional (nv,) saturation [N m].
        model_estimate: optional Robot whose g and C give φ̄ (default φ̄ = 0).
        arw_gain: optional G_ARW, (nv, nv) (needs torque_limits).
        anti_windup: feed the applied torque to the observer (default True).
    """

    def __init__(
        self,
        field: JointField,
        Mbar: MbarLike,
        Kr: Any = 6.6,
        xi: float = 0.025,
        sample_time: float = 0.0025,
        torque_limits: Any = None,
        model_estimate: Robot | None = None,
        arw_gain: Any = None,
        anti_windup: bool = True,
    ) -> None:
        """Check every gain (see the class docstring)."""
        super().__init__(
            field, Mbar, Kr, xi, sample_time, torque_limits, model_estimate, arw_gain, anti_windup
        )
        self.w = np.zeros(self.nv)
        self.eta_bar = np.zeros(self.nv)

    def _reset(self, q: FloatArray, v: FloatArray) -> None:
        theta = self.field._velocity(q)
        self.w = -(theta - v)  # w(0) = −e_r(0): η̄(0) = 0
        self.eta_bar = np.zeros(self.nv)
        self._common_reset()

    def _step(self, q: FloatArray, v: FloatArray) -> FloatArray:
        theta, beta = self.field.velocity_and_rate(q, v)
        e_r = theta - v
        Mb, Mbinv = self._mbar(q)
        phi = self._phi_bar(q, v)
        eta = (self.w + e_r) / self.xi
        tau_pi = phi + Mb @ (beta + eta + self.Kr @ e_r)
        tau, corr = self._finish(tau_pi, Mbinv)
        self.desired_velocity, self.beta, self.e_r, self.eta_bar, self.phi_bar = theta, beta, e_r, eta, phi
        # ẇ = −β + M̄⁻¹(τ_obs − φ̄) − η̄ = K_r e_r + M̄⁻¹(τ_obs − τ_pi)
        self.w = self.w + self.sample_time * (self.Kr @ e_r + corr)
        return tau

    def internals(self) -> dict[str, FloatArray]:
        """e_r, β, η̄ and the observer state w after the last step."""
        return {"e_r": self.e_r, "beta": self.beta, "eta_bar": self.eta_bar, "w": self.w}

    def __repr__(self) -> str:
        """Gains and field."""
        return (
            f"RobustVFC(Mbar={np.round(self.Mbar, 6).tolist()}, Kr={self.Kr.diagonal().tolist()}, "
            f"xi={self.xi:g}, sample_time={self.sample_time:g}, field={self.field!r})"
        )


class PIVFC(_ObserverVFC):
    """The same controller in the PI form (13)–(15): τ = P(q, q̇) + M̄ F_PI(e_r).

    P = M̄β + φ̄ (14), F_PI = K_P e_r + K_I ∫e_r with K_P = I/ξ + K_r,
    K_I = K_r/ξ (15). The integrator starts at ∫e_r(0) = −K_r⁻¹ e_r(0), which
    makes it identical to :class:`RobustVFC` (w = K_r ∫e_r); with
    ``anti_windup`` the integrator also takes K_r⁻¹M̄⁻¹(τ_sat − τ_c), the same
    built-in anti-windup. Sampled by explicit Euler, as RobustVFC.
    """

    def __init__(
        self,
        field: JointField,
        Mbar: MbarLike,
        Kr: Any = 6.6,
        xi: float = 0.025,
        sample_time: float = 0.0025,
        torque_limits: Any = None,
        model_estimate: Robot | None = None,
        arw_gain: Any = None,
        anti_windup: bool = True,
    ) -> None:
        """Check every gain; K_P, K_I of (15)."""
        super().__init__(
            field, Mbar, Kr, xi, sample_time, torque_limits, model_estimate, arw_gain, anti_windup
        )
        n = self.nv
        self.K_P = np.eye(n) / self.xi + self.Kr
        self.K_I = self.Kr / self.xi
        self._Kr_inv = np.linalg.inv(self.Kr)
        self.integral = np.zeros(n)

    def _reset(self, q: FloatArray, v: FloatArray) -> None:
        e_r0 = self.field._velocity(q) - v
        self.integral = -self._Kr_inv @ e_r0
        self._common_reset()

    def _step(self, q: FloatArray, v: FloatArray) -> FloatArray:
        theta, beta = self.field.velocity_and_rate(q, v)
        e_r = theta - v
        Mb, Mbinv = self._mbar(q)
        phi = self._phi_bar(q, v)
        tau_pi = phi + Mb @ beta + Mb @ (self.K_P @ e_r + self.K_I @ self.integral)
        tau, corr = self._finish(tau_pi, Mbinv)
        self.desired_velocity, self.beta, self.e_r, self.phi_bar = theta, beta, e_r, phi
        self.integral = self.integral + self.sample_time * (e_r + self._Kr_inv @ corr)
        return tau

    def internals(self) -> dict[str, FloatArray]:
        """e_r, β and the integral ∫e_r after the last step."""
        return {"e_r": self.e_r, "beta": self.beta, "integral": self.integral}

    def __repr__(self) -> str:
        """Gains and field."""
        return (
            f"PIVFC(K_P={self.K_P.diagonal().tolist()}, K_I={self.K_I.diagonal().tolist()}, "
            f"sample_time={self.sample_time:g}, field={self.field!r})"
        )
