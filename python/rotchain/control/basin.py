"""The basin of a gain schedule along its trajectory: how far the chain may start off its
steady shape for the closed loop still to bring it into the goal, measured in the
nonlinear simulation (``docs/control.md``).

The start is moved along the chain's slowest bending mode at the start (the least damped,
or fastest growing, of the plant along the run there), the shape a deviation settles into
first, by a distance bisected between one the loop brings back and one it does not.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._checks import count, positive
from .._core import ConvergenceError
from ..robot.trajectory import Trajectory
from .closed_loop import LOST
from .controllability import modal_reach
from .plant import Plant
from .schedule import GainSchedule
from .tracking import settled, track

#: The plant's modes faster than this (1/s) are its links' constraints pulled back, not bending.
BENDING = 1e3


@dataclass(frozen=True)
class Basin:
    """The measured basin along one direction: ``shape``, the start's displacement per
    metre of its largest node's (``(links + 1, 3)``, the ends zero); ``held``, the largest
    distance (m) tried that the loop brings into the goal (0 where none); ``failed``, the
    smallest tried that it does not (None where even the largest asked for is held);
    ``runs``, the closed-loop runs it took."""

    shape: NDArray[np.float64]
    held: float
    failed: float | None
    runs: int


def slowest_mode(schedule: GainSchedule, trajectory: Trajectory) -> NDArray[np.float64]:
    """The node displacements of the slowest bending mode of the plant along the nominal
    run of ``trajectory`` at its start (``(links + 1, 3)``, its largest node's 1 m), as a
    hold's start is pushed (:func:`~rotchain.control.closed_loop.start_push`)."""
    plant = Plant.along(schedule.model, tuple(schedule.configurations[0]), trajectory, [0.0])[0]
    shape = np.vstack([np.zeros(3), modal_reach(plant, slower_than=BENDING)[0].shape.real, np.zeros(3)])
    return shape / np.max(np.linalg.norm(shape, axis=1))


def basin(schedule: GainSchedule, trajectory: Trajectory, goal: Sequence[float], *, hold: float, largest: float = 0.02, steps: int = 6,
          shape: NDArray[np.float64] | None = None, lost: float = LOST) -> Basin:
    """How far along ``shape`` (by default :func:`slowest_mode`) the chain of
    ``schedule``'s model may start from its steady shape for :func:`track` with ``hold``
    s more to end held in ``goal``'s mode (:func:`settled`): ``largest`` (m) tried first,
    then ``steps`` halvings of the interval between the distances held and not held.

    >>> import rotchain
    >>> from rotchain.control.schedule import gain_schedule
    >>> model = rotchain.LumpedModel(rotchain.Chain(), links=6, mass="rods")
    >>> s = model.chain.configuration(11.0, 1.0, 0.6)
    >>> t = np.linspace(0.0, 2.0, 201)
    >>> still = Trajectory(t, np.full_like(t, s.r), np.full_like(t, s.omega), np.full_like(t, s.h))
    >>> b = basin(gain_schedule(model, [(11.0, 1.0, 0.6)], [0.0]), still, (11.0, 1.0, 0.6), hold=1.0, largest=0.005, steps=1)
    >>> b.held, b.failed, b.runs
    (0.005, None, 1)
    """
    largest, steps, hold = positive("largest", largest), count("steps", steps, 0), positive("hold", hold)
    direction = slowest_mode(schedule, trajectory) if shape is None else np.asarray(shape, dtype=np.float64)
    if direction.shape != (schedule.model.links + 1, 3):
        raise ValueError(f"shape must be the nodes' displacements, ({schedule.model.links + 1}, 3); got {direction.shape}")
    brought = lambda d: _brought(schedule, trajectory, goal, hold, d * direction, lost)
    if brought(largest):
        return Basin(direction, largest, None, 1)
    good, bad = 0.0, largest
    for _ in range(steps):
        middle = 0.5 * (good + bad)
        good, bad = (middle, bad) if brought(middle) else (good, middle)
    return Basin(direction, good, bad, steps + 1)


def _brought(schedule: GainSchedule, trajectory: Trajectory, goal: Sequence[float], hold: float, kick: NDArray[np.float64], lost: float) -> bool:
    """Whether the run kicked by ``kick`` at its start ends held in ``goal``'s mode (a run
    whose integration breaks down does not)."""
    try:
        return settled(track(schedule, trajectory, hold=hold, kick=kick, lost=lost), schedule.model.chain, goal, hold)
    except ConvergenceError:
        return False
