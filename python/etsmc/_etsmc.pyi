"""Stubs of the compiled module ``etsmc._etsmc`` (crates/etsmc-py)."""

from collections.abc import Mapping
from typing import Any, Final, TypedDict, final

import numpy as np
from numpy.typing import NDArray

__version__: Final[str]

#: The trigger rules: sinha2017, periodic, static, relative, decaying, dynamic.
RULES: Final[list[str]]

#: The tables of a scenario, and the keys of [simulation].
SECTIONS: Final[list[str]]
SIMULATION_KEYS: Final[list[str]]
#: The keys of [simulation] that only a located run takes.
LOCATED_KEYS: Final[list[str]]
#: The keys of [graph], [leader], one [[followers]], the follower table, one of its kinds,
#: [controller], the options of every trigger (its parameters: ``rule_parameters``) and
#: the edge columns (crates/etsmc-core/src/sim/schema.rs).
GRAPH_KEYS: Final[list[str]]
LEADER_KEYS: Final[list[str]]
FOLLOWER_KEYS: Final[list[str]]
TABLE_KEYS: Final[list[str]]
AS_LIST: Final[str]
#: Lists of at least this many followers are read as the follower table they stand for.
GROUP_MIN: Final[int]
KIND_KEYS: Final[list[str]]
CONTROLLER_KEYS: Final[list[str]]
TRIGGER_OPTIONS: Final[list[str]]
EDGE_COLUMNS: Final[list[str]]
#: The defaults of the optional keys the classes hold as keyword fields, by ``section.key``.
DEFAULTS: Final[dict[str, Any]]

#: The expression language's functions as ``(name, number of arguments)``.
FUNCTIONS: Final[list[tuple[str, int]]]

class _Paper(TypedDict):
    """The numbers of the paper's example (the core's ``preset::constants``)."""

    K: float
    tau: float
    g1: float
    g2: float
    c0: float
    c1: float
    beta: float
    t_end: float
    dt: float
    amplitude_matched: float
    amplitude_mismatched: float
    adjacency: list[list[float]]  # 4 x 4, row = receiver
    pinning: list[float]
    x0: list[float]  # leader first
    formation: list[float]  # the offsets of the formation cases

#: The paper's example's numbers, for etsmc.presets and etsmc.compare (one copy: Rust's).
PAPER: Final[_Paper]

class _Trigger(TypedDict):
    """A trigger as ``Spec.canonical`` gives it (a scenario file writes the parameters
    beside ``rule``)."""

    rule: str
    params: dict[str, float]
    signal: str  # "tracking" | "sigma"
    mode: str | None  # "level" | "gap" | None (the rule's default)
    min_interval: float
    max_interval: float

@final
class Spec:
    """A scenario (a dict of the format of docs/scenario.md) read, checked and built once.

    Raises ConfigError (ExpressionError) naming the field; a graph that leaves followers
    unreachable is kept (``check`` reports it, ``simulate`` raises GraphError). Keeps the
    built scenario only, not the dict.
    """

    m: int
    n: int
    steps: int
    def __init__(self, data: dict[str, Any], /) -> None: ...
    @staticmethod
    def read(data: dict[str, Any], overrides: list[tuple[str, Any]] | None = None, /) -> tuple[Spec, dict[str, Any]]:
        """``data`` with ``(key path, value)`` overrides applied, read and built: the spec
        and the canonical form (every default written out, triggers as ``_Trigger``, a
        follower table and edge columns as numpy arrays)."""
    @staticmethod
    def load(data: dict[str, Any], /) -> tuple[Spec, dict[str, Any], dict[str, Any]]:
        """``data`` read and built as ``read`` does with no override, a list of at least
        ``GROUP_MIN`` follower dicts grouped into the follower table it stands for
        (marked ``AS_LIST``; the list read as it is when the table is refused, so that the
        error names the follower): the spec, the canonical form, and the tree that was
        read made anew (dicts, lists, new numpy arrays), to keep instead of ``data``."""
    @staticmethod
    def follows_trigger(data: dict[str, Any], overrides: list[tuple[str, Any]] | None = None, /) -> bool:
        """Some follower's (or kind's) own trigger has no ``rule`` (a ``trigger.*``
        override changes it)."""

class GraphReportDict(TypedDict):
    reachable: bool
    unreachable: list[int]
    eig_l: list[tuple[float, float]]
    lambda2: float | None
    warnings: list[str]

@final
class Result:
    """A finished (or, as ``SimulationError.partial``, a failed) run, as numpy columns.

    The arrays are read-only and own the Rust buffers; each call returns a new dict of
    the same arrays.
    """

    @property
    def m(self) -> int: ...
    @property
    def n(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def zeno(self) -> tuple[int, float, float] | None:
        """A located run stopped at a Zeno follower: ``(agent, t, t_zeno)``; else None."""
    def trajectory_columns(self) -> dict[str, NDArray[Any]] | None:
        """``t`` f64, ``agent`` u32, then ``x``, ``e``, ``sigma``, ``u`` f64 (``x_0, ..``
        for m > 1); e, sigma, u are NaN on the leader's rows. None if not recorded."""
    def events_columns(self) -> dict[str, NDArray[Any]] | None:
        """``agent`` u32, ``k`` u32, ``step`` u32, ``t``, ``iet`` f64 (NaN at k = 0),
        ``iet_steps`` u32 (0 at k = 0), ``reason`` u8 (0 init, 1 trigger, 2 heartbeat, 3 zeno),
        ``s``, ``g``, ``u`` f64. None if not recorded."""
    def summary_columns(self) -> dict[str, NDArray[Any]]:
        """``agent`` u32, ``events`` u64, then the f64 statistics (NaN = undefined)."""

def simulate(
    spec: Spec,
    /,
    *,
    threads: int | None = None,
    memory_budget: int | None = None,
) -> Result:
    """Runs a spec with the interpreter released.

    ``threads``: worker threads for swarms of 2048 agents or more (None: all cores; the
    numbers do not depend on it). ``memory_budget``: bytes; a run whose estimate exceeds
    it raises ConfigError(field="memory_budget") before any work.
    Raises GraphError or ConfigError (the budget) before any work, SimulationError
    when a state becomes non-finite, KeyboardInterrupt on Ctrl-C.
    """

class EstimateDict(TypedDict):
    trajectory_bytes: int
    events_bytes_max: int
    working_bytes: int
    total_bytes: int

def estimate(spec: Spec, /) -> EstimateDict:
    """The memory a run needs, before it starts (events: the every-step upper bound)."""

def sweep(
    data: dict[str, Any],
    runs: list[list[tuple[str, Any]]],
    /,
    *,
    base: list[tuple[str, Any]] | None = None,
    threads: int | None = None,
) -> tuple[list[dict[str, NDArray[Any]] | str | None], bool]:
    """Runs the scenario ``data`` (with the overrides ``base`` applied) once per entry of
    ``runs`` (its ``(key path, value)`` overrides, applied and checked in Rust), summary
    only, parallel over runs (each sequential).

    Returns ``(results, interrupted)``: per run its summary columns, or the error message
    of a failed run, or None if not run. On Ctrl-C the KeyboardInterrupt carries
    ``.partial = (results, True)``.
    """

def check(data: dict[str, Any], overrides: list[tuple[str, Any]] | None = None, /) -> GraphReportDict:
    """The graph report; unreachable followers are reported, not raised."""

def group_followers(
    rows: list[Any], /
) -> tuple[list[tuple[Any, Any, Any]], tuple[NDArray[np.uint32], NDArray[np.float64], NDArray[np.float64]]] | None:
    """N followers given by their rows, each the tuple ``(dynamics, disturbance, trigger,
    x0, offset)`` of one follower, as the columns of a follower table: ``(kinds, (kind,
    x0, offset))``, each kind the ``(dynamics, disturbance, trigger)`` of its first
    follower (equal fields, by ``==``, share a kind; kinds in the order first seen),
    ``x0`` and ``offset`` N m values row-major. None when a row is not a tuple of five,
    an ``x0`` or ``offset`` is not a tuple of floats of the first follower's length, a
    field cannot be hashed, or there are more kinds than one per 8 followers.
    """

def follower_columns(
    kinds: list[Mapping[str, Any]], m: int, kind: Any, x0: Any, offset: Any, /
) -> tuple[NDArray[np.uint32], NDArray[np.float64], NDArray[np.float64]]:
    """A follower table's ``kind``, ``x0`` and ``offset`` (N m values row-major) read and
    checked as the scenario's reader does for a table of ``kinds`` (the kinds' tables:
    their dynamics and disturbance of m expressions each) and state dimension ``m``;
    ConfigError otherwise."""

def edge_columns(i: Any, j: Any, w: Any, /) -> tuple[NDArray[np.uint32], NDArray[np.uint32], NDArray[np.float64]]:
    """Edge columns read and checked as the reader reads ``graph.edges = {i, j, w}``."""

def check_graph(graph: Mapping[str, Any], /) -> None:
    """Reads a ``[graph]`` table as the scenario's reader does; ConfigError otherwise."""

def adjacency(graph: Mapping[str, Any], /) -> NDArray[np.float64]:
    """The dense N x N adjacency of a ``[graph]`` table (N = its pinning gains), built
    with every check of a scenario's graph but reachability."""

def config_error(field: str | None, message: str, /) -> ConfigError:
    """A ConfigError with ``.field`` (rendered as the core renders a path) and ``.path``."""

def simd_level() -> str:
    """The SIMD level of the expression functions on this CPU."""

def evaluate(
    source: str,
    t: NDArray[np.float64],
    x: NDArray[np.float64],
    /,
    *,
    definitions: list[tuple[str, str]] = ...,
    field: str = "expression",
) -> NDArray[np.float64]:
    """``source`` at the points ``(t[k], x[k])`` (x 1-D for m = 1, else one row per point).

    Raises ExpressionError naming ``field`` and the column when it does not compile.
    """

def rule_parameters(rule: str) -> list[tuple[str, float | None]] | None:
    """``(name, default)`` of each parameter of ``rule`` (None: required), or None."""

def _panic_for_tests(message: str) -> None: ...

class EtsmcError(Exception):
    """Base class of every error etsmc raises."""

class ConfigError(EtsmcError, ValueError):
    """A scenario is invalid; ``field`` names the offending entry and ``path`` is the
    same as a tuple of keys and positions (followers 1..N)."""

    field: str | None
    path: tuple[str | int, ...]

class ExpressionError(ConfigError):
    """An expression does not compile; ``column`` is 1-based."""

    field: str
    column: int

class GraphError(ConfigError):
    """Followers unreachable from the leader; ``field == "graph"``."""

    field: str
    unreachable: list[int]

class SimulationError(EtsmcError):
    """A state became NaN or infinite (or a located run's step size collapsed)."""

    agent: int
    t: float
    value: float | None
    partial: Result | None

class ZenoError(SimulationError):
    """A located run's follower ``agent`` is Zeno at ``t``, its events accumulating at
    ``t_zeno``; ``partial`` is the result up to ``t``."""

    t_zeno: float
