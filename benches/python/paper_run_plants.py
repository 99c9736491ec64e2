"""The paper's control history tracked about its own run, measured: how the nominal rods
move along it, how well the plant along the run (``Plant.along``) predicts a small
deviation there against a smooth run, and the chain with loops designed about the run's
own states, then the loop at [F].

    python benches/python/paper_run_plants.py

Loops and runs at 20 rod links, the default sensing; prints the figures the findings
quote (``docs/findings.md``, the paper's history held with feedback).
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

import rotchain
from rotchain._core import ConvergenceError
from rotchain.control.export import system
from rotchain.control.feedback import Loop
from rotchain.control.history import history_schedule
from rotchain.control.kalman import kalman
from rotchain.control.lqr import design
from rotchain.control.plant import Plant
from rotchain.control.reduction import reduce
from rotchain.control.sampled import Sampling
from rotchain.control.schedule import GainSchedule, _transfer
from rotchain.control.sensing import Markers, on_links
from rotchain.control.tracking import settled, track, track_ensemble
from rotchain.robot.end_effector import trajectory_columns
from rotchain.robot.trajectory import Trajectory
from rotchain.simulation.paper import paper_experiment, paper_holds, paper_start
from rotchain.simulation.start_state import start_state

#: The loops' model, and the slow modes (1/s) a deviation is made of.
MODEL = rotchain.LumpedModel(rotchain.Chain(), links=20, mass="rods")
SLOW = 80.0


def motion(start: tuple[float, float, float], history: Trajectory) -> None:
    """The nominal chain's speed in the rotating frame from 30 to 50 s, and its top link's
    tension over 30 ms at 31 s."""
    along = Plant.along(MODEL, start, history, np.arange(30.0, 50.01, 0.5))
    speeds = [np.linalg.norm(p.velocities, axis=1).max() for p in along]
    k = int(np.argmax(speeds))
    print(f"nominal rods, 20 links: node speed in the rotating frame {min(speeds):.3f} to {max(speeds):.3f} m/s over 30 to 50 s (largest at {along[k].t:g} s)")
    t = np.arange(31.0, 31.0301, 0.001)
    tensions = np.array([r["tensions"] for r in _records(start, history, t)])
    j = int(np.argmax(np.ptp(tensions, axis=0) / tensions.mean(axis=0)))
    swing = tensions[:, j]
    print(f"  link {j + 1} from the fixed end swings most from 31.00 to 31.03 s: {swing.max():.3f} N at {t[np.argmax(swing)]:.3f} s, "
          f"{swing.min():.3f} N at {t[np.argmin(swing)]:.3f} s")


def _records(start: tuple[float, float, float], trajectory: Trajectory, times: NDArray[np.float64]) -> list[dict]:
    """The core's records of the plants along the run (their link tensions too)."""
    x0, v0 = start_state(MODEL, start, trajectory, "rods")
    return MODEL._core.run_plants(x0, v0, trajectory_columns(trajectory), times.tolist())


def _after(trajectory: Trajectory, t: float) -> Trajectory:
    """The trajectory from its sample at ``t`` (s) on, its clock started there."""
    i = int(np.searchsorted(trajectory["t"], t - 1e-9))
    return Trajectory.of({k: trajectory[k][i:] - (trajectory["t"][i] if k == "t" else 0.0) for k in trajectory if k != "waypoint_times"})


def _states(p: Plant, deviation: NDArray[np.float64], trajectory: Trajectory, times: list[float]) -> list[dict]:
    """The rods' records at ``times`` along ``trajectory`` from ``p``'s state moved by
    ``deviation`` (the frame at angle 0 when it starts)."""
    n, w = p.nodes, p.omega
    assert p.velocities is not None
    x, v = p.positions.copy(), p.velocities.copy()
    x[1:n + 1] += deviation[:3 * n].reshape(n, 3)
    v[1:n + 1] += deviation[3 * n:6 * n].reshape(n, 3)
    v += np.stack([-w * x[:, 1], w * x[:, 0], np.zeros(len(x))], axis=1)
    return MODEL._core.run_plants(np.ascontiguousarray(x), np.ascontiguousarray(v), trajectory_columns(trajectory), times, 1e-10, 1e-12)


def prediction(name: str, start: tuple[float, float, float], trajectory: Trajectory, at: float) -> None:
    """How well the plant along the run at ``at`` s predicts a 10 um deviation of its slow
    modes after 5, 20 and 100 ms: frozen there, and relinearised every 0.5 ms."""
    p = Plant.along(MODEL, start, trajectory, [at])[0]
    n, slow = p.nodes, reduce(p, SLOW)
    d = np.random.default_rng(0).normal(size=p.states)
    d[6 * n:] = 0.0
    d = slow.lift @ (slow.project @ d)
    d *= 1e-5 / np.abs(d[:3 * n]).max()
    rest = _after(trajectory, at)
    state = lambda r: np.concatenate([r["positions"][1:n + 1].ravel(), r["velocities"][1:n + 1].ravel(), np.zeros(6)])  # noqa: E731
    errors = []
    for tau in (0.005, 0.02, 0.1):
        fine = list(np.arange(0.002, 0.002 + tau + 1e-9, 0.0005))
        base, off = _states(p, np.zeros_like(d), rest, fine), _states(p, d, rest, fine)
        d0 = state(off[0]) - state(base[0])
        actual = state(off[-1]) - state(base[-1]) - d0
        frozen = scipy.linalg.expm(np.asarray(base[0]["a"]) * tau) @ d0 - d0
        ltv = d0.copy()
        for a, b in zip(base[:-1], base[1:]):
            ltv = scipy.linalg.expm(0.5 * (np.asarray(a["a"]) + np.asarray(b["a"])) * 0.0005) @ ltv
        err = lambda guess: np.linalg.norm((guess - actual)[:3 * n]) / np.linalg.norm(actual[:3 * n])  # noqa: E731
        errors.append(f"{1e3 * tau:g} ms {100 * err(frozen):.1f} % frozen, {100 * err(ltv - d0):.1f} % relinearised")
    print(f"  {name} at {at:g} s: " + "; ".join(errors))


def along_the_run(start: tuple[float, float, float], history: Trajectory, F: tuple[float, float, float], begin: float, until: float, every: float) -> GainSchedule:
    """Loops designed about the nominal run's states every ``every`` s from ``begin`` to
    ``until`` (the last holding on to [F]'s 50 s), the markers' reference the run's own,
    then the loops at [F] (their estimate starting from nothing, as when they close
    alone)."""
    times = np.arange(begin, until - 1e-9, every)
    sampling, markers = Sampling(), Markers.even()
    loops = [Loop(design(p, sampling=sampling), kalman(p, markers, sampling)) for p in Plant.along(MODEL, start, history, times)]
    systems = [system(loop) for loop in loops]
    width = systems[0][0].shape[0] - loops[0].estimator.Phi.shape[0]
    nominal = rotchain.simulate(MODEL, start, history, output_dt=0.02)
    keep = (nominal.t >= begin - 1e-9) & (nominal.t < 50.0 - 1e-9)
    reference = np.stack([on_links(markers.positions, x) for x in nominal.rotating[keep]])
    growth = np.array([loop.growth() for loop in loops])
    # The loops along the run hold no configuration: their rows repeat [F]'s, against which
    # only the run's end is judged.
    along = GainSchedule(MODEL, np.tile(F, (len(loops), 1)), times, systems, [_transfer(a, b, width) for a, b in zip(loops[:-1], loops[1:])],
                         nominal.t[keep], reference, sampling, markers, growth, np.full(len(loops), np.nan))
    return along.followed_by(history_schedule(MODEL, history, 50.0, F))


def tracked(start: tuple[float, float, float], history: Trajectory, F: tuple[float, float, float], begin: float, until: float, every: float) -> None:
    """The nominal chain with the loops of :func:`along_the_run`, stopped 20 cm off."""
    began = time.perf_counter()
    schedule = along_the_run(start, history, F, begin, until, every)
    growth = schedule.growth[schedule.starts < 50.0]
    head = f"loops about the run every {every:g} s from {begin:g} to {until:g} s ({len(growth)} loops, frozen growth up to {growth.max():.3g} 1/s, {np.mean(growth > 0):.0%} above 0)"
    try:
        run = track(schedule, history, start=start, lost=0.2)
        print(f"{head}: the nominal chain {'held' if settled(run, MODEL.chain, F, 5.0) else 'not held'}, lost {run.lost}, saturated {run.saturated}, "
              f"{1e3 * run.node_deviation()[-50:].max():.1f} mm from the S over the last second ({time.perf_counter() - began:.1f} s)")
    except ConvergenceError as e:
        print(f"{head}: the nominal chain broke down ({e}) ({time.perf_counter() - began:.1f} s)")
    drawn = track_ensemble(schedule, history, 20, start=start, lost=0.2)
    good = sum(r is not None and settled(r, MODEL.chain, F, 5.0) for r in drawn)
    print(f"  over the uncertainty {good} of 20 held, {sum(r is not None and r.lost is not None for r in drawn)} lost, {sum(r is None for r in drawn)} broke down")


def main() -> None:
    history, F = paper_experiment(), paper_holds()[-1].configuration
    q = paper_start()
    start = (q.Lbar, q.Tbar, q.c)
    motion(start, history)
    print("a plant's prediction of a 10 um deviation of the slow modes (error of its change):")
    s = MODEL.chain.configuration(11.0, 1.0, 0.6)
    t = np.linspace(0.0, 2.0, 201)
    ramp = Trajectory.of({"t": t, "r": np.full_like(t, s.r), "omega": s.omega + t, "h": np.full_like(t, s.h)})
    prediction("the S left under a 1 rad/s^2 ramp (smooth)", (11.0, 1.0, 0.6), ramp, 0.8)
    for at in (31.0, 45.0):
        prediction("the paper's history", start, history, at)
    tracked(start, history, F, 30.0, 50.0, 0.1)
    tracked(start, history, F, 30.0, 35.0, 0.02)


if __name__ == "__main__":
    main()
