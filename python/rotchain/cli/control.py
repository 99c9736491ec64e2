"""``rotchain control``: the controller that holds a configuration through the top end,
with its estimator, checked on the full plant and written as a file others can run."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from .arguments import LINKS, NON_NEGATIVE, POSITIVE, RUNS, SLOPE, UNCERTAINTY, Ranged, chain_options, model, model_options, uncertainty

if TYPE_CHECKING:
    from ..control.feedback import Loop

NAME = "control"
HELP = "design the feedback that holds a configuration, and write it as a controller file"


def options(p: argparse.ArgumentParser) -> None:
    """The options of ``rotchain control``."""
    from ..control.kalman import DISTURBANCE
    from ..control.lqr import Weights
    from ..control.sampled import Sampling
    from ..control.sensing import MARKERS, NOISE

    chain_options(p)
    model_options(p)
    p.add_argument("--Lbar", type=POSITIVE, default=11.0, help="the configuration held (default: the second mode's S at 11, 1, 0.6)")
    p.add_argument("--Tbar", type=POSITIVE, default=1.0)
    p.add_argument("--c", type=SLOPE, default=0.6)
    p.add_argument("--links", type=LINKS, help="links of the model designed on (default 40, or 10 over an atlas)")
    g = p.add_argument_group("sensing (defaults: a lab's motion-capture camera)")
    g.add_argument("--rate", type=POSITIVE, default=Sampling.rate, help="frames, and commands, per second (Hz)")
    g.add_argument("--latency", type=NON_NEGATIVE, default=Sampling.latency, help="from a frame to the robot acting on it (s)")
    g.add_argument("--markers", type=Ranged(int, 1), default=MARKERS, help="markers evenly spaced along the chain")
    g.add_argument("--noise", type=POSITIVE, default=NOISE, help="each marker coordinate's noise (m)")
    g.add_argument("--disturbance", type=POSITIVE, default=DISTURBANCE, help="the random acceleration the estimator expects on each node (m/s^2)")
    w = p.add_argument_group("weights: what costs one unit")
    w.add_argument("--node", type=POSITIVE, default=Weights.node, help="a mean node deviation (m)")
    w.add_argument("--top", type=POSITIVE, default=Weights.top, help="the top's deviation from its steady point (m)")
    w.add_argument("--vertical", type=POSITIVE, help="the top's vertical deviation (m; default: as --top)")
    w.add_argument("--acceleration", type=POSITIVE, default=Weights.acceleration, help="the top's acceleration (m/s^2)")
    p.add_argument("--friction", type=Ranged(float, 0, 1), default=0.0, metavar="SHARE",
                   help="friction between the links of the model designed on, as a share of the default uncertainty's largest (default none)")
    h = p.add_argument_group("holding it in simulation")
    h.add_argument("--hold", type=NON_NEGATIVE, default=0.0, metavar="SECONDS", help="simulate the chain held this long, rods, from 1 mm along its growing mode (default: no simulation)")
    h.add_argument("--runs", type=RUNS, default=20, help="runs of the hold, each its own model drawn from the uncertainty and its own noise")
    h.add_argument("--uncertainty", type=UNCERTAINTY, default=1.0, metavar="SCALE", help="the models drawn: 'default' (the default), 'none' or a multiple of the default's ranges")
    a = p.add_argument_group("over an atlas")
    a.add_argument("--atlas", metavar="FILE", help="instead of one configuration: the loop's verdict at every configuration of this atlas, written with it as a new atlas file")
    a.add_argument("--margins", action="store_true", help="with --atlas: also the extra latency each held configuration survives (about four times the cost)")
    a.add_argument("--figures", metavar="DIR", help="with --atlas: the stable and the held configurations side by side")
    a.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("-o", "--output", help="controller file (JSON; default controller.json), or with --atlas the atlas with its closed-loop verdicts (.h5, .nc or .npz; default closed_loop_atlas.h5)")


def _over_atlas(args: argparse.Namespace) -> int:
    """The loop's verdicts over an atlas, written, summarised and drawn."""
    import os

    from .. import plots
    from ..control.held_atlas import LINKS, held_atlas
    from ..control.lqr import Weights
    from ..control.sampled import Sampling
    from ..control.sensing import Markers
    from ..stability.atlas import Atlas

    output = args.output or "closed_loop_atlas.h5"
    held = held_atlas(Atlas.load(args.atlas), args.links or LINKS, Sampling(args.rate, args.latency), Markers.even(args.markers, args.noise),
                      Weights(args.node, args.top, args.acceleration, args.vertical), args.disturbance, margins=args.margins, progress=not args.quiet)
    held.save(output)
    meta = held.metadata["closed_loop"]
    print(f"{held.summary()}\nclosed loop: {meta['seconds']:.1f} s, loops designed on {meta['links']} links, {meta['failed']} configurations without one\nwritten: {output}")
    if args.figures:
        print("figure: " + plots.held_region(held, os.path.join(args.figures, "held_region.png")))
    return 0


def run(args: argparse.Namespace) -> int:
    """Designs the loop, reports it and writes the file; 1 where it does not hold."""
    if args.atlas:
        return _over_atlas(args)
    from ..control import export
    from ..lumped.friction import JointFriction
    from ..control.controllability import modal_reach
    from ..control.feedback import Loop
    from ..control.kalman import kalman
    from ..control.lqr import Weights, design
    from ..control.plant import Plant
    from ..control.sampled import Sampling
    from ..control.sensing import Markers, visibility

    from ..simulation.uncertainty import Uncertainty

    links = args.links or 40
    m = model(args, links, args.mass or "rods")
    if args.friction > 0:
        largest = Uncertainty().largest_friction(links, m.chain.length)
        m = m.with_friction(JointFriction(damping=args.friction * largest.damping, coulomb=args.friction * largest.coulomb))
    q = m.chain.configuration(args.Lbar, args.Tbar, args.c)
    sampling = Sampling(args.rate, args.latency)
    plant = Plant.at(m, args.Lbar, args.Tbar, args.c)
    controller = design(plant, Weights(args.node, args.top, args.acceleration, args.vertical), sampling)
    markers = Markers.even(args.markers, args.noise)
    loop = Loop(controller, kalman(plant, markers, sampling, args.disturbance))
    print(f"{q}\n{m.links} links ({m.mass}); open loop lambda_max {m.lambda_max(args.Lbar, args.Tbar, args.c):.4g} 1/s")
    growing = [x for x in modal_reach(plant, slower_than=controller.reduced.cutoff) if x.growth > 0]
    for x, seen in zip(growing, visibility(plant, markers, [x.shape for x in growing])):
        print(f"  growing mode {x.eigenvalue.real:.4g}{x.eigenvalue.imag:+.4g}j 1/s: input gain {x.gain:.3g} s, markers see {seen:.3g} m per m")
    growth = loop.growth()
    print(f"closed loop at {sampling.rate:g} Hz, {1e3 * sampling.latency:g} ms, {len(markers.positions)} markers: largest growth {growth:.3g} 1/s; "
          f"designed on {controller.reduced.slow} modes below {controller.reduced.cutoff:.0f} 1/s; "
          f"survives {1e3 * loop.delay_margin():.2f} ms more latency")
    output = args.output or "controller.json"
    export.save(loop, output)
    print(f"written: {output}")
    if args.hold > 0:
        _report_holds(loop, args)
    return 0 if growth < 0 else 1


def _report_holds(loop: Loop, args: argparse.Namespace) -> None:
    """Holds the configuration ``--runs`` times over the uncertainty, with the loop and
    without it, and prints how often it held and the top's largest correction."""
    from ..control.closed_loop import hold_ensemble, held
    from ..simulation.uncertainty import Uncertainty

    drawn = uncertainty(args.uncertainty)
    over = "the nominal model" if drawn is None else f"the model's uncertainty at {args.uncertainty:g} times the default"
    runs = hold_ensemble(loop, args.runs, drawn or Uncertainty.none(), args.hold)
    alone = hold_ensemble(loop, args.runs, drawn or Uncertainty.none(), args.hold, acceleration=0.0)
    distance, acceleration = (max(r.correction()[k] for r in runs) for k in (0, 1))
    print(f"held {args.hold:g} s in {sum(held(r) for r in runs)} of {args.runs} runs over {over}, without the loop in {sum(held(r) for r in alone)}; "
          f"the top's largest correction {1e3 * distance:.3f} mm, {acceleration:.3f} m/s^2 (inertial frame); "
          f"the chain within {1e3 * max(r.node_deviation()[-50:].max() for r in runs):.3f} mm of its shape over the last second")
