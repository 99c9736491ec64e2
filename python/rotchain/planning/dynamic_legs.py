"""Dynamic legs: a leg driven at the robot's pace through a fold or an unstable band,
admitted only where an ensemble of simulations shows the chain settling where the plan
says (the model page, section 5).

A quasi-static leg cannot cross a fold, and every stable second-mode configuration lies
beyond one from rest. The paper changed mode dynamically: it spun up the near-straight
chain and opened it out at the robot's pace. So a dynamic leg starts from a stable
configuration that quasi-static legs reach (a *launch*), near the straight chain, runs
along straight control segments, through at most one intermediate control, to a stable
configuration of the goal's mode, and holds there. It is judged by an ensemble of rod
simulations with perturbed start velocities, timing and controls: a run *settles* when it
spends ``MODE_SHARE`` of the hold in the goal's mode
(:func:`rotchain.simulation.planar_modes.goal_frames`, which trusts the distance to the goal's shape
where a crossing near the axis comes and goes) at a median distance of at most ``NEAR``
times the goal's largest radius from the goal's shape, and the leg is kept when
``SETTLE_SHARE`` of the runs settle. A run pulled taut before the hold does not settle.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks import count
from .._checks import seed as checked_seed
from .._core import ConvergenceError
from ..kinematics.configuration import Configuration
from ..manipulator import Manipulator
from ..simulation.ensemble import Ensemble, EnsembleRun, simulate_ensemble
from ..simulation.ensemble_runs import Perturbation
from ..simulation.planar_modes import goal_frames, planar_modes
from ..simulation.trajectory import Trajectory
from ..stability.lumped_model import LumpedModel

if TYPE_CHECKING:
    from dask.distributed import Client

    from ..kinematics.chain import Chain
    from ..stability.friction import JointFriction
    from ..simulation.uncertainty import Uncertainty
    from ..stability.atlas import Atlas

#: A configuration ``(Lbar, Tbar, c)``.
Point = tuple[float, float, float]

#: Share of a run's hold it must spend in the goal's mode to count as settled.
MODE_SHARE = 0.9
#: Largest median distance from the goal's shape over the hold, in goal radii.
NEAR = 0.3
#: Share of the ensemble's runs that must settle.
SETTLE_SHARE = 0.9
#: How far from the straight chain a launch may be: ``|r| + L - h`` over ``L``. The mode
#: changes begin near the straight chain; the straightest stable configurations of the
#: fastest bands can be far from it.
STRAIGHT = 0.02
#: How many times slower than the robot's limits a leg may run.
PACES = (1.0, 1.5)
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


@dataclass
class DynamicLeg:
    """A dynamic leg: ``launch`` and ``goal`` are ``(Lbar, Tbar, c)``, ``controls`` the
    signed controls ``(r, omega, h)`` it passes through (launch first, goal last),
    ``pace`` how many times slower than the robot's limits it runs, and ``verdicts`` the
    ensembles that judged it, the last the final one."""

    launch: Point
    goal: Point
    controls: list[tuple[float, ...]]
    pace: float = 1.0
    verdicts: list[Verdict] = field(default_factory=list)


def leg_trajectory(robot: Manipulator, controls: Sequence[Sequence[float]], hold: float, pace: float = 1.0) -> Trajectory:
    """The timed controls of a leg through ``controls`` (signed ``r``), at the robot's
    rate and acceleration limits slowed ``pace`` times, holding the last ``hold``
    seconds."""
    holds = [0.0] * (len(controls) - 1) + [float(hold)]
    traj = robot.time_parameterise([tuple(map(float, c)) for c in controls], hold=holds)
    if pace == 1.0:
        return traj
    # Slower by pace: the moving part's times stretch, its rates shrink; the hold stays.
    arrive = float(traj["waypoint_times"][-1])
    t = traj["t"]
    return traj.with_columns(t=np.where(t <= arrive, t * pace, t + arrive * (pace - 1)), waypoint_times=traj["waypoint_times"] * pace,
                             waypoint_labels=traj.waypoint_labels, r_dot=traj["r_dot"] / pace, omega_dot=traj["omega_dot"] / pace, h_dot=traj["h_dot"] / pace)


def feasible_path(robot: Manipulator, controls: Sequence[ArrayLike], samples: int = 64) -> bool:
    """Whether every control on the straight segments through ``controls`` is feasible."""
    s = np.linspace(0.0, 1.0, samples)[:, None]
    pts = np.concatenate([a + s * (b - a) for a, b in zip(np.asarray(controls[:-1]), np.asarray(controls[1:]))])
    return bool(robot.feasible(pts[:, 0], pts[:, 1], pts[:, 2]).all())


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
    try:
        ens = simulate_ensemble(model, start, trajectory, runs=runs, perturb=PERTURBATION, seed=seed, windows=[window], frames=True, threads=threads,
                                friction=friction, uncertainty=uncertainty, client=client)
    except ConvergenceError:
        # A perturbed run the integrator cannot follow is no leg that settles robustly.
        return Verdict(0.0, float("inf"), runs, model.links, 0.0)
    held, settled, distances = run_outcomes(model.chain, ens, model.chain.configuration(float(goal[0]), float(goal[1]), float(goal[2])), window)
    return Verdict(float(np.mean(settled)), float(np.median(distances)), runs, model.links, float(np.mean(held)))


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


def judge(model: LumpedModel, leg: DynamicLeg, robot: Manipulator, hold: float, runs: int, seed: int = 0, threads: int | None = None,
          uncertainty: Uncertainty | None = None) -> Verdict:
    """The ensemble's verdict on ``leg`` over its final hold, each run drawing its model
    from ``uncertainty`` if given."""
    traj = leg_trajectory(robot, leg.controls, hold, leg.pace)
    end = float(traj["t"][-1])
    return verdict(model, leg.launch, traj, leg.goal, (end - hold, end), runs, seed, threads, uncertainty=uncertainty)


def holds_stably(model: LumpedModel, goal: Sequence[float], uncertainty: Uncertainty | None, links: int = 40) -> bool:
    """Whether ``model`` at ``links`` links holds ``goal`` stably without friction between
    its links and, under ``uncertainty``, with the largest it draws. Joint damping first
    damps a whirl and then, past a bound that depends on the configuration, makes it
    unstable (the findings page), so a goal must hold at both ends of the range."""
    return worst_lambda(model, goal, uncertainty, links) <= 1e-6


def worst_lambda(model: LumpedModel, goal: Sequence[float], uncertainty: Uncertainty | None, links: int = 40) -> float:
    """``lambda_max`` (1/s) of ``goal`` on ``model`` at ``links`` links: without friction
    between the links or, under ``uncertainty``, with the largest it draws, whichever is
    larger (:func:`holds_stably`)."""
    coarse = model.with_links(links)
    lam = coarse.lambda_max(*goal)
    if lam > 1e-6 or uncertainty is None or (uncertainty.bending_damping == 0 and uncertainty.coulomb == 0):
        return lam
    rough = coarse.with_friction(uncertainty.largest_friction(links, model.chain.length))
    return max(lam, rough.lambda_max(*goal))


#: How many models :func:`stable_share` draws, and the share of them in which a goal of the
#: search over an uncertainty must be stable: a goal that the uncertainty makes unstable in
#: one run in ten leaves no leg into it a margin over ``SETTLE_SHARE``.
GOAL_DRAWS, GOAL_STABLE = 20, 0.95


def stable_share(model: LumpedModel, goal: Sequence[float], uncertainty: Uncertainty, draws: int = GOAL_DRAWS, seed: int = 0) -> float:
    """The share of ``draws`` models drawn from ``uncertainty`` (as an ensemble's runs draw
    them from ``model``, with their friction) in which ``goal``'s counterpart, the
    configuration at its controls, is stable; a drawn chain with none there counts as
    unstable. It is the largest friction with the least air that makes goals unstable,
    and at that corner of the default ranges none of the default atlas's second-mode goals
    is stable: what a leg's ensemble meets is how often the draws come near it."""
    draws, seed = count("draws", draws, 1), checked_seed(seed)
    q = model.chain.configuration(float(goal[0]), float(goal[1]), float(goal[2]))
    stable = 0
    for k in range(draws):
        drawn = uncertainty.draw(model, seed, k)
        try:
            p = drawn.counterpart(q)
        except ValueError:
            continue
        stable += drawn.model.with_friction(drawn.friction).lambda_max(p.Lbar, p.Tbar, p.c) <= 1e-6
    return stable / draws


def _slack(atlas: Atlas, mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """``mask`` less the configurations whose top is too close to the chain's full reach
    for the perturbed controls: a rigid chain cannot be pulled longer."""
    length = float(atlas.metadata["chain"]["length"])
    top = np.hypot(atlas.r, atlas.h)
    return mask & (length - top >= 2 * PERTURBATION.controls)


def launches(atlas: Atlas, reach: NDArray[np.bool_], count: int = 8) -> list[int]:
    """Up to ``count`` stable feasible configurations in ``reach`` nearest the straight
    chain (small ``|r|``, ``h`` near ``L``, with slack for the perturbed controls), one
    per band of rotation speed, the straightest first; none farther from the straight
    chain than ``STRAIGHT`` (``|r| + L - h`` over ``L``)."""
    length = float(atlas.metadata["chain"]["length"])
    idx = np.flatnonzero(_slack(atlas, reach).ravel())
    if idx.size == 0:
        return []
    straight = (np.abs(atlas.r.ravel()[idx]) + (length - atlas.h.ravel()[idx])) / length
    omega = atlas.omega.ravel()[idx]
    bands = np.digitize(omega, np.linspace(omega.min(), omega.max() + 1e-9, count + 1))
    best = [k[np.argmin(straight[k])] for k in (np.flatnonzero(bands == b) for b in np.unique(bands))]
    return [int(idx[k]) for k in sorted(best, key=lambda k: straight[k]) if straight[k] <= STRAIGHT]


def goals(atlas: Atlas, mask: NDArray[np.bool_], count: tuple[int, int] = (12, 4), damping: NDArray[np.float64] | None = None) -> list[int]:
    """The most stable configuration in ``mask`` (with slack for the perturbed controls)
    in each cell of ``count[0]`` bands of rotation speed by ``count[1]`` bands of ``c``,
    the most stable first, by ``damping`` (an array over the atlas's grid, 1/s; by default
    its ``lambda_max``). How robustly a dynamic leg ends in a goal varies across a
    band far more than the goal's own damping does, so the goals cover the bands in
    ``c`` too."""
    idx = np.flatnonzero(_slack(atlas, mask).ravel())
    if idx.size == 0:
        return []
    lam, omega, c = (atlas.lambda_max if damping is None else damping).ravel()[idx], atlas.omega.ravel()[idx], np.broadcast_to(atlas.c, atlas.shape).ravel()[idx]
    cells = np.digitize(omega, np.linspace(omega.min(), omega.max() + 1e-9, count[0] + 1)) * (count[1] + 2) \
        + np.digitize(c, np.linspace(c.min(), c.max() + 1e-9, count[1] + 1))
    best = [k[np.argmin(lam[k])] for k in (np.flatnonzero(cells == b) for b in np.unique(cells))]
    return [int(idx[k]) for k in sorted(best, key=lambda k: lam[k])]


def routes(robot: Manipulator, a: NDArray[np.float64], b: NDArray[np.float64]) -> list[list[NDArray[np.float64]]]:
    """Feasible control paths from ``a`` to ``b`` (signed controls): straight, or through
    one control that opens the radius out first (as the paper's route did, keeping the
    top off the robot's base while the chain comes down), 0.3 or 0.5 of the way to the
    goal's rotation speed, the top as far on its way down or twice as far: how much
    slack the chain has when it spins up decides whether it opens into the new mode, and
    the ensembles, not this list, tell which suits."""
    r_out = np.sign(b[0]) * max(abs(a[0]), abs(b[0])) * np.array([1.0, 1.5, 2.0])
    vias = [np.array([r, a[1] + f * (b[1] - a[1]), a[2] + min(1.0, g * f) * (b[2] - a[2])]) for r in r_out for f in (0.3, 0.5) for g in (1.0, 2.0)]
    candidates = [[a, b]] + [[a, v, b] for v in vias]
    return [c for c in candidates if feasible_path(robot, c)]


def candidates(atlas: Atlas, robot: Manipulator, reach: NDArray[np.bool_], mask: NDArray[np.bool_], skip: Sequence[Point] = (),
               damping: NDArray[np.float64] | None = None) -> list[DynamicLeg]:
    """The dynamic legs worth trying, from the launches in ``reach`` (less those in
    ``skip``) to the goals in ``mask``, in the order to try them: the most stable goals
    first by ``damping`` (:func:`goals`; a leg's transients stay, so a goal deep in its
    stable region is the likeliest to hold them), and for each goal the shortest legs in
    control space first."""
    ctrl = lambda i: np.array([atlas.r.ravel()[i], atlas.omega.ravel()[i], atlas.h.ravel()[i]])  # noqa: E731
    shape = (len(atlas.Lbar), len(atlas.Tbar), len(atlas.c))
    point = lambda i: atlas.point(np.unravel_index(i, shape))  # noqa: E731
    scale = np.array([1e-2, 10.0, 1e-2])
    legs = []
    for rank, g in enumerate(goals(atlas, mask, damping=damping)):
        for a in (a for a in launches(atlas, reach) if point(a) not in skip):
            # The robot holds |r|: the goal's radius on the launch's side of the axis.
            target = ctrl(g) * np.array([np.sign(ctrl(a)[0]) * np.sign(ctrl(g)[0]), 1.0, 1.0])
            for path in routes(robot, ctrl(a), target):
                cost = sum(np.linalg.norm((q - p) / scale) for p, q in zip(path[:-1], path[1:]))
                legs += [((rank, cost * pace), DynamicLeg(point(a), point(g), [tuple(map(float, c)) for c in path], pace)) for pace in PACES]
    return [leg for _, leg in sorted(legs, key=lambda t: t[0])]
