"""Verdicts of ensembles: whether the runs of an ensemble settle at a goal configuration
during a window of its trajectory, and how far from the goal's shape they stay.

A run *settles* when it spends ``MODE_SHARE`` of the window in the goal's mode
(:func:`rotchain.simulation.planar_modes.goal_frames`, which trusts the distance to the
goal's shape where a crossing near the axis comes and goes) at a median distance of at most
``NEAR`` times the goal's largest radius from the goal's shape, and an ensemble passes when
``SETTLE_SHARE`` of its runs settle. A run pulled taut before the window ends does not
settle.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .._core import ConvergenceError
from ..kinematics.configuration import Configuration
from ..lumped.model import LumpedModel
from ..robot.trajectory import Trajectory
from .ensemble import Ensemble, EnsembleRun, simulate_ensemble
from .ensemble_runs import Perturbation
from .planar_modes import goal_frames, planar_modes

if TYPE_CHECKING:
    from dask.distributed import Client

    from ..kinematics.chain import Chain
    from ..lumped.friction import JointFriction
    from .uncertainty import Uncertainty

#: Share of a run's hold it must spend in the goal's mode to count as settled.
MODE_SHARE = 0.9
#: Largest median distance from the goal's shape over the hold, in goal radii.
NEAR = 0.3
#: Share of the ensemble's runs that must settle.
SETTLE_SHARE = 0.9
#: The perturbations a leg must withstand: start velocities, timing by 10%, the robot's
#: radius and height by 0.5 mm.
PERTURBATION = Perturbation(velocity=1e-3, timing=0.1, controls=5e-4, knots=5.0)


@dataclass(frozen=True)
class Verdict:
    """An ensemble's judgement of a dynamic leg.

    Attributes
    ----------
    success : float
        Share of the runs that settled.
    distance : float
        Median over the runs of their median distance from the goal's shape during the
        hold, in goal radii.
    runs, links : int
        The ensemble's size and the simulated links.
    held : float
        Share of the runs that spent the hold in the goal's mode (``MODE_SHARE`` of it),
        near its shape or not.
    """

    success: float
    distance: float
    runs: int
    links: int
    held: float

    @property
    def passed(self) -> bool:
        """Whether the leg is kept."""
        return self.success >= SETTLE_SHARE


def verdict(
    model: LumpedModel,
    start: Configuration | Sequence[float],
    trajectory: Trajectory,
    goal: Sequence[float],
    window: tuple[float, float],
    runs: int,
    seed: int = 0,
    threads: int | None = None,
    friction: JointFriction | None = None,
    uncertainty: Uncertainty | None = None,
    client: Client | None = None,
) -> Verdict:
    """Runs an ensemble of ``trajectory`` from ``start`` on ``model`` (rods, with
    ``friction`` between the links if given, each run drawing its model from
    ``uncertainty`` if given, on ``client``'s cluster if given) and judges whether its
    runs settle at the configuration ``goal`` (``(Lbar, Tbar, c)``; a run that drew its
    model, at its own configuration at the goal's controls) during the time ``window``
    (s) of the unperturbed trajectory."""
    return judged_ensemble(model, start, trajectory, goal, window, runs, seed, threads, friction, uncertainty, client)[0]


def judged_ensemble(model: LumpedModel, start: Configuration | Sequence[float], trajectory: Trajectory, goal: Sequence[float], window: tuple[float, float],
                    runs: int, seed: int = 0, threads: int | None = None, friction: JointFriction | None = None, uncertainty: Uncertainty | None = None,
                    client: Client | None = None) -> tuple[Verdict, Ensemble | None]:
    """The :func:`verdict` and the ensemble it judged, its runs' frames in ``window``;
    no ensemble where the integration of one of its runs broke down (the verdict then
    counts none settled)."""
    try:
        ens = simulate_ensemble(model, start, trajectory, runs=runs, perturb=PERTURBATION, seed=seed, windows=[window], frames=True, threads=threads,
                                friction=friction, uncertainty=uncertainty, client=client)
    except ConvergenceError:
        # A perturbed run the integrator cannot follow is no leg that settles robustly.
        return Verdict(0.0, float("inf"), runs, model.links, 0.0), None
    held, settled, distances = run_outcomes(model.chain, ens, model.chain.configuration(float(goal[0]), float(goal[1]), float(goal[2])), window)
    return Verdict(float(np.mean(settled)), float(np.median(distances)), runs, model.links, float(np.mean(held))), ens


def run_outcomes(chain: Chain, ens: Ensemble, goal: Configuration, window: tuple[float, float]) -> tuple[list[bool], list[bool], list[float]]:
    """For each run of ``ens`` (kept with its frames), whether it spent ``window`` in the
    mode of ``goal`` (of the nominal ``chain``; for a run that drew its model, of its own
    counterpart), whether it settled there, and its median distance from that shape in
    goal radii (inf for a run without frames there, or pulled taut)."""
    held, settled, distances = [], [], []
    for run in ens.runs:
        try:
            target = run.counterpart(goal)
        except ValueError:
            # The drawn chain has no steady configuration at the goal's controls.
            frames = None
        else:
            frames = window_frames(run.chain(chain), run, target, window)
        if frames is None:
            held.append(False)
            settled.append(False)
            distances.append(float("inf"))
            continue
        distances.append(float(np.median(frames[1])) / float(np.abs(target.rho).max()))
        held.append(float(np.mean(frames[0])) >= MODE_SHARE)
        settled.append(held[-1] and distances[-1] <= NEAR)
    return held, settled, distances


def window_frames(chain: Chain, run: EnsembleRun, target: Configuration, window: tuple[float, float]) -> tuple[NDArray[np.bool_], NDArray[np.float64]] | None:
    """The frames of ``run`` (kept with its frames) inside ``window`` (s of the unperturbed
    trajectory, stretched with the run's timing) that are in ``target``'s mode, and their
    distances from its shape (:func:`~rotchain.simulation.planar_modes.goal_frames`); None
    for a run pulled taut before the window ends, or with no frame in it."""
    sim = run.simulation
    assert sim is not None  # frames=True keeps them
    inside = (sim.t >= window[0] * run.timing - 1e-9) & (sim.t <= window[1] * run.timing + 1e-9)
    # Pulled taut, the leg yanks the chain straight: such a run does not settle.
    return None if run.taut is not None or not inside.any() else goal_frames(chain, planar_modes(sim.positions[inside]), target, NEAR)
