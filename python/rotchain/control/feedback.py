"""The loop closed: the plant, the controller and the estimator connected, and its
spectrum on the full plant, sampled and delayed.

At sample ``k`` the estimator holds ``r_k`` (made from the frames up to ``k - 1``), the
controller commands ``u_k = -K [r_k, b_k]`` (its gain on its own modes, taken from the
estimate), ``b_k`` the commands on their way, and the frame of sample ``k`` corrects the
estimate for ``k + 1``. The combined state is ``[x_k,
b_k, r_k]``: the full plant's, the buffer's, the estimate's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .kalman import Estimator
from .lqr import Controller
from .plant import Plant
from .sampled import Sampling, delay_margin, growth, sampled


@dataclass(frozen=True)
class Loop:
    """A controller fed by an estimator, on the plant they were designed for."""

    controller: Controller
    estimator: Estimator

    def __post_init__(self) -> None:
        if self.controller.plant is not self.estimator.reduced.plant:
            raise ValueError("the controller and the estimator must be designed on the same plant")

    def state_gain(self) -> NDArray[np.float64]:
        """The controller's gain on the estimator's state: the estimate lifted to the full
        state and projected on the controller's own modes."""
        c, e = self.controller, self.estimator
        k = c.reduced.A.shape[0]
        return c.gain[:, :k] @ c.reduced.project @ e.reduced.lift

    def closed_loop(self, latency: float | None = None, plant: Plant | None = None) -> tuple[NDArray[np.float64], float]:
        """The loop's map over one period on ``[x_k, b_k, r_k]``, and its period, with the
        true ``latency`` (s; by default the design's), on ``plant`` (by default the one it
        was designed on; another of the same links, such as a neighbour's along a path)."""
        c, e = self.controller, self.estimator
        s = c.sampling if latency is None else Sampling(c.sampling.rate, latency)
        true = c.plant if plant is None else plant
        if true.states != c.plant.states:
            raise ValueError(f"plant of {true.model.links} links: the loop was designed on {c.plant.model.links}")
        Phi, Gamma = sampled(true.A, true.B, s)
        n, k = true.states, e.Phi.shape[0]
        K_r, K_b = self.state_gain(), c.gain[:, c.reduced.A.shape[0]:]
        size, designed = Phi.shape[0], K_b.shape[1]
        # The controller weighs only the commands it planned for; a longer buffer's extra ones it ignores.
        K_buffer = np.zeros((3, size - n))
        K_buffer[:, :min(designed, size - n)] = K_b[:, :size - n]
        known = np.zeros((k, size - n))
        known[:, :min(e.Phi_b.shape[1], size - n)] = e.Phi_b[:, :size - n]
        M = np.zeros((size + k, size + k))
        M[:size, :size] = Phi
        M[:size, n:size] -= Gamma @ K_buffer
        M[:size, size:] = -Gamma @ K_r
        M[size:, :n] = e.gain @ e.measurement_rows()
        M[size:, n:size] = known - e.Gamma @ K_buffer
        M[size:, size:] = e.Phi - e.Gamma @ K_r - e.gain @ e.C
        return M, s.period

    def growth(self, latency: float | None = None, plant: Plant | None = None) -> float:
        """The closed loop's largest growth rate (1/s), on ``plant`` as
        :meth:`closed_loop` takes it: negative where it holds."""
        return growth(*self.closed_loop(latency, plant))

    def delay_margin(self, step: float | None = None, longest: float = 0.2) -> float:
        """The extra latency (s) the loop survives beyond its design's, in steps of ``step``
        (a quarter period by default) up to ``longest``."""
        return delay_margin(self.growth, self.controller.sampling, step, longest)
