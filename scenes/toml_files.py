"""Reading and writing the TOML of scene files: one-line errors, nearest-name hints,
dotted-key overrides, values written so they read back bit for bit.

The standard library's :mod:`tomllib` reads; writing needs only the handful of value
kinds a scene file holds (strings, booleans, integers, floats, flat arrays), so it is
done here: floats are written with :func:`repr`, which round-trips every IEEE double
exactly, so a file written from a scene gives back the very same numbers.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Iterable, Mapping

from stokes_cradle.scenes.params import UsageError, shown


class SceneFileError(UsageError):
    """A scene file that cannot be read or used: one line naming the file, and the line
    and column (syntax) or the dotted key (content), the value, its unit and range."""


#: longest file a scene file may be (a body list of hundreds of spheres is ~50 kB)
MAX_FILE_BYTES = 2_000_000


def nearest(name: str, known: Iterable[str], prefix: str = "") -> str:
    """' (did you mean PREFIX.X?)' for the closest known name (difflib), or '' if none is
    close enough."""
    import difflib  # only on an error's path (~1 ms of a start)

    match = difflib.get_close_matches(str(name), [str(k) for k in known], n=1, cutoff=0.6)
    return f" (did you mean {prefix}{match[0]}?)" if match else ""


def read_toml(path: Path) -> tuple[str, dict[str, Any]]:
    """The text of ``path`` and its parsed table.  A missing or unreadable file, a file that
    is not UTF-8 text and a TOML syntax error (tomllib's message carries the line and
    column) each raise one :class:`SceneFileError` naming the file."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise SceneFileError(f"scene file {shown(path, 200)} does not exist") from None
    except IsADirectoryError:
        raise SceneFileError(f"scene file {shown(path, 200)} is a folder, not a .toml file") from None
    except OSError as exc:
        raise SceneFileError(f"scene file {shown(path, 200)} cannot be read ({exc.strerror or exc})") from None
    if len(data) > MAX_FILE_BYTES:
        raise SceneFileError(f"scene file {shown(path, 200)} is {len(data)} bytes: allowed at most "
                             f"{MAX_FILE_BYTES} bytes")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise SceneFileError(f"scene file {shown(path, 200)}: not UTF-8 text (byte {exc.start + 1}, line {line})") \
            from None
    import tomllib  # when a file is read (~2 ms of a start that reads none)

    try:
        return text, tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneFileError(f"scene file {shown(path, 200)}: TOML syntax error: {exc}") from None


# ------------------------------------------------------------------ dotted-key overrides
def parse_sets(items: Iterable[str] | Mapping[str, Any] | None) -> dict[str, Any]:
    """``--set KEY=VALUE`` items (or a mapping) -> {dotted key: value}; a key given twice is
    a mistake, not 'the last one wins'."""
    if items is None:
        return {}
    if isinstance(items, Mapping):
        return {str(k).strip(): v for k, v in items.items()}
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise UsageError(f"--set {shown(item)!r} is not KEY=VALUE (e.g. --set mu=12 or --set spheres.2.radius=0.01)")
        key, value = (t.strip() for t in item.split("=", 1))
        if key in out:
            raise UsageError(f"parameter {shown(key)} is set twice with --set")
        out[key] = value
    return out


def set_dotted(tree: dict[str, Any], key: str, value: Any, where: str) -> None:
    """Put ``value`` at the dotted ``key`` of ``tree`` (``spheres.2.radius``: the second
    entry of the array of tables ``spheres``, 1-based as the results name spheres).  A
    missing table on the way is created (``start.speed`` in a file without ``[start]``;
    the file's check then judges the key), a missing array entry is an error."""
    parts = key.split(".")
    node: Any = tree
    done: list[str] = []
    for part in parts[:-1]:
        done.append(part)
        if isinstance(node, list):
            node = node[_index(node, part, ".".join(done), where)]
        elif isinstance(node, dict) and part in node and isinstance(node[part], (dict, list)):
            node = node[part]
        elif isinstance(node, dict) and part not in node:
            node = node.setdefault(part, {})
        else:
            known = [k for k, v in node.items() if isinstance(v, (dict, list))] if isinstance(node, dict) else []
            raise SceneFileError(f"{where}: --set {shown(key)}: no table {'.'.join(done)} in the file"
                                 f"{nearest(part, known)}")
    last = parts[-1]
    if isinstance(node, list):
        node[_index(node, last, key, where)] = value
    else:
        node[last] = value


def _index(items: list, part: str, key: str, where: str) -> int:
    if not part.isdigit() or not 1 <= int(part) <= len(items):
        raise SceneFileError(f"{where}: --set {shown(key)}: {shown(part)} is not an entry number 1 to {len(items)} "
                             "(entries are numbered from 1)")
    return int(part) - 1


def toml_text_value(value: Any) -> Any:
    """A ``--set`` value as TOML reads it (``0.01``, ``true``, ``[0, 0, 0.1]``, ``"glass"``),
    or the text itself when it is not a TOML value (``glass`` unquoted); non-strings as
    they are (the Python API's keyword values)."""
    if not isinstance(value, str):
        return value
    import tomllib

    try:
        return tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        return value


# ------------------------------------------------------------------ writing
def toml_value(value: Any) -> str:
    """One TOML value: strings quoted (JSON escapes are valid TOML basic strings), floats
    by :func:`repr` (exact round trip; a whole float keeps its '.0'), flat arrays."""
    import json

    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"a scene file holds finite numbers only, not {value!r}")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, Mapping):  # an inline table
        return "{" + ", ".join(f"{_key(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"no TOML form for {type(value).__name__}")


def _key(name: str) -> str:
    import re

    return name if re.fullmatch(r"[A-Za-z0-9_-]+", name) else toml_value(name)


def dump_tree(tree: Mapping[str, Any], header: str = "") -> str:
    """A parsed TOML tree as TOML text: top-level values, then each table ``[name]`` and
    each array of tables ``[[name]]``, deeper tables inline (``film = {mu = 12.0, ...}``);
    floats exact (:func:`toml_value`), so ``tomllib.loads(dump_tree(t)) == t``."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    tables = {k: v for k, v in tree.items() if isinstance(v, Mapping)}
    arrays = {k: v for k, v in tree.items() if isinstance(v, list) and v and all(isinstance(e, Mapping) for e in v)}
    for k, v in tree.items():
        if k not in tables and k not in arrays:
            lines.append(f"{_key(k)} = {toml_value(v)}")
    for k, v in tables.items():
        lines += ["", f"[{_key(k)}]"] + [f"{_key(a)} = {toml_value(b)}" for a, b in v.items()]
    for k, entries in arrays.items():
        for entry in entries:
            lines += ["", f"[[{_key(k)}]]"] + [f"{_key(a)} = {toml_value(b)}" for a, b in entry.items()]
    return "\n".join(lines) + "\n"


def key_line(name: str, value: Any, comment: str = "", width: int = 28) -> str:
    """``name = value`` padded to ``width``, with an optional ``# comment``."""
    text = f"{name} = {toml_value(value)}"
    return f"{text:{width}s} # {comment}" if comment else text
