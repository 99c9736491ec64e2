"""The chain as a plant: the lumped model linearised about one of its equilibria in the
rotating frame, with the robot's motion of the top end as the input (``docs/control.md``).

The input ``u`` is the top's acceleration (m/s^2) away from its steady point, in the
rotating frame of the steady shape (``x`` in its plane, ``z`` up); the top's deviation
``delta`` and its rate are states. The acceleration is what the robot's limits bound and
what a rod's consistent mass feels directly, and a robot arm's servo tracks a commanded
path much faster than the chain's slow modes, which are what the loop acts on.

The state is ``[x_1 .. x_n, xdot_1 .. xdot_n, delta, delta']`` (deviations of the ``n =
N - 1`` moving nodes from the equilibrium, m and m/s, then the top's, m and m/s).

>>> from rotchain import Chain, LumpedModel
>>> s_shape = Plant.at(LumpedModel(Chain(), links=10), 11.0, 1.0, 0.6)
>>> s_shape.A.shape, s_shape.B.shape
((60, 60), (60, 3))

About a chain that moves in the rotating frame, :meth:`Plant.along` linearises the rods
of a run along a trajectory at given times (``docs/control.md``): a moving chain's
tensions are the rods' constraint forces, which depend on its velocities too.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..lumped.friction import core_values
from ..lumped.model import LumpedModel
from ..robot.end_effector import trajectory_columns
from ..robot.trajectory import Trajectory
from ..simulation.start_state import start_state


@dataclass(frozen=True)
class Plant:
    """``d state/dt = A state + B u`` about the equilibrium ``positions`` of ``model`` at
    the configuration ``(Lbar, Tbar, c)``, turning at ``omega``; or, from
    :meth:`along`, about a run's node ``positions`` moving at ``velocities`` (rotating
    frame, m/s) at the time ``t`` (s), its ``configuration`` None."""

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    positions: NDArray[np.float64]
    omega: float
    model: LumpedModel
    configuration: tuple[float, float, float] | None
    velocities: NDArray[np.float64] | None = None
    t: float | None = None

    @classmethod
    def at(cls, model: LumpedModel, Lbar: float, Tbar: float, c: float) -> Plant:
        """The plant at a configuration, linearised about the model's exact equilibrium:
        with air where the model has it (the drag-free shape is none there), drag-free
        without."""
        d = model._core.plant(float(Lbar), float(Tbar), float(c))
        return cls(np.asarray(d["a"]), np.asarray(d["b"]), np.asarray(d["positions"]), float(d["omega"]), model, (float(Lbar), float(Tbar), float(c)))

    @classmethod
    def along(cls, model: LumpedModel, start: Sequence[float], trajectory: Trajectory, times: ArrayLike) -> list[Plant]:
        """The plants along the run of ``model``'s rods (with its friction) from the
        steady shape at the configuration ``start`` ``(Lbar, Tbar, c)`` along ``trajectory``, open loop, at
        ``times`` (s, ascending from 0): the rods' dynamics linearised by central
        differences about the run's state then, with its link tensions following the
        state through the constraints (``docs/control.md``). A ValueError names ``times``
        where they do not ascend or the run is pulled taut before them.

        >>> from rotchain import Chain, LumpedModel
        >>> from rotchain.simulation.paper import paper_experiment, paper_start
        >>> q = paper_start()
        >>> moving = Plant.along(LumpedModel(Chain(), links=10, mass="rods"), (q.Lbar, q.Tbar, q.c), paper_experiment(), [30.0, 31.0])
        >>> [p.t for p in moving], moving[0].A.shape, moving[0].configuration is None
        ([30.0, 31.0], (60, 60), True)
        """
        x0, v0 = start_state(model, start, trajectory, "rods")
        at = np.asarray(times, dtype=np.float64).ravel()
        records = model._core.run_plants(x0, v0, trajectory_columns(trajectory), at.tolist(), friction=core_values(model.friction))
        return [cls(np.asarray(r["a"]), np.asarray(r["b"]), np.asarray(r["positions"]), float(r["omega"]), model, None, np.asarray(r["velocities"]), float(r["t"]))
                for r in records]

    def held(self) -> tuple[float, float, float]:
        """The configuration whose equilibrium the plant is linearised about; a
        ValueError for a plant along a run (:meth:`along`), which holds none."""
        if self.configuration is None:
            raise ValueError(f"the plant is linearised about a run at {self.t} s, not about a configuration's equilibrium: nothing to hold")
        return self.configuration

    @property
    def nodes(self) -> int:
        """The moving nodes ``n = N - 1``."""
        return self.model.links - 1

    @property
    def states(self) -> int:
        """The state's size, ``6 n + 6``."""
        return 6 * self.nodes + 6

    def chain_part(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(A_c, E, B_c)``: the chain's own dynamics (the stability Jacobian, ``6n x
        6n``), its columns in the top's deviation and rate (``6n x 6``) and in the top's
        acceleration (``6n x 3``)."""
        k = 6 * self.nodes
        return self.A[:k, :k], self.A[:k, k:], self.B[:k]

    def node_positions(self) -> NDArray[np.float64]:
        """The rows of the state that are the moving nodes' positions, ``(3 n, states)``:
        node ``i``'s coordinate ``a`` at row ``3 (i - 1) + a``."""
        return np.eye(self.states)[: 3 * self.nodes]

    def top_deviation(self) -> NDArray[np.float64]:
        """The rows of the state that are the top's deviation ``delta`` (3, states)."""
        k = 6 * self.nodes
        return np.eye(self.states)[k:k + 3]
