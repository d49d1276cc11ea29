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
# # 05 — Why velocity fields
#
# The paper's first argument for velocity field control (Sec. I) is one its experiment never shows: a
# controller that tracks a *timed* trajectory and falls behind tries to catch up, and leaves the contour on
# the way. On a circle the traced path shrinks inside the desired one: *radial reduction*. A velocity field
# says where to go from wherever the arm is, so it trades time keeping for staying on the contour.
#
# This notebook puts that argument to the test on the paper's arm and plant (friction, encoders,
# backward-difference velocities), and checks three claims that the experiment of Sec. VI does not cover:
#
# 1. the comparison: VFC (exact (4), robust (11)–(12), and the passive VFC of Li and Horowitz) against
#    computed torque and a PID that follow a timed y_d(t) around the same circle at the same speed c0, on a
#    fixed clock and on a clock re-timed from the state (the baseline a fair comparison needs), under a
#    torque limit the arm can climb and one it cannot, a payload and a push;
# 2. the region of attraction against ξ, with and without tight torque limits (Remark 10, Sec. V-C);
# 3. the observation error e_η = η − η̄ against the rate the boundary layer (22) certifies;
# 4. an actuator lag in the plant, and the smallest ξ that stays stable (Sec. V-D);
#
# and ends with the paper's errata, each with a number computed here. The study itself is `vfc-pin compare
# --out DIR` (`vfc_pin.paper.compare`, 30 s runs; `--claims` adds the claims studies); here the runs are
# shorter. The notebook runs in about a minute and a half.

# %%
# %matplotlib inline
import math

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from IPython.display import display

import vfc_pin as vfc
from vfc_pin import paper
from vfc_pin.paper import claims, compare

plt.rcParams.update({"figure.dpi": 72, "axes.grid": True, "grid.alpha": 0.3})
pd.set_option("display.precision", 3)


def show(fig):
    """Display a figure in the notebook and close it (works whatever the matplotlib backend)."""
    display(fig)
    plt.close(fig)


arm = vfc.paper_arm()
R0_MM = 1e3 * paper.CIRCLE["radius"]

# %% [markdown]
# ## 1. Two ways to say "go around the circle"
#
# The VFC field (28) gives a velocity at every point; its timed counterpart is the trajectory y_d(t) = y_c +
# r0 (cos φ(t), sin φ(t)), φ = φ0 + (c0/r0) t (`vfc.control.CircleTrajectory`), starting where the arm starts.
# The trackers turn it into a *timed* joint velocity ϑ_t = J⁻¹[ẏ_d + K_ϑ(y_d − y)] and close the same inner
# loop as VFC on e_r = ϑ_t − q̇: `ComputedTorqueTracker` is (4) with ϑ_t on the exact model, `PIDTracker` is
# (11)–(12) with ϑ_t and the same M̄, K_r, ξ (a PID with acceleration feed-forward, no model of g or C). K_ϑ =
# 4 k0* r0²/ε = 3.2 s⁻¹ is the field's own pull back onto the circle near it, so both kinds correct a radial
# error alike: the only difference is the clock.
#
# A reviewer would ask for one more baseline: the same trackers whose clock waits for the arm. With
# `retime=e₀` the reference is y_d(s) and s runs at ṡ = 1/(1 + (|e_y|/e₀)²) (e₀ = 5 mm, `compare.RETIME_E0`;
# `vfc.control.retimed_reference` gives y_d(s(t)) with its exact rates): the nominal rate on the reference,
# half of it 5 mm behind. These are `computed_torque_retimed` and `pid_retimed`.
#
# The torque limit must be one the arm can meet while staying on the circle. Holding the shoulder on the climb
# needs its gravity torque plus its dry friction, g₁ + F_c, up to 45.74 N m (`compare.holding_torque`, from
# the model). `torque_limit` allows 45.8 N m: above that, but below the ≈ 46.4 N m a lap at c0 needs, so the
# arm can climb, only slower than c0. The former 45 N m case is kept as `torque_limit_infeasible`: there a
# controller that stays on the circle *must* stall, and radial error alone would reward it. So the laps done
# and the fraction of samples saturated stand beside the radial errors.

# %%
traj, q0 = compare.reference(arm)
print(traj, "\nstart q(0) =", np.rad2deg(q0).round(2), "deg, y(0) =", arm.task_position(q0).round(4), "m")
print(f"K_theta = {compare.K_THETA:g} 1/s; one lap at c0 takes {traj.period:.3f} s")
hold, q_hold = compare.holding_torque(arm)
print(f"holding torque on the climb g1 + Fc = {hold:.2f} N m, at q = {np.rad2deg(q_hold).round(1)} deg")
conds = compare.conditions(arm)
display(pd.DataFrame({n: [c.text] for n, c in conds.items()}, index=["condition"]).T)

# %% [markdown]
# ## 2. The comparison
#
# Every controller under every condition, 14 s each (a lap is 12.6 s). The metrics: the radial error ρ − r0 (ρ
# = distance of the tip to the centre; its mean is the mean radius minus r0, negative for radial reduction),
# the fraction of samples saturated, the laps done (the angle travelled about the centre, in turns; 14 s at c0
# are 1.11 laps), the time lag behind the nominal clock, the first lap's time and its path-length error.

# %%
comp = compare.compare_study(duration=14.0, progress=False)
table = comp.table.set_index(["condition", "controller"])
display(table)
show(compare.paths_figure(comp))
show(compare.errors_figure(comp))
for line in comp.findings:
    print("-", line)

# %% [markdown]
# **Conclusion (nominal).** Without a disturbance nothing shrinks: every mean radius is within 2 mm of r0. The
# fixed-clock trackers keep the clock (within 0.1 s); the VFC runs fall a little behind it from the start (the
# field's speed is c0 only on the circle), and nothing pulls them back to a schedule they do not have. The
# re-timed PID falls behind most (more than 2 s at 14 s): its residual tracking error of a few mm, which the
# integral never quite removes on this plant, slows its clock all the time.

# %%
nom = table.loc["nominal"]
assert (nom["mean_radial_mm"] > -2.0).all() and (nom["max_radial_mm"] < 10.0).all()
assert (nom.loc[["computed_torque", "pid"], "final_lag_s"].abs() < 0.1).all()
assert (nom.loc[["vfc_exact", "vfc_robust", "vfc_passive"], "final_lag_s"] > 0.1).all()
assert (
    nom.loc["pid_retimed", "final_lag_s"] > 2.0
    and nom.loc["pid_retimed", "final_lag_s"] == nom["final_lag_s"].max()
)
print(nom[["mean_radial_mm", "max_radial_mm", "laps", "final_lag_s"]])

# %% [markdown]
# **Conclusion (torque limit, feasible).** At 45.8 N m the arm can climb, slowly. The fixed-clock trackers
# fall behind on the climb and catch up across the circle: computed torque comes 19 mm inside it, the PID 13
# mm, both on time. The VFCs stay within 10 mm (exact 5.0 mm, robust 9.2 mm) and pay in time: 0.6–1.4 s behind
# at 14 s. The re-timed trackers do as well or better than the VFCs on the contour (computed torque 2.7 mm,
# PID 7.2 mm) and pay in time the same way. So the radial reduction comes from the fixed clock, not from
# tracking as such: a tracker whose clock waits for the arm does not cut inside.

# %%
lim = table.loc["torque_limit"]
assert conds["torque_limit"].torque_limits[0] > hold  # feasible: the arm can climb
for c in ("computed_torque", "pid"):
    assert lim.loc[c, "min_radial_mm"] < -10.0 and abs(lim.loc[c, "final_lag_s"]) < 0.1
    assert lim.loc[f"{c}_retimed", "max_radial_mm"] < 0.6 * lim.loc[c, "max_radial_mm"]
    assert lim.loc[f"{c}_retimed", "final_lag_s"] > 0.5
assert (lim.loc[["vfc_exact", "vfc_robust", "vfc_passive"], "max_radial_mm"] < 10.0).all()
assert lim.loc["computed_torque_retimed", "max_radial_mm"] < lim.loc["vfc_exact", "max_radial_mm"]
assert lim.loc["pid_retimed", "max_radial_mm"] < lim.loc["vfc_robust", "max_radial_mm"]
assert (lim["saturation_fraction"] > 0.1).all()  # the limit binds for every controller
print(lim[["max_radial_mm", "min_radial_mm", "saturation_fraction", "laps", "final_lag_s"]])

# %% [markdown]
# **Conclusion (torque limit, infeasible).** At 45 N m, below the holding torque, every controller that stays
# on the circle stalls on the climb: the three VFCs and the two re-timed trackers alike, saturated more than
# 80 % of the samples, under 0.2 laps done. Their small radial errors there are those of an arm standing
# still. The fixed-clock trackers keep going by cutting across the circle (about 150 mm inside) and finish
# their laps on time. Neither is "better": one keeps the path, the other the schedule, and only a feasible
# limit lets a controller keep the path and move.

# %%
inf = table.loc["torque_limit_infeasible"]
assert conds["torque_limit_infeasible"].torque_limits[0] < hold
stall = ["vfc_exact", "vfc_robust", "vfc_passive", "computed_torque_retimed", "pid_retimed"]
assert (inf.loc[stall, "laps"] < 0.2).all() and (inf.loc[stall, "saturation_fraction"] > 0.8).all()
assert (inf.loc[stall, "max_radial_mm"] < 15.0).all()
for c in ("computed_torque", "pid"):
    assert inf.loc[c, "min_radial_mm"] < -100.0 and inf.loc[c, "laps"] > 1.0
print(inf[["max_radial_mm", "min_radial_mm", "saturation_fraction", "laps", "final_lag_s"]])

# %% [markdown]
# **Conclusion (payload).** A 0.5 kg payload that the model does not know is no question of timing: the four
# exact-model controllers (computed torque on either clock, the exact and the passive VFC) have no integral
# action, their elbow stiffness (M₂₂K_r ≈ 0.7 N m per rad/s) cannot hold the extra ≈ 2 N m, and all four
# lose the circle by more than 100 mm. The three robust controllers (observer/PID, same M̄ and ξ, on either
# clock) stay within 10 mm; no path shrinks.

# %%
pay = table.loc["payload"]
exact_model = ["computed_torque", "computed_torque_retimed", "vfc_exact", "vfc_passive"]
assert (pay.loc[exact_model, "max_radial_mm"] > 100.0).all()
assert (pay.loc[["pid", "pid_retimed", "vfc_robust"], "max_radial_mm"] < 10.0).all()
assert not (pay["mean_radial_mm"] < -2.0).any()
print(pay[["mean_radial_mm", "min_radial_mm", "max_radial_mm", "final_lag_s"]])

# %% [markdown]
# **Conclusion (push).** The push ((−38, −3) N m for 0.25 s) throws the exact-model controllers off: the
# computed-torque arm, catching up with its moving reference, cuts more than 10 mm inside the circle (its mean
# radius stays near r0: the episode is short) and is back on time; the exact VFC is thrown outward and never
# comes inside, and it keeps the lost time (seconds). The passive VFC does not come inside either, but the
# push has given the arm energy, which its passive law keeps: it then runs *faster* than the field, and its
# lap takes under 10 s instead of 12.8. The robust pair reject the push almost entirely (their integral acts
# within ξ = 25 ms): within 10 mm, no radial reduction either way, and so does the re-timed PID. The re-timed
# computed torque does not cut inside (5 mm at most) but, like the exact VFC, is thrown outward (about 106
# mm): what keeps a path under a push here is the integral action, not the kind of reference.

# %%
push = table.loc["push"]
assert (
    push.loc["computed_torque", "min_radial_mm"] < -10.0
    and abs(push.loc["computed_torque", "final_lag_s"]) < 0.1
)
assert push.loc["vfc_exact", "min_radial_mm"] > -2.0 and push.loc["vfc_exact", "final_lag_s"] > 3.0
assert push.loc["vfc_passive", "min_radial_mm"] > -2.0 and push.loc["vfc_passive", "lap_time_s"] < 10.0
assert (push.loc[["pid", "pid_retimed", "vfc_robust"], "max_radial_mm"] < 10.0).all()
ctr = push.loc["computed_torque_retimed"]
assert ctr["min_radial_mm"] > -10.0 and ctr["max_radial_mm"] > 50.0
print(push[["mean_radial_mm", "min_radial_mm", "max_radial_mm", "lap_time_s", "final_lag_s"]])

# %% [markdown]
# **Conclusion (all three).** Limit, payload and push together are too much for every controller, VFC
# included. The PID keeps its clock (its lap takes the nominal 12.57 s) by cutting across: more than 100 mm
# inside the circle. The robust VFC never comes inside, but it is knocked more than 100 mm outside and has not
# completed its lap in 14 s; the re-timed PID behaves the same way (stalled, knocked out, never more than 10
# mm inside). The exact-model controllers lose the circle altogether. Neither velocity fields nor a re-timed
# clock buy immunity.

# %%
every = table.loc["all"]
assert every.loc["pid", "min_radial_mm"] < -100.0 and abs(every.loc["pid", "lap_time_s"] - traj.period) < 0.1
v = every.loc["vfc_robust"]
assert v["min_radial_mm"] > -5.0 and v["max_radial_mm"] > 100.0 and math.isnan(v["lap_time_s"])
assert (every.loc[["computed_torque", "vfc_exact", "vfc_passive"], "max_radial_mm"] > 100.0).all()
pr = every.loc["pid_retimed"]
assert pr["min_radial_mm"] > -10.0 and pr["max_radial_mm"] > 100.0 and pr["laps"] < 0.5
print(every[["mean_radial_mm", "min_radial_mm", "max_radial_mm", "lap_time_s", "final_lag_s"]])

# %% [markdown]
# **Conclusion (what VFC buys over a re-timed tracker).** Against a *fixed-clock* tracker, VFC's radial
# argument holds where a limit binds but can be met (19 and 13 mm inside for computed torque and the PID,
# within 10 mm for the VFCs). Against a tracker whose clock waits for the arm, it does not: on this arm and
# these gains the re-timed trackers stay as close to the circle (2.7 and 7.2 mm against 5.0 and 9.2 mm), stall
# alike where the limit cannot be met, and behave like their VFC counterparts under a payload and a push (what
# matters there is the integral action). What VFC still buys is a design with no time in it: no trajectory to
# time, no clock law or e₀ to tune, and a speed set by the field on the contour, so it keeps closer to c0 than
# the re-timed PID, whose residual error slows its clock even on the nominal plant (1.05 against 0.90 laps in
# 14 s). What it does not buy: a smaller radial error than a well re-timed tracker, motion under an infeasible
# limit, or robustness that the inner loop's integral does not give.

# %%
for cond in ("torque_limit", "payload", "push"):
    t = table.loc[cond]
    assert t.loc["pid_retimed", "max_radial_mm"] < t.loc["vfc_robust", "max_radial_mm"] + 1.0, cond
assert (
    table.loc[("torque_limit", "computed_torque_retimed"), "max_radial_mm"]
    < lim.loc["vfc_exact", "max_radial_mm"]
)
assert nom.loc["vfc_robust", "laps"] > nom.loc["pid_retimed", "laps"] + 0.1
assert (inf.loc[stall, "laps"] < 0.2).all()
print(
    table.xs("pid_retimed", level="controller")[["max_radial_mm", "laps"]].join(
        table.xs("vfc_robust", level="controller")[["max_radial_mm", "laps"]], rsuffix="_vfc_robust"
    )
)

# %% [markdown]
# ## 3. The region of attraction against ξ
#
# Remark 10: the smaller ξ, the larger the set of initial conditions from which the arm is captured by a given
# residual set; Sec. V-C: under bounded torque that region tends to the exact controller's Ω as ξ → 0. The map
# runs the paper's plant from q(0) on a grid of cells, at rest, for 20 s, with ξ = 25, 80 and 200 ms and the
# exact controller (Ω), under the paper's limits and under tight ones (45, 4) N m; a cell is *captured* if the
# tip stays within B = 40 mm of the circle over the last 2 s (the same B for every ξ). The full map is
# `claims.roa_study()` (6 x 6 cells); here a 3 x 3 grid over the lower half of q2, in two processes.

# %%
roa = claims.roa_study(2, q1_range=(-180.0, -60.0), q2_range=(-180.0, -60.0), max_workers=2, progress=False)
counts = pd.DataFrame(roa.info["captured"])
display(counts)

fig, axes = plt.subplots(2, 4, figsize=(12, 5.6), sharex=True, sharey=True)
for i, lim_name in enumerate(("paper", "tight")):
    for j, xi in enumerate([*claims.ROA_XIS, None]):
        t = roa.table[roa.table["limits"] == lim_name]
        t = t[t["xi"].isna()] if xi is None else t[np.isclose(t["xi"], xi)]
        cap = t["captured"].to_numpy(bool)
        axes[i, j].plot(t["q1_deg"][cap], t["q2_deg"][cap], "s", color="C2", ms=9)
        axes[i, j].plot(t["q1_deg"][~cap], t["q2_deg"][~cap], "x", color="C3", ms=9, mew=2)
        name = "exact (Ω)" if xi is None else f"ξ = {1e3 * xi:g} ms"
        axes[i, j].set_title(f"{lim_name} limits, {name}: {cap.sum()}/{len(t)}", fontsize=9)
for a in axes[1]:
    a.set_xlabel("q1(0) [deg]")
for a in axes[:, 0]:
    a.set_ylabel("q2(0) [deg]")
fig.tight_layout()
show(fig)

# %% [markdown]
# **Conclusion.** On these cells the captured count does not shrink as ξ decreases, under either limit, and
# the smallest ξ is captured everywhere. Under the tight limits the robust VFC at 25 ms is captured from at
# least as many cells as the exact controller's Ω: the claim that the region *tends to* Ω holds here from
# above, not from below.

# %%
for lim_name, c in roa.info["captured"].items():
    assert c["0.2"] <= c["0.08"] <= c["0.025"], (lim_name, c)
    assert c["0.025"] == roa.info["cells"]
assert roa.info["captured"]["tight"]["0.025"] >= roa.info["captured"]["tight"]["exact"]
print(roa.info["captured"])

# %% [markdown]
# ## 4. e_η against the certified rate
#
# With φ̄ = 0 the true modelling error (7) is η = M̄⁻¹τ − q̈: the plant's acceleration under the torque that
# acts (friction and all) subtracted from the one the controller's model predicts (`claims.true_eta`). The
# observer's estimate η̄ is in the controller's internals. The boundary layer (22), e_η' = −M⁻¹M̄ e_η in the
# time t/ξ, decays in the norm |M̄^½ e_η| at no less than λ/ξ, λ = min_q λ_min(M̄^½M⁻¹M̄^½) = 1.035 on this
# arm, until the coupling Ψ of (20) holds it at a residual level. The plant here has the smooth friction model
# (`eta_study`'s default): a joint stuck by dry friction does not answer τ at all, which (22) does not cover.

# %%
eta = claims.eta_study(0.025, duration=0.5)
fig, ax = plt.subplots(figsize=(6.4, 4.0))
ax.semilogy(eta.result.t, eta.z, label=r"$|\bar M^{1/2} e_\eta(t)|$, simulated")
ax.semilogy(
    eta.result.t, eta.bound(), "--", label=f"certified: z(0) e^(−λt/ξ) + residual, λ/ξ = {eta.rate:.1f}/s"
)
ax.axvline(eta.decay_time, color="0.5", lw=0.8, ls=":")
ax.set(xlabel="t [s]", ylabel="M̄-weighted [rad/s²]", title="Observation error, ξ = 25 ms")
ax.legend(fontsize=8)
show(fig)
print(
    f"certified {eta.rate:.1f}/s, measured {eta.measured_rate:.1f}/s "
    f"over the first {1e3 * eta.decay_time:.0f} ms; "
    f"z(0) = {eta.z[0]:.2f}, residual {eta.residual:.2f}"
)

# %% [markdown]
# **Conclusion.** e_η decays faster than the certified rate (within 5 %, it is above it) until it meets a
# residual of a few per cent of its start, where the friction reversals and the encoder steps hold it; that
# residual does not shrink in proportion to ξ on this plant.

# %%
assert eta.measured_rate >= 0.95 * eta.rate
assert eta.residual < 0.05 * eta.z[0]
win = eta.result.t <= eta.decay_time
assert np.all(eta.z[win] <= 1.05 * eta.bound()[win])

# %% [markdown]
# ## 5. Actuator lag and the smallest ξ
#
# `vfc.simulate(..., actuator_lag=T_a)` puts a first-order lag between the (saturated) command and the torque
# that acts; the controller does not know it. For each lag the smallest stable ξ is found by bisection; a run
# is unstable when the fast loop oscillates (the command's sample-to-sample change stays above 0.1 N m; the
# plant reads exact positions here, because quantization alone makes the command jitter at small ξ). Beside
# it: the bound of the sampled fast loop (Euler observer, backward-difference velocity, the lag), linearised
# at the largest eigenvalue of M⁻¹M̄ along the circle (`claims.fast_mode_xi_min`).

# %%
lag = claims.lag_study((0.0, 0.01, 0.05), bisections=5, duration=3.0, max_workers=2, progress=False)
bounds = pd.DataFrame(lag.info["bounds"]).T.astype(float) * 1e3
bounds.index.name = "T_a [s]"
display(bounds.rename(columns=lambda c: c + " [ms]"))
fig, ax = plt.subplots(figsize=(6.4, 4.0))
x = 1e3 * bounds.index.astype(float)
ax.fill_between(
    x, bounds["largest_unstable"], bounds["smallest_stable"], alpha=0.3, label="simulated bracket"
)
ax.plot(x, bounds["smallest_stable"], "o-", label="smallest stable ξ (simulated)")
ax.plot(x, bounds["linear_prediction"], "s--", label="sampled fast loop (linear)")
ax.set(xlabel="actuator lag T_a [ms]", ylabel="ξ [ms]", title="How small ξ can be")
ax.legend(fontsize=8)
show(fig)

# %% [markdown]
# **Conclusion.** The lag raises the smallest usable ξ, as Sec. V-D says of unmodelled actuator dynamics, and
# the linear fast-loop bound predicts it within 25 %; the rise is slow, though: a first-order lag also filters
# the observer's fastest oscillation, so ξ_min roughly doubles from no lag to 10 ms of lag and grows
# sub-linearly after.

# %%
b = bounds.astype(float)
assert b["smallest_stable"].is_monotonic_increasing
assert b.loc["0.01", "smallest_stable"] > 1.5 * b.loc["0", "smallest_stable"]
assert ((b["smallest_stable"] / b["linear_prediction"] - 1).abs() < 0.25).all()
print(b.round(3))

# %% [markdown]
# ## 6. The paper's errata, in numbers
#
# Each item is computed here; the section "The paper's errata" of docs/paper.md quotes these numbers.

# %%
KP, KI = vfc.tuning.pi_gains(0.025, paper.KR, n=2)
units = {
    "K_P = 1/xi + K_r [1/s]": KP[0, 0],
    "K_I = K_r/xi [1/s^2]": KI[0, 0],
    "M̄ K_r [N m s/rad]": np.diag(paper.MBAR * paper.KR),
}
print(units)
# r0 is a radius: the zero set of f = |y − y_c|² − r0², and the traced paths' mean radius
circ = paper.circle()
ring = circ.center + paper.CIRCLE["radius"] * np.array([np.cos(0.7), np.sin(0.7)])
print(
    "f on the ring of radius r0:",
    circ.level(ring),
    "| nominal robust run's mean radius:",
    R0_MM + table.loc[("nominal", "vfc_robust"), "mean_radial_mm"],
    "mm",
)
# the centre's sign: y2 points up in the paper's kinematics
print("y(q = 0), the hanging arm:", arm.task_position([0.0, 0.0]))
centres = {}
for c in [(0.318, 0.318), (0.318, -0.318)]:
    jf_c = vfc.fields.task_to_joint(vfc.fields.PaperCircle(center=c), arm)
    r = paper.simulate_paper(arm, paper.robust_controller(arm, 0.025, field=jf_c))
    s = r.summary(10.0)
    centres[str(c)] = {
        "peak tau1 [N m]": s["peak_torque_1"],
        "peak tau2 [N m]": s["peak_torque_2"],
        "max distance [mm]": 1e3 * s["max_distance"],
    }
display(pd.DataFrame(centres))

# %%
# Lemma 1: the paper's M̄ fails it; the scalar M̄ that meets it tracks worse (20 s runs, after 10 s)
sugg = vfc.tuning.suggest_mbar(arm)
lemma = {}
for name, Mb in (("paper diag(3.0, 0.2)", paper.MBAR), (f"scalar {sugg.c:.4f} I", sugg.scalar)):
    s = paper.paper_run(0.025, Mbar=Mb).summary(10.0)
    lemma[name] = {
        "alpha": float(vfc.tuning.lemma1_alpha(arm, Mb)),
        "max distance [mm]": 1e3 * s["max_distance"],
        "rms e_r [rad/s]": s["rms_velocity_error"],
    }
display(pd.DataFrame(lemma))
# K_D of Remark 6, for K_theta = 1/s: the full derivative gain is M̄(K_P + K_theta), not M̄ K_theta
kd = vfc.tuning.pid_gains(0.025, paper.KR, paper.MBAR, 1.0).kd
print("K_D = M̄(K_P + K_theta):", np.diag(kd), " printed M̄ K_theta:", np.diag(paper.MBAR * 1.0))


# the integral of (13) starting at 0 instead of −K_r⁻¹ e_r(0): an initial kick M̄ e_r(0)/ξ
class ZeroStartVFC(vfc.control.RobustVFC):
    """(11)–(12) with w(0) = 0, i.e. the PI form (13) with its integral starting at 0."""

    def reset(self, q, v):
        """As RobustVFC, then w(0) = 0 (η̄(0) = e_r(0)/ξ)."""
        super().reset(q, v)
        self.w = np.zeros(self.nv)


start = {}
for name, cls in (("∫e_r(0) = −K_r⁻¹e_r(0)", vfc.control.RobustVFC), ("∫e_r(0) = 0", ZeroStartVFC)):
    c = cls(
        paper.joint_field(arm),
        paper.MBAR,
        paper.KR,
        0.025,
        paper.SAMPLE_TIME,
        torque_limits=arm.torque_limits,
    )
    r = paper.simulate_paper(arm, c)
    s = r.summary(10.0)
    start[name] = {
        "tau_c(0) elbow [N m]": r.tau_command[0, 1],
        "peak elbow command, first 0.1 s [N m]": np.abs(r.tau_command[:40, 1]).max(),
        "max distance [mm]": 1e3 * s["max_distance"],
    }
display(pd.DataFrame(start))

# %% [markdown]
# **Conclusion (errata).** ξ is a time (K_P = 46.6 s⁻¹ needs ξ⁻¹ in s⁻¹) and K_r a rate (s⁻¹; N m s/rad is the
# unit of M̄K_r); r0 is the radius (f vanishes on the ring of radius r0, and the paths' mean radius is 200
# mm); with y2 up, the printed centre puts the circle above the shoulder, and the mirrored centre needs a
# third less shoulder torque; Lemma 1 fails for the paper's M̄ (α = 2.84) while the M̄ that meets it (α =
# 0.93) ends more than five times farther from the circle; K_D is M̄(K_P + K_ϑ), 48 times the printed M̄K_ϑ
# here; and an integral of (13) started at 0 kicks the elbow at t = 0 (its early peak doubles) without
# changing the residual.

# %%
assert math.isclose(KP[0, 0], 1 / 0.025 + 6.6) and math.isclose(KI[0, 0], 6.6 / 0.025)
assert abs(circ.level(ring)) < 1e-15 and abs(table.loc[("nominal", "vfc_robust"), "mean_radial_mm"]) < 2.0
assert arm.task_position([0.0, 0.0])[1] == -0.9
up, down = centres["(0.318, 0.318)"], centres["(0.318, -0.318)"]
assert down["peak tau1 [N m]"] < 0.8 * up["peak tau1 [N m]"]
lp, ls = lemma["paper diag(3.0, 0.2)"], lemma[f"scalar {sugg.c:.4f} I"]
assert lp["alpha"] > 1 > ls["alpha"] and ls["max distance [mm]"] > 5 * lp["max distance [mm]"]
assert np.allclose(np.diag(kd), np.diag(paper.MBAR) * (1 / 0.025 + 6.6 + 1.0))
a, z = start["∫e_r(0) = −K_r⁻¹e_r(0)"], start["∫e_r(0) = 0"]
assert z["peak elbow command, first 0.1 s [N m]"] > 1.8 * a["peak elbow command, first 0.1 s [N m]"]
assert abs(z["max distance [mm]"] - a["max distance [mm]"]) < 0.1
