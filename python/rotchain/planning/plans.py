"""A manipulation plan: the waypoints the robot leads the chain through, the timed controls
that do it, the dynamic legs among them, the model it was made for, and its JSON file."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, TypedDict

import numpy as np

from ..simulation.trajectory import Trajectory

if TYPE_CHECKING:
    import networkx as nx
    from typing_extensions import NotRequired

#: The version of the plan files written. Version 3 records the whole model
#: (:meth:`~rotchain.LumpedModel.to_metadata`), its link masses and eigensolver included;
#: versions 1 and 2 are read too, version 1 having no dynamic legs.
FORMAT_VERSION = 3

#: The versions of the plan files read.
READABLE = (1, 2, 3)


class VerdictRecord(TypedDict):
    """An ensemble's verdict on a dynamic leg, as a plan records it
    (:class:`rotchain.planning.dynamic_legs.Verdict`)."""

    success: float
    distance: float
    runs: int
    links: int
    #: Absent from plan files of earlier versions.
    held: NotRequired[float]


class DynamicRecord(TypedDict):
    """A dynamic leg as a plan records it (see :attr:`Plan.dynamic`)."""

    waypoint: int
    launch: list[float]
    controls: list[list[float]]
    pace: float
    verdicts: list[VerdictRecord]


def waypoint_names(n: int) -> list[str]:
    """The names of a plan's ``n`` waypoints, as its tables and figures letter them: A, B,
    ..., Z, then their numbers.

    >>> waypoint_names(3), waypoint_names(28)[-2:]
    (['A', 'B', 'C'], ['26', '27'])
    """
    return [chr(ord("A") + k) if k < 26 else str(k) for k in range(n)]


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
    trajectory : Trajectory or None
        The timed controls ``t, r, omega, h`` (and their rates) that execute the plan,
        ``r`` signed in the start configuration's plane: where it changes sign, the robot
        takes the top through the axis. Its further columns are the planned configuration
        ``Lbar, Tbar, c`` and its ``lambda_max`` at every sample and, with dynamic legs,
        ``dynamic``: 1 on them and their holds, 0 elsewhere. A mapping of the columns given
        here is taken as :meth:`Trajectory.of <rotchain.Trajectory.of>` takes it.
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
        The chain and lumped model the plan was made for, as
        :meth:`~rotchain.LumpedModel.to_metadata` records it and
        :meth:`~rotchain.LumpedModel.from_metadata` rebuilds it. A plan file of format 1 or
        2 lacks the link masses and the eigensolver, which rebuild as the defaults.
    dynamic : list of dict
        The dynamic legs (:mod:`rotchain.planning.dynamic_legs`): for each, ``waypoint`` (the index of
        the waypoint it ends at), ``controls`` (the signed controls it passes through),
        ``pace`` (how many times slower than the robot's limits it runs) and ``verdicts``
        (``success``, ``distance`` in goal radii, ``runs``, ``links`` of each ensemble that
        judged it). The trajectory's ``dynamic`` column is 1 on them and
        their holds.
    """

    waypoints: list[tuple[float, float, float]]
    goals: list[int]
    edge_lambda: list[float]
    trajectory: Trajectory | None
    graph: nx.DiGraph | None
    reason: str | None = None
    model: Mapping[str, Any] | None = None
    dynamic: list[DynamicRecord] = field(default_factory=list)

    def __post_init__(self) -> None:
        if self.trajectory is not None:
            self.trajectory = Trajectory.of(self.trajectory)

    @classmethod
    def failed(cls, reason: str, model: Mapping[str, Any] | None, graph: nx.DiGraph | None = None) -> Plan:
        """No plan: ``reason`` says why; ``graph`` is the search graph, when one was built."""
        import networkx as nx

        return cls([], [], [], None, nx.DiGraph() if graph is None else graph, reason, model)

    @property
    def found(self) -> bool:
        """Whether a plan exists."""
        return self.reason is None

    @property
    def duration(self) -> float:
        """Time the robot takes to execute the plan (s), holds included."""
        return float(self.trajectory["t"][-1]) if self.trajectory is not None else float("nan")

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the plan (without its search graph) to a JSON file."""
        doc = {
            "format": "rotchain-plan",
            "format_version": FORMAT_VERSION,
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
    def load(cls, path: str | os.PathLike[str]) -> Plan:
        """Reads a plan written by :meth:`save`."""
        try:
            with open(path) as fh:
                doc = json.load(fh)
        except (OSError, ValueError) as e:
            raise ValueError(f"{str(path)!r} is not a readable plan: {e}") from None
        if not isinstance(doc, dict) or doc.get("format") != "rotchain-plan" or doc.get("format_version") not in READABLE:
            raise ValueError(f"{str(path)!r} is not a rotchain plan of format version {', '.join(map(str, READABLE[:-1]))} or {READABLE[-1]}")
        traj = None if doc["trajectory"] is None else Trajectory.of(doc["trajectory"])
        return cls([tuple(w) for w in doc["waypoints"]], doc["goals"], doc["edge_lambda"], traj, None, doc["reason"], doc.get("model"), doc.get("dynamic", []))
