"""Stubs of the compiled module ``etsmc._etsmc`` (crates/etsmc-py)."""

from typing import Any, Final, TypedDict, final

import numpy as np
from numpy.typing import NDArray

__version__: Final[str]

#: The trigger rules: sinha2017, periodic, static, relative, decaying, dynamic.
RULES: Final[list[str]]

class _Trigger(TypedDict):
    rule: str
    params: dict[str, float]
    signal: str  # "tracking" | "sigma"
    mode: str | None  # "level" | "gap" | None (the rule's default)
    min_interval: float
    max_interval: float

class _Leader(TypedDict):
    dynamics: list[str]
    x0: list[float]
    disturbance: list[str]

class _Follower(TypedDict):
    dynamics: list[str]
    x0: list[float]
    offset: list[float]
    disturbance: list[str]
    trigger: _Trigger | None

class _Kind(TypedDict):
    dynamics: list[str]
    disturbance: list[str]
    trigger: _Trigger | None

class _FollowerTable(TypedDict):
    """The followers as columns (``FollowerTable._desc``)."""

    kinds: list[_Kind]
    kind: NDArray[np.uint32] | list[int]  # N kinds, numbered from 0
    x0: NDArray[np.float64] | list[float]  # N m values, row-major
    offset: NDArray[np.float64] | list[float]  # N m values, row-major

class _EdgeColumns(TypedDict):
    i: NDArray[np.uint32] | list[int]  # receivers, followers 1..N
    j: NDArray[np.uint32] | list[int]  # senders
    w: NDArray[np.float64] | list[float]  # a_ij

class _Graph(TypedDict):
    adjacency: list[list[float]] | NDArray[np.float64] | None
    edges: list[list[float]] | _EdgeColumns | None  # [[i, j, a_ij], ...], followers 1..N
    pinning: list[float] | NDArray[np.float64]

class _Controller(TypedDict):
    law: str  # "paper" | "cancel" | "local"
    K: float
    tau: float

class ScenarioDict(TypedDict):
    """The scenario format of ``simulate`` and ``check`` (normalized: no defaults)."""

    m: int
    t_end: float
    dt: float
    record_every: int
    record: str  # "full" | "events" | "summary"
    settle_tol: float
    definitions: list[list[str]]  # [[name, source], ...]
    leader: _Leader
    followers: list[_Follower] | _FollowerTable
    graph: _Graph
    controller: _Controller
    trigger: _Trigger

class GraphReportDict(TypedDict):
    reachable: bool
    unreachable: list[int]
    eig_l: list[tuple[float, float]]
    lambda2: float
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
    def trajectory_columns(self) -> dict[str, NDArray[Any]] | None:
        """``t`` f64, ``agent`` u32, then ``x``, ``e``, ``sigma``, ``u`` f64 (``x_0, ..``
        for m > 1); e, sigma, u are NaN on the leader's rows. None if not recorded."""
    def events_columns(self) -> dict[str, NDArray[Any]] | None:
        """``agent`` u32, ``k`` u32, ``step`` u64, ``t``, ``iet`` f64 (NaN at k = 0),
        ``iet_steps`` u64 (0 at k = 0), ``reason`` u8 (0 init, 1 trigger, 2 heartbeat),
        ``s``, ``g``, ``u`` f64. None if not recorded."""
    def summary_columns(self) -> dict[str, NDArray[Any]]:
        """``agent`` u32, ``events`` u64, then the f64 statistics (NaN = undefined)."""

def simulate(
    desc: ScenarioDict | dict[str, Any],
    /,
    *,
    threads: int | None = None,
    memory_budget: int | None = None,
) -> Result:
    """Builds and runs a scenario with the interpreter released.

    ``threads``: worker threads for swarms of 2048 agents or more (None: all cores; the
    numbers do not depend on it). ``memory_budget``: bytes; a run whose estimate exceeds
    it raises ConfigError(field="memory_budget") before any work.
    Raises ConfigError (ExpressionError, GraphError) before any work, SimulationError
    when a state becomes non-finite, KeyboardInterrupt on Ctrl-C.
    """

class EstimateDict(TypedDict):
    trajectory_bytes: int
    events_bytes_max: int
    working_bytes: int
    total_bytes: int

def estimate(desc: ScenarioDict | dict[str, Any], /) -> EstimateDict:
    """The memory a run needs, before it starts (events: the every-step upper bound)."""

def sweep(
    descs: list[ScenarioDict] | list[dict[str, Any]], /, *, threads: int | None = None
) -> tuple[list[dict[str, NDArray[Any]] | str | None], bool]:
    """Runs every scenario, parallel over runs (each run sequential).

    Returns ``(results, interrupted)``: per run its summary columns, or the error message
    of a failed run, or None if not run. On Ctrl-C the KeyboardInterrupt carries
    ``.partial = (results, True)``.
    """

def check(desc: ScenarioDict | dict[str, Any], /) -> GraphReportDict:
    """The graph report; unreachable followers are reported, not raised."""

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
    """A scenario is invalid; ``field`` names the offending entry."""

    field: str | None

class ExpressionError(ConfigError):
    """An expression does not compile; ``column`` is 1-based."""

    field: str
    column: int

class GraphError(ConfigError):
    """Followers unreachable from the leader; ``field == "graph"``."""

    field: str
    unreachable: list[int]

class SimulationError(EtsmcError):
    """A state became NaN or infinite."""

    agent: int
    t: float
    value: float
    partial: Result | None
