"""Issue #31, the Contour / SVG part: hostile input is a project error naming what the user passed."""

import ast
import math
from pathlib import Path

import numpy as np
import pytest

import vfc_pin
from vfc_pin.exceptions import InputError, NonFiniteError, ShapeError
from vfc_pin.fields import Contour, _svg
from vfc_pin.fields import _contour_inputs as inputs

pytest.importorskip("svgelements")

SQUARE = np.array([(0.2, 0.2), (0.4, 0.2), (0.4, 0.4), (0.2, 0.4)])
WAVE = np.array([(0.2, 0.3), (0.28, 0.4), (0.36, 0.3), (0.44, 0.4)])
HEART = """<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100">
  <g transform="translate(10 5) scale(0.8)">
    <path id="h" d="M 50,32 C 60,12 95,8 95,35 C 95,58 70,72 50,92 C 30,72 5,58 5,35 C 5,8 40,12 50,32 Z"/>
  </g>
</svg>"""


def svg(body, attrs=""):
    return f'<svg xmlns="http://www.w3.org/2000/svg" {attrs}>{body}</svg>'


CIRCLE = svg('<circle cx="20" cy="30" r="50"/>')
LINE = [[[0.0, 0.0], [0.1, 0.0], [0.2, 0.0], [0.3, 0.0]]]  # one straight Bézier piece [m]


# --------------------------------------------------------------------------- yes/no arguments
NOT_FLAGS = ["yes", "no", "True", "", None, 2, -1, 0.5, 1.0, np.array([True]), [True], "0"]


YES_NO_BUILDS = [
    lambda v: Contour.from_points(SQUARE, closed=v),
    lambda v: Contour.from_points(SQUARE, reverse=v),
    lambda v: Contour.from_points(WAVE, closed=False, reverse=v),
    lambda v: Contour.from_svg(CIRCLE, closed=v),
    lambda v: Contour.from_svg(CIRCLE, reverse=v),
    lambda v: Contour(LINE, closed=v),
    lambda v: Contour(LINE, closed=False, reverse=v),
]


@pytest.mark.parametrize("bad", NOT_FLAGS, ids=repr)
@pytest.mark.parametrize(
    ("build", "name"),
    list(
        zip(
            YES_NO_BUILDS,
            ["closed", "reverse", "reverse", "closed", "reverse", "closed", "reverse"],
            strict=True,
        )
    ),
)
def test_yes_no_arguments_are_never_coerced(build, name, bad):
    if bad is None and build is YES_NO_BUILDS[3]:
        pytest.skip("from_svg(closed=None) is the default: closed if the subpath is")
    with pytest.raises(InputError, match=f"{name} must be True or False") as info:
        build(bad)
    assert info.value.argument == name


@pytest.mark.parametrize("yes", [True, 1, np.bool_(True)], ids=repr)
def test_true_false_and_their_numpy_and_integer_forms_still_work(yes):
    ref = Contour.from_points(WAVE, closed=False, reverse=True)
    c = Contour.from_points(WAVE, closed=not yes, reverse=yes)
    assert c.closed is False and np.array_equal(c.beziers, ref.beziers)
    assert Contour.from_svg(CIRCLE, closed=yes).closed is True


# --------------------------------------------------------------------------- text where a number belongs
@pytest.mark.parametrize(
    ("build", "name"),
    [
        (lambda: Contour.from_points([("0", "0"), ("1", "0"), ("1", "1")]), "points"),
        (lambda: Contour.from_points([(0, 0), (1, 0), (1, "1.5")]), "points"),
        (lambda: Contour.from_points([(0, 0), (1, 0), (1, 1j)]), "points"),
        (lambda: Contour.from_points([(0, 0), (1, 0), (1, None)]), "points"),
        (lambda: Contour.from_points(SQUARE, corner_radius="0.01"), "corner_radius"),
        (lambda: Contour.from_points(SQUARE, smoothing="0"), "smoothing"),
        (lambda: Contour.from_points(SQUARE, speed="0.05"), "speed"),
        (lambda: Contour.from_points(SQUARE, k0="0.1"), "k0"),
        (lambda: Contour.from_points(SQUARE, gain=b"5"), "gain"),
        (lambda: Contour.from_points(SQUARE, decay=None), "decay"),
        (lambda: Contour.from_points(WAVE, closed=False, stop_distance="0.01"), "stop_distance"),
        (lambda: Contour.from_points(SQUARE, plane=(("0", 0, 0), (0, 0, 1))), "plane origin"),
        (lambda: Contour([[["0", "0"], [1, 0], [2, 0], [3, 0]]], closed=False), "beziers"),
        (lambda: Contour.from_svg(CIRCLE, scale="0.001"), "scale"),
        (lambda: Contour.from_svg(CIRCLE, subpath="0"), "subpath"),
        (lambda: Contour.from_svg(CIRCLE, subpath=0.5), "subpath"),
        (lambda: Contour.from_svg(CIRCLE, subpath=True), "subpath"),
        (lambda: Contour.from_svg(CIRCLE, subpath=-1), "subpath"),
        (lambda: Contour.from_svg(CIRCLE, center=("0", "0")), "center"),
        (lambda: Contour.from_svg(CIRCLE, corner_radius="1"), "corner_radius"),
    ],
)
def test_text_or_none_where_a_number_belongs_is_refused(build, name):
    with pytest.raises(InputError, match=name) as info:
        build()
    assert info.value.argument == name


# --------------------------------------------------------------------------- SVG lengths <= 0
@pytest.mark.parametrize(
    ("element", "attribute"),
    [
        ('<circle id="c1" r="-5"/>', "r"),
        ('<circle id="dot" cx="3" r="0"/>', "r"),
        ('<circle id="mm" r="-0.5mm"/>', "r"),
        ('<ellipse id="e" rx="-5" ry="3"/>', "rx"),
        ('<ellipse id="e" rx="5" ry="0"/>', "ry"),
        ('<rect id="box" width="-10" height="5"/>', "width"),
        ('<rect id="box" width="10" height="0"/>', "height"),
        ('<rect id="box" width="10" height="5" rx="-2"/>', "rx"),
        ('<circle id="t" r="five"/>', "r"),
    ],
)
def test_zero_or_negative_svg_radii_and_sizes_name_the_element_and_attribute(element, attribute):
    ident = element.split('id="')[1].split('"')[0]
    with pytest.raises(InputError, match=rf"<\w+ id='{ident}'>.*{attribute}=") as info:
        Contour.from_svg(svg(element), corner_radius=0.001)
    assert info.value.argument == "path_or_text"


def test_an_element_without_an_id_is_named_by_its_line():
    with pytest.raises(InputError, match=r"<ellipse> \(line 3\).*ry='-1'"):
        Contour.from_svg(svg('\n<g>\n<ellipse rx="2" ry="-1"/></g>'))


def test_a_rect_with_square_corners_still_reads():
    c = Contour.from_svg(svg('<rect width="40" height="20" rx="0"/>'), corner_radius=0.002)
    assert c.length == pytest.approx(0.12 - (8 - 2 * math.pi) * 0.002, rel=1e-6)


# --------------------------------------------------------------------------- SVG overflow, NaN, nesting
@pytest.mark.parametrize(
    ("body", "match"),
    [
        ('<path id="p" d="M 0 0 L 1e300 0 L 1e300 1e300 Z"/>', r"<path id='p'>.*d=.*1e300"),
        ('<path id="p" d="M 0 0 L 1e16 0 L 0 5 Z"/>', r"<path id='p'>.*beyond"),
        ('<path id="p" d="M 0 0 L inf 0 L 0 5 Z"/>', r"<path id='p'>.*not a finite number"),
        ('<circle id="c" cx="1e400" r="5"/>', r"<circle id='c'>.*cx="),
        ('<circle id="c" r="5" transform="matrix(nan 0 0 1 0 0)"/>', r"<circle id='c'>.*transform="),
        ('<circle id="c" r="5" transform="rotate(NaN)"/>', r"<circle id='c'>.*transform="),
        ('<circle id="c" r="5" transform="translate(Infinity, 0)"/>', r"<circle id='c'>.*transform="),
        ('<circle id="c" r="5" transform="matrix(1 0 0 1 0)"/>', r"matrix\(\) with 5 numbers, expected 6"),
        ('<circle id="c" r="5" transform="rotate(30 1)"/>', r"rotate\(\) with 2 numbers, expected 1 or 3"),
        ('<circle id="c" r="5" transform="twist(3)"/>', r"not a list of transforms"),
        ('<g transform="scale(1e15)"><circle id="c" cx="1e15" r="1e14"/></g>', r"<circle id='c'>.* m"),
        ('<polygon id="far" points="0,0 1e12,0 1e12,1e12"/>', r"<polygon id='far'>.*scale"),
    ],
)
def test_overflowing_or_non_finite_svg_geometry_names_the_element(body, match):
    with pytest.raises(InputError, match=match) as info:
        Contour.from_svg(svg(body), corner_radius=0.001)
    assert info.value.argument == "path_or_text"


def test_nested_scales_that_overflow_are_an_input_error():
    body = '<g transform="scale(1e15)">' * 25 + '<circle id="c" r="5"/>' + "</g>" * 25
    with pytest.raises(InputError, match="path_or_text") as info:
        Contour.from_svg(svg(body))
    assert not isinstance(info.value.__cause__, RecursionError)


@pytest.mark.parametrize("depth", [_svg.MAX_DEPTH, 1000, 10_000])
@pytest.mark.parametrize("tag", ["g", "svg"])
def test_nesting_beyond_the_stated_depth_is_refused_before_svgelements_recurses(tag, depth):
    body = f"<{tag}>" * depth + '<circle r="5"/>' + f"</{tag}>" * depth
    with pytest.raises(InputError, match=f"deeper than {_svg.MAX_DEPTH} levels") as info:
        Contour.from_svg(svg(body))
    assert info.value.__cause__ is None and info.value.argument == "path_or_text"


def test_nesting_up_to_the_stated_depth_reads():
    n = _svg.MAX_DEPTH - 2  # the <svg> root and the <circle> are levels too
    c = Contour.from_svg(svg("<g>" * n + '<circle r="5"/>' + "</g>" * n))
    assert c.length == pytest.approx(2 * math.pi * 0.005, rel=1e-5)


LAUGHS = """<?xml version="1.0"?>
<!DOCTYPE svg [
  <!ENTITY a "aaaaaaaaaa">
  <!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">
]>
<svg xmlns="http://www.w3.org/2000/svg"><text>&b;</text><circle r="5"/></svg>"""
EXTERNAL = """<?xml version="1.0"?>
<!DOCTYPE svg [<!ENTITY x SYSTEM "file:///etc/passwd">]>
<svg xmlns="http://www.w3.org/2000/svg"><text>&x;</text><circle r="5"/></svg>"""


@pytest.mark.parametrize("text", [LAUGHS, EXTERNAL], ids=["internal", "external"])
def test_entity_declarations_are_refused(text):
    with pytest.raises(InputError, match="entity"):
        Contour.from_svg(text)


def test_a_plain_doctype_still_reads(tmp_path):
    text = (
        '<?xml version="1.0"?>\n<!DOCTYPE svg PUBLIC "-//W3C//DTD SVG 1.1//EN" '
        '"http://www.w3.org/Graphics/SVG/1.1/DTD/svg11.dtd">\n' + CIRCLE
    )
    f = tmp_path / "circle.svg"
    f.write_text(text)
    assert Contour.from_svg(f).length == pytest.approx(Contour.from_svg(CIRCLE).length)
    assert Contour.from_svg(text.encode()).length == pytest.approx(Contour.from_svg(CIRCLE).length)


def test_what_svgelements_itself_trips_on_is_an_input_error(monkeypatch):
    import svgelements

    def broken(*args, **kw):
        raise IndexError("tuple index out of range")

    monkeypatch.setattr(svgelements.SVG, "parse", broken)
    with pytest.raises(InputError, match="svgelements could not read the SVG text") as info:
        Contour.from_svg(CIRCLE)
    assert isinstance(info.value.__cause__, IndexError)


# --------------------------------------------------------------------------- no assert on user input
CONTOUR_MODULES = [
    "contour.py",
    "_svg.py",
    "_contour_inputs.py",
    "_spline.py",
    "_closest_point.py",
    "_trace.py",
]


@pytest.mark.parametrize("module", CONTOUR_MODULES)
def test_the_contour_modules_hold_no_assert(module):
    path = Path(vfc_pin.__file__).parent / "fields" / module
    tree = ast.parse(path.read_text())
    assert not [n.lineno for n in ast.walk(tree) if isinstance(n, ast.Assert)]


@pytest.mark.parametrize(
    ("y", "err", "match"),
    [
        ([np.nan, 0.3], NonFiniteError, "y contains NaN"),
        ([0.3, np.inf], NonFiniteError, "y contains NaN"),
        ([-np.inf, np.nan], NonFiniteError, "y contains NaN"),
        ([1e200, 0.0], InputError, "too far from the contour"),
    ],
)
def test_a_non_finite_or_absurd_position_is_an_error_not_an_assert(y, err, match):
    c = Contour.from_points(SQUARE, corner_radius=0.03)
    for warm in (False, True):
        if warm:
            c.velocity_and_jacobian(np.array([0.3, 0.19]))
        with pytest.raises(err, match=match) as info:
            c.velocity_and_jacobian(np.array(y))
        assert info.value.argument == "y"
    nu, _ = c.velocity_and_jacobian(np.array([0.3, 0.19]))  # the field still works after
    assert np.all(np.isfinite(nu))


# --------------------------------------------------------------------------- tolerances and names
@pytest.mark.parametrize("smoothing", [1e6, 1e3, 1.0])
@pytest.mark.parametrize("size", [1e-3, 0.2, 50.0])
def test_a_smoothing_that_collapses_the_curve_names_smoothing(smoothing, size):
    th = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    P = size * np.column_stack([np.cos(th), np.sin(th)])
    with pytest.raises(InputError, match="smoothing") as info:
        Contour.from_points(P, smoothing=smoothing * size)
    assert info.value.argument == "smoothing" and "beziers" not in str(info.value)


@pytest.mark.parametrize("scale", [1e-7, 1e-5, 1e-3, 0.0015, 1.0, 1e3])
def test_the_heart_reads_at_every_scale(scale):
    c = Contour.from_svg(HEART, scale=scale, corner_radius=10 * scale, center=(0, 0))
    assert c.length / scale == pytest.approx(206.6934250383, rel=1e-8)


def test_gaps_are_measured_relative_to_the_curve():
    for size in (1e-6, 1.0, 1e5):
        B = size * np.array([[[0, 0], [1, 0], [2, 0], [3, 0]], [[3, 0], [3, 1], [3, 2], [3, 3]]], dtype=float)
        B[1, 0, 1] += 1e-7 * size  # a gap of rounding size, relative to the curve: closed
        B2 = inputs.check_beziers(B, closed=False)
        assert np.array_equal(B2[1, 0], B2[0, 3])
        B[1, 0, 1] += 1e-3 * size  # a real gap: an error naming beziers (what the user passed)
        with pytest.raises(InputError, match="piece 1 does not start where piece 0 ends") as info:
            Contour(B, closed=False)
        assert info.value.argument == "beziers"


@pytest.mark.parametrize(
    ("body", "match"),
    [
        (
            '<polygon id="bow" points="0,0 40,40 40,0 0,40"/>',
            r"path_or_text \(<polygon id='bow'>\).*crosses itself",
        ),
        ('<path id="z" d="M 0 0 L 40 0 L 80 0"/>', r"path_or_text \(<path id='z'>\).*turns back|180"),
    ],
)
def test_svg_geometry_errors_name_path_or_text_and_the_element(body, match):
    with pytest.raises(InputError, match=match) as info:
        Contour.from_svg(svg(body), corner_radius=0.001, closed=True)
    assert info.value.argument in ("path_or_text", "corner_radius")


def test_a_zero_length_segment_inside_a_path_is_dropped_without_a_gap():
    for scale in (1e-6, 1e-3, 1.0):
        d = "M 0 0 C 10 -10 30 -10 40 0 l 1e-14 0 C 30 10 10 10 0 0 Z"
        c = Contour.from_svg(svg(f'<path d="{d}"/>'), scale=scale, corner_radius=scale)
        assert c.length > 0


@pytest.mark.parametrize(
    ("points", "err", "match"),
    [
        ([[0, 0], [1, 0, 2], [1, 1]], InputError, "points must be an array"),
        ([[0, 0], [1, 0], [1]], InputError, "points must be an array"),
        ([[0.1, 0.2]], InputError, "at least 3 points, got 1"),
        ([], ShapeError, "points"),
        (0.3, ShapeError, "points"),
        ([[0.1, 0.2]] * 6, InputError, "all 6 points are the same point"),
        ([[0.1, 0.2, 0.3]] * 2, InputError, "all 2 points are the same point"),
        ([[0, 0], [np.nan, 1], [1, 1]], NonFiniteError, r"points\[1\]"),
        ([[0, 0], [1, -np.inf], [1, 1]], NonFiniteError, r"points\[1\]"),
        ([[0, 0], [1e300, 0], [1, 1e300]], InputError, "coordinate of 1e\\+300 m"),
        ([[0, 0], [1e7, 0], [1, 1e7]], InputError, "at most 1e\\+06 m"),
        (np.zeros((inputs.MAX_POINTS + 1, 2)), InputError, f"at most {inputs.MAX_POINTS}"),
        (np.zeros((5, 2, 2)), ShapeError, "points"),
    ],
)
def test_points_of_the_wrong_shape_or_size(points, err, match):
    with pytest.raises(err, match=match) as info:
        Contour.from_points(points)
    assert info.value.argument == "points"


def test_open_paths_of_equal_points_name_them():
    with pytest.raises(InputError, match="all 3 points are the same point"):
        Contour.from_points([[0.5, 0.5]] * 3, closed=False)


# --------------------------------------------------------------------------- speed callables
@pytest.mark.parametrize(
    ("speed", "err", "match"),
    [
        (lambda s: np.full_like(s, np.nan), InputError, "speed must be finite and > 0"),
        (lambda s: -0.05 + 0 * s, InputError, r"speed\(0\) = -0.05"),
        (lambda s: 0.0 * s, InputError, "speed must be finite and > 0"),
        (lambda s: np.inf, InputError, "speed must be finite and > 0"),
        (lambda s: np.ones((len(s), 2)), ShapeError, "speed"),
        (lambda s: np.ones(len(s) - 1), ShapeError, "speed"),
        (lambda s: "fast", InputError, "got the text 'fast'"),
        (lambda s: ["0.05"] * len(s), InputError, "speed must be a number"),
        (lambda s: None, InputError, "got None"),
        (lambda s: 0.05 + 0j * s, InputError, "complex"),
        (lambda s: math.nan + math.sin(s), InputError, "speed must be finite and > 0"),  # per float
        (lambda s: str(math.sin(s)), InputError, "got the text"),  # per float, text
        (lambda s: [math.sin(s), 1.0], InputError, "returned shape"),  # per float, two values
    ],
)
def test_a_bad_speed_callable_names_speed(speed, err, match):
    for build in (
        lambda: Contour.from_points(SQUARE, speed=speed),
        lambda: Contour.from_points(WAVE, closed=False, speed=speed),
        lambda: Contour.from_points(SQUARE).with_speed(speed),
    ):
        with pytest.raises(err, match=match) as info:
            build()
        assert info.value.argument == "speed"


def test_a_speed_callables_own_exception_propagates():
    def speed(s):
        raise ZeroDivisionError("user bug")

    with pytest.raises(ZeroDivisionError, match="user bug"):
        Contour.from_points(SQUARE, speed=speed)


def test_good_speed_callables_still_work():
    c = Contour.from_points(WAVE, closed=False, speed=lambda s: 0.04 + 0.01 * math.sin(s))  # per float
    d = Contour.from_points(WAVE, closed=False, speed=lambda s: 0.04 + 0.01 * np.sin(s))  # vectorised
    u = np.linspace(0, c.length, 7)
    assert np.allclose(c.speed_profile(u), d.speed_profile(u))
    assert np.allclose(Contour.from_points(SQUARE, speed=lambda s: 0.05).speed_profile(u), 0.05)
