"""What a 3-D view shows, as arrays over its frames, whatever draws it: each run's chain
(its nodes, coloured by a value per node), the markers a watching robot sees, the mode
and the controls as captions, the arm's joints; decimated to a frame rate that a
browser plays at real speed (``docs/view.md``).

Positions are in the inertial frame of the fixed end (m, ``z`` up, the axis through the
origin), as :class:`~rotchain.Simulation` has them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from .._checks import positive

#: Frames per second shown unless a call says otherwise: the runs' frames are thinned to it.
FPS = 25.0
#: The most frames a view keeps: a longer run is thinned further.
MAX_FRAMES = 3000
#: What the chains may be coloured by, with the colour bar's title.
COLOURS = {"tension": "tension (N)", "distance": "distance from the steady shape (mm)"}


@dataclass(frozen=True)
class Track:
    """One run in a view: its ``name``, its ``nodes`` ``(frames, N + 1, 3)`` (m; NaN
    where the run fixes no shape), a colour ``value`` per node ``(frames, N + 1)`` (in the
    unit of the scene's colour), the watching robot's ``markers`` ``(frames, m, 3)`` (m)
    or None, and its ``crossings`` and ``lobes`` per frame (-1 where unknown)."""

    name: str
    nodes: NDArray[np.float64]
    value: NDArray[np.float64]
    markers: NDArray[np.float64] | None
    crossings: NDArray[np.int64]
    lobes: NDArray[np.int64]

    def shifted(self, offset: NDArray[np.float64]) -> Track:
        """The track moved by ``offset`` (m), to stand beside another."""
        markers = None if self.markers is None else self.markers + offset
        return replace(self, nodes=self.nodes + offset, markers=markers)


@dataclass(frozen=True)
class Scene:
    """A view's frames: the times ``t`` (s), the ``tracks`` (the first one's top drives the
    captions' controls), what their value is (a key of :data:`COLOURS`), the arm's joint
    origins ``(frames, joints, 3)`` (m, the fixed end's frame; base first, tool point last)
    or None, and ``step``, how many of the source's frames each one stands for (1: none
    left out), of its ``source_frames``."""

    t: NDArray[np.float64]
    tracks: tuple[Track, ...]
    colour: str
    arm: NDArray[np.float64] | None = None
    step: int = 1
    source_frames: int = 0

    def __post_init__(self) -> None:
        if len(self.t) == 0:
            raise ValueError("the run is empty: it has no frames to show")
        if not self.tracks and self.arm is None:
            raise ValueError("a view needs at least one run or a joint trajectory")
        if any(len(k.nodes) != len(self.t) for k in self.tracks) or (self.arm is not None and len(self.arm) != len(self.t)):
            raise ValueError(f"the runs of a view must share its {len(self.t)} frames")

    @property
    def colour_title(self) -> str:
        """The colour bar's title."""
        return COLOURS[self.colour]

    def frame(self, time: float) -> int:
        """The frame shown at ``time`` (s): the last at or before it; a ValueError for a
        time outside the run."""
        time = float(time)
        t0, t1 = float(self.t[0]), float(self.t[-1])
        if not (t0 - 1e-9 <= time <= t1 + 1e-9):
            raise ValueError(f"time = {time:g} s is outside the run, which goes from {t0:g} to {t1:g} s")
        return max(int(np.searchsorted(self.t, time + 1e-9)) - 1, 0)

    def facing(self, k: int) -> float:
        """The azimuth (degrees) a camera looks from at frame ``k``: 25 degrees off square
        to the plane through the axis and the first chain's node farthest from it, so that
        a planar shape shows its lobes (the arm's tool point without a chain; 45 where the
        frame has no shape)."""
        x = self.tracks[0].nodes[k] if self.tracks else self.arm[k, -1:]  # type: ignore[index]
        radius = np.hypot(x[:, 0], x[:, 1])
        if not np.isfinite(radius).any():
            return 45.0
        far = int(np.nanargmax(radius))
        return float(np.degrees(np.arctan2(x[far, 1], x[far, 0]))) - 65.0

    @cached_property
    def value_range(self) -> tuple[float, float]:
        """The smallest and largest colour value of all tracks and frames (0 to 1 where
        none is finite): one colour scale for the whole view."""
        values = np.concatenate([k.value.ravel() for k in self.tracks] + [np.zeros(0)])
        values = values[np.isfinite(values)]
        return (float(values.min()), float(values.max())) if values.size else (0.0, 1.0)

    @cached_property
    def controls(self) -> NDArray[np.float64]:
        """The top's ``(r, omega, h)`` at each frame, from the first track's top node (the
        arm's tool point without a chain): its distance from the axis (m), its turning
        rate about it (rad/s) and its height (m)."""
        top = self.tracks[0].nodes[:, -1] if self.tracks else self.arm[:, -1]  # type: ignore[index]
        angle = np.unwrap(np.arctan2(top[:, 1], top[:, 0]))
        omega = np.gradient(angle, self.t) if len(self.t) > 1 else np.zeros(1)
        return np.stack([np.hypot(top[:, 0], top[:, 1]), omega, top[:, 2]], axis=1)

    def captions(self) -> list[str]:
        """At each frame: the time, the first track's mode and the controls."""
        out = []
        for k, (r, omega, h) in enumerate(self.controls):
            mode = self._mode(k)
            out.append(f"t = {self.t[k]:.2f} s · {mode} · r = {1e3 * r:.1f} mm, omega = {omega:.2f} rad/s, h = {h:.3f} m")
        return out

    def _mode(self, k: int) -> str:
        if not self.tracks:
            return "the arm alone"
        track = self.tracks[0]
        return f"{track.crossings[k]} crossings, {track.lobes[k]} lobes" if track.crossings[k] >= 0 else "no steady shape planned"

    def points(self) -> NDArray[np.float64]:
        """Every position the view draws, chains and arm, as rows (m)."""
        parts = [k.nodes.reshape(-1, 3) for k in self.tracks] + ([self.arm.reshape(-1, 3)] if self.arm is not None else [])
        return np.concatenate(parts)

    def decimation(self) -> str:
        """What was left out, in words."""
        if self.step == 1:
            return f"all {len(self.t)} frames"
        return f"{len(self.t)} of {self.source_frames} frames (one in {self.step})"


def thinned(t: NDArray[np.float64], fps: float = FPS, max_frames: int = MAX_FRAMES) -> tuple[NDArray[np.int64], int]:
    """The frames kept of a run at the times ``t`` for ``fps`` frames a second, at most
    ``max_frames`` (the last frame always kept), and the step between them.

    >>> keep, step = thinned(np.linspace(0.0, 100.0, 5001))
    >>> len(keep), step, int(keep[-1])
    (2501, 2, 5000)
    """
    fps = positive("fps", fps)
    if len(t) < 2:
        return np.arange(len(t)), 1
    dt = float(t[-1] - t[0]) / (len(t) - 1)
    step = max(1, int(round(1.0 / (fps * dt))) if dt > 0 else 1, math.ceil(len(t) / max_frames))
    keep = np.arange(0, len(t), step)
    if keep[-1] != len(t) - 1:
        keep = np.append(keep, len(t) - 1)
    return keep, step


def side_by_side(tracks: tuple[Track, ...]) -> tuple[Track, ...]:
    """The tracks set apart on a square grid in ``x`` and ``y`` (the first at the axis),
    three times the widest one's reach and 5 cm apart."""
    reach = max(float(np.nanmax(np.hypot(k.nodes[..., 0], k.nodes[..., 1]), initial=0.0)) for k in tracks)
    gap, columns = 3.0 * reach + 0.05, math.ceil(math.sqrt(len(tracks)))
    return tuple(k.shifted(gap * np.array([i % columns, i // columns, 0.0])) for i, k in enumerate(tracks))
