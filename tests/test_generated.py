"""The numbers and tables of README.md and docs/*.md are what the code prints today.

``docs/_generate.py`` writes every block between ``<!-- generated: NAME -->`` and ``<!-- end -->``.
Here the cheap blocks (the paper's four 20 s runs, the errata's runs: seconds) are computed again and
compared with the committed text: the words must be the same and every number within 2 % (the encoder
quantization lets per-sample maxima of two machines' runs differ by about a percent). The compare
study's 25 runs of 30 s take a minute, so its block is checked for its shape: the columns the study
returns today and one row per condition and controller.
"""

import importlib.util
import math
import re
import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("docs_generate", ROOT / "docs" / "_generate.py")
gen = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(gen)
NUMBER = re.compile(r"(?<![\w.])[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
RTOL = 0.02


def _split(text):
    return NUMBER.sub("#", text), [float(x) for x in NUMBER.findall(text)]


def _differences(committed, now):
    words_c, nums_c = _split(committed)
    words_n, nums_n = _split(now)
    if words_c != words_n or len(nums_c) != len(nums_n):
        return ["the text differs"]
    return [
        f"{c:g} committed, {n:g} now"
        for c, n in zip(nums_c, nums_n, strict=True)
        if not math.isclose(c, n, rel_tol=RTOL, abs_tol=1e-9)
    ]


def test_every_block_has_its_markers_and_the_figures_are_there():
    for name in gen.BLOCKS:
        assert gen.committed(name).strip(), name  # filled in
    for image in ("fig2_contour.png", "fig4_velocity_error_link2.png", "compare_paths.png"):
        assert (gen.IMAGES / image).stat().st_size > 10_000, image


def test_the_cheap_blocks_are_up_to_date():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        stale = {name: _differences(gen.committed(name), gen.BLOCKS[name]()) for name in gen.CHEAP}
    stale = {k: v for k, v in stale.items() if v}
    assert not stale, f"run `python docs/_generate.py`; out of date: {stale}"


def test_the_compare_block_has_the_study_columns_and_rows():
    from vfc_pin import paper_arm
    from vfc_pin.paper.compare import compare_study
    from vfc_pin.paper.compare.conditions import CONTROLLERS, conditions

    one = compare_study(
        None, duration=0.05, conditions_=["nominal"], controllers=[CONTROLLERS[0]], figure=False
    )
    header_now = gen.compare_markdown(one).splitlines()[0]
    lines = gen.committed("compare-table").splitlines()
    assert lines[0] == header_now, "the compare study's columns changed: run `python docs/_generate.py`"
    rows = [ln for ln in lines[2:] if ln.startswith("| ")]
    assert len(rows) == len(conditions(paper_arm())) * len(CONTROLLERS)


def test_a_stale_number_is_caught():
    assert _differences("| 224.6 | mm", "| 267 | mm") == ["224.6 committed, 267 now"]
    assert _differences("| 224.6 | mm", "| 224.7 | mm") == []
    assert _differences("rms 1 mm", "max 1 mm") == ["the text differs"]


@pytest.mark.parametrize("name", ["paper-table", "compare-table"])
def test_write_block_replaces_only_its_block(tmp_path, monkeypatch, name):
    page = tmp_path / "page.md"
    page.write_text(f"before\n<!-- generated: {name} -->\nold\n<!-- end -->\nafter\n", encoding="utf-8")
    monkeypatch.setitem(gen.FILES, name, page)
    assert gen.write_block(name, "new\n")
    assert (
        page.read_text(encoding="utf-8") == f"before\n<!-- generated: {name} -->\nnew\n<!-- end -->\nafter\n"
    )
    assert not gen.write_block(name, "new\n")
