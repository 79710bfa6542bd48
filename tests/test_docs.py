"""The examples in the docstrings run and print what they say."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = [
    "etsmc",
    "etsmc.scenario",
    "etsmc.parts",
    "etsmc.graph",
    "etsmc.table",
    "etsmc.presets",
    "etsmc.result",
    "etsmc.analysis",
    "etsmc.plots",
    "etsmc.reproduce",
]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name: str) -> None:
    module = importlib.import_module(name)
    failed, attempted = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert attempted > 0
    assert failed == 0


def test_public_api() -> None:
    import etsmc

    assert set(etsmc.__all__) >= {
        "Scenario", "Graph", "GraphReport", "Result", "simulate", "presets", "analysis",
        "EtsmcError", "ConfigError", "GraphError", "ExpressionError", "SimulationError", "__version__",
    }  # fmt: skip
    for name in etsmc.__all__:
        assert getattr(etsmc, name) is not None
    assert issubclass(etsmc.ConfigError, ValueError)
    assert issubclass(etsmc.GraphError, etsmc.ConfigError)
    assert issubclass(etsmc.ExpressionError, etsmc.ConfigError)
    assert issubclass(etsmc.SimulationError, etsmc.EtsmcError)
