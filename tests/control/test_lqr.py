"""The sampled controller: the delayed loop's spectrum, its limit at fast sampling, what
delay does to it, and weights and timings checked."""

import numpy as np
import pytest

import rotchain
from rotchain.control.lqr import Weights, continuous_gain, design
from rotchain.control.plant import Plant
from rotchain.control.reduction import reduce
from rotchain.control.sampled import Sampling, growth, held, sampled

S_SHAPE = (11.0, 1.0, 0.6)


@pytest.fixture(scope="module")
def s_plant():
    return Plant.at(rotchain.LumpedModel(rotchain.Chain(), links=20, mass="rods"), *S_SHAPE)


def test_the_s_is_unstable_alone_and_held_by_the_sampled_delayed_loop(s_plant):
    assert s_plant.model.lambda_max(*S_SHAPE) > 1.0
    controller = design(s_plant)
    assert controller.growth() < 0
    # The margin is the extra latency held: just past it the loop is lost.
    margin = controller.delay_margin()
    assert margin > 0
    assert controller.growth(controller.sampling.latency + margin + controller.sampling.period / 4) > 0


def test_a_delayed_hold_of_an_input_is_the_exact_solution():
    # A double integrator driven by a unit step that starts f T into the period.
    A, B = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])
    s = Sampling(rate=10.0, latency=0.25)
    Phi, Gamma = sampled(A, B, s)
    d, f = s.delay()
    assert (d, f) == (2, pytest.approx(0.5))
    z = np.zeros(Phi.shape[0])
    positions = []
    for k in range(8):
        z = Phi @ z + Gamma[:, 0] * 1.0
        positions.append(z[0])
    # u = 1 from t = 0 reaches the plant at t = 0.25: x(t) = (t - 0.25)^2 / 2.
    t = 0.1 * np.arange(1, 9)
    assert np.allclose(positions, np.maximum(t - 0.25, 0) ** 2 / 2, atol=1e-12)
    e, g = held(A, B, 0.3)
    assert np.allclose(e, [[1, 0.3], [0, 1]]) and np.allclose(g[:, 0], [0.045, 0.3])


def test_fast_sampling_without_delay_tends_to_the_continuous_design(s_plant):
    r = reduce(s_plant)
    K = continuous_gain(r)
    assert np.linalg.eigvals(r.A - r.B @ K).real.max() < 0
    # The sampled Riccati solution converges to the continuous one as the period shrinks.
    errors = []
    for rate in (500.0, 2000.0):
        # Without delay the buffer's one command weighs nothing: the gain on the state is the law.
        sampled_gain = design(s_plant, sampling=Sampling(rate=rate, latency=0.0)).gain[:, : K.shape[1]]
        errors.append(np.linalg.norm(sampled_gain - K) / np.linalg.norm(K))
    assert errors[1] < 0.05 and errors[1] < errors[0] / 2


def test_the_loop_holds_what_grows_alone(s_plant):
    # From the growing mode at 1 mm: alone it grows as its eigenvalue says; with the
    # delayed, sampled loop its amplitude falls below a tenth in 3 s.
    controller = design(s_plant)
    Ac, _, _ = s_plant.chain_part()
    values, vectors = np.linalg.eig(Ac)
    k = int(np.argmax(values.real))
    start = np.zeros(s_plant.states)
    start[: Ac.shape[0]] = np.real(vectors[:, k]) / np.abs(vectors[: 3 * s_plant.nodes, k]).max() * 1e-3
    loop, T = controller.closed_loop()
    alone, _ = sampled(s_plant.A, np.zeros_like(s_plant.B), controller.sampling)
    steps = int(3.0 / T)
    z_loop, z_alone = np.zeros(loop.shape[0]), np.zeros(loop.shape[0])
    z_loop[: s_plant.states] = z_alone[: s_plant.states] = start
    amplitude = lambda z: np.abs(z[: 3 * s_plant.nodes]).max()
    alone_amplitudes = []
    for _ in range(steps):
        z_loop = loop @ z_loop
    for _ in range(2 * steps):
        z_alone = alone @ z_alone
        alone_amplitudes.append(amplitude(z_alone))
    # The pair oscillates: compare the envelopes over the first and the last second of
    # 6 s, each longer than its period.
    second, steps = int(1.0 / T), 2 * steps
    measured = np.log(max(alone_amplitudes[-second:]) / max(alone_amplitudes[:second])) / ((steps - second) * T)
    assert measured == pytest.approx(values[k].real, rel=0.05)
    assert amplitude(z_loop) < 1e-4


def test_a_longer_latency_than_designed_for_loses_the_s(s_plant):
    controller = design(s_plant)
    assert controller.growth(0.06) > 0
    # Designed for that latency, a gentler loop holds it again, or says it cannot.
    slow_camera = design(s_plant, sampling=Sampling(rate=200.0, latency=0.03))
    assert slow_camera.growth() < 0


def test_bad_weights_and_timings_are_refused():
    for kwargs, name in (({"node": 0.0}, "node"), ({"top": -1.0}, "top"), ({"acceleration": np.inf}, "acceleration"), ({"vertical": 0.0}, "vertical")):
        with pytest.raises(ValueError, match=name):
            Weights(**kwargs)
    for kwargs, name in (({"rate": 0.0}, "rate"), ({"rate": np.nan}, "rate"), ({"latency": -1e-3}, "latency"), ({"latency": np.inf}, "latency")):
        with pytest.raises(ValueError, match=name):
            Sampling(**kwargs)
    assert growth(np.diag([0.5, -0.25]), 0.1) == pytest.approx(np.log(0.5) / 0.1)


def test_a_smaller_vertical_weight_keeps_the_tops_correction_level(s_plant):
    # From a deviation along the slowest mode, the continuous loop's top moves up or down
    # less when its vertical deviation costs more, and sideways about as much.
    r = reduce(s_plant, 40.0)
    k, t = r.slow, np.linspace(0.0, 2.0, 401)
    start = np.zeros(r.A.shape[0])
    start[0] = 1e-3 / np.abs(r.node_positions()[0][:, 0]).max()

    def top_path(weights: Weights) -> np.ndarray:
        closed = r.A - r.B @ continuous_gain(r, weights)
        values, vectors = np.linalg.eig(closed)
        c = np.linalg.solve(vectors, start)
        return np.real(vectors[k:k + 3] @ (c[:, None] * np.exp(values[:, None] * t[None, :])))

    level, default = top_path(Weights(vertical=2e-4)), top_path(Weights())
    assert np.abs(level[2]).max() < 0.3 * np.abs(default[2]).max()
    assert Weights().vertical == Weights().top and Weights(vertical=2e-4).values[3] == 2e-4


def test_the_design_leaves_the_modes_beyond_the_loops_reach_to_the_quasi_static_part(s_plant):
    from rotchain.control.lqr import loop_cutoff
    from rotchain.control.reduction import widest_gap

    sampling = Sampling()
    assert loop_cutoff(s_plant, sampling) == pytest.approx(1.0 / (sampling.latency + 0.5 * sampling.period))
    default, every = design(s_plant), design(s_plant, cutoff=widest_gap(s_plant.chain_part()[0]))
    assert default.reduced.slow < every.reduced.slow
    # Acting on bending modes faster than its delay only spills into them: a loop designed
    # on all of them survives less extra latency.
    assert default.delay_margin() > every.delay_margin() > 0
    # A growing mode faster than the bandwidth widens the design to take it in.
    assert loop_cutoff(s_plant, Sampling(rate=20.0, latency=0.5)) == pytest.approx(2 * max(abs(v) for v in np.linalg.eigvals(s_plant.chain_part()[0]) if v.real > 0 and abs(v) < 1e3))


def test_a_sampled_plant_that_overflowed_grows_without_bound():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        Phi, _ = sampled(np.array([[1e6]]), np.array([[1.0]]), Sampling())
    assert not np.all(np.isfinite(Phi)) and growth(Phi, Sampling().period) == np.inf
    assert growth(np.diag([0.5, 0.25]), 0.01) == pytest.approx(np.log(0.5) / 0.01)
