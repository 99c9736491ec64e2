"""Plans with the robot watching the chain: a walk through the configurations the closed
loop holds, from rest into a goal, with the gain schedule that holds the chain on it
(``docs/planning.md``).

Over a closed-loop atlas (:func:`~rotchain.control.held_atlas.held_atlas`) the nodes are
the configurations the loop holds and the robot can hold the controls of, the start (the
chain at rest, stable alone) among them; the legs join neighbouring grid points
(:mod:`~rotchain.planning.held_search`). The path found is merged into straight segments
in the cube, sampled as a walk (:mod:`~rotchain.planning.held_walk`), timed, and given its
loops (:func:`~rotchain.control.schedule.gain_schedule`: each holds the samples after its
own while it holds their plants and those between); the plan records the schedule, so
another simulator or a robot can replay it with its feedback from the file alone.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .._checks import count, non_negative, positive
from ..control.held_atlas import loop_settings
from ..control.schedule import RESOLVED, STEP, Designed, GainSchedule, Unschedulable, gain_schedule
from ..lumped.model import LumpedModel
from ..robot.manipulator import Manipulator
from .held_search import HeldGraph, check_legs, held_graph
from .held_walk import ACCELERATION, SPEED, Walk, sample_walk, walk_times, walk_trajectory
from .plans import Plan
from .targets import Mode, Target, grid_point, resolve

if TYPE_CHECKING:
    from ..stability.atlas import Atlas

#: What a feedback plan calls its legs, walks through what the loop holds.
WALK = "held walk"
#: The links of the lumped model whose shapes and loops a walk takes, unless a call says
#: otherwise: at the closed-loop atlas's 10, the equilibria jump between neighbouring
#: configurations beyond Lbar of about 25, and no walk reaches the third mode (none in 500
#: rounds of the search, measured); at 20 one does.
LINKS = 20
#: How many times the walk is refined where its schedule fails between two loops.
REFINEMENTS = 6
#: How many walks are tried where one has a sample without a loop (its leg then fails).
WALK_ROUNDS = 20
#: The least largest radius (m) of a mode's goal: the loops, designed on few links, hold a
#: chain of more links a millimetre or two off its own steady shape, which must be small
#: beside the shape (the third mode's nearest goal from rest is 7.5 mm wide).
GOAL_RADIUS = 0.02
#: The least slack (m) between the top and the chain's full length at the configurations a
#: walk passes: the loop's corrections move the top by tenths of a millimetre, and a
#: taut chain cannot follow a top moved beyond its length.
SLACK = 1e-3


def plan_with_feedback(atlas: Atlas, start: Target, goal: Target, robot: Manipulator, hold: float = 5.0, step: float = STEP, speed: float = SPEED,
                       acceleration: float = ACCELERATION, links: int = LINKS, max_rounds: int = 500, threads: int | None = None,
                       via: Sequence[Target] = ()) -> Plan:
    """Plans a walk over the closed-loop ``atlas`` from ``start`` (``"rest"`` or ``(Lbar,
    Tbar, c)``, stable alone), through configurations the loop holds and whose top has
    :data:`SLACK` to spare, passing the goals ``via`` in order, into ``goal`` (each a
    :class:`~rotchain.Mode`, reached at a configuration held with its six neighbours
    where there is one, or ``(Lbar, Tbar, c)``), held ``hold`` s there, its steady shape moving at most ``speed`` (m/s) and ``acceleration`` (m/s^2),
    a loop every ``step`` (m) of its largest node move, the walk's shapes and loops those
    of the atlas's model at ``links`` links (:data:`LINKS`), checked lazily for at most ``max_rounds`` rounds on ``threads`` threads.

    >>> import rotchain
    >>> from rotchain.control.held_atlas import held_atlas
    >>> model = rotchain.LumpedModel(rotchain.Chain(), links=10, mass="rods")
    >>> atlas = held_atlas(rotchain.sweep(model, [10.0, 11.0], [0.8, 1.0], [0.55, 0.6], progress=False), progress=False)
    >>> p = plan_with_feedback(atlas, (10.0, 0.8, 0.55), (11.0, 1.0, 0.6), rotchain.Manipulator(), hold=1.0)
    >>> p.found, p.feedback["legs"], p.gain_schedule().held
    (True, ['held walk'], True)
    """
    if atlas.closed_loop_growth is None:
        raise ValueError("planning with feedback needs a closed-loop atlas: rotchain.control.held_atlas (rotchain control --atlas) makes one")
    hold, speed, acceleration, step = non_negative("hold", hold), positive("speed", speed), positive("acceleration", acceleration), positive("step", step)
    began = time.perf_counter()
    model = LumpedModel.from_metadata(atlas.metadata).with_links(count("links", links, 2))
    feasible = atlas.feasible(robot) & (model.chain.slack(atlas.data["r"], atlas.data["h"]) >= SLACK)
    held = (atlas.held | atlas.stable) & feasible
    starts = resolve(atlas, model.chain, start, atlas.stable & feasible, "start")
    stages = [_goal_nodes(atlas, model, g, held) for g in [*via, goal]]
    nodes = held.copy()
    nodes.flat[starts] = True
    graph = held_graph(atlas, model, nodes, robot, speed)
    rounds = count("max_rounds", max_rounds, 1)
    for _ in range(WALK_ROUNDS):
        found = _through(graph, starts, stages, atlas, model, step, rounds, threads)
        if isinstance(found, str):
            return Plan.failed(found, model.to_metadata())
        path, reached = found
        try:
            return _walk_plan(atlas, model, robot, _corners(atlas, path, reached), hold, step, speed, acceleration, time.perf_counter() - began)
        except Unschedulable as e:
            # The legs' own samples converged, the merged walk's did not: that leg fails.
            graph.failed[_leg_at(graph, atlas, path, e.configuration)] = True
    return Plan.failed(f"no walk in {WALK_ROUNDS} rounds can be held at every sample: the model's equilibrium with air does not converge along them", model.to_metadata())


def _through(graph: HeldGraph, starts: list[int], stages: list[NDArray[np.int64]], atlas: Atlas, model: LumpedModel, step: float, rounds: int,
             threads: int | None) -> tuple[list[int], list[int]] | str:
    """The quickest held path from the start through each stage's goals in turn, and the
    goal reached of each; or why there is none."""
    path, reached = [starts[0]], list[int]()
    for k, goals in enumerate(stages):
        found = _search(graph, [path[-1]] if k else starts, goals, atlas, model, step, rounds, threads)
        if isinstance(found, str):
            return found if len(stages) == 1 else f"to goal {k + 1} of {len(stages)}: {found}"
        path, reached = (found if not k else path + found[1:]), [*reached, found[-1]]
    return path, reached


def _leg_at(graph: HeldGraph, atlas: Atlas, path: list[int], q: NDArray[np.float64]) -> int:
    """The leg of ``path`` nearest the configuration ``q``, measured in grid steps."""
    spacing = np.array([np.diff(axis).mean() for axis in (atlas.Lbar, atlas.Tbar, atlas.c)])
    points = np.array([atlas.configuration(np.unravel_index(n, atlas.shape)) for n in path]) / spacing
    a, b, x = points[:-1], points[1:], np.asarray(q) / spacing
    f = np.clip(np.einsum("ij,ij->i", x - a, b - a) / np.einsum("ij,ij->i", b - a, b - a), 0.0, 1.0)
    return graph.legs(path)[int(np.argmin(np.linalg.norm(a + f[:, None] * (b - a) - x, axis=1)))]


def _goal_nodes(atlas: Atlas, model: LumpedModel, goal: Target, held: NDArray[np.bool_]) -> NDArray[np.int64]:
    """The grid points (flat) a walk may end at: of a mode, those held whose shape is at
    least :data:`GOAL_RADIUS` wide, with their six neighbours held and of the mode (or,
    where none is, all of them): a goal at the mode's edge may lie in the next mode for a
    chain a little longer or heavier; a configuration's own grid point, which must be held."""
    if isinstance(goal, Mode):
        mine = np.flatnonzero(held & goal.mask(atlas))
        L, T, C = (np.meshgrid(atlas.Lbar, atlas.Tbar, atlas.c, indexing="ij")[k].ravel()[mine] for k in range(3))
        shapes, _ = model.shapes_at_controls(np.column_stack([L, T, C]))
        mine = mine[np.hypot(shapes[..., 0], shapes[..., 1]).max(axis=1) >= GOAL_RADIUS]
        if not len(mine):
            raise ValueError(f"goal {goal}: no configuration of it in the atlas at least {1e3 * GOAL_RADIUS:g} mm wide is held (by the loop or alone) "
                             "and feasible for the robot")
        inner = mine[_inner(held & goal.mask(atlas)).ravel()[mine]]
        return inner if len(inner) else mine
    if isinstance(goal, str):
        raise ValueError(f"goal = {goal!r}: a goal is a Mode or (Lbar, Tbar, c)")
    idx = grid_point(atlas, goal, "goal")
    if not held[idx]:
        raise ValueError(f"goal {atlas.configuration(idx)} is not held by the loop (growth {atlas.data['closed_loop_growth'][idx]:.3g} 1/s) or not feasible for the robot")
    return np.array([np.ravel_multi_index(idx, atlas.shape)])


def _inner(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """The points of ``mask`` whose six grid neighbours are in it too."""
    inner = mask.copy()
    padded = np.pad(mask, 1)
    for axis in range(3):
        for shift in (-1, 1):
            inner &= np.roll(padded, shift, axis=axis)[1:-1, 1:-1, 1:-1]
    return inner


def _search(graph: HeldGraph, starts: list[int], goals: NDArray[np.int64], atlas: Atlas, model: LumpedModel, step: float, max_rounds: int,
            threads: int | None) -> list[int] | str:
    """The quickest path whose legs all hold, or why there is none."""
    for _ in range(max_rounds):
        path = graph.shortest(starts, goals)
        if path is None:
            return (f"no walk through configurations the loop holds joins the start to the goal: {int(graph.failed.sum())} of the {len(graph.i)} legs "
                    f"between held neighbours failed their check ({int(graph.checked.sum())} checked)")
        legs = [k for k in graph.legs(path) if not graph.checked[k]]
        if not legs:
            return path
        check_legs(graph, legs, atlas, model, step, threads)
    return f"the lazy search for a walk found no held path in {max_rounds} rounds ({int(graph.failed.sum())} legs failed)"


def _corners(atlas: Atlas, path: list[int], goals: Sequence[int]) -> tuple[NDArray[np.float64], list[int]]:
    """The path's grid points where it turns or reaches one of its ``goals`` (flat, in
    order), as configurations, and the goals' indices among them: consecutive legs along
    the same grid direction merge into one straight segment."""
    grid = np.array(np.unravel_index(path, atlas.shape)).T
    keep = np.ones(len(grid), dtype=bool)
    if len(grid) > 2:
        keep[1:-1] = np.any(np.diff(grid[1:] - grid[:-1], axis=0) != 0, axis=1)
    at, k = [], 0
    for j, node in enumerate(path):
        if k < len(goals) and node == goals[k] and (k + 1 < len(goals) or j == len(path) - 1):
            keep[j], k = True, k + 1
            at.append(int(keep[:j + 1].sum()) - 1)
    return np.array([atlas.configuration(tuple(g)) for g in grid[keep]]), at


def _walk_plan(atlas: Atlas, model: LumpedModel, robot: Manipulator, cornered: tuple[NDArray[np.float64], list[int]], hold: float, step: float, speed: float,
               acceleration: float, searched: float) -> Plan:
    """The plan along the corners, its goals among them: the walk, its timing, the gain
    schedule at its samples."""
    corners, goals = cornered
    if len(corners) < 2:
        corners, goals = np.vstack([corners, corners]), [1]
    walk, times, schedule = _scheduled(atlas, model, robot, sample_walk(model, corners, step), speed, acceleration)
    if not schedule.held:
        return Plan.failed(f"the gain schedule along the walk does not hold the chain: {_worst(schedule)}", model.to_metadata())
    lam = np.array([model.lambda_max(*q) for q in walk.configurations])
    trajectory = walk_trajectory(walk, model.chain, times, hold)
    trajectory = trajectory.with_columns(lambda_max=np.interp(trajectory["t"], times, lam))
    legs = [float(lam[a:b + 1].max()) for a, b in zip(walk.corners[:-1], walk.corners[1:])]
    record = {**schedule.to_record(), "legs": [WALK] * len(legs), "held": schedule.held, "search_seconds": searched, "samples": len(walk.configurations)}
    return Plan([(float(L), float(T), float(c)) for L, T, c in corners], goals, legs, trajectory, None, None, model.to_metadata(), feedback=record)


def _scheduled(atlas: Atlas, model: LumpedModel, robot: Manipulator, walk: Walk, speed: float, acceleration: float) -> tuple[Walk, NDArray[np.float64], GainSchedule]:
    """The walk, refined after each loop that does not hold its own plant or the one
    halfway to the next sample (such a loop holds no sample but its own; at most
    :data:`REFINEMENTS` times), its times and its gain schedule."""
    sampling, markers, weights, disturbance = loop_settings(atlas.metadata["closed_loop"])
    designed: dict[tuple[float, ...], Designed] = {}
    for refinement in range(REFINEMENTS + 1):
        times = walk_times(walk, robot, speed, acceleration)
        schedule = gain_schedule(model, walk.configurations, times, sampling, markers, weights, disturbance, designed)
        failing = schedule.failing()
        if not failing.any() or refinement == REFINEMENTS:
            break
        walk = walk.refined(model, schedule.loop_samples()[:-1][failing])
    return walk, times, schedule


def _worst(schedule: GainSchedule) -> str:
    """Where along the walk the schedule fails, in words."""
    if schedule.growth[-1] > RESOLVED:
        return f"its last loop, at the goal, grows at {schedule.growth[-1]:.3g} 1/s"
    dwell = np.diff(schedule.starts)
    j = int(np.argmax(np.maximum(schedule.growth[:-1], schedule.between[:-1]) * dwell))
    where = tuple(float(x) for x in np.round(schedule.configurations[j], 4))
    return (f"the loop at {where} lets its own plant grow {schedule.growth[j] * dwell[j]:.2%} and the others it holds "
            f"up to {schedule.between[j] * dwell[j]:.2%} over its {dwell[j]:.3g} s")
