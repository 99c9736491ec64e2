"""Whether the arm can follow a held run's corrected path: the tool point on its circle
(or along a plan's controls) plus the loop's corrections, joint by joint, against the arm's position, velocity,
acceleration and torque limits (the ``arm`` extra).

The path is exact at every frame of the loop: the circle's point, velocity and
acceleration plus ``R_z(theta)`` of the correction ``delta``, its rate and the commanded
acceleration with the turning frame's terms, and the chain's pull on the tool is that of
the configuration held.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..robot.arm.arm import Arm
from ..robot.arm.chain_pull import pull_along
from ..robot.arm.joint_trajectory import JointTrajectory, tool_joint_trajectory
from ..robot.arm.placement import best_fixed_end, plan_controls
from ..robot.end_effector import EndEffector, polar_motion

if TYPE_CHECKING:
    from ..kinematics.chain import Chain
    from ..robot.trajectory import Trajectory
    from .closed_loop import HeldRun, Holder


def corrected_path(run: HeldRun, top: ArrayLike) -> tuple[NDArray[np.float64], ...]:
    """``(t, position, velocity, acceleration)`` of the tool point (m from the fixed
    end, inertial) at the run's frames, its circle through the top ``(r, h)`` (m) with the
    corrections on it."""
    return tool_path(run.frame_t, run.omega, top, run.deviation, run.rate, run.command)


def tool_path(t: ArrayLike, omega: float, top: ArrayLike, deviation: ArrayLike, rate: ArrayLike, command: ArrayLike) -> tuple[NDArray[np.float64], ...]:
    """``(t, position, velocity, acceleration)`` of the tool point (m from the fixed end,
    inertial) turning at ``omega`` on its circle through the top ``(r, h)`` (m), with the
    correction ``deviation`` (m), its ``rate`` and its ``command`` (m/s^2), rows in the
    rotating frame, on it at the times ``t`` (s)."""
    r, h = (float(x) for x in np.asarray(top, dtype=np.float64))
    t, w = np.asarray(t, dtype=np.float64), float(omega)
    n, zero = len(t), np.zeros(len(t))
    base = polar_motion(t, w * t, np.full(n, r), np.full(n, w), np.full(n, h), zero, zero, zero)
    return corrected(base, np.full(n, w), zero, deviation, rate, command)


def corrected(base: EndEffector, omega: ArrayLike, omega_dot: ArrayLike, deviation: ArrayLike, rate: ArrayLike,
              command: ArrayLike) -> tuple[NDArray[np.float64], ...]:
    """``(t, position, velocity, acceleration)`` of the robot's own motion ``base`` with
    the correction ``deviation`` (m), its ``rate`` and its ``command`` (m/s^2), rows in
    the frame turning at ``omega`` (rad/s, accelerating at ``omega_dot``), on it."""
    theta = base["theta"]
    c, s = np.cos(theta), np.sin(theta)
    turn = np.stack([np.stack([c, -s, 0 * c], -1), np.stack([s, c, 0 * c], -1), np.stack([0 * c, 0 * c, 1 + 0 * c], -1)], axis=1)
    w, spin = (np.column_stack([0 * c, 0 * c, np.asarray(x, dtype=np.float64)]) for x in (omega, omega_dot))
    d, dd, u = (np.asarray(a, dtype=np.float64) for a in (deviation, rate, command))
    rotated = lambda v: np.einsum("kij,kj->ki", turn, v)  # noqa: E731
    relative = u + 2 * np.cross(w, dd) + np.cross(w, np.cross(w, d)) + np.cross(spin, d)
    return base["t"], base["position"] + rotated(d), base["velocity"] + rotated(dd + np.cross(w, d)), base["acceleration"] + rotated(relative)


def tracked_arm_trajectory(run: HeldRun, trajectory: Trajectory, chain: Chain, arm: Arm, fixed_end: ArrayLike | None = None) -> JointTrajectory:
    """The joint trajectory with which ``arm`` follows a tracked plan
    (:func:`~rotchain.control.tracking.track`): the plan's ``trajectory`` with the run's
    corrections on it at the loop's frames, against the pull of ``chain`` at the plan's
    configurations (its ``Lbar, Tbar, c`` columns); the chain's fixed end at ``fixed_end``
    (m, base frame; by default the placement with the largest margins over the plan)."""
    t = run.frame_t
    at = {k: np.interp(t, trajectory["t"], trajectory[k]) for k in ("r", "omega", "h", "r_dot", "omega_dot", "h_dot", "Lbar", "Tbar", "c")}
    base = polar_motion(t, np.interp(t, run.t, run.theta), *(at[k] for k in ("r", "omega", "h", "r_dot", "omega_dot", "h_dot")))
    _, position, velocity, acceleration = corrected(base, at["omega"], at["omega_dot"], run.deviation, run.rate, run.command)
    end = best_fixed_end(arm, plan_controls(trajectory["r"], trajectory["omega"], trajectory["h"])) if fixed_end is None else np.asarray(fixed_end, dtype=np.float64)
    pull = pull_along(chain, at["Lbar"], at["Tbar"], at["c"], at["r"], base["theta"])
    return tool_joint_trajectory(arm, t, position, velocity, acceleration, end, pull)


def arm_trajectory(run: HeldRun, holder: Holder, arm: Arm, fixed_end: ArrayLike | None = None) -> JointTrajectory:
    """The joint trajectory with which ``arm`` follows ``run``'s corrected path, the
    chain's fixed end at ``fixed_end`` (m, base frame; by default the placement that keeps
    the arm's circle furthest inside its limits)."""
    return _along(holder, arm, corrected_path(run, _top(holder)), fixed_end)


def circle_trajectory(holder: Holder, arm: Arm, t: ArrayLike, fixed_end: ArrayLike | None = None) -> JointTrajectory:
    """The joint trajectory with which ``arm`` turns the tool on the held configuration's
    circle alone at the times ``t`` (s), the fixed end as :func:`arm_trajectory` places it."""
    still = np.zeros((len(np.asarray(t)), 3))
    return _along(holder, arm, tool_path(t, holder.plant.omega, _top(holder), still, still, still), fixed_end)


def _top(holder: Holder) -> NDArray[np.float64]:
    """The held configuration's top ``(r, h)`` (m)."""
    return np.asarray(holder.plant.positions[-1][[0, 2]], dtype=np.float64)


def _along(holder: Holder, arm: Arm, path: tuple[NDArray[np.float64], ...], fixed_end: ArrayLike | None) -> JointTrajectory:
    """The joint trajectory along the tool ``path`` ``(t, position, velocity,
    acceleration)``, against the pull of the configuration held."""
    plant, top = holder.plant, _top(holder)
    end = best_fixed_end(arm, [(top[0], plant.omega, top[1])]) if fixed_end is None else np.asarray(fixed_end, dtype=np.float64)
    t, position, velocity, acceleration = path
    n = len(t)
    q = plant.held()
    pull = pull_along(plant.model.chain, np.full(n, q[0]), np.full(n, q[1]), np.full(n, q[2]), np.full(n, top[0]), plant.omega * t)
    return tool_joint_trajectory(arm, t, position, velocity, acceleration, end, pull)
