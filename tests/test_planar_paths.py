"""dfgym.planar_paths and PathShaping: the contact-free path length among the posts, checked
against closed forms (the lattice geodesic without posts), the closed-form link clearance and
connected components (scipy.ndimage.label), and the shaping's telescoping sum."""

import math

import gymnasium as gym
import numpy as np
import pytest
from scipy import ndimage

import dfgym  # noqa: F401  (registers the envs)
from dfgym.planar_paths import (
    GOAL_CLEARANCE,
    PATH_CLEARANCE,
    PathDistance,
    free_lattice,
    goal_configurations,
    path_distance,
)
from dfgym.planar_scenarios import NOMINAL_PLANAR, bank_scenarios, link_surface_distance
from dfgym.training import load_recipe
from dfgym.wrappers import DecisionPeriod, PathShaping, PrecisionShaping

FAR_GOAL, FAR_POSTS = (0.0, 1.5), ((3.0, 3.0, 0.068),)
"""A post the arm cannot reach: every configuration is free."""
STEPS = [(di, dj) for di in (-1, 0, 1) for dj in (-1, 0, 1) if (di, dj) != (0, 0)]


def _cell(paths, q):
    return tuple(int(np.abs(axis - x).argmin()) for axis, x in zip(paths.axes, q))


def _target_cells(paths, scenario) -> set:
    """Lattice cells of the goal configurations that clear the posts by GOAL_CLEARANCE (the
    paths' targets)."""
    return {_cell(paths, q) for q in goal_configurations(scenario.goal)
            if link_surface_distance(q, scenario.obstacles) > GOAL_CLEARANCE}


def test_goal_configurations_reach_the_goal():
    for goal in [(0.0, 1.5), (-1.2, -0.7), NOMINAL_PLANAR.goal]:
        solutions = goal_configurations(goal)
        assert len(solutions) == 2
        for q1, q2 in solutions:
            tip = (math.cos(q1) + math.cos(q1 + q2), math.sin(q1) + math.sin(q1 + q2))
            assert tip == pytest.approx(goal, abs=1e-12)
    assert goal_configurations((2.5, 0.0)) == []


def test_without_posts_the_length_is_the_lattice_geodesic():
    """No configuration touches the far post: the length at each lattice point is the octile
    distance (diagonal steps, then straight ones) to the nearer goal configuration's point."""
    paths = PathDistance(FAR_GOAL, FAR_POSTS)
    h1, h2 = (axis[1] - axis[0] for axis in paths.axes)
    targets = [_cell(paths, q) for q in goal_configurations(FAR_GOAL)]
    assert paths.reachable.all()
    rng = np.random.default_rng(0)
    for i, j in rng.integers(0, len(paths.axes[0]), size=(200, 2)):
        want = min(min(abs(i - a), abs(j - b)) * math.hypot(h1, h2) + max(abs(i - a) - abs(j - b), 0) * h1
                   + max(abs(j - b) - abs(i - a), 0) * h2 for a, b in targets)
        assert paths.lengths[i, j] == pytest.approx(want, rel=1e-12, abs=1e-12)
        assert paths.distance((paths.axes[0][i], paths.axes[1][j])) == pytest.approx(want, rel=1e-12, abs=1e-12)
    # between lattice points: bilinear (the mean of a cell's corners at its centre)
    q = (paths.axes[0][10] + h1 / 2, paths.axes[1][20] + h2 / 2)
    assert paths.distance(q) == pytest.approx(paths.lengths[10:12, 20:22].mean(), rel=1e-12)
    # beyond the joint limits: the value at the lattice's edge
    assert paths.distance((4.0, -3.5)) == paths.lengths[-1, 0]
    assert paths.distance((-4.0, 3.5)) == paths.lengths[0, -1]


@pytest.mark.parametrize("index", [0, 57, 199])
def test_paths_in_the_bank_go_round_the_posts(index):
    """From the start, stepping to the neighbour that continues the shortest path (length of
    the neighbour plus the step = length here) ends at a goal configuration with every visited
    configuration clear of the posts by the closed-form surface distance; the reachable points
    are the start's connected component of free points (scipy.ndimage.label); the length is
    never below the straight joint-space line to the goal configurations."""
    scenario = bank_scenarios("train")[index]
    paths = PathDistance(scenario.goal, scenario.obstacles)
    free = free_lattice(scenario.obstacles, paths.axes)
    h = [axis[1] - axis[0] for axis in paths.axes]
    cell = _cell(paths, scenario.start_q)
    assert paths.reachable[cell]
    targets = _target_cells(paths, scenario)
    for _ in range(10_000):
        if paths.lengths[cell] == 0.0:
            break
        q = (paths.axes[0][cell[0]], paths.axes[1][cell[1]])
        assert link_surface_distance(q, scenario.obstacles) > PATH_CLEARANCE
        options = [((cell[0] + di, cell[1] + dj), math.hypot(di * h[0], dj * h[1])) for di, dj in STEPS]
        options = [(c, w) for c, w in options if 0 <= c[0] < free.shape[0] and 0 <= c[1] < free.shape[1] and free[c]]
        here = paths.lengths[cell]
        cell, step = min(options, key=lambda option: paths.lengths[option[0]] + option[1])
        assert paths.lengths[cell] + step == pytest.approx(here, rel=1e-9)
    assert cell in targets
    labels, _ = ndimage.label(free, structure=np.ones((3, 3)))
    assert np.array_equal(paths.reachable & free, labels == labels[_cell(paths, scenario.start_q)])
    ends = np.array(goal_configurations(scenario.goal))
    grid = np.stack(np.meshgrid(*paths.axes, indexing="ij"), axis=-1)
    straight = np.min(np.linalg.norm(grid[:, :, None, :] - ends, axis=-1), axis=-1)
    cell_size = math.hypot(*h)
    assert np.all(paths.lengths[paths.reachable & free] >= straight[paths.reachable & free] - cell_size)


def test_points_in_contact_take_their_nearest_free_value():
    """Each lattice point in contact holds the length of a free point nearest to it in radians
    (brute force over all free points; ties allowed)."""
    paths = PathDistance(NOMINAL_PLANAR.goal, NOMINAL_PLANAR.obstacles)
    free = free_lattice(NOMINAL_PLANAR.obstacles, paths.axes)
    grid = np.stack(np.meshgrid(*paths.axes, indexing="ij"), axis=-1)
    free_q, free_lengths = grid[free], paths.lengths[free]
    contact = np.argwhere(~free)
    assert len(contact) > 100
    for i, j in contact[np.random.default_rng(0).choice(len(contact), 100, replace=False)]:
        distances = np.linalg.norm(free_q - grid[i, j], axis=-1)
        nearest = distances <= distances.min() * (1 + 1e-9)
        assert paths.lengths[i, j] in set(free_lengths[nearest])


def test_free_points_cut_off_from_the_goal_take_the_largest_finite_length():
    """Bank scenario 2 of the train part, at a 60-point lattice, has free points in another
    connected component than the goal's (scipy.ndimage.label): exactly those are unreachable,
    hold the largest length of the reachable points, and say so through start_reachable."""
    scenario = bank_scenarios("train")[2]
    paths = PathDistance(scenario.goal, scenario.obstacles, grid=60)
    free = free_lattice(scenario.obstacles, paths.axes)
    labels, _ = ndimage.label(free, structure=np.ones((3, 3)))
    goal_labels = {labels[cell] for cell in _target_cells(paths, scenario)} - {0}
    cut_off = free & ~np.isin(labels, list(goal_labels))
    assert cut_off.sum() > 100
    assert np.array_equal(paths.reachable & free, free & ~cut_off)
    largest = paths.lengths[paths.reachable].max()
    assert np.all(paths.lengths[cut_off] == largest)
    i, j = np.argwhere(cut_off)[0]
    q = (paths.axes[0][i], paths.axes[1][j])
    assert not paths.start_reachable(q)
    assert paths.distance(q) == pytest.approx(largest, rel=1e-12)


def test_path_distance_refuses_bad_input():
    goal, posts = NOMINAL_PLANAR.goal, NOMINAL_PLANAR.obstacles
    for args, name in [(((0.0,), posts), "goal"), (((math.nan, 1.0), posts), "goal"),
                       ((goal, ((0.5, 0.5),)), "obstacles"), ((goal, ((0.5, 0.5, -0.1),)), "obstacles")]:
        with pytest.raises(ValueError, match=name):
            PathDistance(*args)
    with pytest.raises(ValueError, match="grid"):
        PathDistance(goal, posts, grid=1)
    with pytest.raises(ValueError, match="clearance"):
        PathDistance(goal, posts, clearance=-0.1)
    elbows = tuple((math.cos(q1), math.sin(q1), 0.05) for q1, _ in goal_configurations((0.0, 1.5)))
    with pytest.raises(ValueError, match="goal"):  # posts on both goal configurations' elbows
        PathDistance((0.0, 1.5), elbows)
    paths = PathDistance(goal, posts)
    for q in [(0.1,), (0.1, 0.2, 0.3), (math.nan, 0.0)]:
        with pytest.raises(ValueError, match="q must"):
            paths.distance(q)
    with pytest.raises(ValueError, match="scenario"):
        path_distance((goal, posts))


def test_path_shaping_telescopes_to_the_path_length_change():
    """Each decision adds gamma Phi(q') - Phi(q), Phi = -scale D(q) with D of the episode's
    scenario (a new one each reset on PlanarRandom-v1), computed here afresh."""
    for gamma in (0.9, 1.0):
        env = PathShaping(DecisionPeriod(gym.make("dfgym/PlanarRandom-v1"), 10), 30.0, gamma)
        for seed in (3, 4):
            obs, _ = env.reset(seed=seed)
            paths = PathDistance(env.unwrapped.cell.episode.goal, env.unwrapped.cell.episode.obstacles)
            phi = lambda q: -30.0 * paths.distance(q)  # noqa: E731
            previous, start, total = phi(obs["q"]), phi(obs["q"]), 0.0
            rng = np.random.default_rng(seed)
            for _ in range(30):
                obs, reward, terminated, _, info = env.step(rng.uniform(-1.0, 1.0, 2))
                now = 0.0 if terminated else phi(obs["q"])
                assert info["shaping"] == pytest.approx(gamma * now - previous, rel=1e-12, abs=1e-12)
                total, previous = total + info["shaping"], now
            if gamma == 1.0:
                assert total == pytest.approx(now - start, rel=1e-9, abs=1e-12)
        env.close()


def test_stacked_shapings_add_up():
    inner = PrecisionShaping(DecisionPeriod(gym.make("dfgym/PlanarRandom-v1"), 10), 1.0, 0.02, 0.99)
    env = PathShaping(inner, 30.0, 0.99)
    env.reset(seed=0)
    before = (inner._potential, env._potential)
    _, _, _, _, info = env.step(np.array([0.5, -0.5]))
    own = [0.99 * now - was for now, was in zip((inner._potential, env._potential), before)]
    assert info["shaping"] == pytest.approx(sum(own), rel=1e-12)
    env.close()


def test_path_shaping_needs_static_posts_and_a_positive_scale(tmp_path):
    for env_id, scale, match in [("dfgym/PlanarMoving-v1", 30.0, "static posts"),
                                 ("dfgym/IRB140Reach-v1", 30.0, "static posts"), ("dfgym/PlanarReach-v1", 0.0, "scale")]:
        env = gym.make(env_id)
        with pytest.raises(ValueError, match=match):
            PathShaping(env, scale, 0.99)
        env.close()
    config = tmp_path / "recipe.toml"
    base = 'decision_period = 10\neval_episodes = 0\n[ppo]\nlearning_rate = 3e-4\n'
    config.write_text(base + '[path_shaping]\nscale = 25\n')
    assert load_recipe("dfgym/PlanarRandom-v1", "ppo", config).path_shaping == {"scale": 25.0}
    for table in ('[path_shaping]\nscale = -1\n', '[path_shaping]\nscale = 1\ntolerance = 0.1\n'):
        config.write_text(base + table)
        with pytest.raises(ValueError, match="path_shaping"):
            load_recipe("dfgym/PlanarRandom-v1", "ppo", config)
