"""The loop closed in MuJoCo (the ``mujoco`` extra) on the same signals as in rotchain's
simulator (:mod:`.closed_loop`): the markers seen at every frame in the robot's frame
with seeded noise, the command acting a latency later and held for a period, the robot's
mocap body moved off its own path by the correction. A hold closes one loop on a circle
(:func:`hold_in_mujoco`); a plan made with feedback closes its gain schedule's loops in
turn along its trajectory (:func:`track_in_mujoco`), as :func:`~.tracking.track` does.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _core
from .._checks import count, non_negative, positive
from ..lumped.friction import JointFriction
from ..robot.end_effector import trajectory_columns
from ..robot.trajectory import Trajectory
from ..simulation.mujoco_engine import ROBOT_MASS, TIMESTEP, driven
from .closed_loop import ACCELERATION, LOST, HeldRun, Holder, pushed_start, setting
from .feedback import Loop
from .kalman import TOP_NOISE
from .sampled import Sampling
from .schedule import GainSchedule
from .sensing import Markers, on_links
from .tracking import tracked_setting


def _turn(theta: float) -> NDArray[np.float64]:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class RobotPath:
    """The robot's own motion at every step ``k`` (time ``k dt``): the top's inertial
    position and velocity ``(steps + 1, 3)``, the angle turned and the rotation speed."""

    top: NDArray[np.float64]
    velocity: NDArray[np.float64]
    theta: NDArray[np.float64]
    omega: NDArray[np.float64]

    @classmethod
    def circle(cls, top: NDArray[np.float64], omega: float, steps: int, dt: float) -> RobotPath:
        """The top at ``(r, h)`` turning at ``omega``."""
        theta = np.asarray(omega * dt * np.arange(steps + 1), dtype=np.float64)
        ring = np.stack([top[0] * np.cos(theta), top[0] * np.sin(theta), np.full(steps + 1, top[1])], axis=1)
        velocity = np.stack([-omega * ring[:, 1], omega * ring[:, 0], np.zeros(steps + 1)], axis=1)
        return cls(ring, velocity, theta, np.full(steps + 1, float(omega)))

    @classmethod
    def following(cls, trajectory: Trajectory, steps: int, dt: float) -> RobotPath:
        """The top along ``trajectory`` (held at its last controls beyond its end)."""
        times = np.ascontiguousarray(np.arange(steps + 1, dtype=np.float64) * dt)
        top, velocity, theta = _core.sample_trajectory(trajectory_columns(trajectory), times)
        return cls(top, velocity, theta, np.interp(times, trajectory["t"], trajectory["omega"]))


class Controllers:
    """Discrete controllers ``(A, B, C, D)`` in turn, controller ``k`` from ``starts[k]``
    (s), its state carried into the next by ``transfers[k]``; the markers' steady
    positions ``reference`` ``(samples, markers, 3)`` at ``reference_t``, linear between
    samples and held beyond them, as the core runs a schedule."""

    def __init__(self, systems: Sequence[tuple[NDArray[np.float64], ...]], starts: ArrayLike, transfers: Sequence[NDArray[np.float64]],
                 reference_t: NDArray[np.float64], reference: NDArray[np.float64]) -> None:
        self.systems, self.starts, self.transfers = list(systems), np.asarray(starts, dtype=np.float64), list(transfers)
        self.reference_t, self.reference = np.asarray(reference_t, dtype=np.float64), np.asarray(reference, dtype=np.float64)
        self.active = 0
        self.xi = np.zeros(self.systems[0][0].shape[0])

    @classmethod
    def holding(cls, holder: Holder, reference: NDArray[np.float64]) -> Controllers:
        """One controller for good, against one reference."""
        return cls([holder.system], [0.0], [], np.zeros(1), reference[None])

    @classmethod
    def of(cls, schedule: GainSchedule, scale: float = 1.0) -> Controllers:
        """A gain schedule's controllers, its reference scaled by a drawn chain's length."""
        return cls(schedule.systems, schedule.starts, schedule.transfers, schedule.reference_t, schedule.reference * scale)

    def reference_at(self, t: float) -> NDArray[np.float64]:
        ts = self.reference_t
        k = int(np.searchsorted(ts, t, side="right"))
        if k == 0 or k == len(ts):
            return self.reference[max(k - 1, 0)]
        f = (t - ts[k - 1]) / (ts[k] - ts[k - 1])
        return self.reference[k - 1] * (1.0 - f) + self.reference[k] * f

    def command(self, t: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
        """The command of the controller acting at ``t`` on the frame ``y``."""
        while self.active + 1 < len(self.starts) and self.starts[self.active + 1] <= t + 1e-12:
            self.xi = self.transfers[self.active] @ self.xi
            self.active += 1
        A, B, C, D = self.systems[self.active]
        u = C @ self.xi + D @ y
        self.xi = A @ self.xi + B @ y
        return np.asarray(u, dtype=np.float64)


class CorrectedTop:
    """The robot on its path plus the loop's correction, step by step; it runs the
    controllers at every frame from the first's start and records what they did."""

    def __init__(self, controllers: Controllers, sampling: Sampling, markers: Markers, path: RobotPath, dt: float, seed: int, acceleration: float, lost: float) -> None:
        self.controllers, self.markers, self.path, self.dt = controllers, markers, path, dt
        self.every = max(1, int(round(sampling.period / dt)))
        self.latency, self.limit, self.lost_at = sampling.latency, acceleration, lost
        self.rng = np.random.default_rng(seed)
        self.pending: deque[tuple[float, NDArray[np.float64]]] = deque()
        # The correction: from t0, delta and its rate, at a constant acceleration.
        self.piece = (0.0, np.zeros(3), np.zeros(3), np.zeros(3))
        self.frames: dict[str, list[NDArray[np.float64]]] = {"t": [], "deviation": [], "rate": [], "command": []}
        self.saturated: float | None = None
        self.lost: float | None = None

    def correction(self, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        t0, d, v, a = self.piece
        s = t - t0
        return d + v * s + 0.5 * a * s * s, v + a * s

    def frame(self, k: int, nodes: NDArray[np.float64]) -> None:
        """Sees the chain at step ``k``, commands, and schedules the command."""
        t, markers = k * self.dt, self.markers
        seen = on_links(markers.positions, nodes) @ _turn(self.path.theta[k])  # rows: R(-theta) p
        deviation = seen - self.controllers.reference_at(t)
        if self.lost is None and np.linalg.norm(deviation, axis=1).max() > self.lost_at:
            self.lost = t
        delta, rate = self.correction(t)
        y = np.concatenate([(deviation + markers.noise * self.rng.standard_normal(deviation.shape)).ravel(), delta + TOP_NOISE * self.rng.standard_normal(3)])
        u = self.controllers.command(t, y)
        size = float(np.linalg.norm(u))
        if size > self.limit:
            self.saturated = t if self.saturated is None else self.saturated
            u = u * (self.limit / size)
        for key, value in (("t", np.array(t)), ("deviation", delta), ("rate", rate), ("command", u)):
            self.frames[key].append(value)
        self.pending.append((t + self.latency, u))

    def inertial(self, k: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The top's position and velocity at step ``k`` in the inertial frame."""
        p = self.path
        k = min(k, len(p.theta) - 1)
        delta, rate = self.correction(k * self.dt)
        r, w = _turn(p.theta[k]), np.array([0.0, 0.0, p.omega[k]])
        return p.top[k] + r @ delta, p.velocity[k] + r @ (rate + np.cross(w, delta))

    def __call__(self, k: int, nodes: Callable[[], NDArray[np.float64]]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        t = k * self.dt
        if k % self.every == 0 and t >= self.controllers.starts[0] - 1e-9:
            self.frame(k, nodes())
        while self.pending and self.pending[0][0] <= t + 1e-9:
            _, a = self.pending.popleft()
            delta, rate = self.correction(t)
            self.piece = (t, delta, rate, a)
        position, velocity = self.inertial(k)
        _, after = self.inertial(k + 1)
        return position, velocity, ROBOT_MASS * (after - velocity) / self.dt

    def run(self, t: NDArray[np.float64], positions: NDArray[np.float64], omega: float, steady: NDArray[np.float64]) -> HeldRun:
        """The held run of the simulation's frames at ``t`` (the angle turned read off the
        robot's path), its ``steady`` shape at rotation speed ``omega``."""
        f = {key: np.array(value) for key, value in self.frames.items()}
        theta = np.interp(t, self.dt * np.arange(len(self.path.theta)), self.path.theta)
        return HeldRun(t, theta, positions, f["t"], f["deviation"], f["rate"], f["command"], omega, steady, self.saturated, self.lost, np.array(self.markers.positions))


def _steps(duration: float, output_dt: float, timestep: float) -> tuple[int, int, float]:
    dt = positive("timestep", timestep)
    return int(np.ceil(duration / dt - 1e-9)), max(1, int(round(positive("output_dt", output_dt) / dt))), dt


def hold_in_mujoco(loop: Loop | Holder, duration: float = 10.0, *, start: float = 1e-3, output_dt: float = 0.02, seed: int = 0,
                   acceleration: float = ACCELERATION, lost: float = LOST, friction: JointFriction | None = None,
                   timestep: float = TIMESTEP) -> HeldRun:
    """Simulates ``duration`` s of MuJoCo's capsule chain of the loop's design model, held
    by ``loop`` from a start ``start`` m along its growing mode, as
    :func:`~rotchain.control.closed_loop.hold` does in rotchain."""
    holder = Holder.of(loop)
    steps, every, dt = _steps(positive("duration", duration), output_dt, timestep)
    simulated, steady, top, reference = setting(holder, None, None, "rods")
    x0, v0 = pushed_start(holder, simulated.links, steady, start)
    omega = holder.plant.omega
    robot = CorrectedTop(Controllers.holding(holder, reference), holder.sampling, holder.markers, RobotPath.circle(top, omega, steps, dt), dt, seed,
                         positive("acceleration", acceleration, infinite=True), positive("lost", lost))
    positions, _, _ = driven(simulated, x0, v0, robot, steps, dt, every, friction)
    return robot.run(np.arange(0, steps + 1, every, dtype=np.float64) * dt, np.array(positions), omega, steady)


def track_in_mujoco(schedule: GainSchedule, trajectory: Trajectory, *, hold: float = 0.0, start: Sequence[float] | None = None, links: int | None = None,
                    output_dt: float = 0.02, seed: int = 0, acceleration: float = ACCELERATION, lost: float = LOST, friction: JointFriction | None = None,
                    timestep: float = TIMESTEP) -> HeldRun:
    """Simulates ``trajectory`` and ``hold`` s more in MuJoCo's capsule chain of the
    schedule's model at ``links`` links (by default its own), from the steady shape at
    ``start`` (by default the schedule's first configuration), with ``friction`` between
    the links (by default the model's), the schedule's loops closed in turn: the same run
    as :func:`~rotchain.control.tracking.track`, judged the same way
    (:func:`~rotchain.control.tracking.settled`)."""
    links = None if links is None else count("links", links, 2)
    simulated, controls, x0, v0, steady, scale = tracked_setting(schedule, trajectory, None, links, start)
    steps, every, dt = _steps(float(trajectory["t"][-1]) + non_negative("hold", hold), output_dt, timestep)
    robot = CorrectedTop(Controllers.of(schedule, scale), schedule.sampling, schedule.markers, RobotPath.following(controls, steps, dt), dt, seed,
                         positive("acceleration", acceleration, infinite=True), positive("lost", lost))
    positions, _, _ = driven(simulated, x0, v0, robot, steps, dt, every, friction)
    return robot.run(np.arange(0, steps + 1, every, dtype=np.float64) * dt, np.array(positions), float(controls["omega"][-1]), steady)
