"""Packaging: the core imports without the heavy optional pieces; the wheel ships the URDF."""

import os
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_core_import_is_light():
    # (numba, which compiles the laws, imports scipy itself when it is installed: not checked here)
    code = (
        "import sys, vfc_pin\n"
        "heavy = [m for m in ('matplotlib', 'meshcat', 'dask', 'distributed') if m in sys.modules]\n"
        "print(','.join(heavy))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd="/")
    assert out.stdout.strip() == "", f"core import pulled in: {out.stdout.strip()}"


def test_the_core_runs_without_scipy():
    """scipy is an optional extra (contours): the core imports and simulates without it."""
    code = (
        "import sys\n"
        "sys.modules['scipy'] = None\n"
        "import vfc_pin\n"
        "from vfc_pin.paper.setup import paper_run\n"
        "print(paper_run(duration=0.05).info['engine'])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd="/", timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split()[-1] == "fastn"


def test_the_paper_application_is_apart_from_the_library():
    code = (
        "import sys, vfc_pin\n"
        "print(sorted(m for m in sys.modules if m.startswith('vfc_pin.paper')))\n"
        "import vfc_pin.paper, vfc_pin.paper.studies\n"
        "print(vfc_pin.paper.run_paper.__module__, vfc_pin.paper.studies.paper_run.__module__)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd="/")
    assert out.stdout.split("\n")[:2] == ["[]", "vfc_pin.paper.experiment vfc_pin.paper.setup"]


def test_wheel_contains_bundled_urdf(tmp_path):
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(ROOT)],
        check=True,
        capture_output=True,
    )
    (wheel,) = tmp_path.glob("vfc_pin-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert "vfc_pin/urdf/cicese_2dof.urdf" in names
    assert "vfc_pin/py.typed" in names
    assert any(n.endswith("entry_points.txt") for n in names)
    # installed (the wheel unpacked on the path), bundled_urdf_path finds the URDF inside the package
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    code = "import vfc_pin; print(vfc_pin.__file__); print(vfc_pin.bundled_urdf_path())"
    env = {**os.environ, "PYTHONPATH": str(site)}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd="/", env=env
    ).stdout.split("\n")
    assert out[:2] == [
        str(site / "vfc_pin" / "__init__.py"),
        str(site / "vfc_pin" / "urdf" / "cicese_2dof.urdf"),
    ]


def test_console_script_runs():
    out = subprocess.run(["vfc-pin", "demo"], capture_output=True, text=True, check=True)
    assert "g(q) = [28.49" in out.stdout
