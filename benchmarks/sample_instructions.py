"""Where one closed-loop sample's instructions go, counted by valgrind's callgrind (noise does not move them).

Run: ``python benchmarks/sample_instructions.py`` (``--case ur10|panda``, ``--no-friction``,
``--engine auto|reference|fastn``); needs
valgrind (Debian: ``apt-get install valgrind``) and takes about two minutes.

The case of ``bench_friction.py`` (RobustVFC on a 3-D circle at 1 kHz, the stick-slip plant) runs twice
under callgrind with collection switched on around ``simulate`` only, for 0.01 s and 0.31 s, each after
an uncollected warm-up run of 0.31 s (so that numba's kernels are compiled before); the
difference over the 300 extra samples is the per-sample count, setup excluded. It is split by what the
instructions run (inclusive counts of callgrind's functions):

  numpy elementwise   NumPy's ufunc calls (dispatch and the arithmetic) on small arrays
  numpy dot           ndarray.dot / matmul
  pinocchio           Pinocchio's algorithms themselves (ABA, RNEA, the kinematics pass, ...)
  boost.python        the crossing into Pinocchio (argument conversion), its calls less the algorithms
  numba kernels       the fastn engine's compiled kernels, their dispatch included
  interpreter, rest   everything else: CPython running the loop's, controller's and plant's Python
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))


def child(case: str, duration: float, friction: bool, engine: str) -> None:
    """Inside valgrind: warm up, then collect one simulate call."""
    sys.path.insert(0, HERE)
    import bench_friction as bf

    import vfc_pin as vfc

    robot, jf, q0 = bf.arm_case(case)
    Mbar = vfc.tuning.suggest_mbar(robot).diagonal
    opts = dict(
        sample_time=0.001,
        friction=friction,
        torque_limits=True,
        velocity="backward_difference",
        engine=engine,
    )

    def run(d: float) -> None:
        vfc.simulate(robot, ctrl, q0, duration=d, progress=False, **opts)

    ctrl = bf.controller(robot, jf, 0.001, Mbar)
    run(0.31)  # warm-up over the longest run: every kernel compiled (or loaded from numba's cache) before
    ctrl = bf.controller(robot, jf, 0.001, Mbar)
    toggle = ["callgrind_control", "-i"]
    subprocess.run([*toggle, "on", str(os.getpid())], capture_output=True, check=False)
    run(duration)
    subprocess.run([*toggle, "off", str(os.getpid())], capture_output=True, check=False)


def inclusive(path: str) -> dict[str, int]:
    """Inclusive instruction counts by function name (callgrind_annotate --inclusive=yes)."""
    out = subprocess.run(
        ["callgrind_annotate", "--inclusive=yes", "--threshold=100", path], capture_output=True, text=True
    ).stdout
    counts: dict[str, int] = {}
    for line in out.splitlines():
        m = re.match(r"\s*([\d,]+) \([^)]*\)\s+(.*)", line)
        if m:
            name = re.sub(r"\s*\[.*\]$", "", m.group(2))
            counts[name] = counts.get(name, 0) + int(m.group(1).replace(",", ""))
    return counts


def total(counts: dict[str, int], *patterns: str) -> int:
    """The sum of the counts of the functions whose name contains one of ``patterns``."""
    return sum(v for k, v in counts.items() if any(p in k for p in patterns))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", choices=("ur10", "panda"), default="ur10")
    ap.add_argument("--no-friction", action="store_true")
    ap.add_argument("--engine", choices=("auto", "reference", "fastn"), default="auto")
    ap.add_argument("--child", type=float, help=argparse.SUPPRESS)  # inside valgrind: the duration
    args = ap.parse_args()
    friction = not args.no_friction
    if args.child is not None:
        child(args.case, args.child, friction, args.engine)
        return
    n, runs = 300, {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, dur in (("short", "0.01"), ("long", "0.31")):
            out = os.path.join(tmp, label)
            cmd = ["valgrind", "--tool=callgrind", "--instr-atstart=no", f"--callgrind-out-file={out}"]
            cmd += [sys.executable, __file__, "--case", args.case, "--engine", args.engine, "--child", dur]
            if not friction:
                cmd.append("--no-friction")
            subprocess.run(cmd, capture_output=True, check=True)
            runs[label] = inclusive(out)
    diff = {k: runs["long"].get(k, 0) - runs["short"].get(k, 0) for k in runs["long"]}
    every = max(diff.values()) / n  # the outermost frame: everything collected
    parts = {
        "numpy elementwise": total(diff, "ufunc_generic_fastcall") / n,
        "numpy dot": total(diff, "PyArray_MatrixProduct2", "array_matmul") / n,
        "pinocchio": total(
            diff,
            "impl::abaLocalConvention<",
            "impl::rnea<",
            "impl::nonLinearEffects<",
            "impl::computeJointJacobiansTimeVariation<",
        )
        / n,
        "boost.python (all calls)": total(diff, "boost::python::objects::function::call") / n,
        "numba kernels": total(diff, "Dispatcher_call") / n,
    }
    parts["boost.python crossing"] = parts.pop("boost.python (all calls)") - parts["pinocchio"]
    parts["interpreter, rest"] = every - sum(parts.values())
    print(
        f"# {args.case}, friction={friction}, engine={args.engine}, 1 kHz: "
        f"{every:,.0f} instructions per sample"
    )
    for name, v in parts.items():
        print(f"{name:26s} {v:10,.0f}  {100 * v / every:5.1f} %")


if __name__ == "__main__":
    main()
