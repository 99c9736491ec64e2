"""Loops along a run: the gain schedule that keeps the chain on the nominal run of a
trajectory that is no walk through steady shapes, such as a transfer between two of them
(``docs/control.md``).

Each loop is the default one designed on the plant along the nominal run at its time
(:meth:`~rotchain.control.plant.Plant.along`): the run's own state, linearised with its
velocities, in the rotating frame. The markers' reference is the nominal run's own
markers, and each loop is checked on the next loop's plant as well as on its own, as a
schedule along a path is checked between its samples.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from .._core import ConvergenceError
from ..lumped.model import LumpedModel
from ..robot.trajectory import Trajectory
from ..simulation.simulator import simulate
from .export import system
from .feedback import Loop
from .kalman import DISTURBANCE, kalman
from .lqr import Weights, design
from .plant import Plant
from .sampled import Sampling
from .schedule import GainSchedule, _transfer
from .sensing import Markers, on_links

#: The interval (s) of the nominal run's markers in the reference.
REFERENCE_DT = 0.01


def run_schedule(model: LumpedModel, start: Sequence[float], trajectory: Trajectory, times: ArrayLike, sampling: Sampling = Sampling(),
                 markers: Markers = Markers.even(), weights: Weights = Weights(), disturbance: float = DISTURBANCE) -> GainSchedule:
    """The loops of ``model`` along the nominal run of ``trajectory`` from the steady shape
    at ``start`` ``(Lbar, Tbar, c)``: one designed on the plant along the run at each of
    ``times`` (s, ascending from 0 on), taking over there. The schedule's configurations
    are ``start``'s (a run holds none). Its ``growth`` is each loop's on its own plant,
    its ``between`` each loop's on the next one's plant (the last NaN).

    >>> import rotchain
    >>> model = rotchain.LumpedModel(rotchain.Chain(), links=10, mass="rods")
    >>> s = model.chain.configuration(11.0, 1.0, 0.6)
    >>> t = np.linspace(0.0, 1.0, 101)
    >>> ramp = Trajectory(t, np.full_like(t, s.r), s.omega + 0.5 * t, np.full_like(t, s.h))
    >>> loops = run_schedule(model, (11.0, 1.0, 0.6), ramp, [0.0, 0.5])
    >>> loops.starts.tolist(), bool(loops.growth.max() < 0)
    ([0.0, 0.5], True)
    """
    at = np.asarray(times, dtype=np.float64)
    if at.ndim != 1 or at.size == 0 or not np.all(np.isfinite(at)) or at[0] < 0 or np.any(np.diff(at) <= 0) or at[-1] > trajectory["t"][-1]:
        raise ValueError(f"times = {at.tolist()} must be ascending times within the trajectory's [0, {trajectory['t'][-1]:g}] s")
    plants = Plant.along(model, tuple(start), trajectory, at)
    loops = [_loop(p, weights, sampling, markers, disturbance) for p in plants]
    systems = [system(loop) for loop in loops]
    width = systems[0][0].shape[0] - loops[0].estimator.Phi.shape[0]
    nominal = simulate(model, tuple(start), trajectory, output_dt=REFERENCE_DT)
    reference = np.stack([on_links(markers.positions, x) for x in nominal.rotating])
    between = [a.growth(plant=b) for a, b in zip(loops[:-1], plants[1:])] + [np.nan]
    return GainSchedule(model, np.tile(np.asarray(start, dtype=np.float64), (len(loops), 1)), at, systems,
                        [_transfer(a, b, width) for a, b in zip(loops[:-1], loops[1:])], nominal.t, reference, sampling, markers,
                        np.array([loop.growth() for loop in loops]), np.array(between))


def _loop(plant: Plant, weights: Weights, sampling: Sampling, markers: Markers, disturbance: float) -> Loop:
    """The default loop on the plant along a run, or a ConvergenceError naming its time
    where the Riccati equations have no finite solution there."""
    try:
        return Loop(design(plant, weights, sampling), kalman(plant, markers, sampling, disturbance))
    except np.linalg.LinAlgError as e:
        raise ConvergenceError(f"no loop at {plant.t:g} s along the run: {e}") from None
