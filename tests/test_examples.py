"""The numbered examples run as documented (each in a fresh interpreter)."""

import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def run(name, *args, cwd):
    r = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


def test_every_example_is_covered():
    assert sorted(p.name for p in EXAMPLES.glob("[0-9][0-9]_*.py")) == sorted(COVERED)


def test_01_plan_tee_then_03_read_mcap(tmp_path):
    out = run("01_plan_tee.py", tmp_path, cwd=tmp_path)
    assert "reconfiguration" in out and (tmp_path / "tee.mcap").is_file()
    out = run("03_read_mcap.py", tmp_path / "tee.mcap", cwd=tmp_path)
    assert "/joint_trajectory:" in out and "samples at" in out


def test_02_batch_folder_then_rerun_skips(tmp_path):
    out = run("02_batch_folder.py", tmp_path, cwd=tmp_path)
    assert out.count(" ok ") == 3 and "re-run: {'ok': 0, 'skipped': 3, 'failed': 0}" in out
    assert (tmp_path / "results" / "summary.csv").is_file()


COVERED = ["01_plan_tee.py", "02_batch_folder.py", "03_read_mcap.py"]
