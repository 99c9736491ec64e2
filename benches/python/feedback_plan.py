"""Planning speed with feedback: from rest into each mode over a closed-loop atlas, the
time each plan takes, against the open-loop atlas it stands on, in one run.

    python benches/python/feedback_plan.py ATLAS [--modes 1 2 3 4]

``ATLAS`` is a closed-loop atlas (``rotchain control --atlas atlas.h5 -o ATLAS`` on the
README's default atlas). Prints per mode the planning time, the walk's samples, the loops
that hold them and its duration, or why there is no plan, and each time's ratio to the time of
sweeping the open-loop atlas's own grid again (the README's first command's sweep).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import rotchain
from rotchain.planning.feedback_planner import plan_with_feedback


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("atlas")
    ap.add_argument("--modes", type=int, nargs="+", default=[1, 2, 3, 4])
    args = ap.parse_args()
    atlas = rotchain.Atlas.load(args.atlas)
    model = rotchain.LumpedModel.from_metadata(atlas.metadata).with_links(10)
    began = time.perf_counter()
    rotchain.sweep(model, atlas.Lbar, atlas.Tbar, atlas.c, converge=True, min_links=5, progress=False)
    sweep_time = time.perf_counter() - began
    print(f"open-loop atlas on the same grid: {sweep_time:.1f} s")
    for lobes in args.modes:
        began = time.perf_counter()
        try:
            p = plan_with_feedback(atlas, "rest", rotchain.Mode(lobes=lobes), rotchain.Manipulator.paper())
        except ValueError as e:
            print(f"mode {lobes}: refused: {e}")
            continue
        took = time.perf_counter() - began
        what = (f"{p.feedback['samples']} samples held by {len(p.feedback['controllers'])} loops, {p.duration:.1f} s of plan, largest lambda_max {np.max(p.leg_lambda):.2f} 1/s" if p.found else f"no plan: {p.reason}")
        print(f"mode {lobes}: {took:.1f} s ({took / sweep_time:.2f} x the atlas): {what}")


if __name__ == "__main__":
    main()
