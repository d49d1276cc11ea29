"""The notebooks: each runs top to bottom in a fresh kernel; the committed copies are notebooks/_build.py's.

Executing a notebook fails on any error, so a conclusion whose ``assert`` no longer
holds on the computed numbers fails the suite. The committed copies carry their
outputs (figures) for readers, and must stay small.
"""

import importlib.util
import time
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
NAMES = ["01_paper_reproduction.ipynb", "02_any_urdf_arm.ipynb", "03_tuning_and_robustness.ipynb"]
#: all committed notebooks together, outputs included [bytes]
MAX_TOTAL_SIZE = 1_500_000
CELL_TIMEOUT = 300  # [s]


def _read(name):
    return nbformat.read(NOTEBOOKS / name, as_version=4)


def _build_module():
    spec = importlib.util.spec_from_file_location("notebooks_build", NOTEBOOKS / "_build.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("name", NAMES)
def test_notebook_runs_in_a_fresh_kernel(name, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.delenv("VFC_NOTEBOOK_REPLAY", raising=False)  # a reader's default: the replay is embedded
    nb = _read(name)
    client = nbclient.NotebookClient(
        nb,
        timeout=CELL_TIMEOUT,
        kernel_name="python3",
        resources={"metadata": {"path": str(NOTEBOOKS)}},
    )
    t0 = time.perf_counter()
    client.execute()  # raises CellExecutionError on the first failing cell (a failed assert included)
    wall = time.perf_counter() - t0
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
    assert not errors
    print(f"{name}: executed in {wall:.1f} s")


def test_committed_notebooks_are_the_generated_ones():
    build = _build_module()
    assert sorted(build.NOTEBOOKS) == NAMES
    for name in NAMES:
        expected = [(c.cell_type, c.source) for c in build.build(name).cells]
        committed = [(c.cell_type, c.source) for c in _read(name).cells]
        assert committed == expected, f"{name} differs from notebooks/_build.py: rerun that script"


def test_committed_notebooks_show_figures_and_stay_small():
    total = 0
    for name in NAMES:
        nb = _read(name)
        outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
        assert not [o for o in outputs if o.output_type == "error"], name
        assert all(c.execution_count for c in nb.cells if c.cell_type == "code"), f"{name} was not executed"
        assert sum("image/png" in o.get("data", {}) for o in outputs) >= 3, name
        total += (NOTEBOOKS / name).stat().st_size
    assert total < MAX_TOTAL_SIZE, f"the notebooks weigh {total / 1e6:.2f} MB together"


@pytest.mark.parametrize("name", NAMES)
def test_every_conclusion_is_asserted(name):
    cells = _read(name).cells
    conclusions = [i for i, c in enumerate(cells) if c.cell_type == "markdown" and "**Conclusion" in c.source]
    claims = [i for i, c in enumerate(cells) if c.cell_type == "markdown" and "claims, checked" in c.source]
    assert conclusions, name
    for i in conclusions + claims:
        assert i + 1 < len(cells) and cells[i + 1].cell_type == "code" and "assert " in cells[i + 1].source, (
            f"{name}: the statement in cell {i} is not followed by a cell that asserts it"
        )
