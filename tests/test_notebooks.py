"""The notebooks: every jupytext source ``notebooks/NN_*.py`` runs top to bottom in a fresh kernel.

The sources (jupytext percent format) are the only committed form of the notebooks
(``notebooks/.gitignore`` keeps converted ``.ipynb`` files out). Each is
converted to a notebook (jupytext -> nbformat) and executed with nbclient; executing fails on
any error, so a conclusion whose ``assert`` no longer holds on the computed numbers fails the suite.
"""

import time
from pathlib import Path

import jupytext
import nbclient
import pytest

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
SOURCES = sorted(p.name for p in NOTEBOOKS.glob("[0-9][0-9]_*.py"))
CELL_TIMEOUT = 300  # [s]


def _read(name):
    return jupytext.read(NOTEBOOKS / name)


def test_the_notebooks_are_there():
    assert SOURCES == [
        "01_paper_reproduction.py",
        "02_any_urdf_arm.py",
        "03_tuning_and_robustness.py",
        "04_contours_from_data.py",
        "05_why_velocity_fields.py",
        "06_obstacles.py",
    ]


@pytest.mark.parametrize("name", SOURCES)
def test_notebook_runs_in_a_fresh_kernel(name, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.delenv("VFC_NOTEBOOK_REPLAY", raising=False)  # a reader's default: the replay is embedded
    nb = _read(name)
    assert nb.metadata["jupytext"]["text_representation"]["format_name"] == "percent"
    client = nbclient.NotebookClient(
        nb,
        timeout=CELL_TIMEOUT,
        kernel_name="python3",
        resources={"metadata": {"path": str(NOTEBOOKS)}},
    )
    t0 = time.perf_counter()
    client.execute()  # raises CellExecutionError on the first failing cell (a failed assert included)
    wall = time.perf_counter() - t0
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert all(c.execution_count for c in nb.cells if c.cell_type == "code"), "a code cell did not run"
    assert sum("image/png" in o.get("data", {}) for o in outputs) >= 3, "fewer than three figures shown"
    print(f"{name}: executed in {wall:.1f} s")


@pytest.mark.parametrize("name", SOURCES)
def test_every_conclusion_is_asserted(name):
    cells = _read(name).cells
    conclusions = [i for i, c in enumerate(cells) if c.cell_type == "markdown" and "**Conclusion" in c.source]
    claims = [i for i, c in enumerate(cells) if c.cell_type == "markdown" and "claims, checked" in c.source]
    assert conclusions, name
    for i in conclusions + claims:
        assert i + 1 < len(cells) and cells[i + 1].cell_type == "code" and "assert " in cells[i + 1].source, (
            f"{name}: the statement in cell {i} is not followed by a cell that asserts it"
        )
