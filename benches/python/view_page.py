"""The 3-D view of a long run: a 100 s simulation at 40 links (a bow turning, 0.02 s
between frames), its page written at 25 frames a second (every other frame) and at
every frame, and a still; the page's size and the time to build and write each, in one
run, against the time to simulate the run.

    python benches/python/view_page.py [--duration 100] [--links 40]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import rotchain
from rotchain.view import scene
from rotchain.view.page import write_html
from rotchain.view.still import write_png


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=100.0)
    ap.add_argument("--links", type=int, default=40)
    args = ap.parse_args()
    chain = rotchain.Chain()
    q = chain.configuration(3.0, 2.0, 0.3)
    trajectory = rotchain.Manipulator().time_parameterise([q.controls] * 2, hold=[args.duration, 0.0])
    began = time.perf_counter()
    sim = rotchain.simulate(rotchain.LumpedModel(chain, links=args.links), q, trajectory, output_dt=0.02)
    simulated = time.perf_counter() - began
    print(f"simulated {args.duration:g} s at {args.links} links, {len(sim.t)} frames: {simulated:.1f} s")
    folder = tempfile.mkdtemp()
    for fps, most in ((25.0, 3000), (50.0, len(sim.t))):
        began = time.perf_counter()
        view = scene(sim, fps=fps, max_frames=most)
        path = write_html(view, os.path.join(folder, f"view{fps:g}.html"))
        spent = time.perf_counter() - began
        print(f"page at {fps:g} frames/s ({view.decimation()}): {os.path.getsize(path) / 1e6:.1f} MB in {spent:.1f} s "
              f"({spent / simulated:.2f}x the simulation)")
    began = time.perf_counter()
    write_png(view, os.path.join(folder, "still.png"), 50.0)
    print(f"still: {time.perf_counter() - began:.2f} s")


if __name__ == "__main__":
    main()
