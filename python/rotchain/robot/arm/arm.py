"""A robot arm from its description: its kinematics and dynamics on Pinocchio (the
``arm`` extra), its tool, and its limits of position, velocity, acceleration and torque.

The arm's tool point sits at the offset ``tool`` (m) in the tip frame (the flange); the
kinematics are those of that point, its velocities and accelerations in the base frame.
Limits that a description does not publish are parameters: joint accelerations, taken by
default as each joint's velocity limit reached in ``ramp`` seconds, and torques.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..._checks import optional, positive
from .description import VS060_TIP, vs060_urdf

if TYPE_CHECKING:
    from types import ModuleType

#: The default ramp (s): each joint's acceleration limit is its velocity limit over this
#: time, a tenth of a second to full speed. No acceleration of the VS-060 is published and
#: this is a round figure, not a measured one: it bounds the VS-060's tool on a circle to
#: about 7 m/s^2 of centripetal acceleration, a little above the paper's estimate of 5 to
#: 6 m/s^2 for its arm (which a ramp of 0.13 s gives); docs/arm.md shows the envelope at
#: other ramps.
RAMP = 0.1

#: The VS-060's default torque limits (N m): the ranges of the torque actuators of the
#: paper's first author's simulation of the arm (80 N m on joints 1 to 5, 12 N m on the
#: wrist's last joint); no datasheet gives them.
VS060_TORQUES = (80.0, 80.0, 80.0, 80.0, 80.0, 12.0)

#: The default tool offset in the flange frame (m): a short holder along the flange's axis.
TOOL = (0.0, 0.0, 0.05)


def pinocchio() -> ModuleType:
    """The ``pinocchio`` module, or an ImportError naming the extra that installs it."""
    return optional("pinocchio", "rotchain.Arm needs Pinocchio", "arm")


def _limits(name: str, values: ArrayLike, n: int) -> NDArray[np.float64]:
    """``n`` positive finite limits (one number: the same for every joint), or a ValueError."""
    v = np.broadcast_to(np.asarray(values, dtype=np.float64), (n,)).copy() if np.ndim(values) == 0 else np.asarray(values, dtype=np.float64)
    if v.shape != (n,) or not np.all(np.isfinite(v) & (v > 0)):
        raise ValueError(f"{name} = {np.asarray(values).tolist()!r} must be {n} limits in (0, inf)")
    return v


def _model(pin: Any, urdf: str, source: str) -> Any:
    try:
        return pin.buildModelFromXML(urdf)
    except (RuntimeError, ValueError) as e:
        raise ValueError(f"{source} is not a URDF robot description: {str(e).splitlines()[0] if str(e) else e!r}") from None


class Arm:
    """A serial arm of revolute joints, from its URDF text ``urdf``, whose tool point is at
    ``tool`` (m) in the frame ``tip``.

    ``acceleration_limits`` (rad/s^2; default: the velocity limits over ``ramp`` s) and
    ``torque_limits`` (N m; default: the URDF's efforts) are one number for every joint or
    one per joint. Positions (rad) and velocities (rad/s) are limited as the URDF says.

    >>> arm = Arm.vs060()
    >>> arm.joint_names[0], arm.dof, np.round(arm.flange_position(np.zeros(6)), 3).tolist()
    ('joint_1', 6, [-0.01, 0.0, 1.02])
    """

    def __init__(self, urdf: str, tip: str, tool: Sequence[float] = TOOL, acceleration_limits: ArrayLike | None = None,
                 torque_limits: ArrayLike | None = None, ramp: float = RAMP, source: str = "the description") -> None:
        pin = pinocchio()
        self.urdf, self.tip = urdf, tip
        self._pin = pin
        self._model = _model(pin, urdf, source)
        if not self._model.existFrame(tip):
            frames = [f.name for f in self._model.frames][1:]
            raise ValueError(f"tip = {tip!r} is not a frame of {source}; it has {frames}")
        self.tool = np.asarray(tool, dtype=np.float64)
        if self.tool.shape != (3,) or not np.all(np.isfinite(self.tool)):
            raise ValueError(f"tool = {tool!r} must be a finite offset (x, y, z) in m")
        flange = self._model.getFrameId(tip)
        frame = self._model.frames[flange]
        placement = frame.placement * pin.SE3(np.eye(3), self.tool)
        self._frame = self._model.addFrame(pin.Frame("rotchain_tool", frame.parentJoint, flange, placement, pin.FrameType.OP_FRAME))
        self._flange = flange
        self._data = self._model.createData()
        m = self._model
        self.joint_names = tuple(str(m.names[i]) for i in range(1, m.njoints))
        self.lower = np.array(m.lowerPositionLimit, dtype=np.float64)
        self.upper = np.array(m.upperPositionLimit, dtype=np.float64)
        self.velocity_limits = _limits("velocity limits (from the URDF)", np.array(m.velocityLimit), self.dof)
        self.ramp = positive("ramp", ramp)
        self.acceleration_limits = _limits("acceleration_limits", self.velocity_limits / self.ramp if acceleration_limits is None else acceleration_limits, self.dof)
        self.torque_limits = _limits("torque_limits", np.array(m.effortLimit) if torque_limits is None else torque_limits, self.dof)

    @classmethod
    def from_urdf(cls, path: str | os.PathLike[str], tip: str, **options: Any) -> Arm:
        """The arm described by the URDF file at ``path``, its tool on the frame ``tip``
        (further options as :class:`Arm` takes them)."""
        pinocchio()
        if not os.path.isfile(path):
            raise ValueError(f"URDF file {str(path)!r} does not exist")
        with open(path) as fh:
            text = fh.read()
        return cls(text, tip, source=f"{str(path)!r}", **options)

    @classmethod
    def vs060(cls, tool: Sequence[float] = TOOL, ramp: float = RAMP, acceleration_limits: ArrayLike | None = None,
              torque_limits: ArrayLike = VS060_TORQUES) -> Arm:
        """The paper's Denso VS-060 (:func:`~rotchain.robot.arm.description.vs060_urdf`), its
        tool on the flange, with the default limits of :data:`RAMP` and :data:`VS060_TORQUES`."""
        return cls(vs060_urdf(), VS060_TIP, tool=tool, acceleration_limits=acceleration_limits, torque_limits=torque_limits,
                   ramp=ramp, source="the VS-060 description")

    def __repr__(self) -> str:
        return f"Arm({self.name!r}: {self.dof} joints, tip {self.tip!r}, tool {self.tool.tolist()} m, ramp {self.ramp:g} s)"

    @property
    def name(self) -> str:
        """The robot's name in its description."""
        return str(self._model.name)

    @property
    def dof(self) -> int:
        """The number of joints."""
        return int(self._model.nq)

    def _kinematics(self, q: NDArray[np.float64]) -> None:
        self._pin.forwardKinematics(self._model, self._data, q)
        self._pin.updateFramePlacements(self._model, self._data)

    def flange_position(self, q: ArrayLike) -> NDArray[np.float64]:
        """The tip frame's origin (m, base frame) at joint positions ``q`` (rad)."""
        self._kinematics(np.asarray(q, dtype=np.float64))
        return np.array(self._data.oMf[self._flange].translation)

    def tool_pose(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The tool point (m) and the tool frame's rotation (3 x 3, the tip frame's) in the
        base frame at joint positions ``q`` (rad)."""
        self._kinematics(np.asarray(q, dtype=np.float64))
        pose = self._data.oMf[self._frame]
        return np.array(pose.translation), np.array(pose.rotation)

    def joint_origins(self, q: ArrayLike) -> NDArray[np.float64]:
        """The base's origin, each joint's and the tool point (rows, m, base frame) at
        joint positions ``q`` (rad): the arm drawn as a line through its joints.

        >>> Arm.vs060().joint_origins(np.zeros(6)).shape
        (8, 3)
        """
        self._kinematics(np.asarray(q, dtype=np.float64))
        joints = [np.array(self._data.oMi[i].translation) for i in range(1, self._model.njoints)]
        return np.vstack([np.zeros(3), *joints, np.array(self._data.oMf[self._frame].translation)])

    def pose_error(self, q: ArrayLike, position: ArrayLike, rotation: ArrayLike) -> NDArray[np.float64]:
        """The tool's pose error at ``q``: the position error (m) and the rotation vector
        (rad, base frame) that would take the tool frame to ``position`` and ``rotation``."""
        p, R = self.tool_pose(q)
        w = self._pin.log3(np.asarray(rotation, dtype=np.float64) @ R.T)
        return np.concatenate([np.asarray(position, dtype=np.float64) - p, np.asarray(w, dtype=np.float64)])

    def jacobian(self, q: ArrayLike) -> NDArray[np.float64]:
        """The tool's Jacobian (6 x dof) at ``q``: rows the tool point's velocity (m/s) and
        the tool's angular velocity (rad/s) in the base frame, per joint velocity (rad/s)."""
        q = np.asarray(q, dtype=np.float64)
        J = self._pin.computeFrameJacobian(self._model, self._data, q, self._frame, self._pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return np.array(J)

    def wrist_angle(self, q: ArrayLike) -> float:
        """How far the wrist is from its singular pose at ``q`` (rad, 0 to pi/2): the angle
        between the axes of the last joint and the third from last, which a roll-pitch-roll
        wrist (the VS-060's joints 4, 5, 6) lines up there, losing a direction of the
        tool's motion; the VS-060's ``|joint 5|``. Without such a wrist, pi/2.

        >>> round(Arm.vs060().wrist_angle([0.0, 0.5, 1.0, 0.3, -0.2, 0.1]), 12)
        0.2
        """
        if self.dof < 3:
            return 0.5 * np.pi
        J = self.jacobian(q)
        a, b = J[3:, -3], J[3:, -1]
        lengths = float(np.linalg.norm(a) * np.linalg.norm(b))
        if lengths < 1e-12:
            return 0.5 * np.pi
        return float(np.arcsin(min(float(np.linalg.norm(np.cross(a, b))) / lengths, 1.0)))

    def drift(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
        """The tool point's acceleration (m/s^2) and the tool's angular acceleration
        (rad/s^2) at ``q``, ``qd`` with no joint acceleration: the term ``dJ/dt qd``."""
        pin = self._pin
        q, qd = np.asarray(q, dtype=np.float64), np.asarray(qd, dtype=np.float64)
        pin.forwardKinematics(self._model, self._data, q, qd, np.zeros(self.dof))
        pin.updateFramePlacements(self._model, self._data)
        a = pin.getFrameClassicalAcceleration(self._model, self._data, self._frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return np.concatenate([np.array(a.linear), np.array(a.angular)])

    def torques(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, force: ArrayLike = (0.0, 0.0, 0.0)) -> NDArray[np.float64]:
        """The joint torques (N m) that move the arm at ``q``, ``qd``, ``qdd`` (rad, rad/s,
        rad/s^2) against gravity while a ``force`` (N, base frame) pulls on the tool point:
        inverse dynamics (recursive Newton-Euler) less the force's work through the Jacobian."""
        q = np.asarray(q, dtype=np.float64)
        tau = np.array(self._pin.rnea(self._model, self._data, q, np.asarray(qd, dtype=np.float64), np.asarray(qdd, dtype=np.float64)))
        return tau - self.jacobian(q)[:3].T @ np.asarray(force, dtype=np.float64)

    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]:
        """The joint-space mass matrix (kg m^2) at ``q``."""
        M = np.array(self._pin.crba(self._model, self._data, np.asarray(q, dtype=np.float64)))
        return np.triu(M) + np.triu(M, 1).T

    def shoulder(self) -> NDArray[np.float64]:
        """The origin of the second joint in the base frame (m): the centre of the arm's reach."""
        self._kinematics(np.zeros(self.dof))
        return np.array(self._data.oMi[min(2, self.dof)].translation)

    def reach(self) -> float:
        """The farthest the tool point gets from :meth:`shoulder` (m): the arm stretched
        out, every joint origin and the tool in a line, an upper bound."""
        m = self._model
        self._kinematics(np.zeros(self.dof))
        origins = [np.array(self._data.oMi[i].translation) for i in range(min(2, self.dof), m.njoints)]
        origins.append(np.array(self._data.oMf[self._frame].translation))
        return float(sum(np.linalg.norm(b - a) for a, b in zip(origins[:-1], origins[1:])))
