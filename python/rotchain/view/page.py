"""A scene as one self-contained HTML page: plotly's 3-D figure with its library inlined,
so that any browser opens it offline and without a server; a time slider, play and pause
at real speed, the mode and the controls in the title as the time runs (the ``view``
extra).

The page's figure is the ``div`` of class ``js-plotly-plot``; its traces are named (see
:data:`NAMES`) so that a reader or a test finds them, and its frames are named by their
index.
"""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np

from .._checks import optional
from .scene import Scene

#: The traces' names: static first, then per frame.
NAMES = {"axis": "axis", "fixed_end": "fixed end", "markers": "markers (the robot's camera)", "circle": "the top's circle", "arm": "VS-060"}
#: The colour scale of the chains' values.
COLOURSCALE = "Viridis"
#: The page's player: from Play on, the frame shown is the one of the time elapsed since
#: (wall clock), each drawn when the last is done, so that the run plays at real speed
#: however long a frame takes to draw (frames are dropped, never slowed); Pause stops
#: it, and the slider's frame is where the next Play starts. TIMES are the frames' times.
PLAYER = """
var gd = document.getElementById('{plot_id}'), times = TIMES, playing = false, busy = false;
var current = function () { return gd._fullLayout.sliders[0].active || 0; };
var at = function (t) { var lo = 0, hi = times.length - 1; while (lo < hi) { var m = (lo + hi + 1) >> 1; if (times[m] <= t) lo = m; else hi = m - 1; } return lo; };
var show = function (k) {
  busy = true;
  Plotly.animate(gd, [String(k)], {frame: {duration: 0, redraw: true}, transition: {duration: 0}, mode: 'immediate'})
    .then(function () { busy = false; }, function () { busy = false; });
};
var tick = function (start, from) {
  return function step(now) {
    if (!playing) return;
    var k = at(times[from] + (now - start) / 1000);
    if (!busy && k !== current()) show(k);
    if (k >= times.length - 1 && !busy) { playing = false; return; }
    requestAnimationFrame(step);
  };
};
gd.on('plotly_buttonclicked', function (e) {
  if (e.button.label === 'Play' && !playing) {
    playing = true;
    var from = current() >= times.length - 1 ? 0 : current();
    requestAnimationFrame(tick(performance.now(), from));
  } else if (e.button.label === 'Pause') { playing = false; }
});
"""
#: How far (horizontally) and how high the camera of a run's page stands, in the scene's units.
DISTANCE, HEIGHT = 2.0, 1.0
#: The chain's height over its width on screen without the arm, which shows the true scale.
TALL = 1.6


def plotly(module: str = "graph_objects") -> Any:
    """``plotly.graph_objects`` (or another of plotly's modules), or an ImportError that
    names the extra."""
    return optional(f"plotly.{module}", "the 3-D view needs plotly", "view")


def write_html(scene: Scene, path: str | os.PathLike[str]) -> str:
    """Writes the scene's page to ``path`` (one file, plotly's library inside) and
    returns the path."""
    pio = plotly("io")
    # Built as plain dicts and written unvalidated: validating thousands of frames as
    # plotly's objects takes five times as long as writing them.
    player = PLAYER.replace("TIMES", json.dumps([round(float(t), 6) for t in scene.t]))
    pio.write_html(figure(scene), str(path), validate=False, include_plotlyjs=True, full_html=True, auto_play=False,
                   config={"displaylogo": False, "responsive": True}, post_script=player)
    return str(path)


def figure(scene: Scene) -> dict[str, Any]:
    """The scene as a plotly figure (its ``data``, ``layout`` and ``frames`` as plain
    dicts), one frame per scene frame."""
    captions, first = scene.captions(), _moving(scene, 0)
    moving = list(range(2, 2 + len(first)))
    frames = [{"data": _moving(scene, k) if k else first, "traces": moving, "name": str(k), "layout": {"title": {"text": captions[k]}}}
              for k in range(len(scene.t))]
    layout = {"title": {"text": captions[0], "x": 0.02, "font": {"size": 14}}, "scene": _axes(scene), "legend": {"x": 0.0, "y": 0.9},
              "updatemenus": [_buttons(scene)], "sliders": [_slider(scene)], "margin": {"l": 0, "r": 0, "t": 40, "b": 40}, "height": 760}
    return {"data": _still(scene) + first, "layout": layout, "frames": frames}


def _still(scene: Scene) -> list[dict[str, Any]]:
    """The axis and the fixed end."""
    z = scene.points()[:, 2]
    top, low = float(np.nanmax(z)), min(0.0, float(np.nanmin(z)))
    axis = _line([0.0, 0.0], [0.0, 0.0], [low - 0.05 * (top - low), top + 0.1 * (top - low)], mode="lines", name=NAMES["axis"],
                 line={"color": "grey", "width": 3, "dash": "dash"}, hoverinfo="skip")
    end = _line([0.0], [0.0], [0.0], mode="markers", name=NAMES["fixed_end"], marker={"size": 6, "color": "black", "symbol": "diamond"})
    return [axis, end]


def _line(x: Any, y: Any, z: Any, **style: Any) -> dict[str, Any]:
    """A ``scatter3d`` trace, its arrays as plain JSON lists to the micrometre."""
    rounded = lambda v: np.round(np.asarray(v, dtype=np.float64), 6).tolist()  # noqa: E731
    return {"type": "scatter3d", "x": rounded(x), "y": rounded(y), "z": rounded(z), **style}


def _moving(scene: Scene, k: int) -> list[dict[str, Any]]:
    """The traces of frame ``k``: each chain and its markers, the top's circle, the arm."""
    lo, hi = scene.value_range
    out = []
    for i, track in enumerate(scene.tracks):
        x = track.nodes[k]
        colour = {"color": np.round(track.value[k], 6).tolist(), "colorscale": COLOURSCALE, "cmin": lo, "cmax": hi}
        bar = {"showscale": True, "colorbar": {"title": {"text": scene.colour_title}, "x": 0.95}} if i == 0 else {}
        out.append(_line(x[:, 0], x[:, 1], x[:, 2], mode="lines+markers", name=track.name, line={**colour, "width": 7}, marker={**colour, "size": 3, **bar}))
        if track.markers is not None:
            m = track.markers[k]
            out.append(_line(m[:, 0], m[:, 1], m[:, 2], mode="markers", name=NAMES["markers"], showlegend=i == 0,
                             marker={"size": 5, "color": "crimson", "symbol": "circle-open"}))
    out.append(_circle(scene, k))
    if scene.arm is not None:
        a = scene.arm[k]
        out.append(_line(a[:, 0], a[:, 1], a[:, 2], mode="lines+markers", name=NAMES["arm"], line={"color": "#ff8c1a", "width": 18},
                         marker={"size": 5, "color": "#444"}))
    return out


def _circle(scene: Scene, k: int) -> dict[str, Any]:
    """The circle the top turns on at frame ``k``, at its radius and height then."""
    r, _, h = scene.controls[k]
    a = np.linspace(0.0, 2 * np.pi, 61)
    return _line(r * np.cos(a), r * np.sin(a), np.full(61, h), mode="lines", name=NAMES["circle"], line={"color": "steelblue", "width": 2}, hoverinfo="skip")


def _axes(scene: Scene) -> dict[str, Any]:
    """Axes in m; the true scale with the arm, the chain stretched sideways without it."""
    names = {f"{c}axis": {"title": {"text": f"{c} (m)"}} for c in "xyz"}
    if scene.arm is not None:
        return {**names, "aspectmode": "data", "camera": _camera(scene)}
    points = scene.points()
    span = np.nanmax(points, axis=0) - np.nanmin(points, axis=0)
    width = max(float(span[0]), float(span[1]), 1e-6)
    return {**names, "aspectmode": "manual", "aspectratio": {"x": float(span[0]) / width, "y": float(span[1]) / width, "z": TALL}, "camera": _camera(scene)}


def _camera(scene: Scene) -> dict[str, Any]:
    """The first frame seen square enough to its plane to show its lobes."""
    a = np.radians(scene.facing(0))
    return {"eye": {"x": DISTANCE * float(np.cos(a)), "y": DISTANCE * float(np.sin(a)), "z": HEIGHT}}


def _buttons(scene: Scene) -> dict[str, Any]:
    """Play and Pause, which call nothing in plotly themselves: the page's player
    (:data:`PLAYER`) answers them."""
    return {"type": "buttons", "direction": "left", "x": 0.02, "y": 0.02, "xanchor": "left", "yanchor": "bottom", "showactive": False,
            "buttons": [{"label": "Play", "method": "skip", "args": [None]}, {"label": "Pause", "method": "skip", "args": [None]}]}


def _slider(scene: Scene) -> dict[str, Any]:
    """One step per frame, labelled by its time; the labels are hidden and the current
    one is written above the slider."""
    go_to = {"frame": {"duration": 0, "redraw": True}, "mode": "immediate", "transition": {"duration": 0}}
    steps = [{"method": "animate", "label": f"{t:.2f} s", "args": [[str(k)], go_to]} for k, t in enumerate(scene.t)]
    return {"active": 0, "steps": steps, "x": 0.15, "len": 0.8, "y": 0.0, "yanchor": "bottom", "ticklen": 0, "tickcolor": "rgba(0,0,0,0)", "font": {"color": "rgba(0,0,0,0)"},
            "currentvalue": {"prefix": "t = ", "font": {"color": "#333", "size": 13}}, "pad": {"t": 10}}
