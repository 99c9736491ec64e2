"""``rotchain simulate``: run a plan, or the paper's experiment, in the time domain; report
its holds, and judge the final hold by an ensemble or by robustness curves."""

from __future__ import annotations

import argparse
import os
import pathlib
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .. import plots
from ..kinematics.chain import Chain
from ..lumped.model import LumpedModel
from ..simulation.simulator import ENGINES, LINK_MODELS
from .presets import ARMS
from .arguments import LINKS, NON_NEGATIVE, POSITIVE, RUNS, client, scheduler_option, uncertainty, uncertainty_option

if TYPE_CHECKING:
    from dask.distributed import Client

    from ..control.closed_loop import HeldRun, Holder
    from ..control.schedule import GainSchedule
    from ..kinematics.configuration import Configuration
    from ..lumped.friction import JointFriction
    from ..planning.plans import Plan
    from ..robot.trajectory import Trajectory
    from ..simulation.ensemble import Ensemble
    from ..simulation.holds import Hold
    from ..simulation.simulator import Simulation

NAME = "simulate"
HELP = "simulate a plan's execution in the time domain"


def options(p: argparse.ArgumentParser) -> None:
    """The options of ``rotchain simulate``."""
    p.add_argument("plan", nargs="?", help="plan file from rotchain plan")
    p.add_argument("--paper-experiment", action="store_true", help="run the paper's own control history on the paper's chain instead of a plan")
    p.add_argument("--links", type=LINKS, help="links of the simulated chain (default: the plan's, or 40 for the paper's experiment); the same chain, its link stiffness scaled with their number")
    p.add_argument("--link-model", choices=LINK_MODELS, default="rods", help="rigid rods (default) or the lumped model's point masses on springs")
    p.add_argument("--engine", choices=ENGINES, default="rotchain", help="rotchain's integrator or MuJoCo (the mujoco extra)")
    p.add_argument("--mjcf", metavar="FILE", help="also write the chain and its trajectory as MJCF, for MuJoCo")
    p.add_argument("--runs", type=RUNS, default=1, help="with more than 1: also judge the final hold by an ensemble of this many perturbed rod runs")
    uncertainty_option(p, "each ensemble run draws its own model from the model's uncertainty: 'default', 'none' (the default) or a multiple of the default's ranges")
    p.add_argument("--robustness", action="store_true", help="robustness curves of the final hold: runs that settle against the uncertainty's scale, all sources and each alone "
                                                             "(--runs per ensemble, 10 by default); for a plan made with feedback, with its loops closed, "
                                                             "and against the camera's latency and rate")
    scheduler_option(p, "run the ensembles")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.add_argument("--joint-damping", type=NON_NEGATIVE, default=0.0, metavar="B", help="viscous friction between neighbouring links (N m s/rad; default none)")
    p.add_argument("--joint-friction", type=NON_NEGATIVE, default=0.0, metavar="TAU", help="Coulomb friction torque between neighbouring links (N m; default none)")
    p.add_argument("--output-dt", type=POSITIVE, default=0.02, help="seconds between saved frames")
    p.add_argument("-o", "--output", default="run.npz", help="run file (.npz; default run.npz)")
    p.add_argument("--figures", metavar="DIR")
    p.add_argument("--view", metavar="FILE", help="with --runs: the ensemble's runs side by side in 3-D on one HTML page (the view extra): "
                                                  "their final holds, or for a plan made with feedback every run that was not lost")
    p.add_argument("--controller", metavar="FILE", help="hold the configuration of a controller file from rotchain control instead, with its loop closed")
    p.add_argument("--hold", type=POSITIVE, default=60.0, metavar="SECONDS", help="with --controller: how long to hold it (default 60 s)")
    p.add_argument("--arm", choices=ARMS, help="with --controller or a plan made with feedback: also this arm following the corrected path, joint by joint against its limits (the arm extra); "
                                           "with --controller and --engine mujoco, the arm simulated carrying the top, the loop closed through it")


def experiment(args: argparse.Namespace) -> tuple[LumpedModel, Configuration | Sequence[float], Trajectory, Plan | None, list[Hold]]:
    """The model, start, trajectory and plan (if any) of the run that the arguments ask
    for, and the holds of the paper's experiment (a plan's follow from the run)."""
    from ..planning.plans import Plan
    from ..simulation.paper import paper_experiment, paper_holds, paper_start

    if args.paper_experiment:
        if args.plan:
            raise ValueError("give a plan file or --paper-experiment, not both")
        model = LumpedModel(Chain(), links=args.links or 40)
        return model, paper_start(model.chain), paper_experiment(), None, paper_holds(model.chain)
    if not args.plan:
        raise ValueError("give a plan file from rotchain plan, or --paper-experiment")
    p = Plan.load(args.plan)
    if not p.found or p.trajectory is None or p.model is None:
        raise ValueError(f"{args.plan!r} holds no executable plan")
    model = LumpedModel.from_metadata(p.model)
    if args.links:
        model = model.with_links(args.links)
    return model, p.waypoints[0], p.trajectory, p, []


def run(args: argparse.Namespace) -> int:
    """Simulates, writes and reports the run, and judges its final hold if asked."""
    from ..lumped.friction import JointFriction
    from ..simulation.simulator import simulate

    if args.view and (args.runs < 2 or args.robustness or args.controller):
        raise ValueError("--view draws the runs of an ensemble of a plan or the paper's experiment: give --runs 2 or more, without --robustness or --controller")
    if args.controller:
        return _held(args)

    model, start, traj, p, holds = experiment(args)
    if p is not None and p.feedback is not None:
        return _tracked(args, p)
    friction = JointFriction(damping=args.joint_damping, coulomb=args.joint_friction)
    # Connect first: a scheduler that does not answer leaves nothing written.
    dask = client(args.scheduler) if args.scheduler else None
    try:
        sim = simulate(model, start, traj, output_dt=args.output_dt, link_model=args.link_model, engine=args.engine, friction=friction)
        holds = p.holds(float(sim.t[-1])) if p is not None else holds
        out = pathlib.Path(args.output)
        sim.save(out)
        _report(args, model, sim, holds, out)
        if args.mjcf:
            from ..simulation.mujoco_engine import mjcf

            mjcf(model, traj, start=start, path=args.mjcf, friction=friction)
            print(f"written: {args.mjcf} (the chain and trajectory as MJCF)")
        if args.runs > 1 and not args.robustness:
            _ensemble(args, model, start, traj, holds, friction, dask)
        if args.robustness:
            _robustness(args, model, start, traj, holds, friction, dask, out)
    finally:
        if dask is not None:
            dask.close()
    return 0


def _tracked(args: argparse.Namespace, p: Plan) -> int:
    """A plan made with feedback, run with its gain schedule's loops closed: once on the
    plan's chain at ``--links`` (40 by default) in ``--engine``, and with ``--runs`` over
    ``--uncertainty`` in rotchain; 1 where the run does not end in the goal's mode, held."""
    from .._core import ConvergenceError
    from ..control.tracking import settled, track, track_ensemble
    from ..lumped.friction import JointFriction
    from ..simulation.uncertainty import Uncertainty

    if args.link_model != "rods" or args.mjcf:
        raise ValueError("a plan made with feedback runs rods, without --mjcf")
    assert p.trajectory is not None  # experiment() refuses a plan without one
    schedule, goal = p.gain_schedule(), p.waypoints[p.goals[-1]]
    # The goal is held from the walk's last waypoint to the trajectory's end.
    hold = float(p.trajectory["t"][-1] - p.trajectory["waypoint_times"][-1])
    friction = JointFriction(damping=args.joint_damping, coulomb=args.joint_friction)
    links = args.links or 40
    try:
        if args.engine == "mujoco":
            from ..control.mujoco_loop import track_in_mujoco

            run = track_in_mujoco(schedule, p.trajectory, links=links, output_dt=args.output_dt, friction=friction)
        else:
            run = track(schedule, p.trajectory, links=links, output_dt=args.output_dt, friction=friction)
    except ConvergenceError as e:
        print(f"with its loops closed ({len(schedule.systems)} loops), {links} links in {args.engine}: lost, the integration broke down ({e}); nothing written")
        return 1
    run.save(args.output)
    ok = settled(run, schedule.model.chain, goal, hold)
    deviation, push = run.correction()
    print(f"with its loops closed ({len(schedule.systems)} loops), {links} links in {args.engine}: {'ends in the goal mode, held' if ok else 'does not end in the goal mode, held'}; "
          f"{'lost at t = ' + format(run.lost, '.2f') + ' s; ' if run.lost is not None else ''}correction at most {1e3 * deviation:.3f} mm and {push:.3f} m/s^2\nwritten: {args.output}")
    if args.arm:
        ok = _arm_tracks(run, p, args) and ok
    if args.figures:
        print("figures: " + ", ".join([plots.corrections(run, os.path.join(args.figures, "corrections.png")),
                                       plots.held_animation(run, os.path.join(args.figures, "held.gif"))]))
    if args.runs > 1 and not args.robustness:
        drawn = uncertainty(args.uncertainty)
        runs = track_ensemble(schedule, p.trajectory, args.runs, drawn or Uncertainty.none(), friction=friction, output_dt=args.output_dt)
        good = sum(r is not None and settled(r, schedule.model.chain, goal, hold) for r in runs)
        print(f"{good} of {args.runs} runs in rotchain over {'the nominal model' if drawn is None else 'the uncertainty'} end in the goal mode, held")
        whole = [r for r in runs if r is not None and r.lost is None]
        if args.view and whole:
            _ensemble_view(args.view, whole, schedule.model, f"the plan ({args.runs - len(whole)} lost runs left out)")
        elif args.view:
            print(f"every run was lost: {args.view} not written")
    if args.robustness:
        _tracked_robustness(args, schedule, p.trajectory, goal, hold)
    return 0 if ok else 1


def _tracked_robustness(args: argparse.Namespace, schedule: GainSchedule, trajectory: Trajectory, goal: Sequence[float], hold: float) -> None:
    """A feedback plan's robustness curves over the uncertainty and against the camera's
    latency and rate (over the default uncertainty), written beside the run, with their
    figures under ``--figures``."""
    import json

    from ..control.tracking_robustness import sensing_robustness, tracking_robustness
    from ..simulation.uncertainty import Uncertainty

    runs = args.runs if args.runs > 1 else 10
    curves = tracking_robustness(schedule, trajectory, goal, hold, runs=runs, progress=not args.quiet)
    out = pathlib.Path(args.output)
    target = out.with_name(out.stem + "-robustness.json")
    curves.save(target)
    sensing = sensing_robustness(schedule, trajectory, goal, hold, Uncertainty(), runs=runs)
    camera = out.with_name(out.stem + "-sensing.json")
    camera.write_text(json.dumps({"format": "rotchain-sensing-robustness", "runs": runs, "design": {"rate": schedule.sampling.rate, "latency": schedule.sampling.latency},
                                  **{name: {"values": v.tolist(), "held": share.tolist()} for name, (v, share) in sensing.items()}}))
    rows = "\n".join(f"  {name}: " + ", ".join(f"{x:g} {unit}: {share:.0%}" for x, share in zip(scale * v, shares))
                     for (name, (v, shares)), scale, unit in zip(sensing.items(), (1e3, 1.0), ("ms", "Hz")))
    print(f"robustness with the loops closed:\n{curves.summary()}\nover the default uncertainty, by the camera's latency and rate:\n{rows}\nwritten: {target}, {camera}")
    if args.figures:
        print("figures: " + ", ".join([plots.robustness(curves, os.path.join(args.figures, "robustness.png"), "robustness with the loops closed"),
                                       plots.sensing_curves(sensing, schedule.sampling, os.path.join(args.figures, "sensing.png"))]))


def _arm_tracks(run: HeldRun, p: Plan, args: argparse.Namespace) -> bool:
    """Prints how much of each limit the arm ``--arm`` uses following the plan with the
    run's corrections, writes its joints' figure with ``--figures``; whether it stays
    within its limits."""
    from ..control.arm_check import tracked_arm_trajectory
    from ..robot.arm.arm import RAMP, TOOL
    from .presets import arm

    assert p.trajectory is not None and p.model is not None
    jt = tracked_arm_trajectory(run, p.trajectory, Chain(**p.model["chain"]), arm(args.arm, TOOL, RAMP))
    margins = jt.margins()
    print(f"the {args.arm} follows the plan with its corrections {'within' if margins.within else 'beyond'} its limits, fixed end at {jt.fixed_end.round(4).tolist()} m:\n{margins.table()}")
    if args.figures:
        print("figure: " + plots.joint_limits(jt, os.path.join(args.figures, "arm_joints.png")))
    return margins.within


def _report(args: argparse.Namespace, model: LumpedModel, sim: Simulation, holds: list[Hold], out: pathlib.Path) -> None:
    """What a run did, printed, and its figures."""
    from ..simulation.holds import hold_summary

    print(f"simulated {sim.t[-1]:.1f} s at {model.links} links ({sim.link_model}, {sim.engine}, step {sim.dt:.2e} s); "
          f"largest link length error {sim.max_stretch.max():.1e}")
    if sim.distance is not None:
        print(f"largest distance from the plan {1e3 * np.nanmax(sim.distance):.1f} mm, off the dynamic legs")
    for h in holds:
        print(hold_summary(sim, model.chain, h))
    print(f"at the end: crossings {sim.crossings[-1]}, lobes {sim.lobes[-1]}\nwritten: {out}")
    if args.figures:
        marks = [h.start for h in holds]
        paths = [
            plots.simulation_shapes(sim, os.path.join(args.figures, "simulation_shapes.png")),
            plots.simulation_modes(sim, os.path.join(args.figures, "simulation_modes.png"), marks),
            plots.simulation_animation(sim, os.path.join(args.figures, "simulation.gif")),
        ]
        print("figures: " + ", ".join(paths))


def _ensemble(args: argparse.Namespace, model: LumpedModel, start: Configuration | Sequence[float], traj: Trajectory, holds: list[Hold],
              friction: JointFriction, dask: Client | None) -> None:
    """Judges the final hold by an ensemble of perturbed runs of the same trajectory, with
    the same friction between the links as the single run, over the model's uncertainty
    at the scale asked for."""
    from ..simulation.verdicts import MODE_SHARE, NEAR, judged_ensemble

    label, t0, t1, goal = holds[-1]
    assert goal is not None  # the final hold, a plan's or the experiment's, has its configuration
    drawn = uncertainty(args.uncertainty)
    v, ens = judged_ensemble(model, start, traj, goal, (t0, t1), args.runs, friction=friction, uncertainty=drawn, client=dask)
    if args.view and ens is not None:
        _ensemble_view(args.view, ens, model, f"the {label}")
    elif args.view:
        print(f"a run's integration broke down: {args.view} not written")
    over = "the nominal model" if drawn is None else f"the model's uncertainty at {args.uncertainty:g} times the default"
    print(f"ensemble of {v.runs} perturbed runs over {over} ({v.links} links nominal): {v.success:.0%} settle in the {label} "
          f"(in its mode {MODE_SHARE:.0%} of the time, within {NEAR:.0%} of its radius at the median), {v.held:.0%} hold its mode; "
          f"median distance {v.distance:.0%} of the radius")


def _ensemble_view(path: str, runs: Ensemble | list[HeldRun], model: LumpedModel, what: str) -> None:
    """The page of an ensemble's runs side by side."""
    from ..view import scene, write_html

    view = scene(runs, chain=model.chain, side=True)
    write_html(view, path)
    print(f"written: {path} ({len(view.tracks)} runs side by side over {what}, {view.decimation()})")


def _robustness(args: argparse.Namespace, model: LumpedModel, start: Configuration | Sequence[float], traj: Trajectory, holds: list[Hold],
                friction: JointFriction, dask: Client | None, out: pathlib.Path) -> None:
    """The robustness curves of the final hold, printed, saved beside the run and drawn."""
    from ..simulation.robustness import robustness

    label, t0, t1, goal = holds[-1]
    assert goal is not None
    runs = args.runs if args.runs > 1 else 10
    curves = robustness(model, start, traj, goal, (t0, t1), runs=runs, friction=friction, client=dask, progress=not args.quiet)
    target = out.with_name(out.stem + "-robustness.json")
    curves.save(target)
    print(f"robustness in the {label}:\n{curves.summary()}\nwritten: {target}")
    if args.figures:
        print("figure: " + plots.robustness(curves, os.path.join(args.figures, "robustness.png"), f"robustness of the {label}"))


def _held(args: argparse.Namespace) -> int:
    """Holds a controller file's configuration with its loop closed, in the engine asked
    for, once (written) and over the uncertainty with ``--runs``; 1 where a run lost it."""
    from ..control.closed_loop import Holder, held, hold, hold_ensemble
    from ..lumped.friction import JointFriction
    from ..simulation.uncertainty import Uncertainty

    if args.plan or args.paper_experiment:
        raise ValueError("give a plan, --paper-experiment or --controller, one of them")
    holder = Holder.from_file(args.controller)
    friction = JointFriction(damping=args.joint_damping, coulomb=args.joint_friction)
    if args.engine == "mujoco" and args.arm:
        return _held_by_arm(args, holder, friction)
    if args.engine == "mujoco":
        from ..control.mujoco_loop import hold_in_mujoco

        run = hold_in_mujoco(holder, args.hold, output_dt=args.output_dt, friction=friction)
    else:
        run = hold(holder, args.hold, link_model=args.link_model, output_dt=args.output_dt, friction=friction)
    out = pathlib.Path(args.output)
    run.save(out)
    distance, acceleration = run.correction()
    print(f"held {args.hold:g} s at {holder.plant.configuration} ({holder.plant.model.links} links, {args.engine}): {'held' if held(run) else 'not held'}; "
          f"within {1e3 * run.node_deviation()[-50:].max():.3f} mm over the last second; the top's largest correction {1e3 * distance:.3f} mm, "
          f"{acceleration:.3f} m/s^2; lost {run.lost}, saturated {run.saturated}\nwritten: {out}")
    ok = held(run)
    if args.arm:
        ok = _arm_follows(run, holder, args.arm) and ok
    if args.runs > 1:
        drawn = uncertainty(args.uncertainty)
        runs = hold_ensemble(holder, args.runs, drawn or Uncertainty.none(), args.hold, link_model=args.link_model, friction=friction)
        print(f"held in {sum(held(r) for r in runs)} of {args.runs} runs over the uncertainty at {args.uncertainty:g} times the default")
        ok = ok and all(held(r) for r in runs)
    return 0 if ok else 1


def _held_by_arm(args: argparse.Namespace, holder: Holder, friction: JointFriction) -> int:
    """Holds a controller file's configuration in MuJoCo with the arm ``--arm`` carrying
    the top, the loop closed through its joints; 1 where it lost the chain or went beyond
    a limit."""
    from ..control.closed_loop import held
    from ..control.mujoco_arm_hold import hold_with_arm
    from ..robot.arm.arm import RAMP, TOOL
    from .presets import arm

    through = hold_with_arm(holder, arm(args.arm, TOOL, RAMP), args.hold, output_dt=args.output_dt, friction=friction)
    run, margins = through.run, through.joints.margins()
    out = pathlib.Path(args.output)
    run.save(out)
    distance, acceleration = run.correction()
    used = ", ".join(f"{kind} {100 * float(share.max()):.1f} %" for kind, share in margins.used.items())
    print(f"held {args.hold:g} s at {holder.plant.configuration} ({holder.plant.model.links} links, mujoco, through the {args.arm}): {'held' if held(run) else 'not held'}; "
          f"within {1e3 * run.node_deviation()[-50:].max():.3f} mm over the last second; the top's largest correction {1e3 * distance:.3f} mm, {acceleration:.3f} m/s^2; "
          f"the tool within {1e3 * through.tool_error.max():.3f} mm of its path; the joints {'within' if margins.within else 'beyond'} their limits: "
          f"largest share of a limit used: {used}\nwritten: {out}")
    return 0 if held(run) and margins.within else 1


def _arm_follows(run: HeldRun, holder: Holder, name: str) -> bool:
    """Prints how much of each limit the arm ``name`` uses following the run's corrected
    path; whether it stays within them."""
    from ..control.arm_check import arm_trajectory
    from ..robot.arm.arm import RAMP, TOOL
    from .presets import arm

    margins = arm_trajectory(run, holder, arm(name, TOOL, RAMP)).margins()
    used = ", ".join(f"{kind} {100 * float(share.max()):.1f} %" for kind, share in margins.used.items())
    print(f"the {name} follows the corrected path {'within' if margins.within else 'beyond'} its limits: largest share of a limit used: {used}")
    return margins.within
