"""The test environment is the one the repository pins (.ci/constraints.txt), checked, not assumed.

A fresh machine gets the newest releases that pyproject.toml allows; the
constraints file fixes them, so that the suite's results (Hypothesis's
examples, numerical tolerances) do not change under a developer's feet.
"""

from __future__ import annotations

import re
from importlib import metadata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONSTRAINTS = ROOT / ".ci" / "constraints.txt"


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def pins() -> dict[str, str]:
    out = {}
    for line in CONSTRAINTS.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, sep, version = line.partition("==")
            assert sep and version, f"{CONSTRAINTS.name}: {line!r} is not an exact pin 'name==version'"
            out[_norm(name)] = version
    return out


def requirement_names(extra: str) -> set[str]:
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11 (the pins are CPython 3.11's)
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = project["dependencies"] + project["optional-dependencies"][extra]
    return {_norm(re.split(r"[\s<>=!~;\[]", r, maxsplit=1)[0]) for r in reqs}


def test_every_dependency_of_the_dev_install_is_pinned():
    missing = sorted(requirement_names("dev") - set(pins()))
    assert not missing, f"not pinned in .ci/constraints.txt: {missing}"


def test_the_environment_has_exactly_the_pinned_versions():
    if not CONSTRAINTS.exists():  # an sdist without .ci/
        pytest.skip("no .ci/constraints.txt in this tree")
    wrong = []
    for name, version in pins().items():
        try:
            have = metadata.version(name)
        except metadata.PackageNotFoundError:
            wrong.append(f"{name}: not installed (pinned {version})")
            continue
        if have != version:
            wrong.append(f"{name}: {have} installed, {version} pinned")
    assert not wrong, (
        "the environment differs from .ci/constraints.txt; install with "
        '`pip install -e ".[dev]" -c .ci/constraints.txt`:\n' + "\n".join(wrong)
    )
