"""Walks through the cube with the robot watching the chain: a path of straight segments
in ``(Lbar, Tbar, c)``, not in the controls, sampled as densely as the chain's steady
shape changes along it, timed by how fast that shape may move, and executed with its
samples held by loops (``docs/planning.md``).

In the cube a path goes on through a fold of the control map, where the controls turn
back, and through shapes the chain cannot hold alone: the loop holds them. The shapes
are those of the loops' model (its lumped equilibria); consecutive samples differ by at
most ``step`` in any node's position, and the shape moves at most ``speed`` (m/s) with
``acceleration`` (m/s^2), the controls within the robot's rates and accelerations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks import non_negative, positive
from ..control.schedule import OMEGA_STEP, STEP
from ..kinematics.chain import Chain
from ..lumped.model import LumpedModel
from ..robot.manipulator import Manipulator
from ..robot.trajectory import Trajectory

#: The fastest (m/s) and the largest acceleration (m/s^2) of any node of the steady shape
#: along a walk, unless a call says otherwise.
SPEED, ACCELERATION = 5e-3, 5e-3
#: The most samples one segment may take: more, and its shape jumps (the model's
#: equilibrium changes branch between neighbouring configurations).
MOST_SAMPLES = 2048


@dataclass(frozen=True)
class Walk:
    """A sampled walk: ``configurations`` (rows ``(Lbar, Tbar, c)``), the steady
    ``shapes`` there (``(samples, N+1, 3)``, m, rotating frame), the signed ``controls``
    ``(r, omega, h)``, and ``corners``, the indices of the segments' ends."""

    configurations: NDArray[np.float64]
    shapes: NDArray[np.float64]
    controls: NDArray[np.float64]
    corners: list[int]

    def moves(self) -> NDArray[np.float64]:
        """Each step's largest node move (m)."""
        return np.linalg.norm(np.diff(self.shapes, axis=0), axis=-1).max(axis=1)

    def refined(self, model: LumpedModel, steps: NDArray[np.int64]) -> Walk:
        """The walk with a sample at the middle of each of ``steps`` (their indices), in the
        cube on its straight segment; a ValueError where one has no steady shape."""
        middle = 0.5 * (self.configurations[steps] + self.configurations[steps + 1])
        shapes, controls = _checked_shapes(model, middle)
        position = np.concatenate([np.arange(len(self.configurations)), steps + 0.5])
        order = np.argsort(position, kind="stable")
        corners = [int(np.searchsorted(position[order], k)) for k in self.corners]
        return Walk(np.vstack([self.configurations, middle])[order], np.concatenate([self.shapes, shapes])[order],
                    np.vstack([self.controls, controls])[order], corners)


def sample_walk(model: LumpedModel, waypoints: ArrayLike, step: float = STEP) -> Walk:
    """The straight segments in the cube between consecutive ``waypoints``, each bisected
    until no node moves more than ``step`` (m) and the rotation speed changes by at most
    :data:`OMEGA_STEP` between samples; a ValueError where a segment would need more than
    :data:`MOST_SAMPLES`."""
    step = positive("step", step)
    ends = np.asarray(waypoints, dtype=np.float64)
    if ends.ndim != 2 or ends.shape[1] != 3 or len(ends) < 2:
        raise ValueError(f"waypoints must be at least two rows (Lbar, Tbar, c), not of shape {ends.shape}")
    parts, corners = [], [0]
    for k, (a, b) in enumerate(zip(ends[:-1], ends[1:])):
        f, shapes, controls = _fractions(model, a, b, step)
        # Each segment after the first starts where the one before it ended.
        first = 0 if k == 0 else 1
        parts.append((a + f[first:, None] * (b - a), shapes[first:], controls[first:]))
        corners.append(corners[-1] + len(f) - 1)
    q, shapes, controls = (np.concatenate([part[j] for part in parts]) for j in range(3))
    return Walk(q, shapes, controls, corners)


def _fractions(model: LumpedModel, a: NDArray[np.float64], b: NDArray[np.float64], step: float) -> tuple[NDArray[np.float64], ...]:
    """Fractions of the segment from ``a`` to ``b`` at which consecutive shapes differ by
    at most ``step`` and the rotation speeds by :data:`OMEGA_STEP`, with the shapes and
    controls there; each round computes the shapes at the new midpoints only. A step still too long once its interval is
    narrower than ``1 / MOST_SAMPLES`` is a jump, not a fast change."""
    f = np.array([0.0, 1.0])
    shapes, controls = _checked_shapes(model, a + f[:, None] * (b - a))
    while True:
        moves = np.linalg.norm(np.diff(shapes, axis=0), axis=-1).max(axis=1)
        speeds = np.abs(np.diff(np.log(controls[:, 1])))
        long = (moves > step) | (speeds > OMEGA_STEP)
        if not long.any():
            return f, shapes, controls
        narrow = long & (np.diff(f) < 1.0 / MOST_SAMPLES)
        if narrow.any() or len(f) > MOST_SAMPLES:
            k = int(np.flatnonzero(narrow)[0]) if narrow.any() else int(np.argmax(moves))
            raise ValueError(f"the steady shape jumps {1e3 * moves[k]:.1f} mm (rotation speed {speeds[k]:.1%}) between {a + f[k] * (b - a)} and its neighbour "
                             f"on the way to {b}: no {MOST_SAMPLES} samples bring the steps below {1e3 * step:g} mm and {OMEGA_STEP:.0%}")
        split = np.flatnonzero(long)
        middle = 0.5 * (f[split] + f[split + 1])
        new_shapes, new_controls = _checked_shapes(model, a + middle[:, None] * (b - a))
        order = np.argsort(np.concatenate([f, middle]), kind="stable")
        f = np.concatenate([f, middle])[order]
        shapes, controls = np.concatenate([shapes, new_shapes])[order], np.concatenate([controls, new_controls])[order]


def _checked_shapes(model: LumpedModel, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The shapes and controls at the configurations ``q``; a ValueError where one is
    missing."""
    shapes, controls = model.shapes_at_controls(q)
    missing = np.isnan(shapes).any(axis=(1, 2)) | np.isnan(controls).any(axis=1)
    if missing.any():
        raise ValueError(f"no steady shape or controls at {q[missing][0]}: the model's equilibrium or the shooting does not converge there")
    return shapes, controls


def walk_times(walk: Walk, robot: Manipulator, speed: float = SPEED, acceleration: float = ACCELERATION) -> NDArray[np.float64]:
    """The time (s) at each sample of ``walk``, from rest to rest: each step no faster
    than the shape's ``speed`` and the robot's rates allow, speeding up and slowing down
    within ``acceleration`` and the robot's accelerations (a forward and a backward pass
    over the path, as time-optimal path parameterisation does)."""
    speed, acceleration = positive("speed", speed), positive("acceleration", acceleration)
    d = np.maximum(walk.moves(), 1e-12)
    dc = np.abs(np.diff(walk.controls, axis=0))
    with np.errstate(divide="ignore"):
        v_cap = np.minimum(speed, np.min(np.asarray(robot.rates) * d[:, None] / dc, axis=1))
        a_cap = np.minimum(acceleration, np.min(np.asarray(robot.accelerations) * d[:, None] / dc, axis=1))
    v = np.zeros(len(d) + 1)
    v[1:-1] = np.minimum(v_cap[:-1], v_cap[1:])
    for k in range(len(d)):
        v[k + 1] = min(v[k + 1], np.sqrt(v[k] ** 2 + 2 * a_cap[k] * d[k]))
    for k in range(len(d) - 1, -1, -1):
        v[k] = min(v[k], np.sqrt(v[k + 1] ** 2 + 2 * a_cap[k] * d[k]))
    ends = v[:-1] + v[1:]
    # A step between two rests (a walk of one step) speeds up over its first half.
    with np.errstate(divide="ignore"):
        dt = np.where(ends > 0, 2 * d / ends, 2 * np.sqrt(d / a_cap))
    return np.concatenate([[0.0], np.cumsum(dt)])


def walk_trajectory(walk: Walk, chain: Chain, times: NDArray[np.float64], hold: float = 0.0, dt: float = 0.01) -> Trajectory:
    """The robot's timed controls along ``walk`` at ``times``, every ``dt`` s, held
    ``hold`` s at its end (sampled every ``dt`` s there too), with the planned configuration ``Lbar, Tbar, c`` as columns:
    between samples the configuration moves along its straight segment, and the controls
    are ``chain``'s own there (no interpolation of the controls, which would take the
    top beyond the chain's reach near the straight chain)."""
    hold, dt = non_negative("hold", hold), positive("dt", dt)
    end = times[-1] + hold
    # Sampled through the hold too, so that the arm's joints are reckoned along it.
    t = np.union1d(np.arange(0.0, end, dt), np.append(times, end))
    q = np.column_stack([np.interp(t, times, walk.configurations[:, k]) for k in range(3)])
    f = chain.forward(q[:, 0], q[:, 1], q[:, 2])
    return Trajectory(t, f["r"], f["omega"], f["h"], waypoint_times=times[walk.corners], Lbar=q[:, 0], Tbar=q[:, 1], c=q[:, 2])
