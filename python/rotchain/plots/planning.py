"""Figures of planning: the regions of the cube between folds, a plan's path through the
stable feasible configurations, and its control histories."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from ..planning.plans import waypoint_names
from .style import mode_color, pyplot, save

if TYPE_CHECKING:
    from ..planning.plans import Plan
    from ..robot.manipulator import Manipulator
    from ..stability.atlas import Atlas


def fold_regions(atlas: Atlas, path: str, c: Sequence[float] | None = None) -> str:
    """The regions of the cube between folds (:func:`~rotchain.planning.folds.regions`) over
    ``(Tbar, Lbar)`` at three values of ``c``, with the stable configurations marked by
    their lobes: quasi-static manipulation keeps the chain in the region it starts in."""
    import numpy as np
    from matplotlib.colors import ListedColormap

    from ..planning.folds import regions

    plt = pyplot()
    labels = regions(atlas)
    if c is None:
        c = [atlas.c[int(round(f * (atlas.c.size - 1)))] for f in (0.1, 0.4, 0.8)]
    found = np.unique(labels)
    cmap = ListedColormap([plt.get_cmap("Pastel1")(k % 9) for k in range(found.size)])
    fig, axes = plt.subplots(1, len(c), figsize=(4.6 * len(c), 4.4), sharey=True, squeeze=False)
    for ax, value in zip(axes[0], c):
        k = int(np.argmin(np.abs(atlas.c - value)))
        ax.pcolormesh(atlas.Tbar, atlas.Lbar, np.searchsorted(found, labels[:, :, k]), cmap=cmap, vmin=-0.5, vmax=found.size - 0.5, shading="nearest")
        for lobes in np.unique(atlas.lobes[:, :, k][atlas.stable[:, :, k]]):
            i, j = np.nonzero(atlas.stable[:, :, k] & (atlas.lobes[:, :, k] == lobes))
            ax.plot(atlas.Tbar[j], atlas.Lbar[i], ".", ms=3, color=mode_color(lobes), label=f"stable, lobes = {lobes}")
        ax.set_xscale("log")
        ax.set_title(f"$c$ = {atlas.c[k]:.3g}")
        ax.set_xlabel(r"$\bar T$")
    axes[0][0].set_ylabel(r"$\bar L = L\omega^2/g$")
    axes[0][0].legend(loc="upper left", fontsize=7, markerscale=3)
    fig.suptitle(f"{found.size} regions between folds (shades); no quasi-static path leaves its region")
    fig.tight_layout()
    return save(fig, path)


def plan_path(atlas: Atlas, plan: Plan, robot: Manipulator, path: str, max_points: int = 30000) -> str:
    """The plan's path through the stable feasible configurations of the cube (the paper's
    Fig. 7a), or for a plan made with feedback through those the loop or the chain holds,
    waypoints lettered A, B, ..."""
    import numpy as np

    plt = pyplot()
    L, T, C = np.meshgrid(atlas.Lbar, atlas.Tbar, atlas.c, indexing="ij")
    watched = plan.feedback is not None
    usable = ((atlas.held | atlas.stable if watched else atlas.stable) & atlas.feasible(robot)).ravel()
    idx = np.flatnonzero(usable)
    if idx.size > max_points:
        idx = idx[:: int(np.ceil(idx.size / max_points))]
    fig = plt.figure(figsize=(7.5, 6.5))
    ax = fig.add_subplot(projection="3d")
    modes = atlas.lobes.ravel()[idx]
    for k in np.unique(modes):
        sel = idx[modes == k]
        ax.scatter(L.ravel()[sel], T.ravel()[sel], C.ravel()[sel], s=2, alpha=0.15, color=mode_color(k), label=f"lobes {k}", depthshade=False)
    w = np.array(plan.waypoints)
    if len(w):
        ax.plot(w[:, 0], w[:, 1], w[:, 2], "k-", lw=2)
        ax.scatter(w[:, 0], w[:, 1], w[:, 2], s=30, color="k")
        for name, p in zip(waypoint_names(len(w)), w):
            ax.text(p[0], p[1], p[2], f" {name}", fontsize=11, weight="bold")
    ax.set_xlabel(r"$\bar L$")
    ax.set_ylabel(r"$\bar T$")
    ax.set_zlabel(r"$c$")
    ax.set_title("Plan through the held, feasible configurations" if watched else "Plan through the stable, feasible configurations")
    ax.legend(loc="upper left", markerscale=5, fontsize=8)
    return save(fig, path)


def plan_controls(plan: Plan, path: str) -> str:
    """The plan's control histories with the waypoints marked (the paper's Fig. 7b)."""
    plt = pyplot()
    t = plan.trajectory
    if t is None:
        raise ValueError("the plan has no trajectory to draw")
    fig, axes = plt.subplots(3, 1, figsize=(8, 6.5), sharex=True)
    for ax, (control, scale, label) in zip(axes, ((t["r"], 1e3, r"$r$ (mm, signed)"), (t["omega"], 1.0, r"$\omega$ (rad/s)"), (t["h"], 1e3, r"$h$ (mm)"))):
        ax.plot(t["t"], control * scale, lw=1.8)
        for name, tw in zip(waypoint_names(len(t["waypoint_times"])), t["waypoint_times"]):
            ax.axvline(tw, color="0.7", lw=0.8)
            ax.text(tw, ax.get_ylim()[1], name, ha="center", va="bottom", fontsize=9)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    return save(fig, path)
