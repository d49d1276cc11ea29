"""The README stays a front page that is true: short, its example runs, CI runs its test command."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
#: the front page's budget: what it is, a figure, install, two commands, one example, links
MAX_LINES = 200


def _blocks(lang, text=README):
    return re.findall(rf"```{lang}\n(.*?)```", text, flags=re.S)


def test_readme_is_a_front_page():
    assert len(README.splitlines()) <= MAX_LINES
    assert len(_blocks("python")) == 1  # one minimal example; the rest is on the docs pages


def test_python_example_runs(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    ns: dict = {"__name__": "__main__"}
    (code,) = _blocks("python")
    exec(compile(code, "README.md", "exec"), ns)
    out = capsys.readouterr().out
    assert "reached the circle at t =" in out
    assert ns["s"]["max_distance"] < 0.02 and not ns["s"]["lost"]


def test_two_commands_and_ci_runs_the_test_command():
    section = README.split("## Two commands", 1)[1].split("\n## ", 1)[0]
    cmds = [b.strip() for b in re.findall(r"```bash\n(.*?)```", section, flags=re.S)]
    assert len(cmds) == 2
    assert "vfc-pin paper" in cmds[0]
    assert cmds[1] == 'pip install -e ".[dev]" -c .ci/constraints.txt && python -m pytest -q'
    assert cmds[1] in (ROOT / ".ci" / "run").read_text()


def test_links_and_figure_are_in_the_repository():
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", README)
    local = [t for t in targets if not t.startswith(("http://", "https://"))]
    assert any(t.startswith("docs/images/") for t in local)  # the figure
    assert {"docs/getting-started.md", "docs/simulation.md", "docs/sweeps.md", "docs/paper.md"} <= set(local)
    missing = [t for t in local if not (ROOT / t).exists()]
    assert not missing, missing


def test_notebooks_extra_and_its_command():
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    names = {re.split(r"[\s<>=!~;\[]", r, maxsplit=1)[0].lower() for r in extras["notebooks"]}
    assert {"jupyterlab", "jupytext", "ipykernel", "nbconvert"} <= names
    for page in (README, (ROOT / "docs" / "getting-started.md").read_text()):
        assert 'pip install ".[notebooks]"' in page
        assert "`jupyter lab notebooks/`" in page
