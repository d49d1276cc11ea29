"""The docs pages' Python examples run, page by page, and print what the pages say they print.

Each page's ``python`` blocks run in order in one namespace (a page reads top to bottom, a block may
use the names of the blocks above it), in a temporary folder: the examples write files.
"""

import re
import tempfile
from pathlib import Path

import numpy as np
import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"


def _run(page, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    ns: dict = {"__name__": "__main__"}  # the `if __name__ == "__main__":` blocks run too
    text = (DOCS / page).read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, page
    for code in blocks:
        exec(compile(code, page, "exec"), ns)
    return ns, capsys.readouterr().out


def test_getting_started(capsys, tmp_path, monkeypatch):
    ns, out = _run("getting-started.md", capsys, tmp_path, monkeypatch)
    assert "reached the circle at t =" in out and ns["s"]["max_distance"] < 0.02
    assert ns["panda"].nv == 7
    assert np.all(ns["plant"].coulomb_friction > 0)
    # "Your own arm": the suggested gains alone keep the UR5 on its circle, and the replay was written
    assert "Why:" in out and "Lemma 1" in out and "lost: False" in out
    assert ns["ur5_summary"]["lost"] is False and ns["ur5_summary"]["max_distance"] < 0.01
    assert (Path(tempfile.gettempdir()) / "ur5.html").is_file()
    assert "of the normal; tip within" in out and ns["ts"]["max_orientation_error"] < np.deg2rad(1.0)
    assert "within" in out and ns["page"].is_file()
    assert ns["ur5_by_path"].visual_model.ngeoms == 7  # the UR5 URDF by its path: its meshes found ("Meshes")


def test_simulation(capsys, tmp_path, monkeypatch):
    pytest.importorskip("mujoco")
    ns, out = _run("simulation.md", capsys, tmp_path, monkeypatch)
    # the extension-point example: the user's subclass ran the reference loop, with its own law
    assert ns["own"].info["engine"] == "reference" and "engine 'reference'" in out
    assert not ns["own"].diverged
    assert ns["swing"].info["engine"] == "mujoco"


def test_paper(capsys, tmp_path, monkeypatch):
    ns, out = _run("paper.md", capsys, tmp_path, monkeypatch)
    assert "with the payload" in out and ns["heavy"].robot_name != ns["r"].robot_name


def test_sweeps(capsys, tmp_path, monkeypatch):
    ns, _ = _run("sweeps.md", capsys, tmp_path, monkeypatch)
    assert len(ns["table"]) == 6 and ns["table"]["ok"].all()
    assert (tmp_path / "sweep_out" / "table.csv").is_file()
