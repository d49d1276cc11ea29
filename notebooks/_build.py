"""The source of the notebooks: ``python notebooks/_build.py`` writes and executes them.

Each notebook is a list of cells below (markdown and code, using only the public API
of vfc_pin). Running this script writes ``notebooks/NN_*.ipynb`` and executes each in
a fresh kernel (working directory ``notebooks/``) with nbclient, storing the outputs,
so that a reader sees the figures without running anything. Edit the cells here, not
the ``.ipynb`` files: ``tests/test_notebooks.py`` checks that the committed notebooks'
cells are the ones below, that they stay small, and executes them top to bottom.

The meshcat replays are large (meshcat's viewer alone is ~0.9 MB; Panda's meshes
several MB), so the committed copies leave them out: this script executes with
``VFC_NOTEBOOK_REPLAY=off``; a reader who runs a notebook gets the replay embedded
(``embed``, the default) or written to a file (``file``).

Usage::

    python notebooks/_build.py                 # all notebooks, written and executed
    python notebooks/_build.py 03              # only those whose name starts with 03
    python notebooks/_build.py --no-execute    # write the cells only (no outputs)
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: seconds a single cell may take before the execution fails
CELL_TIMEOUT = 300


def md(text: str) -> tuple[str, str]:
    """A markdown cell."""
    return ("markdown", text.strip("\n"))


def code(text: str) -> tuple[str, str]:
    """A code cell."""
    return ("code", text.strip("\n"))


SETUP = code(
    '''
%matplotlib inline
import os

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from IPython.display import Markdown, display

import vfc_pin as vfc

plt.rcParams.update({"figure.dpi": 72, "figure.figsize": (6.4, 4.0), "axes.grid": True, "grid.alpha": 0.3})
pd.set_option("display.precision", 4)


def show(fig):
    """Display a figure in the notebook and close it (works whatever the matplotlib backend)."""
    display(fig)
    plt.close(fig)


# "embed" (default): replays inline; "file": written next to the notebook; "off": skipped
REPLAY = os.environ.get("VFC_NOTEBOOK_REPLAY", "embed")
'''
)

# --------------------------------------------------------------------------- 01
NB01 = [
    md(
        r"""
# 01 — The paper's experiment, reproduced

*A Robust Velocity Field Control* (equation numbers (1)–(29) are the paper's) controls a two-link
direct-drive arm so that its joint velocity follows a velocity field ϑ(q), with a PI-type controller that
needs only a constant estimate M̄ of the inertia matrix. This notebook

1. checks the model of the arm that Pinocchio builds from the bundled URDF against the published closed form;
2. draws the paper's field (28) and its limit cycle;
3. runs the experiment of Sec. VI: the robust controller (11)–(12) for the three values of ξ, and the exact
   inverse-dynamics controller (4) as the reference of Remark 8;
4. shows the paper's Figs. 2–4 and the results table, and checks the paper's claims;
5. replays the motion in meshcat.

Every conclusion stated below is followed by a cell that `assert`s it on the numbers computed here, so the
text cannot go stale. The notebook runs in about 20 s.
"""
    ),
    SETUP,
    code(
        """
from vfc_pin import figures, paper
"""
    ),
    md(
        r"""
## 1. The arm and its model

The CICESE arm moves in a vertical plane; the angles are measured from the downward vertical, and the task
coordinates are the tip position y = (y1, y2) (horizontal, vertical). The published closed-form model
(Reyes and Kelly, 2001), with c2 = cos q2, s12 = sin(q1 + q2), …, is

- M11 = m1 lc1² + m2 (l1² + lc2² + 2 l1 lc2 c2) + I1 + I2, M12 = m2 (lc2² + l1 lc2 c2) + I2, M22 = m2 lc2² + I2;
- C(q, q̇) = [[−h q̇2, −h (q̇1 + q̇2)], [h q̇1, 0]] with h = m2 l1 lc2 s2 (Christoffel form);
- g(q) = g0 [(m1 lc1 + m2 l1) s1 + m2 lc2 s12, m2 lc2 s12];
- y(q) = (l1 s1 + l2 s12, −l1 c1 − l2 c12), and J(q) = ∂y/∂q is (29);

and, with the numbers, M = [[2.351 + 0.1676 c2, 0.102 + 0.0838 c2], [·, 0.102]],
g = 9.81 [3.9211 s1 + 0.1862 s12, 0.1862 s12].
"""
    ),
    code(
        """
arm = vfc.paper_arm()
print(arm)
print("torque limits [N m]:", arm.torque_limits, "  viscous friction [N m s/rad]:", arm.viscous_friction,
      "  Coulomb friction [N m]:", arm.coulomb_friction)

l1 = l2 = 0.45                      # link lengths [m]
m1, m2 = 23.902, 3.880              # masses [kg]
lc1, lc2 = 0.091, 0.048             # centres of mass [m]
I1, I2 = 1.266, 0.093               # inertias about the centres of mass [kg m^2]
g0 = 9.81


def closed_form(q, v):
    s1, s2, c1, c2 = np.sin(q[0]), np.sin(q[1]), np.cos(q[0]), np.cos(q[1])
    s12, c12 = np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    M12 = m2 * (lc2**2 + l1 * lc2 * c2) + I2
    M = np.array([[m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I1 + I2, M12],
                  [M12, m2 * lc2**2 + I2]])
    h = m2 * l1 * lc2 * s2
    C = np.array([[-h * v[1], -h * (v[0] + v[1])], [h * v[0], 0.0]])
    g = g0 * np.array([(m1 * lc1 + m2 * l1) * s1 + m2 * lc2 * s12, m2 * lc2 * s12])
    y = np.array([l1 * s1 + l2 * s12, -l1 * c1 - l2 * c12])
    J = np.array([[l1 * c1 + l2 * c12, l2 * c12], [l1 * s1 + l2 * s12, l2 * s12]])
    return {"M": M, "C": C, "g": g, "y": y, "J": J}


def published(q):
    s1, c2, s12 = np.sin(q[0]), np.cos(q[1]), np.sin(q[0] + q[1])
    M = np.array([[2.351 + 0.1676 * c2, 0.102 + 0.0838 * c2], [0.102 + 0.0838 * c2, 0.102]])
    return {"M": M, "g": 9.81 * np.array([3.9211 * s1 + 0.1862 * s12, 0.1862 * s12])}


rng = np.random.default_rng(0)
err = {k: 0.0 for k in ("M", "C", "g", "y", "J")}
err_published = {"M": 0.0, "g": 0.0}
skew = 0.0
for _ in range(200):
    q, v = rng.uniform(-np.pi, np.pi, 2), rng.normal(0.0, 2.0, 2)
    model = {"M": arm.mass_matrix(q), "C": arm.coriolis_matrix(q, v), "g": arm.gravity_torque(q),
             "y": arm.task_position(q), "J": arm.task_jacobian(q)}
    cf, pub = closed_form(q, v), published(q)
    for k in err:
        err[k] = max(err[k], np.max(np.abs(model[k] - cf[k])))
    for k in err_published:
        err_published[k] = max(err_published[k], np.max(np.abs(model[k] - pub[k])) / np.max(np.abs(pub[k])))
    # the property the stability analysis uses: dM/dt - 2C is skew-symmetric
    hh = 1e-6
    Mdot = (arm.mass_matrix(q + hh * v) - arm.mass_matrix(q - hh * v)) / (2 * hh)
    S = Mdot - 2 * model["C"]
    skew = max(skew, np.max(np.abs(S + S.T)))

display(pd.DataFrame({"max |Pinocchio − closed form|": err,
                      "max relative |Pinocchio − published numbers|": err_published}).T)
q0 = np.deg2rad(paper.Q0_DEG)
print(f"y(45°, 90°) = {np.round(arm.task_position(q0), 4)} m,  g(45°, 90°) = {np.round(arm.gravity_torque(q0), 3)} N m,"
      f"  max |Ṁ − 2C + (Ṁ − 2C)ᵀ| = {skew:.1e}")
"""
    ),
    md(
        r"""
**Conclusion.** Pinocchio's model of the bundled URDF *is* the closed-form model (to round-off, < 1e-10 in every
entry), it agrees with the published coefficients to their printed precision (< 0.1 %), Ṁ − 2C is
skew-symmetric, and at q(0) = (45°, 90°) the tip is at y = (0.636, 0) m with g = (28.49, 1.29) N m, as published.
"""
    ),
    code(
        """
assert max(err.values()) < 1e-10, err
assert max(err_published.values()) < 1e-3, err_published
assert skew < 1e-6, skew
assert np.allclose(arm.task_position(q0), [0.636, 0.0], atol=5e-4)
assert np.allclose(arm.gravity_torque(q0), [28.49, 1.29], atol=5e-3)
"""
    ),
    md(
        r"""
## 2. The velocity field (28) and its limit cycle

The field in task space is ν(y) = −k(y) f(y) ∇f(y) + c(y) R ∇f(y) with f(y) = ‖y − y_c‖² − r0²,
k = k0 / (|f| ‖∇f‖ + ε), c = c0 exp(−μ|f|) / ‖∇f‖ and R the rotation by +90°; the paper's constants are
y_c = (0.318, 0.318) m, r0 = 0.2 m, k0 = c0 = 0.1 m/s, μ = 20 m⁻², ε = 0.005 m³. (The paper calls r0 the
diameter; the zero set of its f is a circle of *radius* r0.) The arrows below are ν on a grid; the thin lines
are solutions of ẏ = ν(y) from five starting points, one of them the arm's y(0) = (0.636, 0) m.
"""
    ),
    code(
        """
circle = vfc.fields.PaperCircle()
print(circle)

# the field on a grid, and its approach speed (the component of ν towards or away from the centre)
Y1, Y2 = np.meshgrid(np.linspace(0.0, 0.68, 19), np.linspace(-0.05, 0.66, 19))
grid = np.column_stack([Y1.ravel(), Y2.ravel()])
NU = np.array([circle.velocity(y) for y in grid])
radial = (grid - circle.center) / np.linalg.norm(grid - circle.center, axis=1, keepdims=True)
approach_speed = np.abs(np.sum(NU * radial, axis=1))

# on the circle: the speed and its normal component
on = circle.curve_points(100)
NU_on = np.array([circle.velocity(y) for y in on])
normal_on = np.sum(NU_on * (on - circle.center), axis=1) / circle.radius


def streamline(y, T=25.0, h=0.01):
    \"\"\"Solution of dy/dt = ν(y) by RK4 with step h [s].\"\"\"
    out = [np.array(y, dtype=float)]
    for _ in range(int(T / h)):
        y = out[-1]
        k1 = circle.velocity(y)
        k2 = circle.velocity(y + 0.5 * h * k1)
        k3 = circle.velocity(y + 0.5 * h * k2)
        k4 = circle.velocity(y + h * k3)
        out.append(y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
    return np.array(out)


starts = [(0.636, 0.0), (0.03, 0.62), (0.33, 0.29), (0.64, 0.64), (0.02, 0.0)]
lines = [streamline(s) for s in starts]
final_distance = [circle.distance(L[-1]) for L in lines]

fig, ax = plt.subplots(figsize=(6.0, 5.6))
speed = np.linalg.norm(NU, axis=1)
ax.quiver(grid[:, 0], grid[:, 1], NU[:, 0] / speed, NU[:, 1] / speed, speed, cmap="viridis",
          scale=30, width=0.004)
for s, L in zip(starts, lines):
    ax.plot(L[:, 0], L[:, 1], color="k", lw=0.9)
    ax.plot(*s, "o", color="k", ms=4)
C = np.vstack([on, on[:1]])
ax.plot(C[:, 0], C[:, 1], "--", color="tab:red", lw=2, label="limit cycle f(y) = 0", zorder=5)
ax.plot(*starts[0], "o", color="tab:orange", ms=7, label="arm's y(0)")
ax.set(xlabel="$y_1$ [m]", ylabel="$y_2$ [m]", title="Field (28): arrows coloured by speed, and solutions")
ax.set_aspect("equal")
ax.legend(loc="lower left")
show(fig)
print(f"largest distance to the circle after 25 s: {1e3 * max(final_distance):.1e} mm; "
      f"on the circle |ν| = {np.min(np.linalg.norm(NU_on, axis=1)):.4f}–{np.max(np.linalg.norm(NU_on, axis=1)):.4f} m/s; "
      f"largest approach speed on the grid {np.max(approach_speed):.4f} m/s")
"""
    ),
    md(
        r"""
**Conclusion.** The circle is an attracting limit cycle: solutions from inside and outside it end on it (closer
than 1 mm after 25 s); on it the field is tangential with speed c0 = 0.1 m/s, and nowhere on the grid is the
approach speed above k0 = 0.1 m/s.
"""
    ),
    code(
        """
assert max(final_distance) < 1e-3, final_distance
assert np.allclose(np.linalg.norm(NU_on, axis=1), circle.c0, rtol=1e-9)
assert np.max(np.abs(normal_on)) < 1e-12
assert np.max(approach_speed) <= circle.k0
"""
    ),
    md(
        r"""
## 3. The experiment of Sec. VI

The setup is the paper's: M̄ = diag(3.0, 0.2) (upper bounds of the diagonal of M(q)), K_r = 6.6,
ξ ∈ {0.025, 0.050, 0.080} s, q(0) = (45°, 90°), q̇(0) = 0, T_s = 2.5 ms; the controller sees encoder positions
(1 024 000 and 655 360 counts/rev) and velocities by backward difference; the plant has viscous and Coulomb
friction and torque limits of 200 and 15 N m. The exact controller (4) runs on the same plant, with the true
model (friction included): the reference of Remark 8. `paper.run_paper` is what `vfc-pin paper` runs; here it
writes nothing (`out=None`). The table's errors are after a 10 s transient, in rad/s; distances in mm.
"""
    ),
    code(
        """
exp = paper.run_paper(out=None, progress=False)
table = pd.DataFrame(exp.rows).set_index("run")
display(table)
"""
    ),
    code(
        """
robust = [r for r in exp.runs if r.xi is not None]
show(figures.contour_figure(exp.run("xi=0.025").result, circle, "Traced contour, ξ = 0.025 s (Fig. 2)"))
show(figures.velocity_error_figure(robust, 0, "Velocity field error, link 1 (Fig. 3)"))
show(figures.velocity_error_figure(robust, 1, "Velocity field error, link 2 (Fig. 4)"))

fig, ax = plt.subplots()
for r in exp.runs:
    ax.semilogy(r.result.t, 1e3 * r.result.distance, lw=0.9, label=r.label)
ax.set(xlabel="time [s]", ylabel="distance to the circle [mm]", title="Distance to the circle, all runs",
       ylim=(1e-2, 500))
ax.legend()
show(fig)
"""
    ),
    md(
        r"""
**The paper's claims, checked.** (i) For every ξ the arm reaches the circle (within 2 mm) in less than 5 s and
then stays within 20 mm of it; (ii) the smaller ξ, the smaller the residual velocity-field error, on both
links; (iii) the exact controller (4) has the smallest error, and the robust controller's gap to it shrinks
as ξ → 0 (Remark 8); (iv) no torque command ever reaches the motors' limits.
"""
    ),
    code(
        """
rows = {row["run"]: row for row in exp.rows}
xi_rows = [rows[f"xi={xi:g}"] for xi in paper.XIS]
for row in exp.rows:                                                       # (i)
    assert row["reach_time_s"] < 5.0 and row["max_dist_mm"] < 20.0, row
for link in (1, 2):
    e = [row[f"rms_e{link}_rad_s"] for row in xi_rows]
    assert e[0] < e[1] < e[2], e                                           # (ii)
    gap = [x - rows["exact"][f"rms_e{link}_rad_s"] for x in e]
    assert 0 < gap[0] < gap[1] < gap[2], gap                               # (iii)
    print(f"link {link}: rms error for ξ = {paper.XIS}: {np.round(e, 4)} rad/s; exact: "
          f"{rows['exact'][f'rms_e{link}_rad_s']:.4f} rad/s")
for r in exp.runs:                                                         # (iv)
    assert r.result.summary()["saturation_fraction"] == 0.0, r.label
print("reach times [s]:", [round(row["reach_time_s"], 2) for row in exp.rows],
      " max distances after 10 s [mm]:", [round(row["max_dist_mm"], 1) for row in exp.rows])
"""
    ),
    md(
        r"""
## 4. Lemma 1, honestly

Step 1 of the paper's tuning guidelines asks for an M̄ that satisfies Lemma 1, α = max_q ‖M(q)⁻¹M̄ − I‖₂ < 1.
For the paper's own M̄ = diag(3.0, 0.2) the condition fails (α > 1), yet the experiment above works: the lemma
is sufficient, not necessary. The boundary layer (22) is exponentially stable for *every* symmetric
positive-definite M̄, with rate min_q λ_min(M̄^½ M⁻¹ M̄^½) > 0 (in time units of t/ξ), and a scalar M̄ = c I
that satisfies the lemma always exists. Notebook 03 compares these choices in closed loop.
"""
    ),
    code(
        """
display(pd.Series(exp.lemma1, name="value").to_frame())
lem = exp.lemma1
assert lem["alpha_paper_mbar"] > 1.0                  # Lemma 1 fails for the paper's M̄ ...
assert lem["boundary_layer_rate_paper_mbar"] > 0.0    # ... but the boundary layer is stable
assert lem["alpha_best_scalar"] < 1.0                 # a scalar M̄ satisfies the lemma
assert lem["min_xi_paper_mbar"] < min(paper.XIS)      # and the paper's ξ respect the sampling bound
"""
    ),
    md(
        r"""
## 5. The replay

A meshcat animation of the ξ = 0.025 s run: the arm, the desired circle, the traced path, the field's arrows,
and at the tip the desired velocity J(q)ϑ(q) beside the actual one. Drag to orbit; "Open Controls" →
Animations to pause and scrub. Running this cell embeds it (it is about 1.5 MB, so the committed copy of this
notebook leaves it out); with `VFC_NOTEBOOK_REPLAY=file` it is written to `replay_paper.html` instead.
"""
    ),
    code(
        """
run = exp.run("xi=0.025").result
joint_field = vfc.fields.task_to_joint(circle, arm)
if REPLAY == "embed":
    display(vfc.viz.notebook_html(run, arm, field=joint_field, height=460))
elif REPLAY == "file":
    print("wrote", vfc.viz.export_html(run, arm, "replay_paper.html", field=joint_field))
else:
    print("Replay left out of the committed notebook (VFC_NOTEBOOK_REPLAY=off): run this cell to embed it.")
"""
    ),
]

# --------------------------------------------------------------------------- 02
NB02 = [
    md(
        r"""
# 02 — Any URDF arm, in 3-D

Nothing in vfc_pin is specific to the paper's planar arm: a robot is a URDF loaded into Pinocchio, a task is
the position of a frame, and a field is any curve in task space. This notebook

1. loads Panda from `example-robot-data`, with its fingers locked: 7 joints for a 3-D task, so the arm is
   redundant;
2. makes it trace a tilted circle (sphere ∩ plane) with the robust controller (11)–(12) and a posture field
   in the null space of the task, with and without the posture field;
3. makes it trace a second, non-planar curve (the rim of a saddle) given only by its two surfaces;
4. loads a second arm, a UR5, from a URDF *file path*, and runs the same code on it;
5. plots the velocity-field errors and the distances to the curves, and replays Panda in meshcat.

Panda runs at T_s = 1 ms; each run simulates 4 s. Every conclusion is asserted on the numbers computed here.
"""
    ),
    SETUP,
    md(
        r"""
## 1. Panda

The task coordinates are the origin of the `panda_hand` frame, y ∈ R³ (`task_axes="xyz"`). With 3 task
coordinates and 7 joints, `task_to_joint` maps the task field ν(y) to joint space with damped least squares,
ϑ = J⁺ν + (I − J⁺J) ϑ_N, J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹ (λ = 1e-3), where ϑ_N is an optional joint field acting in
the null space of the task: here a posture attractor ϑ_N = K (q_rest − q) towards Panda's usual rest posture.
β = Dϑ·q̇ is computed exactly, derivative of J⁺ included.
"""
    ),
    code(
        """
panda = vfc.Robot.from_example_robot_data(
    "panda", ee_frame="panda_hand", task_axes="xyz",
    locked_joints=("panda_finger_joint1", "panda_finger_joint2"))
Q_REST = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
print(panda)
print("joints:", panda.joint_names)
print("torque limits [N m]:", panda.torque_limits)
print("hand at rest: y =", np.round(panda.task_position(Q_REST), 4), "m")
"""
    ),
    md(
        r"""
## 2. The controller, and a tilted circle

The robust controller needs a constant M̄; for Panda we take the model's inertia matrix at the rest posture,
M̄ = M(q_rest) (a full matrix: Panda's joints are strongly coupled), with K_r = 20 s⁻¹, ξ = 20 ms and
φ̄ = 0: gravity, friction and the inertia that changes with the posture are left to the observer. The
sampling guideline of notebook 03, ξ > T_s max_q λ_max(M⁻¹M̄)/2 (`vfc.tuning.min_xi`, over the whole joint
range), is respected. The plant has Panda's URDF viscous friction and torque limits.

`circle_3d(center, radius, normal)` is the circle as the intersection of a sphere f1 = ‖y − c‖² − r² and a
plane f2 = n̂·(y − c), with the field of (28) generalised to two surfaces:
ν = −k1 f1 ∇f1 − k2 f2 ∇f2 + c (∇f1 × ∇f2) (`ImplicitCurve3D`). The arm starts with its redundant joints
1, 3, 5, 7 turned away from the rest posture, once with the posture field (gain 1 s⁻¹) and once without.
"""
    ),
    code(
        """
TS, KR, XI, DURATION = 0.001, 20.0, 0.02, 4.0


def track(robot, field, q0, q_rest, posture_gain=1.0, duration=DURATION):
    \"\"\"The robust VFC of `field` on `robot` from q0 (at rest); M̄ = M(q_rest); posture field in the null space.\"\"\"
    posture = vfc.fields.JointPointAttractor(q_rest, posture_gain, robot=robot) if posture_gain else None
    joint_field = vfc.fields.task_to_joint(field, robot, nullspace=posture)
    ctrl = vfc.control.RobustVFC(joint_field, Mbar=robot.mass_matrix(q_rest), Kr=KR, xi=XI, sample_time=TS,
                                 torque_limits=robot.torque_limits)
    result = vfc.simulate(robot, ctrl, q0, duration=duration, friction=True, torque_limits=True)
    return result, joint_field


xi_bound = vfc.tuning.min_xi(panda, panda.mass_matrix(Q_REST), TS)
print(f"sampling bound over Panda's joint range: ξ > {1e3 * xi_bound:.1f} ms (ξ = {1e3 * XI:g} ms)")
assert XI > xi_bound

tilted = vfc.fields.circle_3d(center=(0.35, 0.0, 0.50), radius=0.10, normal=(1.0, 0.0, 0.3))
q_twisted = Q_REST + np.array([0.3, 0.0, -0.3, 0.0, 0.4, 0.0, -0.5])
runs = {}
runs["Panda, circle, posture field"], panda_field = track(panda, tilted, q_twisted, Q_REST)
runs["Panda, circle, no posture field"], _ = track(panda, tilted, q_twisted, Q_REST, posture_gain=0.0)
"""
    ),
    code(
        """
fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
for label, res in runs.items():
    axes[0].semilogy(res.t, 1e3 * res.distance, label=label)
    axes[1].semilogy(res.t, np.linalg.norm(res.velocity_error, axis=1), label=label)
    axes[2].plot(res.t, np.linalg.norm(res.q - Q_REST, axis=1), label=label)
axes[0].set(xlabel="time [s]", ylabel="distance to the circle [mm]", ylim=(1e-2, 200))
axes[1].set(xlabel="time [s]", ylabel="‖ϑ(q) − q̇‖ [rad/s]", ylim=(1e-4, 1))
axes[2].set(xlabel="time [s]", ylabel="‖q − q_rest‖ [rad]")
axes[0].legend(fontsize=8)
fig.suptitle("Panda on a tilted circle: distance, velocity-field error, posture")
fig.tight_layout()
show(fig)

REACH, TRANSIENT = 2e-3, 2.5   # "on the curve" [m]; residual metrics after this time [s]


def summarize(runs, q_rest):
    rows = {}
    for label, res in runs.items():
        s = res.summary(transient=TRANSIENT, reach_tol=REACH)
        rows[label] = {"reach time [s]": s["time_to_reach"], "max distance after 2.5 s [mm]": 1e3 * s["max_distance"],
                       "rms ‖e_r‖ after 2.5 s [rad/s]": s["rms_velocity_error"],
                       "peak |τ| / limit": float(np.max(np.abs(res.tau) / res.torque_limits)),
                       "final ‖q − q_rest‖ [rad]": float(np.linalg.norm(res.q[-1] - q_rest))}
    return pd.DataFrame(rows).T


display(summarize(runs, Q_REST))
"""
    ),
    md(
        r"""
**Conclusion.** With and without the posture field, Panda reaches the tilted circle (within 2 mm) in less
than 3 s and then stays within 3 mm of it, using less than half of any joint's torque; the posture field,
acting only in the null space of the task, brings the redundant joints back towards the rest posture (final
‖q − q_rest‖ at least 40 % smaller) without changing the tracking (max distances within 1 mm of each other).
"""
    ),
    code(
        """
s_ns = runs["Panda, circle, posture field"].summary(transient=TRANSIENT, reach_tol=REACH)
s_no = runs["Panda, circle, no posture field"].summary(transient=TRANSIENT, reach_tol=REACH)
for s in (s_ns, s_no):
    assert s["time_to_reach"] < 3.0 and s["max_distance"] < 3e-3, s
for res in runs.values():
    assert np.max(np.abs(res.tau) / res.torque_limits) < 0.5
dev_ns = np.linalg.norm(runs["Panda, circle, posture field"].q[-1] - Q_REST)
dev_no = np.linalg.norm(runs["Panda, circle, no posture field"].q[-1] - Q_REST)
assert dev_ns < 0.6 * dev_no, (dev_ns, dev_no)
assert abs(s_ns["max_distance"] - s_no["max_distance"]) < 1e-3
print(f"final ‖q − q_rest‖: {dev_ns:.3f} rad with the posture field, {dev_no:.3f} rad without")
"""
    ),
    md(
        r"""
## 3. A second curve, not planar, given by two surfaces

Any two surfaces f1(y) = 0, f2(y) = 0 define a curve, and `ImplicitCurve3D` needs only the two functions
(derivatives by central differences when they are not given). Here: the rim of a saddle, the intersection of
a vertical cylinder of radius r = 0.1 m with the hyperbolic paraboloid z = z0 + h ((x − x0)² − (y − y0)²)/r²,
h = 3 cm. Along the curve z = z0 + h cos 2θ: it rises and falls twice per lap. The cylinder's f is divided by
its gradient's size on the curve (f/2r), so that both surfaces pull towards the curve at comparable rates.
"""
    ),
    code(
        """
c, r, h = np.array([0.35, 0.0, 0.50]), 0.10, 0.03


def cylinder(y):
    d = y[:2] - c[:2]
    return (d @ d - r**2) / (2 * r)


def paraboloid(y):
    d = y - c
    return d[2] - h * (d[0] ** 2 - d[1] ** 2) / r**2


saddle = vfc.fields.ImplicitCurve3D(cylinder, paraboloid, start=c + np.array([r, 0.0, h]), name="saddle rim")
points = saddle.curve_points(300)
flatness = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)[-1] / np.sqrt(len(points))
print(saddle)
print(f"rms distance of the curve to its best-fit plane: {1e3 * flatness:.1f} mm")

runs2 = {"Panda, saddle rim": track(panda, saddle, Q_REST, Q_REST)[0]}
display(summarize(runs2, Q_REST))
"""
    ),
    code(
        """
fig = plt.figure(figsize=(7.5, 6.0))
ax = fig.add_subplot(projection="3d")
for curve, res, colour, label in ((tilted, runs["Panda, circle, posture field"], "tab:blue", "tilted circle"),
                                  (saddle, runs2["Panda, saddle rim"], "tab:green", "saddle rim")):
    P = curve.curve_points(300)
    P = np.vstack([P, P[:1]])
    ax.plot(P[:, 0], P[:, 1], P[:, 2], "--", color=colour, lw=1, alpha=0.6)
    Y = res.task_position
    ax.plot(Y[:, 0], Y[:, 1], Y[:, 2], color=colour, lw=1.5, label=f"hand path, {label}")
    ax.scatter(*Y[0], color=colour, s=20)
ax.set(xlabel="x [m]", ylabel="y [m]", zlabel="z [m]", title="Panda's hand (solid) on two space curves (dashed)")
ax.set_box_aspect((1, 1, 0.7))
ax.legend(loc="upper left", fontsize=8)
show(fig)
"""
    ),
    md(
        r"""
**Conclusion.** The second curve is far from planar (its points are on average more than 1 cm from any plane),
and Panda reaches it (within 2 mm) in less than 2 s, then stays within 1 mm of it.
"""
    ),
    code(
        """
s2 = runs2["Panda, saddle rim"].summary(transient=TRANSIENT, reach_tol=REACH)
assert flatness > 1e-2, flatness
assert s2["time_to_reach"] < 2.0 and s2["max_distance"] < 1e-3, s2
"""
    ),
    md(
        r"""
## 4. A second arm, from a URDF file

The UR5 URDF shipped with `example-robot-data` is loaded here from its *file path*, as any URDF on disk would
be (`vfc.Robot.from_urdf(path, ee_frame=..., task_axes=...)`); the same `track` function runs it: a circle in a
tilted plane near the tool's rest position, M̄ = M(q_rest), the same gains, a posture field in the null space
(6 joints, 3 task coordinates).
"""
    ),
    code(
        """
from example_robot_data.robots_loader import ROBOTS

ur5_path = ROBOTS["ur5"]().df_path
print("URDF file: .../" + "/".join(ur5_path.replace(os.sep, "/").split("/")[-4:]))
ur5 = vfc.Robot.from_urdf(ur5_path, ee_frame="tool0", task_axes="xyz")
UR5_REST = np.array([0.0, -1.2, 1.6, -1.97, -1.57, 0.0])
y_rest = ur5.task_position(UR5_REST)
print(ur5, " torque limits [N m]:", ur5.torque_limits, " tool at rest:", np.round(y_rest, 3), "m")

ur5_circle = vfc.fields.circle_3d(center=y_rest + np.array([0.0, 0.1, 0.0]), radius=0.1, normal=(0.0, 0.3, 1.0))
runs3 = {"UR5, circle": track(ur5, ur5_circle, UR5_REST, UR5_REST)[0]}
display(summarize(runs3, UR5_REST))

fig, axes = plt.subplots(1, 2, figsize=(11, 3.4))
for label, res in {**runs, **runs2, **runs3}.items():
    axes[0].semilogy(res.t, 1e3 * res.distance, label=label)
    axes[1].semilogy(res.t, np.linalg.norm(res.velocity_error, axis=1), label=label)
axes[0].set(xlabel="time [s]", ylabel="distance to the curve [mm]", ylim=(1e-2, 200))
axes[1].set(xlabel="time [s]", ylabel="‖ϑ(q) − q̇‖ [rad/s]", ylim=(1e-4, 1))
axes[1].legend(fontsize=8)
fig.suptitle("Every run: distance to its curve and velocity-field error")
fig.tight_layout()
show(fig)
"""
    ),
    md(
        r"""
**Conclusion.** The UR5, loaded from a file path and run by the same code, reaches its circle (within 2 mm) in
less than 3 s and then stays within 2 mm of it.
"""
    ),
    code(
        """
s3 = runs3["UR5, circle"].summary(transient=TRANSIENT, reach_tol=REACH)
assert s3["time_to_reach"] < 3.0 and s3["max_distance"] < 2e-3, s3
"""
    ),
    md(
        r"""
## 5. The replay

Panda on the tilted circle, with the desired curve, the traced path and the desired and actual hand
velocities. Panda's meshes make this replay several MB, so the committed notebook leaves it out: running the
cell embeds it (or, with `VFC_NOTEBOOK_REPLAY=file`, writes `replay_panda.html`).
"""
    ),
    code(
        """
run = runs["Panda, circle, posture field"]
if REPLAY == "embed":
    display(vfc.viz.notebook_html(run, panda, field=panda_field, height=480, arrows=False))
elif REPLAY == "file":
    print("wrote", vfc.viz.export_html(run, panda, "replay_panda.html", field=panda_field, arrows=False))
else:
    print("Replay left out of the committed notebook (VFC_NOTEBOOK_REPLAY=off): run this cell to embed it.")
"""
    ),
]

# --------------------------------------------------------------------------- 03
NB03 = [
    md(
        r"""
# 03 — Tuning and robustness

Sec. V-D of the paper gives three tuning steps for the robust controller (11)–(12):

1. choose M̄ to satisfy the condition of Lemma 1;
2. choose the inner-loop gain K_r for the performance wanted;
3. choose ξ > 0 small enough, and compute the PI gains K_P = ξ⁻¹I + K_r, K_I = ξ⁻¹K_r of (15);

and notes that, in practice, the smallest ξ is limited by measurement noise and unmodelled dynamics.
This notebook follows the steps on the paper's arm and task, one plot each, and then tests the controller
against what a real arm adds: actuator saturation (with and without the anti-reset windup of Sec. V-C),
payload and mass mismatch, and encoder resolution and noise.

Every run is the paper's closed loop (field (28), T_s = 2.5 ms, friction, the paper's encoders with
backward-difference velocities, torque limits 200 and 15 N m) for 10 s, with one thing changed; residual
errors are rms of ‖ϑ(q) − q̇‖ after a 5 s transient. Runs go through `vfc.sweep`, serially here (a sweep in
processes or on Dask needs `make_run` defined in an importable module). Each section ends with one sentence of
conclusion, asserted on the numbers shown. The notebook runs in about a minute.
"""
    ),
    SETUP,
    code(
        """
from vfc_pin import paper

arm = vfc.paper_arm()
circle = vfc.fields.PaperCircle()
field = vfc.fields.task_to_joint(circle, arm)
Q0 = np.deg2rad(paper.Q0_DEG)
TS, DURATION, TRANSIENT = paper.SAMPLE_TIME, 10.0, 5.0


def paper_loop(xi=0.025, Kr=paper.KR, Mbar=paper.MBAR, plant=None, controller="robust", duration=DURATION,
               **plant_options):
    \"\"\"One run of the paper's closed loop; keyword arguments override the plant options of Sec. VI.\"\"\"
    if controller == "robust":
        ctrl = vfc.control.RobustVFC(field, Mbar=Mbar, Kr=Kr, xi=xi, sample_time=TS,
                                     torque_limits=arm.torque_limits)
    else:  # the inverse-dynamics law (4) with the nominal model (friction included)
        ctrl = vfc.control.InverseDynamicsVFC(field, arm, Kr=Kr, sample_time=TS,
                                              torque_limits=arm.torque_limits, friction=True)
    options = {**paper.plant_options(), **plant_options}
    return vfc.simulate(arm if plant is None else plant, ctrl, Q0, duration=duration, **options)


def run_sweep(make_run, grid):
    table = vfc.sweep(make_run, grid, executor="serial", transient=TRANSIENT, progress=False)
    assert table["error"].eq("").all(), table.attrs["tracebacks"]
    return table
"""
    ),
    md(
        r"""
## Step 1 — choosing M̄

Three constant choices: the paper's M̄ = diag(3.0, 0.2), the upper bounds of the diagonal of M(q) that the
paper rounded up (`suggest_mbar(...).diagonal`), and the scalar M̄ = c I that minimises Lemma 1's
α = max_q ‖M(q)⁻¹M̄ − I‖₂ (`suggest_mbar(...).scalar`, c = 2λΛ/(λ + Λ) with λ, Λ the extreme eigenvalues of
M(q) over the joint range). Lemma 1 asks α < 1. The boundary layer (22), e_η' = −M⁻¹M̄ e_η in the fast time
t/ξ, is stable for every SPD M̄, with decay rate λ_min(M̄^½M⁻¹M̄^½) (`boundary_layer_rate`). On this arm
M(q) depends on q2 only, so both quantities are curves in q2.
"""
    ),
    code(
        """
suggestion = vfc.tuning.suggest_mbar(arm)
MBARS = {"paper diag(3.0, 0.2)": paper.MBAR,
         "diagonal bounds": suggestion.diagonal,
         f"scalar {suggestion.c:.4f} I": suggestion.scalar}

q2 = np.linspace(-np.pi, np.pi, 721)
Ms = np.array([arm.mass_matrix([0.0, x]) for x in q2])
fig, axes = plt.subplots(1, 2, figsize=(11, 3.6))
tuning_rows = {}
for name, Mbar in MBARS.items():
    A = np.linalg.solve(Ms, np.broadcast_to(Mbar, Ms.shape))
    alpha_q = np.linalg.norm(A - np.eye(2), ord=2, axis=(1, 2))
    rate_q = np.array([np.min(np.linalg.eigvals(a).real) for a in A])   # eigenvalues of M⁻¹M̄ = those of M̄^½M⁻¹M̄^½
    axes[0].plot(np.rad2deg(q2), alpha_q, label=name)
    axes[1].plot(np.rad2deg(q2), rate_q, label=name)
    tuning_rows[name] = {"Mbar diagonal": np.round(np.diag(Mbar), 4),
                         "Lemma 1 alpha": float(vfc.tuning.lemma1_alpha(arm, Mbar)),
                         "boundary-layer rate": float(vfc.tuning.boundary_layer_rate(arm, Mbar))}
axes[0].axhline(1.0, color="k", lw=0.8, ls="--")
axes[0].set(xlabel="$q_2$ [deg]", ylabel=r"$\\|M^{-1}\\bar M - I\\|_2$", title="Lemma 1 (must stay below 1)")
axes[1].set(xlabel="$q_2$ [deg]", ylabel=r"$\\lambda_{min}(M^{-1}\\bar M)$", title="Boundary-layer decay rate",
            yscale="log")
axes[0].legend(fontsize=8)
fig.tight_layout()
show(fig)

mbar_table = run_sweep(lambda name: paper_loop(Mbar=MBARS[name]), {"name": list(MBARS)})
for name, rms, dist in zip(mbar_table["name"], mbar_table["rms_velocity_error"], mbar_table["max_distance"]):
    tuning_rows[name].update({"rms error [rad/s]": rms, "max distance [mm]": 1e3 * dist})
step1 = pd.DataFrame(tuning_rows).T
display(step1)
"""
    ),
    md(
        r"""
**Conclusion.** Lemma 1 would pick the scalar M̄ (the only one with α < 1), yet it tracks worst; the
boundary-layer rate, not α, ranks the three choices in the order of their closed-loop errors, and the paper's
M̄, which violates Lemma 1 the most, tracks best.
"""
    ),
    code(
        """
alpha, rate = step1["Lemma 1 alpha"].astype(float), step1["boundary-layer rate"].astype(float)
rms = step1["rms error [rad/s]"].astype(float)
assert (alpha < 1).sum() == 1 and alpha.idxmin() == rms.idxmax()
assert list(rate.sort_values(ascending=False).index) == list(rms.sort_values().index)
assert rms.idxmin() == "paper diag(3.0, 0.2)" and alpha.idxmax() == "paper diag(3.0, 0.2)"
print("rms error [rad/s]:", rms.round(4).to_dict(), "\\nboundary-layer rate:", rate.round(3).to_dict())
"""
    ),
    md(
        r"""
## Step 2 — choosing K_r

K_r is the rate of the exact closed loop ė_r = −K_r e_r (5): the larger, the stiffer the velocity loop.
With ξ = 25 ms fixed, the sweep below goes from K_r = 1 to 250 s⁻¹. Besides the residual error it reports how
rough the elbow torque is: the rms of its change from one sample to the next after the transient.
"""
    ),
    code(
        """
def kr_run(Kr):
    res = paper_loop(Kr=Kr)
    s = res.summary(transient=TRANSIENT)
    after = res.t >= TRANSIENT
    s["torque_jitter_2"] = float(np.sqrt(np.mean(np.diff(res.tau[after, 1]) ** 2)))
    return s


kr_table = run_sweep(kr_run, {"Kr": [1.0, 3.0, 6.6, 30.0, 120.0, 250.0]})
display(kr_table[["Kr", "rms_velocity_error", "max_distance", "time_to_reach", "torque_jitter_2"]])

fig, ax = plt.subplots()
ax.loglog(kr_table["Kr"], kr_table["rms_velocity_error"], "o-", label="rms velocity-field error [rad/s]")
ax.loglog(kr_table["Kr"], kr_table["torque_jitter_2"], "s--", label="elbow torque jitter [N m per sample]")
ax.axvline(paper.KR, color="k", lw=0.8, ls=":", label="paper's K_r = 6.6")
ax.set(xlabel="$K_r$ [1/s]", title="Choosing $K_r$ (ξ = 25 ms)")
ax.legend(fontsize=8)
show(fig)
"""
    ),
    md(
        r"""
**Conclusion.** Raising K_r lowers the residual error up to K_r ≈ 120 s⁻¹ (more than five times lower than
at the paper's 6.6); beyond that the error rises again, and the elbow torque gets rougher at every step up in K_r:
sampling and encoder quantization, amplified by the gain, set the useful range.
"""
    ),
    code(
        """
kr = kr_table.set_index("Kr")
e, jitter = kr["rms_velocity_error"], kr["torque_jitter_2"]
assert e.loc[:120.0].is_monotonic_decreasing and e.loc[250.0] > e.loc[120.0]
assert e.loc[120.0] < e.loc[6.6] / 5
assert jitter.is_monotonic_increasing
print("rms error [rad/s]:", e.round(4).to_dict())
"""
    ),
    md(
        r"""
## Step 3 — choosing ξ

Proposition 1: the smaller ξ, the smaller the residual set. But the observer is sampled: its fast mode
e_η' = −M⁻¹M̄ e_η/ξ, integrated by explicit Euler at T_s, is stable only if ξ > T_s λ_max(M⁻¹M̄)/2
(`vfc.tuning.min_xi`, over the whole joint range; `xi_path` below is the same bound over the configurations
the arm actually visits). The sweep goes from below these bounds up to 0.08 s; the table also gives the PI
gains of (15) for each ξ. A fast mode that the sampling destabilises shows as an oscillation from one sample to
the next: `jitter` is the rms of the change of e_r per sample, and a run counts as unstable when it exceeds
0.1 rad/s.
"""
    ),
    code(
        """
xi_min = vfc.tuning.min_xi(arm, paper.MBAR, TS)


def xi_run(xi):
    res = paper_loop(xi=xi)
    s = res.summary(transient=TRANSIENT)
    after = res.t >= TRANSIENT
    s["jitter"] = float(np.sqrt(np.mean(np.sum(np.diff(res.velocity_error[after], axis=0) ** 2, axis=1))))
    lam = [np.max(np.linalg.eigvals(np.linalg.solve(arm.mass_matrix(q), paper.MBAR)).real) for q in res.q[::10]]
    s["xi_path"] = TS * max(lam) / 2          # the sampling bound over the configurations of this run
    return s


XIS = [0.002, 0.0025, 0.003, 0.004, 0.006, 0.01, 0.025, 0.05, 0.08]
xi_table = run_sweep(xi_run, {"xi": XIS})
gains = [vfc.tuning.pi_gains(xi, paper.KR, n=2) for xi in XIS]
xi_table["K_P"] = [kp[0, 0] for kp, _ in gains]
xi_table["K_I"] = [ki[0, 0] for _, ki in gains]
xi_table["unstable"] = xi_table["jitter"] > 0.1
xi_path = float(xi_table.set_index("xi").loc[0.025, "xi_path"])   # along the circle, from a stable run
display(xi_table[["xi", "K_P", "K_I", "rms_velocity_error", "max_distance", "jitter", "unstable"]])

fig, ax = plt.subplots()
ok = ~xi_table["unstable"]
ms = 1e3 * xi_table["xi"]
ax.loglog(ms[ok], xi_table["rms_velocity_error"][ok], "o-", label="rms error, stable")
ax.loglog(ms[~ok], xi_table["rms_velocity_error"][~ok], "x", color="tab:red", ms=9, label="rms error, unstable")
ax.loglog(ms, xi_table["jitter"], ":", color="tab:purple", label="jitter (change of e_r per sample)")
ax.axvline(1e3 * xi_min, color="k", ls="--", lw=0.8, label=f"min_xi = {1e3 * xi_min:.2f} ms (joint range)")
ax.axvline(1e3 * xi_path, color="tab:red", ls="--", lw=0.8, label=f"xi_path = {1e3 * xi_path:.2f} ms (on the circle)")
for x in paper.XIS:
    ax.axvline(1e3 * x, color="0.7", lw=0.6)
ax.set_xticks(1e3 * np.array(XIS), [f"{1e3 * x:g}" for x in XIS])
ax.minorticks_off()
ax.set(xlabel="ξ [ms]", ylabel="[rad/s]", title="Residual error vs ξ (grey: the paper's three ξ)")
ax.legend(fontsize=8)
show(fig)
"""
    ),
    md(
        r"""
**Conclusion.** From ξ = 0.08 s down to ≈ 4 ms the residual error falls with ξ, roughly in proportion
(Proposition 1); below that, sampling takes over: the error rises again, and every ξ below the Euler bound
along the circle (`xi_path`, 2.76 ms) is unstable while every ξ above it is stable. The guideline's bound over
the whole joint range, `min_xi` (3.26 ms), is therefore safe, and slightly conservative.
"""
    ),
    code(
        """
x = xi_table.set_index("xi")
e = x["rms_velocity_error"]
assert e.loc[0.004:].is_monotonic_increasing                       # smaller ξ, smaller error, down to 4 ms
assert 3e-3 <= e.idxmin() <= 6e-3                                   # the best ξ is a few milliseconds
assert e.loc[0.004] < e.loc[0.003] < e.loc[0.0025]                  # below it the error rises again
assert (x["unstable"] == (x.index < xi_path)).all()                 # unstable exactly below the path bound
assert x["unstable"].any() and xi_path < xi_min                     # min_xi is safe and conservative
assert abs(xi_path - 2.76e-3) < 5e-5 and abs(xi_min - 3.26e-3) < 5e-5   # the values quoted above
slope = np.polyfit(np.log(x.index[x.index >= 0.006]), np.log(e[x.index >= 0.006]), 1)[0]
assert 0.6 < slope < 1.3, slope                                     # roughly proportional
print(f"error ∝ ξ^{slope:.2f} for ξ ≥ 6 ms; best ξ = {1e3 * e.idxmin():g} ms ({e.min():.4f} rad/s); "
      f"unstable for ξ ≤ {1e3 * x.index[x['unstable']].max():g} ms; xi_path = {1e3 * xi_path:.2f} ms, "
      f"min_xi = {1e3 * xi_min:.2f} ms")
"""
    ),
    md(
        r"""
## Saturation, with and without anti-windup

The observer form has a built-in anti-reset windup (Sec. V-C): it is driven by the torque actually applied,
sat(τ_c), not by the computed one, so its integral state cannot wind up while a motor saturates
(`anti_windup=True`, the default). To provoke saturation: a joint point attractor ϑ = K_ϑ (q_d − q)
(Remark 3) with K_ϑ = 8 s⁻¹, from q(0) = (45°, 90°) to q_d = (−30°, 20°), with motors limited to 30 and 3 N m.
"""
    ),
    code(
        """
Q_D = np.deg2rad([-30.0, 20.0])
LIMITS = np.array([30.0, 3.0])
attractor = vfc.fields.JointPointAttractor(Q_D, 8.0)
windup = {}
for aw in (True, False):
    ctrl = vfc.control.RobustVFC(attractor, Mbar=paper.MBAR, Kr=paper.KR, xi=0.025, sample_time=TS,
                                 torque_limits=LIMITS, anti_windup=aw)
    windup[aw] = vfc.simulate(arm, ctrl, Q0, duration=3.0, **{**paper.plant_options(), "torque_limits": LIMITS})

fig, axes = plt.subplots(1, 2, figsize=(11, 3.6))
overshoot, saturated = {}, {}
for aw, res in windup.items():
    label = "anti-windup" if aw else "no anti-windup"
    axes[0].plot(res.t, np.rad2deg(res.q[:, 1]), label=label)
    axes[1].plot(res.t, res.tau_command[:, 1], lw=0.8, label=label)
    overshoot[label] = float(np.max(np.rad2deg(Q_D[1] - res.q[:, 1])))      # q2 moves down to q_d
    saturated[label] = float(np.mean(res.saturated()[:, 1]) * res.duration)
axes[0].axhline(np.rad2deg(Q_D[1]), color="k", ls="--", lw=0.8, label="$q_{d,2}$")
axes[0].set(xlabel="time [s]", ylabel="$q_2$ [deg]", title="Elbow angle")
axes[1].axhspan(-LIMITS[1], LIMITS[1], color="0.9")
axes[1].set(xlabel="time [s]", ylabel=r"$\\tau_{c,2}$ [N m]", title="Computed elbow torque (grey: the limits)",
            ylim=(-15, 15))
axes[0].legend(fontsize=8)
fig.tight_layout()
show(fig)
display(pd.DataFrame({"overshoot of q2 [deg]": overshoot, "time saturated, elbow [s]": saturated}))
"""
    ),
    md(
        r"""
**Conclusion.** With the built-in anti-windup the elbow reaches q_d with an overshoot under 1°; fed with the
computed torque instead, the integral winds up while the elbow saturates and the elbow overshoots by more
than 10°, saturating for longer.
"""
    ),
    code(
        """
assert overshoot["anti-windup"] < 1.0 and overshoot["no anti-windup"] > 10.0, overshoot
assert saturated["no anti-windup"] > saturated["anti-windup"], saturated
"""
    ),
    md(
        r"""
## Payload and mass mismatch

The controller keeps its nominal model; only the plant changes: a payload at the tip
(`arm.with_payload(m)`) or every link's mass and inertia scaled (`arm.with_scaled_masses(s)`). Beside the
robust controller, the inverse-dynamics law (4) with the nominal model, which is exact only when the model is.
"""
    ),
    code(
        """
def mismatch_run(controller, payload=0.0, scale=1.0):
    plant = arm
    if payload:
        plant = plant.with_payload(payload)
    if scale != 1.0:
        plant = plant.with_scaled_masses(scale)
    return paper_loop(plant=plant, controller=controller)


mm_grid = [{"controller": c, "payload": m} for c in ("robust", "inverse dynamics") for m in (0.0, 1.0, 2.0, 4.0)]
mm_grid += [{"controller": c, "scale": s} for c in ("robust", "inverse dynamics") for s in (0.5, 2.0)]
mm_table = run_sweep(mismatch_run, mm_grid)
mm_table["payload"] = mm_table["payload"].fillna(0.0)
mm_table["scale"] = mm_table["scale"].fillna(1.0)
display(mm_table[["controller", "payload", "scale", "rms_velocity_error", "max_distance", "saturation_fraction"]])

fig, axes = plt.subplots(1, 2, figsize=(11, 3.6), sharey=True)
for c, marker in (("robust", "o-"), ("inverse dynamics", "s--")):
    t = mm_table[(mm_table["controller"] == c) & (mm_table["scale"] == 1.0)]
    axes[0].semilogy(t["payload"], t["rms_velocity_error"], marker, label=c)
    t = mm_table[(mm_table["controller"] == c) & (mm_table["payload"] == 0.0)].sort_values("scale")
    axes[1].semilogy(t["scale"], t["rms_velocity_error"], marker, label=c)
axes[0].set(xlabel="payload at the tip [kg]", ylabel="rms ‖ϑ(q) − q̇‖ [rad/s]", title="Payload")
axes[1].set(xlabel="plant masses / model masses", title="Mass mismatch", xscale="log")
axes[1].set_xticks([0.5, 1.0, 2.0], ["0.5", "1", "2"])
axes[1].minorticks_off()
axes[0].legend(fontsize=8)
fig.tight_layout()
show(fig)
"""
    ),
    md(
        r"""
**Conclusion.** The robust controller keeps its residual error below twice the nominal one for payloads up
to 2 kg and for plant masses from half to twice the model's, while the inverse-dynamics law on the nominal
model loses the circle (error at least ten times larger) in every one of these cases; at 4 kg the payload's
weight alone needs more than the elbow's 15 N m, and no controller can follow the circle.
"""
    ),
    code(
        """
t = mm_table.set_index(["controller", "payload", "scale"])["rms_velocity_error"]
nominal = t[("robust", 0.0, 1.0)]
mismatched = [(1.0, 1.0), (2.0, 1.0), (0.0, 0.5), (0.0, 2.0)]
for case in mismatched:
    assert t[("robust", *case)] < 2 * nominal, case
    assert t[("inverse dynamics", *case)] > 10 * t[("robust", *case)], case
elbow_load = 4.0 * 9.81 * 0.45                                # payload weight times l2 [N m]
assert elbow_load > arm.torque_limits[1]
assert mm_table.set_index(["controller", "payload", "scale"]).loc[("robust", 4.0, 1.0), "max_distance"] > 0.1
print(f"robust: {nominal:.4f} rad/s nominal, at most {max(t[('robust', *c)] for c in mismatched):.4f} rad/s "
      f"mismatched; inverse dynamics: at least {min(t[('inverse dynamics', *c)] for c in mismatched):.3f} rad/s "
      f"mismatched; 4 kg at the tip needs {elbow_load:.1f} N m at the elbow")
"""
    ),
    md(
        r"""
## Encoder resolution and noise

The controller's velocity is the backward difference of encoder positions, so an encoder step δ = 2π/counts
becomes a velocity step δ/T_s (for the paper's elbow encoder, 655 360 counts/rev: 3.8 mrad/s). Below, the
resolution of both encoders is lowered (left) and, with the paper's encoders, white noise is added to the
measured positions (right), for a small ξ = 5 ms and the paper's ξ = 25 ms.
"""
    ),
    code(
        """
PAPER_COUNTS = paper.ENCODER_COUNTS


def sensing_run(xi, counts=None, noise=0.0):
    return paper_loop(xi=xi, encoder_counts=PAPER_COUNTS if counts is None else counts,
                      noise_std=noise or None)


COUNTS = [None, 16384, 4096]
NOISES = [1e-5, 1e-4]
sensing_grid = [{"xi": xi, "counts": c} for xi in (0.005, 0.025) for c in COUNTS]
sensing_grid += [{"xi": xi, "noise": n} for xi in (0.005, 0.025) for n in NOISES]
sensing = run_sweep(sensing_run, sensing_grid)
sensing["counts/rev"] = sensing["counts"].map(lambda c: "paper's" if c is None or c != c else f"{int(c)}")
sensing["noise"] = sensing["noise"].fillna(0.0)
display(sensing[["xi", "counts/rev", "noise", "rms_velocity_error", "max_distance"]])

fig, axes = plt.subplots(1, 2, figsize=(11, 3.6), sharey=True)
for xi, marker in ((0.005, "o-"), (0.025, "s--")):
    t = sensing[(sensing["xi"] == xi) & (sensing["noise"] == 0.0)]
    axes[0].semilogy(t["counts/rev"], t["rms_velocity_error"], marker, label=f"ξ = {1e3 * xi:g} ms")
    t = sensing[(sensing["xi"] == xi) & ((sensing["noise"] > 0) | (sensing["counts/rev"] == "paper's"))]
    t = t.drop_duplicates("noise").sort_values("noise")
    axes[1].semilogy(["0"] + [f"{n:g}" for n in t["noise"][1:]], t["rms_velocity_error"], marker,
                     label=f"ξ = {1e3 * xi:g} ms")
axes[0].set(xlabel="encoder counts per revolution", ylabel="rms ‖ϑ(q) − q̇‖ [rad/s]", title="Encoder resolution")
axes[1].set(xlabel="position noise std [rad] (paper's encoders)", title="Measurement noise")
axes[0].legend(fontsize=8)
fig.tight_layout()
show(fig)
"""
    ),
    md(
        r"""
**Conclusion.** With the paper's encoders the small ξ = 5 ms has less than half the residual error of
ξ = 25 ms, but at 16 384 counts/rev or below, or with 1e-4 rad of position noise, the order flips: the
measurement, not the controller, sets the smallest useful ξ, as Sec. V-D says.
"""
    ),
    code(
        """
s = sensing.set_index(["xi", "counts/rev", "noise"])["rms_velocity_error"]
assert s[(0.005, "paper's", 0.0)] < 0.5 * s[(0.025, "paper's", 0.0)]
for key in (("16384", 0.0), ("4096", 0.0), ("paper's", 1e-4)):
    assert s[(0.005, *key)] > s[(0.025, *key)], key
print("rms error [rad/s], ξ = 5 ms vs 25 ms:",
      {f"{k[0]}, noise {k[1]:g}": (round(float(s[(0.005, *k)]), 4), round(float(s[(0.025, *k)]), 4))
       for k in (("paper's", 0.0), ("16384", 0.0), ("4096", 0.0), ("paper's", 1e-5), ("paper's", 1e-4))})
"""
    ),
]

NOTEBOOKS = {
    "01_paper_reproduction.ipynb": NB01,
    "02_any_urdf_arm.ipynb": NB02,
    "03_tuning_and_robustness.ipynb": NB03,
}


def build(name: str):
    """The notebook ``name`` as an nbformat object, without outputs (deterministic cell ids)."""
    import nbformat

    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"}
    nb.metadata["language_info"] = {"name": "python"}
    stem = name.split("_", 1)[0]
    for i, (kind, text) in enumerate(NOTEBOOKS[name]):
        cell = nbformat.v4.new_markdown_cell(text) if kind == "markdown" else nbformat.v4.new_code_cell(text)
        cell["id"] = f"nb{stem}-{i:02d}"
        nb.cells.append(cell)
    return nb


def execute(nb, timeout: int = CELL_TIMEOUT, env: dict[str, str] | None = None):
    """Run every cell in a fresh python3 kernel whose working directory is notebooks/."""
    import nbclient

    old = {k: os.environ.get(k) for k in (env or {})}
    os.environ.update(env or {})
    try:
        client = nbclient.NotebookClient(
            nb, timeout=timeout, kernel_name="python3", record_timing=False,
            resources={"metadata": {"path": str(HERE)}},
        )
        client.execute()
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    nb.metadata.pop("widgets", None)
    return nb


def main(argv: list[str] | None = None) -> int:
    """Write (and execute) the notebooks named on the command line, or all."""
    import nbformat

    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("names", nargs="*", help="prefixes of notebook names (default: all)")
    parser.add_argument("--no-execute", action="store_true", help="write the cells without running them")
    args = parser.parse_args(argv)
    names = [n for n in NOTEBOOKS if not args.names or any(n.startswith(p) for p in args.names)]
    if not names:
        parser.error(f"no notebook matches {args.names}; known: {list(NOTEBOOKS)}")
    for name in names:
        nb = build(name)
        t0 = time.perf_counter()
        if not args.no_execute:
            execute(nb, env={"MPLBACKEND": "Agg", "VFC_NOTEBOOK_REPLAY": "off"})
        path = HERE / name
        nbformat.write(nb, path)
        print(f"{name}: {path.stat().st_size / 1e3:.0f} kB, {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
