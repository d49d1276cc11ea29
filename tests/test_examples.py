"""The scripts in examples/: each runs as a user would run it (a fresh interpreter), on a short duration.

Every script takes ``--duration`` [s of simulated time]; the test passes a short one so the suite stays
fast, and checks what the script prints: the numbers are finite, the runs are not reported as failed.
A new example needs an entry in ``CHECKS`` and a section in ``docs/examples.md`` (the first test fails
until it has both).
"""

import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
NUMBER = r"[-+]?(?:\d+\.?\d*(?:[eE][-+]?\d+)?|nan|inf)"


def _numbers(line):
    return [float(x) for x in re.findall(NUMBER, line)]


def _check_paper_arm(out, tmp_path):
    robust = next(line for line in out if line.startswith("robust, ξ = 0.025 s"))
    exact = next(line for line in out if line.startswith("exact (4)"))
    # reach time (nan before the circle is reached), rms e1, rms e2 [rad/s], max distance [mm]
    r, e = _numbers(robust[len("robust, ξ = 0.025 s") :]), _numbers(exact[len("exact (4)") :])
    assert len(r) == len(e) == 4, (robust, exact)
    assert all(math.isfinite(x) for x in r[1:] + e[1:]), (r, e)
    assert e[1] < r[1] and e[2] < r[2], (r, e)  # the exact controller (4) follows the field more closely
    page = tmp_path / "replay.html"
    assert page.stat().st_size > 100_000 and b"<html" in page.read_bytes()[:2000].lower()


def _check_panda(out, tmp_path):
    dist = next(line for line in out if line.startswith("reached the circle"))
    rms = float(re.search(r"= (" + NUMBER + r") rad/s", dist).group(1))
    assert math.isfinite(rms) and rms < 0.1, dist
    posture = next(line for line in out if line.startswith("posture"))
    before, after, peak = _numbers(posture.split(":", 1)[1])
    assert after < before and 0 < peak <= 1.0, (
        posture
    )  # the posture field pulls towards q_rest; torques in limits


def _check_custom_urdf(out, tmp_path):
    assert any(line.startswith("Robot('my_arm', nq=2, nv=2") for line in out), out
    assert any("viscous [0.1  0.05]" in line and "Coulomb [0.2 0.1]" in line for line in out), out
    final = next(line for line in out if line.startswith("with a 0.5 kg payload"))
    rms = float(re.search(r"= (" + NUMBER + r") rad/s", final).group(1))
    assert math.isfinite(rms) and rms < 0.2, final


def _check_dask_sweep(out, tmp_path):
    rows = [line.split() for line in out if re.match(r"^\s*0\.\d+\s+\d", line)]
    assert len(rows) == 6, out  # 3 values of ξ x 2 payloads
    assert all(r[-1] == "True" for r in rows), rows  # no run failed or diverged
    assert all(math.isfinite(float(x)) for r in rows for x in r[2:5]), rows
    assert any(line.startswith("ran on dask(tcp://127.0.0.1:") for line in out), out


def _check_contour_star(out, tmp_path):
    line = next(line for line in out if line.startswith("reached at t ="))
    reach, max_mm, rms_mm = _numbers(line.split("=", 1)[1])[:3]
    assert math.isfinite(reach) and max_mm < 15.0 and rms_mm < max_mm, line  # on the star after reaching it
    per_tenth = next(line for line in out if line.startswith("max error [mm] per tenth"))
    assert any(math.isfinite(x) for x in _numbers(per_tenth.split(":", 1)[1])), per_tenth


def _check_tool_axis(out, tmp_path):
    free = next(line for line in out if line.startswith("position only"))
    held = next(line for line in out if line.startswith("tool axis held"))
    (_, free_deg, _), (_, held_deg, _) = _numbers(free.split(":", 1)[1]), _numbers(held.split(":", 1)[1])
    assert held_deg < 1.0 < free_deg, (free, held)  # the pose field holds the axis; position alone drifts


def _check_compiled_field(out, tmp_path):
    err = next(line for line in out if line.startswith("Dν against central differences"))
    assert _numbers(err.split("error", 1)[1])[0] < 1e-6, err  # the analytic Jacobian of the user's body
    assert any(line.startswith("body compiled:") for line in out) and any("as Python" in line for line in out)
    run = next(line for line in out if line.startswith("engine"))
    assert "'fastn'" in run, run  # the user's field runs on the compiled loop, with its own body
    lo, hi, r = _numbers(run.split(":", 1)[1])
    assert abs(lo - r) < 15.0 and abs(hi - r) < 15.0, run  # on the cycle, within 15 mm


def _check_hardware_franka_adapter(out, tmp_path):
    assert "FrankaArm has open, read, write, close: True" in out, out
    run = next(line for line in out if line.startswith("virtual Panda:"))
    m = re.search(
        rf"({NUMBER}) samples at 1000 Hz, deadline misses ({NUMBER}), step p50 ({NUMBER}) ms, "
        rf"p99 ({NUMBER}) ms, period p99 ({NUMBER}) ms",
        run,
    )
    samples, misses, p50, p99, period = (float(x) for x in m.groups())
    assert samples == 2000, run  # 2 s at 1 kHz over UDP to the virtual arm
    assert misses < samples and 0 < p50 <= p99 and period > 0, run
    dist = next(line for line in out if line.startswith("distance to the circle"))
    assert math.isfinite(_numbers(dist.split(":", 1)[1])[0]), dist


def _check_obstacles(out, tmp_path):
    for name in ("paper arm, disc", "paper arm, moving disc", "Panda, ball and box"):
        line = next(line for line in out if line.startswith(name))
        clear, margin, bare = _numbers(line.split(":", 1)[1])[:3]
        assert clear >= margin / 2 and math.isfinite(bare), line  # clearance >= margin/2 with avoidance
    assert "joints inside their limits: True" in out, out
    line = next(line for line in out if line.startswith("Panda, attractor round a cube"))
    clear, margin, held, _, went, stayed = _numbers(line.split(":", 1)[1])[:6]
    assert clear >= margin / 2 and held >= margin / 2, line
    assert went < stayed - 50.0, line  # in 2 s it is well past where the law without them stops


# script -> (extra arguments, check of its output lines)
CHECKS = {
    "paper_arm.py": (["--html", "replay.html"], _check_paper_arm),
    "panda_circle_3d.py": ([], _check_panda),
    "custom_urdf.py": ([], _check_custom_urdf),
    "dask_sweep.py": ([], _check_dask_sweep),
    "contour_star.py": (["--duration", "10"], _check_contour_star),  # the approach alone takes about 4 s
    "tool_axis.py": ([], _check_tool_axis),
    "compiled_field.py": (["--duration", "6"], _check_compiled_field),
    "hardware_franka_adapter.py": ([], _check_hardware_franka_adapter),  # the virtual arm: no SDK needed
    "obstacles.py": ([], _check_obstacles),
}
DURATION = "2"  # [s] simulated time per run


def test_every_example_is_checked_and_in_the_docs():
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted(CHECKS)
    page = (ROOT / "docs" / "examples.md").read_text(encoding="utf-8")
    assert all(f"literalinclude}} ../examples/{name}" in page for name in CHECKS), "docs/examples.md"


@pytest.mark.parametrize("name", sorted(CHECKS))
def test_example_runs(name, tmp_path):
    if name == "dask_sweep.py":
        pytest.importorskip("distributed")
    args, check = CHECKS[name]
    head = (EXAMPLES / name).read_text(encoding="utf-8").split('"""')[1]
    assert "Shows:" in head and "Dependencies:" in head, (
        f"{name}: the docstring must say what it shows and needs"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / name), "--duration", DURATION, *args],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
    check(proc.stdout.splitlines(), tmp_path)
