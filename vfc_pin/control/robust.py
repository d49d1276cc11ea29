"""The robust PI/observer VFC (11)–(12) and its PI form (13)–(15)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from .._checks import FloatArray, flag, floats, gain_matrix, positive_scalar, same_dims, spd
from .._compiled import law, matvec, spd_into
from .._linalg import spd_inverse
from ..exceptions import InputError
from ..fields.base import JointField, joint_velocity
from .base import Controller, Kernel, overrides_law
from .saturation import clip_into

_F64 = np.dtype(np.float64)

if TYPE_CHECKING:
    from ..robot import Robot

MbarLike = Any  # constant SPD matrix (scalar, (n,) diagonal, (n, n)) or callable q -> (n, n)


#: rows of a controller's signal buffer ``C`` (each (nv,)): what one sample reads and writes
TAUC, TAU, THETA, ER, BETA, ETA, STATE, Z, PHI, LIM = range(10)
C_ROWS = 10
#: the gain matrices of an observer law, stacked in ``K`` (each (nv, nv))
K_MBAR, K_KR, K_G, K_MINV, K_KP, K_KI, K_KRINV = range(7)


@law
def observer_law(
    v: FloatArray,
    C: FloatArray,
    K: FloatArray,
    pi_form: bool,
    xi: float,
    Ts: float,
    has_g: bool,
    has_limits: bool,
    anti_windup: bool,
) -> int:
    """One sample of the robust VFC (11)–(12), or of its PI form (13)–(15): the laws' one body.

    Reads ϑ, β, φ̄ (rows THETA, BETA, PHI of C), the measured v, the state
    (row STATE: the observer's w, or the PI form's ∫e_r) and z_arw (row Z).

    - (11)–(12): e_r = ϑ − v, η̄ = (w + e_r)/ξ, τ_c = φ̄ + M̄(β + η̄ + K_r e_r);
    - (13)–(15): τ_c = M̄β + φ̄ + M̄(K_P e_r + K_I ∫e_r), K_P = I/ξ + K_r,
      K_I = K_r/ξ, and η̄ = (K_r ∫e_r + e_r)/ξ, the same estimate;
    - both: τ_c += G_ARW z_arw (``has_g``), τ = sat(τ_c) at row LIM
      (``has_limits``), z_arw ← z_arw + T_s(τ − τ_c) (with G_ARW and limits);
    - the observer's explicit Euler step, with the applied torque (built-in
      anti-reset windup, Sec. V-C; ``anti_windup``) d = M̄⁻¹(τ − τ_c):
      w ← w + T_s(K_r e_r + d), or ∫e_r ← ∫e_r + T_s(e_r + K_r⁻¹ d).

    Writes rows ER, ETA, TAUC, TAU and advances STATE and Z in place. The
    gains are K's (nv, nv) matrices K_MBAR, K_KR, K_G, K_MINV (M̄⁻¹), K_KP,
    K_KI, K_KRINV (K_r⁻¹). Returns 0, or 2 if τ_c or τ is not finite.
    """
    n = v.shape[0]
    theta, beta, st = C[THETA], C[BETA], C[STATE]
    e = np.empty(n)
    for i in range(n):
        e[i] = theta[i] - v[i]
        C[ER, i] = e[i]
    kre = np.empty(n)
    matvec(K[K_KR], e, kre)
    x = np.empty(n)
    tau_pi = np.empty(n)
    if not pi_form:
        for i in range(n):
            eta = (st[i] + e[i]) / xi  # η̄ (12)
            C[ETA, i] = eta
            x[i] = beta[i] + eta + kre[i]
        matvec(K[K_MBAR], x, tau_pi)  # M̄(β + η̄ + K_r e_r) (11)
        for i in range(n):
            tau_pi[i] = C[PHI, i] + tau_pi[i]
    else:
        fp = np.empty(n)
        matvec(K[K_KP], e, fp)
        fi = np.empty(n)
        matvec(K[K_KI], st, fi)
        p = np.empty(n)
        matvec(K[K_MBAR], beta, p)  # P = M̄β + φ̄ (14)
        for i in range(n):
            p[i] = C[PHI, i] + p[i]
            x[i] = fp[i] + fi[i]
        matvec(K[K_MBAR], x, tau_pi)
        for i in range(n):
            tau_pi[i] = p[i] + tau_pi[i]  # + M̄ F_PI (15)
        kri = np.empty(n)
        matvec(K[K_KR], st, kri)
        for i in range(n):
            C[ETA, i] = (kri[i] + e[i]) / xi  # η̄ = F_PI − K_r e_r
    if has_g:
        gz = np.empty(n)
        matvec(K[K_G], C[Z], gz)
        for i in range(n):
            tau_pi[i] = tau_pi[i] + gz[i]
    for i in range(n):
        C[TAUC, i] = tau_pi[i]
    finite = clip_into(C[TAUC], C[LIM], has_limits, C[TAU])
    diff = np.zeros(n)  # τ_sat − τ_c
    if has_limits:
        for i in range(n):
            diff[i] = C[TAU, i] - C[TAUC, i]
        if has_g:
            for i in range(n):
                C[Z, i] = C[Z, i] + Ts * diff[i]
    corr = has_limits and anti_windup
    d = np.zeros(n)
    if corr:
        matvec(K[K_MINV], diff, d)
    if not pi_form:  # w ← w + T_s (K_r e_r + d)
        for i in range(n):
            st[i] = st[i] + Ts * (kre[i] + d[i] if corr else kre[i])
    elif corr:  # ∫e_r ← ∫e_r + T_s (e_r + K_r⁻¹ d)
        c = np.empty(n)
        matvec(K[K_KRINV], d, c)
        for i in range(n):
            st[i] = st[i] + Ts * (e[i] + c[i])
    else:
        for i in range(n):
            st[i] = st[i] + Ts * e[i]
    return 0 if finite else 2


class _ObserverVFC(Controller):
    """Shared parts of RobustVFC and PIVFC: M̄, K_r, ξ, φ̄, saturation and ARW.

    The law of both is :func:`observer_law` (compiled); ``step`` loads one
    sample into the signal buffer, calls it and publishes the signals. The
    compiled loop of ``simulate`` calls the same body (:meth:`kernel`).
    """

    _pi_form = False
    #: the name of the observer's state in internals(): w, or the PI form's integral
    _state_name = "w"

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
        if 1.0 / self.xi == math.inf:  # a subnormal ξ: η̄ = (w + e_r)/ξ overflows
            raise InputError(f"xi = {self.xi!r} s is too small: 1/xi overflows", "xi")
        #: the callable M̄(q), or None for a constant M̄ (then ``Mbar`` is it)
        self.Mbar_fn: Callable[[FloatArray], Any] | None = None
        K = self._K = np.zeros((7, n, n))
        if callable(Mbar):
            self.Mbar_fn = Mbar
            self.Mbar: FloatArray = np.eye(n)
        else:
            self.Mbar = gain_matrix(Mbar, n, "Mbar")
            K[K_MINV] = spd_inverse(self.Mbar)  # M̄ is checked positive definite
        K[K_MBAR], K[K_KR] = self.Mbar, self.Kr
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
        if self.arw_gain is not None:
            K[K_G] = self.arw_gain
        self.anti_windup = flag(anti_windup, "anti_windup")
        self._zero = np.zeros(n)
        C = self._C = np.zeros((C_ROWS, n))
        C[LIM] = np.inf if self.torque_limits is None else self.torque_limits
        self.z_arw = np.zeros(n)  # ∫(τ_sat − τ_c) of Sec. V-C
        self.phi_bar = np.zeros(n)
        self.eta_bar = np.zeros(n)
        if check_gains:
            from ..tuning.check import check_gains as _check_gains

            # ξ against the sampling bound, M̄ against M(q), on the region suggest_gains judged for
            # this field (else the joint range of the field's robot): a GainWarning, naming the
            # region, at the line that built the controller (stacklevel 4).
            _check_gains(self, stacklevel=4)

    # ----------------------------------------------------------------- the state, as a public attribute
    def _state(self) -> FloatArray:  # pragma: no cover - each form defines it
        raise NotImplementedError

    def _set_state(self, x: FloatArray) -> None:  # pragma: no cover - each form defines it
        raise NotImplementedError

    # ----------------------------------------------------------------- pieces of the law
    def _load_mbar(self, q: FloatArray) -> None:
        """Evaluate a callable M̄(q) for this sample, checked at every call.

        A float64 (n, n) array is checked (and inverted, where the
        anti-windup needs M̄⁻¹) by one compiled call
        (:func:`~vfc_pin._compiled.spd_into`: finite, symmetric, Cholesky);
        a scalar or an (n,) diagonal is accepted as for a constant M̄. A
        matrix that is not symmetric positive definite at some q is an
        InputError naming that q, never a silent run with an indefinite M̄.
        """
        assert self.Mbar_fn is not None
        M = self.Mbar_fn(q)
        K = self._K
        invert = self.torque_limits is not None and self.anti_windup  # M̄⁻¹: the observer's correction
        n = self.nv
        if not (
            type(M) is np.ndarray and M.dtype is _F64 and M.shape == (n, n) and spd_into(M, invert, K[K_MINV])
        ):  # the cheap compiled test failed: the full one converts, or names what is wrong and where
            M = floats(M, "Mbar(q)", "a number, an (n,) vector or an (n, n) matrix")
            if M.ndim < 2:
                M = gain_matrix(M, n, "Mbar(q)")
            else:
                M = spd(M, n, "Mbar(q)", lambda: f" at q = {np.round(q, 6).tolist()}")
            if invert:
                K[K_MINV] = spd_inverse(M)
        self.Mbar = M
        K[K_MBAR] = M

    def _phi(self, q: FloatArray, v: FloatArray) -> FloatArray:
        """φ̄ = ḡ(q) + C̄(q, v) v from the model estimate (one RNEA, ``nonLinearEffects``)."""
        r = self.model_estimate
        assert r is not None
        return np.array(pin.nonLinearEffects(r.model, r.data, q, v))

    def _common_reset(self) -> None:
        self.z_arw = np.zeros(self.nv)
        self.eta_bar = np.zeros(self.nv)

    def _sample(self, q: FloatArray, v: FloatArray) -> int:
        """One sample on the signal buffer (the state in its row STATE): the field, M̄(q), φ̄, the law."""
        theta, beta = self._field_now(q, v)
        if self.Mbar_fn is not None:
            self._load_mbar(q)
        C = self._C
        C[THETA], C[BETA] = theta, beta
        if self.model_estimate is not None:
            C[PHI] = self._phi(q, v)
        return observer_law(  # type: ignore[no-any-return]
            v,
            C,
            self._K,
            self._pi_form,
            self.xi,
            self.sample_time,
            self.arw_gain is not None,
            self.torque_limits is not None,
            self.anti_windup,
        )

    def _publish(self) -> None:
        """The buffer's signals and state as the controller's attributes (new arrays)."""
        C = self._C
        self.desired_velocity, self.beta = C[THETA].copy(), C[BETA].copy()
        self.phi_bar = C[PHI].copy() if self.model_estimate is not None else self._zero
        self.e_r, self.eta_bar = C[ER].copy(), C[ETA].copy()
        self.tau_command, self.tau = C[TAUC].copy(), C[TAU].copy()
        self._set_state(C[STATE].copy())
        self.z_arw = C[Z].copy()

    def step(self, q: Any, v: Any) -> FloatArray:
        """One sample of :func:`observer_law` [N m]: (11)–(12) for RobustVFC, (13)–(15) for PIVFC."""
        q, v = self._checked(q, v)
        C = self._C
        C[STATE], C[Z] = self._state(), self.z_arw
        self._sample(q, v)
        self._publish()
        return self.tau.copy()

    def internals(self) -> dict[str, FloatArray]:
        """e_r, β, η̄ (of the last step) and the observer's state (for the next), (+ z_arw)."""
        out = {"e_r": self.e_r, "beta": self.beta, "eta_bar": self.eta_bar, self._state_name: self._state()}
        if self.arw_gain is not None:
            out["z_arw"] = self.z_arw
        return out

    def kernel(self) -> Kernel | None:
        """:func:`observer_law` on this controller's buffers, for the compiled loop (``Controller.kernel``).

        None when a subclass overrides the law (``step``, ``reset`` or
        ``internals``): it is then simulated by calling its own ``step``.
        """
        if overrides_law(self, PIVFC if self._pi_form else RobustVFC):
            return None
        C = self._C
        C[STATE], C[Z] = self._state(), self.z_arw
        names: tuple[str, ...] = ("e_r", "beta", "eta_bar", self._state_name)
        rows: tuple[int, ...] = (ER, BETA, ETA, STATE)
        if self.arw_gain is not None:
            names, rows = names + ("z_arw",), rows + (Z,)
        return Kernel.around(C, self._sample, self._publish, names, rows, TAUC, TAU, THETA)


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
        check_gains: check ξ and M̄ against the robot's inertia
            (:func:`vfc_pin.tuning.check_gains`) on the region
            :func:`~vfc_pin.tuning.suggest_gains` judged for this field (else
            over the joint range) and emit a :class:`~vfc_pin.tuning.GainWarning`,
            naming that region, for ξ below the sampling bound min_xi or an M̄
            far below M(q) (default True; the field's robot, else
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

    def _state(self) -> FloatArray:
        return self.w

    def _set_state(self, x: FloatArray) -> None:
        self.w = x

    def reset(self, q: Any, v: Any) -> None:
        """w(0) = −e_r(0), so that η̄(0) = 0 (q [rad], v [rad/s] the first measurement)."""
        q, v = self._checked_reset(q, v)
        theta = joint_velocity(self.field, q, v)[0]
        self.w = -(theta - v)
        self._common_reset()

    def step(self, q: Any, v: Any) -> FloatArray:
        """(11)–(12) for one sample: τ = φ̄ + M̄(β + η̄ + K_r e_r), then w ← w + T_s ẇ [N m].

        The arithmetic is :func:`observer_law`, the law's one (compiled) body.
        """
        return super().step(q, v)

    def internals(self) -> dict[str, FloatArray]:
        """e_r, β, η̄ (of the last step) and the observer state w (for the next), (+ z_arw)."""
        return super().internals()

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

    _pi_form = True
    _state_name = "integral"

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
        K = self._K
        K[K_KP], K[K_KI], K[K_KRINV] = self.K_P, self.K_I, np.linalg.inv(self.Kr)
        self.integral = np.zeros(n)

    def _state(self) -> FloatArray:
        return self.integral

    def _set_state(self, x: FloatArray) -> None:
        self.integral = x

    def reset(self, q: Any, v: Any) -> None:
        """∫e_r(0) = −K_r⁻¹ e_r(0) (q [rad], v [rad/s] the first measurement): the same start as RobustVFC."""
        q, v = self._checked_reset(q, v)
        e_r0 = joint_velocity(self.field, q, v)[0] - v
        self.integral = -self._K[K_KRINV] @ e_r0
        self._common_reset()

    def step(self, q: Any, v: Any) -> FloatArray:
        """(13)–(15) for one sample: τ = M̄β + φ̄ + M̄(K_P e_r + K_I ∫e_r), then ∫e_r ← ∫e_r + T_s e_r [N m].

        The arithmetic is :func:`observer_law`, the law's one (compiled) body.
        """
        return super().step(q, v)

    def internals(self) -> dict[str, FloatArray]:
        """e_r, β, η̄ (of the last step) and the integral ∫e_r (for the next), (+ z_arw)."""
        return super().internals()

    def __repr__(self) -> str:
        """Gains and field."""
        return (
            f"PIVFC(K_P={self.K_P.diagonal().tolist()}, K_I={self.K_I.diagonal().tolist()}, "
            f"sample_time={self.sample_time:g}, field={self.field!r})"
        )
