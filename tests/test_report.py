"""``seamplan report``: pictures + index.html from a planned tee; helpers checked against oracles.

What the pictures show is checked on the figures' artists and on the rendered PNGs against data the
figure code does not use: plan.json, the ``--candidates`` dump, the spec and robot files, and FK of the
planner's own robot.
"""

import os
import re
import subprocess
import sys

import numpy as np
import pytest
import yaml
from conftest import TEE, assert_one_line_error, seamplan
from matplotlib.colors import to_hex, to_rgb
from matplotlib.image import imread
from matplotlib.patches import Rectangle

from pipeline.app.figures import (
    BRIDGE_COLOR,
    BRIDGE_SHADE,
    TRACK_COLOR,
    TRACK_SHADE,
    joints_figure,
    scene_figure,
    seam_speed,
    state_chart_figure,
    tcp_speed,
    tcp_speed_figure,
)
from pipeline.app.recorded import cell_from_record
from pipeline.app.report import make_report
from pipeline.errors import ExportError
from pipeline.io.mcap_read import read_mcap
from pipeline.planning.chart import state_bars, state_lanes
from pipeline.resources import robots_dir
from pipeline.robot.ik import wrap_to_pi

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def report(tee_job, tmp_path_factory):
    """``make_report`` of the session's planned tee (its MCAP is only read)."""
    return make_report(tee_job.mcap, tmp_path_factory.mktemp("report") / "out")


def _pngs(folder):
    return sorted(p.name for p in folder.glob("*.png"))


def test_pictures_are_valid_pngs(report):
    res = report
    names = [p.name for p in res.images]
    assert {"joints.png", "tcp_speed.png", "scene.png", "state_chart_saddle.png"} == set(names)
    assert names and sorted(names) == _pngs(res.out_dir)
    for p in res.images:
        data = p.read_bytes()
        assert data[:8] == PNG_MAGIC
        assert len(data) > 20_000
        img = imread(p)
        assert img.ndim == 3 and img.shape[0] > 300 and img.shape[1] > 600
        assert img[..., :3].std() > 0.02  # not a blank canvas
    assert res.warnings == ()
    assert not list(res.out_dir.glob(".*"))  # no temp files left


def test_index_references_every_png(report):
    res = report
    html = res.index.read_text()
    refs = set(re.findall(r'src="([^"]+)"', html))
    assert refs == set(_pngs(res.out_dir))
    assert all("/" not in r for r in refs)  # relative, same folder
    assert "tee" in html and "ur5" in html


def test_state_lanes_never_share_touching_intervals_and_are_minimal():
    rng = np.random.default_rng(7)
    for _ in range(50):
        k = int(rng.integers(1, 40))
        first = rng.integers(0, 60, k)
        last = first + rng.integers(0, 20, k)
        group = rng.integers(0, 3, k)
        lane = state_lanes(first, last, group)
        for g in np.unique(group):
            m = np.flatnonzero(group == g)
            assert len(np.unique(lane[m])) == len(set(lane[m].tolist()))
            for a in m:
                for b in m:
                    if a < b and lane[a] == lane[b]:
                        assert last[a] + 1 < first[b] or last[b] + 1 < first[a]
            # minimal: the number of lanes equals the largest set of mutually touching intervals
            x = np.arange(0, 100)
            cover = ((first[m, None] <= x) & (x <= last[m, None] + 1)).sum(axis=0)
            assert len(np.unique(lane[m])) == cover.max()
        # groups occupy disjoint lane blocks
        blocks = [set(lane[group == g].tolist()) for g in np.unique(group)]
        assert sum(len(b) for b in blocks) == len(set().union(*blocks))


def test_state_bars_merge_only_2pi_copies(tee_job):
    st = tee_job.seam_plans[0].states
    c = st.candidates
    bars = state_bars(st)
    assert bars.copies.sum() == st.n_states
    assert np.all(bars.family >= 0)
    for f in range(bars.copies.size):
        members = np.flatnonzero(bars.family == f)
        ref = None
        for s in members:
            m = np.flatnonzero(st.state == s)
            wp = c.waypoint[m]
            assert wp[0] == bars.first[f] and wp[-1] == bars.last[f]
            qw = wrap_to_pi(c.q[m])
            if ref is None:
                ref = qw
            else:  # same physical pose at every waypoint (not only the first)
                d = np.abs(wrap_to_pi(qw - ref))
                assert d.max() < 1e-6
            dq = c.q[m] - ref
            assert np.allclose(np.round(dq / (2 * np.pi)) * 2 * np.pi, dq, atol=1e-6)


def test_tcp_speed_matches_jacobian_velocity(tee_job):
    """Finite-difference FK speed vs |J(q) qd| (an independent velocity computation)."""
    traj, robot, tool = tee_job.trajectory, tee_job.context.robot, tee_job.context.tool
    v = tcp_speed(traj, robot, tool)
    J = robot.jacobian_batch(traj.q, tool)
    vj = np.linalg.norm(np.einsum("kij,kj->ki", J[:, :3], traj.qd), axis=1)
    inner = slice(1, -1)
    assert np.allclose(v[inner], vj[inner], atol=2e-3 + 0.02 * vj[inner].max())
    track = np.asarray(traj.on_seam)
    assert np.allclose(v[track], vj[track], atol=5e-4)
    vs = seam_speed(traj)
    assert np.all(np.isnan(vs[~track]))
    vt = tee_job.cell.process.travel_speed
    assert np.nanmax(vs) <= vt * 1.02
    assert np.nanmedian(vs) == pytest.approx(vt, rel=0.02)


def test_headless_subprocess(tee_job, tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "MPLBACKEND", "WAYLAND_DISPLAY")}
    out = tmp_path / "a" / "b"
    r = subprocess.run(
        [sys.executable, "-m", "pipeline", "report", str(tee_job.mcap), "-o", str(out), "--quiet"],
        capture_output=True,
        text=True,
        env=env,
        timeout=180,
    )
    assert r.returncode == 0, r.stderr
    assert set(_pngs(out)) == {"joints.png", "tcp_speed.png", "scene.png", "state_chart_saddle.png"}
    assert (out / "index.html").is_file()


def test_missing_file_exit_2(tmp_path):
    assert_one_line_error(
        seamplan("report", tmp_path / "nope.mcap", "-o", tmp_path / "o"), 2, tmp_path / "nope.mcap"
    )
    assert not (tmp_path / "o").exists()


def test_corrupt_file_exit_4(tmp_path, tee_job):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(os.urandom(4096))
    assert_one_line_error(seamplan("report", bad, "-o", tmp_path / "o"), 4, bad)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(tee_job.mcap.read_bytes()[:5000])
    assert_one_line_error(seamplan("report", cut, "-o", tmp_path / "o"), 4, cut)
    assert not (tmp_path / "o").exists()


def test_output_is_a_regular_file(tmp_path, tee_job):
    target = tmp_path / "taken"
    target.write_text("keep me")
    before = sorted(p.name for p in tmp_path.iterdir())
    assert_one_line_error(seamplan("report", tee_job.mcap, "-o", target), 4, target)  # ExportError
    assert target.read_text() == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    with pytest.raises(ExportError, match="not a directory"):
        make_report(tee_job.mcap, target / "sub")
    assert sorted(p.name for p in tmp_path.iterdir()) == before


# ------------------------------------------------------------------------------------------------
# what the pictures show: the figures' artists and the rendered pixels against independent data
# (plan.json, the --candidates dump, the spec and robot files, FK of the planner's own robot)


@pytest.fixture(scope="module")
def loaded(tee_job):
    return read_mcap(tee_job.mcap)


@pytest.fixture(scope="module")
def cell(loaded):
    return cell_from_record(loaded.record, "tee.mcap")


@pytest.fixture(scope="module")
def candidates(tee_job):
    """The ``--candidates`` dump of the session's tee (every candidate, its state, branch and waypoint)."""
    return np.load(tee_job.mcap.with_suffix(".npz"))


def _hex(c) -> str:
    return to_hex(c, keep_alpha=False)


def _lines(ax, color, ls=None):
    return [
        ln
        for ln in ax.lines
        if _hex(ln.get_color()) == _hex(color) and (ls is None or ln.get_linestyle() == ls)
    ]


def _tracks(summary):
    return [g for g in summary["segments"] if g["kind"] == "track"]


def _state_intervals(candidates, seam: int = 0) -> dict[int, tuple[int, int]]:
    """(first, last) waypoint of every continuity state of one seam, from the candidates dump."""
    wp0 = np.flatnonzero(candidates["seam"] == seam)[0]
    wp, st = candidates["waypoint"] - wp0, candidates["state"]
    return {int(s): (int(wp[st == s].min()), int(wp[st == s].max())) for s in np.unique(st)}


def _bar_waypoints(rect, s_mm) -> tuple[int, int]:
    """The waypoints a bar covers (they must be consecutive)."""
    inside = np.flatnonzero((s_mm > rect.get_x()) & (s_mm < rect.get_x() + rect.get_width()))
    assert inside.size and np.all(np.diff(inside) == 1), inside
    return int(inside[0]), int(inside[-1])


def test_state_chart_bars_are_the_continuity_states_of_the_candidates(tee_job, loaded, candidates):
    (chart,) = loaded.record.charts
    seam = tee_job.summary["seams"][0]
    ax, _ax2 = state_chart_figure(chart).axes
    s_mm = candidates["s"] * 1000.0
    bars = [p for p in ax.patches if isinstance(p, Rectangle)]
    assert len(bars) == chart.bars.copies.size  # one bar per family (a state and its 2π-shifted copies)
    # "×k" on a bar: k copies; per waypoint interval, the bars hold exactly the dump's states
    at = {
        (round(r.get_x() + r.get_width() / 2, 6), round(r.get_y() + r.get_height() / 2, 6)): r for r in bars
    }
    copies = dict.fromkeys(bars, 1)
    for t in ax.texts:
        if t.get_text().startswith("×"):
            x, y = t.get_position()
            copies[at[(round(x, 6), round(y, 6))]] = int(t.get_text()[1:])
    drawn: dict[tuple[int, int], int] = {}
    for r, k in copies.items():
        iv = _bar_waypoints(r, s_mm)
        drawn[iv] = drawn.get(iv, 0) + k
    dumped: dict[tuple[int, int], int] = {}
    for iv in _state_intervals(candidates).values():
        dumped[iv] = dumped.get(iv, 0) + 1
    assert drawn == dumped
    assert sum(copies.values()) == seam["states"]
    # one colour per IK branch, labelled b<k> on the y axis: the branches of the dump's candidates
    branches = np.unique(candidates["branch"]).tolist()
    assert [t.get_text() for t in ax.get_yticklabels()] == [f"b{b}" for b in branches]
    assert len({_hex(r.get_facecolor()) for r in bars}) == len(branches)


def test_state_chart_chosen_path_and_reconfigurations(tee_job, loaded, candidates):
    (chart,) = loaded.record.charts
    summary = tee_job.summary
    assert summary["gaps"] == 0 and summary["unreachable"] == []  # every reconfiguration is a switch
    fig = state_chart_figure(chart)
    ax, ax2 = fig.axes
    s_mm = candidates["s"] * 1000.0
    (path,) = _lines(ax, "black")
    x, y = np.asarray(path.get_xdata(), float), np.asarray(path.get_ydata(), float)
    assert x.shape == (summary["waypoints"],)
    np.testing.assert_allclose(x, s_mm, rtol=0, atol=1e-9)  # arc length in mm
    np.testing.assert_array_equal(y, chart.path_lane)
    assert "[mm]" in ax2.get_xlabel()
    # at every waypoint the line sits on the bar of the chosen candidate's state
    intervals = _state_intervals(candidates)
    bars = [p for p in ax.patches if isinstance(p, Rectangle)]
    for i, ch in enumerate(candidates["chosen"].tolist()):
        (bar,) = [
            r
            for r in bars
            if abs(r.get_y() + r.get_height() / 2 - y[i]) < 1e-9
            and r.get_x() < s_mm[i] < r.get_x() + r.get_width()
        ]
        assert _bar_waypoints(bar, s_mm) == intervals[int(candidates["state"][ch])], i
    # one lane per plan.json track, another one after each reconfiguration; consecutive tracks share the
    # waypoint where the torch lifts off and lands (it belongs to one of the two lanes)
    tracks = _tracks(summary)
    for g, h in zip(tracks[:-1], tracks[1:], strict=True):
        assert g["i1"] == h["i0"] and g["s1"] == h["s0"]
    shared = {g["i1"] for g in tracks[:-1]}
    lanes = []
    for g in tracks:
        assert x[g["i0"]] == pytest.approx(g["s0"] * 1000) and x[g["i1"]] == pytest.approx(g["s1"] * 1000)
        own = [i for i in range(g["i0"], g["i1"] + 1) if i not in shared]
        assert len(set(y[own].tolist())) == 1
        lanes.append(y[own[0]])
    assert all(a != b for a, b in zip(lanes[:-1], lanes[1:], strict=True))
    # a red dashed vertical line in both panels at each reconfiguration, halfway between the shared
    # waypoint and its neighbour on the other lane
    assert len(shared) == summary["reconfigurations"]
    mids = []
    for k in sorted(shared):
        other = k + 1 if y[k] == y[k - 1] else k - 1
        assert y[other] != y[k]
        mids.append(0.5 * (x[k] + x[other]))
    for a in (ax, ax2):
        vlines = [ln for ln in _lines(a, "#c53030", "--") if ln.get_xdata()[0] == ln.get_xdata()[1]]
        assert sorted(ln.get_xdata()[0] for ln in vlines) == pytest.approx(mids, abs=1e-9)
    labels = [t.get_text() for t in ax.texts if t.get_text().startswith("R")]
    assert labels == [f"R{k} s={m:.1f}" for k, m in enumerate(mids, start=1)]
    title = ax.get_title()
    assert f"{summary['num_optimal']} optimal sequences" in title
    assert f"{summary['reconfigurations']} reconfiguration(s)" in title
    assert f"{summary['seams'][0]['states']} continuity states" in title


def test_state_chart_lower_panel_stacks_the_ik_branches_by_reason(tee_job, loaded, candidates):
    """Decode the stack: which layer holds the point (s_i, j + 1/2) for each of the 8 unit slots j."""
    (chart,) = loaded.record.charts
    _ax, ax2 = state_chart_figure(chart).axes
    s_mm = candidates["s"] * 1000.0
    layers = {c.get_label(): c.get_paths()[0] for c in ax2.collections}
    assert set(layers) == set(tee_job.summary["seams"][0]["rejections"])
    n = s_mm.size
    slots = 8 + 2  # 8 physical IK branches per waypoint (UR5, no tool spin) and two above them
    pts = np.column_stack([np.repeat(s_mm, slots), np.tile(np.arange(slots) + 0.5, n)])
    holds = {r: p.contains_points(pts).reshape(n, slots) for r, p in layers.items()}
    per_slot = sum(h.astype(int) for h in holds.values())
    assert np.all(per_slot[:, :8] == 1) and np.all(per_slot[:, 8:] == 0)  # stacks of exactly 8, no overlap
    counts = {r: h.sum(axis=1) for r, h in holds.items()}
    for r, total in tee_job.summary["seams"][0]["rejections"].items():
        assert counts[r].sum() == total, r
    # valid = the distinct IK branches among the dumped candidates of each waypoint (2π copies are one)
    valid = [np.unique(candidates["branch"][candidates["waypoint"] == i]).size for i in range(n)]
    np.testing.assert_array_equal(counts["valid"], valid)
    np.testing.assert_array_equal(sum(counts.values()), candidates["counts"].sum(axis=1))
    assert ax2.get_ylim() == (0.0, 8.0)


def test_joints_figure_shows_the_trajectory_against_the_robot_file_limits(tee_job, loaded, cell):
    fig = joints_figure(loaded.trajectory, cell.robot)
    assert len(fig.axes) == 12
    axes = np.array(fig.axes).reshape(6, 2)
    joints = yaml.safe_load((robots_dir() / "ur5" / "robot.yaml").read_text())["joints"]
    traj = tee_job.trajectory  # the planner's own, not the file's
    q, qd = np.degrees(traj.q), np.degrees(traj.qd)
    kinds = {"track": [], "bridge": []}
    for g in tee_job.summary["segments"]:
        if g["t1"] > g["t0"]:
            kinds[g["kind"]].append((g["t0"], g["t1"]))
    for j in range(6):
        a, b = axes[j]
        assert joints["names"][j] in a.get_ylabel() and "[deg]" in a.get_ylabel()
        assert "[deg/s]" in b.get_ylabel()
        for ax, data, lim in (
            (a, q[:, j], (np.degrees(joints["lower"][j]), np.degrees(joints["upper"][j]))),
            (b, qd[:, j], (-np.degrees(joints["velocity"][j]), np.degrees(joints["velocity"][j]))),
        ):
            (line,) = _lines(ax, "black")
            np.testing.assert_allclose(line.get_xdata(), traj.t, rtol=0, atol=1e-12)
            np.testing.assert_allclose(line.get_ydata(), data, rtol=0, atol=1e-9)
            limits = _lines(ax, "#c53030", "--")
            assert all(ln.get_ydata()[0] == ln.get_ydata()[1] for ln in limits)  # horizontal
            assert sorted(ln.get_ydata()[0] for ln in limits) == pytest.approx(lim, rel=1e-12)
            assert lim[0] <= data.min() and data.max() <= lim[1]
            spans = {"track": [], "bridge": []}
            for p in ax.patches:
                kind = {_hex(TRACK_SHADE): "track", _hex(BRIDGE_SHADE): "bridge"}[_hex(p.get_facecolor())]
                spans[kind].append((p.get_x(), p.get_x() + p.get_width()))
            for kind, want in kinds.items():
                assert len(spans[kind]) == len(want), kind
                np.testing.assert_allclose(sorted(spans[kind]), sorted(want), rtol=0, atol=1e-9)


def test_tcp_speed_figure_against_fk_finite_differences_and_the_spec_travel_speed(tee_job, loaded, cell):
    spec = yaml.safe_load(TEE.read_text())
    assert spec["units"]["length"] == "mm"
    vt = float(spec["process"]["travel_speed"])  # [mm/s]
    fig = tcp_speed_figure(loaded.trajectory, cell.robot, cell.tool, cell.travel_speed)
    traj, robot, tool = tee_job.trajectory, tee_job.context.robot, tee_job.context.tool
    P = robot.fk_tcp_batch(traj.q, tool)[:, :3, 3] * 1000.0  # [mm], the planner's robot
    t = traj.t
    v = np.empty(len(t))
    v[1:-1] = np.linalg.norm(P[2:] - P[:-2], axis=1) / (t[2:] - t[:-2])
    v[0] = np.linalg.norm(P[1] - P[0]) / (t[1] - t[0])
    v[-1] = np.linalg.norm(P[-1] - P[-2]) / (t[-1] - t[-2])
    on_track = np.zeros(len(t), bool)
    for info in traj.segments:
        if info.kind == "track":
            on_track[info.k0 : info.k1] = True
    assert len(fig.axes) == 2
    for ax in fig.axes:
        assert ax.get_ylabel() == "[mm/s]"
        (travel,) = _lines(ax, "#c53030", "--")
        assert list(travel.get_ydata()) == pytest.approx([vt, vt], rel=1e-12)
        assert f"{vt:.1f} mm/s" in travel.get_label()
        (tcp,) = _lines(ax, "black")
        np.testing.assert_allclose(tcp.get_xdata(), t, rtol=0, atol=1e-12)
        np.testing.assert_allclose(tcp.get_ydata(), v, rtol=1e-6, atol=1e-6)
        (seam,) = _lines(ax, TRACK_COLOR)
        vs = np.asarray(seam.get_ydata(), float)
        np.testing.assert_array_equal(np.isfinite(vs), on_track)
        assert np.median(vs[on_track]) == pytest.approx(vt, rel=0.02)
    zoom = fig.axes[1]
    assert zoom.get_ylim()[0] == 0.0 and zoom.get_ylim()[1] >= max(1.5 * vt, v[on_track].max())


def test_scene_figure_draws_the_seam_the_tcp_path_and_a_robot_per_segment_start(tee_job, loaded, cell):
    fig = scene_figure(cell, loaded.trajectory)
    spec = yaml.safe_load(TEE.read_text())
    solids = {s["name"]: s["cylinder"] for s in spec["workpiece"]["solids"]}
    offset = np.asarray(spec["workpiece"]["pose"]["xyz"], float)
    assert spec["workpiece"]["pose"]["rpy"] == [0, 0, 0] and spec["units"]["length"] == "mm"
    traj, robot, tool = tee_job.trajectory, tee_job.context.robot, tee_job.context.tool
    P = robot.fk_tcp_batch(traj.q, tool)[:, :3, 3]
    rate = tee_job.summary["rate"]
    starts = sorted({round(g["t0"] * rate) for g in tee_job.summary["segments"]})
    segs = traj.segments
    assert len(fig.axes) == 2
    for ax in fig.axes:
        (seam,) = _lines(ax, "#c53030")
        pts = np.column_stack(seam.get_data_3d())
        np.testing.assert_array_equal(pts, tee_job.seam_plans[0].seam.points)
        # the drawn seam lies on both cylinders of the spec (main along x, branch along z)
        for name, (u, w) in (("main", (1, 2)), ("branch", (0, 1))):
            c = (np.asarray(solids[name]["center"], float) + offset) / 1000.0
            r = np.hypot(pts[:, u] - c[u], pts[:, w] - c[w])
            np.testing.assert_allclose(r, solids[name]["radius"] / 1000.0, rtol=0, atol=1e-6)
        sticks = [ln for ln in _lines(ax, "#4a5568") if ln.get_marker() == "o"]
        assert len(sticks) == len(starts) == len({s.k0 for s in segs})
        for ln, k in zip(sticks, starts, strict=True):
            stick = np.column_stack(ln.get_data_3d())
            assert stick.shape[0] >= 7
            np.testing.assert_allclose(stick[-1], P[k], rtol=0, atol=1e-9)  # ends at the TCP
        for color, kind in ((TRACK_COLOR, "track"), (BRIDGE_COLOR, "bridge")):
            drawn = [np.column_stack(ln.get_data_3d()) for ln in _lines(ax, color)]
            want = [P[s.k0 : s.k1 + 1] for s in segs if s.kind == kind and s.k1 > s.k0]
            assert len(drawn) == len(want), kind
            for d, p in zip(drawn, want, strict=True):
                np.testing.assert_allclose(d, p, rtol=0, atol=1e-9)


def _near(img, color, tol: float = 0.01) -> np.ndarray:
    """Mask of the pixels within ``tol`` (per channel, 0..1; 0.01 = 2.5 of 255 levels) of ``color``."""
    return np.abs(img[..., :3] - np.asarray(to_rgb(color))).max(axis=-1) < tol


def test_documented_colours():
    """report: joints 'tracks shaded green, bridges orange'; 3D view 'blue: track, orange: bridge'."""
    for c, hue in ((TRACK_SHADE, "g"), (TRACK_COLOR, "b"), (BRIDGE_SHADE, "r"), (BRIDGE_COLOR, "r")):
        r, g, b = to_rgb(c)
        assert {"r": r, "g": g, "b": b}[hue] == max(r, g, b), c
    for c in (BRIDGE_SHADE, BRIDGE_COLOR):  # orange: red > green > blue
        r, g, b = to_rgb(c)
        assert r > g > b, c


def test_joints_png_is_shaded_by_segment_kind_in_proportion_to_time(tee_job, report):
    img = imread(report.out_dir / "joints.png")
    assert img[..., :3].var() > 0
    track, bridge = _near(img, TRACK_SHADE), _near(img, BRIDGE_SHADE)
    assert not _near(img, TRACK_COLOR).any() and not _near(img, BRIDGE_COLOR).any()  # shades only
    t_track = sum(g["t1"] - g["t0"] for g in tee_job.summary["segments"] if g["kind"] == "track")
    t_bridge = tee_job.summary["cycle_time"] - t_track
    assert track.sum() / bridge.sum() == pytest.approx(t_track / t_bridge, rel=0.15)
    # along a clean pixel row through the left column: the kinds in plan.json order
    w = img.shape[1] // 2
    row = int(np.argmax((track[:, :w] | bridge[:, :w]).sum(axis=1)))
    seen = [k for k, (a, b) in enumerate(zip(track[row, :w], bridge[row, :w], strict=True)) if a or b]
    order = ["T" if track[row, k] else "B" for k in seen]
    runs = [c for i, c in enumerate(order) if i == 0 or c != order[i - 1]]
    kinds = [g["kind"][0].upper() for g in tee_job.summary["segments"] if g["t1"] > g["t0"]]
    assert runs == [c for i, c in enumerate(kinds) if i == 0 or c != kinds[i - 1]]


def test_scene_and_tcp_speed_pngs_show_the_track_and_bridge_colours(report):
    scene = imread(report.out_dir / "scene.png")
    assert scene[..., :3].var() > 0
    assert _near(scene, TRACK_COLOR).sum() > 20 and _near(scene, BRIDGE_COLOR).sum() > 20
    assert _near(scene, "#c53030").sum() > 0  # the seam
    speed = imread(report.out_dir / "tcp_speed.png")
    assert _near(speed, TRACK_COLOR).sum() > 20  # seam speed ds/dt
    assert _near(speed, TRACK_SHADE).sum() > _near(speed, BRIDGE_SHADE).sum() > 0
