"""One frame of a scene as a still PNG, drawn by matplotlib: the same chains, colours,
markers, circle, axis and arm as the page, seen 25 degrees off square to the chain's
plane (:meth:`~rotchain.view.scene.Scene.facing`), for papers and the docs; no browser
needed."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from ..plots.style import DPI, pyplot, save
from .page import COLOURSCALE, NAMES, TALL
from .scene import Scene


def write_png(scene: Scene, path: str | os.PathLike[str], time: float | None = None) -> str:
    """Writes the frame shown at ``time`` (s; by default the last) to ``path`` and returns
    the path; a ValueError for a time outside the run."""
    k = len(scene.t) - 1 if time is None else scene.frame(time)
    plt = pyplot()
    fig = plt.figure(figsize=(7.0, 7.0), dpi=DPI)
    ax = fig.add_subplot(projection="3d")
    cmap, norm = plt.get_cmap(COLOURSCALE.lower()), plt.Normalize(*scene.value_range)
    _chains(ax, scene, k, cmap, norm)
    _furniture(ax, scene, k)
    _limits(ax, scene)
    ax.view_init(elev=20, azim=scene.facing(k))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    if scene.tracks:
        fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, shrink=0.6, pad=0.12, label=scene.colour_title)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(scene.captions()[k].replace(" · ", "\n", 1), fontsize=9)
    return save(fig, str(path))


def _chains(ax: Any, scene: Scene, k: int, cmap: Any, norm: Any) -> None:
    """Each chain at frame ``k``, its links coloured by their nodes' mean value, and its markers."""
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    for track in scene.tracks:
        x, value = track.nodes[k], track.value[k]
        ax.add_collection3d(Line3DCollection(np.stack([x[:-1], x[1:]], axis=1), colors=cmap(norm(0.5 * (value[:-1] + value[1:]))), linewidths=3))
        if track.markers is not None:
            m = track.markers[k]
            ax.scatter(m[:, 0], m[:, 1], m[:, 2], s=30, facecolors="none", edgecolors="crimson", label=NAMES["markers"])


def _furniture(ax: Any, scene: Scene, k: int) -> None:
    """The top's circle, the axis, the fixed end and the arm at frame ``k``."""
    r, _, h = scene.controls[k]
    a = np.linspace(0, 2 * np.pi, 121)
    ax.plot(r * np.cos(a), r * np.sin(a), np.full_like(a, h), color="steelblue", lw=1, label=NAMES["circle"])
    z = scene.points()[:, 2]
    ax.plot([0, 0], [0, 0], [min(0.0, float(np.nanmin(z))), float(np.nanmax(z)) * 1.1], color="grey", ls="--", lw=1, label=NAMES["axis"])
    ax.scatter([0], [0], [0], marker="D", color="black", s=30, label=NAMES["fixed_end"])
    if scene.arm is not None:
        arm = scene.arm[k]
        ax.plot(arm[:, 0], arm[:, 1], arm[:, 2], color="#ff8c1a", lw=7, solid_capstyle="round", label=NAMES["arm"])
        ax.scatter(arm[:, 0], arm[:, 1], arm[:, 2], color="#444", s=12)


def _limits(ax: Any, scene: Scene) -> None:
    """The true scale with the arm; the chain stretched sideways without it, as on the page."""
    points = scene.points()
    lo, hi = np.nanmin(points, axis=0), np.nanmax(points, axis=0)
    if scene.arm is not None:
        centre, half = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo))
        lo, hi = centre - half, centre + half
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(min(0.0, lo[2]), hi[2])
    ax.set_box_aspect((1, 1, 1) if scene.arm is not None else (1, max(hi[1] - lo[1], 1e-6) / max(hi[0] - lo[0], 1e-6), TALL))
