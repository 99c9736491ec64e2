"""Transfers: the top's optimised motion between two steady shapes, its controls and its
miss."""

import dataclasses

import numpy as np
import pytest

import rotchain
from rotchain.planning.transfer import BUMPS, SHORTFALL, TOP_ACCELERATION, _Shooting, optimise_transfer
from rotchain.robot.trajectory import Trajectory
from rotchain.simulation.uncertainty import Uncertainty

MODEL = rotchain.LumpedModel(rotchain.Chain(), links=6, mass="rods")
START, GOAL = (11.0, 1.0, 0.6), (11.5, 1.0, 0.6)


def shooting(duration: float = 1.0, knots: int = 2, acceleration: float = TOP_ACCELERATION, goal: tuple[float, float, float] = GOAL) -> _Shooting:
    return _Shooting(MODEL, START, goal, duration, knots, BUMPS, rotchain.Manipulator(), acceleration)


def test_the_transfer_lands_where_the_plain_step_misses():
    plain = shooting()
    nodes = MODEL.links - 1
    step_miss = np.abs(plain.residual(np.zeros(6))[:3 * nodes]).max() * 1e-3
    t = optimise_transfer(MODEL, START, GOAL, 1.0, knots=2, generations=2)
    # Measured: the plain step misses by 3.3 mm, the transfer by 0.011 mm.
    assert step_miss > 2e-3
    assert t.miss < 1e-4 and t.miss < step_miss / 30
    assert t.speed < 2e-3 and not t.turned


def test_the_miss_is_the_simulators_own():
    t = optimise_transfer(MODEL, START, GOAL, 1.0, knots=2, generations=2)
    run = rotchain.simulate(MODEL, START, t.trajectory, output_dt=0.01, rtol=1e-9, atol=1e-11)
    miss = np.linalg.norm(run.rotating[-1] - shooting().cases[0].goal, axis=1).max()
    # The optimiser's runs are integrated to 1e-6; the same end to 1e-9 differs by less.
    assert abs(miss - t.miss) < 2e-5


def test_the_controls_start_and_end_steady_with_rates_that_match_them():
    shot = shooting(knots=3)
    p = np.random.default_rng(0).uniform(-1.0, 1.0, 9)
    tr = shot.trajectory(p)
    a, b = (MODEL.chain.configuration(*q) for q in (START, GOAL))
    assert np.allclose([tr["r"][0], tr["omega"][0], tr["h"][0]], a.signed_controls, rtol=1e-12)
    assert np.allclose([tr["r"][-1], tr["omega"][-1], tr["h"][-1]], b.signed_controls, rtol=1e-12)
    for k in ("r", "omega", "h"):
        rate = tr[f"{k}_dot"]
        assert abs(rate[0]) < 1e-12 and abs(rate[-1]) < 1e-12
        # The analytic rates against the samples' differences: second order in the step.
        assert np.abs(np.gradient(tr[k], tr["t"])[1:-1] - rate[1:-1]).max() < 1e-3 * np.abs(rate).max()


def test_the_acceleration_budget_is_the_bumps_analytic_peak():
    # One bump of h alone, the controls otherwise steady: h'' peaks at 2 pi^2 A / T^2 at the ends.
    amplitude, duration = 0.5 * BUMPS[2], 2.0
    peak = 2 * np.pi**2 * amplitude / duration**2
    p = np.array([0.0, 0.0, 0.5])
    assert shooting(duration, 1, 1.01 * peak, START).penalties(p)[1] == 0.0
    assert shooting(duration, 1, 0.99 * peak, START).penalties(p)[1] > 0.0


def test_the_slack_penalty_is_the_shortfall_below_the_ends_slack():
    shot = shooting(knots=1)

    def slack(p: np.ndarray) -> np.ndarray:
        controls = shot.trajectory(p)
        return MODEL.chain.slack(controls["r"], controls["h"])

    ends = min(slack(np.zeros(3))[[0, -1]])
    # The plain step keeps the top nearer the fixed end than its ends: no penalty.
    assert shot.penalties(np.zeros(3))[2] == 0.0
    up, down = np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, -1.0])
    short = np.maximum(ends - slack(up), 0.0)
    assert short.max() > 1e-3
    assert shot.penalties(up)[2] == pytest.approx(np.sqrt(np.mean(short**2)) / SHORTFALL, rel=1e-12)
    assert shot.penalties(down)[2] == 0.0


def test_a_slack_given_replaces_the_ends():
    up = np.array([0.0, 0.0, 1.0])
    loose = _Shooting(MODEL, START, GOAL, 1.0, 1, BUMPS, rotchain.Manipulator(), TOP_ACCELERATION, slack=0.0)
    assert loose.slack == 0.0 and loose.penalties(up)[2] == 0.0
    assert shooting(knots=1).penalties(up)[2] > 0.0


def test_a_goal_across_the_axis_is_held_turned():
    bow, s_shape = (12.130479070652495, 9.981968833089104, 0.15385599798209815), (12.130479070652495, 0.2510984475822575, 0.5321387270589583)
    shot = _Shooting(MODEL, bow, s_shape, 1.0, 1, BUMPS, rotchain.Manipulator(), TOP_ACCELERATION)
    tr = shot.trajectory(np.zeros(3))
    assert shot.turned and tr["r"][0] > 0 and tr["r"][-1] > 0
    assert shot.cases[0].goal[-1, 0] > 0


@pytest.mark.parametrize("options, match", [
    ({"duration": 0.0}, "duration"),
    ({"knots": 0}, "knots"),
    ({"generations": 0}, "generations"),
    ({"bumps": (0.01, 1.0)}, "bumps"),
    ({"bumps": (0.01, -1.0, 0.01)}, "bumps"),
    ({"acceleration": float("nan")}, "acceleration"),
    ({"start": (11.0, 1.0)}, "start"),
    ({"goal": (11.0, float("nan"), 0.6)}, "goal"),
    ({"slack": -1e-3}, "slack"),
])
def test_bad_options_are_refused_by_name(options, match):
    kwargs = {"start": START, "goal": GOAL, "duration": 1.0, **options}
    with pytest.raises(ValueError, match=match):
        optimise_transfer(MODEL, **kwargs)


def test_a_led_transfer_starts_where_its_lead_leaves_the_chain():
    # The lead turns the chain 0.2 rad/s faster over 0.5 s, so the transfer starts from a
    # chain that is not steady; run after the lead, it lands it as designed.
    a = MODEL.chain.configuration(*START)
    t = np.linspace(0.0, 0.5, 51)
    lead = Trajectory(t, np.full_like(t, a.r), a.omega + 0.4 * t, np.full_like(t, a.h))
    led = optimise_transfer(MODEL, START, GOAL, 1.0, knots=2, generations=2, lead=lead)
    first = [led.trajectory[k][0] for k in ("r", "omega", "h")]
    assert np.allclose(first, [lead[k][-1] for k in ("r", "omega", "h")], rtol=1e-12) and led.lead is lead
    run = rotchain.simulate(MODEL, START, lead.append(led.trajectory), output_dt=0.01, rtol=1e-9, atol=1e-11)
    miss = np.linalg.norm(run.rotating[-1] - shooting().cases[0].goal, axis=1).max()
    assert led.miss < 1e-4 and abs(miss - led.miss) < 2e-5


def test_a_transfer_designed_for_drawn_chains_lands_them_too():
    draw = dataclasses.replace(Uncertainty.none(), length=(0.98, 0.98)).draw(MODEL, 0, 0)
    alone = optimise_transfer(MODEL, START, GOAL, 1.0, knots=2, generations=2)
    both = optimise_transfer(MODEL, START, GOAL, 1.0, knots=2, generations=2, draws=[draw])
    shot = _Shooting(MODEL, START, GOAL, 1.0, 2, BUMPS, rotchain.Manipulator(), TOP_ACCELERATION, draws=[draw])
    drawn = shot.cases[1]
    miss = lambda t: np.abs(drawn.miss(t.trajectory)[:3 * (MODEL.links - 1)]).max() * 1e-3  # noqa: E731
    # The shorter chain's own goal is another shape. Measured: the nominal design misses it
    # by 0.074 mm, the design for both by 0.026 mm.
    assert miss(both) < 0.5 * miss(alone) and miss(both) < 1e-3
