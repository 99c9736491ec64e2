"""The chain as a plant: its linearisation with the top as input, at an equilibrium and
along a run, its slow part, and how well the top reaches each mode."""

import numpy as np
import pytest
import scipy.linalg

import rotchain
from rotchain.control.controllability import UNREACHABLE, check_reachable, modal_reach
from rotchain.control.plant import Plant
from rotchain.control.reduction import reduce, widest_gap
from rotchain.robot.end_effector import trajectory_columns

S_SHAPE = (11.0, 1.0, 0.6)


@pytest.mark.parametrize("mass", ["points", "rods"])
def test_the_chains_part_is_the_stability_jacobian_at_the_equilibrium_it_holds(chain, mass):
    dry = rotchain.LumpedModel(chain, links=12, air=None, mass=mass)
    assert np.array_equal(Plant.at(dry, *S_SHAPE).chain_part()[0], dry.jacobian(*S_SHAPE))
    # With air, the exact equilibrium with air: the drag-free shape is none.
    wet = rotchain.LumpedModel(chain, links=12, mass=mass)
    exact = rotchain.LumpedModel(chain, links=12, mass=mass, equilibrium="with_air")
    plant = Plant.at(wet, *S_SHAPE)
    assert np.allclose(plant.chain_part()[0], exact.jacobian(*S_SHAPE), rtol=1e-12, atol=1e-12 * np.abs(plant.A).max())
    assert np.allclose(plant.positions, wet.steady_shape(*S_SHAPE), atol=1e-12)


@pytest.mark.parametrize("mass", ["points", "rods"])
def test_a_top_moved_and_held_moves_the_chain_to_its_neighbouring_steady_shape(chain, mass):
    # The plant's static response to a held top deviation (dr, 0, dh) is the difference of
    # the lumped steady shapes with their tops there, at the same rotation speed.
    model = rotchain.LumpedModel(chain, links=12, air=None, mass=mass)
    Lbar, Tbar, c = 3.0, 2.0, 0.3
    plant = Plant.at(model, Lbar, Tbar, c)
    Ac, E, _ = plant.chain_part()
    top = plant.positions[-1]
    for d in ([1e-5, 0.0, 0.0], [0.0, 0.0, 1e-5]):
        held = np.concatenate([d, np.zeros(3)])
        linear = -np.linalg.solve(Ac, E @ held)[: 3 * plant.nodes].reshape(-1, 3)
        # Central differences of the steady shapes: their error is second order in d.
        up, down = (model.steady_shape(Lbar, Tbar, c, r=top[0] + k * d[0], h=top[2] + k * d[2]) for k in (1, -1))
        nonlinear = 0.5 * (up - down)[1:-1]
        assert np.abs(linear - nonlinear).max() < 1e-5 * np.abs(nonlinear).max(), d


def test_the_slow_part_keeps_the_slow_modes_and_the_static_response(chain):
    plant = Plant.at(rotchain.LumpedModel(chain, links=20, mass="rods"), *S_SHAPE)
    r = reduce(plant)
    full = np.linalg.eigvals(plant.chain_part()[0])
    slow = full[np.abs(full) < r.cutoff]
    kept = np.linalg.eigvals(r.A[: r.slow, : r.slow])
    # Both to the round-off of eigenvalues of a matrix whose springs reach 1e10 1/s^2.
    assert len(kept) == len(slow) and max(np.min(np.abs(kept - s)) for s in slow) < 1e-4
    # The cutoff sits in the spectrum's widest gap, between the bending and the axial modes.
    assert 1e3 < r.cutoff < 1e4 and r.cutoff == widest_gap(plant.chain_part()[0])
    # A held top: the same node displacements through the slow part and the settled fast one.
    Ac, E, _ = plant.chain_part()
    held = np.array([1e-4, -2e-4, 5e-5, 0, 0, 0])
    x_full = -np.linalg.solve(Ac, E @ held)
    w = -np.linalg.solve(r.A[: r.slow, : r.slow], r.A[: r.slow, r.slow:] @ held)
    C, _ = r.node_positions()
    x_reduced = C @ np.concatenate([w, held])
    assert np.allclose(x_reduced, x_full[: 3 * plant.nodes], rtol=1e-6, atol=1e-7 * np.abs(x_full).max())
    # And the projection takes a lifted state back.
    state = r.lift @ np.concatenate([w, held])
    assert np.allclose(r.project @ state, np.concatenate([w, held]), atol=1e-9 * np.abs(w).max())


def test_the_unstable_modes_of_the_s_are_in_the_tops_reach(chain):
    plant = Plant.at(rotchain.LumpedModel(chain, links=20, mass="rods"), *S_SHAPE)
    modes = modal_reach(plant, slower_than=1e3)
    unstable = [m for m in modes if m.growth > 0]
    assert unstable and all(m.gain > 1e3 * UNREACHABLE for m in unstable)
    assert unstable[0].growth == pytest.approx(plant.model.with_links(20).lambda_max(*S_SHAPE), rel=1e-3)
    assert all(np.isclose(np.abs(m.shape).max(), 1.0, rtol=0, atol=1.0) and np.linalg.norm(m.shape, axis=1).max() == pytest.approx(1.0) for m in modes)
    check_reachable(modes)


def test_a_mode_the_top_cannot_reach_is_named(chain):
    plant = Plant.at(rotchain.LumpedModel(chain, links=10), *S_SHAPE)
    k = 6 * plant.nodes
    # Cut the chain off from its top: every mode is out of reach, the growing one first.
    cut = Plant(plant.A.copy(), plant.B.copy(), plant.positions, plant.omega, plant.model, plant.configuration)
    cut.A[:k, k:] = 0.0
    cut.B[:k] = 0.0
    modes = modal_reach(cut, slower_than=1e3)
    assert max(m.gain for m in modes) == 0.0
    with pytest.raises(ValueError, match=r"mode 0 \(eigenvalue 1\.\d+.*is out of the top's reach"):
        check_reachable(modes)


def test_bad_cutoffs_are_refused(chain):
    plant = Plant.at(rotchain.LumpedModel(chain, links=10), *S_SHAPE)
    for bad in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match="cutoff"):
            reduce(plant, bad)
    with pytest.raises(ValueError, match="cutoff = 1e\\+09 1/s keeps all of the chain's 54 modes"):
        reduce(plant, 1e9)
    # Below the slowest mode, only the top's own double integrator is left.
    top_only = reduce(plant, 1e-3)
    assert top_only.slow == 0 and top_only.A.shape == (6, 6)


def _from_state(model, positions, velocities, omega, trajectory, times):
    """The rods' states (rotating frame, moving nodes) at ``times`` along ``trajectory``
    from a rotating-frame state, the frame at angle 0 when it starts."""
    spin = np.stack([-omega * positions[:, 1], omega * positions[:, 0], np.zeros(len(positions))], axis=1)
    records = model._core.run_plants(np.ascontiguousarray(positions), np.ascontiguousarray(velocities + spin), trajectory_columns(trajectory), times, 1e-10, 1e-12)
    n = model.links - 1
    return [np.concatenate([r["positions"][1:n + 1].ravel(), r["velocities"][1:n + 1].ravel()]) for r in records]


def test_the_plant_along_a_run_predicts_how_a_small_deviation_of_its_slow_modes_moves(chain):
    # The S is unstable alone: started on it while the robot speeds up at 1 rad/s^2, the
    # chain leaves it and moves in the rotating frame (9 mm/s at 0.8 s). A deviation of
    # its slow modes, 10 um at a node, run by the rods and by the plant along the run
    # from 0.8 s: the plant predicts its change within 0.2 to 0.6 % after 20 to 100 ms (1 %
    # allowed).
    model = rotchain.LumpedModel(chain, links=10, mass="rods")
    q = chain.configuration(*S_SHAPE)
    t = np.linspace(0.0, 2.0, 201)
    ramp = lambda t: rotchain.Trajectory.of({"t": t - t[0], "r": np.full_like(t, q.r), "omega": q.omega + t, "h": np.full_like(t, q.h)})  # noqa: E731
    plant = Plant.along(model, S_SHAPE, ramp(t), [0.8])[0]
    assert plant.configuration is None and np.linalg.norm(plant.velocities, axis=1).max() > 5e-3
    n, slow = plant.nodes, reduce(plant, 80.0)
    d = np.random.default_rng(0).normal(size=plant.states)
    d[6 * n:] = 0.0
    d = slow.lift @ (slow.project @ d)
    d *= 1e-5 / np.abs(d[:3 * n]).max()
    moved = plant.positions.copy(), plant.velocities.copy()
    moved[0][1:n + 1] += d[:3 * n].reshape(n, 3)
    moved[1][1:n + 1] += d[3 * n:6 * n].reshape(n, 3)
    times = [0.002, 0.022, 0.052, 0.102]
    base = _from_state(model, plant.positions, plant.velocities, plant.omega, ramp(t[80:]), times)
    off = _from_state(model, *moved, plant.omega, ramp(t[80:]), times)
    # From the rods' own deviation once they have put it on their constraints.
    start = np.concatenate([off[0] - base[0], np.zeros(6)])
    at = Plant.along(model, S_SHAPE, ramp(t), [0.802])[0]
    for k in (1, 2, 3):
        actual = (off[k] - base[k])[:3 * n] - start[:3 * n]
        predicted = (scipy.linalg.expm(at.A * (times[k] - times[0])) @ start)[:3 * n] - start[:3 * n]
        assert np.linalg.norm(predicted - actual) <= 1e-2 * np.linalg.norm(actual), f"after {times[k] - times[0]:.3f} s"


def test_a_run_is_linearised_only_at_ascending_times(chain):
    model = rotchain.LumpedModel(chain, links=6, mass="rods")
    q = chain.configuration(*S_SHAPE)
    t = np.linspace(0.0, 2.0, 21)
    trajectory = rotchain.Trajectory.of({"t": t, "r": np.full_like(t, q.r), "omega": np.full_like(t, q.omega), "h": np.full_like(t, q.h)})
    for times in ([1.0, 0.5], [-0.1], [float("nan")], [0.5, 0.5], []):
        with pytest.raises(ValueError, match="times"):
            Plant.along(model, S_SHAPE, trajectory, times)
    with pytest.raises(ValueError, match="nothing to hold"):
        Plant.along(model, S_SHAPE, trajectory, [0.5])[0].held()
