"""A joint trajectory in the forms robots take: JSON with the field names of ROS's
``trajectory_msgs/JointTrajectory`` (``joint_names``, ``points``, each with
``positions``, ``velocities``, ``accelerations``, ``effort`` and ``time_from_start`` in
seconds), with the chain's ``fixed_end`` (m, the arm's base frame) and the ``tool``
offset (m, flange frame) beside them; and the same as CSV, a row per sample, its
placement in comment lines above the header. Both read back.
"""

from __future__ import annotations

import csv
import json
import os
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from .joint_trajectory import JointTrajectory

#: The columns of each joint in the CSV, after ``time_from_start``, by their JSON field.
_FIELDS = (("positions", "position"), ("velocities", "velocity"), ("accelerations", "acceleration"), ("effort", "effort"))


class Exported(NamedTuple):
    """A joint trajectory as read back: ``joint_names``, the times ``t`` (s), ``positions``
    (rad), ``velocities`` (rad/s), ``accelerations`` (rad/s^2), ``effort`` (N m), rows per
    sample, and ``fixed_end``, ``tool`` (m)."""

    joint_names: tuple[str, ...]
    t: NDArray[np.float64]
    positions: NDArray[np.float64]
    velocities: NDArray[np.float64]
    accelerations: NDArray[np.float64]
    effort: NDArray[np.float64]
    fixed_end: NDArray[np.float64]
    tool: NDArray[np.float64]


def _columns(jt: JointTrajectory) -> dict[str, NDArray[np.float64]]:
    return {"positions": jt.positions, "velocities": jt.velocities, "accelerations": jt.accelerations, "effort": jt.torques}


def write_json(jt: JointTrajectory, path: str | os.PathLike[str]) -> None:
    """Writes ``jt`` as a ROS JointTrajectory in JSON, with its ``fixed_end`` and ``tool``."""
    cols = _columns(jt)
    points = [{**{k: v[i].tolist() for k, v in cols.items()}, "time_from_start": float(jt.t[i])} for i in range(len(jt.t))]
    doc = {"joint_names": list(jt.joint_names), "points": points, "fixed_end": jt.fixed_end.tolist(), "tool": jt.tool.tolist()}
    with open(path, "w") as fh:
        json.dump(doc, fh)


def write_csv(jt: JointTrajectory, path: str | os.PathLike[str]) -> None:
    """Writes ``jt`` as CSV: ``time_from_start`` and, per joint, its position, velocity,
    acceleration and effort (``joint_1.position``, ...), the placement in ``#`` lines."""
    cols = _columns(jt)
    header = ["time_from_start"] + [f"{name}.{label}" for _, label in _FIELDS for name in jt.joint_names]
    table = np.column_stack([jt.t] + [cols[field] for field, _ in _FIELDS])
    with open(path, "w", newline="") as fh:
        fh.write(f"# fixed_end (m, base frame): {' '.join(repr(float(x)) for x in jt.fixed_end)}\n")
        fh.write(f"# tool (m, flange frame): {' '.join(repr(float(x)) for x in jt.tool)}\n")
        writer = csv.writer(fh)
        writer.writerow(header)
        writer.writerows([[repr(float(x)) for x in row] for row in table])


def _read_csv(path: str | os.PathLike[str]) -> Exported:
    with open(path) as fh:
        lines = fh.read().splitlines()
    meta = {line[2:].split(" (")[0]: np.array([float(x) for x in line.split(":", 1)[1].split()]) for line in lines if line.startswith("# ")}
    rows = list(csv.reader(line for line in lines if not line.startswith("#")))
    header, table = rows[0], np.array(rows[1:], dtype=np.float64)
    names = tuple(h.rsplit(".", 1)[0] for h in header[1:] if h.endswith(".position"))
    n = len(names)
    parts = [table[:, 1 + k * n : 1 + (k + 1) * n] for k in range(len(_FIELDS))]
    positions, velocities, accelerations, effort = parts
    return Exported(names, table[:, 0], positions, velocities, accelerations, effort, meta["fixed_end"], meta["tool"])


def joint_trajectory_of(doc: dict[str, Any]) -> Exported:
    """The joint trajectory of a file's parsed JSON ``doc`` (:func:`write_json`)."""
    points = doc["points"]
    parts = [np.array([p[field] for p in points], dtype=np.float64) for field, _ in _FIELDS]
    t = np.array([p["time_from_start"] for p in points], dtype=np.float64)
    positions, velocities, accelerations, effort = parts
    return Exported(tuple(doc["joint_names"]), t, positions, velocities, accelerations, effort,
                    np.array(doc["fixed_end"], dtype=np.float64), np.array(doc["tool"], dtype=np.float64))


def read_joint_trajectory(path: str | os.PathLike[str]) -> Exported:
    """A joint trajectory written by :func:`write_json` or :func:`write_csv` (by the file's
    suffix, ``.json`` or ``.csv``)."""
    suffix = os.path.splitext(str(path))[1].lower()
    if suffix == ".csv":
        return _read_csv(path)
    if suffix != ".json":
        raise ValueError(f"{str(path)!r} must end in .json or .csv")
    with open(path) as fh:
        return joint_trajectory_of(json.load(fh))
