"""A timed history of the robot's controls held with feedback from a time on: the loops
along the branch of steady configurations that the history's controls lead the chain
along, from the configuration it should be in when the loop closes
(``docs/control.md``).

The robot follows the history alone until then. The branch is followed through the
history's controls (:func:`~rotchain.kinematics.continuation.follow`), sampled wherever a
node of the steady shape has moved :data:`~.schedule.STEP` or the rotation speed
:data:`~.schedule.OMEGA_STEP` since the last sample, and the samples are held by loops as
along a planned walk (:func:`~.schedule.gain_schedule`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from .._checks import positive
from ..kinematics.continuation import REACHED, follow
from ..lumped.model import LumpedModel
from ..robot.trajectory import Trajectory
from .kalman import DISTURBANCE
from .lqr import Weights
from .sampled import Sampling
from .schedule import OMEGA_STEP, STEP, GainSchedule, gain_schedule
from .sensing import Markers

#: The interval (s) at which the history's controls are sampled for the branch.
INTERVAL = 0.05


def history_schedule(model: LumpedModel, trajectory: Trajectory, closed: float, configuration: Sequence[float], *, step: float = STEP,
                     sampling: Sampling = Sampling(), markers: Markers = Markers.even(), weights: Weights = Weights(),
                     disturbance: float = DISTURBANCE) -> GainSchedule:
    """The gain schedule that holds the chain of ``model`` on the branch through
    ``configuration`` ``(Lbar, Tbar, c)``, which has the controls of ``trajectory`` at
    its time ``closed`` (s), from then to the trajectory's end: the loop closes at
    ``closed``. Where the configuration's own ``r`` has the other sign than the
    history's, the robot holds its shape turned half a turn (:meth:`GainSchedule.turned`).
    A ValueError where the configuration does not have those controls or its branch ends
    (at a fold or the cube's edge) before the trajectory does;
    :class:`~rotchain.ConvergenceError` where the model's equilibrium with air does not
    converge at a loop's configuration or halfway between two.

    >>> import rotchain
    >>> from rotchain.simulation.paper import paper_experiment, paper_holds
    >>> model = rotchain.LumpedModel(rotchain.Chain(), links=10, mass="rods")
    >>> s = history_schedule(model, paper_experiment(), 52.0, paper_holds()[-1].configuration)
    >>> float(s.starts[0]), s.half_turn, s.held
    (52.0, True, True)
    """
    t, chain = trajectory["t"], model.chain
    closed, step = float(closed), positive("step", step)
    if not (t[0] <= closed < t[-1]):
        raise ValueError(f"closed = {closed} is outside the trajectory's times [{t[0]:g}, {t[-1]:g}) s")
    L, T, c = (float(x) for x in configuration)
    q = chain.configuration(L, T, c)
    times = np.append(np.arange(closed, t[-1], INTERVAL), t[-1])
    controls = [np.interp(times, t, trajectory[k]) for k in ("r", "omega", "h")]
    sign = 1.0 if q.r * controls[0][0] >= 0 else -1.0
    if not np.allclose([sign * controls[0][0], controls[1][0], controls[2][0]], [q.r, q.omega, q.h], rtol=1e-4, atol=1e-6):
        raise ValueError(f"configuration = {tuple(configuration)} has the controls ({q.r:.6g}, {q.omega:.6g}, {q.h:.6g}), not the trajectory's at {closed} s")
    branch = follow(chain, q, np.column_stack([sign * controls[0][1:], controls[1][1:], controls[2][1:]]), max_step=1.0)
    if branch.outcome != REACHED:
        at = times[min(int(np.floor(branch.t[-1])), len(times) - 1)]
        raise ValueError(f"the branch of {tuple(configuration)} ends at {at:.2f} s ({branch.outcome}): the history leads the chain off it")
    path = np.column_stack([branch.Lbar, branch.Tbar, branch.c])
    keep = _thinned(model, path, branch.omega, step)
    schedule = gain_schedule(model, path[keep], np.interp(branch.t[keep], np.arange(len(times)), times), sampling, markers, weights, disturbance)
    return schedule.turned() if sign < 0 else schedule


def _thinned(model: LumpedModel, path: NDArray[np.float64], omega: NDArray[np.float64], step: float) -> list[int]:
    """The points of ``path`` that keep consecutive samples within ``step`` of node move
    and :data:`~.schedule.OMEGA_STEP` of rotation speed, its ends among them."""
    shapes, _ = model.shapes_at_controls(path)
    if np.isnan(shapes).any():
        raise ValueError(f"no steady shape at {path[np.isnan(shapes).any(axis=(1, 2))][0]}: the model's equilibrium does not converge there")
    keep = [0]
    for k in range(1, len(path)):
        moved = np.linalg.norm(shapes[k] - shapes[keep[-1]], axis=1).max()
        # The sample before the one that moves too far keeps every step within bounds.
        if moved > step or abs(omega[k] / omega[keep[-1]] - 1) > OMEGA_STEP:
            keep.append(max(k - 1, keep[-1] + 1))
    return keep if keep[-1] == len(path) - 1 else [*keep, len(path) - 1]
