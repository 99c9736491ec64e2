"""Transfers: an optimised motion of the top that takes the chain from one steady shape to
another where no walk follows the shape, such as two branches at the same controls, found
by shooting on a reduced model (``docs/planning.md``).

The controls run from the start's to the goal's along a smooth step, plus ``knots`` bumps
per control, ``sin^2(pi s) cos(k pi s)`` for ``k = 0 .. knots - 1`` (``s`` the time over
the duration), each vanishing with its rate at both ends, so that the top starts and ends
steady. The bumps' amplitudes minimise the chain's miss at the end: its nodes' distance
from the goal's steady shape, in :data:`POSITION`, and their speed in the rotating frame,
in :data:`SPEED`; the robot's envelope, the top's acceleration budget and the chain's
slack (the top no nearer to pulling the chain taut than at the transfer's ends, where
the loops' corrections need room: docs/planning.md) are penalties.
The miss has many minima over the amplitudes (a stable start pulls the chain back from
small bumps, so the gradient at no bumps is nearly nothing): a differential evolution over
the bounded amplitudes finds the basin, and a least-squares polish lands in it.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
import scipy.optimize
import scipy.stats
from numpy.typing import NDArray

from .._checks import count, non_negative, positive, thread_count
from .._core import ConvergenceError
from ..lumped.model import LumpedModel
from ..robot.end_effector import trajectory_columns
from ..robot.manipulator import Manipulator
from ..robot.trajectory import Trajectory
from ..kinematics.configuration import Configuration
from ..simulation.start_state import start_state
from ..simulation.uncertainty import ModelDraw
from .dynamic_legs import Coordinates

#: A node this far from the goal's shape at the end (m) costs one unit of the miss.
POSITION = 1e-3
#: A node this fast at the end (m/s, rotating frame) costs one unit: a millimetre's swing
#: at the slow modes' 20 1/s.
SPEED = 2e-2
#: The top's acceleration (m/s^2) the transfer may add to its circling, below the loops' correction limit
#: (:data:`rotchain.control.tracking.ACCELERATION`) so that feedback keeps a share.
TOP_ACCELERATION = 3.0
#: A shortfall of the chain's slack (m) along the transfer that costs as much as a node a
#: millimetre off the goal at the end: the slack is a hard limit, kept as a steep penalty.
SHORTFALL = 1e-6
#: The largest amplitude of one bump of ``r`` (m), ``omega`` (rad/s) and ``h`` (m).
BUMPS = (0.02, 2.0, 0.005)
#: The differential evolution's population per amplitude.
POPULATION = 10
#: The trajectory's sample interval (s).
DT = 0.005
#: The residual of a run that cannot be simulated (the top pulled the chain taut, or the
#: integration broke down): every node a metre off.
FAILED = 1e3


@dataclass(frozen=True)
class Transfer:
    """A transfer from ``start`` to ``goal`` (``(Lbar, Tbar, c)``): the top's
    ``trajectory`` (from time 0), its bumps' ``amplitudes`` (rows ``r`` in m, ``omega`` in
    rad/s, ``h`` in m; one column per knot), and on the model it was designed on, the
    chain's ``miss`` at the end (m: the largest node distance from the goal's steady
    shape) and ``speed`` (m/s: its fastest node there, rotating frame); ``turned`` where the
    robot holds the goal's shape half a turn about the axis (its top at ``-r``), and the
    optimiser's ``evaluations``; ``lead`` the controls followed from ``start``'s steady
    shape before the transfer (None where it starts there)."""

    start: Coordinates
    goal: Coordinates
    trajectory: Trajectory
    amplitudes: NDArray[np.float64]
    miss: float
    speed: float
    turned: bool
    evaluations: int
    lead: Trajectory | None = None


def _basis(s: NDArray[np.float64], knots: int) -> tuple[NDArray[np.float64], ...]:
    """The bumps and their first and second derivatives in ``s``, rows by knot."""
    k = np.arange(knots)[:, None] * np.pi
    S, dS, ddS = np.sin(np.pi * s) ** 2, np.pi * np.sin(2 * np.pi * s), 2 * np.pi**2 * np.cos(2 * np.pi * s)
    C, dC, ddC = np.cos(k * s), -k * np.sin(k * s), -(k**2) * np.cos(k * s)
    return S * C, dS * C + S * dC, ddS * C + 2 * dS * dC + S * ddC


def _step(s: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """A smooth step from 0 to 1 and its first and second derivatives in ``s``, at rest at
    both ends."""
    return s - np.sin(2 * np.pi * s) / (2 * np.pi), 1 - np.cos(2 * np.pi * s), 2 * np.pi * np.sin(2 * np.pi * s)


def _led(model: LumpedModel, start: tuple[float, ...], trajectory: Trajectory, run: bool) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The start state on the steady shape at ``start`` for ``trajectory``; with ``run``,
    the state at ``trajectory``'s end instead, in the frame that turns from there on."""
    x0, v0 = start_state(model, start, trajectory, "rods")
    if not run:
        return x0, v0
    end = model._core.run_plants(x0, v0, trajectory_columns(trajectory), [float(trajectory["t"][-1] - trajectory["t"][0])])[0]
    x, v, w = np.asarray(end["positions"]), np.asarray(end["velocities"]), float(end["omega"])
    return np.ascontiguousarray(x), np.ascontiguousarray(v + np.stack([-w * x[:, 1], w * x[:, 0], np.zeros(len(x))], axis=1))


class _Case:
    """One chain the transfer is designed for: ``model`` (or a ``draw``'s, the controls in
    proportion to its length) from its steady shape at ``start``'s controls, along
    ``lead`` where given; its goal's shape at the goal's controls, turned where
    ``turned``."""

    def __init__(self, model: LumpedModel, start: Configuration, goal: Configuration, lead: Trajectory | None, first: Trajectory, turned: bool,
                 draw: ModelDraw | None = None) -> None:
        self.draw, self.model = draw, model if draw is None else draw.model
        a, b = (q if draw is None else draw.counterpart(q) for q in (start, goal))
        self.x0, self.v0 = _led(self.model, (a.Lbar, a.Tbar, a.c), self.controls(first if lead is None else lead), lead is not None)
        shape = self.model._core.steady_shapes(np.array([[b.Lbar, b.Tbar, b.c]]), np.array([[b.r, b.h]]), True)[0]
        self.goal = shape * np.array([-1.0, -1.0, 1.0]) if turned else shape

    def controls(self, trajectory: Trajectory) -> Trajectory:
        """The robot's controls for this chain."""
        return trajectory if self.draw is None else self.draw.trajectory(trajectory)

    def end(self, trajectory: Trajectory) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """The free nodes' positions and velocities at the end of ``trajectory`` (rotating
        frame), or None where the run cannot be simulated."""
        try:
            record = self.model._core.run_plants(self.x0, self.v0, trajectory_columns(self.controls(trajectory)), [float(trajectory["t"][-1])])[0]
        except (ValueError, ConvergenceError):
            return None
        return np.asarray(record["positions"])[1:-1], np.asarray(record["velocities"])[1:-1]

    def miss(self, trajectory: Trajectory) -> NDArray[np.float64]:
        """The scaled miss at the end of ``trajectory``: the nodes' distance and speed."""
        end, nodes = self.end(trajectory), self.goal.shape[0] - 2
        if end is None:
            return np.full(6 * nodes, FAILED)
        x, v = end
        return np.concatenate([((x - self.goal[1:-1]) / POSITION).ravel(), (v / SPEED).ravel()])


class _Shooting:
    """The chains of ``model`` and ``draws`` run from ``start``, along ``lead`` where
    given, then along the controls of some bumps, and their misses at the end."""

    def __init__(self, model: LumpedModel, start: Coordinates, goal: Coordinates, duration: float, knots: int, bumps: Sequence[float],
                 robot: Manipulator, acceleration: float, lead: Trajectory | None = None, draws: Sequence[ModelDraw] = (), slack: float | None = None) -> None:
        a, b = model.chain.configuration(*start), model.chain.configuration(*goal)
        begin = np.array(a.signed_controls if lead is None else [lead[k][-1] for k in ("r", "omega", "h")])
        self.turned = bool(begin[0] * b.r < 0)
        self.ends = np.array([begin, (-b.r if self.turned else b.r, b.omega, b.h)])
        self.t = np.linspace(0.0, duration, max(int(np.ceil(duration / DT)), 8) + 1)
        s = self.t / duration
        self.base, self.bumps = _step(s), _basis(s, knots)
        self.duration, self.knots, self.scale = duration, knots, np.asarray(bumps, dtype=float)
        self.robot, self.acceleration, self.chain = robot, acceleration, model.chain
        self.slack = float(self.chain.slack(self.ends[:, 0], self.ends[:, 2]).min()) if slack is None else slack
        first = self.trajectory(np.zeros(3 * knots))
        self.cases = [_Case(model, a, b, lead, first, self.turned, d) for d in (None, *draws)]

    def _controls(self, p: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        """The controls ``(r, omega, h)`` and their first and second time derivatives, rows
        by control."""
        amplitudes = p.reshape(3, self.knots) * self.scale[:, None]
        span = (self.ends[1] - self.ends[0])[:, None]
        values = [span * d + amplitudes @ f for d, f in zip(self.base, self.bumps)]
        values[0] = values[0] + self.ends[0][:, None]
        return values[0], values[1] / self.duration, values[2] / self.duration**2

    def trajectory(self, p: NDArray[np.float64]) -> Trajectory:
        """The timed controls of the bumps ``p`` (each in units of its bound)."""
        (r, w, h), (dr, dw, dh), _ = self._controls(p)
        return Trajectory(self.t, r, w, h, r_dot=dr, omega_dot=dw, h_dot=dh)

    def penalties(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        """How far the controls leave the robot's envelope (the share of samples outside
        it), the top's acceleration beyond circling steadily at its controls exceeds its
        budget (root mean square, relative), and the chain's slack falls short of
        ``slack`` (root mean square, in :data:`SHORTFALL`)."""
        (r, w, h), (dr, dw, dh), (ddr, _, ddh) = self._controls(p)
        top = np.sqrt(ddr**2 + (r * dw + 2 * dr * w) ** 2 + ddh**2)
        over = np.maximum(top / self.acceleration - 1.0, 0.0)
        short = np.maximum(self.slack - self.chain.slack(r, h), 0.0)
        return np.array([FAILED * np.mean(~self.robot.feasible(r, w, h)), 100.0 * np.sqrt(np.mean(over**2)), np.sqrt(np.mean(short**2)) / SHORTFALL])

    def residual(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        """Every chain's miss at the end, scaled, and the penalties."""
        trajectory = self.trajectory(p)
        return np.concatenate([*(case.miss(trajectory) for case in self.cases), self.penalties(p)])

    def cost(self, p: NDArray[np.float64]) -> float:
        """The residual's sum of squares per node and chain."""
        return float(np.sum(self.residual(p) ** 2) / self.size)

    @property
    def size(self) -> int:
        """How many nodes the chains have in all."""
        return sum(case.goal.shape[0] - 2 for case in self.cases)


def optimise_transfer(model: LumpedModel, start: Sequence[float], goal: Sequence[float], duration: float, *, knots: int = 4,
                      bumps: Sequence[float] = BUMPS, robot: Manipulator = Manipulator(), acceleration: float = TOP_ACCELERATION,
                      generations: int = 40, seed: int = 0, threads: int | None = None, lead: Trajectory | None = None,
                      draws: Sequence[ModelDraw] = (), slack: float | None = None) -> Transfer:
    """The transfer of ``model``'s chain from its steady shape at ``start`` (or, with a
    ``lead``, from where the chain is at the end of those controls, followed from that
    shape) to the one at ``goal`` (``(Lbar, Tbar, c)``) in ``duration`` s that misses the
    goal least, for ``model`` and for each of ``draws`` (drawn models, each from its own
    steady shape at the same controls in proportion to its length, to its own goal): the
    amplitudes of ``knots`` bumps per control, each within ``bumps`` (``r`` m, ``omega``
    rad/s, ``h`` m), found by a differential evolution of ``generations`` generations
    (from ``seed``, its runs on ``threads`` threads) and polished by least squares; the
    controls within ``robot``'s envelope and the top's acceleration within
    ``acceleration`` (m/s^2) and the chain's slack, the length it has beyond the top's
    distance from the fixed end, at least ``slack`` (m; by default the smaller of the
    transfer's ends'), as penalties. The robot keeps the start's side of the axis:
    a goal whose top lies on the other side is held turned half a turn. The transfer's
    trajectory starts at its own time 0, after the lead.

    >>> import rotchain
    >>> model = rotchain.LumpedModel(rotchain.Chain(), links=6, mass="rods")
    >>> t = optimise_transfer(model, (11.0, 1.0, 0.6), (11.5, 1.0, 0.6), 1.0, knots=2, generations=2)
    >>> bool(t.miss < 1e-3), float(t.trajectory["t"][-1])
    (True, 1.0)
    """
    duration, knots = positive("duration", duration), count("knots", knots, 1)
    generations, acceleration = count("generations", generations, 1), positive("acceleration", acceleration)
    if len(bumps) != 3 or not all(np.isfinite(b) and b >= 0 for b in bumps):
        raise ValueError(f"bumps = {tuple(bumps)!r} must be three amplitudes (r m, omega rad/s, h m) in [0, inf)")
    a, b = _coordinates("start", start), _coordinates("goal", goal)
    shot = _Shooting(model, a, b, duration, knots, bumps, robot, acceleration, lead, draws, None if slack is None else non_negative("slack", slack))
    # The plain step (no bumps) is among the first generation, so the search does no worse.
    first = 2.0 * scipy.stats.qmc.LatinHypercube(3 * knots, seed=seed).random(POPULATION * 3 * knots) - 1.0
    first[0] = 0.0
    with ThreadPoolExecutor(thread_count(threads) or os.cpu_count()) as pool:
        found = scipy.optimize.differential_evolution(shot.cost, [(-1.0, 1.0)] * (3 * knots), maxiter=generations, init=first, seed=seed,
                                                      workers=pool.map, updating="deferred", polish=False, tol=0.0)
    polished = scipy.optimize.least_squares(shot.residual, found.x, bounds=(-1.0, 1.0), method="trf", diff_step=1e-5, max_nfev=50 * knots)
    p = polished.x if 2 * polished.cost <= found.fun * shot.size else found.x
    return _found(shot, p, a, b, lead, int(found.nfev + polished.nfev))


def _coordinates(name: str, value: Sequence[float]) -> Coordinates:
    """A configuration ``(Lbar, Tbar, c)``, or a ValueError naming ``name``."""
    q = np.asarray(value, dtype=np.float64)
    if q.shape != (3,) or not np.all(np.isfinite(q)):
        raise ValueError(f"{name} = {value!r} must be a configuration (Lbar, Tbar, c)")
    return float(q[0]), float(q[1]), float(q[2])


def _found(shot: _Shooting, p: NDArray[np.float64], start: Coordinates, goal: Coordinates, lead: Trajectory | None, evaluations: int) -> Transfer:
    """The transfer of the bumps ``p``, its nominal chain's miss measured."""
    trajectory, nominal = shot.trajectory(p), shot.cases[0]
    end = nominal.end(trajectory)
    if end is None:
        raise ValueError(f"no transfer from {start} to {goal} in {shot.duration} s: every trajectory tried pulls the chain taut or breaks down")
    x, v = end
    return Transfer(start, goal, trajectory, p.reshape(3, shot.knots) * shot.scale[:, None],
                    float(np.linalg.norm(x - nominal.goal[1:-1], axis=1).max()), float(np.linalg.norm(v, axis=1).max()), shot.turned, evaluations, lead)
