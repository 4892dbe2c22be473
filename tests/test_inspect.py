"""``seamplan inspect``: summary of a trajectory file, consistent with read_mcap and an independent count."""

import json
import subprocess
import sys

import pytest
from mcap.reader import make_reader
from mcap.writer import Writer
from typer.testing import CliRunner

from pipeline.app.job import run_plan
from pipeline.cli import app
from pipeline.io.mcap_read import read_mcap
from pipeline.resources import workpieces_dir

TEE = workpieces_dir() / "tee.yaml"


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    d = tmp_path_factory.mktemp("inspect")
    return run_plan(TEE, d / "tee.mcap")


def _run(*args):
    return subprocess.run(
        [sys.executable, "-m", "pipeline", *map(str, args)], capture_output=True, text=True, timeout=120
    )


@pytest.fixture(scope="module")
def inspected(planned):
    r = _run("inspect", planned.mcap, "--json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def test_facts_match_read_mcap(planned, inspected):
    d = inspected
    loaded = read_mcap(planned.mcap)
    traj = loaded.trajectory
    assert d["robot"] == planned.context.robot.name == "ur5"
    assert d["tool"] == planned.context.tool.name
    assert d["duration"] == pytest.approx(traj.duration)
    assert d["samples"] == len(traj) == len(planned.trajectory)
    assert d["rate"] == traj.rate
    assert d["joint_names"] == list(planned.context.robot.joint_names)
    assert d["reconfigurations"] == planned.summary["reconfigurations"]
    assert d["num_optimal"] == planned.summary["num_optimal"]
    assert d["size_bytes"] == planned.mcap.stat().st_size
    assert len(d["segments"]) == len(planned.trajectory.segments)
    for s, info in zip(d["segments"], planned.trajectory.segments, strict=True):
        assert s["kind"] == info.kind
        assert s["t0"] == pytest.approx(info.t0) and s["t1"] == pytest.approx(info.t1)
        assert s["samples"] == info.k1 - info.k0
        if info.kind == "track":
            assert (s["seam"], s["i0"], s["i1"]) == (info.seam, info.i0, info.i1)
    assert sum(s["samples"] for s in d["segments"]) == len(traj)
    # tracks in the file = the planner's runs
    runs = [(sp.seam.name, i0, i1) for sp in planned.seam_plans for i0, i1 in sp.runs()]
    assert [(s["seam"], s["i0"], s["i1"]) for s in d["segments"] if s["kind"] == "track"] == runs


def test_topic_counts(planned, inspected):
    topics = {t["topic"]: t for t in inspected["topics"]}
    n = len(planned.trajectory)
    assert topics["/joint_states"]["messages"] == n
    assert topics["/joint_states"]["schema"] == "sensor_msgs/msg/JointState"
    assert topics["/joint_trajectory"]["messages"] == 1
    assert topics["/robot_description"]["messages"] == 1
    assert topics["/seamplan/segments"]["messages"] == len(planned.trajectory.segments)
    assert 1 <= topics["/tf"]["messages"] <= planned.trajectory.duration * 50 + 2
    # independent count: read every message
    counts = {}
    with open(planned.mcap, "rb") as f:
        for _s, ch, _m in make_reader(f).iter_messages():
            counts[ch.topic] = counts.get(ch.topic, 0) + 1
    assert counts == {t: v["messages"] for t, v in topics.items()}
    assert inspected["messages"] == sum(counts.values())
    assert {"seamplan", "seamplan.trajectory", "seamplan.summary"} <= set(inspected["metadata"])
    assert "spec_file" in inspected["metadata"]["seamplan"]


def test_text_output(planned):
    r = CliRunner().invoke(app, ["inspect", str(planned.mcap)], env={"COLUMNS": "200"})
    assert r.exit_code == 0, r.output
    for word in ("ur5", "segments", "/joint_states", str(len(planned.trajectory)), "track", "bridge"):
        assert word in r.output


def _one_line_error(r, code, name):
    assert r.returncode == code, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr
    assert str(name) in lines[0]


def test_missing_file_exit_2(tmp_path):
    _one_line_error(_run("inspect", tmp_path / "gone.mcap"), 2, tmp_path / "gone.mcap")
    _one_line_error(_run("inspect", tmp_path), 2, tmp_path)  # a folder is not a file


def test_corrupt_files_exit_4(tmp_path, planned):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all\n" * 100)
    _one_line_error(_run("inspect", junk), 4, junk)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(planned.mcap.read_bytes()[:20000])
    _one_line_error(_run("inspect", cut), 4, cut)
    foreign = tmp_path / "foreign.mcap"
    with open(foreign, "wb") as f:  # a valid MCAP file not written by seamplan
        w = Writer(f)
        w.start()
        sid = w.register_schema("x", "jsonschema", b"{}")
        cid = w.register_channel("/x", "json", sid)
        w.add_message(cid, log_time=0, data=b"{}", publish_time=0)
        w.finish()
    _one_line_error(_run("inspect", foreign), 4, foreign)
