"""load_cad: formats, names, units, watertightness, and one-line errors for bad input.

Oracles are the generating dimensions of workpieces/cad/make_library.py (mm), never outputs of the code.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from pipeline.cell.cad import CadPart, load_cad, sanitize_name
from pipeline.errors import SpecError

LIB = Path(__file__).resolve().parent.parent / "workpieces" / "cad"


def one_line(err: pytest.ExceptionInfo) -> str:
    msg = str(err.value)
    assert "\n" not in msg
    return msg


def test_step_bodies_named_in_file_order_and_in_metres():
    part = load_cad(LIB / "cube_plate.step")
    assert isinstance(part, CadPart)
    assert part.names == ("plate", "cube")
    assert part.units == "mm"  # what the STEP file declares
    assert part.scale == 1.0
    cube = part.body("cube")
    np.testing.assert_allclose(cube.bounds, [[-0.030, -0.030, 0.010], [0.030, 0.030, 0.070]], atol=1e-7)
    plate = part.body("plate")
    np.testing.assert_allclose(plate.bounds, [[-0.1, -0.1, 0.0], [0.1, 0.1, 0.010]], atol=1e-7)
    for b in part.bodies:
        assert b.watertight
        assert b.vertices.dtype == np.float64 and b.vertices.shape[1] == 3
        assert b.faces.shape[1] == 3
        m = trimesh.Trimesh(b.vertices, b.faces, process=False)
        assert m.volume > 0  # outward orientation
    np.testing.assert_allclose(trimesh.Trimesh(cube.vertices, cube.faces).volume, 0.06**3, rtol=1e-5)


def test_step_curved_bodies_watertight_and_sized():
    part = load_cad(LIB / "tee.step")
    assert part.names == ("main", "branch")
    main, branch = part.bodies
    assert main.watertight and branch.watertight
    # polygonal circles: within the tessellation (chord) tolerance, 0.01 mm
    np.testing.assert_allclose(main.bounds, [[-0.25, -0.06, 0.01], [0.25, 0.06, 0.13]], atol=1e-5)
    np.testing.assert_allclose(branch.bounds, [[-0.03, -0.03, 0.07], [0.03, 0.03, 0.22]], atol=1e-5)
    vol = trimesh.Trimesh(main.vertices, main.faces).volume
    np.testing.assert_allclose(vol, np.pi * 0.06**2 * 0.5, rtol=2e-3)  # tessellated: slightly less


def test_all_library_steps_load_with_unique_names():
    expect = {
        "tjoint": ("base", "stem"),
        "lap": ("lower", "upper"),
        "tube_plate": ("plate", "tube"),
        "bracket": ("base", "upright", "gusset_left", "gusset_right"),
        "girder": ("bottom_flange", "top_flange", "web_left", "web_right"),
        "frame_corner": ("rail", "post"),
    }
    for part, names in expect.items():
        p = load_cad(LIB / f"{part}.step")
        assert p.names == names, part
        assert all(b.watertight for b in p.bodies), part


def test_stl_needs_units_and_gives_one_body_per_component(tmp_path):
    with pytest.raises(SpecError) as e:
        load_cad(LIB / "tjoint_fused.stl")
    msg = one_line(e)
    assert "tjoint_fused.stl" in msg and "no units" in msg and "m or mm" in msg
    mm = load_cad(LIB / "tjoint_fused.stl", units="mm")
    assert mm.names == ("body_1",) and mm.units == "mm"
    np.testing.assert_allclose(mm.bodies[0].bounds, [[0, -0.075, 0], [0.3, 0.075, 0.110]], atol=1e-7)
    sc = load_cad(LIB / "tjoint_fused.stl", scale=1e-3)
    np.testing.assert_allclose(sc.bodies[0].vertices, mm.bodies[0].vertices)
    m = load_cad(LIB / "tjoint_fused.stl", units="m")
    np.testing.assert_allclose(m.bodies[0].bounds[1], [300, 75, 110], atol=1e-4)
    # two separate boxes in one STL -> two bodies, ordered by their lowest corner
    a = trimesh.creation.box((10, 10, 10))
    b = trimesh.creation.box((10, 10, 10))
    b.apply_translation((-50, 0, 0))
    path = tmp_path / "two.stl"
    path.write_bytes(trimesh.exchange.stl.export_stl(trimesh.util.concatenate([a, b])))
    two = load_cad(path, units="mm")
    assert two.names == ("body_1", "body_2")
    assert two.bodies[0].bounds[0, 0] == pytest.approx(-0.055)
    assert all(x.watertight for x in two.bodies)


def test_obj_ply_glb_formats(tmp_path):
    box = trimesh.creation.box((100, 50, 20))
    for suffix in ("obj", "ply"):
        p = tmp_path / f"box.{suffix}"
        box.export(p)
        part = load_cad(p, units="mm")
        assert len(part.bodies) == 1 and part.bodies[0].watertight
        np.testing.assert_allclose(np.ptp(part.bodies[0].vertices, axis=0), [0.1, 0.05, 0.02], atol=1e-9)
    scene = trimesh.Scene()
    scene.add_geometry(trimesh.creation.box((0.1, 0.1, 0.1)), node_name="Base Plate #1", geom_name="g0")
    other = trimesh.creation.box((0.02, 0.02, 0.02))
    up = trimesh.transformations.translation_matrix((0, 0, 0.06))
    scene.add_geometry(other, node_name="rib", geom_name="g1", transform=up)
    glb = tmp_path / "part.glb"
    glb.write_bytes(scene.export(file_type="glb"))
    part = load_cad(glb)
    assert sorted(part.names) == ["Base_Plate_1", "rib"]
    assert part.units == "m"
    np.testing.assert_allclose(part.body("rib").bounds[0], [-0.01, -0.01, 0.05], atol=1e-7)


def test_sanitize_name():
    assert sanitize_name("Base Plate #1") == "Base_Plate_1"
    assert sanitize_name("  ") == ""
    assert sanitize_name("web-left.step") == "web_left_step"


@pytest.mark.parametrize(
    ("name", "kwargs", "words"),
    [
        ("missing.step", {}, ["missing.step", "file not found", "valid: a STEP/STP"]),
        ("part.dwg", {}, ["part.dwg", "unknown CAD file type '.dwg'", "valid: a STEP/STP"]),
        ("part", {}, ["no file suffix"]),
    ],
)
def test_bad_paths(tmp_path, name, kwargs, words):
    p = tmp_path / name
    if name != "missing.step":
        p.write_text("x")
    with pytest.raises(SpecError) as e:
        load_cad(p, **kwargs)
    msg = one_line(e)
    for w in words:
        assert w in msg


def test_empty_and_garbage_files(tmp_path):
    empty = tmp_path / "empty.stl"
    empty.write_text("solid empty\nendsolid empty\n")
    with pytest.raises(SpecError) as e:
        load_cad(empty, units="mm")
    assert "empty.stl" in one_line(e) and "no triangles" in one_line(e)
    zero = tmp_path / "zero.step"
    zero.write_bytes(b"")
    with pytest.raises(SpecError) as e:
        load_cad(zero)
    assert "zero.step" in one_line(e) and "empty file" in one_line(e)
    garbage = tmp_path / "garbage.step"
    garbage.write_text("this is not ISO-10303-21\n")
    with pytest.raises(SpecError) as e:
        load_cad(garbage)
    assert "garbage.step" in one_line(e) and "cannot be read as .step" in one_line(e)


def test_bad_units_and_scale():
    with pytest.raises(SpecError) as e:
        load_cad(LIB / "tjoint_fused.stl", units="inch")
    assert "unknown units 'inch'" in one_line(e) and "valid: m, mm" in one_line(e)
    with pytest.raises(SpecError) as e:
        load_cad(LIB / "tjoint_fused.stl", scale=-1.0)
    assert "scale -1.0" in one_line(e)
    with pytest.raises(SpecError) as e:
        load_cad(LIB / "tjoint.step", units="mm")
    assert "carry their own units" in one_line(e) and "tjoint.step" in one_line(e)
    scaled = load_cad(LIB / "cube_plate.step", scale=2.0)
    np.testing.assert_allclose(scaled.body("cube").bounds[1], [0.06, 0.06, 0.14], atol=1e-6)
    with pytest.raises(SpecError) as e:
        scaled.body("nope")
    assert "valid: plate, cube" in one_line(e)


def test_moved_and_to_solids_feed_the_existing_workpiece():
    from types import SimpleNamespace

    from pipeline.cell.workpiece import build_workpiece

    part = load_cad(LIB / "cube_plate.step")
    T = np.eye(4)
    T[:3, 3] = (0.46, 0.0, 0.0)
    moved = part.moved(T)
    np.testing.assert_allclose(moved.body("cube").bounds[0], [0.43, -0.03, 0.01], atol=1e-7)
    solids = part.to_solids(T)
    assert [s.name for s in solids] == ["plate", "cube"] and all(s.kind == "mesh" for s in solids)
    wp = build_workpiece(SimpleNamespace(solids=solids, source=part.source))
    assert wp.solid_names == ("plate", "cube")
    # the union of a 200 x 200 x 10 plate and a 60 mm cube on it, placed at x = 460 mm
    np.testing.assert_allclose(wp.bounds, [[0.36, -0.1, 0.0], [0.56, 0.1, 0.07]], atol=1e-7)


def test_3mf_declared_millimetres_come_out_in_metres(tmp_path):
    scene = trimesh.Scene()
    scene.add_geometry(trimesh.creation.box((100, 50, 20)), node_name="block")
    path = tmp_path / "block.3mf"
    path.write_bytes(scene.export(file_type="3mf"))  # trimesh writes unit="millimeter"
    part = load_cad(path)
    assert part.names == ("block",) and part.units == "mm"
    np.testing.assert_allclose(np.ptp(part.bodies[0].vertices, axis=0), [0.1, 0.05, 0.02], atol=1e-9)


def test_connected_components_equal_trimesh_split_without_a_graph_engine():
    """load_cad's own components (no networkx/scipy at run time) = trimesh's split (scipy, test-only)."""
    from pipeline.cell.cad import _components

    rng = np.random.default_rng(3)
    meshes = []
    for k in range(6):  # boxes, spheres and cylinders, apart (box 1 then moved onto a corner of box 0)
        shape = (
            trimesh.creation.box((10, 10, 10)),
            trimesh.creation.icosphere(2, 4.0),
            trimesh.creation.cylinder(3.0, 12.0, sections=12),
        )[k % 3]
        shape.apply_translation(rng.uniform(-100, 100, 3))
        meshes.append(shape)
    meshes[1] = trimesh.creation.box((10, 10, 10))
    meshes[1].apply_translation(meshes[0].vertices.max(0) + 5.0)  # shares one vertex with box 0
    m = trimesh.util.concatenate(meshes)
    m.merge_vertices()
    ours = sorted(sorted(map(tuple, np.round(c.vertices, 9).tolist())) for c in _components(m))
    ref = sorted(sorted(map(tuple, np.round(c.vertices, 9).tolist())) for c in m.split(only_watertight=False))
    assert len(ours) == len(ref) == 6
    assert ours == ref
