"""A sweep's table: the rows tabulated, the journal that saves each run as it finishes, the saved files."""

from __future__ import annotations

import json
import os
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._checks import describe
from .._files import atomic_write, special_kind
from ..exceptions import InputError, OutputError

if TYPE_CHECKING:
    import pandas as pd

#: Columns that :func:`sweep` adds after the metrics.
TRAILING_COLUMNS = ("error", "ok", "wall_time")

#: Suffix given to a metric whose name is also a parameter's (e.g. ``duration``).
COLLISION_SUFFIX = "_result"

#: The suffix of the file that ``save=`` appends each finished run to.
JOURNAL_SUFFIX = ".jsonl"


def _tabulate(
    pd: Any,
    points: list[dict[str, Any]],
    names: list[str],
    seeds: list[int | None],
    results: dict[int, dict[str, Any]],
) -> pd.DataFrame:
    metric_names: list[str] = []
    for i in range(len(points)):
        for k in results[i]["metrics"]:
            key = k + COLLISION_SUFFIX if k in names or k == "seed" else k
            if key not in metric_names and key not in TRAILING_COLUMNS and key != "timed_out":
                metric_names.append(key)
    if "diverged" not in metric_names:
        metric_names.append("diverged")
    with_seed = any(s is not None for s in seeds) and "seed" not in names
    columns = names + (["seed"] if with_seed else []) + metric_names + ["timed_out", *TRAILING_COLUMNS]
    rows = []
    for i, p in enumerate(points):
        r = results[i]
        row: dict[str, Any] = {n: p.get(n, np.nan) for n in names}
        if with_seed:
            row["seed"] = seeds[i]
        for k, v in r["metrics"].items():
            key = k + COLLISION_SUFFIX if k in names or k == "seed" else k
            if key not in TRAILING_COLUMNS and key != "timed_out":
                row[key] = v
        row["diverged"] = bool(row.get("diverged", False))
        row["timed_out"] = bool(r.get("timed_out", False))
        row["error"] = r["error"]
        row["ok"] = not r["error"] and not row["diverged"]
        row["wall_time"] = float(r["wall_time"])
        rows.append(row)
    table = pd.DataFrame(rows, columns=columns)
    for col in ("diverged", "timed_out", "ok"):
        table[col] = table[col].astype(bool)
    return table


def _stem(path_stem: str | os.PathLike[str]) -> Path:
    try:
        stem = Path(os.fspath(path_stem)).expanduser()
    except TypeError as exc:
        raise InputError(
            f"save must be a path (str or os.PathLike), got {describe(path_stem)}", "save"
        ) from exc
    return stem.with_suffix("") if stem.suffix in (".csv", ".parquet", JOURNAL_SUFFIX) else stem


def _jsonable(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return repr(v)


class _Journal:
    """``stem.jsonl``: a header line, then one JSON line per finished run, flushed as it finishes.

    Opening it is the check that ``save`` can be written, before any run.
    """

    def __init__(self, stem: Path, header: dict[str, Any], resume: bool) -> None:
        self.path = stem.with_name(stem.name + JOURNAL_SUFFIX)
        self.kept: dict[str, dict[str, Any]] = {}
        exists = resume and self.path.is_file()
        if exists:
            self.kept = self._read(header)
        try:
            stem.parent.mkdir(parents=True, exist_ok=True)
            for suffix in (".csv", ".parquet", JOURNAL_SUFFIX):
                kind = special_kind(stem.with_name(stem.name + suffix))
                if kind is not None:  # a FIFO would block the open below; a device would eat the table
                    raise OSError(f"{stem.with_name(stem.name + suffix)} is {kind}, not a regular file")
            self.file = open(self.path, "a" if exists else "w", encoding="utf-8")  # noqa: SIM115
        except OSError as exc:
            raise OutputError(
                f"save: cannot write the sweep's table at {str(stem)!r}: {exc}", "save"
            ) from exc
        if not exists:
            self._write(header)

    def _read(self, header: dict[str, Any]) -> dict[str, dict[str, Any]]:
        try:
            lines = self.path.read_text(encoding="utf-8").splitlines()
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(f"resume: cannot read {str(self.path)!r}: {exc}", "resume") from exc
        try:
            head = json.loads(lines[0]) if lines else None
        except json.JSONDecodeError:
            head = None
        if not isinstance(head, dict) or head.get("vfc_pin_sweep") != header["vfc_pin_sweep"]:
            raise InputError(f"resume: {str(self.path)!r} is not a table saved by vfc_pin.sweep", "resume")
        differ = {k: (head.get(k), v) for k, v in header.items() if head.get(k) != v}
        if differ:
            what = ", ".join(f"{k} = {old!r} there, {new!r} here" for k, (old, new) in differ.items())
            raise InputError(
                f"resume: {str(self.path)!r} was saved by a sweep with other settings ({what}); "
                "resume with the same settings, or pass resume=False to start afresh",
                "resume",
            )
        kept: dict[str, dict[str, Any]] = {}
        for line in lines[1:]:
            try:
                rec = json.loads(line)
                key, out = rec["key"], rec["out"]
            except (json.JSONDecodeError, KeyError, TypeError):
                continue  # a line cut short when the sweep was killed
            if out.get("ran"):
                kept[key] = out
            else:
                kept.pop(key, None)
        return kept

    def _write(self, obj: dict[str, Any]) -> None:
        self.file.write(json.dumps(obj, default=_jsonable) + "\n")
        self.file.flush()

    def add(self, key: str, out: dict[str, Any]) -> None:
        self._write({"key": key, "out": out})

    def close(self) -> None:
        self.file.close()


def save_table(
    table: pd.DataFrame, path_stem: str | os.PathLike[str], *, argument: str = "path_stem"
) -> list[Path]:
    """Write ``stem.csv``, and ``stem.parquet`` if pyarrow is importable, each atomically.

    Each file is written beside its target and moved into place, so a reader
    never sees half a table and a failure leaves the previous file intact.

    Args:
        table: the DataFrame (e.g. from :func:`sweep`).
        path_stem: path without suffix (a suffix ``.csv``/``.parquet`` is
            dropped); missing parent folders are created.
        argument: the argument named in errors.

    Returns:
        The paths written (CSV first). A Parquet file that pyarrow refuses
        (e.g. a column of mixed objects) is skipped with a warning.

    Raises:
        OutputError: the folder or the CSV cannot be written.
    """
    stem = _stem(path_stem)
    csv = stem.with_name(stem.name + ".csv")
    try:
        stem.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        what = f"{argument}: cannot create the folder {str(stem.parent)!r}: {exc}"
        raise OutputError(what, argument) from exc
    atomic_write(csv, lambda tmp: table.to_csv(tmp, index=False), argument)
    paths = [csv]
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return paths
    pq = stem.with_name(stem.name + ".parquet")
    try:
        atomic_write(pq, lambda tmp: table.to_parquet(tmp, index=False), argument)
    except Exception as exc:  # pyarrow's own errors (ArrowInvalid, ArrowTypeError) included
        warnings.warn(f"{pq} not written: {type(exc).__name__}: {exc}", RuntimeWarning, stacklevel=2)
    else:
        paths.append(pq)
    return paths
