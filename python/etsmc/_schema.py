"""Type checks of the scenario schema (SPEC section 8), shared by the keyword API and
the dict/TOML readers.

Only the *shape* of a scenario is checked here: known keys, required keys, types and
lengths. Value ranges, rule and law names, which parameters a rule takes, expressions
and the graph are checked once, in Rust, when the scenario is simulated or checked.
Every failure is a :class:`~etsmc.ConfigError` whose ``.field`` is the dotted path of
the key (``simulation.dt``, ``followers[2].x0``; followers are numbered 1..N).
"""

from __future__ import annotations

import contextlib
import numbers
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

from etsmc.errors import ConfigError, config_error


def fail(field: str, problem: str) -> ConfigError:
    """The error ``"<field>: <problem>"`` naming ``field``.

    ``field = ""`` stands for the table being read when its path is only known to the
    caller, which adds it with :func:`within`.
    """
    return config_error(field, f"{field}: {problem}" if field else problem)


def describe(value: Any) -> str:
    """``str '1e-3'``, ``bool True``: a value with its type, for messages."""
    text = repr(value)
    if len(text) > 40:
        text = text[:37] + "..."
    return f"{type(value).__name__} {text}"


def _is_bool(value: Any) -> bool:
    return isinstance(value, bool) or type(value).__name__ == "bool_"


def number(value: Any, field: str) -> float:
    """A real number (int or float, not bool) as a float."""
    if _is_bool(value) or not isinstance(value, numbers.Real):
        raise fail(field, f"expected a number, got {describe(value)}")
    return float(value)


def integer(value: Any, field: str) -> int:
    """An integer (not bool, not float)."""
    if _is_bool(value) or not isinstance(value, numbers.Integral):
        raise fail(field, f"expected an integer, got {describe(value)}")
    return int(value)


def string(value: Any, field: str) -> str:
    """A string."""
    if not isinstance(value, str):
        raise fail(field, f"expected a string, got {describe(value)}")
    return value


def optional_string(value: Any, field: str) -> str | None:
    """A string or None."""
    return None if value is None else string(value, field)


def sequence(value: Any, field: str, what: str) -> Sequence[Any]:
    """A list-like value (a list, tuple or 1-d array; not a string or a mapping)."""
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        value = value.tolist()
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Sequence):
        raise fail(field, f"expected {what}, got {describe(value)}")
    return value


def numbers_list(value: Any, field: str) -> tuple[float, ...]:
    """A list of numbers."""
    seq = sequence(value, field, "a list of numbers")
    return tuple(number(v, f"{field}[{k}]") for k, v in enumerate(seq))


def vector(value: Any, field: str, m: int | None) -> tuple[float, ...]:
    """A number (m = 1, or broadcast when ``m`` is given) or a list of m numbers."""
    if isinstance(value, numbers.Real) and not _is_bool(value):
        return (float(value),) * (m or 1)
    out = numbers_list(value, field)
    if m is not None and len(out) != m:
        raise fail(field, f"needs m = {m} values, got {len(out)}")
    if not out:
        raise fail(field, "needs at least one value")
    return out


def expressions(value: Any, field: str, m: int, *, broadcast: bool) -> tuple[str, ...]:
    """One expression (m = 1, or repeated when ``broadcast``) or a list of m of them."""
    if isinstance(value, str):
        if m == 1 or broadcast:
            return (value,) * m
        raise fail(field, f"m = {m}: expected a list of {m} expressions, got one string")
    seq = sequence(value, field, "an expression (a string) or a list of them")
    out = tuple(string(v, f"{field}[{k}]") for k, v in enumerate(seq))
    if len(out) != m:
        raise fail(field, f"needs m = {m} expressions, got {len(out)}")
    return out


def table(value: Any, field: str, label: str) -> Mapping[str, Any]:
    """A mapping with string keys (a TOML table)."""
    if not isinstance(value, Mapping):
        raise fail(field, f"{label} must be a table, got {describe(value)}")
    for key in value:
        if not isinstance(key, str):
            raise fail(field, f"{label} has a non-string key {key!r}")
    return value


def keys(
    data: Mapping[str, Any],
    label: str,
    prefix: str,
    *,
    required: Sequence[str] = (),
    optional: Sequence[str] = (),
) -> None:
    """Unknown and missing keys of the table ``label`` (``[simulation]``)."""
    allowed = set(required) | set(optional)
    for key in data:
        if key not in allowed:
            raise fail(join(prefix, key), f"unknown key {key!r} in {label}; expected one of {sorted(allowed)}")
    for key in required:
        if key not in data:
            raise fail(join(prefix, key), f"missing key {key!r} in {label}")


def join(prefix: str, key: str) -> str:
    """``prefix.key`` (``key`` at the top level, ``prefix`` for the table itself)."""
    if not key:
        return prefix
    return f"{prefix}.{key}" if prefix else key


@contextlib.contextmanager
def within(prefix: str) -> Iterator[None]:
    """Re-raise the :class:`ConfigError` of a nested object with its field prefixed."""
    try:
        yield
    except ConfigError as err:
        field = getattr(err, "field", None)
        message = str(err)
        if field is None:
            raise
        new_field = join(prefix, field)
        if not field:
            message = f"{new_field}: {message}"
        elif message.startswith(f"{field}: "):
            message = f"{new_field}: {message[len(field) + 2 :]}"
        raise config_error(new_field, message) from None
