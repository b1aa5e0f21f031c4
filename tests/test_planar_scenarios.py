"""dfgym.planar_scenarios: validation, perturbation ranges, surface distance."""

import math

import numpy as np
import pytest

from dfgym.models import load_robot
from dfgym.planar_scenarios import (
    DEFAULT_EPS,
    MAX_GOAL_RADIUS,
    NOMINAL_PLANAR,
    PlanarScenario,
    link_surface_distance,
)

VALID = dict(start_q=(0.5, 1.0), goal=(0.0, 1.5), obstacles=((1.0, -1.0, 0.1),), start_noise=0.05, goal_noise=0.02)


def test_nominal_is_valid_and_eps_positive():
    assert PlanarScenario(**vars(NOMINAL_PLANAR)) == NOMINAL_PLANAR
    assert DEFAULT_EPS > 0
    assert NOMINAL_PLANAR.points.shape == (len(NOMINAL_PLANAR.obstacles), 3)
    assert np.all(NOMINAL_PLANAR.points[:, 2] == 0)


@pytest.mark.parametrize(
    "change, name",
    [
        (dict(obstacles=((0.1, 0.0, 0.1),)), "base"),
        (dict(obstacles=((0.5, 0.0, 0.05),), start_q=(0.0, 1.0)), "start configuration"),
        (dict(obstacles=((1.0, -1.0, -0.1),)), "radius"),
        (dict(goal=(2.0, 0.5)), "goal"),
        (dict(goal=(0.05, 0.05)), "goal"),
        (dict(goal=(1.0, -1.0)), "goal"),  # inside an obstacle
        (dict(start_noise=-0.1), "start_noise"),
        (dict(goal_noise=-0.1), "goal_noise"),
        (dict(goal=(0.0, MAX_GOAL_RADIUS - 0.01), goal_noise=0.02), "goal"),
        (dict(start_q=(0.5, 2.89)), "start_q"),
        (dict(start_q=(0.5,)), "start_q"),
        (dict(start_q=(0.5, math.nan)), "start_q"),
        (dict(obstacles=((1.0, -1.0),)), "obstacles"),
        (dict(obstacles=3), "obstacles"),
    ],
)
def test_bad_scenarios_raise_naming_the_field(change, name):
    with pytest.raises(ValueError, match=name):
        PlanarScenario(**{**VALID, **change})


def test_perturbed_stays_in_range_and_valid():
    rng = np.random.default_rng(0)
    for _ in range(200):
        s = NOMINAL_PLANAR.perturbed(rng)
        assert s.start_noise == s.goal_noise == 0.0
        assert np.all(np.abs(np.subtract(s.start_q, NOMINAL_PLANAR.start_q)) <= NOMINAL_PLANAR.start_noise)
        assert math.dist(s.goal, NOMINAL_PLANAR.goal) <= NOMINAL_PLANAR.goal_noise
        assert s.obstacles == NOMINAL_PLANAR.obstacles
    a = NOMINAL_PLANAR.perturbed(np.random.default_rng(3))
    assert a == NOMINAL_PLANAR.perturbed(np.random.default_rng(3))


def test_surface_distance_against_dense_sampling():
    robot = load_robot("planar2dof")
    rng = np.random.default_rng(1)
    s = np.linspace(0.0, 1.0, 20001)[:, None]
    for _ in range(20):
        q = rng.uniform(-3, 3, 2)
        obstacles = np.c_[rng.uniform(-2, 2, (4, 2)), rng.uniform(0.01, 0.2, 4)]
        k = robot.kinematics(q)
        samples = np.concatenate([a[:2] + s * (b[:2] - a[:2]) for a, b in zip(k.a, k.b)])
        dist = np.linalg.norm(samples[:, None] - obstacles[:, :2], axis=2) - obstacles[:, 2] - 0.02
        assert link_surface_distance(q, obstacles) == pytest.approx(dist.min(), abs=1e-4)


# ----------------------------------------------------------------------------- the scenario bank
def test_bank_scenarios_are_verified_trapped_and_disjoint():
    """The shipped bank is what scripts/build_planar_bank.py claims, re-verified here on a sample
    of each part: FIRAS steepest descent (eq 17, SDF_t = 5 at DEFAULT_EPS) from the start stops
    at a stationary point more than 10 cm from the goal, as recorded; the parts are disjoint;
    every draw has a goal configuration clear of the posts (two-link IK by hand)."""
    from dfgym.danger_field import DangerFieldParams
    from dfgym.planar_scenarios import POST_RADIUS, bank_scenarios
    from dfgym.policies import firas_descent

    train, heldout = bank_scenarios("train"), bank_scenarios("heldout")
    assert (len(train), len(heldout)) == (200, 50)
    assert not set(train) & set(heldout)
    robot = load_robot("planar2dof")
    rng = np.random.default_rng(0)
    for scenario in [train[i] for i in rng.choice(len(train), 4, replace=False)] + [heldout[i] for i in rng.choice(50, 2, replace=False)]:
        assert {o[2] for o in scenario.obstacles} == {POST_RADIUS} and len(scenario.obstacles) == 3
        descent = firas_descent(robot, scenario.goal, scenario.points, scenario.start_q, DangerFieldParams(eps=DEFAULT_EPS))
        assert descent.error > 0.1 and descent.gradient_norm < 1e-3
        x, y = scenario.goal
        c2 = (x * x + y * y - 2.0) / 2.0
        clear = []
        for q2 in (math.acos(c2), -math.acos(c2)):
            q1 = math.atan2(y, x) - math.atan2(math.sin(q2), 1.0 + math.cos(q2))
            clear.append(link_surface_distance((q1, q2), scenario.obstacles))
        assert max(clear) > 0.02


def test_bank_env_draws_a_scenario_per_seed():
    """PlanarRandom-v1: the posts, start and goal of each reset come from the bank by the seed;
    the same seed gives the same scenario, the held-out part other scenarios; the PyBullet posts
    stand where the observation says."""
    import gymnasium as gym
    import pybullet as p

    import dfgym  # noqa: F401
    from dfgym.planar_scenarios import bank_scenarios

    env = gym.make("dfgym/PlanarRandom-v1")
    base = env.unwrapped
    seen = []
    for seed in (0, 1, 2, 0):
        obs, _ = env.reset(seed=seed)
        episode = base.cell.episode
        assert episode in bank_scenarios("train")
        np.testing.assert_array_equal(obs["points"], episode.points)
        np.testing.assert_array_equal(obs["goal"], episode.goal)
        np.testing.assert_allclose(obs["q"], episode.start_q, atol=1e-12)
        bodies = [p.getBasePositionAndOrientation(b, physicsClientId=base.world.id)[0] for b in base.cell.posts]
        np.testing.assert_allclose(np.array(bodies)[:, :2], episode.points[:, :2], atol=1e-9)
        seen.append(episode)
    assert seen[0] == seen[3] and len(set(seen[:3])) == 3
    env.close()
    held = gym.make("dfgym/PlanarRandom-v1", bank="heldout")
    held.reset(seed=0)
    assert held.unwrapped.cell.episode in bank_scenarios("heldout")
    held.close()


def test_bad_bank_arguments_and_files(tmp_path, monkeypatch):
    import gymnasium as gym

    import dfgym  # noqa: F401
    from dfgym import planar_scenarios

    with pytest.raises(ValueError, match="bank"):
        gym.make("dfgym/PlanarRandom-v1", bank="test")
    with pytest.raises(ValueError, match="moving"):
        gym.make("dfgym/PlanarRandom-v1", moving=True)
    corrupt = tmp_path / "bank.json"
    corrupt.write_text('{"train": [{"start_q": [0.0]}]}')
    monkeypatch.setattr(planar_scenarios, "asset_path", lambda name: corrupt)
    planar_scenarios._read_bank.cache_clear()
    try:
        with pytest.raises(ValueError, match="not a valid scenario bank"):
            planar_scenarios.bank_scenarios("train")
    finally:
        planar_scenarios._read_bank.cache_clear()
    with pytest.raises(ValueError, match="bank"):
        planar_scenarios.bank_scenarios(["train"])


def test_drawn_scenarios_are_concave_towards_the_start():
    """draw_concave_scenario: the middle post lies on the way from the start's end effector to
    the goal, the outer posts nearer the start (the hollow faces it), posts 0-2 cm apart."""
    from dfgym.planar_scenarios import POST_RADIUS, draw_concave_scenario

    rng = np.random.default_rng(5)
    drawn = [s for s in (draw_concave_scenario(rng) for _ in range(300)) if s is not None]
    assert len(drawn) > 50
    for s in drawn:
        q = s.start_q
        tip = np.array([math.cos(q[0]) + math.cos(q[0] + q[1]), math.sin(q[0]) + math.sin(q[0] + q[1])])
        way = np.array(s.goal) - tip
        posts = np.array([o[:2] for o in s.obstacles])
        middle = (posts[1] - tip) @ way / (way @ way)
        assert 0.35 - 1e-9 <= middle <= 0.65 + 1e-9
        off = posts[1] - tip
        assert abs(way[0] * off[1] - way[1] * off[0]) / np.linalg.norm(way) < 1e-9  # on the way
        for outer in (posts[0], posts[2]):
            assert (outer - tip) @ way < (posts[1] - tip) @ way
            gap = np.linalg.norm(outer - posts[1]) - 2 * POST_RADIUS
            assert -1e-9 <= gap <= 0.02 + 1e-9
