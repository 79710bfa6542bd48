"""A small TOML writer for scenario documents (reading is :mod:`tomllib`).

Scope: what :meth:`etsmc.Scenario.to_dict` produces -- nested tables, arrays of
tables (``[[followers]]``) with sub-tables (``[followers.trigger]``), and values that
are strings, booleans, integers, floats (including ``inf`` and ``nan``) and (nested)
lists of those. Floats are written with :func:`repr`, the shortest text that reads
back to the same double, so a written scenario reads back bit for bit.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}


def dumps(document: Mapping[str, Any], *, header: str | None = None) -> str:
    """The TOML text of ``document``, optionally after a ``# header`` comment."""
    lines: list[str] = []
    if header:
        lines.extend(f"# {line}".rstrip() for line in header.splitlines())
    _table(lines, (), document, None)
    return "\n".join(lines).strip("\n") + "\n"


def _is_table(value: Any) -> bool:
    return isinstance(value, Mapping)


def _is_table_array(value: Any) -> bool:
    return (
        isinstance(value, Sequence)
        and not isinstance(value, str)
        and len(value) > 0
        and all(isinstance(v, Mapping) for v in value)
    )


def _table(lines: list[str], path: tuple[str, ...], table: Mapping[str, Any], head: str | None) -> None:
    if head is not None:
        if lines:
            lines.append("")
        lines.append(head)
    subtables = []
    for key, value in table.items():
        if _is_table(value) or _is_table_array(value):
            subtables.append((key, value))
        else:
            lines.append(f"{_key(key)} = {_value(value)}")
    for key, value in subtables:
        sub = (*path, key)
        dotted = ".".join(_key(k) for k in sub)
        if _is_table(value):
            _table(lines, sub, value, f"[{dotted}]")
        else:
            for item in value:
                _table(lines, sub, item, f"[[{dotted}]]")


def _key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else _string(key)


def _string(text: str) -> str:
    out = []
    for ch in text:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return _string(value)
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + "}"
    if isinstance(value, Sequence):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} {value!r} as TOML")
