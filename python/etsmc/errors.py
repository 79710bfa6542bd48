"""The exception tree of etsmc.

The classes live in the compiled module and are re-exported here unchanged:

- :class:`EtsmcError` -- base of every etsmc error.
- :class:`ConfigError` -- a bad scenario (also a :class:`ValueError`); ``.field``
  names the offending key, e.g. ``simulation.dt`` or ``followers[2].trigger.c0``
  (followers are numbered 1..N as in the frames).
- :class:`GraphError` -- a :class:`ConfigError` for a graph in which some followers
  are not reachable from the leader; ``.unreachable`` lists them.
- :class:`ExpressionError` -- a :class:`ConfigError` for an expression that does not
  compile; ``.field`` and ``.column`` locate the fault.
- :class:`SimulationError` -- a run that produced a non-finite state; ``.agent``,
  ``.t``, ``.value`` and ``.partial`` (the raw result up to the failure).
"""

from __future__ import annotations

from etsmc._etsmc import (
    ConfigError,
    EtsmcError,
    ExpressionError,
    GraphError,
    SimulationError,
)

__all__ = [
    "ConfigError",
    "EtsmcError",
    "ExpressionError",
    "GraphError",
    "SimulationError",
]


def config_error(field: str | None, message: str) -> ConfigError:
    """A :class:`ConfigError` with ``message`` whose ``.field`` is ``field``."""
    err = ConfigError(message)
    try:
        err.field = field
    except AttributeError:  # a read-only attribute: the message still names the field
        pass
    return err
