"""The price of the closed-loop atlas: the README's default atlas (the cube on a 30^3
grid, rods, links doubled per configuration from 5 until the verdict settles) against its
closed-loop verdicts on the same grid, with and without the delay margins, all in one run
on the same threads, the open-loop atlas timed again at the end.

    python benches/python/held_atlas.py [--grid 30] [--threads 2]

Prints each time and its ratio to the mean of the two open-loop atlases (the target is at
most 5), then per mode the share stable alone and the share held, the configurations
without a loop, and the margins' quartiles.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from rotchain import Chain, LumpedModel, sweep
from rotchain.control.held_atlas import held_atlas


def timed(f, *args, **kwargs):
    t = time.perf_counter()
    out = f(*args, progress=False, **kwargs)
    return out, time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", type=int, default=30, help="grid points along each axis of the cube")
    ap.add_argument("--threads", type=int, default=None)
    args = ap.parse_args()
    axes = [np.linspace(1.0, 40.0, args.grid), np.linspace(0.42, 21.0, args.grid), np.linspace(0.01, 0.999, args.grid)]
    model = LumpedModel(Chain(), links=10, mass="rods")
    atlas, first = timed(sweep, model, *axes, threads=args.threads, converge=True, min_links=5)
    held, growth_only = timed(held_atlas, atlas, threads=args.threads)
    margined, with_margins = timed(held_atlas, atlas, margins=True, threads=args.threads)
    _, last = timed(sweep, model, *axes, threads=args.threads, converge=True, min_links=5)
    base = 0.5 * (first + last)
    print(f"grid {args.grid}^3 = {atlas.lambda_max.size} configurations: open-loop atlas {first:.1f} s, again {last:.1f} s")
    print(f"closed loop, growth only: {growth_only:.1f} s = {growth_only / base:.2f} x; with margins: {with_margins:.1f} s = {with_margins / base:.2f} x")
    print(margined.summary())
    meta = margined.metadata["closed_loop"]
    q = np.nanpercentile(margined.delay_margin, [25, 50, 75]) * 1e3
    print(f"without a loop: {meta['failed']} ({meta['first_failure']}); margins (ms) quartiles {q[0]:.1f}, {q[1]:.1f}, {q[2]:.1f}")
    print(f"stable alone but not held: {int(np.count_nonzero(atlas.stable & ~held.held))} of {int(np.count_nonzero(atlas.stable))}")


if __name__ == "__main__":
    main()
