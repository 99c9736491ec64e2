"""A plan executed with the loop closed: the robot follows the plan's timed controls and
adds the correction of a gain schedule's controllers, each in turn, the markers seen
against the steady shape of the configuration the plan has reached (``docs/control.md``).

The run starts on the simulated chain's steady shape at the plan's first configuration
(its counterpart for a drawn chain, the controls scaled by its length, as open-loop
ensembles run a plan) and is judged against the steady shape of the plan's last
configuration: :func:`~rotchain.control.closed_loop.held` on it says whether the chain
ended there.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._core import ConvergenceError
from .._checks import choice, count, non_negative, positive, thread_count
from ..kinematics.chain import Chain
from ..lumped.friction import JointFriction, core_values
from ..lumped.model import LumpedModel
from ..robot.end_effector import trajectory_columns
from ..robot.trajectory import Trajectory
from ..simulation.simulator import LINK_MODELS
from ..simulation.start_state import start_state
from ..simulation.planar_modes import goal_frames, planar_modes
from ..simulation.uncertainty import ModelDraw, Uncertainty
from ..simulation.verdicts import MODE_SHARE, NEAR
from .closed_loop import ACCELERATION, LOST, HeldRun, held
from .kalman import TOP_NOISE
from .sampled import Sampling
from .schedule import HALF_TURN, GainSchedule, schedule_systems


def track(schedule: GainSchedule, trajectory: Trajectory, *, hold: float = 0.0, start: Sequence[float] | None = None, draw: ModelDraw | None = None,
          links: int | None = None, link_model: str = "rods", output_dt: float = 0.02, seed: int = 0, acceleration: float = ACCELERATION, lost: float = LOST,
          friction: JointFriction | None = None, sensing: Sampling | None = None, kick: ArrayLike | None = None) -> HeldRun:
    """Simulates ``trajectory`` and ``hold`` s more at its end with the loop of
    ``schedule`` closed: on its model at ``links`` links (by default its own), or on
    ``draw``'s model (drawn from an uncertainty, its friction added to ``friction``), from
    the steady shape at ``start`` (by default the schedule's first configuration) moved by
    ``kick`` (the nodes' displacements in m, ``(links + 1, 3)``, the ends' rows zero), the
    camera at the rate and latency of ``sensing`` (by default those the loops were
    designed for); the run's ``steady`` is the simulated chain's steady shape at the last configuration, its
    ``omega`` the rotation speed there."""
    choice("link_model", link_model, LINK_MODELS)
    output_dt, hold = positive("output_dt", output_dt), non_negative("hold", hold)
    if draw is not None and links is not None:
        raise ValueError("give links (the schedule's chain at another link count) or draw (a model drawn from an uncertainty), not both")
    simulated, run_controls, x0, v0, steady, scale = tracked_setting(schedule, trajectory, draw, None if links is None else count("links", links, 2), start, link_model)
    x0 = x0 if kick is None else x0 + _kick(kick, x0.shape)
    duration = float(trajectory["t"][-1]) + hold
    friction = draw.friction_with(friction) if draw is not None else friction
    s, camera = schedule, schedule.sampling if sensing is None else sensing
    out = simulated._core.simulate_closed(x0, v0, trajectory_columns(run_controls), duration, output_dt, link_model, schedule_systems(s), s.starts.tolist(), list(s.transfers),
                                          camera.rate, camera.latency, list(s.markers.positions), s.markers.noise, TOP_NOISE, int(seed), s.reference_t.tolist(),
                                          np.ascontiguousarray(s.reference * scale), float(acceleration), positive("lost", lost), friction=core_values(friction))
    when = lambda x: None if np.isnan(x) else float(x)
    return HeldRun(out["t"], out["theta"], out["positions"], out["frame_t"], out["deviation"], out["rate"], out["command"], float(run_controls["omega"][-1]), steady,
                   when(out["saturated"]), when(out["lost"]), np.array(s.markers.positions))


def tracked_setting(schedule: GainSchedule, trajectory: Trajectory, draw: ModelDraw | None, links: int | None, start: Sequence[float] | None = None,
                    link_model: str = "rods") -> tuple[LumpedModel, Trajectory, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], float]:
    """What a tracked run starts from: the simulated model (the schedule's, at ``links``
    links, or ``draw``'s), the controls it runs (scaled to a drawn chain's length), its
    start state on its steady shape at ``start`` (by default the first configuration), its
    steady shape at the last, and the scale of the markers' reference (the drawn chain's
    length factor)."""
    simulated = draw.model if draw is not None else schedule.model.with_links(links) if links is not None else schedule.model
    scale = 1.0 if draw is None else draw.length_factor
    run_controls = trajectory if draw is None else draw.trajectory(trajectory)
    begin = schedule.configurations[0] if start is None else np.asarray(start, dtype=np.float64)
    if begin.shape != (3,) or not np.all(np.isfinite(begin)):
        raise ValueError(f"start = {start!r} must be a configuration (Lbar, Tbar, c)")
    first, last = (_simulated_configuration(schedule.model.chain, q, draw) for q in (begin, schedule.configurations[-1]))
    x0, v0 = start_state(simulated, first, run_controls, link_model)
    # A schedule that holds its shapes turned half a turn has the top at -r of their own.
    turn = HALF_TURN if schedule.half_turn else np.ones(3)
    end = np.array([[turn[0] * run_controls["r"][-1], run_controls["h"][-1]]])
    steady = simulated._core.steady_shapes(np.array([last]), end, link_model == "rods")[0] * turn
    return simulated, run_controls, x0, v0, steady, scale


def _kick(kick: ArrayLike, shape: tuple[int, ...]) -> NDArray[np.float64]:
    """The start's node displacements, or a ValueError: the ends are where the robot and
    the fixed end hold them, so only the free nodes move (the run's first step pulls
    them back onto the links' lengths)."""
    d = np.asarray(kick, dtype=np.float64)
    if d.shape != shape or not np.all(np.isfinite(d)) or np.any(d[[0, -1]] != 0.0):
        raise ValueError(f"kick must be finite node displacements (m) of shape {shape}, the ends' rows zero; got shape {d.shape}")
    return d


def _simulated_configuration(chain: Chain, q: NDArray[np.float64], draw: ModelDraw | None) -> tuple[float, float, float]:
    """The simulated chain's configuration at the nominal one ``q``'s controls."""
    if draw is None:
        return float(q[0]), float(q[1]), float(q[2])
    c = draw.counterpart(chain.configuration(*q))
    return c.Lbar, c.Tbar, c.c


def track_ensemble(schedule: GainSchedule, trajectory: Trajectory, runs: int = 20, uncertainty: Uncertainty = Uncertainty(), *, seed: int = 0,
                   threads: int | None = None, **options: Any) -> list[HeldRun | None]:
    """``runs`` runs of :func:`track`, run ``k`` on the model drawn from ``uncertainty``
    by ``seed`` and ``k`` (its marker noise from the same), in parallel on ``threads``
    (all cores by default); None for a run whose integration broke down (the chain
    flung about faster than its step can follow: lost)."""
    runs = count("runs", runs, 1)
    draws = [uncertainty.draw(schedule.model, seed, k) for k in range(runs)]

    def one(k: int) -> HeldRun | None:
        try:
            return track(schedule, trajectory, draw=draws[k], seed=seed + k, **options)
        except ConvergenceError:
            return None

    with ThreadPoolExecutor(max_workers=thread_count(threads) or os.cpu_count()) as pool:
        return list(pool.map(one, range(runs)))


def settled(run: HeldRun, chain: Chain, goal: Sequence[float], hold: float) -> bool:
    """Whether ``run`` ended in the configuration ``goal``'s mode, held: not lost, over
    its last ``hold`` s at least ``MODE_SHARE`` of its frames in the goal's mode
    (:func:`~rotchain.simulation.planar_modes.goal_frames`, as open-loop ensembles count
    it), and within :data:`~rotchain.control.closed_loop.WITHIN` of its own chain's steady
    shape at the goal's controls over its last second
    (:func:`~rotchain.control.closed_loop.held`). The distance is to its own chain's shape,
    not the nominal goal's: a drawn chain's steady shape at the same controls lies several
    millimetres from the nominal one (4 to 9 mm measured at a second-mode goal 20 mm wide)."""
    if run.lost is not None:
        return False
    last = run.t >= run.t[-1] - float(hold) - 1e-9
    L, T, c = (float(x) for x in goal)
    inside, _ = goal_frames(chain, planar_modes(run.positions[last]), chain.configuration(L, T, c), NEAR)
    return bool(inside.mean() >= MODE_SHARE) and held(run)
