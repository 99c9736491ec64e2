"""A plan's start and goals: ``"rest"``, a rotation :class:`Mode` or a configuration, and the
atlas's grid points that each stands for."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Union, cast

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from ..kinematics.chain import Chain
    from ..stability.atlas import Atlas

#: The share of a goal mode's stable feasible configurations, the most stable ones, that the
#: search may end at (at least 20): the very most stable lie at the cube's corners, which
#: few legs reach.
GOAL_SHARE = 0.05


@dataclass(frozen=True)
class Mode:
    """A goal given by rotation mode: ``Mode(lobes=2)``, ``Mode(crossings=1)``."""

    lobes: int | None = None
    crossings: int | None = None

    def __post_init__(self) -> None:
        if (self.lobes is None) == (self.crossings is None):
            raise ValueError("Mode takes exactly one of lobes=, crossings=")
        value = self.lobes if self.lobes is not None else self.crossings
        assert value is not None
        if int(value) != value or value < 0:
            raise ValueError(f"Mode needs a non-negative integer, got {value!r}")

    def mask(self, atlas: Atlas) -> NDArray[np.bool_]:
        """The atlas configurations of this mode."""
        return atlas.lobes == self.lobes if self.lobes is not None else atlas.crossings == self.crossings


#: A start or goal of :func:`~rotchain.plan`: ``"rest"``, a :class:`Mode` or ``(Lbar, Tbar, c)``.
Target = Union[str, Mode, Sequence[float]]


def resolve(atlas: Atlas, chain: Chain, spec: Target, usable: NDArray[np.bool_], what: str) -> list[int]:
    """Grid indices (flat) of a start or goal specification among the usable nodes."""
    if isinstance(spec, str):
        if spec != "rest":
            raise ValueError(f"{what} = {spec!r}: a string {what} must be 'rest'")
        if not usable.any():
            raise ValueError(f"{what}: no stable feasible configuration in the atlas")
        # The chain nearly at rest: the slowest rotation the robot can hold stably, and at
        # it the configuration of smallest amplitude (the shape's largest distance from the
        # axis).
        slowest = int(np.flatnonzero(usable.any(axis=(1, 2)))[0])
        candidates = np.argwhere(usable[slowest])
        amplitude = [np.abs(chain.configuration(atlas.Lbar[slowest], atlas.Tbar[j], atlas.c[k], n_points=101).rho).max() for j, k in candidates]
        j, k = candidates[int(np.argmin(amplitude))]
        return [int(np.ravel_multi_index((slowest, j, k), atlas.shape))]
    if isinstance(spec, Mode):
        if not spec.mask(atlas).any():
            kind, counts = ("lobes", atlas.lobes) if spec.lobes is not None else ("crossings", atlas.crossings)
            held = ", ".join(str(int(v)) for v in np.unique(counts))
            raise ValueError(f"{what}: the atlas holds no configuration of {spec}; the {kind} it holds are {held}")
        score = np.where(usable & spec.mask(atlas), atlas.lambda_max, np.inf).ravel()
        order = np.argsort(score, kind="stable")
        count = max(20, int(GOAL_SHARE * np.isfinite(score).sum()))
        best = [int(i) for i in order[:count] if np.isfinite(score[i])]
        if not best:
            raise ValueError(f"{what}: no stable feasible configuration of {spec} in the atlas")
        return best
    idx = grid_point(atlas, spec, what)
    if not atlas.stable[idx]:
        raise ValueError(f"{what} {atlas.configuration(idx)} is not stable (lambda_max = {atlas.lambda_max[idx]:.3g} 1/s)")
    if not usable[idx]:
        raise ValueError(f"{what} {atlas.configuration(idx)} is not feasible for the robot")
    return [int(np.ravel_multi_index(idx, atlas.shape))]


def grid_point(atlas: Atlas, spec: Sequence[float], what: str) -> tuple[int, int, int]:
    """The atlas's grid point nearest the configuration ``spec``, ``(Lbar, Tbar, c)``; a
    ValueError where it is not one or lies outside the atlas."""
    try:
        L, T, c = (float(x) for x in spec)
    except (TypeError, ValueError):
        raise ValueError(f"{what} = {spec!r} is not 'rest', a Mode or (Lbar, Tbar, c)") from None
    for name, v, axis in (("Lbar", L, atlas.Lbar), ("Tbar", T, atlas.Tbar), ("c", c, atlas.c)):
        if not (axis[0] <= v <= axis[-1]):
            raise ValueError(f"{what}: {name} = {v} is outside the atlas ({axis[0]:g} to {axis[-1]:g})")
    i, j, k = (int(np.argmin(np.abs(axis - v))) for axis, v in ((atlas.Lbar, L), (atlas.Tbar, T), (atlas.c, c)))
    return i, j, k


class CutOff(Exception):
    """A goal none of whose candidates lies in the start's regions of the cube between
    folds: ``goal`` is its index among the goals, ``targets`` its candidates anywhere."""

    def __init__(self, goal: int, targets: list[int]) -> None:
        super().__init__(f"goal {goal + 1} is cut off from the start by folds")
        self.goal, self.targets = goal, targets


def goal_candidates(atlas: Atlas, chain: Chain, goals: list[Target], usable: NDArray[np.bool_], reach: NDArray[np.bool_]) -> list[list[int]]:
    """The candidate grid indices (flat) of each goal in the start's regions between folds
    (``reach``), goal by goal; :class:`CutOff` for the first goal with none there."""
    out = []
    for k, g in enumerate(goals):
        what = f"goal {k + 1}"
        targets = resolve(atlas, chain, g, usable, what)
        reachable = (reach & g.mask(atlas)).any() if isinstance(g, Mode) else reach.ravel()[targets[0]]
        if not reachable:
            raise CutOff(k, targets)
        out.append(resolve(atlas, chain, g, reach, what) if isinstance(g, Mode) else targets)
    return out


def goal_mask(atlas: Atlas, goal: Target, usable: NDArray[np.bool_], targets: list[int]) -> NDArray[np.bool_]:
    """Where on the atlas's grid a leg into ``goal`` may end: its mode's usable
    configurations, or the goal's own grid point (``targets``)."""
    return usable & goal.mask(atlas) if isinstance(goal, Mode) else np.isin(np.arange(usable.size), targets).reshape(usable.shape)


def mode_of(chain: Chain, goal: Target, atlas: Atlas, targets: list[int]) -> tuple[str, int]:
    """The mode a dynamic leg to ``goal`` must end in: a Mode's own, or the lobes of a
    configuration goal."""
    if isinstance(goal, Mode):
        return ("lobes", int(goal.lobes)) if goal.lobes is not None else ("crossings", int(cast(int, goal.crossings)))
    q = chain.configuration(*atlas.configuration(np.unravel_index(targets[0], atlas.shape)))
    return ("lobes", q.lobes)
