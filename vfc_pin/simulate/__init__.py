"""The closed loop: a sampled controller on a plant that is not its model.

One package, one concept per module:

- :mod:`~vfc_pin.simulate.plant`: the arm's dynamics, friction and the RK4 step rule;
- :mod:`~vfc_pin.simulate.sensors`: encoders, noise and the velocity estimate;
- :mod:`~vfc_pin.simulate.loop`: the reference loop, which calls the controller's own ``step``;
- :mod:`~vfc_pin.simulate.fastn`: the loop of the compiled laws (the controller's kernel, the fused plant);
- :mod:`~vfc_pin.simulate.mujoco`: the plant integrated by MuJoCo (``engine="mujoco"``, optional extra);
- :mod:`~vfc_pin.simulate.recorder`: the trace as a :class:`~vfc_pin.SimulationResult`.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checks import FloatArray, flag, positive_scalar, same_dims
from ..control.base import Controller
from ..control.saturation import check_limits
from ..exceptions import InputError, SimulationDiverged, VfcWarning
from ..result import SimulationResult, one_line
from ..robot import COULOMB_WIDTH, Robot
from . import budget, fastn
from .loop import Trace, run_reference
from .loop import actuator_lag as actuator_lag_fn
from .plant import FRICTION_MODELS, Plant, friction_model
from .recorder import assemble, progress_bar
from .sensors import Sensors

#: the engines ``simulate(engine=...)`` accepts
ENGINES = ("auto", "reference", "fastn", "mujoco", "fast2")
#: engines that were merged into another, and which: asked for, they warn (FutureWarning) and run it
RETIRED_ENGINES = {"fast2": "fastn"}
#: the ``engine_options`` of ``engine="mujoco"`` (keywords of :class:`~vfc_pin.simulate.mujoco.MujocoPlant`)
MUJOCO_OPTIONS = ("integrator", "timestep", "joint_limits", "contacts")

__all__ = ["ENGINES", "Options", "actuator_limits", "check_controller", "check_options", "simulate"]


def simulate(
    plant: Robot,
    controller: Controller,
    q0: Any,
    v0: Any = None,
    duration: float = 10.0,
    sample_time: float | None = None,
    *,
    friction: bool | str = False,
    coulomb_width: float | None = None,
    torque_limits: Any = None,
    encoder_counts: Any = None,
    velocity: str = "true",
    noise_std: Any = None,
    seed: int | None = 0,
    substeps: int | None = None,
    divergence_speed: float = 100.0,
    raise_on_divergence: bool = False,
    progress: bool | None = None,
    engine: str = "auto",
    engine_options: Mapping[str, Any] | None = None,
    disturbance: Callable[[float], Any] | None = None,
    actuator_lag: float | None = None,
) -> SimulationResult:
    """Simulate the sampled closed loop of ``controller`` on ``plant``.

    At each sample t_k = k T_s the controller sees the measured (q, v) and
    returns τ_k; the plant applies sat(τ_k) (actuator limits) until t_{k+1}.

    Plant options (each off by default):

    - ``friction=True`` (or ``"coulomb"``): the plant's viscous and Coulomb
      friction, F_v q̇ + F_c sign(q̇) while a joint slides, with stiction: a
      joint at rest stays at rest (exactly, no creep) while the torque needed
      to hold it is within ±F_c, and breaks away otherwise. Integrated event
      by event, with no smoothing width: RK4 between events, the instants
      where a joint stops found by root finding, the stick/slip decision
      solved exactly (see :class:`~vfc_pin.simulate.plant.Plant`), so the
      cost is that of the frictionless arm plus a few steps per stop,
      however light a joint. ``friction="smooth"`` is the former model,
      F_v q̇ + F_c tanh(q̇ / v_s) with ``coulomb_width`` v_s (0.02 rad/s by
      default): no stiction (near q̇ = 0 the arm creeps against a torque
      F_c q̇ / v_s), and a cost that grows as F_c / (v_s · inertia).
      The coefficients are the plant's ``viscous_friction`` and
      ``coulomb_friction``: read from its URDF's ``<dynamics damping=...
      friction=...>``, or given with ``plant.with_friction(viscous=...,
      coulomb=...)`` (``model.damping`` / ``model.friction`` of the
      Pinocchio model are not read). A plant with no friction warns
      (:class:`~vfc_pin.exceptions.VfcWarning`).
    - ``torque_limits``: True for the plant's URDF ``effort`` limits, or an
      (nv,) array [N m]; the torque that acts is the saturated one.
    - ``encoder_counts``: counts per revolution per joint (e.g. the paper's
      (1 024 000, 655 360)); measured angles are rounded to the encoder step.
    - ``noise_std``: seeded Gaussian noise on measured positions [rad]; the
      same ``seed`` gives the identical run.
    - ``velocity``: "true" (the plant's q̇) or "backward_difference" of the
      measured positions at T_s, (q_k − q_{k−1}) / T_s (the paper's way).
    - ``actuator_lag`` T_a [s]: the torque that acts follows the saturated
      command through a first-order lag T_a τ̇_a = sat(τ_k) − τ_a, solved
      exactly under the command held over each sample; the plant is held at
      the sample's mean of that exponential (its exact impulse), and the lag
      starts at the first command (:func:`~vfc_pin.simulate.loop.actuator_lag`).
      The controller does not see it: unmodelled actuator dynamics (Sec. V-D).
    - ``disturbance``: a function t -> (nv,) external torque [N m] (a push),
      evaluated at t_k and held over the sample, added to the actuator's
      torque on the plant only; ``tau`` records the actuator's torque.

    Model mismatch: pass a plant that differs from the controller's model,
    e.g. ``arm.with_payload(2.0)`` or ``arm.with_scaled_masses(1.2)``.

    Integration: classical RK4 on Pinocchio's ABA under the held torque,
    one step per 2.5 ms at least. With ``friction=True``, stops and the
    stick/slip decisions come on top (``info["friction_events"]`` counts
    them), and a light joint's stiff viscous friction is integrated
    exponentially (ETDRK4) instead of by more steps. On the paper's arm one
    step per sample agrees with eight to 6e-12 rad, and the plant agrees
    with a tight solve_ivp of the smooth model to O(v_s) (4e-5 rad at
    v_s = 1e-5 rad/s over 1 s), the gap shrinking with v_s
    (tests/simulate/test_friction.py). With ``friction="smooth"`` the number
    of steps per sample adapts to the tanh's local stiffness: enough that
    h · stiffness <= 0.5 where some joint's speed is near zero; this agrees
    with solve_ivp on the same model to ~4e-8 rad over 5 s (~4e-11 rad
    without friction; tests/simulate/test_simulate.py). ``substeps=n``
    fixes n steps per sample instead; fewer than the plant's stiffness needs
    (h · rate <= 0.5) draws a :class:`~vfc_pin.exceptions.VfcWarning`
    with the number that would do. With encoder quantization a state change
    of 1e-10 rad can flip a count, so per-sample maxima of two such runs
    differ at the percent level whatever the integrator: that is the
    quantized measurement's resolution, not the integration's.

    A run that blows up (non-finite torque or state, a joint faster than
    ``divergence_speed`` [rad/s], or a Pinocchio failure) stops, and the
    result is marked ``diverged`` with the time and reason (or
    :class:`~vfc_pin.exceptions.SimulationDiverged` is raised if asked).

    Args:
        plant: the simulated arm.
        controller: any :class:`~vfc_pin.control.Controller`.
        q0: initial configuration (nq,) [rad].
        v0: initial velocity (nv,) [rad/s], default 0.
        duration: simulated time [s], at least one sample; rounded to a
            whole number of samples (with a VfcWarning when that changes it).
            A run whose record would not fit in
            :data:`~vfc_pin.simulate.budget.MAX_RUN_BYTES` (4 GiB) is refused
            before it starts, with how long a run fits (:mod:`~vfc_pin.simulate.budget`).
        sample_time: T_s [s]; default the controller's.
        friction: False, True (= "coulomb", stick and slip) or "smooth" (see above).
        coulomb_width: v_s [rad/s] of ``friction="smooth"`` (default 0.02; an
            error with another model).
        torque_limits: True, None/False, or (nv,) actuator limits [N m].
        encoder_counts: counts per revolution, scalar or (nv,).
        velocity: "true" or "backward_difference".
        noise_std: position noise standard deviation [rad], scalar or (nv,).
        seed: seed of the measurement noise.
        substeps: fixed RK4 steps per sample (default: the step rule, see above),
            at most ``budget.MAX_SUBSTEPS`` and ``budget.MAX_RK4_STEPS`` in all.
        divergence_speed: joint speed [rad/s] taken as divergence.
        raise_on_divergence: raise SimulationDiverged instead of marking the result.
        progress: tqdm bar; None shows it when stderr is a terminal and the run
            takes more than 2 s of wall time.
        engine: which engine runs the loop (recorded in ``info["engine"]``):
            ``"reference"``, the loop of :mod:`vfc_pin.simulate.loop` that calls
            the controller's own ``step``; ``"fastn"``, the compiled loop
            (:mod:`vfc_pin.simulate.fastn`): the controller's law through its
            public :meth:`~vfc_pin.control.Controller.kernel` (the same compiled
            body its ``step`` calls), the field through its public
            ``velocity_and_rate``, the plant's stages fused between Pinocchio's
            calls (the reference plant's bits), for arms whose configuration is a
            vector; ``"auto"`` (default), ``"fastn"`` where it can run, else
            ``"reference"``; ``"mujoco"``, the reference
            loop on a plant integrated by MuJoCo (:mod:`vfc_pin.simulate.mujoco`,
            ``pip install "vfc_pin[mujoco]"``): the same sensors, torque limits
            and result; ``friction=True`` is MuJoCo's ``damping`` and
            ``frictionloss`` (``coulomb_width`` is not used); MuJoCo's RK4 takes
            ``substeps`` steps per sample (default: steps of at most 2 ms).
            ``disturbance`` and ``actuator_lag`` act alike on every engine.
        engine_options: for ``engine="mujoco"``, keywords of
            :class:`~vfc_pin.simulate.mujoco.MujocoPlant`: ``integrator``
            ("RK4", "Euler", "implicit", "implicitfast"), ``timestep`` [s],
            ``joint_limits``, ``contacts``; recorded in ``info["mujoco"]``.
        disturbance: function t [s] -> (nv,) external torque [N m], or None.
        actuator_lag: first-order actuator time constant T_a [s] > 0, or None.

    Returns:
        A :class:`~vfc_pin.SimulationResult` with one row per sample; its
        ``info`` records the options (``friction_model``: None, "coulomb" or
        "smooth"), the RK4 steps taken, the friction events and the wall time.
    """
    opts = check_options(
        plant,
        controller,
        q0,
        v0,
        duration,
        sample_time,
        friction=friction,
        coulomb_width=coulomb_width,
        torque_limits=torque_limits,
        encoder_counts=encoder_counts,
        velocity=velocity,
        noise_std=noise_std,
        seed=seed,
        substeps=substeps,
        divergence_speed=divergence_speed,
        raise_on_divergence=raise_on_divergence,
        progress=progress,
        engine=engine,
        engine_options=engine_options,
        disturbance=disturbance,
        actuator_lag=actuator_lag,
    )
    sensors = Sensors(plant, encoder_counts, noise_std, velocity, seed, opts.Ts)
    chosen, model, advance, engine_info = _engine(opts, sensors)
    tr, wall = _run(opts, chosen, model, advance, sensors)
    return _record(opts, tr, chosen, model, engine_info, wall)


@dataclass(frozen=True)
class Options:
    """The arguments of :func:`simulate`, checked once (see its docstring for each)."""

    plant: Robot
    controller: Controller
    q0: FloatArray
    v0: FloatArray
    Ts: float
    N: int
    friction: bool | str
    fmodel: str | None
    width: float
    limits: FloatArray | None
    encoder_counts: Any
    velocity: str
    noise_std: Any
    seed: int | None
    substeps: int | None
    divergence_speed: float
    raise_on_divergence: bool
    progress: bool | None
    engine: str
    engine_options: Mapping[str, Any] | None
    disturbance: Callable[[float], Any] | None
    lag_time: float | None


def check_options(
    plant: Any,
    controller: Any,
    q0: Any,
    v0: Any,
    duration: Any,
    sample_time: Any,
    *,
    friction: Any,
    coulomb_width: Any,
    torque_limits: Any,
    encoder_counts: Any,
    velocity: Any,
    noise_std: Any,
    seed: Any,
    substeps: Any,
    divergence_speed: Any,
    raise_on_divergence: Any,
    progress: Any,
    engine: Any,
    engine_options: Any,
    disturbance: Any,
    actuator_lag: Any,
) -> Options:
    """Every argument of :func:`simulate` checked, and the run's size planned, before any work.

    (The sensors' arguments are checked by :class:`~vfc_pin.simulate.sensors.Sensors`.)
    """
    if not isinstance(plant, Robot):
        raise InputError(f"plant must be a vfc_pin.Robot, got {type(plant).__name__}", "plant")
    Ts = check_controller(controller, plant, sample_time, "the plant")
    duration = positive_scalar(duration, "duration", "s")
    q = plant.check_q(q0, "q0").copy()
    plant.check_within_limits(q, "q0")
    v = np.zeros(plant.nv) if v0 is None else plant.check_v(v0, "v0").copy()
    fmodel = friction_model(friction)
    if fmodel == "invalid":
        raise InputError(
            f"friction must be False, True (= 'coulomb': stick and slip) or one of "
            f"{', '.join(map(repr, FRICTION_MODELS))}, got {friction!r}",
            "friction",
        )
    if coulomb_width is not None:
        coulomb_width = positive_scalar(coulomb_width, "coulomb_width", "rad/s")
        if fmodel != "smooth":
            raise InputError(
                f"coulomb_width is the width v_s of the smooth model and needs friction='smooth' "
                f"(got friction={friction!r}; the stick-slip model has no width)",
                "coulomb_width",
            )
    width = COULOMB_WIDTH if coulomb_width is None else coulomb_width
    divergence_speed = positive_scalar(divergence_speed, "divergence_speed", "rad/s")
    limits = actuator_limits(plant, torque_limits)
    if substeps is not None and (
        isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or substeps < 1
    ):
        raise InputError(f"substeps must be an integer >= 1 or None, got {substeps!r}", "substeps")
    if not isinstance(engine, str) or engine not in ENGINES:
        raise InputError(f"engine must be one of {', '.join(map(repr, ENGINES))}, got {engine!r}", "engine")
    if engine in RETIRED_ENGINES:
        warnings.warn(
            f"engine={engine!r} is retired: it ran its own copies of the laws; the compiled engine "
            f"{RETIRED_ENGINES[engine]!r} runs the laws' one bodies, as fast; use engine="
            f"{RETIRED_ENGINES[engine]!r} (or 'auto')",
            FutureWarning,
            stacklevel=4,
        )
        engine = RETIRED_ENGINES[engine]
    if disturbance is not None and not callable(disturbance):
        raise InputError(
            f"disturbance must be a function t -> (nv,) torque [N m] or None, "
            f"got {type(disturbance).__name__}",
            "disturbance",
        )
    lag_time = None if actuator_lag is None else positive_scalar(actuator_lag, "actuator_lag", "s")
    substeps = None if substeps is None else int(substeps)
    N = budget.plan(duration, Ts, plant.nq, plant.nv, plant.task_dim, substeps)  # it fits, before any work
    return Options(
        plant,
        controller,
        q,
        v,
        Ts,
        N,
        friction,
        fmodel,
        width,
        limits,
        encoder_counts,
        velocity,
        noise_std,
        seed,
        substeps,
        divergence_speed,
        flag(raise_on_divergence, "raise_on_divergence"),
        progress,
        engine,
        engine_options,
        disturbance,
        lag_time,
    )


def check_controller(controller: Any, robot: Robot, sample_time: Any, other: str) -> float:
    """The sample time T_s [s] of a run of ``controller`` on ``robot`` (``other`` names it in messages).

    InputError unless ``controller`` is a :class:`~vfc_pin.control.Controller` of the robot's (nq, nv)
    and ``sample_time`` (default the controller's) agrees with the controller's own.
    """
    if not isinstance(controller, Controller):
        raise InputError(
            f"controller must be a vfc_pin.control.Controller, got {type(controller).__name__}", "controller"
        )
    same_dims("controller", "is for", (controller.nq, controller.nv), (robot.nq, robot.nv), other)
    if sample_time is None:
        if not controller.sample_time:
            raise InputError("sample_time must be given [s] (the controller has none)", "sample_time")
        sample_time = controller.sample_time
    Ts = positive_scalar(sample_time, "sample_time", "s")
    if controller.sample_time and abs(controller.sample_time - Ts) > 1e-12 * Ts:
        raise InputError(
            f"sample_time = {Ts:g} s differs from the controller's {controller.sample_time:g} s",
            "sample_time",
        )
    return Ts


def actuator_limits(plant: Robot, torque_limits: Any) -> FloatArray | None:
    """``torque_limits`` as (nv,) limits [N m] or None: True is the URDF's ``effort``, False/None none."""
    if torque_limits is True:
        return check_limits(plant.torque_limits, plant.nv, "torque_limits")
    if torque_limits is False or torque_limits is None:
        return None
    return check_limits(torque_limits, plant.nv)


def _engine(opts: Options, sensors: Sensors) -> tuple[str, Plant | None, Any, dict[str, Any]]:
    """(the engine, the plant model or None for MuJoCo, MuJoCo's advancer or None, MuJoCo's info)."""
    plant, fmodel, substeps = opts.plant, opts.fmodel, opts.substeps
    if opts.engine == "mujoco":
        if fmodel == "smooth":
            raise InputError(
                "friction='smooth' is this package's tanh plant; engine='mujoco' has MuJoCo's own dry "
                "friction (friction=True)",
                "friction",
            )
        _warn_plant(plant, None, opts.friction, fmodel, substeps)
        advance, info = _mujoco_plant(plant, opts.Ts, fmodel is not None, substeps, opts.engine_options)
        return "mujoco", None, advance, info
    if opts.engine_options:
        raise InputError(
            f"engine_options are for engine='mujoco', got {dict(opts.engine_options)!r} "
            f"for engine={opts.engine!r}",
            "engine_options",
        )
    model = Plant(plant, fmodel, opts.width)
    model.plan(opts.Ts, substeps)
    _warn_plant(plant, model, opts.friction, fmodel, substeps)
    return _choose(opts.engine, opts.controller, sensors), model, None, {}


def _run(
    opts: Options, chosen: str, model: Plant | None, advance: Any, sensors: Sensors
) -> tuple[Trace, float]:
    """Reset the controller on the first measurement and run the samples; (the trace, the wall time [s])."""
    q, v, controller = opts.q0.copy(), opts.v0.copy(), opts.controller
    q_meas = sensors.measure_q(q)
    sensors.start(q_meas, v)
    v_meas = sensors.measure_v(q_meas, v)
    controller.reset(q_meas, v_meas)
    lag = None if opts.lag_time is None else actuator_lag_fn(opts.lag_time, opts.Ts)
    args = (opts.N, opts.Ts, opts.limits, opts.divergence_speed)
    bar = progress_bar(opts.N, opts.progress)
    wall0 = time.perf_counter()
    try:
        if chosen == "fastn":
            assert model is not None
            tr = fastn.run_fastn(
                controller, model, sensors, q, v, q_meas, v_meas, *args, bar, opts.disturbance, lag
            )
        else:
            step = model.advancer() if model is not None else advance
            tr = run_reference(
                controller,
                step,
                sensors,
                q,
                v,
                q_meas,
                v_meas,
                *args,
                sensors.exact,
                bar,
                opts.disturbance,
                lag,
            )
    finally:
        if bar is not None:
            bar.close()
    return tr, time.perf_counter() - wall0


def _record(
    opts: Options, tr: Trace, chosen: str, model: Plant | None, engine_info: dict[str, Any], wall: float
) -> SimulationResult:
    """The trace as a :class:`~vfc_pin.SimulationResult`, with the options in its ``info``."""
    friction, fmodel = opts.friction, opts.fmodel
    result = assemble(opts.plant, opts.controller, opts.Ts, tr, opts.limits)
    full = repr(opts.controller)
    result.parameters["controller"] = full  # the whole repr (M̄, gains, field), saved with the result
    result.info.update(
        controller=one_line(full),
        friction=friction if isinstance(friction, str) else bool(friction),
        friction_model=fmodel,
        coulomb_width=opts.width if fmodel == "smooth" else None,
        friction_events=None if model is None else int(model.events),
        encoder_counts=None if opts.encoder_counts is None else np.asarray(opts.encoder_counts).tolist(),
        velocity=opts.velocity,
        noise_std=None if opts.noise_std is None else np.asarray(opts.noise_std).tolist(),
        seed=opts.seed,
        substeps=engine_info.get("substeps", "auto" if opts.substeps is None else opts.substeps),
        engine=chosen,
        disturbance=None if opts.disturbance is None else repr(opts.disturbance),
        actuator_lag=opts.lag_time,
        rk4_steps=int(tr.rk4_steps),
        max_substeps=int(tr.max_substeps),
        wall_time=wall,
    )
    if engine_info:
        result.info["mujoco"] = engine_info
    if tr.diverged:
        result.diverged, result.diverged_time, result.diverged_reason = True, float(tr.t_div), tr.reason
        if opts.raise_on_divergence:
            raise SimulationDiverged(float(tr.t_div), tr.reason)
    return result


def _choose(engine: str, controller: Controller, sensors: Sensors) -> str:
    """The engine that runs the loop: the one asked for (an error saying why it cannot), or auto's pick.

    Asked only through the public protocol (:func:`~vfc_pin.simulate.fastn.unsupported`:
    the controller's ``kernel()``, numba's availability).
    """
    if engine == "reference":
        return engine
    why = fastn.unsupported(controller)
    if why is None:
        return "fastn"
    if engine == "fastn":
        raise InputError(f"engine 'fastn' cannot run this loop: {why}; use engine='reference'", "engine")
    return "reference"


def _mujoco_plant(
    plant: Robot, Ts: float, friction: bool, substeps: int | None, options: Mapping[str, Any] | None
) -> tuple[Callable[..., Any], dict[str, Any]]:
    """The MuJoCo plant's ``advance`` and its info, from ``simulate``'s options."""
    from .mujoco import MujocoPlant

    opts = dict(options or {})
    unknown = sorted(set(opts) - set(MUJOCO_OPTIONS))
    if unknown:
        raise InputError(
            f"engine_options: unknown option(s) {unknown} for engine='mujoco'; valid: {list(MUJOCO_OPTIONS)}",
            "engine_options",
        )
    if substeps is not None:
        if "timestep" in opts:
            raise InputError("give substeps or engine_options['timestep'], not both", "substeps")
        opts["timestep"] = Ts / int(substeps)
    mj = MujocoPlant(plant, Ts, friction=friction, **opts)
    return mj.advance, mj.info()


def _warn_plant(
    robot: Robot, plant: Plant | None, friction: Any, fmodel: str | None, substeps: int | None
) -> None:
    """Warn (VfcWarning) about friction asked of a plant without any, and fixed steps too coarse for it."""
    if fmodel is not None and not (np.any(robot.viscous_friction) or np.any(robot.coulomb_friction)):
        warnings.warn(
            f"friction={friction!r}, but the plant {robot.name!r} has no friction: its viscous and Coulomb "
            "coefficients are all zero (its URDF has no <dynamics damping=... friction=...>). Give them "
            "with plant.with_friction(viscous=..., coulomb=...)",
            VfcWarning,
            stacklevel=3,
        )
    if plant is not None and substeps is not None and plant.has_friction and substeps < plant.needed:
        what = "smooth Coulomb model at zero speed" if plant.smooth else "viscous friction"
        warnings.warn(
            f"substeps={substeps} is too coarse for this plant: its {what} is stiff, and RK4 keeps "
            f"h · rate <= {0.5:g} only with substeps >= {plant.needed} at sample_time = {plant.Ts:g} s; "
            f"use substeps={plant.needed} or more, or substeps=None (the default step rule)",
            VfcWarning,
            stacklevel=3,
        )
