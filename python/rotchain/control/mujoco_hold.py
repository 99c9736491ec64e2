"""The same loop closed in MuJoCo (the ``mujoco`` extra): its capsule chain held by the
controller and estimator of a :class:`~rotchain.control.feedback.Loop` on the same
signals as in rotchain's simulator (:mod:`.closed_loop`): the markers seen at every frame
in the robot's frame with seeded noise, the command acting a latency later and held for a
period, the robot's mocap body moved off its circle by the correction.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from .._checks import positive
from ..lumped.friction import JointFriction
from ..simulation.mujoco_engine import ROBOT_MASS, TIMESTEP, driven
from .closed_loop import ACCELERATION, LOST, HeldRun, Holder, pushed_start, setting
from .feedback import Loop
from .kalman import TOP_NOISE
from .sensing import on_links


def _turn(theta: float) -> NDArray[np.float64]:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class CorrectedTop:
    """The robot on its circle plus the loop's correction, step by step; it runs the
    controller at every frame and records what it did."""

    def __init__(self, holder: Holder, top: NDArray[np.float64], reference: NDArray[np.float64], dt: float, seed: int, acceleration: float, lost: float) -> None:
        sampling = holder.sampling
        self.markers, self.top, self.reference, self.dt = holder.markers, top, reference, dt
        self.omega = holder.plant.omega
        self.A, self.B, self.C, self.D = holder.system
        self.xi = np.zeros(self.A.shape[0])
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

    def frame(self, t: float, nodes: NDArray[np.float64]) -> None:
        """Sees the chain at ``t``, commands, and schedules the command."""
        markers = self.markers
        seen = on_links(markers.positions, nodes) @ _turn(self.omega * t)  # rows: R(-theta) p
        deviation = seen - self.reference
        if self.lost is None and np.linalg.norm(deviation, axis=1).max() > self.lost_at:
            self.lost = t
        delta, rate = self.correction(t)
        y = np.concatenate([(deviation + markers.noise * self.rng.standard_normal(deviation.shape)).ravel(), delta + TOP_NOISE * self.rng.standard_normal(3)])
        u = self.C @ self.xi + self.D @ y
        self.xi = self.A @ self.xi + self.B @ y
        size = float(np.linalg.norm(u))
        if size > self.limit:
            self.saturated = t if self.saturated is None else self.saturated
            u = u * (self.limit / size)
        for key, value in (("t", np.array(t)), ("deviation", delta), ("rate", rate), ("command", u)):
            self.frames[key].append(value)
        self.pending.append((t + self.latency, u))

    def inertial(self, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The top's position and velocity at ``t`` in the inertial frame."""
        delta, rate = self.correction(t)
        w, r = np.array([0.0, 0.0, self.omega]), _turn(self.omega * t)
        circle = r @ np.array([self.top[0], 0.0, self.top[1]])
        return circle + r @ delta, np.cross(w, circle) + r @ (rate + np.cross(w, delta))

    def __call__(self, k: int, nodes: Callable[[], NDArray[np.float64]]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        t = k * self.dt
        if k % self.every == 0:
            self.frame(t, nodes())
        while self.pending and self.pending[0][0] <= t + 1e-9:
            _, a = self.pending.popleft()
            delta, rate = self.correction(t)
            self.piece = (t, delta, rate, a)
        position, velocity = self.inertial(t)
        _, after = self.inertial(t + self.dt)
        return position, velocity, ROBOT_MASS * (after - velocity) / self.dt


def hold_in_mujoco(loop: Loop | Holder, duration: float = 10.0, *, start: float = 1e-3, output_dt: float = 0.02, seed: int = 0,
                   acceleration: float = ACCELERATION, lost: float = LOST, friction: JointFriction | None = None,
                   timestep: float = TIMESTEP) -> HeldRun:
    """Simulates ``duration`` s of MuJoCo's capsule chain of the loop's design model, held
    by ``loop`` from a start ``start`` m along its growing mode, as
    :func:`~rotchain.control.closed_loop.hold` does in rotchain."""
    duration, dt = positive("duration", duration), positive("timestep", timestep)
    holder = Holder.of(loop)
    simulated, steady, top, reference = setting(holder, None, None, "rods")
    x0, v0 = pushed_start(holder, simulated.links, steady, start)
    omega = holder.plant.omega
    robot = CorrectedTop(holder, top, reference, dt, seed, positive("acceleration", acceleration, infinite=True), positive("lost", lost))
    steps, every = int(np.ceil(duration / dt - 1e-9)), max(1, int(round(positive("output_dt", output_dt) / dt)))
    positions, _, _ = driven(simulated, x0, v0, robot, steps, dt, every, friction)
    t = np.arange(0, steps + 1, every, dtype=np.float64) * dt
    f = {key: np.array(value) for key, value in robot.frames.items()}
    return HeldRun(t, omega * t, np.array(positions), f["t"], f["deviation"], f["rate"], f["command"], omega, steady, robot.saturated, robot.lost)
