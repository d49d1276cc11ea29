"""The paper's 20 s experiment on vfc_pin against Drake with the same controller as a Python LeafSystem.

Run: ``python benchmarks/bench_drake.py`` (``--quick`` for 5 s runs). Needs pydrake, which is not a
dependency of vfc_pin: ``pip install drake`` (a 42 MB wheel; on a shared interpreter, better in a
virtual environment made with ``python -m venv --system-site-packages``, so that vfc_pin and its
dependencies stay the system's). Without pydrake the script says so and exits.

Both sides run the CICESE arm of ``urdf/cicese_2dof.urdf`` from q0 = ``paper.Q0_DEG`` under the
paper's robust controller (``paper.robust_controller(arm, 0.025)``: RobustVFC (11)–(12), M̄ = diag(3.0,
0.2), K_r = 6.6, ξ = 0.025 s, torque limits, T_s = 2.5 ms) for 20 s:

  vfc_pin       ``paper.simulate_paper(arm, ctrl, q0)`` with ``engine="auto"``: the paper's plant
                (viscous and stick-slip Coulomb friction, encoders, backward-difference velocity),
                RK4 at the sample time (adaptive substeps at stick-slip events).
  drake         a ``MultibodyPlant`` parsed from the same URDF (Drake reads its ``<dynamics
                damping>``, viscous friction only: MultibodyPlant has no joint Coulomb friction),
                the controller a Python ``LeafSystem`` whose periodic discrete update (every T_s,
                a zero-order hold of τ) calls the same ``RobustVFC.step`` on the true (q, v) (no
                encoder, no velocity estimate: less work than the vfc_pin side), its output into
                the plant's applied generalized force. Two plants:
    drake discrete   ``MultibodyPlant(time_step=T_s)`` (Drake's default discrete solver), one
                     plant step per controller sample;
    drake RK3        a continuous plant (time_step = 0) under Drake's ``runge_kutta3`` in
                     fixed-step mode at T_s (Drake's Python bindings have no RK4; RK3 takes three
                     derivative evaluations per step where vfc_pin's RK4 takes four ABA).

Each figure is CPU time (``time.process_time``), the minimum over ``--repeat`` runs, the runs of the
three interleaved; the ratio is drake time / vfc_pin time of the same run. ``dist`` is the tip's
distance to the paper's circle at the end [mm] (a check that each side tracked the circle), ``RTF``
the simulated time over the CPU time.
"""

from __future__ import annotations

import argparse
import logging
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

import vfc_pin as vfc
from vfc_pin import paper

try:
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
    from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
except ImportError:  # pydrake is optional
    Parser = None

clock = time.process_time
URDF = Path(__file__).resolve().parents[1] / "urdf" / "cicese_2dof.urdf"


def tip_distance(arm: vfc.Robot, q: np.ndarray) -> float:
    """Distance of the tip to the paper's circle [m]."""
    c = paper.circle()
    return abs(float(np.linalg.norm(arm.task_position(q) - c.center)) - c.radius)


def vfc_run(arm: vfc.Robot, q0: np.ndarray, duration: float) -> tuple[float, float, str]:
    ctrl = paper.robust_controller(arm, 0.025)
    t0 = clock()
    res = paper.simulate_paper(arm, ctrl, q0, duration=duration)
    t = clock() - t0
    return t, tip_distance(arm, res.q[-1]), res.info["engine"]


def drake_run(arm: vfc.Robot, q0: np.ndarray, duration: float, discrete: bool) -> tuple[float, float]:
    """Build the diagram (untimed) and time Simulator.AdvanceTo(duration)."""
    Ts = paper.SAMPLE_TIME
    ctrl = paper.robust_controller(arm, 0.025)
    ctrl.reset(q0, np.zeros(2))

    class VFCController(LeafSystem):
        """RobustVFC.step every T_s (a periodic discrete update); τ held in between."""

        def __init__(self) -> None:
            super().__init__()
            self.x = self.DeclareVectorInputPort("state", BasicVector(4))
            tau = self.DeclareDiscreteState(2)
            self.DeclarePeriodicDiscreteUpdateEvent(Ts, 0.0, self.update)
            self.DeclareStateOutputPort("tau", tau)

        def update(self, context, discrete_state) -> None:
            x = self.x.Eval(context)
            discrete_state.get_mutable_vector().SetFromVector(ctrl.step(x[:2], x[2:]))

    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=Ts if discrete else 0.0)
    Parser(plant).AddModels(str(URDF))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link"))  # else a floating base
    plant.Finalize()
    controller = builder.AddSystem(VFCController())
    builder.Connect(plant.get_state_output_port(), controller.get_input_port(0))
    builder.Connect(controller.get_output_port(0), plant.get_applied_generalized_force_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(context), np.r_[q0, 0.0, 0.0])
    if not discrete:
        rk3 = ResetIntegratorFromFlags(simulator, "runge_kutta3", Ts)
        rk3.set_fixed_step_mode(True)
    simulator.Initialize()
    t0 = clock()
    simulator.AdvanceTo(duration)
    t = clock() - t0
    q = plant.GetPositions(plant.GetMyContextFromRoot(context))
    return t, tip_distance(arm, q)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="interleaved runs (the minimum is reported)")
    ap.add_argument("--quick", action="store_true", help="5 s of simulated time instead of 20 s")
    args = ap.parse_args()
    if Parser is None:
        print("pydrake is not installed: pip install drake (see this script's docstring); skipped")
        sys.exit(0)
    from importlib.metadata import version

    logging.getLogger("drake").setLevel(logging.ERROR)  # its note that it ignores <dynamics friction>
    duration = 5.0 if args.quick else paper.DURATION
    arm = vfc.paper_arm()
    q0 = np.deg2rad(paper.Q0_DEG)
    print(
        f"# {platform.python_implementation()} {platform.python_version()}, drake {version('drake')}, "
        f"numpy {np.__version__}, {os.cpu_count()} CPUs, CPU time, min of {args.repeat}, "
        f"{duration:g} s simulated, 1-min load {os.getloadavg()[0]:.2f}"
    )
    vfc_run(arm, q0, 0.05)  # untimed warm-up: numba's compile or cache load
    runs = {"vfc_pin": [], "drake discrete": [], "drake RK3": []}
    dist, engine = {}, ""
    for _ in range(args.repeat):
        t, dist["vfc_pin"], engine = vfc_run(arm, q0, duration)
        runs["vfc_pin"].append(t)
        t, dist["drake discrete"] = drake_run(arm, q0, duration, discrete=True)
        runs["drake discrete"].append(t)
        t, dist["drake RK3"] = drake_run(arm, q0, duration, discrete=False)
        runs["drake RK3"].append(t)
    base = min(runs["vfc_pin"])
    print(f"{'run':<16s} {'CPU s':>8s} {'RTF':>8s} {'x vfc_pin':>10s} {'dist mm':>8s}")
    for name, ts in runs.items():
        label = f"{name} ({engine})" if name == "vfc_pin" else name
        t = min(ts)
        print(f"{label:<16s} {t:8.3f} {duration / t:8.1f} {t / base:10.2f} {1e3 * dist[name]:8.2f}")
    print(f"# 1-min load after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
