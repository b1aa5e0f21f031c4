"""A hash of seeded rollouts of every id, to show that a refactor left behaviour bit-identical.

    python scripts/rollout_hashes.py [--steps N] [--episodes 2] [--drivers random passivity]

Per id and driver (seeded uniform random actions, or a built-in controller: by default the
passivity controller): SHA-256 of
the observation and action spaces' bounds and of every observation, reward, termination flag
and info value of ``--episodes`` episodes from seeds 0, 1, ... (full length, or at most
``--steps`` steps each). Run it on the old tree and on the new one
(e.g. a ``git worktree`` of the old commit with its own editable install) and compare the lines.
"""

from __future__ import annotations

import argparse
import hashlib

import gymnasium as gym
import numpy as np

import dfgym
from dfgym.policies import POLICY_NAMES, make_policy


def _feed(digest, value) -> None:
    if isinstance(value, dict):
        for key in sorted(value):
            digest.update(key.encode())
            _feed(digest, value[key])
    else:
        digest.update(np.ascontiguousarray(value, dtype=np.float64).tobytes())


def rollout_hash(env_id: str, driver: str, episodes: int, steps: int) -> tuple[str, int]:
    """Hex digest of the rollouts and the number of steps they took."""
    env = gym.make(env_id) if steps is None else gym.make(env_id, max_episode_steps=steps)
    policy = None if driver == "random" else make_policy(driver, env)
    digest, taken = hashlib.sha256(), 0
    for space in (*env.observation_space.spaces.values(), env.action_space):
        for bound in (space.low, space.high):
            _feed(digest, bound)
    for seed in range(episodes):
        obs, info = env.reset(seed=seed)
        env.action_space.seed(seed)
        _feed(digest, obs), _feed(digest, info)
        done = False
        while not done:
            action = env.action_space.sample() if policy is None else policy.predict(obs)[0]
            obs, reward, terminated, truncated, info = env.step(action)
            for value in (obs, reward, terminated, truncated, info):
                _feed(digest, value)
            done, taken = terminated or truncated, taken + 1
    env.close()
    return digest.hexdigest()[:16], taken


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=None, help="largest episode length (default: the id's own)")
    parser.add_argument("--episodes", type=int, default=2, help="episodes per id and driver")
    parser.add_argument("--drivers", nargs="+", default=["random", "passivity"], choices=["random", *POLICY_NAMES],
                        help="random actions and/or built-in controllers")
    args = parser.parse_args()
    for env_id in dfgym.ENV_IDS:
        for driver in args.drivers:
            digest, taken = rollout_hash(env_id, driver, args.episodes, args.steps)
            print(f"{env_id:24s} {driver:10s} {taken:6d} steps  {digest}")


if __name__ == "__main__":
    main()
