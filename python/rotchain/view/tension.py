"""The links' tensions of a simulated run, from its motion alone: at each frame the
tensions that best balance each free node's mass times its acceleration against gravity
(least squares over the ``3 (N - 1)`` equations of ``N`` tensions).

    T_{i+1} e_{i+1} - T_i e_i = m (a_i - g),    i = 1 .. N - 1

``e_i`` is link ``i``'s unit vector from node ``i - 1`` to node ``i`` and ``m = mu L / N``
the lumped node mass; the accelerations are second differences of the frames, and the
air's force, a fraction of a percent of the tension at the paper's speeds, is left out.
On the continuous chain's steady shapes turning rigidly the estimate is within 0.5 % of
:attr:`rotchain.Configuration.tension` at 10 to 40 links, its error falling as the square
of the time between frames (both tested). The tensions' common level is seen through the
chain's curvature alone: the straighter the chain, the less it is determined.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..kinematics.chain import Chain

#: The ridge on the least-squares problem, relative to the trace of its normal matrix.
RIDGE = 1e-12


def link_tensions(t: NDArray[np.float64], positions: NDArray[np.float64], chain: Chain, at: NDArray[np.int64] | None = None) -> NDArray[np.float64]:
    """The tension of each link (N, ``(frames, N)``) at the frames ``at`` (by default all)
    of nodes ``positions`` (``(frames, N + 1, 3)``, m, inertial, the fixed end first) at
    the times ``t`` (s); a run of fewer than three frames has no accelerations and gets NaN.

    >>> chain = Chain()
    >>> q = chain.configuration(3.0, 2.0, 0.3)
    >>> t = np.linspace(0.0, 1.0, 51)
    >>> s = np.linspace(0.0, chain.length, 41)
    >>> rho, z = np.interp(s, q.s, q.rho), np.interp(s, q.s, q.z)
    >>> nodes = np.stack([rho * np.cos(q.omega * t[:, None]), rho * np.sin(q.omega * t[:, None]), z + 0 * t[:, None]], axis=-1)
    >>> T = link_tensions(t, nodes, chain, at=np.array([25]))[0]
    >>> bool(np.abs(T - np.interp(0.5 * (s[1:] + s[:-1]), q.s, q.tension)).max() < 0.01 * q.max_tension)
    True
    """
    at = np.arange(len(t)) if at is None else np.asarray(at)
    links = positions.shape[1] - 1
    if len(t) < 3:
        return np.full((len(at), links), np.nan)
    a = np.gradient(np.gradient(positions, t, axis=0, edge_order=2), t, axis=0, edge_order=2)[at]
    sigma = 1.0 if chain.fixed_end == "bottom" else -1.0
    rhs = chain.density * chain.length / links * (a[:, 1:-1] - np.array([0.0, 0.0, -sigma * chain.g]))
    d = np.diff(positions[at], axis=1)
    e = d / np.linalg.norm(d, axis=-1, keepdims=True)
    # Counting links from 0 here (link k joins nodes k and k + 1), node i's equation is
    # T_i e_i - T_{i-1} e_{i-1} = rhs_i: link k is in node k's (k >= 1) and node k + 1's
    # (k <= N - 2), and the normal equations are tridiagonal.
    k = np.arange(links)
    normal = np.zeros((len(at), links, links))
    normal[:, k, k] = (k >= 1).astype(float) + (k <= links - 2)
    off = -np.einsum("fkc,fkc->fk", e[:, :-1], e[:, 1:])
    normal[:, k[:-1], k[:-1] + 1] = off
    normal[:, k[:-1] + 1, k[:-1]] = off
    b = np.zeros((len(at), links))
    b[:, 1:] += np.einsum("fkc,fkc->fk", e[:, 1:], rhs)
    b[:, :-1] -= np.einsum("fkc,fkc->fk", e[:, :-1], rhs)
    # A straight chain leaves a tension common to all links unseen in its motion; the
    # ridge takes the least one there and changes a curved chain's by round-off.
    normal += RIDGE * np.trace(normal, axis1=1, axis2=2)[:, None, None] * np.eye(links)
    return np.asarray(np.linalg.solve(normal, b[..., None])[..., 0], dtype=np.float64)
