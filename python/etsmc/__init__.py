"""etsmc: event-triggered sliding-mode consensus control of multi-agent systems.

A leader and N heterogeneous followers on a directed graph, the sliding-mode
consensus law and event triggers of Sinha & Mishra (2017), simulated in Rust;
scenarios in Python or TOML, results as polars frames.

Determinism: the same inputs give bit-identical frames on the same build and machine,
for any number of threads (:func:`simulate`'s ``threads``) and any executor of
:func:`sweep`; each run's arithmetic is done in one fixed order, whatever the
parallelism. Across machines, operating systems, compilers or builds results agree
only to floating-point tolerance (a compiler may fuse multiply-adds). The expression
functions (``sin``, ``exp``, ``pow``, ...) are etsmc's SIMD implementations of SLEEF's
1-ULP algorithms: a value depends on its argument only, not on the CPU's SIMD level,
the lane or the run it is computed in (README, Performance).

Examples
--------
>>> import etsmc
>>> from etsmc import presets
>>> result = etsmc.simulate(presets.sinha2017(dt=1e-3, t_end=1.0))
>>> result.trajectory.columns
['t', 'agent', 'x', 'e', 'sigma', 'u']
"""

from importlib.metadata import PackageNotFoundError, version

from etsmc import analysis, compare, expressions, generators, presets
from etsmc.errors import (
    ConfigError,
    EtsmcError,
    ExpressionError,
    GraphError,
    SimulationError,
    ZenoError,
)
from etsmc.graph import EdgeColumns, Graph, GraphReport
from etsmc.result import Result, simulate
from etsmc.scenario import Controller, Follower, Leader, Scenario, Trigger
from etsmc.sweeps import grid, sweep
from etsmc.table import FollowerKind, FollowerTable

try:
    __version__ = version("etsmc")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0+unknown"

__all__ = [
    "ConfigError",
    "Controller",
    "EdgeColumns",
    "EtsmcError",
    "ExpressionError",
    "Follower",
    "FollowerKind",
    "FollowerTable",
    "Graph",
    "GraphError",
    "GraphReport",
    "Leader",
    "Result",
    "Scenario",
    "SimulationError",
    "ZenoError",
    "Trigger",
    "__version__",
    "analysis",
    "compare",
    "expressions",
    "generators",
    "grid",
    "presets",
    "simulate",
    "sweep",
]
