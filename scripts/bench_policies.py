"""Time the policies' ``command`` against one raw physics step measured in the same run.

    python scripts/bench_policies.py [--repeat 7]

IRB-140 (acceleration mode, eq 20) on an IRB140Cycle-v1 observation (6 human points), and the
planar arm (torque, eq 9) on a PlanarReach-v1 observation (3 post points): median time of one
``command`` call, kinematics and danger field included, and its ratio to one raw PyBullet
``stepSimulation`` of the IRB-140 cell (the env's own client: robot, table, human; 4 ms).
The calls alternate between two consecutive observations, so that every call computes the
kinematics (``RobotModel.kinematics`` returns its previous result for the same q, as after
``env.step``: the "kinematics cached" row).
Target (issue 12): passivity ``command`` on the IRB-140 <= 2.0x that step.
"""

from __future__ import annotations

import argparse
import itertools
import statistics
import timeit

import gymnasium as gym
import numpy as np
import pybullet

import dfgym  # noqa: F401  (registers the ids)
from dfgym.danger_field import danger_field
from dfgym.policies import make_policy


def median_us(stmt, number: int, repeat: int) -> float:
    return statistics.median(timeit.repeat(stmt, number=number, repeat=repeat)) / number * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="timings (the median is shown)")
    args = parser.parse_args()
    number = 2000
    rows = []
    for env_id in ("dfgym/IRB140Cycle-v1", "dfgym/PlanarReach-v1"):
        env = gym.make(env_id)
        u = env.unwrapped
        obs, _ = env.reset(seed=0)
        passivity = make_policy("passivity", env)
        for _ in range(500):  # into the episode: the arm moving, the human walking
            obs = env.step(passivity.predict(obs)[0])[0]
        pair = itertools.cycle((obs, env.step(passivity.predict(obs)[0])[0]))  # a new q every call
        name = env_id.split("/")[1]
        if env_id.startswith("dfgym/IRB140"):
            cid = u.world.id
            raw = median_us(lambda: pybullet.stepSimulation(physicsClientId=cid), number, args.repeat)
            rows.append((f"{name} raw stepSimulation (the baseline)", raw))
            kin = u.robot_model.kinematics(obs["q"])
            rows.append((f"{name} RobotModel.kinematics", median_us(lambda: u.robot_model.kinematics(next(pair)["q"]), number, args.repeat)))
            rows.append((f"{name} danger_field, 6 points", median_us(
                lambda: danger_field(u.danger_field_params, kin.a, kin.b, kin.ja, kin.jb, obs["qd"], obs["points"]),
                number, args.repeat)))
        for policy_name in ("passivity", "firas", "pd"):
            policy = make_policy(policy_name, env)
            rows.append((f"{name} {type(policy).__name__}.command", median_us(lambda: policy.command(next(pair)), number, args.repeat)))
            if policy_name == "passivity":
                rows.append((f"{name} {type(policy).__name__}.command, kinematics cached",
                             median_us(lambda: policy.command(obs), number, args.repeat)))
        env.close()
    batch = {k: np.repeat(np.asarray(v)[None], 64, axis=0) for k, v in obs.items()}
    rows.append(("PlanarReach-v1 PassivityController.predict, batch of 64 (per obs)",
                 median_us(lambda: passivity.predict(batch), 50, args.repeat) / 64))
    width = max(len(name) for name, _ in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value:8.1f} us  {value / raw:6.2f}x raw step")


if __name__ == "__main__":
    main()
