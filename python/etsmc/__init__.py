"""etsmc: event-triggered sliding-mode consensus control of multi-agent systems.

A leader and N heterogeneous followers on a directed graph, the sliding-mode
consensus law and event triggers of Sinha & Mishra (2017), simulated in Rust;
scenarios in Python or TOML, results as polars frames.

Examples
--------
>>> import etsmc
>>> from etsmc import presets
>>> result = etsmc.simulate(presets.sinha2017(dt=1e-3, t_end=1.0))
>>> result.trajectory.columns
['t', 'agent', 'x', 'e', 'sigma', 'u']
"""

from importlib.metadata import PackageNotFoundError, version

from etsmc import analysis, presets
from etsmc.errors import ConfigError, EtsmcError, ExpressionError, GraphError, SimulationError
from etsmc.graph import Graph, GraphReport
from etsmc.result import Result, simulate
from etsmc.scenario import Controller, Follower, Leader, Scenario, Trigger

try:
    __version__ = version("etsmc")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0+unknown"

__all__ = [
    "ConfigError",
    "Controller",
    "EtsmcError",
    "ExpressionError",
    "Follower",
    "Graph",
    "GraphError",
    "GraphReport",
    "Leader",
    "Result",
    "Scenario",
    "SimulationError",
    "Trigger",
    "__version__",
    "analysis",
    "presets",
    "simulate",
]
