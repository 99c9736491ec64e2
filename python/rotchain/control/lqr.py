"""A controller that holds an equilibrium: linear-quadratic feedback from the chain's
state to the top's acceleration, designed on the reduced plant (:mod:`.reduction`) with
weights in physical units, continuous or sampled with the loop's delay taken in.

The cost weighs the mean square node deviation against ``node`` (m), the top's deviation
from its steady point against ``top`` (m; vertically against ``vertical``) and its
acceleration against ``acceleration`` (m/s^2): a deviation or an acceleration of that
size costs one unit. The sampled design
acts on ``[r_k, u_{k-1} .. u_{k-d-1}]``: the reduced state and the commands still on
their way, which the controller knows since it sent them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import cast

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from .._checks import positive
from .controllability import check_reachable, modal_reach
from .plant import Plant
from .reduction import ReducedPlant, reduce, widest_gap
from .sampled import Sampling, delay_margin, growth, sampled


@dataclass(frozen=True)
class Weights:
    """What the cost weighs (SI units): a mean node deviation of ``node`` m, a top
    ``top`` m off its steady point, or a top acceleration of ``acceleration`` m/s^2 each
    cost one unit; the top's vertical deviation costs one at ``vertical`` m (by default
    ``top``). The defaults are gentle: a millimetre of the chain's shape is worth 0.3
    m/s^2 of the top, well below the 5 to 6 m/s^2 of centripetal acceleration along the
    paper's estimated envelope of its robot (docs/control.md). A smaller ``vertical``
    keeps the top's corrections within a nearly straight chain's slack: raised by more
    than that, the top pulls the chain taut.

    >>> Weights(vertical=2e-4).values
    (0.001, 0.002, 0.3, 0.0002)
    """

    node: float = 1e-3
    top: float = 2e-3
    acceleration: float = 0.3
    vertical: float | None = None

    def __post_init__(self) -> None:
        for name in ("node", "top", "acceleration"):
            positive(name, getattr(self, name))
        object.__setattr__(self, "vertical", self.top if self.vertical is None else positive("vertical", self.vertical))

    @property
    def values(self) -> tuple[float, float, float, float]:
        """``(node, top, acceleration, vertical)``, as the core takes them."""
        return self.node, self.top, self.acceleration, cast(float, self.vertical)

    def matrices(self, reduced: ReducedPlant) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(Q, R)`` over the reduced state and the input."""
        node, top, acceleration, vertical = self.values
        C, _ = reduced.node_positions()
        k = reduced.slow
        Q = C.T @ C / (reduced.plant.nodes * node**2)
        Q[k:k + 3, k:k + 3] += np.diag(np.array([top, top, vertical]) ** -2.0)
        return 0.5 * (Q + Q.T), np.eye(3) / acceleration**2


@dataclass(frozen=True)
class Controller:
    """``u_k = -gain @ [r_k, u_{k-1} .. u_{k-d-1}]``, ``r_k`` the reduced state of the
    plant's deviation at sample ``k`` (``reduced.project @ state``)."""

    gain: NDArray[np.float64]
    reduced: ReducedPlant
    sampling: Sampling
    weights: Weights = field(default_factory=Weights)

    @property
    def plant(self) -> Plant:
        """The plant designed on."""
        return self.reduced.plant

    def full_gain(self) -> NDArray[np.float64]:
        """The gain on ``[state_k, u_{k-1} ..]`` of the full plant."""
        k = self.reduced.A.shape[0]
        return np.hstack([self.gain[:, :k] @ self.reduced.project, self.gain[:, k:]])

    def closed_loop(self, latency: float | None = None) -> tuple[NDArray[np.float64], float]:
        """The sampled loop's map over one period on the full plant, and its period, with
        the loop's true ``latency`` (s; by default the one designed for). A latency longer
        than designed lengthens the buffer; the gain knows only its own part of it."""
        s = self.sampling if latency is None else Sampling(self.sampling.rate, latency)
        Phi, Gamma = sampled(self.plant.A, self.plant.B, s)
        K = self.full_gain()
        gain = np.zeros((3, Phi.shape[0]))
        width = min(K.shape[1], gain.shape[1])
        gain[:, :width] = K[:, :width]
        return Phi - Gamma @ gain, s.period

    def growth(self, latency: float | None = None) -> float:
        """The closed loop's largest growth rate (1/s) on the full plant: negative where it
        holds the equilibrium."""
        return growth(*self.closed_loop(latency))

    def delay_margin(self, step: float | None = None, longest: float = 0.2) -> float:
        """The extra latency (s) the loop survives beyond the one designed for, in steps of
        ``step`` (a quarter period by default) up to ``longest``."""
        return delay_margin(self.growth, self.sampling, step, longest)


def continuous_gain(reduced: ReducedPlant, weights: Weights = Weights()) -> NDArray[np.float64]:
    """The continuous LQR gain ``u = -K r`` on the reduced plant, without delay.

    >>> from rotchain import Chain, LumpedModel
    >>> r = reduce(Plant.at(LumpedModel(Chain(), links=10), 11.0, 1.0, 0.6))
    >>> K = continuous_gain(r)
    >>> bool(np.max(np.linalg.eigvals(r.A - r.B @ K).real) < 0)
    True
    """
    Q, R = weights.matrices(reduced)
    P = scipy.linalg.solve_continuous_are(reduced.A, reduced.B, Q, R)
    return np.linalg.solve(R, reduced.B.T @ P)


def loop_cutoff(plant: Plant, sampling: Sampling) -> float:
    """The fastest modes (1/s) a loop at ``sampling`` acts on: ``1 / (latency + T / 2)``,
    the loop's delay with the hold's, or twice the fastest growing mode where that is
    faster, and never beyond the spectrum's widest gap. A correction that arrives later
    than a mode's own period is out of phase with it: acting on such lightly damped
    bending modes only spills energy into them, so the design leaves them to the
    plant's quasi-static part."""
    Ac, _, _ = plant.chain_part()
    values = np.linalg.eigvals(Ac)
    gap = widest_gap(Ac)
    growing = np.abs(values[(values.real > 0) & (np.abs(values) < gap)])
    bandwidth = 1.0 / (sampling.latency + 0.5 * sampling.period)
    return float(min(gap, max(bandwidth, 2.0 * growing.max(initial=0.0))))


def design(plant: Plant, weights: Weights = Weights(), sampling: Sampling = Sampling(), cutoff: float | None = None) -> Controller:
    """The sampled LQR that holds ``plant``'s equilibrium at ``sampling``'s rate and
    latency, on its modes below ``cutoff`` (1/s; by default :func:`loop_cutoff`, see
    :func:`~rotchain.control.reduction.reduce`). Refuses, naming it, a growing mode that
    the top cannot reach.

    >>> from rotchain import Chain, LumpedModel
    >>> s_shape = Plant.at(LumpedModel(Chain(), links=10), 11.0, 1.0, 0.6)
    >>> bool(s_shape.model.lambda_max(11.0, 1.0, 0.6) > 0), bool(design(s_shape).growth() < 0)
    (True, True)
    """
    reduced = reduce(plant, loop_cutoff(plant, sampling) if cutoff is None else cutoff)
    check_reachable(modal_reach(plant, slower_than=reduced.cutoff))
    Phi, Gamma = sampled(reduced.A, reduced.B, sampling)
    Q, R = weights.matrices(reduced)
    T = sampling.period
    Qd = np.zeros_like(Phi)
    Qd[:Q.shape[0], :Q.shape[0]] = Q * T
    P = scipy.linalg.solve_discrete_are(Phi, Gamma, Qd, R * T)
    gain = np.linalg.solve(R * T + Gamma.T @ P @ Gamma, Gamma.T @ P @ Phi)
    return Controller(gain, reduced, sampling, weights)
