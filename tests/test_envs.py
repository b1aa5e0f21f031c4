"""Every registered environment: Gymnasium and SB3 API checks, determinism, pickling, vector envs."""

import math
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.wrappers import FlattenObservation

import dfgym
from dfgym.danger_field import danger_field
from dfgym.wrappers import SafetyStep

STEPS = 500


@pytest.fixture(params=dfgym.ENV_IDS)
def env_id(request):
    return request.param


def rollout(env, seed, steps, action_seed=0):
    """Observations, rewards and infos of ``steps`` steps of seeded random actions."""
    actions = np.random.default_rng(action_seed).uniform(-1, 1, size=(steps, *env.action_space.shape))
    obs, _ = env.reset(seed=seed)
    trace = [obs]
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        trace.append((obs, reward, terminated, info["danger_field"], info["min_distance"]))
        if terminated or truncated:
            obs, _ = env.reset()
            trace.append(obs)
    return trace


def assert_identical(a, b):
    """Bit-identical nested structures of arrays and numbers."""
    assert type(a) is type(b)
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for key in a:
            assert_identical(a[key], b[key])
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            assert_identical(x, y)
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and np.array_equal(a, b)
    else:
        assert a == b


def test_registered_ids():
    assert set(dfgym.ENV_IDS) <= set(gym.registry)
    assert all(env_id.startswith("dfgym/") for env_id in dfgym.ENV_IDS)


def test_gymnasium_check_env(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_sb3_check_env(env_id):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = FlattenObservation(gym.make(env_id))
    sb3_check_env(env, warn=True)
    env.close()


def test_same_seed_same_trajectory(env_id):
    env_a, env_b = gym.make(env_id), gym.make(env_id)
    first = rollout(env_a, seed=3, steps=STEPS)
    rollout(env_b, seed=99, steps=50, action_seed=1)  # an intervening episode with another seed
    assert_identical(first, rollout(env_b, seed=3, steps=STEPS))
    assert_identical(first, rollout(env_a, seed=3, steps=STEPS))  # and after one in the same env
    env_a.close()
    env_b.close()


@pytest.mark.parametrize("seeded_env_id", [e for e in dfgym.ENV_IDS if "Cycle" not in e])  # the cycles start alike
def test_different_seeds_differ(seeded_env_id):
    """(IRB140Cycle-v1, the fixed experiment, is asserted to ignore the seed below.)"""
    env = gym.make(seeded_env_id)
    a, _ = env.reset(seed=1)
    b, _ = env.reset(seed=2)
    assert not (np.array_equal(a["q"], b["q"]) and np.array_equal(a["goal"], b["goal"]))
    env.close()


def test_section6_cycle_ignores_the_seed():
    """IRB140Cycle-v1 with human_script="walk_in_and_leave" is the fixed experiment of section 6
    (start, goals, human script, balloon): the same actions give the same trajectory whatever
    the seed, bit for bit."""
    env = gym.make("dfgym/IRB140Cycle-v1", human_script="walk_in_and_leave")
    a = rollout(env, seed=1, steps=300, action_seed=4)
    b = rollout(env, seed=2, steps=300, action_seed=4)
    env.close()
    assert_identical(a, b)
    # and the actions do matter (the comparison is not of two constant traces)
    assert not np.array_equal(a[0]["q"], a[-1][0]["q"])


@pytest.mark.parametrize("cycle_id", [e for e in dfgym.ENV_IDS if "Cycle" in e])
def test_cycle_human_varies_with_the_seed(cycle_id):
    """By default the cycles' operator (varied_walk_in) is drawn per seed: other seeds, another
    walk (the start differs at reset); the same seed, the same one."""
    env = gym.make(cycle_id)
    starts = [env.reset(seed=seed)[0]["points"] for seed in (1, 2, 1)]
    env.close()
    assert not np.array_equal(starts[0], starts[1])
    np.testing.assert_array_equal(starts[0], starts[2])


def test_varied_walk_in_stays_in_its_ranges():
    """Every draw is a valid walk in the documented ranges: enters the cell inside the enter-time
    range and works for a time in the work-duration range, at the drawn speed."""
    from dfgym.sim.human_scripts import VariedWalkIn

    for seed in range(200):
        script = VariedWalkIn(np.random.default_rng(seed))
        walk_in, arrival, walk_out, _, _, _, speed = script._params[:7]
        assert 1.0 <= speed <= 1.6
        assert walk_in < 10.0 and arrival > 5.0 and walk_out - arrival >= 2.0
        assert 1.1 <= script._work[0] <= 1.3 and -0.3 <= script._work[1] <= 0.1
        assert all(abs(math.hypot(*point) - 3.7) < 1e-9 for point in (script._start, script._exit))


def test_pickle_round_trip(env_id):
    env = gym.make(env_id)
    clone = pickle.loads(pickle.dumps(env))
    assert_identical(rollout(env, seed=5, steps=20), rollout(clone, seed=5, steps=20))
    env.close()
    clone.close()


def test_async_vector_env(env_id):
    envs = gym.vector.AsyncVectorEnv([lambda: gym.make(env_id)] * 2)
    obs, _ = envs.reset(seed=[0, 0])
    for key, value in obs.items():
        np.testing.assert_array_equal(value[0], value[1], err_msg=key)
    rng = np.random.default_rng(0)
    n = envs.single_action_space.shape[0]
    single = gym.make(env_id)
    single.reset(seed=0)
    for _ in range(5):
        action = rng.uniform(-1, 1, n)
        obs, reward, terminated, truncated, info = envs.step(np.stack([action, action]))
        expected, expected_reward, *_ = single.step(action)
    single.close()
    # both workers ran the same episode, and the same as an env in this process
    for key, value in obs.items():
        np.testing.assert_array_equal(value[0], value[1], err_msg=key)
        np.testing.assert_array_equal(value[0], expected[key], err_msg=key)
    assert reward[0] == reward[1] == expected_reward
    envs.close()


def test_info_danger_field_matches_library(env_id):
    env = gym.make(env_id)
    obs, _ = env.reset(seed=0)
    base = env.unwrapped
    rng = np.random.default_rng(0)
    for _ in range(20):
        obs, _, _, _, info = env.step(rng.uniform(-1, 1, env.action_space.shape))
    kin = base.robot_model.kinematics(obs["q"])
    field = danger_field(base.danger_field_params, kin.a, kin.b, kin.ja, kin.jb, obs["qd"], obs["points"])
    np.testing.assert_array_equal(obs["sdf"], field.sdf)
    np.testing.assert_array_equal(obs["ddf"], field.ddf)
    assert info["danger_field"] == pytest.approx(field.df.sum(), rel=1e-12)
    assert info["cost"] == pytest.approx(base.control_dt * info["danger_field"], rel=1e-12)
    assert info["cost"] >= 0 and info["cost_collision"] in (0.0, 1.0)
    env.close()


def test_safety_step_wrapper(env_id):
    env = SafetyStep(gym.make(env_id))
    env.reset(seed=0)
    result = env.step(np.full(env.action_space.shape, 0.5))
    assert len(result) == 6 and result[2] == result[5]["cost"]
    env.close()


def test_rgb_array_render(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
    assert frame.std() > 5  # not a blank image
    env.close()


def test_bad_actions(env_id):
    env = gym.make(env_id)
    with pytest.raises(RuntimeError, match="reset"):
        env.unwrapped.step(np.zeros(env.action_space.shape))
    env.reset(seed=0)
    n = env.action_space.shape[0]
    with pytest.raises(ValueError, match="action"):
        env.step(np.zeros(n + 1))
    with pytest.raises(ValueError, match="action must be finite"):
        env.step(np.full(n, np.nan))
    _, _, _, _, info = env.step(np.full(n, 3.0))
    assert info["action_clipped"] == n
    env.close()
    env.close()  # idempotent
    with pytest.raises(RuntimeError, match="closed"):
        env.unwrapped.reset()


def digest(trace) -> str:
    """SHA-256 of a rollout's observations, rewards, flags and infos, bit for bit."""
    import hashlib

    sha = hashlib.sha256()
    for item in trace:
        for part in item if isinstance(item, tuple) else (item,):
            if isinstance(part, dict):
                for value in part.values():
                    sha.update(np.ascontiguousarray(value).tobytes())
            else:
                sha.update(repr(part).encode())
    return sha.hexdigest()


def trajectory_digest(env_id: str, seed: int, steps: int = 100) -> str:
    """Digest of a seeded random-action rollout in a fresh env."""
    env = gym.make(env_id)
    result = digest(rollout(env, seed=seed, steps=steps, action_seed=seed))
    env.close()
    return result


def test_same_seed_same_trajectory_across_processes(env_id):
    import multiprocessing

    with multiprocessing.get_context("spawn").Pool(1) as pool:
        remote = pool.starmap(trajectory_digest, [(env_id, seed) for seed in (0, 1)])
    assert remote == [trajectory_digest(env_id, seed) for seed in (0, 1)]


@pytest.mark.parametrize("env_id", ["dfgym/IRB140Reach-v1", "dfgym/FrankaReach-v1"])
def test_every_contact_counts_as_a_collision(env_id):
    """A link that is not standing in the pedestal collides with it: cost_collision, and its
    force goes to contact_force_environment (with the human's and the balloon's reported apart)."""
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    arm, world, pedestal = env.arm, env.world, env.cell.pedestal
    rng = np.random.default_rng(0)
    model = env.robot_model
    for _ in range(2000):  # a configuration with a link well into the pedestal, not link 1
        q = rng.uniform(model.q_lower, model.q_upper)
        arm.reset(q, np.zeros(model.nq))
        if min(world.link_distance(arm.body, link, pedestal) for link in arm.links[3:]) < -0.02:
            break
    else:
        pytest.fail("no configuration reaches into the pedestal")
    _, _, _, _, info = env.step(np.zeros(model.nq))
    assert info["cost_collision"] == 1.0
    assert info["contact_force_environment"] > 0.0 and info["contact_force_human"] == 0.0
    assert info["contact_force"] == pytest.approx(sum(info[f"contact_force_{k}"] for k in ("human", "balloon", "environment")))
    env.close()


def test_cycle_succeeds_only_when_every_leg_reaches_its_goal():
    """IRB140Cycle success: all 8 legs reached (PD pushes through the balloon and reaches all;
    the passivity controller yields on it and times out on 2), cycles completed apart."""
    from dfgym import policy_specs
    from dfgym.evaluation import EpisodeTask, run_episode

    section6 = (("human_script", "walk_in_and_leave"),)
    pd, passivity = (run_episode(EpisodeTask("dfgym/IRB140Cycle-v1", policy_specs.parse_policy(name), 0,
                                             env_kwargs=section6)).metrics for name in ("pd", "passivity"))
    assert (pd["goals_reached"], pd["cycles"], pd["success"]) == (8, 4, 1.0)
    assert (passivity["goals_reached"], passivity["cycles"], passivity["success"]) == (6, 4, 0.0)


@pytest.mark.parametrize("env_id", ["dfgym/IRB140Reach-v1", "dfgym/FrankaReach-v1"])
def test_pose_reward_pays_position_and_orientation_progress(env_id):
    """The dense reward is 10 x the decrease of |p - p_goal| + 0.2 m/rad x angle(R_goal R^T),
    here from Pinocchio's forward kinematics and log3 (not the env's compiled pose error)."""
    import pinocchio as pin

    env = gym.make(env_id)
    model = env.unwrapped.robot_model
    frame = model.model.getFrameId(model.ee_frame)
    data = model.model.createData()

    def pose_error(obs) -> tuple[float, float]:
        pin.framesForwardKinematics(model.model, data, obs["q"])
        placement = data.oMf[frame]
        goal = obs["goal"]
        rotation_goal = pin.Quaternion(goal[3:]).toRotationMatrix()
        angle = float(np.linalg.norm(pin.log3(rotation_goal @ placement.rotation.T)))
        return float(np.linalg.norm(placement.translation - goal[:3])), angle

    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(0)
    previous = pose_error(obs)
    angle_paid = 0.0
    for _ in range(40):
        obs, reward, terminated, _, info = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
        position, angle = pose_error(obs)
        assert info["task_error"] == pytest.approx(position, abs=1e-9)
        expected = 10.0 * ((previous[0] - position) + 0.2 * (previous[1] - angle))
        assert reward == pytest.approx(expected, abs=1e-8)
        angle_paid += abs(0.2 * (previous[1] - angle))
        previous = position, angle
        assert not terminated
    assert angle_paid > 1e-3  # the orientation term was exercised
    env.close()


def test_moving_posts_follow_their_bounded_paths():
    """PlanarMoving-v1's posts: at t = 0 on the episode's places, within MOVING_AMPLITUDE of them
    and slower than MOVING_SPEED over 60 s, their velocities the central differences of their
    positions, horizontal, and PyBullet's posts and the distance capsules where the points are."""
    import pybullet as p

    from dfgym.cells.posts import MOVING_AMPLITUDE, MOVING_SPEED, OBSTACLE_HEIGHT

    env = gym.make("dfgym/PlanarMoving-v1")
    for seed in range(3):
        env.reset(seed=seed)
        cell = env.unwrapped.cell
        start = cell.points(0.0)[0].copy()
        np.testing.assert_array_equal(start, cell.episode.points)
        h = 1e-5
        for t in np.linspace(0.0, 60.0, 301)[1:]:
            before, after = cell.points(t - h)[0], cell.points(t + h)[0]
            points, velocities = cell.points(t)
            np.testing.assert_allclose(velocities, (after - before) / (2 * h), rtol=0, atol=1e-8)
            assert np.linalg.norm(points - start, axis=1).max() <= MOVING_AMPLITUDE
            assert np.linalg.norm(velocities, axis=1).max() <= MOVING_SPEED
            assert (points[:, 2] == start[:, 2]).all() and (velocities[:, 2] == 0.0).all()
            placed = [p.getBasePositionAndOrientation(b, physicsClientId=env.unwrapped.world.id)[0] for b in cell.posts]
            np.testing.assert_array_equal(placed, points)
            ends, _ = cell.capsules()
            np.testing.assert_array_equal(ends.mean(axis=1), points)
            np.testing.assert_allclose(ends[:, 1, 2] - ends[:, 0, 2], OBSTACLE_HEIGHT, rtol=1e-12)
    env.close()
