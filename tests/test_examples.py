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


COVERED = ["01_plan_tee.py", "03_read_mcap.py"]
