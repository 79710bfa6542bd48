"""No public name of etsmc is both a submodule and something else (``etsmc.sweep`` is the
function, its module is ``etsmc.sweeps``), and ``import etsmc`` loads the public modules."""

from __future__ import annotations

import importlib
import importlib.util
import pkgutil
import subprocess
import sys
import types

import pytest

import etsmc


@pytest.mark.parametrize("name", etsmc.__all__)
def test_no_public_name_is_both_a_module_and_an_attribute(name: str) -> None:
    value = getattr(etsmc, name)
    is_module = importlib.util.find_spec(f"etsmc.{name}") is not None
    assert is_module == isinstance(value, types.ModuleType), (
        f"etsmc.{name} is {type(value).__name__} but etsmc.{name} is also a module"
        if is_module
        else f"etsmc.{name} is a module that find_spec does not find"
    )


def test_no_submodule_is_shadowed_by_an_attribute() -> None:
    # After importing every submodule, each package attribute of a submodule's name is
    # that module (a function of the same name would have replaced it, or hidden it).
    for info in pkgutil.iter_modules(etsmc.__path__):
        if info.name.startswith("_"):  # private (and __main__ runs the CLI)
            continue
        module = importlib.import_module(f"etsmc.{info.name}")
        assert getattr(etsmc, info.name) is module, info.name


def test_sweep_is_the_function_and_sweeps_the_module() -> None:
    import etsmc.sweeps

    assert callable(etsmc.sweep) and not isinstance(etsmc.sweep, types.ModuleType)
    assert etsmc.sweep is etsmc.sweeps.sweep
    assert "events_total" in etsmc.sweeps.METRICS
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("etsmc.sweep")


def test_import_etsmc_loads_the_public_modules() -> None:
    code = (
        "import sys, etsmc\n"
        "mods = ['analysis', 'compare', 'expressions', 'generators', 'presets']\n"
        "print(all(f'etsmc.{m}' in sys.modules for m in mods), etsmc.expressions.FUNCTIONS['sin'])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["True", "1"]
    assert "expressions" in etsmc.__all__
