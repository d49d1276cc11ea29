"""Gains of the robust VFC (11)–(12) for any arm in one call: :func:`suggest_gains`."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .._checks import FloatArray, flag, gain_matrix, positive_scalar
from ..exceptions import InputError, ShapeError
from ..fields.base import JointField
from ..fields.pose import PoseField
from ..robot import Robot
from ._search import (
    DEFAULT_SAMPLES,
    Lemma1Result,
    WorstCase,
    _check_robot,
    _lemma1_norm,
    _MbarStack,
    _Search,
    _similar_eigs,
)
from .bounds import min_xi
from .check import check_region, judge
from .region import Region, check_field, flow_region, joint_range_region, remember_region

#: points of the flow where the field's rate is evaluated (nv directional rates each)
_RATE_POINTS = 40


@dataclass(frozen=True)
class GainSuggestion:
    """Gains for :class:`~vfc_pin.control.RobustVFC` (or ``PIVFC``), with the reasons.

    Pass them on as ``RobustVFC(field, Mbar=g.Mbar, Kr=g.Kr, xi=g.xi,
    sample_time=g.sample_time, model_estimate=g.model_estimate, ...)``, or
    ``RobustVFC(field, **g.controller_kwargs(), torque_limits=...)``.
    ``str(g)`` explains every choice; ``repr(g)`` is one line.

    Attributes:
        Mbar: M̄ (n, n) [kg m²].
        Kr: K_r [1/s], a float (K_r I) unless a matrix was given.
        xi: ξ [s].
        model_estimate: the Robot to take φ̄ = ĝ(q) + Ĉ(q, q̇)q̇ from, or None (φ̄ = 0).
        sample_time: T_s [s].
        margin: the factor kept above the sampling bound on the region.
        separation: 1/(K_r ξ) aimed at (the observer this much faster than the velocity loop).
        min_xi: T_s max λ_max(M⁻¹M̄)/2 over the region [s], with where.
        min_xi_range: the same over the whole joint range [s], or None if not asked.
        lambda_min: min over the region of λ_min(M⁻¹M̄): the boundary layer's (22)
            guaranteed rate in t/ξ, and how far M̄ under-estimates M.
        lambda_max: max over the region of λ_max(M⁻¹M̄).
        alpha: Lemma 1's max ‖M⁻¹M̄ − I‖₂ over the region (reported, not used).
        field_rate: ω_f, the largest |eigenvalue| of Dϑ(q) on the flow [1/s] (NaN without a field).
        gravity_sag: max over the region of ξ ‖J M̄⁻¹ g(q)‖ / K_r [m], the task-space
            deflection the PI part lets gravity cause before its integral holds it.
        sag_tolerance: the deflection above which a model estimate is suggested [m].
        gravity_load: max over the region and joints of |g_i(q)| / τ_max,i.
        region: where all of the above was evaluated.
        assumptions: what the recipe took for granted.
        notes: things worth knowing about these gains (empty if none).
        refinement: what the closed-loop check (``check=True``) changed and why,
            and what it measured (empty without it).
        robot: the robot the gains were derived for.
    """

    Mbar: FloatArray
    Kr: Any
    xi: float
    model_estimate: Robot | None
    sample_time: float
    margin: float
    separation: float
    min_xi: WorstCase
    min_xi_range: WorstCase | None
    lambda_min: WorstCase
    lambda_max: WorstCase
    alpha: Lemma1Result
    field_rate: float
    gravity_sag: WorstCase
    sag_tolerance: float
    gravity_load: WorstCase
    region: Region
    assumptions: tuple[str, ...]
    notes: tuple[str, ...]
    refinement: tuple[str, ...] = ()
    robot: Robot | None = None
    _how: tuple[str, str, str] = ("", "", "")

    def controller_kwargs(self) -> dict[str, Any]:
        """``Mbar``, ``Kr``, ``xi``, ``sample_time`` and ``model_estimate`` for the controller."""
        return {
            "Mbar": self.Mbar,
            "Kr": self.Kr,
            "xi": self.xi,
            "sample_time": self.sample_time,
            "model_estimate": self.model_estimate,
        }

    def reasons(self) -> list[str]:
        """Why each gain is what it is, one sentence each."""
        how_m, how_xi, how_kr = self._how
        lo, hi = float(self.lambda_min), float(self.lambda_max)
        out = [
            f"M̄ {how_m}; over the region λ(M⁻¹M̄) ∈ [{lo:.3g}, {hi:.3g}] (1 would be exact).",
            f"ξ = {1e3 * self.xi:.3g} ms {how_xi}.",
            f"K_r = {_kr_text(self.Kr)} 1/s {how_kr}.",
            f"Boundary layer (22): rate λ_min(M̄^½M⁻¹M̄^½) >= {lo:.3g} > 0 in t/ξ, exponentially stable "
            "(as for every symmetric positive-definite M̄).",
            f"Lemma 1's α = {float(self.alpha):.3g} over the region "
            f"({'met' if self.alpha.satisfied else 'not met'}): not used. The lemma is sufficient, not "
            "necessary, and the M̄ that meets it is a poor choice (the docstring of "
            "vfc_pin.tuning.suggest_gains says why).",
        ]
        sag_mm = 1e3 * float(self.gravity_sag)
        if self.model_estimate is None:
            out.append(
                f"φ̄ = 0: gravity is left to the observer; it deflects the tool by at most "
                f"ξ‖J M̄⁻¹g‖/K_r = {sag_mm:.3g} mm <= {1e3 * self.sag_tolerance:g} mm "
                "before the integral holds it."
            )
        else:
            out.append(
                f"φ̄ = ĝ(q) + Ĉ(q, q̇)q̇ from the model: left to the observer, gravity would deflect the tool "
                f"by up to ξ‖J M̄⁻¹g‖/K_r = {sag_mm:.3g} mm > {1e3 * self.sag_tolerance:g} mm."
            )
        out.append(f"Gravity needs up to {100 * float(self.gravity_load):.0f} % of a joint's torque limit.")
        out.append(f"Region: {self.region.describe()}.")
        return out

    def __str__(self) -> str:
        """The gains, then every reason, assumption and note, one per line."""
        lines = [
            f"Suggested gains at T_s = {1e3 * self.sample_time:g} ms:",
            f"  Mbar = {np.round(self.Mbar, 4).tolist()} [kg m^2]",
            f"  Kr = {_kr_text(self.Kr)} [1/s], xi = {self.xi:.4g} [s]",
            f"  model_estimate = {_robot_name(self.model_estimate)}",
            "Why:",
            *(f"  - {r}" for r in self.reasons()),
            "Assumed:",
            *(f"  - {a}" for a in self.assumptions),
        ]
        if self.notes:
            lines += ["Notes:", *(f"  - {n}" for n in self.notes)]
        if self.refinement:
            lines += ["Closed-loop check:", *(f"  - {r}" for r in self.refinement)]
        return "\n".join(lines)

    def __repr__(self) -> str:
        """One line: the gains and the bound ξ keeps clear of."""
        n = self.Mbar.shape[0]
        diag = ", ".join(f"{x:.3g}" for x in np.diagonal(self.Mbar))
        return (
            f"GainSuggestion(Mbar=<{n}x{n}, diagonal [{diag}]>, Kr={_kr_text(self.Kr)}, "
            f"xi={self.xi:.4g}, model_estimate={_robot_name(self.model_estimate)}, "
            f"min_xi={float(self.min_xi):.3g} on the {self.region.kind})"
        )


def _kr_text(Kr: Any) -> str:
    if np.ndim(Kr) == 0:
        return f"{float(Kr):.4g}"
    return str(np.round(np.asarray(Kr), 4).tolist())


def _robot_name(r: Robot | None) -> str:
    return "None" if r is None else f"Robot({r.name!r})"


def _limits(torque_limits: Any, robot: Robot) -> FloatArray:
    lim = np.asarray(robot.torque_limits if torque_limits is None else torque_limits, dtype=float)
    if lim.ndim == 0:
        lim = np.full(robot.nv, float(lim))
    if lim.shape != (robot.nv,):
        raise ShapeError("torque_limits", (robot.nv,), lim.shape, "(nv,) actuator limits [N m]")
    if np.any(np.isnan(lim)) or np.any(lim <= 0):
        raise InputError(f"torque_limits must be > 0 (inf for none), got {lim.tolist()}", "torque_limits")
    return lim


def _field_rate(field: JointField, path: FloatArray) -> WorstCase:
    """max over points of the path of the spectral radius of Dϑ(q), with where [1/s]."""
    n = field.nv
    eye = np.eye(n)
    best, where = 0.0, path[0]
    for q in path[np.unique(np.linspace(0, len(path) - 1, _RATE_POINTS).astype(int))]:
        D = np.column_stack([field.velocity_rate(q, eye[i]) for i in range(n)])
        rho = float(np.max(np.abs(np.linalg.eigvals(D))))
        if not np.isfinite(rho):
            raise InputError(f"the field's rate Dϑ is not finite at q = {q.tolist()}", "field")
        if rho > best:
            best, where = rho, q
    return WorstCase(best, where)


def _gravity(
    robot: Robot, Qs: FloatArray, Mbar: FloatArray, xi: float, kr_min: float, limits: FloatArray
) -> tuple[WorstCase, WorstCase]:
    """(max ξ‖J M̄⁻¹g‖/K_r [m], max |g_i|/τ_max,i) over Qs, each with where."""
    sag, load = np.empty(len(Qs)), np.empty(len(Qs))
    for k, q in enumerate(Qs):
        g = robot.gravity_torque(q)
        sag[k] = np.linalg.norm(robot.task_jacobian(q) @ np.linalg.solve(Mbar, g)) * xi / kr_min
        load[k] = np.max(np.abs(g) / limits)
    i, j = int(np.argmax(sag)), int(np.argmax(load))
    return WorstCase(float(sag[i]), Qs[i]), WorstCase(float(load[j]), Qs[j])


def _choose_xi(
    xi: Any, margin: float, bound: WorstCase, bound_range: WorstCase | None, kind: str, notes: list[str]
) -> tuple[float, str]:
    """ξ [s] (given, or margin × the region's bound and at least the joint range's) and how it was chosen."""
    if xi is not None:
        xi_v = positive_scalar(xi, "xi", "s")
        for b, where in ((bound, f"the {kind}"), (bound_range, "the whole joint range")):
            if b is not None and xi_v < float(b):
                notes.append(
                    f"the given ξ = {1e3 * xi_v:.3g} ms is below min_xi = {1e3 * float(b):.3g} ms "
                    f"on {where}: the sampled observer is unstable there"
                )
        return xi_v, "given"
    xi_v = margin * float(bound)
    how = f"= {margin:g} × min_xi = {margin:g} × {1e3 * float(bound):.3g} ms on the {kind}"
    if bound_range is None:
        return xi_v, how
    if float(bound_range) > xi_v:
        return float(bound_range), (
            f"= min_xi over the whole joint range (at q = {np.round(bound_range.q_worst, 3).tolist()}), "
            f"above {margin:g} × {1e3 * float(bound):.3g} ms on the {kind}"
        )
    return xi_v, how + f" (min_xi over the whole joint range: {1e3 * float(bound_range):.3g} ms)"


def _choose_kr(
    Kr: Any, n: int, xi: float, separation: float, field_factor: float, omega: float
) -> tuple[Any, float, str]:
    """K_r (given, or 1/(separation ξ) capped at field_factor × ω_f), its smallest eigenvalue, and how."""
    if Kr is not None:
        kr = float(Kr) if np.ndim(Kr) == 0 else gain_matrix(Kr, n, "Kr")
        return kr, float(np.linalg.eigvalsh(gain_matrix(kr, n, "Kr"))[0]), "given"
    kr_v = 1.0 / (separation * xi)
    how = f"= 1/({separation:g} ξ): the observer {separation:g} times faster than the velocity loop"
    if not np.isfinite(omega):
        return kr_v, kr_v, how
    if 0.0 < field_factor * omega < kr_v:
        return (
            field_factor * omega,
            field_factor * omega,
            (
                f"= {field_factor:g} ω_f, the field's fastest rate ω_f = {omega:.3g} 1/s "
                f"(1/({separation:g} ξ) = {kr_v:.3g} 1/s would gain nothing it asks for)"
            ),
        )
    return kr_v, kr_v, how + f" (ω_f = {omega:.3g} 1/s)"


def suggest_gains(
    robot: Robot,
    sample_time: float,
    field: JointField | None = None,
    q0: Any = None,
    *,
    margin: float = 2.0,
    separation: float = 2.0,
    field_factor: float = 10.0,
    horizon: float = 20.0,
    spread: float = 0.1,
    sag_tolerance: float = 5e-3,
    torque_limits: Any = None,
    whole_range: bool = False,
    Mbar: Any = None,
    xi: float | None = None,
    Kr: Any = None,
    samples: int = DEFAULT_SAMPLES,
    seed: Any = 0,
    check: bool = False,
    check_duration: float = 3.0,
) -> GainSuggestion:
    """M̄, K_r, ξ and whether φ̄ needs a model, for the robust VFC (11)–(12) of any arm.

    The recipe, on the region the arm will visit (:mod:`vfc_pin.tuning.region`:
    the flow q̇ = ϑ(q) of ``field`` from ``q0`` for ``horizon`` seconds, and a
    neighbour of each point within ±``spread`` rad; without a field, the whole
    joint range):

    1. **M̄** = (mean of M(q)⁻¹)⁻¹ over the flow's points, the harmonic
       mean: a full symmetric matrix (the joints of a serial arm are
       coupled). What matters is λ(M⁻¹M̄) where the arm goes: the loop's
       poles (13)–(15) are λ/ξ and λK_r instead of 1/ξ and K_r, and the
       largest λ sets the sampling bound on ξ below. Averaging the mobility
       M⁻¹ rather than M keeps that largest λ small (the light wrist joints,
       whose inertia an arithmetic mean over-estimates, no longer set ξ);
       on an xArm7 holding a full orientation at 500 Hz it takes the
       orientation error from 13° to 2.9° (8 s runs, ``benchmarks/validation_matrix.py``'s plant).
    2. **ξ** = ``margin`` × min_xi on the region, where min_xi =
       T_s max λ_max(M⁻¹M̄)/2 is the sampling bound of the Euler observer's
       fast mode (:func:`~vfc_pin.tuning.min_xi`), judged where the arm goes,
       not over the whole joint box (there the bound is set by postures the
       field never visits: on an xArm7 at 500 Hz, for the same M̄, 72 ms
       over the box and 2.2 ms on the flow of a 3-D circle; the
       ``benchmarks/validation_matrix.py`` case). With ``whole_range`` ξ is
       also at least min_xi over the whole
       joint range. If the closed loop leaves the region,
       :func:`~vfc_pin.tuning.check_region` says so (one warning naming the
       state); ``check=True`` simulates a few seconds on the model and
       re-judges the gains where the arm went (``refinement`` says what
       changed and why).
    3. **K_r** = 1/(``separation`` ξ): the velocity loop as fast as the
       sample rate allows while the observer stays ``separation`` times
       faster; but no more than ``field_factor`` × ω_f, the field's own
       fastest rate (largest |eigenvalue| of Dϑ on the flow; for a pose
       field the orientation's rates are in Dϑ and count too): a faster
       loop gains nothing the field asks for. A note says when K_r < 2 ω_f.
    4. **φ̄**: the observer rejects gravity as it rejects any disturbance,
       but from rest it first lets it deflect the arm, by
       ξ M̄⁻¹g(q)/K_r in joint space (the static error of (13)–(15) under a
       torque step g with M = M̄). If that deflection, in task space
       ‖J ξ M̄⁻¹g‖/K_r, exceeds ``sag_tolerance`` somewhere on the region,
       ``model_estimate`` is the robot itself (φ̄ = ĝ + Ĉq̇ from its model);
       otherwise None. The share of the torque limits that gravity needs is
       reported; above 100 % a note says no gains can hold the arm there.

    The controller's constructor judges gains on the region this function
    judged for the same field (:func:`~vfc_pin.tuning.check_gains`, the same
    criteria), so the gains suggested here never make it warn; a given ξ or
    M̄ that fails those criteria gets a note here and the same warning there.

    **Why not Lemma 1's scalar.** Lemma 1 (α = max ‖M⁻¹M̄ − I‖₂ < 1) is
    sufficient, not necessary, for the boundary layer (22); that layer is
    exponentially stable for every symmetric positive-definite M̄
    (:func:`~vfc_pin.tuning.boundary_layer_rate`). The scalar that meets it,
    c I with c = 2λΛ/(λ + Λ) over the joint range
    (:func:`~vfc_pin.tuning.suggest_mbar`), is close to twice the *smallest*
    inertia, so in the heavy directions λ(M⁻¹M̄) is tiny and the observer
    and velocity loop run that much slower than designed. On a 3-link
    planar arm (0.4/0.3/0.2 m links, a 0.3 kg payload the model does not
    know, friction, torque limits, T_s = 2.5 ms, ξ = 25 ms, K_r = 6.6 1/s)
    that scalar lets the arm fall: 0.67 m off its ellipse, the tool below
    the shoulder; M̄ = the diagonal bounds strays 24 mm and M̄ = M(q0)
    32 mm, while these suggested gains stay within 1.0 mm (8 s runs,
    distances after 4 s). On the paper's arm the paper's diag(3, 0.2) fails
    Lemma 1 (α = 2.84) and stays within 8.6 mm of the circle, while the
    scalar 0.1696 I meets it (α = 0.93) and strays 49 mm (20 s runs,
    after 10 s). Both are tests (``tests/tuning/test_suggest_arms.py``).

    Example::

        arm = vfc.paper_arm()
        field = vfc.fields.task_to_joint(vfc.fields.PaperCircle(), arm)
        g = vfc.tuning.suggest_gains(arm, 0.0025, field, q0=np.deg2rad([45.0, 90.0]))
        print(g)  # the gains, and why
        ctrl = vfc.control.RobustVFC(field, **g.controller_kwargs(), torque_limits=arm.torque_limits)

    Args:
        robot: the controller's model of the arm.
        sample_time: T_s [s] of the controller.
        field: the joint field ϑ the controller will track, e.g.
            ``task_to_joint(circle, robot, nullspace=...)``; None: the region
            is the whole joint range.
        q0: the start of the flow (nq,); default the robot's neutral configuration.
        margin: ξ / min_xi kept on the region, >= 1 (default 2: the worst
            configuration's fast mode is deadbeat, none is faster).
        separation: 1 / (K_r ξ), > 0 (default 2).
        field_factor: K_r <= field_factor × ω_f, > 0.
        horizon: flow time [s] covered by the region (approach and a lap).
        spread: neighbours of the flow within ±spread [rad] per joint.
        sag_tolerance: task-space gravity deflection [m] left to the observer.
        torque_limits: (nv,) [N m] for the gravity load; default ``robot.torque_limits``.
        whole_range: also keep ξ >= min_xi over the whole joint range.
        Mbar: a given M̄ [kg m²] (scalar, (nv,) or SPD (nv, nv)) instead of the mean; None: derived.
        xi: a given ξ [s]; None: derived. A note says if it is below min_xi.
        Kr: a given K_r [1/s] (scalar or SPD); None: derived.
        samples: random configurations of the joint range (for ``whole_range``, or without a field).
        seed: seed (int >= 0) or ``numpy.random.Generator``.
        check: simulate the closed loop on the model (its friction, the torque
            limits, backward differences) and re-judge the gains where it went
            (needs a field).
        check_duration: seconds [s] of each closed-loop check.

    Returns:
        GainSuggestion with ``Mbar``, ``Kr``, ``xi``, ``model_estimate`` and the reasons.

    Raises:
        InputError: a bad argument, a field of another size, or a field that is
            not finite along its flow.
        ShapeError: ``Mbar``, ``Kr``, ``q0`` or ``torque_limits`` of the wrong size.
    """
    robot = _check_robot(robot)
    Ts = positive_scalar(sample_time, "sample_time", "s")
    margin = positive_scalar(margin, "margin")
    if margin < 1.0:
        raise InputError(f"margin must be >= 1 (ξ / min_xi), got {margin!r}", "margin")
    separation = positive_scalar(separation, "separation")
    field_factor = positive_scalar(field_factor, "field_factor")
    sag_tolerance = positive_scalar(sag_tolerance, "sag_tolerance", "m")
    check = flag(check, "check")
    check_duration = positive_scalar(check_duration, "check_duration", "s")
    limits = _limits(torque_limits, robot)
    assumptions: list[str] = []
    notes: list[str] = []

    # -- the region
    if field is None:
        if q0 is not None:
            robot.check_q(q0, "q0")
            assumptions.append("q0 is not used without a field")
        if check:
            raise InputError("check=True needs a field (the closed loop to simulate)", "check")
        region = joint_range_region(robot, samples, seed)
        assumptions.append("no field: M(q) is judged over the whole joint range")
    else:
        field = check_field(field, robot)
        if q0 is None:
            q0 = robot.neutral()
            assumptions.append("q0 = the robot's neutral configuration (none given)")
        region = flow_region(robot, field, q0, horizon, spread, seed=seed)
        assumptions.append(
            "the arm stays near the field's flow from q0 (the ideal loop, e_r = 0, follows it exactly)"
        )
        if region.outside_limits > 0:
            notes.append(_limits_note(robot, region))
    args = _Args(robot, Ts, field, margin, separation, field_factor, sag_tolerance, limits, samples, seed)
    g = _derive(args, region, whole_range, Mbar, xi, Kr, assumptions, notes, ())
    if check:
        assert field is not None
        g = _refine(args, g, check_duration, whole_range, Mbar, xi, Kr)
    if field is not None:
        remember_region(field, robot, g.region)
    return g


@dataclass(frozen=True)
class _Args:
    """The checked arguments of :func:`suggest_gains` that every derivation uses."""

    robot: Robot
    Ts: float
    field: JointField | None
    margin: float
    separation: float
    field_factor: float
    sag_tolerance: float
    limits: FloatArray
    samples: Any
    seed: Any


def _limits_note(robot: Robot, region: Region) -> str:
    """Which joint the flow takes out of its limits first, when, and how much of the flow is out."""
    lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    out = (region.path < lo - 1e-9) | (region.path > hi + 1e-9)
    k = int(np.argmax(np.any(out, axis=1)))
    i = int(np.argmax(out[k]))
    t = region.flow_time * k / max(len(region.path) - 1, 1)
    name = robot.model.names[int(np.searchsorted(robot.model.idx_qs.tolist(), i, side="right")) - 1]
    return (
        f"the field's flow from q0 leaves the joint limits: joint {name!r} at q = {region.path[k][i]:.4g} "
        f"(limits [{lo[i]:.4g}, {hi[i]:.4g}]) after {t:.3g} s of flow; {100 * region.outside_limits:.0f} % "
        "of the flow is outside them. The field does not know the limits (vfc_pin.fields.avoid(..., "
        "joint_limits=True) adds them); the gains are judged on the flow all the same"
    )


def _derive(
    a: _Args,
    region: Region,
    whole_range: bool,
    Mbar: Any,
    xi: Any,
    Kr: Any,
    assumptions: list[str],
    notes: list[str],
    refinement: tuple[str, ...],
) -> GainSuggestion:
    """The gains on ``region`` (the recipe of :func:`suggest_gains`, steps 1-4)."""
    robot, Ts, field, n = a.robot, a.Ts, a.field, a.robot.nv
    notes = list(notes)
    search = _Search.over(robot, region.samples)
    k = len(region.path)

    # -- M̄
    if Mbar is None:
        Mb = np.linalg.inv(np.linalg.inv(search.Ms[:k]).mean(axis=0))  # the harmonic mean
        Mb = 0.5 * (Mb + Mb.T)
        how_m = f"= (mean of M(q)⁻¹)⁻¹, the harmonic mean over the {k} points of the {region.kind}"
    else:
        Mb = gain_matrix(Mbar, n, "Mbar")
        how_m = "given"
    stack = _MbarStack(Mb, n)
    lam_lo = search.extremum(_similar_eigs(stack, 0), maximize=False)
    lam_hi = search.extremum(_similar_eigs(stack, -1), maximize=True)
    alpha = search.extremum(_lemma1_norm(stack), maximize=True, cls=Lemma1Result)
    assert isinstance(alpha, Lemma1Result)
    bound = WorstCase(Ts * float(lam_hi) / 2.0, lam_hi.q_worst, lam_hi.angles_worst)
    bound_range = min_xi(robot, Mb, Ts, samples=a.samples, seed=a.seed) if whole_range else None

    # -- ξ and K_r
    xi_v, how_xi = _choose_xi(xi, a.margin, bound, bound_range, region.kind, notes)
    omega = _field_rate(field, region.path) if field is not None else WorstCase(float("nan"))
    kr, kr_min, how_kr = _choose_kr(Kr, n, xi_v, a.separation, a.field_factor, float(omega))
    if isinstance(getattr(field, "field", None), PoseField):
        how_kr += "; ω_f is the pose field's, its orientation rates included"
    if field is not None and kr_min < 2.0 * float(omega):
        notes.append(
            f"K_r = {kr_min:.3g} 1/s is less than twice the field's fastest rate "
            f"ω_f = {float(omega):.3g} 1/s: expect the arm to lag where the field turns fast "
            "(a higher sample rate allows a smaller ξ and a larger K_r)"
        )
    if field is not None and float(omega) * Ts > 1.0:
        notes.append(
            f"the field changes faster than the sample rate on its flow "
            f"(ω_f T_s = {float(omega) * Ts:.3g} at q = {np.round(omega.q_worst, 3).tolist()}): "
            "a near-singular configuration?"
        )

    # -- φ̄
    sag, load = _gravity(robot, region.path, Mb, xi_v, kr_min, a.limits)
    model_estimate = robot if float(sag) > a.sag_tolerance else None
    if float(load) > 1.0:
        notes.append(
            f"gravity alone needs {100 * float(load):.0f} % of a joint's torque limit at "
            f"q = {np.round(load.q_worst, 3).tolist()}: no gains can hold the arm there"
        )
    # -- the judgement the controller's constructor makes, on the same region (given gains may fail it)
    verdict = judge(search, Mb, xi_v, Ts, f"on the region ({region.describe()})")
    notes += [f"{m} (the controller's constructor will warn the same)" for m in verdict.messages]
    assumptions = [
        *assumptions,
        "M(q) and g(q) of the robot's model; friction and payload are left to the observer",
        "the sampling bound min_xi is the frozen-q explicit Euler observer's: necessary, not sufficient",
    ]
    return GainSuggestion(
        Mbar=Mb,
        Kr=kr,
        xi=xi_v,
        model_estimate=model_estimate,
        sample_time=Ts,
        margin=a.margin,
        separation=a.separation,
        min_xi=bound,
        min_xi_range=bound_range,
        lambda_min=lam_lo,
        lambda_max=lam_hi,
        alpha=alpha,
        field_rate=float(omega),
        gravity_sag=sag,
        sag_tolerance=a.sag_tolerance,
        gravity_load=load,
        region=region,
        assumptions=tuple(dict.fromkeys(assumptions)),
        notes=tuple(dict.fromkeys(notes)),
        refinement=refinement,
        robot=robot,
        _how=(how_m, how_xi, how_kr),
    )


#: most closed-loop rounds of ``check=True``
_CHECK_ROUNDS = 3


def _refine(
    a: _Args, g: GainSuggestion, duration: float, whole_range: bool, Mbar: Any, xi: Any, Kr: Any
) -> GainSuggestion:
    """``check=True``: simulate the gains on the model, re-judge them where the closed loop went.

    Each round simulates ``duration`` seconds of the robust VFC on the robot's
    own model (its friction, stick-slip, if it has any; the torque limits;
    backward-difference velocities), from q0 at rest. If the run diverged, ξ
    is doubled (K_r follows); if it left the region, its states are added
    to the region and the gains derived again. Given gains are not changed.
    """
    from ..control import RobustVFC  # the controllers import the tuning (their constructor's check)
    from ..simulate import simulate

    robot, field = a.robot, a.field
    assert field is not None and g.region.q0 is not None
    friction = bool(np.any(robot.viscous_friction > 0) or np.any(robot.coulomb_friction > 0))
    log: list[str] = []
    base_notes = [n for n in g.notes if "constructor will warn" not in n]
    for _ in range(_CHECK_ROUNDS):
        ctrl = RobustVFC(field, **g.controller_kwargs(), torque_limits=a.limits, check_gains=False)
        res = simulate(
            robot,
            ctrl,
            g.region.q0,
            duration=duration,
            sample_time=a.Ts,
            friction=friction,
            torque_limits=a.limits,
            velocity="backward_difference",
            progress=False,
        )
        s = res.summary(transient=duration / 2.0)
        ran = (
            f"{duration:g} s on the model ({'with its friction' if friction else 'no friction in it'}, "
            f"torque limits, backward-difference velocities) with ξ = {1e3 * g.xi:.4g} ms, "
            f"K_r = {_kr_text(g.Kr)} 1/s"
        )
        if np.isfinite(s.get("max_distance", np.nan)):
            ran += f": {1e3 * s['max_distance']:.3g} mm off the curve after {duration / 2:g} s"
        if "max_orientation_error" in s:
            ran += f", {np.rad2deg(s['max_orientation_error']):.3g}° of orientation"
        if res.diverged:
            log.append(f"{ran}; it diverged at {res.diverged_time:.3g} s ({res.diverged_reason})")
            if xi is not None:
                log.append("ξ was given: not changed")
                break
            new_xi = 2.0 * g.xi
            log.append(f"ξ doubled to {1e3 * new_xi:.4g} ms (K_r follows): the sampled loop was too fast")
            g = _derive(a, g.region, whole_range, Mbar, new_xi, Kr, list(g.assumptions), base_notes, ())
            continue
        seen = check_region(res, g, warn=False)
        if seen.ok:
            log.append(f"{ran}; the arm stayed in the region: nothing changed")
            break
        log.append(f"{ran}; {seen.messages[0]}")
        region = g.region.with_states(
            robot, res.q[:: max(1, len(res) // 100)], "the closed-loop check visited"
        )
        before = (g.xi, g.Kr)
        g = _derive(a, region, whole_range, Mbar, xi, Kr, list(g.assumptions), base_notes, ())
        log.append(
            f"re-derived with those states in the region: ξ {1e3 * before[0]:.4g} -> {1e3 * g.xi:.4g} ms, "
            f"K_r {_kr_text(before[1])} -> {_kr_text(g.Kr)} 1/s"
        )
    return replace(g, refinement=tuple(log))


__all__ = ["GainSuggestion", "suggest_gains"]
