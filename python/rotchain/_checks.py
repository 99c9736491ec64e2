"""The checks of arguments that every part of the package takes alike: counts, thread
counts, positive numbers, choices, random seeds and counts of what must fit in memory,
each refused with a ``ValueError`` that names the argument and its allowed range."""

from __future__ import annotations

import math
import operator
import os
from collections.abc import Sequence
from types import ModuleType
from typing import Any

import numpy as np

from . import _core

#: The largest random seed: the Rust side draws from a stream keyed by an unsigned 64-bit seed.
MAX_SEED = 2**64 - 1


def count(name: str, value: Any, lo: int) -> int:
    """An integer parameter ``>= lo``, or a ValueError naming it."""
    try:
        n = operator.index(value)
    except TypeError:
        raise ValueError(f"{name} = {value!r} is not an integer") from None
    if n < lo:
        raise ValueError(f"{name} = {n} is outside its allowed range [{lo}, ...]")
    return n


def thread_count(threads: Any) -> int | None:
    """A thread count (``None``: all cores), or a ValueError naming it."""
    if threads is None:
        return None
    n = count("threads", threads, 1)
    if n > _core.MAX_THREADS:
        raise ValueError(f"threads = {n} is outside its allowed range [1, {_core.MAX_THREADS}]")
    return n


def optional(module: str, needs: str, extra: str) -> ModuleType:
    """The module ``module`` of an optional dependency, or an ImportError that says what
    ``needs`` it and the extra that installs it.

    >>> optional("no_such_module", "the example", "view")
    Traceback (most recent call last):
    ImportError: the example: pip install 'rotchain[view]'
    """
    try:
        # Through __import__, as an import statement goes, and to the module itself.
        imported: ModuleType = __import__(module, fromlist=["__name__"])
        return imported
    except ImportError:
        raise ImportError(f"{needs}: pip install 'rotchain[{extra}]'") from None


def positive(name: str, value: float, infinite: bool = False) -> float:
    """A number ``> 0`` (``infinite``: ``inf`` too, for a limit that may be absent), or a
    ValueError naming it."""
    value = float(value)
    if infinite and value == np.inf:
        return value
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value} is outside its allowed range (0, inf{']' if infinite else ')'}")
    return value


def choice(name: str, value: str, choices: Sequence[str]) -> str:
    """One of ``choices``, or a ValueError naming the parameter and them."""
    if value not in choices:
        raise ValueError(f"{name} = {value!r} is not one of {tuple(choices)}")
    return value


def seed(value: Any) -> int:
    """A random seed: an integer from 0 to ``2**64 - 1``, or a ValueError naming it."""
    try:
        n = operator.index(value)
    except TypeError:
        raise ValueError(f"seed = {value!r} is not an integer") from None
    if not 0 <= n <= MAX_SEED:
        raise ValueError(f"seed = {n} is outside its allowed range [0, 2**64 - 1 = {MAX_SEED}]")
    return n


def non_negative(name: str, value: float) -> float:
    """A finite number ``>= 0``, or a ValueError naming it."""
    value = float(value)
    if not (np.isfinite(value) and value >= 0):
        raise ValueError(f"{name} = {value} is outside its allowed range [0, inf)")
    return value


#: The share of the memory available when a call starts that its counted items may fill:
#: the rest is left to the estimates' temporaries, the operating system and other programs.
MEMORY_SHARE = 0.5

#: What a run keeps besides its arrays: its dict, the arrays' headers, its windows' summary.
RUN_OVERHEAD = 5_000


def available_memory() -> int | None:
    """The bytes of memory the machine has available now: ``MemAvailable`` of
    ``/proc/meminfo`` on Linux, else its physical memory; None where neither is known."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return None


def _size(n: float) -> str:
    """A number of bytes for a person, in decimal units."""
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if n < 1000:
            return f"{n:.3g} {unit}"
        n /= 1000
    return f"{n:.3g} PB"


def fits_memory(name: str, value: Any, bytes_each: float, item: str, holds: str, lo: int = 1) -> int:
    """A count ``>= lo`` of items that are all kept at once, each an ``item`` keeping about
    ``bytes_each`` bytes of ``holds``, and all of them within :data:`MEMORY_SHARE` of the
    available memory; or a ValueError naming the count and its allowed range. Called
    before the items are made, it refuses what would run the machine out of memory."""
    n = count(name, value, lo)
    available = available_memory()
    if available is None:
        return n
    hi = int(MEMORY_SHARE * available // max(bytes_each, 1))
    if n > hi:
        allowed = f"its allowed range [{lo}, {hi}]" if hi >= lo else "its allowed range, which is empty"
        raise ValueError(f"{name} = {n} is outside {allowed}: each {item} keeps about {_size(bytes_each)} of {holds} and "
                         f"{_size(available)} are available, of which one call may use {MEMORY_SHARE:.0%}")
    return n


def samples(span: float, step: float) -> int:
    """How many samples ``step`` apart a span of ``span`` holds at most, both ends
    included; a huge count, not an overflow, where the ratio is infinite."""
    ratio = span / step
    return int(min(ratio, 2.0**62)) + 1 if math.isfinite(ratio) else 2**62


def frame_bytes(links: int, copies: int = 1) -> int:
    """About the bytes one frame of a simulated run keeps: ``copies`` arrays of the
    ``links + 1`` node positions (3 float64 each: the engine's, its copy in the robot's
    frame, the temporaries of judging it) and 8 float64 values (time, angle, energy,
    stretch, modes, distance)."""
    return copies * 3 * 8 * (links + 1) + 8 * 8


def run_bytes(links: int, frames: int, copies: int = 1, trajectory_samples: int = 0) -> int:
    """About the bytes one simulated run keeps: ``frames`` frames (:func:`frame_bytes`), its
    start positions and velocities, its own copy of the 7 columns of a trajectory of
    ``trajectory_samples``, and :data:`RUN_OVERHEAD`."""
    return frames * frame_bytes(links, copies) + 2 * 3 * 8 * (links + 1) + 7 * 8 * trajectory_samples + RUN_OVERHEAD
