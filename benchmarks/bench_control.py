"""Speed of one controller sample, ``step`` and ``_step``, against the bare Pinocchio calls it needs.

Run: ``python benchmarks/bench_control.py``. Each figure is the minimum over repeats of
``timeit`` (the least-disturbed run); the repeats of all rows of a case are interleaved
round-robin so that a burst of load on the (shared, noisy) machine hits every row alike,
and ratios divide by the Pinocchio baseline timed in the same rounds.

Baseline:
  pin(rate)  computeJointJacobiansTimeVariation + updateFramePlacement + getFrameJacobian
             + getFrameJacobianTimeVariation: y, J, J̇, the Pinocchio work of one sample of
             every controller here on a task field (InverseDynamicsVFC and φ̄ add one RNEA).

Rows:
  field      ``velocity_and_rate(q, v)`` of the joint field alone (ϑ, β).
  _step      the hot path the simulator calls (inputs unchecked).
  step       the public call: checks q and v, returns a copy of τ.
  Controllers: RobustVFC (11)–(12), PIVFC (13)–(15), InverseDynamicsVFC (4); "sat" runs
  with limits that every sample hits (the anti-windup path); the other robust rows run
  with infinite limits (the saturation is computed but never active: the usual sample);
  "φ̄, M̄(q)" adds ``model_estimate`` and a callable M̄ = the model's M(q).
  kernel     ``controller.kernel().sample(q, v)``: the sample as the "fastn" engine runs it
             (the field's public ``velocity_and_rate``, then the law's one compiled body, on the
             controller's signal buffer; no input checks, no copies), for any n: compare it
             with the ``step`` row (field included). The same compiled body as ``step``.

``controller`` = _step − field: what the controller adds to the field. Because that
difference of two noisy figures is itself noisy, the controllers are also timed on a
*frozen* copy of the field (ϑ, β precomputed at this (q, v), ~0.1 µs): those rows,
marked "frozen field", are the controller's own cost directly.
"""

from __future__ import annotations

import argparse
import platform
import timeit
from collections.abc import Callable

import numpy as np
import pinocchio as pin
from _cases import Q_REST, panda_circle

import vfc_pin as vfc
from vfc_pin import paper
from vfc_pin.control import PIVFC, InverseDynamicsVFC, PassiveVFC, RobustVFC
from vfc_pin.fields import JointField

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def interleaved_best(fns: dict[str, Callable[[], object]], repeat: int, target: float = 0.01) -> dict:
    """Minimum time per call [s] of each function, the repeats taken round-robin."""
    timers, numbers = {}, {}
    for name, fn in fns.items():
        t = timeit.Timer(fn)
        n, _ = t.autorange()
        timers[name], numbers[name] = t, max(1, int(n * target / 0.2))
    best = dict.fromkeys(fns, np.inf)
    for _ in range(repeat):
        for name, t in timers.items():
            best[name] = min(best[name], t.timeit(numbers[name]) / numbers[name])
    return best


class FrozenField(JointField):
    """ϑ and β of another field, computed once at one (q, v): isolates the controller's own cost."""

    def __init__(self, field: JointField, q: np.ndarray, v: np.ndarray) -> None:
        self.nq, self.nv, self.robot = field.nq, field.nv, field.robot
        self._theta, self._beta = (np.array(a) for a in field.velocity_and_rate(q, v))

    def velocity_and_rate(self, q, v):
        return self._theta, self._beta


def cases():
    arm = vfc.paper_arm()
    q_arm = np.deg2rad(paper.Q0_DEG)
    v_arm = np.array([0.3, -0.4])
    jf = paper.joint_field(arm)
    yield "paper arm, PaperCircle", arm, jf, paper.MBAR, paper.XIS[0], paper.SAMPLE_TIME, q_arm, v_arm

    panda, jf = panda_circle()
    q_rest = Q_REST
    Mbar = vfc.tuning.suggest_mbar(panda, samples=500).diagonal
    q_p = q_rest + np.array([0.1, 0.2, -0.1, 0.3, 0.1, -0.2, 0.1])
    v_p = np.linspace(-0.5, 0.5, 7)
    yield "Panda, circle_3d + posture", panda, jf, Mbar, 0.2, 0.001, q_p, v_p


def run_case(name, robot, jf, Mbar, xi, Ts, q, v, repeat: int) -> None:
    """Time every row of one case and print them."""
    model, data, fid = robot.model, robot.data, robot.ee_frame_id
    inf = np.full(robot.nv, np.inf)

    def pin_rate(model=model, data=data, fid=fid, q=q, v=v):
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        pin.updateFramePlacement(model, data, fid)
        pin.getFrameJacobian(model, data, fid, LWA)
        pin.getFrameJacobianTimeVariation(model, data, fid, LWA)

    kw = dict(Mbar=Mbar, Kr=6.6, xi=xi, sample_time=Ts)
    frozen = FrozenField(jf, q, v)

    def controllers(f: JointField) -> dict:
        return {
            "RobustVFC": RobustVFC(f, torque_limits=inf, **kw),
            "RobustVFC, sat": RobustVFC(f, torque_limits=np.full(robot.nv, 1e-6), **kw),
            "RobustVFC, φ̄, M̄(q)": RobustVFC(
                f, **{**kw, "Mbar": robot.mass_matrix}, torque_limits=inf, model_estimate=robot
            ),
            "PIVFC": PIVFC(f, torque_limits=inf, **kw),
            "InverseDynamicsVFC": InverseDynamicsVFC(f, robot, Kr=6.6, sample_time=Ts),
            "PassiveVFC": PassiveVFC(f, robot, energy=50.0, sample_time=Ts),
        }

    fns: dict[str, Callable[[], object]] = {
        "pin(rate): the 4 calls": pin_rate,
        "field velocity_and_rate": lambda jf=jf: jf.velocity_and_rate(q, v),
    }
    for suffix, f in (("", jf), (" [frozen field]", frozen)):
        ctrls = controllers(f)
        for c in ctrls.values():
            c.reset(q, v)
        for label, c in ctrls.items():
            fns[f"{label} step{suffix}"] = lambda c=c: c.step(q, v)
    # the kernels of the "fastn" engine (any n): the whole sample, the field's calls included
    for label, c in controllers(jf).items():
        c.reset(q, v)
        kernel = c.kernel()
        if kernel is None:  # a controller without a kernel: the loop calls its step
            continue
        kernel.sample(q, v)  # numba compiles (or loads) the law's body at the first call
        fns[f"{label} kernel().sample"] = lambda k=kernel: k.sample(q, v)
    t = interleaved_best(fns, repeat)
    t_pin, t_field = t["pin(rate): the 4 calls"], t["field velocity_and_rate"]
    for label, tt in t.items():
        extra = ""
        if "frozen" in label:
            extra = f"{tt * 1e6:14.2f}"
        elif "step" in label or "sample" in label:
            extra = f"{(tt - t_field) * 1e6:14.2f}"
        print(f"{name:<28} {label:<44} {tt * 1e6:9.2f} {tt / t_pin:7.1f} {extra}")
        name = ""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=25, help="timeit repeats (the minimum is reported)")
    args = ap.parse_args()
    r = args.repeat

    print(
        f"vfc_pin controller benchmark — pinocchio {pin.__version__}, numpy {np.__version__}, "
        f"Python {platform.python_version()}, min of {r} interleaved repeats"
    )
    head = f"{'case':<28} {'call':<44} {'µs/call':>9} {'ratio':>7} {'controller µs':>14}"
    print(head)
    print("-" * len(head))
    for case in cases():
        run_case(*case, repeat=r)
    print("ratio = µs/call ÷ pin(rate) µs of the same case; controller µs = call − field velocity_and_rate,")
    print("or the call itself on the frozen field")


if __name__ == "__main__":
    main()
