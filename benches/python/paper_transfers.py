"""The paper's control history held with feedback at its waypoints, the chain taken across
its two jumps by optimised transfers with loops along them, measured.

    python benches/python/paper_transfers.py [--runs 20] [--robust 0]

The robot follows the history open loop to 33 s (``BOW_FROM``), where the chain is near
the bow the history leads it along. From there the robot's motion is designed as one run
from that bow: the history to [D] (35 s) and ``DWELL`` s at [D]'s controls; a transfer of
``JUMP`` s that takes the chain over into the S at those controls; ``DWELL`` s more; the history
from [D] through [E] (45 s); and a second transfer in the history's 5 s from [E] to [F],
from where the chain is at [E] (it lags behind the S there) into the S at [F]; then 5 s
held at [F]. Both transfers are designed at 20 rod links from where that run, followed
from the steady bow at 33 s, leaves the chain
(:func:`~rotchain.planning.transfer.optimise_transfer` with a ``lead``); with
``--robust``, the first for as many drawn chains as well, at 20 links and from another
seed than the judged runs'. Loops along the
nominal run hold the chain on it from 33 s (one every ``EVERY`` s,
:func:`~rotchain.control.run_schedule.run_schedule`, with ``WEIGHTS``), then the loop at [F].
Runs at 20 and 40 links and over the default uncertainty, judged by ``settled`` at [F].
Prints the figures the findings quote (``docs/findings.md``).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import rotchain
from rotchain._core import ConvergenceError
from rotchain.control.basin import basin
from rotchain.control.lqr import Weights
from rotchain.control.run_schedule import run_schedule
from rotchain.control.schedule import GainSchedule, gain_schedule
from rotchain.control.tracking import settled, track, track_ensemble
from rotchain.planning.transfer import Transfer, optimise_transfer
from rotchain.robot.trajectory import Trajectory
from rotchain.simulation.paper import paper_experiment, paper_holds, paper_start
from rotchain.simulation.uncertainty import Uncertainty

MODEL = rotchain.LumpedModel(rotchain.Chain(), links=20, mass="rods")
#: How long (s) the robot holds [D] before and after the first transfer.
DWELL = 3.0
#: How long (s) the first transfer, from the bow into the S at [D]'s controls, takes.
JUMP = 3.0
#: The interval (s) between the loops along the run.
EVERY = 0.05
#: The loops' weights: the top's vertical deviation costs one unit at 0.2 mm, not 2 mm.
#: At [D]'s controls the chain has 1.61 mm of slack, and corrections that raise the top
#: by more pull it taut (docs/findings.md).
WEIGHTS = Weights(vertical=2e-4)
#: When the designed run begins and the loops close (s): the chain is 2.4 mm from the bow
#: then, and lags further behind it later (docs/findings.md).
BOW_FROM = 33.0
D, E = 35.0, 45.0


def until(trajectory: Trajectory, t: float) -> Trajectory:
    """``trajectory`` up to its sample at ``t`` (s)."""
    j = int(np.searchsorted(trajectory["t"], t - 1e-9))
    return Trajectory.of({k: trajectory[k][:j + 1] for k in trajectory if k != "waypoint_times"})


def between(trajectory: Trajectory, a: float, b: float) -> Trajectory:
    """``trajectory`` from its sample at ``a`` to the one at ``b`` (s), its clock from 0."""
    i, j = (int(np.searchsorted(trajectory["t"], t - 1e-9)) for t in (a, b))
    return Trajectory.of({k: trajectory[k][i:j + 1] - (trajectory["t"][i] if k == "t" else 0.0) for k in trajectory if k != "waypoint_times"})


def stay(trajectory: Trajectory, seconds: float, at: int = -1) -> Trajectory:
    """``seconds`` at the controls of ``trajectory``'s sample ``at`` (its last by default)."""
    n = int(round(seconds / 0.01)) + 1
    return Trajectory(np.linspace(0.0, seconds, n), *(np.full(n, trajectory[k][at]) for k in ("r", "omega", "h")))


def whole(transfer: Transfer) -> Trajectory:
    """A transfer's controls from its start's steady shape: its lead, then itself."""
    return transfer.trajectory if transfer.lead is None else transfer.lead.append(transfer.trajectory)


#: The bow (no crossing, one lobe) and the S (one crossing, two lobes), as ``(crossings, lobes)``.
BOW, S = (0, 1), (1, 2)


def shape_at(history: Trajectory, t: float, kind: tuple[int, int]) -> tuple[float, float, float]:
    """The configuration of ``kind`` (``BOW`` or ``S``) at the history's controls at ``t`` s."""
    i = int(round(t / 0.01))
    q = next(q for q in MODEL.chain.solve_controls(history["r"][i], history["omega"][i], history["h"][i], Tbar_min=1e-4, c_min=1e-4) if (q.crossings, q.lobes) == kind)
    return q.Lbar, q.Tbar, q.c


def designed(history: Trajectory, robust: int = 0) -> tuple[Transfer, Transfer]:
    """The two transfers, both led from the steady bow at ``BOW_FROM`` s: the bow into the
    S at [D]'s controls in ``JUMP`` s, after the history to [D] and ``DWELL`` s there, for
    ``robust`` drawn chains as well; and after ``DWELL`` s more and the history from [D] to
    [E], the chain into the S at [F] in the history's 5 s."""
    to_D = between(history, BOW_FROM, D)
    lead = to_D.append(stay(to_D, DWELL))
    transfers: list[Transfer] = []
    drawn = [Uncertainty(links=(MODEL.links,)).draw(MODEL, 1, k) for k in range(robust)]
    for name, goal, seconds, draws in (("[D] bow to S", shape_at(history, D, S), JUMP, drawn), ("[E] S to [F] S", paper_holds()[-1].configuration, 5.0, [])):
        if transfers:
            jumped = lead.append(transfers[0].trajectory)
            lead = jumped.append(stay(jumped, DWELL)).append(between(history, D, E))
        began = time.perf_counter()
        t = optimise_transfer(MODEL, shape_at(history, BOW_FROM, BOW), goal, seconds, lead=lead, draws=draws)
        a, slack = t.amplitudes, MODEL.chain.slack(t.trajectory["r"], t.trajectory["h"])
        print(f"transfer {name} in {seconds:g} s: designed in {time.perf_counter() - began:.1f} s ({t.evaluations} runs), misses by {1e3 * t.miss:.2f} mm, "
              f"{1e3 * t.speed:.1f} mm/s; bumps up to {1e3 * np.abs(a[0]).max():.1f} mm in r, {np.abs(a[1]).max():.2f} rad/s, {1e3 * np.abs(a[2]).max():.1f} mm in h; "
              f"slack at least {1e3 * slack.min():.2f} mm (its ends {1e3 * slack[0]:.2f} and {1e3 * slack[-1]:.2f} mm)")
        transfers.append(t)
    return transfers[0], transfers[1]


def loops_along(second: Transfer) -> tuple[Trajectory, GainSchedule]:
    """The second transfer's whole run from the steady bow at ``BOW_FROM`` s (the first
    transfer is in its lead), and the loops along it from its own start, then the loop at
    [F] from its end."""
    run = whole(second)
    T = float(run["t"][-1])
    along = run_schedule(MODEL, second.start, run, np.arange(0.0, T - 1e-9, EVERY), weights=WEIGHTS)
    hold_F = gain_schedule(MODEL, [paper_holds()[-1].configuration], [T])
    return run, along.followed_by(hold_F.turned() if second.turned else hold_F)


def left_at(history: Trajectory) -> float:
    """How far (m, the largest node distance) the history leaves the chain from the bow
    at ``BOW_FROM`` s, where the designed run starts."""
    q, to = paper_start(), until(history, BOW_FROM)
    run = rotchain.simulate(MODEL, (q.Lbar, q.Tbar, q.c), to, output_dt=0.01)
    bow = MODEL._core.steady_shapes(np.array([shape_at(history, BOW_FROM, BOW)]), np.array([[to["r"][-1], to["h"][-1]]]), True)[0]
    return float(np.linalg.norm(run.rotating[-1] - bow, axis=1).max())


def judged(name: str, schedule: GainSchedule, controls: Trajectory, goal: tuple[float, float, float], hold: float, runs: int) -> None:
    """The nominal chain at 20 and 40 links and ``runs`` over the uncertainty, each held
    ``hold`` s at the controls' end, judged in ``goal``'s mode."""
    start = paper_start()
    begin = (start.Lbar, start.Tbar, start.c)
    for links in (20, 40):
        try:
            run = track(schedule, controls, hold=hold, start=begin, links=links, lost=0.2)
            distance, push = run.correction()
            print(f"{name}, nominal at {links} links: {'held' if settled(run, MODEL.chain, goal, hold) else 'not held'}, lost {run.lost}, "
                  f"{1e3 * run.node_deviation()[-50:].max():.2f} mm from its shape over the last second, corrections at most {1e3 * distance:.2f} mm and {push:.2f} m/s^2")
        except ConvergenceError as e:
            print(f"{name}, nominal at {links} links: broke down ({e})")
    began = time.perf_counter()
    drawn = track_ensemble(schedule, controls, runs, hold=hold, start=begin, lost=0.2)
    good = sum(r is not None and settled(r, MODEL.chain, goal, hold) for r in drawn)
    lost = sum(r is not None and r.lost is not None for r in drawn)
    pushes = [r.correction() for r in drawn if r is not None and r.lost is None]
    print(f"  over the uncertainty: {good} of {runs} held, {lost} lost, {sum(r is None for r in drawn)} broke down ({time.perf_counter() - began:.1f} s); "
          f"corrections of those not lost at most {1e3 * max(p[0] for p in pushes):.2f} mm and {max(p[1] for p in pushes):.2f} m/s^2")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--robust", type=int, default=0, help="drawn chains the first transfer is designed for as well")
    args = ap.parse_args()
    history = paper_experiment()
    _, second = designed(history, args.robust)
    began = time.perf_counter()
    run, loops = loops_along(second)
    controls, F = until(history, BOW_FROM).append(run), paper_holds()[-1].configuration
    print(f"{len(loops.starts)} loops, designed in {time.perf_counter() - began:.1f} s; [F]'s hold from {controls['t'][-1]:g} s")
    # The last two are the last loop along the run, checked on no next plant, and [F]'s.
    own, on_next = loops.growth[:-1], loops.between[:-2]
    print(f"  each along the run holds its own plant (growth at most {own.max():.2g} 1/s); {int(np.sum(on_next > 0))} of {on_next.size} "
          f"do not hold the next one's (growth up to {on_next.max():.3g} 1/s)")
    began = time.perf_counter()
    b = basin(loops, run, F, hold=5.0, largest=0.02, steps=5)
    print(f"basin of the run from the steady bow at {BOW_FROM:g} s along its slowest mode: brought back from {1e3 * b.held:.2f} mm, not from "
          f"{'-' if b.failed is None else f'{1e3 * b.failed:.2f}'} mm ({b.runs} runs, {time.perf_counter() - began:.1f} s); the history leaves the chain "
          f"{1e3 * left_at(history):.2f} mm from the bow there")
    judged("held at [F]", loops.shifted(BOW_FROM), controls, F, 5.0, args.runs)


if __name__ == "__main__":
    main()
