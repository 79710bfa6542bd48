"""The default memory budget of a run: a fraction of the memory available now."""

from __future__ import annotations

from typing import Any

from etsmc.errors import config_error

__all__ = ["available_bytes", "resolve_budget"]

FRACTION = 0.5
"""Share of ``MemAvailable`` a run may take by default."""

MAX_BUDGET = 2**63
"""The largest budget accepted, in bytes (far above any machine)."""


def available_bytes(meminfo: str = "/proc/meminfo") -> int | None:
    """``MemAvailable`` of ``/proc/meminfo`` in bytes, or None where it cannot be read
    (not Linux, no ``/proc``, an old kernel)."""
    try:
        with open(meminfo, encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    value, unit = line.split()[1:3]
                    return int(value) * 1024 if unit == "kB" else None
    except (OSError, ValueError, IndexError):
        return None
    return None


def resolve_budget(memory_budget: Any) -> int | None:
    """``"auto"``: :data:`FRACTION` of :func:`available_bytes` (None, no limit, when that
    is unknown); None: no limit; otherwise a number of bytes, an integer from 0 to
    :data:`MAX_BUDGET` (``2**63``)."""
    if isinstance(memory_budget, str) and memory_budget == "auto":
        available = available_bytes()
        return None if available is None else int(available * FRACTION)
    if memory_budget is None:
        return None
    if isinstance(memory_budget, bool) or not isinstance(memory_budget, int) or not 0 <= memory_budget <= MAX_BUDGET:
        shown = (
            f"{memory_budget!r:.40}"
            if not isinstance(memory_budget, int) or memory_budget.bit_length() <= 128
            else f"an integer of {memory_budget.bit_length()} bits"
        )
        raise config_error(
            "memory_budget", f"memory_budget: must be from 0 to 2**63 bytes, 'auto' or None, got {shown}"
        )
    return memory_budget
