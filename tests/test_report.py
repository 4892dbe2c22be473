"""``seamplan report``: pictures + index.html from a planned tee; helpers checked against oracles."""

import os
import re
import subprocess
import sys

import numpy as np
import pytest
from conftest import assert_one_line_error, seamplan
from matplotlib.image import imread

from pipeline.app.figures import seam_speed, tcp_speed
from pipeline.app.report import make_report
from pipeline.errors import ExportError
from pipeline.planning.chart import state_bars, state_lanes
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
