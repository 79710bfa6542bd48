"""The exception tree of etsmc.

The classes live in the compiled module and are re-exported here unchanged::

    Exception
    ├── EtsmcError                  every error etsmc raises (a Rust panic too)
    │   ├── ConfigError             a bad scenario; also a ValueError     .field
    │   │   ├── ExpressionError     an expression does not compile        .field .column
    │   │   └── GraphError          followers the leader does not reach   .field .unreachable
    │   └── SimulationError         a state became NaN or infinite        .agent .t .value .partial
    │       └── ZenoError           a located run's follower is Zeno      .agent .t .t_zeno .partial
    └── KeyboardInterrupt           (the interpreter's own) Ctrl-C during a run

- :class:`EtsmcError` -- base of every etsmc error. Raised as such only for an internal
  error: a Rust panic never aborts the interpreter, it becomes
  ``EtsmcError("internal error (Rust panic): ...")``.
- :class:`ConfigError` -- a bad scenario (also a :class:`ValueError`), raised before any
  work, when the :class:`~etsmc.Scenario` is made: from keywords, from a dict
  (:meth:`~etsmc.Scenario.from_dict`) or from a file (:meth:`~etsmc.Scenario.from_toml`,
  ``etsmc run``), or when an override is applied (:meth:`~etsmc.Scenario.with_overrides`,
  a sweep's runs). Everything is checked there, once, in Rust: unknown and missing keys,
  wrong types and shapes, values out of range, unknown names, parameters a rule does
  not take. (The parts made apart from a scenario are read by the same reader when
  they are made, with the same messages: the columns of a
  :class:`~etsmc.FollowerTable` and of :class:`~etsmc.EdgeColumns`, and the
  ``[graph]`` of the ``Graph.from_*`` constructors, so that 0-based follower numbers
  fail where they are written.) Two errors come later, at :func:`~etsmc.simulate` (before its first step):
  a :class:`GraphError`, and a run whose estimated memory is above its budget (field
  ``memory_budget``); a bad ``threads`` or ``memory_budget`` argument is one too.
  ``.field`` names the offending key as text, e.g. ``simulation.dt`` or
  ``followers[2].trigger.c0``, and the message starts with it; ``.path`` is the same
  key as a tuple of keys (str) and positions (int), e.g.
  ``('followers', 2, 'trigger', 'c0')``. Followers are numbered 1..N as in the frames;
  every other list (``graph.pinning``, ``graph.edges``, ``followers.kinds``, a vector's
  components) counts from 0. ``.field`` is None only for a file that is not valid TOML
  (the message names the file). The keys are documented in docs/scenario.md.
- :class:`GraphError` -- a :class:`ConfigError` for a graph in which some followers
  are not reachable from the leader (``H = L + B`` is singular); ``.field`` is
  ``"graph"``, ``.unreachable`` lists the followers (1..N). The scenario is made;
  :func:`~etsmc.simulate` raises it, and :meth:`~etsmc.Scenario.check` reports such a
  graph instead of raising.
- :class:`ExpressionError` -- a :class:`ConfigError` for an expression that does not
  compile; ``.field`` names it (``followers[3].dynamics``, ``definitions.u0``) and
  ``.column`` is the 1-based column of the fault in its source.
- :class:`SimulationError` -- a run that produced a non-finite state; ``.agent``
  (0 = the leader), ``.t``, ``.value`` and ``.partial``, the raw result up to the last
  completed step: ``etsmc.Result(err.partial, scenario)`` gives its frames. A located
  run (``events = "located"``) raises it too when its step size collapses.
- :class:`ZenoError` -- a :class:`SimulationError` of a located run with
  ``on_zeno = "error"`` (the default): follower ``.agent`` (1..N) fires ever faster from
  ``.t`` on, its events accumulating at ``.t_zeno`` (README, "Zeno"); ``.partial`` is
  the result up to ``.t``. The message says what to change (``on_zeno = "regularize"``
  or a ``min_interval``).

The ``etsmc`` command prints any of them as one line ``error: <message>`` (no
traceback) and exits 2 for every etsmc error, a failed run (:class:`SimulationError`)
included, and for an ``etsmc sweep`` or ``etsmc compare-triggers`` of which any run
failed (after writing all runs and printing each failed run's error), and 130 on
Ctrl-C; 1 means that ``etsmc check`` found followers the leader does not reach
(:data:`etsmc.cli.EXIT_CODES`).

Examples
--------
>>> import etsmc
>>> from etsmc import presets
>>> try:
...     presets.sinha2017().with_overrides(dt=-1.0)
... except etsmc.ConfigError as err:
...     print(err.field, err.path, isinstance(err, ValueError))
simulation.dt ('simulation', 'dt') True
>>> try:
...     presets.sinha2017().with_overrides({"followers[2].trigger.c0": -1.0})
... except etsmc.ConfigError as err:
...     print(err.path)
('followers', 2, 'trigger', 'c0')
"""

from __future__ import annotations

from etsmc import _etsmc
from etsmc._etsmc import (
    ConfigError,
    EtsmcError,
    ExpressionError,
    GraphError,
    SimulationError,
    ZenoError,
)

__all__ = [
    "ConfigError",
    "EtsmcError",
    "ExpressionError",
    "GraphError",
    "SimulationError",
    "ZenoError",
]


def config_error(field: str | None, message: str) -> ConfigError:
    """A :class:`ConfigError` with ``message`` whose ``.field`` is ``field`` and whose
    ``.path`` is that field's keys and positions, made in Rust as every other one."""
    err: ConfigError = _etsmc.config_error(field, message)
    return err
