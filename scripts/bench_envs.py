"""Env steps/s and simulated seconds per wall-second of every dfgym id, against raw PyBullet.

    python scripts/bench_envs.py [--steps 2000] [--repeat 3]

Random actions, one core. Next to each env, the raw ``stepSimulation`` rate of the same world
(the env's own PyBullet client, same bodies) measured in the same run, and the ratio of one
env.step to the raw physics it drives (``substeps`` stepSimulation calls). Targets (issue 3):
IRB140Cycle-v0 >= 30x real time, PlanarReach-v0 >= 100x, env.step <= 3x its raw physics.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np
import pybullet as p

import dfgym
from _timing import median_seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="env steps per timing")
    parser.add_argument("--repeat", type=int, default=3, help="timings (the median is shown)")
    args = parser.parse_args()
    print(f"{'env':22s} {'steps/s':>9s} {'x real time':>12s} {'raw physics steps/s':>20s} {'step / raw physics':>19s}")
    for env_id in dfgym.ENV_IDS:
        env = gym.make(env_id).unwrapped  # no wrappers: the env's own cost
        env.reset(seed=0)
        actions = np.random.default_rng(0).uniform(-1, 1, size=(args.steps, *env.action_space.shape))

        def run() -> None:
            for action in actions:
                if env.step(action)[2]:
                    env.reset()

        step = median_seconds(run, 1, args.repeat) / args.steps
        cid = env.world.id
        raw = median_seconds(lambda: p.stepSimulation(physicsClientId=cid), 2000, args.repeat)
        env.close()
        raw_per_env_step = raw * env.substeps
        print(f"{env_id.split('/')[1]:22s} {1 / step:9.0f} {env.control_dt / step:12.1f} "
              f"{1 / raw:20.0f} {step / raw_per_env_step:19.1f}")


if __name__ == "__main__":
    main()
