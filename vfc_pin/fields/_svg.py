"""Reading SVG paths as chains of cubic Bézier pieces, with svgelements.

Why svgelements (and not svgpathtools): both parse path data (lines, quadratic
and cubic Béziers, elliptical arcs) on PyPI under the MIT licence. svgelements
is one pure-Python module without dependencies that parses whole documents the
way a renderer does: the ``transform`` of every group and element is applied
(``reify``), ``<use>`` references, CSS styles and ``display="none"`` are
honoured, the basic shapes (``rect`` with rounded corners, ``circle``,
``ellipse``, ``line``, ``polyline``, ``polygon``) become paths, and arcs convert
to cubic Béziers of at most 30° (:meth:`Arc.as_cubic_curves`). svgpathtools is
built for geometric analysis of paths (intersections, offsets, its own
polynomial tools, which vfc_pin does not need); its ``svg2paths`` ignores group
transforms (only its ``Document`` flattens them) and it depends on scipy and
svgwrite. The contour only needs the geometry, so the lighter parser that
reads documents faithfully wins.
"""

from __future__ import annotations

import io
import math
import os
import re
import xml.etree.ElementTree as ET
import xml.parsers.expat
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._checks import FloatArray, integer, positive_scalar, vector
from ..exceptions import InputError, OptionalDependencyError
from . import _contour_inputs as _inputs
from . import _spline

#: deepest nesting of elements read: svgelements recurses once per level (Python's stack ends near 1000)
MAX_DEPTH = 200
#: largest SVG file or text read [bytes]
MAX_BYTES = 50_000_000
#: largest |number| in an SVG geometry attribute [SVG units]: beyond it svgelements' arithmetic overflows
MAX_SVG_NUMBER = 1e15

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_NON_FINITE = re.compile(r"(?i)(?<![a-z])(nan|inf|infinity)(?![a-z])")
_LENGTH = re.compile(r"\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*([a-zA-Z%]*)\s*")
_TRANSFORM = re.compile(r"\s*(matrix|translate|scale|rotate|skewX|skewY)\s*\(([^()]*)\)\s*,?")
_TRANSFORM_ARGS = {
    "matrix": (6,),
    "translate": (1, 2),
    "scale": (1, 2),
    "rotate": (1, 3),
    "skewX": (1,),
    "skewY": (1,),
}
#: attributes holding coordinates, lengths or transforms: their numbers must be finite and bounded
_GEOMETRY = frozenset("x y cx cy r rx ry width height x1 y1 x2 y2 dx dy points d transform viewBox".split())
#: lengths that must be > 0 (a zero or negative one is an error in SVG) and >= 0, per element
_POSITIVE = {
    "circle": ("r",),
    "ellipse": ("rx", "ry"),
    "rect": ("width", "height"),
    "svg": ("width", "height"),
}
_NON_NEGATIVE = {"rect": ("rx", "ry")}


@dataclass
class Subpath:
    """One continuous piece of an SVG path, in SVG user units (y pointing down).

    Attributes:
        beziers: (K, 4, 2) control points of its cubic Bézier pieces.
        is_line: (K,) which pieces are straight.
        closed: ended by ``Z`` or back at its start.
        element: the element it comes from, for messages ("<path id='heart'>").
    """

    beziers: FloatArray
    is_line: np.ndarray
    closed: bool
    element: str = "the path"


def _source(path_or_text: Any) -> tuple[bytes | str, str]:
    """The document (text or bytes, at most MAX_BYTES) and how to name it in messages."""
    if isinstance(path_or_text, (bytes, bytearray)):
        data: bytes | str = bytes(path_or_text)
        what = "the SVG text"
    elif isinstance(path_or_text, str) and path_or_text.lstrip().startswith("<"):
        data, what = path_or_text, "the SVG text"
    elif isinstance(path_or_text, (str, os.PathLike)):
        p = Path(path_or_text)
        if not p.is_file():
            raise InputError(
                f"path_or_text: no SVG file {str(p)!r} (give a file path, or the SVG text starting with '<')",
                "path_or_text",
            )
        what = repr(str(p))
        if p.stat().st_size > MAX_BYTES:
            raise InputError(
                f"path_or_text: {what} is {p.stat().st_size} bytes; at most {MAX_BYTES} are read",
                "path_or_text",
            )
        try:
            data = p.read_bytes()
        except OSError as exc:
            raise InputError(f"path_or_text: {what} could not be read: {exc}", "path_or_text") from exc
    else:
        raise InputError(
            f"path_or_text must be a file path or the SVG text, got {type(path_or_text).__name__}",
            "path_or_text",
        )
    if len(data) > MAX_BYTES:
        raise InputError(
            f"path_or_text: {what} is {len(data)} long; at most {MAX_BYTES} are read", "path_or_text"
        )
    return data, what


def _element(tag: str, attrs: dict[str, str], line: int) -> str:
    """How to name an element in messages: "<circle id='c1'>" or "<circle> (line 3)"."""
    ident = attrs.get("id")
    return f"<{tag} id={ident!r}>" if ident else f"<{tag}> (line {line})"


def _check_attributes(tag: str, attrs: dict[str, str], line: int, what: str) -> None:
    """InputError naming the element and the attribute, or nothing.

    Refused: a non-finite or absurd number, a length <= 0 that must be > 0
    (< 0 that must be >= 0), a malformed transform.
    """

    def refuse(name: str, problem: str) -> None:
        raise InputError(
            f"path_or_text: {_element(tag, attrs, line)} in {what}: {name}={attrs[name]!r} {problem}",
            "path_or_text",
        )

    for name, value in attrs.items():
        if name.rsplit(":", 1)[-1] not in _GEOMETRY:
            continue
        if _NON_FINITE.search(value):
            refuse(name, "is not a finite number")
        for tok in _NUMBER.findall(value):
            v = float(tok)
            if not math.isfinite(v) or abs(v) > MAX_SVG_NUMBER:
                refuse(name, f"holds {tok}, beyond ±{MAX_SVG_NUMBER:g} SVG units")
    for names, strict in ((_POSITIVE.get(tag, ()), True), (_NON_NEGATIVE.get(tag, ()), False)):
        for name in names:
            length = attrs.get(name)
            if length is None or length.strip() == "auto":
                continue
            m = _LENGTH.fullmatch(length)
            if m is None:
                refuse(name, "is not a length (a number with an optional unit)")
            elif float(m.group(1)) < 0.0 or (strict and float(m.group(1)) == 0.0):
                refuse(name, "must be > 0" if strict else "must be >= 0")
    transform = attrs.get("transform")
    if transform is not None:
        rest = _TRANSFORM.sub("", transform)
        if rest.strip(" \t\r\n,"):
            refuse("transform", f"is not a list of transforms (cannot read {rest.strip()[:40]!r})")
        for fn, args in _TRANSFORM.findall(transform):
            n = len(_NUMBER.findall(args))
            if n not in _TRANSFORM_ARGS[fn]:
                counts = " or ".join(map(str, _TRANSFORM_ARGS[fn]))
                refuse("transform", f"has {fn}() with {n} numbers, expected {counts}")


def _prescan(data: bytes | str, what: str) -> None:
    """A cheap XML pass (expat) before svgelements reads the document.

    Refuses, as an InputError naming ``path_or_text``: text that is not XML, entity declarations
    (``<!ENTITY ...>``: no entity expansion, internal or external, is ever read), elements nested
    deeper than :data:`MAX_DEPTH` (svgelements would exhaust Python's stack), and geometry
    attributes :func:`_check_attributes` refuses.
    """
    parser = xml.parsers.expat.ParserCreate()
    depth = 0

    def start(name: str, attrs: dict[str, str]) -> None:
        nonlocal depth
        depth += 1
        tag = name.rsplit(":", 1)[-1]
        if depth > MAX_DEPTH:
            raise InputError(
                f"path_or_text: {what} nests elements deeper than {MAX_DEPTH} levels "
                f"(at {_element(tag, attrs, parser.CurrentLineNumber)})",
                "path_or_text",
            )
        _check_attributes(tag, attrs, parser.CurrentLineNumber, what)

    def end(name: str) -> None:
        nonlocal depth
        depth -= 1

    def entity(name: str, *args: Any) -> None:
        raise InputError(
            f"path_or_text: {what} declares the XML entity {name!r}; documents with <!ENTITY> "
            "declarations are not read",
            "path_or_text",
        )

    def external(*args: Any) -> int:
        raise InputError(f"path_or_text: {what} refers to an external entity; not read", "path_or_text")

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.EntityDeclHandler = entity
    parser.ExternalEntityRefHandler = external
    try:
        parser.Parse(data, True)
    except xml.parsers.expat.ExpatError as exc:
        raise InputError(f"path_or_text: {what} is not valid SVG/XML: {exc}", "path_or_text") from exc


#: CSS pixels per unit of ``from_svg(units=...)`` (96 px per inch, as SVG and CSS define them)
PX_PER_UNIT = {
    "px": 1.0,
    "in": 96.0,
    "mm": 96.0 / 25.4,
    "cm": 96.0 / 2.54,
    "pt": 96.0 / 72.0,
    "m": 96.0 / 0.0254,
}
#: a subpath that ends this close to its start, relative to the size of the drawing read, is closed
JOIN = 1e-9
#: the values of ``from_svg(units=...)``: the document's user units, or a unit of length
UNITS = ("user", *PX_PER_UNIT)


@dataclass
class Drawing:
    """What :func:`read_svg` found: the subpaths picked, in the document's user units, and their units.

    Attributes:
        subpaths: the subpaths, in document order.
        user_to_px: (2, 3) affine map from the root's user units to CSS pixels: the root
            ``<svg>``'s ``viewBox`` onto its ``width`` and ``height`` (identity without a ``viewBox``).
        size: the drawing's size, the largest extent of all the subpaths read (the document's,
            or the element ``id``'s) [user units]: the join tolerance :data:`JOIN` is relative to it.
        picked: how to name the selection in messages ("the SVG", "<g id='logo'>").
    """

    subpaths: list[Subpath]
    user_to_px: FloatArray
    size: float
    picked: str = "the SVG"

    def to_units(self, units: str) -> FloatArray:
        """(2, 3) affine map from user units to ``units`` (one of :data:`UNITS`)."""
        if units == "user":
            return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
        return self.user_to_px / PX_PER_UNIT[units]


def _matrix(se: Any, transform: str) -> FloatArray:
    """An SVG transform (svgelements' text) as a (2, 3) affine map."""
    m = se.Matrix(transform) if transform else se.Matrix()
    return np.array([[m.a, m.c, m.e], [m.b, m.d, m.f]], dtype=float)


def _ids(doc: Any, se: Any) -> list[str]:
    """The ids of the document's shapes and groups (what ``id=`` may name), sorted."""
    return sorted(str(k) for k, v in doc.objects.items() if k and isinstance(v, (se.Shape, se.Group)))


def read_svg(path_or_text: Any, id: str | None = None) -> Drawing:
    """The subpaths of the document's paths and shapes (or of the element ``id``), in user units.

    svgelements renders the document onto CSS pixels (the root ``viewBox`` mapped onto its
    ``width`` and ``height`` at 96 px per inch); the root's map is undone, so that the points are in
    the document's own user units, the numbers a drawing program shows (millimetres on an Inkscape
    mm page). Group and element transforms, nested ``<svg>`` viewports, ``<use>`` and CSS styles
    are applied. The document is first checked by :func:`_prescan` (XML, no entities, nesting
    depth, finite and bounded geometry, positive radii and sizes); whatever svgelements still
    cannot read is an InputError naming ``path_or_text``, never its own error.

    Args:
        path_or_text: the file or the text.
        id: the ``id`` of a path, a shape or a group (all the shapes in it); None: the whole document.

    Raises:
        OptionalDependencyError: svgelements is not installed.
        InputError: the file is missing or not XML, it holds no path or shape, no element has
            that ``id`` (the ids are listed), or what :func:`_prescan` refuses.
    """
    try:
        import svgelements as se
    except ImportError as exc:
        raise OptionalDependencyError("svgelements", "contour", "Contour.from_svg") from exc
    if id is not None and not isinstance(id, str):
        raise InputError(f"id must be a str, the id of an SVG element, got {type(id).__name__}", "id")
    data, what = _source(path_or_text)
    _prescan(data, what)
    out: list[Subpath] = []
    try:
        stream = io.BytesIO(data) if isinstance(data, bytes) else io.StringIO(data)
        doc = se.SVG.parse(stream, reify=True)
        to_px = _matrix(se, doc.viewbox_transform) if isinstance(doc, se.SVG) else np.eye(2, 3)
        to_user = np.linalg.inv(np.vstack([to_px, [0.0, 0.0, 1.0]]))[:2]
        picked = "the SVG"
        elements = list(doc.elements()) if isinstance(doc, se.SVG) else []
        if id is not None:
            target = doc.objects.get(id) if isinstance(doc, se.SVG) else None
            if not isinstance(target, (se.Shape, se.Group)):
                ids = _ids(doc, se) if isinstance(doc, se.SVG) else []
                listed = ", ".join(map(repr, ids[:20])) + (" ..." if len(ids) > 20 else "")
                raise InputError(
                    f"id: {what} has no path, shape or group with id={id!r}; its ids: {listed or 'none'}",
                    "id",
                )
            picked = f"<{target.values.get('tag') or type(target).__name__.lower()} id={id!r}>"
            elements = [target] if isinstance(target, se.Shape) else list(target.select())
        for i, el in enumerate(elements):
            if not isinstance(el, se.Shape):
                continue
            tag = el.values.get("tag") or type(el).__name__.lower()
            name = f"<{tag} id={el.id!r}>" if el.id else f"<{tag}> (element {i} in document order)"
            path = se.Path(el)
            path.reify()
            for sub in path.as_subpaths():
                s = _subpath(se, list(sub), name, what, to_user)
                if s is not None:
                    out.append(s)
    except InputError:
        raise
    except ET.ParseError as exc:
        raise InputError(f"path_or_text: {what} is not valid SVG/XML: {exc}", "path_or_text") from exc
    except (
        ArithmeticError,
        IndexError,
        KeyError,
        TypeError,
        ValueError,
        AttributeError,
        RecursionError,
        np.linalg.LinAlgError,
    ) as exc:
        raise InputError(
            f"path_or_text: svgelements could not read {what} ({type(exc).__name__}: {exc})", "path_or_text"
        ) from exc
    if not out:
        arg, inside = ("id", f" {picked}") if id is not None else ("path_or_text", "")
        raise InputError(f"{arg}: {what}{inside} contains no path or shape with a length", arg)
    points = np.concatenate([s.beziers.reshape(-1, 2) for s in out])
    size = float(np.max(np.ptp(points, axis=0)))
    for s in out:  # a subpath back at its start, to within the drawing's rounding, is closed exactly
        gap = s.beziers[0, 0] - s.beziers[-1, 3]
        if float(np.linalg.norm(gap)) <= JOIN * size:
            s.beziers[-1, 2:] += gap
            s.closed = True
    return Drawing(out, to_px, size, picked)


def _subpath(se: Any, segments: list[Any], element: str, what: str, to_user: FloatArray) -> Subpath | None:
    """One subpath's pieces in user units (``to_user`` maps svgelements' pixels to them).

    None if it has no length; InputError if its coordinates are not finite. Each piece starts where
    the one before ends: the commands of a subpath continue from the current point, so any gap
    between pieces (an arc's Béziers, the rounding of transforms) is rounding and is closed here,
    at any scale.
    """
    pieces: list[list[tuple[float, float]]] = []
    is_line: list[bool] = []
    closed = False

    def pt(p: Any) -> tuple[float, float]:
        return (float(p.x), float(p.y))

    for seg in segments:
        if isinstance(seg, se.Move):
            continue
        if isinstance(seg, (se.Line, se.Close)):  # Close is a Line back to the start
            closed = closed or isinstance(seg, se.Close)
            a, b = pt(seg.start), pt(seg.end)
            pieces.append(
                [
                    a,
                    (a[0] + (b[0] - a[0]) / 3, a[1] + (b[1] - a[1]) / 3),
                    (a[0] + 2 * (b[0] - a[0]) / 3, a[1] + 2 * (b[1] - a[1]) / 3),
                    b,
                ]
            )
            is_line.append(True)
        elif isinstance(seg, se.CubicBezier):
            pieces.append([pt(seg.start), pt(seg.control1), pt(seg.control2), pt(seg.end)])
            is_line.append(False)
        elif isinstance(seg, se.QuadraticBezier):  # degree elevation: exact
            (x0, y0), (xc, yc), (x1, y1) = pt(seg.start), pt(seg.control), pt(seg.end)
            pieces.append(
                [
                    (x0, y0),
                    (x0 + 2 * (xc - x0) / 3, y0 + 2 * (yc - y0) / 3),
                    (x1 + 2 * (xc - x1) / 3, y1 + 2 * (yc - y1) / 3),
                    (x1, y1),
                ]
            )
            is_line.append(False)
        elif isinstance(seg, se.Arc):
            for cb in seg.as_cubic_curves():
                pieces.append([pt(cb.start), pt(cb.control1), pt(cb.control2), pt(cb.end)])
                is_line.append(False)
    if not pieces:
        return None
    B = np.array(pieces, dtype=float)
    if np.all(np.isfinite(B)):
        B = B @ to_user[:, :2].T + to_user[:, 2]
    if not np.all(np.isfinite(B)) or float(np.max(np.abs(B))) > 1e150:
        raise InputError(
            f"path_or_text: {element} in {what} has non-finite or overflowing coordinates after its "
            "transforms",
            "path_or_text",
        )
    # Negligible pieces (rounding, a zero-length segment) are dropped, relative to the subpath's size and
    # coordinates (no absolute floor in SVG units); the next piece starts where the last one kept ends.
    size = float(np.max(B.max(axis=(0, 1)) - B.min(axis=(0, 1))))
    keep = np.linalg.norm(B.max(axis=1) - B.min(axis=1), axis=1) > 1e-12 * max(size, float(np.abs(B).max()))
    if not np.any(keep):
        return None
    for k in np.flatnonzero(~keep[1:] & keep[:-1]).tolist():  # k kept, k + 1 dropped: reconnect
        j = k + 1 + int(np.argmax(keep[k + 1 :])) if np.any(keep[k + 1 :]) else None
        if j is not None:
            B[j, :2] += B[k, 3] - B[j, 0]
    B, flags = B[keep], np.array(is_line)[keep]
    gap = B[1:, 0] - B[:-1, 3]
    B[1:, 0] -= gap  # snap each start onto the end before it, its control point along (the tangent kept)
    B[1:, 1] -= gap
    size = float(np.max(B.max(axis=(0, 1)) - B.min(axis=(0, 1))))
    closed = closed or bool(np.linalg.norm(B[-1, 3] - B[0, 0]) <= 1e-9 * size)
    return Subpath(beziers=B, is_line=flags, closed=closed, element=element)


#: a turn above this [rad] (179°) is a cusp: the path reverses on the spot, no fillet can round it
CUSP_ANGLE = math.radians(179.0)


def chain(
    drawing: Drawing,
    subpath: int | None,
    scale: float,
    units: str,
    center: Any,
    closed: bool | None,
    corner_radius: float,
    smoothing: float,
) -> tuple[FloatArray, bool, str]:
    """The Bézier chain [m] of one subpath, whether it is a loop, and how to name it in messages.

    Picks the subpath, scales it (``scale`` metres per ``units``, y turned up), closes it if
    asked, refuses a cusp, centres it, rounds its corners and smooths it, as the keywords of
    ``from_svg`` say. The scaled coordinates must be finite and within ±MAX_COORDINATE metres
    (:data:`vfc_pin.fields._contour_inputs.MAX_COORDINATE`); the message names the element.
    """
    subs = drawing.subpaths
    if subpath is None:
        if len(subs) > 1:
            elements = list(dict.fromkeys(s.element for s in subs))
            shown = ", ".join(elements[:6]) + (" ..." if len(elements) > 6 else "")
            by_id = "" if drawing.picked != "the SVG" else ", or an element with id=..."
            raise InputError(
                f"{drawing.picked} has {len(subs)} subpaths ({shown}): choose one with "
                f"subpath=0 ... {len(subs) - 1}{by_id}",
                "subpath",
            )
        index = 0
    else:
        index = integer(subpath, "subpath", 0, f" ({drawing.picked} has {len(subs)} subpaths)")
        if index >= len(subs):
            raise InputError(
                f"subpath must be in 0 ... {len(subs) - 1} ({drawing.picked} has {len(subs)} subpaths), "
                f"got {subpath!r}",
                "subpath",
            )
    sub = subs[index]
    label = f"path_or_text ({sub.element}" + (f", subpath {index})" if len(subs) > 1 else ")")
    U, is_line = sub.beziers, sub.is_line  # user units
    loop = sub.closed if closed is None else bool(closed)
    if loop and not sub.closed:  # close it with a straight side, as Z would
        U = np.concatenate([U, _spline.lines(np.array([U[-1, 3], U[0, 0]]))])
        is_line = np.r_[is_line, True]
    A = np.array([[scale], [-scale]]) * drawing.to_units(units)  # user units -> m, y up
    B = U @ A[:, :2].T + A[:, 2]
    per = "user unit" if units == "user" else units
    _inputs.bounded(B, f"{label} scaled by scale = {scale:g} m per {per}", "path_or_text")
    ang = _spline.corner_angles(B, loop)
    if np.any(ang > CUSP_ANGLE):
        k = int(np.argmax(ang))
        (x, y), (u, v) = B[k, 3], U[k, 3]
        raise InputError(
            f"{label}: the path reverses on the spot (a cusp: it turns by {np.degrees(ang[k]):.1f}°) "
            f"at ({u:.6g}, {v:.6g}) in the drawing's user units, ({x:.4g}, {y:.4g}) m; a contour is "
            "followed at speed and cannot reverse there, and no fillet rounds a 180° turn. In the drawing, "
            "make the two sides meet at an angle (a V: turn the Bézier handles at that node apart), "
            "which a corner radius then rounds",
            "path_or_text",
        )
    elif not loop and sub.closed:
        raise InputError("closed=False, but this subpath ends where it starts", "closed")
    if center is not None:
        Pts = _spline.bezier_point(B, np.broadcast_to(np.linspace(0, 1, 9), (len(B), 9))).reshape(-1, 2)
        B = B + (vector(center, 2, "center", "(2,) [m]") - 0.5 * (Pts.min(axis=0) + Pts.max(axis=0)))
    R = positive_scalar(corner_radius, "corner_radius", "m", allow_zero=True)
    sharp = ang > _spline.CORNER_ANGLE
    if np.any(sharp) and R == 0.0:
        k = int(np.argmax(ang))
        x, y = B[k, 3]
        raise InputError(
            f"{label} has {int(sharp.sum())} corner(s) (the sharpest turns by "
            f"{np.degrees(ang[k]):.1f}° at ({x:.4g}, {y:.4g}) m): give corner_radius > 0 [m] to round them",
            "corner_radius",
        )
    if np.any(sharp):
        B = _spline.round_corners(B, is_line, loop, R)
    sm = positive_scalar(smoothing, "smoothing", "m", allow_zero=True)
    if sm > 0.0:
        L = float(np.sum(_spline.piece_lengths(B)))
        tr = _spline.build_track(B, loop, 0.0)
        n = max(16, min(5000, int(L / 1e-3)))
        s = np.linspace(0.0, L, n, endpoint=not loop)
        B = _spline.through_points(tr.evaluate(s), loop, sm)
        label = f"{label} (smoothed with smoothing = {sm:g} m)"
    return B, loop, label
