"""Plan a small part library: copy three bundled workpieces into a folder and batch them.

Run: python examples/02_batch_folder.py [WORK_DIR] [--dask]
  (--dask runs the same batch on a dask.distributed LocalCluster instead of the process pool)
"""

import re
import shutil
import sys
import tempfile
from pathlib import Path

from pipeline.app.batch import run_batch
from pipeline.resources import workpieces_dir


def main() -> None:
    """Copy three workpieces into a library folder, batch them, then re-run (everything is skipped)."""
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    work = Path(args[0]) if args else Path(tempfile.mkdtemp())
    library = work / "parts"
    library.mkdir(parents=True, exist_ok=True)
    for name in ("tee", "offset_tee", "paper_path"):
        text = (workpieces_dir() / f"{name}.yaml").read_text()
        (library / f"{name}.yaml").write_text(
            re.sub(r"spacing: [0-9.]+", "spacing: 2", text)
        )  # coarser: faster
    shutil.copytree(workpieces_dir() / "meshes", library / "meshes", dirs_exist_ok=True)

    result = run_batch(
        library, work / "results", jobs=2, scheduler="local-cluster" if "--dask" in sys.argv else None
    )
    for row in result.rows:
        print(
            f"{row.part:12s} {row.status:8s} reconfigurations={row.reconfigurations} "
            f"cycle={row.cycle_time} s wall={row.wall_time} s {row.error}"
        )
    print(f"summary: {result.summary_csv}")
    again = run_batch(library, work / "results", jobs=2)  # a re-run skips parts whose inputs did not change
    print("re-run:", {s: again.count(s) for s in ("ok", "skipped", "failed")})


if __name__ == "__main__":  # the process pool spawns workers that import this file
    main()
