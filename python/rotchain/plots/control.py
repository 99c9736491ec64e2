"""Figures of the control stage: the configurations stable by themselves beside those the
robot watching the chain holds, coloured by mode."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .stability import mode_scatter
from .style import pyplot, save

if TYPE_CHECKING:
    from ..stability.atlas import Atlas


def held_region(atlas: Atlas, path: str, max_points: int = 40000) -> str:
    """Side by side in the cube: the configurations of ``atlas`` stable alone and those its
    closed loop holds (:func:`~rotchain.control.held_atlas.held_atlas`), coloured by mode
    as the stable region is; at most ``max_points`` of each drawn (an even subsample)."""
    plt = pyplot()
    fig = plt.figure(figsize=(13, 6))
    for k, (mask, title) in enumerate(((atlas.stable, "stable alone"), (atlas.held, "held by the loop"))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        mode_scatter(ax, atlas, mask, atlas.crossings, "crossings", max_points)
        ax.set_xlabel(r"$\bar L$")
        ax.set_ylabel(r"$\bar T$")
        ax.set_zlabel(r"$c$")
        ax.set_title(f"{title} ({mask.mean():.0%} of the grid)")
        ax.legend(loc="upper left", markerscale=4, fontsize=8)
    meta = atlas.metadata["closed_loop"]
    fig.suptitle(f"loops designed on {meta['links']} links, {meta['rate']:g} Hz, {1e3 * meta['latency']:g} ms, {len(meta['markers'])} markers")
    return save(fig, path)


def held_curves(curves: dict[str, tuple[list[float], dict[str, list[float]]]], path: str) -> str:
    """One panel per swept quantity: the share of each mode's configurations held, as
    ``curves[label] = (values, {series: shares})``, a series named ``stable alone`` drawn
    dashed; values spanning two decades or more on a logarithmic axis."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(curves), figsize=(3.6 * len(curves), 3.6), sharey=True)
    for ax, (label, (values, series)) in zip(np.atleast_1d(axes), curves.items()):
        for name, shares in series.items():
            ax.plot(values, 100 * np.asarray(shares), "--" if name == "stable alone" else "-o", ms=3, label=name)
        if min(values) > 0 and max(values) >= 100 * min(values):
            ax.set_xscale("log")
        ax.set_xlabel(label)
        ax.grid(alpha=0.3)
        if "stable alone" in series:
            ax.legend(fontsize=7)
    first = np.atleast_1d(axes)[0]
    first.set_ylabel("configurations held (%)")
    first.legend(fontsize=7)
    fig.tight_layout()
    return save(fig, path)
