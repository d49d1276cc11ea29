"""The robust PI/observer VFC (11)–(12) and its PI form (13)–(15)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from .._checks import FloatArray, flag, floats, gain_matrix, positive_scalar, same_dims, spd
from .._linalg import diagonal_or_none, spd_inverse
from ..exceptions import InputError
from ..fields.base import JointField
from .base import Controller

if TYPE_CHECKING:
    from ..robot import Robot

MbarLike = Any  # constant SPD matrix (scalar, (n,) diagonal, (n, n)) or callable q -> (n, n)


class _ObserverVFC(Controller):
    """Shared parts of RobustVFC and PIVFC: M̄, K_r, ξ, φ̄, saturation and ARW.

    Diagonal gains (the usual case) are applied as element-wise products,
    which give the same bits as the matrix products and cost half as much.
    """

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
        check_gains: bool = True,
    ) -> None:
        if sample_time is None:
            raise InputError("sample_time must be given [s], got None", "sample_time")
        super().__init__(field, sample_time, torque_limits)
        n = self.nv
        self.Kr = gain_matrix(Kr, n, "Kr")
        self.xi = positive_scalar(xi, "xi", "s")
        #: the callable M̄(q), or None for a constant M̄ (then ``Mbar`` is it)
        self.Mbar_fn: Callable[[FloatArray], Any] | None = None
        self._Mbar_inv: FloatArray | None
        if callable(Mbar):
            self.Mbar_fn = Mbar
            self.Mbar: FloatArray = np.eye(n)
            self._Mbar_inv = np.eye(n)
            self._mb_d: FloatArray | None = None
            self._mbinv_d: FloatArray | None = None
        else:
            self.Mbar = gain_matrix(Mbar, n, "Mbar")
            self._Mbar_inv = spd_inverse(self.Mbar)  # M̄ is checked positive definite
            self._mb_d = diagonal_or_none(self.Mbar)
            self._mbinv_d = diagonal_or_none(self._Mbar_inv)
        if model_estimate is not None:
            from ..robot import Robot

            if not isinstance(model_estimate, Robot):
                raise InputError(
                    f"model_estimate must be a vfc_pin.Robot (or None), got {type(model_estimate).__name__}",
                    "model_estimate",
                )
            same_dims(
                "model_estimate",
                "has",
                (model_estimate.nq, model_estimate.nv),
                (self.nq, self.nv),
                "the field",
            )
        self.model_estimate = model_estimate
        self.arw_gain = None if arw_gain is None else gain_matrix(arw_gain, n, "arw_gain")
        if self.arw_gain is not None and self.torque_limits is None:
            raise InputError("arw_gain needs torque_limits (it acts on τ_sat − τ_c)", "arw_gain")
        self.anti_windup = flag(anti_windup, "anti_windup")
        self._kr_d = diagonal_or_none(self.Kr)
        self._arw_d = diagonal_or_none(self.arw_gain)
        self._zero = np.zeros(n)
        self.z_arw = np.zeros(n)  # ∫(τ_sat − τ_c) of Sec. V-C
        self.phi_bar = np.zeros(n)
        if check_gains:
            from ..tuning.check import check_gains as _check_gains

            # ξ against the sampling bound, M̄ against M(q), over the joint range of the field's
            # robot: a GainWarning at the line that built the controller (stacklevel 4).
            _check_gains(self, stacklevel=4)

    # ----------------------------------------------------------------- pieces of the law
    def _load_mbar(self, q: FloatArray) -> None:
        """Evaluate a callable M̄(q) for this sample, checked at every call (one Cholesky, a few µs).

        A scalar or an (n,) diagonal is accepted as for a constant M̄. A
        matrix that is not symmetric positive definite at some q is an
        InputError naming that q, never a silent run with an indefinite M̄.
        """
        assert self.Mbar_fn is not None
        M = floats(self.Mbar_fn(q), "Mbar(q)", "a number, an (n,) vector or an (n, n) matrix")
        if M.ndim < 2:
            M = gain_matrix(M, self.nv, "Mbar(q)")
        else:
            M = spd(M, self.nv, "Mbar(q)", lambda: f" at q = {np.round(q, 6).tolist()}")
        self.Mbar = M
        self._Mbar_inv = None  # inverted only if the observer needs it (saturation)

    def _mb(self, u: FloatArray) -> FloatArray:
        """M̄ u with this sample's M̄."""
        d = self._mb_d
        return d * u if d is not None else self.Mbar @ u

    def _kr(self, e: FloatArray) -> FloatArray:
        """K_r e."""
        d = self._kr_d
        return d * e if d is not None else self.Kr @ e

    def _phi(self, q: FloatArray, v: FloatArray) -> FloatArray:
        """φ̄ = ḡ(q) + C̄(q, v) v from the model estimate (one RNEA, ``nonLinearEffects``)."""
        r = self.model_estimate
        assert r is not None
        return np.array(pin.nonLinearEffects(r.model, r.data, q, v))

    def _finish(self, tau_pi: FloatArray) -> tuple[FloatArray, FloatArray | None]:
        """Add the G_ARW term, saturate; return (τ, observer correction M̄⁻¹(τ_sat − τ_c) or None)."""
        G = self.arw_gain
        if G is None:
            tau_c = tau_pi
        else:
            d = self._arw_d
            tau_c = tau_pi + (d * self.z_arw if d is not None else G @ self.z_arw)
        tau = self._saturate(tau_c)
        if self.torque_limits is None:
            return tau, None
        diff = tau - tau_c
        if G is not None:
            self.z_arw = self.z_arw + self.sample_time * diff
        if not self.anti_windup:
            return tau, None
        # The observer sees the applied torque: built-in anti-reset windup (Sec. V-C).
        d = self._mbinv_d
        if d is not None:
            return tau, d * diff
        if self._Mbar_inv is None:
            self._Mbar_inv = spd_inverse(self.Mbar)  # M̄ is checked positive definite
        return tau, self._Mbar_inv @ diff

    def _common_reset(self) -> None:
        self.z_arw = np.zeros(self.nv)

    def _arw_internals(self, out: dict[str, FloatArray]) -> dict[str, FloatArray]:
        if self.arw_gain is not None:
            out["z_arw"] = self.z_arw
        return out


class RobustVFC(_ObserverVFC):
    """Implements (11)–(12): τ = φ̄ + M̄(β + η̄ + K_r e_r), the robust PI/observer VFC.

    The modelling-error estimator (12), sampled by explicit Euler:
    η̄_k = (w_k + e_r,k)/ξ, w_{k+1} = w_k + T_s[−β_k + M̄⁻¹(τ_k − φ̄_k) − η̄_k],
    w(0) = −e_r(0) (η̄(0) = 0). Substituting τ gives ẇ = K_r e_r: the PI
    form (13)–(15). With ``torque_limits`` the *applied* (saturated) torque
    drives the observer, ẇ = K_r e_r + M̄⁻¹(τ_sat − τ_c): the built-in
    anti-reset windup of Sec. V-C, which is the paper's G_ARW form with
    G_ARW = I/ξ (set ``anti_windup=False`` to feed the commanded torque
    instead, the plain PI that winds up). ``arw_gain`` adds an explicit term
    G_ARW ∫(τ_sat − τ_c) dt to the command, on top of the built-in one; it
    is zero as long as the limits are not hit.

    The Euler observer converges to the continuous law as T_s → 0 (first
    order); its fast mode, frozen at q, is stable for
    ξ > T_s λ_max(M⁻¹M̄)/2 (:func:`vfc_pin.tuning.min_xi`).

    Args:
        field: joint-space field ϑ (e.g. ``task_to_joint(PaperCircle(), arm)``).
        Mbar: M̄ [kg m²], constant SPD (scalar, (n,) diagonal, (n, n)) or callable q -> (n, n).
        Kr: K_r [1/s], positive definite.
        xi: ξ [s] > 0, the observer's time constant (ξ⁻¹ is its gain).
        sample_time: T_s [s] > 0.
        torque_limits: optional (nv,) saturation [N m], each > 0 (inf for none).
        model_estimate: optional Robot whose g and C give φ̄ (default φ̄ = 0).
        arw_gain: optional G_ARW [1/s], scalar, (nv,) or SPD (nv, nv) (needs torque_limits).
        anti_windup: feed the applied torque to the observer (default True).
        check_gains: check ξ and M̄ against the robot's inertia over its joint range
            (:func:`vfc_pin.tuning.check_gains`) and emit a
            :class:`~vfc_pin.tuning.GainWarning` for ξ below the sampling bound
            min_xi or an M̄ far below M(q) (default True; the field's robot, else
            ``model_estimate``, gives M(q); a callable M̄ is not checked).

    Raises:
        InputError: a gain not symmetric positive definite, ξ or T_s not > 0,
            limits not > 0, model_estimate of another size.
        ShapeError: a gain or the limits of the wrong size.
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
        check_gains: bool = True,
    ) -> None:
        """Check every gain (see the class docstring)."""
        super().__init__(
            field,
            Mbar,
            Kr,
            xi,
            sample_time,
            torque_limits,
            model_estimate,
            arw_gain,
            anti_windup,
            check_gains,
        )
        self.w = np.zeros(self.nv)
        self.eta_bar = np.zeros(self.nv)

    def reset(self, q: Any, v: Any) -> None:
        """w(0) = −e_r(0), so that η̄(0) = 0 (q [rad], v [rad/s] the first measurement)."""
        q, v = self._checked_reset(q, v)
        theta = self.field.velocity_and_rate(q, v)[0]
        self.w = -(theta - v)
        self.eta_bar = np.zeros(self.nv)
        self._common_reset()

    def step(self, q: Any, v: Any) -> FloatArray:
        """(11)–(12) for one sample: τ = φ̄ + M̄(β + η̄ + K_r e_r), then w ← w + T_s ẇ [N m]."""
        q, v = self._checked(q, v)
        theta, beta = self.field.velocity_and_rate(q, v)
        e_r = theta - v
        if self.Mbar_fn is not None:
            self._load_mbar(q)
        kre = self._kr(e_r)
        eta = (self.w + e_r) / self.xi  # η̄ (12)
        tau_pi = self._mb(beta + eta + kre)  # M̄(β + η̄ + K_r e_r) (11)
        if self.model_estimate is not None:
            phi = self._phi(q, v)
            tau_pi = phi + tau_pi
        else:
            phi = self._zero
        tau, corr = self._finish(tau_pi)
        self.desired_velocity, self.beta, self.e_r, self.eta_bar, self.phi_bar = theta, beta, e_r, eta, phi
        # ẇ = −β + M̄⁻¹(τ_obs − φ̄) − η̄ = K_r e_r + M̄⁻¹(τ_obs − τ_c)
        self.w = self.w + self.sample_time * (kre if corr is None else kre + corr)
        return tau.copy()

    def internals(self) -> dict[str, FloatArray]:
        """e_r, β, η̄ (of the last step) and the observer state w (for the next), (+ z_arw)."""
        return self._arw_internals({"e_r": self.e_r, "beta": self.beta, "eta_bar": self.eta_bar, "w": self.w})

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
    built-in anti-windup. Sampled by explicit Euler, as RobustVFC; the
    arguments and errors are those of :class:`RobustVFC`.

    ``eta_bar`` (η̄ = F_PI − K_r e_r, the observer's estimate in RobustVFC's
    terms) is also available, so both forms expose the same signals.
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
        check_gains: bool = True,
    ) -> None:
        """Check every gain; K_P, K_I of (15)."""
        super().__init__(
            field,
            Mbar,
            Kr,
            xi,
            sample_time,
            torque_limits,
            model_estimate,
            arw_gain,
            anti_windup,
            check_gains,
        )
        n = self.nv
        self.K_P = np.eye(n) / self.xi + self.Kr
        self.K_I = self.Kr / self.xi
        self._Kr_inv: FloatArray = np.asarray(np.linalg.inv(self.Kr), dtype=float)
        self._kp_d, self._ki_d = diagonal_or_none(self.K_P), diagonal_or_none(self.K_I)
        self._krinv_d = diagonal_or_none(self._Kr_inv)
        self.integral = np.zeros(n)
        self.eta_bar = np.zeros(n)

    def reset(self, q: Any, v: Any) -> None:
        """∫e_r(0) = −K_r⁻¹ e_r(0) (q [rad], v [rad/s] the first measurement): the same start as RobustVFC."""
        q, v = self._checked_reset(q, v)
        e_r0 = self.field.velocity_and_rate(q, v)[0] - v
        self.integral = -self._Kr_inv @ e_r0
        self.eta_bar = np.zeros(self.nv)
        self._common_reset()

    def step(self, q: Any, v: Any) -> FloatArray:
        """(13)–(15) for one sample: τ = M̄β + φ̄ + M̄(K_P e_r + K_I ∫e_r), then ∫e_r ← ∫e_r + T_s e_r [N m]."""
        q, v = self._checked(q, v)
        theta, beta = self.field.velocity_and_rate(q, v)
        e_r = theta - v
        if self.Mbar_fn is not None:
            self._load_mbar(q)
        I_k = self.integral
        kp, ki = self._kp_d, self._ki_d
        f_p = kp * e_r if kp is not None else self.K_P @ e_r
        f_i = ki * I_k if ki is not None else self.K_I @ I_k
        p = self._mb(beta)  # P = M̄β + φ̄ (14)
        if self.model_estimate is not None:
            phi = self._phi(q, v)
            p = phi + p
        else:
            phi = self._zero
        tau_pi = p + self._mb(f_p + f_i)  # + M̄ F_PI (15)
        tau, corr = self._finish(tau_pi)
        self.desired_velocity, self.beta, self.e_r, self.phi_bar = theta, beta, e_r, phi
        self.eta_bar = (self._kr(I_k) + e_r) / self.xi  # η̄ = F_PI − K_r e_r, RobustVFC's estimate
        if corr is None:
            self.integral = I_k + self.sample_time * e_r
        else:
            d = self._krinv_d
            c = d * corr if d is not None else self._Kr_inv @ corr
            self.integral = I_k + self.sample_time * (e_r + c)
        return tau.copy()

    def internals(self) -> dict[str, FloatArray]:
        """e_r, β, η̄ (of the last step) and the integral ∫e_r (for the next), (+ z_arw)."""
        return self._arw_internals(
            {"e_r": self.e_r, "beta": self.beta, "eta_bar": self.eta_bar, "integral": self.integral}
        )

    def __repr__(self) -> str:
        """Gains and field."""
        return (
            f"PIVFC(K_P={self.K_P.diagonal().tolist()}, K_I={self.K_I.diagonal().tolist()}, "
            f"sample_time={self.sample_time:g}, field={self.field!r})"
        )
