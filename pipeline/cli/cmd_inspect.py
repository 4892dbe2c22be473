"""``seamplan inspect``: what is in a trajectory file (robot, duration, segments, topics, sizes)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from pipeline.cli.app import app
from pipeline.errors import ExitCode


def require_file(path: Path, what: str = "an .mcap file") -> Path:
    """Exit 2 with a one-line message naming ``path`` unless it is an existing regular file."""
    if not path.exists():
        typer.echo(f"seamplan: error: {path}: no such file", err=True)
        raise typer.Exit(ExitCode.BAD_INPUT)
    if not path.is_file():
        typer.echo(f"seamplan: error: {path}: not a regular file (expected {what})", err=True)
        raise typer.Exit(ExitCode.BAD_INPUT)
    return path


def _fin(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def inspect_mcap(path: str | Path) -> dict:
    """Summary of a seamplan MCAP file as a JSON-ready dict.

    Keys: ``file``, ``size_bytes``, ``robot``, ``tool``, ``spec_file``, ``duration`` [s], ``samples``,
    ``rate`` [Hz], ``joint_names``, ``reconfigurations`` (int or None), ``num_optimal`` (str or None),
    ``cycle_time`` [s] (from the summary, or None), ``segments`` (kind, label, t0, t1 [s], seam, s0, s1
    [m], i0, i1, samples), ``topics`` (topic, schema, schema_encoding, message_encoding, messages),
    ``messages`` (total), ``metadata`` (record name -> sorted keys), ``attachments`` (name, bytes).

    Raises:
        ExportError: the file is missing, not an MCAP file, or not written by seamplan.
    """
    from mcap.reader import make_reader

    from pipeline.errors import ExportError
    from pipeline.io.atomic import one_line
    from pipeline.io.mcap_read import read_mcap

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
    }


def _size(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n} B"


def print_inspection(d: dict, console: Console) -> None:
    """Human-readable tables of an :func:`inspect_mcap` dict."""
    console.print(f"[bold]{escape(d['file'])}[/bold]  {_size(d['size_bytes'])}")
    console.print(
        f"robot {d['robot']} + {d['tool']}; spec {escape(str(d['spec_file']))}\n"
        f"duration {d['duration']:.3f} s, {d['samples']} samples at {d['rate']:g} Hz; "
        f"reconfigurations {d['reconfigurations']}, optimal branch sequences {d['num_optimal']}"
    )
    t = Table(title="segments", title_justify="left")
    for col in ("#", "kind", "label", "t0 [s]", "t1 [s]", "seam", "s [mm]", "waypoints", "reason"):
        t.add_column(escape(col))
    for k, s in enumerate(d["segments"]):
        track = s["kind"] == "track"
        srange = f"{s['s0'] * 1000:.1f}..{s['s1'] * 1000:.1f}" if track and s["s0"] is not None else ""
        t.add_row(
            str(k),
            s["kind"],
            escape(s["label"]),
            f"{s['t0']:.3f}",
            f"{s['t1']:.3f}",
            escape(s.get("seam", "")) if track else "",
            srange,
            f"{s['i0']}..{s['i1']}" if track else "",
            escape(s.get("reason", "")),
        )
    console.print(t)
    t = Table(title=f"topics ({d['messages']} messages)", title_justify="left")
    for col in ("topic", "schema", "encoding", "messages"):
        t.add_column(col, justify="right" if col == "messages" else "left")
    for tp in d["topics"]:
        t.add_row(
            tp["topic"],
            tp["schema"],
            f"{tp['message_encoding']} / {tp['schema_encoding']}",
            str(tp["messages"]),
        )
    console.print(t)
    for name, keys in d["metadata"].items():
        console.print(f"metadata [bold]{escape(name)}[/bold]: {escape(', '.join(keys))}")
    for a in d["attachments"]:
        console.print(f"attachment {escape(a['name'])}: {_size(a['bytes'])}")


@app.command("inspect")
def inspect_cmd(
    mcap: Annotated[Path, typer.Argument(help="Trajectory file written by `seamplan plan`.")],
    as_json: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
) -> None:
    """Summarise a trajectory file: robot, duration, segments, reconfigurations, topics, sizes."""
    d = inspect_mcap(require_file(mcap))
    if as_json:
        typer.echo(json.dumps(d, indent=2))
    else:
        print_inspection(d, Console())
