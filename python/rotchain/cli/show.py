"""``rotchain show``: a run, a plan or an atlas in 3-D, as one HTML page that opens
offline in a browser, and a frame of it as a PNG (the view extra)."""

from __future__ import annotations

import argparse
import os
import time
from typing import Any

from .arguments import NON_NEGATIVE, POSITIVE, chain, chain_options

NAME = "show"
HELP = "a run, a plan or an atlas in 3-D: one HTML page for any browser, offline, and a frame as PNG (the view extra)"


def options(p: argparse.ArgumentParser) -> None:
    """The options of ``rotchain show``."""
    p.add_argument("files", nargs="*", metavar="FILE",
                   help="a simulation or closed-loop run (.npz from rotchain simulate), a plan (.json), a joint trajectory (.json or .csv from "
                        "rotchain arm), or an atlas (.h5, .nc, .npz); several runs of the same times are overlaid, an atlas may come with a plan")
    p.add_argument("-o", "--output", default="view.html", help="the page (default view.html)")
    p.add_argument("--joints", metavar="FILE", help="a joint trajectory (rotchain arm) whose VS-060 is drawn with the run")
    p.add_argument("--png", metavar="FILE", help="also a still of one frame (at --time) as PNG")
    p.add_argument("--time", type=NON_NEGATIVE, metavar="SECONDS", help="the still's time (s; default: the run's end)")
    p.add_argument("--colour", choices=("tension", "distance"), default="tension",
                   help="colour the chain by its tension, or by its distance from the steady shape held (a closed-loop run)")
    p.add_argument("--fps", type=POSITIVE, default=25.0, help="frames shown per second of the run (the run is thinned to it)")
    p.add_argument("--side-by-side", action="store_true", help="several runs side by side instead of overlaid")
    chain_options(p)


def run(args: argparse.Namespace) -> int:
    """Writes the page (and the still) and says what it holds."""
    from ..stability.atlas import Atlas
    from ..view.sources import read

    if not args.files:
        raise ValueError("give a file to show: a run, a plan or an atlas")
    started = time.perf_counter()
    sources = [read(path) for path in args.files]
    atlases = [s for s in sources if isinstance(s, Atlas)]
    if atlases:
        _atlas(args, atlases, sources)
    else:
        _runs(args, sources)
    print(f"written: {args.output} ({os.path.getsize(args.output) / 1e6:.1f} MB in {time.perf_counter() - started:.1f} s)"
          + (f", {args.png}" if args.png else ""))
    return 0


def _atlas(args: argparse.Namespace, atlases: list[Any], sources: list[Any]) -> None:
    from ..planning.plans import Plan
    from ..view.atlas_view import write_atlas_html, write_atlas_png

    plans = [s for s in sources if isinstance(s, Plan)]
    if len(atlases) > 1 or len(plans) + 1 != len(sources) or len(plans) > 1:
        raise ValueError("an atlas is shown alone or with one plan")
    if args.joints or args.time is not None:
        raise ValueError("--joints and --time are for runs and plans; an atlas's page has no frames in time")
    plan = plans[0] if plans else None
    write_atlas_html(atlases[0], args.output, plan)
    if args.png:
        write_atlas_png(atlases[0], args.png, plan)
    print(f"the atlas's {atlases[0].lambda_max.size} configurations in 3-D" + (" with the plan's path" if plans else ""))


def _runs(args: argparse.Namespace, sources: list[Any]) -> None:
    from ..robot.arm.export import Exported, read_joint_trajectory
    from ..view.page import write_html
    from ..view.sources import scene
    from ..view.still import write_png

    joints = read_joint_trajectory(args.joints) if args.joints else None
    alone = len(sources) == 1 and isinstance(sources[0], Exported)
    if not alone and any(isinstance(s, Exported) for s in sources):
        raise ValueError("a joint trajectory is drawn alone or with a run or a plan: give it as --joints beside the run's file")
    view = scene(sources[0] if alone else sources, chain=chain(args), colour=args.colour, joints=joints, fps=args.fps, side=args.side_by_side)
    write_html(view, args.output)
    if args.png:
        write_png(view, args.png, args.time)
    elif args.time is not None:
        view.frame(args.time)
    what = f"{len(view.tracks)} run{'s' if len(view.tracks) > 1 else ''}" if view.tracks else "the VS-060 alone"
    print(f"{what} over {view.t[-1] - view.t[0]:.2f} s: {view.decimation()}" + (", with the VS-060" if joints is not None else ""))
