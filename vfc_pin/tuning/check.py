"""Warnings for gains the sampled robust VFC will not run well with: :func:`check_gains`."""

from __future__ import annotations

import warnings
import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checks import FloatArray, gain_matrix, positive_scalar
from ..exceptions import InputError
from ..robot import Robot
from ._search import WorstCase, _check_int, _MbarStack, _Search, _similar_eigs
from .region import flow_region, joint_range_region, remembered_region

#: random configurations of the joint range a check uses by default (cheap enough for a constructor)
CHECK_SAMPLES = 256
#: M̄ counts as far below M(q) when the median of λ_min(M⁻¹M̄) over the region is below 1 / FAR
FAR = 10.0

_Lambdas = tuple[WorstCase, WorstCase, float]
"""(max λ_max, min λ_min, median λ_min) of M⁻¹M̄ over a search."""


class _RangeCache:
    """A joint-range search (configurations and their M(q)) and the λ of the M̄ checked on it."""

    def __init__(self, search: _Search) -> None:
        self.search = search
        self.lambdas: dict[bytes, _Lambdas] = {}


# Kept per robot, for repeated checks (a sweep's constructors).
_RANGE_CACHE: weakref.WeakKeyDictionary[Robot, dict[tuple[int, int], _RangeCache]] = (
    weakref.WeakKeyDictionary()
)
#: M̄ kept per cached search
_MAX_CACHED_MBAR = 64


class GainWarning(UserWarning):
    """Gains that the sampled robust VFC is unlikely to run well with (see :func:`check_gains`)."""


@dataclass(frozen=True)
class GainCheck:
    """What :func:`check_gains` found.

    Attributes:
        xi: the controller's ξ [s].
        min_xi: T_s max λ_max(M⁻¹M̄)/2 over the region [s] (None if not checked).
        lambda_min: min over the region of λ_min(M⁻¹M̄) (None if not checked).
        lambda_min_median: the median over the region of λ_min(M⁻¹M̄) (NaN if not checked).
        region: where it was judged (the words the messages use), or why nothing was checked.
        messages: one sentence per problem found (empty: none).
    """

    xi: float
    min_xi: WorstCase | None
    lambda_min: WorstCase | None
    lambda_min_median: float
    region: str
    messages: tuple[str, ...]

    @property
    def ok(self) -> bool:
        """No problem found."""
        return not self.messages


def _lambdas(search: _Search, Mbar: FloatArray) -> _Lambdas:
    stack = _MbarStack(Mbar, search.robot.nv)
    lam_hi = search.extremum(_similar_eigs(stack, -1), maximize=True)
    lam_lo = search.extremum(_similar_eigs(stack, 0), maximize=False)
    return lam_hi, lam_lo, float(np.median(search.values(_similar_eigs(stack, 0))))


def _range_lambdas(robot: Robot, samples: int, seed: int, Mbar: FloatArray) -> _Lambdas:
    per_robot = _RANGE_CACHE.setdefault(robot, {})
    key = (samples, seed)
    if key not in per_robot:
        per_robot[key] = _RangeCache(_Search.over(robot, joint_range_region(robot, samples, seed).samples))
    cache = per_robot[key]
    mkey = Mbar.tobytes()
    if mkey not in cache.lambdas:
        if len(cache.lambdas) >= _MAX_CACHED_MBAR:
            cache.lambdas.clear()
        cache.lambdas[mkey] = _lambdas(cache.search, Mbar)
    return cache.lambdas[mkey]


def judge(
    search: _Search, Mbar: FloatArray, xi: float, sample_time: float, where: str, region: str = ""
) -> GainCheck:
    """The one judgement of (ξ, M̄) at T_s over a search's configurations; ``where`` names them.

    Used by :func:`check_gains` (the controllers' constructors) and by
    :func:`~vfc_pin.tuning.suggest_gains` on its own gains, so that both
    apply the same criteria (see :func:`check_gains`) to the same region.
    ``region`` describes the configurations for :attr:`GainCheck.region`
    (default: ``where``).
    """
    return _judge_lambdas(*_lambdas(search, Mbar), xi, sample_time, where, region or where)


def _judge_lambdas(
    lam_hi: WorstCase,
    lam_lo: WorstCase,
    median: float,
    xi: float,
    sample_time: float,
    where: str,
    region: str,
) -> GainCheck:
    """The criteria of :func:`judge` on the λ of M⁻¹M̄ over a region (see :func:`check_gains`)."""
    bound = WorstCase(sample_time * float(lam_hi) / 2.0, lam_hi.q_worst, lam_hi.angles_worst)
    messages = []
    if xi < float(bound):
        messages.append(
            f"xi = {1e3 * xi:.4g} ms is below the sampling bound min_xi = T_s λ_max(M⁻¹M̄)/2 = "
            f"{1e3 * float(bound):.4g} ms {where} (largest at q = {np.round(bound.q_worst, 3).tolist()}): "
            "the sampled observer is unstable there; raise xi, or see vfc_pin.tuning.suggest_gains"
        )
    if median < 1.0 / FAR:
        messages.append(
            f"Mbar is far below the inertia {where}: the median of λ_min(M⁻¹M̄) is {median:.3g} "
            f"(smallest {float(lam_lo):.3g}), so the observer and the velocity loop run about "
            f"{1.0 / median:.0f} times slower than designed in some direction and gravity pulls the arm "
            "off; see vfc_pin.tuning.suggest_gains"
        )
    return GainCheck(xi, bound, lam_lo, median, region, tuple(messages))


def check_gains(
    controller: Any,
    q0: Any = None,
    *,
    samples: int = CHECK_SAMPLES,
    seed: int = 0,
    horizon: float = 20.0,
    spread: float = 0.1,
    warn: bool = True,
    stacklevel: int = 2,
) -> GainCheck:
    """Check a robust controller's ξ and M̄ against the inertia of its robot; warn about problems.

    Two checks, on a region of configurations that the message names:

    - with ``q0``: the flow of the controller's field from ``q0`` (see
      :func:`vfc_pin.tuning.region.flow_region`);
    - else, if :func:`~vfc_pin.tuning.suggest_gains` judged gains for this
      field: the region it judged (its flow from its ``q0``, and any states
      its closed-loop check added), so that the tuner's gains are judged
      where the tuner judged them;
    - else ``samples`` random configurations of the joint range.

    The criteria (``judge``, shared with ``suggest_gains``):

    - **ξ below the sampling bound**: ξ < min_xi = T_s max λ_max(M⁻¹M̄)/2
      (:func:`~vfc_pin.tuning.min_xi`), where the Euler-sampled observer's
      fast mode is unstable. Both numbers are in the message.
    - **M̄ far below the inertia the field meets**: the median over the
      region of λ_min(M⁻¹M̄) below 1/10, i.e. in most configurations some
      direction's inertia is under-estimated more than tenfold; the
      observer (rate λ/ξ) and the velocity loop (λK_r) then run that much
      slower than designed and gravity pulls the arm off (Lemma 1's scalar
      M̄ on a 3-link arm lets it fall). An over-estimated M̄ only raises
      min_xi, which the first check covers.

    The robot is the field's (``controller.field.robot``), else the
    controller's ``model_estimate``; a controller with neither, or with a
    callable M̄(q), is not checked. The joint-range samples and their M(q)
    are kept per robot, and the result per M̄, so repeated checks (a sweep's
    constructors) cost little.

    Args:
        controller: a :class:`~vfc_pin.control.RobustVFC` or ``PIVFC`` (anything
            with ``Mbar``, ``xi``, ``sample_time`` and ``field``).
        q0: start of the field's flow (nq,); None: the tuner's region for this
            field, else the joint range.
        samples: random configurations of the joint range.
        seed: their seed (int >= 0).
        horizon: flow time [s] (with ``q0``).
        spread: neighbours of the flow within ±spread [rad] (with ``q0``).
        warn: emit a :class:`GainWarning` per problem found.
        stacklevel: passed to :func:`warnings.warn` (2: the caller's line).

    Returns:
        GainCheck with the numbers, the region judged and the messages.

    Raises:
        InputError: ``controller`` has no ξ/M̄/T_s, or a bad argument.
    """
    for attr in ("Mbar", "xi", "sample_time", "field"):
        if not hasattr(controller, attr):
            raise InputError(
                f"controller must be a robust VFC (RobustVFC or PIVFC) with Mbar, xi and sample_time; "
                f"{type(controller).__name__} has no {attr!r}",
                "controller",
            )
    xi = float(controller.xi)
    field = controller.field
    robot = getattr(field, "robot", None)
    if not isinstance(robot, Robot):
        robot = getattr(controller, "model_estimate", None)
    skip = ""
    if not isinstance(robot, Robot):
        skip = "not checked: neither the field nor the controller has a robot model"
    elif getattr(controller, "Mbar_fn", None) is not None:
        skip = "not checked: M̄(q) is a callable"
    elif (robot.nq, robot.nv) != (field.nq, field.nv):
        skip = "not checked: the robot and the field differ in size"
    if skip:
        return GainCheck(xi, None, None, float("nan"), skip, ())
    assert isinstance(robot, Robot)
    samples = _check_int(samples, "samples", 1)
    seed = _check_int(seed, "seed", 0)
    stacklevel = _check_int(stacklevel, "stacklevel", 1)
    Ts = positive_scalar(controller.sample_time, "sample_time", "s")
    Mbar: FloatArray = np.asarray(controller.Mbar, dtype=float)
    Mbar = gain_matrix(Mbar, robot.nv, "Mbar")
    kept = remembered_region(field, robot) if q0 is None else None
    if q0 is not None or kept is not None:
        reg = kept if kept is not None else flow_region(robot, field, q0, horizon, spread, seed=seed)
        origin = "the region suggest_gains judged for this field" if kept is not None else "the region"
        text = reg.describe()
        res = judge(_Search.over(robot, reg.samples), Mbar, xi, Ts, f"on {origin}: {text}", text)
    else:
        lam_hi, lam_lo, median = _range_lambdas(robot, samples, seed, Mbar)
        text = f"{samples} random configurations within the joint limits"
        res = _judge_lambdas(lam_hi, lam_lo, median, xi, Ts, f"over the joint range ({text})", text)
    if warn:
        for m in res.messages:
            warnings.warn(m, GainWarning, stacklevel=stacklevel)
    return res


__all__ = ["CHECK_SAMPLES", "GainCheck", "GainWarning", "check_gains", "judge"]


#: states of a run at most examined by :func:`check_region` (evenly spaced)
REGION_CHECK_STATES = 200


@dataclass(frozen=True)
class RegionCheck:
    """What :func:`check_region` found on a closed-loop run.

    Attributes:
        left_time: first time [s] the run was farther than the region's spread
            from every configuration of the region (NaN if it never was).
        left_q: the state q (nq,) at that time (empty if it never left).
        offset: how far [rad] (∞-norm of the joint offset) that state is from the region.
        min_xi: T_s max λ_max(M⁻¹M̄)/2 over the run's states [s], with where.
        messages: one sentence per problem (empty: none).
    """

    left_time: float
    left_q: FloatArray
    offset: float
    min_xi: WorstCase
    messages: tuple[str, ...]

    @property
    def ok(self) -> bool:
        """The run stayed where its gains were judged, and ξ is above the bound on every state it visited."""
        return not self.messages


def check_region(
    result: Any, gains: Any, *, states: int = REGION_CHECK_STATES, warn: bool = True, stacklevel: int = 2
) -> RegionCheck:
    """Whether a closed-loop run stayed in the region its gains were judged on; one warning if not.

    ``gains`` is a :class:`~vfc_pin.tuning.GainSuggestion` (its region, M̄,
    ξ and T_s). Up to ``states`` evenly spaced states of the run are compared
    with the region's configurations: the first farther than the region's
    spread from all of them is named (time and q), and the sampling bound
    min_xi = T_s λ_max(M⁻¹M̄)/2 is evaluated on the visited states. At most
    one :class:`GainWarning` is emitted per call, naming the state; it says
    whether ξ still clears the bound there. ``suggest_gains(..., check=True)``
    runs the same check on a simulation of its own and re-judges the gains
    with the visited states included.

    Args:
        result: a :class:`~vfc_pin.SimulationResult` of the controller built
            with these gains.
        gains: the :class:`~vfc_pin.tuning.GainSuggestion` it was built with.
        states: states of the run examined, >= 1.
        warn: emit the warning.
        stacklevel: passed to :func:`warnings.warn`.

    Returns:
        RegionCheck.

    Raises:
        InputError: ``result`` or ``gains`` of the wrong kind or size.
    """
    from ..result import SimulationResult  # the result module imports nothing of the tuning

    if not isinstance(result, SimulationResult):
        raise InputError(f"result must be a vfc_pin.SimulationResult, got {type(result).__name__}", "result")
    region, robot = getattr(gains, "region", None), getattr(gains, "robot", None)
    if region is None or not isinstance(robot, Robot) or not hasattr(gains, "Mbar"):
        raise InputError(
            f"gains must be a vfc_pin.tuning.GainSuggestion, got {type(gains).__name__}", "gains"
        )
    if result.nq != robot.nq:
        raise InputError(f"result has nq = {result.nq}, but the gains' robot has nq = {robot.nq}", "result")
    states = _check_int(states, "states", 1)
    stacklevel = _check_int(stacklevel, "stacklevel", 1)
    idx = np.unique(np.linspace(0, len(result) - 1, states).astype(int))
    Q, T = result.q[idx], result.t[idx]
    Q = Q[np.all(np.isfinite(Q), axis=1)]
    search = _Search.over(robot, Q)
    lam = search.extremum(_similar_eigs(_MbarStack(gains.Mbar, robot.nv), -1), maximize=True)
    bound = WorstCase(gains.sample_time * float(lam) / 2.0, lam.q_worst, lam.angles_worst)
    tol = max(region.spread, 1e-3) * (1.0 + 1e-9)
    left_t, left_q, offset = float("nan"), np.zeros(0), 0.0
    for t, q in zip(T, Q, strict=False):
        off = region.distance(robot, q)
        if off > tol:
            left_t, left_q, offset = float(t), q.copy(), off
            break
    messages = []
    if np.isfinite(left_t):
        verdict = (
            f"ξ = {1e3 * gains.xi:.4g} ms still clears the sampling bound on the run's states "
            f"({1e3 * float(bound):.4g} ms)"
            if gains.xi >= float(bound)
            else f"ξ = {1e3 * gains.xi:.4g} ms is below the sampling bound on the run's states, "
            f"{1e3 * float(bound):.4g} ms at q = {np.round(bound.q_worst, 3).tolist()}: re-tune with "
            "suggest_gains(..., check=True)"
        )
        messages.append(
            f"the arm left the region its gains were judged on at t = {left_t:.3g} s, "
            f"q = {np.round(left_q, 3).tolist()} ({offset:.3g} rad from the nearest configuration of "
            f"{region.describe()}); {verdict}"
        )
    elif gains.xi < float(bound):
        messages.append(
            f"ξ = {1e3 * gains.xi:.4g} ms is below the sampling bound on the run's states, "
            f"{1e3 * float(bound):.4g} ms at q = {np.round(bound.q_worst, 3).tolist()}"
        )
    if warn and messages:
        warnings.warn(messages[0], GainWarning, stacklevel=stacklevel)
    return RegionCheck(left_t, left_q, offset, bound, tuple(messages))


__all__ += ["RegionCheck", "check_region"]
