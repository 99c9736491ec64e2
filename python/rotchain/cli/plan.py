"""``rotchain plan``: plan a manipulation over an atlas, print its waypoints and legs, and
draw its path and controls."""

from __future__ import annotations

import argparse
import os
import time
from typing import TYPE_CHECKING

import numpy as np

from .. import plots
from .arguments import FINITE, NON_NEGATIVE, POSITIVE, RUNS, Ranged, dynamic_leg_options, target, uncertainty, uncertainty_option
from .presets import ROBOTS, robot
from .text import table

if TYPE_CHECKING:
    from ..planning.plans import Plan

NAME = "plan"
HELP = "plan a manipulation over an atlas"


def options(p: argparse.ArgumentParser) -> None:
    """The options of ``rotchain plan``."""
    p.add_argument("--atlas", required=True, help="atlas file from rotchain atlas")
    p.add_argument("--start", default="rest", help="rest, lobes=K, crossings=K or Lbar,Tbar,c")
    p.add_argument("--goal", action="append", required=True, help="a goal (repeat for several, reached in order)")
    p.add_argument("--robot", choices=ROBOTS, default="paper",
                   help="paper: the paper's estimated limits; free: no limits; vs060: the controls the VS-060 arm holds within its joints' limits (the arm extra)")
    p.add_argument("--max-lambda", type=FINITE, default=1.0, help="largest lambda_max allowed along a leg (1/s)")
    p.add_argument("--dc", type=Ranged(float, 0, 1), nargs=2, default=(0.1, 0.5), metavar=("MIN", "MAX"), help="allowed |c_i - c_j| between waypoints")
    p.add_argument("--cost", choices=("time", "length"), default="time")
    p.add_argument("--transient", type=POSITIVE, default=2e-3, help="largest lag and free oscillation each leg may cause (m); sets how slowly legs run")
    p.add_argument("--nodes", type=Ranged(int, 2), default=3000, help="stable feasible configurations in the search graph")
    p.add_argument("--neighbours", type=RUNS, default=30, help="candidate legs from each configuration")
    p.add_argument("--max-rounds", type=RUNS, default=100, help="rounds of lazy leg checks")
    p.add_argument("--hold", type=NON_NEGATIVE, default=5.0, help="seconds held at each goal")
    p.add_argument("--dynamic", action="store_true", help="reach goals beyond a fold by dynamic legs judged by ensembles of simulations (an atlas of 20 links or more, or one converged per configuration)")
    dynamic_leg_options(p)
    uncertainty_option(p, "the model's uncertainty a dynamic leg's last ensemble draws from: 'default', 'none' (the default: the nominal model) or a multiple of the default's ranges")
    p.add_argument("--feedback", action="store_true",
                   help="walk through configurations the robot's loop holds, over a closed-loop atlas (rotchain control --atlas), with a gain schedule in the plan, through the goals in order and held at the last")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("-o", "--output", required=True, help="plan file (JSON)")
    p.add_argument("--figures", metavar="DIR")


def run(args: argparse.Namespace) -> int:
    """Plans; prints and writes the plan and draws it, or prints why there is none."""
    from ..planning.planner import plan
    from ..stability.atlas import Atlas

    atlas = Atlas.load(args.atlas)
    limits = robot(args.robot)
    goals = [target(g) for g in args.goal]
    began = time.perf_counter()
    if args.feedback:
        from ..planning.feedback_planner import plan_with_feedback

        result = plan_with_feedback(atlas, target(args.start), goals[-1], limits, hold=args.hold, via=goals[:-1])
    else:
        result = plan(atlas, target(args.start), goals, limits, max_lambda=args.max_lambda, dc=tuple(args.dc), cost=args.cost,
                      transient=args.transient, nodes=args.nodes, neighbours=args.neighbours, hold=args.hold, max_rounds=args.max_rounds,
                      dynamic=args.dynamic, runs=args.runs, budget=args.budget, progress=not args.quiet, uncertainty=uncertainty(args.uncertainty))
    took = time.perf_counter() - began
    if not result.found:
        print(f"no plan ({took:.1f} s): {result.reason}")
        if args.figures:
            # Where the goal lies beyond a fold, the regions show it.
            print("figures: " + plots.fold_regions(atlas, os.path.join(args.figures, "fold_regions.png")))
        return 1
    result.save(args.output)
    _report(args, result, took)
    if args.figures:
        paths = [
            plots.plan_path(atlas, result, limits, os.path.join(args.figures, "plan_path.png")),
            plots.plan_controls(result, os.path.join(args.figures, "plan_controls.png")),
        ]
        print("figures: " + ", ".join(paths))
    return 0


def _leg(result: Plan, k: int) -> str:
    """What the table says of the leg that ends at waypoint ``k``: its largest
    ``lambda_max``, or a dynamic leg's last verdict."""
    dynamic = {d["waypoint"]: d for d in result.dynamic}
    if k in dynamic:
        v = dynamic[k]["verdicts"][-1]
        held = f", {v['held']:.0%} hold its mode" if "held" in v else ""
        return f"dynamic: {v['success']:.0%} of {v['runs']} runs settle at {v['links']} links{held}"
    return "" if k == 0 else f"{result.leg_lambda[k - 1]:.2e}"


def _report(args: argparse.Namespace, result: Plan, took: float) -> None:
    """The plan's waypoints and legs, its duration and what finding it took."""
    from ..planning.plans import waypoint_names

    rows = [[name, f"{w[0]:.3f}", f"{w[1]:.3f}", f"{w[2]:.3f}", "goal" if k in result.goals else "", _leg(result, k)]
            for k, (name, w) in enumerate(zip(waypoint_names(len(result.waypoints)), result.waypoints))]
    print(table(rows, ["waypoint", "Lbar", "Tbar", "c", "", "max lambda on the leg [1/s]"]))
    where = "the last goal" if result.feedback is not None else "each goal"
    print(f"\nduration {result.duration:.1f} s (holds {args.hold:g} s at {where}), largest lambda_max on a quasi-static leg {np.nanmax(result.leg_lambda):.2e} 1/s")
    if result.feedback is not None:
        f = result.feedback
        print(f"planned in {took:.1f} s; a walk of {f['samples']} samples held by {len(f['controllers'])} loops ({f['rate']:g} Hz, {1e3 * f['latency']:g} ms, "
              f"{len(f['markers']['arc_length'])} markers), each checked on every sample it holds and halfway between")
    else:
        checked, candidates = result.checked_legs()
        print(f"planned in {took:.1f} s; {checked} of {candidates} candidate legs checked by continuation")
    print(f"written: {args.output}")
