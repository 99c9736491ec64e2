"""The arm driving the chain in MuJoCo (the ``mujoco`` and ``arm`` extras): the arm
compiled from its URDF (its links' simple shapes, contacts off), its joints following a
joint trajectory through position actuators, the chain of rigid capsules
(:func:`~rotchain.simulation.mujoco_engine.chain_body`) from its fixed end up to the tool,
its top tied to the tool point by a free pivot (MuJoCo's ``connect``: the chain's top
turns freely on the tool).

Each joint's actuator pulls it towards the trajectory's position with a stiffness ``kp``
(N m/rad) and damps it with ``kv`` (N m s/rad); the trajectory's torques (the arm's own
inverse dynamics with the chain's pull) and ``kv`` times its velocities are fed forward,
so that the actuators act on the tracking error alone. By default the gains put each joint
at a natural frequency of ``bandwidth`` rad/s, critically damped, on the diagonal of the
arm's mass matrix at the start. The air on the chain is rotchain's own, as in the MuJoCo
engine.
"""

from __future__ import annotations

import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks import optional
from .._core import ConvergenceError
from ..kinematics.configuration import Configuration
from .mujoco_engine import GRIP, TIMESTEP, Capsules, chain_body, joint_state
from .start_state import start_state
from ..robot.trajectory import Trajectory
from ..lumped.friction import JointFriction
from ..lumped.model import LumpedModel
from ..robot.arm.arm import Arm
from ..robot.arm.joint_trajectory import JointTrajectory

#: The default natural frequency of the joints' position control (rad/s): well above the
#: chain's rotation, well below the step's limit.
BANDWIDTH = 300.0


def _mujoco() -> Any:
    return optional("mujoco", "the arm in MuJoCo needs MuJoCo", "mujoco")


@dataclass(frozen=True, eq=False)
class ArmRun:
    """A run of the arm and the chain: at the times ``t`` (s), the chain's nodes
    ``positions`` (frames, nodes, xyz; m, from its fixed end), the arm's ``joints`` (rad),
    the ``tool`` point (m, base frame) and its ``tool_error``, its distance from the
    planned tool point (m)."""

    t: NDArray[np.float64]
    positions: NDArray[np.float64]
    joints: NDArray[np.float64]
    tool: NDArray[np.float64]
    tool_error: NDArray[np.float64]


def gains(arm: Arm, q: ArrayLike, bandwidth: float = BANDWIDTH) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Position gains ``kp`` (N m/rad) and ``kv`` (N m s/rad) that put each joint at the
    natural frequency ``bandwidth`` (rad/s), critically damped, with its inertia the
    diagonal of the mass matrix at ``q``."""
    inertia = np.diag(arm.mass_matrix(q))
    return inertia * bandwidth**2, 2.0 * inertia * bandwidth


def arm_mjcf(arm: Arm, model: LumpedModel, fixed_end: ArrayLike, kp: ArrayLike, kv: ArrayLike, timestep: float = TIMESTEP,
             friction: JointFriction | None = None) -> str:
    """The MJCF document of the arm (compiled by MuJoCo from its URDF) with position
    actuators of gains ``kp``, ``kv`` (one per joint), a site ``grip`` at its tool point and
    the chain of ``model`` hung from ``fixed_end`` (m, base frame) up to it, with
    ``friction`` between its links integrated as the MuJoCo engine does."""
    mujoco = _mujoco()
    compiled = mujoco.MjModel.from_xml_string(arm.urdf)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "arm.xml")
        mujoco.mj_saveLastXML(path, compiled)
        root = ET.parse(path).getroot()
    sigma = -1.0 if model.chain.fixed_end == "top" else 1.0
    for tag in ("option", "actuator", "equality"):
        for old in root.findall(tag):
            root.remove(old)
    option = ET.Element("option", timestep=repr(float(timestep)), integrator="RK4" if friction is None else "implicit", gravity=f"0 0 {-sigma * model.chain.g!r}")
    ET.SubElement(option, "flag", contact="disable", energy="enable")
    root.insert(0, option)
    # The description's efforts become actuator force ranges; the servos' feedforward
    # carries their damping's share, so the arm's torque limits are checked in its
    # margins instead.
    for joint in root.iter("joint"):
        joint.attrib.pop("actuatorfrcrange", None)
    flange = next(b for b in root.iter("body") if b.get("name") == arm.tip)
    ET.SubElement(flange, "site", name="grip", pos=" ".join(repr(float(x)) for x in arm.tool), size="0.004")
    world = root.find("worldbody")
    assert world is not None  # every compiled model has one
    world.append(ET.fromstring(chain_body(model, friction=friction, origin=np.asarray(fixed_end, dtype=np.float64).tolist())))
    actuators = ET.SubElement(root, "actuator")
    for name, p, v in zip(arm.joint_names, np.asarray(kp, dtype=np.float64), np.asarray(kv, dtype=np.float64)):
        ET.SubElement(actuators, "position", name=f"{name}_servo", joint=name, kp=repr(float(p)), kv=repr(float(v)))
    equality = ET.SubElement(root, "equality")
    ET.SubElement(equality, "connect", site1="tip", site2="grip", solref=f"{max(GRIP, 2 * timestep)!r} 1", solimp="0.9999 0.9999 0.0001")
    return ET.tostring(root, encoding="unicode")


def references(jt: JointTrajectory, times: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The trajectory at ``times``: joint positions and velocities (cubic Hermite in the
    samples' positions and velocities), torques and tool point (linear)."""
    from scipy.interpolate import CubicHermiteSpline

    spline = CubicHermiteSpline(jt.t, jt.positions, jt.velocities, axis=0)
    linear = lambda a: np.stack([np.interp(times, jt.t, a[:, j]) for j in range(a.shape[1])], axis=1)  # noqa: E731
    return spline(times), spline(times, 1), linear(jt.torques), linear(jt.tool_positions)


def simulate_arm(arm: Arm, jt: JointTrajectory, model: LumpedModel, start: Configuration | ArrayLike, trajectory: Trajectory,
                 kp: ArrayLike | None = None, kv: ArrayLike | None = None, output_dt: float = 0.05, timestep: float = TIMESTEP) -> ArmRun:
    """Runs the arm along the joint trajectory ``jt`` in MuJoCo with the chain of ``model``
    hung from ``jt.fixed_end`` up to the tool, from the steady configuration ``start`` of
    the controls ``trajectory`` (the plan's, of which ``jt`` is the arm's), with position
    gains ``kp``, ``kv`` (per joint; default :func:`gains`); the state every
    ``output_dt`` seconds."""
    mujoco = _mujoco()
    if kp is None or kv is None:
        default_kp, default_kv = gains(arm, jt.positions[0])
        kp, kv = (default_kp if kp is None else kp), (default_kv if kv is None else kv)
    kv = np.asarray(kv, dtype=np.float64)
    m = mujoco.MjModel.from_xml_string(arm_mjcf(arm, model, jt.fixed_end, np.asarray(kp, dtype=np.float64), kv, timestep))
    d = mujoco.MjData(m)
    n = arm.dof
    steps = int(np.ceil(float(jt.t[-1]) / timestep - 1e-9))
    times = np.arange(steps + 1, dtype=np.float64) * timestep
    q_ref, qd_ref, tau, tool_ref = references(jt, times)
    x0, v0 = start_state(model, start if isinstance(start, Configuration) else tuple(np.asarray(start, dtype=np.float64)), trajectory, "rods")
    chain_q, chain_v = joint_state(x0, v0)
    d.qpos[:n], d.qvel[:n], d.qpos[n:], d.qvel[n:] = q_ref[0], qd_ref[0], chain_q, chain_v
    mujoco.mj_forward(m, d)
    every = max(1, int(round(output_dt / timestep)))
    return _integrate(mujoco, m, d, model, jt, (q_ref, qd_ref, tau, tool_ref), kv, every)


def refresh(mujoco: Any, m: Any, d: Any, full: bool, air: bool) -> None:
    """Brings the derived quantities of MuJoCo's data ``d`` up to its state, which
    ``mj_step`` leaves at the state it started from: everything where ``full`` (a frame is
    read), else the bodies' positions and velocities the air needs, where there is air."""
    if full:
        mujoco.mj_forward(m, d)
    elif air:
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_comVel(m, d)


def step(mujoco: Any, m: Any, d: Any) -> None:
    """One MuJoCo step of the arm and the chain; a ConvergenceError where it blew up."""
    mujoco.mj_step(m, d)
    if not np.all(np.isfinite(d.qpos)) or d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number:
        raise ConvergenceError(f"did not converge: the arm's MuJoCo simulation blew up at t = {d.time} s")


def _integrate(mujoco: Any, m: Any, d: Any, model: LumpedModel, jt: JointTrajectory, refs: tuple[NDArray[np.float64], ...],
               kv: NDArray[np.float64], every: int) -> ArmRun:
    """MuJoCo's steps along the references ``(q, qd, torque, tool)`` at every step, the air
    on the chain each step; the run's record every ``every`` steps."""
    q_ref, qd_ref, tau, tool_ref = refs
    n = len(jt.joint_names)
    chain = Capsules(m, d, model.links)
    grip = m.site("grip").id
    record: dict[str, list[Any]] = {"t": [], "positions": [], "joints": [], "tool": [], "tool_error": []}
    for k in range(len(q_ref)):
        refresh(mujoco, m, d, k % every == 0, model.air is not None)
        if k % every == 0:
            record["t"].append(float(d.time))
            record["positions"].append(chain.nodes() - jt.fixed_end)
            record["joints"].append(d.qpos[:n].copy())
            record["tool"].append(d.site_xpos[grip].copy())
            record["tool_error"].append(float(np.linalg.norm(d.site_xpos[grip] - tool_ref[k])))
        if k == len(q_ref) - 1:
            break
        d.ctrl[:n] = q_ref[k]
        d.qfrc_applied[:n] = tau[k] + kv * qd_ref[k]
        if model.air is not None:
            d.xfrc_applied[chain.bodies, :3] = model._core.rod_air(chain.nodes(), chain.velocities())
        step(mujoco, m, d)
    return ArmRun(*(np.array(record[key]) for key in ("t", "positions", "joints", "tool", "tool_error")))
