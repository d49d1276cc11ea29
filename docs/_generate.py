"""Write the numbers, tables and figures of README.md and docs/*.md from what the code prints.

Each generated block sits between ``<!-- generated: NAME -->`` and ``<!-- end -->`` in a markdown file; this
script runs the code behind every block and rewrites what is between the markers (the prose around them is
left alone). ``tests/test_generated.py`` runs the cheap blocks and fails when a committed number differs.

    python docs/_generate.py                  # every block and figure (about two minutes on 2 cores)
    python docs/_generate.py --only compare   # blocks whose name contains "compare"
    python docs/_generate.py --check          # write nothing; exit 1 if a block is out of date

Blocks (name: what it runs, where it goes):

- ``readme-paper-table``, ``paper-table``: the four 20 s runs of ``vfc-pin paper`` (README.md,
  docs/paper.md);
- ``errata``: the paper's errata in numbers, three more 20 s runs (docs/paper.md);
- ``compare-table``: the 30 s runs of ``vfc-pin compare`` (every controller in every case), every column
  the study returns (docs/paper.md).

Figures (docs/images/): ``fig2_contour.png`` and ``fig4_velocity_error_link2.png`` from the paper runs,
``compare_paths.png`` from the compare study.
"""

from __future__ import annotations

import argparse
import math
import re
import shutil
import sys
import tempfile
import textwrap
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
IMAGES = ROOT / "docs" / "images"
#: where each block goes
FILES = {
    "readme-paper-table": ROOT / "README.md",
    "paper-table": ROOT / "docs" / "paper.md",
    "errata": ROOT / "docs" / "paper.md",
    "compare-table": ROOT / "docs" / "paper.md",
}
#: the blocks that tests/test_generated.py recomputes (seconds each); compare-table takes about a minute
CHEAP = ("readme-paper-table", "paper-table", "errata")
_BLOCK = re.compile(r"(<!-- generated: (?P<name>[\w-]+) -->\n)(?P<body>.*?)(<!-- end -->)", re.S)
#: the README's short table: these columns of the paper's
README_COLUMNS = ("run", "rms_e1_rad_s", "rms_e2_rad_s", "max_dist_mm", "reach_time_s")
#: headers of the compare table's known columns; any other column the study returns keeps its name
COMPARE_HEADERS = {
    "max_radial_mm": "max \\|ρ−r0\\| mm",
    "rms_radial_mm": "RMS mm",
    "mean_radial_mm": "mean mm",
    "min_radial_mm": "min mm",
    "path_length_error_mm": "path-length error mm",
    "lap_time_s": "lap s",
    "final_lag_s": "lag at the end [s]",
    "max_lag_s": "max lag [s]",
    "saturation_fraction": "saturated",
}


class _Cache:
    """The expensive results, computed once per process and shared by the blocks that need them."""

    def __init__(self) -> None:
        self._values: dict[str, Any] = {}

    def get(self, key: str, make: Callable[[], Any]) -> Any:
        if key not in self._values:
            self._values[key] = make()
        return self._values[key]


CACHE = _Cache()


def paper_experiment() -> Any:
    """``vfc-pin paper`` at its defaults, without files."""
    from vfc_pin.paper import run_paper

    return CACHE.get("paper", lambda: run_paper(None, progress=False, figures=False, replay=False))


def compare() -> Any:
    """``vfc-pin compare`` at its defaults, without files."""
    from vfc_pin.paper.compare import compare_study

    return CACHE.get("compare", lambda: compare_study(None, figure=False, progress=False))


def _number(v: Any) -> str:
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (float, np.floating)):
        v = float(v)
        return "—" if math.isnan(v) else f"{v:.4g}"
    return str(v)


def _table(columns: list[str], headers: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def block_paper_table() -> str:
    """The table that ``vfc-pin paper`` prints, with its Lemma 1 note."""
    from vfc_pin.paper import markdown_table

    exp = paper_experiment()
    return markdown_table(exp.rows, exp.lemma1)


def block_readme_paper_table() -> str:
    """A few columns of the paper's table, for the README."""
    exp = paper_experiment()
    cols = list(README_COLUMNS)
    return _table(cols, cols, [[_number(r[c]) for c in cols] for r in exp.rows])


def compare_markdown(comp: Any) -> str:
    """The compare study's table (whatever columns it has) and its findings, as markdown."""
    table = comp.table
    cols = [c for c in table.columns if c != "diverged" or table[c].any()]  # all False: said in words
    headers = [COMPARE_HEADERS.get(c, c.replace("_", " ")) for c in cols]
    rows = []
    for _, r in table.iterrows():
        cells = []
        for c in cols:
            v = r[c]
            if c == "saturation_fraction" and isinstance(v, float) and math.isfinite(v):
                cells.append(f"{100 * v:.0f} %")
            elif isinstance(v, float) and math.isfinite(v) and abs(v) < 5e-11:
                cells.append("0")  # on the circle to rounding: 2.8e-14 mm says nothing more
            else:
                cells.append(_number(v))
        rows.append(cells)
    note = "" if "diverged" in cols else "\nNo run diverged.\n"
    findings = "\n".join(_wrap(f"- {f}") for f in comp.findings)
    return _table(cols, headers, rows) + note + "\n" + findings + "\n"


def block_compare_table() -> str:
    """``vfc-pin compare``'s table and findings."""
    return compare_markdown(compare())


def block_errata() -> str:
    """The paper's errata, each with the number computed here."""
    import vfc_pin as vfc
    from vfc_pin import paper, tuning
    from vfc_pin.control import RobustVFC

    class ZeroStartVFC(RobustVFC):
        """(11)–(12) with w(0) = 0, i.e. the PI form (13) with its integral starting at 0."""

        def reset(self, q: Any, v: Any) -> None:
            super().reset(q, v)
            self.w = np.zeros(self.nv)

    arm = vfc.paper_arm()
    exp = paper_experiment()
    kp, ki = tuning.pi_gains(0.025, paper.KR, n=2)
    mkr = np.diag(paper.MBAR * paper.KR)
    radii = []
    for run in exp.runs:
        res = run.result
        keep = res.t >= paper.TRANSIENT
        radii.append(
            1e3 * np.linalg.norm(res.task_position[keep] - np.asarray(paper.CIRCLE["center"]), axis=1).mean()
        )
    paper_run = exp.run("xi=0.025").result  # the printed centre, the paper's start of the integral
    mirror = vfc.fields.task_to_joint(
        vfc.fields.PaperCircle(**{**paper.CIRCLE, "center": (0.318, -0.318)}), arm
    )
    up = paper_run.summary(10.0)
    down = paper.simulate_paper(arm, paper.robust_controller(arm, 0.025, field=mirror)).summary(10.0)
    sugg = tuning.suggest_mbar(arm)
    paper_s = up
    scalar_s = paper.paper_run(0.025, Mbar=sugg.scalar).summary(10.0)
    alpha = float(tuning.lemma1_alpha(arm, paper.MBAR))
    kd = np.diag(tuning.pid_gains(0.025, paper.KR, paper.MBAR, 1.0).kd)
    proper = paper.robust_controller(arm, 0.025)  # the paper's: ∫e_r(0) = −K_r⁻¹e_r(0), the run above
    zero = ZeroStartVFC(
        proper.field, proper.Mbar, paper.KR, proper.xi, proper.sample_time, torque_limits=arm.torque_limits
    )
    early = int(round(0.1 / paper.SAMPLE_TIME))  # the first 0.1 s
    kick = {}
    for name, r in (("proper", paper_run), ("zero", paper.simulate_paper(arm, zero))):
        kick[name] = (float(np.abs(r.tau_command[:early, 1]).max()), 1e3 * r.summary(10.0)["max_distance"])
    e0 = paper_run.velocity_error[0]
    jump = np.diag(paper.MBAR) * np.abs(e0) / 0.025
    f = _number
    items = [
        f'- **ξ is a time, in s** (printed "s⁻¹"). In η̄ = (w + e_r)/ξ and K_P = ξ⁻¹I + K_r, ξ⁻¹ adds to a '
        f"rate. For ξ = 0.025 s, K_P = {kp[0, 0]:.1f} s⁻¹ and K_I = {ki[0, 0]:.0f} s⁻².",
        '- **K_r is a rate, in s⁻¹** (printed "N m s rad⁻¹"). It multiplies e_r inside M̄(·), whose argument '
        f"is an acceleration. N m s/rad is the unit of M̄K_r = diag({f(mkr[0])}, {f(mkr[1])}).",
        "- **r0 = 0.2 m is the radius**, not the diameter: f = |y − y_c|² − r0² vanishes at distance r0. The "
        f"paths of `vfc-pin paper` have mean radii of {min(radii):.1f}–{max(radii):.1f} mm after the "
        "transient.",
        "- **The centre's sign.** In the paper's kinematics y2 points up (the hanging arm is at "
        f"y = ({f(arm.task_position([0.0, 0.0])[0] + 0.0)}, {f(arm.task_position([0.0, 0.0])[1])}) m). The "
        "printed y_c = (0.318, 0.318) m therefore puts the whole circle above the shoulder; the start "
        "y(0) = (0.636, 0) is as far from (0.318, ±0.318), so the text does not settle the sign. The toolkit "
        "keeps the printed value; `PaperCircle(center=(0.318, -0.318))` is the mirror. Above, the shoulder "
        f"peaks at {up['peak_torque_1']:.1f} N m; below, at {down['peak_torque_1']:.1f} N m. The residual "
        f"distance is {1e3 * up['max_distance']:.1f} mm above and {1e3 * down['max_distance']:.1f} mm below.",
        f"- **Lemma 1 fails for the paper's own M̄**: α = max_q ‖M⁻¹M̄ − I‖₂ = {alpha:.2f} > 1. The M̄ that "
        f"meets it (the best scalar, {sugg.c:.4f}·I, α = {float(sugg.alpha_scalar):.2f}) tracks worse: "
        f"{1e3 * scalar_s['max_distance']:.1f} mm against {1e3 * paper_s['max_distance']:.1f} mm from the "
        f"circle, and an RMS ‖e_r‖ of {scalar_s['rms_velocity_error']:.3f} against "
        f"{paper_s['rms_velocity_error']:.3f} rad/s (20 s runs, after 10 s). The boundary layer (22) is "
        "stable for every SPD M̄ anyway.",
        "- **K_D of Remark 6.** For ϑ = K_ϑ(q_d − q) the robust VFC is a PID whose derivative gain is "
        "M̄(ξ⁻¹I + K_r + K_ϑ), not M̄K_ϑ (`tuning.pid_gains`). For K_ϑ = 1 s⁻¹ that is "
        f"diag({f(kd[0])}, {f(kd[1])}) N m s/rad, {kd[0] / paper.MBAR[0, 0]:.0f} times the printed "
        "diag(3, 0.2).",
        "- **The integral in (13) starts at −K_r⁻¹e_r(0), not 0.** Only that start makes (13) equal to "
        "(11)–(12) with η̄(0) = 0 (`PIVFC`). An integral started at 0 adds M̄e_r(0)/ξ = "
        f"({f(jump[0])}, {f(jump[1])}) N m at t = 0. The elbow's command in the first 0.1 s then peaks at "
        f"{kick['zero'][0]:.2f} N m instead of {kick['proper'][0]:.2f} N m; the residual distance is "
        + (
            f"unchanged, {kick['zero'][1]:.2f} mm."
            if f"{kick['zero'][1]:.2f}" == f"{kick['proper'][1]:.2f}"
            else f"{kick['zero'][1]:.2f} mm against {kick['proper'][1]:.2f} mm."
        ),
    ]
    return "\n".join(_wrap(item) for item in items) + "\n"


def _wrap(item: str) -> str:
    """One list item of prose, wrapped at 110 characters (the repository's line length)."""
    return textwrap.fill(item, 110, subsequent_indent="  ", break_long_words=False, break_on_hyphens=False)


BLOCKS: dict[str, Callable[[], str]] = {
    "readme-paper-table": block_readme_paper_table,
    "paper-table": block_paper_table,
    "errata": block_errata,
    "compare-table": block_compare_table,
}


def committed(name: str) -> str:
    """The text between the markers of block ``name`` in its file, as committed."""
    m = {b["name"]: b for b in _BLOCK.finditer(FILES[name].read_text(encoding="utf-8"))}.get(name)
    if m is None:
        raise KeyError(f"{FILES[name].relative_to(ROOT)} has no <!-- generated: {name} --> block")
    return m["body"]


def write_block(name: str, body: str) -> bool:
    """Put ``body`` between the markers of block ``name``; True if the file changed."""
    path = FILES[name]
    text = path.read_text(encoding="utf-8")
    committed(name)  # the markers are there
    new = _BLOCK.sub(lambda m: m.group(1) + body + m.group(4) if m["name"] == name else m.group(0), text)
    if new != text:
        path.write_text(new, encoding="utf-8")
    return new != text


def figures() -> list[Path]:
    """docs/images/: Figs. 2 and 4 of the paper's runs, and the compare study's paths."""
    import matplotlib

    from vfc_pin import paper
    from vfc_pin.paper import figures as paper_figures
    from vfc_pin.paper.compare.figures import paths_figure
    from vfc_pin.paper.setup import circle

    matplotlib.use("Agg")
    IMAGES.mkdir(parents=True, exist_ok=True)
    exp = paper_experiment()
    robust = [r for r in exp.runs if r.xi is not None]
    with tempfile.TemporaryDirectory() as tmp:
        files = paper_figures.paper_figures(
            robust, circle(), Path(tmp), transient=paper.TRANSIENT, reference=exp.run("exact")
        )
        out = []
        for name in ("fig2_contour.png", "fig4_velocity_error_link2.png"):
            shutil.copyfile(files[name], IMAGES / name)
            out.append(IMAGES / name)
    fig = paths_figure(compare())
    fig.savefig(IMAGES / "compare_paths.png", dpi=110)
    out.append(IMAGES / "compare_paths.png")
    return out


def main(argv: list[str] | None = None) -> int:
    """Regenerate the blocks (and figures) asked for; with --check, only say which differ."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", default="", help="blocks whose name contains this text")
    p.add_argument("--check", action="store_true", help="write nothing; exit 1 if a block is out of date")
    p.add_argument("--no-figures", action="store_true", help="leave docs/images/ alone")
    args = p.parse_args(argv)
    warnings.simplefilter("ignore")  # the studies' warnings are theirs to print, not the docs'
    stale = []
    for name, make in BLOCKS.items():
        if args.only not in name:
            continue
        body = make()
        if args.check:
            if body != committed(name):
                stale.append(name)
        elif write_block(name, body):
            print(f"updated {name} in {FILES[name].relative_to(ROOT)}")
    if not args.check and not args.no_figures and not args.only:
        for path in figures():
            print(f"wrote {path.relative_to(ROOT)}")
    if stale:
        print("out of date: " + ", ".join(stale), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    sys.exit(main())
