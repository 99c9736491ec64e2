"""The paper's control history held with feedback, measured: the loop closed at [F] (the
hold), also with a run stopped only 20 cm off (not 5) and with 10 s more hold; the bow
held from 33 s to 38 s and let go before the loop at [F]; the loop closed at [D] (where
the S appears at the history's controls), over the default uncertainty; and, with a
closed-loop atlas, a plan with feedback through the paper's unstable waypoint [E] into [F].

    python benches/python/paper_feedback.py [--atlas CLOSED_LOOP_ATLAS] [--runs 20]

Prints for each how many runs end in the second mode held within 1 mm of their own
steady shape over the last second (``rotchain.control.tracking.settled``), how many were
lost or broke down, and the nominal run at 40 links.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import rotchain
from rotchain._core import ConvergenceError
from rotchain.control.history import history_schedule
from rotchain.control.schedule import GainSchedule
from rotchain.control.tracking import settled, track, track_ensemble
from rotchain.robot.trajectory import Trajectory
from rotchain.simulation.paper import paper_experiment, paper_holds, paper_start

#: The paper's waypoint [E], the S at its controls (unstable alone at 20 links).
E = (19.29, 1.972, 0.887)


def judge(name: str, schedule: GainSchedule, trajectory: Trajectory, goal: tuple[float, float, float], window: float, runs: int, start: tuple[float, ...] | None,
          **options: float) -> None:
    began = time.perf_counter()
    try:
        run = track(schedule, trajectory, start=start, links=40, **options)
        nominal = f"nominal at 40 links: {'held' if settled(run, schedule.model.chain, goal, window) else 'not held'}, lost {run.lost}, " \
                  f"{1e3 * run.node_deviation()[-50:].max():.2f} mm from its shape over the last second"
    except ConvergenceError as e:
        nominal = f"nominal at 40 links: broke down ({e})"
    drawn = track_ensemble(schedule, trajectory, runs, start=start, **options)
    good = sum(r is not None and settled(r, schedule.model.chain, goal, window) for r in drawn)
    lost = sum(r is not None and r.lost is not None for r in drawn)
    broke = sum(r is None for r in drawn)
    within = sorted(round(1e3 * float(r.node_deviation()[-50:].max()), 1) for r in drawn if r is not None and r.lost is None)
    print(f"{name}: {nominal}; over the uncertainty {good} of {runs} held, {lost} lost, {broke} broke down ({time.perf_counter() - began:.1f} s); "
          f"those not lost, mm from their shapes over the last second: {within}")


def bow_then_F(model: rotchain.LumpedModel, history: Trajectory, F: tuple[float, float, float], held_from: float, let_go: float) -> GainSchedule:
    """Loops on the bow the history leads the chain along from ``held_from`` s, none from
    ``let_go`` s, and the loop at [F] from 50 s (its estimate starting from nothing, as
    when it closes alone)."""
    i, j = (int(round(x / 0.01)) for x in (held_from, let_go))
    bow = next(s for s in model.chain.solve_controls(history["r"][i], history["omega"][i], history["h"][i], Tbar_min=1e-4, c_min=1e-4) if (s.crossings, s.lobes) == (0, 1))
    until_let_go = Trajectory.of({name: history[name][:j + 1] for name in history})
    return history_schedule(model, until_let_go, held_from, (bow.Lbar, bow.Tbar, bow.c)).followed_by(history_schedule(model, history, 50.0, F), let_go)


def open_loop(history: Trajectory, F: tuple[float, float, float], start: tuple[float, ...]) -> None:
    """The nominal open-loop run at 40 links: its mode on the way, and its distance from
    the S at [F]'s controls (turned half a turn: the history's r is a radius) over the hold."""
    model = rotchain.LumpedModel(rotchain.Chain(), links=40, mass="rods")
    sim = rotchain.simulate(model, start, history, output_dt=0.05)
    at = lambda t: int(round(t / 0.05))  # noqa: E731
    print("open loop, 40 links, (crossings, lobes): " + ", ".join(f"{t:g} s {sim.crossings[at(t)]}/{sim.lobes[at(t)]}" for t in (30, 35, 38, 39, 40, 41, 42, 43, 45, 50, 55)))
    S = model._core.steady_shapes(np.array([F]), np.array([[-history["r"][-1], history["h"][-1]]]), True)[0] * np.array([-1.0, -1.0, 1.0])
    hold = sim.t >= 50.0
    away = np.linalg.norm(sim.rotating[hold] - S, axis=-1).max(axis=1)
    print(f"  from the S at [F] over its hold: {1e3 * away.min():.1f} to {1e3 * away.max():.1f} mm")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--atlas")
    ap.add_argument("--runs", type=int, default=20)
    args = ap.parse_args()
    model = rotchain.LumpedModel(rotchain.Chain(), links=20, mass="rods")
    history, F = paper_experiment(), paper_holds()[-1].configuration
    q = paper_start()
    start = (q.Lbar, q.Tbar, q.c)
    open_loop(history, F, start)
    at_F = history_schedule(model, history, 50.0, F)
    judge("the history, the loop closed at [F] (50 s)", at_F, history, F, 5.0, args.runs, start)
    judge("  the same, lost only 20 cm off", at_F, history, F, 5.0, args.runs, start, lost=0.2)
    judge("  the same, held 10 s more", at_F, history, F, 5.0, args.runs, start, lost=0.2, hold=10.0)
    judge("the bow held from 33 to 38 s, then the loop at [F], lost 20 cm off", bow_then_F(model, history, F, 33.0, 38.0), history, F, 5.0, args.runs, start, lost=0.2)
    i = int(round(35.0 / 0.01))
    at_d = [s for s in model.chain.solve_controls(history["r"][i], history["omega"][i], history["h"][i], Tbar_min=1e-4, c_min=1e-4) if (s.crossings, s.lobes) == (1, 2)]
    S = max(at_d, key=lambda s: s.Tbar)
    name = f"the history, the loop closed at [D] (35 s) on the S {S.Lbar:.2f}, {S.Tbar:.3f}, {S.c:.3f}"
    for links in (20, 10):
        try:
            schedule = history_schedule(model.with_links(links), history, 35.0, (S.Lbar, S.Tbar, S.c))
        except ConvergenceError as e:
            print(f"{name}: no schedule at {links} links ({e})")
            continue
        judge(f"{name}, loops at {links} links", schedule, history, F, 5.0, args.runs, start)
        break
    if args.atlas:
        from rotchain.planning.feedback_planner import plan_with_feedback

        atlas = rotchain.Atlas.load(args.atlas)
        for robot, limits in (("the paper's robot", rotchain.Manipulator.paper()), ("a robot without limits", rotchain.Manipulator())):
            began = time.perf_counter()
            p = plan_with_feedback(atlas, "rest", F, limits, via=[E])
            print(f"a plan with feedback for {robot} from rest through [E] into [F]: {'found' if p.found else p.reason} in {time.perf_counter() - began:.1f} s")
            if p.found:
                assert p.feedback is not None and p.trajectory is not None
                print(f"  {p.feedback['samples']} samples, {p.duration:.1f} s, lambda_max up to {np.nanmax(p.leg_lambda):.2f} 1/s")
                goal = p.waypoints[p.goals[-1]]
                run = track(p.gain_schedule(), p.trajectory)
                print(f"  on its own model ({p.gain_schedule().model.links} links): {'held' if settled(run, p.gain_schedule().model.chain, goal, 5.0) else 'not held'}, lost {run.lost}")
                judge("  the plan", p.gain_schedule(), p.trajectory, goal, 5.0, args.runs, None)


if __name__ == "__main__":
    main()
