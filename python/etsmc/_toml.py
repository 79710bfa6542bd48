"""TOML for scenario documents: reading a file (:mod:`tomllib`, its failures as
:class:`~etsmc.ConfigError`) and a small writer.

Scope: what :meth:`etsmc.Scenario.to_dict` produces -- nested tables, arrays of
tables (``[[followers]]``) with sub-tables (``[followers.trigger]``), and values that
are strings, booleans, integers, floats (including ``inf`` and ``nan``) and (nested)
lists of those. Floats are written with :func:`repr`, the shortest text that reads
back to the same double, so a written scenario reads back bit for bit.
"""

from __future__ import annotations

import math
import os
import re
import tomllib
from collections.abc import Mapping, Sequence
from typing import Any

from etsmc.errors import config_error

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}


def load(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The document of a TOML file; a file that cannot be read, is not UTF-8 or not
    TOML, or nests too deeply is a :class:`~etsmc.ConfigError` naming the file (``.field``
    None)."""
    name = os.fspath(path)
    with open(path, "rb") as fh:
        raw = fh.read()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise config_error(
            None, f"{name}: not a UTF-8 text file (byte 0x{raw[err.start]:02x} at offset {err.start})"
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise config_error(None, f"{name}: invalid TOML: {err}") from None
    except RecursionError:
        raise config_error(None, f"{name}: invalid TOML: arrays or tables nested too deeply") from None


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
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        value = value.tolist()  # numpy arrays and scalars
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
