"""Manipulation planning over the stability atlas (MODEL.md section 5, the paper's rules).

Nodes are stable configurations of the atlas whose controls the robot can hold. A directed
edge ``i -> j`` is a straight segment in control space that meets the paper's three
conditions: ``dc[0] < |c_i - c_j| < dc[1]``; every control on the segment is feasible; and
the branch the chain follows from ``i`` along it keeps ``lambda_max <= max_lambda`` and
arrives at ``j`` itself, not at another configuration with ``j``'s controls. The first two
are cheap and are checked for every candidate edge. The third needs a continuation with
eigenvalues along it, so it is checked lazily, as lazy PRM does (Bohlin & Kavraki, ICRA
2000): search the cheap graph, check the edges of the path found in one parallel batch,
drop those that fail, search again.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .chain import Chain, _count
from .continuation import check_edges
from .stability import Air, LumpedModel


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


def segment_time(a, b, rates, accelerations) -> float:
    """Time-optimal rest-to-rest time of the straight control segment ``a -> b`` under box
    limits on the control rates and accelerations: along the segment, the path speed is at
    most ``min_k rates_k / |b_k - a_k|`` and its acceleration ``min_k acc_k / |b_k - a_k|``,
    so the profile is bang-(coast)-bang. This is what toppra finds for a straight segment."""
    d = np.abs(np.asarray(b, float) - np.asarray(a, float))
    if not np.any(d > 0):
        return 0.0
    with np.errstate(divide="ignore"):
        v = np.min(np.where(d > 0, np.asarray(rates) / d, np.inf))
        acc = np.min(np.where(d > 0, np.asarray(accelerations) / d, np.inf))
    return 2.0 * np.sqrt(1.0 / acc) if v * v / acc >= 1.0 else 1.0 / v + v / acc


def model_of(source) -> LumpedModel:
    """The lumped model an atlas (or a plan) was made with, from its metadata."""
    m = source.metadata if hasattr(source, "metadata") else source
    ch = m["chain"]
    chain = Chain(ch["length"], ch["density"], ch["diameter"], ch["g"], ch["fixed_end"])
    air = None if m["air"] is None else Air(**m["air"])
    return LumpedModel(chain, links=m["links"], stiffness=m["stiffness"], air=air, equilibrium=m.get("equilibrium", "drag-free"))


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
        The timed controls ``t, r, omega, h`` (and their rates) that execute the plan.
    graph : networkx.DiGraph or None
        The search graph; its edges carry ``weight`` and, once checked, ``valid`` and
        ``max_lambda``.
    reason : str or None
        Why there is no plan (which condition cut the start off from a goal); None when
        there is one.
    model : dict
        The chain and lumped model the plan was made for (as in an atlas's metadata).
    """

    waypoints: list
    goals: list
    edge_lambda: list
    trajectory: dict | None
    graph: object
    reason: str | None = None
    model: dict | None = None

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
            "format_version": 1,
            "waypoints": [list(map(float, w)) for w in self.waypoints],
            "goals": [int(g) for g in self.goals],
            "edge_lambda": [float(x) for x in self.edge_lambda],
            "trajectory": None if self.trajectory is None else {k: np.asarray(v).tolist() for k, v in self.trajectory.items()},
            "reason": self.reason,
            "model": self.model,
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
        if not isinstance(doc, dict) or doc.get("format") != "rotchain-plan" or doc.get("format_version") != 1:
            raise ValueError(f"{str(path)!r} is not a rotchain plan of format version 1")
        traj = None if doc["trajectory"] is None else {k: np.asarray(v) for k, v in doc["trajectory"].items()}
        return cls([tuple(w) for w in doc["waypoints"]], doc["goals"], doc["edge_lambda"], traj, None, doc["reason"], doc.get("model"))


def _resolve(atlas, spec, usable, what):
    """Grid indices (flat) of a start or goal specification among the usable nodes."""
    if isinstance(spec, str):
        if spec != "rest":
            raise ValueError(f"{what} = {spec!r}: a string {what} must be 'rest'")
        # The smallest-amplitude configuration the robot can hold: least |r|, then most h.
        score = np.where(usable, np.abs(atlas.r) - 1e-9 * atlas.h, np.inf).ravel()
        best = int(np.argmin(score))
        if not np.isfinite(score[best]):
            raise ValueError(f"{what}: no stable feasible configuration in the atlas")
        return [best]
    if isinstance(spec, Mode):
        score = np.where(usable & spec.mask(atlas), atlas.lambda_max, np.inf).ravel()
        order = np.argsort(score, kind="stable")
        best = [int(i) for i in order[:5] if np.isfinite(score[i])]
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


def plan(atlas, start, goal, robot, model=None, max_lambda=1.0, dc=(0.1, 0.5), cost="time", nodes=3000, neighbours=10, hold=5.0, seed=0, max_rounds=200, threads=None) -> Plan:
    """Plans a manipulation from ``start`` to ``goal`` over ``atlas`` for ``robot`` (a
    :class:`~rotchain.Manipulator`).

    ``start`` and each goal are ``(Lbar, Tbar, c)``, a :class:`Mode` (the most stable
    feasible configurations of that mode are the candidates) or ``"rest"`` (the
    smallest-amplitude feasible one); ``goal`` may be a list, reached in order. ``model``
    (default: the atlas's own) gives ``lambda_max`` along the edges, which must stay at or
    below ``max_lambda`` (1/s). Consecutive waypoints differ in ``c`` by ``dc[0]`` to
    ``dc[1]``. ``cost`` is ``"time"`` (the robot's execution time of each segment) or
    ``"length"`` (control-space length, in chain lengths and relative speed). At most
    ``nodes`` stable feasible configurations (random, ``seed``) are joined to ``neighbours``
    candidates each. Goals are held ``hold`` seconds. The edge checks run on ``threads``
    threads (default: all cores).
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
    nodes, neighbours, max_rounds = _count("nodes", nodes, 2), _count("neighbours", neighbours, 1), _count("max_rounds", max_rounds, 1)
    if not (np.isfinite(hold) and hold >= 0):
        raise ValueError(f"hold = {hold} is outside its allowed range [0, inf) s")
    model = model_of(atlas) if model is None else model
    described = {k: atlas.metadata[k] for k in ("chain", "air", "links", "stiffness")}
    described.update(links=model.links, equilibrium=model.equilibrium_kind)
    length = float(atlas.metadata["chain"]["length"])
    usable = atlas.stable & atlas.feasible(robot)
    goals = goal if isinstance(goal, list) else [goal]
    start_nodes = _resolve(atlas, start, usable, "start")
    goal_nodes = [_resolve(atlas, g, usable, f"goal {k + 1}") for k, g in enumerate(goals)]

    rng = np.random.default_rng(seed)
    pool = np.flatnonzero(usable.ravel())
    keep = pool if pool.size <= nodes else rng.choice(pool, size=nodes, replace=False)
    chosen = np.unique(np.concatenate([keep, start_nodes, *goal_nodes]))
    L, T, C = (g.ravel()[chosen] for g in np.meshgrid(atlas.Lbar, atlas.Tbar, atlas.c, indexing="ij"))
    ctrl = np.stack([np.abs(atlas.r.ravel()[chosen]), atlas.omega.ravel()[chosen], atlas.h.ravel()[chosen]], axis=1)
    # Neighbourhoods in the cube scaled so that the dc window is near: c counts a quarter.
    span = lambda a: max(float(a[-1] - a[0]), 1e-12)  # noqa: E731
    coords = np.stack([L / span(atlas.Lbar), T / span(atlas.Tbar), 0.25 * C], axis=1)
    tree = cKDTree(coords)
    _, near = tree.query(coords, k=min(len(chosen), 8 * neighbours + 1))
    graph = nx.DiGraph()
    graph.add_nodes_from(int(n) for n in chosen)
    omega_ref = float(np.max(atlas.omega))
    samples = np.linspace(0.0, 1.0, 16)
    for a in range(len(chosen)):
        picked = 0
        for b in np.atleast_1d(near[a])[1:]:
            if picked == neighbours:
                break
            if not (lo < abs(C[a] - C[b]) < hi):
                continue
            seg = ctrl[a][None, :] + samples[:, None] * (ctrl[b] - ctrl[a])[None, :]
            if not robot.feasible(seg[:, 0], seg[:, 1], seg[:, 2]).all():
                continue
            if cost == "time":
                w = segment_time(ctrl[a], ctrl[b], robot.rates, robot.accelerations)
            else:
                d = (ctrl[b] - ctrl[a]) / np.array([length, omega_ref, length])
                w = float(np.linalg.norm(d))
            for u, v in ((a, b), (b, a)):
                graph.add_edge(int(chosen[u]), int(chosen[v]), weight=w)
            picked += 1
    index = {int(n): k for k, n in enumerate(chosen)}

    def config(n):
        k = index[n]
        return (float(L[k]), float(T[k]), float(C[k]))

    waypoints, goal_at, lambdas = [], [], []
    current = start_nodes
    for leg, targets in enumerate(goal_nodes):
        sink = ("goal", leg)
        graph.add_node(sink)
        for g in targets:
            graph.add_edge(g, sink, weight=0.0, valid=True)
        source = ("start", leg)
        graph.add_node(source)
        for s in current:
            graph.add_edge(source, s, weight=0.0, valid=True)
        if not nx.has_path(graph, source, sink):
            reason = (f"goal {leg + 1} is cut off from the start before any stability check: no chain of "
                      f"waypoints with {lo} < |dc| < {hi} and feasible straight control segments joins them")
            return Plan([config(n) for n in waypoints], goal_at, lambdas, None, graph, reason, described)
        path = None
        for _ in range(max_rounds):
            try:
                path = nx.shortest_path(graph, source, sink, weight="weight")
            except nx.NetworkXNoPath:
                path = None
                break
            hops = [(u, v) for u, v in zip(path[1:-2], path[2:-1]) if "valid" not in graph.edges[u, v]]
            if not hops:
                break
            out = check_edges(model, [config(u) for u, _ in hops], [tuple(ctrl[index[v]]) for _, v in hops], threads=threads)
            for (u, v), outcome, end, lam in zip(hops, out["outcome"], out["end"], out["max_lambda"]):
                arrived = outcome == "reached" and np.allclose(end, config(v), rtol=1e-6, atol=1e-9)
                ok = arrived and lam <= max_lambda
                graph.edges[u, v].update(valid=ok, max_lambda=float(lam), arrived=arrived)
                if not ok:
                    graph.remove_edge(u, v)
        checked = path is not None and all(
            graph.has_edge(u, v) and graph.edges[u, v].get("valid") for u, v in zip(path[1:-2], path[2:-1])
        )
        graph.remove_node(source)
        graph.remove_node(sink)
        if not checked:
            reason = (
                f"goal {leg + 1} is cut off from the start by the continuation checks: every path through the "
                f"graph has a leg whose branch exceeds lambda_max = {max_lambda} 1/s or jumps to another configuration"
                if path is None
                else f"goal {leg + 1}: no path passed the continuation checks within {max_rounds} rounds"
            )
            return Plan([config(n) for n in waypoints], goal_at, lambdas, None, graph, reason, described)
        nodes_on = path[1:-1]
        if not waypoints:
            waypoints.append(nodes_on[0])
        for u, v in zip(nodes_on[:-1], nodes_on[1:]):
            waypoints.append(v)
            lambdas.append(graph.edges[u, v]["max_lambda"])
        goal_at.append(len(waypoints) - 1)
        current = [nodes_on[-1]]
    controls = np.array([ctrl[index[n]] for n in waypoints])
    holds = np.zeros(len(waypoints))
    holds[goal_at] = hold
    trajectory = robot.time_parameterise(controls, hold=holds) if len(waypoints) > 1 else None
    return Plan([config(n) for n in waypoints], goal_at, lambdas, trajectory, graph, None, described)
