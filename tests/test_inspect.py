"""``seamplan inspect``: summary of a trajectory file, consistent with read_mcap and an independent count."""

import json

import pytest
from conftest import assert_one_line_error, seamplan
from mcap.reader import make_reader
from mcap.writer import Writer
from typer.testing import CliRunner

from pipeline.cli import app
from pipeline.io.mcap_read import read_mcap


@pytest.fixture(scope="module")
def inspected(tee_job):
    r = seamplan("inspect", tee_job.mcap, "--json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def test_facts_match_read_mcap(tee_job, inspected):
    d = inspected
    loaded = read_mcap(tee_job.mcap)
    traj = loaded.trajectory
    assert d["robot"] == tee_job.context.robot.name == "ur5"
    assert d["tool"] == tee_job.context.tool.name
    assert d["duration"] == pytest.approx(traj.duration)
    assert d["samples"] == len(traj) == len(tee_job.trajectory)
    assert d["rate"] == traj.rate
    assert d["joint_names"] == list(tee_job.context.robot.joint_names)
    assert d["reconfigurations"] == tee_job.summary["reconfigurations"]
    assert d["num_optimal"] == tee_job.summary["num_optimal"]
    assert d["size_bytes"] == tee_job.mcap.stat().st_size
    assert len(d["segments"]) == len(tee_job.trajectory.segments)
    for s, info in zip(d["segments"], tee_job.trajectory.segments, strict=True):
        assert s["kind"] == info.kind
        assert s["t0"] == pytest.approx(info.t0) and s["t1"] == pytest.approx(info.t1)
        assert s["samples"] == info.k1 - info.k0
        if info.kind == "track":
            assert (s["seam"], s["i0"], s["i1"]) == (info.seam, info.i0, info.i1)
    assert sum(s["samples"] for s in d["segments"]) == len(traj)
    # tracks in the file = the planner's runs, each reaching the waypoint where the torch lands
    runs = [(sp.seam.name, i0, i1) for sp in tee_job.seam_plans for i0, i1 in sp.runs()]
    tracks = [(s["seam"], s["i0"], s["i1"]) for s in d["segments"] if s["kind"] == "track"]
    assert len(tracks) == len(runs)
    for (seam, r0, r1), (name, i0, i1) in zip(runs, tracks, strict=True):
        assert seam == name and r0 - 1 <= i0 <= r0 and r1 <= i1 <= r1 + 1
    assert all(a[2] == b[1] for a, b in zip(tracks[:-1], tracks[1:], strict=True))  # no hole


def test_topic_counts(tee_job, inspected):
    topics = {t["topic"]: t for t in inspected["topics"]}
    n = len(tee_job.trajectory)
    assert topics["/joint_states"]["messages"] == n
    assert topics["/joint_states"]["schema"] == "sensor_msgs/msg/JointState"
    assert topics["/joint_trajectory"]["messages"] == 1
    assert topics["/robot_description"]["messages"] == 1
    assert topics["/seamplan/segments"]["messages"] == len(tee_job.trajectory.segments)
    assert 1 <= topics["/tf"]["messages"] <= tee_job.trajectory.duration * 50 + 2
    # independent count: read every message
    counts = {}
    with open(tee_job.mcap, "rb") as f:
        for _s, ch, _m in make_reader(f).iter_messages():
            counts[ch.topic] = counts.get(ch.topic, 0) + 1
    assert counts == {t: v["messages"] for t, v in topics.items()}
    assert inspected["messages"] == sum(counts.values())
    assert {"seamplan", "seamplan.trajectory", "seamplan.summary"} <= set(inspected["metadata"])
    assert "spec_file" in inspected["metadata"]["seamplan"]


def test_text_output(tee_job):
    r = CliRunner().invoke(app, ["inspect", str(tee_job.mcap)], env={"COLUMNS": "200"})
    assert r.exit_code == 0, r.output
    for word in ("ur5", "segments", "/joint_states", str(len(tee_job.trajectory)), "track", "bridge"):
        assert word in r.output


def test_missing_file_exit_2(tmp_path):
    assert_one_line_error(seamplan("inspect", tmp_path / "gone.mcap"), 2, tmp_path / "gone.mcap")
    assert_one_line_error(seamplan("inspect", tmp_path), 2, tmp_path)  # a folder is not a file


def test_corrupt_files_exit_4(tmp_path, tee_job):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all\n" * 100)
    assert_one_line_error(seamplan("inspect", junk), 4, junk)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(tee_job.mcap.read_bytes()[:20000])
    assert_one_line_error(seamplan("inspect", cut), 4, cut)
    foreign = tmp_path / "foreign.mcap"
    with open(foreign, "wb") as f:  # a valid MCAP file not written by seamplan
        w = Writer(f)
        w.start()
        sid = w.register_schema("x", "jsonschema", b"{}")
        cid = w.register_channel("/x", "json", sid)
        w.add_message(cid, log_time=0, data=b"{}", publish_time=0)
        w.finish()
    assert_one_line_error(seamplan("inspect", foreign), 4, foreign)
