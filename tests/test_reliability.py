"""Bad input, long use and resources: what must never fail silently or leak."""

import gc
import os

import gymnasium as gym
import numpy as np
import pybullet as p
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dfgym
from dfgym.planar_scenarios import NOMINAL_PLANAR


def connected_clients(ids) -> list[int]:
    return [i for i in ids if p.isConnected(physicsClientId=i)]


def test_make_reset_close_cycles_leak_nothing():
    """Each closed env releases its own physics client (checked per object, not by counting the
    process's file descriptors, which other tests and libraries open and close too)."""
    ids = []
    for i in range(200):
        env = gym.make(dfgym.ENV_IDS[i % len(dfgym.ENV_IDS)])
        env.reset(seed=i)
        client = env.unwrapped.world.id
        assert p.isConnected(physicsClientId=client)
        ids.append(client)
        env.close()
        assert not p.isConnected(physicsClientId=client)
        assert not env.unwrapped.world.connected
    assert connected_clients(ids) == []


def test_garbage_collected_env_disconnects():
    env = gym.make("dfgym/IRB140Reach-v1")
    env.reset(seed=0)
    client = env.unwrapped.world.id
    assert p.isConnected(physicsClientId=client)
    del env
    gc.collect()
    assert not p.isConnected(physicsClientId=client)


@pytest.mark.parametrize(
    "env_id, kwargs, name",
    [
        ("dfgym/PlanarReach-v1", {"eps": 0.0}, "eps"),
        ("dfgym/PlanarReach-v1", {"eps": -1.0}, "eps"),
        ("dfgym/PlanarReach-v1", {"scenario": "nominal"}, "scenario"),
        ("dfgym/IRB140Reach-v1", {"task": "dance"}, "task"),
        ("dfgym/IRB140Reach-v1", {"human_script": "juggle"}, "juggle"),
        ("dfgym/IRB140Reach-v1", {"action_scale": -1.0}, "action_scale"),
    ],
)
def test_bad_env_arguments(env_id, kwargs, name):
    with pytest.raises(ValueError, match=name):
        gym.make(env_id, **kwargs)


def test_bad_render_mode():
    from dfgym.envs import DangerFieldEnv

    with pytest.raises(ValueError, match="render_mode"):
        DangerFieldEnv("irb140", "human", "reach_pose", render_mode="ascii")


def test_unknown_env_kwargs():
    with pytest.raises(TypeError, match="colour"):
        gym.make("dfgym/PlanarReach-v1", colour="red")


@pytest.mark.parametrize(
    "field, value",
    [
        ("obstacles", ((0.05, 0.0, 0.1),)),  # inside the base
        ("goal", (3.0, 0.0)),  # out of reach
        ("start_noise", -0.1),
        ("obstacles", ((1.0, 1.0, -0.1),)),
    ],
)
def test_out_of_range_scenarios(field, value):
    from dataclasses import replace

    with pytest.raises(ValueError, match=field.rstrip("s")):
        replace(NOMINAL_PLANAR, **{field: value})


def test_step_after_termination_raises():
    env = gym.make("dfgym/PlanarReach-v1").unwrapped
    env.reset(seed=0)
    env._needs_reset = True  # as after a terminating step
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))
    env.close()


@settings(max_examples=25, deadline=None)
@given(
    env_index=st.integers(0, len(dfgym.ENV_IDS) - 1),
    seed=st.integers(0, 2**31 - 1),
    actions=st.lists(st.lists(st.floats(-5.0, 5.0), min_size=7, max_size=7), min_size=1, max_size=30),
)
def test_observations_stay_finite_and_inside_the_space(env_index, seed, actions):
    env = gym.make(dfgym.ENV_IDS[env_index])
    obs, _ = env.reset(seed=seed)
    n = env.action_space.shape[0]
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(np.array(action[:n]))
        assert env.observation_space.contains(obs), {k: v for k, v in obs.items() if not env.observation_space[k].contains(v)}
        assert np.isfinite(reward) and info["cost"] >= 0
        if terminated or truncated:
            break
    env.close()


@pytest.mark.filterwarnings("ignore::UserWarning")  # Gymnasium logs the worker traceback as a warning
def test_async_worker_crash_surfaces_in_parent():
    envs = gym.vector.AsyncVectorEnv([lambda: gym.make("dfgym/PlanarReach-v1")] * 2)
    envs.reset(seed=0)
    envs.call_async("no_such_method")  # raises AttributeError inside each worker
    with pytest.raises(AttributeError):
        envs.call_wait(timeout=30)
    envs.close(terminate=True)


@pytest.mark.parametrize("env_id", dfgym.ENV_IDS)
def test_twenty_seeds_bit_identical_across_runs_and_processes(env_id):
    """20 seeds x 2 runs in one env (in opposite orders, so each episode follows one of another
    seed) give identical trajectories, and a spawned process gives them too."""
    import multiprocessing

    from test_envs import digest, rollout, trajectory_digest

    seeds = list(range(20))
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        remote = pool.starmap_async(trajectory_digest, [(env_id, seed, 50) for seed in seeds])
        env = gym.make(env_id)
        first = {seed: digest(rollout(env, seed=seed, steps=50, action_seed=seed)) for seed in seeds}
        second = {seed: digest(rollout(env, seed=seed, steps=50, action_seed=seed)) for seed in reversed(seeds)}
        env.close()
        assert first == second
        assert remote.get(timeout=600) == [first[seed] for seed in seeds]


def test_action_of_wrong_dtype():
    env = gym.make("dfgym/PlanarReach-v1")
    env.reset(seed=0)
    for bad in (["a", "b"], np.array([1 + 2j, 0j]), {"torque": 1.0}):
        with pytest.raises((ValueError, TypeError), match="action"):
            env.step(bad)
    env.close()


def test_wrong_algorithm_model_file(tmp_path):
    from gymnasium.wrappers import FlattenObservation
    from stable_baselines3 import PPO

    from dfgym.policy_specs import load_sb3

    env = FlattenObservation(gym.make("dfgym/PlanarReach-v1"))
    path = tmp_path / "ppo.zip"
    PPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0, device="cpu").save(path)
    env.close()
    with pytest.raises(ValueError, match="the file holds a PPO model; use .*ppo.zip:ppo"):
        load_sb3(str(path), "sac")


@settings(max_examples=15, deadline=None)
@given(
    start=st.tuples(st.floats(-3.2, 3.2), st.floats(-3.0, 3.0)),
    goal=st.tuples(st.floats(-2.5, 2.5), st.floats(-2.5, 2.5)),
    obstacle=st.tuples(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0), st.floats(-0.1, 0.3)),
    seed=st.integers(0, 1000),
)
def test_random_scenarios_are_rejected_or_run_inside_the_space(start, goal, obstacle, seed):
    from dfgym.planar_scenarios import PlanarScenario

    try:
        scenario = PlanarScenario(start_q=start, goal=goal, obstacles=(obstacle,))
    except ValueError:
        return  # rejected with a message naming the field (checked in test_out_of_range_scenarios)
    env = gym.make("dfgym/PlanarReach-v1", scenario=scenario, perturb=False)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(20):
        obs, reward, *_ = env.step(rng.uniform(-1, 1, 2))
        assert env.observation_space.contains(obs) and np.isfinite(reward)
    env.close()


class _DiesOnStep(gym.Wrapper):
    """Kills its worker process on the first step, as a segfault in PyBullet would."""

    def step(self, action):
        os._exit(3)


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_async_worker_death_raises_in_parent():
    envs = gym.vector.AsyncVectorEnv([lambda: _DiesOnStep(gym.make("dfgym/PlanarReach-v1"))] * 2)
    envs.reset(seed=0)
    with pytest.raises((EOFError, OSError)):  # EOFError / BrokenPipeError from the dead worker's pipe
        envs.step(np.zeros((2, 2), dtype=np.float32))
    for process in envs.processes:  # its pipes are broken: close() itself would raise
        process.terminate()
        process.join()
    envs.closed = True
