# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 06 — Obstacles and joint limits
#
# A velocity field says where the tool should go; it says nothing about the rest of the arm. Here
# `vfc_pin.fields.avoid` wraps a field so that **every link** keeps a margin from analytic obstacles and the
# joints stay inside their limits, with the exact rate β = Dϑ·q̇ that the robust controller (11)–(12) feeds
# forward. The law, its proof and its limits are on the docs page *Obstacles and joint limits*.
#
# 1. the paper's arm on the circle (28) with a disc beside it, in its plane;
# 2. a Panda tracing a circle in space past a ball and a box by the path of its wrist;
# 3. β against finite differences, and the field unchanged far away, bit for bit;
# 4. what the law does not do: a disc sitting *on* the circle stops the arm in front of it.
#
# Every run is the robust VFC on the stick-slip plant with torque limits. About a minute.

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np

import vfc_pin as vfc
from vfc_pin.fields import Box, Sphere, avoid

arm = vfc.paper_arm()
circle28 = vfc.fields.PaperCircle()
plain = vfc.fields.task_to_joint(circle28, arm)


def paper_run(field, duration=20.0):
    """The paper's plant and robust VFC (ξ = 10 ms, 2.5 ms sampling), from q(0) = (45°, 90°)."""
    ctrl = vfc.control.RobustVFC(
        field, Mbar=np.diag([3.0, 0.2]), Kr=6.6, xi=0.01, sample_time=0.0025, torque_limits=arm.torque_limits
    )
    return vfc.simulate(
        arm, ctrl, np.radians([45.0, 90.0]), duration=duration, friction=True, torque_limits=True
    )


def draw_disc(ax, shape, margin, color):
    """The disc (a sphere centred in the x-z plane) and its margin, in the task plane."""
    c = shape.center[[0, 2]]
    ax.add_patch(plt.Circle(c, shape.radius, color=color, alpha=0.6))
    ax.add_patch(plt.Circle(c, shape.radius + margin, color=color, fill=False, ls="--"))


# %% [markdown]
# ## 1. The paper's arm past a disc
#
# The disc (radius 30 mm) sits 90 mm outside the circle; the arm's links are capsules of radius 50 mm along
# the chain, and the margin is 50 mm, so the tool has to bend its path inwards to pass.

# %%
disc = Sphere((0.318 + 0.29, 0.0, 0.318), 0.03)
safe = avoid(plain, arm, disc, margin=0.05)
res, bare = paper_run(safe), paper_run(plain)
clear, clear_bare = safe.clearances(res.q), safe.clearances(bare.q)
past = (res.t > 8.0) & (clear > safe.margin + safe.influence + 0.01)

fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
ref = circle28.curve_points(300)
ax.plot(ref[:, 0], ref[:, 1], "m", lw=1, label="circle (28)")
ax.plot(bare.task_position[:, 0], bare.task_position[:, 1], color="0.6", label="without avoid")
ax.plot(res.task_position[:, 0], res.task_position[:, 1], "g", label="with avoid")
draw_disc(ax, disc, safe.margin, "tab:red")
ax.set_aspect("equal")
ax.set_xlabel("y1 [m]")
ax.set_ylabel("y2 [m]")
ax.legend(loc="lower left", fontsize=8)
bx.plot(res.t, 1e3 * clear, "g", label="with avoid")
bx.plot(bare.t, 1e3 * clear_bare, color="0.6", label="without")
bx.axhline(1e3 * safe.margin, color="k", ls="--", lw=0.8, label="margin")
bx.axhline(1e3 * safe.margin / 2, color="k", ls=":", lw=0.8, label="margin / 2")
bx.set_xlabel("t [s]")
bx.set_ylabel("smallest link-disc clearance [mm]")
bx.legend(fontsize=8)
plt.tight_layout()
plt.show()
print(f"min clearance {1e3 * clear.min():.1f} mm (without: {1e3 * clear_bare.min():.1f} mm)")
print(f"past the disc, largest distance to the circle: {1e3 * res.distance[past].max():.2f} mm")

# %% [markdown]
# **Conclusion (paper arm).** Without avoidance the tool sweeps within a few mm of the disc; with it, the
# smallest clearance of any link stays above the 50 mm margin (the robust VFC tracks the pushed field
# closely), and once every link is out of the disc's reach the field is the circle's own again, and the tool
# is back within 5 mm of the circle.

# %%
assert clear.min() >= safe.margin / 2 and clear_bare.min() < safe.margin / 2
assert past.sum() > 1000 and res.distance[past].max() < 5e-3
assert res.info["min_clearance"] == clear.min()

# %% [markdown]
# ## 2. Panda past a ball and a box
#
# A circle of radius 15 cm in the plane x = 0.4 m; a ball and a small box sit beside it, where the wrist
# and the hand (a capsule from the last joint to the fingertips) pass. The push moves the links through the
# task's null space first (`task_weight`), so the hand can keep to its circle while the wrist turns away.

# %%
panda = vfc.Robot.from_example_robot_data(
    "panda",
    ee_frame="panda_hand",
    task_axes="xyz",
    locked_joints=("panda_finger_joint1", "panda_finger_joint2"),
)
q_rest = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
centre = np.array([0.40, 0.0, 0.45])
circle = vfc.fields.circle_3d(center=centre, radius=0.15, normal=(1.0, 0.0, 0.0))
posture = vfc.fields.JointPointAttractor(q_rest, 1.0, robot=panda)
plain_p = vfc.fields.task_to_joint(circle, panda, nullspace=posture)
shapes = [Sphere(centre + (0.11, 0.0, 0.15), 0.035), Box(centre + (0.125, 0.15, 0.0), (0.02, 0.03, 0.02))]
safe_p = avoid(plain_p, panda, shapes, margin=0.05)


def panda_run(field, duration=8.0):
    """Robust VFC at 1 kHz, M̄ = M(q_rest), stick-slip friction and Panda's torque limits."""
    ctrl = vfc.control.RobustVFC(
        field,
        Mbar=panda.mass_matrix(q_rest),
        Kr=20.0,
        xi=0.02,
        sample_time=0.001,
        torque_limits=panda.torque_limits,
    )
    return vfc.simulate(panda, ctrl, q_rest, duration=duration, friction=True, torque_limits=True)


res_p, bare_p = panda_run(safe_p), panda_run(plain_p)
clear_p, clear_pb = safe_p.clearances(res_p.q), safe_p.clearances(bare_p.q)
fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 3.8))
ax.plot(res_p.t, 1e3 * clear_p, "g", label="with avoid")
ax.plot(bare_p.t, 1e3 * clear_pb, color="0.6", label="without")
ax.axhline(50, color="k", ls="--", lw=0.8, label="margin")
ax.axhline(0, color="r", lw=0.8)
ax.set_xlabel("t [s]")
ax.set_ylabel("smallest link-obstacle clearance [mm]")
ax.legend(fontsize=8)
bx.semilogy(res_p.t, 1e3 * res_p.distance, "g", label="with avoid")
bx.semilogy(bare_p.t, 1e3 * bare_p.distance, color="0.6", label="without")
bx.set_xlabel("t [s]")
bx.set_ylabel("distance of the hand to the circle [mm]")
bx.legend(fontsize=8)
plt.tight_layout()
plt.show()
lo, hi = panda.model.lowerPositionLimit, panda.model.upperPositionLimit
inside = bool(np.all((res_p.q >= lo) & (res_p.q <= hi)))
after = res_p.t > 3.0
print(
    f"min clearance {1e3 * clear_p.min():.1f} mm (without: {1e3 * clear_pb.min():.1f} mm); "
    f"joints inside: {inside}"
)
print(f"after 3 s the hand stays within {1e3 * res_p.distance[after].max():.2f} mm of its circle")

# %% [markdown]
# **Conclusion (Panda).** Without avoidance the wrist goes into the box; with it every link keeps the
# margin, the joints stay inside their limits, and the hand stays within 5 mm of its circle after the
# approach: the null space did most of the avoiding.

# %%
assert clear_p.min() >= 0.025 and clear_pb.min() < 0.0 and inside
assert res_p.distance[after].max() < 5e-3

# %% [markdown]
# ## 3. β is exact; far away nothing changes
#
# β of the wrapped field is compared with a central difference of ϑ (step 1e-6) at configurations where the
# push acts, on both arms; and far from every obstacle the field returns the wrapped field's arrays.

# %%
rng = np.random.default_rng(0)
errors = []
for field, robot, q_ref, spread in ((safe, arm, np.radians([45.0, 90.0]), 2.5), (safe_p, panda, q_rest, 0.5)):
    while len(errors) < (20 if robot is arm else 40):
        q = q_ref + rng.uniform(-spread, spread, robot.nv)
        v = rng.normal(size=robot.nv)
        field.velocity_and_rate(q, v)
        if field.last_active:
            beta, fd = field.velocity_rate(q, v), field.velocity_rate_fd(q, v)
            errors.append(np.abs(beta - fd).max() / max(1.0, np.abs(fd).max()))
far = avoid(plain, arm, Sphere((3.0, 0.0, 3.0), 0.1))
same = all(
    far.velocity_and_rate(q, v)[1].tobytes() == plain.velocity_and_rate(q, v)[1].tobytes()
    for q, v in zip(rng.uniform(-2.5, 2.5, (50, 2)), rng.normal(size=(50, 2)), strict=True)
)
plt.figure(figsize=(6, 3))
plt.semilogy(errors, "o")
plt.xlabel("sample (20 paper arm, then 20 Panda)")
plt.ylabel("relative |β − FD|")
plt.show()
print(f"largest relative error {max(errors):.2e}; far field bit for bit the wrapped one: {same}")

# %% [markdown]
# **Conclusion (β).** The analytic β agrees with finite differences to better than 1e-6 relative wherever the
# push acts, and far from the obstacles the field is the wrapped one, bit for bit.

# %%
assert max(errors) < 1e-6 and same

# %% [markdown]
# ## 4. A limit: an obstacle on the contour
#
# The law pushes only as much as the barrier condition needs and gives the lost speed back along the
# obstacle's boundary. When the obstacle sits *on* the contour, the circle's own attraction pulls the tool
# back into it: the tool stops in front of the disc, at a spurious equilibrium where ϑ₀ points straight at
# the boundary. Safe, but stuck; keep contours clear of the obstacles' margins at the tool.

# %%
on_curve = Sphere((0.518, 0.0, 0.318), 0.03)
stuck_field = avoid(plain, arm, on_curve, margin=0.05)
stuck = paper_run(stuck_field, duration=12.0)
fig, ax = plt.subplots(figsize=(5, 4.2))
ax.plot(ref[:, 0], ref[:, 1], "m", lw=1)
ax.plot(stuck.task_position[:, 0], stuck.task_position[:, 1], "g")
draw_disc(ax, on_curve, stuck_field.margin, "tab:red")
ax.set_aspect("equal")
ax.set_xlabel("y1 [m]")
ax.set_ylabel("y2 [m]")
plt.show()
speed = np.linalg.norm(stuck.v[-400:], axis=1).max()
print(f"last second: joint speed at most {speed:.1e} rad/s, {1e3 * stuck.distance[-1]:.0f} mm off the circle")
print(f"min clearance {1e3 * stuck_field.clearances(stuck.q).min():.1f} mm")

# %% [markdown]
# **Conclusion (limit).** With the disc on the circle the arm comes to rest in front of it, tens of mm off
# the circle, and never hits it: the barrier holds, the progress along the contour does not.

# %%
assert speed < 1e-2 and stuck.distance[-1] > 0.02 and stuck_field.clearances(stuck.q).min() >= 0.025
