"""Issue 12, output sets: a plan's MCAP, plan.json and --candidates .npz (and a report's pictures and
index.html) change together or not at all; outputs never overwrite an input or leave ``outputs/``; a
plan that would write a huge file is refused before timing.

Every failure case checks the exit code, one ``seamplan: error:`` line, no traceback and an unchanged
(or empty) output folder.
"""

from __future__ import annotations

import errno
import fcntl
import io
import json
import os
import shutil
import signal
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest
from conftest import TEE, assert_one_line_error, run_main, start_held

import pipeline.io.atomic as atomic
from pipeline.resources import workpieces_dir

FAST = "process: {travel_speed: 8, standoff: 15, spacing: 2}"


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file in ``folder`` (names and bytes, hidden ones included)."""
    if not folder.exists():
        return {}
    return {p.name: b"<dir>" if p.is_dir() else p.read_bytes() for p in sorted(folder.iterdir())}


def tee_variant(tmp_path: Path, speed: float, name: str = "tee") -> Path:
    """The bundled tee with another travel speed [mm/s] (a different plan to the same outputs)."""
    text = TEE.read_text().replace("travel_speed: 8", f"travel_speed: {speed:g}")
    assert f"travel_speed: {speed:g}" in text
    spec = tmp_path / f"{name}_{speed:g}.yaml"
    spec.write_text(text)
    return spec


def fail_on(monkeypatch, suffix: str) -> None:
    """Writing the file whose name ends in ``suffix`` runs out of disk after 1000 bytes (ENOSPC)."""
    real = atomic.OutputSet.stage

    def stage(self, path, write):
        if str(path).endswith(suffix):

            def write(f):
                f.write(b"x" * 1000)
                raise OSError(errno.ENOSPC, "No space left on device")

        return real(self, path, write)

    monkeypatch.setattr(atomic.OutputSet, "stage", stage)


@pytest.fixture(scope="module")
def old_set(tmp_path_factory) -> Path:
    """A complete earlier plan (tee, its MCAP, plan.json and candidates) to copy into each test."""
    d = tmp_path_factory.mktemp("old")
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "pipeline",
            "plan",
            TEE,
            "-o",
            d / "t.mcap",
            "--candidates",
            d / "t.npz",
            "-q",
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    return d


def copy_old(old_set: Path, tmp_path: Path) -> Path:
    out = tmp_path / "o"
    shutil.copytree(old_set, out)
    return out


# ------------------------------------------------------------------------------------ 1. one set


def test_a_directory_named_plan_json_is_refused_before_planning(tmp_path, capsys):
    out = tmp_path / "o"
    (out / "x.plan.json").mkdir(parents=True)
    before = snapshot(out)
    r = run_main(["plan", TEE, "-o", out / "x.mcap", "-q"], capsys)
    assert_one_line_error(r, 4, "x.plan.json", "directory")
    assert snapshot(out) == before and not (out / "x.mcap").exists()


@pytest.mark.parametrize("failing", [".plan.json", ".npz"])
def test_a_failed_rename_rolls_the_set_back(old_set, tmp_path, capsys, monkeypatch, failing):
    """The MCAP is renamed first; when a later rename fails, the old MCAP comes back."""
    out = copy_old(old_set, tmp_path)
    before = snapshot(out)
    real = os.replace

    def replace_(src, dst, *a, **k):
        if str(dst).endswith(failing) and "-old." not in str(src):
            raise PermissionError(errno.EPERM, "Operation not permitted", str(dst))
        return real(src, dst, *a, **k)

    monkeypatch.setattr(atomic.os, "replace", replace_)
    spec = tee_variant(tmp_path, 10)
    r = run_main(["plan", spec, "-o", out / "t.mcap", "--candidates", out / "t.npz", "-q"], capsys)
    assert_one_line_error(r, 4, f"t{failing}", "no output changed")
    assert snapshot(out) == before


def test_a_failed_rename_into_an_empty_folder_leaves_nothing(tmp_path, capsys, monkeypatch):
    real = os.replace

    def replace_(src, dst, *a, **k):
        if str(dst).endswith(".plan.json"):
            raise OSError(errno.EIO, "Input/output error", str(dst))
        return real(src, dst, *a, **k)

    monkeypatch.setattr(atomic.os, "replace", replace_)
    out = tmp_path / "o"
    assert_one_line_error(run_main(["plan", TEE, "-o", out / "t.mcap", "-q"], capsys), 4, "t.plan.json")
    assert list(out.iterdir()) == []


@pytest.mark.parametrize("fresh", [False, True])
def test_sigint_before_the_plan_json_rename_keeps_the_old_set(old_set, tmp_path, fresh):
    """Held after plan.json's content is in its temp file (the MCAP staged already): Ctrl-C there."""
    out = tmp_path / "o" if fresh else copy_old(old_set, tmp_path)
    out.mkdir(exist_ok=True)
    before = snapshot(out)
    spec = tee_variant(tmp_path, 10)
    args = ["plan", spec, "-o", out / "t.mcap", "--candidates", out / "t.npz", "-q"]
    proc = start_held(args, "write:t.plan.json")
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert b"Traceback" not in err and err.strip().splitlines()[-1] == b"seamplan: interrupted"
    assert snapshot(out) == before


def test_the_renames_hold_an_exclusive_lock_on_the_folder(tmp_path, monkeypatch):
    """While the set is renamed into place, nobody else gets the folder's lock (concurrent runs wait)."""
    seen = []
    real = os.replace

    def replace_(src, dst, *a, **k):
        fd = os.open(atomic._lock_path(Path(dst).parent.resolve()), os.O_RDWR)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            seen.append("free")
        except BlockingIOError:
            seen.append("locked")
        finally:
            os.close(fd)
        return real(src, dst, *a, **k)

    monkeypatch.setattr(atomic.os, "replace", replace_)
    with atomic.output_set():
        atomic.write_atomic(tmp_path / "a.mcap", lambda f: f.write(b"a"))
        atomic.write_atomic(tmp_path / "a.plan.json", lambda f: f.write(b"{}"))
        assert not (tmp_path / "a.mcap").exists()  # staged only
    assert seen == ["locked", "locked"]
    assert (tmp_path / "a.mcap").read_bytes() == b"a" and (tmp_path / "a.plan.json").read_bytes() == b"{}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.mcap", "a.plan.json"]


_CTRL_C_SCRIPT = """
import os, signal, sys
from pathlib import Path
from pipeline.io import atomic
out = Path(sys.argv[1])
real = os.replace
def replace_(src, dst, *a, **k):
    os.kill(os.getpid(), signal.SIGINT)  # blocked while the set is renamed: arrives after the last one
    return real(src, dst, *a, **k)
atomic.os.replace = replace_
try:
    with atomic.output_set():
        atomic.write_atomic(out / "a.mcap", lambda f: f.write(b"a"))
        atomic.write_atomic(out / "a.plan.json", lambda f: f.write(b"{}"))
    print("NO INTERRUPT")
except KeyboardInterrupt:
    print("INTERRUPTED", sorted(p.name for p in out.iterdir()))
"""


def test_ctrl_c_during_the_renames_waits_until_the_set_is_in_place(tmp_path):
    # in a child process: a real SIGINT must never reach the test runner itself
    r = subprocess.run(
        [sys.executable, "-c", _CTRL_C_SCRIPT, str(tmp_path)], capture_output=True, text=True, timeout=120
    )
    assert r.stdout.strip() == "INTERRUPTED ['a.mcap', 'a.plan.json']", r.stdout + r.stderr


def test_named_temps_of_dead_writers_are_removed(tmp_path):
    stale = tmp_path / ".a.mcap.999999999.0badc0de.seamplan-tmp"  # no such pid
    stale.write_bytes(b"half")
    atomic.write_atomic(tmp_path / "a.mcap", lambda f: f.write(b"a"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.mcap"]


def test_two_concurrent_plans_to_the_same_output_leave_a_matching_pair(tmp_path):
    out = tmp_path / "o" / "t.mcap"
    out.parent.mkdir()
    procs = [
        subprocess.Popen(
            [sys.executable, "-m", "pipeline", "plan", tee_variant(tmp_path, v), "-o", out, "-q"],
            stderr=subprocess.PIPE,
        )
        for v in (8, 10)
    ]
    for p in procs:
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
    from pipeline.app.inspect import inspect_mcap

    assert inspect_mcap(out)["plan_json"] == "match"
    assert sorted(p.name for p in out.parent.iterdir()) == ["t.mcap", "t.plan.json"]


def test_verify_warns_when_the_plan_json_is_missing_or_differs(tee_job, tmp_path, capsys):
    from pipeline.app.verify import plan_json_warning
    from pipeline.io.mcap_read import read_mcap

    mcap = tmp_path / "t.mcap"
    shutil.copy(tee_job.mcap, mcap)
    embedded = read_mcap(mcap).summary
    assert "missing" in plan_json_warning(mcap, embedded)
    pj = tmp_path / "t.plan.json"
    other = dict(tee_job.summary, cycle_time=tee_job.summary["cycle_time"] + 1.0)
    pj.write_text(json.dumps(other))
    assert "differs" in plan_json_warning(mcap, embedded)
    pj.write_text("{not json")
    assert "unreadable" in plan_json_warning(mcap, embedded)
    shutil.copy(tee_job.plan_json, pj)
    assert plan_json_warning(mcap, embedded) is None  # its own summary (+ timings): no warning
    pj.write_text(json.dumps(other))
    rc, _out, err = run_main(["verify", mcap], capsys)
    assert rc == 0, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("seamplan: warning: ") and "differs" in lines[0], err


# ------------------------------------------------------------------------------------ 2. disk full


@pytest.mark.parametrize("failing", [".mcap", ".npz", ".plan.json"])
def test_disk_full_on_any_file_of_the_set_leaves_nothing(tmp_path, capsys, monkeypatch, failing):
    fail_on(monkeypatch, failing)
    out = tmp_path / "o"
    r = run_main(["plan", TEE, "-o", out / "t.mcap", "--candidates", out / "t.npz", "-q"], capsys)
    assert_one_line_error(r, 4, "No space left", f"t{failing}")
    assert list(out.iterdir()) == []


def test_disk_full_keeps_an_old_set(old_set, tmp_path, capsys, monkeypatch):
    out = copy_old(old_set, tmp_path)
    before = snapshot(out)
    fail_on(monkeypatch, ".plan.json")
    r = run_main(
        ["plan", tee_variant(tmp_path, 10), "-o", out / "t.mcap", "--candidates", out / "t.npz", "-q"], capsys
    )
    assert_one_line_error(r, 4, "No space left", "t.plan.json")
    assert snapshot(out) == before


def test_discard_does_not_raise_when_the_buffered_bytes_cannot_be_flushed(tmp_path):
    class Full(io.FileIO):
        def write(self, b):
            raise OSError(errno.ENOSPC, "No space left on device")

    a = atomic.AtomicFile(tmp_path / "x.mcap")
    fd = os.dup(a.file.fileno())
    a.file.close()
    a.file = io.BufferedWriter(Full(fd, "wb"))
    a.file.write(b"x" * 100)  # stays in the buffer: close() flushes it and hits ENOSPC
    a.discard()  # must not raise
    assert a.file.closed
    assert list(tmp_path.iterdir()) == []


def test_report_disk_full_writes_no_picture(tee_job, tmp_path, capsys, monkeypatch):
    out = tmp_path / "rep"
    fail_on(monkeypatch, "scene.png")  # the last picture: the others are complete by then
    assert_one_line_error(run_main(["report", tee_job.mcap, "-o", out, "-q"], capsys), 4, "No space left")
    assert not out.exists()
    out.mkdir()
    (out / "index.html").write_text("old")
    fail_on(monkeypatch, "index.html")
    assert_one_line_error(run_main(["report", tee_job.mcap, "-o", out, "-q"], capsys), 4, "No space left")
    assert snapshot(out) == {"index.html": b"old"}


# ------------------------------------------------------------------------ 3. never escape or clobber


def test_output_must_end_in_mcap(tmp_path, capsys):
    spec = tmp_path / "x.yaml"
    shutil.copy(TEE, spec)
    before = snapshot(tmp_path)
    assert_one_line_error(run_main(["plan", spec, "-o", spec, "-q"], capsys), 2, "x.yaml", ".mcap")
    assert snapshot(tmp_path) == before


def test_candidates_may_not_overwrite_the_spec(tmp_path, capsys):
    spec = tmp_path / "x.yaml"
    shutil.copy(TEE, spec)
    before = snapshot(tmp_path)
    r = run_main(["plan", spec, "-o", tmp_path / "x.mcap", "--candidates", spec, "-q"], capsys)
    assert_one_line_error(r, 2, "overwrite an input", "the spec", "x.yaml")
    assert snapshot(tmp_path) == before


def test_outputs_may_not_overwrite_a_mesh_or_each_other(tmp_path, capsys):
    shutil.copy(workpieces_dir() / "rib_fillet.yaml", tmp_path / "rib.yaml")
    shutil.copytree(workpieces_dir() / "meshes", tmp_path / "meshes")
    mesh = tmp_path / "meshes" / "rib.stl"
    before = mesh.read_bytes()
    r = run_main(
        ["plan", tmp_path / "rib.yaml", "-o", tmp_path / "r.mcap", "--candidates", mesh, "-q"], capsys
    )
    assert_one_line_error(r, 2, "overwrite an input", "rib.stl", "mesh")
    assert mesh.read_bytes() == before
    r = run_main(
        ["plan", TEE, "-o", tmp_path / "r.mcap", "--candidates", tmp_path / "r.plan.json", "-q"], capsys
    )
    assert_one_line_error(r, 2, "r.plan.json", "another output")
    assert not (tmp_path / "r.mcap").exists()


@pytest.mark.parametrize("name", ["../../escaped", "/tmp/abs", "a/b", "..", "x\\y"])
def test_default_output_never_leaves_outputs(name):
    from pipeline.app.job import default_output
    from pipeline.cell.load import load_spec

    p = default_output(replace(load_spec(TEE), name=name))
    assert p.parent == Path("outputs") and p.suffix == ".mcap" and p.name not in (".mcap", "..mcap")
    assert "/" not in p.name and "\\" not in p.name and not p.name.startswith(".")


# ------------------------------------------------------------------------------ 4. size estimate


def test_a_huge_trajectory_is_refused_before_timing(tmp_path, capsys, monkeypatch):
    import pipeline.app.job as job

    monkeypatch.setattr(job, "MAX_SAMPLES", 500)  # the tee's tracks alone are ~2000 samples at 125 Hz
    out = tmp_path / "o"
    r = run_main(["plan", TEE, "-o", out / "t.mcap", "-q"], capsys)
    assert_one_line_error(r, 2, "samples", "process.travel_speed", "output.rate", "MB")
    assert list(out.iterdir()) == []


def test_travel_speed_in_the_wrong_units_is_refused(tmp_path, capsys):
    """0.008 in a mm spec (meant: 8 mm/s) would write a GB-sized MCAP; refused (here or by the loader)."""
    spec = tee_variant(tmp_path, 0.008)
    out = tmp_path / "o"
    assert_one_line_error(run_main(["plan", spec, "-o", out / "t.mcap", "-q"], capsys), 2, "travel_speed")
    assert not out.exists() or list(out.iterdir()) == []
