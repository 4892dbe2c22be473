"""``<OUT>.plan.json``: the plan summary beside the MCAP, and the part of it the MCAP embeds.

``plan.json`` is the summary with the wall-clock timings (``timings`` at the top and in every
``seams[i]``). The MCAP embeds exactly the same summary without them (:func:`without_timings`, metadata
record ``seamplan.summary``): wall-clock times differ from run to run, and an MCAP planned twice from
the same input must be byte-identical.
"""

from __future__ import annotations

import json
from pathlib import Path

from pipeline.io.atomic import write_atomic

TIMING_KEY = "timings"


def plan_json_path(mcap: str | Path) -> Path:
    """``<OUT stem>.plan.json`` next to the MCAP file."""
    mcap = Path(mcap)
    return mcap.with_name(mcap.stem + ".plan.json")


def without_timings(summary: dict) -> dict:
    """The summary without its wall-clock timings: what the MCAP embeds (key order kept)."""
    out = {k: v for k, v in summary.items() if k != TIMING_KEY}
    if isinstance(out.get("seams"), list):
        out["seams"] = [
            {k: v for k, v in s.items() if k != TIMING_KEY} if isinstance(s, dict) else s
            for s in out["seams"]
        ]
    return out


def write_json(path: str | Path, data: dict) -> Path:
    """Write ``data`` as indented JSON (key order kept), atomically."""
    text = json.dumps(data, indent=2, sort_keys=False, allow_nan=False).encode()
    return write_atomic(path, lambda f: f.write(text + b"\n"))


__all__ = ["TIMING_KEY", "plan_json_path", "without_timings", "write_json"]
