"""Speed of the joint-space fields ϑ(q), β = Dϑ(q)·v against the bare Pinocchio calls they need.

Run: ``python benchmarks/bench_fields.py``. Each figure is the minimum over repeats of
``timeit`` (the least-disturbed run), the repeats of all rows of a case interleaved round-robin
so that a burst of load hits every row alike; ratios divide by Pinocchio baselines timed in
the same rounds, so they are comparable across (noisy) machines.

Baselines:
  pin(rate)  computeJointJacobiansTimeVariation + updateFramePlacement + getFrameJacobian
             + getFrameJacobianTimeVariation: y, J, J̇, what ``velocity_and_rate`` needs.
  pin(vel)   computeFrameJacobian: y, J, what ``velocity`` needs.

Rows beside the public calls: ``robot.kinematics(q, v)`` (the field's Pinocchio pass: y, J, J̇ as
arrays), ν, Dν of the task field alone, and the mapping's one compiled body
``map_task_velocity`` alone (numba; on the precomputed J, J̇, ν, Dν and null-space ϑ_N, β_N):
``velocity_and_rate`` is these three plus the null-space field and the Python between them.
"""

from __future__ import annotations

import argparse
import platform
import timeit

import numpy as np
import pinocchio as pin
from _cases import Q_REST, panda_circle

import vfc_pin as vfc
from vfc_pin import paper
from vfc_pin.fields.task_to_joint import map_task_velocity

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def interleaved_best(fns: dict, repeat: int, target: float = 0.01) -> dict:
    """Minimum time per call [s] of each function, the repeats taken round-robin (load hits all alike)."""
    timers, numbers = {}, {}
    for name, fn in fns.items():
        t = timeit.Timer(fn)
        n, _ = t.autorange()
        timers[name], numbers[name] = t, max(1, int(n * target / 0.2))
    out = dict.fromkeys(fns, np.inf)
    for _ in range(repeat):
        for name, t in timers.items():
            out[name] = min(out[name], t.timeit(numbers[name]) / numbers[name])
    return out


def cases():
    arm = vfc.paper_arm()
    q_arm = np.deg2rad(paper.Q0_DEG)
    v_arm = np.array([0.3, -0.4])
    yield "paper arm, PaperCircle", arm, paper.joint_field(arm), q_arm, v_arm

    panda, jf = panda_circle()
    q_rest = Q_REST
    q_p = q_rest + np.array([0.1, 0.2, -0.1, 0.3, 0.1, -0.2, 0.1])
    v_p = np.linspace(-0.5, 0.5, 7)
    yield "Panda, circle_3d + posture", panda, jf, q_p, v_p


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--repeat", type=int, default=25, help="interleaved timeit repeats (the minimum is reported)"
    )
    args = ap.parse_args()
    r = args.repeat

    print(
        f"vfc_pin fields benchmark — pinocchio {pin.__version__}, numpy {np.__version__}, "
        f"Python {platform.python_version()}, min of {r} interleaved repeats"
    )
    head = f"{'case':<28} {'call':<34} {'µs/call':>9} {'pin µs':>8} {'ratio':>7}"
    print(head)
    print("-" * len(head))
    for name, robot, jf, q, v in cases():
        model, data, fid = robot.model, robot.data, robot.ee_frame_id

        def pin_rate(model=model, data=data, fid=fid, q=q, v=v):
            pin.computeJointJacobiansTimeVariation(model, data, q, v)
            pin.updateFramePlacement(model, data, fid)
            pin.getFrameJacobian(model, data, fid, LWA)
            pin.getFrameJacobianTimeVariation(model, data, fid, LWA)

        def pin_vel(model=model, data=data, fid=fid, q=q):
            pin.computeFrameJacobian(model, data, q, fid, LWA)

        def hot(jf=jf, q=q, v=v):
            jf.velocity_and_rate(q, v)

        def public(jf=jf, q=q, v=v):
            jf.velocity(q)
            jf.velocity_rate(q, v)

        y = robot.task_position(q)
        field = jf.field

        def task_field(field=field, y=y):
            field.velocity_and_jacobian(y)

        # the compiled body alone, on this sample's precomputed inputs
        yk, J, Jd = robot.kinematics(q, v)
        nu, Dnu = field.velocity_and_jacobian(yk)
        ns = jf.nullspace
        tn, bn = (np.zeros(robot.nv),) * 2 if ns is None else ns.velocity_and_rate(q, v)
        theta, beta = np.empty(robot.nv), np.empty(robot.nv)
        margs = (J, Jd, nu, Dnu, v, tn, bn, jf.damping, ns is not None, jf.sigma_min, jf.singular_damping)

        def compiled(a=margs, theta=theta, beta=beta):
            map_task_velocity(*a, theta, beta)

        compiled()  # numba compiles (or loads) at the first call

        def kin(robot=robot, q=q, v=v):
            robot.kinematics(q, v)

        t = interleaved_best(
            {
                "rate": pin_rate,
                "vel": pin_vel,
                "kin": kin,
                "field": task_field,
                "hot": hot,
                "public": public,
                "compiled": compiled,
            },
            r,
        )
        t_rate, t_vel = t["rate"], t["vel"]
        us = 1e6
        rows = [
            ("pin(rate): the 4 calls", t_rate, t_rate),
            ("pin(vel): computeFrameJacobian", t_vel, t_vel),
            ("robot.kinematics(q, v)", t["kin"], t_rate),
            ("ν, Dν of the task field alone", t["field"], t_rate),
            ("velocity_and_rate(q, v)", t["hot"], t_rate),
            ("velocity(q) + velocity_rate(q, v)", t["public"], t_rate + t_vel),
            ("map_task_velocity (compiled) alone", t["compiled"], t_rate),
        ]
        for label, t, base in rows:
            print(f"{name:<28} {label:<34} {t * us:9.2f} {base * us:8.2f} {t / base:7.1f}")
            name = ""  # the case's name on its first row only
    print(
        "ratio = µs/call ÷ pin µs (the Pinocchio calls that call needs: pin(rate), or pin(vel) + pin(rate))"
    )


if __name__ == "__main__":
    main()
