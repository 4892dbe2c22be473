"""What is in a trajectory file: robot, duration, segments, topics, metadata, attachments, plan.json match."""

from __future__ import annotations

import json
import math
from pathlib import Path

from pipeline.errors import ExportError
from pipeline.io.atomic import one_line
from pipeline.io.mcap_read import read_mcap
from pipeline.io.plan_json import plan_json_path, without_timings


def _fin(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def inspect_mcap(path: str | Path) -> dict:
    """Summary of a seamplan MCAP file as a JSON-ready dict.

    Keys: ``file``, ``size_bytes``, ``robot``, ``tool``, ``spec_file``, ``duration`` [s], ``samples``,
    ``rate`` [Hz], ``joint_names``, ``reconfigurations`` (int or None), ``num_optimal`` (str or None),
    ``cycle_time`` [s] (from the summary, or None), ``segments`` (kind, label, t0, t1 [s], seam, s0, s1
    [m], i0, i1, samples), ``topics`` (topic, schema, schema_encoding, message_encoding, messages),
    ``messages`` (total), ``metadata`` (record name -> sorted keys), ``attachments`` (name, bytes),
    ``plan_record`` (bool: the file stands alone), ``plan_json`` (``match``: ``<OUT>.plan.json`` is this
    plan's summary plus its timings; ``differs``; ``missing``).

    Raises:
        ExportError: the file is missing, not an MCAP file, or not written by seamplan.
    """
    from mcap.reader import make_reader

    p = Path(path)
    loaded = read_mcap(p)
    traj, meta, summ = loaded.trajectory, loaded.metadata, loaded.summary
    try:
        with open(p, "rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            records = {m.name: sorted(m.metadata) for m in reader.iter_metadata()}
            if summary is None or summary.statistics is None:  # no summary section: count by reading
                counts: dict[str, int] = {}
                chans: dict[str, tuple[str, str, str]] = {}
                for schema, channel, _msg in reader.iter_messages():
                    counts[channel.topic] = counts.get(channel.topic, 0) + 1
                    chans[channel.topic] = (
                        schema.name if schema else "",
                        schema.encoding if schema else "",
                        channel.message_encoding,
                    )
                topics = [
                    {
                        "topic": t,
                        "schema": s,
                        "schema_encoding": se,
                        "message_encoding": me,
                        "messages": counts[t],
                    }
                    for t, (s, se, me) in sorted(chans.items())
                ]
                attachments = []
            else:
                cmc = summary.statistics.channel_message_counts
                topics = []
                for cid, ch in sorted(summary.channels.items()):
                    sc = summary.schemas.get(ch.schema_id)
                    topics.append(
                        {
                            "topic": ch.topic,
                            "schema": sc.name if sc else "",
                            "schema_encoding": sc.encoding if sc else "",
                            "message_encoding": ch.message_encoding,
                            "messages": int(cmc.get(cid, 0)),
                        }
                    )
                attachments = [
                    {"name": a.name, "bytes": int(a.data_size)} for a in summary.attachment_indexes
                ]
    except Exception as err:
        raise ExportError(f"{p}: not a readable MCAP file ({one_line(err)})") from None
    rec = summ.get("reconfigurations", meta.get("reconfigurations"))
    segs = []
    for info in traj.segments:
        d = {
            "kind": info.kind,
            "label": info.label,
            "t0": info.t0,
            "t1": info.t1,
            "samples": int(info.k1 - info.k0),
        }
        if info.kind == "track":
            d.update(seam=info.seam, s0=_fin(info.s0), s1=_fin(info.s1), i0=info.i0, i1=info.i1)
        else:
            d["reason"] = info.reason
        segs.append(d)
    return {
        "file": str(p),
        "size_bytes": p.stat().st_size,
        "robot": meta.get("robot", summ.get("robot")),
        "tool": meta.get("tool", summ.get("tool")),
        "spec_file": meta.get("spec_file"),
        "duration": traj.duration,
        "samples": len(traj),
        "rate": traj.rate,
        "joint_names": list(traj.joint_names),
        "reconfigurations": None if rec is None else int(rec),
        "num_optimal": summ.get("num_optimal", meta.get("num_optimal")),
        "cycle_time": summ.get("cycle_time"),
        "segments": segs,
        "topics": topics,
        "messages": sum(t["messages"] for t in topics),
        "metadata": records,
        "attachments": attachments,
        "plan_record": loaded.record is not None,
        "plan_json": _plan_json_state(p, summ),
    }


def _plan_json_state(mcap: Path, embedded: dict) -> str:
    """``match``, ``differs`` or ``missing``: does ``<OUT>.plan.json`` belong to this file?"""
    pj = plan_json_path(mcap)
    try:
        data = json.loads(pj.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return "missing"
    except (OSError, ValueError):
        return "differs"
    return "match" if isinstance(data, dict) and without_timings(data) == embedded else "differs"


__all__ = ["inspect_mcap"]
