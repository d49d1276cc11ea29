"""What a :class:`~vfc_pin.Robot` was built from, and the MJCF reading Pinocchio does not do.

A robot remembers its source (:class:`RobotDescription`: the URDF or MJCF text,
its file, the mesh files a URDF names and the joints that were locked) so that
a second engine, MuJoCo, can build its own model of the same arm
(:mod:`vfc_pin.simulate.mujoco`).

Pinocchio's MJCF parser (``pinocchio.buildModelFromMJCF``) reads the kinematic
tree, the inertias, ``armature``, ``damping``, ``frictionloss`` and a joint's
``actuatorfrcrange``; it does not read ``<actuator>``. :func:`mjcf_actuators`
reads which joints the actuators drive and the torque they can give, with
MuJoCo's default classes and ``<include>`` files.
"""

from __future__ import annotations

import math
import os
import pyexpat
import re
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree

from .exceptions import InputError, MJCFError, MJCFNotFoundError, URDFError

#: actuator elements of MJCF (they share one default slot per class)
_ACTUATOR_TAGS = frozenset(
    {
        "general",
        "motor",
        "position",
        "velocity",
        "intvelocity",
        "damper",
        "cylinder",
        "muscle",
        "adhesion",
        "dcmotor",
        "pid",
    }
)


@dataclass(frozen=True)
class RobotDescription:
    """The source a robot was loaded from.

    Attributes:
        format: "urdf" or "mjcf".
        text: the file's XML text.
        path: the file, or None when the robot came from XML text.
        package_dirs: folders used to resolve ``package://`` mesh paths (URDF).
        mesh_paths: (file name as written in the URDF, absolute path) of every
            mesh that could be resolved.
        locked: (joint name, its configuration entries) of each locked joint.
    """

    format: str
    text: str
    path: Path | None = None
    package_dirs: tuple[str, ...] = ()
    mesh_paths: tuple[tuple[str, str], ...] = ()
    locked: tuple[tuple[str, tuple[float, ...]], ...] = field(default=())


def resolve_mesh(filename: str, base: Path | None, package_dirs: tuple[str, ...]) -> Path | None:
    """The file a URDF mesh name points at, or None.

    ``package://pkg/sub/file`` is looked up as ``d/pkg/sub/file`` for each
    package folder d and its two parents (Pinocchio's convention: d holds
    packages) and as ``d/sub/file`` (d is the package itself); ``file://`` and
    plain paths are taken relative to the URDF's folder ``base``.
    """
    if filename.startswith("package://"):
        rel = filename[len("package://") :]
        inner = rel.split("/", 1)[1] if "/" in rel else rel
        for d in package_dirs:
            root = Path(d)
            for cand in (root / rel, root.parent / rel, root.parent.parent / rel, root / inner):
                if cand.is_file():
                    return cand.resolve()
        return None
    name = filename[len("file://") :] if filename.startswith("file://") else filename
    cand = Path(name).expanduser()
    if not cand.is_absolute():
        cand = (base if base is not None else Path.cwd()) / cand
    return cand.resolve() if cand.is_file() else None


def urdf_mesh_paths(
    root: ElementTree.Element, base: Path | None, package_dirs: tuple[str, ...]
) -> tuple[tuple[str, str], ...]:
    """(name, absolute path) of every ``<mesh filename>`` of a URDF that resolves."""
    found: dict[str, str] = {}
    for mesh in root.iter("mesh"):
        name = mesh.get("filename")
        if name and name not in found:
            path = resolve_mesh(name, base, package_dirs)
            if path is not None:
                found[name] = str(path)
    return tuple(found.items())


#: the oldest expat that limits entity expansion ("billion laughs", CVE-2013-0340): 2.4.0
MIN_EXPAT = (2, 4, 0)
#: deepest nesting of MJCF ``<include>`` files (an include of an include of ... 8 levels)
MAX_INCLUDE_DEPTH = 8
#: most ``<include>`` elements inlined in one model, all levels together
MAX_INCLUDES = 1000
#: byte budget of an MJCF model: its file plus every included file, counted each time it is included
#: (16 MiB; a robot arm's model with its includes is some tens of kB)
MAX_MJCF_BYTES = 16 * 2**20

_ENCODING = re.compile(rb"""^\s*<\?xml[^>]*?encoding\s*=\s*["']([A-Za-z0-9_.:-]+)["']""")


def check_expat(error: type[InputError], argument: str = "path_or_xml") -> None:
    """Refuse to parse XML with an expat older than :data:`MIN_EXPAT` (no entity-expansion limit).

    Read at each parse (``pyexpat.version_info``), so the check sees the expat actually loaded.
    """
    version = tuple(pyexpat.version_info)
    if version < MIN_EXPAT:
        have = ".".join(map(str, version))
        raise error(
            f"{argument}: refusing to parse XML with expat {have} (pyexpat.version_info): vfc_pin needs "
            f"expat >= {'.'.join(map(str, MIN_EXPAT))}, which limits entity expansion (billion laughs); "
            "use a Python built with a newer expat",
            argument,
        )


def parse_xml(
    text: str, where: str, error: type[InputError], argument: str = "path_or_xml"
) -> ElementTree.Element:
    """The root element of XML text (``error`` if malformed or expat too old)."""
    check_expat(error, argument)
    try:
        return ElementTree.fromstring(text.encode() if text.lstrip().startswith("<?xml") else text)
    except (ElementTree.ParseError, UnicodeError) as exc:
        raise error(f"{argument}: malformed XML in {where}: {exc}", argument) from exc


def read_text(path: Path, argument: str, error: type[InputError], max_bytes: int | None = None) -> str:
    """An XML file as text: UTF-8, or the encoding its declaration names; ``error`` otherwise.

    Args:
        path: the file.
        argument: the argument that named it (for the message).
        error: the exception class to raise (URDFError, MJCFError).
        max_bytes: refuse a bigger file [bytes] before reading it; None: no limit.
    """
    try:
        if max_bytes is not None and path.stat().st_size > max_bytes:
            raise error(
                f"{argument}: {str(path)!r} has {path.stat().st_size} bytes, more than the "
                f"{max_bytes} bytes ({max_bytes / 2**20:g} MiB) a model may have",
                argument,
            )
        data = path.read_bytes()
    except OSError as exc:
        raise error(f"{argument}: cannot read {str(path)!r}: {exc.strerror or exc}", argument) from exc
    m = _ENCODING.match(data)
    enc = m.group(1).decode() if m else "utf-8"
    try:
        text = data.decode(enc)
    except (UnicodeDecodeError, LookupError) as exc:
        raise error(
            f"{argument}: {str(path)!r} is not {enc} text ({exc}); save it as UTF-8", argument
        ) from exc
    if m and enc.lower().replace("-", "") != "utf8":  # the text is decoded now: say so to the parsers
        text = re.sub(r"""encoding\s*=\s*["'][^"']+["']""", 'encoding="utf-8"', text, count=1)
    return text


def _short(text: str, limit: int = 80) -> str:
    return repr(text if len(text) <= limit else text[: limit - 3] + "...")


def read_source(
    path_or_xml: str | os.PathLike[str],
    kind: str,
    error: type[InputError],
    not_found: type[InputError],
    max_bytes: int | None = None,
) -> tuple[str, Path | None]:
    """(XML text, resolved path or None) of a file path or XML text (text is what contains ``<``).

    Every failure is ``error`` naming ``path_or_xml`` (``not_found`` for a missing file): a NUL
    character, a path the system refuses (a name too long, an unknown ``~user``), an unreadable
    or non-UTF-8 file, a wrong type.
    """
    arg = "path_or_xml"
    expected = f"expected a file path or {kind} XML text"
    if isinstance(path_or_xml, os.PathLike) or (isinstance(path_or_xml, str) and "<" not in path_or_xml):
        raw = os.fspath(path_or_xml)
        if not isinstance(raw, str):
            raise error(f"{arg} must be a file path or {kind} XML text, got the bytes path {raw!r}", arg)
        if "\x00" in raw:
            raise error(
                f"{arg}: {_short(raw)} contains a NUL character (U+0000): not a file path ({expected})", arg
            )
        try:
            path = Path(raw).expanduser()
            exists = path.is_file()
        except (OSError, RuntimeError, ValueError) as exc:  # ENAMETOOLONG, an unknown ~user, ...
            why = getattr(exc, "strerror", None) or str(exc)
            raise error(
                f"{arg}: {_short(raw)} ({len(raw)} characters) is not a usable file path: {why} ({expected})",
                arg,
            ) from exc
        if not exists:
            raise not_found(f"{arg}: no {kind} file at {str(path)!r} ({expected})", arg)
        return read_text(path, arg, error, max_bytes), path.resolve()
    if not isinstance(path_or_xml, str):
        raise error(f"{arg} must be a file path or {kind} XML text, got {type(path_or_xml).__name__}", arg)
    return path_or_xml, None


def read_mjcf(path_or_xml: str | os.PathLike[str]) -> tuple[str, Path | None]:
    """Return (MJCF text, path or None), with clear errors for a missing file or a wrong type."""
    text, path = read_source(path_or_xml, "MJCF", MJCFError, MJCFNotFoundError, MAX_MJCF_BYTES)
    if path is None and len(text) > MAX_MJCF_BYTES:
        raise MJCFError(
            f"path_or_xml: the XML string has {len(text)} characters, more than the "
            f"{MAX_MJCF_BYTES} bytes ({MAX_MJCF_BYTES / 2**20:g} MiB) a model may have",
            "path_or_xml",
        )
    return text, path


def parse_mjcf(text: str, path: Path | None, allow_outside_includes: bool = False) -> ElementTree.Element:
    """The ``<mujoco>`` root element with ``<include>`` files inlined (MJCFError if malformed).

    Includes are resolved in the model's folder (the current folder for XML
    text) and must stay inside it unless ``allow_outside_includes``; at most
    :data:`MAX_INCLUDE_DEPTH` levels, :data:`MAX_INCLUDES` includes and
    :data:`MAX_MJCF_BYTES` bytes in all; a file that includes itself is refused.
    """
    where = str(path) if path is not None else "the XML string"
    root = parse_xml(text, where, MJCFError)
    if root.tag != "mujoco":
        raise MJCFError(
            f"path_or_xml: {where} is not an MJCF model: its root element is <{root.tag}>, expected <mujoco>",
            "path_or_xml",
        )
    folder = (path.parent if path is not None else Path.cwd()).resolve()
    budget = _Inlining(folder, allow_outside_includes, len(text.encode("utf-8", "replace")))
    _inline_includes(root, folder, (path.resolve(),) if path is not None else (), where, budget)
    return root


@dataclass
class _Inlining:
    """What one model's ``<include>`` inlining may still use."""

    folder: Path
    allow_outside: bool
    used: int  # bytes so far
    includes: int = 0


def _include_error(child: ElementTree.Element, where: str, why: str) -> MJCFError:
    return MJCFError(f"path_or_xml: <include file={child.get('file')!r}> in {where}: {why}", "path_or_xml")


def _inline_includes(
    node: ElementTree.Element, base: Path, chain: tuple[Path, ...], where: str, budget: _Inlining
) -> None:
    """Replace each ``<include file>`` by the children of the included ``<mujoco>``.

    ``chain`` holds the files being inlined (the model, then each include down to ``node``'s file).
    """
    for child in list(node):
        if child.tag != "include":
            _inline_includes(child, base, chain, where, budget)
            continue
        name = child.get("file") or ""
        if not name:
            raise _include_error(child, where, "no file= given")
        try:  # MuJoCo resolves a name in the main model's folder, the inliner in the including file's
            candidates = [(base / name).resolve(), (budget.folder / name).resolve()]
            file = candidates[0]
            exists = file.is_file()
        except (OSError, RuntimeError, ValueError) as exc:
            raise _include_error(child, where, f"not a usable file name: {exc}") from exc
        outside = [c for c in candidates if not c.is_relative_to(budget.folder)]
        if outside and not budget.allow_outside:
            raise _include_error(
                child,
                where,
                f"{str(outside[0])!r} is outside the model's folder {str(budget.folder)!r}; "
                "pass allow_outside_includes=True to read it",
            )
        if file in chain:
            loop = " -> ".join(p.name for p in chain[chain.index(file) :] + (file,))
            raise _include_error(child, where, f"{file.name} includes itself ({loop})")
        if len(chain) > MAX_INCLUDE_DEPTH:
            raise _include_error(
                child, where, f"includes nested more than MAX_INCLUDE_DEPTH = {MAX_INCLUDE_DEPTH} levels deep"
            )
        if not exists:
            raise _include_error(child, where, f"not found (looked for {str(file)!r})")
        budget.includes += 1
        if budget.includes > MAX_INCLUDES:
            raise _include_error(
                child, where, f"more than MAX_INCLUDES = {MAX_INCLUDES} <include>s in the model"
            )
        try:
            size = file.stat().st_size
        except OSError as exc:
            raise _include_error(child, where, f"cannot read it: {exc.strerror or exc}") from exc
        if budget.used + size > MAX_MJCF_BYTES:
            raise _include_error(
                child,
                where,
                f"the model and its includes would pass MAX_MJCF_BYTES = {MAX_MJCF_BYTES} bytes "
                f"({MAX_MJCF_BYTES / 2**20:g} MiB, each included file counted each time it is included)",
            )
        inc_text = read_text(file, "path_or_xml", MJCFError)
        budget.used += max(size, len(inc_text))
        inc = parse_xml(inc_text, str(file), MJCFError)
        _inline_includes(inc, file.parent, chain + (file,), str(file), budget)
        at = list(node).index(child)  # earlier includes may have shifted it
        node.remove(child)
        for k, sub in enumerate(list(inc)):
            node.insert(at + k, sub)


#: MJCF attributes holding numbers that vfc_pin, Pinocchio or MuJoCo read: each must be finite
_NUMERIC_ATTRS = frozenset(
    {
        "pos", "quat", "axisangle", "euler", "xyaxes", "zaxis", "fromto", "size", "mass", "density",
        "diaginertia", "fullinertia", "axis", "range", "ref", "springref", "stiffness", "damping",
        "armature", "frictionloss", "actuatorfrcrange", "gear", "forcerange", "ctrlrange",
    }
)  # fmt: skip
#: ... and those that must also be >= 0 (a mass [kg], a density [kg/m^3], friction and armature)
_NONNEGATIVE_ATTRS = frozenset({"mass", "density", "armature", "damping", "frictionloss", "stiffness"})


def _element(elem: ElementTree.Element, context: str) -> str:
    """How a message names an element: "actuator 'm1' (<motor joint='j1'>)", "<inertial> of body 'b'"."""
    name = elem.get("name")
    if elem.tag in _ACTUATOR_TAGS and context.startswith("actuator"):
        joint = elem.get("joint") or elem.get("jointinparent")
        on = f" joint={joint!r}" if joint else ""
        return f"actuator {name!r} (<{elem.tag}{on}>)" if name else f"actuator <{elem.tag}{on}>"
    if elem.tag == "body":
        return f"body {name!r}" if name else "an unnamed body"
    own = f"<{elem.tag} name={name!r}>" if name else f"<{elem.tag}>"
    return f"{own} of {context}" if context else own


def _number_problem(key: str, text: str) -> str:
    """Why an attribute's value is not what MJCF allows there, or ""."""
    for tok in text.split():
        try:
            x = float(tok)
        except ValueError:
            return f"{tok!r} is not a number"
        if not math.isfinite(x):
            return f"{tok!r} is not a finite number"
        if key in _NONNEGATIVE_ATTRS and x < 0:
            return "expected a finite number >= 0"
    return ""


def check_mjcf_numbers(root: ElementTree.Element, where: str) -> None:
    """MJCFError naming the element (its body, actuator or default class) whose numbers are bad.

    Every attribute in :data:`_NUMERIC_ATTRS`, in the tree and in the
    ``<default>`` classes, must be finite numbers (``1e400`` overflows to
    infinity: refused), and a mass, density, damping, friction loss, stiffness
    or armature >= 0.
    """

    def visit(node: ElementTree.Element, context: str) -> None:
        for child in node:
            if child.tag == "default":
                ctx = f"default class {child.get('class', 'main')!r}"
            elif child.tag == "actuator":
                ctx = "actuator"
            else:
                ctx = _element(child, context) if child.tag == "body" else context
            for key, text in child.attrib.items():
                if key in _NUMERIC_ATTRS:
                    why = _number_problem(key, text)
                    if why:
                        raise MJCFError(
                            f"path_or_xml: {_element(child, context)} in {where} has {key}={text!r}: {why}",
                            "path_or_xml",
                        )
            visit(child, ctx)

    visit(root, "")


def _floats(text: str | None, what: str = "", key: str = "") -> list[float]:
    """The numbers of an attribute; MJCFError naming ``what`` if one is not a finite number."""
    if not text:
        return []
    why = _number_problem(key, text)
    if why:
        raise MJCFError(f"path_or_xml: {what} has {key}={text!r}: {why}", "path_or_xml")
    return [float(x) for x in text.split()]


def _pair(attrs: dict[str, str], key: str, what: str, unit: str) -> list[float]:
    """A range attribute: none or exactly two finite numbers "lower upper"."""
    rng = _floats(attrs.get(key), what, key)
    if rng and len(rng) != 2:
        raise MJCFError(
            f"path_or_xml: {what} has {key}={attrs.get(key)!r}: expected two numbers 'lower upper' [{unit}]",
            "path_or_xml",
        )
    return rng


def _limited(flag: str | None, rng: list[float], autolimits: bool) -> bool:
    """MuJoCo's rule: "true", or "auto" (the default) with autolimits on and a range given."""
    if flag == "true":
        return len(rng) == 2
    if flag == "false":
        return False
    return autolimits and len(rng) == 2 and rng[0] < rng[1]


def mjcf_actuators(root: ElementTree.Element) -> dict[str, float]:
    """Joint name -> the largest torque [N m or N] its actuators give (inf if unlimited).

    Only actuators with a joint transmission (``joint=`` or ``jointinparent=``)
    count. An actuator's joint torque is bounded by gear × its ``forcerange``
    when force-limited, and for a ``<motor>`` (force = gear × ctrl) also by
    gear × its ``ctrlrange`` when control-limited; the smaller magnitude of the
    two range ends is taken, as the controller saturates symmetrically.
    Several actuators on one joint add up.

    Raises:
        MJCFError: naming the actuator, a ``gear`` that is not a finite number,
            a ``forcerange`` or ``ctrlrange`` that is not two finite numbers, or
            a limit gear × range that overflows.
    """
    compiler = root.find("compiler")
    autolimits = compiler is None or compiler.get("autolimits", "true") == "true"
    defaults = _actuator_defaults(root)
    limits: dict[str, float] = {}
    for section in root.iter("actuator"):
        for act in section:
            if act.tag not in _ACTUATOR_TAGS:
                continue
            joint = act.get("joint") or act.get("jointinparent")
            if not joint:
                continue
            what = _element(act, "actuator")
            attrs = dict(defaults.get(act.get("class", "main"), {}))
            attrs.update(act.attrib)
            gear = abs((_floats(attrs.get("gear"), what, "gear") or [1.0])[0])
            bound = math.inf
            frange = _pair(attrs, "forcerange", what, "N m")
            if _limited(attrs.get("forcelimited"), frange, autolimits):
                bound = gear * min(abs(frange[0]), abs(frange[1]))
            crange = _pair(attrs, "ctrlrange", what, "control units")
            if act.tag == "motor" and _limited(attrs.get("ctrllimited"), crange, autolimits):
                bound = min(bound, gear * min(abs(crange[0]), abs(crange[1])))
            limited = _limited(attrs.get("forcelimited"), frange, autolimits) or (
                act.tag == "motor" and _limited(attrs.get("ctrllimited"), crange, autolimits)
            )
            if limited and not math.isfinite(bound):
                raise MJCFError(
                    f"path_or_xml: {what}: its torque limit gear × range = {gear:g} × "
                    f"{attrs.get('forcerange') or attrs.get('ctrlrange')!r} overflows float64",
                    "path_or_xml",
                )
            limits[joint] = limits.get(joint, 0.0) + bound
    return limits


def _actuator_defaults(root: ElementTree.Element) -> dict[str, dict[str, str]]:
    """Class name -> the actuator attributes it sets, inherited down the nested ``<default>``s."""
    out: dict[str, dict[str, str]] = {}

    def visit(node: ElementTree.Element, inherited: dict[str, str]) -> None:
        own = dict(inherited)
        for child in node:
            if child.tag in _ACTUATOR_TAGS:
                own.update(child.attrib)
        out[node.get("class", "main")] = own
        for child in node:
            if child.tag == "default":
                visit(child, own)

    for top in root.findall("default"):
        visit(top, {})
    return out


def urdf_description(xml: str, path: Path | None, package_dirs: tuple[str, ...]) -> RobotDescription:
    """The description of a (validated) URDF, with its mesh files resolved."""
    root = parse_xml(xml, str(path) if path is not None else "the XML string", URDFError)
    base = path.parent if path is not None else None
    return RobotDescription("urdf", xml, path, package_dirs, urdf_mesh_paths(root, base, package_dirs))
