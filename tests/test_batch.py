"""``seamplan batch``: process pool and Dask backends, resume, SIGKILL safety, bad batch input.

Parts are copies of the bundled tee and offset_tee with ``process.spacing`` 4 mm (about 2 s each).
Oracles: the error a part records equals what :func:`pipeline.cell.load.load_spec` raises on its own; the
summary rows equal each part's own plan.json and MCAP (read back with :func:`read_mcap`); the Dask
backends reproduce the process pool's trajectories sample for sample; file sets and mtimes are listed
from the file system.
"""

from __future__ import annotations

import csv
import json
import os
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, assert_one_line_error, seamplan, start_held

from pipeline.app import batch
from pipeline.app.batch import EXIT_PART_FAILED, run_batch
from pipeline.app.parts import BatchError, Part, PartResult, content_hash, discover_specs, name_parts
from pipeline.cell.load import load_spec
from pipeline.errors import SeamplanError
from pipeline.io.mcap_read import read_mcap
from pipeline.resources import robots_dir, tools_dir, workpieces_dir

GOOD = ("offset_tee", "tee")
PART_FILES = (".mcap", ".plan.json", ".hash")


def coarse_copy(name: str, dst: Path, extra: str = "") -> Path:
    """A bundled workpiece with 4 mm waypoint spacing (fast to plan), written to ``dst``."""
    text, n = re.subn(r"(?m)^  spacing: 1$", "  spacing: 4", (workpieces_dir() / f"{name}.yaml").read_text())
    assert n == 1, name
    dst.write_text(text + extra)
    return dst


def expected_files(parts) -> set[str]:
    return {f"{p}{ext}" for p in parts for ext in PART_FILES} | {"summary.csv", "summary.json"}


def listing(d: Path) -> set[str]:
    return {p.name for p in d.iterdir()}


def mtimes(d: Path, parts) -> dict[str, int]:
    return {f"{p}{ext}": (d / f"{p}{ext}").stat().st_mtime_ns for p in parts for ext in PART_FILES}


def batch_cli(*args) -> subprocess.CompletedProcess:
    """``seamplan batch ARGS`` in a subprocess, run from the repository root."""
    return seamplan("batch", *args, cwd=REPO)


@pytest.fixture(scope="module")
def library(tmp_path_factory) -> Path:
    """2 good parts, one with an unknown key, one symlink loop."""
    lib = tmp_path_factory.mktemp("lib")
    for name in GOOD:
        coarse_copy(name, lib / f"{name}.yaml")
    coarse_copy("tee", lib / "bad.yaml", extra="bogus_key: 1\n")
    os.symlink("loop.yaml", lib / "loop.yaml")
    (lib / "notes.txt").write_text("not a spec\n")
    return lib


@pytest.fixture(scope="module")
def pool_run(library, tmp_path_factory):
    out = tmp_path_factory.mktemp("pool") / "out"  # does not exist yet: created by the batch
    seen: list[PartResult] = []
    res = run_batch(library, out, jobs=2, on_row=seen.append)
    return res, out, seen


def load_error(spec: Path) -> str:
    try:
        load_spec(spec)
    except SeamplanError as err:
        return str(err)
    except Exception as err:  # noqa: BLE001
        return f"{type(err).__name__}: {err}"
    raise AssertionError(f"{spec} loads")


# ------------------------------------------------------------------------------------------------
# process pool


def test_pool_run_results_files_and_summary(pool_run, library):
    res, out, seen = pool_run
    by = {r.part: r for r in res.rows}
    assert [r.part for r in res.rows] == ["bad", "loop", "offset_tee", "tee"]
    assert sorted(r.part for r in seen) == sorted(by)  # every part reported once
    assert {p: r.status for p, r in by.items()} == {
        "bad": "failed",
        "offset_tee": "ok",
        "loop": "failed",
        "tee": "ok",
    }
    assert res.exit_code == EXIT_PART_FAILED
    # the recorded error is exactly what loading the spec alone says, on one line
    assert by["bad"].error == load_error(library / "bad.yaml")
    assert "bogus_key" in by["bad"].error and "\n" not in by["bad"].error
    assert by["loop"].error == load_error(library / "loop.yaml")
    assert "loop" in by["loop"].error.lower()
    # exactly the expected files; nothing for failed parts, no temp files
    assert listing(out) == expected_files(GOOD)

    csv_rows = list(csv.DictReader((out / "summary.csv").open()))
    js = json.loads((out / "summary.json").read_text())
    assert [r["part"] for r in csv_rows] == [r["part"] for r in js["parts"]] == list(by)
    assert js["counts"] == {"ok": 2, "skipped": 0, "unreachable": 0, "failed": 2, "cancelled": 0}
    assert js == res.summary
    for c, j in zip(csv_rows, js["parts"], strict=True):
        assert c["status"] == j["status"] and c["error"] == j["error"]
        assert c["content_hash"] == j["content_hash"]
        if j["status"] != "ok":
            assert c["reconfigurations"] == c["cycle_time"] == c["mcap"] == ""
            continue
        plan = json.loads((out / f"{j['part']}.plan.json").read_text())
        for key in ("reconfigurations", "gaps", "cycle_time", "unreachable_length"):
            assert j[key] == plan[key]
            assert float(c[key]) == pytest.approx(plan[key], rel=1e-12, abs=1e-15)
        loaded = read_mcap(out / j["mcap"])
        assert loaded.summary["reconfigurations"] == j["reconfigurations"]
        assert loaded.trajectory.t[-1] - loaded.trajectory.t[0] == pytest.approx(j["cycle_time"], abs=0.02)
        side = json.loads((out / f"{j['part']}.hash").read_text())
        # the hash recomputed now, from the files, is the stored one
        assert side["content_hash"] == j["content_hash"] == content_hash(library / f"{j['part']}.yaml")
        assert j["wall_time"] > 0


def test_cli_failed_part_exit_code_and_json(pool_run, library, tmp_path):
    _, out, _ = pool_run
    shutil.copytree(out, tmp_path / "out")
    proc = batch_cli(str(library), "-o", str(tmp_path / "out"), "--json")
    assert proc.returncode == EXIT_PART_FAILED, proc.stderr
    assert "Traceback" not in proc.stderr
    js = json.loads(proc.stdout)
    assert js == json.loads((tmp_path / "out" / "summary.json").read_text())
    assert {r["part"]: r["status"] for r in js["parts"]} == {
        "bad": "failed",
        "offset_tee": "skipped",
        "loop": "failed",
        "tee": "skipped",
    }
    err = proc.stderr.strip().splitlines()
    assert len(err) == 3  # one line per failed part + the final one-line error
    assert err[-1].startswith("seamplan: error: ") and "2 of 4 parts failed" in err[-1]


# ------------------------------------------------------------------------------------------------
# Dask


def assert_same_plans(a_out: Path, a_rows, b_out: Path, b_rows) -> None:
    a = {r.part: r for r in a_rows}
    b = {r.part: r for r in b_rows}
    assert a.keys() == b.keys()
    for p, ra in a.items():
        rb = b[p]
        assert ra.status == rb.status and ra.error == rb.error
        if ra.status != "ok":
            continue
        assert (ra.reconfigurations, ra.gaps, ra.cycle_time, ra.unreachable_length) == (
            rb.reconfigurations,
            rb.gaps,
            rb.cycle_time,
            rb.unreachable_length,
        )
        assert ra.content_hash == rb.content_hash
        ta, tb = read_mcap(a_out / ra.mcap).trajectory, read_mcap(b_out / rb.mcap).trajectory
        for k in ("t", "q", "qd", "qdd"):
            assert np.array_equal(getattr(ta, k), getattr(tb, k)), (p, k)


def test_dask_backends_match_process_pool(pool_run, library, tmp_path):
    from distributed import LocalCluster

    res_pool, out_pool, _ = pool_run
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, host="127.0.0.1"
    ) as cluster:
        res = run_batch(library, tmp_path / "tcp", scheduler=cluster.scheduler_address)
    assert res.summary["backend"] == "dask"
    assert listing(tmp_path / "tcp") == expected_files(GOOD)
    assert_same_plans(out_pool, res_pool.rows, tmp_path / "tcp", res.rows)

    res = run_batch(library, tmp_path / "lc", scheduler="local-cluster", jobs=2)
    assert res.summary["backend"] == "dask-local-cluster"
    assert listing(tmp_path / "lc") == expected_files(GOOD)
    assert_same_plans(out_pool, res_pool.rows, tmp_path / "lc", res.rows)


def test_unreachable_scheduler_is_a_one_line_error(library, tmp_path, monkeypatch):
    import socket

    with socket.socket() as s:  # a free port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    monkeypatch.setattr(batch, "CONNECT_TIMEOUT", 1.0)
    with pytest.raises(BatchError, match=rf"--scheduler tcp://127.0.0.1:{port}: cannot connect") as e:
        run_batch(library, tmp_path / "o", scheduler=f"tcp://127.0.0.1:{port}")
    assert "\n" not in str(e.value)


# ------------------------------------------------------------------------------------------------
# resume


def test_resume_skips_up_to_date_and_replans_only_changed(pool_run, library, tmp_path):
    _, out0, _ = pool_run
    lib, out = tmp_path / "lib", tmp_path / "out"
    shutil.copytree(library, lib, symlinks=True)
    shutil.copytree(out0, out)  # copy2: mtimes preserved
    before = mtimes(out, GOOD)
    summary_mtime = (out / "summary.json").stat().st_mtime_ns

    res = run_batch(lib, out, jobs=2)
    st = {r.part: r.status for r in res.rows}
    assert st == {"bad": "failed", "offset_tee": "skipped", "loop": "failed", "tee": "skipped"}
    assert mtimes(out, GOOD) == before  # nothing rewritten
    assert (out / "summary.json").stat().st_mtime_ns != summary_mtime  # summary rewritten every run
    old = {r["part"]: r for r in json.loads((out0 / "summary.json").read_text())["parts"]}
    for r in res.rows:
        if r.status == "skipped":
            assert (r.reconfigurations, r.cycle_time, r.content_hash) == (
                old[r.part]["reconfigurations"],
                old[r.part]["cycle_time"],
                old[r.part]["content_hash"],
            )

    # one byte more in tee's spec (a comment): only tee is planned again
    with (lib / "tee.yaml").open("a") as f:
        f.write("#\n")
    res = run_batch(lib, out, jobs=2)
    by = {r.part: r for r in res.rows}
    assert by["tee"].status == "ok" and by["offset_tee"].status == "skipped"
    assert by["tee"].content_hash != old["tee"]["content_hash"]
    assert by["tee"].cycle_time == old["tee"]["cycle_time"]  # same cell, same plan
    now = mtimes(out, GOOD)
    assert all(now[f"offset_tee{e}"] == before[f"offset_tee{e}"] for e in PART_FILES)
    assert all(now[f"tee{e}"] != before[f"tee{e}"] for e in PART_FILES)
    assert listing(out) == expected_files(GOOD)

    # offset_tee becomes invalid: it fails and its stale outputs are removed (OUTDIR matches the summary)
    with (lib / "offset_tee.yaml").open("a") as f:
        f.write("bogus_key: 2\n")
    res = run_batch(lib, out, jobs=2)
    by = {r.part: r for r in res.rows}
    assert by["offset_tee"].status == "failed" and "bogus_key" in by["offset_tee"].error
    assert by["tee"].status == "skipped"
    assert listing(out) == expected_files(["tee"])


def write_rib_cell(d: Path) -> Path:
    """rib_fillet with its mesh, the robot and the tool given as local files, plus an obstacle mesh."""
    (d / "meshes").mkdir()
    shutil.copy(workpieces_dir() / "meshes" / "rib.stl", d / "meshes" / "rib.stl")
    shutil.copy(workpieces_dir() / "meshes" / "rib.stl", d / "meshes" / "guard.stl")
    shutil.copytree(robots_dir() / "ur5", d / "ur5")
    shutil.copy(tools_dir() / "torch22.yaml", d / "torch.yaml")
    text = (workpieces_dir() / "rib_fillet.yaml").read_text()
    text = text.replace("robot: ur5", "robot: ur5/robot.yaml").replace("tool: torch22", "tool: torch.yaml")
    guard = "  - {name: guard, mesh: {file: meshes/guard.stl, pose: {xyz: [0, 2000, 0]}}}\n"
    text = (
        text.replace("obstacles:\n", "obstacles:\n" + guard)
        if "\nobstacles:\n" in text
        else (text + "obstacles:\n" + guard)
    )
    spec = d / "rib.yaml"
    spec.write_text(text)
    return spec


def test_content_hash_covers_spec_meshes_robot_tool_and_version(tmp_path, monkeypatch):
    spec = write_rib_cell(tmp_path)
    cell = load_spec(spec)  # the copy really uses the local files
    assert cell.solid("rib").file == (tmp_path / "meshes" / "rib.stl").resolve()
    assert Path(cell.robot) == (tmp_path / "ur5" / "robot.yaml").resolve()
    assert [o.kind for o in cell.obstacles] == ["mesh", "halfspace"]  # the guard, then the table
    h0 = content_hash(spec)
    assert re.fullmatch(r"sha256:[0-9a-f]{64}", h0)
    assert content_hash(spec) == h0

    def changed(path: Path, edit) -> str:
        data = path.read_bytes()
        path.write_bytes(edit(data))
        try:
            return content_hash(spec)
        finally:
            path.write_bytes(data)

    def flip_header(b: bytes) -> bytes:  # binary STL: the 80-byte header carries no geometry
        return b[:10] + bytes([b[10] ^ 0xFF]) + b[11:]

    seen = {h0}
    for path, edit in [
        (spec, lambda b: b + b"#\n"),
        (tmp_path / "meshes" / "rib.stl", flip_header),
        (tmp_path / "meshes" / "guard.stl", flip_header),
        (tmp_path / "ur5" / "robot.yaml", lambda b: b + b"\n# comment\n"),
        (tmp_path / "torch.yaml", lambda b: b + b"\n# comment\n"),
    ]:
        h = changed(path, edit)
        assert h not in seen, path
        seen.add(h)
    assert content_hash(spec) == h0  # all restored
    import pipeline

    monkeypatch.setattr(pipeline, "__version__", pipeline.__version__ + ".post1")
    assert content_hash(spec) not in seen


# ------------------------------------------------------------------------------------------------
# SIGKILL mid-batch, then resume


def _children(pid: int) -> list[int]:
    kids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                kids.append(int(d.name))
    return kids


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def test_sigkill_mid_batch_then_rerun(tmp_path):
    lib, out = tmp_path / "lib", tmp_path / "out"
    lib.mkdir()
    parts = ("offset_tee", "tee1", "tee2", "tee3")
    coarse_copy("offset_tee", lib / "offset_tee.yaml")
    for i, p in enumerate(parts[1:]):
        coarse_copy("tee", lib / f"{p}.yaml", extra="#" * i + "\n")
    # a worker holds with tee3's MCAP complete in its temp file (test hook): killed mid-batch, whatever
    # the machine's speed
    proc = start_held(["batch", lib, "-o", out, "--jobs", "2", "--quiet"], "write:tee3.mcap")
    workers = _children(proc.pid)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    proc.stderr.close()
    # the pool workers die with the batch (PR_SET_PDEATHSIG): nothing keeps writing into OUTDIR
    deadline = time.monotonic() + 30
    while any(_alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert workers and not any(_alive(w) for w in workers)

    names = listing(out)
    assert names <= expected_files(parts) and not any(n.startswith(".") for n in names)
    complete = {p for p in parts if {f"{p}{e}" for e in PART_FILES} <= names}
    assert complete != set(parts)  # really killed mid-batch (4 parts, 2 workers, first output seen)

    rerun = batch_cli(str(lib), "-o", str(out), "--jobs", "2", "--quiet")
    assert rerun.returncode == 0, rerun.stderr
    assert rerun.stdout == rerun.stderr == ""  # --quiet: nothing but errors
    assert listing(out) == expected_files(parts)
    js = json.loads((out / "summary.json").read_text())
    status = {r["part"]: r["status"] for r in js["parts"]}
    assert {p for p, s in status.items() if s == "skipped"} == complete
    assert {p for p, s in status.items() if s == "ok"} == set(parts) - complete
    for p in parts:
        plan = json.loads((out / f"{p}.plan.json").read_text())
        loaded = read_mcap(out / f"{p}.mcap")
        assert loaded.summary["cycle_time"] == plan["cycle_time"]
        assert len(loaded.trajectory) == plan["samples"]


def test_sigint_mid_batch_writes_summary_and_exits_130(tmp_path):
    lib, out = tmp_path / "lib", tmp_path / "out"
    lib.mkdir()
    parts = ("tee1", "tee2", "tee3", "tee4")
    for i, p in enumerate(parts):
        coarse_copy("tee", lib / f"{p}.yaml", extra="#" * i + "\n")
    # tee4's plan holds at its bridges stage (test hook) until the batch is interrupted
    proc = start_held(["batch", lib, "-o", out, "--jobs", "2", "--quiet"], "plan:tee4:bridges")
    proc.send_signal(signal.SIGINT)  # the batch process only, as `kill -INT`
    _, err = proc.communicate(timeout=60)
    err = err.decode()
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1] == "seamplan: interrupted" and "Traceback" not in err
    js = json.loads((out / "summary.json").read_text())
    status = {r["part"]: r["status"] for r in js["parts"]}
    assert set(status) == set(parts) and "cancelled" in status.values()
    done = {p for p, s in status.items() if s == "ok"}
    assert done and set(status.values()) <= {"ok", "cancelled"}
    # complete parts only (the cancelled ones may have left nothing or a complete mcap/plan.json pair,
    # never a .hash), no temp files
    names = listing(out)
    assert not any(n.startswith(".") for n in names)
    assert {n for n in names if n.endswith(".hash")} == {f"{p}.hash" for p in done}
    assert names <= expected_files(parts)


# ------------------------------------------------------------------------------------------------
# a worker process that dies (segfault, OOM kill) fails only its own part


def crashing_task(part: Part, parent_pid: int | None = None) -> PartResult:
    """Stand-in task: dies hard for the part called ``crash``, succeeds instantly otherwise."""
    if part.name == "crash":
        os._exit(7)
    return PartResult(part.name, str(part.spec), "ok", wall_time=0.0)


def test_dead_worker_fails_only_its_part(tmp_path):
    lib = tmp_path / "lib"
    lib.mkdir()
    for n in ("a", "b", "crash", "d"):
        (lib / f"{n}.yaml").write_text("{}\n")
    res = run_batch(lib, tmp_path / "out", jobs=2, task=crashing_task)
    st = {r.part: (r.status, r.error) for r in res.rows}
    assert st["crash"][0] == "failed" and "worker process died" in st["crash"][1]
    assert all(st[n] == ("ok", "") for n in ("a", "b", "d"))


# ------------------------------------------------------------------------------------------------
# discovery, naming, bad input of the batch command itself


def test_discover_folder_glob_recursive_and_dedup(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "dir.yaml").mkdir()  # a folder named like a spec is not a spec
    for rel in ("a.yaml", "b.yml", "c.txt", "sub/d.yaml"):
        (tmp_path / rel).write_text("{}\n")
    os.symlink("a.yaml", tmp_path / "a_link.yaml")  # same file twice: planned once
    names = lambda ps: sorted(p.relative_to(tmp_path).as_posix() for p in ps)  # noqa: E731
    assert names(discover_specs(tmp_path)) == ["a.yaml", "b.yml"]
    assert names(discover_specs(tmp_path, recursive=True)) == ["a.yaml", "b.yml", "sub/d.yaml"]
    assert names(discover_specs(f"{tmp_path}/**/*.yaml")) == ["a.yaml", "sub/d.yaml"]
    assert names(discover_specs(tmp_path / "b.yml")) == ["b.yml"]
    (tmp_path / "only_sub" / "x").mkdir(parents=True)
    (tmp_path / "only_sub" / "x" / "e.yaml").write_text("{}\n")
    with pytest.raises(BatchError, match="no spec files.*add --recursive"):
        discover_specs(tmp_path / "only_sub")
    assert names(discover_specs(tmp_path / "only_sub", recursive=True)) == ["only_sub/x/e.yaml"]


def test_part_names_disambiguate_same_stem(tmp_path):
    specs = [
        Path("/lib/a/tee.yaml"),
        Path("/lib/b/tee.yaml"),
        Path("/lib/b/x/tee.yaml"),
        Path("/lib/c/lat.yaml"),
    ]
    parts = name_parts(specs, tmp_path)
    assert {p.name: p.spec for p in parts} == {
        "a__tee": specs[0],
        "b__tee": specs[1],
        "b__x__tee": specs[2],
        "lat": specs[3],
    }
    assert all(p.mcap == tmp_path / f"{p.name}.mcap" for p in parts)
    with pytest.raises(BatchError, match="part name 'tee'.*rename"):
        name_parts([Path("/lib/tee.yaml"), Path("/lib/tee.yml")], tmp_path)


def test_second_batch_on_same_outdir_is_refused(library, tmp_path):
    import fcntl

    out = tmp_path / "out"
    out.mkdir()
    fd = os.open(out, os.O_RDONLY | os.O_DIRECTORY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)  # as a running batch holds it
        assert_one_line_error(batch_cli(str(library), "-o", str(out)), 4, "another seamplan batch")
    finally:
        os.close(fd)
    assert listing(out) == set()


def test_bad_batch_input_one_line_errors(library, tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert_one_line_error(batch_cli(str(empty), "-o", str(tmp_path / "o1")), 2, "no spec files")
    assert_one_line_error(
        batch_cli(str(tmp_path / "nothing*.yaml"), "-o", str(tmp_path / "o2")), 2, "matched no"
    )
    assert_one_line_error(
        batch_cli(str(tmp_path / "missing"), "-o", str(tmp_path / "o3")), 2, "no such folder"
    )
    assert not any((tmp_path / o).exists() for o in ("o1", "o2", "o3"))  # nothing created
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    assert_one_line_error(batch_cli(str(library), "-o", str(a_file)), 4, "is an existing file")
    assert_one_line_error(batch_cli(str(library), "-o", str(a_file / "out")), 4, "a parent is a file")
    assert a_file.read_text() == "x"
    assert_one_line_error(
        batch_cli(str(library), "-o", str(tmp_path / "o4"), "--scheduler", "nowhere"), 2, "valid: tcp://"
    )
    assert not (tmp_path / "o4").exists()


# ------------------------------------------------------------------------------------------------
# issue 12: damaged outputs, glob through a symlink loop, parts with nothing reachable


def _truncate(path: Path, keep: float | int) -> None:
    data = path.read_bytes()
    n = int(len(data) * keep) if isinstance(keep, float) else len(data) + keep
    path.write_bytes(data[:n])


def _damage(out: Path, how: str) -> None:
    """Damage ``tee``'s outputs in ``out`` (``offset_tee``'s are the "another part's" files)."""
    tee, other = out / "tee", out / "offset_tee"
    if how == "mcap emptied":
        (out / "tee.mcap").write_bytes(b"")
    elif how == "mcap truncated to half":
        _truncate(out / "tee.mcap", 0.5)
    elif how == "mcap lost its last 8 bytes":
        _truncate(out / "tee.mcap", -8)
    elif how == "mcap cut and padded to its size":
        data = (out / "tee.mcap").read_bytes()
        (out / "tee.mcap").write_bytes(data[: len(data) // 2] + b"\0" * (len(data) - len(data) // 2))
    elif how == "plan.json emptied":
        (out / "tee.plan.json").write_text("")
    elif how == "plan.json truncated":
        _truncate(out / "tee.plan.json", 0.5)
    elif how == "plan.json is another part's":
        shutil.copy(f"{other}.plan.json", f"{tee}.plan.json")
    elif how == "plan.json edited, still valid JSON":
        d = json.loads((out / "tee.plan.json").read_text())
        d["reconfigurations"] += 1
        (out / "tee.plan.json").write_text(json.dumps(d, indent=2) + "\n")
    elif how == "mcap and plan.json are another part's":
        shutil.copy(f"{other}.mcap", f"{tee}.mcap")
        shutil.copy(f"{other}.plan.json", f"{tee}.plan.json")
    elif how == "hash truncated":
        _truncate(out / "tee.hash", 0.5)
    elif how == "hash emptied":
        (out / "tee.hash").write_text("")
    elif how == "hash is another part's":
        shutil.copy(f"{other}.hash", f"{tee}.hash")
    else:
        raise AssertionError(how)


DAMAGES = (
    "mcap emptied",
    "mcap truncated to half",
    "mcap lost its last 8 bytes",
    "mcap cut and padded to its size",
    "plan.json emptied",
    "plan.json truncated",
    "plan.json is another part's",
    "plan.json edited, still valid JSON",
    "mcap and plan.json are another part's",
    "hash truncated",
    "hash emptied",
    "hash is another part's",
)


def assert_part_intact(out: Path, name: str, spec: Path) -> None:
    from pipeline.io.plan_json import without_timings

    loaded = read_mcap(out / f"{name}.mcap")  # the full read
    plan = json.loads((out / f"{name}.plan.json").read_text())
    assert without_timings(plan) == loaded.summary
    assert json.loads((out / f"{name}.hash").read_text())["content_hash"] == content_hash(spec)


def test_resume_replans_damaged_outputs(pool_run, library, tmp_path):
    """A re-run re-plans a part whose MCAP, plan.json or sidecar was emptied, truncated or swapped."""
    _, out0, _ = pool_run
    lib = tmp_path / "lib"
    lib.mkdir()
    for name in GOOD:
        shutil.copy(library / f"{name}.yaml", lib)
    for how in DAMAGES:
        out = tmp_path / f"out-{re.sub(r'[^a-z]+', '-', how)}"
        out.mkdir()
        for f in expected_files(GOOD) - {"summary.csv", "summary.json"}:
            shutil.copy2(out0 / f, out / f)
        assert {r.status for r in run_batch(lib, out, jobs=1).rows} == {"skipped"}, how
        before = mtimes(out, ["offset_tee"])
        _damage(out, how)
        res = run_batch(lib, out, jobs=1)
        assert {r.part: r.status for r in res.rows} == {"offset_tee": "skipped", "tee": "ok"}, how
        assert res.exit_code == 0
        assert mtimes(out, ["offset_tee"]) == before, how  # the intact part is not touched
        assert listing(out) == expected_files(GOOD), how
        assert_part_intact(out, "tee", lib / "tee.yaml")
        # and now it is up to date again
        assert {r.status for r in run_batch(lib, out, jobs=1).rows} == {"skipped"}, how


def test_cli_resume_after_truncated_mcap(pool_run, library, tmp_path):
    _, out0, _ = pool_run
    lib, out = tmp_path / "lib", tmp_path / "out"
    lib.mkdir()
    for name in GOOD:
        shutil.copy(library / f"{name}.yaml", lib)
    shutil.copytree(out0, out)
    _truncate(out / "tee.mcap", 0.9)
    proc = batch_cli(str(lib), "-o", str(out), "--json")
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    assert {r["part"]: r["status"] for r in json.loads(proc.stdout)["parts"]} == {
        "offset_tee": "skipped",
        "tee": "ok",
    }
    assert listing(out) == expected_files(GOOD)
    assert_part_intact(out, "tee", lib / "tee.yaml")


def test_up_to_date_check_is_cheap_and_reads_no_messages(pool_run, library, monkeypatch):
    """The MCAP check reads the summary section and the metadata records, not the messages."""
    from mcap.reader import SeekingReader

    from pipeline.app.parts import embedded_summary

    _, out, _ = pool_run
    full = read_mcap(out / "tee.mcap").summary

    def no(*_a, **_k):
        raise AssertionError("the up-to-date check read the messages")

    monkeypatch.setattr(SeekingReader, "iter_messages", no)
    monkeypatch.setattr(SeekingReader, "iter_decoded_messages", no)
    emb = embedded_summary(out / "tee.mcap")
    assert emb == full
    assert embedded_summary(out / "nothing.mcap") is None
    assert embedded_summary(out / "tee.plan.json") is None  # not an MCAP


def test_glob_through_symlink_loop_finds_each_spec_once(library, tmp_path):
    lib = tmp_path / "lib"
    (lib / "sub").mkdir(parents=True)
    shutil.copy(library / "tee.yaml", lib / "tee.yaml")
    shutil.copy(library / "offset_tee.yaml", lib / "sub" / "offset_tee.yaml")
    os.symlink(".", lib / "self")  # a link to itself
    os.symlink("..", lib / "sub" / "up")  # a link to its parent
    os.symlink("../..", lib / "sub" / "top")  # to the folder holding lib (nothing else in it)
    names = lambda ps: sorted(p.relative_to(lib).as_posix() for p in ps)  # noqa: E731
    for pattern in ("**/*.yaml", "**/*.y*ml", "**", "**/sub/*.yaml"):
        got = names(discover_specs(f"{lib}/{pattern}"))
        want = ["sub/offset_tee.yaml"] if "sub" in pattern else ["sub/offset_tee.yaml", "tee.yaml"]
        assert got == want, pattern
    assert names(discover_specs(lib, recursive=True)) == ["sub/offset_tee.yaml", "tee.yaml"]
    # the CLI, with a relative glob as a user types it
    proc = seamplan("batch", "lib/**/*.yaml", "-o", "out", "--jobs", "1", "--json", cwd=tmp_path, timeout=120)
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    assert [r["part"] for r in json.loads(proc.stdout)["parts"]] == ["offset_tee", "tee"]
    assert listing(tmp_path / "out") == expected_files(GOOD)


def far_tee(dst: Path) -> Path:
    """The tee 1.5 m in front of the robot (a UR5 reaches 0.85 m): plausible, nothing reachable."""
    coarse_copy("tee", dst)
    text, n = re.subn(r"pose: \{xyz: \[460, 0, 0\]", "pose: {xyz: [1500, 0, 0]", dst.read_text())
    assert n == 1
    dst.write_text(text.replace("name: tee\n", f"name: {dst.stem}\n"))
    return dst


def test_unreachable_part_has_its_own_status_files_and_exit_code(library, tmp_path):
    lib, out = tmp_path / "lib", tmp_path / "out"
    lib.mkdir()
    shutil.copy(library / "tee.yaml", lib)
    far = far_tee(lib / "far_tee.yaml")
    assert seamplan("plan", far, "-o", tmp_path / "alone" / "far.mcap").returncode == 7  # as `plan` says

    proc = batch_cli(str(lib), "-o", str(out))
    err = assert_last_line_error(proc, EXIT_PART_FAILED, "1 of 2 parts have nothing reachable (far_tee)")
    assert any(line.startswith("seamplan: part far_tee: nothing to weld") for line in err), err
    assert re.search(r"│ far_tee +│ unreachable │", proc.stdout), proc.stdout
    assert "1 planned, 0 up to date, 1 unreachable, 0 failed" in proc.stdout
    # its files are written, like an ok part's, and say why
    assert listing(out) == expected_files(["far_tee", "tee"])
    assert_part_intact(out, "far_tee", far)
    plan = json.loads((out / "far_tee.plan.json").read_text())
    assert plan["welded_length"] == 0 and plan["unreachable_length"] == pytest.approx(plan["seam_length"])
    js = json.loads((out / "summary.json").read_text())
    assert js["counts"] == {"ok": 1, "skipped": 0, "unreachable": 1, "failed": 0, "cancelled": 0}
    rows = {r["part"]: r for r in csv.DictReader((out / "summary.csv").open())}
    assert rows["far_tee"]["status"] == "unreachable" and rows["far_tee"]["error"] == ""
    assert rows["far_tee"]["mcap"] == "far_tee.mcap" and float(rows["far_tee"]["cycle_time"]) == 0

    # a re-run does not re-plan it, and it still counts (same exit code every run)
    before = mtimes(out, ["far_tee", "tee"])
    proc = batch_cli(str(lib), "-o", str(out), "--json")
    assert proc.returncode == EXIT_PART_FAILED and "Traceback" not in proc.stderr
    assert {r["part"]: r["status"] for r in json.loads(proc.stdout)["parts"]} == {
        "far_tee": "unreachable",
        "tee": "skipped",
    }
    assert mtimes(out, ["far_tee", "tee"]) == before
    res = run_batch(lib, out, jobs=1, force=True)
    assert {r.part: r.status for r in res.rows} == {"far_tee": "unreachable", "tee": "ok"}
    assert res.exit_code == EXIT_PART_FAILED
    with pytest.raises(batch.PartsFailed, match="1 of 2 parts have nothing reachable"):
        res.raise_for_failures()


def assert_last_line_error(proc, code: int, *needles) -> list[str]:
    """Exit ``code``, no traceback, the last stderr line the one-line error holding every needle."""
    assert proc.returncode == code, proc.stderr
    assert "Traceback" not in proc.stderr
    err = proc.stderr.strip().splitlines()
    assert err[-1].startswith("seamplan: error: "), err
    for n in needles:
        assert n in err[-1], (n, err[-1])
    return err
