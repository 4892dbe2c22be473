"""YAML input checked with pydantic and reported as one line.

Format: ``<file>: <key.path>: <problem> (valid: ...) [line N]``.

This is the one home of the error format for every YAML file seamplan reads (cell specs, robot and tool
files): :func:`read_yaml` reads a file and refuses duplicate keys, :func:`validate` runs a pydantic
model (``extra='forbid'``: an unknown key gets a "did you mean") and turns the first problem into one
line naming the file, the key path, the valid choices and the line number. The error class is the
caller's (:class:`~pipeline.errors.SpecError` for specs, :class:`~pipeline.errors.RobotModelError`
for robot and tool files).
"""

from __future__ import annotations

import difflib
import re
import stat
import typing
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError

from pipeline.errors import SeamplanError, SpecError


class Loader(yaml.SafeLoader):
    """PyYAML's safe loader, but ``1e-6`` is a float as in YAML 1.2 (YAML 1.1 wants ``1.0e-6``)."""


Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


#: Deepest nesting of sequences/mappings a YAML file may have (a spec needs about 6 levels).
MAX_YAML_DEPTH = 64
#: Most nodes a YAML file may have once every alias is expanded (a "billion laughs" file has 10^9).
MAX_YAML_NODES = 1_000_000


class _YAMLLimit(Exception):
    """A YAML file over :data:`MAX_YAML_DEPTH` / :data:`MAX_YAML_NODES` (problem, mark or None)."""

    def __init__(self, problem: str, mark=None) -> None:
        super().__init__(problem)
        self.problem, self.mark = problem, mark


class _BoundedLoader(Loader):
    """:class:`Loader` composing at most :data:`MAX_YAML_DEPTH` levels deep."""

    _depth = 0

    def compose_node(self, parent, index):  # noqa: D102 - PyYAML's composer, with a depth bound
        self._depth += 1
        try:
            if self._depth > MAX_YAML_DEPTH:
                raise _YAMLLimit(
                    f"nesting deeper than {MAX_YAML_DEPTH} levels (valid: at most {MAX_YAML_DEPTH})",
                    self.peek_event().start_mark,
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def _expanded_size(root: yaml.Node | None) -> None:
    """Refuse a node graph over :data:`MAX_YAML_NODES` nodes with aliases expanded, or a cyclic one.

    Iterative and memoised per node (an alias shares its anchor's node), so a billion-laughs file is
    measured in microseconds, not expanded.
    """
    if root is None:
        return
    size: dict[int, int] = {}
    on_path: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        nid = id(node)
        kids: list[yaml.Node] = []
        if isinstance(node, yaml.SequenceNode):
            kids = list(node.value)
        elif isinstance(node, yaml.MappingNode):
            kids = [x for kv in node.value for x in kv]
        if done:
            on_path.discard(nid)
            n = 1 + sum(size[id(k)] for k in kids)
            if n > MAX_YAML_NODES:
                raise _YAMLLimit(
                    f"more than {MAX_YAML_NODES} nodes once aliases are expanded (anchors/aliases nested "
                    f"too deep; valid: at most {MAX_YAML_NODES} nodes)",
                    node.start_mark,
                )
            size[nid] = n
            continue
        if nid in size:
            continue
        on_path.add(nid)
        stack.append((node, True))
        for k in kids:
            if id(k) in on_path:
                raise _YAMLLimit(
                    "an alias refers to a node that contains it (recursive anchor)",
                    k.start_mark,
                )
            if id(k) not in size:
                stack.append((k, False))


class StrictModel(BaseModel):
    """Base of every input model: unknown keys are errors, instances are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True)


def keypath(loc: tuple) -> str:
    """``("a", 0, "b")`` -> ``"a[0].b"`` (``"<root>"`` for the empty path)."""
    out = ""
    for p in loc:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            out += ("." if out else "") + str(p)
    return out or "<root>"


def _node_at(node: yaml.Node | None, loc: tuple) -> yaml.Node | None:
    """The YAML node at a key path (for line numbers); the deepest one found."""
    best = node
    for p in loc:
        if isinstance(node, yaml.MappingNode) and isinstance(p, str):
            nxt = None
            for k, v in node.value:
                if getattr(k, "value", None) == p:
                    nxt = v if loc[-1] != p else k
                    break
            if nxt is None:
                return best
            node = nxt
        elif isinstance(node, yaml.SequenceNode) and isinstance(p, int) and p < len(node.value):
            node = node.value[p]
        else:
            return best
        best = node
    return best


class Reporter:
    """Builds one-line SpecErrors: ``<file>: <key.path>: <problem> (valid: ...) [line N]``."""

    def __init__(self, source: Path, root: yaml.Node | None, cls: type[SeamplanError] = SpecError) -> None:
        self.source = source
        self.root = root
        self.cls = cls

    def error(self, loc: tuple | str, problem: str, valid: str | None = None, cls=None) -> Exception:
        """The one-line error (class ``cls``, default the reporter's) for key path ``loc``."""
        if isinstance(loc, str):
            key, line = loc, None
        else:
            key = keypath(loc)
            node = _node_at(self.root, loc) if loc else None
            line = node.start_mark.line + 1 if node is not None else None
        msg = f"{self.source}: {key}: {problem}"
        if valid:
            msg += f" (valid: {valid})"
        if line is not None:
            msg += f" [line {line}]"
        return (cls or self.cls)(" ".join(msg.split()))


def _unwrap_model(tp: Any) -> type[BaseModel] | None:
    """The pydantic model inside an annotation (Optional, list, Annotated), if any."""
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return tp
    for a in typing.get_args(tp):
        m = _unwrap_model(a)
        if m is not None:
            return m
    return None


def _is_mapping(tp: Any) -> bool:
    """True for a ``dict[...]`` annotation (also inside Optional/Annotated): its keys are data, not fields."""
    if typing.get_origin(tp) is dict:
        return True
    return any(_is_mapping(a) for a in typing.get_args(tp) if a is not type(None))


def _model_at(root: type[BaseModel], loc: tuple) -> type[BaseModel] | None:
    model: type[BaseModel] | None = root
    data_key = False  # the next string in loc is a key of a dict field (e.g. a link name)
    for p in loc:
        if isinstance(p, int):
            continue
        if data_key:
            data_key = False
            continue
        if model is None or p not in model.model_fields:
            return None
        ann = model.model_fields[p].annotation
        data_key = _is_mapping(ann)
        model = _unwrap_model(ann)
    return model


def _pydantic_problem(root: type[BaseModel], err: dict) -> tuple[tuple, str, str | None]:
    loc = tuple(err["loc"])
    typ = err["type"]
    if typ == "extra_forbidden":
        key = str(loc[-1])
        parent = _model_at(root, loc[:-1])
        valid_keys = list(parent.model_fields) if parent else []
        close = difflib.get_close_matches(key, valid_keys, n=1, cutoff=0.6)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        return loc, f"unknown key '{key}'{hint}", ", ".join(valid_keys) or None
    if typ == "missing":
        return loc, f"missing required key '{loc[-1]}'", None
    msg = err["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    if typ not in ("value_error", "assertion_error"):
        inp = err.get("input")
        if not isinstance(inp, dict | list):
            msg += f", got {inp!r}"
    return loc, msg, None


def check_duplicate_keys(node: yaml.Node | None, source: Path, path: str = "", cls=SpecError) -> None:
    """Refuse duplicate mapping keys (YAML keeps the last silently: a second `obstacles:` drops the first)."""
    if isinstance(node, yaml.MappingNode):
        seen: dict[str, int] = {}
        for k, v in node.value:
            key = str(k.value)
            here = f"{path}.{key}" if path else key
            if key in seen:
                raise cls(
                    f"{source}: {here}: duplicate key (first at line {seen[key]}, again at line "
                    f"{k.start_mark.line + 1}); merge them into one"
                )
            seen[key] = k.start_mark.line + 1
            check_duplicate_keys(v, source, here, cls)
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            check_duplicate_keys(v, source, f"{path}[{i}]", cls)


def read_yaml(
    path: str | Path, cls: type[SeamplanError] = SpecError, what: str = "file", *, text: str | None = None
) -> tuple[Any, Reporter]:
    """Read a YAML file: (data, reporter with the node tree for line numbers).

    With ``text`` the YAML is that text (e.g. a copy stored in a plan file) and ``path`` only names it
    in messages; the file system is not touched.

    Raises ``cls`` (one line) for an unreadable file, a YAML syntax error (with line and column), a
    duplicate key (YAML itself keeps the last one silently), nesting deeper than
    :data:`MAX_YAML_DEPTH` and more than :data:`MAX_YAML_NODES` nodes with aliases expanded (a
    "billion laughs" file) or a recursive alias.
    """
    if text is not None:
        source = Path(path)
    else:
        try:
            source = Path(path).expanduser().resolve()
        except (RuntimeError, OSError) as e:  # e.g. a symlink loop
            raise cls(f"{path}: cannot resolve the {what} path ({e})") from None
        try:
            if not stat.S_ISREG(source.stat().st_mode):  # stat, not open: opening a FIFO blocks
                raise cls(f"{source}: not a regular file (a device, FIFO or folder); give a {what} file")
            text = source.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise cls(f"{source}: file not found") from None
        except (OSError, UnicodeDecodeError) as e:
            raise cls(f"{source}: cannot read: {e}") from None
    try:
        loader = _BoundedLoader(text)
        try:
            root = loader.get_single_node()
            _expanded_size(root)
            data = None if root is None else loader.construct_document(root)
        finally:
            loader.dispose()
    except _YAMLLimit as e:
        where = f" [line {e.mark.line + 1}]" if e.mark is not None else ""
        raise cls(f"{source}: <yaml>: {e.problem}{where}") from None
    except RecursionError:  # not reached within MAX_YAML_DEPTH; a last guard for one line
        raise cls(f"{source}: <yaml>: nesting too deep (valid: at most {MAX_YAML_DEPTH} levels)") from None
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "unknown position"
        problem = " ".join(str(e.problem or e.context or "syntax error").split())
        raise cls(f"{source}: <yaml>: YAML syntax error at {where}: {problem}") from None
    except yaml.YAMLError as e:
        raise cls(f"{source}: <yaml>: YAML error: {' '.join(str(e).split())}") from None
    check_duplicate_keys(root, source, cls=cls)
    return data, Reporter(source, root, cls)


def validate(model: type[BaseModel], data: Any, rep: Reporter, what: str = "file"):
    """``model.model_validate(data)``, or the first problem as one line (unknown keys first)."""
    if not isinstance(data, dict):
        raise rep.error(
            "<root>",
            f"the {what} must be a mapping of keys, got {type(data).__name__}",
            ", ".join(model.model_fields),
        )
    try:
        return model.model_validate(data)
    except ValidationError as e:
        errs = sorted(e.errors(), key=lambda x: x["type"] != "extra_forbidden")  # typos first
        loc, problem, valid = _pydantic_problem(model, errs[0])
        rest = [x for x in errs[1:] if not (errs[0]["type"] == "extra_forbidden" and x["type"] == "missing")]
        if rest:
            problem += f" (+{len(rest)} more)"
        raise rep.error(loc, problem, valid) from None


__all__ = [
    "MAX_YAML_DEPTH",
    "MAX_YAML_NODES",
    "Reporter",
    "StrictModel",
    "check_duplicate_keys",
    "keypath",
    "read_yaml",
    "validate",
]
