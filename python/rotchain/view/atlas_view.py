"""The atlas in 3-D on a self-contained page: the stable region of the cube by mode as
surfaces, open loop and, for an atlas with closed-loop verdicts, held by the loop; a
plan's path through it; a slice of ``lambda_max`` at ``Lbar`` moved by a slider. Each
surface is a legend entry that shows or hides it (the ``view`` extra). And a still of
the stable region, as see-through boxes of the grid (matplotlib)."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..planning.plans import Plan
from ..plots.style import DPI, mode_color, pyplot, save
from ..stability.atlas import Atlas
from .page import plotly

#: Where the camera looks at the cube from at first, in the cube's own units.
CAMERA = {"eye": {"x": 1.5, "y": 1.5, "z": 0.6}}
#: ``lambda_max`` (1/s) at which the slice's colours saturate.
SLICE_RANGE = 2.0


def write_atlas_html(atlas: Atlas, path: str | os.PathLike[str], plan: Plan | None = None) -> str:
    """Writes the atlas's page (:func:`atlas_figure`) to ``path`` and returns the path."""
    atlas_figure(atlas, plan).write_html(str(path), include_plotlyjs=True, full_html=True, auto_play=False, config={"displaylogo": False})
    return str(path)


def atlas_figure(atlas: Atlas, plan: Plan | None = None) -> Any:
    """The stable region by mode (crossings), the closed loop's where the atlas has it, the
    plan's path, and the slice at each ``Lbar`` of the grid as a frame."""
    go = plotly()
    L, T, C = np.meshgrid(atlas.Lbar, atlas.Tbar, atlas.c, indexing="ij")
    grid = {"x": L.ravel().astype(np.float32), "y": T.ravel().astype(np.float32), "z": C.ravel().astype(np.float32)}
    traces = _regions(atlas, atlas.stable, "stable, open loop", grid, 0.35, True)
    if atlas.closed_loop_growth is not None:
        traces += _regions(atlas, atlas.held & ~atlas.stable, "held only with feedback", grid, 0.25, "legendonly")
    if plan is not None and plan.trajectory is not None and plan.found:
        tr = plan.trajectory
        traces.append(go.Scatter3d(x=tr["Lbar"], y=tr["Tbar"], z=tr["c"], mode="lines", name="plan", line={"color": "black", "width": 6}))
        w = np.asarray(plan.waypoints)
        traces.append(go.Scatter3d(x=w[:, 0], y=w[:, 1], z=w[:, 2], mode="markers", name="plan's waypoints", marker={"size": 4, "color": "black"}))
    frames = [go.Frame(data=[_slice(atlas, i)], traces=[len(traces)], name=str(i)) for i in range(len(atlas.Lbar))]
    fig = go.Figure(data=traces + [_slice(atlas, 0)], frames=frames)
    steps = [{"method": "animate", "label": f"{x:.3g}", "args": [[str(i)], {"frame": {"duration": 0, "redraw": True}, "mode": "immediate"}]}
             for i, x in enumerate(atlas.Lbar)]
    axes = {"xaxis": {"title": {"text": "Lbar"}}, "yaxis": {"title": {"text": "Tbar"}}, "zaxis": {"title": {"text": "c"}}}
    fig.update_layout(title={"text": _title(atlas)}, scene={**axes, "aspectmode": "cube", "camera": CAMERA}, height=760, legend={"x": 0.0, "y": 0.9},
                      sliders=[{"steps": steps, "currentvalue": {"prefix": "slice at Lbar = "}, "x": 0.1, "len": 0.8}], margin={"l": 0, "r": 0, "t": 40, "b": 40})
    return fig


def write_atlas_png(atlas: Atlas, path: str | os.PathLike[str], plan: Plan | None = None) -> str:
    """A still of the atlas (matplotlib): its stable configurations as boxes of the grid
    coloured by mode (axis crossings), see-through, with the plan's path; returns the path."""
    from matplotlib.colors import to_rgba
    from matplotlib.patches import Patch

    plt = pyplot()
    fig = plt.figure(figsize=(7.5, 7.0), dpi=DPI)
    ax = fig.add_subplot(projection="3d")
    stable, modes = atlas.stable, np.unique(atlas.crossings[atlas.stable])
    colours = np.zeros(stable.shape + (4,))
    for k in modes:
        colours[stable & (atlas.crossings == k)] = to_rgba(mode_color(int(k)), 0.35)
    ax.voxels(*np.meshgrid(*(_edges(g) for g in (atlas.Lbar, atlas.Tbar, atlas.c)), indexing="ij"), stable, facecolors=colours)
    handles = [Patch(color=mode_color(int(k)), alpha=0.5, label=f"stable, {int(k)} crossings") for k in modes]
    if plan is not None and plan.trajectory is not None and plan.found:
        tr = plan.trajectory
        handles += ax.plot(tr["Lbar"], tr["Tbar"], tr["c"], color="black", lw=2.5, label="plan")
    ax.set_xlabel("Lbar")
    ax.set_ylabel("Tbar")
    ax.set_zlabel("c")
    ax.legend(handles=handles, loc="upper left", fontsize=8)
    ax.set_title(_title(atlas), fontsize=9)
    return save(fig, str(path))


def _edges(centres: NDArray[np.float64]) -> NDArray[np.float64]:
    """The edges of the grid cells around ``centres``: halfway between them, and as far
    beyond the ends."""
    inner = 0.5 * (centres[1:] + centres[:-1])
    return np.concatenate([[2 * centres[0] - inner[0]], inner, [2 * centres[-1] - inner[-1]]])


def _regions(atlas: Atlas, mask: NDArray[np.bool_], label: str, grid: dict[str, NDArray[np.float32]], opacity: float, visible: Any) -> list[Any]:
    """A closed surface around the configurations of ``mask`` in each mode."""
    go, out = plotly(), []
    for k in np.unique(atlas.crossings[mask]):
        inside = (mask & (atlas.crossings == k)).astype(np.float32)
        if inside.sum() == 0:
            continue
        colour = _hex(mode_color(int(k)))
        out.append(go.Isosurface(**grid, value=inside.ravel().astype(np.uint8), isomin=0.5, isomax=1.5, surface_count=1, opacity=opacity, showscale=False,
                                 colorscale=[[0, colour], [1, colour]], caps={"x_show": True, "y_show": True, "z_show": True},
                                 name=f"{label}: {int(k)} crossings", showlegend=True, visible=visible))
    return out


def _slice(atlas: Atlas, i: int) -> Any:
    """``lambda_max`` on the plane ``Lbar = Lbar[i]``, red growing, blue decaying."""
    T, C = np.meshgrid(atlas.Tbar, atlas.c, indexing="ij")
    value = np.clip(atlas.lambda_max[i], -SLICE_RANGE, SLICE_RANGE)
    return plotly().Surface(x=np.full_like(T, atlas.Lbar[i]), y=T, z=C, surfacecolor=value, cmin=-SLICE_RANGE, cmax=SLICE_RANGE, colorscale="RdBu_r",
                            name="lambda_max slice", showlegend=True, colorbar={"title": {"text": "lambda_max (1/s)"}, "x": 0.95}, opacity=0.9)


def _title(atlas: Atlas) -> str:
    held = "" if atlas.closed_loop_growth is None else f", {atlas.held.mean():.0%} held with feedback"
    return f"The cube: {atlas.stable.mean():.0%} of {atlas.lambda_max.size} configurations stable open loop{held}"


def _hex(colour: str) -> str:
    from matplotlib.colors import to_hex

    return str(to_hex(colour))
