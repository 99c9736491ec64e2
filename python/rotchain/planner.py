"""Manipulation planning over the stability atlas (MODEL.md section 5, the paper's rules).

Nodes are stable configurations of the atlas whose controls the robot can hold. A directed
edge ``i -> j`` is a straight segment in control space that meets the paper's three
conditions: ``dc[0] < |c_i - c_j| < dc[1]``; every control on the segment is feasible; and
the branch the chain follows from ``i`` along it keeps ``lambda_max <= max_lambda`` and
arrives at ``j`` itself, not at another configuration with ``j``'s controls. The first two
are cheap and are checked for every candidate edge. The third needs a continuation with
eigenvalues along it, so it is checked lazily, as lazy PRM does (Bohlin & Kavraki, ICRA
2000): search the cheap graph, check the edges of the path found in one parallel batch,
drop those that fail, search again. The first search weighs down the legs that the
atlas's own ``lambda_max``, along their straight lines in the cube, expects to fail. Nodes
beyond a fold from the start are left out: no leg reaches them.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import asdict, dataclass, field

import numpy as np

from .chain import Chain, _count
from .continuation import check_edges, follow
from .folds import regions
from .stability import Air, LumpedModel


#: How much more an unchecked leg weighs in the planner's first search when the atlas's
#: ``lambda_max`` along its straight line in the cube exceeds ``max_lambda``.
GUESS_PENALTY = 100.0

#: How close (relative, and absolute) in the cube a leg's end must be to its target to
#: count as arriving there. At small ``c`` the controls barely depend on ``Tbar``, so a
#: branch that ends on the target's controls to 1e-10 can be 1e-6 off in ``Tbar``; another
#: configuration with the same controls is a distinct root, far farther away except at a
#: fold, which the continuation reports.
ARRIVAL_TOLERANCE = 1e-4

#: The share of a goal mode's stable feasible configurations, the most stable ones, that the
#: search may end at (at least 20): the very most stable lie at the cube's corners, which
#: few legs reach.
GOAL_SHARE = 0.05

#: How many launches of dynamic legs that settle the planner tries to reach
#: quasi-statically before it gives up on a goal.
LAUNCH_ATTEMPTS = 4


@dataclass(frozen=True)
class Mode:
    """A goal given by rotation mode: ``Mode(lobes=2)``, ``Mode(crossings=1)``."""

    lobes: int | None = None
    crossings: int | None = None

    def __post_init__(self):
        if (self.lobes is None) == (self.crossings is None):
            raise ValueError("Mode takes exactly one of lobes=, crossings=")
        value = self.lobes if self.lobes is not None else self.crossings
        if int(value) != value or value < 0:
            raise ValueError(f"Mode needs a non-negative integer, got {value!r}")

    def mask(self, atlas) -> np.ndarray:
        """The atlas configurations of this mode."""
        return atlas.lobes == self.lobes if self.lobes is not None else atlas.crossings == self.crossings


def model_of(source) -> LumpedModel:
    """The lumped model an atlas (or a plan) was made with, from its metadata. For an atlas
    whose links were chosen per point, the most links any point needed: the legs between
    its configurations are checked with a model converged everywhere on them."""
    m = source.metadata if hasattr(source, "metadata") else source
    ch = m["chain"]
    chain = Chain(ch["length"], ch["density"], ch["diameter"], ch["g"], ch["fixed_end"])
    air = None if m["air"] is None else Air(**m["air"])
    per_point = getattr(source, "links", None)
    model = LumpedModel(
        chain, links=m["links"], stiffness=m["stiffness"], air=air, equilibrium=m.get("equilibrium", "drag-free"), eigensolver=m.get("eigensolver", "auto"),
        mass=m.get("mass", "points"),
    )
    return model if per_point is None else model.with_links(int(np.max(per_point)))


@dataclass(eq=False)
class Plan:
    """A manipulation plan.

    Attributes
    ----------
    waypoints : list of (Lbar, Tbar, c)
        The configurations the robot leads the chain through, start first.
    goals : list of int
        Indices into ``waypoints`` of the goals reached (the robot holds there).
    edge_lambda : list of float
        The largest ``lambda_max`` (1/s) along each leg between consecutive waypoints.
    trajectory : dict of numpy.ndarray or None
        The timed controls ``t, r, omega, h`` (and their rates) that execute the plan,
        ``r`` signed in the start configuration's plane: where it changes sign, the robot
        takes the top through the axis.
    graph : networkx.DiGraph or None
        The search graph; its edges carry ``weight``, ``guess`` (the atlas's largest
        ``lambda_max`` along the leg's straight line in the cube, 1/s) and, once checked,
        ``valid``, ``max_lambda``, ``arrived`` and ``end`` (where the branch ended). The
        check of a leg stops at its first point over ``max_lambda``: there ``max_lambda``
        is that point's.
    reason : str or None
        Why there is no plan (which condition cut the start off from a goal); None when
        there is one.
    model : dict
        The chain and lumped model the plan was made for (as in an atlas's metadata).
    dynamic : list of dict
        The dynamic legs (:mod:`rotchain.dynamic`): for each, ``waypoint`` (the index of
        the waypoint it ends at), ``controls`` (the signed controls it passes through),
        ``pace`` (how many times slower than the robot's limits it runs) and ``verdicts``
        (``success``, ``distance`` in goal radii, ``runs``, ``links`` of each ensemble that
        judged it). The trajectory's ``dynamic`` column is 1 on them and
        their holds.
    """

    waypoints: list
    goals: list
    edge_lambda: list
    trajectory: dict | None
    graph: object
    reason: str | None = None
    model: dict | None = None
    dynamic: list = field(default_factory=list)

    @property
    def found(self) -> bool:
        """Whether a plan exists."""
        return self.reason is None

    @property
    def duration(self) -> float:
        """Time the robot takes to execute the plan (s), holds included."""
        return float(self.trajectory["t"][-1]) if self.trajectory is not None else float("nan")

    def save(self, path) -> None:
        """Writes the plan (without its search graph) to a JSON file."""
        import json

        doc = {
            "format": "rotchain-plan",
            "format_version": 2,
            "waypoints": [list(map(float, w)) for w in self.waypoints],
            "goals": [int(g) for g in self.goals],
            "edge_lambda": [float(x) for x in self.edge_lambda],
            "trajectory": None if self.trajectory is None else {k: np.asarray(v).tolist() for k, v in self.trajectory.items()},
            "reason": self.reason,
            "model": self.model,
            "dynamic": self.dynamic,
        }
        with open(path, "w") as fh:
            json.dump(doc, fh)

    @classmethod
    def load(cls, path) -> Plan:
        """Reads a plan written by :meth:`save`."""
        import json

        try:
            with open(path) as fh:
                doc = json.load(fh)
        except (OSError, ValueError) as e:
            raise ValueError(f"{str(path)!r} is not a readable plan: {e}") from None
        if not isinstance(doc, dict) or doc.get("format") != "rotchain-plan" or doc.get("format_version") not in (1, 2):
            raise ValueError(f"{str(path)!r} is not a rotchain plan of format version 1 or 2")
        traj = None if doc["trajectory"] is None else {k: np.asarray(v) for k, v in doc["trajectory"].items()}
        return cls([tuple(w) for w in doc["waypoints"]], doc["goals"], doc["edge_lambda"], traj, None, doc["reason"], doc.get("model"), doc.get("dynamic", []))


def _resolve(atlas, chain, spec, usable, what):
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
        score = np.where(usable & spec.mask(atlas), atlas.lambda_max, np.inf).ravel()
        order = np.argsort(score, kind="stable")
        count = max(20, int(GOAL_SHARE * np.isfinite(score).sum()))
        best = [int(i) for i in order[:count] if np.isfinite(score[i])]
        if not best:
            raise ValueError(f"{what}: no stable feasible configuration of {spec} in the atlas")
        return best
    try:
        L, T, c = (float(x) for x in spec)
    except (TypeError, ValueError):
        raise ValueError(f"{what} = {spec!r} is not 'rest', a Mode or (Lbar, Tbar, c)") from None
    for name, v, axis in (("Lbar", L, atlas.Lbar), ("Tbar", T, atlas.Tbar), ("c", c, atlas.c)):
        if not (axis[0] <= v <= axis[-1]):
            raise ValueError(f"{what}: {name} = {v} is outside the atlas ({axis[0]:g} to {axis[-1]:g})")
    idx = tuple(int(np.argmin(np.abs(axis - v))) for axis, v in ((atlas.Lbar, L), (atlas.Tbar, T), (atlas.c, c)))
    if not atlas.stable[idx]:
        raise ValueError(f"{what} {atlas.point(idx)} is not stable (lambda_max = {atlas.lambda_max[idx]:.3g} 1/s)")
    if not usable[idx]:
        raise ValueError(f"{what} {atlas.point(idx)} is not feasible for the robot")
    return [int(np.ravel_multi_index(idx, atlas.shape))]


def plan(atlas, start, goal, robot, model=None, max_lambda=1.0, dc=(0.1, 0.5), cost="time", transient=2e-3, nodes=3000, neighbours=30, hold=5.0, seed=0, max_rounds=100, threads=None,
         dynamic=False, runs=20, dynamic_links=(20, 40), budget=150) -> Plan:
    """Plans a manipulation from ``start`` to ``goal`` over ``atlas`` for ``robot`` (a
    :class:`~rotchain.Manipulator`).

    ``start`` and each goal are ``(Lbar, Tbar, c)``, a :class:`Mode` (the most stable 5%,
    at least 20, of the feasible configurations of that mode are the candidates) or
    ``"rest"`` (the slowest rotation the robot can hold stably, at its smallest
    amplitude); ``goal`` may be a list, reached in order. ``model`` (default: the atlas's
    own) gives ``lambda_max`` along the edges, which must stay at or below ``max_lambda``
    (1/s). Consecutive waypoints differ in ``c`` by ``dc[0]`` to ``dc[1]``. ``cost`` is
    ``"time"`` (the time the robot takes to execute a leg quasi-statically) or
    ``"length"`` (control-space length, in chain lengths and relative speed). At most
    ``nodes`` stable feasible configurations (random, ``seed``) are joined to
    ``neighbours`` candidates each. Goals are held ``hold`` seconds. The search checks
    edges lazily for at most ``max_rounds`` rounds, on ``threads`` threads (default: all
    cores).

    Each leg is executed slowly enough to be quasi-static: the chain's lag behind the
    branch while it moves, and the free oscillation each change of the path's
    acceleration leaves behind, stay below ``transient`` (m) by the linearised dynamics
    along the branch (:func:`~rotchain.continuation.check_edges`). The air damps those
    oscillations only over hours, so they add up over the legs.

    No quasi-static leg crosses a fold, so the graph holds only the configurations in the
    start's regions of the cube between folds (:func:`~rotchain.folds.regions`), goals of a
    mode are chosen among them, and a goal with none there is cut off at once, unless
    ``dynamic``: then the plan leads the chain quasi-statically to a launch near the
    straight chain and on by a dynamic leg (:mod:`rotchain.dynamic`) that an ensemble of
    ``runs`` rod simulations at ``dynamic_links[0]`` links, and again at
    ``dynamic_links[1]``, shows settling in the goal; at most ``budget`` legs are tried.
    Dynamic planning needs an atlas of at least 20 links: fewer misjudge the small ``Tbar``
    and ``c`` where the modes change.
    """
    import networkx as nx
    from scipy.spatial import cKDTree

    if cost not in ("time", "length"):
        raise ValueError(f"cost = {cost!r} is not one of 'time', 'length'")
    lo, hi = (float(x) for x in dc)
    if not (0 <= lo < hi <= 1):
        raise ValueError(f"dc = {dc!r} must satisfy 0 <= dc[0] < dc[1] <= 1")
    if not (np.isfinite(max_lambda)):
        raise ValueError(f"max_lambda = {max_lambda} must be finite")
    if not (np.isfinite(transient) and transient > 0):
        raise ValueError(f"transient = {transient} is outside its allowed range (0, inf) m")
    nodes, neighbours, max_rounds = _count("nodes", nodes, 2), _count("neighbours", neighbours, 1), _count("max_rounds", max_rounds, 1)
    if not (np.isfinite(hold) and hold >= 0):
        raise ValueError(f"hold = {hold} is outside its allowed range [0, inf) s")
    # Over an atlas converged per point, each leg is checked with the links its two ends
    # needed; the plan's own model (its trajectory, its record) has the most links.
    per_point = getattr(atlas, "links", None) if model is None else None
    per_point = None if per_point is None else per_point.ravel()
    model = model_of(atlas) if model is None else model
    runs, budget = _count("runs", runs, 1), _count("budget", budget, 1)
    try:
        dynamic_links = tuple(_count("dynamic_links", n, 2) for n in dynamic_links)
    except TypeError:
        raise ValueError(f"dynamic_links = {dynamic_links!r} must be link counts, such as (20, 40)") from None
    # An atlas whose links were chosen per point until its verdicts settled is converged
    # wherever it says so; one at fixed links needs 20 of them.
    if dynamic and getattr(atlas, "links", None) is None and int(atlas.metadata["links"]) < 20:
        raise ValueError(f"dynamic planning needs an atlas of at least 20 links, not {atlas.metadata['links']}: fewer misjudge the stability at small Tbar and c, where the modes change")
    described = {k: atlas.metadata[k] for k in ("chain", "air", "links", "stiffness")}
    described.update(links=model.links, stiffness=model.stiffness, equilibrium=model.equilibrium_kind)
    length = float(atlas.metadata["chain"]["length"])
    usable = atlas.stable & atlas.feasible(robot)
    goals = goal if isinstance(goal, list) else [goal]
    start_nodes = _resolve(atlas, model.chain, start, usable, "start")
    # No quasi-static leg crosses a fold, so a plan stays within the start's regions of the
    # cube between folds: goals are sought there, and the graph is built there.
    region = regions(atlas, threads=threads)
    reach = usable & np.isin(region, region.ravel()[start_nodes])
    goal_nodes = []
    for k, g in enumerate(goals):
        what = f"goal {k + 1}"
        targets = _resolve(atlas, model.chain, g, usable, what)
        reachable = (reach & g.mask(atlas)).any() if isinstance(g, Mode) else reach.ravel()[targets[0]]
        if not reachable and dynamic:
            options = dict(max_lambda=max_lambda, dc=dc, cost=cost, transient=transient, nodes=nodes, neighbours=neighbours, hold=hold, seed=seed, max_rounds=max_rounds, threads=threads)
            search = dict(runs=runs, links=dynamic_links, budget=budget)
            return _with_dynamic_leg(atlas, start, goals, k, robot, model, usable, reach, targets, options, search, described)
        if not reachable:
            return Plan([], [], [], None, nx.DiGraph(), f"{what} is cut off from the start by folds: every stable feasible configuration of it lies in another region of the cube between folds (rotchain.folds.regions), and no quasi-static leg crosses a fold, whatever lambda_max it allows", described)
        goal_nodes.append(_resolve(atlas, model.chain, g, reach, what) if isinstance(g, Mode) else targets)

    rng = np.random.default_rng(seed)
    pool = np.flatnonzero(reach.ravel())
    keep = pool if pool.size <= nodes else rng.choice(pool, size=nodes, replace=False)
    chosen = np.unique(np.concatenate([keep, start_nodes, *goal_nodes]))
    L, T, C = (g.ravel()[chosen] for g in np.meshgrid(atlas.Lbar, atlas.Tbar, atlas.c, indexing="ij"))
    # Signed radii: a leg between configurations with their tops on opposite sides of the
    # axis moves the top through it.
    ctrl = np.stack([atlas.r.ravel()[chosen], atlas.omega.ravel()[chosen], atlas.h.ravel()[chosen]], axis=1)
    # Neighbourhoods in the cube scaled so that the dc window is near: c counts a quarter.
    span = lambda a: max(float(a[-1] - a[0]), 1e-12)  # noqa: E731
    coords = np.stack([L / span(atlas.Lbar), T / span(atlas.Tbar), 0.25 * C], axis=1)
    tree = cKDTree(coords)
    _, near = tree.query(coords, k=min(len(chosen), 8 * neighbours + 1))
    a_of, b_of = _candidate_edges(near.reshape(len(chosen), -1)[:, 1:], C, ctrl, robot, lo, hi, neighbours)
    # The atlas's own lambda_max along each candidate edge's straight line in the cube:
    # a guess at the check's verdict, which steers the first search away from legs that
    # will likely fail (lazy search still checks every leg it uses).
    guess = _lambda_along(atlas, np.stack([L, T, C], axis=1), a_of, b_of)
    graph = nx.DiGraph()
    graph.add_nodes_from(int(n) for n in chosen)
    omega_ref = float(np.max(atlas.omega))

    def weight(a, b, speed=np.inf, acceleration=np.inf):
        if cost == "time":
            return robot.segment_time(ctrl[a], ctrl[b], speed, acceleration)
        return float(np.linalg.norm((ctrl[b] - ctrl[a]) / np.array([length, omega_ref, length])))

    for a, b, g in zip(a_of.tolist(), b_of.tolist(), guess.tolist()):
        # Until checked, the weight is the robot's fastest time: a lower bound.
        for u, v in ((a, b), (b, a)):
            graph.add_edge(int(chosen[u]), int(chosen[v]), weight=weight(u, v), guess=g)
    index = {int(n): k for k, n in enumerate(chosen)}
    # The edge checks may leave the atlas's Tbar range, but not run off with a taut chain.
    Tbar_max = 2.0 * float(atlas.Tbar[-1])

    def config(n):
        k = index[n]
        return (float(L[k]), float(T[k]), float(C[k]))

    # One search through every goal in order: a copy of the graph per leg, and from each
    # goal candidate of leg k a free step into the copy of leg k + 1, so that the goal
    # reached first is one from which the next can be reached.
    legs = len(goal_nodes)
    search = nx.DiGraph()
    for k in range(legs):
        search.add_edges_from(((u, k), (v, k), {"weight": d["weight"] * (GUESS_PENALTY if d["guess"] > max_lambda else 1.0)}) for u, v, d in graph.edges(data=True))
    source, sink = "start", "goal"
    search.add_edges_from((source, (s, 0), {"weight": 0.0}) for s in start_nodes)
    for k, targets in enumerate(goal_nodes):
        search.add_edges_from(((g, k), (g, k + 1) if k + 1 < legs else sink, {"weight": 0.0}) for g in targets)
    failures = Counter()

    def cut_off(why):
        reached = nx.descendants(search, source)
        leg = next(k for k, targets in enumerate(goal_nodes) if not any((g, k) in reached for g in targets))
        return Plan([], [], [], None, graph, f"goal {leg + 1} is cut off from the start {why}", described)

    if not nx.has_path(search, source, sink):
        return cut_off(f"before any stability check: no chain of waypoints with {lo} < |dc| < {hi} and feasible straight control segments joins them")
    # Lazy search in two phases. First the weights stay the robot's fastest times, those
    # of legs the atlas's guess expects to fail multiplied by GUESS_PENALTY, which finds a
    # path whose legs all pass the checks in few rounds. Then checked legs weigh their
    # quasi-static times and unchecked ones their fastest times, and the search goes on
    # within max_rounds; a shortest path whose legs are all checked is then optimal, and
    # otherwise the best fully checked one is returned.
    quasi_static = {}
    found = False
    for _ in range(max_rounds):
        try:
            path = nx.shortest_path(search, source, sink, weight="weight")
        except nx.NetworkXNoPath:
            if found:
                break
            counts = ", ".join(f"{n} {why}" for why, n in failures.most_common())
            return cut_off(f"by the continuation checks: every path through the graph has a leg that fails them (legs failed: {counts})")
        hops = sorted({(u[0], v[0]) for u, v in zip(path[1:-1], path[2:-1]) if u[1] == v[1] and "valid" not in graph.edges[u[0], v[0]]})
        if not hops:
            if found:
                break
            found = True
            for u, v, d in search.edges(data=True):
                if u != source and v != sink and u[1] == v[1]:
                    d["weight"] = quasi_static.get((u[0], v[0]), graph.edges[u[0], v[0]]["weight"])
            continue
        links = [model.links if per_point is None else int(max(per_point[u], per_point[v])) for u, v in hops]
        out = _check_hops(model, links, [config(u) for u, _ in hops], [tuple(ctrl[index[v]]) for _, v in hops], Tbar_max=Tbar_max, threads=threads, give_up_above=max_lambda)
        for k, (u, v) in enumerate(hops):
            arrived = out["outcome"][k] == "reached" and np.allclose(out["end"][k], config(v), rtol=ARRIVAL_TOLERANCE, atol=ARRIVAL_TOLERANCE)
            lam = float(out["max_lambda"][k])
            # A leg given up on over max_lambda was not evaluated to its end: no gains.
            speed, acceleration = _path_limits(out, k, transient) if lam <= max_lambda else (0.0, 0.0)
            ok = arrived and lam <= max_lambda and speed > 0 and acceleration > 0
            edge = graph.edges[u, v]
            edge.update(valid=ok, max_lambda=lam, arrived=arrived, end=tuple(float(x) for x in out["end"][k]), path_limits=(float(speed), float(acceleration)))
            if ok:
                quasi_static[u, v] = weight(index[u], index[v], speed, acceleration)
                for leg in range(legs):
                    search.edges[(u, leg), (v, leg)].update(valid=True, weight=quasi_static[u, v] if found else edge["weight"])
            else:
                failures[out["outcome"][k] if out["outcome"][k] != "reached" else
                         "arrives at another configuration" if not arrived else
                         f"lambda_max > {max_lambda} 1/s" if lam > max_lambda else "not quasi-static (a singular Jacobian)"] += 1
                search.remove_edges_from(((u, leg), (v, leg)) for leg in range(legs))
    if not found:
        counts = ", ".join(f"{n} {why}" for why, n in failures.most_common())
        return Plan([], [], [], None, graph, f"no path passed the continuation checks within {max_rounds} rounds (legs failed: {counts})", described)
    checked = search.edge_subgraph((u, v) for u, v, d in search.edges(data=True) if d.get("valid") or u == source or v == sink or u[1] != v[1])
    path = nx.shortest_path(checked, source, sink, weight="weight")
    waypoints = [path[1][0]]
    goal_at, lambdas, limits = [], [], []
    for u, v in zip(path[1:-1], path[2:]):
        if v == sink or u[1] != v[1]:
            goal_at.append(len(waypoints) - 1)
        else:
            waypoints.append(v[0])
            lambdas.append(graph.edges[u[0], v[0]]["max_lambda"])
            limits.append(graph.edges[u[0], v[0]]["path_limits"])
    trajectory = None
    if len(waypoints) > 1:
        holds = np.zeros(len(waypoints))
        holds[goal_at] = hold
        trajectory = quasi_static_trajectory(model, robot, [config(n) for n in waypoints], hold=holds, path_limits=limits, Tbar_max=Tbar_max)
    return Plan([config(n) for n in waypoints], goal_at, lambdas, trajectory, graph, None, described)


def _with_dynamic_leg(atlas, start, goals, k, robot, model, usable, reach, targets, options, search, described) -> Plan:
    """The plan through goal ``k``, cut off by folds, by way of a dynamic leg: quasi-static
    legs through the goals before it to the leg's launch, the leg, and on from its goal."""
    import networkx as nx

    from . import dynamic as dyn

    g = goals[k]
    mask = usable & g.mask(atlas) if isinstance(g, Mode) else np.isin(np.arange(usable.size), targets).reshape(usable.shape)
    cache, skip, tried = {}, [], 0
    # A launch that quasi-static legs cannot reach after all is left out, and the next
    # dynamic leg tried.
    for _ in range(LAUNCH_ATTEMPTS):
        leg, n = dyn.find(atlas, model, robot, reach, mask, hold=options["hold"], seed=options["seed"], threads=options["threads"], cache=cache, skip=skip, **search)
        tried += n
        if leg is None:
            why = f"goal {k + 1} is cut off from the start by folds, and none of the {tried} dynamic legs tried settled there in {dyn.SETTLE_SHARE:.0%} of an ensemble's runs"
            return Plan([], [], [], None, nx.DiGraph(), why, described)
        before = plan(atlas, start, goals[:k] + [leg.launch], robot, model=model, **options)
        if before.found:
            break
        skip.append(leg.launch)
    else:
        return Plan([], [], [], None, nx.DiGraph(), f"goal {k + 1}: dynamic legs settle there from {len(skip)} launches, and quasi-static legs reach none of them ({before.reason})", described)
    joined = _join(before, leg, robot, options["hold"])
    if k + 1 == len(goals):
        return joined
    after = plan(atlas, leg.goal, goals[k + 1:], robot, model=model, dynamic=True, runs=search["runs"], dynamic_links=search["links"], budget=search["budget"], **options)
    if not after.found:
        return Plan([], [], [], None, after.graph, f"after the dynamic leg into goal {k + 1}, on from it: {after.reason}", described)
    return _append(joined, after)


def _join(before: Plan, leg, robot, hold) -> Plan:
    """``before`` (ending at the leg's launch, held there) followed by the dynamic leg."""
    from .dynamic import leg_trajectory

    tr, lt = before.trajectory, leg_trajectory(robot, leg.controls, hold, leg.pace)
    offset = float(tr["t"][-1])
    arrive = float(lt["waypoint_times"][-1])
    # Through the leg and its hold the plan fixes the chain's mode and shape, not its phase
    # in the robot's frame: it may whirl.
    n = lt["t"].size - 1
    extra = {
        "Lbar": np.full(n, leg.goal[0]), "Tbar": np.full(n, leg.goal[1]), "c": np.full(n, leg.goal[2]),
        "lambda_max": np.full(n, np.nan), "dynamic": np.ones(n),
    }
    trajectory = {}
    for key in ("t", "r", "omega", "h", "r_dot", "omega_dot", "h_dot"):
        trajectory[key] = np.concatenate([tr[key], lt[key][1:] + (offset if key == "t" else 0.0)])
    for key, values in extra.items():
        trajectory[key] = np.concatenate([tr.get(key, np.zeros(tr["t"].size)), values])
    trajectory["waypoint_times"] = np.append(tr["waypoint_times"], offset + arrive)
    waypoints = list(before.waypoints) + [leg.goal]
    record = {"waypoint": len(waypoints) - 1, "launch": list(leg.launch), "controls": [list(c) for c in leg.controls], "pace": leg.pace,
              "verdicts": [asdict(v) for v in leg.verdicts]}
    return Plan(waypoints, list(before.goals[:-1]) + [len(waypoints) - 1], list(before.edge_lambda) + [float("nan")], trajectory, before.graph, None, before.model, list(before.dynamic) + [record])


def _append(first: Plan, then: Plan) -> Plan:
    """``then``, which starts where ``first`` ends, after ``first``."""
    a, b = first.trajectory, then.trajectory
    offset, shift = float(a["t"][-1]), len(first.waypoints) - 1
    column = lambda d, key: d[key] if key in d else np.zeros(d["t"].size)  # noqa: E731
    trajectory = {key: np.concatenate([column(a, key), column(b, key)[1:] + (offset if key == "t" else 0.0)]) for key in set(a) | set(b) if key != "waypoint_times"}
    trajectory["waypoint_times"] = np.concatenate([a["waypoint_times"], b["waypoint_times"][1:] + offset])
    dynamic = list(first.dynamic) + [dict(d, waypoint=d["waypoint"] + shift) for d in then.dynamic]
    return Plan(list(first.waypoints) + list(then.waypoints[1:]), list(first.goals) + [g + shift for g in then.goals], list(first.edge_lambda) + list(then.edge_lambda), trajectory, first.graph, None, first.model, dynamic)


def _candidate_edges(near, C, ctrl, robot, lo, hi, neighbours, samples=16, chunk=100_000):
    """The cheaply checked candidate edges: from each node ``a`` to its first
    ``neighbours`` nearest nodes ``b`` (rows of ``near``, nearest first) with
    ``lo < |c_a - c_b| < hi`` whose straight control segment is feasible for ``robot`` at
    ``samples`` points. Returns the index arrays ``a, b``."""
    a = np.repeat(np.arange(near.shape[0]), near.shape[1])
    b = near.ravel()
    dc = np.abs(C[a] - C[b])
    ok = (lo < dc) & (dc < hi)
    a, b = a[ok], b[ok]
    s = np.linspace(0.0, 1.0, samples)[None, :, None]
    feasible = np.empty(a.size, dtype=bool)
    for k in range(0, a.size, chunk):
        seg = ctrl[a[k:k + chunk], None, :] + s * (ctrl[b[k:k + chunk]] - ctrl[a[k:k + chunk]])[:, None, :]
        feasible[k:k + chunk] = robot.feasible(seg[..., 0], seg[..., 1], seg[..., 2]).all(axis=1)
    a, b = a[feasible], b[feasible]
    # Rank within each node's candidates (a is sorted, nearest first within a node).
    start = np.searchsorted(a, a, side="left")
    keep = np.arange(a.size) - start < neighbours
    return a[keep], b[keep]


def _lambda_along(atlas, cube, a, b, samples=9):
    """The largest of the atlas's ``lambda_max``, interpolated linearly on its grid, along
    the straight lines in the cube from ``cube[a]`` to ``cube[b]``."""
    from scipy.interpolate import RegularGridInterpolator

    if a.size == 0:
        return np.zeros(0)
    axes, values = [], atlas.lambda_max
    for k, ax in enumerate((atlas.Lbar, atlas.Tbar, atlas.c)):
        # An axis of one point has nothing to interpolate along: repeat it.
        if ax.size == 1:
            ax, values = np.array([ax[0], ax[0] + 1.0]), np.concatenate([values, values], axis=k)
        axes.append(ax)
    at = RegularGridInterpolator(axes, values, bounds_error=False, fill_value=None)
    s = np.linspace(0.0, 1.0, samples)[None, :, None]
    points = cube[a, None, :] + s * (cube[b] - cube[a])[:, None, :]
    return at(points.reshape(-1, 3)).reshape(a.size, samples).max(axis=1)


def _check_hops(model, links, starts, targets, **options) -> dict:
    """:func:`~rotchain.continuation.check_edges` of the legs ``starts -> targets``, leg
    ``k`` with ``model.with_links(links[k])``: one batch per number of links, the results
    put back in the legs' order."""
    links = np.asarray(links)
    out = None
    for n in np.unique(links):
        legs = np.flatnonzero(links == n)
        part = check_edges(model if n == model.links else model.with_links(int(n)), [starts[k] for k in legs], [targets[k] for k in legs], **options)
        if out is None:
            out = {key: [None] * len(starts) for key in part}
        for key, values in part.items():
            for j, k in enumerate(legs):
                out[key][k] = values[j]
    return {key: np.asarray(v) if key != "outcome" else list(v) for key, v in out.items()}


def _path_limits(gains, k, transient):
    """The path speed (1/s) and acceleration (1/s^2) of leg ``k`` of an edge check that keep
    it quasi-static: the lag ``lag_gain ds/dt`` and the oscillations left by the four
    changes of acceleration of a bang-coast-bang profile, ``4 transient_gain d2s/dt2``,
    below ``transient``; and speed changes spread over a period of the slowest mode, as a
    quicker change kicks it like a step (measured: twice the lag, 4.1 mm for 2 mm)."""
    speed = transient / gains["lag_gain"][k]
    acceleration = min(transient / (4.0 * gains["transient_gain"][k]), speed * gains["slowest"][k] / (2.0 * np.pi))
    return float(speed), float(acceleration)


def quasi_static_trajectory(model, robot, waypoints, hold=0.0, transient=2e-3, path_limits=None, Tbar_max=42.0) -> dict:
    """The timed controls that lead the chain through the configurations ``waypoints``
    (rows ``(Lbar, Tbar, c)``) along straight control segments, each as fast as ``robot``
    allows while the chain's lag and the free oscillations it is left with stay below
    ``transient`` (m) by :func:`~rotchain.continuation.check_edges`' gains (or within
    the given ``path_limits``, one ``(speed, acceleration)`` row per leg). As
    :meth:`Manipulator.time_parameterise`, plus the planned configuration ``Lbar, Tbar,
    c`` and its ``lambda_max`` (of ``model``) at every sample, for :func:`simulate`.

    >>> from rotchain import Chain, LumpedModel, Manipulator
    >>> model = LumpedModel(Chain(), links=10)
    >>> t = quasi_static_trajectory(model, Manipulator(), [(3.0, 2.0, 0.3), (3.5, 2.2, 0.45)])
    >>> f"{t['waypoint_times'][1]:.1f} s", round(float(t["c"][-1]), 6)
    ('2.1 s', 0.45)
    """
    waypoints = [tuple(float(x) for x in w) for w in waypoints]
    configurations = [model.chain.configuration(*w) for w in waypoints]
    controls = np.array([(q.r, q.omega, q.h) for q in configurations])
    if path_limits is None:
        if not (np.isfinite(transient) and transient > 0):
            raise ValueError(f"transient = {transient} is outside its allowed range (0, inf) m")
        gains = check_edges(model, waypoints[:-1], controls[1:], Tbar_max=Tbar_max)
        path_limits = [_path_limits(gains, k, transient) for k in range(len(waypoints) - 1)]
    holds = np.broadcast_to(np.asarray(hold, dtype=np.float64), (len(waypoints),))
    trajectory = robot.time_parameterise(controls, hold=holds, path_limits=path_limits)
    trajectory.update(_along(model, waypoints, controls, holds, trajectory, Tbar_max))
    return trajectory


def _along(model, waypoints, controls, holds, trajectory, Tbar_max) -> dict:
    """The planned configuration ``Lbar, Tbar, c`` and its ``lambda_max`` at every sample
    of the trajectory: during holds the waypoint, on each leg the branch the continuation
    follows, at the point of it whose controls the robot has reached."""
    t, wt = trajectory["t"], trajectory["waypoint_times"]
    at = np.stack([trajectory["r"], trajectory["omega"], trajectory["h"]], axis=1)
    # The robot arrives at waypoint k at wt[k] and holds it; then leg k starts.
    last = np.clip(np.searchsorted(wt, t, side="right") - 1, 0, len(waypoints) - 1)
    cube = np.array(waypoints, dtype=float)[last]
    lam = np.full(len(t), np.nan)
    for k in range(len(waypoints) - 1):
        br = follow(model.chain, waypoints[k], [controls[k + 1]], model=model, Tbar_max=Tbar_max)
        lam[last == k] = br.lambda_max[0]
        lam[last == k + 1] = br.lambda_max[-1]
        on = (t > wt[k] + holds[k]) & (t < wt[k + 1])
        d = controls[k + 1] - controls[k]
        s = np.clip((at[on] - controls[k]) @ d / (d @ d), 0.0, 1.0)
        for j, name in enumerate(("Lbar", "Tbar", "c")):
            cube[on, j] = np.interp(s, br.t, getattr(br, name))
        lam[on] = np.interp(s, br.t, br.lambda_max)
    return {"Lbar": cube[:, 0], "Tbar": cube[:, 1], "c": cube[:, 2], "lambda_max": lam}
