"""The search for a walk through what the robot can hold: the closed-loop atlas's grid
as a graph, each grid point joined to its 26 neighbours where the loop holds both and the
robot can hold their controls, each leg weighed by the time a walk along it takes (its
steady shapes' largest node move at the walk's speed, or the robot's rates, whichever is
slower). The shortest path is checked lazily: each of its legs is sampled as a walk
(:func:`~rotchain.planning.held_walk.sample_walk`) and the loop designed and checked at
every sample in the core; a leg with a sample not held, or whose shape jumps, is dropped
and the search goes on.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse
import scipy.sparse.csgraph
from numpy.typing import NDArray

from ..control.held_atlas import loop_settings
from ..lumped.model import LumpedModel
from ..robot.manipulator import Manipulator
from ..stability.atlas_variables import STABILITY_TOLERANCE
from ..control.schedule import STEP
from .held_walk import SPEED, sample_walk

if TYPE_CHECKING:
    from ..stability.atlas import Atlas

#: The grid offsets to half of a point's 26 neighbours (the other half by symmetry).
_OFFSETS = [d for d in itertools.product((-1, 0, 1), repeat=3) if d > (0, 0, 0)]


@dataclass
class HeldGraph:
    """The candidate legs between grid points (flat indices ``i < j``, either way), their
    weights (s), and which have been checked and which failed."""

    i: NDArray[np.int64]
    j: NDArray[np.int64]
    weight: NDArray[np.float64]
    size: int
    checked: NDArray[np.bool_] = field(init=False)
    failed: NDArray[np.bool_] = field(init=False)
    _index: dict[tuple[int, int], int] = field(init=False)

    def __post_init__(self) -> None:
        self.checked, self.failed = np.zeros(len(self.i), dtype=bool), np.zeros(len(self.i), dtype=bool)
        self._index = {(int(a), int(b)): k for k, (a, b) in enumerate(zip(self.i, self.j))}

    def legs(self, path: list[int]) -> list[int]:
        """The legs (their indices) of a path of grid points."""
        return [self._index[(min(a, b), max(a, b))] for a, b in zip(path[:-1], path[1:])]

    def shortest(self, starts: list[int], goals: NDArray[np.int64]) -> list[int] | None:
        """The quickest path from any start to any goal over the legs not found failing."""
        keep = ~self.failed
        m = scipy.sparse.coo_matrix((self.weight[keep], (self.i[keep], self.j[keep])), shape=(self.size, self.size)).tocsr()
        dist, pred, _ = scipy.sparse.csgraph.dijkstra(m, directed=False, indices=starts, min_only=True, return_predecessors=True)
        reached = goals[np.isfinite(dist[goals])]
        if not len(reached):
            return None
        node, path = int(reached[np.argmin(dist[reached])]), []
        while node >= 0:
            path.append(node)
            node = int(pred[node])
        return path[::-1]


def held_graph(atlas: Atlas, model: LumpedModel, nodes: NDArray[np.bool_], robot: Manipulator, speed: float = SPEED) -> HeldGraph:
    """The graph over the grid points ``nodes`` (a mask of the atlas's shape), its legs
    weighed by the time a walk along them takes on ``model``'s steady shapes."""
    L, T, C = np.meshgrid(atlas.Lbar, atlas.Tbar, atlas.c, indexing="ij")
    idx = np.flatnonzero(nodes)
    shapes, controls = model.shapes_at_controls(np.column_stack([L.ravel()[idx], T.ravel()[idx], C.ravel()[idx]]))
    # A grid point without a steady shape of the model is no node.
    found = ~np.isnan(shapes).any(axis=(1, 2))
    nodes = nodes.copy()
    nodes.flat[idx[~found]] = False
    idx, shapes, controls = idx[found], shapes[found], controls[found]
    where = np.full(nodes.size, -1)
    where[idx] = np.arange(len(idx))
    grid = np.array(np.unravel_index(idx, atlas.shape)).T
    ii, jj = [], []
    for d in _OFFSETS:
        other = grid + d
        inside = np.all((other >= 0) & (other < atlas.shape), axis=1)
        flat = np.ravel_multi_index(other[inside].T, atlas.shape)
        ok = nodes.ravel()[flat]
        ii.append(idx[inside][ok])
        jj.append(flat[ok])
    i, j = np.concatenate(ii), np.concatenate(jj)
    a, b = where[i], where[j]
    moves = np.linalg.norm(shapes[a] - shapes[b], axis=-1).max(axis=1)
    robot_time = np.max(np.abs(controls[a] - controls[b]) / np.asarray(robot.rates), axis=1)
    return HeldGraph(i, j, np.maximum(moves / speed, robot_time) + 1e-9, nodes.size)


def check_legs(graph: HeldGraph, legs: list[int], atlas: Atlas, model: LumpedModel, step: float = STEP, threads: int | None = None) -> None:
    """Checks ``legs`` of ``graph``: each fails where its walk's shape jumps or one of
    its samples is held neither by the atlas's closed-loop design nor by the chain alone
    (all samples of all legs in one call to the core)."""
    samples, owner = [], []
    for k in legs:
        ends = [atlas.configuration(np.unravel_index(int(x), atlas.shape)) for x in (graph.i[k], graph.j[k])]
        try:
            q = sample_walk(model, ends, step).configurations
        except ValueError:
            graph.failed[k] = True
            continue
        samples.append(q)
        owner.append(np.full(len(q), k))
    graph.checked[legs] = True
    if samples:
        q = np.vstack(samples)
        held = loop_growth(atlas, model, q, threads) <= STABILITY_TOLERANCE
        # Where the loop would not hold, the chain may hold itself, the loop only watching.
        held[~held] = [model.lambda_max(*row) <= STABILITY_TOLERANCE for row in q[~held]]
        whose = np.concatenate(owner)
        graph.failed[np.unique(whose[~held])] = True


def loop_growth(atlas: Atlas, model: LumpedModel, configurations: NDArray[np.float64], threads: int | None = None) -> NDArray[np.float64]:
    """The growth rate (1/s) of the atlas's closed-loop design at each configuration (NaN
    where none could be designed), on ``model``."""
    record = atlas.metadata["closed_loop"]
    sampling, markers, w, disturbance = loop_settings(record)
    out = model._core.held_sweep(np.ascontiguousarray(configurations), sampling.rate, sampling.latency, w.values, list(markers.positions),
                                 (markers.noise, record["top_noise"], disturbance), record["check"], None, threads)
    return np.asarray(out["growth"])
