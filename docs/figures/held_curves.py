"""Draws docs/figures/held_curves.webp: how much of the cube the default loop holds, per
mode, as the camera's frame rate, its latency, its noise, the markers and the friction
between the links change, one at a time from the defaults (200 Hz, 10 ms, 0.2 mm, 5
markers, no friction); and prints the table behind it.

    python docs/figures/held_curves.py            # about a minute on 2 cores

The grid is 10^3 over the cube, the loops designed and checked at 10 rod links, as the
closed-loop atlas does by default (docs/control.md).
"""

import pathlib

import numpy as np

import rotchain
from rotchain import plots
from rotchain.control.held_atlas import held_atlas
from rotchain.control.sampled import Sampling
from rotchain.control.sensing import Markers
from rotchain.lumped.friction import JointFriction
from rotchain.simulation.uncertainty import Uncertainty

HERE = pathlib.Path(__file__).resolve().parent
AXES = (np.linspace(1.0, 40.0, 10), np.linspace(0.42, 21.0, 10), np.linspace(0.01, 0.999, 10))
MODES = (0, 1, 2, 3)


def shares(atlas, mask):
    """The share of each mode's configurations (by axis crossings) in ``mask``, and of all."""
    out = {f"mode {k}": float(mask[atlas.crossings == k].mean()) for k in MODES}
    out["all"] = float(mask.mean())
    return out


def curve(open_loop, settings):
    """The held shares for each ``(value, held_atlas keywords)`` of ``settings``."""
    series: dict[str, list[float]] = {}
    for _, kwargs in settings:
        for name, share in shares(open_loop, held_atlas(open_loop, progress=False, **kwargs).held).items():
            series.setdefault(name, []).append(share)
    return [v for v, _ in settings], series


def friction_curve(model, fractions):
    """Held and stable-alone shares with that share of the default uncertainty's largest friction."""
    largest = Uncertainty().largest_friction(model.links, model.chain.length)
    series: dict[str, list[float]] = {}
    for f in fractions:
        rubbing = model.with_friction(JointFriction(damping=f * largest.damping, coulomb=f * largest.coulomb)) if f > 0 else model
        atlas = held_atlas(rotchain.sweep(rubbing, *AXES, progress=False), progress=False)
        for name, share in shares(atlas, atlas.held).items():
            series.setdefault(name, []).append(share)
        series.setdefault("stable alone", []).append(float(atlas.stable.mean()))
    return list(fractions), series


def main():
    model = rotchain.LumpedModel(rotchain.Chain(), links=10, mass="rods")
    open_loop = rotchain.sweep(model, *AXES, progress=False)
    curves = {
        "frame rate (Hz)": curve(open_loop, [(r, {"sampling": Sampling(r, 0.01)}) for r in (100.0, 150.0, 200.0, 300.0, 500.0)]),
        "latency (ms)": curve(open_loop, [(1e3 * t, {"sampling": Sampling(200.0, t)}) for t in (0.0, 0.005, 0.01, 0.02, 0.03)]),
        "noise (mm)": curve(open_loop, [(1e3 * n, {"markers": Markers.even(5, n)}) for n in (5e-5, 2e-4, 1e-3, 5e-3)]),
        "markers": curve(open_loop, [(k, {"markers": Markers.even(k)}) for k in (1, 2, 3, 5, 9)]),
        "friction (share of the largest)": friction_curve(model, (0.0, 0.25, 0.5, 1.0)),
    }
    for label, (values, series) in curves.items():
        print(f"{label}: " + "; ".join(f"{v:g}: " + ", ".join(f"{name} {100 * s[i]:.1f}%" for name, s in series.items()) for i, v in enumerate(values)))
    print(plots.held_curves(curves, str(HERE / "held_curves.webp")))


if __name__ == "__main__":
    main()
