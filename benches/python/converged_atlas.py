"""The price of a converged atlas: the paper's 10-link point-mass sweep of a grid against
the converged sweep of the same grid (links doubled per point from 10 up to 640), with point
masses and with rods, all in one run on the same threads.

    python benches/python/converged_atlas.py [--grid 50] [--threads 2]

Prints each sweep's time, its ratio to the 10-link sweep, the share of points left
unconverged at 640 links, and how many points settled at each number of links.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from rotchain import Chain, LumpedModel, sweep


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", type=int, default=50, help="points along each axis of the paper's cube")
    ap.add_argument("--threads", type=int, default=None)
    args = ap.parse_args()
    axes = [np.linspace(1.0, 40.0, args.grid), np.linspace(0.42, 21.0, args.grid), np.linspace(0.01, 0.999, args.grid)]
    t = time.perf_counter()
    sweep(LumpedModel(Chain(), links=10), *axes, threads=args.threads, progress=False)
    base = time.perf_counter() - t
    print(f"grid {args.grid}^3: 10-link point-mass sweep {base:.1f} s")
    for mass in ("points", "rods"):
        t = time.perf_counter()
        atlas = sweep(LumpedModel(Chain(), links=10, mass=mass), *axes, threads=args.threads, progress=False, converge=True)
        seconds = time.perf_counter() - t
        links, counts = np.unique(atlas.links, return_counts=True)
        settled = ", ".join(f"{n}: {k / atlas.links.size:.1%}" for n, k in zip(links, counts))
        print(f"converged, {mass:6s}: {seconds:.1f} s = {seconds / base:.1f} x; unconverged {np.mean(~atlas.converged):.2%}; links {settled}")


if __name__ == "__main__":
    main()
