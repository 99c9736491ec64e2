"""The price of a converged atlas: the paper's 10-link point-mass sweep of a grid against
the converged sweeps of the same grid (links doubled per point from a start up to 640),
all in one run on the same threads, the 10-link sweep timed again at the end.

    python benches/python/converged_atlas.py [--grid 50] [--threads 2] [--runs rods:5 rods:10 points:10]

Prints each sweep's time, its ratio to the mean of the two 10-link sweeps, the share of
points left unconverged at 640 links, how many points settled at each number of links, and
the share of verdicts on which the converged sweeps differ from the first.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from rotchain import Chain, LumpedModel, sweep
from rotchain.atlas import STABILITY_TOLERANCE


def timed(*args, **kwargs):
    t = time.perf_counter()
    atlas = sweep(*args, progress=False, **kwargs)
    return atlas, time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", type=int, default=50, help="points along each axis of the paper's cube")
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--runs", nargs="+", default=["rods:5", "rods:10"], help="converged sweeps, as mass:start")
    args = ap.parse_args()
    axes = [np.linspace(1.0, 40.0, args.grid), np.linspace(0.42, 21.0, args.grid), np.linspace(0.01, 0.999, args.grid)]
    _, first = timed(LumpedModel(Chain(), links=10), *axes, threads=args.threads)
    runs = []
    for run in args.runs:
        mass, start = run.split(":")
        model = LumpedModel(Chain(), links=10, mass=mass)
        runs.append((run, *timed(model, *axes, threads=args.threads, converge=True, min_links=int(start))))
    _, last = timed(LumpedModel(Chain(), links=10), *axes, threads=args.threads)
    base = 0.5 * (first + last)
    print(f"grid {args.grid}^3: 10-link point-mass sweep {first:.1f} s, again {last:.1f} s")
    reference = runs[0][1].lambda_max <= STABILITY_TOLERANCE
    for run, atlas, seconds in runs:
        links, counts = np.unique(atlas.links, return_counts=True)
        settled = ", ".join(f"{n}: {k / atlas.links.size:.1%}" for n, k in zip(links, counts))
        differ = np.mean((atlas.lambda_max <= STABILITY_TOLERANCE) != reference)
        print(f"converged {run:9s}: {seconds:.1f} s = {seconds / base:.2f} x; unconverged {np.mean(~atlas.converged):.2%}; "
              f"verdicts differing from {runs[0][0]}: {differ:.2%}; links {settled}")


if __name__ == "__main__":
    main()
