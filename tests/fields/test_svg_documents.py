"""Issue #27: SVG files as drawing programs save them (Inkscape mm pages, Illustrator px exports).

The documents are written in the style of each program's export (namespaces, layers with transforms,
relative path commands, CSS classes, ``<polygon>``) and read from files in tmp_path.
"""

import math

import numpy as np
import pytest

from vfc_pin.exceptions import InputError
from vfc_pin.fields import Contour

pytest.importorskip("svgelements")

INKSCAPE = """<?xml version="1.0" encoding="UTF-8" standalone="no"?>
<!-- Created with Inkscape (http://www.inkscape.org/) -->
<svg
   width="210mm"
   height="297mm"
   viewBox="0 0 210 297"
   version="1.1"
   id="svg5"
   inkscape:version="1.2.2 (b0a8486541, 2022-12-01)"
   sodipodi:docname="shapes.svg"
   xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape"
   xmlns:sodipodi="http://sodipodi.sourceforge.net/DTD/sodipodi-0.dtd"
   xmlns="http://www.w3.org/2000/svg"
   xmlns:svg="http://www.w3.org/2000/svg">
  <sodipodi:namedview
     id="namedview7"
     pagecolor="#ffffff"
     bordercolor="#000000"
     borderopacity="0.25"
     inkscape:showpageshadow="2"
     inkscape:pageopacity="0.0"
     inkscape:document-units="mm"
     inkscape:zoom="0.73"
     inkscape:cx="396.57"
     inkscape:cy="561.64"
     inkscape:window-width="1920"
     inkscape:window-height="1011"
     inkscape:current-layer="layer1" />
  <defs
     id="defs2" />
  <g
     inkscape:label="Layer 1"
     inkscape:groupmode="layer"
     id="layer1"
     transform="translate(-12.5,-30)">
    <rect
       style="fill:none;stroke:#000000;stroke-width:0.264583"
       id="square"
       width="50"
       height="50"
       x="32.5"
       y="60" />
    <rect
       style="fill:none;stroke:#000000;stroke-width:0.264583"
       id="rounded"
       width="60"
       height="40"
       x="110"
       y="60"
       rx="8"
       ry="8" />
    <circle
       style="fill:none;stroke:#000000;stroke-width:0.264583"
       id="circle"
       cx="60"
       cy="160"
       r="25" />
    <ellipse
       style="fill:none;stroke:#000000;stroke-width:0.264583"
       id="ellipse"
       cx="140"
       cy="160"
       rx="30"
       ry="15" />
    <path
       style="fill:none;stroke:#000000;stroke-width:0.264583"
       d="m 40,220 c 10,-15 40,-15 50,0 c 10,15 -40,30 -50,0 z"
       id="blob"
       sodipodi:nodetypes="ccc" />
    <path
       style="fill:none;stroke:#000000;stroke-width:0.264583"
       d="m 120,230 a 15,15 0 0 1 30,0 a 15,15 0 0 1 -30,0 z"
       id="arcs" />
    <g
       id="turned"
       transform="rotate(30,150,250)">
      <rect
         style="fill:none;stroke:#000000;stroke-width:0.264583"
         id="small"
         width="20"
         height="10"
         x="140"
         y="245" />
    </g>
  </g>
</svg>
"""
ILLUSTRATOR = """<?xml version="1.0" encoding="utf-8"?>
<!-- Generator: Adobe Illustrator 27.5.0, SVG Export Plug-In . SVG Version: 6.00 Build 0)  -->
<svg version="1.1" id="Layer_1" xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink"
\t x="0px" y="0px" width="400px" height="400px" viewBox="0 0 200 200"
\t style="enable-background:new 0 0 200 200;" xml:space="preserve">
<style type="text/css">
\t.st0{fill:none;stroke:#1D1D1B;stroke-miterlimit:10;}
\t.st1{display:none;}
</style>
<polygon id="triangle" class="st0" points="100,20 180,160 20,160 "/>
<path class="st1" d="M0,0h10v10H0z"/>
<g id="badge">
\t<circle class="st0" cx="100" cy="100" r="40"/>
</g>
</svg>
"""

#: the heart of two arcs: at (50, 30) the left lobe arrives heading down and the right one leaves heading up
HEART_CUSP = (
    '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100"><path id="heart" '
    'd="M 10,30 A 20,20 0,0,1 50,30 A 20,20 0,0,1 90,30 Q 90,60 50,90 Q 10,60 10,30 z"/></svg>'
)
#: the same heart with larger lobes, which meet at a V (a corner a radius rounds) instead of a cusp
HEART_V = HEART_CUSP.replace("A 20,20", "A 22,22")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """The two exports as files."""
    d = tmp_path_factory.mktemp("svg")
    (d / "inkscape.svg").write_text(INKSCAPE, encoding="utf-8")
    (d / "illustrator.svg").write_text(ILLUSTRATOR, encoding="utf-8")
    return d


def extent(c):
    """(min corner, size) of the contour's points [m]."""
    P = c.curve_points(4000)
    return P.min(axis=0), P.max(axis=0) - P.min(axis=0)


@pytest.mark.parametrize(("units", "scale"), [("user", 0.001), ("m", 1.0), ("px", 0.0254 / 96)])
def test_an_mm_page_gives_the_drawn_size_in_metres(files, units, scale):
    # a 50 mm square on an A4 mm page, in a layer translated by (-12.5, -30) mm: (20..70, 30..80) mm
    c = Contour.from_svg(files / "inkscape.svg", scale, id="square", units=units, corner_radius=1e-3)
    lo, size = extent(c)
    assert size == pytest.approx([0.05, 0.05], abs=1e-5)  # rounding keeps a rectangle's extent
    assert lo == pytest.approx([0.02, -0.08], abs=1e-5)  # y turned up


def test_scale_is_metres_per_user_unit_on_an_mm_page(files):
    c = Contour.from_svg(files / "inkscape.svg", scale=0.004, id="square", corner_radius=1e-3)
    assert extent(c)[1] == pytest.approx([0.2, 0.2], abs=1e-4)  # not 0.76 m (96-dpi pixels)


@pytest.mark.parametrize(
    ("ident", "length", "size"),
    [
        ("rounded", 2 * (60 + 40) - 8 * 8 + 2 * math.pi * 8, (60, 40)),  # <rect rx ry>
        ("circle", 2 * math.pi * 25, (50, 50)),
        ("ellipse", None, (60, 30)),
        ("arcs", 2 * math.pi * 15, (30, 30)),  # two relative arcs a ... a ... z
    ],
)
def test_inkscape_shapes_have_their_drawn_length_and_size(files, ident, length, size):
    c = Contour.from_svg(files / "inkscape.svg", scale=0.001, id=ident)  # smooth: no corner radius needed
    if length is None:  # the ellipse's perimeter, by quadrature
        th = np.linspace(0, 2 * np.pi, 200_001)
        length = float(np.sum(np.hypot(np.diff(30 * np.cos(th)), np.diff(15 * np.sin(th)))))
    assert c.closed and c.length == pytest.approx(1e-3 * length, rel=1e-5)
    assert extent(c)[1] == pytest.approx(1e-3 * np.array(size), abs=2e-5)


def test_relative_commands_read_as_their_absolute_twin(files):
    rel = Contour.from_svg(files / "inkscape.svg", id="blob", corner_radius=0.001)
    twin = INKSCAPE.replace(
        "m 40,220 c 10,-15 40,-15 50,0 c 10,15 -40,30 -50,0 z",
        "M 40,220 C 50,205 80,205 90,220 C 100,235 50,250 40,220 Z",
    )
    assert twin != INKSCAPE
    ab = Contour.from_svg(twin, id="blob", corner_radius=0.001)
    assert rel.length == pytest.approx(ab.length, rel=1e-12)
    assert np.allclose(rel.curve_points(50), ab.curve_points(50), atol=1e-12)


def test_a_group_transform_turns_what_is_in_it(files):
    # a 20 x 10 rect in <g id="turned" transform="rotate(30, ...)">, picked by the group's id
    c = Contour.from_svg(files / "inkscape.svg", id="turned", corner_radius=1e-3)
    th, r = math.radians(30), 1.0  # the corners rounded by 1 mm: a 18 x 8 rect turned, grown by r
    w, h = 20 - 2 * r, 10 - 2 * r
    expect = 1e-3 * np.array([w * math.cos(th) + h * math.sin(th), w * math.sin(th) + h * math.cos(th)])
    assert extent(c)[1] == pytest.approx(expect + 2e-3 * r, abs=1e-5)
    straight = Contour.from_svg(files / "inkscape.svg", id="small", corner_radius=1e-3)
    assert straight.length == pytest.approx(c.length, rel=1e-9)


def test_illustrator_px_export_with_a_viewbox_style_classes_and_a_polygon(files):
    f = files / "illustrator.svg"
    # width="400px" on viewBox 200: a user unit is 2 px; the triangle spans 160 x 140 user units
    tri = Contour.from_svg(f, scale=0.001, id="triangle", corner_radius=0.002)
    assert extent(tri)[1] == pytest.approx([0.16, 0.14], abs=5e-3)  # its tips rounded by 2 mm
    tri_px = Contour.from_svg(f, scale=0.001, id="triangle", units="px", corner_radius=0.004)
    assert extent(tri_px)[1] == pytest.approx(2 * extent(tri)[1], abs=1e-5)  # the same shape, twice the size
    badge = Contour.from_svg(f, scale=0.001, id="badge")  # the circle in <g id="badge">
    assert badge.length == pytest.approx(2 * math.pi * 0.04, rel=1e-5)
    # the class st1 hides a path (display:none): two subpaths are left, the triangle and the circle
    with pytest.raises(InputError, match="has 2 subpaths") as info:
        Contour.from_svg(f)
    assert info.value.argument == "subpath" and "id=" in str(info.value)
    assert Contour.from_svg(f, subpath=1).length == pytest.approx(badge.length, rel=1e-12)


def test_an_unknown_id_lists_the_ids(files):
    with pytest.raises(
        InputError, match="no path, shape or group with id='nope'.*'badge', 'triangle'"
    ) as info:
        Contour.from_svg(files / "illustrator.svg", id="nope")
    assert info.value.argument == "id"
    with pytest.raises(InputError, match="id must be a str"):
        Contour.from_svg(files / "illustrator.svg", id=3)


def test_units_must_be_one_of_the_named_ones(files):
    with pytest.raises(InputError, match="units must be 'user', 'px'") as info:
        Contour.from_svg(files / "illustrator.svg", id="badge", units="furlong")
    assert info.value.argument == "units"


@pytest.mark.parametrize("scale", [1e-6, 1e-3, 1.0])
@pytest.mark.parametrize("corner_radius", [0.0, 0.003])
def test_a_heart_with_a_cusp_is_refused_naming_only_what_the_user_passed(scale, corner_radius):
    with pytest.raises(InputError, match=r"cusp.*at \(50, 30\) in the drawing's user units") as info:
        Contour.from_svg(HEART_CUSP, scale=scale, corner_radius=corner_radius * scale)
    msg = str(info.value)
    assert info.value.argument == "path_or_text" and msg.startswith("path_or_text (<path id='heart'>)")
    assert (
        "beziers" not in msg and "corner_radius" not in msg and "make the two sides meet at an angle" in msg
    )


def test_the_heart_without_its_cusp_reads_at_every_scale():
    # the joins of its arcs' Béziers and fillets are tolerated relative to the drawing, not in metres
    ref = Contour.from_svg(HEART_V, scale=1.0, corner_radius=3.0)
    for scale in (1e-7, 1e-3, 1e3):
        c = Contour.from_svg(HEART_V, scale=scale, corner_radius=3 * scale)
        assert c.closed and c.length / scale == pytest.approx(ref.length, rel=1e-9)


def test_a_small_subpath_that_ends_at_its_start_to_the_drawings_rounding_is_closed():
    # a 1-unit loop that misses its start by 1e-7 units, on a 1000-unit drawing: 1e-10 of the drawing
    loop = "M 0,0 C 0.5,-0.5 1,0 1,0.5 C 1,1 0.5,1.2 0,1 C -0.5,0.8 -0.5,0.5 1e-7,0"
    doc = (
        f'<svg xmlns="http://www.w3.org/2000/svg"><path id="dot" d="{loop}"/>'
        '<rect width="1000" height="10"/></svg>'
    )
    c = Contour.from_svg(doc, scale=0.01, subpath=0, corner_radius=1e-4)
    assert c.closed
    alone = f'<svg xmlns="http://www.w3.org/2000/svg"><path d="{loop}"/></svg>'
    assert not Contour.from_svg(alone, scale=0.01, closed=None).closed  # 1e-7 of itself: left open
