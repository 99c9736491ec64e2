"""A manipulation plan: the waypoints the robot leads the chain through, the timed controls
that do it, the dynamic legs among them, the model it was made for, and its JSON file."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, TypedDict

import numpy as np

from ..control.schedule import GainSchedule
from ..kinematics.chain import Chain
from ..robot.arm.joint_trajectory import JointTrajectory, joint_trajectory
from ..robot.arm.placement import best_fixed_end, plan_controls
from ..robot.trajectory import Trajectory
from ..simulation.holds import Hold, goal_holds

if TYPE_CHECKING:
    import networkx as nx
    from numpy.typing import ArrayLike

    from ..robot.arm.arm import Arm
    from typing_extensions import NotRequired

#: The version of the plan files written. Version 5 may hold a gain schedule (``feedback``,
#: :class:`~rotchain.control.schedule.GainSchedule`); version 4 names the legs' largest ``lambda_max``
#: ``leg_lambda`` (``edge_lambda`` before); version 3 records the whole model
#: (:meth:`~rotchain.LumpedModel.to_metadata`), its link masses and eigensolver included;
#: versions 1 to 3 are read too, version 1 having no dynamic legs.
FORMAT_VERSION = 5

#: The versions of the plan files read.
READABLE = (1, 2, 3, 4, 5)


class VerdictRecord(TypedDict):
    """An ensemble's verdict on a dynamic leg, as a plan records it
    (:class:`rotchain.simulation.verdicts.Verdict`)."""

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
    leg_lambda : list of float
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
    feedback : dict or None
        For a plan made with the robot watching the chain
        (:func:`~rotchain.planning.feedback_planner.plan_with_feedback`), its gain schedule's
        record (:meth:`~rotchain.control.schedule.GainSchedule.to_record`, read back by
        :meth:`gain_schedule`) with ``legs``, each leg's kind; None for an open-loop plan.
    """

    waypoints: list[tuple[float, float, float]]
    goals: list[int]
    leg_lambda: list[float]
    trajectory: Trajectory | None
    graph: nx.DiGraph | None
    reason: str | None = None
    model: Mapping[str, Any] | None = None
    dynamic: list[DynamicRecord] = field(default_factory=list)
    feedback: dict[str, Any] | None = None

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
            "leg_lambda": [float(x) for x in self.leg_lambda],
            "trajectory": None if self.trajectory is None else {k: np.asarray(v).tolist() for k, v in self.trajectory.items()},
            "reason": self.reason,
            "model": self.model,
            "dynamic": self.dynamic,
            "feedback": self.feedback,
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
        return cls.from_document(doc, str(path))

    @classmethod
    def from_document(cls, doc: Any, source: str) -> Plan:
        """The plan of a plan file's parsed JSON ``doc``, read from ``source`` (named in
        the errors)."""
        if not isinstance(doc, dict) or doc.get("format") != "rotchain-plan" or doc.get("format_version") not in READABLE:
            raise ValueError(f"{source!r} is not a rotchain plan of format version {', '.join(map(str, READABLE[:-1]))} or {READABLE[-1]}")
        traj = None if doc["trajectory"] is None else Trajectory.of(doc["trajectory"])
        # Files of formats 1 to 3 call the legs' largest lambda_max "edge_lambda".
        leg_lambda = doc["leg_lambda" if doc["format_version"] >= 4 else "edge_lambda"]
        plan = cls([tuple(w) for w in doc["waypoints"]], doc["goals"], leg_lambda, traj, None, doc["reason"], doc.get("model"), doc.get("dynamic", []), doc.get("feedback"))
        if plan.feedback is not None:
            plan.gain_schedule()
        return plan

    def gain_schedule(self) -> GainSchedule:
        """The loops that hold the chain along a plan made with feedback, checked against
        the plan's chain; a ValueError for an open-loop plan or a schedule that does not
        fit (:meth:`GainSchedule.from_record <rotchain.control.schedule.GainSchedule.from_record>`)."""
        if self.feedback is None:
            raise ValueError("the plan is open loop: it has no gain schedule")
        schedule = GainSchedule.from_record(self.feedback, self.model)
        if self.trajectory is not None and len(schedule.starts) and schedule.reference_t[-1] > self.trajectory["t"][-1] + 1e-9:
            raise ValueError(f"the gain schedule runs to {schedule.reference_t[-1]:.3f} s, beyond the plan's trajectory ({self.trajectory['t'][-1]:.3f} s)")
        return schedule

    def checked_legs(self) -> tuple[int, int]:
        """How many of the search graph's candidate legs the planner checked by continuation
        (those whose edges carry ``valid``), and how many candidates there were; a
        ValueError for a plan without its graph (one read from its file).

        >>> import networkx as nx
        >>> graph = nx.DiGraph([(0, 1), (1, 2), (0, 2)])
        >>> graph.edges[0, 1]["valid"] = True
        >>> Plan([], [], [], None, graph, reason="no goal").checked_legs()
        (1, 3)
        """
        if self.graph is None:
            raise ValueError("the plan keeps no search graph: a plan read from its file has none")
        checked = sum(1 for _, _, d in self.graph.edges(data=True) if "valid" in d)
        return checked, int(self.graph.number_of_edges())

    def holds(self, end: float | None = None) -> list[Hold]:
        """The holds at the plan's goals, each from when the robot reaches the goal until
        it moves on, the last until ``end`` (s; by default the end of the plan's
        trajectory, which a run of the plan may outlast), each with the goal's
        configuration (:func:`rotchain.simulation.holds.goal_holds`). A plan without a
        trajectory has none.

        >>> import rotchain
        >>> model = rotchain.LumpedModel(rotchain.Chain(), links=10)
        >>> waypoints = [(3.0, 2.0, 0.3), (3.5, 2.2, 0.45)]
        >>> tr = rotchain.quasi_static_trajectory(model, rotchain.Manipulator(), waypoints, hold=[0.0, 5.0])
        >>> [(h.label, round(h.end - h.start, 2)) for h in rotchain.Plan(waypoints, [1], [0.0], tr, None).holds()]
        [('goal at t = 2.1 s', 5.0)]
        """
        if self.trajectory is None:
            return []
        return goal_holds(self.trajectory, self.goals, [self.waypoints[k] for k in self.goals], end)

    def joint_trajectory(self, arm: Arm, fixed_end: ArrayLike | None = None) -> JointTrajectory:
        """The plan executed joint by joint by ``arm`` (:func:`rotchain.robot.arm.joint_trajectory`),
        the chain's pull from the plan's chain, its fixed end at ``fixed_end`` (m; by
        default the placement that leaves the arm the largest margins over the plan's
        controls, :func:`~rotchain.robot.arm.placement.best_fixed_end`)."""
        if not self.found or self.trajectory is None or self.model is None:
            raise ValueError("the plan holds no executable trajectory")
        t = self.trajectory
        end = best_fixed_end(arm, plan_controls(t["r"], t["omega"], t["h"])) if fixed_end is None else fixed_end
        return joint_trajectory(arm, t, end, Chain(**self.model["chain"]))
