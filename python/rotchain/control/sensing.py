"""What the robot sees: markers along the chain, each seen as a position at every frame
with Gaussian noise, and how well they show each mode.

A marker sits at an arc length ``s`` of the chain (a fraction of its length from the
fixed end); the lumped chain puts it on the straight link between the nodes either side.
The camera sees it in the inertial frame; with the known phase ``omega t`` its position
becomes a deviation from the steady shape in the rotating frame, which is what the
measurement rows here give. The top's own deviation the robot knows from its joints.
Defaults: five markers, evenly spaced, and 0.2 mm of noise on each coordinate, what a
lab's motion-capture camera resolves on a chain half a metre long (docs/control.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks import count, positive
from .plant import Plant

#: Markers evenly spaced by default, and their noise (m, each coordinate, one standard deviation).
MARKERS = 5
NOISE = 2e-4


@dataclass(frozen=True)
class Markers:
    """Markers at the arc lengths ``positions`` (fractions of the chain's length, in (0,
    1]), each seen with ``noise`` m of Gaussian noise per coordinate."""

    positions: tuple[float, ...]
    noise: float = NOISE

    def __post_init__(self) -> None:
        s = np.asarray(self.positions, dtype=np.float64)
        if s.ndim != 1 or len(s) == 0 or not np.all((s > 0) & (s <= 1)):
            raise ValueError(f"positions = {self.positions!r} must be arc lengths in (0, 1] of the chain's length, at least one")
        positive("noise", self.noise)

    @classmethod
    def even(cls, count_: int = MARKERS, noise: float = NOISE) -> Markers:
        """``count_`` markers evenly spaced from the fixed end to the top, the top's excluded.

        >>> Markers.even(4).positions
        (0.2, 0.4, 0.6, 0.8)
        """
        n = count("count", count_, 1)
        return cls(tuple(float(x) for x in np.arange(1, n + 1) / (n + 1)), noise)

    def rows(self, plant: Plant) -> NDArray[np.float64]:
        """The measurement's rows over the plant's state, ``(3 markers, states)``: each
        marker's deviation, interpolated on its link from the nodes' (the fixed end's is
        zero, the top's is ``delta``)."""
        if len(self.positions) > plant.model.links:
            raise ValueError(f"markers = {len(self.positions)} is outside its allowed range [1, {plant.model.links}] for a chain of {plant.model.links} links")
        node_rows = np.vstack([np.zeros((3, plant.states)), plant.node_positions(), plant.top_deviation()])
        out = np.zeros((3 * len(self.positions), plant.states))
        for k, s in enumerate(self.positions):
            at = s * plant.model.links
            i = min(int(np.floor(at)), plant.model.links - 1)
            f = at - i
            out[3 * k:3 * k + 3] = (1 - f) * node_rows[3 * i:3 * i + 3] + f * node_rows[3 * i + 3:3 * i + 6]
        return out


def on_links(arc_length: ArrayLike, nodes: ArrayLike) -> NDArray[np.float64]:
    """Points at the arc lengths ``arc_length`` (fractions of the length) on the straight
    links between ``nodes`` (rows ``x_0 .. x_N``), as the markers sit.

    >>> on_links([0.25, 1.0], [[0, 0, 0], [0, 0, 1], [1, 0, 1]]).tolist()
    [[0.0, 0.0, 0.5], [1.0, 0.0, 1.0]]
    """
    arc, x = np.asarray(arc_length, dtype=np.float64), np.asarray(nodes, dtype=np.float64)
    links = len(x) - 1
    i = np.minimum(np.floor(arc * links).astype(int), links - 1)
    f = (arc * links - i)[:, None]
    return np.ascontiguousarray((1 - f) * x[i] + f * x[i + 1])


def visibility(plant: Plant, markers: Markers, shapes: ArrayLike) -> NDArray[np.float64]:
    """How far the markers move (m) when each mode of ``shapes`` (rows of node
    displacements ``(modes, n, 3)``, complex, as :class:`~rotchain.control.controllability.ModeReach`
    gives them) has unit amplitude: the largest of their displacements, a dual of the
    input gain. A mode the markers do not see has 0."""
    C = markers.rows(plant)[:, : 3 * plant.nodes]
    modes = np.asarray(shapes, dtype=np.complex128)
    if len(modes) == 0:
        return np.zeros(0)
    modes = modes.reshape(len(modes), -1)
    seen = (C @ modes.T).T.reshape(len(modes), -1, 3)
    return np.max(np.linalg.norm(seen, axis=2), axis=1)
