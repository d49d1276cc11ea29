"""numba's disk cache and the package: an edited callee in another file recompiles its callers.

numba checks a cached function against its own source file only, though the
machine code it caches includes the compiled functions it calls from other
files. ``vfc_pin._compiled`` stamps every law's cache with the whole package
(:func:`~vfc_pin._compiled.package_stamp`); here a copy of the package is
edited between fresh processes, as a developer or an upgrade would.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import vfc_pin
from vfc_pin._compiled import STAMPED

PROBE = """
import numpy as np
from ._compiled import law, matvec


@law
def probe(A, x, out):
    matvec(A, x, out)
"""

# the copy under another name (its imports are relative), so that the installed vfc_pin cannot shadow it
RUN = (
    "import numpy as np, copied._probe as p; o = np.empty(1); "
    "p.probe(np.ones((1, 1)), np.ones(1), o); print(o[0])"
)


def _run(root: Path) -> float:
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "NUMBA_DISABLE_JIT")}
    env["PYTHONPATH"] = str(root)
    out = subprocess.run([sys.executable, "-c", RUN], capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    return float(out.stdout.split()[-1])


def test_editing_a_callee_in_another_file_recompiles_its_cached_caller(tmp_path):
    assert STAMPED  # the stamped locators are installed for the pinned numba
    pkg = tmp_path / "copied"
    shutil.copytree(Path(vfc_pin.__file__).parent, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    (pkg / "_probe.py").write_text(PROBE)
    assert _run(tmp_path) == 1.0
    assert any(p.suffix == ".nbi" for p in (pkg / "__pycache__").iterdir())  # the caller was cached
    compiled = pkg / "_compiled.py"
    body = compiled.read_text()
    assert body.count("        out[i] = s\n") == 1  # matvec's last line
    compiled.write_text(body.replace("        out[i] = s\n", "        out[i] = 2.0 * s\n"))
    assert _run(tmp_path) == 2.0  # numba alone would load probe's cache, with the old matvec inside: 1.0
    assert _run(tmp_path) == 2.0  # and the new cache is used from then on
