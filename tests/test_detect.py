"""detect_joints on the CAD library: seam counts, lengths, kinds, normals against the generating dimensions.

Every expected value is computed here from the dimensions in workpieces/cad/make_library.py (mm), never
taken from the code's output. Polygonal circles (tessellation chord 0.01 mm) are slightly shorter than
the true curves: lengths of curved seams are compared with a relative tolerance of 1e-3.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import trimesh

from pipeline.cell.cad import CadBody, load_cad
from pipeline.errors import SpecError
from pipeline.seams.detect import DetectedSeam, detect_joints

LIB = Path(__file__).resolve().parent.parent / "workpieces" / "cad"
MM = 1e-3


def seams_of(part: str, **kw) -> tuple[DetectedSeam, ...]:
    return detect_joints(load_cad(LIB / f"{part}.step"), **kw)


def fused(part: str, **kw) -> tuple[DetectedSeam, ...]:
    return detect_joints(load_cad(LIB / f"{part}_fused.stl", units="mm"), **kw)


def lengths_mm(seams) -> list[float]:
    return sorted(s.length / MM for s in seams)


def saddle_length(R: float, r: float, n: int = 200_001) -> float:
    """Arc length of the intersection of x^2 + z^2... : branch (r cos p, r sin p, sqrt(R^2 - r^2 sin^2 p))."""
    p = np.linspace(0.0, 2 * np.pi, n)
    dx, dy = -r * np.sin(p), r * np.cos(p)
    y = r * np.sin(p)
    dz = -y * dy / np.sqrt(R**2 - y**2)
    speed = np.sqrt(dx**2 + dy**2 + dz**2)
    return float(np.sum(0.5 * (speed[1:] + speed[:-1]) * np.diff(p)))


def test_saddle_oracle_is_the_tee_value():
    assert saddle_length(60.0, 30.0) == pytest.approx(191.83, abs=0.005)


# ---- T-joint ----------------------------------------------------------------------------------------


def test_tjoint_two_fillets_along_the_stem():
    s = seams_of("tjoint")
    assert [x.name for x in s] == ["base_stem_1", "base_stem_2"]
    assert lengths_mm(s) == pytest.approx([300.0, 300.0], abs=1e-3)
    for x in s:
        assert x.kind == "fillet" and x.source == "contact" and x.bodies == ("base", "stem")
        assert not x.closed
        np.testing.assert_allclose(x.points[:, 2], 10 * MM, atol=1e-7)  # on the base's top face
        np.testing.assert_allclose(np.abs(x.points[:, 1]), 5 * MM, atol=1e-7)  # on a stem side
        side = np.sign(x.points[0, 1])
        np.testing.assert_allclose(x.normals_a, np.tile([0, 0, 1], (len(x.points), 1)), atol=1e-6)
        np.testing.assert_allclose(x.normals_b, np.tile([0, side, 0], (len(x.points), 1)), atol=1e-6)
        # nominal torch axis bisects the 90 deg corner: 45 deg work angle, pointing into the joint
        np.testing.assert_allclose(
            x.torch_axes, np.tile([0, -side, -1], (len(x.points), 1)) / math.sqrt(2), atol=1e-6
        )
        np.testing.assert_allclose(x.opening_angles, np.pi / 2, atol=1e-6)
        # open seams start at the end with the larger x
        assert x.points[0, 0] == pytest.approx(0.3) and x.points[-1, 0] == pytest.approx(0.0)


# ---- lap (cross lap) ---------------------------------------------------------------------------------


def test_cross_lap_four_fillets_two_on_top_two_underneath():
    s = seams_of("lap")
    assert len(s) == 4
    assert lengths_mm(s) == pytest.approx([100.0] * 4, abs=1e-3)
    assert {x.kind for x in s} == {"fillet"}
    up = [x for x in s if x.torch_axes[0, 2] < 0]  # torch pointing down: welded from above
    down = [x for x in s if x.torch_axes[0, 2] > 0]
    assert len(up) == 2 and len(down) == 2
    for x in s:  # split from each other where the torch would flip sides, at 90 deg corners
        assert x.end_angles == pytest.approx((np.pi / 2, np.pi / 2), abs=1e-6)
    # with a large flip_angle the four fillets join into one loop around the contact patch
    loop = seams_of("lap", flip_angle=math.radians(179))
    assert len(loop) == 1 and loop[0].closed
    assert loop[0].length == pytest.approx(0.4, abs=1e-6)


# ---- cube on a plate ---------------------------------------------------------------------------------


def test_cube_on_plate_one_closed_square():
    (x,) = seams_of("cube_plate")
    assert x.closed and x.kind == "fillet" and x.source == "contact" and x.bodies == ("plate", "cube")
    assert x.length == pytest.approx(4 * 60 * MM, abs=1e-6)
    assert x.corner_angles == pytest.approx([np.pi / 2] * 4, abs=1e-6)
    # every point on the plate's top face and on the cube's side faces
    np.testing.assert_allclose(x.points[:, 2], 10 * MM, atol=1e-6)
    np.testing.assert_allclose(np.max(np.abs(x.points[:, :2]), axis=1), 30 * MM, atol=1e-6)
    part = load_cad(LIB / "cube_plate.step")
    for b in part.bodies:
        mesh = trimesh.Trimesh(b.vertices, b.faces)
        _, d, _ = trimesh.proximity.closest_point(mesh, x.points)
        assert d.max() < 1e-6
    # loops start at the point of largest (x, y, z) and run counter-clockwise about +z
    assert x.points[0] == pytest.approx([0.03, 0.03, 0.01], abs=1e-7)
    area_z = 0.5 * np.sum(np.cross(x.points, np.roll(x.points, -1, axis=0))[:, 2])
    assert area_z > 0


def test_corner_angle_splits_when_asked():
    s = seams_of("cube_plate", corner_angle=math.radians(100))
    assert len(s) == 4 and not any(x.closed for x in s)
    assert lengths_mm(s) == pytest.approx([60.0] * 4, abs=1e-3)


# ---- tube on a plate -----------------------------------------------------------------------------


def test_tube_on_plate_outer_and_bore_circles():
    s = seams_of("tube_plate")
    assert len(s) == 2 and all(x.closed and x.kind == "fillet" for x in s)
    assert lengths_mm(s) == pytest.approx([2 * np.pi * 26, 2 * np.pi * 30], rel=1e-3)
    outer = max(s, key=lambda x: x.length)
    np.testing.assert_allclose(np.hypot(outer.points[:, 0], outer.points[:, 1]), 30 * MM, atol=1e-5)
    assert outer.corner_angles == ()


# ---- pipe tee ----------------------------------------------------------------------------------------


def test_tee_saddle_length_and_points_on_both_pipes():
    (x,) = seams_of("tee")
    assert x.kind == "saddle" and x.source == "intersection" and x.bodies == ("main", "branch")
    assert x.closed
    assert x.length / MM == pytest.approx(saddle_length(60.0, 30.0), rel=1e-3)
    P = x.points / MM
    # within the tessellation tolerance (0.01 mm chord, float32 GLB) of both analytic cylinders
    assert np.abs(np.hypot(P[:, 0], P[:, 1]) - 30).max() < 0.02
    assert np.abs(np.hypot(P[:, 1], P[:, 2] - 70) - 60).max() < 0.02
    # the normals are the analytic cylinder normals, within the facet angle (~2 deg)
    n_main = np.c_[np.zeros(len(P)), P[:, 1], P[:, 2] - 70]
    n_main /= np.linalg.norm(n_main, axis=1, keepdims=True)
    assert np.degrees(np.arccos(np.clip(np.sum(n_main * x.normals_a, 1), -1, 1))).max() < 3
    n_br = np.c_[P[:, 0], P[:, 1], np.zeros(len(P))]
    n_br /= np.linalg.norm(n_br, axis=1, keepdims=True)
    assert np.degrees(np.arccos(np.clip(np.sum(n_br * x.normals_b, 1), -1, 1))).max() < 3


# ---- bracket, girder, frame corner ------------------------------------------------------------------


def test_bracket_with_gussets():
    s = seams_of("bracket")
    by = {}
    for x in s:
        by.setdefault(x.bodies, []).append(x.length / MM)
    # upright on the base: the back line (150, ends flush with the base's sides: no end seam) and the
    # front line cut by the two gussets (thickness 8 at y = +-40): 31 + 72 + 31
    assert sorted(by[("base", "upright")]) == pytest.approx([31, 31, 72, 150], abs=1e-3)
    # each gusset: both sides (leg 80) joined across its toe (thickness 8) at square corners
    for g in ("gusset_left", "gusset_right"):
        assert by[("base", g)] == pytest.approx([2 * 80 + 8], abs=1e-3)
        assert by[("upright", g)] == pytest.approx([2 * 80 + 8], abs=1e-3)
    assert len(s) == 8
    assert {x.kind for x in s} == {"fillet"}


def test_box_girder_eight_fillets():
    s = seams_of("girder")
    assert len(s) == 8
    assert lengths_mm(s) == pytest.approx([400.0] * 8, abs=1e-3)
    pairs = {x.bodies for x in s}
    assert pairs == {(f, w) for f in ("bottom_flange", "top_flange") for w in ("web_left", "web_right")}


def test_square_tube_frame_corner_two_square_loops():
    s = seams_of("frame_corner")
    assert len(s) == 2 and all(x.closed for x in s)
    assert lengths_mm(s) == pytest.approx([4 * (60 - 2 * 4), 4 * 60], abs=1e-3)
    for x in s:
        assert x.corner_angles == pytest.approx([np.pi / 2] * 4, abs=1e-6)


# ---- fused STL: creases find the same inside corners ----------------------------------------------


@pytest.mark.parametrize("part", ["tjoint", "lap", "cube_plate", "tube_plate", "tee", "bracket", "girder"])
def test_fused_stl_creases_match_the_multibody_seams(part):
    multi = seams_of(part)
    single = fused(part)
    assert all(x.source == "crease" for x in single)
    assert len(single) == len(multi)
    assert lengths_mm(single) == pytest.approx(lengths_mm(multi), rel=1e-3)
    assert sorted(x.closed for x in single) == sorted(x.closed for x in multi)
    assert sorted(x.kind for x in single) == sorted(x.kind for x in multi)


def test_fused_frame_corner_also_reports_the_tubes_own_inside_corners():
    s = fused("frame_corner")
    loops = [x for x in s if x.closed]
    assert lengths_mm(loops) == pytest.approx([240.0], abs=1e-3)
    bore = sorted(round(x.length / MM, 3) for x in s if not x.closed)
    # the rail's 4 bore corners (300), the post's 4 (200), the post's bore loop cut at them (4 x 52)
    assert bore == pytest.approx([52] * 4 + [200] * 4 + [300] * 4, abs=1e-3)


# ---- API behaviour --------------------------------------------------------------------------------


def test_deterministic():
    a, b = seams_of("bracket"), seams_of("bracket")
    assert [x.name for x in a] == [x.name for x in b]
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.points, y.points)
        np.testing.assert_array_equal(x.normals_a, y.normals_a)


def test_filters_between_kinds_sources_min_length():
    part = load_cad(LIB / "bracket.step")
    s = detect_joints(part, between=("upright", "base"))
    assert len(s) == 4 and {x.bodies for x in s} == {("base", "upright")}
    s = detect_joints(part, between=[("base", "gusset_left"), ("upright", "gusset_left")])
    assert len(s) == 2
    assert detect_joints(part, min_length=0.1) and all(
        x.length >= 0.1 for x in detect_joints(part, min_length=0.1)
    )
    assert len(detect_joints(part, min_length=0.1)) == 5  # 150 + 4 x 168
    assert seams_of("tee", kinds=["fillet"]) == ()
    assert seams_of("tee", sources=["contact"]) == ()
    assert len(seams_of("tee", sources=["intersection"])) == 1
    assert fused("tjoint", sources=["contact", "intersection"]) == ()


def test_seam_names_unique_and_arrays_readonly():
    s = seams_of("girder")
    assert len({x.name for x in s}) == len(s)
    with pytest.raises(ValueError):
        s[0].points[0, 0] = 1.0


def test_bad_input_errors_are_one_line():
    part = load_cad(LIB / "bracket.step")
    for kw, words in (
        ({"sources": ["weld"]}, ["unknown 'weld'", "valid: contact, intersection, crease"]),
        ({"kinds": ["spot"]}, ["unknown 'spot'", "valid: fillet, saddle, butt, groove"]),
        ({"between": ("base", "nope")}, ["no body 'nope'", "valid: base, upright"]),
    ):
        with pytest.raises(SpecError) as e:
            detect_joints(part, **kw)
        assert "\n" not in str(e.value)
        for w in words:
            assert w in str(e.value)
    with pytest.raises(SpecError) as e:
        detect_joints([])
    assert "no bodies" in str(e.value)
    box = trimesh.creation.box((0.1, 0.1, 0.1))
    holed = CadBody("holed", box.vertices, box.faces[:-1], False)  # one triangle missing
    with pytest.raises(SpecError) as e:
        detect_joints([holed])
    assert "body 'holed' is not a closed oriented 2-manifold" in str(e.value)


def test_plain_bodies_in_metres_butt_joint():
    # two plates side by side (flush top faces): a butt joint along the top and the bottom
    a = trimesh.creation.box((0.2, 0.1, 0.01))
    a.apply_translation((-0.1, 0, 0))
    b = trimesh.creation.box((0.2, 0.1, 0.01))
    b.apply_translation((0.1, 0, 0))
    s = detect_joints(
        [CadBody("left", a.vertices, a.faces, True), CadBody("right", b.vertices, b.faces, True)]
    )
    butts = [x for x in s if x.kind == "butt"]
    assert lengths_mm([x for x in butts if x.length > 0.05]) == pytest.approx([100.0, 100.0], abs=1e-3)
    assert all(x.source == "contact" for x in s)


@pytest.mark.parametrize("dz", [1e-9, -1e-9, 3e-7])
def test_contact_within_float_noise_is_still_contact(dz):
    plate, cube = load_cad(LIB / "cube_plate.step").bodies
    lifted = CadBody("cube", cube.vertices + [0.0, 0.0, dz], cube.faces, True)
    (x,) = detect_joints([plate, lifted])
    assert x.source == "contact" and x.closed and x.length == pytest.approx(0.24, abs=1e-6)
    if dz > 0:  # without snapping the exact booleans see a gap: no union, no seam
        assert detect_joints([plate, lifted], snap=None) == ()
